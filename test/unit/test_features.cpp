// The features: histograms (B-spline bins, normalised cells, overlapping and cyclic axes), the
// errors at the goal, bad images, the interaction matrices against finite differences (every
// feature, a pyramid level, the desired image's per-bin Jacobian), the pyramid, threads.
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

TEST(Histograms, NormalisedInEveryCell)
{
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  Renderer r;
  cv::Mat img;
  r.render(s, cam, hbvs_test::desiredPose(), CV_8UC3, img);
  for (const std::string& t : kHistograms)
  {
    auto f = Feature::create(paramsFor(t), cam);
    f->setDesired(img);
    ASSERT_EQ(f->size(), 36);
    for (int c = 0; c < f->size(); ++c)
    {
      const std::vector<double> p = f->desiredHistogram(c);
      // hs: 8 x 8 hue-saturation bins and the colourless share's (hs_achromatic)
      ASSERT_EQ(static_cast<int>(p.size()), t == "hs" ? 65 : featureInfo(t).default_bins);
      EXPECT_NEAR(std::accumulate(p.begin(), p.end(), 0.0), 1.0, 1e-9) << t << " cell " << c;
      for (double v : p)
        EXPECT_GE(v, 0.0);
    }
  }
}

TEST(Histograms, OverlappingCellsMatchTheirPixels)
{
  // Overlapping cells take their histograms from the blocks their edges cut the image into: each
  // cell's histogram must still be that of its own pixels (eq. 7 with the B-spline of eq. 16),
  // computed here pixel by pixel on an unblurred float image.
  const CameraIntrinsics cam = hbvs_test::camera(160, 120);
  cv::Mat img(cam.height, cam.width, CV_32FC1);
  cv::RNG rng(7);
  rng.fill(img, cv::RNG::UNIFORM, 0.0, 255.0);
  for (double overlap : {0.5, 0.3, 0.0})
  {
    FeatureParams p = paramsFor("intensity");
    p.blur_sigma = 0.0;
    p.pyramid_level = 0;
    p.cell_overlap = overlap;
    auto f = Feature::create(p, cam);
    f->setDesired(img);
    const int nb = featureInfo("intensity").default_bins;
    double worst = 0.0;
    for (int k = 0; k < f->size(); ++k)
    {
      const cv::Rect rc = f->cells()[k];
      std::vector<double> ref(nb, 0.0);
      for (int r = rc.y; r < rc.y + rc.height; ++r)
        for (int c = rc.x; c < rc.x + rc.width; ++c)
        {
          // the value as the feature stores it (float)
          const float v = static_cast<float>(img.at<float>(r, c) * ((nb - 1) / 255.0));
          const SplineWeights s = splineWeights(v);
          for (int a = 0; a < 3; ++a)
            ref[std::min(std::max(s.i0 + a, 0), nb - 1)] += s.w[a] / rc.area();
        }
      const std::vector<double> got = f->desiredHistogram(k);
      for (int i = 0; i < nb; ++i)
        worst = std::max(worst, std::abs(got[i] - ref[i]));
    }
    EXPECT_LT(worst, 1e-12) << overlap;
  }
}

TEST(Histograms, ClampedAxisKeepsMassAtTheEnds)
{
  // A black and a white image: all mass in the first / last intensity bin, nothing lost.
  const CameraIntrinsics cam = hbvs_test::camera(96, 72);
  FeatureParams p = paramsFor("intensity");
  for (int level : {0, 255})
  {
    auto f = Feature::create(p, cam);
    f->setDesired(cv::Mat(72, 96, CV_8UC1, cv::Scalar(level)));
    const std::vector<double> h = f->desiredHistogram(7);
    const double end = level == 0 ? h.front() : h.back();
    EXPECT_NEAR(end, 1.0 - 0.125, 1e-5);  // phi(0) + phi(1) folded = 0.875, phi(1) in the neighbour
    EXPECT_NEAR(std::accumulate(h.begin(), h.end(), 0.0), 1.0, 1e-12);
  }
}

TEST(Histograms, CyclicOrientationAxisIsContinuousAcrossPi)
{
  // Ramps whose gradient orientation is just below and just above pi (unsigned: just above 0).
  const CameraIntrinsics cam = hbvs_test::camera(96, 72);
  FeatureParams p = paramsFor("hog");
  p.grid_rows = p.grid_cols = 1;
  p.blur_sigma = 0.0;
  auto hist = [&](double theta) {
    cv::Mat img(72, 96, CV_32FC1);
    for (int r = 0; r < 72; ++r)
      for (int c = 0; c < 96; ++c)
        img.at<float>(r, c) = static_cast<float>(128.0 + 1.5 * (std::cos(theta) * c + std::sin(theta) * r));
    auto f = Feature::create(p, cam);
    f->setDesired(img);
    return f->desiredHistogram(0);
  };
  const double eps = 1e-3;
  const auto a = hist(M_PI - eps), b = hist(M_PI + eps), c = hist(M_PI / 2);
  double dab = 0, dac = 0;
  for (size_t i = 0; i < a.size(); ++i)
  {
    dab += std::fabs(a[i] - b[i]);
    dac += std::fabs(a[i] - c[i]);
  }
  EXPECT_LT(dab, 0.02);  // neighbours across the seam
  EXPECT_GT(dac, 1.0);   // a really different orientation
  // Orientation ~pi == 0 (unsigned): bin 0 takes phi(0), its cyclic neighbours 9 and 1 phi(1).
  EXPECT_NEAR(a.front(), 0.75, 0.01);
  EXPECT_NEAR(a.back(), 0.125, 0.01);
  EXPECT_NEAR(a[1], 0.125, 0.01);
}

TEST(Features, ZeroErrorAtTheDesiredImage)
{
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  Renderer r;
  cv::Mat img;
  r.render(s, cam, hbvs_test::desiredPose(), CV_8UC3, img);
  ControlParams cp;
  for (const std::string& t : kAll)
  {
    auto f = Feature::create(paramsFor(t), cam);
    f->setDesired(img);
    FeatureResult res;
    f->compute(img, res);
    EXPECT_EQ(res.cost, 0.0) << t;
    EXPECT_EQ(res.g.squaredNorm(), 0.0) << t;
    bool ok = false;
    const Twist v = computeVelocity(res.H, res.g, cp, &ok);
    EXPECT_TRUE(ok);
    EXPECT_EQ(v.squaredNorm(), 0.0) << t;
  }
}

TEST(Features, BadImagesAreRefusedWithClearErrors)
{
  const CameraIntrinsics cam = hbvs_test::camera();
  auto expectThrow = [](auto fn, const std::string& needle) {
    try
    {
      fn();
      ADD_FAILURE() << "no exception, expected one mentioning '" << needle << "'";
    }
    catch (const std::invalid_argument& e)
    {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  auto f = Feature::create(paramsFor("hs"), cam);
  expectThrow([&] { f->setDesired(cv::Mat()); }, "empty");
  expectThrow([&] { f->setDesired(cv::Mat(240, 320, CV_8UC1, cv::Scalar(3))); }, "colour");
  expectThrow([&] { f->setDesired(cv::Mat(100, 320, CV_8UC3)); }, "320x240");
  expectThrow([&] { f->setDesired(cv::Mat(240, 320, CV_16UC3)); }, "8-bit or float");
  FeatureResult res;
  expectThrow([&] { f->compute(cv::Mat(240, 320, CV_8UC3), res); }, "no desired image");
  cv::Mat nan(240, 320, CV_32FC3, cv::Scalar(1, 2, 3));
  nan.at<cv::Vec3f>(10, 10)[1] = std::numeric_limits<float>::quiet_NaN();
  expectThrow([&] { f->setDesired(nan); }, "NaN");
  FeatureParams p;
  p.bins = 1;
  expectThrow([&] { Feature::create(p, cam); }, "bins = 1");
  p = FeatureParams();
  p.depth = -1;
  expectThrow([&] { Feature::create(p, cam); }, "depth");
  for (double b : {0.0, 4.5, -2.0, std::nan("")})
  {
    p = FeatureParams();
    p.blur_scale = b;
    expectThrow([&] { Feature::create(p, cam); }, "blur_scale");
  }
  p = hbvs_test::ownFeature("hog");
  EXPECT_DOUBLE_EQ(p.effectiveBlur(), p.blur_sigma * 4.0 / 3.0);  // hog's own blur_scale (config/features/hog.yaml)
  p.blur_scale = 1.0;
  EXPECT_DOUBLE_EQ(p.effectiveBlur(), p.blur_sigma);
  p = FeatureParams();
  p.grid_rows = 40;
  expectThrow([&] { Feature::create(p, hbvs_test::camera(96, 72)); }, "too small");
  CameraIntrinsics bad = cam;
  bad.fx = 0;
  expectThrow([&] { Feature::create(FeatureParams(), bad); }, "uncalibrated");
  expectThrow([&] { featureInfo("sift"); }, "valid are");
}

// The analytic interaction matrix of every feature against central finite differences of the
// rendered scene along each of the 6 DoF. Column agreement is measured by the cosine between
// the analytic and numeric columns over all cells (all pixels for photometric) and the ratio of
// their norms. The model's approximations (constant depth Z, the OFCE on a discretely filtered
// image) keep them from being identical; a wrong sign, axis or factor would fail by far.
class InteractionMatrix : public ::testing::TestWithParam<std::string>
{
};

TEST_P(InteractionMatrix, MatchesFiniteDifferences)
{
  const std::string t = GetParam();
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  cv::Mat dimg, cimg;
  const Pose current = renderDerivativeCheck(s, cam, dimg, cimg);
  auto f = Feature::create(paramsFor(t), cam);
  f->setDesired(dimg);
  Eigen::MatrixXd L;
  if (t == "photometric")
  {
    Eigen::VectorXd e;
    photometricFull(f->params(), cam, cimg, dimg, e, L);
  }
  else
  {
    FeatureResult res;
    f->compute(cimg, res);
    L = res.L;
    EXPECT_EQ(res.valid_cells, f->size());
  }
  expectMatchesFiniteDifferences(*f, s, cam, current, dimg, L, t);
}

INSTANTIATE_TEST_SUITE_P(AllFeatures, InteractionMatrix, ::testing::ValuesIn(kAll),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });

// The same check on a pyramid level: 640x480 input worked at 320x240 (pyramid_level 1), with the
// intrinsics halved; a wrong scale of fx or cx would fail it.
class InteractionMatrixOnAPyramidLevel : public ::testing::TestWithParam<std::string>
{
};

TEST_P(InteractionMatrixOnAPyramidLevel, MatchesFiniteDifferences)
{
  const std::string t = GetParam();
  const CameraIntrinsics cam = hbvs_test::camera(640, 480);
  const Scene s = hbvs_test::planeScene("textures/coffee.png", 1200.0);
  cv::Mat dimg, cimg;
  const Pose current = renderDerivativeCheck(s, cam, dimg, cimg);
  FeatureParams p = paramsFor(t);
  p.blur_sigma = 4.0;
  p.pyramid_level = 1;
  auto f = Feature::create(p, cam);
  ASSERT_EQ(f->pyramidLevel(), 1);
  ASSERT_EQ(f->workCamera().width, 320);
  f->setDesired(dimg);
  FeatureResult res;
  f->compute(cimg, res);
  EXPECT_EQ(res.valid_cells, f->size());
  expectMatchesFiniteDifferences(*f, s, cam, current, dimg, res.L, t + " level 1");
}

INSTANTIATE_TEST_SUITE_P(HistogramFeatures, InteractionMatrixOnAPyramidLevel, ::testing::ValuesIn(kHistograms),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });

TEST(Pyramid, PyrDownFloatIsTheClampedBinomialFilter)
{
  // Against the definition: out(v, u) = sum_ij k_i k_j in(clamp(2v + i), clamp(2u + j)), k = [1 4 6 4 1] / 16,
  // for even and odd sizes, gray and BGR, down to 5 px wide.
  const float k[5] = {1.f / 16, 4.f / 16, 6.f / 16, 4.f / 16, 1.f / 16};
  cv::RNG rng(3);
  for (const cv::Size sz : {cv::Size(64, 48), cv::Size(33, 17), cv::Size(5, 6), cv::Size(6, 5)})
    for (int ch : {1, 3})
    {
      cv::Mat in(sz, CV_32FC(ch)), out, tmp;
      rng.fill(in, cv::RNG::UNIFORM, 0.0, 255.0);
      pyrDownFloat(in, out, tmp);
      ASSERT_EQ(out.cols, (sz.width + 1) / 2);
      ASSERT_EQ(out.rows, (sz.height + 1) / 2);
      double worst = 0.0;
      for (int v = 0; v < out.rows; ++v)
        for (int u = 0; u < out.cols; ++u)
          for (int c = 0; c < ch; ++c)
          {
            double ref = 0.0;
            for (int i = -2; i <= 2; ++i)
              for (int j = -2; j <= 2; ++j)
              {
                const int r = std::clamp(2 * v + i, 0, sz.height - 1), q = std::clamp(2 * u + j, 0, sz.width - 1);
                ref += k[i + 2] * k[j + 2] * in.ptr<float>(r)[q * ch + c];
              }
            worst = std::max(worst, std::abs(ref - out.ptr<float>(v)[u * ch + c]));
          }
      EXPECT_LT(worst, 1e-3) << sz << " " << ch << " channel(s)";  // float rounding of values up to 255
    }
}

TEST(Pyramid, PyrDown8uIsPyrDownFloatOfTheBytesToTheLastBit)
{
  // The 8-bit first level (no conversion pass) must give the float path's bits, extremes included.
  cv::RNG rng(5);
  for (const cv::Size sz : {cv::Size(64, 48), cv::Size(33, 17), cv::Size(5, 6), cv::Size(6, 5)})
    for (int ch : {1, 3})
    {
      cv::Mat in(sz, CV_8UC(ch)), f, ref, out, tmp;
      rng.fill(in, cv::RNG::UNIFORM, 0, 256);
      in.row(0).setTo(cv::Scalar::all(255));
      in.col(sz.width - 1).setTo(cv::Scalar::all(255));
      in.convertTo(f, CV_32F);
      pyrDownFloat(f, ref, tmp);
      pyrDown8u(in, out, tmp);
      ASSERT_EQ(out.type(), ref.type());
      ASSERT_EQ(out.size(), ref.size());
      EXPECT_EQ(cv::norm(out, ref, cv::NORM_INF), 0.0) << sz << " " << ch << " channel(s)";
    }
  cv::Mat f32(4, 4, CV_32FC1, cv::Scalar(1)), out, tmp;
  EXPECT_THROW(pyrDown8u(f32, out, tmp), std::invalid_argument);
}

TEST(Pyramid, LevelsAndIntrinsics)
{
  // pyrDownFloat keeps the input's pixel (2u, 2v) at (u, v): a linear ramp stays exact inside.
  cv::Mat ramp(9, 11, CV_32FC1), out, tmp;
  for (int r = 0; r < ramp.rows; ++r)
    for (int c = 0; c < ramp.cols; ++c)
      ramp.at<float>(r, c) = 3.f * c + 5.f * r;
  pyrDownFloat(ramp, out, tmp);
  ASSERT_EQ(out.cols, 6);
  ASSERT_EQ(out.rows, 5);
  for (int v = 1; v < 4; ++v)
    for (int u = 1; u < 5; ++u)
      EXPECT_NEAR(out.at<float>(v, u), 3.f * 2 * u + 5.f * 2 * v, 1e-4);
  const CameraIntrinsics cam = CameraIntrinsics::fromFov(640, 480, 60.0);
  const CameraIntrinsics c2 = pyramidIntrinsics(cam, 2);
  EXPECT_EQ(c2.width, 160);
  EXPECT_EQ(c2.height, 120);
  EXPECT_DOUBLE_EQ(c2.fx, cam.fx / 4);
  EXPECT_DOUBLE_EQ(c2.cx, cam.cx / 4);
  // Automatic level: the deepest with >= kMinWorkBlur px of blur left (6 px at 640x480: level 2)
  // and cells of >= kMinAutoCell px (a 160x120 image at 6 px stays at full resolution).
  FeatureParams p;
  p.blur_sigma = 6.0;
  p.pyramid_level = -1;
  EXPECT_EQ(pyramidLevel(p, 640, 480), 2);
  EXPECT_NEAR(workBlur(p, 2), std::sqrt(36.0 - 5.0) / 4.0, 1e-12);
  EXPECT_EQ(pyramidLevel(p, 160, 120), 0);
  EXPECT_EQ(pyramidLevel(p, 320, 240), 1);
  p.blur_sigma = 12.0;
  EXPECT_EQ(pyramidLevel(p, 1280, 960), 3);
  p.blur_sigma = 1.5;
  EXPECT_EQ(pyramidLevel(p, 640, 480), 0);
  // A level that blurs more than blur_sigma is refused, naming both.
  p.pyramid_level = 3;
  try
  {
    p.validate();
    ADD_FAILURE() << "pyramid_level 3 with blur_sigma 1.5 accepted";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("pyramid_level = 3"), std::string::npos) << e.what();
  }
}

TEST(Features, IlluminationGainInvarianceOfHogAndHs)
{
  // A global illumination gain leaves gradient orientations (hog, weight-normalised, relative
  // threshold) and hue / saturation (hs) unchanged; the intensity histogram moves.
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  Renderer r;
  cv::Mat img;
  r.render(s, cam, hbvs_test::desiredPose(), CV_32FC3, img);
  const cv::Mat dark = img * 0.4;
  for (const std::string t : {"hog", "hs", "intensity"})
  {
    auto f = Feature::create(paramsFor(t), cam);
    f->setDesired(img);
    FeatureResult res;
    f->compute(dark, res);
    if (t == "intensity")
      EXPECT_GT(res.cost, 1.0) << "intensity histograms must see a 60 % darker image";
    else
      EXPECT_LT(res.cost, 1e-6) << t << " is not invariant to a global gain";
  }
}

TEST(Parallel, CellsOnSeveralThreadsGiveTheSameBits)
{
  // parallel_cells: the same error, interaction matrix and cost to the last bit as one thread.
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  Renderer r;
  cv::Mat desired, current;
  r.render(s, cam, hbvs_test::desiredPose(), CV_8UC3, desired);
  r.render(s, cam, hbvs_test::desiredPose() * poseFromXyzRpy(0.01, -0.005, 0.01, 0.02, -0.01, 0.03), CV_8UC3, current);
  const int threads = cv::getNumThreads();
  cv::setNumThreads(4);
  for (const std::string& name : histogramFeatureNames())
  {
    FeatureParams p = hbvs_test::disjointFeature(name);
    FeatureResult one, many;
    auto a = Feature::create(p, cam);
    p.parallel_cells = true;
    auto b = Feature::create(p, cam);
    a->setDesired(desired);
    b->setDesired(desired);
    a->compute(current, one);
    b->compute(current, many);
    EXPECT_GT(one.cost, 0.0) << name;
    EXPECT_EQ(one.cost, many.cost) << name;
    EXPECT_EQ(one.valid_cells, many.valid_cells) << name;
    EXPECT_TRUE(one.error == many.error) << name;
    EXPECT_TRUE(one.L == many.L) << name;
    EXPECT_TRUE(one.H == many.H) << name;
  }
  cv::setNumThreads(threads);
}

// esm: the desired image's bin Jacobian dp*/dr (which the ESM-like matrix averages in) against
// central finite differences of the desired histograms, stacked over all cells and bins. Single bins
// are a harder target than the cell rows above: besides the model's approximations, pixels crossing
// a cell's border move mass between bins that the optical-flow model does not see. The differences
// step 0.1 mm / 0.1 mrad: single bins curve within a millimetre (with a 1 mm step the cosines were
// 0.84-0.99 for intensity, and 0.79-0.97 for hs_synth with its dark weights, whose analytic Jacobian
// then also came out 1.25-1.35x the differences; with 0.1 mm: 0.94-0.96 and 1.01-1.06). Measured at
// 0.1 mm: cosines 0.978-0.990 intensity, 0.943-0.964 hs_synth, 0.984-0.993 hs, 0.916-0.973 hog, norm
// ratios 0.88-1.06. Hence the floor 0.9 and the ratio 0.85-1.15 here; that the code is the exact
// contraction partner of the validated rows is checked to rounding by
// Esm.BinJacobianContractsToTheCurrentImageRow.
class DesiredJacobian : public ::testing::TestWithParam<std::string>
{
};

TEST_P(DesiredJacobian, MatchesFiniteDifferences)
{
  const std::string t = GetParam();
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  const Pose desired = hbvs_test::desiredPose();
  FeatureParams p = paramsFor(t);
  p.esm = true;
  Renderer r;
  auto histogramsAt = [&](const Pose& T) {
    cv::Mat img;
    r.render(s, cam, T, CV_32FC3, img);
    auto f = Feature::create(p, cam);
    f->setDesired(img);
    std::vector<double> all;
    for (int k = 0; k < f->size(); ++k)
    {
      const std::vector<double> h = f->desiredHistogram(k);
      all.insert(all.end(), h.begin(), h.end());
    }
    return Eigen::Map<const Eigen::VectorXd>(all.data(), static_cast<Eigen::Index>(all.size())).eval();
  };
  cv::Mat dimg;
  r.render(s, cam, desired, CV_32FC3, dimg);
  auto f = Feature::create(p, cam);
  f->setDesired(dimg);
  const int nb = static_cast<int>(f->desiredHistogram(0).size());
  Eigen::MatrixXd D(nb * f->size(), 6);
  for (int k = 0; k < f->size(); ++k)
  {
    const Eigen::MatrixXd Dk = f->desiredJacobian(k);
    ASSERT_EQ(Dk.rows(), nb);
    D.middleRows(k * nb, nb) = Dk;
  }
  const char* names[6] = {"vx", "vy", "vz", "wx", "wy", "wz"};
  for (int j = 0; j < 6; ++j)
  {
    Twist xi = Twist::Zero();
    xi[j] = 1e-4;
    const Eigen::VectorXd fd = (histogramsAt(desired * se3Exp(xi, 1.0)) - histogramsAt(desired * se3Exp(-xi, 1.0))) / 2e-4;
    const double cosine = D.col(j).dot(fd) / (D.col(j).norm() * fd.norm());
    const double ratio = D.col(j).norm() / fd.norm();
    std::printf("[ dp*/dr %-11s ] %s: cosine %.4f, |analytic| / |numeric| %.3f\n", t.c_str(), names[j], cosine, ratio);
    EXPECT_GE(cosine, 0.9) << t << " " << names[j];
    EXPECT_GT(ratio, 0.85) << t << " " << names[j];
    EXPECT_LT(ratio, 1.15) << t << " " << names[j];
  }
  // and without esm, the near-goal terms or the robust weights nothing is computed
  FeatureParams plain = paramsFor(t);
  plain.near_bins = false;
  plain.robust = "none";
  EXPECT_EQ(Feature::create(plain, cam)->desiredJacobian(0).size(), 0);
}

INSTANTIATE_TEST_SUITE_P(Esm, DesiredJacobian, ::testing::ValuesIn(histogramFeatureNames()));

TEST(Esm, AtTheGoalAndNearItTheMatrixIsTheMeanOfBothSides)
{
  // Near the goal the ESM-like rows stay close to the current-image ones (both sides are nearly
  // equal), and the law still points to the goal: g . (current-image g) > 0.
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  Renderer r;
  cv::Mat dimg, cimg;
  r.render(s, cam, hbvs_test::desiredPose(), CV_32FC3, dimg);
  r.render(s, cam, hbvs_test::desiredPose() * poseFromXyzRpy(0.003, -0.002, 0.004, 0.3 * kDeg, -0.2 * kDeg, 0.4 * kDeg),
           CV_32FC3, cimg);
  for (const std::string& t : histogramFeatureNames())
  {
    FeatureParams p = paramsFor(t);
    auto plain = Feature::create(p, cam);
    p.esm = true;
    auto esm = Feature::create(p, cam);
    plain->setDesired(dimg);
    esm->setDesired(dimg);
    FeatureResult a, b;
    plain->compute(cimg, a);
    esm->compute(cimg, b);
    EXPECT_EQ(a.error, b.error) << t;  // the error is the same; only the matrix differs
    const double rel = (a.L - b.L).norm() / a.L.norm();
    EXPECT_GT(rel, 0.0) << t;
    EXPECT_LT(rel, 0.5) << t;
    EXPECT_GT(a.g.dot(b.g), 0.0) << t;
    b.cost = 0;
    esm->compute(dimg, b);
    EXPECT_NEAR(b.g.norm(), 0.0, 1e-12) << t;  // at the goal: nothing to correct
  }
}

TEST(Esm, BinJacobianContractsToTheCurrentImageRow)
{
  // The per-bin Jacobian of an image, contracted with g(i) = 1 - sqrt(p2(i) / p1(i)), is exactly the
  // interaction row the current-image law computes for that image against another one: the two
  // codes agree to rounding (the row itself is checked against finite differences above).
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  Renderer r;
  cv::Mat i1, i2;
  r.render(s, cam, hbvs_test::desiredPose() * poseFromXyzRpy(0.01, -0.008, 0.02, 1.5 * kDeg, -1.0 * kDeg, 2.0 * kDeg),
           CV_32FC3, i1);
  r.render(s, cam, hbvs_test::desiredPose(), CV_32FC3, i2);
  for (const std::string& t : histogramFeatureNames())
  {
    FeatureParams p = paramsFor(t);
    p.hellinger = false;  // the raw drho/dr rows
    auto plain = Feature::create(p, cam);
    plain->setDesired(i2);
    FeatureResult res;
    plain->compute(i1, res);
    p.esm = true;
    auto at1 = Feature::create(p, cam);
    at1->setDesired(i1);
    EXPECT_LT(worstContraction(*at1, *plain, res), 1e-9) << t;
  }
}

