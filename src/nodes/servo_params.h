// hbvs_servo's parameters: read from the private namespace, where config/servo.yaml and config/tuning/*.yaml put them,
// and from config/features/<feature>.yaml for the feature's keys the namespace does not set. No defaults in code:
// a missing key is an error that names it.
#pragma once

#include "hbvs/config.h"

#include <ros/ros.h>

#include <string>

namespace hbvs_ros
{
/// hbvs_servo's parameters: the method's (hbvs::ServoSettings, read by the core's hbvs::readSettings)
/// and the node's own.
struct ServoParams : hbvs::ServoSettings
{
  std::string output_frame;   ///< gantry: frame of the published twist ("" : camera optical frame)
  std::string base_frame;     ///< pioneer: the base frame
  double image_timeout = 0;   ///< [s]
  bool autostart = false;
  std::string desired_image;  ///< file loaded at start ("" : none)
  std::string keyframes;      ///< path mode key-frame index ("" : none)
};

/// The directory of the feature files (config/features/<feature>.yaml): ~config_dir when set, else
/// the package's config/ (ros::package). Throws std::invalid_argument when neither is found.
std::string configDir(const ros::NodeHandle& pnh);

/// Reads and validates every parameter; throws std::invalid_argument naming a missing, mistyped
/// or out-of-range one and, for a missing one, that config/servo.yaml and config/tuning/*.yaml hold them all.
ServoParams readServoParams(const ros::NodeHandle& pnh);
}  // namespace hbvs_ros
