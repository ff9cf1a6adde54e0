// Checks shared by the features' tests: a feature's parameters at the tests' depth, its error at a
// pose, the analytic interaction matrix against central finite differences, the per-bin Jacobian's
// contraction, and the derivative checks' pair of images.
#pragma once

#include "hbvs/feature.h"
#include "hbvs/image_ops.h"
#include "hbvs/se3.h"
#include "test_helpers.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace hbvs_test
{
using namespace hbvs;
inline const std::vector<std::string> kAll = featureNames();
inline const std::vector<std::string> kHistograms = histogramFeatureNames();

inline FeatureParams paramsFor(const std::string& t)
{
  FeatureParams p = disjointFeature(t);
  p.depth = 0.8;
  return p;
}

/// The error vector of `f` at pose T, and for the photometric feature the pixel errors.
inline Eigen::VectorXd errorAt(Feature& f, const Scene& s, const CameraIntrinsics& cam, const Pose& T, const cv::Mat& desired)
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
inline void expectMatchesFiniteDifferences(Feature& f, const Scene& s, const CameraIntrinsics& cam, const Pose& current,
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
inline double worstContraction(const Feature& at1, const Feature& plain, const FeatureResult& res)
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
inline Pose renderDerivativeCheck(const Scene& s, const CameraIntrinsics& cam, cv::Mat& dimg, cv::Mat& cimg)
{
  const Pose desired = hbvs_test::desiredPose();
  const Pose current = desired * poseFromXyzRpy(0.01, -0.008, 0.02, 1.5 * kDeg, -1.0 * kDeg, 2.0 * kDeg);
  Renderer r;
  r.render(s, cam, desired, CV_32FC3, dimg);
  r.render(s, cam, current, CV_32FC3, cimg);
  return current;
}
}  // namespace hbvs_test
