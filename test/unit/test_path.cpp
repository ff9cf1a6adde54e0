// Visual-path following in the core: the key-frame yaw estimate, the feed-forward, the switch
// rules, bad input, and the corridor's turn followed in process under 60 % light and an occluder.
#include "hbvs/path_follower.h"
#include "hbvs/sim/simulation.h"
#include "test_helpers.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <random>
#include <stdexcept>

using namespace hbvs;
using hbvs_test::kDeg;

namespace
{
const Scene& corridor()
{
  static const Scene s = loadScene(std::string(HBVS_SOURCE_DIR) + "/config/scenes/corridor.yaml", hbvs_test::dataDir());
  return s;
}

// The settings of config/visual_path_servo.yaml and config/visual_path_sim.yaml.
const CameraIntrinsics kCam = CameraIntrinsics::fromFov(320, 240, 60.0);
const Pose kMount = forwardCameraMount(0.1, 0.3);
constexpr double kSpeed = 0.3;

FeatureParams hogParams()
{
  FeatureParams fp = hbvs_test::disjointFeature("hog");
  fp.depth = 2.0;
  fp.blur_sigma = 2.0;
  fp.blur_scale = 1.0;
  fp.robust = "none";  // config/visual_path_servo.yaml's
  return fp;
}

ControlParams yawControl()
{
  ControlParams cp;
  cp.lambda = 5.0;
  cp.mu = 0.1;
  cp.max_angular = 1.0;
  return cp;
}

PathParams pathParams()
{
  PathParams pp;
  pp.forward_speed = kSpeed;
  pp.switch_ratio = 0.9;
  pp.min_time = 0.3;
  pp.max_time = 1.0;
  pp.end_time = 0.3;
  pp.lookahead = 1.0;
  return pp;
}

// The corridor's turn (config/scenes/corridor.yaml, path 'turn': 4 m along leg A from x = 5, the left
// quarter turn of radius 1 m, 3 m up leg B); 10 Hz, key-frames at 1.5 Hz.
const RecordedPath& turnPath()
{
  static const ScriptedPath drive = loadScenePath(HBVS_SOURCE_DIR "/config/scenes/corridor.yaml", "turn");
  static const RecordedPath p =
      recordPath(corridor(), kCam, kMount, drive.segments, drive.origin, kSpeed, 10.0, 1.5, CV_8UC1, true);
  return p;
}

cv::Mat view(double x, double y, double yaw)
{
  Renderer r;
  cv::Mat img;
  r.render(corridor(), kCam, UnicycleRobot(x, y, yaw, kMount).cameraPose(), CV_8UC1, img);
  return img;
}
}  // namespace

TEST(PathFollower, EstimateYawOfRenderedRotations)
{
  // Pure rotations about the vertical axis, and rotations combined with a 0.2 m step forward
  // (a key-frame interval): within 0.3 deg and 0.5 deg.
  const cv::Mat from = view(2.0, 0.1, 0.0);
  for (double deg : {-15.0, -8.0, -3.0, 0.0, 4.0, 10.0, 15.0})
  {
    const YawEstimate turn = estimateYaw(from, view(2.0, 0.1, deg * kDeg), kCam);
    const YawEstimate step = estimateYaw(from, view(2.2, 0.1, deg * kDeg), kCam);
    EXPECT_NEAR(turn.yaw / kDeg, deg, 0.3) << deg;
    EXPECT_NEAR(step.yaw / kDeg, deg, 0.5) << deg;
    // a rigid scene: the cells agree, the estimate is trusted
    EXPECT_GE(turn.confidence, 0.5) << deg;
    EXPECT_GE(step.confidence, 0.5) << deg;
  }
  EXPECT_THROW(estimateYaw(from, cv::Mat(), kCam), std::invalid_argument);
  EXPECT_THROW(estimateYaw(from, cv::Mat(120, 160, CV_8UC1, cv::Scalar(0)), kCam), std::invalid_argument);
}

TEST(PathFollower, YawOfAStillCameraWithAMovingForegroundIsNotTrusted)
{
  // Two images of a still camera while an object crosses the view (the simulator's occluder,
  // textured and flat gray, at several speeds): the yaw is not trusted, so no feed-forward turn is
  // invented; the same images without the object give a trusted yaw of zero.
  Renderer r;
  std::mt19937 rng(1);
  const Pose T = UnicycleRobot(2.0, 0.1, 0.0, kMount).cameraPose();
  cv::Mat texture(64, 64, CV_32FC3);
  cv::randu(texture, cv::Scalar::all(0.1), cv::Scalar::all(0.9));
  cv::GaussianBlur(texture, texture, cv::Size(0, 0), 2.0);
  for (bool textured : {false, true})
    for (double speed : {0.05, 0.1, 0.2})
    {
      ImageEffects fx;
      fx.occluder = true;
      fx.occluder_speed = speed;
      fx.occluder_rect = cv::Rect2d(0.4, 0.15, 0.12, 0.45);
      if (textured)
        fx.occluder_texture = texture;
      cv::Mat a, b;
      r.render(corridor(), kCam, T, CV_8UC1, a, fx, 0.0, rng);
      r.render(corridor(), kCam, T, CV_8UC1, b, fx, 0.5, rng);
      const YawEstimate e = estimateYaw(a, b, kCam);
      std::printf("[ yaw ] still camera, %s object at %.2f widths/s: yaw %.2f deg, confidence %.2f "
                  "(peak %.2f, second %.2f, %d of 4 halves agree)\n",
                  textured ? "textured" : "gray", speed, e.yaw / kDeg, e.confidence, e.peak, e.second_peak,
                  e.agreeing_halves);
      EXPECT_TRUE(std::abs(e.yaw) < 0.3 * kDeg || e.confidence < PathParams().min_yaw_confidence)
          << (textured ? "textured" : "gray") << " at " << speed;
    }
  // Key-frames "recorded" by a still camera while a textured object crosses the view: the
  // follower's feed-forward invents no turn.
  ImageEffects fx;
  fx.occluder = true;
  fx.occluder_speed = 0.2;
  fx.occluder_rect = cv::Rect2d(0.3, 0.15, 0.12, 0.45);
  fx.occluder_texture = texture;
  std::vector<cv::Mat> kfs(6);
  std::vector<double> stamps;
  for (size_t k = 0; k < kfs.size(); ++k)
  {
    r.render(corridor(), kCam, T, CV_8UC1, kfs[k], fx, 0.5 * k, rng);
    stamps.push_back(0.5 * k);
  }
  PathFollower f(hogParams(), kCam, yawControl(), pathParams(), kMount);
  f.setKeyframes(kfs, stamps);
  for (int k = 0; k < f.size(); ++k)
    EXPECT_LT(std::abs(f.feedforwardRate(k)), 0.3 * kDeg / 0.5) << "key-frame " << k;
  // ... which is the confidence's doing: trusting every estimate, the object's motion feeds forward
  PathParams trusting = pathParams();
  trusting.min_yaw_confidence = 0.0;
  PathFollower g(hogParams(), kCam, yawControl(), trusting, kMount);
  g.setKeyframes(kfs, stamps);
  double invented = 0.0;
  for (int k = 0; k < g.size(); ++k)
    invented = std::max(invented, std::abs(g.feedforwardRate(k)));
  std::printf("[ yaw ] still camera, object crossing: feed-forward up to %.3f rad/s trusting every estimate, "
              "%d of %d intervals untrusted with the default confidence\n",
              invented, f.untrustedIntervals(), f.size() - 1);
  EXPECT_GT(invented, 0.3 * kDeg / 0.5);
  cv::Mat a;
  r.render(corridor(), kCam, T, CV_8UC1, a);
  const YawEstimate still = estimateYaw(a, a, kCam);
  EXPECT_NEAR(still.yaw, 0.0, 1e-4);  // the sub-pixel parabola
  EXPECT_GE(still.confidence, 0.9);
}

TEST(PathFollower, FeedforwardIsTheRecordedTurnRate)
{
  const RecordedPath& rec = turnPath();
  PathFollower f(hogParams(), kCam, yawControl(), pathParams(), kMount);
  f.setKeyframes(rec.keyframes, rec.keyframe_stamps);
  int in_turn = 0, straight = 0;
  for (int k = 1; k + 1 < f.size(); ++k)
  {
    // the recorded yaw rate around key-frame k, from the ground truth
    const double truth = (rec.keyframe_poses[k + 1][2] - rec.keyframe_poses[k - 1][2]) /
                         (rec.keyframe_stamps[k + 1] - rec.keyframe_stamps[k - 1]);
    EXPECT_NEAR(f.feedforwardRate(k), truth, 0.02) << "key-frame " << k;
    in_turn += truth > 0.25;
    straight += std::abs(truth) < 1e-9;
  }
  EXPECT_GE(in_turn, 5);  // the turn (0.3 rad/s) spans several key-frames
  EXPECT_GE(straight, 20);
}

TEST(PathFollower, CommandOnAKeyframeAndYawFeedbackSign)
{
  const RecordedPath& rec = turnPath();
  PathParams pp = pathParams();
  pp.feedforward = false;
  pp.compensate_forward = false;
  PathFollower f(hogParams(), kCam, yawControl(), pp, kMount);
  const int k = 10;  // on leg A, heading +x
  f.setKeyframes({rec.keyframes[k]});
  const BasePose2 b = rec.keyframe_poses[k];
  // the key-frame itself: nothing to correct, the forward speed as configured
  PathCommand c = f.step(rec.keyframes[k], 0.0);
  EXPECT_EQ(c.linear, kSpeed);
  EXPECT_EQ(c.angular, 0.0);
  // yawed left (counter-clockwise) of the key-frame: turn right, and vice versa
  for (double deg : {2.0, 5.0})
  {
    f.reset();
    EXPECT_LT(f.step(view(b[0], b[1], b[2] + deg * kDeg), 0.0).angular, -0.01) << deg;
    f.reset();
    EXPECT_GT(f.step(view(b[0], b[1], b[2] - deg * kDeg), 0.0).angular, 0.01) << deg;
  }
  // with the feed-forward (and no look-ahead), the key-frame itself commands exactly the recorded turn rate
  pp.feedforward = true;
  pp.lookahead = 0.0;
  PathFollower g(hogParams(), kCam, yawControl(), pp, kMount);
  g.setKeyframes(rec.keyframes, rec.keyframe_stamps);
  EXPECT_EQ(g.step(rec.keyframes[0], 0.0).angular, g.feedforwardRate(0));
}

TEST(PathFollower, SwitchesOneKeyframeAtATimeAndNeverBeforeMinTime)
{
  const RecordedPath& rec = turnPath();
  PathParams pp = pathParams();
  pp.max_time = 0.0;
  pp.min_time = 0.3;
  PathFollower f(hogParams(), kCam, yawControl(), pp, kMount);
  f.setKeyframes(rec.keyframes, rec.keyframe_stamps);
  // At 10 Hz the camera shows key-frame 1 for 5 frames: the follower finds it is there (PathLocaliser)
  // and stays (nothing matches better than an exact match). Then it shows key-frame 3: the index may only
  // grow one at a time, min_time apart, up to 3 and not beyond.
  std::vector<int> seq;
  for (int i = 0; i < 5; ++i)
    seq.push_back(f.step(rec.keyframes[1], 0.1 * i).keyframe);
  EXPECT_EQ(seq, (std::vector<int>{1, 1, 1, 1, 1}));
  int last_switch = 0;
  for (int i = 5; i < 40; ++i)
  {
    seq.push_back(f.step(rec.keyframes[3], 0.1 * i).keyframe);
    const int step = seq[i] - seq[i - 1];
    EXPECT_TRUE(step == 0 || step == 1) << "frame " << i;
    if (step == 1)
    {
      EXPECT_GE(0.1 * (i - last_switch), pp.min_time - 1e-9) << "frame " << i;
      last_switch = i;
    }
    EXPECT_LE(seq[i], 3);
  }
  EXPECT_EQ(seq.back(), 3);  // it did walk up to key-frame 3
  // With max_time, a view that keeps matching the current key-frame does not stall the robot: at
  // 10 Hz for 3.05 s, one key-frame a second.
  pp.max_time = 1.0;
  PathFollower g(hogParams(), kCam, yawControl(), pp, kMount);
  g.setKeyframes(rec.keyframes, rec.keyframe_stamps);
  int k = 0;
  for (int i = 0; i <= 30; ++i)
    k = g.step(rec.keyframes[0], 0.1 * i).keyframe;
  EXPECT_EQ(k, 3);
}

TEST(PathFollower, PacingFollowsTheStampsNotTheFrameRate)
{
  // The same 3 s of a view that keeps matching key-frame 0, at 10, 30 and 60 Hz and at 30 Hz with
  // two frames in three dropped: max_time moves on one key-frame a second at every rate.
  const RecordedPath& rec = turnPath();
  PathParams pp = pathParams();
  for (const auto& [rate, keep_every] : std::vector<std::pair<double, int>>{{10, 1}, {30, 1}, {60, 1}, {30, 3}})
  {
    PathFollower f(hogParams(), kCam, yawControl(), pp, kMount);
    f.setKeyframes(rec.keyframes, rec.keyframe_stamps);
    int k = 0;
    for (int i = 0; i <= static_cast<int>(3.0 * rate); i += keep_every)
      k = f.step(rec.keyframes[0], i / rate).keyframe;
    EXPECT_EQ(k, 3) << rate << " Hz, every " << keep_every << " frame(s)";
  }
  // a replay that starts over (stamps go back) restarts the timers instead of switching at once
  PathFollower f(hogParams(), kCam, yawControl(), pp, kMount);
  f.setKeyframes(rec.keyframes, rec.keyframe_stamps);
  f.step(rec.keyframes[0], 100.0);
  EXPECT_EQ(f.step(rec.keyframes[0], 0.0).keyframe, 0);
  EXPECT_EQ(f.step(rec.keyframes[0], 0.5).keyframe, 0);
  EXPECT_EQ(f.step(rec.keyframes[0], 1.0).keyframe, 1);
  EXPECT_THROW(f.step(rec.keyframes[0], std::nan("")), std::invalid_argument);
}

TEST(PathFollower, NewFeatureParamsKeepThePlaceOnThePath)
{
  const RecordedPath& rec = turnPath();
  PathFollower f(hogParams(), kCam, yawControl(), pathParams(), kMount);
  f.setKeyframes(rec.keyframes, rec.keyframe_stamps);
  for (int i = 0; i < 5; ++i)
    f.step(rec.keyframes[1], 0.1 * i);
  ASSERT_EQ(f.keyframe(), 1);
  FeatureParams fp = hogParams();
  fp.depth = 3.0;
  f.setFeatureParams(fp);
  EXPECT_EQ(f.keyframe(), 1);
  const PathCommand c = f.step(rec.keyframes[1], 0.5);
  EXPECT_EQ(c.keyframe, 1);
  EXPECT_NEAR(f.result().cost, 0.0, 1e-12);  // still compared with key-frame 1
  fp.depth = -1.0;
  EXPECT_THROW(f.setFeatureParams(fp), std::invalid_argument);
  EXPECT_EQ(f.step(rec.keyframes[1], 0.6).keyframe, 1);  // unchanged by the refused parameters
}

TEST(PathFollower, FinishesAtTheLastKeyframe)
{
  const RecordedPath& rec = turnPath();
  PathFollower f(hogParams(), kCam, yawControl(), pathParams(), kMount);
  f.setKeyframes({rec.keyframes.end() - 2, rec.keyframes.end()},
                 {rec.keyframe_stamps.end() - 2, rec.keyframe_stamps.end()});
  const BasePose2 b = rec.keyframe_poses.back();
  // approaching the last key-frame and driving past it at 0.3 m/s (10 Hz): finished end_time after
  // the best view
  bool finished = false;
  double at = 0.0, t = 0.0;
  for (double d = -0.3; d < 0.5 && !finished; d += 0.03, t += 0.1)
  {
    const PathCommand c = f.step(view(b[0] + d * std::cos(b[2]), b[1] + d * std::sin(b[2]), b[2]), t);
    finished = c.finished;
    at = d;
    if (finished)
    {
      EXPECT_EQ(c.angular, 0.0);
      EXPECT_EQ(c.linear, 0.0);
    }
  }
  EXPECT_TRUE(finished);
  EXPECT_NEAR(at, 3 * 0.03, 0.035);
  EXPECT_TRUE(f.finished());
  EXPECT_TRUE(f.step(rec.keyframes.back(), t).finished);  // and stays so until reset()
  f.reset();
  EXPECT_FALSE(f.step(rec.keyframes.back(), t).finished);
}

TEST(PathFollower, RejectsBadInput)
{
  PathFollower f(hogParams(), kCam, yawControl(), pathParams(), kMount);
  const cv::Mat good = view(2.0, 0.0, 0.0);
  EXPECT_THROW(f.step(good, 0.0), std::invalid_argument);  // no key-frames yet
  EXPECT_THROW(f.setKeyframes({}), std::invalid_argument);
  EXPECT_THROW(f.setKeyframes({good, good}, {0.0}), std::invalid_argument);        // a stamp per key-frame
  EXPECT_THROW(f.setKeyframes({good, good}, {1.0, 1.0}), std::invalid_argument);   // increasing
  EXPECT_THROW(f.setKeyframes({good, cv::Mat(120, 160, CV_8UC1)}, {0.0, 1.0}), std::invalid_argument);
  try
  {
    f.setKeyframes({good, cv::Mat(120, 160, CV_8UC1)}, {0.0, 1.0});
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("key-frame 1"), std::string::npos) << e.what();
  }
  f.setKeyframes({good, good}, {0.0, 1.0});
  EXPECT_THROW(f.step(cv::Mat(), 0.0), std::invalid_argument);
  EXPECT_THROW(f.step(good, std::nan("")), std::invalid_argument);
  cv::Mat nan(kCam.height, kCam.width, CV_32FC1, cv::Scalar(std::nan("")));
  EXPECT_THROW(f.step(nan, 0.1), std::invalid_argument);
  // parameters
  for (auto bad : {+[](PathParams& p) { p.switch_ratio = 0.0; }, +[](PathParams& p) { p.min_time = -1.0; },
                   +[](PathParams& p) { p.max_time = -1.0; }, +[](PathParams& p) { p.end_time = 0.0; },
                   +[](PathParams& p) { p.min_time = std::nan(""); }, +[](PathParams& p) { p.min_yaw_confidence = 1.5; },
                   +[](PathParams& p) { p.lookahead = -1.0; }, +[](PathParams& p) { p.decision_cells = 0.0; },
                   +[](PathParams& p) { p.decision_cells = 1.5; }, +[](PathParams& p) { p.forward_speed = 1e9; },
                   +[](PathParams& p) { p.forward_speed = std::nan(""); }})
  {
    PathParams p = pathParams();
    bad(p);
    EXPECT_THROW(p.validate(), std::invalid_argument);
    EXPECT_THROW(PathFollower(hogParams(), kCam, yawControl(), p, kMount), std::invalid_argument);
  }
}

TEST(PathFollower, FollowsTheCorridorTurnUnderDimLightAndAnOccluder)
{
  const RecordedPath& rec = turnPath();
  PathFollower f(hogParams(), kCam, yawControl(), pathParams(), kMount);
  f.setKeyframes(rec.keyframes, rec.keyframe_stamps);
  PathFollowingParams q;
  q.effects.illumination = 0.6;
  q.effects.occluder = true;
  q.effects.occluder_speed = 0.15;
  const PathFollowingResult r =
      runPathFollowing(corridor(), kCam, f, kMount, rec, BasePose2(5.0, 0.05, 3.0 * kDeg), q);
  std::printf("[ path ] %d/%zu key-frames, %zu frames, final %.3f m, max lateral deviation %.3f m\n", r.reached,
              rec.keyframes.size(), r.trajectory.size(), r.final_position_error, r.max_lateral_deviation);
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_TRUE(r.finished);
  EXPECT_TRUE(r.in_order);
  EXPECT_EQ(r.reached, static_cast<int>(rec.keyframes.size()));
  EXPECT_LT(r.final_position_error, 0.15);
  EXPECT_LT(r.max_lateral_deviation, 0.2);
}

TEST(PathFollower, OpenLoopReplayOfTheRecordingCommandsTheRecordedTurnRate)
{
  // The recording itself played back at 30 Hz as the live stream (the camera moves exactly as
  // recorded, whatever is commanded): in the turn the commanded yaw rate is the true one (0.3 rad/s
  // at 0.3 m/s on the 1 m radius), on the straight legs about zero. Feed-forward and feedback must
  // not add up to more than the recorded turn.
  const double rate = 30.0;
  static const ScriptedPath drive = loadScenePath(HBVS_SOURCE_DIR "/config/scenes/corridor.yaml", "turn");
  const RecordedPath rec =
      recordPath(corridor(), kCam, kMount, drive.segments, drive.origin, kSpeed, rate, 1.5, CV_8UC1, true);
  PathFollower f(hogParams(), kCam, yawControl(), pathParams(), kMount);
  f.setKeyframes(rec.keyframes, rec.keyframe_stamps);
  Renderer r;
  cv::Mat img;
  double turn_sum = 0.0, straight_worst = 0.0;
  int turn_n = 0;
  for (size_t i = 0; i + 1 < rec.trajectory.size(); ++i)
  {
    const BasePose2& p = rec.trajectory[i];
    r.render(corridor(), kCam, UnicycleRobot(p[0], p[1], p[2], kMount).cameraPose(), CV_8UC1, img);
    const PathCommand c = f.step(img, i / rate);
    if (c.finished)
      break;
    const double truth = (rec.trajectory[i + 1][2] - p[2]) * rate;
    // well inside the turn / the straight legs (a key-frame interval away from the bends)
    const double s = kSpeed * i / rate;
    if (s > 4.0 + 0.3 && s < 4.0 + M_PI / 2 - 0.3)
    {
      turn_sum += c.angular;
      ++turn_n;
      EXPECT_NEAR(truth, 0.3, 1e-6);
    }
    else if ((s > 0.5 && s < 4.0 - 0.5) || (s > 4.0 + M_PI / 2 + 0.5 && s < 4.0 + M_PI / 2 + 2.5))
      straight_worst = std::max(straight_worst, std::abs(c.angular));
  }
  ASSERT_GT(turn_n, 50);
  const double turn_mean = turn_sum / turn_n;
  std::printf("[ replay ] 30 Hz open loop: mean commanded yaw rate in the turn %.3f rad/s (truth 0.300), "
              "worst on the straight legs %.3f rad/s\n",
              turn_mean, straight_worst);
  EXPECT_NEAR(turn_mean, 0.3, 0.06);
  EXPECT_LT(straight_worst, 0.1);
}

// Where on the path (PathLocaliser): each key-frame finds itself; a view between two key-frames, yawed
// and off to the side, finds a neighbour, with a confidence above keyframe_lost_confidence's 0.5;
// a view of another corridor (the same walls, other textures) matches nothing that well.
// Key-frames by content: a view sliding past a texture is one key-frame as long as the 64-column
// correlation's shift search finds it, a new one beyond; the confidences are those of
// scripts/hbvs_keyframes.py's own measure on the same images (0.949890, 0.950077, 0.601514: the
// rostest keyframes computes them in Python), so the recorded and the simulated key-frames agree.
TEST(KeyframeSelector, TakesAViewThatNoLongerMatches)
{
  cv::Mat tex(48, 400, CV_8UC1);
  for (int v = 0; v < tex.rows; ++v)
    for (int u = 0; u < tex.cols; ++u)
      tex.at<uchar>(v, u) = static_cast<uchar>(
          std::floor(127.5 + 60.0 * std::sin(0.37 * u) + 40.0 * std::cos(0.23 * v + 0.011 * u * u / 10.0)));
  auto view = [&](int dx) { return tex(cv::Rect(dx, 0, 128, 48)).clone(); };
  KeyframeSelector sel(0.8);
  EXPECT_FALSE(sel.changed(view(0))) << "no key-frame yet";
  sel.take(view(0));
  EXPECT_FALSE(sel.changed(view(1)));
  EXPECT_NEAR(sel.confidence(), 0.949890, 1e-4);
  EXPECT_FALSE(sel.changed(view(3)));
  EXPECT_NEAR(sel.confidence(), 0.950077, 1e-4);
  EXPECT_TRUE(sel.changed(view(21))) << "beyond the shift search: a new key-frame";
  EXPECT_NEAR(sel.confidence(), 0.601514, 1e-4);
  sel.take(view(21));
  EXPECT_FALSE(sel.changed(view(22)));
  EXPECT_THROW(KeyframeSelector(0.0), std::invalid_argument);
  EXPECT_THROW(KeyframeSelector(1.0), std::invalid_argument);
}

TEST(PathLocaliser, FindsTheKeyframeOfAViewAndNotOfAnotherScene)
{
  const RecordedPath& rec = turnPath();
  PathLocaliser loc;
  loc.setKeyframes(rec.keyframes);
  const int n = loc.size();
  for (int k = 0; k < n; k += 5)
  {
    const PlaceMatch m = loc.locate(rec.keyframes[k]);
    EXPECT_EQ(m.keyframe, k);
    EXPECT_GT(m.confidence, 0.999);
  }
  for (int k : {5, 20, 33})
  {
    const BasePose2 a = rec.keyframe_poses[k], b = rec.keyframe_poses[k + 1];
    const BasePose2 mid = 0.5 * (a + b);
    const PlaceMatch m = loc.locate(view(mid[0] - 0.05 * std::sin(mid[2]), mid[1] + 0.05 * std::cos(mid[2]), mid[2] + 3 * kDeg));
    EXPECT_LE(std::abs(m.keyframe - k), 1) << k;
    EXPECT_GT(m.confidence, 0.5) << k;
  }
  const Scene other = loadScene(std::string(HBVS_SOURCE_DIR) + "/config/scenes/corridor_other.yaml", hbvs_test::dataDir());
  Renderer r;
  for (int k : {5, 20, 33})
  {
    cv::Mat img;
    const BasePose2 p = rec.keyframe_poses[k];
    r.render(other, kCam, UnicycleRobot(p[0], p[1], p[2], kMount).cameraPose(), CV_8UC1, img);
    EXPECT_LT(loc.locate(img).confidence, 0.5) << k;
  }
  EXPECT_THROW(loc.locate(cv::Mat(10, 10, CV_8UC1, cv::Scalar(0))), std::invalid_argument);
  EXPECT_THROW(loc.locate(cv::Mat(kCam.height, kCam.width, CV_32FC1, cv::Scalar(std::nan("")))), std::invalid_argument);
  EXPECT_THROW(loc.setKeyframes({}), std::invalid_argument);
}

// The follower started part-way along the path begins at the key-frame it sees; a view of another
// scene stops it (zero command at once, lost after kLostTime); the path's view again, and it goes on
// from there.
TEST(PathFollower, StartsWhereItIsAndIsLostOffThePath)
{
  const RecordedPath& rec = turnPath();
  PathFollower f(hogParams(), kCam, yawControl(), pathParams(), kMount);
  f.setKeyframes(rec.keyframes, rec.keyframe_stamps);
  const BasePose2 p = rec.keyframe_poses[20];
  PathCommand c = f.step(view(p[0], p[1], p[2] + 2 * kDeg), 0.0);
  EXPECT_TRUE(c.located);
  EXPECT_FALSE(c.lost);
  EXPECT_LE(std::abs(c.keyframe - 20), 1);
  EXPECT_GT(c.linear, 0.0);
  const Scene other = loadScene(std::string(HBVS_SOURCE_DIR) + "/config/scenes/corridor_other.yaml", hbvs_test::dataDir());
  Renderer r;
  cv::Mat elsewhere;
  r.render(other, kCam, UnicycleRobot(p[0], p[1], p[2], kMount).cameraPose(), CV_8UC1, elsewhere);
  double t = 0.1;
  c = f.step(elsewhere, t);
  EXPECT_FALSE(c.lost);  // not yet: kLostTime
  EXPECT_EQ(c.linear, 0.0);
  EXPECT_EQ(c.angular, 0.0);
  while (!c.lost && t < 2.0)
    c = f.step(elsewhere, t += 0.1);
  EXPECT_TRUE(c.lost);
  EXPECT_NEAR(t, 0.1 + kLostTime, 1e-9);
  EXPECT_EQ(c.linear, 0.0);
  EXPECT_EQ(c.angular, 0.0);
  EXPECT_TRUE(f.step(elsewhere, t += 0.1).lost);
  const BasePose2 q = rec.keyframe_poses[30];
  c = f.step(view(q[0], q[1], q[2]), t += 0.1);
  EXPECT_TRUE(c.located);
  EXPECT_FALSE(c.lost);
  EXPECT_LE(std::abs(c.keyframe - 30), 1);
  // lost_confidence 0: never lost
  PathParams never = pathParams();
  never.lost_confidence = 0.0;
  PathFollower g(hogParams(), kCam, yawControl(), never, kMount);
  g.setKeyframes(rec.keyframes, rec.keyframe_stamps);
  for (int i = 0; i < 10; ++i)
    EXPECT_FALSE(g.step(elsewhere, 0.1 * i).lost);
  PathParams bad = pathParams();
  bad.lost_confidence = 1.0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}
