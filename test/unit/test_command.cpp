// The command a robot is sent: the limits it accepts (CommandShaper), what a real robot does with
// it in the simulator (VelocityResponse) and how smooth a run's commands were (SmoothnessMeter).
#include "hbvs/control_law.h"
#include "hbvs/config.h"
#include "hbvs/positioning_loop.h"
#include "hbvs/sim/simulation.h"
#include "test_helpers.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

using namespace hbvs;
using hbvs_test::kDeg;

namespace
{
Twist randomTwist(std::mt19937& rng, double scale)
{
  std::uniform_real_distribution<double> u(-scale, scale);
  Twist v;
  for (int i = 0; i < 6; ++i)
    v[i] = u(rng);
  return v;
}
}  // namespace

TEST(CommandShaper, NoLimitsPassesTheCommandThrough)
{
  CommandShaper shaper;
  std::mt19937 rng(1);
  for (int k = 0; k < 20; ++k)
  {
    const Twist v = randomTwist(rng, 1.0);
    EXPECT_EQ(shaper.apply(v, 1.0 / 30.0), v);
  }
}

TEST(CommandShaper, NoChangeExceedsTheAccelerationsWhateverTheTargets)
{
  CommandLimits l;
  l.max_linear_acceleration = 0.5;
  l.max_angular_acceleration = 1.5;
  CommandShaper shaper(l);
  std::mt19937 rng(2);
  const double dt = 1.0 / 30.0;
  Twist previous = Twist::Zero();
  bool limited = false;
  for (int k = 0; k < 200; ++k)
  {
    const Twist target = randomTwist(rng, 0.3);  // saturation to saturation, as far-from-goal steps do
    const Twist v = shaper.apply(target, dt);
    const Twist change = v - previous;
    EXPECT_LE(change.head<3>().norm(), l.max_linear_acceleration * dt * (1 + 1e-12));
    EXPECT_LE(change.tail<3>().norm(), l.max_angular_acceleration * dt * (1 + 1e-12));
    limited = limited || (v - target).norm() > 1e-9;
    previous = v;
  }
  EXPECT_TRUE(limited);  // the targets did ask for more
  // A constant target is reached, and then held exactly.
  const Twist target = (Twist() << 0.05, -0.02, 0.01, 0.1, 0.0, -0.2).finished();
  for (int k = 0; k < 60; ++k)
    shaper.apply(target, dt);
  EXPECT_LT((shaper.last() - target).norm(), 1e-12);
}

TEST(CommandShaper, TheChangeKeepsItsDirection)
{
  CommandLimits l;
  l.max_linear_acceleration = 0.3;
  l.max_angular_acceleration = 0.3;
  CommandShaper shaper(l);
  const Twist target = (Twist() << 0.3, -0.4, 0.0, 0.0, 0.6, 0.8).finished();
  const Twist v = shaper.apply(target, 0.1);  // from rest: 0.03 along each part's direction
  EXPECT_NEAR(v.head<3>().norm(), 0.03, 1e-12);
  EXPECT_NEAR(v.tail<3>().norm(), 0.03, 1e-12);
  EXPECT_NEAR(v[0] / v[1], -0.75, 1e-12);
  EXPECT_NEAR(v[4] / v[5], 0.75, 1e-12);
}

TEST(CommandShaper, TheAccelerationsBoundTheSpeedTheLawMayAskForGivenItsGain)
{
  // gain 5 / s: the law's approach from 0.2 m/s asks for 1 m/s^2; with 0.5 the speed is bounded at 0.1
  CommandLimits l;
  l.max_linear_acceleration = 0.5;
  l.max_angular_acceleration = 1.5;
  CommandShaper shaper(l, 5.0);
  const Twist target = (Twist() << 0.2, 0.0, 0.0, 0.0, 0.0, 0.1).finished();
  Twist v;
  for (int k = 0; k < 100; ++k)
    v = shaper.apply(target, 1.0 / 30.0);
  EXPECT_NEAR(v[0], 0.1, 1e-12);  // 0.5 / 5
  EXPECT_NEAR(v[5], 0.1, 1e-12);  // below 1.5 / 5: as asked
  CommandShaper unbounded(l);  // no gain: no bound
  for (int k = 0; k < 100; ++k)
    v = unbounded.apply(target, 1.0 / 30.0);
  EXPECT_NEAR(v[0], 0.2, 1e-12);
  EXPECT_THROW(CommandShaper(l, -1.0), std::invalid_argument);
}

TEST(CommandShaper, TheRampRisesSmoothlyFromZeroAndStartsOverAfterAReset)
{
  CommandLimits l;
  l.ramp_time = 0.5;
  CommandShaper shaper(l);
  const Twist target = Twist::Constant(0.1);
  const double dt = 0.05;
  double before = 0.0, step_before = 0.0;
  for (int k = 1; k <= 10; ++k)
  {
    const double x = shaper.apply(target, dt)[0];
    const double s = k * dt / l.ramp_time;
    EXPECT_NEAR(x, 0.1 * s * s * (3 - 2 * s), 1e-12);
    EXPECT_GT(x, before);
    if (k <= 5)
    {
      EXPECT_GT(x - before, step_before);  // the rate itself starts from zero: no jump
    }
    step_before = x - before;
    before = x;
  }
  EXPECT_DOUBLE_EQ(shaper.apply(target, dt)[0], 0.1);  // after the ramp: the command itself
  shaper.reset();
  EXPECT_EQ(shaper.last(), Twist::Zero());
  EXPECT_LT(shaper.apply(target, dt)[0], 0.01);  // ramping in again
}

TEST(CommandShaper, BadTimesAndTargetsAllowNoJump)
{
  CommandLimits l;
  l.max_linear_acceleration = 1.0;
  l.max_angular_acceleration = 1.0;
  CommandShaper shaper(l);
  const Twist target = Twist::Constant(1.0);
  EXPECT_EQ(shaper.apply(target, -1.0), Twist::Zero());  // a stamp going back: no change
  EXPECT_EQ(shaper.apply(target, std::numeric_limits<double>::quiet_NaN()), Twist::Zero());
  // a gap of 10 s in the images allows kMaxShaperStep's change, not 10 s of it
  EXPECT_NEAR(shaper.apply(target, 10.0).head<3>().norm(), kMaxShaperStep, 1e-12);
  Twist nan = target;
  nan[2] = std::numeric_limits<double>::quiet_NaN();
  const Twist v = shaper.apply(nan, 0.1);  // a non-finite target is a zero one
  EXPECT_TRUE(v.allFinite());
  EXPECT_LT(v.head<3>().norm(), kMaxShaperStep);
}

TEST(CommandShaper, RefusesBadLimitsNamingThem)
{
  CommandLimits l;
  l.max_angular_acceleration = -1.0;
  try
  {
    CommandShaper s(l);
    FAIL() << "a negative acceleration was accepted";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("max_angular_acceleration"), std::string::npos) << e.what();
  }
  l = CommandLimits();
  l.ramp_time = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(CommandShaper{l}, std::invalid_argument);
}

TEST(VelocityResponse, LatencyDelaysTheCommandByWholeFrames)
{
  VelocityResponse r(2, 0.0);
  const double dt = 1.0 / 30.0;
  std::vector<Twist> sent;
  for (int k = 0; k < 8; ++k)
  {
    sent.push_back(Twist::Constant(k + 1.0));
    const Twist v = r.step(sent.back(), dt);
    if (k < 2)
    {
      EXPECT_EQ(v, Twist::Zero());  // nothing has arrived yet
    }
    else
    {
      EXPECT_EQ(v, sent[k - 2]);
    }
  }
  r.reset();
  EXPECT_EQ(r.step(Twist::Constant(5.0), dt), Twist::Zero());
  EXPECT_EQ(VelocityResponse(0, 0.0).step(Twist::Constant(3.0), dt), Twist::Constant(3.0));
}

TEST(VelocityResponse, TheVelocityFollowsAsAFirstOrderLag)
{
  const double tau = 0.1, dt = 0.01;
  VelocityResponse r(0, tau);
  Twist v = Twist::Zero();
  for (int k = 1; k <= 10; ++k)  // one time constant
    v = r.step(Twist::Constant(1.0), dt);
  EXPECT_NEAR(v[0], 1.0 - std::exp(-1.0), 1e-12);
  for (int k = 0; k < 200; ++k)
    v = r.step(Twist::Constant(1.0), dt);
  EXPECT_NEAR(v[3], 1.0, 1e-6);
  EXPECT_THROW(VelocityResponse(-1, 0.0), std::invalid_argument);
  EXPECT_THROW(VelocityResponse(0, -0.1), std::invalid_argument);
  EXPECT_THROW(r.step(Twist::Zero(), 0.0), std::invalid_argument);
}

TEST(SmoothnessMeter, CountsReversalsBetweenExcursionsBeyondTheThreshold)
{
  SmoothnessMeter m(0.01, 0.03);
  Twist v = Twist::Zero();
  // wz: +0.3, small dithering inside the threshold (not reversals), -0.3, +0.3: 2 reversals
  for (double wz : {0.3, 0.02, -0.02, 0.02, -0.3, 0.3})
  {
    v[5] = wz;
    m.add(v);
  }
  EXPECT_EQ(m.reversals[5], 2);
  EXPECT_EQ(m.maxReversals(), 2);
  EXPECT_DOUBLE_EQ(m.max_change[5], 0.6);
  EXPECT_DOUBLE_EQ(m.maxChangeAngular(), 0.6);
  EXPECT_EQ(m.maxChangeLinear(), 0.0);
  SmoothnessMeter first = SmoothnessMeter::forSaturation(0.1, 0.3);
  first.add(Twist::Constant(0.05));  // from rest: the first command's jump counts
  EXPECT_DOUBLE_EQ(first.maxChangeLinear(), 0.05);
}

// The demo's scene and law from the paper's start, with a robot that applies each command two
// frames late and follows it with a 0.1 s lag, and the command limits: hs still reaches the goal,
// and no command changes faster than the limits allow.
TEST(CommandClosedLoop, ALateLaggingRobotWithLimitedCommandsStillReachesTheGoal)
{
  const Scene s = loadScene(HBVS_SOURCE_DIR "/config/scenes/gantry.yaml", hbvs_test::dataDir());
  const CameraIntrinsics cam = CameraIntrinsics::fromFov(640, 480, 60.0);
  const Pose desired = hbvs_test::desiredPose(0.8);
  const Pose start = desired * poseFromXyzRpy(0.144, -0.177, 0.013, -28 * kDeg, -18 * kDeg, -2.4 * kDeg);
  FeatureParams fp = hbvs_test::disjointFeature("hs");
  fp.depth = 0.8;
  fp.blur_sigma = 6.0;
  fp.cell_overlap = hbvs_test::ownFeature(fp.type).cell_overlap;
  const ControlParams cp = hbvs_test::servoYamlLaw(fp.type);
  PositioningParams pp;
  pp.max_iterations = 400;
  pp.stop_when_settled = true;
  pp.limits.max_linear_acceleration = 0.5;
  pp.limits.max_angular_acceleration = 1.5;
  pp.limits.ramp_time = 0.5;
  pp.latency_frames = 2;
  pp.velocity_time_constant = 0.1;
  pp.record = true;
  const PositioningResult r = runPositioning(s, cam, Feature::create(fp, cam)->params(), cp, desired, start, pp);
  std::printf("[ hs ] latency 2, tau 0.1 s, limits 0.5 / 1.5, ramp 0.5 s: %s after %d iterations, %.4f mm %.5f deg, "
              "reversals %d, largest change %.4f m/s %.4f rad/s\n",
              toString(r.outcome), r.iterations, 1e3 * r.final_error.translation, r.final_error.rotation / kDeg,
              r.smoothness.maxReversals(), r.smoothness.maxChangeLinear(), r.smoothness.maxChangeAngular());
  EXPECT_EQ(r.outcome, ServoOutcome::Converged) << r.reason;
  EXPECT_LE(r.final_error.translation, 0.2e-3);
  EXPECT_LE(r.final_error.rotation, 0.02 * kDeg);
  // every command, except the immediate zero of the verdict, within the limits
  const double dt = pp.dt;
  for (size_t k = 1; k + 1 < r.velocities.size(); ++k)
  {
    const Twist change = r.velocities[k] - r.velocities[k - 1];
    ASSERT_LE(change.head<3>().norm(), 0.5 * dt * (1 + 1e-9)) << "frame " << k;
    ASSERT_LE(change.tail<3>().norm(), 1.5 * dt * (1 + 1e-9)) << "frame " << k;
  }
  ASSERT_GT(r.velocities.size(), 2u);
  EXPECT_LE(r.velocities[0].head<3>().norm(), 0.5 * dt * (1 + 1e-9));  // from rest
  EXPECT_LE(r.velocities[0].tail<3>().norm(), 1.5 * dt * (1 + 1e-9));
}

// The positioning demo in process (the paper's start, 640x480, the node's law: config/servo.yaml and
// config/tuning/, an exact robot): intensity and hs converge within 300 iterations to 0.2 mm / 0.02 deg,
// and no component of the command reverses more than 4 times (between excursions beyond 10 % of the
// saturation). The law that scales its long steps into the saturation from a single frame's model
// (saturation_damping false, model_memory 0) reverses intensity's wz 28 times and hs's 8 there
// (docs/ablations/command-smoothness.md).
TEST(CommandClosedLoop, FarFromTheGoalTheCommandKeepsItsDirection)
{
  const Scene s = loadScene(HBVS_SOURCE_DIR "/config/scenes/gantry.yaml", hbvs_test::dataDir());
  const CameraIntrinsics cam = CameraIntrinsics::fromFov(640, 480, 60.0);
  const Pose desired = hbvs_test::desiredPose(0.8);
  const Pose start = desired * poseFromXyzRpy(0.144, -0.177, 0.013, -28 * kDeg, -18 * kDeg, -2.4 * kDeg);
  for (const char* type : {"intensity", "hs"})
  {
    int reversals[2] = {0, 0};
    for (int law = 0; law < 2; ++law)
    {
      ServoSettings set = defaultSettings(hbvs_test::configDir(), type);
      set.feature.depth = 0.8;
      set.feature.blur_sigma = 6.0;
      ASSERT_TRUE(set.control.saturation_damping) << "config/tuning/law.yaml";
      ASSERT_GT(set.control.model_memory, 0.0);
      if (law == 1)
      {
        set.control.saturation_damping = false;
        set.control.model_memory = 0.0;
      }
      PositioningParams pp;
      pp.max_iterations = 400;
      pp.stop_when_settled = true;
      pp.convergence = set.convergence;
      const PositioningResult r = runPositioning(s, cam, set.feature, set.control, desired, start, pp);
      reversals[law] = r.smoothness.maxReversals();
      std::printf("[ %s ] %s: %s after %d iterations, %.4f mm %.5f deg, most reversals of a component %d\n", type,
                  law == 0 ? "the node's law" : "scaled, one frame's model", toString(r.outcome), r.iterations,
                  1e3 * r.final_error.translation, r.final_error.rotation / kDeg, reversals[law]);
      if (law == 1)
        continue;
      EXPECT_EQ(r.outcome, ServoOutcome::Converged) << type << ": " << r.reason;
      EXPECT_LE(r.iterations, 300) << type;
      EXPECT_LE(r.final_error.translation, 0.2e-3) << type;
      EXPECT_LE(r.final_error.rotation, 0.02 * kDeg) << type;
      EXPECT_LE(reversals[0], 4) << type;
    }
    EXPECT_LT(reversals[0], reversals[1]) << type << ": the mechanism is what keeps the direction";
  }
}
