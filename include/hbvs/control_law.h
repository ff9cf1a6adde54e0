// Levenberg-Marquardt visual servoing law, eq. (15) (eq. (5) for the photometric baseline).
#pragma once

#include "hbvs/types.h"

#include <cmath>

namespace hbvs
{
struct FeatureParams;
struct FeatureResult;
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
  /// where the rule cannot always tell the goal (docs/results.md "the damping's rise near the goal").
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
  /// its parts, keeps the translation that compensates the turn. 0 (this struct's default): none, the
  /// paper's law. Range [0, pi], or -1 (config/servo.yaml's): the feature's (FeatureInfo::trust_angular,
  /// resolved by forFeature): 30 deg for hs, whose far first steps ask for the impossible (the default
  /// study's largest noise 85 -> 90 %), none for the others, whose first large turns also bring some
  /// starts home (hog and intensity lose runs on the held-out textures with it; docs/results.md "a
  /// trust region on the step"). computeVelocity refuses an unresolved -1.
  double trust_angular = 0.0;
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
  /// 0.7-1.5 mm / 0.4-0.8 deg from the goal for 400 iterations: docs/results.md "the near switch's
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
  /// This law for the feature `type`: trust_angular -1 resolved to the feature's (FeatureInfo::trust_angular).
  ControlParams forFeature(const std::string& type) const;
};

/// v = -lambda (H + mu diag(H))^-1 g on the DoF of the mask (the others are exactly 0), with
/// H = L^T L and g = L^T e, the step (H + mu diag(H))^-1 g first scaled as a whole into
/// trust_angular. Saturation scales the linear and the angular parts so their norms stay within the
/// limits, keeping each part's direction. Returns zero when g is zero or the
/// reduced system is singular (no information along some servoed DoF) -- never NaN.
/// @param[out] solved false when the system was singular or the input non-finite.
Twist computeVelocity(const Matrix6& H, const Vector6& g, const ControlParams& params, bool* solved = nullptr);

/// Saturates a twist as computeVelocity does.
Twist saturate(const Twist& v, double max_linear, double max_angular);

/// ControlParams::near_step_switch: frames without the cost falling below 0.9 x its lowest before
/// the per-bin step is asked.
constexpr int kNearStepPatience = 10;

/// Chooses, frame by frame, the Gauss-Newton terms the twist is made of (ControlParams::near_switch).
class NearGoalSwitch
{
public:
  explicit NearGoalSwitch(double ratio = 0.0, double linear = 0.0, double angular = 0.0, double release = 1.0,
                          double step_ratio = 0.0)
    : ratio_(ratio), linear_(linear), angular_(angular), release_(release), step_ratio_(step_ratio)
  {
  }
  /// ControlParams::near_switch, near_linear, near_angular, near_release, near_step_switch.
  explicit NearGoalSwitch(const ControlParams& c)
    : NearGoalSwitch(c.near_switch, c.near_linear, c.near_angular, c.near_release, c.near_step_switch)
  {
  }
  /// Starts over: the next frame's cost is the reference.
  void reset()
  {
    first_ = -1.0;
    best_ = -1.0;
    since_best_ = 0;
    start_near_ = false;
    engaged_ = false;
  }
  /// True when this frame's twist should come from r.H_near, r.g_near.
  bool update(const FeatureResult& r);
  /// The loop goes on with another grid whose cost is `k` x this one's on the same image
  /// (continueOnFinerGrid): the references scale with it, the state stays.
  void rescale(double k)
  {
    if (first_ > 0.0)
      first_ *= k;
    if (best_ > 0.0)
      best_ *= k;
  }

private:
  /// The per-bin terms' Gauss-Newton step within linear_ / angular_ (false when both are 0).
  bool stepSaysNear(const FeatureResult& r) const;

  double ratio_ = 0.0, linear_ = 0.0, angular_ = 0.0, release_ = 1.0, step_ratio_ = 0.0, first_ = -1.0;
  double best_ = -1.0;  // the lowest cost so far that fell below 0.9 x the one before it
  int since_best_ = 0;  // frames since best_ was set
  bool start_near_ = false;  // the first frame's per-bin step was within linear_ / angular_
  bool engaged_ = false;     // the cost fell below ratio_ and has not risen above release_ x it since
};

/// The paper's literal law (eq. 15 as section V-A runs it), for reproductions: disjoint cells
/// (cell_overlap 0), the hue as HSV gives it (hs_synth_hue_origin 0 and no hue fade, hs_dark and hs_synth_dark 0, no rest bin for hs), no regrid after a stall, one blur for every feature (blur_scale 1), the cells' Matusita distances
/// rho as the error (hellinger false), the current image's interaction matrix, mu fixed, no trust
/// region of the step (trust_angular 0), no near-goal switch. Everything else (gain, mu, bins, grid,
/// blur, saturation) stays as set.
void usePaperLaw(FeatureParams& feature, ControlParams& control);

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
}  // namespace hbvs

namespace hbvs
{
struct FeatureResult;

/// What a servo run is doing, as decided by ConvergenceMonitor.
enum class ServoOutcome
{
  Running,    ///< still moving
  Converged,  ///< settled, with a residual the interaction matrix explains (or image noise)
  Stalled,    ///< settled, with a residual no camera motion explains: a local minimum
  Fault,      ///< the feature sees too little (too few cells with a defined histogram)
};
const char* toString(ServoOutcome outcome);

/// The one convergence rule of hbvs: the node, the in-process loops, the study and the tests
/// all decide with it.
struct ConvergenceParams
{
  int window = 10;                ///< frames over which velocity and residual are averaged, [1, 64]
  double settled_linear = 5e-5;   ///< settled: mean |v| over the window below this [m/s] ...
  double settled_angular = 1e-4;  ///< ... and mean |w| below this [rad/s] ...
  /// ... and the residual e^T e no longer falling: it fell by less than this fraction over the
  /// window (a servo creeping along a weak direction is still on its way). Range [0, 1].
  double settled_decrease = 0.05;
  /// A settled motion whose residual still falls is converged all the same when the rest of the
  /// rule holds (residual low, the per-bin step to the goal within goal_linear / goal_angular):
  /// near the goal the residual falls geometrically to its floor, and waiting for the floor took
  /// the window again (the demo through ROS: intensity 303 -> 278 iterations). Only where the step
  /// comes from the per-bin terms (goal_near and FeatureResult::has_near): the cells' step says
  /// 4-23x less than is left at hs_synth's jitter, and 2 more of its runs were called converged
  /// 0.16-0.17 deg away. false: converged waits like stalled does.
  bool converge_falling = true;
  /// Settled is converged when the mean residual e^T e over the window has fallen to at most
  /// this fraction of the residual of the first frame (relativeResidual) ... Range [0, 1].
  double max_relative_residual = 1e-4;
  /// ... or when it is at the image noise floor: below noise_factor x half the mean squared
  /// change of e between consecutive frames (for independent noise, its variance; noiseRatio).
  /// Only for features whose error vector is their residual (FeatureResult::error_is_residual).
  /// 0 (default) disables it: without image noise, a residual still shrinking by a third per frame
  /// passes it too (a ROS closed loop was called converged 1.45 mm from the goal that way).
  /// Range [0, 1e6].
  double noise_factor = 0.0;
  /// ... and only when the undamped Gauss-Newton step (gaussNewtonStep), averaged over the
  /// window (single frames jitter with the image), says at most this translation [m] and
  /// rotation [rad] are left to the goal. Ranges (0, 10].
  double goal_linear = 1e-3;
  double goal_angular = 0.1 * M_PI / 180.0;
  /// The step above comes from the per-bin terms at the desired image (FeatureResult::H_near,
  /// g_near) when the feature has them (true, default), else from the cell distances' H, g. The
  /// cell rows flatten at the goal (their derivative vanishes there), so their step misjudges what
  /// is left near it both ways: 0.48 mm said at a local minimum 1.5 mm from the goal (overlapping
  /// cells, the hog rostest), 0.6-1.4 mm said 0.02-0.09 mm from it (hs, the near-goal law); the
  /// per-bin residual is linear in the pose error there, with the desired image's exact matrix.
  bool goal_near = true;
  /// ... and, in a loop that can form it (confirmOnSecondGrid), a second grid's per-bin step at the
  /// verdict's frame says the goal too: after a refinement (FeatureParams::refine_rows) the coarser grid
  /// it refined from, else a grid one cell finer each way (confirmGrid). A false minimum of one grid's
  /// cost is seldom one of another's: hog's 10x10 cost on a periodic brick wall holds runs 0.3-1.9 mm /
  /// 0.18-0.85 deg from the goal within the goal's floor, and intensity's 6x6 one a run 1.84 mm /
  /// 0.99 deg away (docs/results.md); there the verdict is Stalled with the reason (after which a stall
  /// regrid may go on). Features without per-bin terms (hs_synth, photometric) are not asked.
  /// false: off.
  bool confirm_grid = true;
  /// ... and, in a loop that can form it (confirmAtGoal), only when that mean residual is at most
  /// floor_factor x the goal's own floor: the residual the desired image itself gives under the
  /// current image's light with floor_noise of camera noise and the camera's rounding
  /// (goalFloorResidual). At the goal the residual is at most ~4x that floor (the default study,
  /// falling light included); local minima near the goal in the x-translation / y-rotation valley
  /// keep 150-370x (hog on chelsea and hs_synth on coffee at 0.8 m, intensity on coffee at 0.1 m:
  /// docs/results.md), while their residual relative to the start and their Gauss-Newton step look
  /// like the goal's. 0 disables it. Range [0, 1e6].
  double floor_factor = 10.0;
  /// The probe's noise [gray levels, before the light's gain]: the current image's own rounding
  /// against the desired image's (their difference has variance 1/6 of a level squared; the
  /// probe's final rounding adds 1/12, so sqrt(1/12) = 0.29 here). confirmAtGoal adds the camera's
  /// noise, measured, in quadrature. Range [0, 255].
  double floor_noise = 0.29;
  /// A run whose first residual was at most start_floor_factor x the goal's floor under the desired
  /// image's own light (FloorProbe::start) started at the goal, as far as the cost can
  /// tell: its residual cannot fall to max_relative_residual of its start (the floor is above
  /// that), so there a settled run whose step to the goal is within goal_linear / goal_angular is
  /// converged when its residual is within floor_factor x the floor under the current light
  /// (confirmAtGoal), and stalled otherwise. From a start 0.1 mm from the goal the first residual is
  /// 0.1-7x the floor; the runs of the default study start at >= 1000x (docs/results.md). 0: the
  /// relative residual alone decides. Range [0, 1e6].
  double start_floor_factor = 100.0;
  /// ... and whose first frame's step to the goal (the rule's: per-bin where the feature has it) said at
  /// most this translation [m] and rotation [rad]: where the floor is high (hs on astronaut.png, whose
  /// hues of near-gray pixels jump with the probe's noise) a start 69 mm / 11 deg away was within 100x
  /// it, and its run called converged 1.05 mm / 0.62 deg from the goal (the step there said 46 mm /
  /// 27 deg). Twice the near-goal law's start (ControlParams::near_linear, near_angular). Ranges (0, 10].
  double start_linear = 4e-3;
  double start_angular = 1.0 * M_PI / 180.0;
  /// A settled run whose step says the goal and whose residual fell by at least kAtFloorFall of its
  /// start but not to max_relative_residual (a start a few millimetres away: its residual cannot
  /// fall 1e4x, the goal's floor is ~1e-4 of it) is converged when that residual is within
  /// at_floor_factor x the goal's floor, the light is the desired image's (a light gain within
  /// kSameLight of 1: under another light the 8-bit rounding moves the cost's minimum itself within
  /// the floor), the camera is quiet (noise measured below noise_min) and the goal's apparent offset
  /// (the floor's probes' step, GoalFloorScratch::offset_*) is within goal_linear / goal_angular. At
  /// the goal the ratio is 1.0-1.6 (hs's stalls at the goal in the default study, offsets 0.12 mm /
  /// 0.065 deg); a minimum of intensity on coffee.png 1.2 mm / 0.42 deg away is at 0.32x the floor,
  /// but its floor's offset says 2.0 mm / 1.08 deg: where the cost is that flat the floor cannot tell
  /// the goal. 0: off (such a run is stalled). Range [0, 1e3].
  double at_floor_factor = 2.0;
  /// A camera with noise keeps commanding a twist at the goal: the law's response to the noise
  /// (0.5 gray levels at the default study's 200x150 px and gain 10: up to 5 mm/s and 0.09 rad/s
  /// for hs), never under settled_linear / settled_angular. Where the window's step says the goal but
  /// the motion has not settled, the loop (confirmAtGoal with the law) takes the camera's noise
  /// measured on still frames (camera_noise); from noise_min gray levels on the run is noise-limited:
  /// settled then also means a window mean twist within noise_settle x the twist the law commands at
  /// the goal under that noise (a probe: the desired image with that noise; the window mean of a
  /// twist driven by noise alone is ~0.2x its single frames' at gain 10, 30 Hz), and a residual that cannot fall to
  /// max_relative_residual of the start is judged by the goal's floor under that noise instead
  /// (noise_floor_factor). 0 disables it (the settled velocity alone). Range [0, 1e3].
  double noise_settle = 0.25;
  /// ... the camera noise [gray levels, before the light's gain] from which it applies: below it the
  /// rounding of a noiseless camera's images, which is no temporal noise (temporalNoise reads 0
  /// there), decides as before. Range (0, 255].
  double noise_min = 0.2;
  /// ... and such a residual is the goal's when within noise_floor_factor x that floor: the probe is
  /// the goal under the camera's own noise, so there the ratio is ~1 (0.5-1.8 in the default study
  /// with 0.5 gray levels), while photometric's far minima under that noise read 6x. Range [0, 1e6].
  double noise_floor_factor = 3.0;
  /// ... and a run of a noisy camera (noise-limited, or camera_noise >= noise_min) is converged only
  /// where that noise lets the cost tell the goal: the goal's apparent offset under it
  /// (GoalFloorScratch::offset_linear / offset_angular: the step to the goal that the goal itself
  /// gives under the camera's noise, formed with the floor) within
  /// noise_offset_factor x goal_linear / goal_angular. Beyond it the verdict is Stalled with that
  /// reason: the noise moves the cost's minimum farther than the tolerance, so a settled run there is
  /// anywhere within that offset (hog at the 20 deg view with 0.5 gray levels: offsets 1.02-1.16 mm,
  /// runs called converged up to 1.63 mm away). 0: off. Range [0, 1e3].
  double noise_offset_factor = 1.0;
  /// Under another light than the desired image's (the floor's light gain beyond kSameLight of 1) the
  /// 8-bit camera's rounding of the dimmer (or brighter) image is a bias, not noise: it moves the cost's
  /// minimum itself, and a run settles there with its residual fallen 1e4x and its step saying the
  /// goal. A converged verdict then needs the goal's apparent offset (the floor's probes' step, which
  /// holds the rounding at this light) within light_offset_factor x goal_linear / goal_angular; beyond
  /// it the verdict is Stalled with that reason (hs and hs_synth on retina.jpg under falling light were
  /// called converged 0.11-0.64 deg from the goal in 57 of 160 runs, the goal's step saying 0.12-1.1
  /// deg). The probe can overstate the offset (a stall at the goal then: the safe error) and
  /// understate it (hog on grass.png at 20 % light: 0.058 deg said, 0.104 deg away). 0: off. Range
  /// [0, 1e3].
  double light_offset_factor = 1.0;
  /// The camera's noise [gray levels], when known; -1 (default): measured on frames of the still
  /// camera (the node's idle frames before a start, the in-process loop's first pose; see
  /// GoalFloorScratch::still_noise). Range -1 or [0, 255].
  double camera_noise = -1.0;
  /// While the window's step says the goal (goal_linear / goal_angular), the law's gain is this x its
  /// own (ConvergenceMonitor::gainFactor; the in-process loop and the node apply it): an adaptive
  /// gain that lets a jittering servo settle. 1 (default): off. Measured and not taken (docs/results.md,
  /// "a lower gain at the goal"): 0.25 settles hs_synth at the default study's view in a median of 56
  /// iterations instead of 214 and lets hog say converged under camera noise, but a quieter servo is
  /// also called converged where the rule's step cannot tell the goal: hs at the 20 deg view 15 of
  /// 24 runs 1.1-1.8 mm away (0 at 1), hs_synth under falling light 2 of 80 at 0.12-0.13 deg. Range (0, 1].
  double goal_gain = 1.0;
  /// Fewer valid cells than this fraction of the grid is a fault (a colour feature on a
  /// colourless view, a textureless view), never a small cost. Range [0, 1].
  double min_valid_fraction = 0.5;
  /// Throws std::invalid_argument naming the bad value and its range.
  void validate() const;
};

/// The pose change that the undamped Gauss-Newton step dr = -H^-1 g says is left to the goal,
/// over the DoF of `mask` (the others 0): [vx vy vz wx wy wz] x 1 s, i.e. [m] and [rad]. The
/// Levenberg-Marquardt damping of eq. (15) shortens the steps along weak directions (the
/// x-translation / y-rotation valley): a servo can settle there while this still says
/// millimetres remain. All infinite when H is singular on the servoed DoF.
Vector6 gaussNewtonStep(const FeatureResult& r, const DofMask& mask);

/// gaussNewtonStep from given Gauss-Newton terms (e.g. FeatureResult::H_near, g_near).
Vector6 gaussNewtonStep(const Matrix6& H, const Vector6& g, const DofMask& mask);

/// The fraction of the residual e^T e that no camera motion explains, in the linear model
/// e = L dr over the DoF of `mask`:  u = (e^T e - g^T H^-1 g) / e^T e  in [0, 1], with H = L^T L,
/// g = L^T e. Near the goal (noise-free) e lies in the span of L and u -> 0, also where e grows
/// quadratically with the pose error (then e = L dr / 2); at a local minimum of the cost the
/// gradient g vanishes while e does not, and u -> 1. 0 for a zero residual; 1 when H is singular
/// on the servoed DoF.
double unexplainedFraction(const FeatureResult& r, const DofMask& mask);

/// The part of the goal's tolerance that the camera's noise alone may move the rule's step by for a
/// run to be noise-limited (ConvergenceMonitor::setNoiseTwist).
constexpr double kNoiseStepFraction = 2.0 / 3.0;
/// ConvergenceParams::at_floor_factor: the fall of the residual (of its start) that a run at the
/// goal's floor needs (from a start a few millimetres away it falls 3000-10000x to that floor).
constexpr double kAtFloorFall = 1e-3;
/// ... and how close to 1 the light gain must be: the desired image's own light.
constexpr double kSameLight = 0.02;

/// What the goal's floor probes measured at a verdict frame (confirmAtGoal forms it), for
/// ConvergenceMonitor::confirmFloor. Only `residual` is needed; the rest defaults to "not known".
struct FloorProbe
{
  double residual = 0.0;        ///< goalFloorResidual at this frame: the goal's residual under the current light
  double start = 0.0;           ///< the goal's floor under the desired image's own light (a start at the goal)
  double offset_linear = 0.0;   ///< the goal's apparent offset under the noise: the probes' step [m] ...
  double offset_angular = 0.0;  ///< ... and [rad] (GoalFloorScratch::offset_linear, offset_angular)
  double light_gain = 0.0;      ///< lightGain of the images (0: not known)
  double camera_noise = -1.0;   ///< the camera's noise measured on still frames [gray levels] (-1: not known)
};

class ConvergenceMonitor
{
public:
  explicit ConvergenceMonitor(const ConvergenceParams& params = ConvergenceParams());
  /// Forgets the history (a new goal or a restart).
  void reset();
  /// reset(), for a loop that goes on from a stall with another grid (regridAfterStall): its next
  /// frame is no start of the run, so the rule's start-at-the-goal clause (start_floor_factor) does not
  /// apply to it. The stall's point is where the cost stopped falling: under another light than the
  /// desired image's, the 8-bit rounding's minimum, and the finer grid's residual starts there within
  /// the goal's floor (hog under falling light on coffee.png and astronaut.png was called converged
  /// 0.12-0.74 deg from the goal that way: docs/results.md "a regrid is no start at the goal").
  void restartAfterRegrid()
  {
    reset();
    regridded_ = true;
  }
  /// The loop goes on near the goal with a finer grid (FeatureParams::refine_rows, refine_cols), whose
  /// residual on this frame's image is `k` x the coarser grid's: the run's start stays its start (its
  /// residual scaled by k, so relativeResidual goes on measuring the fall since the start, and a start
  /// at the goal stays one), while the window starts over: a verdict needs a window of the finer grid's
  /// own frames.
  void continueWithGrid(double k);
  /// ConvergenceParams::confirm_grid: a Converged verdict stands only where a second grid's undamped
  /// Gauss-Newton step at this frame (`linear` [m], `angular` [rad]) also says the goal (the coarser
  /// grid the loop refined from when `coarser`, else a grid one cell finer each way); else it becomes
  /// Stalled with the reason. Returns the verdict.
  ServoOutcome confirmOnGrid(double linear, double angular, bool coarser);
  /// Whether a loop goes on with a finer grid now (FeatureParams::refine_rows, refine_cols): the
  /// window's step says the goal, the feature refines (`feature_refines`: FeatureParams::refines) and
  /// the loop has not refined yet (`refined`); refineNow (feature.h) adds the light's condition. (A
  /// Fault resets the window, so its step never says the goal.)
  bool refineAtGoal(bool feature_refines, bool refined) const { return step_at_goal_ && feature_refines && !refined; }
  /// One control iteration: the feature's result and the commanded camera twist [m/s, rad/s]
  /// over the servoed DoF. Allocation-free once it has seen an error vector of this size.
  ServoOutcome update(const FeatureResult& r, const Twist& v, const DofMask& mask);
  ServoOutcome outcome() const { return outcome_; }
  /// Why the last update ended Stalled or Fault ("" otherwise).
  const char* reason() const { return reason_; }
  /// unexplainedFraction of the last update (reported, not part of the rule: near the goal the
  /// interaction matrix's model error leaves 10-85 % unexplained, see docs/method.md).
  double unexplained() const { return unexplained_; }
  /// Mean residual e^T e over the window divided by the noise estimate (half the mean squared
  /// frame-to-frame change of e); infinite for a residual that does not move at all.
  double noiseRatio() const { return noise_ratio_; }
  /// The translation [m] and rotation [rad] norms of the step the rule judges (gaussNewtonStep of
  /// the per-bin terms with ConvergenceParams::goal_near, else of the cell distances') averaged
  /// over the window.
  double goalLinear() const { return goal_linear_; }
  double goalAngular() const { return goal_angular_; }
  /// Mean residual e^T e over the window divided by that of the first update after a reset.
  double relativeResidual() const { return relative_; }
  /// Mean residual e^T e over the window.
  double meanResidual() const { return mean_residual_; }
  /// The rule's last clause (ConvergenceParams::floor_factor) for a verdict of Converged: it stands
  /// when the window's mean residual is at most floor_factor x the probe's `residual`
  /// (goalFloorResidual at this frame), else it becomes Stalled with the reason. Returns the
  /// verdict. confirmAtGoal (feature.h) forms the floor and calls it.
  /// For a Stalled verdict that only the relative residual made (start_floor_factor), the floor
  /// decides: Converged when the first residual was at most start_floor_factor x `start`
  /// (the goal's floor under the desired image's own light: rounding and noise, no light change, so
  /// a start whose residual is a change of light or a far view is never a start at the goal) and the
  /// residual is within floor_factor x `residual`; else the stall stands.
  /// A verdict under a noisy camera (noise_limited, or `camera_noise` >= noise_min) also needs
  /// `offset_linear` [m] and `offset_angular`
  /// [rad], the goal's apparent offset under the noise (the floor's probes' step), within
  /// noise_offset_factor x the goal's tolerance; else it is Stalled.
  /// `light_gain` (lightGain of the images) and `camera_noise` (measured on still frames, -1 unknown)
  /// let a run at the goal's floor be converged (at_floor_factor): 0 / -1 say nothing of them.
  ServoOutcome confirmFloor(const FloorProbe& probe);
  /// Whether the last verdict waits for confirmFloor: Converged with floor_factor > 0, or a stall
  /// that only the relative residual made, with the step at the goal (start_floor_factor > 0, a
  /// noise-limited run, or at_floor_factor > 0).
  bool wantsFloor() const
  {
    return params_.floor_factor > 0.0 &&
           (outcome_ == ServoOutcome::Converged || (floor_decides_ && (params_.start_floor_factor > 0.0 || noise_limited_ ||
                                                                params_.at_floor_factor > 0.0)));
  }
  /// Whether the loop should measure the twist the camera's noise commands at the goal
  /// (noise_settle): the window is full, its step says the goal, the motion has not settled, and the
  /// last measurement is at least a window old.
  bool wantsNoise() const { return noise_candidate_; }
  /// The twist [m/s, rad/s] the law commands at the goal under the camera's noise, and the undamped
  /// Gauss-Newton step [m, rad] that noise alone gives there, as measured by the loop (confirmAtGoal):
  /// `noise` [gray levels] at or above noise_min with that step within kNoiseStepFraction x
  /// goal_linear / goal_angular makes the run noise-limited from the next update on (see
  /// noise_settle). The noise moves the servo about the goal by 0.3-0.4x its own step (std, gain 5-10
  /// at 30 Hz), so a verdict at a random frame can be 1x away: with the whole tolerance allowed, runs
  /// called converged under 2 gray levels at the default study's 200x150 px ended 0.1-0.33 deg away,
  /// and the noisy camera's rostest (320x240, 0.8 m) 1.14 mm away. Beyond it the run is not
  /// noise-limited: the rule cannot tell the goal at that precision.
  void setNoiseTwist(double noise, double linear, double angular, double step_linear, double step_angular);
  /// Whether the run is noise-limited (setNoiseTwist).
  bool noiseLimited() const { return noise_limited_; }
  /// The last verdict is Stalled because the camera's noise (noise_offset_factor) or its rounding
  /// under another light (light_offset_factor) hides the goal: not a false minimum of the grid's cost,
  /// so a loop does not go on with a finer grid (stall_regrid), whose minimum moves alike.
  bool goalHidden() const { return goal_hidden_; }
  /// Whether a loop goes on with a finer grid now (FeatureParams::stall_regrid): the last verdict is
  /// a stall that is not goalHidden, the feature regrids after a stall (`feature_regrids`:
  /// FeatureParams::effectiveStallRegrid) and the loop has not regridded yet (`regridded`). The node
  /// and the in-process loop decide with it.
  bool regridAfterStall(bool feature_regrids, bool regridded) const
  {
    return outcome_ == ServoOutcome::Stalled && !goal_hidden_ && feature_regrids && !regridded;
  }
  /// The factor of the law's gain for the next iteration: goal_gain while the window's step says the
  /// goal, else 1.
  double gainFactor() const { return step_at_goal_ ? params_.goal_gain : 1.0; }
  /// The window's mean residual over the goal's floor at the last confirmFloor (0 before one).
  double floorRatio() const { return floor_ratio_; }
  const ConvergenceParams& params() const { return params_; }

private:
  ConvergenceParams params_;
  Twist v_sum_ = Twist::Zero();
  Twist v_ring_[64];
  Vector6 s_ring_[64];
  Vector6 s_sum_ = Vector6::Zero();
  double r_ring_[64] = {0}, d_ring_[64] = {0};
  double r_sum_ = 0.0, d_sum_ = 0.0;
  Eigen::VectorXd previous_;
  int count_ = 0, next_ = 0;
  ServoOutcome outcome_ = ServoOutcome::Running;
  bool floor_decides_ = false;  // Stalled only for the relative residual: the floor may decide (start_floor_factor)
  bool noise_candidate_ = false, noise_limited_ = false;  // noise_settle
  bool goal_hidden_ = false;   // noise_offset_factor's or light_offset_factor's Stalled
  bool regridded_ = false;      // restartAfterRegrid: this history did not begin at the run's start
  bool continued_ = false;      // continueWithGrid: first_ and the start's step are the run's start, scaled
  bool step_at_goal_ = false;                             // the last update's window step says the goal (goal_gain)
  int noise_age_ = 64;                                    // updates since the last setNoiseTwist
  int limited_frames_ = 0;                                // consecutive updates noise-limited
  double noise_linear_ = 0.0, noise_angular_ = 0.0;
  char reason_[512] = "";
  double unexplained_ = 0.0, noise_ratio_ = 0.0, relative_ = 1.0, first_ = 0.0, goal_linear_ = 0.0,
         goal_angular_ = 0.0, mean_residual_ = 0.0, floor_ratio_ = 0.0, start_linear_ = 0.0, start_angular_ = 0.0;
};
}  // namespace hbvs
