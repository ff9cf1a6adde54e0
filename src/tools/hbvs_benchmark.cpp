// Per-iteration cost of the core (Google Benchmark; not a test). One servo iteration is:
// the histograms of all cells + the interaction matrix + the control law, from an image already
// converted to the feature's input (8-bit gray or BGR), single thread.
//   hbvs_benchmark [--benchmark_filter=...]
#include "hbvs/control_law.h"
#include "hbvs/feature.h"
#include "hbvs/scene.h"
#include "hbvs/se3.h"

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include <cstdlib>
#include <string>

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

void servoIteration(benchmark::State& state, hbvs::FeatureType type)
{
  const int w = static_cast<int>(state.range(0)), h = w * 3 / 4;
  const hbvs::CameraIntrinsics cam = hbvs::CameraIntrinsics::fromFov(w, h, 60.0);
  hbvs::FeatureParams fp;
  fp.type = type;
  fp.blur_sigma = 2.0 * w / 320.0;
  auto f = hbvs::Feature::create(fp, cam);
  hbvs::Renderer r;
  cv::Mat desired, current;
  const int img_type = hbvs::needsColour(type) ? CV_8UC3 : CV_8UC1;
  const double d = M_PI / 180.0;
  r.render(scene(), cam, hbvs::poseFromXyzRpy(0, 0, -0.8, 0, 0, 0), img_type, desired);
  r.render(scene(), cam, hbvs::poseFromXyzRpy(0.02, -0.01, -0.78, 2 * d, -1 * d, 3 * d), img_type, current);
  f->setDesired(desired);
  hbvs::FeatureResult res;
  hbvs::ControlParams cp;
  for (auto _ : state)
  {
    f->compute(current, res);
    hbvs::Twist v = hbvs::computeVelocity(res.H, res.g, cp);
    benchmark::DoNotOptimize(v);
  }
  state.SetLabel(std::to_string(w) + "x" + std::to_string(h));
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
}  // namespace

BENCHMARK_CAPTURE(servoIteration, intensity, hbvs::FeatureType::Intensity)->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(servoIteration, hs_synth, hbvs::FeatureType::HsSynth)->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(servoIteration, hs, hbvs::FeatureType::Hs)->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(servoIteration, hog, hbvs::FeatureType::Hog)->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(servoIteration, photometric, hbvs::FeatureType::Photometric)->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);
BENCHMARK(render)->Args({640, CV_8UC1})->Args({640, CV_8UC3})->Unit(benchmark::kMillisecond);

int main(int argc, char** argv)
{
  cv::setNumThreads(1);  // single core, as the numbers in the README
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
