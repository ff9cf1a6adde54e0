#include "hbvs/simulation.h"

#include <opencv2/core.hpp>

namespace hbvs
{
PositioningResult runPositioning(const Scene& scene, const CameraIntrinsics& cam, Feature& feature,
                                 const ControlParams& control, const Pose& desired, const Pose& start,
                                 const PositioningParams& params)
{
  const int type = params.image_type >= 0 ? params.image_type
                                          : (needsColour(feature.params().type) ? CV_8UC3 : CV_8UC1);
  Renderer renderer;
  cv::Mat img;
  renderer.render(scene, cam, desired, type, img);
  feature.setDesired(img);
  GantryCamera camera(start);
  std::mt19937 rng(params.seed);
  FeatureResult fr;
  PositioningResult res;
  res.initial_error = poseError(desired, start);
  int settled = 0;
  for (int k = 0; k < params.max_iterations; ++k)
  {
    renderer.render(scene, cam, camera.pose(), type, img, params.effects, k * params.dt, rng);
    feature.compute(img, fr);
    bool ok = false;
    const Twist v = computeVelocity(fr.H, fr.g, control, &ok);
    if (!v.allFinite() || (!ok && fr.g.squaredNorm() > 0.0))
    {
      res.diverged = true;
      break;
    }
    if (params.record)
    {
      res.costs.push_back(fr.cost);
      res.velocities.push_back(v);
      res.errors.push_back(poseError(desired, camera.pose()));
    }
    camera.step(v, params.dt);
    res.iterations = k + 1;
    if (params.settle_iterations > 0 && (params.stop_linear > 0.0 || params.stop_angular > 0.0))
    {
      settled = (v.head<3>().norm() < params.stop_linear && v.tail<3>().norm() < params.stop_angular) ? settled + 1 : 0;
      if (settled >= params.settle_iterations)
        break;
    }
    // The plane must stay in view: more than half of the image seeing the background means lost.
    if (cv::countNonZero(renderer.depth() > 0.f) < cam.width * cam.height / 2)
    {
      res.diverged = true;
      break;
    }
  }
  res.final_error = poseError(desired, camera.pose());
  return res;
}
}  // namespace hbvs
