#include "hbvs/control_law.h"
#include "hbvs/check.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <cmath>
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

Twist computeVelocity(const Matrix6& H, const Vector6& g, const ControlParams& params, bool* solved)
{
  params.validate();
  Twist v = Twist::Zero();
  if (solved)
    *solved = false;
  if (!H.allFinite() || !g.allFinite())
    return v;
  int idx[6], n = 0;
  for (int i = 0; i < 6; ++i)
    if (params.dof_mask[i])
      idx[n++] = i;
  // Fixed-capacity matrices: no heap allocation in the control loop.
  using MatR = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;
  using VecR = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;
  MatR Hr(n, n);
  VecR gr(n);
  for (int i = 0; i < n; ++i)
  {
    gr[i] = g[idx[i]];
    for (int j = 0; j < n; ++j)
      Hr(i, j) = H(idx[i], idx[j]);
  }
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
  const VecR x = ldlt.solve(gr);
  if (!x.allFinite())
    return v;
  for (int i = 0; i < n; ++i)
    v[idx[i]] = -params.lambda * x[i];
  if (solved)
    *solved = true;
  return saturate(v, params.max_linear, params.max_angular);
}
}  // namespace hbvs

#include "hbvs/feature.h"

#include <Eigen/Eigenvalues>

#include <cstdio>
#include <limits>

namespace hbvs
{
const char* toString(ServoOutcome outcome)
{
  switch (outcome)
  {
    case ServoOutcome::Running:
      return "running";
    case ServoOutcome::Converged:
      return "converged";
    case ServoOutcome::Stalled:
      return "stalled";
    case ServoOutcome::Fault:
      return "fault";
  }
  return "?";
}

void ConvergenceParams::validate() const
{
  requireRange("converged_frames", window, 1, 64, "frames");
  requireRange("converged_linear", settled_linear, 0.0, 10.0, "m/s");
  requireRange("converged_angular", settled_angular, 0.0, 10.0, "rad/s");
  requireAbove("goal_tolerance", goal_tolerance, 0.0, 10.0, "m");
  requireRange("min_valid_fraction", min_valid_fraction, 0.0, 1.0);
}

double residualDistance(const FeatureResult& r, const DofMask& mask, double depth)
{
  // S^-1 H S^-1 on the servoed DoF; the others get a huge diagonal so that they never hold the
  // smallest eigenvalue.
  Matrix6 Hs = r.H;
  const double s[6] = {1.0, 1.0, 1.0, 1.0 / depth, 1.0 / depth, 1.0 / depth};
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      Hs(i, j) *= s[i] * s[j];
  const double big = 1e6 * (Hs.diagonal().cwiseAbs().maxCoeff() + 1.0);
  for (int i = 0; i < 6; ++i)
  {
    if (mask[i])
      continue;
    Hs.row(i).setZero();
    Hs.col(i).setZero();
    Hs(i, i) = big;
  }
  if (!Hs.allFinite() || !std::isfinite(r.residual))
    return std::numeric_limits<double>::infinity();
  Eigen::SelfAdjointEigenSolver<Matrix6> es(Hs, Eigen::EigenvaluesOnly);
  const double lmin = es.eigenvalues()[0];
  if (!(lmin > 0.0))
    return r.residual > 0.0 ? std::numeric_limits<double>::infinity() : 0.0;
  return std::sqrt(std::max(r.residual, 0.0) / lmin);
}

ConvergenceMonitor::ConvergenceMonitor(const ConvergenceParams& params) : params_(params)
{
  params_.validate();
}

void ConvergenceMonitor::reset()
{
  sum_.setZero();
  count_ = next_ = 0;
  outcome_ = ServoOutcome::Running;
  reason_[0] = '\0';
  goal_distance_ = 0.0;
}

ServoOutcome ConvergenceMonitor::update(const FeatureResult& r, const Twist& v, const DofMask& mask, double depth)
{
  reason_[0] = '\0';
  const int cells = static_cast<int>(r.error.size());
  if (cells == 0 || r.valid_cells < params_.min_valid_fraction * cells)
  {
    std::snprintf(reason_, sizeof(reason_),
                  "only %d of %d cells have a defined histogram in both images (needs %.0f %%): a colour feature on a "
                  "colourless view, or no texture in view",
                  r.valid_cells, cells, 100.0 * params_.min_valid_fraction);
    count_ = next_ = 0;
    sum_.setZero();
    return outcome_ = ServoOutcome::Fault;
  }
  // Running mean of the last `window` velocities (image noise makes single frames jitter).
  const int w = params_.window;
  if (count_ == w)
    sum_ -= ring_[next_];
  else
    ++count_;
  ring_[next_] = v;
  next_ = (next_ + 1) % w;
  sum_ += v;
  goal_distance_ = residualDistance(r, mask, depth);
  const Twist mean = sum_ / count_;
  const bool settled = count_ >= w && mean.head<3>().norm() <= params_.settled_linear &&
                       mean.tail<3>().norm() <= params_.settled_angular;
  if (!settled)
    return outcome_ = ServoOutcome::Running;
  if (goal_distance_ <= params_.goal_tolerance)
    return outcome_ = ServoOutcome::Converged;
  std::snprintf(reason_, sizeof(reason_),
                "the motion settled but the residual could hide a pose error of %.3g mm (goal tolerance %.3g mm): a "
                "local minimum of the cost",
                1e3 * goal_distance_, 1e3 * params_.goal_tolerance);
  return outcome_ = ServoOutcome::Stalled;
}
}  // namespace hbvs
