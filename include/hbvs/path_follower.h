// Visual-path following for a unicycle robot (paper, section V-C): servo the rotation on a chain of
// key-frames at a fixed forward speed, one key-frame after the other. No ROS.
#pragma once

#include "hbvs/control_law.h"
#include "hbvs/feature.h"
#include "hbvs/path_localiser.h"

#include <atomic>
#include <string>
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
  /// ... but not before this long on key-frame k [s] (no skipping ahead). Times are measured on
  /// the images' stamps, so the pacing does not depend on the frame rate or on dropped frames;
  /// the time on key-frame k counts from the image that switched to it. [0, 3600]
  double min_time = 0.3;
  /// ... and after this long on key-frame k in any case [s] (0: never). Key-frames recorded at a
  /// fixed rate come at a fixed pace when the forward speed is fixed; a view that keeps matching the
  /// current key-frame (an occluder, a textureless stretch) must not stall the robot on it. [0, 3600]
  double max_time = 0.0;
  /// At the last key-frame: finished when its cost has not decreased for this long [s] (or after
  /// max_time on it). (0, 3600]
  double end_time = 1.0;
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
  /// A key-frame interval's yaw estimate feeds forward only when its confidence (YawEstimate) is
  /// at least this; below it the interval gets no feed-forward (the feedback law alone). [0, 1]
  double min_yaw_confidence = 0.5;
  /// Where the robot is on the path (PathLocaliser): at the first image (and after being lost) the
  /// whole set is searched and the follower starts at the best key-frame; while following, the
  /// key-frames k - 2 .. k + 3 are. Below this match confidence ([0, 1], PlaceMatch::confidence) the
  /// robot does not drive forward, and after kLostTime below it the follower is lost: a zero command
  /// until a view matches again. Above it the forward speed grows linearly to forward_speed at halfway
  /// to 1. 0: never lost, always full speed. [0, 1)
  double lost_confidence = 0.5;
  /// Throws std::invalid_argument naming the bad value and its range.
  void validate() const;
};

/// The yaw [rad] of the camera that took `to` relative to the one that took `from` (rotation about
/// the image's vertical axis, positive when `to` looks further left, i.e. a left turn of a
/// forward-looking camera), and how far it can be trusted.
struct YawEstimate
{
  double yaw = 0.0;
  /// In [0, 1]: the fraction of the band's four halves (upper, lower, left, right), each searched
  /// on its own, that find the band's shift (within 2 % of the width), lowered when the band's
  /// correlation peak is under 0.5 and when another shift matches nearly as well (second peak over
  /// 80 % of the peak). Low when something in view moved on its own, on a textureless, repetitive
  /// or much changed view.
  double confidence = 0.0;
  double peak = 0.0;         ///< normalised cross-correlation at the peak (whole band)
  double second_peak = 0.0;  ///< best correlation away from the peak (more than 5 % of the width)
  int agreeing_halves = 0;   ///< halves of the band that agree with the estimate
};

/// The horizontal shift dx of the central band of `to` (40 % of the width, the middle 2/3 of the
/// height) found in `from` by normalised cross-correlation, yaw = atan(dx / fx); the same search on
/// each third of the band for the confidence. Measurable range: |dx| up to 30 % of the width (about
/// 19 deg for a 60 deg field of view). Gray or BGR images of the camera's size; throws
/// std::invalid_argument otherwise.
YawEstimate estimateYaw(const cv::Mat& from, const cv::Mat& to, const CameraIntrinsics& camera);

/// Throws std::invalid_argument, naming the first bad one, unless the stamps are finite and increase.
void checkKeyframeStamps(const std::vector<double>& stamps);

/// estimateYaw between consecutive key-frames (n - 1 values).
std::vector<YawEstimate> keyframeYaws(const std::vector<cv::Mat>& keyframes, const CameraIntrinsics& camera);

/// A key-frame set checked against a camera and a feature, with the yaw estimates of its intervals:
/// the slow part of PathFollower::setKeyframes (about 0.1 s a key-frame at 640x480), which may run
/// off the image thread (prepareKeyframes is reentrant).
struct PreparedKeyframes
{
  std::vector<cv::Mat> images;   ///< as the feature needs them: gray or BGR, the camera's size
  std::vector<double> stamps;    ///< [s], increasing; may be empty without the feed-forward
  std::vector<YawEstimate> yaws; ///< interval i: key-frame i -> i + 1 (empty without the feed-forward)
  CameraIntrinsics camera;
  std::string feature;           ///< FeatureParams::type they were checked for
};

/// Progress of prepareKeyframes: `done` of `total` key-frames; `cancel` set by another thread stops
/// it (it then throws std::runtime_error).
struct PrepareProgress
{
  std::atomic<int> done{0};
  std::atomic<int> total{0};
  std::atomic<bool> cancel{false};
};

/// Checks the key-frames (non-empty, each suitable for the feature at the camera's size, a stamp
/// per key-frame when `feedforward`, stamps increasing) and estimates their yaws. Throws
/// std::invalid_argument naming the key-frame and the problem.
PreparedKeyframes prepareKeyframes(const std::vector<cv::Mat>& keyframes, const std::vector<double>& stamps,
                                   const FeatureParams& feature, const CameraIntrinsics& camera, bool feedforward,
                                   PrepareProgress* progress = nullptr);

/// PathParams::lost_confidence: this long below it [s] and the follower is lost.
constexpr double kLostTime = 0.5;
/// While following, the whole set is searched every this long [s]: a place more than 2 key-frames
/// away that matches better by kJumpMargin, unambiguously, in two searches in a row is where the robot
/// is (it was carried there, or started on a place that looks alike).
constexpr double kRecheckTime = 0.25;
constexpr double kJumpMargin = 0.05;

/// One step of the follower.
struct PathCommand
{
  double linear = 0.0;   ///< forward speed of the base [m/s]
  double angular = 0.0;  ///< yaw rate of the base [rad/s] (REP 103: counter-clockwise seen from above)
  int keyframe = 0;      ///< current key-frame index after this step
  bool switched = false; ///< this step moved on to a new key-frame
  bool finished = false; ///< the last key-frame was reached: the command is zero
  /// No key-frame matches the view with PathParams::lost_confidence (for kLostTime, or at the start):
  /// the command is zero and the follower searches the whole set each image until one does.
  bool lost = false;
  bool located = false;  ///< this step found the place on the path (the start, after being lost, or a better place elsewhere): keyframe jumped there
  PlaceMatch match;      ///< the view's best match this step (the whole set when searching, else k - 2 .. k + 3)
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
  /// restarts at key-frame 0: prepareKeyframes, then the overload below. Throws
  /// std::invalid_argument when empty, a key-frame is unsuitable or the stamps do not fit.
  void setKeyframes(const std::vector<cv::Mat>& keyframes, const std::vector<double>& stamps = {});
  /// Installs a prepared set (a few milliseconds); throws std::invalid_argument when it was
  /// prepared for another camera or feature, or lacks what the feed-forward needs.
  void setPreparedKeyframes(PreparedKeyframes prepared);
  /// Feed-forward yaw rate [rad/s] while on key-frame k.
  double feedforwardRate(int k) const { return ff_rate_.empty() ? 0.0 : ff_rate_.at(k); }
  /// Key-frame intervals whose yaw estimate was not trusted (PathParams::min_yaw_confidence).
  int untrustedIntervals() const { return untrusted_; }
  /// Starts over: the next image searches the whole set for its place (PathParams::lost_confidence).
  void reset();
  /// One image taken at `stamp` [s] (the image's time stamp: the pacing follows it): error against
  /// key-frame k (and k+1), the switch decision, then the command. A stamp earlier than the
  /// previous one (a replay started over) restarts the timers. Throws std::invalid_argument on an
  /// unsuitable image or stamp, no key-frames, or when the law has no solution (no texture in view).
  PathCommand step(const cv::Mat& image, double stamp);

  void setControl(const ControlParams& control);
  /// New feature parameters (e.g. the depth, live-tuned): the features are rebuilt, the follower
  /// keeps its key-frame and counters. Throws std::invalid_argument on bad parameters.
  void setFeatureParams(const FeatureParams& feature);
  const ControlParams& control() const { return control_; }
  const PathParams& params() const { return path_; }
  int keyframe() const { return keyframe_; }
  bool lost() const { return !located_; }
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
  /// Key-frame k becomes the current one, its timers start at `stamp`.
  void jumpTo(int k, double stamp);
  PathLocaliser localiser_;
  bool located_ = false;        // the place on the path is known (else each image searches the whole set)
  bool started_located_ = false;  // it was known once since reset() (a search after being lost: keyframe_ is the last known)
  double low_since_ = -1.0;     // stamp since which the match is below lost_confidence (-1: it is not)
  double last_search_ = 0.0;    // stamp of the last whole-set search while following
  int elsewhere_ = -1;          // the place elsewhere that matched better in the last search (-1: none)
  std::vector<double> scratch_;
  double current_cost_ = 0.0, next_cost_ = 0.0;
  int keyframe_ = 0;
  int untrusted_ = 0;
  bool started_ = false;     // a first image was seen since reset()
  double last_stamp_ = 0.0;  // of the previous image
  double entered_ = 0.0;     // stamp of the image that switched to key-frame k
  double best_last_cost_ = 0.0;
  double best_last_stamp_ = 0.0;  // last key-frame: when its cost was last at its best
  bool finished_ = false;
};
}  // namespace hbvs
