// Camera kinematics of the simulator: a free-flying camera (6-DoF gantry) and a unicycle (Pioneer). No ROS.
#pragma once

#include "hbvs/types.h"

namespace hbvs
{
/// A free-flying camera (6-DoF gantry end effector): the commanded camera twist (optical
/// frame, m/s and rad/s) is integrated with the exact SE(3) exponential.
class GantryCamera
{
public:
  explicit GantryCamera(const Pose& T_world_cam = Pose::Identity()) : pose_(T_world_cam) {}
  /// Applies `twist` for dt [s] (> 0), after saturation to the limits (0 = none).
  void step(const Twist& twist, double dt);
  const Pose& pose() const { return pose_; }
  void setPose(const Pose& T_world_cam) { pose_ = T_world_cam; }
  double max_linear = 0.0;   ///< [m/s]
  double max_angular = 0.0;  ///< [rad/s]

private:
  Pose pose_;
};

/// A unicycle robot (Pioneer) on the world's ground plane z = 0, base_link x forward, z up, with a
/// camera fixed by T_base_cam (optical frame).
class UnicycleRobot
{
public:
  UnicycleRobot(double x, double y, double yaw, const Pose& T_base_cam) : x_(x), y_(y), yaw_(yaw), T_base_cam_(T_base_cam) {}
  /// Exact arc integration of forward speed v [m/s] and yaw rate w [rad/s] over dt [s].
  void step(double v, double w, double dt);
  Pose basePose() const;    ///< T_world_base
  Pose cameraPose() const;  ///< T_world_cam = T_world_base T_base_cam
  const Pose& baseToCamera() const { return T_base_cam_; }
  void set(double x, double y, double yaw)
  {
    x_ = x;
    y_ = y;
    yaw_ = yaw;
  }
  double x() const { return x_; }
  double y() const { return y_; }
  double yaw() const { return yaw_; }
  double max_linear = 0.0;   ///< [m/s], 0 = none
  double max_angular = 0.0;  ///< [rad/s], 0 = none

private:
  double x_, y_, yaw_;
  Pose T_base_cam_;
};

/// What a real robot does with a command that the lockstep loop does not: it takes effect
/// `latency_frames` frames after the image it answers (exposure, transfer, driver, controller), and
/// the velocity follows it as a first-order lag of `time_constant` [s]. (0, 0): the command is the
/// velocity over the next frame. Velocities in any one frame (camera twist, or base [v 0 0 0 0 w]).
class VelocityResponse
{
public:
  /// latency_frames in [0, 30], time_constant in [0, 10] s; throws std::invalid_argument otherwise.
  VelocityResponse(int latency_frames = 0, double time_constant = 0.0);
  /// The velocity over the next dt [s] (> 0), given the command answering the latest image.
  Twist step(const Twist& command, double dt);
  /// At rest, nothing in flight.
  void reset();
  const Twist& velocity() const { return velocity_; }

private:
  int latency_ = 0;
  double tau_ = 0.0;
  Twist queue_[31];
  int head_ = 0;
  Twist velocity_ = Twist::Zero();
};

/// The usual forward-looking camera mount: optical z along base x, optical x along -base y,
/// optical y along -base z, at `height` [m] above the base origin and `forward` [m] ahead.
Pose forwardCameraMount(double forward, double height);
}  // namespace hbvs
