// Per-iteration cost of the core (Google Benchmark; not a test). One servo iteration is:
// the histograms of all cells + the interaction matrix + the control law, from an image already
// converted to the feature's input (8-bit gray or BGR), single thread.
//   hbvs_benchmark [--benchmark_filter=...]
#include "hbvs/check.h"
#include "hbvs/config.h"
#include "hbvs/control_law.h"
#include "hbvs/convergence.h"
#include "hbvs/feature.h"
#include "hbvs/image_ops.h"
#include "hbvs/path_follower.h"
#include "hbvs/sim/kinematics.h"
#include "hbvs/sim/renderer.h"
#include "hbvs/se3.h"

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include <cstdlib>
#include <string>
#include <vector>

namespace
{
std::string dataDir()
{
  const char* d = std::getenv("HBVS_DATA_DIR");
  return d ? d : HBVS_DATA_DIR;
}

const hbvs::Scene& scene()
{
  static const hbvs::Scene s = hbvs::loadScene(dataDir() + "/../config/scenes/gantry.yaml", dataDir());
  return s;
}

// `type` as the node runs it (hbvs::defaultFeature: config/servo.yaml, config/tuning/*.yaml,
// config/features/<type>.yaml), with the node's blur at 640x480 scaled to an image `width` px wide,
// so that every size sees the same scene detail.
hbvs::FeatureParams nodeFeature(const std::string& type, int width = 640)
{
  hbvs::FeatureParams fp = hbvs::defaultFeature(dataDir() + "/../config", type);
  fp.blur_sigma *= width / 640.0;
  return fp;
}

void servoIteration(benchmark::State& state, const std::string& type)
{
  const int w = static_cast<int>(state.range(0)), h = w * 3 / 4;
  const hbvs::CameraIntrinsics cam = hbvs::CameraIntrinsics::fromFov(w, h, 60.0);
  hbvs::FeatureParams fp = nodeFeature(type, w);
  fp.pyramid_level = static_cast<int>(state.range(1));  // 0: full resolution, -1: automatic
  fp.parallel_cells = state.range(2) != 0;               // 1: the cells on every core
  fp.esm = state.range(3) != 0;                          // 1: the ESM-like interaction matrix
  if (state.range(4) != 0)
    fp = hbvs::refineGrid(fp);  // 1: the finer grid near the goal (FeatureParams::refine_rows, refine_cols)
  cv::setNumThreads(fp.parallel_cells ? cv::getNumberOfCPUs() : 1);
  auto f = hbvs::Feature::create(fp, cam);
  hbvs::Renderer r;
  cv::Mat desired, current;
  const int img_type = hbvs::needsColour(type) ? CV_8UC3 : CV_8UC1;
  const double d = M_PI / 180.0;
  r.render(scene(), cam, hbvs::poseFromXyzRpy(0, 0, -0.8, 0, 0, 0), img_type, desired);
  r.render(scene(), cam, hbvs::poseFromXyzRpy(0.02, -0.01, -0.78, 2 * d, -1 * d, 3 * d), img_type, current);
  const bool depth = state.range(5) != 0;  // 1: each frame's depth image per pixel (interaction_depth current)
  cv::Mat current_depth = r.depth().clone();
  if (depth)
    f->setDepth(current_depth, true);
  f->setDesired(desired);
  hbvs::FeatureResult res;
  hbvs::ControlParams cp;
  for (auto _ : state)
  {
    if (depth)
      f->setDepth(current_depth);
    f->compute(current, res);
    hbvs::Twist v = hbvs::computeVelocity(res.H, res.g, cp);
    benchmark::DoNotOptimize(v);
  }
  state.SetLabel(std::to_string(w) + "x" + std::to_string(h) + ", blur " + hbvs::showNumber(fp.effectiveBlur()) +
                 " px, overlap " + hbvs::showNumber(fp.cell_overlap) + ", worked at " + std::to_string(f->workCamera().width) + "x" +
                 std::to_string(f->workCamera().height) +
                 (fp.parallel_cells ? ", cells on " + std::to_string(cv::getNumberOfCPUs()) + " cores" : "") +
                 (fp.esm ? ", esm" : "") + (depth ? ", per-pixel depth" : ""));
  cv::setNumThreads(1);
}

// A 640x480 depth image [m] reduced to the inverse depth of the automatic level (160x120): the part of
// servoIteration's depth:1 rows that reads the whole depth image (hbvs::inverseDepthAtLevel).
void depthAtLevel(benchmark::State& state)
{
  const hbvs::CameraIntrinsics cam = hbvs::CameraIntrinsics::fromFov(640, 480, 60.0);
  hbvs::Renderer r;
  cv::Mat image, inverse;
  r.render(scene(), cam, hbvs::poseFromXyzRpy(0.02, -0.01, -0.78, 0.03, -0.02, 0.05), CV_8UC1, image);
  const cv::Mat depth = r.depth().clone();
  for (auto _ : state)
  {
    const int missing = hbvs::inverseDepthAtLevel(depth, 2, cv::Size(160, 120), 1.0 / 0.8, inverse);
    benchmark::DoNotOptimize(missing);
  }
  state.SetLabel("640x480 to 160x120");
}

// FeatureParams::relight for hog at 640x480 (the node's blur, the automatic level, one thread): what a
// frame pays for the light's check (relight 0: none; 1/3, the default, with a current image under full
// light: the means only; at 10 % light: the means, the desired image relit once before the loop).
void relight(benchmark::State& state)
{
  const hbvs::CameraIntrinsics cam = hbvs::CameraIntrinsics::fromFov(640, 480, 60.0);
  hbvs::FeatureParams fp = nodeFeature("hog");
  fp.relight = state.range(0) != 0 ? -1.0 : 0.0;
  cv::setNumThreads(1);
  auto f = hbvs::Feature::create(fp, cam);
  hbvs::Renderer r;
  cv::Mat desired, current;
  hbvs::ImageEffects fx;
  fx.illumination = state.range(1) != 0 ? 0.1 : 1.0;
  std::mt19937 rng(1);
  const double d = M_PI / 180.0;
  r.render(scene(), cam, hbvs::poseFromXyzRpy(0, 0, -0.8, 0, 0, 0), CV_8UC1, desired);
  r.render(scene(), cam, hbvs::poseFromXyzRpy(0.02, -0.01, -0.78, 2 * d, -1 * d, 3 * d), CV_8UC1, current, fx, 0.0,
           rng);
  f->setDesired(desired);
  hbvs::FeatureResult res;
  f->compute(current, res);  // the relit desired image, once
  for (auto _ : state)
  {
    f->compute(current, res);
    benchmark::DoNotOptimize(res.cost);
  }
  state.SetLabel(std::string("hog 640x480 mono8, ") + (fp.relight == 0.0 ? "relight 0" : "relight 1/3") + ", " +
                 (fx.illumination < 1.0 ? "10 % light" : "full light") + ", desired image at " +
                 hbvs::showNumber(f->light()));
}

// The verdict's witness (GoalWitness::estimate: the image's alignment to the desired one, coarse to
// fine, at <= 160 px wide), asked on the frames where the twist has nearly settled and every frame a
// verdict holds; 640x480 bgr8, a camera 0.1 mm from the goal.
void witness(benchmark::State& state)
{
  const int w = static_cast<int>(state.range(0)), h = w * 3 / 4;
  const hbvs::CameraIntrinsics cam = hbvs::CameraIntrinsics::fromFov(w, h, 60.0);
  hbvs::Renderer r;
  cv::Mat desired, current;
  r.render(scene(), cam, hbvs::poseFromXyzRpy(0, 0, -0.8, 0, 0, 0), CV_8UC3, desired);
  r.render(scene(), cam, hbvs::poseFromXyzRpy(0.0001, 0, -0.8, 0, 0, 0), CV_8UC3, current);
  hbvs::GoalWitness g(cam, 0.8);
  g.setDesired(desired);
  hbvs::Vector6 offset;
  const hbvs::DofMask all{{true, true, true, true, true, true}};
  for (auto _ : state)
    benchmark::DoNotOptimize(g.estimate(current, all, offset));
  state.SetLabel(std::to_string(w) + "x" + std::to_string(h) + " bgr8: GoalWitness::estimate");
}

void render(benchmark::State& state)
{
  const int w = static_cast<int>(state.range(0)), h = w * 3 / 4;
  const hbvs::CameraIntrinsics cam = hbvs::CameraIntrinsics::fromFov(w, h, 60.0);
  hbvs::Scene one;  // a single plane filling the view, as ViSP's vpImageSimulator is usually used
  one.planes.push_back(scene().planes.front());
  one.planes.back().width = one.planes.back().height = 2.0;
  hbvs::Renderer r;
  cv::Mat img;
  const hbvs::Pose T = hbvs::poseFromXyzRpy(0.02, -0.01, -0.78, 0.03, -0.02, 0.05);
  const int type = static_cast<int>(state.range(1));
  for (auto _ : state)
  {
    r.render(one, cam, T, type, img);
    benchmark::DoNotOptimize(img.data);
  }
  state.SetLabel(std::to_string(w) + "x" + std::to_string(h) + (type == CV_8UC1 ? " mono8" : " bgr8"));
}
// One path-following step as config/visual_path_servo.yaml sets it (HOG, 320x240, look-ahead):
// two features (key-frames k and k+1) and the yaw law; and loading a key-frame set (the yaw
// feed-forward estimate), per key-frame.
void pathStep(benchmark::State& state)
{
  const hbvs::CameraIntrinsics cam = hbvs::CameraIntrinsics::fromFov(320, 240, 60.0);
  const hbvs::Scene s = hbvs::loadScene(dataDir() + "/../config/scenes/corridor.yaml", dataDir());
  const hbvs::Pose mount = hbvs::forwardCameraMount(0.1, 0.3);
  hbvs::Renderer r;
  std::vector<cv::Mat> kfs(2);
  cv::Mat current;
  r.render(s, cam, hbvs::UnicycleRobot(2.0, 0.0, 0.0, mount).cameraPose(), CV_8UC1, kfs[0]);
  r.render(s, cam, hbvs::UnicycleRobot(2.2, 0.0, 0.0, mount).cameraPose(), CV_8UC1, kfs[1]);
  r.render(s, cam, hbvs::UnicycleRobot(2.05, 0.02, 0.03, mount).cameraPose(), CV_8UC1, current);
  hbvs::YamlParams cfg = hbvs::defaultParams(dataDir() + "/../config");
  cfg.load(dataDir() + "/../config/visual_path_servo.yaml");
  const hbvs::ServoSettings node = hbvs::readSettings(cfg, dataDir() + "/../config");
  hbvs::PathParams pp = node.path;
  pp.min_time = 3600.0;  // stay on key-frame 0
  pp.max_time = 0.0;
  hbvs::PathFollower f(node.feature, cam, node.control, pp, mount);
  f.setKeyframes(kfs, {0.0, 0.7});
  double t = 0.0;
  for (auto _ : state)
  {
    hbvs::PathCommand c = f.step(current, t += 0.1);
    benchmark::DoNotOptimize(c);
  }
  state.SetLabel("hog 320x240, 2 key-frames");
}

void keyframeYaw(benchmark::State& state)
{
  const hbvs::CameraIntrinsics cam = hbvs::CameraIntrinsics::fromFov(320, 240, 60.0);
  const hbvs::Scene s = hbvs::loadScene(dataDir() + "/../config/scenes/corridor.yaml", dataDir());
  const hbvs::Pose mount = hbvs::forwardCameraMount(0.1, 0.3);
  hbvs::Renderer r;
  cv::Mat a, b;
  r.render(s, cam, hbvs::UnicycleRobot(2.0, 0.0, 0.0, mount).cameraPose(), CV_8UC1, a);
  r.render(s, cam, hbvs::UnicycleRobot(2.2, 0.0, 0.2, mount).cameraPose(), CV_8UC1, b);
  for (auto _ : state)
  {
    hbvs::YawEstimate y = hbvs::estimateYaw(a, b, cam);
    benchmark::DoNotOptimize(y);
  }
  state.SetLabel("320x240, per key-frame pair");
}
}  // namespace

BENCHMARK(pathStep)->Unit(benchmark::kMillisecond);
BENCHMARK(keyframeYaw)->Unit(benchmark::kMillisecond);
BENCHMARK(render)->Args({640, CV_8UC1})->Args({640, CV_8UC3})->Unit(benchmark::kMillisecond);
BENCHMARK(witness)->ArgName("width")->Arg(200)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK(depthAtLevel)->Unit(benchmark::kMillisecond);
BENCHMARK(relight)->ArgNames({"on", "dim"})->Args({0, 0})->Args({1, 0})->Args({0, 1})->Args({1, 1})->Unit(benchmark::kMillisecond);

int main(int argc, char** argv)
{
  cv::setNumThreads(1);  // single core, as the numbers in the README
  for (const std::string& name : hbvs::featureNames())
    benchmark::RegisterBenchmark(("servoIteration/" + name).c_str(), servoIteration, name)
        ->ArgNames({"width", "pyramid", "parallel", "esm", "refined", "depth"})
        ->Args({320, 0, 0, 0, 0, 0})
        ->Args({320, 0, 0, 1, 0, 0})
        ->Args({640, 0, 0, 0, 0, 0})
        ->Args({640, 0, 0, 0, 0, 1})
        ->Args({640, -1, 0, 0, 0, 0})
        ->Args({640, -1, 0, 0, 0, 1})
        ->Args({640, -1, 0, 0, 1, 0})
        ->Args({640, -1, 1, 0, 0, 0})
        ->Args({1280, -1, 0, 0, 0, 0})
        ->Unit(benchmark::kMillisecond);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
