#include "hbvs/positioning_loop.h"

#include <cmath>
#include <stdexcept>

namespace hbvs
{
namespace
{
/// The loop goes on with the finer grid (FeatureParams::refine_rows) once the undamped Gauss-Newton
/// step's mean over this many frames says the verdict's tolerance: single frames jitter with the image.
constexpr int kRefineFrames = 10;

double ratio(double a, double b)
{
  return b > 0.0 && a > 0.0 && std::isfinite(a / b) ? a / b : 1.0;
}
}  // namespace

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
  control.saturation_damping = false;
  control.model_memory = 0.0;
  control.near_switch = 0.0;
  control.near_linear = control.near_angular = 0.0;
}

PositioningLoop::PositioningLoop(const FeatureParams& feature, const ControlParams& control,
                                 const ConvergenceParams& rule, const CameraIntrinsics& camera)
  : configured_(feature), control_(control), camera_(camera), monitor_(rule), damping_(control.damping), near_(control)
{
  control_.validate();
  law_ = control_;
  build(feature);
  restart();
}

void PositioningLoop::giveDepths(Feature& f) const
{
  if (configured_.interaction_depth == "constant")
    return;
  f.setDepth(desired_depth_, true);  // the desired image's per-bin terms
  if (configured_.interaction_depth == "desired")
    f.setDepth(desired_depth_);
  else if (!depth_now_.empty())
    f.setDepth(depth_now_);  // current: this frame's, when a stage is built within a frame
}

std::unique_ptr<Feature> PositioningLoop::makeFeature(const FeatureParams& p) const
{
  std::unique_ptr<Feature> f = Feature::create(p, camera_);
  giveDepths(*f);
  if (!desired_.empty())
    f->setDesired(desired_);
  return f;
}

void PositioningLoop::build(const FeatureParams& p)
{
  base_ = makeFeature(p);
  witness_ = GoalWitness(camera_, p.depth);
  if (!desired_.empty())
    witness_.setDesired(desired_);
  active_ = base_.get();
  stage_.reset();
}

void PositioningLoop::setDesired(const cv::Mat& desired, const cv::Mat& depth)
{
  if (desired.cols != camera_.width || desired.rows != camera_.height)
    throw std::invalid_argument("the desired image is " + std::to_string(desired.cols) + "x" +
                                std::to_string(desired.rows) + ", the camera " + std::to_string(camera_.width) + "x" +
                                std::to_string(camera_.height));
  if (configured_.interaction_depth != "constant")
  {
    if (depth.empty())
      throw std::invalid_argument("interaction_depth " + configured_.interaction_depth +
                                  " needs the desired image's depth image");
    depth.copyTo(desired_depth_);  // checked by the feature (type, size)
  }
  giveDepths(*base_);
  base_->setDesired(desired);
  witness_.setDesired(desired);
  desired.copyTo(desired_);
  restart();
}

void PositioningLoop::restart()
{
  if (stage_)
  {
    stage_.reset();
    active_ = base_.get();
  }
  base_->restart();  // the robust weights' engagement starts over (FeatureParams::robust_engage)
  refined_ = regridded_ = resting_ = false;
  near_frames_ = 0;
  excess_ = 1.0;
  monitor_.reset();
  damping_.reset(control_.mu);
  near_.reset();
  step_ = LoopStep();
}

void PositioningLoop::setGain(double lambda, double mu)
{
  ControlParams c = control_;
  c.lambda = lambda;
  c.mu = mu;
  c.validate();
  control_ = c;
  law_ = control_;
  damping_.reset(mu);
}

void PositioningLoop::setDepth(double depth)
{
  FeatureParams p = configured_;
  p.depth = depth;
  p.validate();
  configured_ = p;
  FeatureParams stage = active_->params();
  stage.depth = depth;
  const bool staged = stage_ != nullptr;
  build(p);
  if (staged)
  {
    stage_ = makeFeature(stage);
    active_ = stage_.get();
  }
}

const LoopStep& PositioningLoop::step(const cv::Mat& image, const cv::Mat& depth)
{
  if (desired_.empty())
    throw std::invalid_argument("no desired image");
  if (configured_.interaction_depth == "current")
  {
    if (depth.empty())
      throw std::invalid_argument("interaction_depth current needs each image's depth image");
    depth_now_ = depth;
    active_->setDepth(depth);
  }
  const ServoOutcome before = monitor_.outcome();
  step_.refined = step_.regridded = step_.returning = step_.witness = step_.polishing = false;
  step_.v.setZero();
  step_.law_v.setZero();
  active_->compute(image, result_);
  const double valid = active_->size() > 0 ? static_cast<double>(result_.valid_cells) / active_->size() : 0.0;
  const DofMask& mask = control_.dof_mask;
  if (before == ServoOutcome::Stalled || before == ServoOutcome::Left)
  {
    step_.outcome = before;  // final until restart(): zero twist
    return step_;
  }
  const bool holding = before == ServoOutcome::Converged || before == ServoOutcome::AtGoal;
  // converged with the twist not yet settled: the law goes on (ServoOutcome::Converged is the camera's
  // place, within the tolerance; the law takes it closer, then rests)
  const bool polish = before == ServoOutcome::Converged && !resting_;
  if (!holding || polish)
  {
    law_.mu = damping_.update(result_.residual);
    step_.mu = law_.mu;
    step_.near = near_.update(result_);
    bool solved = false;
    const Matrix6& H = step_.near ? result_.H_near : result_.H;
    const Vector6& g = step_.near ? result_.g_near : result_.g;
    // ControlParams::model_memory: while the limits bind, the model is averaged over the frames (the
    // same terms only: a switch of them, or of the grid, starts it over)
    const double keep = excess_ > 1.0 ? control_.model_memory : 0.0;
    if (keep > 0.0 && model_near_ == step_.near && H.allFinite() && g.allFinite())
    {
      H_model_ = keep * H_model_ + (1.0 - keep) * H;
      g_model_ = keep * g_model_ + (1.0 - keep) * g;
    }
    else
    {
      H_model_ = H;
      g_model_ = g;
    }
    model_near_ = step_.near;
    step_.law_v = computeVelocity(H_model_, g_model_, law_, &solved, &excess_);
    step_.solved = (solved || result_.g.squaredNorm() == 0.0) && step_.law_v.allFinite();
    if (!step_.law_v.allFinite())
      step_.law_v.setZero();
  }
  // the witness, where the verdict needs it: the twist nearly settled, or a verdict holding
  const bool ask = monitor_.wantsWitness();
  bool seen = true;
  if (ask)
    seen = witness_.estimate(image, mask, offset_);
  step_.witness = ask;
  step_.outcome = monitor_.update(step_.law_v, result_.residual, valid, ask ? &offset_ : nullptr, seen,
                                  witness_.sigmaLinear(), witness_.sigmaAngular());
  if (step_.outcome == ServoOutcome::Left && monitor_.params().hold)
  {
    // the view left the goal after a verdict: servo back, from the configured grid
    restart();
    step_.returning = true;
    step_.outcome = ServoOutcome::Running;
    return step_;
  }
  const FeatureParams& live = active_->params();
  if (step_.outcome == ServoOutcome::Stalled && !regridded_ && live.stall_regrid)
  {
    // FeatureParams::stall_regrid: once, go on from here with a grid one cell finer each way (a false
    // minimum of one grid's cost is seldom another's)
    regridded_ = true;
    auto f = makeFeature(stallRegrid(live));
    stage_ = std::move(f);
    active_ = stage_.get();
    monitor_.reset();
    damping_.reset(control_.mu);
    near_.reset();
    near_frames_ = 0;
    excess_ = 1.0;
    step_.regridded = true;
    step_.outcome = ServoOutcome::Running;
    return step_;
  }
  resting_ = resting_ || ((step_.outcome == ServoOutcome::Converged || step_.outcome == ServoOutcome::AtGoal) &&
                          monitor_.settled());
  step_.polishing = step_.outcome == ServoOutcome::Converged && !resting_ && step_.solved;
  if ((step_.outcome == ServoOutcome::Running && step_.solved) || step_.polishing)
    step_.v = step_.law_v;
  if (holding || step_.outcome != ServoOutcome::Running)
    return step_;
  // FeatureParams::refine_rows, refine_cols: near the goal, once, go on with a finer grid
  if (!refined_ && live.refines())
  {
    const Vector6 dr = result_.has_near ? gaussNewtonStep(result_.H_near, result_.g_near, mask)
                                        : gaussNewtonStep(result_.H, result_.g, mask);
    const ConvergenceParams& rule = monitor_.params();
    // the step's mean over the last kRefineFrames frames (single frames jitter with the image)
    step_ring_[near_frames_ % kRefineFrames] = dr.allFinite() ? dr : Vector6::Constant(1e9);
    ++near_frames_;
    Vector6 mean = Vector6::Zero();
    for (int i = 0; i < kRefineFrames; ++i)
      mean += step_ring_[i] / kRefineFrames;
    const bool near = near_frames_ >= kRefineFrames && mean.head<3>().norm() <= rule.tolerance_linear &&
                      mean.tail<3>().norm() <= rule.tolerance_angular;
    if (near && std::abs(lightGain(desired_, image) - 1.0) <= live.refine_light)
    {
      refined_ = true;
      auto fine = makeFeature(refineGrid(live));
      fine->compute(image, scratch_);
      // the law's references carry over in the finer grid's units
      damping_.rescale(ratio(scratch_.residual, result_.residual));
      near_.rescale(ratio(scratch_.cost, result_.cost));
      stage_ = std::move(fine);
      active_ = stage_.get();
      excess_ = 1.0;
      monitor_.restartWindow();
      step_.refined = true;
    }
  }
  return step_;
}
}  // namespace hbvs
