// Per-pixel depth in the interaction matrix (Feature::setDepth, FeatureParams::interaction_depth):
// a depth image of the constant depth changes nothing, the translational columns scale with 1/Z,
// the depth image reduced to the working level is each level pixel's readings' mean, missing readings
// are filled from their neighbours (exactly on a plane), and on a scene with relief (config/scenes/corner.yaml: 0.8 to 1.9 m
// across the view) the per-pixel matrix matches finite differences better than the constant one.
#include "hbvs/image_ops.h"
#include "hbvs/sim/simulation.h"
#include "feature_checks.h"
#include "test_helpers.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace hbvs;
using namespace hbvs_test;  // its helpers: test_helpers.h, feature_checks.h

TEST(Depth, AConstantDepthImageIsTheConstantDepthAndTranslationScalesWithItsInverse)
{
  const CameraIntrinsics cam = camera();
  const Scene s = planeScene();
  cv::Mat dimg, cimg;
  renderDerivativeCheck(s, cam, dimg, cimg);
  for (const std::string& t : featureNames())
  {
    FeatureParams p = paramsFor(t);
    p.pyramid_level = t == "hog" ? 1 : 0;  // a working level below the camera's too
    auto f = Feature::create(p, cam);
    f->setDesired(dimg);
    FeatureResult a, b, c;
    f->compute(cimg, a);
    f->setDepth(cv::Mat(cam.height, cam.width, CV_32FC1, cv::Scalar(p.depth)));
    f->compute(cimg, b);
    f->setDepth(cv::Mat(cam.height, cam.width, CV_32FC1, cv::Scalar(2.0 * p.depth)));
    f->compute(cimg, c);
    EXPECT_EQ(f->depthMissing(), 0);
    // H = L'L, g = L'e: twice the depth halves the translational columns of L
    for (int i = 0; i < 6; ++i)
    {
      const double si = i < 3 ? 0.5 : 1.0;
      EXPECT_NEAR(b.g[i], a.g[i], 1e-9 * (std::abs(a.g[i]) + 1e-12)) << t << " g " << i;
      EXPECT_NEAR(c.g[i], si * a.g[i], 1e-9 * (std::abs(a.g[i]) + 1e-12)) << t << " g " << i;
      for (int j = 0; j < 6; ++j)
      {
        const double sj = j < 3 ? 0.5 : 1.0, tol = 1e-9 * (std::abs(a.H(i, j)) + 1e-12);
        EXPECT_NEAR(b.H(i, j), a.H(i, j), tol) << t << " H " << i << j;
        EXPECT_NEAR(c.H(i, j), si * sj * a.H(i, j), tol) << t << " H " << i << j;
      }
    }
    f->setDepth(cv::Mat());  // back to the constant depth
    FeatureResult d;
    f->compute(cimg, d);
    EXPECT_EQ(d.g, a.g) << t;
  }
}

TEST(Depth, MissingReadingsAreCountedAndBadDepthImagesAreRefused)
{
  const CameraIntrinsics cam = camera();
  auto f = Feature::create(paramsFor("intensity"), cam);
  cv::Mat depth(cam.height, cam.width, CV_32FC1, cv::Scalar(0.8));
  depth(cv::Rect(0, 0, 10, cam.height)).setTo(0.0f);  // no reading (REP 118)
  depth(cv::Rect(10, 0, 10, cam.height)).setTo(std::numeric_limits<float>::quiet_NaN());
  f->setDepth(depth);
  EXPECT_EQ(f->depthMissing(), 20 * cam.height);
  cv::Mat inverse;
  // level 1: the pixel u's readings are the columns 2u - 1 and 2u, so u = 0 .. 9 have none
  EXPECT_EQ(inverseDepthAtLevel(depth, 1, cv::Size(cam.width / 2, cam.height / 2), 2.0, inverse), 10 * cam.height / 2);
  EXPECT_FLOAT_EQ(inverse.at<float>(0, 0), 1.25f);  // filled from its neighbours: 1 / 0.8, not the fallback
  EXPECT_FLOAT_EQ(inverse.at<float>(0, cam.width / 2 - 1), 1.25f);
  depth.setTo(std::numeric_limits<float>::infinity());  // REP 118: too far, no reading
  EXPECT_EQ(inverseDepthAtLevel(depth, 1, cv::Size(cam.width / 2, cam.height / 2), 2.0, inverse), inverse.total());
  EXPECT_EQ(cv::countNonZero(inverse != 2.0f), 0);  // the fallback only where the image has no reading
  EXPECT_THROW(f->setDepth(cv::Mat(10, 10, CV_32FC1, cv::Scalar(1.0))), std::invalid_argument);
  EXPECT_THROW(f->setDepth(cv::Mat(cam.height, cam.width, CV_16UC1, cv::Scalar(800))), std::invalid_argument);
  FeatureParams bad = paramsFor("hs");
  bad.interaction_depth = "median";
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

// The reduction to a level (four spans at a time at level 2, one at a time elsewhere) is the mean of
// each level pixel's readings on its row, inverted, on every level and width; the holes of a tilted
// plane (whose inverse depth is affine across the image) are filled with its own inverse depth, and a
// row without any reading takes the row above it.
TEST(Depth, TheLevelsInverseDepthIsItsReadingsMeanAndFillsAPlanesHoles)
{
  cv::RNG rng(7);
  for (const int w : {64, 70, 640})
    for (int level = 0; level <= 3; ++level)
    {
      const int h = 48, s = 1 << level;
      cv::Mat depth(h, w, CV_32FC1);
      rng.fill(depth, cv::RNG::UNIFORM, 0.5, 2.0);
      for (int k = 0; k < w * h / 20; ++k)  // about 5 % without a reading, of every kind
      {
        const float none[] = {0.0f, std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                              -1.0f};
        depth.at<float>(rng.uniform(0, h), rng.uniform(0, w)) = none[k % 4];
      }
      const cv::Size size((w + s - 1) / s, (h + s - 1) / s);
      cv::Mat inverse;
      int expected_missing = 0;
      std::vector<float> reference(size.area());
      for (int v = 0; v < size.height; ++v)
        for (int u = 0; u < size.width; ++u)
        {
          double sum = 0.0;
          int n = 0;
          for (int x = std::max(0, s * u - s / 2); x < std::min(w, s * u - s / 2 + s); ++x)
          {
            const float z = depth.at<float>(s * v, x);
            if (z > 0.0f && std::isfinite(z))
            {
              sum += z;
              ++n;
            }
          }
          reference[v * size.width + u] = n > 0 ? static_cast<float>(n / sum) : 0.0f;
          expected_missing += n > 0 ? 0 : 1;
        }
      ASSERT_EQ(inverseDepthAtLevel(depth, level, size, 1.0, inverse), expected_missing) << w << " level " << level;
      for (int v = 0; v < size.height; ++v)
        for (int u = 0; u < size.width; ++u)
        {
          if (reference[v * size.width + u] > 0.0f)
          {
            ASSERT_NEAR(inverse.at<float>(v, u), reference[v * size.width + u], 2e-6f) << w << " level " << level;
          }
        }
    }
  // a tilted plane, 1/Z = 1.2 + 0.004 u - 0.002 v per pixel, with holes: a block, a row's end, whole rows
  cv::Mat plane(120, 160, CV_32FC1);
  for (int v = 0; v < plane.rows; ++v)
    for (int u = 0; u < plane.cols; ++u)
      plane.at<float>(v, u) = 1.0f / (1.2f + 0.004f * u - 0.002f * v);
  plane(cv::Rect(40, 30, 24, 16)).setTo(0.0f);
  plane(cv::Rect(150, 60, 10, 4)).setTo(std::numeric_limits<float>::quiet_NaN());
  plane(cv::Rect(0, 100, 160, 8)).setTo(0.0f);
  cv::Mat inverse;
  EXPECT_EQ(inverseDepthAtLevel(plane, 0, plane.size(), 5.0, inverse), 24 * 16 + 10 * 4 + 160 * 8);
  for (int v = 0; v < 100; ++v)
    for (int u = 0; u < plane.cols; ++u)
      ASSERT_NEAR(inverse.at<float>(v, u), 1.2f + 0.004f * (u < 150 || v < 60 || v >= 64 ? u : 149) - 0.002f * v, 1e-5f)
          << u << ", " << v;  // a row's end takes its last reading
  for (int v = 100; v < 108; ++v)
    ASSERT_NEAR(inverse.at<float>(v, 80), inverse.at<float>(99, 80), 1e-7f) << v;  // the row above's
}

// On the corner (a box's edge pointing at the camera, depth 0.8 m at the centre to 1.9 m at the sides),
// 1-2 cm / 1-2 deg from the goal: every histogram's translational columns with each pixel's depth
// match central finite differences within the derivative tests' bounds, and closer than with the
// constant depth (whose columns are up to 61 % too long there). hog only points its columns better: its
// gradients' flow terms keep the constant depth's form (RowSums::foldDepth), which misses the depth's
// own variation across the image (its vz column is 0.5-0.8 of the numeric one with either depth).
TEST(Depth, OnReliefThePerPixelMatrixMatchesFiniteDifferences)
{
  const Scene s = loadScene(HBVS_SOURCE_DIR "/config/scenes/corner.yaml", dataDir());
  const CameraIntrinsics cam = CameraIntrinsics::fromFov(320, 240, 60.0);
  const Pose desired = desiredPose(0.8);
  const Pose current = desired * poseFromXyzRpy(0.01, -0.008, 0.02, 1.5 * kDeg, -1.0 * kDeg, 2.0 * kDeg);
  Renderer r;
  cv::Mat dimg, cimg, depth;
  r.render(s, cam, desired, CV_32FC3, dimg);
  r.render(s, cam, current, CV_32FC3, cimg);
  r.depth().copyTo(depth);
  double minv, maxv;
  cv::minMaxLoc(depth, &minv, &maxv);
  ASSERT_GE(maxv / minv, 2.0) << "the scene's depth must vary 2:1 across the view";
  for (const std::string& t : histogramFeatureNames())
  {
    auto f = Feature::create(paramsFor(t), cam);
    f->setDesired(dimg);
    FeatureResult constant, perpixel;
    f->compute(cimg, constant);
    f->setDepth(depth);
    f->compute(cimg, perpixel);
    f->setDepth(cv::Mat());
    for (int k = 0; k < 3; ++k)
    {
      Twist xi = Twist::Zero();
      xi[k] = 1e-3;
      const Eigen::VectorXd fd =
          (errorAt(*f, s, cam, current * se3Exp(xi, 1.0), dimg) - errorAt(*f, s, cam, current * se3Exp(-xi, 1.0), dimg)) /
          2e-3;
      auto cosine = [&](const Eigen::VectorXd& an) { return an.dot(fd) / (an.norm() * fd.norm()); };
      auto ratio = [&](const Eigen::VectorXd& an) { return an.norm() / fd.norm(); };
      const Eigen::VectorXd lc = constant.L.col(k), lp = perpixel.L.col(k);
      std::printf("[ %-9s ] v%c: constant cosine %.3f ratio %.3f, per pixel cosine %.3f ratio %.3f\n", t.c_str(),
                  "xyz"[k], cosine(lc), ratio(lc), cosine(lp), ratio(lp));
      if (t == "hog" && k == 2)
        continue;
      EXPECT_GE(cosine(lp), cosine(lc) - 0.01) << t << " v" << "xyz"[k];
      if (t == "hog")
        continue;  // its flow terms: the lengths stay within the derivative tests' bounds with neither depth
      EXPECT_GE(cosine(lp), 0.7) << t << " v" << "xyz"[k];
      EXPECT_GT(ratio(lp), 0.75) << t << " v" << "xyz"[k];
      EXPECT_LT(ratio(lp), 1.33) << t << " v" << "xyz"[k];
      EXPECT_LT(std::abs(std::log(ratio(lp))), std::abs(std::log(ratio(lc))) + 0.05) << t << " v" << "xyz"[k];
    }
  }
}

// The loop with FeatureParams::interaction_depth: current needs each frame's depth image, desired and
// current the desired one's; on the plane (one depth everywhere) the in-process loop converges with each.
TEST(Depth, TheLoopTakesTheDepthItsModeNeeds)
{
  const CameraIntrinsics cam = camera();
  const Scene s = planeScene();
  Renderer r;
  cv::Mat dimg, depth;
  r.render(s, cam, desiredPose(), CV_8UC1, dimg);
  r.depth().copyTo(depth);
  FeatureParams p = paramsFor("intensity");
  p.interaction_depth = "current";
  PositioningLoop loop(p, ControlParams(), ConvergenceParams(), cam);
  EXPECT_THROW(loop.setDesired(dimg), std::invalid_argument);  // no depth image
  loop.setDesired(dimg, depth);
  EXPECT_THROW(loop.step(dimg), std::invalid_argument);  // current: each frame's depth
  EXPECT_NO_THROW(loop.step(dimg, depth));
  for (const char* mode : {"constant", "desired", "current"})
  {
    FeatureParams fp = paramsFor("intensity");
    fp.interaction_depth = mode;
    ControlParams cp;
    cp.lambda = 10.0;
    PositioningParams pp;
    pp.max_iterations = 400;
    pp.stop_when_settled = true;
    const Pose start = desiredPose() * poseFromXyzRpy(0.02, -0.015, 0.02, 2 * kDeg, -2 * kDeg, 4 * kDeg);
    const PositioningResult res = runPositioning(s, cam, fp, cp, desiredPose(), start, pp);
    std::printf("[ intensity ] interaction_depth %s: %s after %d iterations, %.4f mm\n", mode, toString(res.outcome),
                res.iterations, 1e3 * res.final_error.translation);
    EXPECT_EQ(res.outcome, ServoOutcome::Converged) << mode << ": " << res.reason;
    EXPECT_LE(res.final_error.translation, 1e-3) << mode;
  }
}

// The simulator's depth camera (hbvs_sim ~depth_noise, ~depth_holes): no plane and holes are NaN
// (REP 118), the noise's spread is noise Z^2, the holes are the asked fraction of 8x8 blocks.
TEST(Depth, TheSimulatedDepthCameraHasTheNoiseAndHolesAsked)
{
  cv::Mat truth(240, 320, CV_32FC1, cv::Scalar(2.0f)), out;
  truth(cv::Rect(0, 0, 320, 8)).setTo(0.0f);  // no plane seen
  std::mt19937 rng(3);
  depthReading(truth, DepthEffects{}, rng, out);
  EXPECT_TRUE(std::isnan(out.at<float>(0, 0)));
  EXPECT_EQ(out.at<float>(100, 100), 2.0f);  // no effect: the true depth
  DepthEffects fx;
  fx.noise = 0.01;  // sigma 0.04 m at 2 m
  fx.holes = 0.25;
  depthReading(truth, fx, rng, out);
  double sum = 0.0, sum2 = 0.0;
  int n = 0, holes = 0;
  for (int y = 8; y < out.rows; ++y)
    for (int x = 0; x < out.cols; ++x)
    {
      const float z = out.at<float>(y, x);
      if (std::isnan(z))
        ++holes;
      else
      {
        sum += z - 2.0;
        sum2 += (z - 2.0) * (z - 2.0);
        ++n;
      }
    }
  const double mean = sum / n, sigma = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.002);
  EXPECT_NEAR(sigma, 0.04, 0.002);
  EXPECT_NEAR(static_cast<double>(holes) / (holes + n), 0.25, 0.04);  // 1160 blocks
  DepthEffects bad;
  bad.holes = 1.5;
  EXPECT_THROW(depthReading(truth, bad, rng, out), std::invalid_argument);
}
