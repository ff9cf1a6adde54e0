#include "hbvs/bspline.h"

#include <gtest/gtest.h>

using namespace hbvs;

TEST(BSpline, PartitionOfUnity)
{
  for (double t = -3.0; t <= 3.0; t += 0.0137)
  {
    double sum = 0.0;
    for (int i = -6; i <= 6; ++i)
      sum += bsplinePhi(t - i);
    EXPECT_NEAR(sum, 1.0, 1e-12) << "t = " << t;
  }
}

TEST(BSpline, SupportAndSymmetry)
{
  EXPECT_DOUBLE_EQ(bsplinePhi(0.0), 0.75);
  EXPECT_DOUBLE_EQ(bsplinePhi(1.5), 0.0);
  EXPECT_DOUBLE_EQ(bsplinePhi(-1.6), 0.0);
  for (double t = 0.0; t < 2.0; t += 0.1)
    EXPECT_DOUBLE_EQ(bsplinePhi(t), bsplinePhi(-t));
}

TEST(BSpline, DerivativeMatchesFiniteDifference)
{
  const double h = 1e-6;
  for (double t = -1.7; t <= 1.7; t += 0.0113)
  {
    const double fd = (bsplinePhi(t + h) - bsplinePhi(t - h)) / (2 * h);
    EXPECT_NEAR(bsplineDphi(t), fd, 1e-6) << "t = " << t;
  }
  // C1: the derivative is continuous at the knots +-0.5, +-1.5
  for (double k : {-1.5, -0.5, 0.5, 1.5})
    EXPECT_NEAR(bsplineDphi(k - 1e-9), bsplineDphi(k + 1e-9), 1e-6);
}

TEST(BSpline, SplineWeightsAgreeWithPhi)
{
  for (double v = -0.4; v < 12.0; v += 0.0371)
  {
    const SplineWeights s = splineWeights(v);
    double sum = 0.0;
    for (int k = 0; k < 3; ++k)
    {
      EXPECT_NEAR(s.w[k], bsplinePhi(v - (s.i0 + k)), 1e-12);
      EXPECT_NEAR(s.dw[k], bsplineDphi(v - (s.i0 + k)), 1e-12);
      sum += s.w[k];
    }
    EXPECT_NEAR(sum, 1.0, 1e-12);
    // the bins outside i0..i0+2 get nothing
    EXPECT_EQ(bsplinePhi(v - (s.i0 - 1)), 0.0);
    EXPECT_EQ(bsplinePhi(v - (s.i0 + 3)), 0.0);
  }
}
