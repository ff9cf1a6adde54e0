// The loop's policies (positioning_loop.h) in closed loops: the near-goal switch and its release,
// the regrid after a stall, the trust region of the step; each from a start where it decides.
#include "hbvs/sim/simulation.h"
#include "study_view.h"
#include "test_helpers.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <random>

using namespace hbvs;
using namespace hbvs_test;  // its helpers: test_helpers.h, study_view.h, feature_checks.h

namespace
{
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
    fp.blur_scale = regrid < 2 || regrid == 3 ? 1.0 : hbvs_test::ownFeature("hog").blur_scale;
    fp.stall_regrid = regrid == 1;
    auto f = Feature::create(fp, v.cam);
    r[regrid] = runPositioning(v.scene, v.cam, f->params(), studyLaw(f->params().type), v.desired, start, studyRun());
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
    ControlParams cp = studyLaw(f->params().type);
    cp.trust_angular = trust ? hbvs_test::ownTrust("hs") : 0.0;  // hs's own: 30 deg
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
  ControlParams cp = studyLaw(f->params().type);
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
    ControlParams cp = studyLaw("hs");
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
    ControlParams cp = studyLaw("hs");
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
    FeatureParams fp = hbvs_test::disjointFeature("hs_synth");
    fp.depth = 0.8;
    fp.blur_sigma = 2.0;
    fp.cell_overlap = hbvs_test::ownFeature(fp.type).cell_overlap;
    fp = noRefine(fp);
    fp.robust = regrid < 2 ? "none" : hbvs_test::ownFeature("hs_synth").robust;
    fp.stall_regrid = regrid != 0;  // hs_synth's own: on
    auto f = Feature::create(fp, cam);
    const ControlParams cp = hbvs_test::servoYamlLaw(f->params().type);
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
