// Counts heap allocations (malloc/calloc/realloc, which operator new and OpenCV's allocator
// use) around a warmed-up servo iteration: there must be none.
#include "hbvs/control_law.h"
#include "hbvs/convergence.h"
#include "hbvs/feature.h"
#include "hbvs/path_follower.h"
#include "test_helpers.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>

extern "C" void* __libc_malloc(size_t);
extern "C" void* __libc_calloc(size_t, size_t);
extern "C" void* __libc_realloc(void*, size_t);

namespace
{
std::atomic<long> g_allocs{0};
}

extern "C" void* malloc(size_t n)
{
  ++g_allocs;
  return __libc_malloc(n);
}
extern "C" void* calloc(size_t a, size_t b)
{
  ++g_allocs;
  return __libc_calloc(a, b);
}
extern "C" void* realloc(void* p, size_t n)
{
  ++g_allocs;
  return __libc_realloc(p, n);
}

using namespace hbvs;

TEST(NoAllocation, WarmServoIterationDoesNotAllocate)
{
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  Renderer r;
  cv::Mat desired, current;
  r.render(s, cam, hbvs_test::desiredPose(), CV_8UC3, desired);
  r.render(s, cam, hbvs_test::desiredPose() * poseFromXyzRpy(0.01, 0, 0.01, 0.02, 0, 0), CV_8UC3, current);
  for (const std::string& t : featureNames())
    for (int level : {0, 1, 2, 3, 4, 5, 6})  // 2: level 0 with esm; 3: level 2 (two pyramid steps); 4: desired_bins; 5: near_bins; 6: robust
  {
    FeatureParams p = hbvs_test::disjointFeature(t);
    p.blur_sigma = level == 1 ? 2.5 : level == 3 ? 5.0 : 2.0;  // level 1 needs blur_sigma >= 1 px
    p.pyramid_level = level == 1 ? 1 : level == 3 ? 2 : 0;
    p.esm = level == 2;
    p.desired_bins = level == 4 && t != "photometric";
    p.near_bins = level == 5 && t != "photometric";
    if (level == 6 && t != "photometric")
    {
      p.robust = "tukey";
      p.robust_engage = 1.0;  // weighted from the first frame (hs_synth's own engage: at its default, every level)
    }
    auto f = Feature::create(p, cam);
    f->setDesired(desired);
    FeatureResult res;
    ControlParams cp;
    // limits far below the step: the trust region's fit by damping runs every frame
    cp.max_linear = 1e-5;
    cp.max_angular = 1e-5;
    cp.saturation_damping = true;
    ConvergenceMonitor monitor;
    GoalWitness witness(cam, p.depth);  // the verdict's, asked every frame here
    witness.setDesired(desired);
    Vector6 offset;
    f->compute(current, res);  // warm-up: buffers get their size
    witness.estimate(current, cp.dof_mask, offset);
    const long before = g_allocs.load();
    for (int k = 0; k < 12; ++k)  // more than the monitor's window
    {
      f->compute(current, res);
      double excess = 0.0;
      const Twist v = computeVelocity(res.H, res.g, cp, nullptr, &excess);
      ASSERT_TRUE(v.allFinite());
      ASSERT_GT(excess, 1.0) << "the fit must run";
      const bool seen = witness.estimate(current, cp.dof_mask, offset);
      ASSERT_NE(monitor.update(Twist::Zero(), 1.0, 1.0, &offset, seen), ServoOutcome::Converged) << "1.4 cm away";
    }
    if (level == 3)
    {
      ASSERT_EQ(f->pyramidLevel(), 2);
    }
    EXPECT_EQ(g_allocs.load() - before, 0) << t << (level == 2 ? " with esm" : level == 4 ? " with desired_bins" : level == 5 ? " with near_bins" : level == 6 ? " with robust weights" : " at pyramid level " + std::to_string(f->pyramidLevel()))
                                           << ": heap allocations in a warm iteration";
    EXPECT_GT(res.cost, 0.0);
  }
}

// Feature::setDepth (interaction_depth current): each frame's depth image into the working level's
// inverse depth, then the per-pixel terms, once warm without an allocation (every feature, level 0 and 1).
TEST(NoAllocation, PerPixelDepthEveryFrameDoesNotAllocate)
{
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  Renderer r;
  cv::Mat desired, current, depth;
  r.render(s, cam, hbvs_test::desiredPose(), CV_8UC3, desired);
  r.render(s, cam, hbvs_test::desiredPose() * poseFromXyzRpy(0.01, 0, 0.01, 0.02, 0, 0), CV_8UC3, current);
  r.depth().copyTo(depth);
  for (const std::string& t : featureNames())
    for (int level : {0, 1})
    {
      FeatureParams p = hbvs_test::disjointFeature(t);
      p.blur_sigma = 2.5;
      p.pyramid_level = level;
      auto f = Feature::create(p, cam);
      f->setDepth(depth, true);
      f->setDesired(desired);
      FeatureResult res;
      f->setDepth(depth);
      f->compute(current, res);  // warm-up
      const long before = g_allocs.load();
      for (int k = 0; k < 5; ++k)
      {
        f->setDepth(depth);
        f->compute(current, res);
      }
      EXPECT_EQ(g_allocs.load() - before, 0) << t << " at level " << level << ": heap allocations with per-pixel depth";
      EXPECT_GT(res.cost, 0.0);
    }
}

// FeatureParams::relight: a light that moves reloads the desired image under it, in the loop; once
// warm, that does not allocate either (hog, its default, with the node's level and overlap).
TEST(NoAllocation, RelightingUnderAMovingLightDoesNotAllocate)
{
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  Renderer r;
  std::mt19937 rng(1);
  cv::Mat desired, dim[2];
  r.render(s, cam, hbvs_test::desiredPose(), CV_8UC1, desired);
  ImageEffects fx;
  for (int i = 0; i < 2; ++i)
  {
    fx.illumination = i ? 0.08 : 0.1;
    r.render(s, cam, hbvs_test::desiredPose() * poseFromXyzRpy(0.01, 0, 0.01, 0.02, 0, 0), CV_8UC1, dim[i], fx, 0.0, rng);
  }
  FeatureParams p = hbvs_test::disjointFeature("hog");
  p.blur_sigma = 2.0;
  auto f = Feature::create(p, cam);
  f->setDesired(desired);
  FeatureResult res;
  f->compute(dim[0], res);  // warm-up: the relit desired image and its terms get their size
  f->compute(dim[1], res);
  const long before = g_allocs.load();
  for (int k = 0; k < 6; ++k)
  {
    f->compute(dim[k % 2], res);
    ASSERT_NEAR(f->light(), k % 2 ? 0.08 : 0.1, 0.003) << "relit at every frame";
  }
  EXPECT_EQ(g_allocs.load() - before, 0) << "heap allocations in a warm iteration that relights";
}

TEST(NoAllocation, WarmRenderDoesNotAllocate)
{
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  Renderer r;
  cv::Mat img;
  r.render(s, cam, hbvs_test::desiredPose(), CV_8UC3, img);
  const long before = g_allocs.load();
  for (int k = 0; k < 5; ++k)
    r.render(s, cam, hbvs_test::desiredPose() * poseFromXyzRpy(0.001 * k, 0, 0, 0, 0.01 * k, 0), CV_8UC3, img);
  EXPECT_EQ(g_allocs.load() - before, 0) << "heap allocations in a warm render";
}

TEST(NoAllocation, WarmPathStepsDoNotAllocateEvenWhenSwitching)
{
  const CameraIntrinsics cam = hbvs_test::camera();
  const Scene s = hbvs_test::planeScene();
  Renderer r;
  std::vector<cv::Mat> kfs(4);
  for (int k = 0; k < 4; ++k)
    r.render(s, cam, hbvs_test::desiredPose() * poseFromXyzRpy(0, 0, 0.02 * k, 0, 0.01 * k, 0), CV_8UC1, kfs[k]);
  FeatureParams fp = hbvs_test::disjointFeature("hog");
  fp.robust = "none";  // config/visual_path_servo.yaml's
  ControlParams cp;
  PathParams pp;
  pp.lookahead = 1.0;
  PathFollower f(fp, cam, cp, pp, forwardCameraMount(0.1, 0.3));
  f.setKeyframes(kfs, {0.0, 0.7, 1.4, 2.1});
  auto run = [&] {
    int switches = 0;
    double t = 0.0;
    for (int k = 0; k < 4; ++k)
      for (int i = 0; i < 4; ++i, t += 0.1)
        switches += f.step(kfs[k], t).switched;
    return switches;
  };
  run();  // warm-up: buffers get their size
  f.reset();
  const long before = g_allocs.load();
  const int switches = run();
  EXPECT_EQ(g_allocs.load() - before, 0) << "heap allocations in warm path steps";
  EXPECT_EQ(switches, 3);
}

TEST(NoAllocation, CounterSeesAllocations)
{
  const long before = g_allocs.load();
  cv::Mat m(100, 100, CV_8UC1);
  std::vector<int> v(1000);
  EXPECT_GE(g_allocs.load() - before, 2);  // the counter itself works
}
