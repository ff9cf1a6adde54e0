// hbvs_servo's camera input: a sensor_msgs/Image into the feature's image (every encoding it takes,
// 16 bits kept), and camera_info into the intrinsics (rectified, ROI and binning followed).
#include "servo_node.h"
#include "ros_utils.h"

#include "hbvs/image_ops.h"

#include <cv_bridge/cv_bridge.h>
#include <opencv2/imgproc.hpp>
#include <sensor_msgs/image_encodings.h>

namespace enc = sensor_msgs::image_encodings;

namespace hbvs_ros
{
cv::Mat toFeatureImage(const sensor_msgs::Image& msg, bool colour)
{
  if (msg.width == 0 || msg.height == 0 || msg.data.empty())
    throw std::invalid_argument("empty image (" + std::to_string(msg.width) + "x" + std::to_string(msg.height) + ")");
  const std::string& e = msg.encoding;
  const bool gray_in = e == enc::MONO8 || e == enc::MONO16;
  const bool colour_in = e == enc::BGR8 || e == enc::RGB8 || e == enc::BGRA8 || e == enc::RGBA8;
  if (!gray_in && !colour_in)
    throw std::invalid_argument("unsupported image encoding '" + e + "': use mono8, mono16, bgr8, rgb8, bgra8 or rgba8");
  if (colour && gray_in)
    throw std::invalid_argument("this feature needs colour images but the camera publishes '" + e +
                                "': use a colour stream (bgr8/rgb8) or feature intensity, hog or photometric");
  const size_t bpp = (e == enc::MONO8 ? 1 : e == enc::MONO16 ? 2 : (e == enc::BGR8 || e == enc::RGB8) ? 3 : 4);
  if (msg.step < msg.width * bpp || msg.data.size() < static_cast<size_t>(msg.step) * msg.height)
    throw std::invalid_argument("malformed image: " + std::to_string(msg.width) + "x" + std::to_string(msg.height) + " " +
                                e + " needs step >= " + std::to_string(msg.width * bpp) + " and " +
                                std::to_string(static_cast<size_t>(msg.step) * msg.height) + " bytes, got step " +
                                std::to_string(msg.step) + " and " + std::to_string(msg.data.size()) + " bytes");
  cv_bridge::CvImageConstPtr cv;
  try
  {
    // cv_bridge checks that step and data size agree with width, height and encoding (it refuses
    // a big-endian 16-bit image, which is converted below without it).
    if (!(e == enc::MONO16 && msg.is_bigendian))
      cv = cv_bridge::toCvShare(msg, nullptr);
  }
  catch (const cv_bridge::Exception& ex)
  {
    throw std::invalid_argument(std::string("malformed image: ") + ex.what());
  }
  cv::Mat out;
  if (e == enc::MONO16)
  {
    // 16 bits kept: a float plane of v / 256 (gray levels 0..255 with the fraction; exact in float), the
    // same for either byte order (cv_bridge does not swap a big-endian image: read its words here)
    out.create(static_cast<int>(msg.height), static_cast<int>(msg.width), CV_32FC1);
    if (msg.is_bigendian)
      for (int y = 0; y < out.rows; ++y)
      {
        const uint8_t* row = msg.data.data() + static_cast<size_t>(y) * msg.step;
        float* o = out.ptr<float>(y);
        for (int x = 0; x < out.cols; ++x)
          o[x] = static_cast<float>(row[2 * x] * 256 + row[2 * x + 1]) / 256.f;
      }
    else
      cv->image.convertTo(out, CV_32F, 1.0 / 256.0);
  }
  else if (e == enc::MONO8 || e == enc::BGR8)
    out = cv->image;  // no copy: the message's pixels (valid while the caller holds the message)
  else if (e == enc::RGB8)
    cv::cvtColor(cv->image, out, cv::COLOR_RGB2BGR);
  else if (e == enc::BGRA8)
    cv::cvtColor(cv->image, out, cv::COLOR_BGRA2BGR);
  else
    cv::cvtColor(cv->image, out, cv::COLOR_RGBA2BGR);
  if (!colour && out.channels() == 3)
    cv::cvtColor(out, out, cv::COLOR_BGR2GRAY);
  return out;
}

void ServoNode::onCameraInfo(const sensor_msgs::CameraInfoConstPtr& msg)
{
  bool finite = true;
  for (double k : msg->K)
    finite = finite && std::isfinite(k);
  if (!finite)
  {
    info_error_ = "camera_info K contains NaN or Inf: fix the camera driver's calibration";
    return;
  }
  bool distorted = false;
  for (double d : msg->D)
  {
    finite = finite && std::isfinite(d);
    distorted = distorted || d != 0.0;
  }
  if (!finite)
  {
    info_error_ = "camera_info D (distortion) contains NaN or Inf: fix the camera driver's calibration";
    return;
  }
  const std::string topic = image_sub_.getTopic();
  const auto endsWith = [&](const std::string& tail) {
    return topic.size() >= tail.size() && topic.compare(topic.size() - tail.size(), tail.size(), tail) == 0;
  };
  if (distorted && !endsWith("image_rect") && !endsWith("image_rect_color") && !endsWith("image_rect_mono"))
    ROS_WARN_ONCE("hbvs_servo: camera_info has a non-zero distortion D (model '%s') but hbvs_servo reads %s: the "
                  "interaction matrix assumes undistorted images. Rectify first (image_proc) and remap image_raw to "
                  "image_rect, e.g. roslaunch hbvs servo_camera.launch rectify:=true",
                  msg->distortion_model.c_str(), topic.c_str());
  // REP 104: K is for the full sensor; the images are the region of interest, then binned.
  const int bx = std::max<int>(1, static_cast<int>(msg->binning_x)), by = std::max<int>(1, static_cast<int>(msg->binning_y));
  const sensor_msgs::RegionOfInterest& roi = msg->roi;
  const bool has_roi = roi.width > 0 && roi.height > 0;
  if (has_roi && (roi.x_offset + roi.width > msg->width || roi.y_offset + roi.height > msg->height))
  {
    info_error_ = "camera_info roi (" + std::to_string(roi.x_offset) + ", " + std::to_string(roi.y_offset) + ", " +
                  std::to_string(roi.width) + "x" + std::to_string(roi.height) + ") lies outside the " +
                  std::to_string(msg->width) + "x" + std::to_string(msg->height) + " sensor: fix the driver's roi";
    return;
  }
  const double ox = has_roi ? roi.x_offset : 0.0, oy = has_roi ? roi.y_offset : 0.0;
  hbvs::CameraIntrinsics c;
  c.fx = msg->K[0] / bx;
  c.fy = msg->K[4] / by;
  c.cx = (msg->K[2] - ox + 0.5) / bx - 0.5;
  c.cy = (msg->K[5] - oy + 0.5) / by - 0.5;
  c.width = static_cast<int>((has_roi ? roi.width : msg->width) / bx);
  c.height = static_cast<int>((has_roi ? roi.height : msg->height) / by);
  if (msg->K[0] == 0.0)
  {
    info_error_ = "camera_info is uncalibrated (K[0] = 0): calibrate the camera and publish its intrinsics";
    return;
  }
  try
  {
    c.validate();
  }
  catch (const std::invalid_argument& e)
  {
    info_error_ = std::string("camera_info unusable: ") + e.what();
    return;
  }
  info_error_.clear();
  if (!have_info_ || c.fx != intrinsics_.fx || c.fy != intrinsics_.fy || c.cx != intrinsics_.cx ||
      c.cy != intrinsics_.cy || c.width != intrinsics_.width || c.height != intrinsics_.height)
  {
    intrinsics_ = c;
    have_info_ = true;
    feature_dirty_ = true;
    if (path_mode_)
      startPreparation();  // the set is prepared again for the new camera; the path restarts at key-frame 0
  }
  have_info_ = true;
}
}  // namespace hbvs_ros
