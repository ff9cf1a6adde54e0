#include "hbvs/path_follower.h"
#include "hbvs/check.h"

#include "hbvs/se3.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace hbvs
{
void PathParams::validate() const
{
  requireRange("forward_speed", forward_speed, -5.0, 5.0);
  requireRange("switch_ratio", switch_ratio, 0.01, 100.0);
  requireRange("min_frames", min_frames, 1, 10000);
  requireRange("max_frames", max_frames, 0, 1000000);
  requireRange("end_frames", end_frames, 1, 10000);
  requireRange("lookahead", lookahead, 0.0, 10.0);
  requireRange("recording_speed", recording_speed, -5.0, 5.0);
  requireAbove("decision_cells", decision_cells, 0.0, 1.0);
}

double estimateYaw(const cv::Mat& from, const cv::Mat& to, const CameraIntrinsics& camera)
{
  camera.validate();
  if (from.empty() || to.empty() || from.size() != to.size() || from.cols != camera.width ||
      from.rows != camera.height)
    throw std::invalid_argument("estimateYaw: the two images must be non-empty and of the camera's size");
  auto gray = [](const cv::Mat& in) {
    cv::Mat g, f;
    if (in.channels() == 3)
      cv::cvtColor(in, g, cv::COLOR_BGR2GRAY);
    else
      g = in;
    g.convertTo(f, CV_32F);
    return f;
  };
  const cv::Mat a = gray(from), b = gray(to);
  // The central band of `to` (40 % of the width, the middle 2/3 of the height) is searched along
  // the same rows of `from` by normalised cross-correlation. Phase correlation of the whole images
  // picked a wrong peak on periodic textures; the band keeps the scene far ahead, which a yaw
  // shifts and a forward step barely moves.
  const int w = std::max(8, static_cast<int>(0.4 * camera.width)), x0 = (camera.width - w) / 2;
  const int y0 = camera.height / 6, h = camera.height - 2 * y0;
  if (h < 8)
    throw std::invalid_argument("estimateYaw: the image is too small");
  cv::Mat r;
  cv::matchTemplate(a(cv::Rect(0, y0, camera.width, h)), b(cv::Rect(x0, y0, w, h)), r, cv::TM_CCOEFF_NORMED);
  cv::Point best;
  cv::minMaxLoc(r, nullptr, nullptr, nullptr, &best);
  double p = best.x;
  if (best.x > 0 && best.x + 1 < r.cols)
  {
    // sub-pixel: parabola through the peak and its neighbours
    const double l = r.at<float>(0, best.x - 1), c = r.at<float>(0, best.x), rr = r.at<float>(0, best.x + 1);
    const double den = l - 2.0 * c + rr;
    if (den < 0.0)
      p += 0.5 * (l - rr) / den;
  }
  // The band, at x0 in `to`, was at p in `from`: the scene moved by x0 - p, to the right when the
  // camera turned left.
  return std::atan2(x0 - p, camera.fx);
}

void checkKeyframeStamps(const std::vector<double>& stamps)
{
  for (size_t i = 0; i < stamps.size(); ++i)
    if (!std::isfinite(stamps[i]) || (i > 0 && !(stamps[i] > stamps[i - 1])))
      throw std::invalid_argument("key-frame stamps must be finite and increase: stamp " + std::to_string(i) + " = " +
                                  std::to_string(stamps[i]) + " s" +
                                  (i > 0 ? " after " + std::to_string(stamps[i - 1]) + " s" : std::string()));
}

std::vector<double> keyframeYaws(const std::vector<cv::Mat>& keyframes, const CameraIntrinsics& camera)
{
  std::vector<double> out;
  for (size_t k = 0; k + 1 < keyframes.size(); ++k)
    out.push_back(estimateYaw(keyframes[k], keyframes[k + 1], camera));
  return out;
}

PathFollower::PathFollower(const FeatureParams& feature, const CameraIntrinsics& camera, const ControlParams& control,
                           const PathParams& path, const Pose& T_base_cam)
  : fparams_(feature), camera_(camera), control_(control), path_(path)
{
  path_.validate();
  control_.validate();
  if (!T_base_cam.matrix().allFinite())
    throw std::invalid_argument("the camera mount T_base_cam is not finite");
  feature_ = Feature::create(fparams_, camera_);
  next_feature_ = Feature::create(fparams_, camera_);
  const Pose T_cam_base = T_base_cam.inverse();
  Twist unit = Twist::Zero();
  unit[0] = 1.0;
  J_v_ = transformTwist(T_cam_base, unit);
  unit.setZero();
  unit[5] = 1.0;
  J_w_ = transformTwist(T_cam_base, unit);
}

void PathFollower::setControl(const ControlParams& control)
{
  control.validate();
  control_ = control;
}

void PathFollower::setFeatureParams(const FeatureParams& feature)
{
  auto a = Feature::create(feature, camera_), b = Feature::create(feature, camera_);
  if (!keyframes_.empty())
  {
    a->setDesired(keyframes_[keyframe_]);
    if (keyframe_ + 1 < size())
      b->setDesired(keyframes_[keyframe_ + 1]);
  }
  fparams_ = feature;
  feature_ = std::move(a);
  next_feature_ = std::move(b);
}

void PathFollower::setKeyframes(const std::vector<cv::Mat>& keyframes, const std::vector<double>& stamps)
{
  if (keyframes.empty())
    throw std::invalid_argument("the key-frame set is empty");
  if (path_.feedforward && keyframes.size() > 1 && stamps.size() != keyframes.size())
    throw std::invalid_argument("the feed-forward needs a stamp per key-frame (" + std::to_string(keyframes.size()) +
                                " key-frames, " + std::to_string(stamps.size()) + " stamps)");
  checkKeyframeStamps(stamps);
  for (size_t i = 0; i < keyframes.size(); ++i)
  {
    try
    {
      feature_->checkImage(keyframes[i], "key-frame");
    }
    catch (const std::invalid_argument& e)
    {
      throw std::invalid_argument("key-frame " + std::to_string(i) + ": " + e.what());
    }
  }
  keyframes_.clear();
  for (const auto& k : keyframes)
    keyframes_.push_back(k.clone());
  ff_rate_.clear();
  if (path_.feedforward && keyframes_.size() > 1)
  {
    // Rate of key-frame interval i: yaw / time, scaled to the forward speed of the follower.
    const double rec = path_.recording_speed != 0.0 ? path_.recording_speed : path_.forward_speed;
    const double scale = rec != 0.0 ? path_.forward_speed / rec : 0.0;
    const std::vector<double> yaw = keyframeYaws(keyframes_, camera_);
    std::vector<double> rate(yaw.size());
    for (size_t i = 0; i < yaw.size(); ++i)
      rate[i] = scale * yaw[i] / (stamps[i + 1] - stamps[i]);
    // On key-frame k the robot is between k - 1/2 and k + 1/2 (it moves on when k + 1 matches
    // better): the mean of the intervals before and after k.
    const int n = size();
    ff_rate_.resize(n);
    for (int k = 0; k < n; ++k)
    {
      const double before = k >= 1 ? rate[k - 1] : rate[0], after = k + 1 < n ? rate[k] : rate[n - 2];
      ff_rate_[k] = 0.5 * (before + after);
    }
  }
  reset();
}

void PathFollower::reset()
{
  keyframe_ = 0;
  frames_on_keyframe_ = 0;
  finished_ = false;
  best_last_cost_ = 0.0;
  last_worse_ = 0;
  next_cost_ = 0.0;
  if (keyframes_.empty())
    return;
  feature_->setDesired(keyframes_[0]);
  if (keyframes_.size() > 1)
    next_feature_->setDesired(keyframes_[1]);
}

double PathFollower::trimmedCost(const FeatureResult& r)
{
  const int n = static_cast<int>(r.error.size());
  if (n == 0)
    return 0.0;
  scratch_.resize(n);  // no allocation after the first image
  for (int i = 0; i < n; ++i)
    scratch_[i] = std::abs(r.error[i]);
  const int keep = std::max(1, static_cast<int>(std::ceil(path_.decision_cells * n - 1e-9)));
  if (keep < n)
    std::nth_element(scratch_.begin(), scratch_.begin() + keep, scratch_.end());
  double sum = 0.0;
  for (int i = 0; i < keep; ++i)
    sum += scratch_[i];
  return sum;
}

PathCommand PathFollower::step(const cv::Mat& image)
{
  if (keyframes_.empty())
    throw std::invalid_argument("no key-frames: load a key-frame set first");
  PathCommand cmd;
  cmd.keyframe = keyframe_;
  if (finished_)
  {
    cmd.finished = true;
    return cmd;
  }
  const int n = size();
  feature_->compute(image, current_);
  current_cost_ = trimmedCost(current_);
  const bool has_next = keyframe_ + 1 < n;
  if (has_next)
    next_feature_->compute(image, next_);
  next_cost_ = has_next ? trimmedCost(next_) : 0.0;
  ++frames_on_keyframe_;
  const bool better = has_next && next_cost_ < path_.switch_ratio * current_cost_;
  const bool overdue = path_.max_frames > 0 && frames_on_keyframe_ >= path_.max_frames;
  if (has_next && frames_on_keyframe_ >= path_.min_frames && (better || overdue))
  {
    ++keyframe_;
    frames_on_keyframe_ = 0;
    cmd.switched = true;
    std::swap(feature_, next_feature_);  // it already holds key-frame k+1 as its desired image
    std::swap(current_, next_);
    current_cost_ = next_cost_;
    next_cost_ = 0.0;
    if (keyframe_ + 1 < n)
    {
      next_feature_->setDesired(keyframes_[keyframe_ + 1]);
      if (path_.lookahead > 0.0)
      {
        next_feature_->compute(image, next_);
        next_cost_ = trimmedCost(next_);
      }
    }
    best_last_cost_ = current_cost_;
    last_worse_ = 0;
  }
  cmd.keyframe = keyframe_;
  if (keyframe_ + 1 == n)
  {
    // Last key-frame: done when its cost has stopped decreasing for end_frames frames, or, like
    // any key-frame, after max_frames frames on it (a cost that keeps creeping down on noise must
    // not let the robot drive on).
    bool done = path_.max_frames > 0 && frames_on_keyframe_ >= path_.max_frames;
    if (frames_on_keyframe_ <= 1 || current_cost_ < best_last_cost_)
    {
      best_last_cost_ = current_cost_;
      last_worse_ = 0;
    }
    else if (++last_worse_ >= path_.end_frames)
      done = true;
    if (done)
    {
      finished_ = true;
      cmd.finished = true;
      return cmd;
    }
  }
  Matrix6 H = current_.H;
  Vector6 g = current_.g;
  if (path_.lookahead > 0.0 && keyframe_ + 1 < n)
  {
    H += path_.lookahead * next_.H;
    g += path_.lookahead * next_.g;
  }
  const double h = J_w_.dot(H * J_w_);
  if (!H.allFinite() || !g.allFinite())
    throw std::invalid_argument("the error or interaction matrix is not finite (NaN in the image?)");
  cmd.linear = path_.forward_speed;
  cmd.angular = feedforwardRate(keyframe_);
  if (g.isZero(0.0))
    return cmd;  // the image is the key-frame exactly: nothing to correct (H vanishes there too)
  if (!(h > 0.0))
    throw std::invalid_argument("the control law has no solution for this image (no texture in view?)");
  const double v = path_.forward_speed;
  const double ff = path_.compensate_forward ? J_w_.dot(H * J_v_) * v : 0.0;
  double w = feedforwardRate(keyframe_) - (control_.lambda * J_w_.dot(g) + ff) / ((1.0 + control_.mu) * h);
  if (control_.max_angular > 0.0 && std::abs(w) > control_.max_angular)
    w = std::copysign(control_.max_angular, w);
  cmd.angular = w;
  return cmd;
}
}  // namespace hbvs
