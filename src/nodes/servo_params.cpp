#include "servo_params.h"
#include "ros_utils.h"

namespace hbvs_ros
{
ServoParams readServoParams(const ros::NodeHandle& pnh)
{
  ServoParams p;
  hbvs::FeatureParams& f = p.feature;
  f.type = required<std::string>(pnh, "feature");
  f.bins = required<int>(pnh, "bins");
  f.grid_rows = required<int>(pnh, "grid_rows");
  f.grid_cols = required<int>(pnh, "grid_cols");
  f.cell_overlap = required<double>(pnh, "cell_overlap");
  f.depth = required<double>(pnh, "depth");
  f.interaction_depth = required<std::string>(pnh, "interaction_depth");
  f.blur_sigma = required<double>(pnh, "blur_sigma");
  f.pyramid_level = required<int>(pnh, "pyramid_level");
  f.parallel_cells = required<bool>(pnh, "parallel_cells");
  const std::string matrix = required<std::string>(pnh, "interaction_matrix");
  if (matrix != "current" && matrix != "esm" && matrix != "desired_bins")
    throw std::invalid_argument("parameter ~interaction_matrix = '" + matrix +
                                "': valid are current (the paper's), esm, desired_bins");
  f.esm = matrix == "esm";
  f.desired_bins = matrix == "desired_bins";
  f.hellinger = required<bool>(pnh, "hellinger");
  f.hellinger_epsilon = required<double>(pnh, "hellinger_epsilon");
  f.hs_saturation_low = required<double>(pnh, "hs_saturation_low");
  f.hs_synth_hue_origin = required<double>(pnh, "hs_synth_hue_origin");
  f.hs_saturation_high = required<double>(pnh, "hs_saturation_high");
  f.hs_dark = required<double>(pnh, "hs_dark");
  f.hs_achromatic = required<bool>(pnh, "hs_achromatic");
  f.hs_synth_dark = required<double>(pnh, "hs_synth_dark");
  f.hs_synth_hue_fade = required<double>(pnh, "hs_synth_hue_fade");
  f.robust = required<std::string>(pnh, "robust");
  f.robust_c = required<double>(pnh, "robust_c");
  f.robust_engage = required<double>(pnh, "robust_engage");
  f.robust_release = required<double>(pnh, "robust_release");
  f.stall_regrid = required<int>(pnh, "stall_regrid");
  f.refine_rows = required<int>(pnh, "refine_rows");
  f.refine_cols = required<int>(pnh, "refine_cols");
  f.refine_light = required<double>(pnh, "refine_light");
  f.blur_scale = required<double>(pnh, "blur_scale");
  f.relight = required<double>(pnh, "relight");
  f.hog_min_gradient = required<double>(pnh, "hog_min_gradient");
  f.hog_relative_gradient = required<double>(pnh, "hog_relative_gradient");
  hbvs::ControlParams& c = p.control;
  c.lambda = required<double>(pnh, "gain");
  c.mu = required<double>(pnh, "mu");
  c.max_linear = required<double>(pnh, "max_linear");
  c.max_angular = required<double>(pnh, "max_angular");
  c.trust_angular = required<double>(pnh, "trust_angular");
  const std::string damping = required<std::string>(pnh, "damping");
  if (damping != "fixed" && damping != "adaptive")
    throw std::invalid_argument("parameter ~damping = '" + damping + "': valid are fixed (the paper's law), adaptive");
  c.damping.adaptive = damping == "adaptive";
  c.damping.engage = required<double>(pnh, "damping_engage");
  c.damping.mu_min = required<double>(pnh, "mu_min");
  c.damping.mu_max = required<double>(pnh, "mu_max");
  c.damping.decrease = required<double>(pnh, "mu_decrease");
  c.damping.increase = required<double>(pnh, "mu_increase");
  c.damping.rise = required<bool>(pnh, "damping_rise");
  c.near_switch = required<double>(pnh, "near_switch");
  c.near_release = required<double>(pnh, "near_release");
  c.near_step_switch = required<double>(pnh, "near_step_switch");
  c.near_linear = required<double>(pnh, "near_linear");
  c.near_angular = required<double>(pnh, "near_angular");
  const std::string law = required<std::string>(pnh, "law");
  if (law != "hbvs" && law != "paper")
    throw std::invalid_argument("parameter ~law = '" + law + "': valid are hbvs (the parameters as set), paper (the "
                                "paper's literal law: hbvs::usePaperLaw)");
  if (law == "paper")
    hbvs::usePaperLaw(f, c);
  const std::string robot = required<std::string>(pnh, "robot");
  if (robot != "gantry" && robot != "pioneer")
    throw std::invalid_argument("parameter ~robot = '" + robot + "': valid are gantry, pioneer");
  p.pioneer = robot == "pioneer";
  if (p.pioneer)
  {
    // Only the rotation about the camera's vertical axis is commanded (paper, V-C; path mode has
    // its own law, hbvs::PathFollower).
    c.dof_mask = {false, false, false, false, true, false};
  }
  f.validate();
  c.validate();

  hbvs::ConvergenceParams& m = p.convergence;
  m.tolerance_linear = required<double>(pnh, "tolerance_linear");
  m.tolerance_angular = required<double>(pnh, "tolerance_angular");
  m.window = required<int>(pnh, "verdict_frames");
  m.settled_linear = required<double>(pnh, "settled_linear");
  m.settled_angular = required<double>(pnh, "settled_angular");
  m.min_valid_fraction = required<double>(pnh, "min_valid_fraction");
  m.hold = required<bool>(pnh, "hold");
  m.validate();

  p.limits.max_linear_acceleration = required<double>(pnh, "max_linear_acceleration");
  p.limits.max_angular_acceleration = required<double>(pnh, "max_angular_acceleration");
  p.limits.ramp_time = required<double>(pnh, "ramp_time");
  p.limits.validate();

  p.output_frame = required<std::string>(pnh, "output_frame");
  p.base_frame = required<std::string>(pnh, "base_frame");
  p.image_timeout = required<double>(pnh, "image_timeout");
  requireRange("image_timeout", p.image_timeout, 0.01, 3600.0);
  p.autostart = required<bool>(pnh, "autostart");
  p.desired_image = required<std::string>(pnh, "desired_image");
  p.desired_frames = required<int>(pnh, "desired_frames");
  requireRange("desired_frames", p.desired_frames, 1, 100);
  p.keyframes = required<std::string>(pnh, "keyframes");

  hbvs::PathParams& k = p.path;
  k.forward_speed = required<double>(pnh, "forward_speed");
  k.min_time = required<double>(pnh, "keyframe_min_time");
  k.max_time = required<double>(pnh, "keyframe_max_time");
  k.switch_ratio = required<double>(pnh, "keyframe_switch_ratio");
  k.end_time = required<double>(pnh, "keyframe_end_time");
  k.min_yaw_confidence = required<double>(pnh, "keyframe_min_yaw_confidence");
  k.lookahead = required<double>(pnh, "keyframe_lookahead");
  k.lost_confidence = required<double>(pnh, "keyframe_lost_confidence");
  k.decision_cells = required<double>(pnh, "keyframe_decision_cells");
  k.feedforward = required<bool>(pnh, "keyframe_feedforward");
  k.compensate_forward = required<bool>(pnh, "keyframe_compensate_forward");
  k.recording_speed = required<double>(pnh, "recording_speed");
  try
  {
    k.validate();
  }
  catch (const std::invalid_argument& e)
  {
    throw std::invalid_argument(std::string("path mode (keyframe_* / recording_speed / forward_speed): ") + e.what());
  }
  if (!p.keyframes.empty() && f.interaction_depth != "constant")
    throw std::invalid_argument("parameter ~interaction_depth = " + f.interaction_depth +
                                ": path mode (~keyframes) uses the constant ~depth; set interaction_depth constant");
  if (!p.keyframes.empty() && !p.pioneer)
    throw std::invalid_argument("parameter ~keyframes: path mode drives a unicycle, set ~robot to pioneer");
  return p;
}
}  // namespace hbvs_ros
