// hbvs_study's default protocol for the tests that reproduce it: its view (200x150, 60 deg, chelsea.png
// on a 0.4 m plane at 10 cm), feature, law and run; and the two configurations that pin a mechanism
// found on the paper's cost (paperHs, noRefine).
#pragma once

#include "hbvs/sim/simulation.h"
#include "test_helpers.h"

#include <cmath>
#include <string>

namespace hbvs_test
{
using namespace hbvs;
/// hbvs_study's default scene: chelsea.png on a 0.4 m plane, one texel per pixel of a 200 px wide,
/// 60 deg camera at `depth` (black background); `width` [m] and `pixels` for other views.
inline Scene studyScene(double depth, const std::string& texture = "chelsea.png", double width = 0.4, int pixels = 200)
{
  Scene s;
  s.planes.push_back(makePlane(hbvs_test::dataDir() + "/textures/" + texture, width, 0.0, Pose::Identity(),
                               pixels / (2.0 * depth * std::tan(30.0 * hbvs_test::kDeg)), 1.0));
  return s;
}

/// hbvs_study's default view: its camera (200x150, 60 deg) 10 cm in front of studyScene's plane.
struct StudyView
{
  double depth = 0.1;
  CameraIntrinsics cam = CameraIntrinsics::fromFov(200, 150, 60.0);
  Scene scene = studyScene(0.1);
  Pose desired = poseFromXyzRpy(0, 0, -0.1, 0, 0, 0);
};

/// ... and its feature: `type` at that depth, blur 1.5 px, its own measured defaults (config/features/).
inline FeatureParams studyFeature(const std::string& type)
{
  FeatureParams fp = ownFeature(type);
  fp.depth = 0.1;
  fp.blur_sigma = 1.5;
  return fp;
}

/// hs's histogram as eq. (18) writes it: normalised over the saturated pixels, without the colourless
/// share's bin (hs_achromatic) and the dark pixels' fade (hs_dark). The tests of the law's and the
/// rule's mechanisms below were found on that cost; with the defaults hs converges in several of them
/// without the mechanism (docs/results.md "hs's colourless share"), so they pin it.
inline FeatureParams paperHs(FeatureParams fp)
{
  fp.hs_achromatic = false;
  fp.hs_dark = 0.0;
  return fp;
}

/// The configured grid to the end, without the finer grid near the goal (FeatureParams::refine_rows,
/// refine_cols): the tests of the law's and the rule's mechanisms below were found on the 6x6 cost,
/// where the finer grid (since) often reaches the goal without the mechanism, so they pin it.
inline FeatureParams noRefine(FeatureParams fp)
{
  fp.refine_rows = fp.refine_cols = 0;
  return fp;
}

/// hbvs_study's default law (gain 10, the paper's mu 1e-3, the adaptive damping, the per-bin law
/// below 0.1 % of the first cost, until 1 %, or below 1 % where the cost stopped falling and the
/// per-bin step says the goal is near, the feature's trust region) ...
inline ControlParams studyLaw(const std::string& type)
{
  ControlParams cp;
  cp.lambda = 10.0;
  cp.mu = 1e-3;
  cp.damping.adaptive = true;
  cp.near_switch = 1e-3;
  cp.near_release = 10.0;
  cp.near_step_switch = 0.01;
  cp.near_linear = 2e-3;
  cp.near_angular = 0.5 * hbvs_test::kDeg;
  cp.trust_angular = ownTrust(type);
  cp.saturation_damping = true;
  cp.model_memory = 0.75;
  return cp;
}

/// ... and its run: 400 iterations at most, stopped at the rule's verdict.
inline PositioningParams studyRun()
{
  PositioningParams pp;
  pp.max_iterations = 400;
  pp.stop_when_settled = true;
  return pp;
}
}  // namespace hbvs_test
