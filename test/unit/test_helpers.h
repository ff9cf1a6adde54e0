// Shared fixtures of the unit tests: a textured plane 80 cm in front of the desired camera.
#pragma once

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
}  // namespace hbvs_test
