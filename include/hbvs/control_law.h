// Levenberg-Marquardt visual servoing law, eq. (15) (eq. (5) for the photometric baseline).
#pragma once

#include "hbvs/types.h"

#include <cmath>

namespace hbvs
{
/// Levenberg-Marquardt damping schedule for mu of eq. (15), driven by the residual the camera
/// actually reached at the next frame (the classical LM update; a servo cannot take a step back,
/// so a worse frame only raises the damping for the next one). Far from the goal mu stays at
/// ControlParams::mu (mu0), so the basin is the fixed law's; once the residual has fallen below
/// `engage` x its first value, mu follows the cost within [mu_min, mu0]: near the goal the weak
/// directions of H (the x-translation / y-rotation valley) get Gauss-Newton steps.
struct DampingParams
{
  bool adaptive = false;  ///< false: mu stays ControlParams::mu (the paper's law)
  double engage = 0.01;   ///< adapt once e^T e < engage x its first value; (0, 1] (1: from the start)
  double mu_min = 1e-4;   ///< lower bound of mu, >= 0
  double mu_max = 1.0;    ///< upper bound of mu while adapting, >= mu_min (mu0 at most once engaged, unless `rise`)
  /// Once engaged, a frame whose residual rose may raise mu above mu0 up to mu_max (the classical
  /// Levenberg-Marquardt range: a cost that has become rough near the goal, as hog's under falling
  /// light, gets more damping instead of a jittering Gauss-Newton step); false: within [mu_min, mu0].
  /// Far from the goal (not engaged) mu stays mu0 either way. Off by default: the servo then settles
  /// where the rule cannot always tell the goal (docs/archive/results-3f770bd.md "the damping's rise near the goal").
  bool rise = false;
  double decrease = 0.7;  ///< mu *= this after a frame whose residual e^T e fell, (0, 1]
  double increase = 4.0;  ///< mu *= this after a frame whose residual rose, >= 1
  /// Throws std::invalid_argument naming the bad value and its range.
  void validate() const;
};

struct ControlParams
{
  double lambda = 1.0;   ///< gain [1/s], > 0
  double mu = 1e-3;      ///< Levenberg-Marquardt damping, >= 0 (paper: 1e-3)
  DofMask dof_mask{{true, true, true, true, true, true}};  ///< servoed DoF, Twist order; >= 1 true
  double max_linear = 0.0;   ///< norm limit of the linear part [m/s]; 0 = none
  double max_angular = 0.0;  ///< norm limit of the angular part [rad/s]; 0 = none
  DampingParams damping;     ///< how mu evolves (AdaptiveDamping); default: fixed
  /// Trust region of the step: the Levenberg-Marquardt step of eq. (15) (the motion that the linear
  /// model says cancels the error, before the gain) is scaled down, its direction kept, so that it
  /// turns the camera by at most this [rad]. Far from the goal the ill-conditioned H of a histogram
  /// cost can ask for a turn of tens of degrees in one step, along the x-translation / y-rotation
  /// valley, where the interaction matrix cannot vouch for it: hs at the default study's largest noise
  /// was told to turn 69 deg by its first step and left the scene in two frames. Scaling the whole step, not
  /// its parts, keeps the translation that compensates the turn. 0 (default): none, the paper's law.
  /// Range [0, pi]. Each feature's measured value: config/features/<feature>.yaml (30 deg for hs).
  double trust_angular = 0.0;
  /// The saturation as the step's trust region: when the Levenberg-Marquardt step's command exceeds
  /// max_linear or max_angular, the damping rises instead, mu diag(H) + nu S with S the limits' metric
  /// (each part in units of its limit), nu the least that fits the command within both limits: the step that
  /// the linear model says goes farthest within the limits, not the long step scaled down. Far from the goal
  /// the long step is dominated by H's weak directions, and their noise flips its direction from frame to
  /// frame (docs/ablations/command-smoothness.md). false: scaled, direction kept (the paper's law).
  bool saturation_damping = false;
  /// While the limits bind (the last frame's step asked for a command beyond max_linear or max_angular),
  /// the law's Gauss-Newton model (H, g) is an average over the frames: the last average's weight is this,
  /// this frame's 1 - this. Far from the goal the histogram costs ripple at the scale of the few millimetres
  /// the camera moves in a frame, and the single frame's gradient, amplified along H's weak directions,
  /// with them; there the command's length is the limits', so the average's lag costs no stability. Within
  /// the limits (near the goal, or without limits) this frame's model alone: there a lagging model is a
  /// lagging loop (the default study without limits loses 17-45 points of its largest step with the average
  /// always on). Range [0, 1); 0: this frame's model alone (the paper's).
  double model_memory = 0.0;
  /// Near-goal law (NearGoalSwitch): once the cost has fallen below this fraction of the first
  /// frame's, the twist comes from the per-bin residual with the desired image's matrix
  /// (FeatureResult::H_near, g_near; FeatureParams::near_bins, the default); back to the
  /// paper's terms if the cost rises above near_release x it again. 0: never (the paper's law).
  /// Range [0, 1].
  double near_switch = 0.0;
  /// ... and once in force, the per-bin terms stay until the cost exceeds near_release x near_switch
  /// x the first frame's (a hysteresis): under dim light the 8-bit camera's floor of the cost can sit
  /// at near_switch's level, where a switch without one flips every few frames between the per-bin
  /// law, which settles, and the cells' law, which jitters at the goal (hs at 40 % light wandered
  /// 0.7-1.5 mm / 0.4-0.8 deg from the goal for 400 iterations: docs/archive/results-3f770bd.md "the near switch's
  /// hysteresis"). 1 (default here): back as soon as the cost is above near_switch's; config/servo.yaml:
  /// 10. Range [1, 1e6].
  double near_release = 1.0;
  /// ... or from the first frame, when the per-bin terms' own Gauss-Newton step there says at most
  /// this translation [m] and rotation [rad] are left (a start near the goal, whose cost cannot fall
  /// by near_switch: there the cells' terms, flat at the goal, jitter), until the cost exceeds twice
  /// its first value. Asked at the first frame only: far from the goal that step can say little too.
  /// 0: the cost's ratio alone. Ranges [0, 10].
  double near_linear = 0.0;
  double near_angular = 0.0;
  /// ... or once the cost, below this fraction of the first frame's, has not fallen by a tenth for
  /// kNearStepPatience frames and the per-bin terms' Gauss-Newton step says at most near_linear /
  /// near_angular are left (then it stays in force as after near_switch). Under dim light the 8-bit
  /// camera's floor of the cost lies above near_switch x the first cost, so the cost's ratio alone
  /// never hands over, and the cells' terms jitter about the goal (hog at 10 % light 1-3 mm a frame).
  /// Asked only where the cost stopped falling: while it falls, the cells' terms are the faster ones
  /// (handing over at 1 % of the cost when the step allowed it slowed hog and intensity on gravel by
  /// 7-10 iterations). 0 (default here): off. Range [0, 1].
  double near_step_switch = 0.0;
  /// Throws std::invalid_argument naming the bad value and its valid range.
  void validate() const;
};

/// v = -lambda (H + mu diag(H))^-1 g on the DoF of the mask (the others are exactly 0), with
/// H = L^T L and g = L^T e. A step whose command is beyond the limits is first fitted into them by
/// damping (saturation_damping); the step is then scaled as a whole into trust_angular; a command
/// still beyond the limits is scaled: the linear and the angular parts so their norms stay within the
/// limits, keeping each part's direction. Returns zero when g is zero or the reduced system is singular
/// (no information along some servoed DoF) -- never NaN.
/// @param[out] solved false when the system was singular or the input non-finite.
/// @param[out] excess the factor by which the step's command exceeded the limits before it was fitted
///             or scaled (the larger of the two parts' norm / limit; 1 when within them or without limits).
Twist computeVelocity(const Matrix6& H, const Vector6& g, const ControlParams& params, bool* solved = nullptr,
                      double* excess = nullptr);

/// Saturates a twist as computeVelocity does.
Twist saturate(const Twist& v, double max_linear, double max_angular);

class AdaptiveDamping
{
public:
  explicit AdaptiveDamping(const DampingParams& params = DampingParams());
  /// Starts over from mu0 (the configured ControlParams::mu).
  void reset(double mu0);
  /// The damping for a frame of residual e^T e = `residual`, given the previous frame's.
  /// Returns mu0 when not adaptive.
  double update(double residual);
  double mu() const { return mu_; }
  const DampingParams& params() const { return params_; }
  /// The loop goes on with another grid whose residual is `k` x this one's on the same image
  /// (continueOnFinerGrid): the references scale with it, mu stays.
  void rescale(double k)
  {
    if (first_ > 0.0)
      first_ *= k;
    if (previous_ > 0.0)
      previous_ *= k;
  }

private:
  DampingParams params_;
  double mu0_ = 0.0, mu_ = 0.0, previous_ = -1.0, first_ = -1.0;
};
/// What a robot's controller accepts of a commanded twist (config/servo.yaml): the change per frame
/// and the start. Norms of the linear and of the angular part, so the same in any frame rotated
/// from the camera's. 0: no limit.
struct CommandLimits
{
  double max_linear_acceleration = 0.0;   ///< [m/s^2], >= 0
  double max_angular_acceleration = 0.0;  ///< [rad/s^2], >= 0
  /// After a start (or any zero command) the command is scaled by a smooth ramp that rises from 0
  /// to 1 over this time [s] (3 s^2 - 2 s^3 of s = t / ramp_time: no jump at either end). >= 0.
  double ramp_time = 0.0;
  /// Throws std::invalid_argument naming the bad value and its range.
  void validate() const;
};

/// Shapes the commands of one run to CommandLimits: command = ramp(t) x target; each part's speed
/// bounded by its acceleration / the law's gain (the law v = -gain e asks for an acceleration of
/// gain |v|: above that speed its own approach outruns the limits and a rate-limited loop, lagging
/// by |change| / acceleration, goes unstable: docs/ablations/command-limits.md); then each part's
/// change from the previous command clipped to acceleration x dt, the change's direction kept.
/// A zero command (stop, fault, verdict) is not shaped: it is given at once, by reset().
class CommandShaper
{
public:
  /// `gain`: the law's lambda [1/s] (ControlParams::lambda); 0: no speed bound from the accelerations.
  explicit CommandShaper(const CommandLimits& limits = CommandLimits(), double gain = 0.0);
  /// The next command, `dt` [s] after the previous one (from the images' stamps; < 0 or NaN: 0,
  /// clamped to kMaxShaperStep: a gap in the images is no licence for a jump).
  Twist apply(const Twist& target, double dt);
  /// The robot was commanded zero: the next command starts from rest, the ramp over.
  void reset();
  const Twist& last() const { return last_; }
  const CommandLimits& limits() const { return limits_; }
  /// The law's gain changed (dynamic reconfigure), or 0: no speed bound (a command that is not
  /// v = -gain e, e.g. a unicycle's constant forward speed).
  void setGain(double gain);

private:
  CommandLimits limits_;
  double gain_ = 0.0;
  Twist last_ = Twist::Zero();
  double t_ = 0.0;
};
/// CommandShaper::apply: the longest time one frame's change is allowed for [s].
constexpr double kMaxShaperStep = 0.2;

/// The pose change that the undamped Gauss-Newton step dr = -H^-1 g says is left to the goal,
/// over the DoF of `mask` (the others 0): [vx vy vz wx wy wz] x 1 s, i.e. [m] and [rad]. All
/// infinite when H is singular on the servoed DoF.
Vector6 gaussNewtonStep(const Matrix6& H, const Vector6& g, const DofMask& mask);
}  // namespace hbvs
