#include "hbvs/sim/simulation.h"
#include "hbvs/image_ops.h"
#include "hbvs/path_localiser.h"

#include <opencv2/core.hpp>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <memory>
#include <cmath>
#include <stdexcept>

namespace hbvs
{
PositioningResult runPositioning(const Scene& scene, const CameraIntrinsics& cam, const FeatureParams& feature,
                                 const ControlParams& control, const Pose& desired, const Pose& start,
                                 const PositioningParams& params)
{
  const int type = params.image_type >= 0 ? params.image_type : (needsColour(feature.type) ? CV_8UC3 : CV_8UC1);
  if (params.desired_frames < 1)
    throw std::invalid_argument("desired_frames must be >= 1");
  PositioningLoop loop(feature, control, params.convergence, cam);
  std::unique_ptr<Renderer> renderer = makeRenderer(params.renderer);
  cv::Mat img, desired_img, desired_depth;
  {
    // the desired image is a frame of the same camera: its noise, not the current light or occluder
    ImageEffects camera;
    camera.noise_sigma = params.effects.noise_sigma;
    std::mt19937 desired_rng(params.seed ^ 0x27d4eb2fu);
    cv::Mat sum, frame;
    for (int k = 0; k < params.desired_frames; ++k)
    {
      renderer->render(scene, cam, desired, type, frame, camera, 0.0, desired_rng);
      meanOfFrames(frame, k, sum, desired_img, params.desired_frames);  // one frame: that frame
    }
  }
  std::mt19937 depth_rng(params.seed ^ 0x5bd1e995u);  // the depth camera's own draws
  cv::Mat depth;
  depthReading(renderer->depth(), params.depth_camera, depth_rng, desired_depth);  // an RGB-D camera's registered depth
  loop.setDesired(desired_img, desired_depth);
  GantryCamera camera(start);
  std::mt19937 rng(params.seed);
  PositioningResult res;
  res.initial_error = poseError(desired, start);
  res.smoothness = SmoothnessMeter::forSaturation(control.max_linear, control.max_angular);
  CommandShaper shaper(params.limits, control.lambda);
  VelocityResponse robot(params.latency_frames, params.velocity_time_constant);
  Twist command = Twist::Zero();
  for (int k = 0; k < params.max_iterations; ++k)
  {
    renderer->render(scene, cam, camera.pose(), type, img, params.effects, k * params.dt, rng);
    if (feature.interaction_depth == "current")
      depthReading(renderer->depth(), params.depth_camera, depth_rng, depth);
    const LoopStep& s = loop.step(img, depth);
    // every command shaped to the robot's limits; a zero one (a verdict, a stall) given at once
    if (s.v.isZero(0.0))
    {
      shaper.reset();
      command.setZero();
    }
    else
      command = shaper.apply(s.v, params.dt);
    res.smoothness.add(command);
    const PoseError e = poseError(desired, camera.pose());
    if (e.translation <= params.convergence.tolerance_linear && e.rotation <= params.convergence.tolerance_angular)
    {
      if (res.entered < 0)
        res.entered = k;
    }
    else
      res.entered = -1;
    if (params.record)
    {
      res.mus.push_back(s.mu);
      res.costs.push_back(loop.result().cost);
      res.residuals.push_back(loop.result().residual);
      res.valid_cells.push_back(loop.result().valid_cells);
      res.velocities.push_back(command);
      res.errors.push_back(e);
      res.witness_linears.push_back(s.witness ? loop.monitor().offsetLinear() : -1.0);
      res.witness_angulars.push_back(s.witness ? loop.monitor().offsetAngular() : -1.0);
      res.outcomes.push_back(s.outcome);
    }
    res.iterations = k + 1;
    res.outcome = s.outcome;
    if (s.outcome != ServoOutcome::Running && s.outcome != ServoOutcome::Fault && res.verdict_at < 0)
    {
      res.verdict_at = k + 1;
      res.verdict_error = e;
    }
    res.refines += s.refined;
    res.regrids += s.regridded;
    if (!s.solved && s.outcome == ServoOutcome::Running)
    {
      res.diverged = true;
      break;
    }
    if (s.outcome == ServoOutcome::Fault)
      break;  // the node commands zero here
    if (params.stop_when_settled && s.outcome != ServoOutcome::Running && !s.polishing)
      break;
    camera.step(robot.step(command, params.dt), params.dt);
    // The plane must stay in view: more than half of the image seeing the background means lost.
    if (cv::countNonZero(renderer->depth() > 0.f) < cam.width * cam.height / 2)
    {
      res.diverged = true;
      break;
    }
  }
  // a robot with latency or lag goes on moving after its last command: it stops where it stops
  const int drain = params.latency_frames + static_cast<int>(std::ceil(5.0 * params.velocity_time_constant / params.dt));
  for (int k = 0; k < drain && !res.diverged; ++k)
    camera.step(robot.step(Twist::Zero(), params.dt), params.dt);
  res.final_error = poseError(desired, camera.pose());
  res.reason = loop.monitor().reason();
  res.witness_linear = loop.monitor().offsetLinear();
  res.witness_angular = loop.monitor().offsetAngular();
  res.delta_linear = loop.monitor().deltaLinear();
  res.delta_angular = loop.monitor().deltaAngular();
  return res;
}

SmoothnessMeter::SmoothnessMeter(double threshold_linear, double threshold_angular)
  : threshold_{threshold_linear, threshold_angular}
{
  if (!(threshold_linear > 0.0 && threshold_angular > 0.0))
    throw std::invalid_argument("SmoothnessMeter: thresholds must be > 0");
}

SmoothnessMeter SmoothnessMeter::forSaturation(double max_linear, double max_angular)
{
  return SmoothnessMeter(max_linear > 0.0 ? 0.1 * max_linear : 0.01, max_angular > 0.0 ? 0.1 * max_angular : 0.03);
}

void SmoothnessMeter::add(const Twist& command)
{
  for (int i = 0; i < 6; ++i)
  {
    const double x = command[i], t = threshold_[i / 3];
    max_change[i] = std::max(max_change[i], std::abs(x - previous_[i]));  // from rest at the first
    const int sign = x > t ? 1 : (x < -t ? -1 : 0);
    if (sign != 0)
    {
      if (sign_[i] != 0 && sign != sign_[i])
        ++reversals[i];
      sign_[i] = sign;
    }
  }
  previous_ = command;
}

int SmoothnessMeter::maxReversals() const
{
  return *std::max_element(reversals, reversals + 6);
}

double SmoothnessMeter::maxChangeLinear() const
{
  return *std::max_element(max_change, max_change + 3);
}

double SmoothnessMeter::maxChangeAngular() const
{
  return *std::max_element(max_change + 3, max_change + 6);
}

namespace
{
BasePose2 basePose(const UnicycleRobot& r)
{
  return BasePose2(r.x(), r.y(), r.yaw());
}
}  // namespace

RecordedPath recordPath(const Scene& scene, const CameraIntrinsics& cam, const Pose& T_base_cam,
                        const std::vector<PathSegment>& segments, const BasePose2& start, double speed, double rate,
                        double keyframe_rate, int image_type, bool include_last, double keyframe_change,
                        double keyframe_min_gap)
{
  if (!(speed > 0.0 && rate > 0.0 && keyframe_rate > 0.0))
    throw std::invalid_argument("recordPath: speed, rate and keyframe_rate must be > 0");
  KeyframeSelector content(keyframe_change > 0.0 ? keyframe_change : 0.5);
  double total = 0.0;
  for (const auto& s : segments)
    total += s.length;
  UnicycleRobot robot(start[0], start[1], start[2], T_base_cam);
  Renderer renderer;
  RecordedPath out;
  cv::Mat img;
  const double dt = 1.0 / rate, period = 1.0 / keyframe_rate;
  double s = 0.0, last = -1e9;
  auto keyframe = [&](double t, bool rendered) {
    if (!rendered)
      renderer.render(scene, cam, robot.cameraPose(), image_type, img);
    if (keyframe_change > 0.0)
      content.take(img);
    out.keyframes.push_back(img.clone());
    out.keyframe_stamps.push_back(t);
    out.keyframe_poses.push_back(basePose(robot));
  };
  for (int k = 0;; ++k)
  {
    const double t = k * dt;
    out.trajectory.push_back(basePose(robot));
    bool changed = false, rendered = false;
    if (keyframe_change > 0.0 && !out.keyframes.empty())
    {
      renderer.render(scene, cam, robot.cameraPose(), image_type, img);
      rendered = true;
      changed = content.changed(img);
    }
    if (t >= last + period - 1e-9 || (changed && t >= last + keyframe_min_gap - 1e-9))
    {
      keyframe(t, rendered);
      last = t;
    }
    if (s >= total)
    {
      if (include_last && out.keyframe_stamps.back() < t)
      {
        if (out.keyframes.size() > 1 && t < out.keyframe_stamps.back() + 0.5 * period)
        {
          out.keyframes.pop_back();
          out.keyframe_stamps.pop_back();
          out.keyframe_poses.pop_back();
        }
        keyframe(t, rendered);
      }
      break;
    }
    double curvature = 0.0, rest = s;
    for (const auto& seg : segments)
    {
      curvature = seg.curvature;
      if (rest < seg.length)
        break;
      rest -= seg.length;
    }
    robot.step(speed, speed * curvature, dt);
    s += speed * dt;
  }
  return out;
}

double maxDeviationFromPolyline(const std::vector<BasePose2>& track, const std::vector<BasePose2>& recorded)
{
  if (recorded.empty())
    return 0.0;
  double worst = 0.0;
  for (const auto& p : track)
  {
    const Eigen::Vector2d q = p.head<2>();
    double best = (q - recorded.front().head<2>()).norm();
    for (size_t i = 1; i < recorded.size(); ++i)
    {
      const Eigen::Vector2d a = recorded[i - 1].head<2>(), ab = recorded[i].head<2>() - a;
      const double L2 = ab.squaredNorm();
      const double t = L2 > 0.0 ? std::clamp((q - a).dot(ab) / L2, 0.0, 1.0) : 0.0;
      best = std::min(best, (a + t * ab - q).norm());
    }
    worst = std::max(worst, best);
  }
  return worst;
}

PathFollowingResult runPathFollowing(const Scene& scene, const CameraIntrinsics& cam, PathFollower& follower,
                                     const Pose& T_base_cam, const RecordedPath& recorded, const BasePose2& start,
                                     const PathFollowingParams& params)
{
  UnicycleRobot robot(start[0], start[1], start[2], T_base_cam);
  Renderer renderer;
  std::mt19937 rng(params.seed);
  cv::Mat img;
  PathFollowingResult res;
  const double dt = 1.0 / params.rate;
  follower.reset();
  ImageEffects effects = params.effects;
  // the light along the route: the recording's length up to each of its points [m]
  std::vector<double> along;
  if (params.illumination_end >= 0.0)
  {
    along.assign(recorded.trajectory.size(), 0.0);
    for (size_t i = 1; i < along.size(); ++i)
      along[i] = along[i - 1] + (recorded.trajectory[i].head<2>() - recorded.trajectory[i - 1].head<2>()).norm();
  }
  int last = -1;  // the key-frame of the previous frame, -1 until located (and after a re-location)
  for (int k = 0; k < params.max_steps; ++k)
  {
    if (k == params.kidnap_at)
      robot.set(params.kidnap_to[0], params.kidnap_to[1], params.kidnap_to[2]);
    res.trajectory.push_back(basePose(robot));
    if (along.size() > 1 && along.back() > 0.0)
    {
      size_t near = 0;
      for (size_t i = 1; i < along.size(); ++i)
        if ((recorded.trajectory[i].head<2>() - res.trajectory.back().head<2>()).squaredNorm() <
            (recorded.trajectory[near].head<2>() - res.trajectory.back().head<2>()).squaredNorm())
          near = i;
      const double s = along[near] / along.back();
      effects.illumination = (1.0 - s) * params.effects.illumination + s * params.illumination_end;
    }
    const bool elsewhere = params.other_scene != nullptr && k >= params.other_from && k < params.other_to;
    renderer.render(elsewhere ? *params.other_scene : scene, cam, robot.cameraPose(), params.image_type, img,
                    effects, k * dt, rng);
    PathCommand c;
    try
    {
      c = follower.step(img, k * dt);
    }
    catch (const std::invalid_argument& e)
    {
      res.error = e.what();
      break;
    }
    res.keyframes.push_back(c.keyframe);
    res.angular.push_back(c.angular);
    res.lost.push_back(c.lost ? 1 : 0);
    res.matches.push_back(c.match);
    if (res.located_at < 0 && !c.lost)
      res.located_at = k;
    if (c.located)
      last = -1;
    res.costs.push_back(follower.decisionCost());
    res.next_costs.push_back(follower.nextCost());
    if (!c.lost)
    {
      if (last >= 0 && c.keyframe != last && c.keyframe != last + 1)
        res.in_order = false;
      last = c.keyframe;
    }
    res.reached = std::max(res.reached, c.keyframe + 1);
    if (c.finished)
    {
      res.finished = true;
      break;
    }
    robot.step(c.linear, c.angular, dt);
  }
  if (!recorded.trajectory.empty())
    res.final_position_error = (res.trajectory.back().head<2>() - recorded.trajectory.back().head<2>()).norm();
  res.max_lateral_deviation = maxDeviationFromPolyline(res.trajectory, recorded.trajectory);
  return res;
}

ScriptedPath loadScenePath(const std::string& yaml_path, const std::string& name)
{
  const std::string where = "'" + yaml_path + "', path '" + name + "'";
  try
  {
    const YAML::Node p = YAML::LoadFile(yaml_path)["paths"][name];
    if (!p)
      throw std::invalid_argument(where + ": no such entry under 'paths'");
    const auto o = p["origin"].as<std::vector<double>>();
    if (o.size() != 3)
      throw std::invalid_argument(where + ": origin needs [x, y, yaw_deg]");
    ScriptedPath out;
    out.origin = BasePose2(o[0], o[1], o[2] * M_PI / 180.0);
    for (const auto& seg : p["segments"])
    {
      const auto v = seg.as<std::vector<double>>();
      if (v.size() != 2 || !(v[0] > 0.0))
        throw std::invalid_argument(where + ": each segment is [length > 0 m, curvature 1/m]");
      out.segments.push_back({v[0], v[1]});
    }
    if (out.segments.empty())
      throw std::invalid_argument(where + ": no segments");
    return out;
  }
  catch (const YAML::Exception& e)
  {
    throw std::invalid_argument(where + ": " + e.what());
  }
}
}  // namespace hbvs
