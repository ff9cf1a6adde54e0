// The feature registry: one row per feature. Adding a feature: its file in this folder, which
// defines a create function, plus one declaration and one row below.
#include "hbvs/feature.h"

#include <stdexcept>

namespace hbvs
{
namespace features
{
std::unique_ptr<Feature> createIntensity(const FeatureParams&, const CameraIntrinsics&);
std::unique_ptr<Feature> createHsSynth(const FeatureParams&, const CameraIntrinsics&);
std::unique_ptr<Feature> createHueSaturation(const FeatureParams&, const CameraIntrinsics&);
std::unique_ptr<Feature> createHog(const FeatureParams&, const CameraIntrinsics&);
std::unique_ptr<Feature> createPhotometric(const FeatureParams&, const CameraIntrinsics&);
}  // namespace features

const std::vector<FeatureInfo>& featureRegistry()
{
  // name, colour, histogram, default bins (the paper's), default cell overlap (measured, docs/archive/results-3f770bd.md:
  // overlapping cells widen the basin; hs_synth's, by a quarter, since its hue fade: with 0.5 it lost the
  // 20 deg view and was called converged away from the goal on retina), near-goal terms by default (not for
  // hs_synth: they settle it fast but at the 8-bit camera's rounding floor under falling light, 0.10-0.15
  // deg from the goal, and the rule calls that converged), a finer grid after a stall by default (hog's
  // 6x6 false minimum, hs_synth's quarter-overlap one on coffee, intensity's at 0.8 m; docs/archive/results-3f770bd.md), the factor on blur_sigma
  // (hog's gradients of an 8-bit image), the robust weights, from which fraction of the first cost
  // they apply and at which they stop (Tukey's near the goal for hs_synth, whose cells' law jitters
  // there; Huber's for hog from the start to 1 % of its first cost, far from the goal, where a few
  // cells that see other content turn its law away; docs/archive/results-3f770bd.md), the law's trust region [deg]
  // (hs: its first steps from far starts turn tens of degrees; docs/archive/results-3f770bd.md "a trust region on the
  // step"), the light gain below which the desired image is relit (hog and hs_synth: docs/archive/results-3f770bd.md "the desired image
  // under the current light"), the finer grid's cells each way near the goal (hs_synth, hs and hog:
  // docs/archive/results-3f770bd.md "coarse to fine") and under which light change (any for the three: the coarser grid's
  // confirmation keeps a finer minimum under another light from being called the goal), summary, factory
  static const std::vector<FeatureInfo> rows{
      {"intensity", false, true, 32, 0.5, true, true, 1.0, "none", 1.0, 0.0, 0.0, 0.0, 0, 0.02, "gray-level histogram, eqs. (7), (14)-(17)", features::createIntensity},
      {"hs_synth", true, true, 32, 0.25, false, true, 1.0, "tukey", 1e-3, 0.0, 0.0, 1.0 / 3.0, 10, 1.0, "gray image synthesised from hue and saturation, then intensity (IV-A3)",
       features::createHsSynth},
      {"hs", true, true, 8, 0.5, true, false, 1.0, "none", 1.0, 0.0, 30.0, 0.0, 10, 1.0, "joint hue-saturation histogram, 8x8 bins, eqs. (18)-(23)", features::createHueSaturation},
      {"hog", false, true, 10, 0.5, true, true, 4.0 / 3.0, "huber", 1.0, 0.01, 0.0, 1.0 / 3.0, 10, 1.0, "histogram of oriented gradients weighted by |grad I|, eqs. (24)-(32)",
       features::createHog},
      {"photometric", false, false, 0, 0.0, false, false, 1.0, "none", 1.0, 0.0, 0.0, 0.0, 0, 0.02, "baseline: the image itself, SSD, eqs. (4)-(6)", features::createPhotometric},
  };
  return rows;
}

const FeatureInfo& featureInfo(const std::string& name)
{
  for (const auto& f : featureRegistry())
    if (name == f.name)
      return f;
  std::string valid;
  for (const auto& f : featureRegistry())
    valid += (valid.empty() ? "" : ", ") + std::string(f.name);
  throw std::invalid_argument("unknown feature '" + name + "': valid are " + valid);
}

std::vector<std::string> featureNames()
{
  std::vector<std::string> out;
  for (const auto& f : featureRegistry())
    out.emplace_back(f.name);
  return out;
}

std::vector<std::string> histogramFeatureNames()
{
  std::vector<std::string> out;
  for (const auto& f : featureRegistry())
    if (f.histogram)
      out.emplace_back(f.name);
  return out;
}

bool needsColour(const std::string& type)
{
  return featureInfo(type).colour;
}

std::unique_ptr<Feature> Feature::create(const FeatureParams& params, const CameraIntrinsics& camera)
{
  params.validate();
  camera.validate();
  return featureInfo(params.type).create(params, camera);
}
}  // namespace hbvs
