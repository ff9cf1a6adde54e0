// `hs_synth`: a gray image synthesised from hue and saturation (section IV-A3), then the
// intensity pipeline.
#include "intensity.h"

namespace hbvs
{
namespace features
{
namespace
{
struct HsSynthModel : IntensityModel
{
  cv::Mat bgr_, hue_, sat_, val_;
  void prepare(const cv::Mat& work, double sigma, const FeatureParams& p, const CameraIntrinsics& cam, int)
  {
    setScale(p, cam);
    // IV-A3: I = (H + S) / 2 normalised to 0..255 (H scaled from [0, 360) to [0, 255]).
    // Hue is undefined at low saturation, where it is quantisation noise that flickers as the
    // camera moves: its term is weighted by the same C1 saturation smoothstep as hs, so gray
    // pixels give I = S / 2 and the synthesised image stays continuous.
    // The colour image is smoothed first (blurring the synthesised plane instead smears its
    // hue-wrap steps into wide ramps, which measured far worse).
    gaussianBlur(work, bgr_, sigma, tmp_, kernel_);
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
        const double w = smoothstep(s[c], p.hs_saturation_low, p.hs_saturation_high, ds);
        g[c] = static_cast<float>(0.5 * (w * h[c] * (255.0 / 360.0) + 255.0 * s[c]));
      }
    }
    centralDiff(gray_, du_, dv_);
  }
};
}  // namespace

std::unique_ptr<Feature> createHsSynth(const FeatureParams& params, const CameraIntrinsics& camera)
{
  return makeHistogramFeature<HsSynthModel>(params, camera);
}
}  // namespace features
}  // namespace hbvs
