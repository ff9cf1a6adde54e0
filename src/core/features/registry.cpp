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
  // name, colour, histogram, the paper's bins, summary, factory. The measured defaults of each
  // feature (cell overlap, robust weights, coarse to fine, ...) are config/features/<name>.yaml's.
  static const std::vector<FeatureInfo> rows{
      {"intensity", false, true, 32, "gray-level histogram, eqs. (7), (14)-(17)", features::createIntensity},
      {"hs_synth", true, true, 32, "gray image synthesised from hue and saturation, then intensity (IV-A3)", features::createHsSynth},
      {"hs", true, true, 8, "joint hue-saturation histogram, 8x8 bins, eqs. (18)-(23)", features::createHueSaturation},
      {"hog", false, true, 10, "histogram of oriented gradients weighted by |grad I|, eqs. (24)-(32)", features::createHog},
      {"photometric", false, false, 0, "baseline: the image itself, SSD, eqs. (4)-(6)", features::createPhotometric},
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
