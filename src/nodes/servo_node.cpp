#include "servo_node.h"
#include "ros_utils.h"

#include "hbvs/se3.h"

#include <cv_bridge/cv_bridge.h>
#include <geometry_msgs/TransformStamped.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sensor_msgs/image_encodings.h>
#include <yaml-cpp/yaml.h>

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
    // cv_bridge checks that step and data size agree with width, height and encoding.
    cv = cv_bridge::toCvShare(msg, nullptr);
  }
  catch (const cv_bridge::Exception& ex)
  {
    throw std::invalid_argument(std::string("malformed image: ") + ex.what());
  }
  cv::Mat out;
  if (e == enc::MONO16)
    cv->image.convertTo(out, CV_8U, 1.0 / 256.0);
  else if (e == enc::MONO8 || e == enc::BGR8)
    out = cv->image.clone();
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

ServoNode::ServoNode(ros::NodeHandle& nh, ros::NodeHandle& pnh) : nh_(nh), pnh_(pnh), it_(nh), tf_listener_(tf_buffer_)
{
  fparams_.type = param<std::string>(pnh, "feature", "intensity");
  fparams_.bins = param(pnh, "bins", 0);
  fparams_.grid_rows = param(pnh, "grid_rows", 6);
  fparams_.grid_cols = param(pnh, "grid_cols", 6);
  fparams_.cell_overlap = param(pnh, "cell_overlap", 0.0);
  fparams_.depth = param(pnh, "depth", 0.8);
  fparams_.blur_sigma = param(pnh, "blur_sigma", 6.0);
  fparams_.hellinger = param(pnh, "hellinger", true);
  fparams_.hellinger_epsilon = param(pnh, "hellinger_epsilon", 2e-3);
  fparams_.hs_saturation_low = param(pnh, "hs_saturation_low", 0.05);
  fparams_.hs_saturation_high = param(pnh, "hs_saturation_high", 0.2);
  fparams_.hog_min_gradient = param(pnh, "hog_min_gradient", 0.05);
  fparams_.hog_relative_gradient = param(pnh, "hog_relative_gradient", 0.1);
  fparams_.validate();
  colour_input_ = hbvs::needsColour(fparams_.type);

  cparams_.lambda = param(pnh, "gain", 5.0);
  cparams_.mu = param(pnh, "mu", 0.1);
  cparams_.max_linear = param(pnh, "max_linear", 0.1);
  cparams_.max_angular = param(pnh, "max_angular", 0.3);
  const std::string robot = param<std::string>(pnh, "robot", "gantry");
  if (robot != "gantry" && robot != "pioneer")
    throw std::invalid_argument("parameter ~robot = '" + robot + "': valid are gantry, pioneer");
  pioneer_ = robot == "pioneer";
  if (pioneer_)
  {
    // Only the rotation about the camera's vertical axis is commanded (path mode has its own law,
    // hbvs::PathFollower).
    cparams_.dof_mask = {false, false, false, false, true, false};
  }
  cparams_.validate();
  output_frame_ = param<std::string>(pnh, "output_frame", "");
  base_frame_ = param<std::string>(pnh, "base_frame", "base_link");
  forward_speed_ = param(pnh, "forward_speed", 0.2);
  requireRange("forward_speed", forward_speed_, -5.0, 5.0);
  image_timeout_ = param(pnh, "image_timeout", 1.0);
  requireRange("image_timeout", image_timeout_, 0.01, 3600.0);
  converged_cost_ = param(pnh, "converged_cost", 1.0);
  converged_linear_ = param(pnh, "converged_linear", 5e-5);
  converged_angular_ = param(pnh, "converged_angular", 1e-4);
  converged_frames_ = param(pnh, "converged_frames", 10);
  requireRange("converged_cost", converged_cost_, 0.0, 1e12);
  requireRange("converged_linear", converged_linear_, 0.0, 10.0);
  requireRange("converged_angular", converged_angular_, 0.0, 10.0);
  requireRange("converged_frames", converged_frames_, 1, 100000);
  autostart_ = param(pnh, "autostart", false);
  servo_requested_ = autostart_;

  const std::string desired = param<std::string>(pnh, "desired_image", "");
  if (!desired.empty())
    loadDesiredFile(desired);  // throws: a goal that cannot be read must not start silently
  const std::string keyframes = param<std::string>(pnh, "keyframes", "");
  pparams_.forward_speed = forward_speed_;
  pparams_.min_frames = param(pnh, "keyframe_min_frames", 3);
  pparams_.max_frames = param(pnh, "keyframe_max_frames", 10);
  pparams_.switch_ratio = param(pnh, "keyframe_switch_ratio", 0.9);
  pparams_.end_frames = param(pnh, "keyframe_end_frames", 3);
  pparams_.lookahead = param(pnh, "keyframe_lookahead", 1.0);
  pparams_.decision_cells = param(pnh, "keyframe_decision_cells", 0.75);
  pparams_.feedforward = param(pnh, "keyframe_feedforward", true);
  pparams_.compensate_forward = param(pnh, "keyframe_compensate_forward", true);
  pparams_.recording_speed = param(pnh, "recording_speed", 0.0);
  try
  {
    pparams_.validate();
  }
  catch (const std::invalid_argument& e)
  {
    throw std::invalid_argument(std::string("path mode (keyframe_* / recording_speed / forward_speed): ") + e.what());
  }
  if (!keyframes.empty())
  {
    path_mode_ = true;
    if (!pioneer_)
      throw std::invalid_argument("parameter ~keyframes: path mode drives a unicycle, set ~robot to pioneer");
    try
    {
      loadKeyframes(keyframes);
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
  ROS_INFO("hbvs_servo: feature %s (%d bins, %dx%d cells), robot %s, gain %.3g, mu %.3g, Z %.3g m%s",
           fparams_.type.c_str(), fparams_.effectiveBins(), fparams_.grid_cols, fparams_.grid_rows,
           robot.c_str(), cparams_.lambda, cparams_.mu, fparams_.depth, autostart_ ? ", autostart" : "");
}

void ServoNode::loadKeyframes(const std::string& index)
{
  YAML::Node root;
  try
  {
    root = YAML::LoadFile(index);
  }
  catch (const std::exception& e)
  {
    throw std::invalid_argument("cannot read '" + index + "': " + e.what());
  }
  const YAML::Node list = root["keyframes"];
  if (!list || !list.IsSequence() || list.size() == 0)
    throw std::invalid_argument("'" + index + "' has no 'keyframes' list, or it is empty");
  const std::string dir = index.find('/') == std::string::npos ? "." : index.substr(0, index.rfind('/'));
  std::vector<cv::Mat> images;
  std::vector<double> stamps;
  for (const auto& k : list)
  {
    const std::string which = "'" + index + "': key-frame " + std::to_string(images.size());
    if (!k["file"])
      throw std::invalid_argument(which + " has no 'file'");
    const std::string f = k["file"].as<std::string>();
    const std::string path = (!f.empty() && f[0] == '/') ? f : dir + "/" + f;
    cv::Mat img = cv::imread(path, colour_input_ ? cv::IMREAD_COLOR : cv::IMREAD_GRAYSCALE);
    if (img.empty())
      throw std::invalid_argument("cannot read key-frame image '" + path + "'");
    if (!images.empty() && img.size() != images.front().size())
      throw std::invalid_argument("key-frame '" + path + "' has another size than the first one");
    if (pparams_.feedforward)
    {
      try
      {
        stamps.push_back(k["stamp"].as<double>());
      }
      catch (const std::exception&)
      {
        throw std::invalid_argument(which + " has no numeric 'stamp' (needed by ~keyframe_feedforward)");
      }
    }
    images.push_back(img);
  }
  try
  {
    hbvs::checkKeyframeStamps(stamps);
  }
  catch (const std::invalid_argument& e)
  {
    throw std::invalid_argument("'" + index + "': " + e.what());
  }
  keyframes_ = std::move(images);
  keyframe_stamps_ = std::move(stamps);
  follower_.reset();  // built on the next image, with the camera's intrinsics and mount
  desired_ = keyframes_.front();
  ROS_INFO("hbvs_servo: path mode, %zu key-frames from %s", keyframes_.size(), index.c_str());
}

bool ServoNode::pathStep(const cv::Mat& img, const std_msgs::Header& header, geometry_msgs::Twist& cmd)
{
  try
  {
    if (!follower_)
    {
      const cv::Mat& k0 = keyframes_.front();
      if (k0.cols != intrinsics_.width || k0.rows != intrinsics_.height)
        throw std::invalid_argument("key-frame set unusable: key-frame 0 is " + std::to_string(k0.cols) + "x" +
                                    std::to_string(k0.rows) + " but the camera's images are " +
                                    std::to_string(intrinsics_.width) + "x" + std::to_string(intrinsics_.height) +
                                    ": record the key-frames with this camera and resolution");
      hbvs::Pose T_base_cam;
      std::string why;
      if (!lookupPose(base_frame_, header.frame_id, T_base_cam, why))
        throw std::invalid_argument(why);
      auto f = std::make_unique<hbvs::PathFollower>(fparams_, intrinsics_, cparams_, pparams_, T_base_cam);
      f->setKeyframes(keyframes_, keyframe_stamps_);  // throws when they do not fit the camera
      follower_ = std::move(f);
    }
    const hbvs::PathCommand c = follower_->step(img);
    result_ = follower_->result();
    desired_ = follower_->currentKeyframe();
    if (c.finished)
    {
      state_ = CONVERGED;
      ROS_INFO("hbvs_servo: reached the last key-frame (%d of %d)", c.keyframe + 1, follower_->size());
      return false;
    }
    cmd = geometry_msgs::Twist();
    cmd.linear.x = c.linear;
    cmd.angular.z = c.angular;
  }
  catch (const std::exception& e)
  {
    fault(e.what(), header);
    return false;
  }
  return true;
}

void ServoNode::onReconfigure(hbvs::ServoConfig& cfg, uint32_t)
{
  cparams_.lambda = cfg.gain;
  cparams_.mu = cfg.mu;
  if (follower_)
    follower_->setControl(cparams_);
  if (cfg.depth != fparams_.depth)
  {
    fparams_.depth = cfg.depth;
    feature_dirty_ = true;
    try
    {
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
  hbvs::CameraIntrinsics c;
  c.fx = msg->K[0];
  c.fy = msg->K[4];
  c.cx = msg->K[2];
  c.cy = msg->K[5];
  c.width = static_cast<int>(msg->width);
  c.height = static_cast<int>(msg->height);
  bool finite = true;
  for (double k : msg->K)
    finite = finite && std::isfinite(k);
  if (!finite)
  {
    info_error_ = "camera_info K contains NaN or Inf: fix the camera driver's calibration";
    return;
  }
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
    feature_dirty_ = true;
    follower_.reset();  // path mode: rebuilt for the new camera on the next image (from key-frame 0)
  }
  have_info_ = true;
}

void ServoNode::rebuildFeature()
{
  feature_ = hbvs::Feature::create(fparams_, intrinsics_);
  feature_dirty_ = false;
  if (!desired_.empty())
    feature_->setDesired(desired_);  // throws on a size mismatch: the caller reports it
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
  settled_ = 0;
  recent_v_.clear();
  iteration_ = 0;
  if (state_ == CONVERGED)
    state_ = SERVOING;
}

void ServoNode::loadDesiredFile(const std::string& path)
{
  cv::Mat img = cv::imread(path, colour_input_ ? cv::IMREAD_COLOR : cv::IMREAD_GRAYSCALE);
  if (img.empty())
    throw std::invalid_argument("cannot read desired image '" + path + "'");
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
    res.success = true;
    res.message = "the next camera frame becomes the desired image";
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
      res.success = cv::imwrite(req.path, desired_);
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

bool ServoNode::onLoadKeyframes(hbvs::SavePath::Request& req, hbvs::SavePath::Response& res)
{
  if (!pioneer_)
  {
    res.success = false;
    res.message = "path mode drives a unicycle: start hbvs_servo with ~robot pioneer";
    return true;
  }
  path_mode_ = true;
  try
  {
    loadKeyframes(req.path);
    path_error_.clear();
    if (state_ == CONVERGED || state_ == FAULT)
      state_ = IDLE;
    res.success = true;
    res.message = "loaded " + std::to_string(keyframes_.size()) + " key-frames";
  }
  catch (const std::exception& e)
  {
    path_error_ = std::string("key-frame set unusable: ") + e.what();
    res.success = false;
    res.message = path_error_;
  }
  return true;
}

bool ServoNode::onStart(std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res)
{
  servo_requested_ = req.data;
  settled_ = 0;
  recent_v_.clear();
  if (req.data && path_mode_ && state_ == CONVERGED)
  {
    // A finished path starts over from its first key-frame.
    if (follower_)
      follower_->reset();
  }
  iteration_ = 0;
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

void ServoNode::publishZero()
{
  last_cmd_ = geometry_msgs::Twist();
  last_v_.setZero();
  cmd_pub_.publish(last_cmd_);
}

void ServoNode::fault(const std::string& why, const std_msgs::Header& header)
{
  ROS_ERROR_THROTTLE(2.0, "hbvs_servo: %s", why.c_str());
  state_ = FAULT;
  settled_ = 0;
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
    const geometry_msgs::TransformStamped t = tf_buffer_.lookupTransform(target, source, ros::Time(0));
    geometry_msgs::Pose p;
    p.position.x = t.transform.translation.x;
    p.position.y = t.transform.translation.y;
    p.position.z = t.transform.translation.z;
    p.orientation = t.transform.rotation;
    T_target_source = fromMsg(p);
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
  const std::string target = pioneer_ ? base_frame_ : output_frame_;
  if (target.empty() || target == camera_frame)
  {
    cmd = toMsg(v);
    return true;
  }
  hbvs::Pose T;
  if (!lookupPose(target, camera_frame, T, why))
    return false;
  const hbvs::Twist vb = hbvs::transformTwist(T, v);
  if (pioneer_)
  {
    // Only the rotation is servoed (paper, V-C): the yaw rate of base_link, the forward speed fixed.
    cmd = geometry_msgs::Twist();
    cmd.linear.x = forward_speed_;
    cmd.angular.z = vb[5];
  }
  else
    cmd = toMsg(vb);
  return true;
}

void ServoNode::onImage(const sensor_msgs::ImageConstPtr& msg)
{
  const auto t0 = std::chrono::steady_clock::now();
  last_image_ = ros::Time::now();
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
      setDesired(img);
      take_next_frame_ = false;
      ROS_INFO("hbvs_servo: desired image taken from the camera (frame %s, stamp %.3f)", msg->header.frame_id.c_str(),
               msg->header.stamp.toSec());
    }
    if (!path_mode_ && (feature_dirty_ || !feature_))
      rebuildFeature();  // path mode has its own features, in follower_
  }
  catch (const std::exception& e)
  {
    return fault(e.what(), msg->header);
  }
  if (desired_.empty() || !servo_requested_)
  {
    state_ = IDLE;
    publishZero();
    return publishStatus(msg->header, desired_.empty() ? "no desired image: call ~set_desired_image" : "stopped");
  }
  if (state_ == CONVERGED)
  {
    publishZero();
    return publishStatus(msg->header, "");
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
  }
  else
  {
    try
    {
      feature_->compute(img, result_);
      bool solved = false;
      v = hbvs::computeVelocity(result_.H, result_.g, cparams_, &solved);
      if (!solved || !v.allFinite())
        throw std::invalid_argument("the control law has no solution for this image (no texture in view?)");
    }
    catch (const std::exception& e)
    {
      return fault(e.what(), msg->header);
    }
    std::string why;
    if (!toRobotCommand(v, msg->header.frame_id, cmd, why))
      return fault(why, msg->header);
  }
  ++iteration_;
  state_ = SERVOING;
  if (!pioneer_)  // path mode is pioneer-only: it ends at its last key-frame instead
  {
    // Converged: cost small and the mean velocity of the last converged_frames_ frames small
    // (the mean, because image noise makes single-frame velocities jitter around zero).
    if (static_cast<int>(recent_v_.size()) != converged_frames_)
      recent_v_.assign(converged_frames_, hbvs::Twist::Constant(1e9));
    recent_v_[iteration_ % converged_frames_] = v;
    hbvs::Twist mean = hbvs::Twist::Zero();
    for (const auto& r : recent_v_)
      mean += r / converged_frames_;
    const bool small = result_.cost <= converged_cost_ && mean.head<3>().norm() <= converged_linear_ &&
                       mean.tail<3>().norm() <= converged_angular_;
    settled_ = small ? settled_ + 1 : 0;
    if (settled_ >= 1 && iteration_ >= static_cast<uint32_t>(converged_frames_))
    {
      state_ = CONVERGED;
      ROS_INFO("hbvs_servo: converged after %u iterations (cost %.3g)", iteration_, result_.cost);
      publishZero();
      last_time_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      return publishStatus(msg->header, "");
    }
  }
  last_v_ = v;
  last_cmd_ = cmd;
  cmd_pub_.publish(cmd);
  last_time_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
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
  // I - I*, mapped to mono8 as 128 + (I - I*) / 2
  cv::addWeighted(a, 0.5, b, -0.5, 128.0, d, CV_8U);
  error_pub_.publish(cv_bridge::CvImage(header, enc::MONO8, d).toImageMsg());
}

void ServoNode::publishStatus(const std_msgs::Header& header, const std::string& message)
{
  static const char* names[] = {"idle", "servoing", "converged", "fault"};
  hbvs::ServoStatus s;
  s.header = header;
  s.state = state_;
  s.state_name = names[state_];
  s.feature = fparams_.type;
  s.message = message;
  s.cost = result_.cost;
  s.cell_errors.assign(result_.error.data(), result_.error.data() + result_.error.size());
  s.valid_cells = result_.valid_cells;
  s.iteration = iteration_;
  s.computation_time = last_time_;
  s.camera_velocity = toMsg(last_v_);
  s.command = last_cmd_;
  s.converged = state_ == CONVERGED;
  s.keyframe_index = path_mode_ ? (follower_ ? follower_->keyframe() : 0) : -1;
  s.keyframe_count = static_cast<int>(keyframes_.size());
  status_pub_.publish(s);
}

void ServoNode::onWatchdog(const ros::TimerEvent&)
{
  if (!servo_requested_ || state_ == CONVERGED)
    return;
  const ros::Time now = ros::Time::now();
  if (last_image_.isZero())
    last_image_ = now;  // start counting from the first tick
  const double age = (now - last_image_).toSec();
  if (age > image_timeout_)
  {
    std_msgs::Header h;
    h.stamp = now;
    const std::string no_image =
        "no image on " + image_sub_.getTopic() + " for " + std::to_string(age) + " s: commanding zero velocity";
    fault(path_error_.empty() ? no_image : path_error_ + "; " + no_image, h);
  }
}
}  // namespace hbvs_ros
