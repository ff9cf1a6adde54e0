// Visual-path following for a unicycle robot (paper, section V-C): servo the rotation on a chain of
// key-frames at a fixed forward speed, one key-frame after the other. No ROS.
#pragma once

#include "hbvs/control_law.h"
#include "hbvs/feature.h"

#include <memory>
#include <vector>

namespace hbvs
{
struct PathParams
{
  double forward_speed = 0.2;  ///< fixed forward speed of the base [m/s], |v| <= 5
  /// Move on to key-frame k+1 once it matches better than key-frame k: cost(k+1) <
  /// switch_ratio x cost(k). Range [0.01, 100].
  double switch_ratio = 1.0;
  int min_frames = 3;   ///< ... but not before this many frames on key-frame k (no skipping ahead). >= 1
  /// ... and after this many frames on key-frame k in any case (0: never). Key-frames recorded at a
  /// fixed rate come at a fixed pace when the forward speed is fixed; a view that keeps matching the
  /// current key-frame (an occluder, a textureless stretch) must not stall the robot on it.
  int max_frames = 0;
  /// At the last key-frame: finished when its cost has not decreased for this many frames (or after
  /// max_frames frames on it). >= 1
  int end_frames = 10;
  /// Feed-forward of the forward motion: the yaw rate is solved for the image change that remains
  /// once the change predicted for the known forward speed is accounted for (see PathFollower::step).
  bool compensate_forward = true;
  /// Look-ahead: the yaw rate is solved on cost(k) + lookahead x cost(k+1), i.e. H and g of both
  /// key-frames blended (0: the current key-frame only). Range [0, 10].
  double lookahead = 0.0;
  /// The switch and end decisions compare a trimmed cost: the sum of the errors of this fraction
  /// of the cells, the best-matching ones, so that an occluder covering fewer cells cannot drive
  /// them (the control law still uses every cell). Range (0, 1].
  double decision_cells = 0.75;
  /// Feed-forward of the recorded turn rate: the key-frames' yaw changes (keyframeYaws) over
  /// their stamp intervals, scaled by forward_speed / recording_speed, are added to the feedback.
  bool feedforward = true;
  double recording_speed = 0.0;  ///< forward speed of the recording [m/s]; 0: the same as forward_speed
  /// Throws std::invalid_argument naming the bad value and its range.
  void validate() const;
};

/// Yaw [rad] of the camera that took `to` relative to the one that took `from` (rotation about
/// the image's vertical axis, positive when `to` looks further left, i.e. a left turn of a
/// forward-looking camera): the horizontal shift dx of the central band of `to` (40 % of the width)
/// found in `from` by normalised cross-correlation, atan(dx / fx). Measurable range: |dx| up to
/// 30 % of the width (about 19 deg for a 60 deg field of view). Gray or BGR images of the camera's size.
double estimateYaw(const cv::Mat& from, const cv::Mat& to, const CameraIntrinsics& camera);

/// Throws std::invalid_argument, naming the first bad one, unless the stamps are finite and increase.
void checkKeyframeStamps(const std::vector<double>& stamps);

/// estimateYaw between consecutive key-frames (n - 1 values).
std::vector<double> keyframeYaws(const std::vector<cv::Mat>& keyframes, const CameraIntrinsics& camera);

/// One step of the follower.
struct PathCommand
{
  double linear = 0.0;   ///< forward speed of the base [m/s]
  double angular = 0.0;  ///< yaw rate of the base [rad/s] (REP 103: counter-clockwise seen from above)
  int keyframe = 0;      ///< current key-frame index after this step
  bool switched = false; ///< this step moved on to a new key-frame
  bool finished = false; ///< the last key-frame was reached: the command is zero
};

/// Follows a chain of key-frames. Control law: the base moves with the twist (v, w) of base_link
/// (x forward, z up); its camera (T_base_cam, optical frame) then moves with the camera twist
/// J_v v + J_w w, J = Ad(T_cam_base) applied to the unit base twists. With the interaction matrix L
/// of the current key-frame's error e, the image change is de/dt = L (J_v v + J_w w); asking for
/// de/dt = -lambda e in the least-squares sense, with v fixed, gives (eq. 15 restricted to w)
///   w = -(lambda J_w^T g + J_w^T H J_v v) / ((1 + mu) J_w^T H J_w),   H = L^T L, g = L^T e,
/// the second term (compensate_forward) being the yaw the forward motion alone would call for.
class PathFollower
{
public:
  /// Throws std::invalid_argument on bad parameters.
  PathFollower(const FeatureParams& feature, const CameraIntrinsics& camera, const ControlParams& control,
               const PathParams& path, const Pose& T_base_cam);

  /// Installs the key-frames (as the feature needs them: gray or BGR, the camera's size) with
  /// their stamps [s] (increasing; needed for the feed-forward, may be empty without it) and
  /// restarts at key-frame 0. Throws std::invalid_argument when empty, a key-frame is unsuitable
  /// or the stamps do not fit.
  void setKeyframes(const std::vector<cv::Mat>& keyframes, const std::vector<double>& stamps = {});
  /// Feed-forward yaw rate [rad/s] while on key-frame k.
  double feedforwardRate(int k) const { return ff_rate_.empty() ? 0.0 : ff_rate_.at(k); }
  /// Back to key-frame 0.
  void reset();
  /// One image: error against key-frame k (and k+1), the switch decision, then the command.
  /// Throws std::invalid_argument on an unsuitable image, no key-frames, or when the law has no
  /// solution (no texture in view).
  PathCommand step(const cv::Mat& image);

  void setControl(const ControlParams& control);
  /// New feature parameters (e.g. the depth, live-tuned): the features are rebuilt, the follower
  /// keeps its key-frame and counters. Throws std::invalid_argument on bad parameters.
  void setFeatureParams(const FeatureParams& feature);
  const ControlParams& control() const { return control_; }
  const PathParams& params() const { return path_; }
  int keyframe() const { return keyframe_; }
  int size() const { return static_cast<int>(keyframes_.size()); }
  bool finished() const { return finished_; }
  const cv::Mat& currentKeyframe() const { return keyframes_.at(keyframe_); }
  /// Error of the last image against the current key-frame (after the switch decision).
  const FeatureResult& result() const { return current_; }
  /// Trimmed cost (PathParams::decision_cells) of the last image against key-frame k.
  double decisionCost() const { return current_cost_; }
  /// Trimmed cost of the last image against key-frame k+1 (0 at the last key-frame).
  double nextCost() const { return next_cost_; }

private:
  FeatureParams fparams_;
  CameraIntrinsics camera_;
  ControlParams control_;
  PathParams path_;
  Twist J_v_, J_w_;
  std::vector<cv::Mat> keyframes_;
  std::vector<double> ff_rate_;
  std::unique_ptr<Feature> feature_, next_feature_;
  FeatureResult current_, next_;
  double trimmedCost(const FeatureResult& r);
  std::vector<double> scratch_;
  double current_cost_ = 0.0, next_cost_ = 0.0;
  int keyframe_ = 0;
  int frames_on_keyframe_ = 0;
  double best_last_cost_ = 0.0;
  int last_worse_ = 0;
  bool finished_ = false;
};
}  // namespace hbvs
