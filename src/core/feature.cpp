// The generic smoothed-histogram engine and the five features.
//
// Every histogram here is p(i) = 1/W sum_x w(x) phi(v(x) - i)   (eq. 16 / 25, 2-D for hs)
// with a per-pixel bin coordinate v(x), weight w(x) and W = sum_x w(x) (so sum_i p(i) = 1:
// Matusita's distance compares probability distributions). Differentiating (chain rule,
// eqs. 19 and 26, plus the derivative of the normaliser W):
//   dp(i)/dr = 1/W sum_x [w phi'(v-i) dv/dr + phi(v-i) dw/dr] - p(i)/W dW/dr.
// The distance of a cell, eq. (9), rho = sum_i (sqrt p(i) - sqrt p*(i))^2, has the exact derivative
//   drho/dr = sum_i g(i) dp(i)/dr,   g(i) = 1 - sqrt(p*(i) / p(i))
// which is eq. (14) without its constant factor N_c (a constant only rescales the gain).
// Substituting, the 1x6 row of a cell never needs the Nc x 6 matrix dp/dr:
//   L = 1/W sum_x [alpha(x) dv/dr + (beta(x) - gamma) dw/dr],
//   alpha = w sum_i g(i) phi'(v-i),  beta = sum_i g(i) phi(v-i),  gamma = sum_i g(i) p(i).
// So each cell costs two passes over its pixels: one for p, one for L.
//
// Per-pixel derivatives come from the optical flow constraint (OFCE): an image quantity q that
// moves with the image has dq/dt = -grad(q) . xdot with xdot = L_x v (eq. 22, normalised
// coordinates, constant depth Z). Quantities built from the image gradient (HOG) also rotate
// and scale with the local flow: d(I_x)/dt = -(I_xx xdot + I_xy ydot) - (dxdot/dx I_x + dydot/dx I_y)
// (and likewise for I_y). Eqs. (31)-(32) keep only the first bracket; we keep both, which is the
// exact derivative (without the second term the rotation about the optical axis, which turns
// every gradient, is invisible to HOG).
// Every per-pixel derivative is thus  dq/dr = a Lx + b Ly + c1 M1 + c2 M2 + c3 M3 + c4 M4  with
//   Lx, Ly the rows of eq. (22), M1 = dLx/dx, M2 = dLx/dy, M3 = dLy/dx, M4 = dLy/dy.
// Along an image row (fixed y) these are polynomials in x, so a cell's row is accumulated from a
// few scalar sums per row, folded with y at the end of the row.

#include "hbvs/feature.h"
#include "hbvs/bspline.h"
#include "hbvs/image_ops.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace hbvs
{
FeatureType featureTypeFromString(const std::string& name)
{
  if (name == "intensity")
    return FeatureType::Intensity;
  if (name == "hs_synth")
    return FeatureType::HsSynth;
  if (name == "hs")
    return FeatureType::Hs;
  if (name == "hog")
    return FeatureType::Hog;
  if (name == "photometric")
    return FeatureType::Photometric;
  throw std::invalid_argument("unknown feature '" + name + "': valid are intensity, hs_synth, hs, hog, photometric");
}

std::string toString(FeatureType type)
{
  switch (type)
  {
    case FeatureType::Intensity:
      return "intensity";
    case FeatureType::HsSynth:
      return "hs_synth";
    case FeatureType::Hs:
      return "hs";
    case FeatureType::Hog:
      return "hog";
    case FeatureType::Photometric:
      return "photometric";
  }
  return "?";
}

bool needsColour(FeatureType type)
{
  return type == FeatureType::Hs || type == FeatureType::HsSynth;
}

int defaultBins(FeatureType type)
{
  switch (type)
  {
    case FeatureType::Intensity:
    case FeatureType::HsSynth:
      return 32;
    case FeatureType::Hs:
      return 8;
    case FeatureType::Hog:
      return 10;
    case FeatureType::Photometric:
      return 0;
  }
  return 0;
}

namespace
{
void require(bool ok, const std::string& msg)
{
  if (!ok)
    throw std::invalid_argument(msg);
}
}  // namespace

void FeatureParams::validate() const
{
  if (type != FeatureType::Photometric)
    require(bins == 0 || (bins >= 2 && bins <= 256), "bins = " + std::to_string(bins) + ": valid range [2, 256] (0: paper default)");
  require(grid_rows >= 1 && grid_rows <= 64, "grid_rows = " + std::to_string(grid_rows) + ": valid range [1, 64]");
  require(grid_cols >= 1 && grid_cols <= 64, "grid_cols = " + std::to_string(grid_cols) + ": valid range [1, 64]");
  require(std::isfinite(cell_overlap) && cell_overlap >= 0.0 && cell_overlap <= 0.5,
          "cell_overlap = " + std::to_string(cell_overlap) + ": valid range [0, 0.5]");
  require(std::isfinite(depth) && depth > 0.0, "depth = " + std::to_string(depth) + " m: must be finite and > 0");
  require(std::isfinite(blur_sigma) && blur_sigma >= 0.0 && blur_sigma <= 10.0,
          "blur_sigma = " + std::to_string(blur_sigma) + " px: valid range [0, 10]");
  require(std::isfinite(hs_saturation_low) && std::isfinite(hs_saturation_high) && hs_saturation_low >= 0.0 &&
              hs_saturation_high <= 1.0 && hs_saturation_low < hs_saturation_high,
          "hs_saturation_low/high = " + std::to_string(hs_saturation_low) + "/" + std::to_string(hs_saturation_high) +
              ": need 0 <= low < high <= 1");
  require(std::isfinite(hellinger_epsilon) && hellinger_epsilon >= 0.0 && hellinger_epsilon <= 1.0,
          "hellinger_epsilon = " + std::to_string(hellinger_epsilon) + ": valid range [0, 1]");
  require(std::isfinite(hog_min_gradient) && hog_min_gradient >= 0.0,
          "hog_min_gradient = " + std::to_string(hog_min_gradient) + ": must be >= 0");
  require(std::isfinite(hog_relative_gradient) && hog_relative_gradient >= 0.0 && hog_relative_gradient < 10.0,
          "hog_relative_gradient = " + std::to_string(hog_relative_gradient) + ": valid range [0, 10)");
}

int featureBorder(const FeatureParams& params)
{
  // blur radius, +1 for first, +1 for second derivatives, +1 so that no cell touches a zeroed edge.
  return blurRadius(params.blur_sigma) + 3;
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
  if (needsColour(params_.type) && ch != 3)
    throw std::invalid_argument("feature '" + toString(params_.type) + "' needs a colour (BGR) " + what +
                                " image, got a 1-channel image: use a colour camera stream or feature intensity/hog");
  if (d == CV_32F && !cv::checkRange(image))
    throw std::invalid_argument(std::string(what) + " image contains NaN or Inf");
}

namespace
{
/// d q / dr = a Lx + b Ly + c1 M1 + c2 M2 + c3 M3 + c4 M4 (see the file comment).
struct Coef
{
  double a = 0, b = 0, c1 = 0, c2 = 0, c3 = 0, c4 = 0;
};

/// Bin index maps for one histogram axis: clamped axes fold the B-spline mass falling outside
/// [0, n) onto the end bins (so every pixel contributes exactly weight w); cyclic axes wrap.
struct Axis
{
  int n = 0;
  bool cyclic = false;
  int lut[260];  // bins -1 .. n+1 -> index
  void init(int bins, bool cyc)
  {
    n = bins;
    cyclic = cyc;
    for (int i = -1; i <= n + 1; ++i)
      lut[i + 1] = cyclic ? ((i % n) + n) % n : std::min(std::max(i, 0), n - 1);
  }
  int operator()(int i) const { return lut[i + 1]; }
};

/// Per-row sums of a cell's derivative coefficients, folded into a 6-vector.
struct RowSums
{
  double sa = 0, sax = 0, saxx = 0, sb = 0, sbx = 0;
  double sc1 = 0, sc1x = 0, sc2 = 0, sc2x = 0, sc3 = 0, sc4 = 0, sc4x = 0;
  inline void add(const Coef& c, double x)
  {
    sa += c.a;
    sax += c.a * x;
    saxx += c.a * x * x;
    sb += c.b;
    sbx += c.b * x;
  }
  inline void addFlow(const Coef& c, double x)
  {
    sc1 += c.c1;
    sc1x += c.c1 * x;
    sc2 += c.c2;
    sc2x += c.c2 * x;
    sc3 += c.c3;
    sc4 += c.c4;
    sc4x += c.c4 * x;
  }
  inline void fold(double y, double iz, Vector6& L) const
  {
    // Lx = [-iz, 0, x iz, x y, -(1 + x^2), y], Ly = [0, -iz, y iz, 1 + y^2, -x y, -x]      (eq. 22)
    // M1 = [0, 0, iz, y, -2x, 0], M2 = [0, 0, 0, x, 0, 1], M3 = [0, 0, 0, 0, -y, -1], M4 = [0, 0, iz, 2y, -x, 0]
    L[0] += -iz * sa;
    L[1] += -iz * sb;
    L[2] += iz * (sax + y * sb + sc1 + sc4);
    L[3] += y * sax + (1.0 + y * y) * sb + y * sc1 + sc2x + 2.0 * y * sc4;
    L[4] += -(sa + saxx) - y * sbx - 2.0 * sc1x - y * sc3 - sc4x;
    L[5] += y * sa - sbx + sc2 - sc3;
  }
};

inline double smoothstep(double s, double lo, double hi, double& ds)
{
  if (s <= lo)
  {
    ds = 0.0;
    return 0.0;
  }
  if (s >= hi)
  {
    ds = 0.0;
    return 1.0;
  }
  const double k = 1.0 / (hi - lo);
  const double t = (s - lo) * k;
  ds = 6.0 * t * (1.0 - t) * k;
  return t * t * (3.0 - 2.0 * t);
}

// ---------------------------------------------------------------------------------------------
// Pixel models: for pixel (r, c) they give bin coordinate(s) v1 (v2), weight w and the
// derivative coefficients of each. kJoint: 2-D histogram; kWeighted: w varies; kFlow: uses M1..M4.

/// Intensity (and hs_synth, on the synthesised plane): v = I (Nc - 1) / 255, w = 1.
struct IntensityModel
{
  static constexpr bool kJoint = false, kWeighted = false, kFlow = false;
  const cv::Mat *I, *Iu, *Iv;
  double k, kx, ky, vmax;
  inline bool value(int r, int c, double& v1, double& v2, double& w) const
  {
    v1 = std::min(std::max(k * I->ptr<float>(r)[c], 0.0), vmax);
    v2 = 0.0;
    w = 1.0;
    return true;
  }
  inline void coef(int r, int c, Coef& d1, Coef&, Coef&) const
  {
    // dI/dr = -(I_x Lx + I_y Ly), eq. (6), I_x = fx dI/du.
    d1.a = -kx * Iu->ptr<float>(r)[c];
    d1.b = -ky * Iv->ptr<float>(r)[c];
  }
};

/// Joint hue-saturation histogram: v1 = H Nh / 360 (cyclic), v2 = S (Ns - 1), w = smoothstep(S).
struct HsModel
{
  static constexpr bool kJoint = true, kWeighted = true, kFlow = false;
  const cv::Mat *H, *S, *Hu, *Hv, *Su, *Sv;
  double kh, ks, fx, fy, nh, slo, shi;
  inline bool value(int r, int c, double& v1, double& v2, double& w) const
  {
    const double s = S->ptr<float>(r)[c];
    double ds;
    w = smoothstep(s, slo, shi, ds);
    if (w <= 0.0)
      return false;
    v1 = kh * H->ptr<float>(r)[c];
    if (v1 >= nh)
      v1 -= nh;
    v2 = ks * s;
    return true;
  }
  inline void coef(int r, int c, Coef& d1, Coef& d2, Coef& dw) const
  {
    const double hu = Hu->ptr<float>(r)[c], hv = Hv->ptr<float>(r)[c];
    const double su = Su->ptr<float>(r)[c], sv = Sv->ptr<float>(r)[c];
    double ds;
    smoothstep(S->ptr<float>(r)[c], slo, shi, ds);
    // eq. (21): L_H = -(grad_x H Lx + grad_y H Ly), L_S likewise; chained through the bin maps.
    d1.a = -kh * fx * hu;
    d1.b = -kh * fy * hv;
    d2.a = -ks * fx * su;
    d2.b = -ks * fy * sv;
    dw.a = -ds * fx * su;
    dw.b = -ds * fy * sv;
  }
};

/// atan(t) for t in [0, 1], within 3e-9 rad: t > tan(pi/12) is reduced by
/// atan(t) = pi/6 + atan((sqrt(3) t - 1) / (sqrt(3) + t)) to |u| <= tan(pi/12), then the odd series
/// to u^11 (remainder < u^13 / 13). Several times faster than std::atan2, which dominated HOG.
inline double atanUnit(double t)
{
  constexpr double kTan15 = 0.26794919243112270, kSqrt3 = 1.7320508075688772;
  double base = 0.0;
  if (t > kTan15)
  {
    t = (kSqrt3 * t - 1.0) / (kSqrt3 + t);
    base = M_PI / 6.0;
  }
  const double u2 = t * t;
  return base + t * (1.0 + u2 * (-1.0 / 3 + u2 * (1.0 / 5 + u2 * (-1.0 / 7 + u2 * (1.0 / 9 - u2 / 11)))));
}

/// Unsigned orientation of the vector (x, y) in [0, pi): atan2(y, x) folded by pi. (x, y) != 0.
inline double unsignedOrientation(double y, double x)
{
  const double ax = std::abs(x), ay = std::abs(y);
  const double a = ay <= ax ? atanUnit(ay / ax) : M_PI_2 - atanUnit(ax / ay);  // angle of (|x|, |y|)
  const double th = (x >= 0.0) == (y >= 0.0) ? a : M_PI - a;
  return th >= M_PI ? th - M_PI : th;
}

/// HOG: v = theta Nc / pi with theta the unsigned orientation of the gradient, w = |grad I|.
struct HogModel
{
  static constexpr bool kJoint = false, kWeighted = true, kFlow = true;
  const cv::Mat *Iu, *Iv, *Iuu, *Iuv, *Ivv;
  double fx, fy, n, kth, gmin2;
  inline bool value(int r, int c, double& v1, double& v2, double& w) const
  {
    const double gu = Iu->ptr<float>(r)[c], gv = Iv->ptr<float>(r)[c];
    if (gu * gu + gv * gv <= gmin2)
      return false;
    const double ix = fx * gu, iy = fy * gv;
    const double th = unsignedOrientation(iy, ix);  // eq. (24), folded to [0, pi)
    v1 = kth * th;
    if (v1 >= n)
      v1 -= n;
    v2 = 0.0;
    w = std::sqrt(ix * ix + iy * iy);
    return true;
  }
  static inline void chain(double qx, double qy, double ix, double iy, double ixx, double ixy, double iyy, Coef& d)
  {
    d.a = -(qx * ixx + qy * ixy);
    d.b = -(qx * ixy + qy * iyy);
    d.c1 = -qx * ix;
    d.c3 = -qx * iy;
    d.c2 = -qy * ix;
    d.c4 = -qy * iy;
  }
  inline void coef(int r, int c, Coef& d1, Coef&, Coef& dw) const
  {
    const double ix = fx * Iu->ptr<float>(r)[c], iy = fy * Iv->ptr<float>(r)[c];
    const double ixx = fx * fx * Iuu->ptr<float>(r)[c], ixy = fx * fy * Iuv->ptr<float>(r)[c],
                 iyy = fy * fy * Ivv->ptr<float>(r)[c];
    const double g2 = ix * ix + iy * iy, g = std::sqrt(g2);
    // d theta = (I_x dI_y - I_y dI_x) / |grad|^2 (eqs. 28-29 without the division by I_x).
    chain(-kth * iy / g2, kth * ix / g2, ix, iy, ixx, ixy, iyy, d1);
    // d|grad| = (I_x dI_x + I_y dI_y) / |grad|, eq. (27).
    chain(ix / g, iy / g, ix, iy, ixx, ixy, iyy, dw);
  }
};

// ---------------------------------------------------------------------------------------------

class HistogramFeature : public Feature
{
public:
  HistogramFeature(const FeatureParams& p, const CameraIntrinsics& cam) : Feature(p, cam)
  {
    const int nb = params_.effectiveBins();
    switch (params_.type)
    {
      case FeatureType::Hs:
        ax1_.init(nb, true);
        ax2_.init(nb, false);
        nbins_ = nb * nb;
        break;
      case FeatureType::Hog:
        ax1_.init(nb, true);
        nbins_ = nb;
        break;
      default:
        ax1_.init(nb, false);
        nbins_ = nb;
    }
    border_ = featureBorder(params_);
    cells_ = cellGrid(cam.width, cam.height, params_.grid_rows, params_.grid_cols, params_.cell_overlap, border_);
    const int n = static_cast<int>(cells_.size());
    pstar_.assign(static_cast<size_t>(n) * nbins_, 0.0);
    wstar_.assign(n, 0.0);
    p_.assign(nbins_, 0.0);
    gcoef_.assign(nbins_, 0.0);
    xs_.resize(cam.width);
    ys_.resize(cam.height);
    for (int u = 0; u < cam.width; ++u)
      xs_[u] = (u - cam.cx) / cam.fx;
    for (int v = 0; v < cam.height; ++v)
      ys_[v] = (v - cam.cy) / cam.fy;
  }

  int size() const override { return static_cast<int>(cells_.size()); }

  void setDesired(const cv::Mat& image) override
  {
    checkImage(image, "desired");
    prepare(image);
    dispatch([&](const auto& m) {
      fillValues(m);
      for (size_t k = 0; k < cells_.size(); ++k)
        wstar_[k] = histogram(m, cells_[k], &pstar_[k * nbins_]);
    });
    has_desired_ = true;
  }

  void compute(const cv::Mat& image, FeatureResult& out) override
  {
    if (!has_desired_)
      throw std::invalid_argument("no desired image set");
    checkImage(image, "current");
    prepare(image);
    const int n = size();
    out.error.resize(n);
    out.L.resize(n, 6);
    out.valid_cells = 0;
    out.cost = 0.0;
    dispatch([&](const auto& m) {
      fillValues(m);
      for (int k = 0; k < n; ++k)
      {
        Vector6 row;
        double rho = cell(m, cells_[k], &pstar_[k * nbins_], wstar_[k], row, out.valid_cells);
        out.cost += rho;
        if (params_.hellinger)
        {
          // e = sqrt(rho + eps^2) - eps, de/dr = drho/dr / (2 sqrt(rho + eps^2)).
          const double eps = params_.hellinger_epsilon;
          const double s = std::sqrt(rho + eps * eps);
          row = s > 1e-12 ? Vector6(row / (2.0 * s)) : Vector6::Zero();
          rho = s - eps;
        }
        out.error[k] = rho;
        out.L.row(k) = row.transpose();
      }
    });
    out.H.noalias() = out.L.transpose() * out.L;
    out.g.noalias() = out.L.transpose() * out.error;
  }

  std::vector<double> desiredHistogram(int cell) const override
  {
    if (cell < 0 || cell >= size())
      throw std::invalid_argument("cell " + std::to_string(cell) + " out of range [0, " + std::to_string(size()) + ")");
    return std::vector<double>(pstar_.begin() + cell * nbins_, pstar_.begin() + (cell + 1) * nbins_);
  }
  const std::vector<cv::Rect>& cells() const override { return cells_; }

private:
  template <class F>
  void dispatch(F&& f)
  {
    const double fx = camera_.fx, fy = camera_.fy;
    const int nb = params_.effectiveBins();
    switch (params_.type)
    {
      case FeatureType::Intensity:
      case FeatureType::HsSynth:
      {
        const double k = (nb - 1) / 255.0;
        IntensityModel m{&gray_, &du_, &dv_, k, k * fx, k * fy, static_cast<double>(nb - 1)};
        f(m);
        break;
      }
      case FeatureType::Hs:
      {
        HsModel m{&hue_, &sat_, &hu_, &hv_, &su_, &sv_, nb / 360.0, nb - 1.0, fx, fy, static_cast<double>(nb),
                  params_.hs_saturation_low, params_.hs_saturation_high};
        f(m);
        break;
      }
      case FeatureType::Hog:
      {
        const double gmin = std::max(params_.hog_min_gradient, params_.hog_relative_gradient * mean_gradient_);
        HogModel m{&du_, &dv_, &duu_, &duv_, &dvv_, fx, fy, static_cast<double>(nb), nb / M_PI, gmin * gmin};
        f(m);
        break;
      }
      default:
        throw std::logic_error("not a histogram feature");
    }
  }

  void prepare(const cv::Mat& image)
  {
    const double sigma = params_.blur_sigma;
    switch (params_.type)
    {
      case FeatureType::Intensity:
        toGrayFloat(image, in_);
        gaussianBlur(in_, gray_, sigma, tmp_, kernel_);
        centralDiff(gray_, du_, dv_);
        break;
      case FeatureType::HsSynth:
      {
        // IV-A3: I = (H + S) / 2 normalised to 0..255 (H scaled from [0, 360) to [0, 255]).
        // Hue is undefined at low saturation, where it is quantisation noise that flickers as
        // the camera moves: its term is weighted by the same C1 saturation smoothstep as hs, so
        // gray pixels give I = S / 2 and the synthesised image stays continuous.
        // The colour image is smoothed first (blurring the synthesised plane instead smears its
        // hue-wrap steps into wide ramps, which measured far worse).
        toBgrFloat(image, in_);
        gaussianBlur(in_, bgr_, sigma, tmp_, kernel_);
        bgrToHsv(bgr_, hue_, sat_, val_);
        gray_.create(hue_.size(), CV_32FC1);
        for (int r = 0; r < gray_.rows; ++r)
        {
          const float* h = hue_.ptr<float>(r);
          const float* s = sat_.ptr<float>(r);
          float* g = gray_.ptr<float>(r);
          for (int c = 0; c < gray_.cols; ++c)
          {
            double ds;
            const double w = smoothstep(s[c], params_.hs_saturation_low, params_.hs_saturation_high, ds);
            g[c] = static_cast<float>(0.5 * (w * h[c] * (255.0 / 360.0) + 255.0 * s[c]));
          }
        }
        centralDiff(gray_, du_, dv_);
        break;
      }
      case FeatureType::Hs:
        toBgrFloat(image, in_);
        gaussianBlur(in_, bgr_, sigma, tmp_, kernel_);
        bgrToHsv(bgr_, hue_, sat_, val_);
        centralDiffCyclic(hue_, hu_, hv_, 360.f);
        centralDiff(sat_, su_, sv_);
        break;
      case FeatureType::Hog:
        toGrayFloat(image, in_);
        gaussianBlur(in_, gray_, sigma, tmp_, kernel_);
        centralDiff(gray_, du_, dv_);
        centralDiff(du_, duu_, duv_);
        centralDiff(dv_, tmp_, dvv_);  // d/du of I_v equals d/dv of I_u for these separable filters
        {
          double sum = 0.0;
          long n = 0;
          for (int r = border_; r < camera_.height - border_; ++r)
          {
            const float* gu = du_.ptr<float>(r);
            const float* gv = dv_.ptr<float>(r);
            for (int c = border_; c < camera_.width - border_; ++c, ++n)
              sum += std::sqrt(static_cast<double>(gu[c]) * gu[c] + static_cast<double>(gv[c]) * gv[c]);
          }
          mean_gradient_ = n > 0 ? sum / n : 0.0;
        }
        break;
      default:
        throw std::logic_error("not a histogram feature");
    }
  }

  /// Bin coordinates and weights of every pixel of the grid, computed once per image (the two
  /// passes of every cell, and overlapping cells, read them): w = 0 marks an ignored pixel.
  template <class M>
  void fillValues(const M& m)
  {
    vals_.create(camera_.height, camera_.width, CV_32FC3);
    for (int r = border_; r < camera_.height - border_; ++r)
    {
      float* o = vals_.ptr<float>(r);
      for (int c = border_; c < camera_.width - border_; ++c)
      {
        double v1 = 0, v2 = 0, w = 0;
        if (!m.value(r, c, v1, v2, w))
          w = 0.0;
        o[3 * c] = static_cast<float>(v1);
        o[3 * c + 1] = static_cast<float>(v2);
        o[3 * c + 2] = static_cast<float>(w);
      }
    }
  }

  /// Pass 1: p(i) = 1/W sum w phi(v - i). Returns W.
  template <class M>
  double histogram(const M& m, const cv::Rect& rc, double* p) const
  {
    std::fill(p, p + nbins_, 0.0);
    double W = 0.0;
    const int n2 = ax2_.n;
    (void)m;
    for (int r = rc.y; r < rc.y + rc.height; ++r)
    {
      const float* vr = vals_.ptr<float>(r);
      for (int c = rc.x; c < rc.x + rc.width; ++c)
      {
        const double w = vr[3 * c + 2];
        if (!(w > 0.0))
          continue;
        const double v1 = vr[3 * c], v2 = vr[3 * c + 1];
        W += w;
        const SplineWeights s1 = splineWeights(v1);
        if constexpr (M::kJoint)
        {
          const SplineWeights s2 = splineWeights(v2);
          for (int a = 0; a < 3; ++a)
          {
            double* row = p + ax1_(s1.i0 + a) * n2;
            const double wa = w * s1.w[a];
            for (int b = 0; b < 3; ++b)
              row[ax2_(s2.i0 + b)] += wa * s2.w[b];
          }
        }
        else
        {
          p[ax1_(s1.i0)] += w * s1.w[0];
          p[ax1_(s1.i0 + 1)] += w * s1.w[1];
          p[ax1_(s1.i0 + 2)] += w * s1.w[2];
        }
      }
    }
    if (W > 0.0)
    {
      const double inv = 1.0 / W;
      for (int i = 0; i < nbins_; ++i)
        p[i] *= inv;
    }
    return W;
  }

  /// Distance of one cell, eq. (9), and its 1x6 interaction row.
  template <class M>
  double cell(const M& m, const cv::Rect& rc, const double* pstar, double wstar, Vector6& L, int& valid)
  {
    L.setZero();
    double* p = p_.data();
    const double W = histogram(m, rc, p);
    // A cell whose histogram is undefined in either image (hs: no saturated pixel; hog: no
    // gradient) carries no information: zero error, zero row; counted out of valid_cells.
    if (!(W > 1e-9) || !(wstar > 1e-9))
      return 0.0;
    ++valid;
    double rho = 0.0, gamma = 0.0;
    for (int i = 0; i < nbins_; ++i)
    {
      const double sp = std::sqrt(p[i]), sq = std::sqrt(pstar[i]);
      rho += (sp - sq) * (sp - sq);
      // Empty bin: p = 0 and every phi' = 0 with it, so the term vanishes; near-empty bins stay
      // finite because dp/dr ~ sqrt(p) at the edge of the B-spline support.
      gcoef_[i] = p[i] > 1e-14 ? 1.0 - sq / sp : 0.0;
      gamma += gcoef_[i] * p[i];
    }
    const double* g = gcoef_.data();
    const double iz = 1.0 / params_.depth;
    const int n2 = ax2_.n;
    for (int r = rc.y; r < rc.y + rc.height; ++r)
    {
      RowSums rs;
      const float* vr = vals_.ptr<float>(r);
      for (int c = rc.x; c < rc.x + rc.width; ++c)
      {
        const double w = vr[3 * c + 2];
        if (!(w > 0.0))
          continue;
        const double v1 = vr[3 * c], v2 = vr[3 * c + 1];
        Coef d1, d2, dw;
        m.coef(r, c, d1, d2, dw);
        const SplineWeights s1 = splineWeights(v1);
        double alpha1 = 0, alpha2 = 0, beta = 0;
        if constexpr (M::kJoint)
        {
          const SplineWeights s2 = splineWeights(v2);
          for (int a = 0; a < 3; ++a)
          {
            const double* grow = g + ax1_(s1.i0 + a) * n2;
            for (int b = 0; b < 3; ++b)
            {
              const double gi = grow[ax2_(s2.i0 + b)];
              alpha1 += gi * s1.dw[a] * s2.w[b];
              alpha2 += gi * s1.w[a] * s2.dw[b];
              beta += gi * s1.w[a] * s2.w[b];
            }
          }
        }
        else
        {
          const double g0 = g[ax1_(s1.i0)], g1 = g[ax1_(s1.i0 + 1)], g2 = g[ax1_(s1.i0 + 2)];
          alpha1 = g0 * s1.dw[0] + g1 * s1.dw[1] + g2 * s1.dw[2];
          if constexpr (M::kWeighted)
            beta = g0 * s1.w[0] + g1 * s1.w[1] + g2 * s1.w[2];
        }
        alpha1 *= w;
        alpha2 *= w;
        Coef t;
        const double bw = beta - gamma;
        t.a = alpha1 * d1.a;
        t.b = alpha1 * d1.b;
        if constexpr (M::kJoint)
        {
          t.a += alpha2 * d2.a;
          t.b += alpha2 * d2.b;
        }
        if constexpr (M::kWeighted)
        {
          t.a += bw * dw.a;
          t.b += bw * dw.b;
        }
        const double x = xs_[c];
        rs.add(t, x);
        if constexpr (M::kFlow)
        {
          t.c1 = alpha1 * d1.c1 + bw * dw.c1;
          t.c2 = alpha1 * d1.c2 + bw * dw.c2;
          t.c3 = alpha1 * d1.c3 + bw * dw.c3;
          t.c4 = alpha1 * d1.c4 + bw * dw.c4;
          rs.addFlow(t, x);
        }
      }
      rs.fold(ys_[r], iz, L);
    }
    L /= W;
    return rho;
  }

  Axis ax1_, ax2_;
  int nbins_ = 0;
  int border_ = 0;
  std::vector<cv::Rect> cells_;
  std::vector<double> pstar_, wstar_, p_, gcoef_, xs_, ys_;
  std::vector<float> kernel_;
  cv::Mat in_, tmp_, gray_, bgr_, hue_, sat_, val_, du_, dv_, duu_, duv_, dvv_, hu_, hv_, su_, sv_;
  cv::Mat vals_;  // per pixel: v1, v2, w (CV_32FC3)
  double mean_gradient_ = 0.0;  // hog: mean |grad I| over the grid [gray levels / px]
};

// ---------------------------------------------------------------------------------------------

/// One row of the photometric interaction matrix, eq. (6): L_I = -(I_x Lx + I_y Ly) at the
/// normalised point (x, y) with inverse depth iz, for I_x, I_y in gray levels per normalised unit.
inline void photometricRow(double ix, double iy, double x, double y, double iz, double l[6])
{
  l[0] = ix * iz;
  l[1] = iy * iz;
  l[2] = -(ix * x + iy * y) * iz;
  l[3] = -ix * x * y - iy * (1.0 + y * y);
  l[4] = ix * (1.0 + x * x) + iy * x * y;
  l[5] = -ix * y + iy * x;
}

/// Photometric visual servoing, eqs. (4)-(6): e = I - I* over the usable image,
/// L_I = -(I_x Lx + I_y Ly); the control law needs only H = L^T L and L^T e, accumulated directly.
class PhotometricFeature : public Feature
{
public:
  PhotometricFeature(const FeatureParams& p, const CameraIntrinsics& cam) : Feature(p, cam)
  {
    border_ = featureBorder(params_);
    cells_ = cellGrid(cam.width, cam.height, params_.grid_rows, params_.grid_cols, 0.0, border_);
    xs_.resize(cam.width);
    for (int u = 0; u < cam.width; ++u)
      xs_[u] = (u - cam.cx) / cam.fx;
  }
  int size() const override { return static_cast<int>(cells_.size()); }
  const std::vector<cv::Rect>& cells() const override { return cells_; }

  void setDesired(const cv::Mat& image) override
  {
    checkImage(image, "desired");
    toGrayFloat(image, in_);
    gaussianBlur(in_, desired_, params_.blur_sigma, tmp_, kernel_);
    has_desired_ = true;
  }

  void compute(const cv::Mat& image, FeatureResult& out) override
  {
    if (!has_desired_)
      throw std::invalid_argument("no desired image set");
    checkImage(image, "current");
    toGrayFloat(image, in_);
    gaussianBlur(in_, gray_, params_.blur_sigma, tmp_, kernel_);
    centralDiff(gray_, du_, dv_);
    const int n = size();
    out.error.resize(n);
    out.L.resize(0, 6);
    out.valid_cells = n;
    double acc[27] = {0};  // 21 of H (upper triangle, row-major), 6 of g
    double sse = 0.0;
    long count = 0;
    const double iz = 1.0 / params_.depth, fx = camera_.fx, fy = camera_.fy;
    for (int k = 0; k < n; ++k)
    {
      const cv::Rect& rc = cells_[k];
      double cell_sse = 0.0;
      for (int r = rc.y; r < rc.y + rc.height; ++r)
      {
        const float* I = gray_.ptr<float>(r);
        const float* Is = desired_.ptr<float>(r);
        const float* gu = du_.ptr<float>(r);
        const float* gv = dv_.ptr<float>(r);
        const double y = (r - camera_.cy) / fy;
        for (int c = rc.x; c < rc.x + rc.width; ++c)
        {
          const double e = static_cast<double>(I[c]) - Is[c];
          const double ix = fx * gu[c], iy = fy * gv[c], x = xs_[c];
          double l[6];
          photometricRow(ix, iy, x, y, iz, l);
          int q = 0;
          for (int i = 0; i < 6; ++i)
          {
            for (int j = i; j < 6; ++j)
              acc[q++] += l[i] * l[j];
          }
          for (int i = 0; i < 6; ++i)
            acc[21 + i] += l[i] * e;
          cell_sse += e * e;
        }
      }
      const double npx = static_cast<double>(rc.area());
      out.error[k] = cell_sse / npx;
      sse += cell_sse;
      count += rc.area();
    }
    // Normalised by the pixel count: the law of eq. (5) is invariant to a common scale of H and g.
    const double inv = 1.0 / static_cast<double>(count);
    int q = 0;
    for (int i = 0; i < 6; ++i)
    {
      for (int j = i; j < 6; ++j)
        out.H(i, j) = out.H(j, i) = acc[q++] * inv;
      out.g[i] = acc[21 + i] * inv;
    }
    out.cost = sse * inv;
  }

private:
  int border_ = 0;
  std::vector<cv::Rect> cells_;
  std::vector<double> xs_;
  std::vector<float> kernel_;
  cv::Mat in_, tmp_, gray_, desired_, du_, dv_;
};
}  // namespace

std::unique_ptr<Feature> Feature::create(const FeatureParams& params, const CameraIntrinsics& camera)
{
  params.validate();
  camera.validate();
  if (params.type == FeatureType::Photometric)
    return std::make_unique<PhotometricFeature>(params, camera);
  return std::make_unique<HistogramFeature>(params, camera);
}

void photometricFull(const FeatureParams& params, const CameraIntrinsics& camera, const cv::Mat& image,
                     const cv::Mat& desired, Eigen::VectorXd& e, Eigen::MatrixXd& L)
{
  cv::Mat a, b, ga, gb, tmp, du, dv;
  std::vector<float> kernel;
  toGrayFloat(image, a);
  toGrayFloat(desired, b);
  gaussianBlur(a, ga, params.blur_sigma, tmp, kernel);
  gaussianBlur(b, gb, params.blur_sigma, tmp, kernel);
  centralDiff(ga, du, dv);
  const int border = featureBorder(params);
  const int W = camera.width - 2 * border, H = camera.height - 2 * border;
  e.resize(static_cast<long>(W) * H);
  L.resize(static_cast<long>(W) * H, 6);
  const double iz = 1.0 / params.depth;
  long k = 0;
  for (int r = border; r < camera.height - border; ++r)
  {
    const double y = (r - camera.cy) / camera.fy;
    for (int c = border; c < camera.width - border; ++c, ++k)
    {
      const double x = (c - camera.cx) / camera.fx;
      const double ix = camera.fx * du.at<float>(r, c), iy = camera.fy * dv.at<float>(r, c);
      e[k] = static_cast<double>(ga.at<float>(r, c)) - gb.at<float>(r, c);
      double l[6];
      photometricRow(ix, iy, x, y, iz, l);
      for (int j = 0; j < 6; ++j)
        L(k, j) = l[j];
    }
  }
}
}  // namespace hbvs
