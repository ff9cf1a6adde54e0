#include "hbvs/control_law.h"

#include <Eigen/Cholesky>

#include <cmath>
#include <stdexcept>
#include <string>

namespace hbvs
{
void ControlParams::validate() const
{
  if (!(std::isfinite(lambda) && lambda > 0.0))
    throw std::invalid_argument("lambda = " + std::to_string(lambda) + ": must be finite and > 0");
  if (!(std::isfinite(mu) && mu >= 0.0))
    throw std::invalid_argument("mu = " + std::to_string(mu) + ": must be finite and >= 0");
  if (!(std::isfinite(max_linear) && max_linear >= 0.0))
    throw std::invalid_argument("max_linear = " + std::to_string(max_linear) + " m/s: must be >= 0 (0: no limit)");
  if (!(std::isfinite(max_angular) && max_angular >= 0.0))
    throw std::invalid_argument("max_angular = " + std::to_string(max_angular) + " rad/s: must be >= 0 (0: no limit)");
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
