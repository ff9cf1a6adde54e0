// hbvs_path_study: visual-path following in process (core + renderer, no roscore). Records the
// corridor path of visual_path_demo.launch (or a shorter one), extracts key-frames at 1.5 Hz and
// follows them from a grid of start offsets, under the demo's conditions by default; one line per
// run with the demo's metrics, then the worst and median. The settings default to
// config/visual_path_{servo,sim}.yaml and config/servo.yaml's path-mode block.
//
//   hbvs_path_study [name value ...]
//     speed 0.3        forward speed of recording and following [m/s]
//     short 0          1: 4 m, the turn, 3 m (the rostest's path) instead of the demo's 9 m, turn, 8 m
//     grid 1           1: starts at lateral {-0.1, 0, 0.1} m x yaw {-5, 0, 5} deg; 0: one start
//     y0 0.05 yaw0 3   the start when grid is 0 [m], [deg]
//     illumination 0.6 occluder 1
//     gain 5 mu 0.1 max_angular 1 switch_ratio 0.9 min_time 0.3 max_time 1 end_time 0.3
//     lookahead 1 decision_cells 0.75 feedforward 1 compensate_forward 1 depth 2 blur 2 blur_scale 1
#include "hbvs/sim/simulation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

using namespace hbvs;

int main(int argc, char** argv)
{
  std::map<std::string, double> a{{"speed", 0.3},        {"short", 0},        {"grid", 1},          {"y0", 0.05},
                                  {"yaw0", 3},           {"illumination", 0.6}, {"occluder", 1},    {"gain", 5},
                                  {"mu", 0.1},           {"max_angular", 1},  {"switch_ratio", 0.9}, {"min_time", 0.3},
                                  {"max_time", 1.0},     {"end_time", 0.3},   {"lookahead", 1},     {"decision_cells", 0.75},
                                  {"feedforward", 1},    {"compensate_forward", 1}, {"depth", 2},   {"blur", 2},
                                  {"blur_scale", 1}};
  if (argc % 2 == 0)
  {
    std::fprintf(stderr, "usage: %s [name value ...]  (see the source's header for the names)\n", argv[0]);
    return 2;
  }
  for (int i = 1; i + 1 < argc; i += 2)
  {
    if (!a.count(argv[i]))
    {
      std::fprintf(stderr, "hbvs_path_study: unknown option '%s'\n", argv[i]);
      return 2;
    }
    char* end = nullptr;
    a[argv[i]] = std::strtod(argv[i + 1], &end);
    if (end == argv[i + 1] || *end != '\0')
    {
      std::fprintf(stderr, "hbvs_path_study: '%s' is not a number (option %s)\n", argv[i + 1], argv[i]);
      return 2;
    }
  }
  try
  {
    const std::string src = HBVS_SOURCE_DIR;
    const Scene scene = loadScene(src + "/config/scenes/corridor.yaml", src + "/data");
    const CameraIntrinsics cam = CameraIntrinsics::fromFov(320, 240, 60.0);
    const Pose mount = forwardCameraMount(0.1, 0.3);
    const bool shortPath = a["short"] > 0;
    const ScriptedPath drive = loadScenePath(src + "/config/scenes/corridor.yaml", shortPath ? "turn" : "full");
    const RecordedPath rec =
        recordPath(scene, cam, mount, drive.segments, drive.origin, a["speed"], 10.0, 1.5, CV_8UC1, true);
    FeatureParams fp;
    fp.type = "hog";
    fp.depth = a["depth"];
    fp.blur_sigma = a["blur"];
    fp.blur_scale = a["blur_scale"];  // config/visual_path_servo.yaml's
    ControlParams cp;
    cp.lambda = a["gain"];
    cp.mu = a["mu"];
    cp.max_angular = a["max_angular"];
    PathParams pp;
    pp.forward_speed = a["speed"];
    pp.switch_ratio = a["switch_ratio"];
    pp.min_time = a["min_time"];
    pp.max_time = a["max_time"];
    pp.end_time = a["end_time"];
    pp.lookahead = a["lookahead"];
    pp.decision_cells = a["decision_cells"];
    pp.feedforward = a["feedforward"] > 0;
    pp.compensate_forward = a["compensate_forward"] > 0;
    PathFollower follower(fp, cam, cp, pp, mount);
    follower.setKeyframes(rec.keyframes, rec.keyframe_stamps);
    PathFollowingParams q;
    q.effects.illumination = a["illumination"];
    q.effects.occluder = a["occluder"] > 0;
    q.effects.occluder_speed = 0.15;
    std::vector<std::pair<double, double>> starts;
    if (a["grid"] > 0)
    {
      for (double y : {-0.1, 0.0, 0.1})
        for (double w : {-5.0, 0.0, 5.0})
          starts.emplace_back(y, w);
    }
    else
      starts.emplace_back(a["y0"], a["yaw0"]);
    std::vector<double> finals, lats;
    int complete = 0;
    for (const auto& s : starts)
    {
      const PathFollowingResult r =
          runPathFollowing(scene, cam, follower, mount, rec,
                           BasePose2(drive.origin[0], drive.origin[1] + s.first, drive.origin[2] + s.second * M_PI / 180.0), q);
      const bool ok = r.error.empty() && r.finished && r.in_order && r.reached == static_cast<int>(rec.keyframes.size());
      complete += ok;
      finals.push_back(r.final_position_error);
      lats.push_back(r.max_lateral_deviation);
      std::printf("start y %+.2f m yaw %+.1f deg: keyframes_reached=%d/%zu in_order=%d final_position_error_m=%.3f "
                  "max_lateral_deviation_m=%.3f%s%s\n",
                  s.first, s.second, r.reached, rec.keyframes.size(), r.in_order ? 1 : 0, r.final_position_error,
                  r.max_lateral_deviation, r.error.empty() ? "" : " error: ", r.error.c_str());
    }
    auto median = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return v[v.size() / 2];
    };
    std::printf("%d/%zu runs reached every key-frame in order; final error median %.3f max %.3f m; "
                "lateral deviation median %.3f max %.3f m\n",
                complete, starts.size(), median(finals), *std::max_element(finals.begin(), finals.end()),
                median(lats), *std::max_element(lats.begin(), lats.end()));
    return complete == static_cast<int>(starts.size()) ? 0 : 1;
  }
  catch (const std::exception& e)
  {
    std::fprintf(stderr, "hbvs_path_study: %s\n", e.what());
    return 2;
  }
}
