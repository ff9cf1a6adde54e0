#include "hbvs/bspline.h"
#include "hbvs/feature.h"
#include "hbvs/control_law.h"
#include "hbvs/image_ops.h"
#include "test_helpers.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <numeric>

using namespace hbvs;
using hbvs_test::kDeg;

namespace
{
const std::vector<std::string> kAll = featureNames();
const std::vector<std::string> kHistograms = histogramFeatureNames();

FeatureParams paramsFor(const std::string& t)
{
  FeatureParams p;
  p.type = t;
  p.depth = 0.8;
  return p;
}

/// The error vector of `f` at pose T, and for the photometric feature the pixel errors.
Eigen::VectorXd errorAt(Feature& f, const Scene& s, const CameraIntrinsics& cam, const Pose& T, const cv::Mat& desired)
{
  Renderer r;
  cv::Mat img;
  r.render(s, cam, T, CV_32FC3, img);
  if (f.params().type == "photometric")
  {
    Eigen::VectorXd e;
    Eigen::MatrixXd L;
    photometricFull(f.params(), cam, img, desired, e, L);
    return e;
  }
  FeatureResult res;
  f.compute(img, res);
  return res.error;
}
/// Central finite differences (1 mm / 1 mrad) of the error of `f` at `current` against the columns
/// of the analytic L: cosine >= 0.9 and norm ratio in (0.75, 1.33) for every DoF.
void expectMatchesFiniteDifferences(Feature& f, const Scene& s, const CameraIntrinsics& cam, const Pose& current,
                                    const cv::Mat& desired, const Eigen::MatrixXd& L, const std::string& label)
{
  const char* names[6] = {"vx", "vy", "vz", "wx", "wy", "wz"};
  for (int k = 0; k < 6; ++k)
  {
    Twist xi = Twist::Zero();
    xi[k] = 1e-3;
    const Eigen::VectorXd ep = errorAt(f, s, cam, current * se3Exp(xi, 1.0), desired);
    const Eigen::VectorXd em = errorAt(f, s, cam, current * se3Exp(-xi, 1.0), desired);
    const Eigen::VectorXd fd = (ep - em) / 2e-3;
    const Eigen::VectorXd an = L.col(k);
    const double cosine = an.dot(fd) / (an.norm() * fd.norm());
    const double ratio = an.norm() / fd.norm();
    std::printf("[ %-19s ] %s: cosine %.4f, |analytic| / |numeric| %.3f\n", label.c_str(), names[k], cosine, ratio);
    EXPECT_GE(cosine, 0.9) << label << " " << names[k];
    EXPECT_GT(ratio, 0.75) << label << " " << names[k];
    EXPECT_LT(ratio, 1.33) << label << " " << names[k];
  }
}
/// The per-bin Jacobian of image 1 (`at1`'s desired image, with esm) contracted with
/// g(i) = 1 - sqrt(p2(i) / p1(i)) against `plain`'s desired image 2, per cell, against the rows `res`
/// that `plain` computed for image 1: the worst relative difference over the cells.
double worstContraction(const Feature& at1, const Feature& plain, const FeatureResult& res)
{
  double worst = 0.0;
  for (int k = 0; k < plain.size(); ++k)
  {
    const std::vector<double> p1 = at1.desiredHistogram(k), p2 = plain.desiredHistogram(k);
    const Eigen::MatrixXd D = at1.desiredJacobian(k);
    Vector6 row = Vector6::Zero();
    for (size_t b = 0; b < p1.size(); ++b)
      if (p1[b] > 1e-14)
        row += (1.0 - std::sqrt(p2[b] / p1[b])) * D.row(static_cast<Eigen::Index>(b)).transpose();
    worst = std::max(worst, (row - res.L.row(k).transpose()).norm() / std::max(1e-12, res.L.row(k).norm()));
  }
  return worst;
}
/// The desired image at hbvs_test::desiredPose and the current one 1-2 cm / 1-2 deg from it, where the
/// derivative checks compare; returns the current pose.
Pose renderDerivativeCheck(const Scene& s, const CameraIntrinsics& cam, cv::Mat& dimg, cv::Mat& cimg)
{
  const Pose desired = hbvs_test::desiredPose();
  const Pose current = desired * poseFromXyzRpy(0.01, -0.008, 0.02, 1.5 * kDeg, -1.0 * kDeg, 2.0 * kDeg);
  Renderer r;
  r.render(s, cam, desired, CV_32FC3, dimg);
  r.render(s, cam, current, CV_32FC3, cimg);
  return current;
}
}  // namespace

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
  p = FeatureParams();
  p.type = "hog";
  EXPECT_DOUBLE_EQ(p.effectiveBlur(), p.blur_sigma * 4.0 / 3.0);  // the registry's blur_scale for hog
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
    FeatureParams p;
    p.type = name;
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
      p.cell_overlap = -1.0;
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
// a regrid after a stall goes on without them, and weights set by hand (robust: tukey, an occluder's)
// do not stop.
TEST(Robust, HogsWeightsStopOnceTheCostHasFallen)
{
  const CameraIntrinsics cam = hbvs_test::camera();
  cv::Mat desired, far, near;
  renderFarAndNear(cam, CV_8UC1, desired, far, near);
  const FeatureParams p = paramsFor("hog");  // robust auto: the registry's
  ASSERT_EQ(p.effectiveRobust(), "huber");
  EXPECT_DOUBLE_EQ(p.effectiveRobustEngage(), 1.0);
  EXPECT_DOUBLE_EQ(p.effectiveRobustRelease(), 0.01);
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
  EXPECT_EQ(stallRegrid(p).effectiveRobust(), "none");
  EXPECT_EQ(stallRegrid(paramsFor("hs_synth")).effectiveRobust(), "tukey");  // no release: kept
  FeatureParams q = p;
  q.robust = "tukey";  // set by hand: to the end
  EXPECT_DOUBLE_EQ(q.effectiveRobustRelease(), 0.0);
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
  p.robust = "auto";  // the registry's: Tukey's from 1e-3 of the first cost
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
  EXPECT_NEAR(on.effectiveRelight(), 1.0 / 3.0, 1e-12);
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
  EXPECT_NEAR(paramsFor("hs_synth").effectiveRelight(), 1.0 / 3.0, 1e-12);
  EXPECT_EQ(paramsFor("hs").effectiveRelight(), 0.0) << "hs loses precision with it";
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

// FeatureParams::refine_rows / refine_cols and refineGrid: the registry's finer grid near the goal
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
  EXPECT_DOUBLE_EQ(paramsFor("hs_synth").effectiveRefineLight(), 1.0);
  EXPECT_DOUBLE_EQ(paramsFor("hs").effectiveRefineLight(), 1.0);
  EXPECT_DOUBLE_EQ(paramsFor("hog").effectiveRefineLight(), 1.0);
  EXPECT_EQ(refineGrid(paramsFor("hog")).effectiveRobust(), "none");  // Huber's far from the goal only
  const FeatureParams hs_synth = refineGrid(paramsFor("hs_synth"));
  EXPECT_EQ(hs_synth.effectiveRobust(), "tukey");
  EXPECT_DOUBLE_EQ(hs_synth.effectiveRobustEngage(), 1.0);  // near the goal from its first frame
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
