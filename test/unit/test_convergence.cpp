// The one convergence rule (ConvergenceMonitor): converged only where the residual has fallen far
// below its start or is image noise, stalled at a local minimum, fault when the feature sees too
// little; and the in-process loop reports the same.
#include "hbvs/control_law.h"
#include "hbvs/feature.h"
#include "hbvs/image_ops.h"
#include "hbvs/sim/simulation.h"
#include "test_helpers.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <random>
#include <string>

using namespace hbvs;
using hbvs_test::kDeg;

namespace
{
const DofMask kAll6{{true, true, true, true, true, true}};

/// A feature result with e = L dr + z (z given), H = L^T L, g = L^T e.
FeatureResult synthetic(const Eigen::MatrixXd& L, const Vector6& dr, const Eigen::VectorXd& z)
{
  FeatureResult r;
  r.L = L;
  r.error = L * dr + z;
  r.H = L.transpose() * L;
  r.g = L.transpose() * r.error;
  r.residual = r.error.squaredNorm();
  r.cost = r.error.sum();
  r.valid_cells = static_cast<int>(r.error.size());
  return r;
}

Eigen::MatrixXd randomL(unsigned seed)
{
  std::mt19937 rng(seed);
  std::normal_distribution<double> n;
  Eigen::MatrixXd L(36, 6);
  for (int i = 0; i < 36; ++i)
    for (int j = 0; j < 6; ++j)
      L(i, j) = n(rng);
  return L;
}

/// The part of z orthogonal to the columns of L: no camera motion explains it.
Eigen::VectorXd orthogonalTo(const Eigen::MatrixXd& L, const Eigen::VectorXd& z)
{
  const Eigen::MatrixXd P = L * (L.transpose() * L).inverse() * L.transpose();
  return z - P * z;
}
/// 40 settled frames at the goal under image noise: a fresh residual no camera motion explains
/// every frame. Returns the last outcome.
ServoOutcome feedNoise(ConvergenceMonitor& m, const Eigen::MatrixXd& L, bool error_is_residual)
{
  std::mt19937 rng(9);
  std::normal_distribution<double> n;
  ServoOutcome o = ServoOutcome::Running;
  for (int k = 0; k < 40; ++k)
  {
    Eigen::VectorXd z(36);
    for (int i = 0; i < 36; ++i)
      z[i] = 1e-3 * n(rng);
    FeatureResult r = synthetic(L, Vector6::Zero(), orthogonalTo(L, z));
    r.error_is_residual = error_is_residual;
    o = m.update(r, Twist::Zero(), kAll6);
  }
  return o;
}
/// A moving first frame at `start`, then still frames at `r` until a verdict (two windows at most).
ServoOutcome settleAt(ConvergenceMonitor& m, const FeatureResult& start, const FeatureResult& r)
{
  Twist v0 = Twist::Zero();
  v0[2] = 0.01;
  m.update(start, v0, kAll6);
  ServoOutcome o = ServoOutcome::Running;
  for (int k = 0; k < 2 * m.params().window && o == ServoOutcome::Running; ++k)
    o = m.update(r, Twist::Zero(), kAll6);
  return o;
}
}  // namespace

TEST(Convergence, ResidualFallenFarBelowItsStartConverges)
{
  const Eigen::MatrixXd L = randomL(1);
  Vector6 dr;
  dr << 1e-5, -2e-5, 1e-5, 1e-5, 0, 2e-5;
  FeatureResult start = synthetic(L, 1000.0 * dr, Eigen::VectorXd::Zero(36));
  FeatureResult r = synthetic(L, dr, Eigen::VectorXd::Zero(36));  // 1e6 times smaller e^T e
  EXPECT_LT(unexplainedFraction(r, kAll6), 1e-9);
  // converge_falling only trusts the per-bin step (has_near), not the cells' (hs_synth).
  for (const int mode : {0, 1, 2})
  {
    const bool falling_ok = mode == 0;
    ConvergenceParams p;
    p.converge_falling = mode != 1;
    for (FeatureResult* x : {&start, &r})
    {
      x->has_near = mode != 2;
      x->H_near = x->H;
      x->g_near = x->g;
    }
    ConvergenceMonitor m(p);
    Twist v0 = Twist::Zero();
    v0[2] = 0.01;  // the servo moved at the start
    m.update(start, v0, kAll6);
    for (int k = 0; k < m.params().window - 1; ++k)
      EXPECT_EQ(m.update(r, Twist::Zero(), kAll6), ServoOutcome::Running) << "the start is still in the window";
    // The start leaves the window: the residual fell over it. At the goal that is converged
    // (converge_falling); without it the rule waits for a window whose residual no longer falls.
    if (!falling_ok)
    {
      EXPECT_EQ(m.update(r, Twist::Zero(), kAll6), ServoOutcome::Running) << "the residual fell over the window";
    }
    EXPECT_EQ(m.update(r, Twist::Zero(), kAll6), ServoOutcome::Converged) << "mode " << mode;
    EXPECT_LT(m.relativeResidual(), 1e-5);
    EXPECT_STREQ(m.reason(), "");
  }
}

TEST(Convergence, FallingResidualAwayFromTheGoalIsNeverAStall)
{
  // Settled velocity, residual still high (10 % of the start) and falling 10 % a frame: running,
  // with converge_falling too (it only lets a run at the goal through).
  const Eigen::MatrixXd L = randomL(12);
  const Vector6 dr = Vector6::Constant(1e-3);
  ConvergenceMonitor m;
  m.update(synthetic(L, dr, Eigen::VectorXd::Zero(36)), Twist::Zero(), kAll6);
  double f = std::sqrt(0.1);
  for (int k = 0; k < 30; ++k, f *= std::sqrt(0.9))
    EXPECT_EQ(m.update(synthetic(L, f * dr, Eigen::VectorXd::Zero(36)), Twist::Zero(), kAll6),
              ServoOutcome::Running)
        << "frame " << k;
}

TEST(Convergence, ResidualThatDidNotFallEnoughIsAStall)
{
  // Settled at 10 % of the starting residual, without noise: a local minimum, whatever L says.
  const Eigen::MatrixXd L = randomL(11);
  const Vector6 dr = Vector6::Constant(1e-3);
  ConvergenceMonitor m;
  m.update(synthetic(L, dr, Eigen::VectorXd::Zero(36)), Twist::Zero(), kAll6);
  ServoOutcome o = ServoOutcome::Running;
  for (int k = 0; k < 20; ++k)
    o = m.update(synthetic(L, std::sqrt(0.1) * dr, Eigen::VectorXd::Zero(36)), Twist::Zero(), kAll6);
  EXPECT_NEAR(m.relativeResidual(), 0.1, 1e-9);
  EXPECT_EQ(o, ServoOutcome::Stalled);
}

TEST(Convergence, MovingIsRunning)
{
  const Eigen::MatrixXd L = randomL(2);
  const FeatureResult r = synthetic(L, Vector6::Constant(1e-3), Eigen::VectorXd::Zero(36));
  ConvergenceMonitor m;
  Twist v = Twist::Zero();
  v[0] = 1e-3;  // 1 mm/s: not settled
  for (int k = 0; k < 30; ++k)
    EXPECT_EQ(m.update(r, v, kAll6), ServoOutcome::Running);
}

TEST(Convergence, UnexplainedResidualIsAStall)
{
  const Eigen::MatrixXd L = randomL(3);
  std::mt19937 rng(7);
  std::normal_distribution<double> n;
  Eigen::VectorXd z(36);
  for (int i = 0; i < 36; ++i)
    z[i] = 0.05 * n(rng);
  const FeatureResult r = synthetic(L, Vector6::Zero(), orthogonalTo(L, z));
  EXPECT_GT(unexplainedFraction(r, kAll6), 1.0 - 1e-9);
  ConvergenceMonitor m;
  ServoOutcome o = ServoOutcome::Running;
  for (int k = 0; k < 20; ++k)
    o = m.update(r, Twist::Zero(), kAll6);  // the same residual every frame: no noise
  EXPECT_EQ(o, ServoOutcome::Stalled);
  EXPECT_NE(std::string(m.reason()).find("local minimum"), std::string::npos) << m.reason();
}

TEST(Convergence, ResidualAtTheNoiseFloorConverges)
{
  // At the goal with image noise: a fresh, unexplained residual every frame.
  ConvergenceParams p;
  p.noise_factor = 4.0;
  ConvergenceMonitor m(p);
  const ServoOutcome o = feedNoise(m, randomL(4), true);
  EXPECT_GT(m.unexplained(), 0.99);
  EXPECT_LT(m.noiseRatio(), m.params().noise_factor);
  EXPECT_EQ(o, ServoOutcome::Converged);
}

TEST(Convergence, NoiseFloorOnlyForResidualErrorVectors)
{
  // The photometric feature's error vector is per-cell MSE, not its residual: no noise test.
  ConvergenceParams p;
  p.noise_factor = 4.0;
  ConvergenceMonitor m(p);
  EXPECT_EQ(feedNoise(m, randomL(12), false), ServoOutcome::Stalled);
  ConvergenceMonitor off;  // the default: no noise test at all
  EXPECT_EQ(feedNoise(off, randomL(4), true), ServoOutcome::Stalled);
}

TEST(Convergence, TooFewValidCellsIsAFault)
{
  FeatureResult r = synthetic(randomL(5), Vector6::Zero(), Eigen::VectorXd::Zero(36));
  r.valid_cells = 3;
  ConvergenceMonitor m;
  EXPECT_EQ(m.update(r, Twist::Zero(), kAll6), ServoOutcome::Fault);
  EXPECT_NE(std::string(m.reason()).find("3 of 36 cells"), std::string::npos) << m.reason();
}

TEST(Convergence, MaskedDoFOnly)
{
  // Pioneer: only wy is servoed. A residual explained by vx is unexplained for the mask.
  const Eigen::MatrixXd L = randomL(6);
  Vector6 dr = Vector6::Zero();
  dr[0] = 1e-3;
  const FeatureResult r = synthetic(L, dr, Eigen::VectorXd::Zero(36));
  DofMask wy{{false, false, false, false, true, false}};
  EXPECT_LT(unexplainedFraction(r, kAll6), 1e-9);
  EXPECT_GT(unexplainedFraction(r, wy), 0.5);
}

TEST(Convergence, TheGoalsFloorOverturnsAConvergedVerdictFarAboveIt)
{
  // ConvergenceParams::floor_factor: a Converged verdict stands only where the residual is within
  // floor_factor x what the goal itself gives (confirmFloor); with 0 it is not asked for.
  const Eigen::MatrixXd L = randomL(1);
  Vector6 dr;
  dr << 1e-5, -2e-5, 1e-5, 1e-5, 0, 2e-5;
  const FeatureResult start = synthetic(L, 1000.0 * dr, Eigen::VectorXd::Zero(36));
  const FeatureResult r = synthetic(L, dr, Eigen::VectorXd::Zero(36));
  for (const double factor : {0.0, 5.0})
    for (const double floor : {r.residual, 0.1 * r.residual})
    {
      ConvergenceParams p;
      p.floor_factor = factor;
      ConvergenceMonitor m(p);
      ServoOutcome o = settleAt(m, start, r);
      ASSERT_EQ(o, ServoOutcome::Converged);
      EXPECT_EQ(m.wantsFloor(), factor > 0.0);
      o = m.confirmFloor({floor, 0.0, 5e-3, 0.01});  // a probe's offset judges noise-limited runs only
      const bool overturned = factor > 0.0 && floor < r.residual;  // 10x above it: a local minimum
      EXPECT_EQ(o, overturned ? ServoOutcome::Stalled : ServoOutcome::Converged) << factor << " " << floor;
      EXPECT_EQ(m.outcome(), o);
      if (factor > 0.0)
      {
        EXPECT_NEAR(m.floorRatio(), r.residual / floor, 1e-9 * m.floorRatio());
      }
      if (overturned)
      {
        EXPECT_NE(std::string(m.reason()).find("what the goal itself gives"), std::string::npos) << m.reason();
      }
      else
      {
        EXPECT_STREQ(m.reason(), "");
      }
    }
}

TEST(GoalFloor, TheGoalUnderAnyLightIsWithinItsFloorAndAnOffsetIsNot)
{
  // goalFloorResidual: the desired image at the current image's light with floor_noise gray levels of
  // noise. At the goal under 100 % / 50 % / 20 % light every histogram feature's residual is within
  // the default floor_factor of it; 2 mm / 0.15 deg along the x-translation / y-rotation valley at
  // full light is far above it (the local minima the clause catches lie there).
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  const Pose desired = hbvs_test::desiredPose();
  const ConvergenceParams rule;
  for (const std::string& t : histogramFeatureNames())
  {
    FeatureParams fp;
    fp.type = t;
    auto f = Feature::create(fp, cam);
    const int type = needsColour(t) ? CV_8UC3 : CV_8UC1;
    Renderer ren;
    cv::Mat want, img;
    ren.render(s, cam, desired, type, want);
    f->setDesired(want);
    GoalFloorScratch scratch;
    FeatureResult fr;
    for (const double light : {1.0, 0.5, 0.2})
    {
      if (t == "intensity" && light < 1.0)
        continue;  // its histogram is the light's: the goal's floor there is the light's, not the camera's
      ImageEffects fx;
      fx.illumination = light;
      std::mt19937 rng(1);
      ren.render(s, cam, desired, type, img, fx, 0.0, rng);
      EXPECT_NEAR(lightGain(want, img), light, 0.02 * light) << t;
      const double floor = goalFloorResidual(*f, want, img, rule.floor_noise, scratch);
      f->compute(img, fr);
      std::printf("[ %-11s ] at the goal, %3.0f %% light: residual %.3g, the goal's floor %.3g\n", t.c_str(),
                  100.0 * light, fr.residual, floor);
      EXPECT_GT(floor, 0.0) << t;
      EXPECT_LE(fr.residual, rule.floor_factor * floor) << t << " at " << light;
    }
    for (const double sgn : {1.0, -1.0})  // the valley is one of the two signs
    {
      ren.render(s, cam, desired * poseFromXyzRpy(0.003, 0, 0, 0, sgn * 0.215 * kDeg, 0), type, img);
      const double floor = goalFloorResidual(*f, want, img, rule.floor_noise, scratch);
      f->compute(img, fr);
      std::printf("[ %-11s ] 3 mm / 0.215 deg along the valley: residual %.3g = %.1f x the goal's floor\n", t.c_str(),
                  fr.residual, fr.residual / floor);
      EXPECT_GT(fr.residual, rule.floor_factor * floor) << t;
    }
  }
}

TEST(GoalFloor, TemporalNoiseMeasuresTheCameraNoise)
{
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  const Pose desired = hbvs_test::desiredPose();
  Renderer ren;
  cv::Mat a, b;
  GoalFloorScratch scratch;
  for (const double sigma : {0.0, 0.3, 0.5, 0.7, 1.0, 3.0})
  {
    ImageEffects fx;
    fx.noise_sigma = sigma;
    std::mt19937 rng(2);
    ren.render(s, cam, desired, CV_8UC3, a, fx, 0.0, rng);
    ren.render(s, cam, desired, CV_8UC3, b, fx, 0.0, rng);
    const double measured = temporalNoise(a, b, scratch);
    std::printf("[ noise      ] %.1f gray levels: measured %.3f\n", sigma, measured);
    EXPECT_NEAR(measured, sigma, 0.15 * sigma + 0.05);  // its rounding dithered by the noise
  }
  EXPECT_EQ(temporalNoise(a, cv::Mat(), scratch), 0.0);
}

TEST(GoalFloor, TheMeanOfFramesDividesTheirNoise)
{
  // meanOfFrames (the node's desired_frames, PositioningParams::desired_frames): the mean of 8 frames
  // of a still camera with 2 gray levels of noise has 2 / sqrt(8) = 0.71 of it; one frame is itself.
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  const Pose desired = hbvs_test::desiredPose();
  Renderer ren;
  ImageEffects fx;
  fx.noise_sigma = 2.0;
  std::mt19937 rng(3);
  GoalFloorScratch scratch;
  cv::Mat clean, frame, sum, mean[2];
  ren.render(s, cam, desired, CV_8UC3, clean);
  for (int m = 0; m < 2; ++m)
    for (int k = 0; k < 8; ++k)
    {
      ren.render(s, cam, desired, CV_8UC3, frame, fx, 0.0, rng);
      meanOfFrames(frame, k, sum, mean[m], 8);
    }
  ASSERT_EQ(mean[0].type(), CV_8UC3);
  // the two means' difference: sqrt(2) x their noise
  const double measured = temporalNoise(mean[0], mean[1], scratch);
  std::printf("[ mean       ] 8 frames of 2 gray levels: %.3f\n", measured);
  EXPECT_NEAR(measured, 2.0 / std::sqrt(8.0), 0.1);
  meanOfFrames(clean, 0, sum, frame, 1);
  EXPECT_EQ(cv::norm(frame, clean, cv::NORM_INF), 0.0);
  EXPECT_THROW(meanOfFrames(clean, 1, sum, frame, 1), std::invalid_argument);
  EXPECT_THROW(meanOfFrames(cv::Mat(), 0, sum, frame, 2), std::invalid_argument);
  meanOfFrames(clean, 0, sum, frame, 2);
  cv::Mat gray;
  cv::cvtColor(clean, gray, cv::COLOR_BGR2GRAY);
  EXPECT_THROW(meanOfFrames(gray, 1, sum, frame, 2), std::invalid_argument);
}

TEST(Convergence, AFarStartIsNotAStartAtTheGoal)
{
  // ConvergenceParams::start_linear / start_angular: a start is at the goal (start_floor_factor) only
  // when its first step to the goal says so too. A first frame that sees little (a weak feature, a high
  // floor: its residual within start_floor_factor x the floor) but whose step says 20 mm is far, and
  // the run that settles at a residual above max_relative_residual of it stays stalled.
  const Eigen::MatrixXd L = randomL(3);
  Vector6 dr, far = Vector6::Zero();
  dr << 1e-5, -2e-5, 1e-5, 1e-5, 0, 2e-5;
  far[0] = 0.02;
  const FeatureResult r = synthetic(L, dr, Eigen::VectorXd::Zero(36));
  const FeatureResult weak_far = synthetic(1e-3 * L, far, Eigen::VectorXd::Zero(36));
  ASSERT_LT(weak_far.residual, 100.0 * r.residual);
  for (const bool start_far : {false, true})
  {
    ConvergenceMonitor m;
    ServoOutcome o = m.update(start_far ? weak_far : r, Twist::Zero(), kAll6);
    for (int k = 0; k < 2 * m.params().window && o == ServoOutcome::Running; ++k)
      o = m.update(r, Twist::Zero(), kAll6);
    ASSERT_EQ(o, ServoOutcome::Stalled);
    ASSERT_GT(m.relativeResidual(), m.params().max_relative_residual);
    o = m.confirmFloor({r.residual, r.residual});
    EXPECT_EQ(o, start_far ? ServoOutcome::Stalled : ServoOutcome::Converged) << start_far;
  }
  ConvergenceParams bad;
  bad.start_linear = 0.0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(Convergence, AStartAtTheGoalIsJudgedByTheGoalsFloor)
{
  // ConvergenceParams::start_floor_factor: a run that settles where the step says the goal, but whose
  // residual has not fallen (it started there), is stalled by the relative residual; the floor then
  // decides (confirmFloor): converged when the start was within start_floor_factor x the floor and
  // the residual within floor_factor x it, else it stays stalled. A stall away from the goal is never
  // put to the floor.
  const Eigen::MatrixXd L = randomL(3);
  Vector6 dr;
  dr << 1e-5, -2e-5, 1e-5, 1e-5, 0, 2e-5;
  const FeatureResult r = synthetic(L, dr, Eigen::VectorXd::Zero(36));
  for (const double start_factor : {0.0, 100.0})
    for (const double start_floor : {r.residual, 1e-3 * r.residual})
    {
      ConvergenceParams p;
      p.start_floor_factor = start_factor;
      p.at_floor_factor = 0.0;  // a run at the floor after a fall: its own test below
      ConvergenceMonitor m(p);
      ServoOutcome o = ServoOutcome::Running;
      for (int k = 0; k < 2 * m.params().window && o == ServoOutcome::Running; ++k)
        o = m.update(r, Twist::Zero(), kAll6);
      ASSERT_EQ(o, ServoOutcome::Stalled);
      EXPECT_NEAR(m.relativeResidual(), 1.0, 1e-9);
      EXPECT_EQ(m.wantsFloor(), start_factor > 0.0);
      // at the floor under this light (ratio 1); the start 1x or 1000x the floor under the desired
      // image's own light (1000x: the start's residual was a change of light or a far view)
      o = m.confirmFloor({r.residual, start_floor});
      const bool at_goal = start_factor > 0.0 && start_floor == r.residual;
      EXPECT_EQ(o, at_goal ? ServoOutcome::Converged : ServoOutcome::Stalled) << start_factor << " " << start_floor;
      EXPECT_EQ(m.outcome(), o);
      if (at_goal)
      {
        EXPECT_STREQ(m.reason(), "");
      }
      else
      {
        EXPECT_NE(std::string(m.reason()).find("of its start"), std::string::npos) << m.reason();
      }
    }
  // ... and the goal itself must say it resolves the tolerance: where the floor's probes give a step
  // beyond it (the goal's apparent offset), a start near the goal is no proof of being there
  for (const double offset : {0.5, 1.5})
  {
    ConvergenceParams p;
    p.at_floor_factor = 0.0;
    ConvergenceMonitor m(p);
    ASSERT_EQ(settleAt(m, r, r), ServoOutcome::Stalled);
    FloorProbe probe{r.residual, r.residual};
    probe.offset_linear = offset * p.goal_linear;
    const ServoOutcome o = m.confirmFloor(probe);
    EXPECT_EQ(o, offset < 1.0 ? ServoOutcome::Converged : ServoOutcome::Stalled) << offset;
    if (o == ServoOutcome::Stalled)
    {
      EXPECT_NE(std::string(m.reason()).find("cannot tell the goal"), std::string::npos) << m.reason();
    }
  }
  // settled 5 mm away: the step says so, the floor is not asked
  ConvergenceMonitor m;
  const FeatureResult far = synthetic(L, 500.0 * dr, Eigen::VectorXd::Zero(36));
  ServoOutcome o = ServoOutcome::Running;
  for (int k = 0; k < 2 * m.params().window && o == ServoOutcome::Running; ++k)
    o = m.update(far, Twist::Zero(), kAll6);
  EXPECT_EQ(o, ServoOutcome::Stalled);
  EXPECT_FALSE(m.wantsFloor());
}

TEST(Convergence, ARegridIsNoStartAtTheGoal)
{
  // ConvergenceMonitor::restartAfterRegrid: a loop that goes on from a stall with a finer grid starts
  // a new history at the stall's point, where the finer grid's residual is within the goal's floor.
  // That is where the cost stopped falling, not the run's start: the start-at-the-goal clause
  // (start_floor_factor) that calls the same history converged after reset() leaves it stalled.
  const Eigen::MatrixXd L = randomL(3);
  Vector6 dr;
  dr << 1e-5, -2e-5, 1e-5, 1e-5, 0, 2e-5;
  const FeatureResult r = synthetic(L, dr, Eigen::VectorXd::Zero(36));
  for (const bool regrid : {false, true})
  {
    ConvergenceMonitor m;
    // a first history that stalls (the regrid's cause), then the restart
    ASSERT_EQ(settleAt(m, r, r), ServoOutcome::Stalled);
    if (regrid)
      m.restartAfterRegrid();
    else
      m.reset();
    EXPECT_EQ(m.outcome(), ServoOutcome::Running);
    ASSERT_EQ(settleAt(m, r, r), ServoOutcome::Stalled);
    const ServoOutcome o = m.confirmFloor({r.residual, r.residual});
    EXPECT_EQ(o, regrid ? ServoOutcome::Stalled : ServoOutcome::Converged) << regrid;
    if (regrid)
    {
      // a later reset (a new goal) is a start again
      m.reset();
      ASSERT_EQ(settleAt(m, r, r), ServoOutcome::Stalled);
      EXPECT_EQ(m.confirmFloor({r.residual, r.residual}), ServoOutcome::Converged);
    }
  }
}

TEST(Convergence, AFinerGridNearTheGoalKeepsTheRunsStart)
{
  // ConvergenceMonitor::continueWithGrid: a loop that goes on near the goal with a finer grid, whose
  // residual is k x the coarser one's on the same image, keeps measuring the fall since the run's
  // start (scaled by k), and needs a window of the finer grid's own frames for a verdict.
  const Eigen::MatrixXd L = randomL(4);
  Vector6 dr;
  dr << 1e-5, -2e-5, 1e-5, 1e-5, 0, 2e-5;
  const FeatureResult start = synthetic(L, 1000.0 * dr, Eigen::VectorXd::Zero(36));
  const FeatureResult coarse = synthetic(L, 10.0 * dr, Eigen::VectorXd::Zero(36));  // 1e-4 of the start
  const double k = 3.0;
  FeatureResult fine = synthetic(std::sqrt(k) * L, 0.5 * dr, Eigen::VectorXd::Zero(36));  // the finer grid
  Twist v0 = Twist::Zero();
  v0[2] = 0.01;
  for (const bool scaled : {true, false})
  {
    ConvergenceMonitor m;
    m.update(start, v0, kAll6);
    for (int k2 = 0; k2 < m.params().window; ++k2)
      m.update(coarse, v0, kAll6);  // still moving: running
    ASSERT_EQ(m.outcome(), ServoOutcome::Running);
    EXPECT_TRUE(m.refineAtGoal(true, false)) << "the window's step says the goal";
    EXPECT_FALSE(m.refineAtGoal(true, true)) << "once";
    EXPECT_FALSE(m.refineAtGoal(false, false)) << "a feature that does not refine";
    if (scaled)
      m.continueWithGrid(k);
    else
      m.restartAfterRegrid();  // the stall's regrid: a new history at this point
    EXPECT_FALSE(m.refineAtGoal(true, false)) << "a new window";
    ServoOutcome o = ServoOutcome::Running;
    int frames = 0;
    while (o == ServoOutcome::Running && frames < 3 * m.params().window)
    {
      o = m.update(fine, Twist::Zero(), kAll6);
      ++frames;
    }
    EXPECT_GE(frames, m.params().window) << "a verdict needs a window of the finer grid's frames";
    if (scaled)
    {
      // the fall since the start: fine's residual over k x the start's
      EXPECT_NEAR(m.relativeResidual(), fine.residual / (k * start.residual), 1e-12);
      EXPECT_EQ(o, ServoOutcome::Converged) << m.reason();
    }
    else
    {
      EXPECT_NEAR(m.relativeResidual(), 1.0, 1e-12);
      EXPECT_EQ(o, ServoOutcome::Stalled);
    }
  }
}

TEST(Convergence, ARunThatFellToTheGoalsFloorUnderItsLightIsConverged)
{
  // ConvergenceParams::at_floor_factor: a run whose residual fell 3600x (not the 1e4x of
  // max_relative_residual: from a start a few millimetres away the goal's floor is above that) and
  // settled where the step says the goal is stalled by the relative residual; the floor then decides:
  // converged within at_floor_factor x it, under the desired image's light (gain within kSameLight
  // of 1), with a quiet camera (noise measured, below noise_min) and the goal's own offset (the
  // floor's step) within the tolerance. Otherwise the stall stands, and a residual that fell less
  // than kAtFloorFall is never put to it.
  const Eigen::MatrixXd L = randomL(8);
  Vector6 dr;
  dr << 1e-5, -2e-5, 1e-5, 1e-5, 0, 2e-5;
  const FeatureResult r = synthetic(L, dr, Eigen::VectorXd::Zero(36));
  struct Case
  {
    double start_scale, factor, ratio, gain, noise, offset;  // offset: the floor's step, x the tolerance
    bool converged;
  };
  const Case cases[] = {
      {60.0, 2.0, 1.5, 1.0, 0.0, 0.1, true},     // fell 3600x to 1.5x the floor: the goal
      {60.0, 2.0, 1.5, 1.01, 0.1, 0.9, true},    // a light within 2 %, a camera noise below noise_min
      {60.0, 0.0, 1.5, 1.0, 0.0, 0.1, false},    // off
      {60.0, 2.0, 3.0, 1.0, 0.0, 0.1, false},    // 3x the floor
      {60.0, 2.0, 1.5, 0.9, 0.0, 0.1, false},    // another light: its rounding moves the minimum within the floor
      {60.0, 2.0, 1.5, 0.0, 0.0, 0.1, false},    // light unknown
      {60.0, 2.0, 1.5, 1.0, -1.0, 0.1, false},   // camera noise unknown
      {60.0, 2.0, 1.5, 1.0, 0.5, 0.1, false},    // a noisy camera: the noise-limited clause's
      {60.0, 2.0, 1.5, 1.0, 0.0, 1.2, false},    // the goal's own offset beyond the tolerance: too flat to tell
      {20.0, 2.0, 1.5, 1.0, 0.0, 0.1, false},    // fell only 400x
  };
  for (const Case& c : cases)
  {
    ConvergenceParams p;
    p.at_floor_factor = c.factor;
    ConvergenceMonitor m(p);
    ServoOutcome o = settleAt(m, synthetic(L, c.start_scale * dr, Eigen::VectorXd::Zero(36)), r);
    ASSERT_EQ(o, ServoOutcome::Stalled) << c.start_scale;
    EXPECT_GT(m.relativeResidual(), m.params().max_relative_residual);
    FloorProbe probe;  // not a start at the goal
    probe.residual = r.residual / c.ratio;
    probe.offset_linear = c.offset * p.goal_linear;
    probe.offset_angular = c.offset * p.goal_angular;
    probe.light_gain = c.gain;
    probe.camera_noise = c.noise;
    o = m.confirmFloor(probe);
    EXPECT_EQ(o, c.converged ? ServoOutcome::Converged : ServoOutcome::Stalled)
        << "fall " << c.start_scale * c.start_scale << " factor " << c.factor << " ratio " << c.ratio << " gain "
        << c.gain << " noise " << c.noise << " offset " << c.offset;
    EXPECT_EQ(std::string(m.reason()).empty(), c.converged) << m.reason();
  }
}

TEST(Convergence, UnderAnotherLightTheGoalsOffsetDecides)
{
  // ConvergenceParams::light_offset_factor: a run whose residual fell 1e6x and whose step says the goal
  // is converged by the rule's main clause. Under another light than the desired image's (the floor's
  // gain beyond kSameLight of 1) the 8-bit rounding moves the cost's minimum, and the goal's apparent
  // offset (the floor's probes' step) says how far: within the tolerance the verdict stands, beyond it
  // it is Stalled, hidden (no regrid), with that reason. Under the desired image's light, with the gain
  // unknown, or with the factor 0, the offset is not asked.
  const Eigen::MatrixXd L = randomL(8);
  const FeatureResult start = synthetic(L, Vector6::Constant(1e-2), Eigen::VectorXd::Zero(36));
  const FeatureResult r = synthetic(L, Vector6::Constant(1e-5), Eigen::VectorXd::Zero(36));
  struct Case
  {
    double gain, offset, factor;  // offset: the floor's angular step, x the tolerance
    bool converged;
  } const cases[] = {
      {0.5, 0.5, 1.0, true},    // another light, the goal's offset within the tolerance
      {0.5, 1.5, 1.0, false},   // ... beyond it: the rounding hides the goal
      {0.5, 1.5, 2.0, true},    // ... within a looser factor
      {0.5, 1.5, 0.0, true},    // off
      {1.01, 1.5, 1.0, true},   // the desired image's light (within kSameLight): not asked
      {0.0, 1.5, 1.0, true},    // light unknown: not asked
  };
  for (const Case& c : cases)
  {
    ConvergenceParams p;
    p.light_offset_factor = c.factor;
    ConvergenceMonitor m(p);
    ASSERT_EQ(settleAt(m, start, r), ServoOutcome::Converged);
    FloorProbe probe{r.residual, r.residual};
    probe.offset_angular = c.offset * p.goal_angular;
    probe.light_gain = c.gain;
    const ServoOutcome o = m.confirmFloor(probe);
    EXPECT_EQ(o, c.converged ? ServoOutcome::Converged : ServoOutcome::Stalled)
        << "gain " << c.gain << " offset " << c.offset << " factor " << c.factor;
    EXPECT_EQ(m.goalHidden(), !c.converged);
    EXPECT_FALSE(m.regridAfterStall(true, false) && !c.converged) << "a hidden goal is no false minimum";
    if (!c.converged)
    {
      EXPECT_NE(std::string(m.reason()).find("rounding under this light"), std::string::npos) << m.reason();
    }
  }
  ConvergenceParams bad;
  bad.light_offset_factor = -1.0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(Convergence, ANoiseLimitedRunSettlesWithinItsNoiseTwist)
{
  // ConvergenceParams::noise_settle: at the goal, a twist jittering at 2 mm/s (what a camera's noise
  // commands there) never settles by the settled velocity, and the residual, the noise's, cannot
  // fall to max_relative_residual of its start. Once the loop has measured the camera's noise
  // (setNoiseTwist, >= noise_min) the window mean twist within noise_settle x the noise's twist is
  // settled, and the goal's floor under that noise decides: converged within floor_factor x it,
  // stalled above. Below noise_min, or with noise_settle 0, nothing changes.
  const Eigen::MatrixXd L = randomL(4);
  Vector6 dr;
  dr << 1e-5, -2e-5, 1e-5, 1e-5, 0, 2e-5;
  const FeatureResult r = synthetic(L, dr, Eigen::VectorXd::Zero(36));
  auto jitter = [](int k) {
    Twist v = Twist::Zero();
    v[0] = 5e-4 + (k % 2 ? 1.0 : -1.0) * 2e-3;  // a window mean of 5e-4 m/s: 10x the settled velocity
    v[4] = 5e-3 + (k % 2 ? -1.0 : 1.0) * 2e-2;
    return v;
  };
  // Four windows of jittering frames at r, the loop measuring the noise's twist whenever the monitor
  // asks: the twist the noise commands at the goal, 4 mm/s and 0.04 rad/s (0.25 x that > 5e-4, 5e-3).
  // Returns the last outcome; `asked` says whether it asked.
  auto jitterAt = [&](ConvergenceMonitor& m, double noise, bool& asked) {
    ServoOutcome o = ServoOutcome::Running;
    asked = false;
    for (int k = 0; k < 4 * m.params().window && o == ServoOutcome::Running; ++k)
    {
      o = m.update(r, jitter(k), kAll6);
      if (m.wantsNoise())
      {
        asked = true;
        m.setNoiseTwist(noise, 4e-3, 4e-2, 1e-4, 1e-4);
      }
    }
    return o;
  };
  for (const double noise : {0.0, 0.1, 0.5})
    for (const double settle : {0.0, 0.25})
    {
      ConvergenceParams p;
      p.noise_settle = settle;
      ConvergenceMonitor m(p);
      bool asked = false;
      const ServoOutcome o = jitterAt(m, noise, asked);
      const bool limited = settle > 0.0 && noise >= p.noise_min;
      EXPECT_EQ(asked, settle > 0.0) << "noise " << noise << " settle " << settle;
      EXPECT_EQ(m.noiseLimited(), limited);
      if (!limited)
      {
        EXPECT_EQ(o, ServoOutcome::Running) << "noise " << noise << " settle " << settle;
        continue;
      }
      ASSERT_EQ(o, ServoOutcome::Stalled) << "the relative residual alone cannot say the goal";
      ASSERT_TRUE(m.wantsFloor());
      ConvergenceMonitor at_floor = m;
      // noise_offset_factor: where the goal itself, under that noise, says more than the tolerance to
      // go, the cost cannot tell the goal: stalled, and why; within it (or with the factor 0) converged
      for (const double factor : {0.0, 1.0})
        for (const double fraction : {0.9, 1.2})
          for (const bool angular : {false, true})
          {
            ConvergenceParams q = p;
            q.noise_offset_factor = factor;
            ConvergenceMonitor mm(q);
            bool mm_asked = false;
            ASSERT_EQ(jitterAt(mm, noise, mm_asked), ServoOutcome::Stalled);
            const double lin = angular ? 0.0 : fraction * q.goal_linear;
            const double ang = angular ? fraction * q.goal_angular : 0.0;
            const bool hidden = factor > 0.0 && fraction > 1.0;
            EXPECT_EQ(mm.confirmFloor({r.residual, 0.0, lin, ang}), hidden ? ServoOutcome::Stalled : ServoOutcome::Converged)
                << "factor " << factor << " offset " << lin << " m " << ang << " rad";
            if (hidden)
            {
              EXPECT_NE(std::string(mm.reason()).find("noise hides the goal"), std::string::npos) << mm.reason();
            }
            EXPECT_EQ(mm.goalHidden(), hidden) << "not a false minimum: no regrid";
          }
      EXPECT_EQ(at_floor.confirmFloor({r.residual}), ServoOutcome::Converged) << "at the floor under this noise";
      EXPECT_EQ(m.confirmFloor({1e-3 * r.residual}), ServoOutcome::Stalled) << "1000x the floor: a local minimum";
    }
  // the window mean twist above the noise's bound: still on its way
  ConvergenceMonitor m;
  ServoOutcome o = ServoOutcome::Running;
  Twist creep = Twist::Zero();
  creep[0] = 2e-3;
  for (int k = 0; k < 4 * m.params().window; ++k)
  {
    o = m.update(r, creep, kAll6);
    if (m.wantsNoise())
      m.setNoiseTwist(0.5, 4e-3, 4e-2, 1e-4, 1e-4);  // bound 1e-3 m/s
  }
  EXPECT_EQ(o, ServoOutcome::Running);
  EXPECT_TRUE(m.noiseLimited());
  m.setNoiseTwist(2.0, 4e-3, 4e-2, 1e-4, 0.08 * M_PI / 180.0);  // the noise alone moves the step 0.08 deg
  EXPECT_FALSE(m.noiseLimited()) << "a noise beyond the goal's tolerance: the rule cannot tell the goal";
}

TEST(Convergence, TheGoalGainAppliesWhereTheStepSaysTheGoal)
{
  // ConvergenceParams::goal_gain: the law's gain x goal_gain while the window's step says the goal;
  // 1 otherwise: before the window is full, away from the goal, after a reset, or with goal_gain 1.
  const Eigen::MatrixXd L = randomL(5);
  Vector6 dr;
  dr << 1e-5, -2e-5, 1e-5, 1e-5, 0, 2e-5;
  const FeatureResult at_goal = synthetic(L, dr, Eigen::VectorXd::Zero(36));
  const FeatureResult away = synthetic(L, 500.0 * dr, Eigen::VectorXd::Zero(36));  // 5 mm: beyond the tolerance
  Twist v = Twist::Zero();
  v[0] = 2e-3;  // moving: never settled
  for (const double gain : {1.0, 0.25})
  {
    ConvergenceParams p;
    p.goal_gain = gain;
    ConvergenceMonitor m(p);
    const int w = m.params().window;
    for (int k = 0; k + 1 < w; ++k)
    {
      m.update(at_goal, v, kAll6);
      EXPECT_EQ(m.gainFactor(), 1.0) << "the window is not full yet";
    }
    m.update(at_goal, v, kAll6);
    EXPECT_EQ(m.gainFactor(), gain);
    for (int k = 0; k < w; ++k)
      m.update(away, v, kAll6);
    EXPECT_EQ(m.gainFactor(), 1.0) << "the window's step away from the goal: the whole gain";
    for (int k = 0; k < w; ++k)
      m.update(at_goal, v, kAll6);
    EXPECT_EQ(m.gainFactor(), gain) << "back at the goal";
    m.reset();
    EXPECT_EQ(m.gainFactor(), 1.0);
  }
  ConvergenceParams bad;
  bad.goal_gain = 0.0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad.goal_gain = 1.5;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(Convergence, BadParametersAreRefused)
{
  ConvergenceParams p;
  p.window = 0;
  EXPECT_THROW(ConvergenceMonitor{p}, std::invalid_argument);
  p = ConvergenceParams();
  p.max_relative_residual = std::nan("");
  EXPECT_THROW(ConvergenceMonitor{p}, std::invalid_argument);
  p = ConvergenceParams();
  p.floor_factor = -1.0;
  EXPECT_THROW(ConvergenceMonitor{p}, std::invalid_argument);
  p = ConvergenceParams();
  p.floor_noise = std::nan("");
  EXPECT_THROW(ConvergenceMonitor{p}, std::invalid_argument);
  p = ConvergenceParams();
  p.start_floor_factor = -1.0;
  EXPECT_THROW(ConvergenceMonitor{p}, std::invalid_argument);
  p = ConvergenceParams();
  p.noise_settle = -1.0;
  EXPECT_THROW(ConvergenceMonitor{p}, std::invalid_argument);
  p = ConvergenceParams();
  p.noise_min = 0.0;
  EXPECT_THROW(ConvergenceMonitor{p}, std::invalid_argument);
  p = ConvergenceParams();
  p.camera_noise = -0.5;
  EXPECT_THROW(ConvergenceMonitor{p}, std::invalid_argument);
  p.camera_noise = std::nan("");
  EXPECT_THROW(ConvergenceMonitor{p}, std::invalid_argument);
}

class NothingToSee : public ::testing::TestWithParam<std::string>
{
};

TEST_P(NothingToSee, IsAFaultInTheLoopNeverConverged)
{
  // hs and hs_synth on a colourless scene, intensity and hog on a uniform one: the feature has
  // nothing to see. The loop must say fault, never converged (their cost is 0 there).
  const std::string t = GetParam();
  const CameraIntrinsics cam = hbvs_test::camera();
  Scene s = hbvs_test::planeScene();
  cv::Mat& tex = s.planes[0].texture;
  if (needsColour(t))
  {
    cv::Mat gray;
    cv::cvtColor(tex, gray, cv::COLOR_BGR2GRAY);
    cv::cvtColor(gray, tex, cv::COLOR_GRAY2BGR);
  }
  else
    tex.setTo(cv::Scalar(120, 120, 120));
  FeatureParams fp;
  fp.type = t;
  auto f = Feature::create(fp, cam);
  ControlParams cp;
  PositioningParams pp;
  pp.max_iterations = 50;
  pp.stop_when_settled = true;
  const Pose desired = hbvs_test::desiredPose();
  const PositioningResult res =
      runPositioning(s, cam, *f, cp, desired, desired * poseFromXyzRpy(0.02, 0, 0, 0, 0, 0), pp);
  EXPECT_EQ(res.outcome, ServoOutcome::Fault) << t << ": " << toString(res.outcome);
  EXPECT_NE(res.reason.find("no texture"), std::string::npos) << res.reason;
  EXPECT_EQ(res.iterations, 1);
}

INSTANTIATE_TEST_SUITE_P(AllFeatures, NothingToSee, ::testing::ValuesIn(featureNames()),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });
