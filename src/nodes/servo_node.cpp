#include "servo_node.h"
#include "ros_utils.h"

#include "hbvs/image_ops.h"
#include "hbvs/se3.h"

#include <algorithm>
#include <cv_bridge/cv_bridge.h>
#include <tf2_eigen/tf2_eigen.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sensor_msgs/image_encodings.h>

#include <chrono>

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

ServoNode::ServoNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
  : nh_(nh), pnh_(pnh), it_(nh), tf_listener_(tf_buffer_), params_(readServoParams(pnh))
{
  colour_input_ = hbvs::needsColour(fparams_.type);
  shaper_ = hbvs::CommandShaper(params_.limits);
  servo_requested_ = params_.autostart;
  if (!params_.desired_image.empty())
    loadDesiredFile(params_.desired_image);  // throws: a goal that cannot be read must not start silently
  if (!params_.keyframes.empty())
  {
    path_mode_ = true;
    try
    {
      loadKeyframes(params_.keyframes);
    }
    catch (const std::exception& e)
    {
      // The node stays up, in fault, commanding zero: the operator can see why on ~status.
      path_error_ = std::string("key-frame set unusable: ") + e.what();
      ROS_ERROR("hbvs_servo: %s", path_error_.c_str());
    }
  }

  cmd_pub_ = nh_.advertise<geometry_msgs::Twist>("cmd_vel", 10);
  status_pub_ = pnh_.advertise<hbvs::ServoStatus>("status", 10);
  error_pub_ = image_transport::ImageTransport(pnh_).advertise("error_image", 1);
  image_sub_ = it_.subscribe("image_raw", 1, &ServoNode::onImage, this);
  info_sub_ = nh_.subscribe("camera_info", 1, &ServoNode::onCameraInfo, this);
  set_srv_ = pnh_.advertiseService("set_desired_image", &ServoNode::onSetDesired, this);
  save_srv_ = pnh_.advertiseService("save_desired_image", &ServoNode::onSaveDesired, this);
  load_srv_ = pnh_.advertiseService("load_desired_image", &ServoNode::onLoadDesired, this);
  start_srv_ = pnh_.advertiseService("start", &ServoNode::onStart, this);
  keyframes_srv_ = pnh_.advertiseService("load_keyframes", &ServoNode::onLoadKeyframes, this);
  watchdog_ = nh_.createTimer(ros::Duration(0.1), &ServoNode::onWatchdog, this);
  reconfigure_ = std::make_unique<dynamic_reconfigure::Server<hbvs::ServoConfig>>(reconfigure_mutex_, pnh_);
  hbvs::ServoConfig cfg;
  cfg.gain = cparams_.lambda;
  cfg.mu = cparams_.mu;
  cfg.depth = fparams_.depth;
  reconfigure_->updateConfig(cfg);
  reconfigure_->setCallback([this](hbvs::ServoConfig& c, uint32_t l) { onReconfigure(c, l); });
  ROS_INFO("hbvs_servo: feature %s (%d bins, %dx%d cells, blur %.3g px), robot %s, gain %.3g, mu %.3g, Z %.3g m%s",
           fparams_.type.c_str(), fparams_.effectiveBins(), fparams_.grid_cols, fparams_.grid_rows,
           fparams_.effectiveBlur(), params_.pioneer ? "pioneer" : "gantry", cparams_.lambda, cparams_.mu, fparams_.depth,
           params_.autostart ? ", autostart" : "");
}

void ServoNode::onReconfigure(hbvs::ServoConfig& cfg, uint32_t)
{
  // The server clamps to the .cfg's ranges but lets NaN through; the core's ranges are the rule.
  hbvs::ControlParams c = cparams_;
  c.lambda = cfg.gain;
  c.mu = cfg.mu;
  hbvs::FeatureParams f = fparams_;
  f.depth = cfg.depth;
  try
  {
    c.validate();
    f.validate();
  }
  catch (const std::invalid_argument& e)
  {
    ROS_ERROR("hbvs_servo: dynamic_reconfigure refused (%s); keeping gain %g, mu %g, depth %g", e.what(),
              cparams_.lambda, cparams_.mu, fparams_.depth);
    cfg.gain = cparams_.lambda;  // the server reports the values in force
    cfg.mu = cparams_.mu;
    cfg.depth = fparams_.depth;
    return;
  }
  cparams_.lambda = cfg.gain;
  cparams_.mu = cfg.mu;
  if (loop_)
    loop_->setGain(cfg.gain, cfg.mu);
  if (follower_)
    follower_->setControl(cparams_);
  if (cfg.depth != fparams_.depth)
  {
    fparams_.depth = cfg.depth;
    try
    {
      if (loop_)
        loop_->setDepth(cfg.depth);  // the run goes on, with the grid it has
      if (follower_)
        follower_->setFeatureParams(fparams_);  // keeps its place on the path
    }
    catch (const std::exception& e)
    {
      ROS_ERROR("hbvs_servo: depth %.3g refused: %s", cfg.depth, e.what());
    }
  }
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

void ServoNode::rebuildLoop()
{
  if (!desired_.empty() && (desired_.cols != intrinsics_.width || desired_.rows != intrinsics_.height))
    throw std::invalid_argument("the desired image is " + std::to_string(desired_.cols) + "x" +
                                std::to_string(desired_.rows) + " but camera_info now says " +
                                std::to_string(intrinsics_.width) + "x" + std::to_string(intrinsics_.height) +
                                ": set a desired image taken with this camera (~set_desired_image)");
  auto loop = std::make_unique<hbvs::PositioningLoop>(fparams_, cparams_, params_.convergence, intrinsics_);
  if (!desired_.empty())
    loop->setDesired(desired_);
  loop_ = std::move(loop);  // only once it is complete: a failure leaves it to be rebuilt next time
  feature_dirty_ = false;
}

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

void ServoNode::restart()
{
  if (loop_)
    loop_->restart();  // the configured grid, the law's state and the verdict start over
  iteration_ = 0;
  state_message_.clear();
}

void ServoNode::shutdown(const std::string& why)
{
  servo_requested_ = false;
  state_ = IDLE;
  std_msgs::Header h;
  h.stamp = ros::Time::now();
  for (int i = 0; i < 3; ++i)
  {
    publishZero();
    publishStatus(h, "shutting down (" + why + "): zero velocity commanded");
    ros::WallDuration(0.05).sleep();  // the publisher threads send them before the node goes
  }
  ROS_INFO("hbvs_servo: %s: zero velocity commanded, shutting down", why.c_str());
}

void ServoNode::publishZero()
{
  last_cmd_ = geometry_msgs::Twist();
  last_v_.setZero();
  shaper_.reset();  // the next command starts from rest, the ramp over
  cmd_pub_.publish(last_cmd_);
}

void ServoNode::shapeCommand(geometry_msgs::Twist& cmd)
{
  hbvs::Twist u;
  u << cmd.linear.x, cmd.linear.y, cmd.linear.z, cmd.angular.x, cmd.angular.y, cmd.angular.z;
  // the speed bound from the accelerations is the positioning law's (v = -gain e), not a unicycle's forward speed
  shaper_.setGain(params_.pioneer ? 0.0 : cparams_.lambda);
  cmd = tf2::toMsg(shaper_.apply(u, frame_dt_));
}

void ServoNode::fault(const std::string& why, const std_msgs::Header& header)
{
  ROS_ERROR_THROTTLE(2.0, "hbvs_servo: %s", why.c_str());
  state_ = FAULT;
  if (loop_)
    loop_->restart();  // good input again: the run starts over from wherever the camera is
  publishZero();
  result_.error.resize(0);
  result_.cost = 0.0;
  result_.valid_cells = 0;
  publishStatus(header, why);
}

bool ServoNode::lookupPose(const std::string& target, const std::string& source, hbvs::Pose& T_target_source,
                           std::string& why)
{
  try
  {
    T_target_source = tf2::transformToEigen(tf_buffer_.lookupTransform(target, source, ros::Time(0)));
    if (!T_target_source.matrix().allFinite())
      throw std::invalid_argument("the transform contains non-finite numbers");
    return true;
  }
  catch (const std::exception& e)
  {
    why = "no transform " + source + " -> " + target + " (" + e.what() + ")";
    return false;
  }
}

bool ServoNode::toRobotCommand(const hbvs::Twist& v, const std::string& camera_frame, geometry_msgs::Twist& cmd,
                               std::string& why)
{
  const std::string& target = params_.pioneer ? params_.base_frame : params_.output_frame;
  if (target.empty() || target == camera_frame)
  {
    cmd = tf2::toMsg(v);
    return true;
  }
  hbvs::Pose T;
  if (!lookupPose(target, camera_frame, T, why))
    return false;
  const hbvs::Twist vb = hbvs::transformTwist(T, v);
  if (params_.pioneer)
  {
    // Only the rotation is servoed (paper, V-C): the yaw rate of base_link, the forward speed fixed.
    cmd = geometry_msgs::Twist();
    cmd.linear.x = params_.path.forward_speed;
    cmd.angular.z = vb[5];
  }
  else
    cmd = tf2::toMsg(vb);
  return true;
}

void ServoNode::onImage(const sensor_msgs::ImageConstPtr& msg)
{
  t0_ = std::chrono::steady_clock::now();
  const auto t0 = t0_;
  last_image_ = ros::Time::now();
  // On every way out: the watchdog measures the camera from here, not the node's own work.
  struct Done
  {
    ros::Time& t;
    ~Done() { t = ros::Time::now(); }
  } done{last_done_};
  const double stamp = stampOf(msg->header);
  frame_dt_ = last_frame_stamp_ > 0.0 ? stamp - last_frame_stamp_ : 0.0;  // the shaper takes < 0 as 0
  last_frame_stamp_ = stamp;
  if (!path_error_.empty())
    return fault(path_error_, msg->header);
  if (!info_error_.empty())
    return fault(info_error_ + " (topic " + info_sub_.getTopic() + ")", msg->header);
  cv::Mat img;
  try
  {
    img = toFeatureImage(*msg, colour_input_);
    if (img.cols != intrinsics_.width || img.rows != intrinsics_.height)
      throw std::invalid_argument("image is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) +
                                  " but camera_info says " + std::to_string(intrinsics_.width) + "x" +
                                  std::to_string(intrinsics_.height));
    if (take_next_frame_)
    {
      // the mean of desired_frames frames: the desired image's noise moves the goal itself
      const int k = desired_count_++;
      hbvs::meanOfFrames(img, k, desired_sum_, desired_mean_, params_.desired_frames);
    }
    if (take_next_frame_ && desired_count_ >= params_.desired_frames)
    {
      desired_count_ = 0;
      setDesired(desired_mean_.clone());
      take_next_frame_ = false;
      ROS_INFO("hbvs_servo: desired image taken from the camera (the mean of %d frames; frame %s, stamp %.3f)",
               params_.desired_frames, msg->header.frame_id.c_str(), msg->header.stamp.toSec());
    }
    if (!path_mode_ && (feature_dirty_ || !loop_))
      rebuildLoop();  // path mode has its own features, in follower_
  }
  catch (const std::exception& e)
  {
    desired_count_ = 0;  // a desired image's mean under way starts over
    return fault(e.what(), msg->header);
  }
  if (take_next_frame_)
  {
    // the desired image's mean under way: no servoing on a goal that is being taken
    state_ = IDLE;
    publishZero();
    return publishStatus(msg->header, "taking the desired image: " + std::to_string(desired_count_) + " of " +
                                          std::to_string(params_.desired_frames) + " frames (hold the camera still)");
  }
  if (desired_.empty() || !servo_requested_)
  {
    state_ = IDLE;
    publishZero();
    return publishStatus(msg->header, desired_.empty() ? "no desired image: call ~set_desired_image" : "stopped");
  }
  if (state_ == STALLED || state_ == LEFT_GOAL || (path_mode_ && state_ == CONVERGED))
  {
    publishZero();  // final until ~start or a new goal (a converged or at_goal verdict is judged every frame)
    return publishStatus(msg->header, state_message_);
  }
  hbvs::Twist v = hbvs::Twist::Zero();  // camera twist (path mode commands the base directly)
  geometry_msgs::Twist cmd;
  if (path_mode_)
  {
    if (!pathStep(img, msg->header, cmd))
    {
      if (state_ == CONVERGED)
      {
        publishZero();
        publishStatus(msg->header, "path finished");
      }
      return;
    }
    ++iteration_;
    state_ = SERVOING;
  }
  else if (!positioningStep(img, msg->header, v, cmd))
    return;
  shapeCommand(cmd);
  last_v_ = v;
  last_cmd_ = cmd;
  cmd_pub_.publish(cmd);
  last_time_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  latencies_[latency_count_++ % latencies_.size()] = last_time_;
  publishStatus(msg->header, "");
  if (error_pub_.getNumSubscribers() > 0)
    publishErrorImage(msg->header, img);
}

void ServoNode::publishErrorImage(const std_msgs::Header& header, const cv::Mat& current)
{
  cv::Mat a, b, d;
  if (current.channels() == 3)
    cv::cvtColor(current, a, cv::COLOR_BGR2GRAY);
  else
    a = current;
  if (desired_.channels() == 3)
    cv::cvtColor(desired_, b, cv::COLOR_BGR2GRAY);
  else
    b = desired_;
  // I - I*, mapped to mono8 as 128 + (I - I*) / 2 (a 16-bit camera's float frames and an 8-bit goal mix)
  cv::Mat af, bf;
  a.convertTo(af, CV_32F);
  b.convertTo(bf, CV_32F);
  cv::addWeighted(af, 0.5, bf, -0.5, 128.0, d, CV_8U);
  error_pub_.publish(cv_bridge::CvImage(header, enc::MONO8, d).toImageMsg());
}

void ServoNode::publishStatus(const std_msgs::Header& header, const std::string& message)
{
  static const char* names[] = {"idle", "servoing", "converged", "fault", "stalled", "at_goal", "left_goal"};
  hbvs::ServoStatus s;
  s.header = header;
  s.state = state_;
  s.state_name = names[state_];
  s.feature = fparams_.type;
  s.message = message;
  s.cost = result_.cost;
  s.cell_errors.assign(result_.error.data(), result_.error.data() + result_.error.size());
  s.valid_cells = result_.valid_cells;
  if (loop_ && !path_mode_)
  {
    const hbvs::ConvergenceMonitor& m = loop_->monitor();
    s.offset_linear = m.offsetLinear();
    s.offset_angular = m.offsetAngular();
    s.delta_linear = m.deltaLinear();
    s.delta_angular = m.deltaAngular();
  }
  s.iteration = iteration_;
  s.computation_time = last_time_;
  const size_t n = std::min(latency_count_, latencies_.size());
  if (n > 0)
  {
    std::copy(latencies_.begin(), latencies_.begin() + n, latency_scratch_.begin());
    auto at = [&](double q) {
      auto it = latency_scratch_.begin() + static_cast<long>(std::min(n - 1, static_cast<size_t>(q * n)));
      std::nth_element(latency_scratch_.begin(), it, latency_scratch_.begin() + n);
      return *it;
    };
    s.latency_median = at(0.5);
    s.latency_p90 = at(0.9);
  }
  s.camera_velocity = tf2::toMsg(last_v_);
  s.command = last_cmd_;
  s.converged = state_ == CONVERGED;
  s.keyframe_index = path_mode_ ? (follower_ ? follower_->keyframe() : 0) : -1;
  s.keyframe_count = static_cast<int>(keyframes_.images.size());
  status_pub_.publish(s);
}

void ServoNode::onWatchdog(const ros::TimerEvent&)
{
  if (!servo_requested_)
    return;  // the camera's watchdog speaks in every state of a started servo, a verdict's too
  const ros::Time now = ros::Time::now();
  if (last_image_.isZero())
    last_image_ = now;  // start counting from the first tick
  const double age = (now - std::max(last_image_, last_done_)).toSec();
  if (age > params_.image_timeout)
  {
    std_msgs::Header h;
    h.stamp = now;
    const std::string no_image =
        "no image on " + image_sub_.getTopic() + " for " + std::to_string(age) + " s: commanding zero velocity";
    fault(path_error_.empty() ? no_image : path_error_ + "; " + no_image, h);
  }
}
}  // namespace hbvs_ros
