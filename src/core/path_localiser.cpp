#include "hbvs/path_localiser.h"

#include "hbvs/image_ops.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace hbvs
{
namespace
{
constexpr int kColumns = 64;  // the reduced images' width
constexpr int kAway = 2;      // a runner-up is more than this many key-frames from the best
constexpr double kAmbiguity = 0.05;
}  // namespace

void PathLocaliser::reduce(const cv::Mat& image, cv::Mat& out)
{
  if (image.size() != size_)
    throw std::invalid_argument("PathLocaliser: the view is " + std::to_string(image.cols) + "x" +
                                std::to_string(image.rows) + " but the key-frames " + std::to_string(size_.width) +
                                "x" + std::to_string(size_.height));
  toGrayFloat(image, gray_);
  const int cols = size_.width / block_, rows = size_.height / block_;
  out.create(rows, cols, CV_32FC1);
  double mean = 0.0;
  const float scale = 1.0f / static_cast<float>(block_ * block_);
  for (int v = 0; v < rows; ++v)
  {
    float* o = out.ptr<float>(v);
    std::fill(o, o + cols, 0.0f);
    for (int y = v * block_; y < (v + 1) * block_; ++y)
    {
      const float* g = gray_.ptr<float>(y);
      for (int u = 0; u < cols; ++u)
        for (int x = u * block_; x < (u + 1) * block_; ++x)
          o[u] += g[x];
    }
    for (int u = 0; u < cols; ++u)
    {
      o[u] *= scale;
      mean += o[u];
    }
  }
  if (!std::isfinite(mean))
    throw std::invalid_argument("the image contains NaN or Inf");
  const float m = static_cast<float>(mean / (static_cast<double>(rows) * cols));
  for (int v = 0; v < rows; ++v)
  {
    float* o = out.ptr<float>(v);
    for (int u = 0; u < cols; ++u)
      o[u] -= m;
  }
}

void PathLocaliser::setKeyframes(const std::vector<cv::Mat>& keyframes)
{
  if (keyframes.empty())
    throw std::invalid_argument("PathLocaliser: no key-frames");
  size_ = keyframes[0].size();
  block_ = std::max(1, size_.width / kColumns);
  if (size_.height / block_ < 4)
    throw std::invalid_argument("PathLocaliser: key-frames of " + std::to_string(size_.width) + "x" +
                                std::to_string(size_.height) + " are too small to match");
  small_.resize(keyframes.size());
  sums_.resize(keyframes.size());
  scores_.assign(keyframes.size(), 0.0);
  for (size_t k = 0; k < keyframes.size(); ++k)
  {
    if (keyframes[k].size() != size_)
      throw std::invalid_argument("PathLocaliser: key-frame " + std::to_string(k) + " is not the size of key-frame 0");
    reduce(keyframes[k], small_[k]);
    columnSums(small_[k], sums_[k]);
  }
}

void PathLocaliser::columnSums(const cv::Mat& small, cv::Mat& sums)
{
  sums.create(2, small.cols, CV_64FC1);
  double* sum = sums.ptr<double>(0);
  double* square = sums.ptr<double>(1);
  std::fill(sum, sum + small.cols, 0.0);
  std::fill(square, square + small.cols, 0.0);
  for (int v = 0; v < small.rows; ++v)
  {
    const float* p = small.ptr<float>(v);
    for (int u = 0; u < small.cols; ++u)
    {
      sum[u] += p[u];
      square[u] += static_cast<double>(p[u]) * p[u];
    }
  }
}

double PathLocaliser::correlate(int k, int& shift) const
{
  // view pixel (u, v) against key-frame pixel (u + s, v), over their overlap; the sums of each
  // image over the overlap from their column sums, the cross term pixel by pixel
  const cv::Mat& a = view_;
  const cv::Mat& b = small_[k];
  const double* a1 = view_sums_.ptr<double>(0);
  const double* a2 = view_sums_.ptr<double>(1);
  const double* b1 = sums_[k].ptr<double>(0);
  const double* b2 = sums_[k].ptr<double>(1);
  const int cols = a.cols, rows = a.rows, range = cols / 8;
  double best = -1.0;
  shift = 0;
  for (int s = -range; s <= range; ++s)
  {
    const int u0 = std::max(0, -s), u1 = std::min(cols, cols - s);
    double sa = 0.0, sb = 0.0, saa = 0.0, sbb = 0.0, sab = 0.0;
    for (int u = u0; u < u1; ++u)
    {
      sa += a1[u];
      saa += a2[u];
      sb += b1[u + s];
      sbb += b2[u + s];
    }
    for (int v = 0; v < rows; ++v)
    {
      const float* pa = a.ptr<float>(v);
      const float* pb = b.ptr<float>(v) + s;
      float r = 0.f;
      for (int u = u0; u < u1; ++u)
        r += pa[u] * pb[u];
      sab += r;
    }
    const double n = static_cast<double>(rows) * (u1 - u0);
    const double va = saa - sa * sa / n, vb = sbb - sb * sb / n;
    if (!(va > 1e-6 * n && vb > 1e-6 * n))
      continue;  // a uniform overlap: no information
    const double r = (sab - sa * sb / n) / std::sqrt(va * vb);
    if (r > best)
    {
      best = r;
      shift = s;
    }
  }
  return std::max(0.0, best);
}

int PlaceMatch::alikeFrom(int from) const
{
  int before = keyframe;
  for (int i = 0; i < alike_count; ++i)
  {
    if (alike[i] >= from)
      return alike[i];
    before = alike[i];
  }
  return before;
}

PlaceMatch PathLocaliser::match(const cv::Mat& view, int first, int last)
{
  if (small_.empty())
    throw std::invalid_argument("PathLocaliser: no key-frames set");
  reduce(view, view_);
  columnSums(view_, view_sums_);
  first = std::max(0, first);
  last = std::min(size() - 1, last);
  PlaceMatch m;
  for (int k = first; k <= last; ++k)
  {
    int shift = 0;
    scores_[k] = correlate(k, shift);
    if (scores_[k] > m.confidence || m.keyframe < 0)
    {
      m.keyframe = k;
      m.confidence = scores_[k];
      m.shift = shift;
    }
  }
  for (int k = first; k <= last; ++k)
    if (std::abs(k - m.keyframe) > kAway && (m.runner_up < 0 || scores_[k] > m.runner_up_confidence))
    {
      m.runner_up = k;
      m.runner_up_confidence = scores_[k];
    }
  m.ambiguous = m.runner_up >= 0 && m.runner_up_confidence > m.confidence - kAmbiguity;
  for (int k = first; k <= last && m.alike_count < PlaceMatch::kMaxAlike; ++k)
  {
    const bool peak = (k == first || scores_[k] >= scores_[k - 1]) && (k == last || scores_[k] >= scores_[k + 1]);
    if (peak && scores_[k] > m.confidence - kAmbiguity)
      m.alike[m.alike_count++] = k;
  }
  return m;
}

KeyframeSelector::KeyframeSelector(double min_confidence) : min_confidence_(min_confidence)
{
  if (!(min_confidence > 0.0 && min_confidence < 1.0))
    throw std::invalid_argument("KeyframeSelector: min_confidence must be in (0, 1), got " +
                                std::to_string(min_confidence));
}

void KeyframeSelector::take(const cv::Mat& image)
{
  one_.assign(1, image);
  last_.setKeyframes(one_);
  confidence_ = 1.0;
}

bool KeyframeSelector::changed(const cv::Mat& image)
{
  if (last_.size() == 0)
    return false;
  confidence_ = last_.match(image, 0, 0).confidence;
  return confidence_ < min_confidence_;
}
}  // namespace hbvs
