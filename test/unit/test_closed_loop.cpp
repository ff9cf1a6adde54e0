// Closed loops in process under the default configuration's law: renderer + feature + LM law +
// free-flying camera. Every feature brings the camera from a moderate offset back to the desired pose
// within 1 mm and 0.1 deg; from the paper's start the histograms converge with the overlapping cells;
// near the goal the per-bin law settles there and the loop says so.
#include "hbvs/sim/simulation.h"
#include "study_view.h"
#include "test_helpers.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <random>

using namespace hbvs;
using namespace hbvs_test;  // its helpers: test_helpers.h, study_view.h, feature_checks.h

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
  FeatureParams fp = hbvs_test::disjointFeature(t);
  fp.depth = 0.8;
  auto f = Feature::create(fp, cam);
  ControlParams cp;
  cp.lambda = 10.0;
  PositioningParams pp;
  pp.max_iterations = 600;
  const PositioningResult r = runPositioning(s, cam, f->params(), cp, desired, start, pp);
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
// on the demo's scene at 640x480 with config/servo.yaml's law (the automatic pyramid level:
// 160x120, the adaptive damping and the per-bin law near the goal): with the feature's
// overlapping cells (cell_overlap -1: 0.5, 0.25 for hs_synth) intensity, hs_synth (with its hue fade and dark
// weights), hs and hog reach the goal within 300 iterations; with the paper's disjoint cells
// intensity (240 mm away after 300 iterations) and hog do not. hs (245 iterations) and, since the
// saturation is the step's trust region (docs/ablations/command-smoothness.md), hs_synth (279; the
// scaled law left it 11 mm away) converge with disjoint cells too.

class PaperStart : public ::testing::TestWithParam<std::string>
{
};

TEST_P(PaperStart, OverlappingCellsConvergeWithin300Iterations)
{
  const std::string t = GetParam();
  const Scene s = loadScene(HBVS_SOURCE_DIR "/config/scenes/gantry.yaml", hbvs_test::dataDir());
  const CameraIntrinsics cam = CameraIntrinsics::fromFov(640, 480, 60.0);
  const Pose desired = hbvs_test::desiredPose(0.8);
  const Pose start = desired * poseFromXyzRpy(0.144, -0.177, 0.013, -28 * kDeg, -18 * kDeg, -2.4 * kDeg);
  PositioningResult r[2];
  for (int overlap = 0; overlap < 2; ++overlap)
  {
    FeatureParams fp = hbvs_test::disjointFeature(t);
    fp.depth = 0.8;
    fp.blur_sigma = 6.0;
    fp.cell_overlap = overlap ? hbvs_test::ownFeature(t).cell_overlap : 0.0;
    auto f = Feature::create(fp, cam);
    const ControlParams cp = hbvs_test::servoYamlLaw(f->params().type);
    PositioningParams pp;
    pp.max_iterations = 300;
    pp.stop_when_settled = true;
    r[overlap] = runPositioning(s, cam, f->params(), cp, desired, start, pp);
    std::printf("[ %-11s ] paper's start %.1f mm %.2f deg, overlap %.2f -> %s, %.4f mm %.5f deg after %d iterations\n",
                t.c_str(), 1e3 * r[overlap].initial_error.translation, r[overlap].initial_error.rotation / kDeg,
                fp.cell_overlap, toString(r[overlap].outcome), 1e3 * r[overlap].final_error.translation,
                r[overlap].final_error.rotation / kDeg, r[overlap].iterations);
  }
  EXPECT_EQ(r[1].outcome, ServoOutcome::Converged) << r[1].reason;
  EXPECT_LE(r[1].final_error.translation, 0.2e-3);
  EXPECT_LE(r[1].final_error.rotation, 0.02 * kDeg);
  if (t != "hs" && t != "hs_synth")  // they converge with disjoint cells too (245, 279 iterations)
  {
    EXPECT_NE(r[0].outcome, ServoOutcome::Converged);
  }
}

INSTANTIATE_TEST_SUITE_P(OverlapFeatures, PaperStart, ::testing::Values("intensity", "hs_synth", "hs", "hog"),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });


// FeatureParams::desired_bins near the goal, the default study's conditions (200x150, a 0.4 m plane
// at 10 cm, gain 10, the paper's mu 1e-3, blur 1.5 px) from a small start (1.1 cm, 6.5 deg): the
// cell-distance law gets within 0.3 mm in ~20 iterations and then jitters (its rows vanish at the
// goal and follow the image there) without settling in 400; the per-bin residual with the desired
// image's rows must settle at the goal, and fast.
class DesiredBins : public ::testing::TestWithParam<std::string>
{
};

TEST_P(DesiredBins, SettlesAtTheGoalFromASmallStart)
{
  const std::string t = GetParam();
  const StudyView v;
  const CameraIntrinsics& cam = v.cam;
  const Scene& s = v.scene;
  const Pose& desired = v.desired;
  const Pose start = desired * poseFromXyzRpy(0.003, -0.003, 0.01, 3 * kDeg, -3 * kDeg, 5 * kDeg);
  PositioningResult r[3];
  for (int law = 0; law < 3; ++law)  // the paper's, desired_bins, the paper's switching to it (near_switch)
  {
    FeatureParams fp = noRefine(t == "hs" ? paperHs(studyFeature(t)) : studyFeature(t));
    fp.cell_overlap = 0.0;  // disjoint cells
    fp.desired_bins = law == 1;
    fp.near_bins = law == 2;
    auto f = Feature::create(fp, cam);
    ControlParams cp;
    cp.lambda = 10.0;
    cp.mu = 1e-3;
    cp.near_switch = law == 2 ? 1e-3 : 0.0;
    PositioningParams pp;
    pp.max_iterations = 400;
    pp.stop_when_settled = true;
    r[law] = runPositioning(s, cam, f->params(), cp, desired, start, pp);
    std::printf("[ %-11s ] %s: %s after %d iterations, %.4f mm %.4f deg\n", t.c_str(),
                law == 0 ? "cell distances" : law == 1 ? "desired_bins" : "near_switch 1e-3", toString(r[law].outcome), r[law].iterations,
                1e3 * r[law].final_error.translation, r[law].final_error.rotation / kDeg);
  }
  EXPECT_EQ(r[1].outcome, ServoOutcome::Converged) << r[1].reason;
  EXPECT_LE(r[1].iterations, 200);
  EXPECT_LE(r[1].final_error.translation, 0.2e-3);
  EXPECT_LE(r[1].final_error.rotation, 0.1 * kDeg);
  // the cells' law: called converged exactly where it ends within the tolerance (hs's jitters 0.2 mm /
  // 0.1 deg from the goal for the whole budget; hog's settles at the goal)
  EXPECT_EQ(r[0].outcome == ServoOutcome::Converged,
            r[0].final_error.translation <= 1e-3 && r[0].final_error.rotation <= 0.1 * kDeg) << r[0].reason;
  // switching near the goal: as fast and as precise
  EXPECT_EQ(r[2].outcome, ServoOutcome::Converged) << r[2].reason;
  EXPECT_LE(r[2].iterations, 100);
  EXPECT_LE(r[2].final_error.translation, 0.2e-3);
  EXPECT_LE(r[2].final_error.rotation, 0.1 * kDeg);
}

INSTANTIATE_TEST_SUITE_P(ColourAndGradient, DesiredBins, ::testing::Values("hs", "hog"),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });

class NearStart : public ::testing::TestWithParam<std::string>
{
};

// A start 0.1 mm / 0.01 deg from the goal (the default study's conditions): its cost cannot fall by
// near_switch, so without near_linear / near_angular the cells' terms, flat at the goal, jitter (hs
// 0.3 mm / 0.15 deg away after 400 iterations), and that must not be called converged. With them the
// loop must converge at the goal and say so.
TEST_P(NearStart, ConvergesAtTheGoalAndSaysSo)
{
  const std::string t = GetParam();
  const StudyView v;
  const Pose start = v.desired * poseFromXyzRpy(0.0001, 0, 0, 0, 0, 0.01 * kDeg);
  PositioningResult r[2];
  for (int on = 0; on < 2; ++on)
  {
    auto f = Feature::create(t == "hs" ? paperHs(studyFeature(t)) : studyFeature(t), v.cam);
    ControlParams cp = studyLaw(f->params().type);
    PositioningParams pp = studyRun();
    if (!on)
    {
      cp.near_linear = cp.near_angular = 0.0;
    }
    r[on] = runPositioning(v.scene, v.cam, f->params(), cp, v.desired, start, pp);
    std::printf("[ %-11s ] near start, %s: %s after %d iterations, %.4f mm %.4f deg\n", t.c_str(),
                on ? "default" : "without near_linear", toString(r[on].outcome), r[on].iterations,
                1e3 * r[on].final_error.translation, r[on].final_error.rotation / kDeg);
  }
  // without near_linear: hs's cells' terms jitter 0.14 mm / 0.076 deg from the goal (at_goal: the witness's
  // frames straddle 0.1 deg), hog's reach it; converged only where the run ends within the tolerance
  if (r[0].outcome == ServoOutcome::Converged)
  {
    EXPECT_LE(r[0].final_error.translation, 1e-3);
    EXPECT_LE(r[0].final_error.rotation, 0.1 * kDeg);
  }
  EXPECT_EQ(r[1].outcome, ServoOutcome::Converged) << r[1].reason;
  EXPECT_LE(r[1].iterations, 100);
  EXPECT_LE(r[1].final_error.translation, 0.2e-3);
  EXPECT_LE(r[1].final_error.rotation, 0.1 * kDeg);
}

INSTANTIATE_TEST_SUITE_P(PerBinFeatures, NearStart, ::testing::Values("hs", "hog"),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });
