// `hs`: the joint hue-saturation colour histogram of each cell, eqs. (18)-(23).
#include "histogram_engine.h"

#include "hbvs/image_ops.h"

namespace hbvs
{
namespace features
{
namespace
{
/// v1 = H Nh / 360 (cyclic), v2 = S (Ns - 1), w = smoothstep(S): hue is meaningless at low saturation
/// (times smoothstep(V) with hs_dark: hue and saturation are rounding noise at dark pixels).
struct HsModel
{
  static constexpr bool kJoint = true, kWeighted = true, kFlow = false, kCyclic1 = true, kCyclic2 = false,
                        kRestBin = true;
  cv::Mat tmp_, bgr_, hue_, sat_, val_, hu_, hv_, su_, sv_, vu_, vv_;
  double vlo = 0;  // darkFadeLow (hs_dark; 0: off)
  std::vector<float> kernel_;
  double kh = 0, ks = 0, fx = 0, fy = 0, nh = 0, slo = 0, shi = 0;

  void prepare(const cv::Mat& work, double sigma, const FeatureParams& p, const CameraIntrinsics& cam, int)
  {
    const int nb = p.effectiveBins();
    kh = nb / 360.0;
    ks = nb - 1.0;
    fx = cam.fx;
    fy = cam.fy;
    nh = nb;
    slo = p.hs_saturation_low;
    shi = p.hs_saturation_high;
    gaussianBlur(work, bgr_, sigma, tmp_, kernel_);
    bgrToHsv(bgr_, hue_, sat_, val_);
    centralDiffCyclic(hue_, hu_, hv_, 360.f);
    centralDiff(sat_, su_, sv_);
    vlo = darkFadeLow(val_, p.hs_dark);
    if (vlo > 0.0)
      centralDiff(val_, vu_, vv_);
  }
  inline bool value(int r, int c, double& v1, double& v2, double& w) const
  {
    const double s = sat_.ptr<float>(r)[c];
    double ds;
    w = smoothstep(s, slo, shi, ds);
    if (vlo > 0.0)
      w *= smoothstep(val_.ptr<float>(r)[c], vlo, kDarkFadeRise * vlo, ds);
    if (w <= 0.0)
      return false;
    v1 = kh * hue_.ptr<float>(r)[c];
    if (v1 >= nh)
      v1 -= nh;
    v2 = ks * s;
    return true;
  }
  inline void coef(int r, int c, Coef& d1, Coef& d2, Coef& dw) const
  {
    const double hu = hu_.ptr<float>(r)[c], hv = hv_.ptr<float>(r)[c];
    const double su = su_.ptr<float>(r)[c], sv = sv_.ptr<float>(r)[c];
    double ds, dv = 0.0;
    double ws = smoothstep(sat_.ptr<float>(r)[c], slo, shi, ds), wv = 1.0;
    if (vlo > 0.0)
      wv = smoothstep(val_.ptr<float>(r)[c], vlo, kDarkFadeRise * vlo, dv);
    // eq. (21): L_H = -(grad_x H Lx + grad_y H Ly), L_S likewise; chained through the bin maps.
    d1.a = -kh * fx * hu;
    d1.b = -kh * fy * hv;
    d2.a = -ks * fx * su;
    d2.b = -ks * fy * sv;
    dw.a = -ds * wv * fx * su;
    dw.b = -ds * wv * fy * sv;
    if (vlo > 0.0)
    {
      dw.a -= ws * dv * fx * vu_.ptr<float>(r)[c];
      dw.b -= ws * dv * fy * vv_.ptr<float>(r)[c];
    }
  }
};
}  // namespace

std::unique_ptr<Feature> createHueSaturation(const FeatureParams& params, const CameraIntrinsics& camera)
{
  return makeHistogramFeature<HsModel>(params, camera);
}
}  // namespace features
}  // namespace hbvs
