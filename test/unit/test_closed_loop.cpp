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
