// hbvs_servo, positioning mode: one image -> feature, control law (eq. 15), the one convergence
// rule (hbvs::ConvergenceMonitor) -> camera twist and robot command.
#include "servo_node.h"

namespace hbvs_ros
{
bool ServoNode::positioningStep(const cv::Mat& img, const std_msgs::Header& header, hbvs::Twist& v,
                                geometry_msgs::Twist& cmd)
{
  try
  {
    if (iteration_ == 0)
    {
      // the camera's noise for the rule (noise_settle, the goal's floor): measured while it was still
      floor_.still_noise = stillNoise();
      still_previous_.release();  // the next still frames pair among themselves
      still_count_ = 0;
      if (floor_.still_noise >= 0.0)
        ROS_INFO("hbvs_servo: camera noise %.2f gray levels (%s)", floor_.still_noise,
                 params_.convergence.camera_noise >= 0.0 ? "camera_noise" : "measured on the still frames before the start");
      else
        ROS_INFO("hbvs_servo: camera noise unknown (no two still frames before the start): measured at a verdict");
    }
    feature_->compute(img, result_);
    bool solved = false;
    hbvs::ControlParams law = cparams_.forFeature(fparams_.type);
    law.mu = damping_.update(result_.residual);
    const bool near = near_.update(result_);
    // ConvergenceParams::goal_gain: the gain's factor while the window's step says the goal
    v = monitor_.gainFactor() *
        hbvs::computeVelocity(near ? result_.H_near : result_.H, near ? result_.g_near : result_.g, law, &solved);
    monitor_.update(result_, v, cparams_.dof_mask);
    hbvs::ServoOutcome outcome = hbvs::confirmAtGoal(monitor_, *feature_, desired_, img, floor_, &law);
    if (coarse_ || finer_)
      outcome = hbvs::confirmOnSecondGrid(monitor_, coarse_ ? *coarse_ : *finer_, coarse_ != nullptr, img, fine_first_,
                                          cparams_.dof_mask);
    if (outcome == hbvs::ServoOutcome::Fault)
      throw std::invalid_argument(std::string("feature ") + fparams_.type + ": " + monitor_.reason());
    if (!solved || !v.allFinite())
      throw std::invalid_argument("the control law has no solution for this image (no texture in view?)");
  }
  catch (const std::exception& e)
  {
    fault(e.what(), header);
    return false;
  }
  std::string why;
  if (!toRobotCommand(v, header.frame_id, cmd, why))
  {
    fault(why, header);
    return false;
  }
  ++iteration_;
  state_ = SERVOING;
  if (params_.pioneer)
    return true;  // heading only: the robot drives on, there is no goal pose to settle at
  const hbvs::FeatureParams& live = feature_->params();
  if (hbvs::refineNow(monitor_, live, refined_, desired_, img))
  {
    // FeatureParams::refine_rows, refine_cols: near the goal, once, go on from here with a finer grid.
    refined_ = true;  // also when it fails: the run goes on with the grid it has
    try
    {
      const hbvs::FeatureParams fine = hbvs::refineGrid(live);
      auto f = hbvs::Feature::create(fine, intrinsics_);
      f->setDesired(desired_);
      hbvs::continueOnFinerGrid(*f, img, result_, fine_first_, monitor_, damping_, near_);
      coarse_ = std::move(feature_);  // its step confirms the finer grid's verdict (confirmOnSecondGrid)
      feature_ = std::move(f);
      finer_.reset();
      stage_params_ = fine;
      ROS_INFO("hbvs_servo: near the goal after %u iterations; going on with a %dx%d grid", iteration_,
               fine.grid_rows, fine.grid_cols);
      return true;
    }
    catch (const std::exception& e)
    {
      ROS_WARN("hbvs_servo: cannot go on with a finer grid near the goal (%s)", e.what());
    }
  }
  if (monitor_.regridAfterStall(live.effectiveStallRegrid(), regridded_))
  {
    // FeatureParams::stall_regrid: once, go on from here with a grid one cell finer each way.
    const std::string why = monitor_.reason();
    const hbvs::FeatureParams before = stage_params_;
    regridded_ = true;
    try
    {
      stage_params_ = hbvs::stallRegrid(live);
      rebuildFeature();
      monitor_.restartAfterRegrid();
      damping_.reset(cparams_.mu);
      ROS_INFO("hbvs_servo: stalled after %u iterations (%s); going on with a %dx%d grid", iteration_, why.c_str(),
               stage_params_.grid_rows, stage_params_.grid_cols);
      return true;
    }
    catch (const std::exception& e)
    {
      regridded_ = false;
      stage_params_ = before;
      ROS_WARN("hbvs_servo: cannot go on with a finer grid after the stall (%s)", e.what());
    }
  }
  const hbvs::ServoOutcome outcome = monitor_.outcome();
  if (outcome != hbvs::ServoOutcome::Converged && outcome != hbvs::ServoOutcome::Stalled)
    return true;
  if (outcome == hbvs::ServoOutcome::Converged)
  {
    state_ = CONVERGED;
    state_message_.clear();
    ROS_INFO("hbvs_servo: converged after %u iterations (cost %.3g, %.0f %% of the residual unexplained)",
             iteration_, result_.cost, 100.0 * monitor_.unexplained());
  }
  else
  {
    state_ = STALLED;
    state_message_ = std::string("stalled: ") + monitor_.reason();
    ROS_WARN("hbvs_servo: %s, after %u iterations (cost %.3g)", state_message_.c_str(), iteration_, result_.cost);
  }
  publishZero();
  last_time_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  publishStatus(header, state_message_);
  return false;
}
}  // namespace hbvs_ros
