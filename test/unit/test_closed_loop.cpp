// Closed loop in process: renderer + feature + LM law + free-flying camera. Every feature must
// bring the camera from a moderate offset back to the desired pose within 1 mm and 0.1 deg.
#include "hbvs/sim/simulation.h"
#include "test_helpers.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <random>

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
// intensity and hog stall 185-245 mm away and hs_synth is still 11 mm away after 300 iterations
// (docs/results.md).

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
    FeatureParams fp;
    fp.type = t;
    fp.depth = 0.8;
    fp.blur_sigma = 6.0;
    fp.cell_overlap = overlap ? -1.0 : 0.0;
    auto f = Feature::create(fp, cam);
    const ControlParams cp = hbvs_test::servoYamlLaw();
    PositioningParams pp;
    pp.max_iterations = 300;
    pp.stop_when_settled = true;
    r[overlap] = runPositioning(s, cam, f->params(), cp, desired, start, pp);
    std::printf("[ %-11s ] paper's start %.1f mm %.2f deg, overlap %.2f -> %s, %.4f mm %.5f deg after %d iterations\n",
                t.c_str(), 1e3 * r[overlap].initial_error.translation, r[overlap].initial_error.rotation / kDeg,
                fp.effectiveOverlap(), toString(r[overlap].outcome), 1e3 * r[overlap].final_error.translation,
                r[overlap].final_error.rotation / kDeg, r[overlap].iterations);
  }
  EXPECT_EQ(r[1].outcome, ServoOutcome::Converged) << r[1].reason;
  EXPECT_LE(r[1].final_error.translation, 0.2e-3);
  EXPECT_LE(r[1].final_error.rotation, 0.02 * kDeg);
  if (t != "hs")  // hs also converges with disjoint cells (in 245 iterations)
  {
    EXPECT_NE(r[0].outcome, ServoOutcome::Converged);
  }
}

INSTANTIATE_TEST_SUITE_P(OverlapFeatures, PaperStart, ::testing::Values("intensity", "hs_synth", "hs", "hog"),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });

namespace
{
/// hbvs_study's default scene: chelsea.png on a 0.4 m plane, one texel per pixel of a 200 px wide,
/// 60 deg camera at `depth` (black background); `width` [m] and `pixels` for other views.
Scene studyScene(double depth, const std::string& texture = "chelsea.png", double width = 0.4, int pixels = 200)
{
  Scene s;
  s.planes.push_back(makePlane(hbvs_test::dataDir() + "/textures/" + texture, width, 0.0, Pose::Identity(),
                               pixels / (2.0 * depth * std::tan(30.0 * kDeg)), 1.0));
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

/// ... and its feature: `type` at that depth, blur 1.5 px, the registry's cell overlap.
FeatureParams studyFeature(const std::string& type)
{
  FeatureParams fp;
  fp.type = type;
  fp.depth = 0.1;
  fp.blur_sigma = 1.5;
  fp.cell_overlap = -1.0;
  return fp;
}

/// hs's histogram as eq. (18) writes it: normalised over the saturated pixels, without the colourless
/// share's bin (hs_achromatic) and the dark pixels' fade (hs_dark). The tests of the law's and the
/// rule's mechanisms below were found on that cost; with the defaults hs converges in several of them
/// without the mechanism (docs/results.md "hs's colourless share"), so they pin it.
FeatureParams paperHs(FeatureParams fp)
{
  fp.hs_achromatic = false;
  fp.hs_dark = 0.0;
  return fp;
}

/// The configured grid to the end, without the finer grid near the goal (FeatureParams::refine_rows,
/// refine_cols): the tests of the law's and the rule's mechanisms below were found on the 6x6 cost,
/// where the finer grid (since) often reaches the goal without the mechanism, so they pin it.
FeatureParams noRefine(FeatureParams fp)
{
  fp.refine_rows = fp.refine_cols = 0;
  return fp;
}

/// hbvs_study's default law (gain 10, the paper's mu 1e-3, the adaptive damping, the per-bin law
/// below 0.1 % of the first cost, until 1 %, or below 1 % where the cost stopped falling and the
/// per-bin step says the goal is near, the feature's trust region) ...
ControlParams studyLaw()
{
  ControlParams cp;
  cp.lambda = 10.0;
  cp.mu = 1e-3;
  cp.damping.adaptive = true;
  cp.near_switch = 1e-3;
  cp.near_release = 10.0;
  cp.near_step_switch = 0.01;
  cp.near_linear = 2e-3;
  cp.near_angular = 0.5 * kDeg;
  cp.trust_angular = -1.0;
  return cp;
}

/// ... and its run: 400 iterations at most, stopped at the rule's verdict.
PositioningParams studyRun()
{
  PositioningParams pp;
  pp.max_iterations = 400;
  pp.stop_when_settled = true;
  return pp;
}

/// The outcome, iterations, regrids and final error of a StallRegrid run.
void printRegridRun(const char* feature, int run, const PositioningResult& r)
{
  std::printf("[ %-11s ] run %d: %s after %d iterations (%d regrids), %.4f mm %.4f deg\n", feature, run,
              toString(r.outcome), r.iterations, r.regrids, 1e3 * r.final_error.translation, r.final_error.rotation / kDeg);
}

/// Converged, after `regrids` regrids, within 0.2 mm and 0.02 deg of the goal.
void expectConvergedAtTheGoal(const PositioningResult& r, int regrids)
{
  EXPECT_EQ(r.regrids, regrids);
  EXPECT_EQ(r.outcome, ServoOutcome::Converged) << r.reason;
  EXPECT_LE(r.final_error.translation, 0.2e-3);
  EXPECT_LE(r.final_error.rotation, 0.02 * kDeg);
}
}  // namespace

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

TEST(NearGoalSwitch, SwitchesBelowTheRatioOfTheFirstCostAndBack)
{
  NearGoalSwitch sw(0.01);
  FeatureResult r;
  r.has_near = true;
  r.cost = 2.0;
  EXPECT_FALSE(sw.update(r));  // the reference
  r.cost = 0.021;
  EXPECT_FALSE(sw.update(r));
  r.cost = 0.019;
  EXPECT_TRUE(sw.update(r));
  r.cost = 0.05;  // the cost rose again: back to the paper's terms
  EXPECT_FALSE(sw.update(r));
  r.cost = 1e-6;
  r.has_near = false;  // a feature that does not compute them
  EXPECT_FALSE(sw.update(r));
  sw.reset();
  r.has_near = true;
  EXPECT_FALSE(sw.update(r));  // a new reference
  EXPECT_FALSE(NearGoalSwitch(0.0).update(r));
  ControlParams cp;
  cp.near_switch = 1.5;
  EXPECT_THROW(cp.validate(), std::invalid_argument);
}

// ControlParams::near_release: once in force, the per-bin terms stay until the cost exceeds
// near_release x the switch's level, and come back only below that level again.
TEST(NearGoalSwitch, StaysInForceWithinItsRelease)
{
  NearGoalSwitch sw(0.01, 0.0, 0.0, 10.0);
  FeatureResult r;
  r.has_near = true;
  r.cost = 2.0;
  EXPECT_FALSE(sw.update(r));  // the reference: the switch's level is 0.02
  r.cost = 0.021;
  EXPECT_FALSE(sw.update(r)) << "not in force before the cost has fallen below the level";
  r.cost = 0.019;
  EXPECT_TRUE(sw.update(r));
  r.cost = 0.19;  // risen above the level, within 10x it
  EXPECT_TRUE(sw.update(r));
  r.cost = 0.21;  // beyond 10x: back to the cells' terms
  EXPECT_FALSE(sw.update(r));
  r.cost = 0.1;
  EXPECT_FALSE(sw.update(r)) << "back in force only below the level again";
  r.cost = 0.01;
  EXPECT_TRUE(sw.update(r));
  sw.reset();
  r.cost = 2.0;
  EXPECT_FALSE(sw.update(r));
  r.cost = 0.1;
  EXPECT_FALSE(sw.update(r)) << "reset: not in force";
  for (double bad : {0.5, std::nan("")})
  {
    ControlParams cp;
    cp.near_release = bad;
    EXPECT_THROW(cp.validate(), std::invalid_argument) << bad;
  }
}

TEST(NearGoalSwitch, SwitchesWhereThePerBinStepSaysTheGoalIsNear)
{
  // ControlParams::near_linear / near_angular: a start near the goal, whose cost cannot fall by
  // near_switch, gets the per-bin terms while their own Gauss-Newton step is within the bounds.
  NearGoalSwitch sw(1e-3, 2e-3, 0.2 * kDeg);
  FeatureResult r;
  r.has_near = true;
  r.cost = 1.0;
  r.H_near = Matrix6::Identity();
  r.g_near << 1e-3, -1e-3, 0, 0, 1e-3, 0;  // 1.4 mm, 0.057 deg
  EXPECT_TRUE(sw.update(r));                // the first frame already: the cost has not fallen at all
  r.g_near[0] = 3e-3;                        // 3.2 mm: asked at the first frame only
  EXPECT_TRUE(sw.update(r));
  r.cost = 2.1;  // the cost doubled: it was not a start at the goal
  EXPECT_FALSE(sw.update(r));
  r.cost = 1.0;
  EXPECT_FALSE(sw.update(r));  // for good: the cost's ratio alone from here
  r.cost = 1e-4;
  EXPECT_TRUE(sw.update(r));
  for (int k = 0; k < 2; ++k)  // the first frame's step too large: 3.2 mm, then 0.24 deg
  {
    FeatureResult f = r;
    f.cost = 1.0;
    f.g_near << 1e-3, -1e-3, 0, 0, 1e-3, 0;
    f.g_near[k == 0 ? 0 : 5] = k == 0 ? 3e-3 : 4e-3;
    NearGoalSwitch far(1e-3, 2e-3, 0.2 * kDeg);
    EXPECT_FALSE(far.update(f));
    f.g_near << 1e-3, -1e-3, 0, 0, 1e-3, 0;
    EXPECT_FALSE(far.update(f)) << "a later small step is not asked";
  }
  r.cost = 1.0;
  r.g_near << 1e-3, -1e-3, 0, 0, 1e-3, 0;
  EXPECT_FALSE(NearGoalSwitch(1e-3).update(r));                   // the cost's ratio alone
  EXPECT_FALSE(NearGoalSwitch(0.0, 2e-3, 0.2 * kDeg).update(r));  // the paper's law: never
  NearGoalSwitch again(1e-3, 2e-3, 0.2 * kDeg);
  r.has_near = false;
  EXPECT_FALSE(again.update(r));
  ControlParams cp;
  cp.near_linear = -1e-3;
  EXPECT_THROW(cp.validate(), std::invalid_argument);
  cp = ControlParams();
  cp.near_angular = std::nan("");
  EXPECT_THROW(cp.validate(), std::invalid_argument);
}

TEST(NearGoalSwitch, AsksTheStepOnceTheCostStoppedFalling)
{
  // ControlParams::near_step_switch: below 1 % of the first cost, once the cost has not fallen by a
  // tenth for kNearStepPatience frames, the per-bin terms take over where their step is within
  // near_linear / near_angular, and stay (near_release) as after near_switch.
  const auto make = [] { return NearGoalSwitch(1e-3, 2e-3, 0.5 * kDeg, 10.0, 0.01); };
  FeatureResult r;
  r.has_near = true;
  r.H_near = Matrix6::Identity();
  r.g_near << 1e-3, -1e-3, 0, 0, 1e-3, 0;  // 1.4 mm, 0.057 deg
  NearGoalSwitch sw = make();
  r.cost = 1.0;
  r.g_near[0] = 0.01;  // the first frame 10 mm away: no start near the goal (near_linear's own clause)
  EXPECT_FALSE(sw.update(r));
  r.g_near[0] = 1e-3;
  // still falling below 1 %, by more than a tenth a frame: the cells' terms, the faster there
  double c = 0.0099;
  for (int k = 0; k < 3 * kNearStepPatience / 2; ++k, c *= 0.89)
    EXPECT_FALSE(sw.update((r.cost = c, r))) << k;
  ASSERT_GT(c, 1e-3 * 1.0);  // never below near_switch's level
  // flat at 0.3 %: in force after kNearStepPatience frames
  for (int k = 1; k < kNearStepPatience; ++k)
    EXPECT_FALSE(sw.update((r.cost = 3e-3 * (k % 2 ? 1.05 : 0.97), r))) << k;
  EXPECT_TRUE(sw.update((r.cost = 3e-3, r))) << "the frame kNearStepPatience after the last fall";
  EXPECT_TRUE(sw.update((r.cost = 9e-3, r))) << "stays within near_release x near_switch";
  EXPECT_FALSE(sw.update((r.cost = 1.1e-2, r))) << "released above it";
  // flat, but the step says more than near_angular: not in force
  NearGoalSwitch far = make();
  r.cost = 1.0;
  r.g_near[4] = 0.6 * kDeg;
  far.update(r);
  for (int k = 0; k < 3 * kNearStepPatience; ++k)
    EXPECT_FALSE(far.update((r.cost = 3e-3, r))) << k;
  // flat above 1 %: not asked
  NearGoalSwitch high = make();
  r.cost = 1.0;
  r.g_near[0] = 0.01;
  high.update(r);
  r.g_near[0] = 1e-3;
  r.g_near[4] = 1e-3;
  for (int k = 0; k < 3 * kNearStepPatience; ++k)
    EXPECT_FALSE(high.update((r.cost = 0.02, r))) << k;
  // off (0), and never in the paper's law (near_switch 0)
  NearGoalSwitch off(1e-3, 2e-3, 0.5 * kDeg, 10.0, 0.0), paper(0.0, 2e-3, 0.5 * kDeg, 10.0, 0.01);
  r.cost = 1.0;
  r.g_near[0] = 0.01;
  off.update(r);
  paper.update(r);
  r.g_near[0] = 1e-3;
  for (int k = 0; k < 3 * kNearStepPatience; ++k)
  {
    r.cost = 3e-3;
    EXPECT_FALSE(off.update(r)) << k;
    EXPECT_FALSE(paper.update(r)) << k;
  }
  for (double bad : {-0.1, 1.5, std::nan("")})
  {
    ControlParams cp;
    cp.near_step_switch = bad;
    EXPECT_THROW(cp.validate(), std::invalid_argument) << bad;
  }
}

INSTANTIATE_TEST_SUITE_P(ColourAndGradient, DesiredBins, ::testing::Values("hs", "hog"),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });

// FeatureParams::stall_regrid, the default study's conditions (200x150, chelsea at 10 cm, gain 10, mu
// 1e-3 adapted, blur 1.5 px, the per-bin law near the goal): from this start (2.7 cm, 12.8 deg) hog's 6x6 cost
// holds the camera at a false minimum ~1 mm / 0.56 deg from the goal, which the rule calls stalled;
// going on with a 7x7 grid from there must reach the goal, and the loop must say so.
TEST(StallRegrid, HogLeavesThe6x6FalseMinimum)
{
  const StudyView v;
  const Pose start =
      v.desired * poseFromXyzRpy(0.002818, -0.001096, 0.025412, -0.7992 * kDeg, -0.6117 * kDeg, 12.7834 * kDeg);
  // Runs 0 and 1 smooth with blur_sigma alone (blur_scale 1), where this start stalls at the 6x6
  // false minimum; run 2 with hog's own blur_scale (4/3, no regrid), which has no minimum there.
  // Run 3 as run 0 (blur_scale 1, no regrid) with the finer grid near the goal (refine_rows /
  // refine_cols, the default since): it leaves the 6x6 false minimum before it stalls there.
  PositioningResult r[4];
  for (int regrid = 0; regrid < 4; ++regrid)
  {
    FeatureParams fp = studyFeature("hog");
    if (regrid < 3)
      fp = noRefine(fp);
    fp.blur_scale = regrid < 2 || regrid == 3 ? 1.0 : -1.0;
    fp.stall_regrid = regrid == 1;
    auto f = Feature::create(fp, v.cam);
    r[regrid] = runPositioning(v.scene, v.cam, f->params(), studyLaw(), v.desired, start, studyRun());
    printRegridRun("hog", regrid, r[regrid]);
  }
  EXPECT_EQ(r[0].outcome, ServoOutcome::Stalled);
  EXPECT_GT(r[0].final_error.translation, 0.5e-3);
  expectConvergedAtTheGoal(r[1], 1);
  expectConvergedAtTheGoal(r[2], 0);
  expectConvergedAtTheGoal(r[3], 0);
  EXPECT_EQ(r[3].refines, 1);
}

// ControlParams::trust_angular (-1 by default: the feature's, 30 deg for hs), the default study's
// conditions: from this start of its largest noise (1.8 cm, 17 deg about y: the x-translation /
// y-rotation valley) hs's first steps ask for turns of tens of degrees and, taken (trust_angular 0),
// leave the plane's texture (> 50 mm away at 400 iterations); scaled into hs's 30 deg they bring the
// camera to the goal, and the rule says so. (paperHs: the cost that cannot see the view slide off the
// plane; with the colourless share's bin, the default, hs comes home from here without the trust region.)
TEST(TrustRegion, HsStaysOnTheSceneFromATurnAboutY)
{
  const StudyView v;
  const Pose start =
      v.desired * poseFromXyzRpy(-0.011754, 0.012959, 0.001893, 1.2324 * kDeg, -17.3269 * kDeg, -2.1706 * kDeg);
  PositioningResult r[2];
  for (int trust = 0; trust < 2; ++trust)
  {
    auto f = Feature::create(paperHs(studyFeature("hs")), v.cam);
    ControlParams cp = studyLaw();
    cp.trust_angular = trust ? -1.0 : 0.0;
    r[trust] = runPositioning(v.scene, v.cam, f->params(), cp, v.desired, start, studyRun());
    std::printf("[ hs         ] trust region %d: %s after %d iterations, %.4f mm %.4f deg\n", trust,
                toString(r[trust].outcome), r[trust].iterations, 1e3 * r[trust].final_error.translation,
                r[trust].final_error.rotation / kDeg);
  }
  EXPECT_NE(r[0].outcome, ServoOutcome::Converged);
  EXPECT_GT(r[0].final_error.translation, 50e-3) << "without the trust region hs leaves the scene here";
  EXPECT_EQ(r[1].outcome, ServoOutcome::Converged) << r[1].reason;
  EXPECT_LE(r[1].final_error.translation, 0.2e-3);
  EXPECT_LE(r[1].final_error.rotation, 0.1 * kDeg);
  // the default hs sees the colourless share of its cells grow as the view turns off the plane
  auto f = Feature::create(studyFeature("hs"), v.cam);
  ControlParams cp = studyLaw();
  cp.trust_angular = 0.0;
  const PositioningResult d = runPositioning(v.scene, v.cam, f->params(), cp, v.desired, start, studyRun());
  std::printf("[ hs         ] default histogram, trust region 0: %s after %d iterations, %.4f mm %.4f deg\n",
              toString(d.outcome), d.iterations, 1e3 * d.final_error.translation, d.final_error.rotation / kDeg);
  EXPECT_EQ(d.outcome, ServoOutcome::Converged) << d.reason;
  EXPECT_LE(d.final_error.translation, 0.2e-3);
  EXPECT_LE(d.final_error.rotation, 0.1 * kDeg);
}

namespace
{
/// hs at the default study's view from `start` under `light` (of the desired image's), with `cp` and
/// the study's run; prints `label` with the outcome.
PositioningResult hsUnderLight(const StudyView& v, const Pose& start, double light, const ControlParams& cp,
                               const char* label, const ConvergenceParams& rule = ConvergenceParams(),
                               const FeatureParams& fp = studyFeature("hs"))
{
  auto f = Feature::create(fp, v.cam);
  PositioningParams pp = studyRun();
  pp.convergence = rule;
  pp.effects.illumination = light;
  const PositioningResult r = runPositioning(v.scene, v.cam, f->params(), cp, v.desired, start, pp);
  std::printf("[ hs         ] %.0f %% light, %s: %s after %d iterations, %.4f mm %.4f deg\n", 100.0 * light, label,
              toString(r.outcome), r.iterations, 1e3 * r.final_error.translation, r.final_error.rotation / kDeg);
  return r;
}
}  // namespace

// ControlParams::near_release, the default study's conditions under 40 % light (step 6 of its falling
// light, run 9): the 8-bit camera's floor of hs's cost sits at 0.1 % of its first value, the
// near switch's level. Without the hysteresis the law flips between the per-bin terms and the cells'
// ones, which jitter at the goal, and the camera wanders ~1 mm / 0.6 deg from it for 400 iterations;
// with it the per-bin law stays in force and the camera settles at the goal.
TEST(NearGoalSwitch, TheReleaseSettlesHsUnderDimLight)
{
  const StudyView v;
  const Pose start =
      v.desired * poseFromXyzRpy(0.004212, -0.000130, 0.006627, 4.5800 * kDeg, 0.0654 * kDeg, 12.9511 * kDeg);
  PositioningResult r[2];
  for (int release = 0; release < 2; ++release)
  {
    ControlParams cp = studyLaw();
    cp.near_release = release ? 10.0 : 1.0;
    cp.near_step_switch = 0.0;  // which also settles it here (NearGoalSwitch.WhereTheCostStoppedFalling)
    r[release] = hsUnderLight(v, start, 0.4, cp, release ? "near_release 10" : "near_release 1", ConvergenceParams(),
                              noRefine(paperHs(studyFeature("hs"))));
  }
  EXPECT_EQ(r[0].outcome, ServoOutcome::Running) << "without the hysteresis it never settles here";
  EXPECT_GT(r[0].final_error.translation, 0.5e-3);
  EXPECT_NE(r[1].outcome, ServoOutcome::Running);
  EXPECT_LT(r[1].iterations, 200);
  EXPECT_LE(r[1].final_error.translation, 0.2e-3);
  EXPECT_LE(r[1].final_error.rotation, 0.1 * kDeg);
}

// ControlParams::near_step_switch, the default study's conditions under 20 % light (step 8 of its falling
// light, run 8): the 8-bit camera's floor of hs's cost lies above near_switch's 0.1 % of its first
// value, so the cost's ratio never hands the twist to the per-bin terms, and the cells' terms jitter
// about the goal (1.4-2.3 mm / 0.8-1.2 deg away after 400 iterations). Once the cost has stopped falling
// where the per-bin step says the goal is near, the per-bin law settles the camera at that cost's
// minimum: the rounding's, 0.4 mm / 0.25 deg away, which the rule must call stalled.
TEST(NearGoalSwitch, WhereTheCostStoppedFalling)
{
  const StudyView v;
  const Pose start =
      v.desired * poseFromXyzRpy(0.011123, 0.007546, -0.065088, 9.9073 * kDeg, 1.9677 * kDeg, 13.8724 * kDeg);
  PositioningResult r[2];
  for (int on = 0; on < 2; ++on)
  {
    ControlParams cp = studyLaw();
    cp.near_step_switch = on ? 0.01 : 0.0;
    r[on] = hsUnderLight(v, start, 0.2, cp, on ? "near_step_switch 0.01" : "near_step_switch 0", ConvergenceParams(),
                         noRefine(paperHs(studyFeature("hs"))));
  }
  EXPECT_EQ(r[0].outcome, ServoOutcome::Running) << "without it the cells' terms never settle here";
  EXPECT_GT(r[0].final_error.translation, 1e-3);
  EXPECT_EQ(r[1].outcome, ServoOutcome::Stalled) << r[1].reason;  // settled within the budget
  EXPECT_LE(r[1].final_error.translation, 0.6e-3);
  EXPECT_LE(r[1].final_error.rotation, 0.35 * kDeg);
  EXPECT_GT(r[1].final_error.rotation, 0.1 * kDeg) << "the rounding's minimum: not the goal, and not called so";
}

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
    ControlParams cp = studyLaw();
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

TEST(StallRegrid, HsSynthLeavesTheQuarterOverlapFalseMinimum)
{
  // The closed-loop rostest's start (config/scenes/plane.yaml, coffee.png, 320x240, 20 mm / 2-4 deg
  // at 0.8 m, config/servo.yaml's law): hs_synth's unweighted 6x6 cost with a quarter overlap holds
  // the camera 5.8 mm / 0.43 deg from the goal; the 7x7 cost that the regrid goes on with does not;
  // with its default robust weights (run 2) the 6x6 cost does not hold it either.
  const Scene s = loadScene(HBVS_SOURCE_DIR "/config/scenes/plane.yaml", hbvs_test::dataDir());
  const CameraIntrinsics cam = CameraIntrinsics::fromFov(320, 240, 60.0);
  const Pose desired = hbvs_test::desiredPose(0.8);
  const Pose start = desired * poseFromXyzRpy(0.02, -0.015, 0.02, 2 * kDeg, -2 * kDeg, 4 * kDeg);
  PositioningResult r[3];
  for (int regrid = 0; regrid < 3; ++regrid)
  {
    FeatureParams fp;
    fp.type = "hs_synth";
    fp.depth = 0.8;
    fp.blur_sigma = 2.0;
    fp.cell_overlap = -1.0;
    fp = noRefine(fp);
    fp.robust = regrid < 2 ? "none" : "auto";
    fp.stall_regrid = regrid == 0 ? 0 : -1;  // -1: the registry's (on for hs_synth)
    auto f = Feature::create(fp, cam);
    const ControlParams cp = hbvs_test::servoYamlLaw();
    PositioningParams pp;
    pp.max_iterations = 600;
    pp.stop_when_settled = true;
    r[regrid] = runPositioning(s, cam, f->params(), cp, desired, start, pp);
    printRegridRun("hs_synth", regrid, r[regrid]);
  }
  EXPECT_EQ(r[0].outcome, ServoOutcome::Stalled);
  EXPECT_GT(r[0].final_error.translation, 1e-3);
  expectConvergedAtTheGoal(r[1], 1);
  expectConvergedAtTheGoal(r[2], 0);
}
namespace
{
/// hbvs_study's precision protocol at 0.8 m (docs/results.md "the goal's own floor"): a 640x480,
/// 60 deg camera 0.8 m in front of a 1.4 m plane of `texture` (black background) ...
struct FarView
{
  static constexpr double depth = 0.8;
  CameraIntrinsics cam = CameraIntrinsics::fromFov(640, 480, 60.0);
  Pose desired = poseFromXyzRpy(0, 0, -depth, 0, 0, 0);
  Scene scene;
  explicit FarView(const std::string& texture) : scene(studyScene(depth, texture, 1.4, 640)) {}
  Pose start(const double (&xyz_rpy_deg)[6]) const
  {
    const double* c = xyz_rpy_deg;
    return desired * poseFromXyzRpy(c[0], c[1], c[2], c[3] * kDeg, c[4] * kDeg, c[5] * kDeg);
  }
};

/// ... and its feature: `type` at that depth, blur 1.5 px, the registry's cell overlap.
FeatureParams farFeature(const std::string& type)
{
  FeatureParams fp = studyFeature(type);
  fp.depth = FarView::depth;
  return fp;
}
}  // namespace
// FeatureParams::robust under occlusion: the default study's view with a static patch of another
// texture over a tenth of every current image (not in the desired one; `hbvs_study --occlusion 0.1`),
// from a start of 5 mm / 5 deg. Without weights the patch's cells hold the camera away from the goal;
// with Tukey's weights they stop pulling and the loop converges at the goal and says so (within
// 0.2 mm / 0.1 deg: intensity 0.005 mm, hs 0.02, hog 0.11 / 0.06 deg: the cells the patch takes
// are information lost).
TEST(Robust, TheLoopServoesPastAnOccluder)
{
  const StudyView v;
  const Pose start = v.desired * poseFromXyzRpy(0.002, -0.004, 0.003, 2 * kDeg, -3 * kDeg, 4 * kDeg);
  cv::Mat patch = cv::imread(hbvs_test::dataDir() + "/textures/astronaut.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(patch.empty());
  PositioningParams pp = studyRun();
  pp.effects.occluder = true;
  pp.effects.occluder_speed = 0.0;
  patch.convertTo(pp.effects.occluder_texture, CV_32FC3);
  pp.effects.occluder_rect = cv::Rect2d(0.6, 0.1, 0.316, 0.316);
  for (const char* t : {"intensity", "hs", "hog"})
  {
    PositioningResult r[2];
    for (int robust = 0; robust < 2; ++robust)
    {
      FeatureParams fp = studyFeature(t);
      fp.robust = robust ? "tukey" : "none";
      fp.robust_engage = 1.0;  // an occluder pulls from the first frame
      fp.hs_dark = 0.0;  // hs_dark's threshold follows the image's mean value, which the occluder moves
      auto f = Feature::create(fp, v.cam);
      r[robust] = runPositioning(v.scene, v.cam, f->params(), studyLaw(), v.desired, start, pp);
      std::printf("[ %-11s ] robust %s: %s after %d iterations, %.4f mm %.4f deg\n", t, fp.robust.c_str(),
                  toString(r[robust].outcome), r[robust].iterations, 1e3 * r[robust].final_error.translation,
                  r[robust].final_error.rotation / kDeg);
    }
    EXPECT_NE(r[0].outcome, ServoOutcome::Converged) << t;
    EXPECT_GT(r[0].final_error.translation, 1e-3) << t;
    EXPECT_EQ(r[1].outcome, ServoOutcome::Converged) << t << ": " << r[1].reason;
    EXPECT_LE(r[1].final_error.translation, 0.2e-3) << t;  // hog 0.11 mm, intensity 0.005
    EXPECT_LE(r[1].final_error.rotation, 0.1 * kDeg) << t;
  }
}

// FeatureParams::relight (hog's default below 1/3 of the light): the default study's largest step
// under its falling light's 10 % (step 9, run 1). Against the desired image under its own light the
// 8-bit rounding of the dim image moves hog's cost minimum, and the run stalls there, 0.93 mm / 0.52
// deg from the goal (after its stall's regrid, at the 7x7 cost's minimum). With the desired image
// relit (scaled by the light gain and rounded like the camera) it comes 3x closer; the double rounding
// of the relit desired image leaves ~0.14 deg, which the rule must still call stalled.
TEST(Relight, HogComesCloserToTheGoalUnderADimLight)
{
  const StudyView v;
  const Pose start =
      v.desired * poseFromXyzRpy(-0.002282, -0.004131, -0.006603, -12.7559 * kDeg, 5.0720 * kDeg, -8.4295 * kDeg);
  PositioningParams pp = studyRun();
  pp.effects.illumination = 0.1;
  PositioningResult r[2];
  for (int on = 0; on < 2; ++on)
  {
    FeatureParams fp = noRefine(studyFeature("hog"));
    fp.relight = on ? -1.0 : 0.0;
    auto f = Feature::create(fp, v.cam);
    r[on] = runPositioning(v.scene, v.cam, f->params(), studyLaw(), v.desired, start, pp);
    std::printf("[ hog        ] 10 %% light, relight %s: %s after %d iterations, %.4f mm %.4f deg\n", on ? "1/3" : "0",
                toString(r[on].outcome), r[on].iterations, 1e3 * r[on].final_error.translation,
                r[on].final_error.rotation / kDeg);
  }
  EXPECT_EQ(r[0].outcome, ServoOutcome::Stalled) << r[0].reason;
  EXPECT_GT(r[0].final_error.translation, 0.8e-3);
  EXPECT_GT(r[0].final_error.rotation, 0.45 * kDeg);
  EXPECT_LE(r[1].final_error.translation, 0.4e-3);
  EXPECT_LE(r[1].final_error.rotation, 0.2 * kDeg);
  EXPECT_NE(r[1].outcome, ServoOutcome::Converged) << "0.1-0.2 deg away is not the goal: " << r[1].reason;
}

// DampingParams::rise (off by default, docs/results.md): under 10 % light the 8-bit rounding makes hog's cost rough near
// the goal and moves its minimum ~0.3 deg off. With mu capped at the configured 1e-3 the near
// Gauss-Newton step of that roughness jitters the camera 1-3 mm a frame; letting mu rise to mu_max
// keeps it within 1 mm / 0.5 deg (the study's success). Neither is at the goal, and the rule must
// not say so. The default study's largest step, one of its starts (step 9, run 8, falling light).
// Both runs without near_step_switch (the law before it), which settles hog here by itself.
TEST(DampingRise, HogStaysNearTheGoalUnderDimLight)
{
  const StudyView v;
  const Pose start =
      v.desired * poseFromXyzRpy(-0.001068, 0.006993, 0.019481, -13.2660 * kDeg, -1.0079 * kDeg, 29.7987 * kDeg);
  PositioningParams pp = studyRun();
  pp.effects.illumination = 0.1;
  pp.record = true;
  pp.stop_when_settled = false;  // the whole budget: where the camera wanders, or stays after a verdict
  double worst_mm[2] = {0.0, 0.0}, worst_deg[2] = {0.0, 0.0};
  for (int rise = 0; rise < 2; ++rise)
  {
    FeatureParams fp = studyFeature("hog");
    fp.relight = 0.0;  // the mechanism as found, on the desired image under its own light
    auto f = Feature::create(fp, v.cam);
    ControlParams cp = studyLaw();
    cp.damping.rise = rise == 1;
    cp.near_step_switch = 0.0;  // which settles it at the per-bin cost's minimum (NearGoalSwitch.WhereTheCostStoppedFalling)
    const PositioningResult r = runPositioning(v.scene, v.cam, f->params(), cp, v.desired, start, pp);
    ASSERT_EQ(r.iterations, 400) << "rise " << rise << ": " << toString(r.outcome) << " " << r.reason;
    for (int k = 300; k < 400; ++k)
    {
      worst_mm[rise] = std::max(worst_mm[rise], 1e3 * r.errors[k].translation);
      worst_deg[rise] = std::max(worst_deg[rise], r.errors[k].rotation / kDeg);
    }
    std::printf("[ hog        ] 10 %% light, rise %d: %s, the last 100 iterations within %.3f mm %.3f deg\n", rise,
                toString(r.outcome), worst_mm[rise], worst_deg[rise]);
    EXPECT_NE(r.outcome, ServoOutcome::Converged) << "rise " << rise << ": the cost's minimum is not the goal here";
  }
  EXPECT_LE(worst_mm[1], 1.0);
  EXPECT_LE(worst_deg[1], 0.5);
  EXPECT_GT(worst_mm[0], worst_mm[1]) << "without the rise the camera wanders farther";
}

// FeatureParams::refine_rows / refine_cols (the registry's 10 x 10 for hs_synth, hs and hog), the
// precision protocol at 0.8 m (hbvs_study's, docs/results.md "coarse to fine"): with 6x6 cells to the
// end, from these starts hog on retina.jpg converges 0.24 mm / 0.011 deg from the goal and hs on
// hubble_deep_field.jpg 0.47 mm / 0.031 deg away (the protocol's own run from hs's start, unrounded,
// was called converged 1.07 mm away: a false success): the cost is that flat there for few large
// cells, and where in the flat the servo stops depends on the last digits of the start. This build:
// hog 0.18 mm with 6x6 cells, 0.037 mm with the refinement; hs's 6x6 run stops 1.15 mm away and is
// called stalled, its refined run converges 0.43 mm / 0.029 deg away. The verdict must follow the
// ground truth in each, and the finer grid must end closer.
TEST(Refine, AFinerGridNearTheGoalIsPrecise)
{
  struct Case
  {
    const char* feature;
    const char* texture;
    double start[6];  // x y z [m], rx ry rz [deg]
  };
  const Case cases[] = {{"hog", "retina.jpg", {-0.031434, -0.004295, 0.010049, -0.7990, -0.6270, 0.0730}},
                        {"hs", "hubble_deep_field.jpg", {0.025283, -0.012053, -0.010176, -3.2581, 4.1507, -6.2352}}};
  for (const Case& c : cases)
  {
    const FarView v(c.texture);
    PositioningResult r[2];
    for (int refine = 0; refine < 2; ++refine)
    {
      FeatureParams fp = farFeature(c.feature);
      if (!refine)
        fp.refine_rows = fp.refine_cols = 0;
      auto f = Feature::create(fp, v.cam);
      r[refine] = runPositioning(v.scene, v.cam, f->params(), studyLaw(), v.desired, v.start(c.start), studyRun());
      std::printf("[ %-11s ] %s, refine %d: %s after %d iterations (%d refines), %.4f mm %.4f deg\n", c.feature,
                  c.texture, refine, toString(r[refine].outcome), r[refine].iterations, r[refine].refines,
                  1e3 * r[refine].final_error.translation, r[refine].final_error.rotation / kDeg);
    }
    EXPECT_EQ(r[0].refines, 0) << c.feature;
    const bool at0 = r[0].final_error.translation <= 1e-3 && r[0].final_error.rotation <= 0.1 * kDeg;
    EXPECT_EQ(r[0].outcome == ServoOutcome::Converged, at0) << c.feature << ": " << r[0].reason;
    EXPECT_EQ(r[1].refines, 1) << c.feature;
    EXPECT_EQ(r[1].regrids, 0) << c.feature;
    EXPECT_EQ(r[1].outcome, ServoOutcome::Converged) << c.feature << ": " << r[1].reason;
    EXPECT_LE(r[1].final_error.translation, 0.5e-3) << c.feature;
    EXPECT_LE(r[1].final_error.rotation, 0.05 * kDeg) << c.feature;
    EXPECT_LT(r[1].final_error.translation, 0.5 * r[0].final_error.translation) << c.feature << ": the finer grid";
  }
}

namespace
{
// The default study's run of `type` on astronaut.png from `start` (x y z [m], rx ry rz [deg]) under
// `light`: r[0] refined only under the desired image's light (refine_light kSameLight), r[1] with the
// registry's refine_light (1: any light).
void runUnderLight(const char* type, const double (&start)[6], double light, PositioningResult (&r)[2])
{
  StudyView v;
  v.scene = studyScene(v.depth, "astronaut.png");
  const Pose s = v.desired * poseFromXyzRpy(start[0], start[1], start[2], start[3] * kDeg, start[4] * kDeg,
                                            start[5] * kDeg);
  PositioningParams pp = studyRun();
  pp.effects.illumination = light;
  for (int any = 0; any < 2; ++any)
  {
    FeatureParams fp = studyFeature(type);
    EXPECT_DOUBLE_EQ(fp.effectiveRefineLight(), 1.0) << type;
    if (!any)
      fp.refine_light = 0.02;  // the desired image's own light only
    auto f = Feature::create(fp, v.cam);
    r[any] = runPositioning(v.scene, v.cam, f->params(), studyLaw(), v.desired, s, pp);
    std::printf("[ %-11s ] %.0f %% light, refine_light %s: %s after %d iterations (%d refines), %.4f mm %.4f deg\n",
                type, 100.0 * light, any ? "default" : "0.02", toString(r[any].outcome), r[any].iterations,
                r[any].refines, 1e3 * r[any].final_error.translation, r[any].final_error.rotation / kDeg);
  }
}
}  // namespace

// FeatureParams::refine_light (the registry's 1 for hs_synth, hs and hog: under any light): the default
// study's conditions on astronaut.png under 60 % light (its falling light's step 4, run 3). There the
// 8-bit rounding of the dimmer image moves hs's 6x6 cost minimum 0.2 mm / 0.11 deg off the goal, with
// its step saying the goal and the goal's probe an offset of 0.04 deg: refined only under the desired
// image's own light (kSameLight) the run was called converged there, a false success. Refined under
// this light, the 10x10 cells' minimum, confirmed by the 6x6 grid's step, is the goal's: the run must
// be converged within the tolerance and nearer than the 6x6 grid's end.
TEST(Refine, UnderAnotherLightTheFinerGridFindsTheGoal)
{
  PositioningResult r[2];
  runUnderLight("hs", {0.000132, -0.006089, 0.016178, -2.2750, -2.0454, 20.3589}, 0.6, r);
  EXPECT_EQ(r[0].refines, 0);
  EXPECT_GT(r[0].final_error.rotation, 0.1 * kDeg) << "the 6x6 grid's minimum under this light";
  EXPECT_EQ(r[1].refines, 1);
  EXPECT_EQ(r[1].outcome, ServoOutcome::Converged) << r[1].reason;
  EXPECT_LE(r[1].final_error.translation, 1e-3);
  EXPECT_LE(r[1].final_error.rotation, 0.1 * kDeg);
  EXPECT_LT(r[1].final_error.rotation, 0.5 * r[0].final_error.rotation);
}

// ... and where the finer grid's minimum under another light is farther (hog on astronaut.png under
// 40 % light, its falling light's step 6, run 0: a 10x10 refinement stalls 1.8 mm / 0.96 deg from the
// goal, the 6x6 grid to the end 0.6 mm / 0.33 deg; this build: the refined run is still moving 0.88 mm /
// 0.45 deg from the goal after 400 iterations): neither run may be called converged or at the goal.
TEST(Refine, UnderAnotherLightAFartherMinimumIsAStall)
{
  PositioningResult r[2];
  runUnderLight("hog", {-0.002304, 0.001345, 0.039243, -10.3882, 5.8029, -9.4412}, 0.4, r);
  EXPECT_EQ(r[0].refines, 0);
  EXPECT_EQ(r[0].outcome, ServoOutcome::Stalled) << r[0].reason;
  EXPECT_LT(r[0].final_error.translation, 1e-3);
  EXPECT_EQ(r[1].refines, 1);
  EXPECT_NE(r[1].outcome, ServoOutcome::Converged) << r[1].reason;
  EXPECT_NE(r[1].outcome, ServoOutcome::AtGoal) << r[1].reason;
  EXPECT_TRUE(r[1].final_error.translation > 1e-3 || r[1].final_error.rotation > 0.1 * kDeg)
      << "the finer grid's minimum under this light is not the goal";
}
