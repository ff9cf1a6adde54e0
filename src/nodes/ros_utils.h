// Small helpers shared by the hbvs nodes (parameters, conversions). ROS side only.
#pragma once

#include "hbvs/check.h"
#include "hbvs/se3.h"
#include "hbvs/types.h"

#include <geometry_msgs/Pose.h>
#include <geometry_msgs/Twist.h>
#include <ros/ros.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace hbvs_ros
{
/// Reads a private parameter with a default; throws std::invalid_argument if present with the wrong type.
template <class T>
T param(const ros::NodeHandle& pnh, const std::string& name, const T& def)
{
  T value = def;
  if (pnh.hasParam(name) && !pnh.getParam(name, value))
    throw std::invalid_argument("parameter ~" + name + " has the wrong type");
  return value;
}

/// A list of doubles of the given length (throws naming the parameter otherwise).
inline std::vector<double> paramVector(const ros::NodeHandle& pnh, const std::string& name, const std::vector<double>& def)
{
  std::vector<double> v = param(pnh, name, def);
  if (v.size() != def.size())
    throw std::invalid_argument("parameter ~" + name + " needs " + std::to_string(def.size()) + " numbers, got " +
                                std::to_string(v.size()));
  for (double x : v)
    if (!std::isfinite(x))
      throw std::invalid_argument("parameter ~" + name + " contains a non-finite number");
  return v;
}

/// hbvs::requireRange for the private parameter ~name.
inline void requireRange(const std::string& name, double v, double lo, double hi)
{
  hbvs::requireRange(("parameter ~" + name).c_str(), v, lo, hi);
}

inline geometry_msgs::Pose toMsg(const hbvs::Pose& T)
{
  geometry_msgs::Pose p;
  p.position.x = T.translation().x();
  p.position.y = T.translation().y();
  p.position.z = T.translation().z();
  const Eigen::Quaterniond q(T.linear());
  p.orientation.x = q.x();
  p.orientation.y = q.y();
  p.orientation.z = q.z();
  p.orientation.w = q.w();
  return p;
}

/// Throws std::invalid_argument on a non-finite pose or a zero quaternion.
inline hbvs::Pose fromMsg(const geometry_msgs::Pose& p)
{
  Eigen::Quaterniond q(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z);
  const double n = q.norm();
  if (!std::isfinite(n) || !std::isfinite(p.position.x) || !std::isfinite(p.position.y) || !std::isfinite(p.position.z))
    throw std::invalid_argument("pose contains non-finite numbers");
  hbvs::Pose T = hbvs::Pose::Identity();
  if (n > 1e-9)
    T.linear() = q.normalized().toRotationMatrix();  // an all-zero quaternion reads as identity
  T.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return T;
}

inline geometry_msgs::Twist toMsg(const hbvs::Twist& v)
{
  geometry_msgs::Twist t;
  t.linear.x = v[0];
  t.linear.y = v[1];
  t.linear.z = v[2];
  t.angular.x = v[3];
  t.angular.y = v[4];
  t.angular.z = v[5];
  return t;
}

inline hbvs::Twist fromMsg(const geometry_msgs::Twist& t)
{
  hbvs::Twist v;
  v << t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z;
  return v;
}

/// [x, y, z, rx_deg, ry_deg, rz_deg] -> pose (R = Rx Ry Rz).
inline hbvs::Pose poseFromParam(const std::vector<double>& v)
{
  const double d = M_PI / 180.0;
  return hbvs::poseFromXyzRpy(v.at(0), v.at(1), v.at(2), v.at(3) * d, v.at(4) * d, v.at(5) * d);
}
}  // namespace hbvs_ros
