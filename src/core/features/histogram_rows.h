// The row assembly of the histogram engine (histogram_engine.h, whose file comment has the maths): a
// pixel's derivative coefficients, their per-row sums folded with the row's y into a cell's 1x6 row,
// with the constant depth or each pixel's own (Feature::setDepth).
#pragma once

#include "hbvs/types.h"

#include <opencv2/core.hpp>

namespace hbvs
{
namespace features
{
/// d q / dr = a Lx + b Ly + c1 M1 + c2 M2 + c3 M3 + c4 M4 (see the file comment).
struct Coef
{
  double a = 0, b = 0, c1 = 0, c2 = 0, c3 = 0, c4 = 0;
};

/// Per-row sums of a cell's derivative coefficients, folded into a 6-vector.
struct RowSums
{
  double sa = 0, sax = 0, saxx = 0, sb = 0, sbx = 0;
  double sc1 = 0, sc1x = 0, sc2 = 0, sc2x = 0, sc3 = 0, sc4 = 0, sc4x = 0;
  // per-pixel inverse depth (Feature::setDepth): the translational terms' sums weighted by it, and
  // the flow terms' A = c1 izx + c2 izy, B = c3 izx + c4 izy of its derivatives izx, izy across the image
  double sai = 0, saxi = 0, sbi = 0, sci = 0, sA = 0, sxA = 0, sB = 0;
  inline void addDepth(const Coef& c, double x, double iz)
  {
    sai += c.a * iz;
    saxi += c.a * x * iz;
    sbi += c.b * iz;
  }
  inline void addFlowDepth(const Coef& c, double x, double iz, double izx, double izy)
  {
    sci += (c.c1 + c.c4) * iz;
    const double A = c.c1 * izx + c.c2 * izy;
    sA += A;
    sxA += x * A;
    sB += c.c3 * izx + c.c4 * izy;
  }
  inline void add(const Coef& c, double x)
  {
    sa += c.a;
    sax += c.a * x;
    saxx += c.a * x * x;
    sb += c.b;
    sbx += c.b * x;
  }
  inline void addFlow(const Coef& c, double x)
  {
    sc1 += c.c1;
    sc1x += c.c1 * x;
    sc2 += c.c2;
    sc2x += c.c2 * x;
    sc3 += c.c3;
    sc4 += c.c4;
    sc4x += c.c4 * x;
  }
  inline void fold(double y, double iz, Vector6& L) const
  {
    // Lx = [-iz, 0, x iz, x y, -(1 + x^2), y], Ly = [0, -iz, y iz, 1 + y^2, -x y, -x]      (eq. 22)
    // M1 = [0, 0, iz, y, -2x, 0], M2 = [0, 0, 0, x, 0, 1], M3 = [0, 0, 0, 0, -y, -1], M4 = [0, 0, iz, 2y, -x, 0]
    L[0] += -iz * sa;
    L[1] += -iz * sb;
    L[2] += iz * (sax + y * sb + sc1 + sc4);
    foldRotation(y, L);
  }
  /// fold with each pixel's own inverse depth iz (addDepth, addFlowDepth). With iz varying across the
  /// image the flow's derivatives gain its derivatives izx = d iz / dx, izy = d iz / dy:
  ///   M1 = [-izx, 0, iz + x izx, y, -2x, 0], M2 = [-izy, 0, x izy, x, 0, 1],
  ///   M3 = [0, -izx, y izx, 0, -y, -1],     M4 = [0, -izy, iz + y izy, 2y, -x, 0].
  inline void foldDepth(double y, Vector6& L) const
  {
    L[0] += -sai - sA;
    L[1] += -sbi - sB;
    L[2] += saxi + y * sbi + sci + sxA + y * sB;
    foldRotation(y, L);
  }
  inline void foldRotation(double y, Vector6& L) const
  {
    L[3] += y * sax + (1.0 + y * y) * sb + y * sc1 + sc2x + 2.0 * y * sc4;
    L[4] += -(sa + saxx) - y * sbx - 2.0 * sc1x - y * sc3 - sc4x;
    L[5] += y * sa - sbx + sc2 - sc3;
  }
};

/// Adds to `rs` a pixel's term a1 dv1/dr + a2 dv2/dr + b dw/dr, from the model's derivative
/// coefficients (the terms M's flags rule out are skipped): the one assembly behind the
/// current-image rows (cell) and the per-bin Jacobian (binJacobian).
/// One image row of Feature::setDepth's inverse depth and its derivatives (empty: the constant depth).
struct DepthRow
{
  const float *iz = nullptr, *izx = nullptr, *izy = nullptr;
  DepthRow(const cv::Mat& z, const cv::Mat& zx, const cv::Mat& zy, int r)
  {
    if (!z.empty())
    {
      iz = z.ptr<float>(r);
      if (!zx.empty())  // Feature::depthGradient
      {
        izx = zx.ptr<float>(r);
        izy = zy.ptr<float>(r);
      }
    }
  }
  explicit operator bool() const { return iz != nullptr; }
  /// Pixel c's [iz, izx, izy] in `buf` (addPixelTerm's), or nullptr without a depth; `kFlow` false:
  /// iz only (the derivatives enter the flow terms alone, and only Feature::depthGradient's have them).
  template <bool kFlow>
  const double* at(int c, double* buf) const
  {
    if (!iz)
      return nullptr;
    buf[0] = iz[c];
    if (kFlow)
    {
      buf[1] = izx[c];
      buf[2] = izy[c];
    }
    return buf;
  }
};

/// `iz`: the pixel's inverse depth and its derivatives across the image [iz, izx, izy]
/// (Feature::setDepth), or nullptr for the constant depth.
/// `kDepth`: whether `iz` may be set (false: the constant depth's loop, with no per-pixel test).
template <class M, bool kDepth = true>
inline void addPixelTerm(RowSums& rs, double a1, double a2, double b, const Coef& d1, const Coef& d2, const Coef& dw,
                         double x, const double* iz = nullptr)
{
  Coef t;
  t.a = a1 * d1.a;
  t.b = a1 * d1.b;
  if constexpr (M::kJoint)
  {
    t.a += a2 * d2.a;
    t.b += a2 * d2.b;
  }
  if constexpr (M::kWeighted)
  {
    t.a += b * dw.a;
    t.b += b * dw.b;
  }
  rs.add(t, x);
  if (kDepth && iz)
    rs.addDepth(t, x, iz[0]);
  if constexpr (M::kFlow)
  {
    t.c1 = a1 * d1.c1 + b * dw.c1;
    t.c2 = a1 * d1.c2 + b * dw.c2;
    t.c3 = a1 * d1.c3 + b * dw.c3;
    t.c4 = a1 * d1.c4 + b * dw.c4;
    if constexpr (M::kJoint)
    {
      t.c1 += a2 * d2.c1;
      t.c2 += a2 * d2.c2;
      t.c3 += a2 * d2.c3;
      t.c4 += a2 * d2.c4;
    }
    rs.addFlow(t, x);
    if (kDepth && iz)
      rs.addFlowDepth(t, x, iz[0], iz[1], iz[2]);
  }
}
}  // namespace features
}  // namespace hbvs
