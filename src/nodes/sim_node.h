// hbvs_sim: closes the servo loop without a robot by warping textured planes (core renderer).
#pragma once

#include "hbvs/sim/kinematics.h"
#include "hbvs/sim/renderer.h"
#include "hbvs/se3.h"

#include <geometry_msgs/Twist.h>
#include <hbvs/SetIllumination.h>
#include <hbvs/SetPose.h>
#include <image_transport/image_transport.h>
#include <ros/ros.h>
#include <std_srvs/Empty.h>
#include <tf2_ros/transform_broadcaster.h>

#include <atomic>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <random>

namespace hbvs_ros
{
class SimNode
{
public:
  /// Reads and validates the parameters; throws std::invalid_argument naming the bad one.
  SimNode(ros::NodeHandle& nh, ros::NodeHandle& pnh);
  /// Runs until shutdown or stop() (lockstep or real-time loop). The callbacks (commands, services)
  /// are served by whoever spins the node handles' queue (hbvs_sim: an AsyncSpinner; the nodelet: the
  /// manager); they may run concurrently with the loop and each other.
  void run();
  /// Makes run() return (from another thread).
  void stop();

private:
  void step(double dt);
  void publishFrame(const ros::Time& stamp);
  void onCmd(const geometry_msgs::Twist::ConstPtr& msg);
  bool onSetPose(hbvs::SetPose::Request& req, hbvs::SetPose::Response& res);
  bool onSetIllumination(hbvs::SetIllumination::Request& req, hbvs::SetIllumination::Response& res);
  bool onReset(std_srvs::Empty::Request&, std_srvs::Empty::Response&);
  hbvs::Pose cameraPose() const;

  ros::NodeHandle nh_, pnh_;
  image_transport::ImageTransport it_;
  image_transport::CameraPublisher cam_pub_;
  image_transport::CameraPublisher depth_pub_;  // depth/image_raw: 32FC1 [m], registered, NaN off the scene (REP 118)
  ros::Publisher clock_pub_, pose_pub_, error_pub_;
  ros::Subscriber cmd_sub_;
  ros::ServiceServer set_pose_srv_, set_illum_srv_, reset_srv_;
  tf2_ros::TransformBroadcaster tf_;

  hbvs::Scene scene_;
  hbvs::CameraIntrinsics cam_;
  hbvs::Renderer renderer_;
  hbvs::ImageEffects effects_;
  hbvs::DepthEffects depth_effects_;  // depth/image_raw's noise and holes
  std::mt19937 rng_;
  bool pioneer_ = false;
  bool lockstep_ = true;
  bool colour_ = true;
  double rate_ = 30.0, cmd_timeout_ = 0.5, lockstep_timeout_ = 1.0, illum_ramp_ = 0.0;
  std::string world_frame_, base_frame_, camera_frame_;

  std::unique_ptr<hbvs::GantryCamera> gantry_;
  std::unique_ptr<hbvs::UnicycleRobot> robot_;
  hbvs::VelocityResponse response_;  // ~latency_frames, ~velocity_time_constant
  hbvs::Pose initial_pose_, reference_;
  double initial_x_ = 0, initial_y_ = 0, initial_yaw_ = 0;

  mutable std::mutex mutex_;
  std::condition_variable cmd_cv_;
  hbvs::Twist cmd_ = hbvs::Twist::Zero();
  ros::WallTime cmd_wall_stamp_;
  uint64_t cmd_count_ = 0;
  double sim_time_ = 0.0;
  uint32_t frame_ = 0;
  std::atomic<bool> stop_{false};
};
}  // namespace hbvs_ros
