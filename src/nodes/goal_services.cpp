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
void ServoNode::setDesired(const cv::Mat& image)
{
  if (have_info_ && (image.cols != intrinsics_.width || image.rows != intrinsics_.height))
    throw std::invalid_argument("desired image is " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                                " but the camera's images are " + std::to_string(intrinsics_.width) + "x" +
                                std::to_string(intrinsics_.height));
  if (colour_input_ && image.channels() != 3)
    throw std::invalid_argument("feature " + fparams_.type + " needs a colour desired image");
  desired_ = image.clone();
  feature_dirty_ = true;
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
  setDesired(img);
}

bool ServoNode::onSetDesired(hbvs::SetImage::Request& req, hbvs::SetImage::Response& res)
{
  if (path_mode_)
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
    setDesired(toFeatureImage(req.image, colour_input_));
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
  restart();
  if (req.data && path_mode_ && state_ == CONVERGED)
  {
    // A finished path starts over from its first key-frame.
    if (follower_)
      follower_->reset();
  }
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
