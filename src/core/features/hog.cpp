// `hog`: the histogram of (unsigned) gradient orientations weighted by the gradient norm,
// eqs. (24)-(32), with the exact derivative of the gradient (see histogram_engine.h).
#include "histogram_engine.h"

#include "hbvs/image_ops.h"

namespace hbvs
{
namespace features
{
namespace
{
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

/// v = theta Nc / pi with theta the unsigned orientation of the gradient, w = |grad I|.
struct HogModel
{
  static constexpr bool kJoint = false, kWeighted = true, kFlow = true, kCyclic1 = true, kCyclic2 = false,
                        kRestBin = false;
  cv::Mat tmp_, gray_, du_, dv_, duu_, duv_, dvv_;
  std::vector<float> kernel_;
  double fx = 0, fy = 0, n = 0, kth = 0, gmin2 = 0;

  void prepare(const cv::Mat& work, double sigma, const FeatureParams& p, const CameraIntrinsics& cam, int border)
  {
    gaussianBlur(work, gray_, sigma, tmp_, kernel_);
    centralDiff(gray_, du_, dv_);
    centralDiff(du_, duu_, duv_);
    centralDiff(dv_, tmp_, dvv_);  // d/du of I_v equals d/dv of I_u for these separable filters
    // The gradient threshold is relative to the image's mean gradient norm, so that a global
    // illumination gain does not change which pixels count.
    double sum = 0.0;
    long count = 0;
    for (int r = border; r < cam.height - border; ++r)
    {
      const float* gu = du_.ptr<float>(r);
      const float* gv = dv_.ptr<float>(r);
      for (int c = border; c < cam.width - border; ++c, ++count)
        sum += std::sqrt(static_cast<double>(gu[c]) * gu[c] + static_cast<double>(gv[c]) * gv[c]);
    }
    const double mean_gradient = count > 0 ? sum / count : 0.0;
    const int nb = p.effectiveBins();
    fx = cam.fx;
    fy = cam.fy;
    n = nb;
    kth = nb / M_PI;
    const double gmin = std::max(p.hog_min_gradient, p.hog_relative_gradient * mean_gradient);
    gmin2 = gmin * gmin;
  }
  inline bool value(int r, int c, double& v1, double& v2, double& w) const
  {
    const double gu = du_.ptr<float>(r)[c], gv = dv_.ptr<float>(r)[c];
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
    const double ix = fx * du_.ptr<float>(r)[c], iy = fy * dv_.ptr<float>(r)[c];
    const double ixx = fx * fx * duu_.ptr<float>(r)[c], ixy = fx * fy * duv_.ptr<float>(r)[c],
                 iyy = fy * fy * dvv_.ptr<float>(r)[c];
    const double g2 = ix * ix + iy * iy, g = std::sqrt(g2);
    // d theta = (I_x dI_y - I_y dI_x) / |grad|^2 (eqs. 28-29 without the division by I_x).
    chain(-kth * iy / g2, kth * ix / g2, ix, iy, ixx, ixy, iyy, d1);
    // d|grad| = (I_x dI_x + I_y dI_y) / |grad|, eq. (27).
    chain(ix / g, iy / g, ix, iy, ixx, ixy, iyy, dw);
  }
};
}  // namespace

std::unique_ptr<Feature> createHog(const FeatureParams& params, const CameraIntrinsics& camera)
{
  return makeHistogramFeature<HogModel>(params, camera);
}
}  // namespace features
}  // namespace hbvs
