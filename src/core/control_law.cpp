#include "hbvs/control_law.h"
#include "hbvs/check.h"
#include "hbvs/feature.h"

#include <Eigen/Cholesky>

#include <algorithm>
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
  if (trust_angular != -1.0)
    requireRange("trust_angular", trust_angular, 0.0, M_PI, "rad (0: no trust region, -1: the feature's)");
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

bool NearGoalSwitch::update(const FeatureResult& r)
{
  if (first_ < 0.0)
  {
    first_ = r.cost;
    // A start near the goal, told once by the per-bin step at the first frame (far from the goal
    // that step can say little too: it is never asked again).
    start_near_ = ratio_ > 0.0 && r.has_near && stepSaysNear(r);
  }
  if (ratio_ <= 0.0 || !r.has_near)
    return false;
  if (start_near_ && r.cost > 2.0 * first_)
    start_near_ = false;  // it was not: the cost's ratio alone from here
  // near_release: in below the ratio, out only above release_ x it
  if (r.cost < ratio_ * first_)
    engaged_ = true;
  else if (r.cost > release_ * ratio_ * first_)
    engaged_ = false;
  // near_step_switch: where the cost stopped falling below that level, the per-bin step says whether
  // the goal is near
  if (best_ < 0.0 || r.cost < 0.9 * best_)
  {
    best_ = r.cost;
    since_best_ = 0;
  }
  else
    ++since_best_;
  if (!engaged_ && r.cost < step_ratio_ * first_ && since_best_ >= kNearStepPatience)
    engaged_ = stepSaysNear(r);
  return start_near_ || engaged_;
}

bool NearGoalSwitch::stepSaysNear(const FeatureResult& r) const
{
  if (linear_ <= 0.0 && angular_ <= 0.0)
    return false;  // near_linear / near_angular 0: the cost's ratio alone
  const DofMask all{{true, true, true, true, true, true}};
  const Vector6 step = gaussNewtonStep(r.H_near, r.g_near, all);
  return step.allFinite() && step.head<3>().norm() <= linear_ && step.tail<3>().norm() <= angular_;
}

void usePaperLaw(FeatureParams& feature, ControlParams& control)
{
  feature.cell_overlap = 0.0;
  feature.hs_synth_hue_origin = 0.0;
  feature.hs_dark = 0.0;
  feature.hs_achromatic = false;
  feature.stall_regrid = 0;
  feature.refine_rows = feature.refine_cols = 0;
  feature.blur_scale = 1.0;
  feature.hs_synth_dark = 0.0;
  feature.hs_synth_hue_fade = 0.0;
  feature.robust = "none";
  feature.relight = 0.0;
  feature.hellinger = false;
  feature.esm = false;
  feature.desired_bins = false;
  control.damping.adaptive = false;
  control.trust_angular = 0.0;
  control.near_switch = 0.0;
  control.near_linear = control.near_angular = 0.0;
}

ControlParams ControlParams::forFeature(const std::string& type) const
{
  ControlParams p = *this;
  if (p.trust_angular == -1.0)
    p.trust_angular = featureInfo(type).trust_angular_deg * M_PI / 180.0;
  return p;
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

/// unexplainedFraction from the undamped step (step = -H^-1 g on the mask, 0 elsewhere).
double unexplainedFromStep(const FeatureResult& r, const Vector6& step)
{
  const double ee = r.residual;
  if (!(ee > 0.0))
    return std::isfinite(ee) ? 0.0 : 1.0;
  if (!step.allFinite())
    return 1.0;
  const double explained = -r.g.dot(step);  // g^T H^-1 g
  if (!std::isfinite(explained))
    return 1.0;
  return std::min(1.0, std::max(0.0, (ee - explained) / ee));
}
}  // namespace

Twist computeVelocity(const Matrix6& H, const Vector6& g, const ControlParams& params, bool* solved)
{
  params.validate();
  if (params.trust_angular < 0.0)
    throw std::invalid_argument("trust_angular = -1 (the feature's) reached the control law unresolved: "
                                "ControlParams::forFeature resolves it");
  Twist v = Twist::Zero();
  if (solved)
    *solved = false;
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
  return saturate(v, params.max_linear, params.max_angular);
}
}  // namespace hbvs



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
  requireRange("converged_decrease", settled_decrease, 0.0, 1.0);
  requireRange("max_relative_residual", max_relative_residual, 0.0, 1.0);
  requireRange("noise_factor", noise_factor, 0.0, 1e6);
  requireAbove("goal_linear", goal_linear, 0.0, 10.0, "m");
  requireAbove("goal_angular", goal_angular, 0.0, 10.0, "rad");
  requireRange("min_valid_fraction", min_valid_fraction, 0.0, 1.0);
  requireRange("floor_factor", floor_factor, 0.0, 1e6);
  requireAbove("start_linear", start_linear, 0.0, 10.0);
  requireAbove("start_angular", start_angular, 0.0, 10.0);
  requireRange("floor_noise", floor_noise, 0.0, 255.0);
  requireRange("start_floor_factor", start_floor_factor, 0.0, 1e6, "(0: the relative residual alone)");
  requireRange("noise_settle", noise_settle, 0.0, 1e3, "(0: the settled velocity alone)");
  requireAbove("noise_min", noise_min, 0.0, 255.0, "gray levels");
  requireRange("noise_floor_factor", noise_floor_factor, 0.0, 1e6);
  requireRange("noise_offset_factor", noise_offset_factor, 0.0, 1e3, "(0: off)");
  requireRange("light_offset_factor", light_offset_factor, 0.0, 1e3, "(0: off)");
  requireRange("at_floor_factor", at_floor_factor, 0.0, 1e3, "(0: off)");
  if (camera_noise != -1.0)
    requireRange("camera_noise", camera_noise, 0.0, 255.0, "gray levels (-1: measured on still frames)");
  requireAbove("goal_gain", goal_gain, 0.0, 1.0, "(1: the law's gain throughout)");
}

Vector6 gaussNewtonStep(const FeatureResult& r, const DofMask& mask)
{
  return gaussNewtonStep(r.H, r.g, mask);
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

double unexplainedFraction(const FeatureResult& r, const DofMask& mask)
{
  return unexplainedFromStep(r, gaussNewtonStep(r, mask));
}

ConvergenceMonitor::ConvergenceMonitor(const ConvergenceParams& params) : params_(params)
{
  params_.validate();
}

void ConvergenceMonitor::reset()
{
  v_sum_.setZero();
  s_sum_.setZero();
  r_sum_ = d_sum_ = 0.0;
  count_ = next_ = 0;
  outcome_ = ServoOutcome::Running;
  floor_decides_ = noise_candidate_ = noise_limited_ = step_at_goal_ = goal_hidden_ = regridded_ = continued_ = false;
  noise_age_ = 64;  // at least a window: measure at the first chance
  noise_linear_ = noise_angular_ = 0.0;
  limited_frames_ = 0;
  reason_[0] = '\0';
  unexplained_ = noise_ratio_ = first_ = goal_linear_ = goal_angular_ = mean_residual_ = floor_ratio_ = 0.0;
  relative_ = 1.0;
}

void ConvergenceMonitor::continueWithGrid(double k)
{
  const double first = first_ * k, start_linear = start_linear_, start_angular = start_angular_;
  const bool regridded = regridded_;
  reset();
  first_ = first;
  start_linear_ = start_linear;
  start_angular_ = start_angular;
  regridded_ = regridded;
  continued_ = true;
}

ServoOutcome ConvergenceMonitor::confirmOnGrid(double linear, double angular, bool coarser)
{
  if (outcome_ != ServoOutcome::Converged || (linear <= params_.goal_linear && angular <= params_.goal_angular))
    return outcome_;
  std::snprintf(reason_, sizeof(reason_),
                "the grid settled where %s undamped Gauss-Newton step says %.3g mm and %.3g deg remain (goal "
                "tolerance %.3g mm, %.3g deg): a local minimum of this grid's cost",
                coarser ? "the coarser grid's" : "a grid one cell finer's", 1e3 * linear, angular * 180.0 / M_PI,
                1e3 * params_.goal_linear, params_.goal_angular * 180.0 / M_PI);
  return outcome_ = ServoOutcome::Stalled;
}

ServoOutcome ConvergenceMonitor::update(const FeatureResult& r, const Twist& v, const DofMask& mask)
{
  reason_[0] = '\0';
  floor_decides_ = goal_hidden_ = false;
  const int cells = static_cast<int>(r.error.size());
  if (cells == 0 || r.valid_cells < params_.min_valid_fraction * cells)
  {
    reset();  // the window refills once the feature sees enough again
    std::snprintf(reason_, sizeof(reason_),
                  "only %d of %d cells have a defined histogram in both images (needs %.0f %%): a colour feature on a "
                  "colourless view, or no texture in view",
                  r.valid_cells, cells, 100.0 * params_.min_valid_fraction);
    return outcome_ = ServoOutcome::Fault;
  }
  // Frame-to-frame change of e: its mean square is twice the noise variance when the camera
  // does not move (the first frame after a reset has no predecessor: it counts as no change).
  double change = 0.0;
  if (count_ > 0 && previous_.size() == r.error.size())
    change = 0.5 * (r.error - previous_).squaredNorm();
  previous_ = r.error;  // allocates only when the size changes
  if (count_ == 0 && !continued_)
    first_ = r.residual;
  // Running means of the last `window` frames (image noise makes single frames jitter).
  Vector6 step = gaussNewtonStep(r, mask);  // serves the explained fraction (and the goal test without per-bin terms)
  unexplained_ = unexplainedFromStep(r, step);
  // The step to the goal that the rule judges: the per-bin one where the feature has it (goal_near),
  // else the cell distances'.
  const bool per_bin = params_.goal_near && r.has_near;
  if (per_bin)
    step = gaussNewtonStep(r.H_near, r.g_near, mask);
  if (!step.allFinite())
    step.setConstant(1e9);  // unobservable: never at the goal, and the window stays finite
  if (count_ == 0 && !continued_)
  {
    start_linear_ = step.head<3>().norm();  // a start at the goal says so itself (start_linear)
    start_angular_ = step.tail<3>().norm();
  }
  const int w = params_.window;
  const double oldest = count_ == w ? r_ring_[next_] : (count_ > 0 ? r_ring_[0] : r.residual);
  if (count_ == w)
  {
    s_sum_ -= s_ring_[next_];
    v_sum_ -= v_ring_[next_];
    r_sum_ -= r_ring_[next_];
    d_sum_ -= d_ring_[next_];
  }
  else
    ++count_;
  v_ring_[next_] = v;
  s_ring_[next_] = step;
  s_sum_ += step;
  r_ring_[next_] = r.residual;
  d_ring_[next_] = change;
  v_sum_ += v;
  r_sum_ += r.residual;
  d_sum_ += change;
  next_ = (next_ + 1) % w;

  const Vector6 mean_step = s_sum_ / count_;
  goal_linear_ = mean_step.head<3>().norm();
  goal_angular_ = mean_step.tail<3>().norm();
  const double noise = d_sum_ / count_, resid = r_sum_ / count_;
  mean_residual_ = resid;
  noise_ratio_ = noise > 0.0 ? resid / noise : (resid > 0.0 ? std::numeric_limits<double>::infinity() : 0.0);
  relative_ = first_ > 0.0 ? resid / first_ : (resid > 0.0 ? std::numeric_limits<double>::infinity() : 0.0);
  const Twist mean = v_sum_ / count_;
  const bool falling = r.residual < (1.0 - params_.settled_decrease) * oldest;
  // noise_settle: a noise-limited run is settled within the twist its camera's noise commands
  // ... once it has been so for a whole window: a run passing by the goal is not settled there
  limited_frames_ = noise_limited_ ? limited_frames_ + 1 : 0;
  const bool dwelt = limited_frames_ > w;
  const double still_linear = std::max(params_.settled_linear, dwelt ? noise_linear_ : 0.0);
  const double still_angular = std::max(params_.settled_angular, dwelt ? noise_angular_ : 0.0);
  const bool still =
      count_ >= w && mean.head<3>().norm() <= still_linear && mean.tail<3>().norm() <= still_angular;
  const bool step_at_goal = goal_linear_ <= params_.goal_linear && goal_angular_ <= params_.goal_angular;
  step_at_goal_ = count_ >= w && step_at_goal;
  ++noise_age_;
  noise_candidate_ = params_.noise_settle > 0.0 && count_ >= w && !still && step_at_goal &&
                     noise_age_ >= w;
  if (!still)
    return outcome_ = ServoOutcome::Running;
  const bool at_noise = r.error_is_residual && params_.noise_factor > 0.0 && noise_ratio_ <= params_.noise_factor;
  const bool low = relative_ <= params_.max_relative_residual || at_noise;
  if (low && step_at_goal &&
      (!falling || (params_.converge_falling && per_bin)))
    return outcome_ = ServoOutcome::Converged;
  if (falling)
    return outcome_ = ServoOutcome::Running;  // on its way: not a stall
  if (low && per_bin)
    std::snprintf(reason_, sizeof(reason_),
                  "the motion settled but the undamped Gauss-Newton step of the per-bin residual says %.3g mm and "
                  "%.3g deg remain (goal tolerance %.3g mm, %.3g deg): short of the goal where the cost is flat, or "
                  "held by the damping in a weak direction",
                  1e3 * goal_linear_, goal_angular_ * 180.0 / M_PI, 1e3 * params_.goal_linear,
                  params_.goal_angular * 180.0 / M_PI);
  else if (!low)
  {
    // the step says the goal: whether the residual is the goal's own is the floor's to tell
    // (confirmAtGoal) when the run started within start_floor_factor x it, or is noise-limited
    floor_decides_ = step_at_goal;
    std::snprintf(reason_, sizeof(reason_),
                  "the motion settled with the residual at %.3g of its start (the goal needs <= %.3g) and %.3g times "
                  "its frame-to-frame noise, %.0f %% of it unexplained by any camera motion: a local minimum of the "
                  "cost%s",
                  relative_, params_.max_relative_residual, noise_ratio_, 100.0 * unexplained_,
                  regridded_ ? " (or, since the finer grid started at the coarser one's stall, that stall's point: "
                               "the cost cannot tell it from the goal)"
                             : "");
  }
  else
    std::snprintf(reason_, sizeof(reason_),
                  "the motion settled but the undamped Gauss-Newton step says %.3g mm and %.3g deg remain (goal "
                  "tolerance %.3g mm, %.3g deg): the damping holds the servo in a weak direction of the cost",
                  1e3 * goal_linear_, goal_angular_ * 180.0 / M_PI, 1e3 * params_.goal_linear,
                  params_.goal_angular * 180.0 / M_PI);
  return outcome_ = ServoOutcome::Stalled;
}

void ConvergenceMonitor::setNoiseTwist(double noise, double linear, double angular, double step_linear,
                                       double step_angular)
{
  noise_age_ = 0;
  noise_candidate_ = false;
  noise_limited_ = params_.noise_settle > 0.0 && noise >= params_.noise_min && std::isfinite(linear) &&
                   std::isfinite(angular) && step_linear <= kNoiseStepFraction * params_.goal_linear &&
                   step_angular <= kNoiseStepFraction * params_.goal_angular;
  noise_linear_ = noise_limited_ ? params_.noise_settle * linear : 0.0;
  noise_angular_ = noise_limited_ ? params_.noise_settle * angular : 0.0;
}

ServoOutcome ConvergenceMonitor::confirmFloor(const FloorProbe& probe)
{
  if (!wantsFloor())
    return outcome_;
  floor_ratio_ = probe.residual > 0.0 ? mean_residual_ / probe.residual
                                      : (mean_residual_ > 0.0 ? std::numeric_limits<double>::infinity() : 0.0);
  // noise_offset_factor: under this noise the cost's minimum is somewhere within the goal's apparent
  // offset; a settled run cannot be told from the goal any closer than that. That holds for every run
  // of a noisy camera, not only the noise-limited ones (whose noise probe's step is small by their
  // definition): hs at the 20 deg view under 0.5 gray levels was called converged 1.1 mm away with the
  // goal's offset saying 1.15 mm.
  const auto offset_within = [&](double factor) {
    return probe.offset_linear <= factor * params_.goal_linear && probe.offset_angular <= factor * params_.goal_angular;
  };
  const double f = params_.noise_offset_factor;
  const bool noisy = noise_limited_ || probe.camera_noise >= params_.noise_min;
  const bool blurred = noisy && f > 0.0 && !offset_within(f);
  if (blurred && (outcome_ == ServoOutcome::Converged || floor_decides_))
  {
    floor_decides_ = false;
    goal_hidden_ = true;
    std::snprintf(reason_, sizeof(reason_),
                  "the motion settled where the camera's noise hides the goal: under it the goal itself says "
                  "%.3g mm and %.3g deg to go (the goal needs <= %.3g mm, %.3g deg), so the servo may be anywhere "
                  "within that",
                  1e3 * probe.offset_linear, probe.offset_angular * 180.0 / M_PI, 1e3 * f * params_.goal_linear,
                  f * params_.goal_angular * 180.0 / M_PI);
    return outcome_ = ServoOutcome::Stalled;
  }
  // light_offset_factor: under another light the rounding's bias moves the cost's minimum; a verdict
  // needs the goal's apparent offset, which holds that bias, within the tolerance
  const double lf = params_.light_offset_factor;
  const bool other_light = probe.light_gain > 0.0 && std::abs(probe.light_gain - 1.0) > kSameLight;
  if (outcome_ == ServoOutcome::Converged && other_light && lf > 0.0 && !offset_within(lf))
  {
    goal_hidden_ = true;
    std::snprintf(reason_, sizeof(reason_),
                  "the motion settled where the camera's rounding under this light (%.0f %% of the desired image's) "
                  "hides the goal: the goal itself, rounded like this image, says %.3g mm and %.3g deg to go (the goal "
                  "needs <= %.3g mm, %.3g deg), so the servo may be anywhere within that",
                  100.0 * probe.light_gain, 1e3 * probe.offset_linear, probe.offset_angular * 180.0 / M_PI,
                  1e3 * lf * params_.goal_linear, lf * params_.goal_angular * 180.0 / M_PI);
    return outcome_ = ServoOutcome::Stalled;
  }
  if (outcome_ == ServoOutcome::Stalled)
  {
    // floor_decides_: a start at the goal (start_floor_factor), or a noise-limited run (noise_settle),
    // at the goal's floor is converged
    floor_decides_ = false;
    const bool start_at_goal = params_.start_floor_factor > 0.0 && !regridded_ &&
                               first_ <= params_.start_floor_factor * probe.start &&
                               start_linear_ <= params_.start_linear && start_angular_ <= params_.start_angular;
    // Both clauses below need the goal itself, under the floor's rounding and noise, to say it is
    // within the tolerance: a feature whose step there says more cannot tell the goal from a point that
    // far away (hs on astronaut.png at 0.8 m: 5.6 mm, and a run from 2 mm settled 4.7 mm away)
    const bool resolves = offset_within(1.0);
    // at_floor_factor: the residual fell to the goal's own floor, under the desired image's light,
    // with a quiet camera: where the cost can tell, that is the goal
    const bool at_floor = params_.at_floor_factor > 0.0 && !noise_limited_ && relative_ <= kAtFloorFall &&
                          std::abs(probe.light_gain - 1.0) <= kSameLight && probe.camera_noise >= 0.0 &&
                          probe.camera_noise < params_.noise_min && floor_ratio_ <= params_.at_floor_factor &&
                          resolves;
    if ((start_at_goal && floor_ratio_ <= params_.floor_factor && resolves) ||
        (noise_limited_ && floor_ratio_ <= params_.noise_floor_factor) || at_floor)
    {
      reason_[0] = '\0';
      outcome_ = ServoOutcome::Converged;
    }
    else if (start_at_goal && floor_ratio_ <= params_.floor_factor)
      std::snprintf(reason_, sizeof(reason_),
                    "the motion settled at the goal's floor after a start near the goal, but the goal itself, under "
                    "the camera's rounding and noise, says %.3g mm and %.3g deg to go (the goal needs <= %.3g mm, "
                    "%.3g deg): this feature cannot tell the goal closer than that here",
                    1e3 * probe.offset_linear, probe.offset_angular * 180.0 / M_PI, 1e3 * params_.goal_linear,
                    params_.goal_angular * 180.0 / M_PI);
    return outcome_;
  }
  if (floor_ratio_ <= params_.floor_factor)
    return outcome_;
  std::snprintf(reason_, sizeof(reason_),
                "the motion settled with the residual %.3g times what the goal itself gives under this light with "
                "the camera's rounding and noise (the goal needs <= %.3g): a local minimum of the cost near the goal",
                floor_ratio_, params_.floor_factor);
  return outcome_ = ServoOutcome::Stalled;
}
}  // namespace hbvs
