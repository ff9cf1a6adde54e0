// `intensity`: the gray-level histogram of each cell, eqs. (7), (14)-(17).
#include "intensity.h"

namespace hbvs
{
namespace features
{
std::unique_ptr<Feature> createIntensity(const FeatureParams& params, const CameraIntrinsics& camera)
{
  return makeHistogramFeature<IntensityModel>(params, camera);
}
}  // namespace features
}  // namespace hbvs
