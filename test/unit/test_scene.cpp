#include "hbvs/sim/kinematics.h"
#include "hbvs/sim/renderer.h"
#include "hbvs/se3.h"
#include "test_helpers.h"

#include <gtest/gtest.h>
#include <algorithm>
#include <opencv2/imgproc.hpp>

using namespace hbvs;
using hbvs_test::kDeg;

namespace
{
// A plane textured black with one bright Gaussian dot at texel (su, sv).
Scene dotScene(double su, double sv, Pose T_world_plane = Pose::Identity())
{
  Scene s;
  Plane p;
  p.texture = cv::Mat(400, 400, CV_32FC3, cv::Scalar(0, 0, 0));
  for (int r = 0; r < 400; ++r)
    for (int c = 0; c < 400; ++c)
    {
      const double d2 = (c - su) * (c - su) + (r - sv) * (r - sv);
      const float v = static_cast<float>(250.0 * std::exp(-0.5 * d2 / 9.0));
      p.texture.at<cv::Vec3f>(r, c) = cv::Vec3f(v, v, v);
    }
  p.width = 0.5;
  p.height = 0.5;
  p.T_world_plane = T_world_plane;
  s.planes.push_back(p);
  return s;
}

Eigen::Vector2d centroid(const cv::Mat& gray)
{
  double m = 0, mx = 0, my = 0;
  for (int r = 0; r < gray.rows; ++r)
    for (int c = 0; c < gray.cols; ++c)
    {
      const double v = gray.at<float>(r, c);
      if (v < 5.0)
        continue;
      m += v;
      mx += v * c;
      my += v * r;
    }
  return Eigen::Vector2d(mx / m, my / m);
}
}  // namespace

TEST(Renderer, PlanePointLandsWherePinholePredicts)
{
  const CameraIntrinsics cam = hbvs_test::camera(640, 480);
  const double su = 130.0, sv = 250.0;  // texel of the dot
  // The dot's texel centre (su, sv) is at X = (su + 0.5) w / 400 - w / 2 in the plane frame.
  const Eigen::Vector3d p_plane((su + 0.5) * 0.5 / 400 - 0.25, (sv + 0.5) * 0.5 / 400 - 0.25, 0.0);
  const Pose planes[] = {Pose::Identity(), poseFromXyzRpy(0.02, -0.01, 0.05, 25 * kDeg, -20 * kDeg, 30 * kDeg)};
  // Cameras 0.5 m from the dot, looking roughly at it from tilted and rotated viewpoints.
  const double views[3][6] = {{0.0, 0.0, 0, 0, 0, 0}, {0.03, -0.02, -10, 15, -40, 0}, {-0.05, 0.04, 20, 5, 90, 0}};
  Renderer r;
  cv::Mat img;
  int checked = 0;
  for (const Pose& Tp : planes)
    for (const auto& vw : views)
    {
      const Eigen::Vector3d dot = Tp * p_plane;
      const Pose Tc = Pose(Eigen::Translation3d(dot)) * Pose(Tp.linear()) *
                      poseFromXyzRpy(0, 0, 0, vw[2] * kDeg, vw[3] * kDeg, vw[4] * kDeg) *
                      poseFromXyzRpy(vw[0], vw[1], -0.5, 0, 0, 0);
      const Scene s = dotScene(su, sv, Tp);
      r.render(s, cam, Tc, CV_32FC1, img);
      Eigen::Vector2d uv;
      ASSERT_TRUE(projectPoint(cam, Tc, dot, uv));
      ASSERT_TRUE(uv.x() > 30 && uv.x() < cam.width - 30 && uv.y() > 30 && uv.y() < cam.height - 30) << uv.transpose();
      const Eigen::Vector2d c = centroid(img);
      EXPECT_LT((c - uv).norm(), 0.5) << "predicted " << uv.transpose() << " rendered " << c.transpose();
      ++checked;
    }
  EXPECT_EQ(checked, 6);
}

TEST(Renderer, BackgroundAndNearestPlaneWins)
{
  const CameraIntrinsics cam = hbvs_test::camera(160, 120);
  Scene s;
  s.background = cv::Vec3f(7, 7, 7);
  Plane far, near;
  far.texture = cv::Mat(10, 10, CV_32FC3, cv::Scalar(100, 100, 100));
  far.width = far.height = 10.0;
  far.T_world_plane = poseFromXyzRpy(0, 0, 2.0, 0, 0, 0);
  near.texture = cv::Mat(10, 10, CV_32FC3, cv::Scalar(200, 200, 200));
  near.width = near.height = 0.2;
  near.T_world_plane = poseFromXyzRpy(0, 0, 1.0, 0, 0, 0);
  // Draw order must not matter.
  s.planes = {near, far};
  Renderer r;
  cv::Mat a, b;
  r.render(s, cam, Pose::Identity(), CV_8UC1, a);
  EXPECT_EQ(a.at<uchar>(60, 80), 200);   // centre: the near plane
  EXPECT_EQ(a.at<uchar>(5, 5), 100);     // corner: the far plane
  EXPECT_NEAR(r.depth().at<float>(60, 80), 1.0, 1e-5);
  s.planes = {far, near};
  r.render(s, cam, Pose::Identity(), CV_8UC1, b);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  // Looking away: background only, and no stale data from the previous frame.
  r.render(s, cam, poseFromXyzRpy(0, 0, 0, 0, M_PI, 0), CV_8UC1, b);
  EXPECT_EQ(cv::countNonZero(b != 7), 0);
}

TEST(Renderer, EveryPixelIsTheBilinearTexelItsRayHits)
{
  // Against the definition, in double precision: the pixel's ray meets the plane at texel (s, q);
  // the colour is the bilinear blend of the four texels around it (clamped at the texture's edge,
  // nothing outside the half-texel fringe). Random smooth texture, oblique and rolled views.
  const CameraIntrinsics cam = hbvs_test::camera(160, 120);
  Scene sc;
  sc.background = cv::Vec3f(3, 5, 7);
  Plane pl;
  cv::Mat small(12, 16, CV_32FC3);
  cv::RNG rng(11);
  rng.fill(small, cv::RNG::UNIFORM, 0.0, 255.0);
  cv::resize(small, pl.texture, cv::Size(160, 120), 0, 0, cv::INTER_CUBIC);
  pl.width = 0.8;
  pl.height = 0.6;
  sc.planes.push_back(pl);
  const cv::Mat& tex = sc.planes[0].texture;
  const int tw = tex.cols, th = tex.rows;
  Renderer r;
  for (const Pose& T : {poseFromXyzRpy(0.01, -0.02, -0.9, 0.02, -0.03, 0.1),
                        poseFromXyzRpy(0.3, 0.1, -0.6, 0.4, -0.5, 0.9), poseFromXyzRpy(0, 0, -0.25, 0, 0, 0)})
  {
    cv::Mat img;
    r.render(sc, cam, T, CV_32FC3, img);
    const Pose Tcw = T.inverse();
    const Eigen::Matrix3d R = Tcw.linear();
    const Eigen::Vector3d t = Tcw.translation();
    double worst = 0.0;
    int inside = 0;
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u)
      {
        // ray d in the camera frame, plane z_world = 0: point = C + lambda d_world
        const Eigen::Vector3d d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
        const Eigen::Vector3d C = -R.transpose() * t, dw = R.transpose() * d;
        const double lambda = -C.z() / dw.z();
        const Eigen::Vector3d P = C + lambda * dw;
        const double s = (P.x() + 0.5 * pl.width) / pl.width * tw - 0.5;
        const double q = (P.y() + 0.5 * pl.height) / pl.height * th - 0.5;
        cv::Vec3d ref(3, 5, 7);
        if (lambda > 0 && s >= -0.5 && s <= tw - 0.5 && q >= -0.5 && q <= th - 0.5)
        {
          const double sc2 = std::clamp(s, 0.0, tw - 1.0), qc = std::clamp(q, 0.0, th - 1.0);
          const int s0 = std::min(static_cast<int>(sc2), tw - 2), q0 = std::min(static_cast<int>(qc), th - 2);
          const double a = sc2 - s0, b = qc - q0;
          ref = cv::Vec3d(tex.at<cv::Vec3f>(q0, s0)) * (1 - a) * (1 - b) +
                cv::Vec3d(tex.at<cv::Vec3f>(q0, s0 + 1)) * a * (1 - b) +
                cv::Vec3d(tex.at<cv::Vec3f>(q0 + 1, s0)) * (1 - a) * b + cv::Vec3d(tex.at<cv::Vec3f>(q0 + 1, s0 + 1)) * a * b;
          ++inside;
          // a pixel whose ray grazes the half-texel fringe may fall either side in float: skip it
          if (std::abs(s + 0.5) < 1e-3 || std::abs(s - tw + 0.5) < 1e-3 || std::abs(q + 0.5) < 1e-3 ||
              std::abs(q - th + 0.5) < 1e-3)
            continue;
          EXPECT_NEAR(r.depth().at<float>(v, u), (R * P + t).z(), 1e-5);
        }
        const cv::Vec3f px = img.at<cv::Vec3f>(v, u);
        for (int k = 0; k < 3; ++k)
          worst = std::max(worst, std::abs(px[k] - ref[k]));
      }
    EXPECT_GT(inside, 1000);
    EXPECT_LT(worst, 2e-3) << "gray levels";  // float texel positions: ~1e-4 texel
  }
  // Another texture on the same plane, same size: the renderer must see it (no stale texels):
  // the same image as a fresh renderer's, and not the old one.
  cv::Mat a, b, fresh;
  const Pose T0 = poseFromXyzRpy(0, 0, -0.9, 0, 0, 0);
  r.render(sc, cam, T0, CV_8UC3, a);
  sc.planes[0].texture = 255.0 - sc.planes[0].texture;
  r.render(sc, cam, T0, CV_8UC3, b);
  Renderer().render(sc, cam, T0, CV_8UC3, fresh);
  EXPECT_EQ(cv::norm(b, fresh, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, b, cv::NORM_INF), 100.0);
}

TEST(Renderer, EffectsAreDeterministicAndScaleIllumination)
{
  const CameraIntrinsics cam = hbvs_test::camera(160, 120);
  const Scene s = hbvs_test::planeScene();
  Renderer r;
  cv::Mat clean, dark, n1, n2;
  r.render(s, cam, hbvs_test::desiredPose(), CV_32FC1, clean);
  ImageEffects fx;
  fx.illumination = 0.5;
  std::mt19937 rng(3);
  r.render(s, cam, hbvs_test::desiredPose(), CV_32FC1, dark, fx, 0.0, rng);
  EXPECT_NEAR(cv::norm(dark * 2.0, clean, cv::NORM_INF), 0.0, 1e-3);
  fx.illumination = 1.0;
  fx.noise_sigma = 5.0;
  fx.occluder = true;
  std::mt19937 a(42), b(42);
  r.render(s, cam, hbvs_test::desiredPose(), CV_8UC3, n1, fx, 1.0, a);
  r.render(s, cam, hbvs_test::desiredPose(), CV_8UC3, n2, fx, 1.0, b);
  EXPECT_EQ(cv::norm(n1, n2, cv::NORM_INF), 0.0);
}

TEST(Kinematics, Se3ExpMatchesIntegratedMotion)
{
  Twist xi;
  xi << 0.1, -0.05, 0.2, 0.3, -0.2, 0.5;
  const double T = 2.0;
  const int N = 20000;
  // Integrate R' = R [w]x, p' = R v with midpoint (RK2) steps.
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  const double h = T / N;
  const Eigen::Matrix3d W = skew(xi.tail<3>());
  for (int k = 0; k < N; ++k)
  {
    const Eigen::Matrix3d Rm = R + 0.5 * h * R * W;
    p += h * Rm * xi.head<3>();
    R += h * Rm * W;
    R = 0.5 * R * (3.0 * Eigen::Matrix3d::Identity() - R.transpose() * R);  // re-orthonormalise
  }
  const Pose E = se3Exp(xi, T);
  EXPECT_LT((E.linear() - R).norm(), 1e-6);
  EXPECT_LT((E.translation() - p).norm(), 1e-6);
  // Small steps of the gantry camera compose to the closed form.
  GantryCamera g;
  for (int k = 0; k < 1000; ++k)
    g.step(xi, T / 1000);
  EXPECT_LT((g.pose().matrix() - E.matrix()).norm(), 1e-9);
  // Near-zero rotation uses the series without loss.
  Twist small = xi;
  small.tail<3>() *= 1e-9;
  const Pose S = se3Exp(small, 1.0);
  EXPECT_LT((S.translation() - small.head<3>()).norm(), 1e-9);
}

TEST(Kinematics, GantryVelocityLimits)
{
  GantryCamera g;
  g.max_linear = 0.1;
  g.max_angular = 0.2;
  Twist xi;
  xi << 1, 0, 0, 0, 0, 2;
  g.step(xi, 1.0);
  EXPECT_NEAR(g.pose().translation().norm(), 2 * 0.1 / 0.2 * std::sin(0.1), 1e-9);  // chord of the arc
  EXPECT_NEAR(Eigen::AngleAxisd(g.pose().linear()).angle(), 0.2, 1e-12);
}

TEST(Kinematics, UnicycleFollowsCircle)
{
  UnicycleRobot u(0, 0, 0, forwardCameraMount(0.1, 0.3));
  const double v = 0.5, w = 0.25;
  const int N = 400;
  const double T = 2 * M_PI / w;
  for (int k = 0; k < N / 2; ++k)
    u.step(v, w, T / N);
  // Half a circle of radius v / w: at (0, 2 v / w), heading backwards.
  EXPECT_NEAR(u.x(), 0.0, 1e-9);
  EXPECT_NEAR(u.y(), 2 * v / w, 1e-9);
  EXPECT_NEAR(std::fabs(u.yaw()), M_PI, 1e-9);
  // Camera optical axis is the base's forward axis, 0.3 m above the ground.
  const Pose Tc = u.cameraPose();
  EXPECT_NEAR(Tc.translation().z(), 0.3, 1e-12);
  EXPECT_LT((Tc.linear().col(2) - u.basePose().linear().col(0)).norm(), 1e-12);
}

TEST(Kinematics, TwistTransformMatchesRigidMotion)
{
  const Pose T_b_c = poseFromXyzRpy(0.2, -0.1, 0.4, 0.3, -0.5, 1.0);
  Twist xc;
  xc << 0.1, 0.2, -0.1, 0.3, 0.1, -0.2;
  const Twist xb = transformTwist(T_b_c, xc);
  // Moving the camera by exp(xc dt) moves the base (rigidly attached) by exp(xb dt).
  const double dt = 1e-3;
  const Pose Tb1 = se3Exp(xb, dt);
  const Pose Tc1 = T_b_c * se3Exp(xc, dt);  // camera pose after motion, in the old base frame
  EXPECT_LT(((Tb1 * T_b_c).matrix() - Tc1.matrix()).norm(), 1e-9);
}
