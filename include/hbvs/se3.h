// SE(3) helpers: exponential map, pose errors.
#pragma once

#include "hbvs/types.h"

namespace hbvs
{
/// Skew-symmetric matrix [w]x.
Eigen::Matrix3d skew(const Eigen::Vector3d& w);

/// Exact exponential of the twist xi = (v, w) applied for dt seconds: the rigid motion of a
/// body moving with constant body-frame twist (v [m/s], w [rad/s]). T(t+dt) = T(t) * se3Exp(xi, dt).
Pose se3Exp(const Twist& xi, double dt);

/// Pose error of `current` with respect to `reference` (both T_world_camera):
/// translation norm [m] and rotation angle [rad] of reference^-1 * current.
struct PoseError
{
  double translation = 0.0;  ///< [m]
  double rotation = 0.0;     ///< [rad]
};
PoseError poseError(const Pose& reference, const Pose& current);

/// Pose from a translation [m] and roll-pitch-yaw about the frame's own x, y, z axes [rad]
/// (R = Rx(rx) * Ry(ry) * Rz(rz)), the convention used for the paper's initial offsets.
Pose poseFromXyzRpy(double x, double y, double z, double rx, double ry, double rz);

/// Transforms a twist expressed in frame b (at b's origin) into frame a, given T_a_b.
Twist transformTwist(const Pose& T_a_b, const Twist& xi_b);
}  // namespace hbvs
