// The features' mechanisms for other light and occlusion in closed loops (robust weights, relighting,
// the damping's rise, the finer grid near the goal), each from a start where it decides; and the finer
// grid's parameters.
#include "hbvs/sim/simulation.h"
#include "feature_checks.h"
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

/// ... and its feature: `type` at that depth, blur 1.5 px, its own cell overlap (config/features/).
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
      fp.robust_engage = 1.0;  // an occluder pulls from the first frame ...
      fp.robust_release = 0.0;  // ... to the last
      fp.hs_dark = 0.0;  // hs_dark's threshold follows the image's mean value, which the occluder moves
      auto f = Feature::create(fp, v.cam);
      r[robust] = runPositioning(v.scene, v.cam, f->params(), studyLaw(f->params().type), v.desired, start, pp);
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
    fp.relight = on ? hbvs_test::ownFeature("hog").relight : 0.0;
    auto f = Feature::create(fp, v.cam);
    r[on] = runPositioning(v.scene, v.cam, f->params(), studyLaw(f->params().type), v.desired, start, pp);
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
    ControlParams cp = studyLaw(f->params().type);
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

// FeatureParams::refine_rows / refine_cols (10 x 10 for hs_synth, hs and hog: config/features/), the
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
      r[refine] = runPositioning(v.scene, v.cam, f->params(), studyLaw(f->params().type), v.desired, v.start(c.start), studyRun());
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
// feature's own refine_light (1: any light).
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
    EXPECT_DOUBLE_EQ(fp.refine_light, 1.0) << type;
    if (!any)
      fp.refine_light = 0.02;  // the desired image's own light only
    auto f = Feature::create(fp, v.cam);
    r[any] = runPositioning(v.scene, v.cam, f->params(), studyLaw(f->params().type), v.desired, s, pp);
    std::printf("[ %-11s ] %.0f %% light, refine_light %s: %s after %d iterations (%d refines), %.4f mm %.4f deg\n",
                type, 100.0 * light, any ? "default" : "0.02", toString(r[any].outcome), r[any].iterations,
                r[any].refines, 1e3 * r[any].final_error.translation, r[any].final_error.rotation / kDeg);
  }
}
}  // namespace

// FeatureParams::refine_light (1 for hs_synth, hs and hog in config/features/: under any light): the default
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

// FeatureParams::refine_rows / refine_cols and refineGrid: the feature's finer grid near the goal
// (10 x 10 for hs_synth, hs and hog, none for intensity and photometric), never coarser than the
// grid, once; the weights that release far from the goal are off on it, those that engage near it
// apply from its first frame; bad values are refused naming the range.
TEST(Refine, TheFinerGridNearTheGoal)
{
  for (const std::string& t : featureNames())
  {
    const FeatureParams p = paramsFor(t);
    const bool refines = t == "hs_synth" || t == "hs" || t == "hog";
    EXPECT_EQ(p.refines(), refines) << t;
    if (!refines)
      continue;
    const FeatureParams f = refineGrid(p);
    EXPECT_EQ(f.grid_rows, 10) << t;
    EXPECT_EQ(f.grid_cols, 10) << t;
    EXPECT_FALSE(f.refines()) << t << ": once";
    EXPECT_NO_THROW(f.validate()) << t;
  }
  EXPECT_DOUBLE_EQ(paramsFor("hs_synth").refine_light, 1.0);
  EXPECT_DOUBLE_EQ(paramsFor("hs").refine_light, 1.0);
  EXPECT_DOUBLE_EQ(paramsFor("hog").refine_light, 1.0);
  EXPECT_EQ(refineGrid(paramsFor("hog")).robust, "none");  // Huber's far from the goal only
  const FeatureParams hs_synth = refineGrid(paramsFor("hs_synth"));
  EXPECT_EQ(hs_synth.robust, "tukey");
  EXPECT_DOUBLE_EQ(hs_synth.robust_engage, 1.0);  // near the goal from its first frame
  FeatureParams p = paramsFor("hog");
  p.grid_rows = p.grid_cols = 12;
  EXPECT_FALSE(p.refines()) << "a grid finer than the refinement's";
  p.grid_rows = p.grid_cols = 6;
  p.refine_rows = 8;
  p.refine_cols = 0;
  EXPECT_FALSE(p.refines()) << "0: off";
  p.refine_cols = 8;
  EXPECT_EQ(refineGrid(p).grid_cols, 8);
  FeatureParams light = paramsFor("hog");
  light.refine_light = 11.0;
  EXPECT_THROW(light.validate(), std::invalid_argument);
  for (const int bad : {-2, 65})
  {
    FeatureParams q = paramsFor("hog");
    q.refine_rows = bad;
    try
    {
      q.validate();
      ADD_FAILURE() << "refine_rows " << bad << " accepted";
    }
    catch (const std::invalid_argument& e)
    {
      EXPECT_NE(std::string(e.what()).find("refine_rows"), std::string::npos) << e.what();
    }
  }
}
