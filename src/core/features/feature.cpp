// What every feature shares: its parameters, the cell grid, the input checks and the desired image
// under the current light (relight).
#include "hbvs/check.h"
#include "hbvs/feature.h"
#include "hbvs/image_ops.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace hbvs
{
namespace
{
// The blur a pyramid level may take of the feature's [px]: blur_sigma, not effectiveBlur, so that
// every feature works at the same resolution and one with blur_scale > 1 smooths more there
// (workBlur); one with blur_scale < 1 must not get a level that blurs more than it asks.
double levelBlur(const FeatureParams& params)
{
  return std::min(params.blur_sigma, params.effectiveBlur());
}
}  // namespace

void FeatureParams::validate() const
{
  const FeatureInfo& info = featureInfo(type);  // throws naming the valid features
  if (info.histogram)
    require(bins == 0 || (bins >= 2 && bins <= 256), "bins = " + std::to_string(bins) + ": valid range [2, 256] (0: paper default)");
  require(interaction_depth == "constant" || interaction_depth == "desired" || interaction_depth == "current",
          "interaction_depth = " + interaction_depth + ": valid constant, desired, current");
  requireRange("grid_rows", grid_rows, 1, 64);
  requireRange("grid_cols", grid_cols, 1, 64);
  requireRange("refine_rows", refine_rows, 0, 64, "(0: off)");
  requireRange("refine_cols", refine_cols, 0, 64, "(0: off)");
  requireRange("refine_light", refine_light, 0.0, 10.0);
  requireRange("cell_overlap", cell_overlap, 0.0, 0.5);
  requireAbove("depth", depth, 0.0, 1e6, "m");
  requireRange("blur_sigma", blur_sigma, 0.0, 32.0, "px");
  requireAbove("blur_scale", blur_scale, 0.0, 4.0);
  requireRange("hs_saturation_low", hs_saturation_low, 0.0, 1.0);
  requireRange("hs_saturation_high", hs_saturation_high, 0.0, 1.0);
  require(hs_synth_hue_origin == -1.0 || (hs_synth_hue_origin >= 0.0 && hs_synth_hue_origin < 360.0),
          "hs_synth_hue_origin = " + showNumber(hs_synth_hue_origin) + ": valid -1 (automatic) or [0, 360) deg");
  requireRange("hs_dark", hs_dark, 0.0, 0.3);
  requireRange("hs_synth_dark", hs_synth_dark, 0.0, 0.3);
  requireRange("hs_synth_hue_fade", hs_synth_hue_fade, 0.0, 180.0, "deg");
  require(hs_saturation_low < hs_saturation_high, "hs_saturation_low/high = " + showNumber(hs_saturation_low) + "/" +
                                                      showNumber(hs_saturation_high) + ": need low < high");
  requireRange("hellinger_epsilon", hellinger_epsilon, 0.0, 1.0);
  requireRange("hog_min_gradient", hog_min_gradient, 0.0, 255.0, "gray levels/px");
  requireRange("hog_relative_gradient", hog_relative_gradient, 0.0, 10.0);
  requireRange("pyramid_level", pyramid_level, -1, 4);
  robustType(robust);  // throws naming the valid names
  require(robust == "none" || info.histogram,
          "robust = " + robust + ": the robust weights are the cells' (histogram features); photometric has no cells: set robust: none");
  if (robust_c != -1.0)
    requireAbove("robust_c", robust_c, 0.0, 100.0);
  requireAbove("robust_engage", robust_engage, 0.0, 1.0);
  requireRange("robust_release", robust_release, 0.0, 1.0, "(0: the weights to the end)");
  if (robust_release > 0.0 && !(robust_release < robust_engage))
    throw std::invalid_argument("robust_release = " + showNumber(robust_release) + " must be below robust_engage (" +
                                showNumber(robust_engage) + "): the weights would stop before they start");
  requireRange("relight", relight, 0.0, 1.0, "(0: off)");
  if (esm && desired_bins)
    require(false, "esm and desired_bins exclude each other: choose one interaction matrix");
  if (pyramid_level >= 0)
  {
    const double v = pyramidVariance(pyramid_level);
    const double b = levelBlur(*this);
    require(b * b >= v - 1e-12, "pyramid_level = " + std::to_string(pyramid_level) + " blurs by " +
                                    showNumber(std::sqrt(v)) + " px already: blur_sigma (x blur_scale: " +
                                    showNumber(b) + " px) must be at least that, or choose a lower level (-1: automatic)");
  }
}

int pyramidLevel(const FeatureParams& params, int width, int height)
{
  if (params.pyramid_level >= 0)
    return params.pyramid_level;
  const double b = levelBlur(params), s2 = b * b;
  int level = 0;
  for (int l = 1; l <= 4; ++l)
  {
    const double rest = s2 - pyramidVariance(l);
    if (!(rest > 0.0 && std::sqrt(rest) / std::pow(2.0, l) >= kMinWorkBlur))
      continue;
    // ... and cells of at least kMinAutoCell px inside the border at that level
    CameraIntrinsics size;
    size.width = width;
    size.height = height;
    const CameraIntrinsics at = pyramidIntrinsics(size, l);
    const int b = featureBorder(params, l);
    if ((at.width - 2 * b) / params.grid_cols >= kMinAutoCell && (at.height - 2 * b) / params.grid_rows >= kMinAutoCell)
      level = l;
  }
  return level;
}

double workBlur(const FeatureParams& params, int level)
{
  const double b = params.effectiveBlur();
  return std::sqrt(std::max(0.0, b * b - pyramidVariance(level))) /
         std::pow(2.0, level);
}

CameraIntrinsics pyramidIntrinsics(const CameraIntrinsics& camera, int level)
{
  CameraIntrinsics c = camera;
  for (int l = 0; l < level; ++l)
  {
    c.fx *= 0.5;
    c.fy *= 0.5;
    c.cx *= 0.5;
    c.cy *= 0.5;
    c.width = (c.width + 1) / 2;
    c.height = (c.height + 1) / 2;
  }
  return c;
}

int robustType(const std::string& name)
{
  if (name == "none")
    return 0;
  if (name == "tukey")
    return 1;
  if (name == "huber")
    return 2;
  throw std::invalid_argument("robust = " + name + ": valid none, tukey, huber, auto (the feature's)");
}

void robustCellWeights(int type, double c, const double* d, const char* valid, int n, double* w, double* scratch)
{
  int m = 0;
  for (int k = 0; k < n; ++k)
    if (valid[k])
      scratch[m++] = d[k];
  if (type == 0 || m < 3)
  {
    for (int k = 0; k < n; ++k)
      w[k] = valid[k] ? 1.0 : 0.0;
    return;
  }
  const auto median = [&](int count) {
    double* mid = scratch + count / 2;
    std::nth_element(scratch, mid, scratch + count);
    double v = *mid;
    if (count % 2 == 0)
      v = 0.5 * (v + *std::max_element(scratch, mid));
    return v;
  };
  const double med = median(m);
  m = 0;
  for (int k = 0; k < n; ++k)
    if (valid[k])
      scratch[m++] = std::abs(d[k] - med);
  const double scale = std::max(1.4826 * median(m), kRobustScaleFloor * med);
  const double cut = c * scale;
  for (int k = 0; k < n; ++k)
  {
    if (!valid[k])
    {
      w[k] = 0.0;
      continue;
    }
    // a scale of 0 (every other cell at exactly the median distance, e.g. 0 at the goal): any cell
    // above it is infinitely far out
    const double u = cut > 0.0 ? (d[k] - med) / cut : (d[k] > med ? HUGE_VAL : 0.0);
    if (u <= 0.0)
      w[k] = 1.0;
    else if (type == 1)
      w[k] = u < 1.0 ? (1.0 - u * u) * (1.0 - u * u) : 0.0;
    else
      w[k] = u > 1.0 ? 1.0 / u : 1.0;  // 0 for an infinite u
  }
}

int FeatureParams::effectiveBins() const
{
  return bins > 0 ? bins : featureInfo(type).default_bins;
}

FeatureParams stallRegrid(const FeatureParams& params)
{
  FeatureParams p = params;
  ++p.grid_rows;
  ++p.grid_cols;
  p.stall_regrid = false;
  if (params.robust_release > 0.0)
    p.robust = "none";  // the run is past the weights' part of it (FeatureParams::robust_release)
  return p;
}

bool FeatureParams::refines() const
{
  return refine_rows > 0 && refine_cols > 0 && (refine_rows > grid_rows || refine_cols > grid_cols);
}

namespace
{
/// The robust weights of a grid that starts near the goal (refineGrid, confirmGrid): those that
/// release far from the goal (robust_release) are off; those that engage near it apply from its first
/// frame on.
void weightsNearTheGoal(const FeatureParams& from, FeatureParams& p)
{
  if (from.robust == "none")
    return;
  if (from.robust_release > 0.0)
    p.robust = "none";  // the run is past the weights' part of it (FeatureParams::robust_release)
  else
    p.robust_engage = 1.0;
}
}  // namespace

FeatureParams refineGrid(const FeatureParams& params)
{
  FeatureParams p = params;
  p.grid_rows = std::max(params.grid_rows, params.refine_rows);
  p.grid_cols = std::max(params.grid_cols, params.refine_cols);
  p.refine_rows = p.refine_cols = 0;
  weightsNearTheGoal(params, p);
  return p;
}

double FeatureParams::effectiveRobustC() const
{
  if (robust_c > 0.0)
    return robust_c;
  return robust == "huber" ? 1.345 : 4.685;  // the estimators' usual (95 % efficiency)
}

double FeatureParams::effectiveBlur() const
{
  return blur_sigma * blur_scale;
}

int featureBorder(const FeatureParams& params, int level)
{
  // blur radius, +1 for first, +1 for second derivatives, +1 so that no cell touches a zeroed edge.
  return blurRadius(workBlur(params, level)) + 3;
}
std::vector<cv::Rect> cellGrid(int width, int height, int rows, int cols, double overlap, int border)
{
  const int uw = width - 2 * border, uh = height - 2 * border;
  require(uw >= 3 * cols && uh >= 3 * rows,
          "image " + std::to_string(width) + "x" + std::to_string(height) + " is too small for a " +
              std::to_string(cols) + "x" + std::to_string(rows) + " grid (each cell needs >= 3x3 px inside a " +
              std::to_string(border) + " px border)");
  std::vector<cv::Rect> cells;
  cells.reserve(rows * cols);
  for (int r = 0; r < rows; ++r)
  {
    const double y0 = border + static_cast<double>(uh) * r / rows, y1 = border + static_cast<double>(uh) * (r + 1) / rows;
    const double oy = overlap * (y1 - y0);
    for (int c = 0; c < cols; ++c)
    {
      const double x0 = border + static_cast<double>(uw) * c / cols, x1 = border + static_cast<double>(uw) * (c + 1) / cols;
      const double ox = overlap * (x1 - x0);
      const int ix0 = std::max(border, static_cast<int>(std::lround(x0 - ox)));
      const int ix1 = std::min(width - border, static_cast<int>(std::lround(x1 + ox)));
      const int iy0 = std::max(border, static_cast<int>(std::lround(y0 - oy)));
      const int iy1 = std::min(height - border, static_cast<int>(std::lround(y1 + oy)));
      cells.emplace_back(ix0, iy0, ix1 - ix0, iy1 - iy0);
    }
  }
  return cells;
}
Feature::Feature(const FeatureParams& params, const CameraIntrinsics& camera) : params_(params), camera_(camera)
{
  params_.validate();
  camera_.validate();
  colour_ = needsColour(params_.type);
  level_ = hbvs::pyramidLevel(params_, camera_.width, camera_.height);
  work_sigma_ = workBlur(params_, level_);
  work_ = pyramidIntrinsics(camera_, level_);
  work_.validate();
}

namespace
{
/// FeatureParams::relight: the desired image is relit again once the light gain has moved by more
/// than this fraction (at 10 % light, 0.1 gray levels at the top of the range: the rounding's
/// pattern is the same)
constexpr double kRelightTolerance = 0.005;
/// ... and, once relit, stays relit up to this factor above FeatureParams::relight's gain
constexpr double kRelightHysteresis = 1.05;

/// The sum of an image's channel means: lightGain's measure of its light.
double meanLevel(const cv::Mat& image)
{
  const cv::Scalar m = cv::mean(image);
  return m[0] + m[1] + m[2];
}
}  // namespace

void relightImage(const cv::Mat& desired, double gain, bool rounds, cv::Mat& out)
{
  if (!rounds)
  {
    desired.convertTo(out, CV_32F, gain);  // a float camera: no rounding
    cv::min(out, 255.0, out);
    return;
  }
  if (desired.depth() != CV_8U || !(gain > 0.0 && gain < 1.0))
  {
    desired.convertTo(out, CV_8U, gain);  // a float desired image: its values are the scene's
    return;
  }
  // An 8-bit desired image says the scene's value lies within +-0.5 of it; the camera under this
  // light rounds gain x that value. Its expectation over the interval, [a, b] = gain x (I -+ 0.5), is
  // m = round(a), or m + the share of the interval past m + 0.5 (a width below 1: one boundary at most).
  out.create(desired.size(), CV_MAKETYPE(CV_32F, desired.channels()));
  const int n = desired.cols * desired.channels();
  for (int r = 0; r < desired.rows; ++r)
  {
    const uchar* d = desired.ptr<uchar>(r);
    float* o = out.ptr<float>(r);
    for (int i = 0; i < n; ++i)
    {
      const double a = gain * (d[i] - 0.5), b = gain * (d[i] + 0.5);
      const double m = std::floor(a + 0.5), c = m + 0.5;
      o[i] = static_cast<float>(b <= c ? m : m + (b - c) / (b - a));
    }
  }
}

void Feature::setDesired(const cv::Mat& image)
{
  checkImage(image, "desired");
  loadDesired(image);
  has_desired_ = true;
  light_ = 1.0;
  if (params_.relight > 0.0)
  {
    image.copyTo(desired_image_);
    desired_level_ = meanLevel(image);
  }
  restart();
}

void Feature::compute(const cv::Mat& image, FeatureResult& out)
{
  if (!has_desired_)
    throw std::invalid_argument("no desired image set");
  checkImage(image, "current");
  followLight(image);
  computeFeature(image, out);
}

void Feature::followLight(const cv::Mat& image)
{
  const double below = params_.relight;
  if (!(below > 0.0) || !(desired_level_ > 0.0))
    return;
  const double g = meanLevel(image) / desired_level_;  // lightGain(desired, image), the desired's mean kept
  // Relit below the gain `below` (and, once relit, up to kRelightHysteresis x it, so that a gain
  // about the threshold does not reload every frame); the desired image itself above.
  const double limit = light_ < 1.0 ? below * kRelightHysteresis : below;
  const double target = g > 0.0 && g < limit ? g : 1.0;
  if (std::abs(target / light_ - 1.0) <= kRelightTolerance)
    return;
  light_ = target;
  if (target == 1.0)
  {
    loadDesired(desired_image_);
    return;
  }
  relightImage(desired_image_, target, image.depth() == CV_8U, relit_);
  loadDesired(relit_);
}

const cv::Mat& Feature::workImage(const cv::Mat& image)
{
  int l = 0;
  if (level_ > 0 && image.depth() == CV_8U && (colour_ || image.channels() == 1))
  {
    // 8-bit input of the feature's channels: the first level straight from the bytes (pyrDown8u,
    // the same bits as converting first), which reads a quarter of the memory.
    pyrDown8u(image, pyr_[1], pyr_tmp_[0]);  // (level 0's scratch: the float path does not run)
    l = 1;
  }
  else if (colour_)
    toBgrFloat(image, pyr_[0]);
  else
    toGrayFloat(image, pyr_[0]);
  for (; l < level_; ++l)
    pyrDownFloat(pyr_[l], pyr_[l + 1], pyr_tmp_[l]);  // a scratch buffer per level: no reallocation
  return pyr_[level_];
}
void Feature::setDepth(const cv::Mat& depth, bool desired)
{
  cv::Mat& iz = desired ? iz_desired_ : iz_;
  cv::Mat& izx = desired ? izx_desired_ : izx_;
  cv::Mat& izy = desired ? izy_desired_ : izy_;
  if (depth.empty())
  {
    iz.release();
    izx.release();
    izy.release();
    if (!desired)
      depth_missing_ = 0;
    return;
  }
  if (depth.cols != camera_.width || depth.rows != camera_.height)
    throw std::invalid_argument("depth image is " + std::to_string(depth.cols) + "x" + std::to_string(depth.rows) +
                                " but the camera is " + std::to_string(camera_.width) + "x" +
                                std::to_string(camera_.height) + ": register the depth to the colour camera");
  const int missing = inverseDepthAtLevel(depth, level_, cv::Size(work_.width, work_.height), 1.0 / params_.depth, iz);
  if (depthGradient())
  {
    centralDiff(iz, izx, izy);  // per pixel of the level: d iz / du, d iz / dv ...
    izx *= work_.fx;            // ... in normalised coordinates: d / dx = fx d / du
    izy *= work_.fy;
  }
  if (!desired)
    depth_missing_ = missing;
}

void Feature::checkImage(const cv::Mat& image, const char* what) const
{
  if (image.empty())
    throw std::invalid_argument(std::string(what) + " image is empty");
  if (image.cols != camera_.width || image.rows != camera_.height)
    throw std::invalid_argument(std::string(what) + " image is " + std::to_string(image.cols) + "x" +
                                std::to_string(image.rows) + " but the camera is " + std::to_string(camera_.width) +
                                "x" + std::to_string(camera_.height) + ": use images of the camera's size");
  const int d = image.depth(), ch = image.channels();
  if ((d != CV_8U && d != CV_32F) || (ch != 1 && ch != 3))
    throw std::invalid_argument(std::string(what) + " image must be 8-bit or float with 1 or 3 channels (got depth " +
                                std::to_string(d) + ", " + std::to_string(ch) + " channels)");
  if (colour_ && ch != 3)
    throw std::invalid_argument("feature '" + params_.type + "' needs a colour (BGR) " + what +
                                " image, got a 1-channel image: use a colour camera stream or feature intensity/hog");
  if (d == CV_32F && !cv::checkRange(image))
    throw std::invalid_argument(std::string(what) + " image contains NaN or Inf");
}

double lightGain(const cv::Mat& desired, const cv::Mat& current)
{
  const double sd = meanLevel(desired), sc = meanLevel(current);
  return sd > 0.0 ? sc / sd : 1.0;
}

}  // namespace hbvs
