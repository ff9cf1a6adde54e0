// The convergence verdict of hbvs: is the camera within the tolerance of where the desired image
// was taken, as far as the images can tell? (docs/method.md, "The verdict"). ROS-free.
//
//   fault      fewer than min_valid_fraction of the cells see anything, or the view has no texture
//   converged  slow (kSlow), and in every frame of the window the witness puts the camera within the tolerance
//   stalled    settled, and in every frame of the window the witness puts it beyond the tolerance (and
//              for 3 windows its offset has not fallen by a tenth)
//   at_goal    settled, and the witness's frames straddle the tolerance: within delta (its largest offset)
//   running    otherwise
// (each frame's offset taken with twice the witness's resolution under the camera's rounding at this light)
//
// The witness (GoalWitness) is a second, independent measurement of the pose offset: a direct
// image alignment of the current image to the desired one (gain and bias of the light estimated,
// robust weights), which does not share the histogram cost's false minima.
#pragma once

#include "hbvs/types.h"

#include <opencv2/core.hpp>

#include <array>
#include <vector>

namespace hbvs
{
/// What a positioning run is doing, as decided by ConvergenceMonitor.
enum class ServoOutcome
{
  Running,    ///< still moving (or not yet judged)
  Converged,  ///< slow, and the witness puts the camera within the tolerance in every frame of the window
  AtGoal,     ///< settled at the goal as far as the images can tell, to within delta > the tolerance
  Stalled,    ///< settled, and the witness puts the camera beyond the tolerance in every frame: a minimum elsewhere
  Left,       ///< a verdict held, then the witness put the camera beyond the tolerance (hold false: zero twist)
  Fault,      ///< the feature sees too little (too few valid cells), or the view has no texture to judge
};
/// "running", "converged", "at_goal", "stalled", "left_goal", "fault".
const char* toString(ServoOutcome outcome);

/// The verdict's parameters, all in the user's units (config/servo.yaml).
struct ConvergenceParams
{
  double tolerance_linear = 1e-3;                   ///< [m] the goal's tolerance on translation, (0, 1]
  double tolerance_angular = 0.1 * M_PI / 180.0;    ///< [rad] ... and on rotation, (0, pi]
  int window = 10;                                  ///< [frames] judged together, [2, 64]
  /// Settled: the mean commanded twist over the window is at most this [m/s] ([rad/s] for angular)
  /// and the residual no longer falls by kSettledFall; or, for a converged verdict only, the twist is
  /// no larger than twice its own standard error (a jitter, the camera's noise) while the witness
  /// keeps the camera within half the tolerance of one place over the window.
  double settled_linear = 5e-5;
  double settled_angular = 1e-4;
  /// Fewer cells with a defined histogram than this fraction of the grid is a fault. [0, 1]
  double min_valid_fraction = 0.5;
  /// After a verdict of converged or at_goal, a camera the witness puts beyond the tolerance is servoed
  /// back (true) or left, with a zero twist and the outcome Left (false).
  bool hold = true;
  /// Throws std::invalid_argument naming the bad value and its range.
  void validate() const;
};

/// Independent estimate of the camera's pose relative to the goal, T_goal_camera, from the current
/// and the desired images: the plane-induced homography of a fronto-parallel plane at `depth`,
/// fitted by Gauss-Newton on the pixels (the photometric interaction matrix of eq. (6) at each
/// step), with the light's gain and bias as two more unknowns and Tukey weights on the pixels (an
/// occluder, a highlight). Works on a small image (<= 320 px wide), coarse to fine. Allocation-free
/// once warm for an image size.
class GoalWitness
{
public:
  GoalWitness() = default;
  /// `depth` [m] the scene's distance at the goal (FeatureParams::depth). Throws on bad values.
  GoalWitness(const CameraIntrinsics& camera, double depth);
  /// The desired image (mono or BGR, 8-bit, 16-bit or float, the camera's size). Throws on a size mismatch.
  void setDesired(const cv::Mat& image);
  bool hasDesired() const { return has_desired_; }
  /// Estimates T_goal_camera for `image` over the DoF of `mask` (the others held at 0): `offset` =
  /// [t (m), rotation vector (rad)] in the goal camera's frame. False when the view has too little
  /// texture in common with the desired image to tell (then `offset` is unchanged).
  bool estimate(const cv::Mat& image, const DofMask& mask, Vector6& offset);
  /// The share of the pixels the last estimate trusted (in view, weight > 0), [0, 1].
  double inliers() const { return inliers_; }
  /// The last estimate's standard error, from the spread of its own residuals (the camera's noise
  /// and rounding, scaled by the light's gain, and what the plane's model misses): translation [m]
  /// and rotation [rad]. A dim or noisy image tells the offset less closely.
  double sigmaLinear() const { return sigma_linear_; }
  double sigmaAngular() const { return sigma_angular_; }

private:
  struct Level
  {
    CameraIntrinsics cam;
    cv::Mat desired, du, dv, current;
    std::vector<float> phi;   // per pixel: 6 columns of -L_I, the current value, the warped desired value
    std::vector<float> weight, residual, scratch;
    std::vector<int> index;   // pixels in view (row-major index)
  };
  using Mat2 = std::array<cv::Mat*, 2>;
  /// The gray image at the fine level and one coarser (levels_), blurred, into out[0], out[1].
  void prepare(const cv::Mat& image, Mat2 out);
  bool align(Level& L, const DofMask& mask, int iterations, Pose& T);

  CameraIntrinsics camera_;
  double depth_ = 1.0;
  int fine_ = 0, levels_ = 0;
  Level level_[2];  // [0]: the fine level, [1]: one coarser (when levels_ == 2)
  bool has_desired_ = false;
  double inliers_ = 0.0, sigma_linear_ = 0.0, sigma_angular_ = 0.0;
  cv::Mat gray_, pyr_[6], pyr_tmp_[6], blur_tmp_[7];
  std::vector<float> kernel_;
};

/// A frame of the witness is within (beyond) the tolerance where its offset plus (less) this many of its
/// standard errors is.
constexpr double kWitnessSigmas = 2.0;
/// A stall needs this many windows of frames beyond the tolerance in which the witness's offset has
/// not fallen by kStallProgress (a servo creeping along a weak direction is on its way).
constexpr int kStallWindows = 3;
constexpr double kStallProgress = 0.1;
/// Slow: the window's mean twist within this many times the settled thresholds (at 30 Hz and the default
/// thresholds, half the tolerance over a window). A converged verdict needs the twist slow (the camera,
/// within the tolerance in every frame, stops there); a stall or at_goal needs it settled (the servo can
/// get no closer).
constexpr double kSlow = 30.0;
/// The loop asks the witness on every frame whose twist is within this many times the settled thresholds
/// (the witness's window is full by the time the twist is slow), and on every frame a verdict holds.
constexpr double kWitnessGate = 100.0;
/// A servo whose residual still falls by this fraction over the window is on its way, not settled.
constexpr double kSettledFall = 0.05;

/// The verdict over a sliding window of frames (see the top of this file).
class ConvergenceMonitor
{
public:
  explicit ConvergenceMonitor(const ConvergenceParams& params = ConvergenceParams());
  /// A new run: both windows forgotten, Running.
  void reset();
  /// The law goes on with another grid: the outcome is Running, and a settled verdict (stalled, at_goal)
  /// needs a window of the new law's frames. The twist's and the witness's frames stay: they measure the camera.
  void restartWindow();
  /// Whether the loop should ask the witness for this frame: the last twist is within kWitnessGate x the
  /// settled thresholds, or the twist is no larger than twice its standard error, or a verdict holds.
  bool wantsWitness() const;
  /// One frame: the commanded twist [m/s, rad/s], the feature's residual e^T e (the law's own cost:
  /// while it still falls by kSettledFall over the window the servo is on its way, creeping along a
  /// weak direction), the share of valid cells, and the witness's offset when the loop asked it
  /// (`offset` null: not asked; `witness_ok` false: asked, no texture) with its resolution
  /// (GoalWitness::sigmaLinear, sigmaAngular [m], [rad]): a frame is within the tolerance where the
  /// offset plus kWitnessSigmas of it is, beyond where the offset less them is.
  ServoOutcome update(const Twist& v, double residual, double valid_fraction, const Vector6* offset, bool witness_ok,
                      double sigma_linear = 0.0, double sigma_angular = 0.0);
  ServoOutcome outcome() const { return outcome_; }
  /// Why the outcome is what it is, in a sentence with the numbers ("" while running).
  const char* reason() const { return reason_; }
  /// The witness's offset at the last frame it was asked: translation [m], rotation [rad].
  double offsetLinear() const { return offset_linear_; }
  double offsetAngular() const { return offset_angular_; }
  /// The largest offset of the window's frames [m], [rad]: delta of at_goal (0 before a full window).
  double deltaLinear() const { return delta_linear_; }
  double deltaAngular() const { return delta_angular_; }
  /// Whether the twist window is settled (window full).
  bool settled() const { return settled_; }
  const ConvergenceParams& params() const { return params_; }

private:
  /// The window's mean twist within factor x the settled thresholds; `noise_only`: or no larger than
  /// twice its standard error (a jitter, not a motion); `partial`: over the frames there are, fewer than a window.
  bool twistSettled(double factor, bool* noise_only = nullptr, bool partial = false) const;
  /// The witness's window puts the camera within half the tolerance of one place.
  bool witnessStill() const;
  ConvergenceParams params_;
  Twist v_ring_[64];
  double lin_ring_[64] = {0}, ang_ring_[64] = {0}, slin_ring_[64] = {0}, sang_ring_[64] = {0}, r_ring_[64] = {0};
  int v_count_ = 0, v_next_ = 0, w_count_ = 0, w_next_ = 0;
  int law_frames_ = 0;  // frames of the window since the law last changed (its residuals comparable)
  int beyond_run_ = 0;       // consecutive witness frames beyond the tolerance without progress
  double beyond_from_ = 0.0;  // the offset [tolerances] where that stretch began
  bool settled_ = false;
  ServoOutcome outcome_ = ServoOutcome::Running;
  char reason_[256] = "";
  double offset_linear_ = 0.0, offset_angular_ = 0.0, delta_linear_ = 0.0, delta_angular_ = 0.0;
};
}  // namespace hbvs
