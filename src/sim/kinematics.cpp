// Camera kinematics of the simulator: the 6-DoF gantry and the unicycle (Pioneer).
#include "hbvs/sim/kinematics.h"
#include "hbvs/control_law.h"
#include "hbvs/se3.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace hbvs
{
void GantryCamera::step(const Twist& twist, double dt)
{
  if (!(dt > 0.0) || !twist.allFinite())
    throw std::invalid_argument("GantryCamera::step: dt must be > 0 and the twist finite");
  pose_ = pose_ * se3Exp(saturate(twist, max_linear, max_angular), dt);
}

VelocityResponse::VelocityResponse(int latency_frames, double time_constant)
  : latency_(latency_frames), tau_(time_constant)
{
  if (latency_frames < 0 || latency_frames > 30)
    throw std::invalid_argument("latency_frames must be in [0, 30] (frames), got " + std::to_string(latency_frames));
  if (!(time_constant >= 0.0 && time_constant <= 10.0))
    throw std::invalid_argument("velocity_time_constant must be in [0, 10] s, got " + std::to_string(time_constant));
  reset();
}

void VelocityResponse::reset()
{
  for (Twist& q : queue_)
    q.setZero();
  head_ = 0;
  velocity_.setZero();
}

Twist VelocityResponse::step(const Twist& command, double dt)
{
  if (!(dt > 0.0) || !command.allFinite())
    throw std::invalid_argument("VelocityResponse::step: dt must be > 0 and the command finite");
  // a ring of latency_ + 1 commands: the one written latency_ frames ago comes out now
  const int n = latency_ + 1;
  queue_[head_] = command;
  head_ = (head_ + 1) % n;
  const Twist& due = queue_[head_ % n];
  const Twist& target = latency_ == 0 ? command : due;
  if (tau_ > 0.0)
    velocity_ += (1.0 - std::exp(-dt / tau_)) * (target - velocity_);
  else
    velocity_ = target;
  return velocity_;
}

void UnicycleRobot::step(double v, double w, double dt)
{
  if (!(dt > 0.0) || !std::isfinite(v) || !std::isfinite(w))
    throw std::invalid_argument("UnicycleRobot::step: dt must be > 0 and the command finite");
  if (max_linear > 0.0)
    v = std::min(std::max(v, -max_linear), max_linear);
  if (max_angular > 0.0)
    w = std::min(std::max(w, -max_angular), max_angular);
  const double dth = w * dt;
  if (std::fabs(dth) < 1e-9)
  {
    x_ += v * dt * std::cos(yaw_ + 0.5 * dth);
    y_ += v * dt * std::sin(yaw_ + 0.5 * dth);
  }
  else
  {
    const double r = v / w;
    x_ += r * (std::sin(yaw_ + dth) - std::sin(yaw_));
    y_ += -r * (std::cos(yaw_ + dth) - std::cos(yaw_));
  }
  yaw_ = std::remainder(yaw_ + dth, 2.0 * M_PI);
}

Pose UnicycleRobot::basePose() const
{
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(yaw_, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x_, y_, 0.0);
  return T;
}

Pose UnicycleRobot::cameraPose() const
{
  return basePose() * T_base_cam_;
}

Pose forwardCameraMount(double forward, double height)
{
  Pose T = Pose::Identity();
  Eigen::Matrix3d R;
  // columns: optical x, y, z expressed in base_link
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  T.linear() = R;
  T.translation() = Eigen::Vector3d(forward, 0.0, height);
  return T;
}
}  // namespace hbvs
