// hbvs_study's parts (src/tools/hbvs_study.cpp is its main): the options, one run of the protocol,
// and the report (a CSV row per run and the summary). No ROS.
#pragma once

#include "hbvs/config.h"
#include "hbvs/sim/simulation.h"

#include <opencv2/core.hpp>

#include <iosfwd>
#include <string>
#include <vector>

namespace hbvs
{
namespace study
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
  std::string config_dir;                                   // config/ (features/<feature>.yaml); default beside data_dir
  /// Configuration keys set (--set KEY=VALUE and the options named after a key), in order, over each
  /// feature's own file (config/features/<feature>.yaml) and the options above: hbvs::applyKeys.
  std::vector<std::pair<std::string, std::string>> keys;
  double plane_width = 0.4;                                 // [m]
  std::string scene_file;                                   // a scene YAML instead of the single plane
  std::vector<double> start;                                // a fixed initial offset (x y z [m], rx ry rz [deg])
  double max_linear = 0.0, max_angular = 0.0;               // saturation [m/s], [rad/s] (0: none)
  bool adaptive = true;                                     // adaptive LM damping (DampingParams), as config/servo.yaml
  double mu_min = 1e-4, mu_max = 1.0, mu_increase = 4.0, engage = 0.01;
  bool damping_rise = false;                                // DampingParams::rise, as config/servo.yaml
  bool hellinger = true;                                    // FeatureParams::hellinger
  int grid_rows = 6, grid_cols = 6, bins = 0;               // FeatureParams grid and bins
  bool paper_law = false;                                  // --law paper: usePaperLaw
  double hue_origin = 0.0;                                  // FeatureParams::hs_synth_hue_origin
  double hs_dark = FeatureParams().hs_dark;                 // FeatureParams::hs_dark
  bool hs_achromatic = FeatureParams().hs_achromatic;       // FeatureParams::hs_achromatic
  double robust_c = -1.0;                                   // FeatureParams::robust_c (-1: the estimator's usual)
  double occlusion = 0.0;                                   // occluder's share of the image area (0: none)
  std::string occluder_texture;                             // its texture (data/textures/astronaut.png)
  cv::Mat occluder;                                         // ... loaded, CV_32FC3
  std::vector<ServoSettings> settings;                      // runSettings of each method (prepare)
  double hs_synth_dark = FeatureParams().hs_synth_dark;     // FeatureParams::hs_synth_dark
  double hue_fade = FeatureParams().hs_synth_hue_fade;      // FeatureParams::hs_synth_hue_fade
  double hog_relative_gradient = FeatureParams().hog_relative_gradient;  // FeatureParams::hog_relative_gradient
  int pyramid = -1;                                         // FeatureParams::pyramid_level
  bool esm = false;                                         // FeatureParams::esm
  bool desired_bins = false;                                // FeatureParams::desired_bins
  double near_switch = 0.001;                               // ControlParams::near_switch, as config/servo.yaml
  double near_release = 10.0;                               // ControlParams::near_release, as config/servo.yaml
  double near_step_switch = 0.01;                           // ControlParams::near_step_switch, as config/servo.yaml
  double near_linear = 0.002, near_angular_deg = 0.5;       // ControlParams::near_linear, near_angular, as config/servo.yaml
  bool saturation_damping = true;                           // ControlParams::saturation_damping, as config/tuning/law.yaml
  double model_memory = 0.75;                               // ControlParams::model_memory, as config/tuning/law.yaml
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
  std::string interaction_depth = "constant";               // FeatureParams::interaction_depth
  double feature_depth = 0.0;                               // FeatureParams::depth if > 0 (else --depth)
  double depth_noise = 0.0, depth_holes = 0.0;              // PositioningParams::depth_camera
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

/// Parses the command line into `o` (option table: study/options.cpp). Returns -1 to go on with the
/// study, or the exit status of an option that is the whole program (--help, --list-methods, --merge).
/// Throws std::invalid_argument naming a bad option.
int parseOptions(int argc, char** argv, Options& o);
/// Refuses bad values here rather than in a worker thread, fills the defaults that depend on others
/// (data directory, texture), each method's settings (runSettings, once) and loads the occluder's
/// texture. Throws std::invalid_argument.
void prepare(Options& o);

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
  int verdict_at = -1;                // PositioningResult::verdict_at
  double verdict_t = 0, verdict_r = 0;  // ... verdict_error [mm], [deg]
};

/// The study's scene (the textured plane, or --scene) and camera (--hfov or --camera).
Scene studyScene(const Options& o);
CameraIntrinsics studyCamera(const Options& o);
/// The parameters of a run of `method`: the feature's own file (config/features/<method>.yaml), the
/// protocol's options, then Options::keys. Throws std::invalid_argument naming a bad one.
ServoSettings runSettings(const Options& o, const std::string& method);
/// One run: its start drawn from (seed, step, run), servoed with runPositioning.
Result runOne(const Options& o, const Scene& scene, const CameraIntrinsics& cam, const Job& j);

extern const char* const kHeader;  ///< the CSV's header line
std::string toCsv(const Result& r);
bool fromCsv(const std::string& line, Result& r);  ///< false: the header or a malformed line
void sortResults(std::vector<Result>& v);           ///< by method, step, run
/// The convergence table per step, the speed and precision per method, and the verdict's confusion matrix.
void summary(const std::vector<Result>& results, std::ostream& os);
/// --merge OUT IN...: argv[i] is --merge.
int merge(int argc, char** argv, int i);
std::vector<std::string> split(const std::string& s, char c);
}  // namespace study
}  // namespace hbvs
