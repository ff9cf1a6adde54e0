// One positioning loop: image -> feature -> Levenberg-Marquardt law (eq. 15) -> camera twist, and
// the verdict (convergence.h); with the law's policies that need the features (the near-goal switch,
// the paper's preset, the feature's trust region). The node (hbvs_servo), the in-process simulation, the study and the
// tests all run this object, frame by frame. ROS-free; throws std::invalid_argument on bad input.
#pragma once

#include "hbvs/control_law.h"
#include "hbvs/convergence.h"
#include "hbvs/feature.h"

#include <memory>

namespace hbvs
{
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
  /// (a refinement): the references scale with it, the state stays.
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
/// region of the step (trust_angular 0), the command scaled into the saturation (saturation_damping false),
/// this frame's model alone (model_memory 0), no near-goal switch. Everything else (gain, mu, bins, grid,
/// blur, saturation) stays as set.
void usePaperLaw(FeatureParams& feature, ControlParams& control);

/// What one frame of the loop gives.
struct LoopStep
{
  /// The twist to command, camera optical frame [m/s, rad/s]: zero at a stall, a fault, and a verdict
  /// once the twist has settled (see `polishing`).
  Twist v = Twist::Zero();
  /// The law's own twist this frame (what v is before the verdict zeroes it; a heading-only robot
  /// that never stops uses it).
  Twist law_v = Twist::Zero();
  ServoOutcome outcome = ServoOutcome::Running;
  bool solved = true;      ///< false: the law's system was singular (no texture along a DoF), v zero
  bool near = false;       ///< the per-bin terms at the desired image made the twist (ControlParams::near_switch)
  bool witness = false;    ///< the witness was asked this frame
  bool refined = false;    ///< from the next frame on, the finer grid near the goal (FeatureParams::refine_rows)
  bool regridded = false;  ///< from the next frame on, a grid one cell finer after a stall (FeatureParams::stall_regrid)
  bool returning = false;  ///< the view left the goal after a verdict and the loop servoes back (ConvergenceParams::hold)
  /// converged, and the law goes on until its twist settles (v is the law's): the verdict comes as soon as
  /// the camera is within the tolerance and slow, the camera comes to rest as close as the law takes it
  bool polishing = false;
  double mu = 0.0;         ///< the damping used this frame
};

class PositioningLoop
{
public:
  /// Throws std::invalid_argument naming a bad parameter.
  PositioningLoop(const FeatureParams& feature, const ControlParams& control, const ConvergenceParams& rule,
                  const CameraIntrinsics& camera);
  /// The goal's image (the camera's size and type), and with FeatureParams::interaction_depth
  /// desired or current its registered depth image [m] (CV_32FC1, the camera's size; 0 / NaN: no
  /// reading); restarts the run.
  void setDesired(const cv::Mat& desired, const cv::Mat& depth = cv::Mat());
  bool hasDesired() const { return !desired_.empty(); }
  const cv::Mat& desired() const { return desired_; }
  /// A new run from wherever the camera is: the configured grid, the law's state and the verdict reset.
  void restart();
  /// One frame. The image must be the camera's size and, for a colour feature, BGR; `depth` its
  /// registered depth image, needed with FeatureParams::interaction_depth current (ignored otherwise).
  const LoopStep& step(const cv::Mat& image, const cv::Mat& depth = cv::Mat());
  /// The law's gain and damping (dynamic reconfigure); the damping starts over from the new mu.
  void setGain(double lambda, double mu);
  /// The scene's depth [m] (dynamic reconfigure): the features and the witness are rebuilt, the run goes on.
  void setDepth(double depth);

  const LoopStep& last() const { return step_; }
  const Feature& feature() const { return *active_; }
  const FeatureResult& result() const { return result_; }
  const ConvergenceMonitor& monitor() const { return monitor_; }
  /// The active feature's parameters (the configured ones until a refinement or a regrid).
  const FeatureParams& stageParams() const { return active_->params(); }
  const ControlParams& control() const { return control_; }
  int refines() const { return refined_ ? 1 : 0; }
  int regrids() const { return regridded_ ? 1 : 0; }

private:
  void build(const FeatureParams& p);
  /// The depth images FeatureParams::interaction_depth asks for, given to `f`.
  void giveDepths(Feature& f) const;
  /// A feature of `p` towards the desired image, with its depths (giveDepths).
  std::unique_ptr<Feature> makeFeature(const FeatureParams& p) const;

  FeatureParams configured_;
  ControlParams control_, law_;
  CameraIntrinsics camera_;
  std::unique_ptr<Feature> base_, stage_;  // the configured grid; a refined or regridded one
  Feature* active_ = nullptr;
  GoalWitness witness_;
  ConvergenceMonitor monitor_;
  AdaptiveDamping damping_;
  NearGoalSwitch near_;
  FeatureResult result_, scratch_;
  cv::Mat desired_, desired_depth_;
  cv::Mat depth_now_;  // step's depth image (a header, no copy), for a stage built within the frame
  LoopStep step_;
  Vector6 offset_ = Vector6::Zero();
  bool refined_ = false, regridded_ = false;
  bool resting_ = false;   // a verdict held with the twist settled: zero twist from then on (LoopStep::polishing)
  int near_frames_ = 0;     // frames of step_ring_ (refinement)
  Vector6 step_ring_[10];  // the law's last undamped Gauss-Newton steps (kRefineFrames)
  // ControlParams::model_memory: the law's averaged model, whether it is of the per-bin terms, and the
  // factor by which the last frame's step exceeded the limits (1: within them, this frame's model alone)
  Matrix6 H_model_ = Matrix6::Zero();
  Vector6 g_model_ = Vector6::Zero();
  bool model_near_ = false;
  double excess_ = 1.0;
};
}  // namespace hbvs
