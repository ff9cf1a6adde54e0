// hbvs_study's options: one table, from which the parser and --help both come.
#include "study.h"

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <iostream>
#include <stdexcept>

namespace hbvs
{
namespace study
{
namespace
{
/// What an option does with its value (`name` for the messages).
using Setter = std::function<void(Options&, const std::string& value, const std::string& name)>;

struct Spec
{
  const char* name;  ///< "--gain"
  const char* arg;   ///< the value's placeholder; nullptr: a flag
  const char* help;  ///< '\n' starts a continuation line
  Setter set;
};

double number(const std::string& s, const std::string& name)
{
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || !end || *end || !std::isfinite(v))
    throw std::invalid_argument(name + ": not a number: '" + s + "'");
  return v;
}

/// `count` comma-separated numbers, else `usage` is the error.
std::vector<double> numbers(const std::string& s, const std::string& name, size_t count, const char* usage)
{
  std::vector<double> out;
  for (const std::string& x : split(s, ','))
    out.push_back(number(x, name));
  if (out.size() != count)
    throw std::invalid_argument(name + " needs " + usage);
  return out;
}

template <class T>
Setter real(T Options::*member)
{
  return [member](Options& o, const std::string& v, const std::string& n) { o.*member = number(v, n); };
}

Setter integer(int Options::*member)
{
  return [member](Options& o, const std::string& v, const std::string& n) {
    o.*member = static_cast<int>(number(v, n));
  };
}

Setter text(std::string Options::*member)
{
  return [member](Options& o, const std::string& v, const std::string&) { o.*member = v; };
}

Setter boolean(bool Options::*member)  // 0 or 1
{
  return [member](Options& o, const std::string& v, const std::string& n) { o.*member = number(v, n) != 0.0; };
}

Setter flag(bool Options::*member)
{
  return [member](Options& o, const std::string&, const std::string&) { o.*member = true; };
}

/// One of `valid` (comma-separated), handed to `apply`.
Setter choice(const char* valid, std::function<void(Options&, const std::string&)> apply)
{
  return [valid, apply](Options& o, const std::string& v, const std::string& n) {
    for (const std::string& c : split(valid, ','))
      if (c == v)
        return apply(o, v);
    throw std::invalid_argument(n + ": " + valid + ", got '" + v + "'");
  };
}

/// Sets the configuration key `key` (Options::keys) to the option's value, a number.
Setter key(const char* key)
{
  return [key](Options& o, const std::string& v, const std::string& n) {
    number(v, n);
    o.keys.emplace_back(key, v);
  };
}

/// ... to true or false from 1 or 0.
Setter keyFlag(const char* key)
{
  return [key](Options& o, const std::string& v, const std::string& n) {
    o.keys.emplace_back(key, number(v, n) != 0.0 ? "true" : "false");
  };
}

std::string exact(double v)
{
  char b[32];
  std::snprintf(b, sizeof(b), "%.17g", v);
  return b;
}

/// RxC (`square`: also N for NxN) into rows and cols.
Setter grid(int Options::*rows, int Options::*cols, bool square, const char* usage)
{
  return [=](Options& o, const std::string& v, const std::string& n) {
    const std::vector<std::string> g = split(v, 'x');
    if (square && g.size() == 1)
    {
      o.*rows = o.*cols = static_cast<int>(number(g[0], n));
      return;
    }
    if (g.size() != 2)
      throw std::invalid_argument(n + " needs " + usage);
    o.*rows = static_cast<int>(number(g[0], n));
    o.*cols = static_cast<int>(number(g[1], n));
  };
}

const std::vector<Spec>& table()
{
  static const std::vector<Spec> t = {
      {"--methods", "a,b,..", "features to study (all of --list-methods)",
       [](Options& o, const std::string& v, const std::string&) { o.methods = split(v, ','); }},
      {"--list-methods", nullptr, "print the feature registry (name, colour, summary) and exit", nullptr},
      {"--steps", "N", "noise steps, from 0 to the maximum (10)", integer(&Options::steps)},
      {"--runs", "N", "runs per step (40)", integer(&Options::runs)},
      {"--depth", "M", "desired distance to the plane [m] (0.10)", real(&Options::depth)},
      {"--sigma-xy", "M", "std of the x/y translation noise at the last step [m] (0.01)", real(&Options::sigma_xy)},
      {"--sigma-z", "M", "std of the depth noise at the last step [m] (0.05)", real(&Options::sigma_z)},
      {"--sigma-rxy", "DEG", "std of the rotation noise about x/y at the last step [deg] (10)",
       real(&Options::sigma_rxy)},
      {"--sigma-rz", "DEG", "std of the rotation noise about z at the last step [deg] (20)",
       real(&Options::sigma_rz)},
      {"--illumination", nullptr,
       "also lower the current image's illumination linearly from 100 % at the first\n"
       "step to --illumination-last at the last (Fig. 5b)",
       flag(&Options::illumination)},
      {"--illumination-last", "F", "(0.1)", real(&Options::illumination_last)},
      {"--image-noise", "S",
       "additive Gaussian camera noise on every image, the desired one included (its own\n"
       "draws) [gray levels] (0)",
       real(&Options::image_noise)},
      {"--data-dir", "DIR", "where textures/ are (the package's data/)", text(&Options::data_dir)},
      {"--config-dir", "DIR", "where features/<feature>.yaml is (the package's config/)", text(&Options::config_dir)},
      {"--set", "KEY=VALUE",
       "any key of config/ (servo.yaml, tuning/*.yaml, features/*.yaml) for every run, after\n"
       "the options above (hbvs::applyKeys); repeatable, e.g. --set cell_overlap=0.25",
       [](Options& o, const std::string& v, const std::string& n) {
         const size_t eq = v.find('=');
         if (eq == std::string::npos || eq == 0)
           throw std::invalid_argument(n + " needs KEY=VALUE, got '" + v + "'");
         o.keys.emplace_back(v.substr(0, eq), v.substr(eq + 1));
       }},
      {"--texture", "FILE", "plane texture (data/textures/chelsea.png)", text(&Options::texture)},
      {"--plane-width", "M", "[m] (0.4; height from the texture's aspect ratio)", real(&Options::plane_width)},
      {"--scene", "FILE",
       "a scene YAML (config/scenes/*.yaml, textures from --data-dir) instead of the plane;\n"
       "the desired camera is at (0, 0, -depth) looking along the world z axis",
       text(&Options::scene_file)},
      {"--start", "x,y,z,rx,ry,rz",
       "one fixed initial offset from the desired pose [m, deg] for every run\n"
       "(the demo's: 0.144,-0.177,0.013,-28,-18,-2.4 with --scene config/scenes/gantry.yaml\n"
       "--depth 0.8 --steps 1 --runs 1)",
       [](Options& o, const std::string& v, const std::string& n) {
         o.start = numbers(v, n, 6, "6 numbers x,y,z,rx,ry,rz [m, deg]");
       }},
      {"--max-linear", "V", "saturation of the camera twist's linear part [m/s] (0: none)", real(&Options::max_linear)},
      {"--max-angular", "W", "... and of its angular part [rad/s] (0: none)", real(&Options::max_angular)},
      {"--trust-angular", "DEG",
       "the law's step is scaled, its direction kept, to turn at most DEG (key trust_angular,\n"
       "in rad; 0: none) (the feature's: config/features/)",
       [](Options& o, const std::string& v, const std::string& n) {
         o.keys.emplace_back("trust_angular", exact(number(v, n) * M_PI / 180.0));
       }},
      {"--damping", "fixed|adaptive",
       "mu fixed at --mu (the paper's law) or adapted from the cost reached\n"
       "(AdaptiveDamping, from --mu down to --mu-min) (adaptive, the node's default)",
       choice("fixed,adaptive", [](Options& o, const std::string& v) { o.adaptive = v == "adaptive"; })},
      {"--mu-min", "M", "lower bound of the adaptive damping (0.0001)", real(&Options::mu_min)},
      {"--mu-max", "M", "upper bound of the adaptive damping (1)", real(&Options::mu_max)},
      {"--mu-increase", "F", "rise factor of the adaptive damping (4)", real(&Options::mu_increase)},
      {"--engage", "F", "adapt once the residual is below F x its first value (0.01; 1: from the start)",
       real(&Options::engage)},
      {"--damping-rise", "N",
       "1: once engaged, mu may rise above --mu up to --mu-max when the cost rises\n"
       "(DampingParams::rise; config/tuning/law.yaml damping_rise) (0)",
       boolean(&Options::damping_rise)},
      {"--error", "hellinger|matusita", "the error of a cell (FeatureParams::hellinger) (hellinger)",
       choice("hellinger,matusita", [](Options& o, const std::string& v) { o.hellinger = v == "hellinger"; })},
      {"--grid", "RxC", "cells of the grid (6x6)",
       grid(&Options::grid_rows, &Options::grid_cols, false, "RxC, e.g. 6x6")},
      {"--overlap", "F", "cell overlap (key cell_overlap) (the feature's: config/features/)", key("cell_overlap")},
      {"--bins", "N", "bins per histogram axis (0: the paper's)", integer(&Options::bins)},
      {"--law", "hbvs|paper",
       "hbvs: the options as set; paper: the paper's literal law (disjoint cells, HSV's\n"
       "hue, e = rho, the current image's matrix, mu fixed, no trust region, no near switch: usePaperLaw) (hbvs)",
       choice("hbvs,paper", [](Options& o, const std::string& v) { o.paper_law = v == "paper"; })},
      {"--hue-origin", "DEG",
       "hs_synth: where the hue circle is cut (FeatureParams::hs_synth_hue_origin;\n"
       "-1: the desired image's least populated hue; 0: the paper's) (0)",
       real(&Options::hue_origin)},
      {"--robust", "none|tukey|huber",
       "robust weights of the cells (key robust; histogram features) (the feature's)",
       [](Options& o, const std::string& v, const std::string&) { o.keys.emplace_back("robust", v); }},
      {"--robust-c", "C", "the M-estimator's constant (FeatureParams::robust_c; -1: 4.685 for tukey, 1.345 for huber) (-1)",
       real(&Options::robust_c)},
      {"--robust-engage", "F",
       "the weights apply once the weighted cost is below F x the first frame's\n"
       "(key robust_engage; 1: from the start) (the feature's)",
       key("robust_engage")},
      {"--robust-release", "F",
       "... and stop once it is below F x the first frame's, and after a stall's regrid\n"
       "(key robust_release; 0: never) (the feature's)",
       key("robust_release")},
      {"--occlusion", "F",
       "a static textured box over F of every current image's area, where each run's draw puts\n"
       "it (not in the desired image) (0: none)",
       real(&Options::occlusion)},
      {"--occluder-texture", "FILE", "its texture (data/textures/astronaut.png)", text(&Options::occluder_texture)},
      {"--hs-dark", "F",
       "hs: pixel weights fade out below F x the image's mean value\n"
       "(FeatureParams::hs_dark; 0: the paper's) (0.2)",
       real(&Options::hs_dark)},
      {"--hs-achromatic", "B",
       "hs: a cell's colourless pixels are one more bin (1) or left out as in the paper (0)\n"
       "(FeatureParams::hs_achromatic) (1)",
       boolean(&Options::hs_achromatic)},
      {"--stall-regrid", "N",
       "after a stall go on once with a grid one cell finer (key stall_regrid; 1 on, 0 off)\n"
       "(the feature's)",
       keyFlag("stall_regrid")},
      {"--refine", "RxC|N",
       "near the goal go on once with a grid of RxC (NxN) cells (keys refine_rows,\n"
       "refine_cols; 0: off) (the feature's)",
       [](Options& o, const std::string& v, const std::string& n) {
         const std::vector<std::string> g = split(v, 'x');
         if (g.size() != 1 && g.size() != 2)
           throw std::invalid_argument(n + " needs RxC or N, e.g. 10x10 (0: off)");
         o.keys.emplace_back("refine_rows", exact(std::round(number(g[0], n))));
         o.keys.emplace_back("refine_cols", exact(std::round(number(g.back(), n))));
       }},
      {"--refine-light", "G", "... only while the light gain is within G of 1 (key refine_light) (the feature's)",
       key("refine_light")},
      {"--near-bins", "N",
       "the per-bin terms for the near-goal law and the rule's step (key near_bins;\n"
       "1 on, 0 off) (the feature's)",
       keyFlag("near_bins")},
      {"--hog-relative-gradient", "F",
       "hog ignores pixels whose |grad I| is below F x the image's mean\n"
       "(FeatureParams::hog_relative_gradient) (0.1)",
       real(&Options::hog_relative_gradient)},
      {"--blur-scale", "F", "the feature smooths with --blur x F (key blur_scale) (the feature's)", key("blur_scale")},
      {"--relight", "G",
       "below a light gain G the desired image is seen under the current image's light (scaled\n"
       "by the gain, rounded like it) (key relight; 0: off) (the feature's)",
       key("relight")},
      {"--hs-synth-dark", "F",
       "hs_synth: hue and saturation fade out below F x the image's mean value\n"
       "(FeatureParams::hs_synth_dark; 0: the paper's) (0.2)",
       real(&Options::hs_synth_dark)},
      {"--hue-fade", "DEG",
       "hs_synth: the hue term fades out over this many degrees before the cut\n"
       "(FeatureParams::hs_synth_hue_fade; 0: the paper's jump) (30)",
       real(&Options::hue_fade)},
      {"--pyramid", "L",
       "work at 1/2^L resolution (FeatureParams::pyramid_level; -1: automatic,\n"
       "which is full resolution for blurs under ~2.2 px; 0: full resolution) (-1)",
       integer(&Options::pyramid)},
      {"--matrix", "current|esm|desired_bins",
       "the interaction matrix at the current image (the paper's), the\n"
       "mean of the current and desired images' (FeatureParams::esm), or per-bin residuals\n"
       "with the desired image's matrix (FeatureParams::desired_bins) (current)",
       choice("current,esm,desired_bins",
              [](Options& o, const std::string& v) {
                o.esm = v == "esm";
                o.desired_bins = v == "desired_bins";
              })},
      {"--near-switch", "F",
       "below F x the first cost, the twist from the per-bin residual with the desired\n"
       "image's matrix (ControlParams::near_switch; 0: never) (0.001, the node's default)",
       real(&Options::near_switch)},
      {"--near-release", "F",
       "... and back to the cells' terms only above F x that (ControlParams::near_release;\n"
       "1: no hysteresis) (10, the node's default)",
       real(&Options::near_release)},
      {"--near-step-switch", "F",
       "... or below F x the first cost, once it stopped falling, when the per-bin step says at\n"
       "most --near-linear / --near-angular (ControlParams::near_step_switch; 0: off) (0.01, the\n"
       "node's default)",
       real(&Options::near_step_switch)},
      {"--near-linear", "M",
       "... or from a start where the per-bin step says at most M [m] (a start near the goal;\n"
       "ControlParams::near_linear; 0: the cost's ratio alone) (0.002)",
       real(&Options::near_linear)},
      {"--near-angular", "DEG", "... and DEG (ControlParams::near_angular) (0.5)", real(&Options::near_angular_deg)},
      {"--trace", "FILE",
       "CSV of every iteration of the first job (cost, residual, mu, |v|, pose error,\n"
       "the witness's offset, the verdict, valid cells, the command's six components)",
       text(&Options::trace)},
      {"--width", "N", "image width [px] (200)", integer(&Options::width)},
      {"--height", "N", "image height [px] (150)", integer(&Options::height)},
      {"--hfov", "DEG", "horizontal field of view (60)", real(&Options::hfov)},
      {"--camera", "FX,FY,CX,CY", "intrinsics [px] instead of --hfov's (e.g. fx != fy, an off-centre principal point)",
       [](Options& o, const std::string& v, const std::string& n) {
         o.intrinsics = numbers(v, n, 4, "4 numbers fx,fy,cx,cy [px]");
       }},
      {"--float", nullptr,
       "render 32-bit float images instead of an 8-bit camera's (no rounding: what the\n"
       "camera's quantisation costs, e.g. under --illumination)",
       flag(&Options::float_images)},
      {"--renderer", "raster|warp",
       "the image path: hbvs's own renderer, or OpenCV's warpPerspective of each plane's\n"
       "homography (an independent renderer, for measuring what was not tuned on) (raster)",
       text(&Options::renderer)},
      {"--success-t", "M", "success threshold on the final translation error [m] (0.001)", real(&Options::success_t)},
      {"--success-r", "DEG", "... and rotation error [deg] (0.5)", real(&Options::success_r)},
      {"--max-iterations", "N", "(400; a run also stops at the verdict)", integer(&Options::max_iterations)},
      {"--settled-linear", "V", "the verdict's settled twist (ConvergenceParams::settled_linear) [m/s] (5e-05)",
       real(&Options::settled_linear)},
      {"--settled-angular", "W", "... (ConvergenceParams::settled_angular) [rad/s] (0.0001)",
       real(&Options::settled_angular)},
      {"--tolerance", "M,DEG",
       "the verdict's tolerance (ConvergenceParams::tolerance_linear, tolerance_angular;\n"
       "config/servo.yaml) [m], [deg] (0.001,0.1)",
       [](Options& o, const std::string& v, const std::string& n) {
         const std::vector<double> t = numbers(v, n, 2, "M,DEG, e.g. 0.001,0.1");
         o.tolerance_linear = t[0];
         o.tolerance_angular_deg = t[1];
       }},
      {"--verdict-frames", "N", "frames the verdict judges together (ConvergenceParams::window) (10)",
       integer(&Options::verdict_frames)},
      {"--interaction-depth", "constant|desired|current",
       "the depth in the interaction matrix: --depth everywhere (the paper's), or per pixel the\n"
       "renderer's depth image of the desired pose, or of every frame (an RGB-D camera's; a pixel without\n"
       "a reading takes its neighbours') (FeatureParams::interaction_depth) (constant)",
       choice("constant,desired,current", [](Options& o, const std::string& v) { o.interaction_depth = v; })},
      {"--feature-depth", "M",
       "the feature's constant depth (FeatureParams::depth: eq. 22's Z, the witness's plane, the fallback\n"
       "of a depth image without a reading) when it is not the scene's distance --depth, e.g. a depth\n"
       "set 30 % off (0: --depth) (0)",
       real(&Options::feature_depth)},
      {"--depth-camera", "NOISE,HOLES",
       "the RGB-D camera's depth images with --interaction-depth desired|current: Gaussian noise of\n"
       "sigma NOISE Z^2 [m] and the fraction HOLES of 8x8 blocks without a reading (DepthEffects) (0,0)",
       [](Options& o, const std::string& v, const std::string& n) {
         const std::vector<double> d = numbers(v, n, 2, "NOISE,HOLES, e.g. 0.003,0.05");
         o.depth_noise = d[0];
         o.depth_holes = d[1];
       }},
      {"--accel", "A,B",
       "the commands' acceleration limits (CommandLimits::max_linear_acceleration,\n"
       "max_angular_acceleration; config/servo.yaml) [m/s^2], [rad/s^2] (0,0: none)",
       [](Options& o, const std::string& v, const std::string& n) {
         const std::vector<double> a = numbers(v, n, 2, "A,B [m/s^2],[rad/s^2], e.g. 0.5,1.5");
         o.limits.max_linear_acceleration = a[0];
         o.limits.max_angular_acceleration = a[1];
       }},
      {"--ramp-time", "S", "the commands ramp in over S after the start (CommandLimits::ramp_time) [s] (0)",
       [](Options& o, const std::string& v, const std::string& n) { o.limits.ramp_time = number(v, n); }},
      {"--latency", "N", "the simulated robot applies a command N frames after its image (0)",
       integer(&Options::latency_frames)},
      {"--time-constant", "S", "... and its velocity follows as a first-order lag of S [s] (0)",
       real(&Options::time_constant)},
      {"--desired-frames", "N",
       "the desired image is the mean of N frames of the still camera at the goal (its\n"
       "noise / sqrt(N); PositioningParams::desired_frames, the node's desired_frames) (8)",
       integer(&Options::desired_frames)},
      {"--gain", "L", "control gain [1/s] (10)", real(&Options::gain)},
      {"--mu", "M", "Levenberg-Marquardt damping (0.001, the paper's)", real(&Options::mu)},
      {"--blur", "PX", "blur sigma [px] (1.5)", real(&Options::blur)},
      {"--seed", "S", "(1)",
       [](Options& o, const std::string& v, const std::string& n) { o.seed = static_cast<unsigned>(number(v, n)); }},
      {"--threads", "N", "(0: all cores)", integer(&Options::threads)},
      {"--shard", "I/N", "run only the I-th of N disjoint slices of the runs (0-based)",
       [](Options& o, const std::string& v, const std::string& n) {
         const std::vector<std::string> p = split(v, '/');
         if (p.size() != 2)
           throw std::invalid_argument(n + " needs I/N");
         o.shard = static_cast<int>(number(p[0], n));
         o.shards = static_cast<int>(number(p[1], n));
         if (o.shards < 1 || o.shard < 0 || o.shard >= o.shards)
           throw std::invalid_argument(n + " I/N needs 0 <= I < N");
       }},
      {"--csv", "FILE", "one row per run", text(&Options::csv)},
      {"--no-progress", nullptr, "no progress bar on stderr",
       [](Options& o, const std::string&, const std::string&) { o.progress = false; }},
      {"--merge", "OUT IN...", "join shard CSVs into OUT (sorted) and print the summary", nullptr},
  };
  return t;
}

void usage()
{
  std::cout << "hbvs_study: convergence area of the HBVS methods (paper, section V-B, Fig. 5).\n"
               "Options (the protocol's defaults are the paper's where it gives them; the law's are "
               "config/servo.yaml's, --law paper for the paper's):\n";
  for (const Spec& s : table())
  {
    std::string head = std::string("  ") + s.name + (s.arg ? std::string(" ") + s.arg : std::string());
    std::string help = s.help;
    const std::string indent(23, ' ');
    for (size_t p = help.find('\n'); p != std::string::npos; p = help.find('\n', p + 1 + indent.size()))
      help.insert(p + 1, indent);
    std::cout << head << (head.size() < 22 ? std::string(23 - head.size(), ' ') : "\n" + indent) << help << "\n";
  }
}
}  // namespace

int parseOptions(int argc, char** argv, Options& o)
{
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h")
    {
      usage();
      return 0;
    }
    if (a == "--list-methods")
    {
      for (const auto& f : featureRegistry())
        std::printf("%-12s %-7s %s\n", f.name, f.colour ? "colour" : "gray", f.summary);
      return 0;
    }
    if (a == "--merge")
      return merge(argc, argv, i);
    const Spec* spec = nullptr;
    for (const Spec& s : table())
      if (a == s.name && s.set)
        spec = &s;
    if (!spec)
      throw std::invalid_argument("unknown option '" + a + "' (see --help)");
    if (spec->arg && i + 1 >= argc)
      throw std::invalid_argument(a + " needs a value");
    spec->set(o, spec->arg ? argv[++i] : "", a);
  }
  return -1;
}

void prepare(Options& o)
{
  if (o.steps < 1 || o.runs < 1 || o.max_iterations < 1)
    throw std::invalid_argument("--steps, --runs and --max-iterations must be >= 1");
  if (!(o.depth > 0) || !(o.plane_width > 0) || o.width < 32 || o.height < 32)
    throw std::invalid_argument("--depth and --plane-width must be > 0, images at least 32x32");
  if (!(o.image_noise >= 0.0 && o.image_noise <= 100.0))
    throw std::invalid_argument("--image-noise must be in [0, 100] gray levels");
  if (o.desired_frames < 1 || o.desired_frames > 100)
    throw std::invalid_argument("--desired-frames must be in [1, 100]");
  if (o.data_dir.empty())
    o.data_dir = HBVS_DATA_DIR;
  if (o.config_dir.empty())
    o.config_dir = o.data_dir + "/../config";
  VelocityResponse(o.latency_frames, o.time_constant);  // throws on a bad value
  DepthEffects{o.depth_noise, o.depth_holes}.validate();
  {
    ControlParams law;
    law.near_linear = o.near_linear;
    law.near_angular = o.near_angular_deg * M_PI / 180.0;
    law.validate();
  }
  o.settings.clear();
  for (const auto& m : o.methods)
  {
    featureInfo(m);                         // throws on an unknown method
    o.settings.push_back(runSettings(o, m));  // validates every parameter
  }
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
  makeRenderer(o.renderer);  // an unknown renderer stops here, not in a worker thread
}
}  // namespace study
}  // namespace hbvs
