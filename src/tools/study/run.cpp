// hbvs_study's protocol: the scene, the camera, a run's start and its law, one run.
#include "study.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <stdexcept>

namespace hbvs
{
namespace study
{
namespace
{
/// The initial offset of a run: N(0, sigma_k) on each DoF, sigma_k = k / (steps - 1) * sigma_max.
void sampleOffset(const Options& o, int step, int run, int attempt, double off[6])
{
  std::seed_seq seq{o.seed, static_cast<unsigned>(step), static_cast<unsigned>(run), static_cast<unsigned>(attempt)};
  std::mt19937 rng(seq);
  std::normal_distribution<double> n(0.0, 1.0);
  const double f = o.steps > 1 ? static_cast<double>(step) / (o.steps - 1) : 1.0;
  const double s[6] = {o.sigma_xy, o.sigma_xy, o.sigma_z, o.sigma_rxy, o.sigma_rxy, o.sigma_rz};
  for (int k = 0; k < 6; ++k)
    off[k] = f * s[k] * n(rng);
}

}  // namespace

ServoSettings runSettings(const Options& o, const std::string& method)
{
  ServoSettings s;
  FeatureParams& fp = s.feature;
  ControlParams& cp = s.control;
  fp.type = method;
  applyFeatureFile(o.config_dir, s);
  fp.depth = o.feature_depth > 0.0 ? o.feature_depth : o.depth;
  fp.interaction_depth = o.interaction_depth;
  fp.blur_sigma = o.blur;
  fp.hellinger = o.hellinger;
  fp.grid_rows = o.grid_rows;
  fp.grid_cols = o.grid_cols;
  fp.hs_synth_hue_origin = o.hue_origin;
  fp.hs_dark = o.hs_dark;
  fp.hs_achromatic = o.hs_achromatic;
  if (featureInfo(method).histogram)
    fp.robust_c = o.robust_c;
  fp.hs_synth_dark = o.hs_synth_dark;
  fp.hs_synth_hue_fade = o.hue_fade;
  fp.hog_relative_gradient = o.hog_relative_gradient;
  fp.bins = o.bins;
  fp.pyramid_level = o.pyramid;
  fp.esm = o.esm;
  fp.desired_bins = o.desired_bins;
  cp.lambda = o.gain;
  cp.mu = o.mu;
  cp.max_linear = o.max_linear;
  cp.damping.adaptive = o.adaptive;
  cp.damping.mu_min = std::min(o.mu_min, o.mu);
  cp.damping.mu_max = std::max(o.mu_max, o.mu);
  cp.damping.increase = o.mu_increase;
  cp.damping.engage = o.engage;
  cp.damping.rise = o.damping_rise;
  cp.max_angular = o.max_angular;
  cp.near_switch = o.near_switch;
  cp.near_release = o.near_release;
  cp.near_step_switch = o.near_step_switch;
  cp.near_linear = o.near_linear;
  cp.near_angular = o.near_angular_deg * M_PI / 180.0;
  cp.saturation_damping = o.saturation_damping;
  cp.model_memory = o.model_memory;
  if (o.paper_law)
    usePaperLaw(fp, cp);
  ConvergenceParams& rule = s.convergence;
  rule.settled_linear = o.settled_linear;
  rule.settled_angular = o.settled_angular;
  rule.tolerance_linear = o.tolerance_linear;
  rule.tolerance_angular = o.tolerance_angular_deg * M_PI / 180.0;
  rule.window = o.verdict_frames;
  s.limits = o.limits;
  s.desired_frames = o.desired_frames;
  YamlParams keys;
  for (const auto& kv : o.keys)
    if (featureInfo(method).histogram || kv.first.compare(0, 6, "robust") != 0)  // the cells' weights
      keys.set(kv.first, kv.second);
  applyKeys(keys, s);
  return s;
}

Result runOne(const Options& o, const Scene& scene, const CameraIntrinsics& cam, const Job& j)
{
  const auto t0 = std::chrono::steady_clock::now();
  Result r;
  r.method = o.methods[j.method];
  r.step = j.step;
  r.run = j.run;
  const double d = M_PI / 180.0;
  const Pose desired = poseFromXyzRpy(0, 0, -o.depth, 0, 0, 0);
  // Starts that see too little of the plane are redrawn (up to 20 times): the protocol is about
  // the cost function, not about losing the scene.
  Renderer probe;
  cv::Mat tmp;
  Pose start;
  for (int attempt = 0; attempt < 20; ++attempt)
  {
    sampleOffset(o, j.step, j.run, attempt, r.offset);
    if (!o.start.empty())
      std::copy(o.start.begin(), o.start.end(), r.offset);
    start = desired * poseFromXyzRpy(r.offset[0], r.offset[1], r.offset[2], r.offset[3] * d, r.offset[4] * d,
                                     r.offset[5] * d);
    probe.render(scene, cam, start, CV_8UC1, tmp);
    r.visible = cv::countNonZero(probe.depth() > 0.f) / static_cast<double>(cam.width * cam.height);
    if (r.visible >= 0.9)
      break;
  }
  const ServoSettings& s = o.settings.at(j.method);  // prepare's
  const FeatureParams& fp = s.feature;
  const ControlParams& cp = s.control;
  PositioningParams pp;
  pp.renderer = o.renderer;
  pp.max_iterations = o.max_iterations;
  pp.stop_when_settled = true;
  pp.convergence = s.convergence;
  pp.desired_frames = s.desired_frames;
  pp.limits = s.limits;
  pp.latency_frames = o.latency_frames;
  pp.depth_camera.noise = o.depth_noise;
  pp.depth_camera.holes = o.depth_holes;
  pp.velocity_time_constant = o.time_constant;
  if (o.float_images)
    pp.image_type = needsColour(r.method) ? CV_32FC3 : CV_32FC1;
  r.illumination =
      o.illumination ? 1.0 - (1.0 - o.illumination_last) * (o.steps > 1 ? double(j.step) / (o.steps - 1) : 1.0) : 1.0;
  pp.effects.illumination = r.illumination;
  pp.effects.noise_sigma = o.image_noise;
  if (o.occlusion > 0.0)
  {
    // a textured box of the current images, o.occlusion of the image area, where the run's draw puts it
    std::seed_seq seq{o.seed, static_cast<unsigned>(j.step), static_cast<unsigned>(j.run), 99u};
    std::mt19937 rng(seq);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double side = std::sqrt(o.occlusion);
    pp.effects.occluder = true;
    pp.effects.occluder_speed = 0.0;
    pp.effects.occluder_texture = o.occluder;
    pp.effects.occluder_rect = cv::Rect2d((1.0 - side) * u(rng), (1.0 - side) * u(rng), side, side);
  }
  const bool trace = !o.trace.empty() && j.method == 0 && j.step == o.steps - 1 && j.run == 0;
  pp.record = trace;
  const PositioningResult res = runPositioning(scene, cam, fp, cp, desired, start, pp);
  if (trace)
  {
    std::ofstream t(o.trace);
    t << "iteration,cost,residual,mu,v_linear,v_angular,translation_mm,rotation_deg,witness_mm,witness_deg,outcome,"
         "valid_cells,vx,vy,vz,wx,wy,wz\n";
    for (size_t k = 0; k < res.costs.size(); ++k)
    {
      char line[512];
      const Twist& v = res.velocities[k];  // the command (after the limits)
      std::snprintf(line, sizeof(line), "%zu,%.9g,%.9g,%.4g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%s,%d,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n",
                    k, res.costs[k], res.residuals[k], res.mus[k], v.head<3>().norm(), v.tail<3>().norm(),
                    1e3 * res.errors[k].translation, res.errors[k].rotation / d, 1e3 * res.witness_linears[k],
                    res.witness_angulars[k] / d, toString(res.outcomes[k]), res.valid_cells[k], v[0], v[1], v[2], v[3],
                    v[4], v[5]);
      t << line;
    }
  }
  r.iterations = res.iterations;
  r.final_t = 1e3 * res.final_error.translation;
  r.final_r = res.final_error.rotation / d;
  r.converged = !res.diverged && res.final_error.translation <= o.success_t && r.final_r <= o.success_r;
  r.outcome = res.diverged ? "diverged" : toString(res.outcome);
  r.witness_mm = 1e3 * res.witness_linear;
  r.witness_deg = res.witness_angular / d;
  r.delta_mm = 1e3 * res.delta_linear;
  r.delta_deg = res.delta_angular / d;
  r.refines = res.refines;
  r.regrids = res.regrids;
  r.entered = res.entered;
  r.verdict_at = res.verdict_at;
  r.verdict_t = 1e3 * res.verdict_error.translation;
  r.verdict_r = res.verdict_error.rotation / d;
  r.reversals = res.smoothness.maxReversals();
  r.max_dv = res.smoothness.maxChangeLinear();
  r.max_dw = res.smoothness.maxChangeAngular();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

Scene studyScene(const Options& o)
{
  if (!o.scene_file.empty())
    return loadScene(o.scene_file, o.data_dir);
  Scene scene;
  scene.background = cv::Vec3f(0, 0, 0);
  const double fx = o.intrinsics.empty() ? o.width / (2.0 * std::tan(0.5 * o.hfov * M_PI / 180.0)) : o.intrinsics[0];
  scene.planes.push_back(makePlane(o.texture, o.plane_width, 0.0, Pose::Identity(), fx / o.depth, 1.0));
  return scene;
}

CameraIntrinsics studyCamera(const Options& o)
{
  CameraIntrinsics cam = CameraIntrinsics::fromFov(o.width, o.height, o.hfov);
  if (!o.intrinsics.empty())
  {
    cam.fx = o.intrinsics[0];
    cam.fy = o.intrinsics[1];
    cam.cx = o.intrinsics[2];
    cam.cy = o.intrinsics[3];
    cam.validate();
  }
  return cam;
}
}  // namespace study
}  // namespace hbvs
