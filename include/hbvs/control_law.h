// Levenberg-Marquardt visual servoing law, eq. (15) (eq. (5) for the photometric baseline).
#pragma once

#include "hbvs/types.h"

namespace hbvs
{
struct ControlParams
{
  double lambda = 1.0;   ///< gain [1/s], > 0
  double mu = 1e-3;      ///< Levenberg-Marquardt damping, >= 0 (paper: 1e-3)
  DofMask dof_mask{{true, true, true, true, true, true}};  ///< servoed DoF, Twist order; >= 1 true
  double max_linear = 0.0;   ///< norm limit of the linear part [m/s]; 0 = none
  double max_angular = 0.0;  ///< norm limit of the angular part [rad/s]; 0 = none
  /// Throws std::invalid_argument naming the bad value and its valid range.
  void validate() const;
};

/// v = -lambda (H + mu diag(H))^-1 g on the DoF of the mask (the others are exactly 0), with
/// H = L^T L and g = L^T e. Saturation scales the linear and the angular parts so their norms
/// stay within the limits, keeping each part's direction. Returns zero when g is zero or the
/// reduced system is singular (no information along some servoed DoF) -- never NaN.
/// @param[out] solved false when the system was singular or the input non-finite.
Twist computeVelocity(const Matrix6& H, const Vector6& g, const ControlParams& params, bool* solved = nullptr);

/// Saturates a twist as computeVelocity does.
Twist saturate(const Twist& v, double max_linear, double max_angular);
}  // namespace hbvs
