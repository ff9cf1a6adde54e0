#include "hbvs/se3.h"
#include "hbvs/check.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace hbvs
{
void CameraIntrinsics::validate() const
{
  // messages built only on failure: a valid camera is checked without allocating (every render)
  if (!(std::isfinite(fx) && std::isfinite(fy) && std::isfinite(cx) && std::isfinite(cy)))
    require(false, "camera intrinsics: fx, fy, cx, cy must be finite (is camera_info calibrated?)");
  if (!(fx > 0.0 && fy > 0.0))
    require(false, "camera intrinsics: fx = " + showNumber(fx) + ", fy = " + showNumber(fy) +
                       " px: both must be > 0 (an all-zero K means an uncalibrated camera)");
  if (!(width >= 8 && height >= 8))
    require(false, "camera intrinsics: image size " + std::to_string(width) + "x" + std::to_string(height) +
                       " px: both must be >= 8");
}

Eigen::Matrix3d CameraIntrinsics::K() const
{
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

CameraIntrinsics CameraIntrinsics::fromFov(int width, int height, double hfov_deg)
{
  CameraIntrinsics c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = 0.5 * width / std::tan(0.5 * hfov_deg * M_PI / 180.0);
  c.cx = 0.5 * (width - 1);
  c.cy = 0.5 * (height - 1);
  return c;
}

Eigen::Matrix3d skew(const Eigen::Vector3d& w)
{
  Eigen::Matrix3d s;
  s << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return s;
}

Pose se3Exp(const Twist& xi, double dt)
{
  const Eigen::Vector3d v = xi.head<3>() * dt, w = xi.tail<3>() * dt;
  const double th = w.norm();
  const Eigen::Matrix3d W = skew(w), W2 = W * W;
  double A, B, C;  // sin(th)/th, (1-cos th)/th^2, (th - sin th)/th^3 with series near 0
  if (th < 1e-6)
  {
    const double t2 = th * th;
    A = 1.0 - t2 / 6.0;
    B = 0.5 - t2 / 24.0;
    C = 1.0 / 6.0 - t2 / 120.0;
  }
  else
  {
    A = std::sin(th) / th;
    B = (1.0 - std::cos(th)) / (th * th);
    C = (th - std::sin(th)) / (th * th * th);
  }
  Pose T = Pose::Identity();
  T.linear() = Eigen::Matrix3d::Identity() + A * W + B * W2;
  T.translation() = (Eigen::Matrix3d::Identity() + B * W + C * W2) * v;
  return T;
}

PoseError poseError(const Pose& reference, const Pose& current)
{
  const Pose d = reference.inverse() * current;
  PoseError e;
  e.translation = d.translation().norm();
  e.rotation = Eigen::AngleAxisd(d.linear()).angle();
  return e;
}

Pose poseFromXyzRpy(double x, double y, double z, double rx, double ry, double rz)
{
  Pose T = Pose::Identity();
  T.linear() = (Eigen::AngleAxisd(rx, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(ry, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rz, Eigen::Vector3d::UnitZ()))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

Twist transformTwist(const Pose& T_a_b, const Twist& xi_b)
{
  // A frame rigidly attached: w_a = R w_b, v_a (at a's origin) = R v_b + t x w_a.
  Twist out;
  const Eigen::Matrix3d& R = T_a_b.linear();
  out.tail<3>() = R * xi_b.tail<3>();
  out.head<3>() = R * xi_b.head<3>() + T_a_b.translation().cross(out.tail<3>());
  return out;
}
}  // namespace hbvs
