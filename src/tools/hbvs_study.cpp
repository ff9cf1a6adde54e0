// hbvs_study: convergence-area study of the paper's section V-B (Fig. 5), in process (core +
// renderer, no roscore). For each method and each of `steps` noise levels, `runs` initial poses
// are drawn around the desired pose and servoed; a run converges when its final ground-truth pose
// error is under the thresholds. Seeded: a run's initial pose depends only on (seed, step, run),
// so threads and shards never change the result.
//
//   hbvs_study [options] > summary.txt          (CSV with --csv FILE)
//   hbvs_study --merge out.csv shard0.csv shard1.csv ...
// Run with --help for the options.
#include "hbvs/sim/simulation.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

using namespace hbvs;

namespace
{
struct Options
{
  std::vector<std::string> methods = featureNames();
  int steps = 10, runs = 40;
  double depth = 0.10;                                      // desired distance to the plane [m]
  double sigma_xy = 0.01, sigma_z = 0.05;                   // std of the last step [m]
  double sigma_rxy = 10.0, sigma_rz = 20.0;                 // [deg]
  bool illumination = false;                                // Fig. 5b
  double illumination_last = 0.1;                           // illumination at the last step
  double image_noise = 0.0;                                 // camera noise [gray levels]
  std::string texture, data_dir;
  double plane_width = 0.4;                                 // [m]
  std::string scene_file;                                   // a scene YAML instead of the single plane
  std::vector<double> start;                                // a fixed initial offset (x y z [m], rx ry rz [deg])
  double max_linear = 0.0, max_angular = 0.0;               // saturation [m/s], [rad/s] (0: none)
  bool adaptive = true;                                     // adaptive LM damping (DampingParams), as config/servo.yaml
  double mu_min = 1e-4, mu_max = 1.0, mu_increase = 4.0, engage = 0.01;
  bool damping_rise = false;                                // DampingParams::rise, as config/servo.yaml
  bool hellinger = true;                                    // FeatureParams::hellinger
  int grid_rows = 6, grid_cols = 6, bins = 0;               // FeatureParams grid and bins
  double overlap = -1.0;                                    // FeatureParams::cell_overlap
  bool paper_law = false;                                  // --law paper: usePaperLaw
  double hue_origin = 0.0;                                  // FeatureParams::hs_synth_hue_origin
  double hs_dark = FeatureParams().hs_dark;                 // FeatureParams::hs_dark
  bool hs_achromatic = FeatureParams().hs_achromatic;       // FeatureParams::hs_achromatic
  std::string robust = FeatureParams().robust;              // FeatureParams::robust (histogram features)
  double robust_c = -1.0;                                   // FeatureParams::robust_c (-1: the estimator's usual)
  double robust_engage = FeatureParams().robust_engage;     // FeatureParams::robust_engage
  double robust_release = FeatureParams().robust_release;   // FeatureParams::robust_release
  double occlusion = 0.0;                                   // occluder's share of the image area (0: none)
  std::string occluder_texture;                             // its texture (data/textures/astronaut.png)
  cv::Mat occluder;                                         // ... loaded, CV_32FC3
  double hs_synth_dark = FeatureParams().hs_synth_dark;     // FeatureParams::hs_synth_dark
  double hue_fade = FeatureParams().hs_synth_hue_fade;      // FeatureParams::hs_synth_hue_fade
  int stall_regrid = FeatureParams().stall_regrid;          // FeatureParams::stall_regrid
  int refine_rows = FeatureParams().refine_rows;            // FeatureParams::refine_rows
  int refine_cols = FeatureParams().refine_cols;            // FeatureParams::refine_cols
  double refine_light = FeatureParams().refine_light;       // FeatureParams::refine_light
  int near_bins = FeatureParams().near_bins;                // FeatureParams::near_bins
  double blur_scale = FeatureParams().blur_scale;           // FeatureParams::blur_scale
  double relight = FeatureParams().relight;                 // FeatureParams::relight
  double hog_relative_gradient = FeatureParams().hog_relative_gradient;  // FeatureParams::hog_relative_gradient
  int pyramid = -1;                                         // FeatureParams::pyramid_level
  bool esm = false;                                         // FeatureParams::esm
  bool desired_bins = false;                                // FeatureParams::desired_bins
  double near_switch = 0.001;                               // ControlParams::near_switch, as config/servo.yaml
  double near_release = 10.0;                               // ControlParams::near_release, as config/servo.yaml
  double near_step_switch = 0.01;                           // ControlParams::near_step_switch, as config/servo.yaml
  double trust_angular_deg = -1.0;                          // ControlParams::trust_angular, as config/servo.yaml (-1: the feature's)
  double near_linear = 0.002, near_angular_deg = 0.5;       // ControlParams::near_linear, near_angular, as config/servo.yaml
  int desired_frames = PositioningParams().desired_frames;  // as config/servo.yaml's desired_frames
  std::string trace;                                        // per-iteration trace of the first run
  int width = 200, height = 150;
  double hfov = 60.0;                                       // [deg]
  double success_t = 1e-3, success_r = 0.5;                 // [m], [deg]
  int max_iterations = 400;
  double settled_linear = ConvergenceParams().settled_linear;    // [m/s]
  double settled_angular = ConvergenceParams().settled_angular;  // [rad/s]
  double tolerance_linear = ConvergenceParams().tolerance_linear;  // the verdict's [m]
  double tolerance_angular_deg = ConvergenceParams().tolerance_angular * 180.0 / M_PI;  // [deg]
  int verdict_frames = ConvergenceParams().window;
  std::string renderer = "raster";                          // PositioningParams::renderer
  std::vector<double> intrinsics;                           // fx, fy, cx, cy [px] instead of --hfov's
  CommandLimits limits;                                     // PositioningParams::limits
  int latency_frames = 0;                                   // PositioningParams::latency_frames
  double time_constant = 0.0;                               // PositioningParams::velocity_time_constant [s]
  double gain = 10.0, mu = 1e-3, blur = 1.5;
  unsigned seed = 1;
  int threads = 0;
  int shard = 0, shards = 1;
  std::string csv;
  bool progress = true;
  bool float_images = false;  // render 32-bit float images: no 8-bit rounding
};

void usage()
{
  std::cout << R"(hbvs_study: convergence area of the HBVS methods (paper, section V-B, Fig. 5).
Options (the protocol's defaults are the paper's where it gives them; the law's are config/servo.yaml's, --law paper for the paper's):
  --methods a,b,..     features to study (all of --list-methods)
  --list-methods       print the feature registry (name, colour, summary) and exit
  --steps N            noise steps, from 0 to the maximum (10)
  --runs N             runs per step (40)
  --depth M            desired distance to the plane [m] (0.10)
  --sigma-xy M         std of the x/y translation noise at the last step [m] (0.01)
  --sigma-z M          std of the depth noise at the last step [m] (0.05)
  --sigma-rxy DEG      std of the rotation noise about x/y at the last step [deg] (10)
  --sigma-rz DEG       std of the rotation noise about z at the last step [deg] (20)
  --illumination       also lower the current image's illumination linearly from 100 % at the first
                       step to --illumination-last at the last (Fig. 5b)
  --illumination-last F (0.1)
  --image-noise S      additive Gaussian camera noise on every image, the desired one included (its own
                       draws) [gray levels] (0)
  --texture FILE       plane texture (data/textures/chelsea.png)
  --plane-width M      [m] (0.4; height from the texture's aspect ratio)
  --scene FILE         a scene YAML (config/scenes/*.yaml, textures from --data-dir) instead of the plane;
                       the desired camera is at (0, 0, -depth) looking along the world z axis
  --start x,y,z,rx,ry,rz  one fixed initial offset from the desired pose [m, deg] for every run
                       (the demo's: 0.144,-0.177,0.013,-28,-18,-2.4 with --scene config/scenes/gantry.yaml
                       --depth 0.8 --steps 1 --runs 1)
  --max-linear V --max-angular W  saturation of the camera twist [m/s], [rad/s] (0: none)
  --trust-angular DEG  the law's step is scaled, its direction kept, to turn at most DEG
                       (ControlParams::trust_angular; 0: none; -1: the feature's, 30 for hs, none for
                       the others, the node's default) (-1)
  --damping fixed|adaptive  mu fixed at --mu (the paper's law) or adapted from the cost reached
                       (AdaptiveDamping, from --mu down to --mu-min) (adaptive, the node's default)
  --mu-min M --mu-max M --mu-increase F   bounds and rise factor of the adaptive damping (0.0001, 1, 4)
  --engage F           adapt once the residual is below F x its first value (0.01; 1: from the start)
  --damping-rise N     1: once engaged, mu may rise above --mu up to --mu-max when the cost rises
                       (DampingParams::rise; config/servo.yaml damping_rise) (0)
  --error hellinger|matusita  the error of a cell (FeatureParams::hellinger) (hellinger)
  --grid RxC           cells of the grid (6x6)     --overlap F   cell overlap (-1: the feature's)     --bins N (0: the paper's)
  --law hbvs|paper     hbvs: the options as set; paper: the paper's literal law (disjoint cells, HSV's
                       hue, e = rho, the current image's matrix, mu fixed, no trust region, no near switch: usePaperLaw) (hbvs)
  --hue-origin DEG     hs_synth: where the hue circle is cut (FeatureParams::hs_synth_hue_origin;
                       -1: the desired image's least populated hue; 0: the paper's) (0)
  --robust none|tukey|huber|auto  robust weights of the cells (FeatureParams::robust; histogram features;
                       auto: the feature's, tukey for hs_synth, huber for hog) (auto)
  --robust-c C         the M-estimator's constant (FeatureParams::robust_c; -1: 4.685 for tukey, 1.345 for huber) (-1)
  --robust-engage F    the weights apply once the weighted cost is below F x the first frame's
                       (FeatureParams::robust_engage; 1: from the start; -1: the feature's, 1e-3 for hs_synth) (-1)
  --robust-release F   ... and stop once it is below F x the first frame's, and after a stall's regrid
                       (FeatureParams::robust_release; 0: never; -1: the feature's with auto, 0.01 for hog) (-1)
  --occlusion F        a static textured box over F of every current image's area, where each run's draw puts
                       it (not in the desired image) (0: none)
  --occluder-texture FILE  its texture (data/textures/astronaut.png)
  --hs-dark F          hs: pixel weights fade out below F x the image's mean value
                       (FeatureParams::hs_dark; 0: the paper's) (0.2)
  --hs-achromatic B    hs: a cell's colourless pixels are one more bin (1) or left out as in the paper (0)
                       (FeatureParams::hs_achromatic; config/servo.yaml) (1)
  --stall-regrid N     after a stall go on once with a grid one cell finer (FeatureParams::stall_regrid;
                       1 on, 0 off, -1 the feature's: on for intensity, hog and hs_synth) (-1)
  --refine RxC | N     near the goal go on once with a grid of RxC (NxN) cells (FeatureParams::refine_rows,
                       refine_cols; 0: off; -1: the feature's, 10x10 for hs_synth, hs and hog) (-1)
  --refine-light G     ... only while the light gain is within G of 1 (FeatureParams::refine_light; -1: the
                       feature's, 1, any light, for hs_synth, hs and hog) (-1)
  --near-bins N        the per-bin terms for the near-goal law and the rule's step (FeatureParams::near_bins;
                       1 on, 0 off, -1 the feature's: off for hs_synth) (-1)
  --hog-relative-gradient F  hog ignores pixels whose |grad I| is below F x the image's mean
                       (FeatureParams::hog_relative_gradient; config/servo.yaml) (0.1)
  --blur-scale F       the feature smooths with --blur x F (FeatureParams::blur_scale; -1: the feature's,
                       4/3 for hog, 1 for the others) (-1)
  --relight G          below a light gain G the desired image is seen under the current image's light (scaled
                       by the gain, rounded like it) (FeatureParams::relight; 0: off; -1: the feature's, 1/3
                       for hog and hs_synth, off for the others) (-1)
  --hs-synth-dark F    hs_synth: hue and saturation fade out below F x the image's mean value
                       (FeatureParams::hs_synth_dark; 0: the paper's) (0.2)
  --hue-fade DEG       hs_synth: the hue term fades out over this many degrees before the cut
                       (FeatureParams::hs_synth_hue_fade; 0: the paper's jump) (30)
  --pyramid L          work at 1/2^L resolution (FeatureParams::pyramid_level; -1: automatic,
                       which is full resolution for blurs under ~2.2 px; 0: full resolution) (-1)
  --matrix current|esm|desired_bins  the interaction matrix at the current image (the paper's), the
                       mean of the current and desired images' (FeatureParams::esm), or per-bin residuals
                       with the desired image's matrix (FeatureParams::desired_bins) (current)
  --near-switch F      below F x the first cost, the twist from the per-bin residual with the desired
                       image's matrix (ControlParams::near_switch; 0: never) (0.001, the node's default)
  --near-release F     ... and back to the cells' terms only above F x that (ControlParams::near_release;
                       1: no hysteresis) (10, the node's default)
  --near-step-switch F ... or below F x the first cost, once it stopped falling, when the per-bin step says at
                       most --near-linear / --near-angular (ControlParams::near_step_switch; 0: off) (0.01, the
                       node's default)
  --near-linear M --near-angular DEG  ... or from a start where the per-bin step says at most M [m] and DEG (a
                       start near the goal; ControlParams::near_linear, near_angular; 0: the cost's ratio alone)
                       (0.002, 0.5)
  --trace FILE         CSV of every iteration of the first job (cost, residual, mu, |v|, pose error,
                       Gauss-Newton distance, eigenvalues of H, valid cells)
  --width N --height N image size [px] (200 x 150)      --hfov DEG (60)
  --float              render 32-bit float images instead of an 8-bit camera's (no rounding: what the
                       camera's quantisation costs, e.g. under --illumination)
  --success-t M        success threshold on the final translation error [m] (0.001)
  --success-r DEG      ... and rotation error [deg] (0.5)
  --max-iterations N   (400; a run also stops when its mean velocity settles)
  --settled-linear V --settled-angular W  the verdict's settled twist (ConvergenceParams::settled_linear,
                       settled_angular; config/servo.yaml) [m/s], [rad/s] (5e-05, 0.0001)
  --tolerance M,DEG    the verdict's tolerance (ConvergenceParams::tolerance_linear, tolerance_angular;
                       config/servo.yaml) [m], [deg] (0.001,0.1)
  --verdict-frames N   frames the verdict judges together (ConvergenceParams::window) (10)
  --renderer raster|warp  the image path: hbvs's own renderer, or OpenCV's warpPerspective of each plane's
                       homography (an independent renderer, for measuring what was not tuned on) (raster)
  --camera FX,FY,CX,CY intrinsics [px] instead of --hfov's (e.g. fx != fy, an off-centre principal point)
  --accel A,B          the commands' acceleration limits (CommandLimits::max_linear_acceleration,
                       max_angular_acceleration; config/servo.yaml) [m/s^2], [rad/s^2] (0,0: none)
  --ramp-time S        the commands ramp in over S after the start (CommandLimits::ramp_time) [s] (0)
  --latency N          the simulated robot applies a command N frames after its image (0)
  --time-constant S    ... and its velocity follows as a first-order lag of S [s] (0)
  --desired-frames N   the desired image is the mean of N frames of the still camera at the goal (its
                       noise / sqrt(N); PositioningParams::desired_frames, the node's desired_frames) (8)
  --gain L --mu M --blur PX   control gain [1/s] (10), LM damping (0.001, the paper's), blur sigma [px] (1.5)
  --seed S             (1)
  --threads N          (0: all cores)
  --shard I/N          run only the I-th of N disjoint slices of the runs (0-based)
  --csv FILE           one row per run
  --no-progress
  --merge OUT IN...    join shard CSVs into OUT (sorted) and print the summary
)";
}

std::vector<std::string> split(const std::string& s, char c)
{
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, c))
    if (!item.empty())
      out.push_back(item);
  return out;
}

struct Job
{
  int method, step, run;
};

struct Result
{
  std::string method;
  int step = 0, run = 0;
  double offset[6] = {0};  // x y z [m], rx ry rz [deg]
  double illumination = 1.0;
  bool converged = false;
  int iterations = 0;
  double final_t = 0, final_r = 0;  // [mm], [deg]
  double seconds = 0;
  double visible = 0;  // fraction of the initial image that sees the plane
  std::string outcome = "running";  // the verdict at the end (or "diverged")
  double witness_mm = 0, witness_deg = 0;  // PositioningResult::witness_linear [mm], witness_angular [deg]
  double delta_mm = 0, delta_deg = 0;      // PositioningResult::delta_* [mm], [deg]
  int refines = 0, regrids = 0;
  int entered = -1;  // PositioningResult::entered
  int reversals = 0;                  // PositioningResult::smoothness: the most sign reversals of a component
  double max_dv = 0, max_dw = 0;      // ... the largest change per frame [m/s], [rad/s]
};

const char* kHeader =
    "method,step,run,dx_m,dy_m,dz_m,rx_deg,ry_deg,rz_deg,illumination,visible_fraction,converged,iterations,"
    "final_translation_mm,final_rotation_deg,time_s,outcome,witness_mm,witness_deg,delta_mm,delta_deg,refines,regrids,entered,"
    "reversals,max_dv,max_dw";
constexpr size_t kColumns = 27;

std::string toCsv(const Result& r)
{
  char buf[512];
  std::snprintf(buf, sizeof(buf), "%s,%d,%d,%.6f,%.6f,%.6f,%.4f,%.4f,%.4f,%.4f,%.3f,%d,%d,%.5f,%.5f,%.3f,%s,%.5g,%.5g,%.5g,%.5g,%d,%d,%d,%d,%.4g,%.4g",
                r.method.c_str(), r.step, r.run, r.offset[0], r.offset[1], r.offset[2], r.offset[3], r.offset[4],
                r.offset[5], r.illumination, r.visible, r.converged ? 1 : 0, r.iterations, r.final_t, r.final_r,
                r.seconds, r.outcome.c_str(), r.witness_mm, r.witness_deg, r.delta_mm, r.delta_deg, r.refines, r.regrids, r.entered,
                r.reversals, r.max_dv, r.max_dw);
  return buf;
}

bool fromCsv(const std::string& line, Result& r)
{
  const std::vector<std::string> f = split(line, ',');
  if (f.size() != kColumns || f[0] == "method")
    return false;
  r.method = f[0];
  r.step = std::stoi(f[1]);
  r.run = std::stoi(f[2]);
  for (int k = 0; k < 6; ++k)
    r.offset[k] = std::stod(f[3 + k]);
  r.illumination = std::stod(f[9]);
  r.visible = std::stod(f[10]);
  r.converged = f[11] == "1";
  r.iterations = std::stoi(f[12]);
  r.final_t = std::stod(f[13]);
  r.final_r = std::stod(f[14]);
  r.seconds = std::stod(f[15]);
  r.outcome = f[16];
  r.witness_mm = std::stod(f[17]);
  r.witness_deg = std::stod(f[18]);
  r.delta_mm = std::stod(f[19]);
  r.delta_deg = std::stod(f[20]);
  r.refines = std::stoi(f[21]);
  r.regrids = std::stoi(f[22]);
  r.entered = std::stoi(f[23]);
  r.reversals = std::stoi(f[24]);
  r.max_dv = std::stod(f[25]);
  r.max_dw = std::stod(f[26]);
  return true;
}

void summary(const std::vector<Result>& results, std::ostream& os)
{
  std::map<std::string, std::map<int, std::pair<int, int>>> table;  // method -> step -> (ok, n)
  int max_step = 0;
  for (const Result& r : results)
  {
    auto& c = table[r.method][r.step];
    c.first += r.converged;
    c.second += 1;
    max_step = std::max(max_step, r.step);
  }
  os << "convergence [%] per noise step\nmethod      ";
  for (int s = 0; s <= max_step; ++s)
    os << "  " << (s < 10 ? " " : "") << s << "  ";
  os << "\n";
  for (const auto& m : table)
  {
    char name[16];
    std::snprintf(name, sizeof(name), "%-12s", m.first.c_str());
    os << name;
    for (int s = 0; s <= max_step; ++s)
    {
      auto it = m.second.find(s);
      char cell[16];
      if (it == m.second.end())
        std::snprintf(cell, sizeof(cell), "   -  ");
      else
        std::snprintf(cell, sizeof(cell), " %4.0f ", 100.0 * it->second.first / it->second.second);
      os << cell;
    }
    os << "\n";
  }
  // Per method over all steps: speed and precision of the converged runs, and the verdict's honesty
  // against the ground truth at the end (within 1 mm / 0.1 deg: "at the goal").
  os << "method       converged  median_iterations  median_final_mm  median_final_deg  at_goal  called  "
        "recall  false_successes\n";
  for (const auto& m : table)
  {
    std::vector<double> it, ft, fr;
    int ok = 0, n = 0, at = 0, called = 0, hit = 0, false_ok = 0;
    for (const Result& r : results)
    {
      if (r.method != m.first)
        continue;
      ++n;
      const bool within = r.outcome != "diverged" && r.final_t <= 1.0 && r.final_r <= 0.1;
      const bool says = r.outcome == "converged" || (r.outcome == "at_goal" && r.delta_mm <= 1.0 && r.delta_deg <= 0.1);
      at += within;
      called += says;
      hit += within && says;
      false_ok += (says && !within) ||
                  (r.outcome == "at_goal" && (r.final_t > std::max(1.0, r.delta_mm) || r.final_r > std::max(0.1, r.delta_deg)));
      if (!r.converged)
        continue;
      ++ok;
      it.push_back(r.iterations);
      ft.push_back(r.final_t);
      fr.push_back(r.final_r);
    }
    auto median = [](std::vector<double> v) {
      if (v.empty())
        return std::nan("");
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      return v[v.size() / 2];
    };
    char line[240];
    std::snprintf(line, sizeof(line), "%-12s %5.1f %%  %17.0f  %15.4f  %16.4f  %7d  %6d  %5.1f%%  %15d\n", m.first.c_str(),
                  100.0 * ok / std::max(n, 1), median(it), median(ft), median(fr), at, called,
                  at > 0 ? 100.0 * hit / at : 100.0, false_ok);
    os << line;
  }
  // The confusion matrix: the verdict at the end against the ground truth.
  os << "verdict vs ground truth (at the goal: within 1 mm / 0.1 deg at the end)\n"
        "method       verdict     at_goal  elsewhere\n";
  const char* verdicts[] = {"converged", "at_goal", "stalled", "left_goal", "running", "fault", "diverged"};
  for (const auto& m : table)
    for (const char* v : verdicts)
    {
      int in = 0, out = 0;
      for (const Result& r : results)
        if (r.method == m.first && r.outcome == v)
        {
          const bool within = r.outcome != std::string("diverged") && r.final_t <= 1.0 && r.final_r <= 0.1;
          in += within;
          out += !within;
        }
      if (in + out == 0)
        continue;
      char line[120];
      std::snprintf(line, sizeof(line), "%-12s %-10s %8d %10d\n", m.first.c_str(), v, in, out);
      os << line;
    }
}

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

/// The feature and control parameters of a run of `method`, as the options set them.
void lawParams(const Options& o, const std::string& method, FeatureParams& fp, ControlParams& cp)
{
  fp.type = method;
  fp.depth = o.depth;
  fp.blur_sigma = o.blur;
  fp.hellinger = o.hellinger;
  fp.grid_rows = o.grid_rows;
  fp.grid_cols = o.grid_cols;
  fp.cell_overlap = o.overlap;
  fp.hs_synth_hue_origin = o.hue_origin;
  fp.hs_dark = o.hs_dark;
  fp.hs_achromatic = o.hs_achromatic;
  if (featureInfo(method).histogram)
  {
    fp.robust = o.robust;
    fp.robust_c = o.robust_c;
    fp.robust_engage = o.robust_engage;
    fp.robust_release = o.robust_release;
  }
  fp.hs_synth_dark = o.hs_synth_dark;
  fp.hs_synth_hue_fade = o.hue_fade;
  fp.stall_regrid = o.stall_regrid;
  fp.refine_rows = o.refine_rows;
  fp.refine_cols = o.refine_cols;
  fp.refine_light = o.refine_light;
  fp.near_bins = o.near_bins;
  fp.blur_scale = o.blur_scale;
  fp.relight = o.relight;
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
  cp.trust_angular = o.trust_angular_deg == -1.0 ? -1.0 : o.trust_angular_deg * M_PI / 180.0;
  cp.near_switch = o.near_switch;
  cp.near_release = o.near_release;
  cp.near_step_switch = o.near_step_switch;
  cp.near_linear = o.near_linear;
  cp.near_angular = o.near_angular_deg * M_PI / 180.0;
  if (o.paper_law)
    usePaperLaw(fp, cp);
}

/// The verdict of the options (ConvergenceParams; the rest its defaults, the node's).
ConvergenceParams ruleParams(const Options& o)
{
  ConvergenceParams rule;
  rule.settled_linear = o.settled_linear;
  rule.settled_angular = o.settled_angular;
  rule.tolerance_linear = o.tolerance_linear;
  rule.tolerance_angular = o.tolerance_angular_deg * M_PI / 180.0;
  rule.window = o.verdict_frames;
  return rule;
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
  FeatureParams fp;
  ControlParams cp;
  lawParams(o, r.method, fp, cp);
  PositioningParams pp;
  pp.renderer = o.renderer;
  pp.max_iterations = o.max_iterations;
  pp.stop_when_settled = true;
  pp.convergence = ruleParams(o);
  pp.desired_frames = o.desired_frames;
  pp.limits = o.limits;
  pp.latency_frames = o.latency_frames;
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
         "valid_cells\n";
    for (size_t k = 0; k < res.costs.size(); ++k)
    {
      char line[512];
      std::snprintf(line, sizeof(line), "%zu,%.9g,%.9g,%.4g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%s,%d\n", k, res.costs[k],
                    res.residuals[k], res.mus[k], res.velocities[k].head<3>().norm(), res.velocities[k].tail<3>().norm(),
                    1e3 * res.errors[k].translation, res.errors[k].rotation / d, 1e3 * res.witness_linears[k],
                    res.witness_angulars[k] / d, toString(res.outcomes[k]), res.valid_cells[k]);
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
  r.reversals = res.smoothness.maxReversals();
  r.max_dv = res.smoothness.maxChangeLinear();
  r.max_dw = res.smoothness.maxChangeAngular();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

void sortResults(std::vector<Result>& v)
{
  std::sort(v.begin(), v.end(), [](const Result& a, const Result& b) {
    return std::tie(a.method, a.step, a.run) < std::tie(b.method, b.step, b.run);
  });
}

int merge(int argc, char** argv, int i)
{
  if (i + 2 >= argc + 1 || i + 1 >= argc)
    throw std::invalid_argument("--merge needs OUT and at least one IN file");
  const std::string out = argv[i + 1];
  std::vector<Result> all;
  for (int k = i + 2; k < argc; ++k)
  {
    std::ifstream in(argv[k]);
    if (!in)
      throw std::invalid_argument(std::string("cannot read ") + argv[k]);
    std::string line;
    while (std::getline(in, line))
    {
      Result r;
      if (fromCsv(line, r))
        all.push_back(r);
    }
  }
  sortResults(all);
  std::ofstream os(out);
  os << kHeader << "\n";
  for (const Result& r : all)
    os << toCsv(r) << "\n";
  summary(all, std::cout);
  return 0;
}

double num(const char* s, const char* name)
{
  char* end = nullptr;
  const double v = std::strtod(s, &end);
  if (!end || *end || !std::isfinite(v))
    throw std::invalid_argument(std::string(name) + ": not a number: '" + s + "'");
  return v;
}

/// A grid option's RxC (`square`: also N for NxN) into rows and cols; else `usage` is the error.
void gridOption(const std::string& v, const char* name, bool square, const char* usage, int& rows, int& cols)
{
  const std::vector<std::string> g = split(v, 'x');
  if (square && g.size() == 1)
  {
    rows = cols = static_cast<int>(num(g[0].c_str(), name));
    return;
  }
  if (g.size() != 2)
    throw std::invalid_argument(usage);
  rows = static_cast<int>(num(g[0].c_str(), name));
  cols = static_cast<int>(num(g[1].c_str(), name));
}
}  // namespace

int main(int argc, char** argv)
{
  try
  {
    Options o;
    for (int i = 1; i < argc; ++i)
    {
      const std::string a = argv[i];
      auto next = [&](void) -> const char* {
        if (i + 1 >= argc)
          throw std::invalid_argument(a + " needs a value");
        return argv[++i];
      };
      if (a == "--help" || a == "-h")
      {
        usage();
        return 0;
      }
      else if (a == "--list-methods")
      {
        for (const auto& f : featureRegistry())
          std::printf("%-12s %-7s %s\n", f.name, f.colour ? "colour" : "gray", f.summary);
        return 0;
      }
      else if (a == "--merge")
        return merge(argc, argv, i);
      else if (a == "--methods")
        o.methods = split(next(), ',');
      else if (a == "--steps")
        o.steps = static_cast<int>(num(next(), "--steps"));
      else if (a == "--runs")
        o.runs = static_cast<int>(num(next(), "--runs"));
      else if (a == "--depth")
        o.depth = num(next(), "--depth");
      else if (a == "--sigma-xy")
        o.sigma_xy = num(next(), "--sigma-xy");
      else if (a == "--sigma-z")
        o.sigma_z = num(next(), "--sigma-z");
      else if (a == "--sigma-rxy")
        o.sigma_rxy = num(next(), "--sigma-rxy");
      else if (a == "--sigma-rz")
        o.sigma_rz = num(next(), "--sigma-rz");
      else if (a == "--illumination")
        o.illumination = true;
      else if (a == "--illumination-last")
        o.illumination_last = num(next(), "--illumination-last");
      else if (a == "--image-noise")
        o.image_noise = num(next(), "--image-noise");
      else if (a == "--texture")
        o.texture = next();
      else if (a == "--data-dir")
        o.data_dir = next();
      else if (a == "--scene")
        o.scene_file = next();
      else if (a == "--start")
      {
        for (const auto& x : split(next(), ','))
          o.start.push_back(num(x.c_str(), "--start"));
        if (o.start.size() != 6)
          throw std::invalid_argument("--start needs 6 numbers x,y,z,rx,ry,rz [m, deg]");
      }
      else if (a == "--matrix")
      {
        const std::string d = next();
        if (d != "current" && d != "esm" && d != "desired_bins")
          throw std::invalid_argument("--matrix: current, esm or desired_bins, got '" + d + "'");
        o.esm = d == "esm";
        o.desired_bins = d == "desired_bins";
      }
      else if (a == "--damping")
      {
        const std::string d = next();
        if (d != "fixed" && d != "adaptive")
          throw std::invalid_argument("--damping: fixed or adaptive, got '" + d + "'");
        o.adaptive = d == "adaptive";
      }
      else if (a == "--mu-min")
        o.mu_min = num(next(), "--mu-min");
      else if (a == "--engage")
        o.engage = num(next(), "--engage");
      else if (a == "--damping-rise")
        o.damping_rise = num(next(), "--damping-rise") != 0.0;
      else if (a == "--mu-max")
        o.mu_max = num(next(), "--mu-max");
      else if (a == "--mu-increase")
        o.mu_increase = num(next(), "--mu-increase");
      else if (a == "--error")
      {
        const std::string e = next();
        if (e != "hellinger" && e != "matusita")
          throw std::invalid_argument("--error: hellinger or matusita, got '" + e + "'");
        o.hellinger = e == "hellinger";
      }
      else if (a == "--grid")
        gridOption(next(), "--grid", false, "--grid needs RxC, e.g. 6x6", o.grid_rows, o.grid_cols);
      else if (a == "--refine-light")
        o.refine_light = num(next(), "--refine-light");
      else if (a == "--refine")
        gridOption(next(), "--refine", true, "--refine needs RxC or N, e.g. 10x10 (0: off, -1: the feature's)",
                   o.refine_rows, o.refine_cols);
      else if (a == "--near-switch")
        o.near_switch = num(next(), "--near-switch");
      else if (a == "--near-release")
        o.near_release = num(next(), "--near-release");
      else if (a == "--near-step-switch")
        o.near_step_switch = num(next(), "--near-step-switch");
      else if (a == "--pyramid")
        o.pyramid = static_cast<int>(num(next(), "--pyramid"));
      else if (a == "--overlap")
        o.overlap = num(next(), "--overlap");
      else if (a == "--law")
      {
        const std::string l = next();
        if (l != "hbvs" && l != "paper")
          throw std::invalid_argument("--law " + l + ": valid are hbvs, paper");
        o.paper_law = l == "paper";
      }
      else if (a == "--hue-origin")
        o.hue_origin = num(next(), "--hue-origin");
      else if (a == "--robust")
        o.robust = next();
      else if (a == "--robust-release")
        o.robust_release = num(next(), "--robust-release");
      else if (a == "--robust-c")
        o.robust_c = num(next(), "--robust-c");
      else if (a == "--robust-engage")
        o.robust_engage = num(next(), "--robust-engage");
      else if (a == "--occlusion")
        o.occlusion = num(next(), "--occlusion");
      else if (a == "--occluder-texture")
        o.occluder_texture = next();
      else if (a == "--hs-dark")
        o.hs_dark = num(next(), "--hs-dark");
      else if (a == "--hs-achromatic")
        o.hs_achromatic = num(next(), "--hs-achromatic") != 0.0;
      else if (a == "--hs-synth-dark")
        o.hs_synth_dark = num(next(), "--hs-synth-dark");
      else if (a == "--hue-fade")
        o.hue_fade = num(next(), "--hue-fade");
      else if (a == "--blur-scale")
        o.blur_scale = num(next(), "--blur-scale");
      else if (a == "--relight")
        o.relight = num(next(), "--relight");
      else if (a == "--hog-relative-gradient")
        o.hog_relative_gradient = num(next(), "--hog-relative-gradient");
      else if (a == "--stall-regrid")
        o.stall_regrid = static_cast<int>(num(next(), "--stall-regrid"));
      else if (a == "--near-bins")
        o.near_bins = static_cast<int>(num(next(), "--near-bins"));
      else if (a == "--bins")
        o.bins = static_cast<int>(num(next(), "--bins"));
      else if (a == "--trace")
        o.trace = next();
      else if (a == "--settled-linear")
        o.settled_linear = num(next(), "--settled-linear");
      else if (a == "--settled-angular")
        o.settled_angular = num(next(), "--settled-angular");
      else if (a == "--tolerance")
      {
        const std::vector<std::string> t = split(next(), ',');
        if (t.size() != 2)
          throw std::invalid_argument("--tolerance needs M,DEG, e.g. 0.001,0.1");
        o.tolerance_linear = num(t[0].c_str(), "--tolerance");
        o.tolerance_angular_deg = num(t[1].c_str(), "--tolerance");
      }
      else if (a == "--verdict-frames")
        o.verdict_frames = static_cast<int>(num(next(), "--verdict-frames"));
      else if (a == "--renderer")
        o.renderer = next();
      else if (a == "--camera")
      {
        for (const auto& x : split(next(), ','))
          o.intrinsics.push_back(num(x.c_str(), "--camera"));
        if (o.intrinsics.size() != 4)
          throw std::invalid_argument("--camera needs 4 numbers fx,fy,cx,cy [px]");
      }
      else if (a == "--accel")
      {
        const std::vector<std::string> f = split(next(), ',');
        if (f.size() != 2)
          throw std::invalid_argument("--accel needs A,B [m/s^2],[rad/s^2], e.g. 0.5,1.5");
        o.limits.max_linear_acceleration = num(f[0].c_str(), "--accel");
        o.limits.max_angular_acceleration = num(f[1].c_str(), "--accel");
      }
      else if (a == "--ramp-time")
        o.limits.ramp_time = num(next(), "--ramp-time");
      else if (a == "--latency")
        o.latency_frames = static_cast<int>(num(next(), "--latency"));
      else if (a == "--time-constant")
        o.time_constant = num(next(), "--time-constant");
      else if (a == "--desired-frames")
        o.desired_frames = static_cast<int>(num(next(), "--desired-frames"));
      else if (a == "--near-linear")
        o.near_linear = num(next(), "--near-linear");
      else if (a == "--near-angular")
        o.near_angular_deg = num(next(), "--near-angular");
      else if (a == "--max-linear")
        o.max_linear = num(next(), "--max-linear");
      else if (a == "--max-angular")
        o.max_angular = num(next(), "--max-angular");
      else if (a == "--trust-angular")
        o.trust_angular_deg = num(next(), "--trust-angular");
      else if (a == "--plane-width")
        o.plane_width = num(next(), "--plane-width");
      else if (a == "--width")
        o.width = static_cast<int>(num(next(), "--width"));
      else if (a == "--height")
        o.height = static_cast<int>(num(next(), "--height"));
      else if (a == "--hfov")
        o.hfov = num(next(), "--hfov");
      else if (a == "--success-t")
        o.success_t = num(next(), "--success-t");
      else if (a == "--success-r")
        o.success_r = num(next(), "--success-r");
      else if (a == "--max-iterations")
        o.max_iterations = static_cast<int>(num(next(), "--max-iterations"));
      else if (a == "--gain")
        o.gain = num(next(), "--gain");
      else if (a == "--mu")
        o.mu = num(next(), "--mu");
      else if (a == "--blur")
        o.blur = num(next(), "--blur");
      else if (a == "--seed")
        o.seed = static_cast<unsigned>(num(next(), "--seed"));
      else if (a == "--threads")
        o.threads = static_cast<int>(num(next(), "--threads"));
      else if (a == "--shard")
      {
        const std::vector<std::string> p = split(next(), '/');
        if (p.size() != 2)
          throw std::invalid_argument("--shard needs I/N");
        o.shard = std::stoi(p[0]);
        o.shards = std::stoi(p[1]);
        if (o.shards < 1 || o.shard < 0 || o.shard >= o.shards)
          throw std::invalid_argument("--shard I/N needs 0 <= I < N");
      }
      else if (a == "--csv")
        o.csv = next();
      else if (a == "--float")
        o.float_images = true;
      else if (a == "--no-progress")
        o.progress = false;
      else
        throw std::invalid_argument("unknown option '" + a + "' (see --help)");
    }
    if (o.steps < 1 || o.runs < 1 || o.max_iterations < 1)
      throw std::invalid_argument("--steps, --runs and --max-iterations must be >= 1");
    if (!(o.depth > 0) || !(o.plane_width > 0) || o.width < 32 || o.height < 32)
      throw std::invalid_argument("--depth and --plane-width must be > 0, images at least 32x32");
    if (!(o.image_noise >= 0.0 && o.image_noise <= 100.0))
      throw std::invalid_argument("--image-noise must be in [0, 100] gray levels");
    if (o.desired_frames < 1 || o.desired_frames > 100)
      throw std::invalid_argument("--desired-frames must be in [1, 100]");
    {
      ruleParams(o).validate();  // the rule's options, refused here rather than in a worker thread
      o.limits.validate();
      VelocityResponse(o.latency_frames, o.time_constant);  // throws on a bad value
      ControlParams law;
      law.near_linear = o.near_linear;
      law.near_angular = o.near_angular_deg * M_PI / 180.0;
      law.validate();
    }
    for (const auto& m : o.methods)
    {
      featureInfo(m);  // throws on an unknown method
      // Bad values stop here with their message, not in a worker thread.
      FeatureParams fp;
      ControlParams cp;
      lawParams(o, m, fp, cp);
      fp.validate();
      cp.validate();
    }
    if (o.data_dir.empty())
      o.data_dir = HBVS_DATA_DIR;
    if (o.texture.empty())
      o.texture = o.data_dir + "/textures/chelsea.png";
    if (!(o.occlusion >= 0.0 && o.occlusion < 1.0))
      throw std::invalid_argument("--occlusion " + std::to_string(o.occlusion) + ": valid [0, 1) (a share of the image area)");
    if (o.occlusion > 0.0)
    {
      if (o.occluder_texture.empty())
        o.occluder_texture = o.data_dir + "/textures/astronaut.png";
      cv::Mat img = cv::imread(o.occluder_texture, cv::IMREAD_COLOR);
      if (img.empty())
        throw std::invalid_argument("--occluder-texture " + o.occluder_texture + ": cannot read it");
      img.convertTo(o.occluder, CV_32FC3);
    }

    Scene scene;
    if (!o.scene_file.empty())
      scene = loadScene(o.scene_file, o.data_dir);
    else
    {
      scene.background = cv::Vec3f(0, 0, 0);
      scene.planes.push_back(makePlane(o.texture, o.plane_width, 0.0, Pose::Identity(),
                                       (o.intrinsics.empty() ? o.width / (2.0 * std::tan(0.5 * o.hfov * M_PI / 180.0))
                                                             : o.intrinsics[0]) / o.depth, 1.0));
    }
    CameraIntrinsics cam = CameraIntrinsics::fromFov(o.width, o.height, o.hfov);
    if (!o.intrinsics.empty())
    {
      cam.fx = o.intrinsics[0];
      cam.fy = o.intrinsics[1];
      cam.cx = o.intrinsics[2];
      cam.cy = o.intrinsics[3];
      cam.validate();
    }
    makeRenderer(o.renderer);  // an unknown renderer stops here, not in a worker thread

    std::vector<Job> jobs;
    int index = 0;
    for (int m = 0; m < static_cast<int>(o.methods.size()); ++m)
      for (int s = 0; s < o.steps; ++s)
        for (int r = 0; r < o.runs; ++r, ++index)
          if (index % o.shards == o.shard)
            jobs.push_back({m, s, r});
    std::vector<Result> results(jobs.size());
    std::atomic<size_t> next_job{0}, done{0};
    const int nthreads = o.threads > 0 ? o.threads : std::max(1u, std::thread::hardware_concurrency());
    cv::setNumThreads(1);
    const auto t0 = std::chrono::steady_clock::now();
    std::mutex io;
    std::vector<std::thread> pool;
    for (int t = 0; t < nthreads; ++t)
      pool.emplace_back([&] {
        for (size_t k; (k = next_job++) < jobs.size();)
        {
          results[k] = runOne(o, scene, cam, jobs[k]);
          const size_t n = ++done;
          if (o.progress)
          {
            const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            const double eta = el / n * (jobs.size() - n);
            std::lock_guard<std::mutex> lock(io);
            const int bar = static_cast<int>(40.0 * n / jobs.size());
            std::fprintf(stderr, "\r[%s%s] %zu/%zu  %.0f s elapsed, ETA %.0f s ", std::string(bar, '#').c_str(),
                         std::string(40 - bar, '.').c_str(), n, jobs.size(), el, eta);
          }
        }
      });
    for (auto& t : pool)
      t.join();
    if (o.progress)
      std::fprintf(stderr, "\n");
    sortResults(results);
    if (!o.csv.empty())
    {
      std::ofstream os(o.csv);
      if (!os)
        throw std::invalid_argument("cannot write " + o.csv);
      os << kHeader << "\n";
      for (const Result& r : results)
        os << toCsv(r) << "\n";
    }
    std::cout << (o.illumination ? "mode: spatial noise + decreasing illumination\n" : "mode: spatial noise\n");
    summary(results, std::cout);
    std::printf("%zu runs in %.1f s on %d thread(s)\n", results.size(),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), nthreads);
    return 0;
  }
  catch (const std::exception& e)
  {
    std::fprintf(stderr, "hbvs_study: %s\n", e.what());
    return 2;
  }
}
