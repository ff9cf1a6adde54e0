// One positioning loop: image -> feature -> Levenberg-Marquardt law (eq. 15) -> camera twist, and
// the verdict (convergence.h). The node (hbvs_servo), the in-process simulation, the study and the
// tests all run this object, frame by frame. ROS-free; throws std::invalid_argument on bad input.
#pragma once

#include "hbvs/control_law.h"
#include "hbvs/convergence.h"
#include "hbvs/feature.h"

#include <memory>

namespace hbvs
{
/// What one frame of the loop gives.
struct LoopStep
{
  /// The twist to command, camera optical frame [m/s, rad/s]: zero at a verdict, a stall or a fault.
  Twist v = Twist::Zero();
  /// The law's own twist this frame (what v is before the verdict zeroes it; a heading-only robot
  /// that never stops uses it).
  Twist law_v = Twist::Zero();
  ServoOutcome outcome = ServoOutcome::Running;
  bool solved = true;      ///< false: the law's system was singular (no texture along a DoF), v zero
  bool near = false;       ///< the per-bin terms at the desired image made the twist (ControlParams::near_switch)
  bool witness = false;    ///< the witness was asked this frame
  bool refined = false;    ///< from the next frame on, the finer grid near the goal (FeatureParams::refine_rows)
  bool regridded = false;  ///< from the next frame on, a grid one cell finer after a stall (FeatureParams::stall_regrid)
  bool returning = false;  ///< the view left the goal after a verdict and the loop servoes back (ConvergenceParams::hold)
  double mu = 0.0;         ///< the damping used this frame
};

class PositioningLoop
{
public:
  /// Throws std::invalid_argument naming a bad parameter.
  PositioningLoop(const FeatureParams& feature, const ControlParams& control, const ConvergenceParams& rule,
                  const CameraIntrinsics& camera);
  /// The goal's image (the camera's size and type); restarts the run.
  void setDesired(const cv::Mat& desired);
  bool hasDesired() const { return !desired_.empty(); }
  const cv::Mat& desired() const { return desired_; }
  /// A new run from wherever the camera is: the configured grid, the law's state and the verdict reset.
  void restart();
  /// One frame. The image must be the camera's size and, for a colour feature, BGR.
  const LoopStep& step(const cv::Mat& image);
  /// The law's gain and damping (dynamic reconfigure); the damping starts over from the new mu.
  void setGain(double lambda, double mu);
  /// The scene's depth [m] (dynamic reconfigure): the features and the witness are rebuilt, the run goes on.
  void setDepth(double depth);

  const LoopStep& last() const { return step_; }
  const Feature& feature() const { return *active_; }
  const FeatureResult& result() const { return result_; }
  const ConvergenceMonitor& monitor() const { return monitor_; }
  /// The active feature's parameters (the configured ones until a refinement or a regrid).
  const FeatureParams& stageParams() const { return active_->params(); }
  const ControlParams& control() const { return control_; }
  int refines() const { return refined_ ? 1 : 0; }
  int regrids() const { return regridded_ ? 1 : 0; }

private:
  void build(const FeatureParams& p);

  FeatureParams configured_;
  ControlParams control_, law_;
  CameraIntrinsics camera_;
  std::unique_ptr<Feature> base_, stage_;  // the configured grid; a refined or regridded one
  Feature* active_ = nullptr;
  GoalWitness witness_;
  ConvergenceMonitor monitor_;
  AdaptiveDamping damping_;
  NearGoalSwitch near_;
  FeatureResult result_, scratch_;
  cv::Mat desired_;
  LoopStep step_;
  Vector6 offset_ = Vector6::Zero();
  bool refined_ = false, regridded_ = false;
  int near_frames_ = 0;  // consecutive frames whose Gauss-Newton step says the goal (refinement)
};
}  // namespace hbvs
