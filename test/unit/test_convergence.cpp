// The verdict (convergence.h): the witness measures the camera's offset from the goal; the monitor
// says converged exactly where that offset is within the tolerance over a settled window, stalled
// where it is beyond, at_goal where the frames straddle it; the loop re-judges every frame.
#include "hbvs/convergence.h"
#include "hbvs/positioning_loop.h"
#include "hbvs/sim/simulation.h"
#include "study_view.h"
#include "test_helpers.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <random>
#include <string>

using namespace hbvs;
using hbvs_test::kDeg;

namespace
{
const DofMask kAll6{{true, true, true, true, true, true}};

/// The witness's estimate for a camera at `offset` (x y z [m], rx ry rz [rad]) from the desired pose.
struct WitnessCase
{
  double off[6];
};

Vector6 witnessAt(Renderer& r, const Scene& s, const CameraIntrinsics& cam, GoalWitness& w, const double (&o)[6],
                  double light = 1.0, bool* ok = nullptr)
{
  const Pose desired = hbvs_test::desiredPose();
  ImageEffects fx;
  fx.illumination = light;
  std::mt19937 rng(3);
  cv::Mat img;
  r.render(s, cam, desired * poseFromXyzRpy(o[0], o[1], o[2], o[3], o[4], o[5]), CV_8UC3, img, fx, 0.0, rng);
  Vector6 offset = Vector6::Constant(-1.0);
  const bool seen = w.estimate(img, kAll6, offset);
  if (ok)
    *ok = seen;
  return offset;
}
}  // namespace

// At the goal the witness says 0; from known offsets it says how far, on both renderers: within
// 15 % for translations, and on the right side of the 1 mm / 0.1 deg tolerance for every offset
// clearly inside (<= 0.3 mm, 0.03 deg) or outside it (>= 2.5 mm or 0.3 deg, the false minima the
// histogram costs had at 5-7 mm among them).
TEST(GoalWitness, MeasuresTheOffsetFromTheGoal)
{
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  const ConvergenceParams tol;
  for (const char* name : {"raster", "warp"})
  {
    auto r = makeRenderer(name);
    cv::Mat desired;
    r->render(s, cam, hbvs_test::desiredPose(), CV_8UC3, desired);
    GoalWitness w(cam, 0.8);
    w.setDesired(desired);
    const Vector6 at = witnessAt(*r, s, cam, w, {0, 0, 0, 0, 0, 0});
    EXPECT_LT(at.head<3>().norm(), 1e-6) << name;
    EXPECT_LT(at.tail<3>().norm(), 1e-6) << name;
    // translations: within 15 %
    for (const WitnessCase& c : {WitnessCase{{0.0005, 0, 0, 0, 0, 0}}, WitnessCase{{0, 0.002, 0, 0, 0, 0}},
                                 WitnessCase{{0, 0, 0.004, 0, 0, 0}}, WitnessCase{{0.003, -0.003, 0.002, 0, 0, 0}}})
    {
      const double truth = Eigen::Vector3d(c.off[0], c.off[1], c.off[2]).norm();
      const Vector6 e = witnessAt(*r, s, cam, w, c.off);
      EXPECT_NEAR(e.head<3>().norm(), truth, 0.15 * truth) << name << " " << 1e3 * truth << " mm";
    }
    const WitnessCase inside[] = {{{0.0002, 0.0001, 0, 0, 0, 0}}, {{0, 0, 0.0003, 0.01 * kDeg, 0, 0.02 * kDeg}},
                                  {{0.0002, 0, 0, 0, 0.02 * kDeg, 0}}};
    for (const WitnessCase& c : inside)
    {
      const Vector6 e = witnessAt(*r, s, cam, w, c.off);
      EXPECT_LE(e.head<3>().norm(), tol.tolerance_linear) << name;
      EXPECT_LE(e.tail<3>().norm(), tol.tolerance_angular) << name;
    }
    const WitnessCase outside[] = {{{0.0025, 0, 0, 0, 0, 0}},          {{0, 0, 0, 0.3 * kDeg, 0, 0}},
                                   {{0.00534, 0, 0, 0, 0.3 * kDeg, 0}}, {{0.007, 0.003, 0, 0.2 * kDeg, -0.5 * kDeg, 0}},
                                   {{0.02, 0.01, 0.02, kDeg, 2 * kDeg, 3 * kDeg}}};
    for (const WitnessCase& c : outside)
    {
      const Vector6 e = witnessAt(*r, s, cam, w, c.off);
      EXPECT_TRUE(e.head<3>().norm() > tol.tolerance_linear || e.tail<3>().norm() > tol.tolerance_angular)
          << name << ": " << 1e3 * e.head<3>().norm() << " mm " << e.tail<3>().norm() / kDeg << " deg";
    }
  }
}

// The light's gain and bias are the witness's own unknowns: at 30 % light it says what it says at
// full light, to 0.1 mm / 0.01 deg; an occluder over a sixth of the view (not in the desired image)
// gets no weight: at the goal it still says within 0.1 mm / 0.01 deg.
TEST(GoalWitness, IgnoresTheLightAndAnOccluder)
{
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  Renderer r;
  cv::Mat desired;
  r.render(s, cam, hbvs_test::desiredPose(), CV_8UC3, desired);
  GoalWitness w(cam, 0.8);
  w.setDesired(desired);
  for (const WitnessCase& c : {WitnessCase{{0, 0, 0, 0, 0, 0}}, WitnessCase{{0.0008, 0, 0, 0, 0, 0.05 * kDeg}},
                               WitnessCase{{0, 0.003, 0, 0.1 * kDeg, 0, 0}}})
  {
    const Vector6 full = witnessAt(r, s, cam, w, c.off, 1.0), dim = witnessAt(r, s, cam, w, c.off, 0.3);
    EXPECT_NEAR(dim.head<3>().norm(), full.head<3>().norm(), 1e-4);
    EXPECT_NEAR(dim.tail<3>().norm(), full.tail<3>().norm(), 0.01 * kDeg);
  }
  ImageEffects fx;
  fx.occluder = true;
  fx.occluder_speed = 0.0;
  fx.occluder_rect = cv::Rect2d(0.1, 0.2, 0.4, 0.4);
  std::mt19937 rng(1);
  cv::Mat img;
  r.render(s, cam, hbvs_test::desiredPose(), CV_8UC3, img, fx, 0.0, rng);
  Vector6 e;
  ASSERT_TRUE(w.estimate(img, kAll6, e));
  EXPECT_LT(e.head<3>().norm(), 1e-4);
  EXPECT_LT(e.tail<3>().norm(), 0.01 * kDeg);
  EXPECT_LT(w.inliers(), 0.9) << "the occluder's pixels are not trusted";
}

// How close the witness tells the offset: from 20 random offsets within 0.2 mm / 0.03 deg (a sigma) of
// the goal, at hbvs_study's view (200x150, 60 deg, a 0.4 m plane 0.1 m away), on three tuning textures,
// both renderers, full and 40 % light, its worst error is within 0.15 px of image motion (f x / Z,
// f x rad). Its standard error, from the residuals' spread, does not cover that under full light (up to
// 10x: the interpolation of the desired image is systematic), printed for docs/results.md "The witness's
// resolution"; so are 10 % light and the sealed textures, never asserted on.
TEST(GoalWitness, TellsTheOffsetToATenthOfAPixel)
{
  const CameraIntrinsics cam = CameraIntrinsics::fromFov(200, 150, 60.0);
  const Pose desired = poseFromXyzRpy(0, 0, -0.1, 0, 0, 0);
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (const char* tex : {"textures/chelsea.png", "textures/coffee.png", "textures/brick.png", "textures/camera.png",
                          "textures/rocket.jpg"})
  {
    const bool sealed = std::string(tex).find("camera") != std::string::npos ||
                        std::string(tex).find("rocket") != std::string::npos;
    Scene s;
    s.planes.push_back(makePlane(hbvs_test::dataDir() + "/" + tex, 0.4, 0.0, Pose::Identity(), 2000.0, 1.0));
    for (const char* name : {"raster", "warp"})
    {
      auto r = makeRenderer(name);
      cv::Mat d;
      r->render(s, cam, desired, CV_8UC3, d);
      GoalWitness w(cam, 0.1);
      w.setDesired(d);
      for (double light : {1.0, 0.4, 0.1})
      {
        double px_l = 0.0, px_a = 0.0, sig_l = 0.0, sig_a = 0.0;
        for (int k = 0; k < 20; ++k)
        {
          const Pose T = poseFromXyzRpy(2e-4 * n(rng), 2e-4 * n(rng), 2e-4 * n(rng), 0.03 * kDeg * n(rng),
                                        0.03 * kDeg * n(rng), 0.03 * kDeg * n(rng));
          ImageEffects fx;
          fx.illumination = light;
          cv::Mat img;
          r->render(s, cam, desired * T, CV_8UC3, img, fx, 0.0, rng);
          Vector6 e;
          ASSERT_TRUE(w.estimate(img, kAll6, e));
          const Eigen::AngleAxisd aa(T.linear());
          const double el = (e.head<3>() - T.translation()).norm(), ea = (e.tail<3>() - aa.angle() * aa.axis()).norm();
          px_l = std::max(px_l, el * cam.fx / 0.1);
          px_a = std::max(px_a, ea * cam.fx);
          sig_l = std::max(sig_l, el / w.sigmaLinear());
          sig_a = std::max(sig_a, ea / w.sigmaAngular());
        }
        std::printf("[ witness ] %s%s %s light %.1f: the worst error %.3f / %.3f px, %.2f / %.2f of its standard "
                    "errors (%.4f mm, %.4f deg)\n", tex, sealed ? " (sealed)" : "", name, light, px_l, px_a, sig_l,
                    sig_a, 1e3 * w.sigmaLinear(), w.sigmaAngular() / kDeg);
        if (sealed || light < 0.4)
          continue;
        EXPECT_LE(px_l, 0.15) << tex << " " << name << " light " << light;
        EXPECT_LE(px_a, 0.15) << tex << " " << name << " light " << light;
      }
    }
  }
}

// A view with nothing to align cannot tell the offset: estimate says false; a wrong size throws.
TEST(GoalWitness, SaysWhenItCannotTell)
{
  const CameraIntrinsics cam = hbvs_test::camera();
  GoalWitness w(cam, 0.8);
  const cv::Mat flat(cam.height, cam.width, CV_8UC1, cv::Scalar(120));
  w.setDesired(flat);
  Vector6 e = Vector6::Zero();
  EXPECT_FALSE(w.estimate(flat, kAll6, e));
  EXPECT_THROW(w.estimate(cv::Mat(10, 10, CV_8UC1, cv::Scalar(0)), kAll6, e), std::invalid_argument);
  EXPECT_THROW(w.setDesired(cv::Mat(10, 10, CV_8UC1, cv::Scalar(0))), std::invalid_argument);
  EXPECT_THROW(GoalWitness(cam, 0.0), std::invalid_argument);
}

namespace
{
/// `n` frames of a twist `v` and a witness offset (translation `lin` [m], rotation `ang` [rad]; a
/// pattern cycling through `lins` when given).
ServoOutcome feed(ConvergenceMonitor& m, int n, const Twist& v, std::vector<double> lins, double ang,
                  double valid = 1.0)
{
  ServoOutcome o = ServoOutcome::Running;
  for (int k = 0; k < n; ++k)
  {
    Vector6 off = Vector6::Zero();
    off[0] = lins[k % lins.size()];
    off[3] = ang;
    o = m.update(v, 1.0, valid, m.wantsWitness() ? &off : nullptr, true);
  }
  return o;
}
}  // namespace

// The five lines of the verdict, each on a synthetic run.
TEST(ConvergenceMonitor, TheVerdictInFiveLines)
{
  const Twist still = Twist::Zero();
  Twist moving = Twist::Zero(), slow = Twist::Zero();
  moving[0] = 1e-2;  // 10 mm/s: still on its way
  slow[0] = 1e-3;    // 1 mm/s: a third of the tolerance over the window, stopped where it is
  {
    ConvergenceMonitor m;
    EXPECT_EQ(feed(m, 40, moving, {0.0002}, 0.0), ServoOutcome::Running) << "running: the twist is not slow";
    EXPECT_FALSE(m.settled());
  }
  {
    ConvergenceMonitor m;
    EXPECT_EQ(feed(m, 20, slow, {0.0002}, 0.0), ServoOutcome::Converged) << "slow, and within: " << m.reason();
    EXPECT_FALSE(m.settled()) << "converged, not yet settled: the loop goes on polishing";
    EXPECT_EQ(feed(m, 30, slow, {0.0053}, 0.3 * kDeg), ServoOutcome::Left) << "a slow camera beyond: not a stall";
  }
  {
    ConvergenceMonitor m;
    EXPECT_EQ(feed(m, 60, slow, {0.0053}, 0.3 * kDeg), ServoOutcome::Running) << "slow beyond: on its way, no stall";
  }
  {
    ConvergenceMonitor m;
    EXPECT_EQ(feed(m, 20, still, {0.0002}, 0.01 * kDeg), ServoOutcome::Converged) << m.reason();
    EXPECT_NEAR(m.deltaLinear(), 0.0002, 1e-12);
  }
  {
    ConvergenceMonitor m;
    EXPECT_EQ(feed(m, 30, still, {0.0053}, 0.3 * kDeg), ServoOutcome::Running) << "a stall needs 3 windows";
    EXPECT_EQ(feed(m, 20, still, {0.0053}, 0.3 * kDeg), ServoOutcome::Stalled) << m.reason();
    EXPECT_NE(std::string(m.reason()).find("5.30 mm"), std::string::npos) << m.reason();
  }
  {
    ConvergenceMonitor m;
    EXPECT_EQ(feed(m, 20, still, {0.0008, 0.0012}, 0.0), ServoOutcome::AtGoal) << m.reason();
    EXPECT_NEAR(m.deltaLinear(), 0.0012, 1e-12) << "delta: the largest offset of the window";
  }
  {
    ConvergenceMonitor m;
    EXPECT_EQ(feed(m, 3, still, {0.0002}, 0.0, 0.3), ServoOutcome::Fault);
    EXPECT_NE(std::string(m.reason()).find("30 %"), std::string::npos) << m.reason();
    EXPECT_EQ(feed(m, 20, still, {0.0002}, 0.0), ServoOutcome::Converged) << "a fault clears with good input";
  }
  {
    ConvergenceMonitor m;
    const Vector6 off = Vector6::Zero();
    EXPECT_EQ(m.update(still, 1.0, 1.0, &off, false), ServoOutcome::Fault) << "the witness sees no texture";
  }
}

// A jittering twist (the camera's noise) settles only where the witness keeps the camera within half
// the tolerance of one place; a twist that drifts does not settle at all.
TEST(ConvergenceMonitor, AJitterSettlesWhereTheWitnessIsStill)
{
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 2e-3);
  auto run = [&](double witness_step, double drift) {
    ConvergenceMonitor m;
    ServoOutcome o = ServoOutcome::Running;
    for (int k = 0; k < 60 && o == ServoOutcome::Running; ++k)
    {
      Twist v;
      for (int i = 0; i < 6; ++i)
        v[i] = n(rng) * (i < 3 ? 1.0 : 2.0);
      v[0] += drift;
      Vector6 off = Vector6::Zero();
      off[0] = 0.0003 + witness_step * (k % 2);
      o = m.update(v, 1.0, 1.0, m.wantsWitness() ? &off : nullptr, true);
    }
    return o;
  };
  EXPECT_EQ(run(1e-4, 0.0), ServoOutcome::Converged);
  EXPECT_EQ(run(2e-3, 0.0), ServoOutcome::Running) << "the witness jumps by twice the tolerance: no settling";
  EXPECT_EQ(run(1e-4, 0.01), ServoOutcome::Running) << "a drift of 10 mm/s is a motion";
}

// Once converged the verdict is judged every frame: an offset within the tolerance keeps it, one
// beyond it in every frame of the window is Left (the loop servoes back with hold).
TEST(ConvergenceMonitor, AVerdictIsJudgedEveryFrame)
{
  ConvergenceMonitor m;
  ASSERT_EQ(feed(m, 20, Twist::Zero(), {0.0002}, 0.0), ServoOutcome::Converged);
  EXPECT_TRUE(m.wantsWitness());
  EXPECT_EQ(feed(m, 5, Twist::Zero(), {0.0025}, 0.0), ServoOutcome::AtGoal) << "straddling: the window's half is out";
  EXPECT_EQ(feed(m, 10, Twist::Zero(), {0.025}, 0.0), ServoOutcome::Left) << m.reason() << ": within a window";
  EXPECT_EQ(feed(m, 10, Twist::Zero(), {0.0002}, 0.0), ServoOutcome::Left) << "final until the loop restarts";
}

TEST(ConvergenceParams, RefusesBadValues)
{
  ConvergenceParams p;
  EXPECT_NO_THROW(p.validate());
  p.tolerance_linear = 0.0;
  EXPECT_THROW(ConvergenceMonitor{p}, std::invalid_argument);
  p = ConvergenceParams();
  p.tolerance_angular = std::nan("");
  EXPECT_THROW(ConvergenceMonitor{p}, std::invalid_argument);
  p = ConvergenceParams();
  p.window = 1;
  EXPECT_THROW(ConvergenceMonitor{p}, std::invalid_argument);
  p = ConvergenceParams();
  p.window = 65;
  EXPECT_THROW(ConvergenceMonitor{p}, std::invalid_argument);
  p = ConvergenceParams();
  p.settled_linear = -1.0;
  EXPECT_THROW(ConvergenceMonitor{p}, std::invalid_argument);
  p = ConvergenceParams();
  p.min_valid_fraction = 1.5;
  EXPECT_THROW(ConvergenceMonitor{p}, std::invalid_argument);
}

// The loop: converged at the goal; a camera moved 2.5 cm / 4 deg off it afterwards is no longer
// reported converged: with hold (the default) the loop servoes back and converges again, without it
// the outcome is left_goal with a zero twist.
TEST(PositioningLoop, ACameraMovedOffTheGoalIsNoLongerConverged)
{
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  const Pose desired = hbvs_test::desiredPose();
  Renderer r;
  cv::Mat img;
  r.render(s, cam, desired, CV_8UC1, img);
  FeatureParams fp = hbvs_test::disjointFeature("intensity");
  fp.depth = 0.8;
  fp.cell_overlap = hbvs_test::ownFeature(fp.type).cell_overlap;
  ControlParams cp;
  cp.lambda = 10.0;
  cp.mu = 0.01;
  for (bool hold : {true, false})
  {
    ConvergenceParams rule;
    rule.hold = hold;
    PositioningLoop loop(fp, cp, rule, cam);
    loop.setDesired(img);
    GantryCamera camera(desired * poseFromXyzRpy(0.01, -0.005, 0.01, 1 * kDeg, -1 * kDeg, 2 * kDeg));
    auto servo = [&](int frames, ServoOutcome until) {
      for (int k = 0; k < frames; ++k)
      {
        r.render(s, cam, camera.pose(), CV_8UC1, img);
        const LoopStep& st = loop.step(img);
        if (st.outcome == until)
          return true;
        camera.step(st.v, 1.0 / 30.0);
      }
      return false;
    };
    ASSERT_TRUE(servo(400, ServoOutcome::Converged)) << loop.monitor().reason();
    const PoseError at = poseError(desired, camera.pose());
    EXPECT_LE(at.translation, 1e-3);
    EXPECT_LE(at.rotation, 0.1 * kDeg);
    camera = GantryCamera(camera.pose() * poseFromXyzRpy(0.025, 0, 0, 0, 4 * kDeg, 0));
    int frames = 0;
    bool returned = false;
    for (; frames < 20; ++frames)
    {
      r.render(s, cam, camera.pose(), CV_8UC1, img);
      const LoopStep& st = loop.step(img);
      if (st.returning || st.outcome == ServoOutcome::Left)
      {
        returned = true;
        break;
      }
      EXPECT_TRUE(st.v.isZero()) << "the verdict holds the camera until it judges otherwise";
    }
    EXPECT_TRUE(returned) << "moved 2.5 cm / 4 deg, the node must not go on saying converged";
    EXPECT_LE(frames, 12) << "within the window";
    if (hold)
    {
      EXPECT_TRUE(servo(400, ServoOutcome::Converged)) << "hold: back to the goal";
      EXPECT_LE(poseError(desired, camera.pose()).translation, 1e-3);
    }
    else
    {
      r.render(s, cam, camera.pose(), CV_8UC1, img);
      EXPECT_EQ(loop.step(img).outcome, ServoOutcome::Left);
      EXPECT_TRUE(loop.last().v.isZero());
    }
  }
}

// runPositioning and the loop judge alike: a run that ends converged is within the tolerance, and a
// fault (a colour feature on a colourless view) stops the run at once. Converged comes as soon as the
// camera is within the tolerance and slow; the law then goes on until its twist settles
// (LoopStep::polishing), and only then is the command zero: the camera rests closer to the goal than
// where the verdict was given, and the verdict holds all along.
TEST(PositioningLoop, TheInProcessLoopReportsTheVerdict)
{
  const CameraIntrinsics cam = hbvs_test::camera();
  const Pose desired = hbvs_test::desiredPose();
  ControlParams cp;
  cp.lambda = 10.0;
  PositioningParams pp;
  pp.stop_when_settled = true;
  pp.record = true;
  FeatureParams fp = hbvs_test::disjointFeature("hs");
  fp.depth = 0.8;
  const Scene colour = hbvs_test::planeScene();
  const PositioningResult ok =
      runPositioning(colour, cam, fp, cp, desired, desired * poseFromXyzRpy(0.01, 0.005, 0, 0, 0, kDeg), pp);
  ASSERT_EQ(ok.outcome, ServoOutcome::Converged) << ok.reason;
  EXPECT_LE(ok.final_error.translation, 1e-3);
  EXPECT_LE(ok.witness_linear, 1e-3);
  ASSERT_GT(ok.verdict_at, 0);
  std::printf("verdict after %d iterations (%.4f mm %.4f deg), at rest after %d (%.4f mm %.4f deg)\n", ok.verdict_at,
              1e3 * ok.verdict_error.translation, ok.verdict_error.rotation / kDeg, ok.iterations,
              1e3 * ok.final_error.translation, ok.final_error.rotation / kDeg);
  EXPECT_LE(ok.verdict_error.translation, 1e-3);
  EXPECT_LE(ok.verdict_error.rotation, 0.1 * kDeg);
  EXPECT_GT(ok.iterations, ok.verdict_at) << "the law goes on after the verdict";
  for (int k = ok.verdict_at - 1; k < ok.iterations; ++k)
    EXPECT_EQ(ok.outcomes[k], ServoOutcome::Converged) << "frame " << k;
  EXPECT_GT(ok.velocities[ok.verdict_at - 1].norm(), 0.0) << "the law's twist, not zero, at the verdict";
  EXPECT_EQ(ok.velocities.back().norm(), 0.0) << "zero once settled";
  EXPECT_LE(ok.final_error.translation, ok.verdict_error.translation + 1e-5);
  const Scene gray = hbvs_test::planeScene("textures/brick.png");
  const PositioningResult f =
      runPositioning(gray, cam, fp, cp, desired, desired * poseFromXyzRpy(0.01, 0, 0, 0, 0, 0), pp);
  EXPECT_EQ(f.outcome, ServoOutcome::Fault) << f.reason;
  EXPECT_EQ(f.iterations, 1);
}

// The verdict's contract, on a small fixed study (hbvs_study's view: 200x150, 60 deg, a 0.4 m plane
// 10 cm away; starts of its step 4 of 9): the tuning texture and the two sealed ones, both renderers
// (hbvs's own and OpenCV's warpPerspective), full light, 40 % light and a camera noise of 0.5 gray
// levels, every histogram feature the texture suits. No run is called converged more than 1 mm /
// 0.1 deg from the goal, nor at_goal farther than its delta, anywhere; of the runs that end within the
// tolerance, at least 95 % are called converged on the tuning texture, and on the sealed ones at least
// half (this build: 44 of 44 and 16 of 29; every sealed miss is an honest at_goal, or a run still
// jittering, on rocket.jpg, where the witness's resolution, from its residuals, is 2-5x wider than its
// error: a floor for regressions, not the target; docs/results.md "The verdict").
TEST(VerdictContract, NoFalseSuccessAndTheGoalIsCalledSo)
{
  const hbvs_test::StudyView view;
  const CameraIntrinsics& cam = view.cam;
  const Pose& desired = view.desired;
  int within = 0, called = 0, false_successes = 0, runs = 0, tuning_within = 0, tuning_called = 0;
  for (const char* texture : {"chelsea.png", "camera.png", "rocket.jpg"})
  {
    const Scene s = hbvs_test::studyScene(view.depth, texture);
    const bool colour = std::string(texture) != "camera.png";
    for (const char* renderer : {"raster", "warp"})
      for (int condition = 0; condition < 3; ++condition)
        for (const char* type : {"intensity", "hs_synth", "hs", "hog"})
        {
          if (!colour && needsColour(type))
            continue;
          for (int run = 0; run < 2; ++run)
          {
            std::seed_seq seq{17u, static_cast<unsigned>(condition), static_cast<unsigned>(run)};
            std::mt19937 rng(seq);
            std::normal_distribution<double> n(0.0, 4.0 / 9.0);
            const Pose start = desired * poseFromXyzRpy(0.01 * n(rng), 0.01 * n(rng), 0.05 * n(rng), 10 * kDeg * n(rng),
                                                        10 * kDeg * n(rng), 20 * kDeg * n(rng));
            const FeatureParams fp = hbvs_test::studyFeature(type);
            PositioningParams pp = hbvs_test::studyRun();
            pp.renderer = renderer;
            pp.effects.illumination = condition == 1 ? 0.4 : 1.0;
            pp.effects.noise_sigma = condition == 2 ? 0.5 : 0.0;
            pp.seed = 1 + run;
            const PositioningResult r = runPositioning(s, cam, fp, hbvs_test::studyLaw(type), desired, start, pp);
            const bool at = !r.diverged && r.final_error.translation <= 1e-3 && r.final_error.rotation <= 0.1 * kDeg;
            const bool says = r.outcome == ServoOutcome::Converged;
            ++runs;
            const bool tuning = std::string(texture) == "chelsea.png";
            (tuning ? tuning_within : within) += at;
            (tuning ? tuning_called : called) += at && says;
            const bool wrong = (says && !at) ||
                               (r.outcome == ServoOutcome::AtGoal &&
                                (r.final_error.translation > std::max(1e-3, r.delta_linear) ||
                                 r.final_error.rotation > std::max(0.1 * kDeg, r.delta_angular)));
            false_successes += wrong;
            if (at && !says)
              std::printf("[ contract    ] at the goal, called %s: %s %s condition %d %s run %d, %.3f mm %.4f deg (%s)\n",
                          toString(r.outcome), texture, renderer, condition, type, run,
                          1e3 * r.final_error.translation, r.final_error.rotation / kDeg, r.reason.c_str());
            EXPECT_FALSE(wrong) << texture << " " << renderer << " condition " << condition << " " << type << " run "
                                << run << ": " << toString(r.outcome) << " " << 1e3 * r.final_error.translation
                                << " mm " << r.final_error.rotation / kDeg << " deg (" << r.reason << ")";
          }
        }
  }
  std::printf("[ contract    ] %d runs; within the tolerance, called converged: chelsea %d of %d, the sealed textures %d "
              "of %d; %d false successes\n",
              runs, tuning_called, tuning_within, called, within, false_successes);
  EXPECT_EQ(false_successes, 0);
  EXPECT_GE(tuning_called, 0.95 * tuning_within);
  EXPECT_GE(called, 0.5 * within);
  EXPECT_GE(within + tuning_within, runs / 2) << "the contract must see runs at the goal";
}
