// `hs_synth`: a gray image synthesised from hue and saturation (section IV-A3), then the
// intensity pipeline.
#include "intensity.h"

#include <algorithm>

namespace hbvs
{
namespace features
{
namespace
{
struct HsSynthModel : IntensityModel
{
  cv::Mat bgr_, hue_, sat_, val_;
  double origin_ = 0.0;     // hue at the cut of the circle [deg]
  bool choose_ = false;     // the next prepared image is the desired one: choose origin_ from it

  void onDesired() { choose_ = true; }

  /// The centre of the least populated 10 deg hue sector of the prepared hue_ / sat_ planes
  /// (saturation-weighted, smoothed over its two neighbours): few pixels at the jump.
  double emptiestHue(const FeatureParams& p)
  {
    double hist[36] = {0};
    for (int r = 0; r < hue_.rows; ++r)
    {
      const float* h = hue_.ptr<float>(r);
      const float* s = sat_.ptr<float>(r);
      for (int c = 0; c < hue_.cols; ++c)
      {
        double ds;
        hist[std::min(35, std::max(0, static_cast<int>(h[c] / 10.0f)))] +=
            smoothstep(s[c], p.hs_saturation_low, p.hs_saturation_high, ds);
      }
    }
    int best = 0;
    double lowest = 0.0;
    for (int i = 0; i < 36; ++i)
    {
      const double m = hist[(i + 35) % 36] + hist[i] + hist[(i + 1) % 36];
      if (i == 0 || m < lowest)
      {
        lowest = m;
        best = i;
      }
    }
    return 10.0 * best + 5.0;
  }

  void prepare(const cv::Mat& work, double sigma, const FeatureParams& p, const CameraIntrinsics& cam, int)
  {
    setScale(p, cam);
    // IV-A3: I = (H + S) / 2 normalised to 0..255 (H scaled from [0, 360) to [0, 255]).
    // Hue is undefined at low saturation, where it is quantisation noise that flickers as the
    // camera moves: its term is weighted by the same C1 saturation smoothstep as hs, so gray
    // pixels give I = S / 2 and the synthesised image stays continuous.
    // The colour image is smoothed first (blurring the synthesised plane instead smears its
    // hue-wrap steps into wide ramps, which measured far worse).
    // Hue is measured from origin_ (FeatureParams::hs_synth_hue_origin), the same for the desired
    // and the current images, and fades out just before the cut (hs_synth_hue_fade).
    gaussianBlur(work, bgr_, sigma, tmp_, kernel_);
    bgrToHsv(bgr_, hue_, sat_, val_);
    if (choose_)
    {
      origin_ = p.hs_synth_hue_origin < 0.0 ? emptiestHue(p) : p.hs_synth_hue_origin;
      choose_ = false;
    }
    const float origin = static_cast<float>(origin_);
    const bool fade = p.hs_synth_hue_fade > 0.0;
    const double dark_low = darkFadeLow(val_, p.hs_synth_dark);  // hs_synth_dark (0: off)
    const bool dark = dark_low > 0.0;
    gray_.create(hue_.size(), CV_32FC1);
    for (int r = 0; r < gray_.rows; ++r)
    {
      const float* h = hue_.ptr<float>(r);
      const float* s = sat_.ptr<float>(r);
      const float* v = val_.ptr<float>(r);
      float* g = gray_.ptr<float>(r);
      for (int c = 0; c < gray_.cols; ++c)
      {
        double ds;
        const double wv = dark ? smoothstep(v[c], dark_low, kDarkFadeRise * dark_low, ds) : 1.0;
        const double w = wv * smoothstep(s[c], p.hs_saturation_low, p.hs_saturation_high, ds);
        float hue = h[c] - origin;
        if (hue < 0.0f)
          hue += 360.0f;
        // hs_synth_hue_fade: 0 at the cut from both sides, so the image is continuous there
        const double wc = fade ? smoothstep(360.0 - hue, 0.0, p.hs_synth_hue_fade, ds) : 1.0;
        g[c] = static_cast<float>(0.5 * (wc * w * hue * (255.0 / 360.0) + 255.0 * wv * s[c]));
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
