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
  requireRange("min_time", min_time, 0.0, 3600.0);
  requireRange("max_time", max_time, 0.0, 3600.0);
  requireAbove("end_time", end_time, 0.0, 3600.0);
  requireRange("min_yaw_confidence", min_yaw_confidence, 0.0, 1.0);
  requireRange("lookahead", lookahead, 0.0, 10.0);
  requireRange("recording_speed", recording_speed, -5.0, 5.0);
  requireAbove("decision_cells", decision_cells, 0.0, 1.0);
  if (!(lost_confidence >= 0.0 && lost_confidence < 1.0))
    throw std::invalid_argument("lost_confidence = " + std::to_string(lost_confidence) + ": valid [0, 1)");
}

namespace
{
/// Path following uses neither the near-goal law nor the positioning convergence rule: no
/// near-goal terms (they cost a bin Jacobian per cell at every key-frame switch).
FeatureParams pathFeature(FeatureParams f)
{
  f.near_bins = false;
  return f;
}

// Normalised cross-correlation of `band` (at column x0 of `to`) along the same rows of `from`:
// the best column (sub-pixel), its value, and the best value further than `apart` columns away.
struct BandMatch
{
  double x = 0.0, peak = 0.0, second = 0.0;
};

BandMatch matchBand(const cv::Mat& from_rows, const cv::Mat& band, int apart)
{
  cv::Mat r;
  cv::matchTemplate(from_rows, band, r, cv::TM_CCOEFF_NORMED);
  cv::Point best;
  double peak = 0.0;
  cv::minMaxLoc(r, nullptr, &peak, nullptr, &best);
  BandMatch m;
  m.peak = std::isfinite(peak) ? peak : 0.0;
  m.x = best.x;
  if (best.x > 0 && best.x + 1 < r.cols)
  {
    // sub-pixel: parabola through the peak and its neighbours
    const double l = r.at<float>(0, best.x - 1), c = r.at<float>(0, best.x), rr = r.at<float>(0, best.x + 1);
    const double den = l - 2.0 * c + rr;
    if (den < 0.0)
      m.x += 0.5 * (l - rr) / den;
  }
  for (int x = 0; x < r.cols; ++x)
    if (std::abs(x - best.x) > apart && std::isfinite(r.at<float>(0, x)))
      m.second = std::max(m.second, static_cast<double>(r.at<float>(0, x)));
  return m;
}
}  // namespace

YawEstimate estimateYaw(const cv::Mat& from, const cv::Mat& to, const CameraIntrinsics& camera)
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
  if (h < 24)
    throw std::invalid_argument("estimateYaw: the image is too small");
  const int apart = std::max(2, camera.width / 20);
  const BandMatch whole = matchBand(a(cv::Rect(0, y0, camera.width, h)), b(cv::Rect(x0, y0, w, h)), apart);
  YawEstimate est;
  // The band, at x0 in `to`, was at x in `from`: the scene moved by x0 - x, to the right when the
  // camera turned left.
  const double whole_dx = x0 - whole.x;
  est.yaw = std::atan2(whole_dx, camera.fx);
  est.peak = whole.peak;
  est.second_peak = whole.second;
  // The band's upper, lower, left and right halves, each searched on its own: a rotation of the
  // camera shifts them all alike (a forward step spreads the left and right ones by a few pixels);
  // an object moving in front of the scene shifts the halves it covers differently. Halves, not
  // smaller cells: a corridor's repetitive texture fools small templates.
  const double tolerance = std::max(2.0, 0.02 * camera.width);
  const cv::Rect halves[4] = {{x0, y0, w, h / 2}, {x0, y0 + h / 2, w, h - h / 2}, {x0, y0, w / 2, h},
                              {x0 + w / 2, y0, w - w / 2, h}};
  for (const cv::Rect& q : halves)
  {
    const BandMatch m = matchBand(a(cv::Rect(0, q.y, camera.width, q.height)), b(q), apart);
    if (m.peak > 0.0 && std::abs((q.x - m.x) - whole_dx) <= tolerance)
      ++est.agreeing_halves;
  }
  // A weak correlation (a textureless or much changed view) lowers the confidence, and so does
  // another shift that matches almost as well (two motions in view: an object moving over a still
  // scene; a repetitive texture): 1 while the second peak is below 80 % of the peak, 0 at 100 %.
  const double ratio = whole.peak > 0.0 ? std::max(0.0, whole.second) / whole.peak : 1.0;
  const double distinct = std::clamp((1.0 - ratio) / 0.2, 0.0, 1.0);
  est.confidence = (est.agreeing_halves / 4.0) * std::clamp(whole.peak / 0.5, 0.0, 1.0) * distinct;
  return est;
}

void checkKeyframeStamps(const std::vector<double>& stamps)
{
  for (size_t i = 0; i < stamps.size(); ++i)
    if (!std::isfinite(stamps[i]) || (i > 0 && !(stamps[i] > stamps[i - 1])))
      throw std::invalid_argument("key-frame stamps must be finite and increase: stamp " + std::to_string(i) + " = " +
                                  std::to_string(stamps[i]) + " s" +
                                  (i > 0 ? " after " + std::to_string(stamps[i - 1]) + " s" : std::string()));
}

std::vector<YawEstimate> keyframeYaws(const std::vector<cv::Mat>& keyframes, const CameraIntrinsics& camera)
{
  std::vector<YawEstimate> out;
  for (size_t k = 0; k + 1 < keyframes.size(); ++k)
    out.push_back(estimateYaw(keyframes[k], keyframes[k + 1], camera));
  return out;
}

PreparedKeyframes prepareKeyframes(const std::vector<cv::Mat>& keyframes, const std::vector<double>& stamps,
                                   const FeatureParams& requested, const CameraIntrinsics& camera, bool feedforward,
                                   PrepareProgress* progress)
{
  const FeatureParams feature = pathFeature(requested);
  if (keyframes.empty())
    throw std::invalid_argument("the key-frame set is empty");
  if (feedforward && keyframes.size() > 1 && stamps.size() != keyframes.size())
    throw std::invalid_argument("the feed-forward needs a stamp per key-frame (" + std::to_string(keyframes.size()) +
                                " key-frames, " + std::to_string(stamps.size()) + " stamps)");
  checkKeyframeStamps(stamps);
  const std::unique_ptr<Feature> check = Feature::create(feature, camera);
  const int n = static_cast<int>(keyframes.size());
  if (progress)
    progress->total = n;
  PreparedKeyframes out;
  out.camera = camera;
  out.feature = feature.type;
  out.stamps = stamps;
  for (int i = 0; i < n; ++i)
  {
    if (progress && progress->cancel)
      throw std::runtime_error("key-frame preparation cancelled");
    try
    {
      check->checkImage(keyframes[i], "key-frame");
    }
    catch (const std::invalid_argument& e)
    {
      throw std::invalid_argument("key-frame " + std::to_string(i) + ": " + e.what());
    }
    out.images.push_back(keyframes[i].clone());
    if (feedforward && i > 0)
      out.yaws.push_back(estimateYaw(out.images[i - 1], out.images[i], camera));
    if (progress)
      progress->done = i + 1;
  }
  return out;
}

PathFollower::PathFollower(const FeatureParams& feature, const CameraIntrinsics& camera, const ControlParams& control,
                           const PathParams& path, const Pose& T_base_cam)
  : fparams_(pathFeature(feature)), camera_(camera), control_(control), path_(path)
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

void PathFollower::setFeatureParams(const FeatureParams& requested)
{
  const FeatureParams feature = pathFeature(requested);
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
  setPreparedKeyframes(prepareKeyframes(keyframes, stamps, fparams_, camera_, path_.feedforward));
}

void PathFollower::setPreparedKeyframes(PreparedKeyframes prepared)
{
  if (prepared.images.empty())
    throw std::invalid_argument("the key-frame set is empty");
  const CameraIntrinsics& c = prepared.camera;
  if (c.width != camera_.width || c.height != camera_.height || c.fx != camera_.fx || c.fy != camera_.fy ||
      c.cx != camera_.cx || c.cy != camera_.cy || prepared.feature != fparams_.type)
    throw std::invalid_argument("the key-frame set was prepared for another camera or feature: prepare it again");
  const size_t n = prepared.images.size();
  if (path_.feedforward && n > 1 && (prepared.yaws.size() != n - 1 || prepared.stamps.size() != n))
    throw std::invalid_argument("the feed-forward needs the key-frames' stamps and yaws: prepare them with it");
  keyframes_ = std::move(prepared.images);
  localiser_.setKeyframes(keyframes_);
  ff_rate_.clear();
  untrusted_ = 0;
  if (path_.feedforward && n > 1)
  {
    // Rate of key-frame interval i: yaw / time, scaled to the forward speed of the follower; 0 for
    // an interval whose yaw is not trusted (the feedback law alone turns there).
    const double rec = path_.recording_speed != 0.0 ? path_.recording_speed : path_.forward_speed;
    const double scale = rec != 0.0 ? path_.forward_speed / rec : 0.0;
    const std::vector<double>& stamps = prepared.stamps;
    std::vector<double> rate(n - 1);
    for (size_t i = 0; i + 1 < n; ++i)
    {
      const bool trusted = prepared.yaws[i].confidence >= path_.min_yaw_confidence;
      untrusted_ += trusted ? 0 : 1;
      rate[i] = trusted ? scale * prepared.yaws[i].yaw / (stamps[i + 1] - stamps[i]) : 0.0;
    }
    // On key-frame k the robot is between k - 1/2 and k + 1/2 (it moves on when k + 1 matches
    // better): the mean of the intervals before and after k.
    const int m = size();
    ff_rate_.resize(m);
    for (int k = 0; k < m; ++k)
    {
      const double before = k >= 1 ? rate[k - 1] : rate[0], after = k + 1 < m ? rate[k] : rate[m - 2];
      ff_rate_[k] = 0.5 * (before + after);
    }
  }
  reset();
}

void PathFollower::reset()
{
  keyframe_ = 0;  // the place known so far: the path's start
  started_ = false;
  finished_ = false;
  located_ = false;
  started_located_ = false;
  low_since_ = -1.0;
  elsewhere_ = -1;
  best_last_cost_ = 0.0;
  next_cost_ = 0.0;
  if (keyframes_.empty())
    return;
  feature_->setDesired(keyframes_[0]);
  if (keyframes_.size() > 1)
    next_feature_->setDesired(keyframes_[1]);
}

void PathFollower::jumpTo(int k, double stamp)
{
  keyframe_ = k;
  entered_ = stamp;
  best_last_stamp_ = stamp;
  best_last_cost_ = 0.0;
  finished_ = false;
  feature_->setDesired(keyframes_[k]);
  if (k + 1 < size())
    next_feature_->setDesired(keyframes_[k + 1]);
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

PathCommand PathFollower::step(const cv::Mat& image, double stamp)
{
  if (keyframes_.empty())
    throw std::invalid_argument("no key-frames: load a key-frame set first");
  if (!std::isfinite(stamp))
    throw std::invalid_argument("the image's stamp is not finite");
  if (!started_ || stamp < last_stamp_)
  {
    // first image, or time went back (a replay started over): the timers start here
    entered_ = stamp;
    best_last_stamp_ = stamp;
    started_ = true;
  }
  last_stamp_ = stamp;
  PathCommand cmd;
  cmd.keyframe = keyframe_;
  if (finished_)
  {
    cmd.finished = true;
    return cmd;
  }
  const int n = size();
  // Where on the path: the whole set while the place is unknown, else around the current key-frame.
  const double lost_at = path_.lost_confidence;
  cmd.match = located_ ? localiser_.match(image, keyframe_ - 2, keyframe_ + 3) : localiser_.locate(image);
  if (!located_)
  {
    if (cmd.match.confidence < lost_at || cmd.match.keyframe < 0)
    {
      cmd.lost = true;  // not on the path as far as the key-frames tell: no command
      return cmd;
    }
    located_ = true;
    low_since_ = -1.0;
    last_search_ = stamp;
    elsewhere_ = -1;
    cmd.located = true;
    // Places alike: at the start the best; once lost, the one the path so far points to, the first at
    // or after the last key-frame known
    jumpTo(cmd.match.ambiguous && started_located_ ? cmd.match.alikeFrom(keyframe_) : cmd.match.keyframe, stamp);
    started_located_ = true;
    cmd.keyframe = keyframe_;
  }
  else if (stamp - last_search_ + 1e-9 >= kRecheckTime || stamp < last_search_)
  {
    // the whole set now and then: a place elsewhere that matches clearly better, twice, is where the robot is
    last_search_ = stamp;
    const PlaceMatch around = cmd.match;
    const PlaceMatch all = localiser_.locate(image);
    const bool better = (all.keyframe < keyframe_ - 2 || all.keyframe > keyframe_ + 3) && !all.ambiguous &&
                        all.confidence > around.confidence + kJumpMargin;
    if (better && elsewhere_ >= 0 && std::abs(all.keyframe - elsewhere_) <= 2)
    {
      jumpTo(all.keyframe, stamp);
      cmd.located = true;
      cmd.keyframe = keyframe_;
      cmd.match = all;
      low_since_ = -1.0;
      elsewhere_ = -1;
    }
    else
      elsewhere_ = better ? all.keyframe : -1;
  }
  if (!cmd.located && cmd.match.confidence < lost_at)
  {
    if (low_since_ < 0.0)
      low_since_ = stamp;
    if (stamp - low_since_ + 1e-9 >= kLostTime)
    {
      located_ = false;  // the next images search the whole set
      cmd.lost = true;
      return cmd;
    }
  }
  else if (!cmd.located)
    low_since_ = -1.0;
  // the command, from none at lost_confidence to all of it halfway to 1 (a poor match slows the robot)
  const double speed = lost_at > 0.0 ? std::clamp((cmd.match.confidence - lost_at) / (0.5 * (1.0 - lost_at)), 0.0, 1.0) : 1.0;
  feature_->compute(image, current_);
  current_cost_ = trimmedCost(current_);
  const bool has_next = keyframe_ + 1 < n;
  if (has_next)
    next_feature_->compute(image, next_);
  next_cost_ = has_next ? trimmedCost(next_) : 0.0;
  // 1 ns of slack: stamps of a fixed-rate stream are multiples of a period that is not exact in binary
  const double on_keyframe = stamp - entered_ + 1e-9;
  const bool better = has_next && next_cost_ < path_.switch_ratio * current_cost_;
  const bool overdue = path_.max_time > 0.0 && on_keyframe >= path_.max_time;
  if (has_next && on_keyframe >= path_.min_time && (better || overdue))
  {
    ++keyframe_;
    entered_ = stamp;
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
    best_last_stamp_ = stamp;
  }
  cmd.keyframe = keyframe_;
  if (keyframe_ + 1 == n)
  {
    // Last key-frame: done when its cost has stopped decreasing for end_time, or, like any
    // key-frame, after max_time on it (a cost that keeps creeping down on noise must not let the
    // robot drive on).
    const double on_last = stamp - entered_ + 1e-9;
    bool done = path_.max_time > 0.0 && on_last >= path_.max_time;
    if (stamp == entered_ || current_cost_ < best_last_cost_)
    {
      best_last_cost_ = current_cost_;
      best_last_stamp_ = stamp;
    }
    else if (stamp - best_last_stamp_ + 1e-9 >= path_.end_time)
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
  // The law at the full forward speed; a poor match scales the whole command (the same path, slower)
  cmd.linear = speed * path_.forward_speed;
  cmd.angular = speed * feedforwardRate(keyframe_);
  if (g.isZero(0.0))
    return cmd;  // the image is the key-frame exactly: nothing to correct (H vanishes there too)
  if (!(h > 0.0))
    throw std::invalid_argument("the control law has no solution for this image (no texture in view?)");
  const double v = path_.forward_speed;
  const double ff = path_.compensate_forward ? J_w_.dot(H * J_v_) * v : 0.0;
  double w = feedforwardRate(keyframe_) - (control_.lambda * J_w_.dot(g) + ff) / ((1.0 + control_.mu) * h);
  if (control_.max_angular > 0.0 && std::abs(w) > control_.max_angular)
    w = std::copysign(control_.max_angular, w);
  cmd.angular = speed * w;
  return cmd;
}
}  // namespace hbvs
