// hbvs_servo's goal and start: the desired image (from the camera, a message or a file; saved with
// its bits), ~start.
#include "servo_node.h"
#include "ros_utils.h"

#include "hbvs/image_ops.h"

#include <cv_bridge/cv_bridge.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace hbvs_ros
{
void ServoNode::setDesired(const cv::Mat& image, const cv::Mat& depth)
{
  if (depth_input_ && depth.empty())
    throw std::invalid_argument("interaction_depth " + fparams_.interaction_depth +
                                " needs the desired image's depth: take the desired image from the camera "
                                "(~set_desired_image with an empty image), give it in SetImage's depth, or put its "
                                "16UC1 [mm] depth beside the file (goal.png -> goal_depth.png)");
  if (depth_input_ && depth.size() != image.size())
    throw std::invalid_argument("the desired depth image is " + std::to_string(depth.cols) + "x" +
                                std::to_string(depth.rows) + " but the desired image " + std::to_string(image.cols) +
                                "x" + std::to_string(image.rows));
  if (have_info_ && (image.cols != intrinsics_.width || image.rows != intrinsics_.height))
    throw std::invalid_argument("desired image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                                " but the camera's images are " + std::to_string(intrinsics_.width) + "x" +
                                std::to_string(intrinsics_.height));
  if (colour_input_ && image.channels() != 3)
    throw std::invalid_argument("feature " + fparams_.type + " needs a colour desired image");
  desired_ = image.clone();
  desired_depth_ = depth_input_ ? depth.clone() : cv::Mat();
  mode_->invalidate();
  restart();
  if (state_ == CONVERGED || state_ == STALLED || state_ == AT_GOAL || state_ == LEFT_GOAL)
    state_ = SERVOING;
}

void ServoNode::loadDesiredFile(const std::string& path)
{
  cv::Mat img = cv::imread(path, colour_input_ ? cv::IMREAD_COLOR : cv::IMREAD_GRAYSCALE | cv::IMREAD_ANYDEPTH);
  if (img.empty())
    throw std::invalid_argument("cannot read desired image '" + path + "'");
  if (img.depth() == CV_16U)
    img.convertTo(img, CV_32F, 1.0 / 256.0);  // as a mono16 camera's frames
  else if (img.depth() != CV_8U)
    throw std::invalid_argument("desired image '" + path + "' is neither 8-bit nor 16-bit");
  cv::Mat depth;
  if (depth_input_)
  {
    const std::string dpath = depthFileFor(path);
    const cv::Mat mm = cv::imread(dpath, cv::IMREAD_ANYDEPTH);
    if (mm.empty() || mm.type() != CV_16UC1)
      throw std::invalid_argument("interaction_depth " + fparams_.interaction_depth + " needs the desired image's depth: '" +
                                  dpath + "' (16-bit, [mm]; ~save_desired_image writes it) " +
                                  (mm.empty() ? "cannot be read" : "is not 16-bit single-channel"));
    mm.convertTo(depth, CV_32F, 0.001);  // 0: no reading, as the camera's
  }
  setDesired(img, depth);
}

bool ServoNode::onSetDesired(hbvs::SetImage::Request& req, hbvs::SetImage::Response& res)
{
  if (mode_->followsPath())
  {
    res.success = false;
    res.message = "in path mode the desired images are the key-frames (~keyframes)";
    return true;
  }
  if (req.image.width == 0 || req.image.height == 0)
  {
    take_next_frame_ = true;
    desired_count_ = 0;
    res.success = true;
    res.message = params_.desired_frames > 1
                      ? "the mean of the next " + std::to_string(params_.desired_frames) +
                            " camera frames becomes the desired image (the camera must be still)"
                      : "the next camera frame becomes the desired image";
    return true;
  }
  try
  {
    cv::Mat depth;
    if (depth_input_ && req.depth.width > 0)
      toDepthImage(req.depth, depth);
    setDesired(toFeatureImage(req.image, colour_input_), depth);
    take_next_frame_ = false;
    res.success = true;
    res.message = "desired image set";
  }
  catch (const std::exception& e)
  {
    res.success = false;
    res.message = e.what();
    ROS_ERROR("hbvs_servo: set_desired_image refused: %s", e.what());
  }
  return true;
}

bool ServoNode::onSaveDesired(hbvs::SavePath::Request& req, hbvs::SavePath::Response& res)
{
  res.success = false;
  if (desired_.empty())
    res.message = "no desired image to save";
  else
  {
    try
    {
      cv::Mat out = desired_;
      if (desired_.depth() == CV_32F)
        desired_.convertTo(out, CV_16U, 256.0);  // a 16-bit camera's goal keeps its bits (PNG, TIFF)
      res.success = cv::imwrite(req.path, out);
      res.message = res.success ? "saved to " + req.path : "cannot write '" + req.path + "'";
      if (res.success && !desired_depth_.empty())
      {
        // its depth beside it, as a 16UC1 camera's [mm] (0: no reading; NaN and beyond 65.5 m too)
        cv::Mat mm(desired_depth_.size(), CV_16UC1);
        for (int y = 0; y < mm.rows; ++y)
          for (int x = 0; x < mm.cols; ++x)
          {
            const float z = desired_depth_.at<float>(y, x) * 1000.0f;
            mm.at<uint16_t>(y, x) = z > 0.0f && z < 65535.5f ? static_cast<uint16_t>(std::lround(z)) : 0;
          }
        const std::string dpath = depthFileFor(req.path);
        res.success = cv::imwrite(dpath, mm);
        res.message = res.success ? "saved to " + req.path + " and its depth to " + dpath
                                  : "cannot write the depth image '" + dpath + "'";
      }
    }
    catch (const cv::Exception& e)
    {
      res.message = std::string("cannot write '") + req.path + "': " + e.what();
    }
  }
  return true;
}

bool ServoNode::onLoadDesired(hbvs::SavePath::Request& req, hbvs::SavePath::Response& res)
{
  try
  {
    loadDesiredFile(req.path);
    take_next_frame_ = false;
    res.success = true;
    res.message = "loaded " + req.path;
  }
  catch (const std::exception& e)
  {
    res.success = false;
    res.message = e.what();
  }
  return true;
}

bool ServoNode::onStart(std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res)
{
  servo_requested_ = req.data;
  restart();  // a finished path starts over from its first key-frame
  if (!req.data)
  {
    state_ = IDLE;
    publishZero();
  }
  else if (state_ != FAULT)
    state_ = SERVOING;
  res.success = true;
  res.message = req.data ? (desired_.empty() && !take_next_frame_ ? "started; waiting for a desired image" : "started")
                         : "stopped";
  return true;
}
}  // namespace hbvs_ros
