// In-process closed loop: renderer + feature + control law + free-flying camera. Used by the
// tests, the convergence study and the benchmark; no ROS.
#pragma once

#include "hbvs/control_law.h"
#include "hbvs/feature.h"
#include "hbvs/scene.h"
#include "hbvs/se3.h"

#include <vector>

namespace hbvs
{
struct PositioningParams
{
  int max_iterations = 400;
  double dt = 1.0 / 30.0;  ///< control period [s]
  int image_type = -1;     ///< render type; -1: CV_8UC3 for colour features, CV_8UC1 otherwise
  ImageEffects effects;    ///< applied to the current images only (the desired image is clean)
  unsigned seed = 1;       ///< noise seed
  /// Early stop when |v| stays below these for `settle_iterations` iterations (0: never stop early).
  double stop_linear = 0.0;   ///< [m/s]
  double stop_angular = 0.0;  ///< [rad/s]
  int settle_iterations = 10;
  bool record = false;  ///< keep per-iteration velocity, cost and pose error
};

struct PositioningResult
{
  int iterations = 0;
  PoseError final_error;
  PoseError initial_error;
  bool diverged = false;            ///< non-finite velocity or the plane left the view
  std::vector<double> costs;        ///< per iteration (record)
  std::vector<Twist> velocities;    ///< per iteration (record)
  std::vector<PoseError> errors;    ///< per iteration (record)
};

/// Servoes a camera from `start` to the image seen at `desired` (both T_world_camera).
PositioningResult runPositioning(const Scene& scene, const CameraIntrinsics& cam, Feature& feature,
                                 const ControlParams& control, const Pose& desired, const Pose& start,
                                 const PositioningParams& params);
}  // namespace hbvs
