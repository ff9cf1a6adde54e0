#include "hbvs/control_law.h"
#include "hbvs/check.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace hbvs
{
void ControlParams::validate() const
{
  requireAbove("gain", lambda, 0.0, 1e6, "1/s");
  requireRange("mu", mu, 0.0, 1e6);
  requireRange("max_linear", max_linear, 0.0, 1e3, "m/s (0: no limit)");
  requireRange("max_angular", max_angular, 0.0, 1e3, "rad/s (0: no limit)");
  requireRange("trust_angular", trust_angular, 0.0, M_PI, "rad (0: no trust region)");
  if (!(model_memory >= 0.0 && model_memory < 1.0))
    throw std::invalid_argument("model_memory is " + std::to_string(model_memory) +
                                ", must be in [0, 1) (0: this frame's model alone)");
  requireRange("near_switch", near_switch, 0.0, 1.0, "(0: the paper's law throughout)");
  requireRange("near_release", near_release, 1.0, 1e6, "(1: no hysteresis)");
  requireRange("near_linear", near_linear, 0.0, 10.0, "m (0: near_switch alone)");
  requireRange("near_angular", near_angular, 0.0, 10.0, "rad (0: near_switch alone)");
  requireRange("near_step_switch", near_step_switch, 0.0, 1.0, "(0: off)");
  damping.validate();
  bool any = false;
  for (bool b : dof_mask)
    any = any || b;
  if (!any)
    throw std::invalid_argument("dof_mask selects no DoF: enable at least one of vx vy vz wx wy wz");
}

Twist saturate(const Twist& v, double max_linear, double max_angular)
{
  Twist out = v;
  const double nl = out.head<3>().norm(), na = out.tail<3>().norm();
  if (max_linear > 0.0 && nl > max_linear)
    out.head<3>() *= max_linear / nl;
  if (max_angular > 0.0 && na > max_angular)
    out.tail<3>() *= max_angular / na;
  return out;
}

void DampingParams::validate() const
{
  requireAbove("damping_engage", engage, 0.0, 1.0);
  requireRange("mu_min", mu_min, 0.0, 1e6);
  requireRange("mu_max", mu_max, mu_min, 1e6);
  requireAbove("mu_decrease", decrease, 0.0, 1.0);
  requireRange("mu_increase", increase, 1.0, 1e3);
}

AdaptiveDamping::AdaptiveDamping(const DampingParams& params) : params_(params)
{
  params_.validate();
}

void AdaptiveDamping::reset(double mu0)
{
  mu0_ = mu_ = mu0;
  previous_ = first_ = -1.0;
}

double AdaptiveDamping::update(double residual)
{
  if (!params_.adaptive)
    return mu_ = mu0_;
  if (first_ < 0.0)
    first_ = residual;
  const bool engaged = params_.engage >= 1.0 || residual < params_.engage * first_;
  const double top = params_.engage >= 1.0 || params_.rise ? params_.mu_max : std::min(params_.mu_max, mu0_);
  if (!engaged && params_.engage < 1.0 && mu_ >= mu0_)
    mu_ = mu0_;  // far from the goal: the fixed law
  else if (previous_ >= 0.0 && std::isfinite(residual))
  {
    if (residual < previous_)
      mu_ = std::max(params_.mu_min, mu_ * params_.decrease);
    else if (residual > previous_)
      mu_ = std::min(top, std::max(mu_, params_.mu_min) * params_.increase);
  }
  previous_ = residual;
  return mu_;
}

namespace
{
// Fixed-capacity matrices: no heap allocation in the control loop.
using MatR = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;
using VecR = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;

/// H and g on the DoF of `mask`, their indices in idx[0..n); false when not finite.
bool reduced(const Matrix6& H, const Vector6& g, const DofMask& mask, MatR& Hr, VecR& gr, int idx[6], int& n)
{
  n = 0;
  for (int i = 0; i < 6; ++i)
    if (mask[i])
      idx[n++] = i;
  Hr.resize(n, n);
  gr.resize(n);
  for (int i = 0; i < n; ++i)
  {
    gr[i] = g[idx[i]];
    for (int j = 0; j < n; ++j)
      Hr(i, j) = H(idx[i], idx[j]);
  }
  return Hr.allFinite() && gr.allFinite();
}

/// The larger of the command -lambda x's linear and angular norms over their limits (0 without limits).
double commandExcess(const VecR& x, const int idx[6], int n, const ControlParams& p)
{
  double part[2] = {0.0, 0.0};
  for (int i = 0; i < n; ++i)
    part[idx[i] < 3 ? 0 : 1] += x[i] * x[i];
  const double limit[2] = {p.max_linear, p.max_angular};
  double e = 0.0;
  for (int k = 0; k < 2; ++k)
    if (limit[k] > 0.0)
      e = std::max(e, p.lambda * std::sqrt(part[k]) / limit[k]);
  return e;
}

/// ControlParams::saturation_damping: the step of (Hd + nu S) x = g, Hd the damped system, S the limits'
/// metric (1 / limit^2 on each limited DoF, 0 on the others, scaled to Hd's mean diagonal), for the least
/// nu whose command is within the limits (found to a factor 1 + 1e-6 by bisection on log nu: the
/// command's S-norm falls as nu grows), into `x`.
void fitByDamping(const MatR& Hd, const VecR& g, const int idx[6], int n, const ControlParams& p, VecR& x)
{
  VecR s(n);
  double ssum = 0.0, hsum = 0.0;
  for (int i = 0; i < n; ++i)
  {
    const double limit = idx[i] < 3 ? p.max_linear : p.max_angular;
    s[i] = limit > 0.0 ? 1.0 / (limit * limit) : 0.0;
    ssum += s[i];
    hsum += Hd(i, i);
  }
  s *= hsum / ssum;  // ssum > 0: some limit is set
  MatR A;
  VecR y;
  auto within = [&](double nu) {
    A = Hd;
    for (int i = 0; i < n; ++i)
      A(i, i) += nu * s[i];
    y = Eigen::LDLT<MatR>(A).solve(g);
    return y.allFinite() && commandExcess(y, idx, n, p) <= 1.0;
  };
  double hi = 1e-6;
  while (!within(hi))
  {
    if (hi > 1e12)
    {
      x.setZero();  // nothing fits: no information along the limited DoF (not reached with H > 0)
      return;
    }
    hi *= 4.0;
  }
  VecR best = y;
  double lo = hi / 4.0;
  while (hi / lo > 1.0 + 1e-6)
  {
    const double mid = std::sqrt(lo * hi);
    if (within(mid))
    {
      hi = mid;
      best = y;
    }
    else
      lo = mid;
  }
  x = best;
}
}  // namespace

Twist computeVelocity(const Matrix6& H, const Vector6& g, const ControlParams& params, bool* solved, double* excess)
{
  params.validate();
  Twist v = Twist::Zero();
  if (solved)
    *solved = false;
  if (excess)
    *excess = 1.0;
  if (!H.allFinite() || !g.allFinite())
    return v;
  MatR Hr;
  VecR gr;
  int idx[6], n = 0;
  reduced(H, g, params.dof_mask, Hr, gr, idx, n);
  if (gr.squaredNorm() == 0.0)
  {
    if (solved)
      *solved = true;
    return v;
  }
  // eq. (15): (H + mu diag(H)) dv = -lambda L^T e
  const double scale = Hr.diagonal().maxCoeff();
  if (!(scale > 0.0))
    return v;
  for (int i = 0; i < n; ++i)
  {
    if (!(Hr(i, i) > 1e-12 * scale))
      return v;  // a servoed DoF the feature cannot see
    Hr(i, i) *= 1.0 + params.mu;
  }
  Eigen::LDLT<MatR> ldlt(Hr);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive())
    return v;
  VecR x = ldlt.solve(gr);
  if (!x.allFinite())
    return v;
  const double over = commandExcess(x, idx, n, params);
  if (excess)
    *excess = std::max(1.0, over);
  if (params.saturation_damping && over > 1.0)
    fitByDamping(Hr, gr, idx, n, params, x);
  if (params.trust_angular > 0.0)
  {
    // the trust region: the whole step scaled, so that its translation still compensates its turn
    double turn = 0.0;
    for (int i = 0; i < n; ++i)
      turn += idx[i] >= 3 ? x[i] * x[i] : 0.0;
    turn = std::sqrt(turn);
    if (turn > params.trust_angular)
      x *= params.trust_angular / turn;
  }
  for (int i = 0; i < n; ++i)
    v[idx[i]] = -params.lambda * x[i];
  if (solved)
    *solved = true;
  return saturate(v, params.max_linear, params.max_angular);  // fitted: a rounding's worth at most
}
void CommandLimits::validate() const
{
  requireRange("max_linear_acceleration", max_linear_acceleration, 0.0, 1e3, "m/s^2 (0: no limit)");
  requireRange("max_angular_acceleration", max_angular_acceleration, 0.0, 1e3, "rad/s^2 (0: no limit)");
  requireRange("ramp_time", ramp_time, 0.0, 60.0, "s (0: no ramp)");
}

CommandShaper::CommandShaper(const CommandLimits& limits, double gain) : limits_(limits)
{
  limits_.validate();
  setGain(gain);
}

void CommandShaper::setGain(double gain)
{
  requireRange("gain", gain, 0.0, 1e6, "1/s (0: no speed bound from the accelerations)");
  gain_ = gain;
}

void CommandShaper::reset()
{
  last_.setZero();
  t_ = 0.0;
}

Twist CommandShaper::apply(const Twist& target, double dt)
{
  dt = dt > 0.0 ? std::min(dt, kMaxShaperStep) : 0.0;  // NaN and negative: 0
  Twist v = target.allFinite() ? target : Twist::Zero();
  t_ += dt;
  if (limits_.ramp_time > 0.0 && t_ < limits_.ramp_time)
  {
    const double s = t_ / limits_.ramp_time;
    v *= s * s * (3.0 - 2.0 * s);  // smoothstep: no jump in the command nor in its rate at either end
  }
  const double rate[2] = {limits_.max_linear_acceleration, limits_.max_angular_acceleration};
  // The law v = -gain e asks for an acceleration gain |v|: above rate / gain its own approach would
  // outrun the limits, and a rate-limited loop lags by |change| / rate, which the law cannot see.
  if (gain_ > 0.0)
    v = saturate(v, rate[0] / gain_, rate[1] / gain_);  // a rate of 0 gives 0: no limit
  for (int part = 0; part < 2; ++part)
  {
    const Eigen::Vector3d change = v.segment<3>(3 * part) - last_.segment<3>(3 * part);
    const double n = change.norm(), limit = rate[part] * dt;
    if (rate[part] > 0.0 && n > limit)
      v.segment<3>(3 * part) = last_.segment<3>(3 * part) + (limit / n) * change;  // n > limit >= 0
  }
  last_ = v;
  return last_;
}

Vector6 gaussNewtonStep(const Matrix6& H, const Vector6& g, const DofMask& mask)
{
  const Vector6 inf = Vector6::Constant(std::numeric_limits<double>::infinity());
  MatR Hr;
  VecR gr;
  int idx[6], n = 0;
  if (!reduced(H, g, mask, Hr, gr, idx, n))
    return inf;
  Vector6 step = Vector6::Zero();
  if (gr.squaredNorm() == 0.0)
    return step;
  Eigen::LDLT<MatR> ldlt(Hr);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive())
    return inf;
  const VecR x = ldlt.solve(gr);
  for (int i = 0; i < n; ++i)
    step[idx[i]] = -x[i];
  return step.allFinite() ? step : inf;
}
}  // namespace hbvs
