// Small helpers shared by the hbvs nodes (parameters, a validated pose conversion). ROS side only;
// twists and transforms convert with tf2_eigen (tf2::toMsg, tf2::fromMsg, tf2::eigenToTransform).
#pragma once

#include "hbvs/check.h"
#include "hbvs/se3.h"
#include "hbvs/types.h"

#include <geometry_msgs/Pose.h>
#include <geometry_msgs/Twist.h>
#include <tf2_eigen/tf2_eigen.h>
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

/// Reads a private parameter that must be set (config/*.yaml holds every one, with its unit and
/// range); throws std::invalid_argument naming it when it is missing or has the wrong type.
template <class T>
T required(const ros::NodeHandle& pnh, const std::string& name)
{
  T value{};
  if (!pnh.hasParam(name))
    throw std::invalid_argument("parameter ~" + name + " is missing: " + ros::this_node::getName() +
                                " takes every parameter from its config YAMLs (hbvs_servo: config/servo.yaml and config/tuning/*.yaml; "
                                "hbvs_sim: config/sim.yaml): "
                                "load it with <rosparam command=\"load\" file=\"$(find hbvs)/config/...\"/>");
  if (!pnh.getParam(name, value))
    throw std::invalid_argument("parameter ~" + name + " has the wrong type");
  return value;
}

/// A list of `n` finite doubles (throws naming the parameter otherwise).
inline std::vector<double> checkedVector(const std::string& name, const std::vector<double>& v, size_t n)
{
  if (v.size() != n)
    throw std::invalid_argument("parameter ~" + name + " needs " + std::to_string(n) + " numbers, got " +
                                std::to_string(v.size()));
  for (double x : v)
    if (!std::isfinite(x))
      throw std::invalid_argument("parameter ~" + name + " contains a non-finite number");
  return v;
}

/// An optional list of doubles of the length of `def` (a parameter the config YAML documents as
/// optional, e.g. the simulator's reference pose: the initial pose unless set).
inline std::vector<double> paramVector(const ros::NodeHandle& pnh, const std::string& name, const std::vector<double>& def)
{
  return checkedVector(name, param(pnh, name, def), def.size());
}

/// A list of `n` doubles that must be set (required<>, then checkedVector).
inline std::vector<double> requiredVector(const ros::NodeHandle& pnh, const std::string& name, size_t n)
{
  return checkedVector(name, required<std::vector<double>>(pnh, name), n);
}

/// hbvs::requireRange for the private parameter ~name.
inline void requireRange(const std::string& name, double v, double lo, double hi)
{
  hbvs::requireRange(("parameter ~" + name).c_str(), v, lo, hi);
}

/// geometry_msgs::Pose -> hbvs::Pose through tf2_eigen, refusing what a user can send by mistake:
/// throws std::invalid_argument on a non-finite pose; an all-zero quaternion reads as identity.
inline hbvs::Pose poseFromMsg(const geometry_msgs::Pose& p)
{
  const auto& q = p.orientation;
  const double n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  if (!std::isfinite(n) || !std::isfinite(p.position.x) || !std::isfinite(p.position.y) || !std::isfinite(p.position.z))
    throw std::invalid_argument("pose contains non-finite numbers");
  geometry_msgs::Pose fixed = p;
  if (n > 1e-9)
  {
    fixed.orientation.x /= n;
    fixed.orientation.y /= n;
    fixed.orientation.z /= n;
    fixed.orientation.w /= n;
  }
  else
  {
    fixed.orientation = geometry_msgs::Quaternion();
    fixed.orientation.w = 1.0;
  }
  hbvs::Pose T;
  tf2::fromMsg(fixed, T);
  return T;
}

/// [x, y, z, rx_deg, ry_deg, rz_deg] -> pose (R = Rx Ry Rz).
inline hbvs::Pose poseFromParam(const std::vector<double>& v)
{
  const double d = M_PI / 180.0;
  return hbvs::poseFromXyzRpy(v.at(0), v.at(1), v.at(2), v.at(3) * d, v.at(4) * d, v.at(5) * d);
}
}  // namespace hbvs_ros
