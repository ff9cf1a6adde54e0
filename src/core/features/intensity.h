// Pixel model of the gray-level histogram (eqs. 7, 14-17), shared by `intensity` and `hs_synth`
// (which only builds its gray plane differently).
#pragma once

#include "histogram_engine.h"

#include "hbvs/image_ops.h"

namespace hbvs
{
namespace features
{
/// v = I (Nc - 1) / 255, w = 1.
struct IntensityModel
{
  static constexpr bool kJoint = false, kWeighted = false, kFlow = false, kCyclic1 = false, kCyclic2 = false,
                        kRestBin = false;
  cv::Mat tmp_, gray_, du_, dv_;
  std::vector<float> kernel_;
  double k = 0, kx = 0, ky = 0, vmax = 0;

  /// The constants of the bin map; `gray_`, `du_`, `dv_` hold the prepared planes.
  void setScale(const FeatureParams& p, const CameraIntrinsics& cam)
  {
    const int nb = p.effectiveBins();
    k = (nb - 1) / 255.0;
    kx = k * cam.fx;
    ky = k * cam.fy;
    vmax = nb - 1;
  }
  void prepare(const cv::Mat& work, double sigma, const FeatureParams& p, const CameraIntrinsics& cam, int)
  {
    setScale(p, cam);
    gaussianBlur(work, gray_, sigma, tmp_, kernel_);
    centralDiff(gray_, du_, dv_);
  }
  inline bool value(int r, int c, double& v1, double& v2, double& w) const
  {
    v1 = std::min(std::max(k * gray_.ptr<float>(r)[c], 0.0), vmax);
    v2 = 0.0;
    w = 1.0;
    return true;
  }
  inline void coef(int r, int c, Coef& d1, Coef&, Coef&) const
  {
    // dI/dr = -(I_x Lx + I_y Ly), eq. (6), I_x = fx dI/du.
    d1.a = -kx * du_.ptr<float>(r)[c];
    d1.b = -ky * dv_.ptr<float>(r)[c];
  }
};
}  // namespace features
}  // namespace hbvs
