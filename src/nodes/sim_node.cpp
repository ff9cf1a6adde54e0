#include "sim_node.h"

#include <limits>
#include "ros_utils.h"

#include <cv_bridge/cv_bridge.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <hbvs/SimPoseError.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/image_encodings.h>

#include <chrono>

namespace hbvs_ros
{
namespace
{
geometry_msgs::TransformStamped toTf(const hbvs::Pose& T, const ros::Time& stamp, const std::string& parent,
                                     const std::string& child)
{
  geometry_msgs::TransformStamped t = tf2::eigenToTransform(T);
  t.header.stamp = stamp;
  t.header.frame_id = parent;
  t.child_frame_id = child;
  return t;
}
}  // namespace

SimNode::SimNode(ros::NodeHandle& nh, ros::NodeHandle& pnh) : nh_(nh), pnh_(pnh), it_(nh)
{
  const std::string robot = required<std::string>(pnh, "robot");
  if (robot != "gantry" && robot != "pioneer")
    throw std::invalid_argument("parameter ~robot = '" + robot + "': valid are gantry, pioneer");
  pioneer_ = robot == "pioneer";
  const std::string scene = param<std::string>(pnh, "scene", "");
  const std::string data_dir = param<std::string>(pnh, "data_dir", "");
  if (scene.empty() || data_dir.empty())
    throw std::invalid_argument("parameters ~scene (a scene YAML file) and ~data_dir (its textures' folder) are required");
  scene_ = hbvs::loadScene(scene, data_dir);

  const int width = required<int>(pnh, "width"), height = required<int>(pnh, "height");
  const double hfov = required<double>(pnh, "hfov_deg");
  requireRange("width", width, 16, 8192);
  requireRange("height", height, 16, 8192);
  requireRange("hfov_deg", hfov, 1.0, 170.0);
  cam_ = hbvs::CameraIntrinsics::fromFov(width, height, hfov);
  rate_ = required<double>(pnh, "rate");
  requireRange("rate", rate_, 0.1, 1000.0);
  lockstep_ = required<bool>(pnh, "lockstep");
  lockstep_timeout_ = required<double>(pnh, "lockstep_timeout");
  requireRange("lockstep_timeout", lockstep_timeout_, 0.001, 60.0);
  cmd_timeout_ = required<double>(pnh, "cmd_timeout");
  requireRange("cmd_timeout", cmd_timeout_, 0.0, 60.0);
  response_ = hbvs::VelocityResponse(required<int>(pnh, "latency_frames"), required<double>(pnh, "velocity_time_constant"));
  const std::string enc = required<std::string>(pnh, "encoding");
  if (enc != "bgr8" && enc != "mono8")
    throw std::invalid_argument("parameter ~encoding = '" + enc + "': valid are bgr8, mono8");
  colour_ = enc == "bgr8";
  world_frame_ = required<std::string>(pnh, "world_frame");
  base_frame_ = required<std::string>(pnh, "base_frame");
  camera_frame_ = required<std::string>(pnh, "camera_frame");
  if (world_frame_ == base_frame_ || base_frame_ == camera_frame_ || world_frame_ == camera_frame_)
    throw std::invalid_argument("~world_frame, ~base_frame and ~camera_frame must be distinct");

  const double max_lin = required<double>(pnh, "max_linear"), max_ang = required<double>(pnh, "max_angular");
  requireRange("max_linear", max_lin, 0.0, 100.0);
  requireRange("max_angular", max_ang, 0.0, 100.0);

  effects_.illumination = required<double>(pnh, "illumination");
  requireRange("illumination", effects_.illumination, 0.0, 10.0);
  illum_ramp_ = required<double>(pnh, "illumination_ramp");
  requireRange("illumination_ramp", illum_ramp_, -10.0, 10.0);
  effects_.noise_sigma = required<double>(pnh, "noise_sigma");
  requireRange("noise_sigma", effects_.noise_sigma, 0.0, 100.0);
  depth_effects_.noise = required<double>(pnh, "depth_noise");
  depth_effects_.holes = required<double>(pnh, "depth_holes");
  try
  {
    depth_effects_.validate();
  }
  catch (const std::invalid_argument& e)
  {
    throw std::invalid_argument(std::string("parameter ~") + e.what());
  }
  effects_.occluder = required<bool>(pnh, "occluder");
  effects_.occluder_speed = required<double>(pnh, "occluder_speed");
  requireRange("occluder_speed", effects_.occluder_speed, -10.0, 10.0);
  rng_.seed(static_cast<unsigned>(required<int>(pnh, "seed")));

  if (pioneer_)
  {
    const auto b = requiredVector(pnh, "initial_base", 3);
    const auto m = requiredVector(pnh, "camera_mount", 2);
    initial_x_ = b[0];
    initial_y_ = b[1];
    initial_yaw_ = b[2] * M_PI / 180.0;
    robot_ = std::make_unique<hbvs::UnicycleRobot>(initial_x_, initial_y_, initial_yaw_, hbvs::forwardCameraMount(m[0], m[1]));
    robot_->max_linear = max_lin;
    robot_->max_angular = max_ang;
    const auto r = paramVector(pnh, "reference_base", b);
    hbvs::UnicycleRobot ref(r[0], r[1], r[2] * M_PI / 180.0, robot_->baseToCamera());
    reference_ = ref.cameraPose();
    initial_pose_ = robot_->cameraPose();
  }
  else
  {
    const auto p = requiredVector(pnh, "initial_pose", 6);
    initial_pose_ = poseFromParam(p);
    gantry_ = std::make_unique<hbvs::GantryCamera>(initial_pose_);
    gantry_->max_linear = max_lin;
    gantry_->max_angular = max_ang;
    reference_ = poseFromParam(paramVector(pnh, "reference_pose", p));
  }

  cam_pub_ = it_.advertiseCamera("image_raw", 2);
  depth_pub_ = it_.advertiseCamera("depth/image_raw", 2);
  pose_pub_ = pnh_.advertise<geometry_msgs::PoseStamped>("camera_pose", 10);
  error_pub_ = pnh_.advertise<hbvs::SimPoseError>("pose_error", 10);
  if (lockstep_)
    clock_pub_ = nh_.advertise<rosgraph_msgs::Clock>("/clock", 10);
  cmd_sub_ = nh_.subscribe("cmd_vel", 10, &SimNode::onCmd, this);
  set_pose_srv_ = pnh_.advertiseService("set_pose", &SimNode::onSetPose, this);
  set_illum_srv_ = pnh_.advertiseService("set_illumination", &SimNode::onSetIllumination, this);
  reset_srv_ = pnh_.advertiseService("reset", &SimNode::onReset, this);
  ROS_INFO("hbvs_sim: %s, %zu plane(s), %dx%d at %.1f Hz, %s", robot.c_str(), scene_.planes.size(), width, height, rate_,
           lockstep_ ? "lockstep (publishes /clock)" : "real time");
}

hbvs::Pose SimNode::cameraPose() const
{
  return pioneer_ ? robot_->cameraPose() : gantry_->pose();
}

void SimNode::onCmd(const geometry_msgs::Twist::ConstPtr& msg)
{
  hbvs::Twist v;
  tf2::fromMsg(*msg, v);
  std::lock_guard<std::mutex> lock(mutex_);
  if (!v.allFinite())
  {
    ROS_ERROR_THROTTLE(1.0, "hbvs_sim: ignoring a non-finite cmd_vel (treated as zero)");
    cmd_.setZero();
  }
  else
    cmd_ = v;
  cmd_wall_stamp_ = ros::WallTime::now();
  ++cmd_count_;
  cmd_cv_.notify_all();
}

void SimNode::step(double dt)
{
  hbvs::Twist v;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const bool fresh = lockstep_ || (ros::WallTime::now() - cmd_wall_stamp_).toSec() <= cmd_timeout_;
    v = fresh ? cmd_ : hbvs::Twist::Zero();
    if (lockstep_)
      cmd_.setZero();  // each command is the reply to one frame
    v = response_.step(v, dt);  // the robot's latency and lag (0, 0: the command itself)
    if (pioneer_)
      robot_->step(v[0], v[5], dt);  // base_link: linear.x forward, angular.z yaw rate
    else
      gantry_->step(v, dt);  // camera optical frame twist
  }
  sim_time_ += dt;
  if (illum_ramp_ != 0.0)
    effects_.illumination = std::max(0.0, effects_.illumination + illum_ramp_ * dt);
}

void SimNode::publishFrame(const ros::Time& stamp)
{
  hbvs::Pose Tc, Tb;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    Tc = cameraPose();
    Tb = pioneer_ ? robot_->basePose() : hbvs::Pose::Identity();
  }
  cv::Mat img;
  renderer_.render(scene_, cam_, Tc, colour_ ? CV_8UC3 : CV_8UC1, img, effects_, sim_time_, rng_);
  std_msgs::Header h;
  h.stamp = stamp;
  h.frame_id = camera_frame_;
  h.seq = frame_++;
  sensor_msgs::ImagePtr msg =
      cv_bridge::CvImage(h, colour_ ? sensor_msgs::image_encodings::BGR8 : sensor_msgs::image_encodings::MONO8, img)
          .toImageMsg();
  sensor_msgs::CameraInfoPtr info(new sensor_msgs::CameraInfo);
  info->header = h;
  info->width = cam_.width;
  info->height = cam_.height;
  info->distortion_model = "plumb_bob";
  info->D.assign(5, 0.0);
  info->K = {cam_.fx, 0, cam_.cx, 0, cam_.fy, cam_.cy, 0, 0, 1};
  info->R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  info->P = {cam_.fx, 0, cam_.cx, 0, 0, cam_.fy, cam_.cy, 0, 0, 0, 1, 0};
  // tf first, so that a servo receiving the image can already look the frames up.
  tf_.sendTransform({toTf(Tb, stamp, world_frame_, base_frame_), toTf(Tb.inverse() * Tc, stamp, base_frame_, camera_frame_)});
  geometry_msgs::PoseStamped ps;
  ps.header.stamp = stamp;
  ps.header.frame_id = world_frame_;
  ps.pose = tf2::toMsg(Tc);
  pose_pub_.publish(ps);
  hbvs::SimPoseError pe;
  pe.header = ps.header;
  const hbvs::PoseError e = hbvs::poseError(reference_, Tc);
  pe.translation = e.translation;
  pe.rotation = e.rotation;
  pe.delta = tf2::toMsg(reference_.inverse() * Tc);
  error_pub_.publish(pe);
  if (depth_pub_.getNumSubscribers() > 0)
  {
    // the renderer's depth of the same frame, registered to the colour camera (an RGB-D camera's
    // depth_registered): metres, NaN where no plane is seen (REP 118's "no return")
    cv::Mat depth;
    hbvs::depthReading(renderer_.depth(), depth_effects_, rng_, depth);  // with ~depth_noise and ~depth_holes
    sensor_msgs::CameraInfoPtr dinfo(new sensor_msgs::CameraInfo(*info));
    depth_pub_.publish(cv_bridge::CvImage(h, sensor_msgs::image_encodings::TYPE_32FC1, depth).toImageMsg(), dinfo);
  }
  cam_pub_.publish(msg, info);  // after its depth: a servo that takes both finds the depth there
}

bool SimNode::onSetPose(hbvs::SetPose::Request& req, hbvs::SetPose::Response& res)
{
  try
  {
    const hbvs::Pose T = poseFromMsg(req.pose);
    std::lock_guard<std::mutex> lock(mutex_);
    if (pioneer_)
    {
      const double yaw = std::atan2(T.linear()(1, 0), T.linear()(0, 0));
      robot_->set(T.translation().x(), T.translation().y(), yaw);
    }
    else
      gantry_->setPose(T);
    if (req.set_reference)
      reference_ = cameraPose();
    res.success = true;
  }
  catch (const std::exception& e)
  {
    res.success = false;
    res.message = e.what();
  }
  return true;
}

bool SimNode::onSetIllumination(hbvs::SetIllumination::Request& req, hbvs::SetIllumination::Response& res)
{
  if (!(std::isfinite(req.scale) && req.scale >= 0.0 && req.scale <= 10.0) || !std::isfinite(req.ramp_per_second))
  {
    res.success = false;
    res.message = "scale must be in [0, 10] and ramp_per_second finite";
    return true;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  effects_.illumination = req.scale;
  illum_ramp_ = req.ramp_per_second;
  if (req.occluder >= 0)
    effects_.occluder = req.occluder > 0;
  res.success = true;
  return true;
}

bool SimNode::onReset(std_srvs::Empty::Request&, std_srvs::Empty::Response&)
{
  std::lock_guard<std::mutex> lock(mutex_);
  if (pioneer_)
    robot_->set(initial_x_, initial_y_, initial_yaw_);
  else
    gantry_->setPose(initial_pose_);
  cmd_.setZero();
  response_.reset();
  return true;
}

void SimNode::stop()
{
  stop_ = true;
  std::lock_guard<std::mutex> lock(mutex_);
  cmd_cv_.notify_all();
}

void SimNode::run()
{
  const double dt = 1.0 / rate_;
  if (lockstep_)
  {
    sim_time_ = 1.0;  // ros::Time(0) would mean "no time yet" to the other nodes
    while (ros::ok() && !stop_)
    {
      const ros::Time stamp(sim_time_);
      rosgraph_msgs::Clock c;
      c.clock = stamp;
      clock_pub_.publish(c);
      uint64_t before;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        before = cmd_count_;
      }
      publishFrame(stamp);
      {
        // Wait (wall clock) for the reply to this frame; none within the timeout: zero twist.
        std::unique_lock<std::mutex> lock(mutex_);
        const bool got = cmd_cv_.wait_for(lock, std::chrono::duration<double>(lockstep_timeout_),
                                          [&] { return cmd_count_ > before || !ros::ok() || stop_; });
        if (!got)
          cmd_.setZero();
      }
      step(dt);
    }
  }
  else
  {
    ros::WallRate rate(rate_);
    while (ros::ok() && !stop_)
    {
      publishFrame(ros::Time::now());
      rate.sleep();
      step(dt);
    }
  }
}
}  // namespace hbvs_ros
