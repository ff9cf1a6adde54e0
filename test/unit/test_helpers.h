// Shared fixtures of the unit tests: a textured plane 80 cm in front of the desired camera.
#pragma once

#include "hbvs/config.h"
#include "hbvs/control_law.h"
#include "hbvs/sim/kinematics.h"
#include "hbvs/sim/renderer.h"
#include "hbvs/se3.h"

#include <string>

namespace hbvs_test
{
inline std::string dataDir()
{
  return HBVS_DATA_DIR;
}

inline std::string configDir()
{
  return std::string(HBVS_DATA_DIR) + "/../config";
}

/// `type` with its own measured defaults (config/features/<type>.yaml) over the structs' other
/// defaults (the paper's where it gives them).
inline hbvs::ServoSettings ownSettings(const std::string& type)
{
  hbvs::ServoSettings s;
  s.feature.type = type;
  hbvs::applyFeatureFile(configDir(), s);
  return s;
}

/// ... its feature's parameters
inline hbvs::FeatureParams ownFeature(const std::string& type)
{
  return ownSettings(type).feature;
}

/// ... and its own trust region [rad] (trust_angular)
inline double ownTrust(const std::string& type)
{
  return ownSettings(type).control.trust_angular;
}

/// ... with the paper's disjoint cells (cell_overlap 0): the mechanism tests were written on them.
inline hbvs::FeatureParams disjointFeature(const std::string& type)
{
  hbvs::FeatureParams p = ownFeature(type);
  p.cell_overlap = 0.0;
  return p;
}

/// World frame = plane frame: the plane z = 0, 1.0 m x 0.667 m, textured with coffee.png at
/// 600 texels/m smoothed by 1 texel (see makePlane).
inline hbvs::Scene planeScene(const std::string& texture = "textures/coffee.png", double ppm = 600.0)
{
  hbvs::Scene s;
  s.background = cv::Vec3f(40, 40, 40);
  s.planes.push_back(hbvs::makePlane(dataDir() + "/" + texture, 1.0, 0.0, hbvs::Pose::Identity(), ppm, 1.0));
  return s;
}

/// Desired camera: 80 cm in front of the plane, optical axis along world z.
inline hbvs::Pose desiredPose(double depth = 0.8)
{
  return hbvs::poseFromXyzRpy(0, 0, -depth, 0, 0, 0);
}

inline hbvs::CameraIntrinsics camera(int w = 320, int h = 240)
{
  return hbvs::CameraIntrinsics::fromFov(w, h, 50.0);
}

constexpr double kDeg = M_PI / 180.0;

/// config/servo.yaml's law: gain 5, mu 0.1 adapted near the goal, the per-bin law below 1e-3 of the
/// first cost, the twist saturated at 0.1 m/s and 0.3 rad/s, the feature's trust region.
inline hbvs::ControlParams servoYamlLaw(const std::string& type)
{
  hbvs::ControlParams cp;
  cp.lambda = 5.0;
  cp.mu = 0.1;
  cp.max_linear = 0.1;
  cp.max_angular = 0.3;
  cp.damping.adaptive = true;
  cp.near_switch = 1e-3;
  cp.near_linear = 2e-3;
  cp.near_angular = 0.5 * kDeg;
  cp.trust_angular = ownTrust(type);
  cp.saturation_damping = true;  // config/tuning/law.yaml
  cp.model_memory = 0.75;
  return cp;
}
}  // namespace hbvs_test
