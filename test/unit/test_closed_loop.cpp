// Closed loop in process: renderer + feature + LM law + free-flying camera. Every feature must
// bring the camera from a moderate offset back to the desired pose within 1 mm and 0.1 deg.
#include "hbvs/sim/simulation.h"
#include "test_helpers.h"

#include <gtest/gtest.h>

#include <cstdio>

using namespace hbvs;
using hbvs_test::kDeg;

class ClosedLoop : public ::testing::TestWithParam<std::string>
{
};

TEST_P(ClosedLoop, ConvergesFromModerateOffset)
{
  const std::string t = GetParam();
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  const Pose desired = hbvs_test::desiredPose();
  const Pose start = desired * poseFromXyzRpy(0.03, -0.02, 0.03, 3 * kDeg, -3 * kDeg, 5 * kDeg);
  FeatureParams fp;
  fp.type = t;
  fp.depth = 0.8;
  auto f = Feature::create(fp, cam);
  ControlParams cp;
  cp.lambda = 10.0;
  PositioningParams pp;
  pp.max_iterations = 600;
  const PositioningResult r = runPositioning(s, cam, *f, cp, desired, start, pp);
  std::printf("[ %-11s ] start %.1f mm %.2f deg -> final %.4f mm %.4f deg after %d iterations\n", t.c_str(),
              1e3 * r.initial_error.translation, r.initial_error.rotation / kDeg, 1e3 * r.final_error.translation,
              r.final_error.rotation / kDeg, r.iterations);
  EXPECT_FALSE(r.diverged);
  EXPECT_LE(r.final_error.translation, 1e-3);
  EXPECT_LE(r.final_error.rotation, 0.1 * kDeg);
}

INSTANTIATE_TEST_SUITE_P(AllFeatures, ClosedLoop,
                         ::testing::ValuesIn(featureNames()),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });

// From the paper's start (section V-A: 14.4 cm, -17.7 cm, 1.3 cm, -28, -18, -2.4 deg at 0.8 m)
// on the demo's scene at 640x480 with the demo's settings: with the damping adapted from the
// first frame (engage 1) the colour and gradient histograms reach the goal within 300
// iterations (with the fixed mu = 0.1, hs needs ~1200 and hog does not converge;
// docs/results.md). intensity and hs_synth do not converge from this start on this scene with
// any law we have; they are not claimed here.
class PaperStart : public ::testing::TestWithParam<std::string>
{
};

TEST_P(PaperStart, AdaptiveDampingConvergesWithin300Iterations)
{
  const std::string t = GetParam();
  const Scene s = loadScene(HBVS_SOURCE_DIR "/config/scenes/gantry.yaml", hbvs_test::dataDir());
  const CameraIntrinsics cam = CameraIntrinsics::fromFov(640, 480, 60.0);
  const Pose desired = hbvs_test::desiredPose(0.8);
  const Pose start = desired * poseFromXyzRpy(0.144, -0.177, 0.013, -28 * kDeg, -18 * kDeg, -2.4 * kDeg);
  FeatureParams fp;
  fp.type = t;
  fp.depth = 0.8;
  fp.blur_sigma = 6.0;
  fp.pyramid_level = 0;  // full resolution: on the default level (160x120 here) hog does not make it (docs/results.md)
  auto f = Feature::create(fp, cam);
  ControlParams cp;
  cp.lambda = 5.0;
  cp.mu = 0.1;
  cp.max_linear = 0.1;
  cp.max_angular = 0.3;
  cp.damping.adaptive = true;
  cp.damping.engage = 1.0;
  PositioningParams pp;
  pp.max_iterations = 300;
  pp.stop_when_settled = true;
  const PositioningResult r = runPositioning(s, cam, *f, cp, desired, start, pp);
  std::printf("[ %-11s ] paper's start %.1f mm %.2f deg -> %s, %.4f mm %.5f deg after %d iterations\n", t.c_str(),
              1e3 * r.initial_error.translation, r.initial_error.rotation / kDeg, toString(r.outcome),
              1e3 * r.final_error.translation, r.final_error.rotation / kDeg, r.iterations);
  EXPECT_EQ(r.outcome, ServoOutcome::Converged) << r.reason;
  EXPECT_LE(r.final_error.translation, 0.2e-3);
  EXPECT_LE(r.final_error.rotation, 0.02 * kDeg);
}

INSTANTIATE_TEST_SUITE_P(ColourAndGradient, PaperStart, ::testing::Values("hs", "hog"),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });
