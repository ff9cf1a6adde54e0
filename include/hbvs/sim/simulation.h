// In-process closed loop: renderer + feature + control law + free-flying camera. Used by the
// tests, the convergence study and the benchmark; no ROS.
#pragma once

#include "hbvs/positioning_loop.h"
#include "hbvs/path_follower.h"
#include "hbvs/sim/kinematics.h"
#include "hbvs/sim/renderer.h"
#include "hbvs/se3.h"

#include <string>
#include <vector>

namespace hbvs
{
struct PositioningParams
{
  int max_iterations = 400;
  double dt = 1.0 / 30.0;  ///< control period [s]
  int image_type = -1;     ///< render type; -1: CV_8UC3 for colour features, CV_8UC1 otherwise
  /// Applied to the current images; the desired image, a frame of the same camera, has its noise
  /// (noise_sigma, its own draws) but not the light's change or the occluder.
  ImageEffects effects;
  unsigned seed = 1;       ///< noise seed
  /// The verdict (the node's); it decides `outcome` at every iteration.
  ConvergenceParams convergence;
  /// Stop at the first verdict, stall or fault (false: run max_iterations, the verdict re-evaluated
  /// every frame as the node does).
  bool stop_when_settled = false;
  bool record = false;  ///< keep per-iteration velocity, cost and pose error
  /// The desired image is the mean of this many frames of the still camera at the goal (the node's
  /// `desired_frames`): a camera's noise in the desired image moves the cost's minimum itself. >= 1.
  int desired_frames = 8;
  /// Which renderer makes the images (makeRenderer): "raster" (hbvs's own) or "warp" (OpenCV's
  /// warpPerspective of each plane's homography, an independent image path).
  std::string renderer = "raster";
  /// What the robot's controller accepts (config/servo.yaml's command limits), applied to every command.
  CommandLimits limits;
  /// The robot (VelocityResponse): frames between an image and its command taking effect, and the
  /// velocity's first-order time constant [s]. 0, 0: the lockstep loop's instant, exact response.
  int latency_frames = 0;
  double velocity_time_constant = 0.0;
  /// What the RGB-D camera makes of the renderer's exact depth images, desired and current (its
  /// noise and holes; its own draws, so the images are those without it).
  DepthEffects depth_camera;
};

/// How smooth a run's commands were: per component (Twist order), the sign reversals between
/// excursions beyond `threshold` (10 % of the saturation: a reversal is a swing from beyond
/// +threshold to beyond -threshold, or back), and the largest change from one frame to the next
/// (the first from rest).
struct SmoothnessMeter
{
  /// threshold_linear [m/s], threshold_angular [rad/s], > 0.
  SmoothnessMeter(double threshold_linear, double threshold_angular);
  /// For a law saturated at max_linear / max_angular: 10 % of them (0: 0.01 m/s, 0.03 rad/s).
  static SmoothnessMeter forSaturation(double max_linear, double max_angular);
  void add(const Twist& command);
  int reversals[6] = {0, 0, 0, 0, 0, 0};
  double max_change[6] = {0, 0, 0, 0, 0, 0};  ///< [m/s, rad/s] per frame
  int maxReversals() const;                   ///< over the components
  double maxChangeLinear() const;             ///< the largest of max_change[0..2] [m/s]
  double maxChangeAngular() const;            ///< the largest of max_change[3..5] [rad/s]

private:
  double threshold_[2];
  int sign_[6] = {0, 0, 0, 0, 0, 0};
  Twist previous_ = Twist::Zero();  // the robot starts at rest
};

struct PositioningResult
{
  int iterations = 0;
  PoseError final_error;
  PoseError initial_error;
  bool diverged = false;            ///< the law had no solution, or the plane left the view
  ServoOutcome outcome = ServoOutcome::Running;  ///< the verdict at the last iteration
  std::string reason;               ///< the verdict's reason
  double witness_linear = 0.0;      ///< the witness's offset at its last frame [m] ...
  double witness_angular = 0.0;     ///< ... and [rad]
  double delta_linear = 0.0;        ///< the largest offset of the verdict's window [m] ...
  double delta_angular = 0.0;       ///< ... and [rad]
  /// The first iteration from which the camera stayed within the verdict's tolerance (ground truth) to
  /// the end; -1 if it ended outside: iterations - entered is how long the verdict took.
  int entered = -1;
  /// The iteration of the first verdict (converged, at_goal, stalled, left_goal; -1: none), and the
  /// camera's error there (ground truth): a converged run goes on until its twist settles
  /// (LoopStep::polishing), so `iterations` and final_error are where it came to rest.
  int verdict_at = -1;
  PoseError verdict_error;
  int refines = 0;                  ///< times the loop went on with a finer grid near the goal (refine_rows, refine_cols)
  int regrids = 0;                  ///< times the loop went on with a finer grid after a stall (stall_regrid)
  /// The commands' smoothness (10 % of the control's saturation), every iteration.
  SmoothnessMeter smoothness = SmoothnessMeter::forSaturation(0.0, 0.0);
  std::vector<double> costs;        ///< per iteration (record)
  std::vector<double> mus;          ///< the damping used, per iteration (record)
  std::vector<double> residuals;    ///< e^T e, per iteration (record)
  std::vector<double> witness_linears;   ///< the witness's offset [m], -1 where not asked (record)
  std::vector<double> witness_angulars;  ///< ... [rad]
  std::vector<ServoOutcome> outcomes;    ///< per iteration (record)
  std::vector<int> valid_cells;     ///< FeatureResult::valid_cells, per iteration (record)
  std::vector<Twist> velocities;    ///< per iteration (record)
  std::vector<PoseError> errors;    ///< per iteration (record)
};

/// Servoes a camera from `start` to the image seen at `desired` (both T_world_camera) with one
/// PositioningLoop of `feature` and `control`.
PositioningResult runPositioning(const Scene& scene, const CameraIntrinsics& cam, const FeatureParams& feature,
                                 const ControlParams& control, const Pose& desired, const Pose& start,
                                 const PositioningParams& params);
/// A stretch of a scripted unicycle path: `length` [m] of arc at constant `curvature` [1/m]
/// (positive: turning left).
struct PathSegment
{
  double length = 0.0;
  double curvature = 0.0;
};

/// Base pose on the ground plane: x, y [m], yaw [rad].
using BasePose2 = Eigen::Vector3d;

/// A scripted drive: where it starts and its stretches.
struct ScriptedPath
{
  BasePose2 origin = BasePose2::Zero();
  std::vector<PathSegment> segments;
};

/// The scripted drive `name` of a scene YAML's `paths:` block
///   paths:
///     turn: {origin: [x, y, yaw_deg], segments: [[length, curvature], ...]}   # [m], [1/m]
/// Throws std::invalid_argument naming the file and what is missing.
ScriptedPath loadScenePath(const std::string& yaml_path, const std::string& name);

/// What driving a scripted path records.
struct RecordedPath
{
  std::vector<cv::Mat> keyframes;          ///< images sampled at the key-frame rate
  std::vector<double> keyframe_stamps;     ///< [s] since the start
  std::vector<BasePose2> keyframe_poses;   ///< base poses at the key-frames
  std::vector<BasePose2> trajectory;       ///< base pose at every frame
};

/// Drives a UnicycleRobot from `start` along `segments` at `speed` [m/s], rendering at `rate` [Hz]
/// (type as Renderer::render), and samples key-frames as scripts/hbvs_keyframes.py does: the
/// first image, then each first image at least 1/keyframe_rate after the previous key-frame, and
/// with `include_last` (hbvs_keyframes.py --last) the last image, replacing the last sampled
/// key-frame when that one is less than half a period before it. `keyframe_change` in (0, 1): also each
/// image whose match with the last key-frame (PlaceMatch::confidence) has fallen below it, where the view
/// changes fast (KeyframeSelector), but no sooner than `keyframe_min_gap` [s] after the last (the follower's
/// keyframe_min_time: it spends at least that long on a key-frame); 0: the rate alone.
RecordedPath recordPath(const Scene& scene, const CameraIntrinsics& cam, const Pose& T_base_cam,
                        const std::vector<PathSegment>& segments, const BasePose2& start, double speed, double rate,
                        double keyframe_rate, int image_type, bool include_last = false, double keyframe_change = 0.0,
                        double keyframe_min_gap = 0.0);

struct PathFollowingParams
{
  double rate = 10.0;     ///< control rate [Hz]
  int image_type = CV_8UC1;
  ImageEffects effects;   ///< applied to the followed images (the key-frames are clean)
  unsigned seed = 1;
  int max_steps = 5000;
  /// A view off the path: on frames [other_from, other_to) the camera sees this scene instead (a
  /// lost robot: it must stop); nullptr: never.
  const Scene* other_scene = nullptr;
  int other_from = 0, other_to = 0;
  /// A kidnapped robot: at frame kidnap_at (-1: never) the base is moved to kidnap_to.
  int kidnap_at = -1;
  BasePose2 kidnap_to = BasePose2::Zero();
  /// >= 0: the light changes along the route, linearly from effects.illumination where the recording
  /// starts to this where it ends, at the recorded point nearest the base (the light of a place).
  double illumination_end = -1.0;
};

struct PathFollowingResult
{
  std::vector<BasePose2> trajectory;  ///< base pose at every frame
  std::vector<int> keyframes;         ///< current key-frame after every frame
  std::vector<double> angular;        ///< commanded yaw rate at every frame [rad/s]
  std::vector<double> costs;          ///< decision cost against the current key-frame at every frame
  std::vector<double> next_costs;     ///< decision cost against the next key-frame at every frame (0 at the last)
  bool finished = false;              ///< the follower reached the last key-frame and stopped
  bool in_order = true;               ///< the key-frame index never skipped or went back (from where it was first located, and after each re-location)
  std::vector<char> lost;             ///< the follower was lost at every frame (PathCommand::lost)
  std::vector<PlaceMatch> matches;    ///< the view's match at every frame (PathCommand::match)
  int located_at = -1;                ///< the first frame the follower knew its place (-1: never)
  int reached = 0;                    ///< highest key-frame index reached + 1
  double final_position_error = 0.0;  ///< [m] base position at the end vs the recorded end
  double max_lateral_deviation = 0.0; ///< [m] largest distance from the recorded trajectory
  std::string error;                  ///< why the follower stopped early (it threw), else empty
};

/// Follows the key-frames of `recorded` from `start` (the follower's key-frames must be set).
PathFollowingResult runPathFollowing(const Scene& scene, const CameraIntrinsics& cam, PathFollower& follower,
                                     const Pose& T_base_cam, const RecordedPath& recorded, const BasePose2& start,
                                     const PathFollowingParams& params);

/// Largest distance [m] from the points of `track` to the polyline `recorded` (x, y only).
double maxDeviationFromPolyline(const std::vector<BasePose2>& track, const std::vector<BasePose2>& recorded);
}  // namespace hbvs
