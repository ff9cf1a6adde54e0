#include "hbvs/convergence.h"
#include "hbvs/check.h"
#include "hbvs/feature.h"
#include "hbvs/image_ops.h"
#include "hbvs/se3.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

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
    case ServoOutcome::AtGoal:
      return "at_goal";
    case ServoOutcome::Stalled:
      return "stalled";
    case ServoOutcome::Left:
      return "left_goal";
    case ServoOutcome::Fault:
      return "fault";
  }
  return "unknown";
}

void ConvergenceParams::validate() const
{
  requireAbove("tolerance_linear", tolerance_linear, 0.0, 1.0, "m");
  requireAbove("tolerance_angular", tolerance_angular, 0.0, M_PI, "rad");
  requireRange("window", window, 2, 64, "frames");
  requireRange("settled_linear", settled_linear, 0.0, 10.0, "m/s");
  requireRange("settled_angular", settled_angular, 0.0, 10.0, "rad/s");
  requireRange("min_valid_fraction", min_valid_fraction, 0.0, 1.0);
}

// ---------------------------------------------------------------------------------------------
// GoalWitness
namespace
{
/// The witness works at the first pyramid level no wider than this [px].
constexpr int kWitnessWidth = 320;
/// ... and starts one level coarser when that level is at least this wide [px].
constexpr int kWitnessCoarseWidth = 40;
/// Blur at the working level [px] before the derivatives.
constexpr double kWitnessBlur = 1.0;
/// Tukey's constant [robust scales] and the floor of the robust scale [gray levels].
constexpr double kTukey = 4.685;
constexpr double kMinScale = 0.25;
/// The share of the residuals' variance that counts, per pixel of the working level, in the
/// estimate's standard error (see align; measured at the goal under 10 % light).
constexpr double kWitnessResolution = 6.0;
/// Pixels ignored at each border of the working image (the desired image's derivatives are 0 there).
constexpr int kWitnessBorder = 2;

inline float bilinear(const cv::Mat& m, float u, float v)
{
  const int u0 = static_cast<int>(u), v0 = static_cast<int>(v);
  const float a = u - u0, b = v - v0;
  const float* r0 = m.ptr<float>(v0);
  const float* r1 = m.ptr<float>(v0 + 1);
  return (1.f - b) * ((1.f - a) * r0[u0] + a * r0[u0 + 1]) + b * ((1.f - a) * r1[u0] + a * r1[u0 + 1]);
}
}  // namespace

GoalWitness::GoalWitness(const CameraIntrinsics& camera, double depth) : camera_(camera), depth_(depth)
{
  camera.validate();
  requireAbove("depth", depth, 0.0, 1e6, "m");
  fine_ = 0;
  while (pyramidIntrinsics(camera, fine_).width > kWitnessWidth && fine_ < 4)
    ++fine_;
  level_[0].cam = pyramidIntrinsics(camera, fine_);
  levels_ = 1;
  if (pyramidIntrinsics(camera, fine_ + 1).width >= kWitnessCoarseWidth)
  {
    level_[1].cam = pyramidIntrinsics(camera, fine_ + 1);
    levels_ = 2;
  }
  for (int l = 0; l < levels_; ++l)
  {
    const size_t n = static_cast<size_t>(level_[l].cam.width) * level_[l].cam.height;
    level_[l].phi.resize(8 * n);
    level_[l].weight.resize(n);
    level_[l].residual.resize(n);
    level_[l].scratch.resize(n);
    level_[l].index.resize(n);
  }
}

void GoalWitness::prepare(const cv::Mat& image, Mat2 out)
{
  // the pyramid once, down to the coarsest level used; one buffer per level, so that a warm call
  // reallocates nothing
  toGrayFloat(image, gray_);
  const cv::Mat* src = &gray_;
  for (int l = 0; l < fine_ + levels_ - 1; ++l)
  {
    pyrDownFloat(*src, pyr_[l], pyr_tmp_[l]);
    src = &pyr_[l];
  }
  for (int k = 0; k < levels_; ++k)
  {
    const int level = fine_ + k;
    gaussianBlur(level == 0 ? gray_ : pyr_[level - 1], *out[k], kWitnessBlur, blur_tmp_[level], kernel_);
  }
}

void GoalWitness::setDesired(const cv::Mat& image)
{
  if (camera_.width == 0)
    throw std::invalid_argument("GoalWitness: built without a camera");
  if (image.cols != camera_.width || image.rows != camera_.height)
    throw std::invalid_argument("GoalWitness: the desired image is " + std::to_string(image.cols) + "x" +
                                std::to_string(image.rows) + ", the camera " + std::to_string(camera_.width) + "x" +
                                std::to_string(camera_.height));
  prepare(image, {&level_[0].desired, &level_[1].desired});
  for (int l = 0; l < levels_; ++l)
    centralDiff(level_[l].desired, level_[l].du, level_[l].dv);
  has_desired_ = true;
}

bool GoalWitness::align(Level& L, const DofMask& mask, int iterations, Pose& T)
{
  const CameraIntrinsics& k = L.cam;
  const int W = k.width, Hh = k.height;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity(), Kinv;
  K(0, 0) = k.fx;
  K(1, 1) = k.fy;
  K(0, 2) = k.cx;
  K(1, 2) = k.cy;
  Kinv = K.inverse();
  const long total = static_cast<long>(W - 2 * kWitnessBorder) * (Hh - 2 * kWitnessBorder);
  std::fill(L.weight.begin(), L.weight.end(), 1.f);  // per current pixel, carried across iterations
  for (int it = 0; it < iterations; ++it)
  {
    const Eigen::Matrix3d R = T.linear();
    const Eigen::Vector3d t = T.translation();
    const double denom = depth_ - t.z();  // the plane's distance along the goal's axis, seen from the camera
    if (!(denom > 0.2 * depth_) || Eigen::AngleAxisd(R).angle() > 0.5)
      return true;  // far off: the offset so far says so
    // current pixel -> desired pixel: K (R + t n^T R / (d - n^T t)) K^-1, n the goal's optical axis
    const Eigen::Matrix3d Hcd = K * (R + t * R.row(2) / denom) * Kinv;
    const Eigen::RowVector3d r2 = R.row(2);
    long n = 0;
    for (int v = kWitnessBorder; v < Hh - kWitnessBorder; ++v)
    {
      const float* cur = L.current.ptr<float>(v);
      const double y = (v - k.cy) / k.fy;
      for (int u = kWitnessBorder; u < W - kWitnessBorder; ++u)
      {
        const double pz = Hcd(2, 0) * u + Hcd(2, 1) * v + Hcd(2, 2);
        const double ud = (Hcd(0, 0) * u + Hcd(0, 1) * v + Hcd(0, 2)) / pz;
        const double vd = (Hcd(1, 0) * u + Hcd(1, 1) * v + Hcd(1, 2)) / pz;
        if (!(pz > 0.0 && ud >= 1.0 && ud < W - 2.0 && vd >= 1.0 && vd < Hh - 2.0))
          continue;
        const double x = (u - k.cx) / k.fx;
        const double zr = r2[0] * x + r2[1] * y + r2[2];
        if (!(zr > 0.0))
          continue;
        const double iz = zr / denom;  // 1 / Z of the plane at this pixel of the camera
        const float fu = static_cast<float>(ud), fv = static_cast<float>(vd);
        const double ix = k.fx * bilinear(L.du, fu, fv), iy = k.fy * bilinear(L.dv, fu, fv);
        float* p = &L.phi[8 * n];
        // -L_I of eq. (6) at the warped desired image: its change for a camera motion, negated
        p[0] = static_cast<float>(-ix * iz);
        p[1] = static_cast<float>(-iy * iz);
        p[2] = static_cast<float>((ix * x + iy * y) * iz);
        p[3] = static_cast<float>(ix * x * y + iy * (1.0 + y * y));
        p[4] = static_cast<float>(-ix * (1.0 + x * x) - iy * x * y);
        p[5] = static_cast<float>(ix * y - iy * x);
        for (int j = 0; j < 6; ++j)
          if (!mask[j])
            p[j] = 0.f;
        p[6] = cur[u];
        p[7] = bilinear(L.desired, fu, fv);
        L.index[n] = v * W + u;
        ++n;
      }
    }
    if (n < total / 4)
      return false;  // too little of the view in common with the desired image
    // Iteratively reweighted least squares of  D = a I + b - L_I dr  over [dr, a, b].
    Eigen::Matrix<double, 8, 1> theta = Eigen::Matrix<double, 8, 1>::Zero();
    // the weights carry over from one Gauss-Newton iteration to the next: one round each after the first
    for (int round = 0; round < (it == 0 ? 3 : 1); ++round)
    {
      // the normal equations, in float per row (Eigen's fixed-size rank-1 updates vectorise), summed in double
      Eigen::Matrix<double, 8, 8> A = Eigen::Matrix<double, 8, 8>::Zero();
      Eigen::Matrix<double, 8, 1> b = Eigen::Matrix<double, 8, 1>::Zero();
      double wsum = 0.0;
      Eigen::Matrix<float, 8, 8> Ar;
      Eigen::Matrix<float, 8, 1> br, f;
      constexpr long kRow = 256;  // pixels summed in float before the double sum
      for (long i0 = 0; i0 < n; i0 += kRow)
      {
        Ar.setZero();
        br.setZero();
        float ws = 0.f;
        const long i1 = std::min(n, i0 + kRow);
        for (long i = i0; i < i1; ++i)
        {
          const float w = L.weight[L.index[i]];
          if (w <= 0.f)
            continue;
          const float* p = &L.phi[8 * i];
          f << p[0], p[1], p[2], p[3], p[4], p[5], p[6], 1.f;
          const Eigen::Matrix<float, 8, 1> wf = w * f;
          Ar.noalias() += wf * f.transpose();
          br += wf * p[7];
          ws += w;
        }
        A += Ar.cast<double>();
        b += br.cast<double>();
        wsum += ws;
      }
      if (wsum < 0.25 * total)
        return false;
      for (int j = 0; j < 6; ++j)
        if (!mask[j])
          A(j, j) = 1.0;
      // scale the columns so the system's conditioning is the geometry's, not the units'
      Eigen::Matrix<double, 8, 1> s;
      for (int j = 0; j < 8; ++j)
        s[j] = A(j, j) > 0.0 ? 1.0 / std::sqrt(A(j, j)) : 1.0;
      const Eigen::Matrix<double, 8, 8> As = s.asDiagonal() * A * s.asDiagonal();
      const Eigen::LDLT<Eigen::Matrix<double, 8, 8>> ldlt(As);
      if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-9))
        return false;  // no texture along some DoF
      theta = s.asDiagonal() * ldlt.solve(s.asDiagonal() * b);
      // residuals and Tukey weights, the scale from the median absolute residual
      long m = 0;
      for (long i = 0; i < n; ++i)
      {
        const float* p = &L.phi[8 * i];
        double e = p[7] - theta[6] * p[6] - theta[7];
        for (int j = 0; j < 6; ++j)
          e -= theta[j] * p[j];
        L.residual[i] = static_cast<float>(e);
        if ((i & 3) == 0)
          L.scratch[m++] = std::fabs(static_cast<float>(e));  // the robust scale from every 4th pixel
      }
      std::nth_element(L.scratch.begin(), L.scratch.begin() + m / 2, L.scratch.begin() + m);
      const double scale = std::max(kMinScale, 1.4826 * L.scratch[m / 2]);
      // the estimate's standard error: sigma^2 (sum w phi phi^T)^-1, sigma the residuals' robust scale
      // (the camera's noise and rounding, the light's gain on them, what the plane's model misses), of
      // which a pixel of the blurred working image keeps kWitnessResolution (its neighbours are not
      // independent, and a smooth image's rounding is not white)
      const Eigen::Matrix<double, 8, 8> Ainv =
          s.asDiagonal() * ldlt.solve(Eigen::Matrix<double, 8, 8>::Identity()) * s.asDiagonal();
      const double s2 = kWitnessResolution * scale * scale;
      sigma_linear_ = std::sqrt(s2 * (Ainv(0, 0) + Ainv(1, 1) + Ainv(2, 2)));
      sigma_angular_ = std::sqrt(s2 * (Ainv(3, 3) + Ainv(4, 4) + Ainv(5, 5)));
      const double c = kTukey * scale;
      double kept = 0.0;
      for (long i = 0; i < n; ++i)
      {
        const double q = L.residual[i] / c;
        const float w = std::fabs(q) < 1.0 ? static_cast<float>((1.0 - q * q) * (1.0 - q * q)) : 0.f;
        L.weight[L.index[i]] = w;
        kept += w > 0.f;
      }
      inliers_ = kept / static_cast<double>(total);
    }
    Twist dr = theta.head<6>();
    T = T * se3Exp(dr, 1.0);
    if (dr.head<3>().norm() < 1e-5 * depth_ && dr.tail<3>().norm() < 1e-5)
      break;
  }
  return true;
}

bool GoalWitness::estimate(const cv::Mat& image, const DofMask& mask, Vector6& offset)
{
  if (!has_desired_)
    throw std::invalid_argument("GoalWitness: no desired image");
  if (image.cols != camera_.width || image.rows != camera_.height)
    throw std::invalid_argument("GoalWitness: the image is " + std::to_string(image.cols) + "x" +
                                std::to_string(image.rows) + ", the camera " + std::to_string(camera_.width) + "x" +
                                std::to_string(camera_.height));
  Pose T = Pose::Identity();
  prepare(image, {&level_[0].current, &level_[1].current});
  if (levels_ == 2 && !align(level_[1], mask, 3, T))
    T = Pose::Identity();
  if (!align(level_[0], mask, 4, T))
    return false;
  const Eigen::AngleAxisd aa(T.linear());
  offset.head<3>() = T.translation();
  offset.tail<3>() = aa.angle() * aa.axis();
  return true;
}

// ---------------------------------------------------------------------------------------------
// ConvergenceMonitor
ConvergenceMonitor::ConvergenceMonitor(const ConvergenceParams& params) : params_(params)
{
  params_.validate();
}

void ConvergenceMonitor::reset()
{
  restartWindow();
  v_count_ = v_next_ = w_count_ = w_next_ = 0;
  reason_[0] = '\0';
}

void ConvergenceMonitor::restartWindow()
{
  // the twist's and the witness's frames stay: they measure the camera, whatever grid the law goes on with;
  // the residual's are the old grid's
  law_frames_ = beyond_run_ = 0;
  settled_ = false;
  outcome_ = ServoOutcome::Running;
  delta_linear_ = delta_angular_ = 0.0;
}

bool ConvergenceMonitor::twistSettled(double factor, bool* noise_only, bool partial) const
{
  const int n = partial ? v_count_ : params_.window;
  if (noise_only)
    *noise_only = false;
  if (v_count_ < n || n < 1)
    return false;
  Twist mean = Twist::Zero(), sq = Twist::Zero();
  for (int i = 0; i < n; ++i)
  {
    mean += v_ring_[i];
    sq += v_ring_[i].cwiseProduct(v_ring_[i]);
  }
  mean /= n;
  const Twist var = (sq / n - mean.cwiseProduct(mean)).cwiseMax(0.0);
  const double drift_l = mean.head<3>().norm(), drift_a = mean.tail<3>().norm();
  if (drift_l <= factor * params_.settled_linear && drift_a <= factor * params_.settled_angular)
    return true;
  // the mean's standard error: a drift no larger than twice it is the noise's (or a chatter's), not a motion
  if (n < 2)
    return false;
  const double se_l = std::sqrt(var.head<3>().sum() / (n - 1)), se_a = std::sqrt(var.tail<3>().sum() / (n - 1));
  const bool noise = (drift_l <= factor * params_.settled_linear || drift_l <= 2.0 * se_l) &&
                     (drift_a <= factor * params_.settled_angular || drift_a <= 2.0 * se_a);
  if (noise_only)
    *noise_only = noise;
  return false;
}

bool ConvergenceMonitor::wantsWitness() const
{
  if (outcome_ == ServoOutcome::Converged || outcome_ == ServoOutcome::AtGoal)
    return true;
  // from the first frame the twist is nearing slow, so that the witness's window is full when it is
  const int n = params_.window;
  const Twist& last = v_ring_[(v_next_ + n - 1) % n];
  if (v_count_ > 0 && last.head<3>().norm() <= kWitnessGate * params_.settled_linear &&
      last.tail<3>().norm() <= kWitnessGate * params_.settled_angular)
    return true;
  bool noise = false;
  return twistSettled(kSlow, &noise, true) || noise;
}

bool ConvergenceMonitor::witnessStill() const
{
  // over the window the witness puts the camera within half the tolerance of one place
  const int n = params_.window;
  if (w_count_ < n)
    return false;
  const auto range = [n](const double* r) {
    double lo = r[0], hi = r[0];
    for (int i = 1; i < n; ++i)
    {
      lo = std::min(lo, r[i]);
      hi = std::max(hi, r[i]);
    }
    return hi - lo;
  };
  return range(lin_ring_) <= 0.5 * params_.tolerance_linear && range(ang_ring_) <= 0.5 * params_.tolerance_angular;
}

ServoOutcome ConvergenceMonitor::update(const Twist& v, double residual, double valid_fraction, const Vector6* offset,
                                        bool witness_ok, double sigma_linear, double sigma_angular)
{
  const double deg = 180.0 / M_PI;
  if (!(valid_fraction >= params_.min_valid_fraction))
  {
    reset();
    outcome_ = ServoOutcome::Fault;
    std::snprintf(reason_, sizeof(reason_),
                  "only %.0f %% of the cells see something to compare (min_valid_fraction %.0f %%): a view without "
                  "texture, or without colour for a colour feature",
                  100.0 * valid_fraction, 100.0 * params_.min_valid_fraction);
    return outcome_;
  }
  if (offset != nullptr && !witness_ok)
  {
    reset();
    outcome_ = ServoOutcome::Fault;
    std::snprintf(reason_, sizeof(reason_),
                  "the view has too little texture in common with the desired image to tell the camera's offset");
    return outcome_;
  }
  if (outcome_ == ServoOutcome::Fault)
    restartWindow();  // a fault clears once the input is good again
  if (outcome_ == ServoOutcome::Stalled || outcome_ == ServoOutcome::Left)
    return outcome_;  // final until the loop restarts the run
  const int n = params_.window;
  v_ring_[v_next_] = v;
  r_ring_[v_next_] = residual;
  v_next_ = (v_next_ + 1) % n;
  v_count_ = std::min(v_count_ + 1, n);
  law_frames_ = std::min(law_frames_ + 1, n);
  if (offset != nullptr)
  {
    offset_linear_ = offset->head<3>().norm();
    offset_angular_ = offset->tail<3>().norm();
    // progress while beyond the tolerance: the offset (in tolerances) against where this stretch began
    const double now = offset_linear_ / params_.tolerance_linear + offset_angular_ / params_.tolerance_angular;
    const bool out = offset_linear_ - kWitnessSigmas * sigma_linear > params_.tolerance_linear ||
                     offset_angular_ - kWitnessSigmas * sigma_angular > params_.tolerance_angular;
    if (!out)
      beyond_run_ = 0;
    else if (beyond_run_ == 0 || now < (1.0 - kStallProgress) * beyond_from_)
    {
      beyond_run_ = 1;  // a new stretch, or one still making progress: it starts over from here
      beyond_from_ = now;
    }
    else
      ++beyond_run_;
    lin_ring_[w_next_] = offset_linear_;
    ang_ring_[w_next_] = offset_angular_;
    slin_ring_[w_next_] = kWitnessSigmas * sigma_linear;
    sang_ring_[w_next_] = kWitnessSigmas * sigma_angular;
    w_next_ = (w_next_ + 1) % n;
    w_count_ = std::min(w_count_ + 1, n);
  }
  else
    w_count_ = w_next_ = beyond_run_ = 0;  // the witness's window holds consecutive frames
  bool noise = false;
  bool still = twistSettled(1.0, &noise) && law_frames_ == n;
  if (still)
  {
    // ... and a smooth servo whose residual still falls is creeping along a weak direction: on its way
    const double oldest = r_ring_[v_next_ % n], newest = r_ring_[(v_next_ + n - 1) % n];
    still = !(newest < (1.0 - kSettledFall) * oldest);
  }
  // a jitter (the camera's noise) settles a run only for a converged verdict: beyond the tolerance a
  // jittering servo may still be creeping on, so a stall or at_goal needs the twist itself still
  const bool jitter = !still && noise && witnessStill();
  settled_ = still || jitter;
  const bool slow = !settled_ && twistSettled(kSlow);
  const bool holding = outcome_ == ServoOutcome::Converged || outcome_ == ServoOutcome::AtGoal;
  if ((!holding && !settled_ && !slow) || w_count_ < n)
  {
    if (!holding)
    {
      outcome_ = ServoOutcome::Running;
      reason_[0] = '\0';
    }
    return outcome_;
  }
  // a frame is within the tolerance when its offset and kWitnessSigmas of the witness's resolution are,
  // beyond it when its offset less them is
  int beyond = 0, within = 0;
  double max_l = 0.0, max_a = 0.0, min_l = 1e300, min_a = 1e300;
  for (int i = 0; i < n; ++i)
  {
    const double hi_l = lin_ring_[i] + slin_ring_[i], hi_a = ang_ring_[i] + sang_ring_[i];
    const double lo_l = lin_ring_[i] - slin_ring_[i], lo_a = ang_ring_[i] - sang_ring_[i];
    beyond += lo_l > params_.tolerance_linear || lo_a > params_.tolerance_angular;
    within += hi_l <= params_.tolerance_linear && hi_a <= params_.tolerance_angular;
    max_l = std::max(max_l, hi_l);
    max_a = std::max(max_a, hi_a);
    min_l = std::min(min_l, std::max(0.0, lo_l));
    min_a = std::min(min_a, std::max(0.0, lo_a));
  }
  delta_linear_ = max_l;
  delta_angular_ = max_a;
  if (!holding && within < n && !still)
  {
    outcome_ = ServoOutcome::Running;  // a jitter, not within the tolerance: on its way, or the budget's
    reason_[0] = '\0';
  }
  else if (beyond == n && !holding && beyond_run_ < kStallWindows * n)
  {
    // settled beyond the tolerance, but a stall needs kStallWindows windows without progress (a servo
    // creeping along a weak direction under a jittering twist is on its way)
    outcome_ = ServoOutcome::Running;
    reason_[0] = '\0';
  }
  else if (beyond == n)
  {
    outcome_ = holding ? ServoOutcome::Left : ServoOutcome::Stalled;
    std::snprintf(reason_, sizeof(reason_),
                  holding ? "the view left the goal: the witness puts the camera %.2f mm / %.3f deg away (at least, "
                            "over %d frames; tolerance %.2f mm / %.3f deg)"
                          : "settled %.2f mm / %.3f deg from the goal at least (the witness, over %d frames; tolerance "
                            "%.2f mm / %.3f deg): a minimum of the cost elsewhere",
                  1e3 * min_l, min_a * deg, n, 1e3 * params_.tolerance_linear, params_.tolerance_angular * deg);
  }
  else if (within == n)
  {
    outcome_ = ServoOutcome::Converged;
    std::snprintf(reason_, sizeof(reason_), "within %.3f mm / %.4f deg of the goal (the witness, over %d frames)",
                  1e3 * max_l, max_a * deg, n);
  }
  else
  {
    outcome_ = ServoOutcome::AtGoal;
    std::snprintf(reason_, sizeof(reason_),
                  "at the goal to within %.2f mm / %.3f deg: the witness's %d frames straddle the tolerance "
                  "(%.2f mm / %.3f deg) within their resolution; the images cannot tell closer",
                  1e3 * max_l, max_a * deg, n, 1e3 * params_.tolerance_linear, params_.tolerance_angular * deg);
  }
  return outcome_;
}
}  // namespace hbvs
