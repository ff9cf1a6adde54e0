// hbvs_servo's parameters: read from the private namespace, where config/servo.yaml and config/tuning/*.yaml put them.
// There are no defaults in code: a missing key is an error that names it.
#pragma once

#include "hbvs/control_law.h"
#include "hbvs/convergence.h"
#include "hbvs/positioning_loop.h"
#include "hbvs/feature.h"
#include "hbvs/path_follower.h"

#include <ros/ros.h>

#include <string>

namespace hbvs_ros
{
struct ServoParams
{
  hbvs::FeatureParams feature;
  hbvs::ControlParams control;
  hbvs::ConvergenceParams convergence;
  hbvs::PathParams path;
  hbvs::CommandLimits limits;  ///< applied to every published command (robot frame)
  bool pioneer = false;       ///< robot: pioneer (else gantry)
  std::string output_frame;   ///< gantry: frame of the published twist ("" : camera optical frame)
  std::string base_frame;     ///< pioneer: the base frame
  double image_timeout = 0;   ///< [s]
  bool autostart = false;
  std::string desired_image;  ///< file loaded at start ("" : none)
  int desired_frames = 8;     ///< a desired image from the camera is the mean of this many frames
  std::string keyframes;      ///< path mode key-frame index ("" : none)
};

/// Reads and validates every parameter; throws std::invalid_argument naming a missing, mistyped
/// or out-of-range one and, for a missing one, that config/servo.yaml and config/tuning/*.yaml hold them all.
ServoParams readServoParams(const ros::NodeHandle& pnh);
}  // namespace hbvs_ros
