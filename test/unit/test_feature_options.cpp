// The features' options: hs_synth's hue cut and fade, the colour features' dark weights and rest
// bin, robust weights of the cells, relighting the desired image.
#include "hbvs/bspline.h"
#include "hbvs/feature.h"
#include "hbvs/control_law.h"
#include "hbvs/image_ops.h"
#include "feature_checks.h"
#include "test_helpers.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <numeric>

using namespace hbvs;
using namespace hbvs_test;  // its helpers: test_helpers.h, study_view.h, feature_checks.h

TEST(HsSynth, HueCutKeepsTheInteractionMatrixOnARedScene)
{
  // retina.jpg is red: ~80 % of its saturated pixels lie within 20 deg of HSV's hue origin, where
  // (H + S) / 2 jumps by half the gray range. Cut at the desired image's least populated hue
  // (hs_synth_hue_origin -1), the synthesised image has no jump there and the interaction matrix
  // matches the finite differences. (The jumps barely change the local derivative, they put false
  // minima into the cost: docs/results.md.)
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene("textures/retina.jpg");
  cv::Mat dimg, cimg;
  const Pose current = renderDerivativeCheck(s, cam, dimg, cimg);
  FeatureParams cut = paramsFor("hs_synth");
  cut.hs_synth_hue_origin = -1.0;
  auto f = Feature::create(cut, cam);
  f->setDesired(dimg);
  FeatureResult res;
  f->compute(cimg, res);
  EXPECT_EQ(res.valid_cells, f->size());
  expectMatchesFiniteDifferences(*f, s, cam, current, dimg, res.L, "hs_synth retina");
  for (double bad : {360.0, -0.5, std::nan("")})
  {
    FeatureParams p = paramsFor("hs_synth");
    p.hs_synth_hue_origin = bad;
    EXPECT_THROW(Feature::create(p, cam), std::invalid_argument) << bad;
  }
}

TEST(HsSynth, HueFadeMakesTheSynthesisedImageContinuousAcrossTheCut)
{
  // Two uniform, fully saturated views whose hues lie 2 deg either side of the cut (HSV's origin):
  // with the paper's (H + S) / 2 their gray levels are half the range apart (~254 and ~128), so
  // their histograms share nothing; with hs_synth_hue_fade the hue term is 0 at the cut from both
  // sides and their histograms nearly coincide. Hues far from the cut are not touched by the fade.
  const CameraIntrinsics cam = hbvs_test::camera();
  auto uniform = [&](double hue_deg) {
    cv::Mat hsv(cam.height, cam.width, CV_32FC3, cv::Scalar(hue_deg, 1.0, 200.0)), bgr;
    cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
    return bgr;
  };
  auto histogram = [&](double fade, double hue_deg) {
    FeatureParams p = paramsFor("hs_synth");
    p.hs_synth_hue_fade = fade;
    auto f = Feature::create(p, cam);
    f->setDesired(uniform(hue_deg));
    return f->desiredHistogram(0);
  };
  auto matusita = [](const std::vector<double>& a, const std::vector<double>& b) {
    double d = 0.0;
    for (size_t i = 0; i < a.size(); ++i)
      d += (std::sqrt(a[i]) - std::sqrt(b[i])) * (std::sqrt(a[i]) - std::sqrt(b[i]));
    return d;
  };
  const double jump = matusita(histogram(0.0, 358.0), histogram(0.0, 2.0));
  const double faded = matusita(histogram(30.0, 358.0), histogram(30.0, 2.0));
  std::printf("[ hs_synth hue fade  ] 358 vs 2 deg: Matusita %.4f without the fade, %.4f with 30 deg\n", jump, faded);
  EXPECT_GT(jump, 1.9);  // disjoint histograms: 2 at most
  EXPECT_LT(faded, 0.05);
  const std::vector<double> a = histogram(0.0, 180.0), b = histogram(30.0, 180.0);
  EXPECT_LT(matusita(a, b), 1e-12);
  for (double bad : {-1.0, 181.0, std::nan("")})
  {
    FeatureParams p = paramsFor("hs_synth");
    p.hs_synth_hue_fade = bad;
    EXPECT_THROW(Feature::create(p, cam), std::invalid_argument) << bad;
  }
}

TEST(Colour, DarkPixelWeightIsIlluminationInvariantAndKeepsTheInteractionMatrix)
{
  // hs_dark / hs_synth_dark fade hue and saturation out at dark pixels, relative to the image's mean
  // value: the desired image at half its brightness gives the same histograms (float images: no
  // rounding), the weight changes the histograms of the test scene (it has dark parts), and the
  // interaction matrix still matches the finite differences.
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  cv::Mat dimg, cimg;
  const Pose current = renderDerivativeCheck(s, cam, dimg, cimg);
  for (const std::string t : {"hs", "hs_synth"})
  {
    FeatureParams dark = paramsFor(t), plain_params = paramsFor(t);
    (t == "hs" ? dark.hs_dark : dark.hs_synth_dark) = 0.2;
    plain_params.hs_dark = plain_params.hs_synth_dark = 0.0;
    auto f = Feature::create(dark, cam);
    f->setDesired(dimg);
    FeatureResult res;
    f->compute(0.5 * dimg, res);
    EXPECT_EQ(res.valid_cells, f->size()) << t;
    EXPECT_LT(res.cost, 1e-9) << t;
    auto plain = Feature::create(plain_params, cam);
    plain->setDesired(dimg);
    double moved = 0.0;
    for (int k = 0; k < f->size(); ++k)
    {
      const std::vector<double> a = f->desiredHistogram(k), b = plain->desiredHistogram(k);
      for (size_t i = 0; i < a.size(); ++i)
        moved += 0.5 * std::abs(a[i] - b[i]);
    }
    EXPECT_GT(moved / f->size(), 0.01) << t;  // mean share of a cell's mass that moved bin
    f->compute(cimg, res);
    expectMatchesFiniteDifferences(*f, s, cam, current, dimg, res.L, t + " dark");
    for (double bad : {-0.1, 0.31, std::nan("")})
    {
      FeatureParams p = paramsFor(t);
      (t == "hs" ? p.hs_dark : p.hs_synth_dark) = bad;
      EXPECT_THROW(Feature::create(p, cam), std::invalid_argument) << t << " " << bad;
    }
  }
}

namespace
{
/// hs without (FeatureParams::hs_achromatic false, `plain`) and with the colourless share's bin
/// (`rest`), both given `desired`.
void hsWithAndWithoutRestBin(const CameraIntrinsics& cam, const cv::Mat& desired, std::unique_ptr<Feature>& plain,
                             std::unique_ptr<Feature>& rest)
{
  FeatureParams p = paramsFor("hs");
  p.hs_achromatic = false;
  plain = Feature::create(p, cam);
  p.hs_achromatic = true;
  rest = Feature::create(p, cam);
  plain->setDesired(desired);
  rest->setDesired(desired);
}
}  // namespace

TEST(Colour, TheRestBinCountsTheColourlessShareOfACell)
{
  // FeatureParams::hs_achromatic: a cell's histogram is the share q(i) = c p(i) of its N pixels over
  // the hue-saturation bins (c = W / N, p the paper's histogram over the saturated pixels) and its
  // colourless share 1 - c in one more bin; its interaction rows and the desired image's per-bin
  // Jacobian are those of that distribution.
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  cv::Mat dimg, cimg;
  const Pose current = renderDerivativeCheck(s, cam, dimg, cimg);
  std::unique_ptr<Feature> plain, rest;
  hsWithAndWithoutRestBin(cam, dimg, plain, rest);
  double most_colourless = 0.0;
  for (int k = 0; k < rest->size(); ++k)
  {
    const std::vector<double> q = rest->desiredHistogram(k), p = plain->desiredHistogram(k);
    ASSERT_EQ(q.size(), p.size() + 1);
    EXPECT_NEAR(std::accumulate(q.begin(), q.end(), 0.0), 1.0, 1e-9) << "cell " << k;
    const double c = 1.0 - q.back();
    for (size_t i = 0; i < p.size(); ++i)
      EXPECT_NEAR(q[i], c * p[i], 1e-9) << "cell " << k << " bin " << i;
    most_colourless = std::max(most_colourless, q.back());
  }
  EXPECT_GT(most_colourless, 0.05) << "the test scene has colourless parts";
  FeatureResult res;
  rest->compute(cimg, res);
  EXPECT_EQ(res.valid_cells, rest->size());
  expectMatchesFiniteDifferences(*rest, s, cam, current, dimg, res.L, "hs rest bin");

  // The desired image's per-bin Jacobian (esm, near-goal terms) contracts exactly to the rows.
  FeatureParams rest_params = rest->params();
  rest_params.hellinger = false;
  auto raw = Feature::create(rest_params, cam);
  raw->setDesired(dimg);
  raw->compute(cimg, res);
  rest_params.esm = true;
  auto at_current = Feature::create(rest_params, cam);
  at_current->setDesired(cimg);
  ASSERT_EQ(at_current->desiredJacobian(0).rows(), static_cast<Eigen::Index>(at_current->desiredHistogram(0).size()));
  EXPECT_LT(worstContraction(*at_current, *raw, res), 1e-9);

  // A colourless view is still a fault, not a cost of 0.
  cv::Mat gray;
  cv::cvtColor(dimg, gray, cv::COLOR_BGR2GRAY);
  cv::cvtColor(gray, gray, cv::COLOR_GRAY2BGR);
  FeatureParams bp = paramsFor("hs");
  bp.hs_achromatic = true;
  auto blind = Feature::create(bp, cam);
  blind->setDesired(gray);
  blind->compute(gray, res);
  EXPECT_EQ(res.valid_cells, 0);
}

TEST(Colour, TheRestBinSeesAViewSlideOffAColouredPlane)
{
  // A plane of one colour on a black background: wherever a cell holds some of the plane, the
  // paper's histogram (over the saturated pixels only) is that colour, so the camera can slide
  // 3 cm sideways with a cost of exactly 0: hs is blind to it. With the rest bin the cells' share of
  // colour changes, the cost grows with the offset, and its gradient points back to the goal.
  const CameraIntrinsics cam = hbvs_test::camera();
  Scene s;
  s.background = cv::Vec3f(0, 0, 0);
  Plane plane;
  plane.texture = cv::Mat(64, 64, CV_32FC3, cv::Scalar(40, 60, 200));
  plane.width = plane.height = 0.4;
  s.planes.push_back(plane);
  Renderer r;
  cv::Mat dimg;
  r.render(s, cam, hbvs_test::desiredPose(), CV_32FC3, dimg);
  std::unique_ptr<Feature> plain, rest;
  hsWithAndWithoutRestBin(cam, dimg, plain, rest);
  double last = 0.0;
  for (double dx : {0.015, 0.03})
  {
    cv::Mat cimg;
    r.render(s, cam, hbvs_test::desiredPose() * poseFromXyzRpy(dx, 0, 0, 0, 0, 0), CV_32FC3, cimg);
    FeatureResult a, b;
    plain->compute(cimg, a);
    rest->compute(cimg, b);
    EXPECT_GT(a.valid_cells, 0) << dx;
    EXPECT_LT(a.cost, 1e-12) << dx << ": the paper's hs sees no offset";
    EXPECT_EQ(b.valid_cells, a.valid_cells) << dx;
    EXPECT_GT(b.cost, 2.0 * last + 1e-3) << dx;
    // the camera is dx along its x: going back (-x) must lower the cost, d cost/dt = 2 g . xi < 0
    EXPECT_GT(b.g[0], 0.0) << dx;
    last = b.cost;
  }
}

// FeatureParams::robust: one-sided weights of the cells' distances (robustCellWeights).
TEST(Robust, WeightsAreOneSidedAndZeroBeyondTukeysCut)
{
  const double d[7] = {1.0, 1.1, 0.9, 1.05, 0.2, 10.0, 3.0};
  const char valid[7] = {1, 1, 1, 1, 1, 1, 0};
  double w[7], scratch[7];
  robustCellWeights(robustType("tukey"), 4.685, d, valid, 7, w, scratch);
  // median 1.0; every cell at or below it keeps its whole weight, the far one none, the invalid none
  for (int k : {0, 2, 4})
    EXPECT_EQ(w[k], 1.0) << k;
  EXPECT_GT(w[1], 0.9);
  EXPECT_LT(w[1], 1.0);
  EXPECT_EQ(w[5], 0.0);
  EXPECT_EQ(w[6], 0.0);
  robustCellWeights(robustType("huber"), 1.345, d, valid, 7, w, scratch);
  EXPECT_GT(w[5], 0.0);  // Huber's weight never reaches 0 ...
  EXPECT_LT(w[5], 0.1);  // ... but the far cell pulls ~c s / (d - m) of its share
  EXPECT_EQ(w[0], 1.0);
  robustCellWeights(robustType("none"), 4.685, d, valid, 7, w, scratch);
  for (int k = 0; k < 6; ++k)
    EXPECT_EQ(w[k], 1.0);
  // fewer than 3 valid cells: nothing to compare with, weight 1
  const char two[3] = {1, 1, 0};
  robustCellWeights(robustType("tukey"), 4.685, d + 4, two, 3, w, scratch);
  EXPECT_EQ(w[0], 1.0);
  EXPECT_EQ(w[1], 1.0);
  EXPECT_EQ(w[2], 0.0);
  // cells that agree to the last digit (a median absolute deviation of 0): the scale's floor keeps
  // a cell 10 % above them
  const double same[5] = {1.0, 1.0, 1.0, 1.0, 1.1};
  const char all[5] = {1, 1, 1, 1, 1};
  robustCellWeights(robustType("tukey"), 4.685, same, all, 5, w, scratch);
  EXPECT_GT(w[4], 0.9);
}

TEST(Robust, BadNamesAndConstantsAreRefused)
{
  FeatureParams p = paramsFor("hs");
  p.robust = "cauchy";
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p.robust = "tukey";
  EXPECT_NO_THROW(p.validate());
  p.robust_c = 0.0;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p.robust_c = -1.0;
  for (double bad : {1.0, -0.5, 2.0})
  {
    p.robust_release = bad;
    EXPECT_THROW(p.validate(), std::invalid_argument) << bad;
  }
  p.robust_release = 0.01;
  EXPECT_NO_THROW(p.validate());
  p.robust_engage = 1e-3;  // the weights would stop before they start
  EXPECT_THROW(p.validate(), std::invalid_argument);
  FeatureParams q = paramsFor("photometric");
  q.robust = "tukey";
  try
  {
    q.validate();
    ADD_FAILURE() << "photometric with robust weights was accepted";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("robust"), std::string::npos) << e.what();
  }
}

// An occluder (a patch of another texture) in the current image at the goal: without weights the
// patch's cells command a twist; with Tukey's weights every cell the patch reaches has weight 0, so
// the twist is what the unoccluded view gives: 0 for intensity, whose other cells do not change at
// all (and keep weight 1); hog, hs_synth and hs normalise by the whole image (the mean gradient; the
// mean value, which hs_dark's and hs_synth_dark's thresholds follow), so the patch moves every cell a
// little, their weights spread and a twist of at most 2e-3 of the unweighted one is left (hog 3e-4,
// hs 2e-4, hs_synth 1.2e-3).
TEST(Robust, AnOccludedPatchStopsPullingAtTheGoal)
{
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  Renderer r;
  cv::Mat desired;
  r.render(s, cam, hbvs_test::desiredPose(), CV_8UC3, desired);
  cv::Mat patch = cv::imread(hbvs_test::dataDir() + "/textures/astronaut.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(patch.empty());
  cv::Mat current = desired.clone();
  const cv::Rect box(cam.width * 3 / 4, cam.height * 3 / 4, cam.width / 6, cam.height / 6);
  cv::resize(patch, current(box), box.size());
  ControlParams cp;
  for (const std::string& t : kHistograms)
  {
    Twist v[2];
    FeatureResult res[2];
    std::vector<cv::Rect> cells;
    for (int robust = 0; robust < 2; ++robust)
    {
      FeatureParams p = paramsFor(t);
      p.cell_overlap = hbvs_test::ownFeature(p.type).cell_overlap;
      p.pyramid_level = 0;
      p.robust = robust ? "tukey" : "none";
      p.robust_engage = 1.0;  // from the first frame (hs_synth's own: from 0.1 % of its first cost)
      auto f = Feature::create(p, cam);
      f->setDesired(desired);
      f->compute(current, res[robust]);
      v[robust] = computeVelocity(res[robust].H, res[robust].g, cp);
      cells = f->cells();
    }
    ASSERT_EQ(res[1].weights.size(), res[1].error.size()) << t;
    // the cells the patch reaches, the blur's reach (3 sigma) included, and those well away from it
    const int reach = static_cast<int>(std::ceil(3.0 * FeatureParams().blur_sigma * 4.0 / 3.0)) + 2;
    const cv::Rect near(box.x - reach, box.y - reach, box.width + 2 * reach, box.height + 2 * reach);
    int touched = 0;
    for (size_t k = 0; k < cells.size(); ++k)
    {
      const double w = res[1].weights[static_cast<int>(k)];
      if ((cells[k] & box).area() > 0)
      {
        EXPECT_EQ(w, 0.0) << t << " cell " << k;
        ++touched;
      }
      else if ((cells[k] & near).area() == 0 && t == "intensity")
      {
        EXPECT_EQ(w, 1.0) << t << " cell " << k;
      }
    }
    std::printf("[ %-11s ] patch in %d of %zu cells: |v| %.4g m/s %.4g rad/s without weights, %.3g %.3g with\n",
                t.c_str(), touched, cells.size(), v[0].head<3>().norm(), v[0].tail<3>().norm(), v[1].head<3>().norm(),
                v[1].tail<3>().norm());
    EXPECT_GT(touched, 0) << t;
    EXPECT_GT(v[0].norm(), 0.1) << t;
    EXPECT_LT(v[1].norm(), 2e-3 * v[0].norm()) << t;
    if (t == "intensity")
    {
      EXPECT_EQ(v[1].norm(), 0.0) << t;
      EXPECT_EQ(res[1].residual, 0.0) << t;
    }
  }
}

// The robust weights' runs: the desired image, a frame 20 mm / 3 deg from it and one 0.4 mm from it.
static void renderFarAndNear(const CameraIntrinsics& cam, int type, cv::Mat& desired, cv::Mat& far, cv::Mat& near)
{
  const Scene s = hbvs_test::planeScene();
  Renderer r;
  r.render(s, cam, hbvs_test::desiredPose(), type, desired);
  r.render(s, cam, hbvs_test::desiredPose() * poseFromXyzRpy(0.02, -0.01, 0.02, 2 * kDeg, -1 * kDeg, 3 * kDeg), type, far);
  r.render(s, cam, hbvs_test::desiredPose() * poseFromXyzRpy(0.0003, 0, 0.0003, 0, 0, 0), type, near);
}

// FeatureParams::robust_release: hog's default weights (Huber's, from the first frame) stop once the
// weighted cost has fallen to 1 % of the first frame's, for the rest of the run; restart() starts over,
// a regrid after a stall goes on without them, and weights that never release (an occluder's)
// do not stop.
TEST(Robust, HogsWeightsStopOnceTheCostHasFallen)
{
  const CameraIntrinsics cam = hbvs_test::camera();
  cv::Mat desired, far, near;
  renderFarAndNear(cam, CV_8UC1, desired, far, near);
  const FeatureParams p = paramsFor("hog");  // hog's own weights (config/features/hog.yaml)
  ASSERT_EQ(p.robust, "huber");
  EXPECT_DOUBLE_EQ(p.robust_engage, 1.0);
  EXPECT_DOUBLE_EQ(p.robust_release, 0.01);
  auto f = Feature::create(p, cam);
  f->setDesired(desired);
  FeatureResult res;
  f->compute(far, res);
  EXPECT_EQ(res.weights.size(), res.error.size());  // weighted from the first frame
  const double first = res.cost;
  f->compute(near, res);
  ASSERT_LT(res.cost, 0.01 * first);
  EXPECT_EQ(res.weights.size(), 0);  // released ...
  f->compute(far, res);
  EXPECT_EQ(res.weights.size(), 0);  // ... for the rest of the run
  f->restart();
  f->compute(far, res);
  EXPECT_EQ(res.weights.size(), res.error.size());  // a new run starts weighted
  EXPECT_EQ(stallRegrid(p).robust, "none");
  EXPECT_EQ(stallRegrid(paramsFor("hs_synth")).robust, "tukey");  // no release: kept
  FeatureParams q = p;
  q.robust = "tukey";  // an occluder's: to the end
  q.robust_release = 0.0;
  auto g = Feature::create(q, cam);
  g->setDesired(desired);
  g->compute(far, res);
  g->compute(near, res);
  EXPECT_EQ(res.weights.size(), res.error.size());
}

// FeatureParams::robust_engage: the weights apply once the weighted cost has fallen to that fraction
// of the run's first, and from then on; restart() (a new run towards the same goal) starts over.
TEST(Robust, EngageOnceTheCostHasFallenAndStartOverOnRestart)
{
  const CameraIntrinsics cam = hbvs_test::camera();
  cv::Mat desired, far, near;
  renderFarAndNear(cam, CV_8UC3, desired, far, near);
  FeatureParams p = paramsFor("hs_synth");
  ASSERT_EQ(p.robust, "tukey");  // hs_synth's own: Tukey's from 1e-3 of the first cost
  ASSERT_DOUBLE_EQ(p.robust_engage, 1e-3);
  auto f = Feature::create(p, cam);
  f->setDesired(desired);
  FeatureResult res;
  f->compute(far, res);
  EXPECT_EQ(res.weights.size(), 0);  // the first frame: not engaged
  const double first = res.cost;
  f->compute(near, res);
  ASSERT_LT(res.cost, 1e-3 * first);
  EXPECT_EQ(res.weights.size(), res.error.size());  // engaged ...
  f->compute(far, res);
  EXPECT_EQ(res.weights.size(), res.error.size());  // ... and stays engaged within the run
  f->restart();
  f->compute(far, res);
  EXPECT_EQ(res.weights.size(), 0);  // a new run starts unweighted
  FeatureParams q = p;
  q.robust = "none";
  auto g = Feature::create(q, cam);
  g->setDesired(desired);
  g->compute(near, res);
  EXPECT_EQ(res.weights.size(), 0);
}

// FeatureParams::relight: below the feature's light gain (1/3 for hog) the desired image is compared
// under the current image's light, scaled and rounded like it, and derived again as the light moves;
// above it, and for a feature without it, the desired image itself, to the bit.
TEST(Relight, TheDesiredImageIsSeenUnderTheCurrentLight)
{
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene scene = hbvs_test::planeScene();
  const Pose goal = hbvs_test::desiredPose();
  Renderer renderer;
  std::mt19937 rng(1);
  cv::Mat desired, dim, dimmer, half;
  renderer.render(scene, cam, goal, CV_8UC1, desired);
  ImageEffects fx;
  fx.illumination = 0.1;
  renderer.render(scene, cam, goal, CV_8UC1, dim, fx, 0.0, rng);
  fx.illumination = 0.08;
  renderer.render(scene, cam, goal, CV_8UC1, dimmer, fx, 0.0, rng);
  fx.illumination = 0.5;
  renderer.render(scene, cam, goal, CV_8UC1, half, fx, 0.0, rng);
  FeatureParams on = paramsFor("hog"), off = on;
  off.relight = 0.0;
  EXPECT_NEAR(on.relight, 1.0 / 3.0, 1e-12);
  auto a = Feature::create(on, cam), b = Feature::create(off, cam);
  a->setDesired(desired);
  b->setDesired(desired);
  FeatureResult ra, rb;
  // the goal under 10 % light: against the relit desired image only the double rounding is left
  a->compute(dim, ra);
  b->compute(dim, rb);
  std::printf("[ hog        ] the goal at 10 %% light: cost %.3g relit (at %.4f), %.3g against the desired image\n",
              ra.cost, a->light(), rb.cost);
  EXPECT_NEAR(a->light(), 0.1, 0.002);
  EXPECT_EQ(b->light(), 1.0);
  EXPECT_LT(ra.cost, 0.3 * rb.cost) << "the dim image's rounding is in the relit desired image too";
  // a light that moves: relit again
  a->compute(dimmer, ra);
  EXPECT_NEAR(a->light(), 0.08, 0.002);
  // above the gain: the desired image itself, the same terms as without relight
  a->compute(half, ra);
  b->compute(half, rb);
  EXPECT_EQ(a->light(), 1.0);
  EXPECT_EQ(ra.cost, rb.cost);
  EXPECT_TRUE(ra.g == rb.g);
  EXPECT_TRUE(ra.H == rb.H);
  // a new desired image starts under its own light
  a->compute(dim, ra);
  EXPECT_LT(a->light(), 1.0);
  a->setDesired(desired);
  EXPECT_EQ(a->light(), 1.0);
  // the features that are not light-invariant have none by default
  for (const char* t : {"intensity", "photometric"})
  {
    auto c = Feature::create(paramsFor(t), cam);
    c->setDesired(desired);
    FeatureResult rc;
    c->compute(dim, rc);
    EXPECT_EQ(c->light(), 1.0) << t;
  }
  EXPECT_NEAR(paramsFor("hs_synth").relight, 1.0 / 3.0, 1e-12);
  EXPECT_EQ(paramsFor("hs").relight, 0.0) << "hs loses precision with it";
  FeatureParams bad = on;
  bad.relight = 1.5;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

// relightImage: an 8-bit desired image holds the scene within +-0.5 gray levels; under a light gain g
// the camera rounds g x the scene. The relit value is that rounding's expectation over the interval.
TEST(Relight, TheRelitImageIsTheCamerasExpectedRounding)
{
  cv::Mat desired(1, 256, CV_8UC1);
  for (int i = 0; i < 256; ++i)
    desired.at<uchar>(0, i) = static_cast<uchar>(i);
  for (const double g : {0.1, 0.25, 0.3})
  {
    cv::Mat relit;
    relightImage(desired, g, true, relit);
    ASSERT_EQ(relit.type(), CV_32FC1);
    double worst = 0.0;
    for (int i = 0; i < 256; ++i)
    {
      double mc = 0.0;  // the expectation by quadrature over the scene's interval
      const int n = 4000;
      for (int k = 0; k < n; ++k)
        mc += std::round(g * (i - 0.5 + (k + 0.5) / n));
      worst = std::max(worst, std::abs(relit.at<float>(0, i) - mc / n));
    }
    EXPECT_LT(worst, 1e-3) << "gain " << g;
  }
  cv::Mat relit;
  relightImage(desired, 0.1, true, relit);
  EXPECT_FLOAT_EQ(relit.at<float>(0, 15), 1.5f);  // 1.45-1.55: half of it rounds to 2
  EXPECT_FLOAT_EQ(relit.at<float>(0, 14), 1.0f);
  EXPECT_FLOAT_EQ(relit.at<float>(0, 16), 2.0f);
  relightImage(desired, 0.1, false, relit);  // a float camera: scaled only
  EXPECT_FLOAT_EQ(relit.at<float>(0, 15), 1.5f);
  EXPECT_FLOAT_EQ(relit.at<float>(0, 14), 1.4f);
}
