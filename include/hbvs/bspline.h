// Second-order (quadratic, C1) B-spline used to smooth histogram bins, eq. (16).
#pragma once

#include <cmath>

namespace hbvs
{
/// Centred quadratic B-spline: support [-1.5, 1.5], sum_i phi(t - i) = 1 for every t
/// (partition of unity), once differentiable.
inline double bsplinePhi(double t)
{
  const double a = std::fabs(t);
  if (a <= 0.5)
    return 0.75 - a * a;
  if (a < 1.5)
  {
    const double b = 1.5 - a;
    return 0.5 * b * b;
  }
  return 0.0;
}

/// d phi / dt.
inline double bsplineDphi(double t)
{
  const double a = std::fabs(t);
  if (a <= 0.5)
    return -2.0 * t;
  if (a < 1.5)
    return t > 0.0 ? -(1.5 - a) : (1.5 - a);
  return 0.0;
}

/// The three non-zero B-spline weights of a value v on integer bins i0, i0+1, i0+2 where
/// i0 = round(v) - 1, and their derivatives with respect to v. With f = v - round(v) in
/// [-0.5, 0.5]: phi(v - i0) = 0.5 (0.5 - f)^2, phi(v - i0 - 1) = 0.75 - f^2,
/// phi(v - i0 - 2) = 0.5 (0.5 + f)^2.
struct SplineWeights
{
  int i0;
  double w[3];
  double dw[3];
};

inline SplineWeights splineWeights(double v)
{
  SplineWeights s;
  const double r = std::floor(v + 0.5);
  const double f = v - r;
  s.i0 = static_cast<int>(r) - 1;
  const double a = 0.5 - f;
  const double b = 0.5 + f;
  s.w[0] = 0.5 * a * a;
  s.w[1] = 0.75 - f * f;
  s.w[2] = 0.5 * b * b;
  s.dw[0] = -a;
  s.dw[1] = -2.0 * f;
  s.dw[2] = b;
  return s;
}
}  // namespace hbvs
