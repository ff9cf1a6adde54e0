// hbvs_servo's camera input: a sensor_msgs/Image into the feature's image (every encoding it takes,
// 16 bits kept), and camera_info into the intrinsics (rectified, ROI and binning followed).
#include "servo_node.h"
#include "ros_utils.h"

#include "hbvs/image_ops.h"

#include <cv_bridge/cv_bridge.h>
#include <opencv2/imgproc.hpp>
#include <sensor_msgs/image_encodings.h>

#include <algorithm>
#include <cstring>
#include <limits>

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

std::string intrinsicsFromInfo(const sensor_msgs::CameraInfo& msg, hbvs::CameraIntrinsics& c)
{
  for (double k : msg.K)
    if (!std::isfinite(k))
      return "camera_info K contains NaN or Inf: fix the camera driver's calibration";
  for (double d : msg.D)
    if (!std::isfinite(d))
      return "camera_info D (distortion) contains NaN or Inf: fix the camera driver's calibration";
  // REP 104: K is for the full sensor; the images are the region of interest, then binned.
  const int bx = std::max<int>(1, static_cast<int>(msg.binning_x)), by = std::max<int>(1, static_cast<int>(msg.binning_y));
  const sensor_msgs::RegionOfInterest& roi = msg.roi;
  const bool has_roi = roi.width > 0 && roi.height > 0;
  if (has_roi && (roi.x_offset + roi.width > msg.width || roi.y_offset + roi.height > msg.height))
    return "camera_info roi (" + std::to_string(roi.x_offset) + ", " + std::to_string(roi.y_offset) + ", " +
           std::to_string(roi.width) + "x" + std::to_string(roi.height) + ") lies outside the " +
           std::to_string(msg.width) + "x" + std::to_string(msg.height) + " sensor: fix the driver's roi";
  if (msg.K[0] == 0.0)
    return "camera_info is uncalibrated (K[0] = 0): calibrate the camera and publish its intrinsics";
  const double ox = has_roi ? roi.x_offset : 0.0, oy = has_roi ? roi.y_offset : 0.0;
  c.fx = msg.K[0] / bx;
  c.fy = msg.K[4] / by;
  c.cx = (msg.K[2] - ox + 0.5) / bx - 0.5;
  c.cy = (msg.K[5] - oy + 0.5) / by - 0.5;
  c.width = static_cast<int>((has_roi ? roi.width : msg.width) / bx);
  c.height = static_cast<int>((has_roi ? roi.height : msg.height) / by);
  try
  {
    c.validate();
  }
  catch (const std::invalid_argument& e)
  {
    return std::string("camera_info unusable: ") + e.what();
  }
  return "";
}

void ServoNode::onCameraInfo(const sensor_msgs::CameraInfoConstPtr& msg)
{
  hbvs::CameraIntrinsics c;
  info_error_ = intrinsicsFromInfo(*msg, c);
  if (!info_error_.empty())
    return;
  const bool distorted = std::any_of(msg->D.begin(), msg->D.end(), [](double d) { return d != 0.0; });
  const std::string topic = image_sub_.getTopic();
  const auto endsWith = [&](const std::string& tail) {
    return topic.size() >= tail.size() && topic.compare(topic.size() - tail.size(), tail.size(), tail) == 0;
  };
  if (distorted && !endsWith("image_rect") && !endsWith("image_rect_color") && !endsWith("image_rect_mono"))
    ROS_WARN_ONCE("hbvs_servo: camera_info has a non-zero distortion D (model '%s') but hbvs_servo reads %s: the "
                  "interaction matrix assumes undistorted images. Rectify first (image_proc) and remap image_raw to "
                  "image_rect, e.g. roslaunch hbvs servo_camera.launch rectify:=true",
                  msg->distortion_model.c_str(), topic.c_str());
  if (!have_info_ || c.fx != intrinsics_.fx || c.fy != intrinsics_.fy || c.cx != intrinsics_.cx ||
      c.cy != intrinsics_.cy || c.width != intrinsics_.width || c.height != intrinsics_.height)
  {
    intrinsics_ = c;
    have_info_ = true;
    mode_->invalidate();  // the loop is rebuilt, or the key-frame set prepared again (the path restarts at key-frame 0)
  }
  have_info_ = true;
}

int toDepthImage(const sensor_msgs::Image& msg, cv::Mat& out)
{
  const std::string& e = msg.encoding;
  if (e != enc::TYPE_32FC1 && e != enc::TYPE_16UC1)
    throw std::invalid_argument("depth image encoding '" + e + "': use 32FC1 [m] or 16UC1 [mm] (REP 118)");
  if (msg.width == 0 || msg.height == 0)
    throw std::invalid_argument("empty depth image (" + std::to_string(msg.width) + "x" + std::to_string(msg.height) + ")");
  const size_t bpp = e == enc::TYPE_32FC1 ? 4 : 2;
  if (msg.step < msg.width * bpp || msg.data.size() < static_cast<size_t>(msg.step) * msg.height)
    throw std::invalid_argument("malformed depth image: " + std::to_string(msg.width) + "x" + std::to_string(msg.height) +
                                " " + e + " needs step >= " + std::to_string(msg.width * bpp) + " and " +
                                std::to_string(static_cast<size_t>(msg.step) * msg.height) + " bytes, got step " +
                                std::to_string(msg.step) + " and " + std::to_string(msg.data.size()) + " bytes");
  const uint16_t one = 1;
  const bool host_big = *reinterpret_cast<const uint8_t*>(&one) == 0;
  const bool swap = (msg.is_bigendian != 0) != host_big;
  const int rows = static_cast<int>(msg.height), cols = static_cast<int>(msg.width);
  out.create(rows, cols, CV_32FC1);
  if (!swap)
  {
    // the host's byte order: the message's pixels as they are (32FC1 copied, 16UC1 [mm] scaled to m)
    const cv::Mat in(rows, cols, bpp == 4 ? CV_32FC1 : CV_16UC1, const_cast<uint8_t*>(msg.data.data()), msg.step);
    in.convertTo(out, CV_32F, bpp == 4 ? 1.0 : 0.001);
  }
  else
    for (int y = 0; y < rows; ++y)
    {
      const uint8_t* row = msg.data.data() + static_cast<size_t>(y) * msg.step;
      float* o = out.ptr<float>(y);
      for (int x = 0; x < cols; ++x)
      {
        uint8_t b[4];
        for (size_t i = 0; i < bpp; ++i)
          b[i] = row[bpp * x + bpp - 1 - i];
        if (bpp == 4)
          std::memcpy(&o[x], b, 4);
        else
        {
          uint16_t mm;
          std::memcpy(&mm, b, 2);
          o[x] = 0.001f * static_cast<float>(mm);
        }
      }
    }
  int valid = 0;
  for (int y = 0; y < rows; ++y)
  {
    const float* o = out.ptr<float>(y);
    for (int x = 0; x < cols; ++x)
      valid += o[x] > 0.0f && o[x] < std::numeric_limits<float>::infinity();  // 0, NaN, inf: no reading
  }
  return valid;
}

std::string depthFileFor(const std::string& image_path)
{
  const size_t slash = image_path.find_last_of('/');
  const size_t dot = image_path.find_last_of('.');
  const bool has_ext = dot != std::string::npos && (slash == std::string::npos || dot > slash);
  return (has_ext ? image_path.substr(0, dot) : image_path) + "_depth.png";
}

void ServoNode::onDepth(const sensor_msgs::ImageConstPtr& msg)
{
  depth_ring_[depth_received_++ % depth_ring_.size()] = msg;
}

void ServoNode::onDepthInfo(const sensor_msgs::CameraInfoConstPtr& msg)
{
  depth_info_error_ = intrinsicsFromInfo(*msg, depth_intrinsics_);
  if (!depth_info_error_.empty())
    depth_info_error_ = "depth " + depth_info_error_;
}

void ServoNode::takeDepth(const std_msgs::Header& colour, cv::Size size)
{
  const std::string topic = depth_sub_.getTopic();
  if (depth_received_ == 0)
    throw std::invalid_argument("no depth image received yet on " + topic + " (interaction_depth " +
                                fparams_.interaction_depth +
                                "): publish the depth registered to the colour camera (32FC1 [m] or 16UC1 [mm]), "
                                "or set interaction_depth constant");
  if (!depth_info_error_.empty())
    throw std::invalid_argument(depth_info_error_ + " (topic " + depth_info_sub_.getTopic() + ")");
  const hbvs::CameraIntrinsics& d = depth_intrinsics_;
  const hbvs::CameraIntrinsics& c = intrinsics_;
  if (d.width != c.width || d.height != c.height || std::abs(d.fx - c.fx) > 5e-3 * c.fx ||
      std::abs(d.fy - c.fy) > 5e-3 * c.fy || std::abs(d.cx - c.cx) > 1.0 || std::abs(d.cy - c.cy) > 1.0)
  {
    char buf[256];
    std::snprintf(buf, sizeof buf, "%dx%d, f %.1f/%.1f, c %.1f/%.1f against the colour camera's %dx%d, f %.1f/%.1f, c %.1f/%.1f",
                  d.width, d.height, d.fx, d.fy, d.cx, d.cy, c.width, c.height, c.fx, c.fy, c.cx, c.cy);
    throw std::invalid_argument(std::string("the depth camera_info (") + buf +
                                ") is not the colour camera's: use the depth registered to it (depth_registered, "
                                "aligned_depth_to_color)");
  }
  const sensor_msgs::ImageConstPtr* best = nullptr;
  double gap = std::numeric_limits<double>::infinity();
  for (const sensor_msgs::ImageConstPtr& m : depth_ring_)
    if (m && std::abs((m->header.stamp - colour.stamp).toSec()) < gap)
    {
      gap = std::abs((m->header.stamp - colour.stamp).toSec());
      best = &m;
    }
  if (best == nullptr || gap > kDepthSync)
  {
    char buf[96];
    std::snprintf(buf, sizeof buf, "no depth image within %.2g s of this image (the nearest is %.3f s away, on ",
                  kDepthSync, gap);
    throw std::invalid_argument(buf + topic + "): has the depth stream stopped, or are the two cameras' clocks apart?");
  }
  const sensor_msgs::Image& m = **best;
  const auto bare = [](const std::string& f) { return f.empty() || f[0] != '/' ? f : f.substr(1); };
  if (!m.header.frame_id.empty() && !colour.frame_id.empty() && bare(m.header.frame_id) != bare(colour.frame_id))
    throw std::invalid_argument("the depth image is in frame '" + m.header.frame_id + "' but the colour image in '" +
                                colour.frame_id +
                                "': use the depth registered to the colour camera (depth_registered, aligned_depth_to_color)");
  if (static_cast<int>(m.width) != size.width || static_cast<int>(m.height) != size.height)
    throw std::invalid_argument("the depth image is " + std::to_string(m.width) + "x" + std::to_string(m.height) +
                                " but the colour image " + std::to_string(size.width) + "x" +
                                std::to_string(size.height) + ": use the depth registered to the colour camera");
  const int valid = toDepthImage(m, depth_);
  if (valid == 0)
    throw std::invalid_argument("the depth image has no reading (every pixel 0 or NaN, on " + topic +
                                "): is the depth camera covered, or the scene out of its range?");
  depth_missing_ = 1.0f - static_cast<float>(valid) / static_cast<float>(depth_.total());
}
}  // namespace hbvs_ros
