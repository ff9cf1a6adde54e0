#include "hbvs/control_law.h"
#include "hbvs/positioning_loop.h"
#include "hbvs/feature.h"
#include "test_helpers.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <random>
#include <stdexcept>

using namespace hbvs;

namespace
{
void randomSystem(Matrix6& H, Vector6& g, unsigned seed)
{
  std::srand(seed);
  const Eigen::MatrixXd L = Eigen::MatrixXd::Random(36, 6);
  const Eigen::VectorXd e = Eigen::VectorXd::Random(36);
  H = L.transpose() * L;
  g = L.transpose() * e;
}
}  // namespace

TEST(ControlLaw, SolvesTheLevenbergMarquardtStep)
{
  Matrix6 H;
  Vector6 g;
  randomSystem(H, g, 1);
  ControlParams p;
  p.lambda = 0.7;
  p.mu = 0.01;
  bool ok = false;
  const Twist v = computeVelocity(H, g, p, &ok);
  ASSERT_TRUE(ok);
  // eq. (15): (H + mu diag H) v = -lambda g
  const Matrix6 A = H + p.mu * Matrix6(H.diagonal().asDiagonal());
  EXPECT_LT((A * v + p.lambda * g).norm(), 1e-10 * g.norm());
}

TEST(ControlLaw, ZeroErrorGivesZeroVelocity)
{
  Matrix6 H;
  Vector6 g;
  randomSystem(H, g, 2);
  bool ok = false;
  const Twist v = computeVelocity(H, Vector6::Zero(), ControlParams(), &ok);
  EXPECT_TRUE(ok);
  EXPECT_EQ(v.squaredNorm(), 0.0);
  // Degenerate: nothing seen at all.
  EXPECT_EQ(computeVelocity(Matrix6::Zero(), Vector6::Zero(), ControlParams()).squaredNorm(), 0.0);
}

TEST(ControlLaw, MaskLeavesOtherDofExactlyZeroAndSolvesReducedSystem)
{
  Matrix6 H;
  Vector6 g;
  randomSystem(H, g, 3);
  ControlParams p;
  p.dof_mask = {false, false, false, false, true, false};  // Pioneer: rotation about the camera's y
  const Twist v = computeVelocity(H, g, p);
  for (int i = 0; i < 6; ++i)
  {
    if (i != 4)
    {
      EXPECT_EQ(v[i], 0.0);
    }
  }
  EXPECT_NEAR(v[4], -p.lambda * g[4] / (H(4, 4) * (1 + p.mu)), 1e-12);
  p.dof_mask = {true, true, false, false, false, true};
  const Twist w = computeVelocity(H, g, p);
  EXPECT_EQ(w[2], 0.0);
  EXPECT_EQ(w[3], 0.0);
  EXPECT_EQ(w[4], 0.0);
  EXPECT_NE(w[0], 0.0);
}

TEST(ControlLaw, SaturationKeepsDirection)
{
  Matrix6 H;
  Vector6 g;
  randomSystem(H, g, 4);
  ControlParams p;
  const Twist free = computeVelocity(H, g, p);
  p.max_linear = 0.25 * free.head<3>().norm();
  p.max_angular = 0.5 * free.tail<3>().norm();
  const Twist v = computeVelocity(H, g, p);
  EXPECT_NEAR(v.head<3>().norm(), p.max_linear, 1e-12);
  EXPECT_NEAR(v.tail<3>().norm(), p.max_angular, 1e-12);
  EXPECT_NEAR(v.head<3>().normalized().dot(free.head<3>().normalized()), 1.0, 1e-12);
}

// ControlParams::saturation_damping: a step whose command exceeds the limits is fitted into them by
// damping, not scaled. The command is within both limits with one of them reached, and the step is the
// trust region's in the limits' metric S: no step of the same S-length decreases the law's linear model
// q(d) = g.d + d.Hd.d / 2 (Hd = H + mu diag H, d = v / lambda) more -- neither the scaled command's
// direction nor any other. trust_angular still bounds the fitted step's turn. Within the limits the step
// is the law's own.
TEST(ControlLaw, SaturationDampingFitsTheStepTheModelPrefersWithinTheLimits)
{
  std::mt19937 rng(7);
  std::normal_distribution<double> n01;
  for (unsigned seed = 11; seed < 16; ++seed)
  {
    Matrix6 H;
    Vector6 g;
    randomSystem(H, g, seed);
    ControlParams p;
    p.lambda = 5.0;
    p.mu = 0.1;
    const Twist free = computeVelocity(H, g, p);
    p.max_linear = 0.05 * free.head<3>().norm();
    p.max_angular = 0.08 * free.tail<3>().norm();
    const Twist scaled = computeVelocity(H, g, p);
    p.saturation_damping = true;
    double excess = 0.0;
    const Twist fitted = computeVelocity(H, g, p, nullptr, &excess);
    EXPECT_GT(excess, 10.0) << seed;
    const double rl = fitted.head<3>().norm() / p.max_linear, ra = fitted.tail<3>().norm() / p.max_angular;
    EXPECT_LE(std::max(rl, ra), 1.0 + 1e-9) << seed;
    EXPECT_GE(std::max(rl, ra), 1.0 - 1e-5) << seed << ": a limit is reached";
    Matrix6 Hd = H;
    Hd.diagonal() *= 1.0 + p.mu;
    Vector6 S;
    S << Vector6::Constant(1.0).head<3>() / (p.max_linear * p.max_linear),
        Vector6::Constant(1.0).tail<3>() / (p.max_angular * p.max_angular);
    auto q = [&](const Twist& v) {
      const Vector6 d = v / p.lambda;
      return g.dot(d) + 0.5 * d.dot(Hd * d);
    };
    auto length = [&](const Twist& v) { return std::sqrt(v.dot(S.cwiseProduct(v))); };
    const double r = length(fitted);
    EXPECT_LT(q(fitted), q(scaled * (r / length(scaled))) - 1e-12 * std::abs(q(fitted))) << seed;
    for (int k = 0; k < 200; ++k)
    {
      Twist other;
      for (int i = 0; i < 6; ++i)
        other[i] = n01(rng);
      ASSERT_LE(q(fitted), q(other * (r / length(other))) + 1e-9 * std::abs(q(fitted))) << seed << ", " << k;
    }
    // a trust region on the turn tighter than the limits still holds after the fit
    ControlParams tight = p;
    tight.trust_angular = 0.5 * fitted.tail<3>().norm() / p.lambda;
    EXPECT_NEAR(computeVelocity(H, g, tight).tail<3>().norm() / p.lambda, tight.trust_angular, 1e-12) << seed;
    // within the limits: the law's own step; the paper's law scales
    p.max_linear = 2.0 * free.head<3>().norm();
    p.max_angular = 2.0 * free.tail<3>().norm();
    EXPECT_EQ(computeVelocity(H, g, p, nullptr, &excess), free);
    EXPECT_EQ(excess, 1.0);
    FeatureParams fp;
    ControlParams paper = p;
    paper.model_memory = 0.75;
    usePaperLaw(fp, paper);
    EXPECT_FALSE(paper.saturation_damping);
    EXPECT_EQ(paper.model_memory, 0.0);
  }
  ControlParams bad;
  bad.model_memory = 1.0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

// ControlParams::trust_angular: a step that turns more than the trust region is scaled as a whole
// (its translation with it, the same factor), so the twist keeps its direction; a step within it is
// untouched, and the saturation still applies after it.
TEST(ControlLaw, TrustRegionScalesTheWholeStep)
{
  Matrix6 H;
  Vector6 g;
  randomSystem(H, g, 5);
  ControlParams p;
  p.lambda = 2.0;
  const Twist free = computeVelocity(H, g, p);
  const double turn = free.tail<3>().norm() / p.lambda;  // the step's rotation, before the gain
  ASSERT_GT(turn, 0.0);
  p.trust_angular = 0.4 * turn;
  const Twist v = computeVelocity(H, g, p);
  EXPECT_NEAR(v.tail<3>().norm() / p.lambda, p.trust_angular, 1e-12);
  EXPECT_LT((v - 0.4 * free).norm(), 1e-12 * free.norm()) << "both parts scaled by the same factor";
  p.trust_angular = 1.01 * turn;
  EXPECT_EQ(computeVelocity(H, g, p), free) << "a step within the trust region is the law's own";
  p.trust_angular = 0.4 * turn;
  p.max_linear = 0.1 * v.head<3>().norm();
  EXPECT_NEAR(computeVelocity(H, g, p).head<3>().norm(), p.max_linear, 1e-12);
  FeatureParams fp;
  fp.hs_achromatic = true;
  ControlParams paper = p;
  usePaperLaw(fp, paper);
  EXPECT_EQ(paper.trust_angular, 0.0) << "the paper's literal law has no trust region";
  EXPECT_FALSE(fp.hs_achromatic) << "nor hs's rest bin: eq. (18) normalises over the saturated pixels";
  // Each feature's trust region is its own file's (config/features/<feature>.yaml): 30 deg for hs.
  EXPECT_NEAR(defaultSettings(hbvs_test::configDir(), "hs").control.trust_angular, 30.0 * M_PI / 180.0, 1e-15);
  for (const char* t : {"intensity", "hs_synth", "hog", "photometric"})
    EXPECT_EQ(defaultSettings(hbvs_test::configDir(), t).control.trust_angular, 0.0) << t;
  for (double bad : {-0.1, -1.0, -2.0, 4.0, std::nan("")})
  {
    ControlParams q;
    q.trust_angular = bad;
    EXPECT_THROW(q.validate(), std::invalid_argument) << bad;
  }
}

TEST(ControlLaw, NeverReturnsNaN)
{
  Matrix6 H = Matrix6::Identity();
  Vector6 g = Vector6::Ones();
  g[2] = std::numeric_limits<double>::quiet_NaN();
  bool ok = true;
  EXPECT_TRUE(computeVelocity(H, g, ControlParams(), &ok).allFinite());
  EXPECT_FALSE(ok);
  // A servoed DoF the feature cannot see (zero column): refused, zero twist.
  H(3, 3) = 0.0;
  g = Vector6::Ones();
  EXPECT_EQ(computeVelocity(H, g, ControlParams(), &ok).squaredNorm(), 0.0);
  EXPECT_FALSE(ok);
}

TEST(ControlLaw, InvalidParametersThrow)
{
  ControlParams p;
  p.lambda = 0;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = ControlParams();
  p.mu = -1;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = ControlParams();
  p.dof_mask = {false, false, false, false, false, false};
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = ControlParams();
  p.max_linear = std::nan("");
  EXPECT_THROW(p.validate(), std::invalid_argument);
}

TEST(Damping, FixedFarAdaptiveNear)
{
  DampingParams p;
  p.adaptive = true;
  p.engage = 0.01;
  AdaptiveDamping d(p);
  d.reset(0.1);
  // Far from the goal (residual above 1 % of the first one) mu stays mu0, even when it falls.
  EXPECT_DOUBLE_EQ(d.update(100.0), 0.1);
  EXPECT_DOUBLE_EQ(d.update(50.0), 0.1);
  EXPECT_DOUBLE_EQ(d.update(60.0), 0.1);
  // Near: every frame whose residual fell lowers it by mu_decrease, down to mu_min.
  EXPECT_DOUBLE_EQ(d.update(0.5), 0.1 * p.decrease);
  EXPECT_DOUBLE_EQ(d.update(0.4), 0.1 * p.decrease * p.decrease);
  for (int k = 0; k < 100; ++k)
    d.update(0.3 * std::pow(0.9, k));
  EXPECT_DOUBLE_EQ(d.mu(), p.mu_min);
  // A rise multiplies by mu_increase, never above mu0 once engaged.
  EXPECT_DOUBLE_EQ(d.update(1.0), p.mu_min * p.increase);
  for (int k = 0; k < 20; ++k)
    d.update(1.0 + k);
  EXPECT_DOUBLE_EQ(d.mu(), 0.1);
  // Not adaptive: always mu0.
  AdaptiveDamping fixed{DampingParams()};
  fixed.reset(0.2);
  EXPECT_DOUBLE_EQ(fixed.update(1.0), 0.2);
  EXPECT_DOUBLE_EQ(fixed.update(0.1), 0.2);
  // Bad parameters name themselves.
  p.decrease = 0.0;
  EXPECT_THROW(AdaptiveDamping{p}, std::invalid_argument);
}

TEST(Damping, RiseLetsMuClimbAboveMu0NearTheGoalOnly)
{
  DampingParams p;
  p.adaptive = true;
  p.engage = 0.01;
  p.mu_max = 1.0;
  p.rise = true;
  AdaptiveDamping d(p);
  d.reset(1e-3);
  // Far from the goal mu stays mu0 whatever the residual does, rise or not.
  EXPECT_DOUBLE_EQ(d.update(100.0), 1e-3);
  EXPECT_DOUBLE_EQ(d.update(120.0), 1e-3);
  // Near it (below 1 % of the first residual) a frame whose residual rose multiplies mu by
  // mu_increase past mu0, up to mu_max; one that fell divides it again.
  d.update(0.5);
  const double near = d.mu();
  EXPECT_DOUBLE_EQ(near, 1e-3 * p.decrease);
  EXPECT_DOUBLE_EQ(d.update(0.6), near * p.increase);
  for (int k = 0; k < 20; ++k)
    d.update(0.6 + 0.01 * (k + 1));  // a cost that keeps rising near the goal (< 1 % of the first)
  EXPECT_DOUBLE_EQ(d.mu(), p.mu_max);
  EXPECT_DOUBLE_EQ(d.update(0.5), p.mu_max * p.decrease);
  // Back far from the goal: mu0 again.
  EXPECT_DOUBLE_EQ(d.update(50.0), 1e-3);
  // Without rise the same frames never take mu above mu0.
  p.rise = false;
  AdaptiveDamping capped(p);
  capped.reset(1e-3);
  capped.update(100.0);
  capped.update(0.5);
  for (int k = 0; k < 20; ++k)
    capped.update(0.6 + 0.01 * k);
  EXPECT_DOUBLE_EQ(capped.mu(), 1e-3);
}
