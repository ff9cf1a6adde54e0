// Where on a recorded visual path a view is: the key-frame it matches best and how well, for a start
// anywhere on the path and for knowing when the robot is lost. ROS-free.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

namespace hbvs
{
/// The best match of a view among key-frames.
struct PlaceMatch
{
  int keyframe = -1;        ///< the best key-frame (-1: none searched)
  /// In [0, 1]: the normalised cross-correlation of the view and the key-frame, both reduced to 64
  /// columns and zero-mean, at the best horizontal shift within 1/8 of the width (a yaw of about
  /// 7 deg or a lateral offset); negative correlations are 0. Invariant to a global gain and bias of
  /// the light. About 0.9 and more at a key-frame's place; a view of another scene gives 0.1 to 0.4.
  double confidence = 0.0;
  int runner_up = -1;       ///< the best key-frame more than 2 key-frames away from `keyframe` (-1: none)
  double runner_up_confidence = 0.0;
  /// The runner-up matches within 0.05 of the best: two places on the path look alike (a route
  /// that passes a place twice, a repetitive corridor).
  bool ambiguous = false;
  int shift = 0;            ///< the best horizontal shift [px of the reduced image]
  /// The places that look alike: the key-frames whose match is a local peak within 0.05 of the best,
  /// in increasing order (the best among them), at most kMaxAlike.
  static constexpr int kMaxAlike = 8;
  int alike[kMaxAlike] = {};
  int alike_count = 0;
  /// Of the places alike, the first at or after key-frame `from` (else the last before it): where a
  /// robot that was at `from` most likely is.
  int alikeFrom(int from) const;
};

/// Reduces the key-frames once (setKeyframes), then matches views against any range of them.
/// Allocation-free once warm (the same image size).
class PathLocaliser
{
public:
  /// Key-frames as the path's features take them (gray or BGR, 8-bit or float, one size); throws
  /// std::invalid_argument when empty or of mixed sizes.
  void setKeyframes(const std::vector<cv::Mat>& keyframes);
  int size() const { return static_cast<int>(small_.size()); }
  /// The view's best match among key-frames [first, last] (clamped to the set). The view must have the
  /// key-frames' size; throws std::invalid_argument otherwise.
  PlaceMatch match(const cv::Mat& view, int first, int last);
  /// match over the whole set.
  PlaceMatch locate(const cv::Mat& view) { return match(view, 0, size() - 1); }

private:
  /// `image` reduced to the small size (block means of its gray levels), zero-mean.
  void reduce(const cv::Mat& image, cv::Mat& out);
  /// Per column of a reduced image: the sum of its values and of their squares (CV_64FC1, 2 x cols).
  static void columnSums(const cv::Mat& small, cv::Mat& sums);
  /// The best normalised cross-correlation of the view (view_, view_sums_) and key-frame k over the
  /// horizontal shifts, and that shift.
  double correlate(int k, int& shift) const;

  std::vector<cv::Mat> small_;  // CV_32FC1, zero-mean
  std::vector<cv::Mat> sums_;   // columnSums of each
  std::vector<double> scores_;  // match's, per key-frame
  cv::Size size_;               // of the key-frames
  int block_ = 1;               // the reduction's block [px]
  cv::Mat gray_, view_, view_sums_;  // scratch: the view reduced, its column sums
};
/// Key-frames by content: a view whose match with the last key-frame (PlaceMatch::confidence) has fallen
/// below `min_confidence` has changed enough to be one (more key-frames where the view changes fast: a
/// wall close ahead, a turn; fewer along a straight that looks the same).
class KeyframeSelector
{
public:
  /// `min_confidence` in (0, 1); throws std::invalid_argument otherwise.
  explicit KeyframeSelector(double min_confidence);
  /// `image` is the last key-frame from now on.
  void take(const cv::Mat& image);
  /// Whether `image` matches the last key-frame taken worse than min_confidence (false before any).
  bool changed(const cv::Mat& image);
  /// The last match's confidence (1 before any).
  double confidence() const { return confidence_; }

private:
  double min_confidence_;
  double confidence_ = 1.0;
  PathLocaliser last_;
  std::vector<cv::Mat> one_;
};
}  // namespace hbvs
