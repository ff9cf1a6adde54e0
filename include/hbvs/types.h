// Common types of the hbvs core. No ROS header may be included by the core.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>

namespace hbvs
{
/// Camera twist [vx vy vz wx wy wz] in the camera optical frame (z forward, x right, y down),
/// linear part in m/s, angular part in rad/s (REP 103).
using Twist = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;
using Vector6 = Eigen::Matrix<double, 6, 1>;
/// A rigid transform T_a_b: maps coordinates in frame b to frame a [m].
using Pose = Eigen::Isometry3d;
/// Which of the 6 camera DoF the control law may use, in Twist order.
using DofMask = std::array<bool, 6>;

/// Pinhole intrinsics of an undistorted camera, in pixels.
struct CameraIntrinsics
{
  double fx = 0.0;  ///< focal length along x [px]
  double fy = 0.0;  ///< focal length along y [px]
  double cx = 0.0;  ///< principal point x [px]
  double cy = 0.0;  ///< principal point y [px]
  int width = 0;    ///< image width [px]
  int height = 0;   ///< image height [px]

  /// Throws std::invalid_argument naming the bad value when the intrinsics are unusable.
  void validate() const;
  Eigen::Matrix3d K() const;
  /// Intrinsics whose horizontal field of view is hfov_deg, principal point at the centre.
  static CameraIntrinsics fromFov(int width, int height, double hfov_deg);
};
}  // namespace hbvs
