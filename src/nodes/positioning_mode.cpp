// hbvs_servo, positioning mode: one image -> hbvs::PositioningLoop (feature, control law of eq. 15,
// the verdict) -> camera twist and robot command.
#include "servo_mode.h"
#include "servo_node.h"

namespace hbvs_ros
{
void PositioningMode::prepare()
{
  if (!dirty_ && loop_)
    return;
  const cv::Mat& desired = node_.desired_;
  const hbvs::CameraIntrinsics& camera = node_.intrinsics_;
  if (!desired.empty() && (desired.cols != camera.width || desired.rows != camera.height))
    throw std::invalid_argument("the desired image is " + std::to_string(desired.cols) + "x" +
                                std::to_string(desired.rows) + " but camera_info now says " +
                                std::to_string(camera.width) + "x" + std::to_string(camera.height) +
                                ": set a desired image taken with this camera (~set_desired_image)");
  auto loop = std::make_unique<hbvs::PositioningLoop>(node_.fparams_, node_.cparams_, node_.params_.convergence, camera);
  if (!desired.empty())
    loop->setDesired(desired, node_.desired_depth_);
  loop_ = std::move(loop);  // only once it is complete: a failure leaves it to be rebuilt next time
  dirty_ = false;
}

void PositioningMode::restart()
{
  if (loop_)
    loop_->restart();  // the configured grid, the law's state and the verdict start over
}

void PositioningMode::setControl(const hbvs::ControlParams& control)
{
  if (loop_)
    loop_->setGain(control.lambda, control.mu);
}

void PositioningMode::setFeature(const hbvs::FeatureParams& feature)
{
  if (loop_)
    loop_->setDepth(feature.depth);  // the run goes on, with the grid it has
}

void PositioningMode::status(hbvs::ServoStatus& s) const
{
  s.keyframe_index = -1;
  s.keyframe_match = -1;
  if (!loop_)
    return;
  const hbvs::ConvergenceMonitor& m = loop_->monitor();
  s.offset_linear = m.offsetLinear();
  s.offset_angular = m.offsetAngular();
  s.delta_linear = m.deltaLinear();
  s.delta_angular = m.deltaAngular();
}

bool PositioningMode::step(const cv::Mat& img, const std_msgs::Header& header, hbvs::Twist& v, geometry_msgs::Twist& cmd)
{
  ServoNode& n = node_;
  using State = ServoNode::State;
  const State before = n.state_;
  try
  {
    loop_->step(img, n.depth_every_frame_ ? n.depth_ : cv::Mat());
  }
  catch (const std::exception& e)
  {
    n.fault(e.what(), header);
    return false;
  }
  const hbvs::LoopStep& s = loop_->last();
  n.result_ = loop_->result();
  const char* reason = loop_->monitor().reason();
  if (s.outcome == hbvs::ServoOutcome::Fault)
  {
    n.fault(std::string("feature ") + n.fparams_.type + ": " + reason, header);
    return false;
  }
  if (!s.solved)
  {
    n.fault("the control law has no solution for this image (no texture in view?)", header);
    return false;
  }
  if (s.refined)
    ROS_INFO("hbvs_servo: near the goal after %u iterations; going on with a %dx%d grid", n.iteration_,
             loop_->stageParams().grid_rows, loop_->stageParams().grid_cols);
  if (s.regridded)
    ROS_INFO("hbvs_servo: stalled after %u iterations; going on with a %dx%d grid", n.iteration_,
             loop_->stageParams().grid_rows, loop_->stageParams().grid_cols);
  if (s.returning)
    ROS_WARN("hbvs_servo: the view left the goal after the verdict; servoing back (hold: true)");
  // heading only (pioneer): the robot drives on, there is no goal pose to settle at
  if (n.params_.pioneer && s.outcome != hbvs::ServoOutcome::Running)
    loop_->restart();
  v = n.params_.pioneer ? s.law_v : s.v;
  std::string why;
  if (!n.toRobotCommand(v, header.frame_id, cmd, why))
  {
    n.fault(why, header);
    return false;
  }
  if (n.params_.pioneer || s.outcome == hbvs::ServoOutcome::Running)
  {
    ++n.iteration_;
    n.state_ = ServoNode::SERVOING;
    n.state_message_.clear();
    return true;
  }
  switch (s.outcome)
  {
    case hbvs::ServoOutcome::Converged:
      n.state_ = ServoNode::CONVERGED;
      break;
    case hbvs::ServoOutcome::AtGoal:
      n.state_ = ServoNode::AT_GOAL;
      break;
    case hbvs::ServoOutcome::Left:
      n.state_ = ServoNode::LEFT_GOAL;
      break;
    default:
      n.state_ = ServoNode::STALLED;
      break;
  }
  n.state_message_ = reason;
  if (n.state_ != before)
  {
    n.last_time_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - n.t0_).count();
    if (n.state_ == ServoNode::CONVERGED || n.state_ == ServoNode::AT_GOAL)
      ROS_INFO("hbvs_servo: %s after %u iterations: %s", hbvs::toString(s.outcome), n.iteration_, reason);
    else
      ROS_WARN("hbvs_servo: %s after %u iterations: %s", hbvs::toString(s.outcome), n.iteration_, reason);
  }
  if (s.polishing)
  {
    // converged: the camera is within the tolerance; the law's twist goes on until it settles, then zero
    ++n.iteration_;
    return true;
  }
  n.publishZero();
  n.publishStatus(header, n.state_message_);
  return false;
}
}  // namespace hbvs_ros
