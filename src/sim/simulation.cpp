#include "hbvs/sim/simulation.h"
#include "hbvs/image_ops.h"

#include <Eigen/Eigenvalues>
#include <opencv2/core.hpp>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <memory>
#include <cmath>
#include <stdexcept>

namespace hbvs
{
PositioningResult runPositioning(const Scene& scene, const CameraIntrinsics& cam, Feature& feature,
                                 const ControlParams& control, const Pose& desired, const Pose& start,
                                 const PositioningParams& params)
{
  const int type = params.image_type >= 0 ? params.image_type
                                          : (needsColour(feature.params().type) ? CV_8UC3 : CV_8UC1);
  ConvergenceMonitor monitor(params.convergence);
  AdaptiveDamping damping(control.damping);
  damping.reset(control.mu);
  NearGoalSwitch near(control);
  ControlParams law = control.forFeature(feature.params().type);
  Renderer renderer;
  cv::Mat img, desired_img;
  {
    // the desired image is a frame of the same camera: its noise, not the current light or occluder
    ImageEffects camera;
    camera.noise_sigma = params.effects.noise_sigma;
    std::mt19937 desired_rng(params.seed ^ 0x27d4eb2fu);
    if (params.desired_frames < 1)
      throw std::invalid_argument("desired_frames must be >= 1");
    cv::Mat sum, frame;
    for (int k = 0; k < params.desired_frames; ++k)
    {
      renderer.render(scene, cam, desired, type, frame, camera, 0.0, desired_rng);
      meanOfFrames(frame, k, sum, desired_img, params.desired_frames);  // one frame: that frame
    }
  }
  feature.setDesired(desired_img);
  // FeatureParams::stall_regrid: after a stall, once, the same loop with a finer grid
  std::unique_ptr<Feature> regridded;
  // FeatureParams::refine_rows, refine_cols: near the goal, once, the loop goes on with a finer grid
  std::unique_ptr<Feature> refined;
  FeatureResult fine_first;
  Feature* active = &feature;
  Feature* coarse = nullptr;  // the feature the loop refined from (confirmOnSecondGrid)
  // ConvergenceParams::confirm_grid: before a refinement, a grid one cell finer confirms a verdict
  std::unique_ptr<Feature> finer = finerConfirmation(params.convergence, feature.params(), cam, desired_img);
  GantryCamera camera(start);
  std::mt19937 rng(params.seed);
  FeatureResult fr;
  PositioningResult res;
  GoalFloorScratch floor;
  res.initial_error = poseError(desired, start);
  if (params.convergence.camera_noise >= 0.0)
    floor.still_noise = params.convergence.camera_noise;
  else if (params.still_noise)
  {
    // two frames of the still camera before it moves: the camera's noise (ConvergenceParams::noise_settle)
    std::mt19937 still_rng(params.seed ^ 0x5bd1e995u);
    cv::Mat a, b;
    renderer.render(scene, cam, start, type, a, params.effects, 0.0, still_rng);
    renderer.render(scene, cam, start, type, b, params.effects, 0.0, still_rng);
    floor.still_noise = temporalNoise(a, b, floor);
  }
  for (int k = 0; k < params.max_iterations; ++k)
  {
    renderer.render(scene, cam, camera.pose(), type, img, params.effects, k * params.dt, rng);
    active->compute(img, fr);
    bool ok = false;
    law.mu = damping.update(fr.residual);
    const bool n = near.update(fr);
    // ConvergenceParams::goal_gain: the gain's factor while the window's step says the goal
    const Twist v = monitor.gainFactor() * computeVelocity(n ? fr.H_near : fr.H, n ? fr.g_near : fr.g, law, &ok);
    if (!v.allFinite() || (!ok && fr.g.squaredNorm() > 0.0))
    {
      res.diverged = true;
      break;
    }
    if (params.record)
    {
      res.mus.push_back(law.mu);
      res.costs.push_back(fr.cost);
      res.valid_cells.push_back(fr.valid_cells);
      res.velocities.push_back(v);
      res.errors.push_back(poseError(desired, camera.pose()));
    }
    monitor.update(fr, v, control.dof_mask);
    res.outcome = confirmAtGoal(monitor, *active, desired_img, img, floor, &law);
    if (coarse != nullptr || finer)
      res.outcome = confirmOnSecondGrid(monitor, coarse != nullptr ? *coarse : *finer, coarse != nullptr, img, fine_first,
                                        control.dof_mask);
    res.unexplained = monitor.unexplained();
    res.relative_residual = monitor.relativeResidual();
    res.noise_ratio = monitor.noiseRatio();
    res.goal_linear = monitor.goalLinear();
    res.goal_angular = monitor.goalAngular();
    if (params.record)
    {
      res.residuals.push_back(fr.residual);
      res.goal_linears.push_back(res.goal_linear);
      res.goal_angulars.push_back(res.goal_angular);
      // Eigenvalues of H with rotations counted at the depth (S^-1 H S^-1): its conditioning.
      Matrix6 Hs = fr.H;
      const double z = feature.params().depth;
      Hs.bottomRows<3>() /= z;
      Hs.rightCols<3>() /= z;
      const Eigen::SelfAdjointEigenSolver<Matrix6> es(Hs, Eigen::EigenvaluesOnly);
      res.h_eigen.push_back(es.eigenvalues());
    }
    res.iterations = k + 1;
    if (res.outcome == ServoOutcome::Fault)
      break;  // the node commands zero here
    camera.step(v, params.dt);
    if (refineNow(monitor, active->params(), refined != nullptr, desired_img, img))
    {
      // FeatureParams::refine_rows, refine_cols: near the goal, once, the same loop with a finer grid
      refined = Feature::create(refineGrid(active->params()), cam);
      refined->setDesired(desired_img);
      continueOnFinerGrid(*refined, img, fr, fine_first, monitor, damping, near);
      coarse = active;
      active = refined.get();
      finer.reset();
      res.outcome = ServoOutcome::Running;
      ++res.refines;
      continue;
    }
    if (monitor.regridAfterStall(active->params().effectiveStallRegrid(), regridded != nullptr))
    {
      regridded = Feature::create(stallRegrid(active->params()), cam);
      regridded->setDesired(desired_img);
      active = regridded.get();
      if (coarse == nullptr)
        finer = finerConfirmation(params.convergence, active->params(), cam, desired_img);
      monitor.restartAfterRegrid();
      damping.reset(control.mu);
      res.outcome = ServoOutcome::Running;
      ++res.regrids;
      continue;
    }
    if (params.stop_when_settled && res.outcome != ServoOutcome::Running)
      break;
    // The plane must stay in view: more than half of the image seeing the background means lost.
    if (cv::countNonZero(renderer.depth() > 0.f) < cam.width * cam.height / 2)
    {
      res.diverged = true;
      break;
    }
  }
  res.final_error = poseError(desired, camera.pose());
  res.reason = monitor.reason();
  res.camera_noise = floor.still_noise;
  if (!img.empty() && res.outcome != ServoOutcome::Fault && !res.diverged)
  {
    // reported for every run (the rule forms it only for a Converged verdict); the camera's noise
    // from the last two frames, as the rule measures it
    cv::swap(floor.sampled, floor.previous);
    const double f = goalFloor(monitor.params(), *active, desired_img, img, floor);
    res.floor_ratio = f > 0.0 ? monitor.meanResidual() / f : 0.0;
    res.floor_offset_linear = floor.offset_linear;
    res.floor_offset_angular = floor.offset_angular;
  }
  return res;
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
                        double keyframe_rate, int image_type, bool include_last)
{
  if (!(speed > 0.0 && rate > 0.0 && keyframe_rate > 0.0))
    throw std::invalid_argument("recordPath: speed, rate and keyframe_rate must be > 0");
  double total = 0.0;
  for (const auto& s : segments)
    total += s.length;
  UnicycleRobot robot(start[0], start[1], start[2], T_base_cam);
  Renderer renderer;
  RecordedPath out;
  cv::Mat img;
  const double dt = 1.0 / rate, period = 1.0 / keyframe_rate;
  double s = 0.0, last = -1e9;
  auto keyframe = [&](double t) {
    renderer.render(scene, cam, robot.cameraPose(), image_type, img);
    out.keyframes.push_back(img.clone());
    out.keyframe_stamps.push_back(t);
    out.keyframe_poses.push_back(basePose(robot));
  };
  for (int k = 0;; ++k)
  {
    const double t = k * dt;
    out.trajectory.push_back(basePose(robot));
    if (t >= last + period - 1e-9)
    {
      keyframe(t);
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
        keyframe(t);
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
  int last = 0;
  for (int k = 0; k < params.max_steps; ++k)
  {
    res.trajectory.push_back(basePose(robot));
    renderer.render(scene, cam, robot.cameraPose(), params.image_type, img, params.effects, k * dt, rng);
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
    res.costs.push_back(follower.decisionCost());
    res.next_costs.push_back(follower.nextCost());
    if (c.keyframe != last && c.keyframe != last + 1)
      res.in_order = false;
    last = c.keyframe;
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
