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
ServoNode::ServoNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
  : nh_(nh), pnh_(pnh), it_(nh), tf_listener_(tf_buffer_), params_(readServoParams(pnh))
{
  colour_input_ = hbvs::needsColour(fparams_.type);
  depth_input_ = fparams_.interaction_depth != "constant";
  depth_every_frame_ = fparams_.interaction_depth == "current";
  shaper_ = hbvs::CommandShaper(params_.limits, shaperGain());
  servo_requested_ = params_.autostart;
  if (params_.keyframes.empty())
    mode_ = std::make_unique<PositioningMode>(*this);
  else
    mode_ = std::make_unique<PathMode>(*this);
  if (!params_.desired_image.empty())
    loadDesiredFile(params_.desired_image);  // throws: a goal that cannot be read must not start silently
  if (!params_.keyframes.empty())
  {
    auto& path = static_cast<PathMode&>(*mode_);
    try
    {
      path.load(params_.keyframes);
    }
    catch (const std::exception& e)
    {
      // The node stays up, in fault, commanding zero: the operator can see why on ~status.
      path.fail(std::string("key-frame set unusable: ") + e.what());
      ROS_ERROR("hbvs_servo: %s", path.error().c_str());
    }
  }

  cmd_pub_ = nh_.advertise<geometry_msgs::Twist>("cmd_vel", 10);
  status_pub_ = pnh_.advertise<hbvs::ServoStatus>("status", 10);
  error_pub_ = image_transport::ImageTransport(pnh_).advertise("error_image", 1);
  image_sub_ = it_.subscribe("image_raw", 1, &ServoNode::onImage, this);
  info_sub_ = nh_.subscribe("camera_info", 1, &ServoNode::onCameraInfo, this);
  if (depth_input_)
  {
    depth_sub_ = it_.subscribe("depth/image_raw", 2, &ServoNode::onDepth, this);
    depth_info_sub_ = nh_.subscribe("depth/camera_info", 1, &ServoNode::onDepthInfo, this);
  }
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
  ROS_INFO("hbvs_servo: feature %s (%d bins, %dx%d cells, blur %.3g px), robot %s, gain %.3g, mu %.3g, Z %.3g m%s%s%s",
           fparams_.type.c_str(), fparams_.effectiveBins(), fparams_.grid_cols, fparams_.grid_rows,
           fparams_.effectiveBlur(), params_.pioneer ? "pioneer" : "gantry", cparams_.lambda, cparams_.mu, fparams_.depth,
           depth_input_ ? (", per-pixel depth (" + fparams_.interaction_depth + ") from ").c_str() : "",
           depth_input_ ? depth_sub_.getTopic().c_str() : "", params_.autostart ? ", autostart" : "");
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
  shaper_.setGain(shaperGain());
  mode_->setControl(cparams_);
  if (cfg.depth != fparams_.depth)
  {
    fparams_.depth = cfg.depth;
    try
    {
      mode_->setFeature(fparams_);  // the run goes on where it is
    }
    catch (const std::exception& e)
    {
      ROS_ERROR("hbvs_servo: depth %.3g refused: %s", cfg.depth, e.what());
    }
  }
}

void ServoNode::restart()
{
  mode_->restart();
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
  tf2::fromMsg(cmd, u);
  cmd = tf2::toMsg(shaper_.apply(u, frame_dt_));
}

void ServoNode::fault(const std::string& why, const std_msgs::Header& header)
{
  ROS_ERROR_THROTTLE(2.0, "hbvs_servo: %s", why.c_str());
  state_ = FAULT;
  mode_->restart();  // good input again: the run starts over from wherever the camera is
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
  if (!mode_->error().empty())
    return fault(mode_->error(), msg->header);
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
    if (depth_every_frame_ || (depth_input_ && take_next_frame_))
      takeDepth(msg->header, img.size());  // current: every frame's; desired: the goal's
    if (take_next_frame_)
    {
      // the mean of desired_frames frames: the desired image's noise moves the goal itself
      const int k = desired_count_++;
      hbvs::meanOfFrames(img, k, desired_sum_, desired_mean_, params_.desired_frames);
    }
    if (take_next_frame_ && desired_count_ >= params_.desired_frames)
    {
      desired_count_ = 0;
      setDesired(desired_mean_.clone(), depth_);  // the depth of the last of the still camera's frames
      take_next_frame_ = false;
      ROS_INFO("hbvs_servo: desired image taken from the camera (the mean of %d frames; frame %s, stamp %.3f)",
               params_.desired_frames, msg->header.frame_id.c_str(), msg->header.stamp.toSec());
    }
    mode_->prepare();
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
  if (state_ == STALLED || state_ == LEFT_GOAL || (mode_->followsPath() && state_ == CONVERGED))
  {
    publishZero();  // final until ~start or a new goal (a converged or at_goal verdict is judged every frame)
    return publishStatus(msg->header, state_message_);
  }
  hbvs::Twist v = hbvs::Twist::Zero();  // camera twist (path mode commands the base directly)
  geometry_msgs::Twist cmd;
  if (!mode_->step(img, msg->header, v, cmd))
    return;
  shapeCommand(cmd);
  last_v_ = v;
  last_cmd_ = cmd;
  cmd_pub_.publish(cmd);
  last_time_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  latencies_[latency_count_++ % latencies_.size()] = last_time_;
  publishStatus(msg->header, state_ == SERVOING ? std::string() : state_message_);
  if (error_pub_.getNumSubscribers() > 0)
    publishErrorImage(msg->header, img);
}

}  // namespace hbvs_ros
