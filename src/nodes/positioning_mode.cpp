// hbvs_servo, positioning mode: one image -> hbvs::PositioningLoop (feature, control law of eq. 15,
// the verdict) -> camera twist and robot command.
#include "servo_node.h"

namespace hbvs_ros
{
bool ServoNode::positioningStep(const cv::Mat& img, const std_msgs::Header& header, hbvs::Twist& v,
                                geometry_msgs::Twist& cmd)
{
  const State before = state_;
  try
  {
    loop_->step(img, depth_every_frame_ ? depth_ : cv::Mat());
  }
  catch (const std::exception& e)
  {
    fault(e.what(), header);
    return false;
  }
  const hbvs::LoopStep& s = loop_->last();
  result_ = loop_->result();
  const char* reason = loop_->monitor().reason();
  if (s.outcome == hbvs::ServoOutcome::Fault)
  {
    fault(std::string("feature ") + fparams_.type + ": " + reason, header);
    return false;
  }
  if (!s.solved)
  {
    fault("the control law has no solution for this image (no texture in view?)", header);
    return false;
  }
  if (s.refined)
    ROS_INFO("hbvs_servo: near the goal after %u iterations; going on with a %dx%d grid", iteration_,
             loop_->stageParams().grid_rows, loop_->stageParams().grid_cols);
  if (s.regridded)
    ROS_INFO("hbvs_servo: stalled after %u iterations; going on with a %dx%d grid", iteration_,
             loop_->stageParams().grid_rows, loop_->stageParams().grid_cols);
  if (s.returning)
    ROS_WARN("hbvs_servo: the view left the goal after the verdict; servoing back (hold: true)");
  // heading only (pioneer): the robot drives on, there is no goal pose to settle at
  if (params_.pioneer && s.outcome != hbvs::ServoOutcome::Running)
    loop_->restart();
  v = params_.pioneer ? s.law_v : s.v;
  std::string why;
  if (!toRobotCommand(v, header.frame_id, cmd, why))
  {
    fault(why, header);
    return false;
  }
  if (params_.pioneer || s.outcome == hbvs::ServoOutcome::Running)
  {
    ++iteration_;
    state_ = SERVOING;
    state_message_.clear();
    return true;
  }
  switch (s.outcome)
  {
    case hbvs::ServoOutcome::Converged:
      state_ = CONVERGED;
      break;
    case hbvs::ServoOutcome::AtGoal:
      state_ = AT_GOAL;
      break;
    case hbvs::ServoOutcome::Left:
      state_ = LEFT_GOAL;
      break;
    default:
      state_ = STALLED;
      break;
  }
  state_message_ = reason;
  if (state_ != before)
  {
    last_time_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    if (state_ == CONVERGED || state_ == AT_GOAL)
      ROS_INFO("hbvs_servo: %s after %u iterations: %s", hbvs::toString(s.outcome), iteration_, reason);
    else
      ROS_WARN("hbvs_servo: %s after %u iterations: %s", hbvs::toString(s.outcome), iteration_, reason);
  }
  publishZero();
  publishStatus(header, state_message_);
  return false;
}
}  // namespace hbvs_ros
