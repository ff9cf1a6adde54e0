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

namespace hbvs
{
struct FeatureResult;

/// What a servo run is doing, as decided by ConvergenceMonitor.
enum class ServoOutcome
{
  Running,    ///< still moving
  Converged,  ///< settled, and the residual cannot hide a pose error above the goal tolerance
  Stalled,    ///< settled, but the residual is too large for the goal: a local minimum
  Fault,      ///< the feature sees too little (too few cells with a defined histogram)
};
const char* toString(ServoOutcome outcome);

/// The one convergence rule of hbvs: the node, the in-process loops, the study and the tests
/// all decide with it.
struct ConvergenceParams
{
  int window = 10;                ///< frames over which the commanded velocity is averaged, [1, 64]
  double settled_linear = 5e-5;   ///< settled: mean |v| over the window below this [m/s] ...
  double settled_angular = 1e-4;  ///< ... and mean |w| below this [rad/s]
  /// Converged only when the residual, read through the interaction matrix, cannot hide a pose
  /// error larger than this (residualDistance) [m, rotations counted at the scene depth].
  double goal_tolerance = 1e-3;
  /// Fewer valid cells than this fraction of the grid is a fault (a colour feature on a
  /// colourless view, a textureless view), never a small cost. Range [0, 1].
  double min_valid_fraction = 0.5;
  /// Throws std::invalid_argument naming the bad value and its range.
  void validate() const;
};

/// The largest pose change [m; rotations times `depth`] that a residual of the size of e could
/// come from along the weakest servoed direction, in the linear model e = L dr:
///   ||S dr|| <= ||e|| / sqrt(lambda_min(S^-1 H S^-1)),   S = diag(1, 1, 1, Z, Z, Z),
/// over the DoF of `mask`. At the goal it is the noise-equivalent pose error; at a local minimum
/// the gradient L^T e vanishes but the residual does not, and this stays large. Infinite when a
/// servoed DoF is unobservable (H singular there).
double residualDistance(const FeatureResult& r, const DofMask& mask, double depth);

class ConvergenceMonitor
{
public:
  explicit ConvergenceMonitor(const ConvergenceParams& params = ConvergenceParams());
  /// Forgets the history (a new goal or a restart).
  void reset();
  /// One control iteration: the feature's result, the commanded camera twist [m/s, rad/s], the
  /// servoed DoF and the scene depth [m]. Allocation-free.
  ServoOutcome update(const FeatureResult& r, const Twist& v, const DofMask& mask, double depth);
  ServoOutcome outcome() const { return outcome_; }
  /// Why the last update ended Stalled or Fault ("" otherwise).
  const char* reason() const { return reason_; }
  /// residualDistance of the last update [m].
  double goalDistance() const { return goal_distance_; }
  const ConvergenceParams& params() const { return params_; }

private:
  ConvergenceParams params_;
  Twist sum_ = Twist::Zero();
  Twist ring_[64];
  int count_ = 0, next_ = 0;
  ServoOutcome outcome_ = ServoOutcome::Running;
  char reason_[256] = "";
  double goal_distance_ = 0.0;
};
}  // namespace hbvs
