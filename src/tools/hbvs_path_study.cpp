// hbvs_path_study: visual-path following in process (core + renderer, no roscore). Records the
// corridor path of visual_path_demo.launch (or a shorter one), extracts key-frames at 1.5 Hz and
// follows them from a grid of start offsets, under the demo's conditions by default; one line per
// run with the demo's metrics, then the worst and median. The settings default to the node's path
// mode (hbvs::readSettings of config/servo.yaml, config/tuning/*.yaml, config/visual_path_servo.yaml)
// and config/visual_path_sim.yaml's conditions.
//
//   hbvs_path_study [name value ...]
//     speed            forward speed of recording and following [m/s] (forward_speed)
//     short 0          1: 4 m, the turn, 3 m (the rostest's path) instead of the demo's 9 m, turn, 8 m
//     back 0           1: the L the other way, from the end of its second leg (config/scenes/corridor.yaml's back)
//     grid 1           1: starts at lateral {-0.1, 0, 0.1} m x yaw {-5, 0, 5} deg; 0: one start
//     y0 0.05 yaw0 3   the start when grid is 0 [m], [deg]
//     starts 0         N > 0: N starts at random key-frames of the first 80 % of the path, lateral within
//                      +-0.1 m and yaw within +-5 deg of it (seed), instead of the grid
//     other 0          1: each run sees another corridor (config/scenes/corridor_other.yaml) for 3 s
//                      from 2 s on: the follower must be lost within 1 s and find its place again
//     kidnap 0         1: at 3 s each run's robot is moved 3 m further along the path
//     lost_confidence  (keyframe_lost_confidence)   seed 1
//     trace 0          1: a line per frame (key-frame, the true one, match confidence, lost)
//     illumination 0.6 occluder 1
//     light_end -1     >= 0: the light changes along the route from `illumination` to this at its end
//     change 0         C in (0, 1): key-frames by content too, each view whose match with the last key-frame
//                      fell below C (KeyframeSelector), beside the 1.5 Hz rate, no sooner than min_time after
//                      the last
//     pedestrian 0     1: instead of the occluder, a person (astronaut.png) a third of the view wide and as
//                      high walks across it again and again
//     gain mu max_angular depth blur (blur_sigma) blur_scale, and switch_ratio min_time max_time end_time
//     lookahead decision_cells feedforward compensate_forward (keyframe_*): the node's path mode by default
#include "hbvs/config.h"
#include "hbvs/sim/simulation.h"

#include <opencv2/imgcodecs.hpp>

#include <random>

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
  // The node's path mode: config/servo.yaml, config/tuning/*.yaml, then config/visual_path_servo.yaml.
  const std::string src = HBVS_SOURCE_DIR;
  ServoSettings node;
  try
  {
    YamlParams cfg = defaultParams(src + "/config");
    cfg.load(src + "/config/visual_path_servo.yaml");
    node = readSettings(cfg, src + "/config");
  }
  catch (const std::invalid_argument& e)
  {
    std::fprintf(stderr, "hbvs_path_study: %s\n", e.what());
    return 2;
  }
  std::map<std::string, double> a{{"speed", node.path.forward_speed}, {"short", 0}, {"grid", 1}, {"y0", 0.05},
                                  {"yaw0", 3}, {"illumination", 0.6}, {"occluder", 1}, {"gain", node.control.lambda},
                                  {"mu", node.control.mu}, {"max_angular", node.control.max_angular},
                                  {"switch_ratio", node.path.switch_ratio}, {"min_time", node.path.min_time},
                                  {"max_time", node.path.max_time}, {"end_time", node.path.end_time},
                                  {"lookahead", node.path.lookahead}, {"decision_cells", node.path.decision_cells},
                                  {"feedforward", node.path.feedforward}, {"compensate_forward", node.path.compensate_forward},
                                  {"depth", node.feature.depth}, {"blur", node.feature.blur_sigma},
                                  {"blur_scale", node.feature.blur_scale}, {"starts", 0}, {"other", 0}, {"kidnap", 0},
                                  {"lost_confidence", node.path.lost_confidence}, {"seed", 1}, {"trace", 0},
                                  {"back", 0}, {"light_end", -1}, {"pedestrian", 0}, {"change", 0}};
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
    const Scene scene = loadScene(src + "/config/scenes/corridor.yaml", src + "/data");
    const CameraIntrinsics cam = CameraIntrinsics::fromFov(320, 240, 60.0);
    const Pose mount = forwardCameraMount(0.1, 0.3);
    const bool shortPath = a["short"] > 0;
    const ScriptedPath drive =
        loadScenePath(src + "/config/scenes/corridor.yaml", shortPath ? "turn" : a["back"] > 0 ? "back" : "full");
    const RecordedPath rec =
        recordPath(scene, cam, mount, drive.segments, drive.origin, a["speed"], 10.0, 1.5, CV_8UC1, true, a["change"],
                   a["min_time"]);
    FeatureParams fp = node.feature;  // hog
    fp.depth = a["depth"];
    fp.blur_sigma = a["blur"];
    fp.blur_scale = a["blur_scale"];
    ControlParams cp = node.control;
    cp.lambda = a["gain"];
    cp.mu = a["mu"];
    cp.max_angular = a["max_angular"];
    PathParams pp = node.path;
    pp.forward_speed = a["speed"];
    pp.switch_ratio = a["switch_ratio"];
    pp.min_time = a["min_time"];
    pp.max_time = a["max_time"];
    pp.end_time = a["end_time"];
    pp.lookahead = a["lookahead"];
    pp.decision_cells = a["decision_cells"];
    pp.feedforward = a["feedforward"] > 0;
    pp.compensate_forward = a["compensate_forward"] > 0;
    pp.lost_confidence = a["lost_confidence"];
    PathFollower follower(fp, cam, cp, pp, mount);
    follower.setKeyframes(rec.keyframes, rec.keyframe_stamps);
    PathFollowingParams q;
    q.effects.illumination = a["illumination"];
    q.effects.occluder = a["occluder"] > 0 || a["pedestrian"] > 0;
    q.effects.occluder_speed = 0.15;
    q.illumination_end = a["light_end"];
    if (a["pedestrian"] > 0)
    {
      const cv::Mat person = cv::imread(src + "/data/textures/astronaut.png", cv::IMREAD_COLOR);
      if (person.empty())
        throw std::invalid_argument("cannot read data/textures/astronaut.png");
      person.convertTo(q.effects.occluder_texture, CV_32FC3);
      q.effects.occluder_rect = cv::Rect2d(0.0, 0.0, 1.0 / 3.0, 1.0);
    }
    const Scene other = loadScene(src + "/config/scenes/corridor_other.yaml", src + "/data");
    const double rate = q.rate;
    if (a["other"] > 0)
    {
      q.other_scene = &other;
      q.other_from = static_cast<int>(2.0 * rate);
      q.other_to = static_cast<int>(5.0 * rate);
    }
    // the starts: [key-frame, lateral offset, yaw offset]
    struct Start
    {
      int keyframe;
      double y, yaw;
    };
    std::vector<Start> starts;
    const int n = static_cast<int>(rec.keyframes.size());
    if (a["starts"] > 0)
    {
      std::mt19937 rng(static_cast<unsigned>(a["seed"]));
      std::uniform_int_distribution<int> kf(0, static_cast<int>(0.8 * (n - 1)));
      std::uniform_real_distribution<double> off(-1.0, 1.0);
      for (int i = 0; i < static_cast<int>(a["starts"]); ++i)
      {
        const int k = kf(rng);
        const double y = 0.1 * off(rng), yaw = 5.0 * off(rng);
        starts.push_back({k, y, yaw});
      }
    }
    else if (a["grid"] > 0)
    {
      for (double y : {-0.1, 0.0, 0.1})
        for (double w : {-5.0, 0.0, 5.0})
          starts.push_back({0, y, w});
    }
    else
      starts.push_back({0, a["y0"], a["yaw0"]});
    // The key-frame nearest the base (x, y): where the robot truly is on the path.
    const auto nearest = [&](const BasePose2& p) {
      int best = 0;
      for (int k = 1; k < n; ++k)
        if ((rec.keyframe_poses[k].head<2>() - p.head<2>()).norm() <
            (rec.keyframe_poses[best].head<2>() - p.head<2>()).norm())
          best = k;
      return best;
    };
    // A pose `metres` further along the recorded trajectory than key-frame k's.
    const auto along = [&](int k, double metres) {
      const BasePose2& from = rec.keyframe_poses[k];
      size_t i = 0;
      for (size_t j = 1; j < rec.trajectory.size(); ++j)
        if ((rec.trajectory[j].head<2>() - from.head<2>()).norm() < (rec.trajectory[i].head<2>() - from.head<2>()).norm())
          i = j;
      double d = 0.0;
      for (; i + 1 < rec.trajectory.size() && d < metres; ++i)
        d += (rec.trajectory[i + 1].head<2>() - rec.trajectory[i].head<2>()).norm();
      return rec.trajectory[i];
    };
    std::vector<double> finals, lats, locate_times;
    int complete = 0, ends = 0, located_in_time = 0, false_lost = 0, lost_in_time = 0, found_again = 0;
    for (const Start& st : starts)
    {
      const BasePose2& kp = rec.keyframe_poses[st.keyframe];
      const BasePose2 start(kp[0] - std::sin(kp[2]) * st.y, kp[1] + std::cos(kp[2]) * st.y, kp[2] + st.yaw * M_PI / 180.0);
      PathFollowingParams qs = q;
      if (a["kidnap"] > 0)
      {
        qs.kidnap_at = static_cast<int>(3.0 * rate);
        qs.kidnap_to = along(st.keyframe, 3.0 * a["speed"] + 3.0);  // 3 m beyond where 3 s of driving brought it
      }
      const PathFollowingResult r = runPathFollowing(scene, cam, follower, mount, rec, start, qs);
      // localised: the first frame, from the start and from the kidnapping, whose key-frame is within one of the truth
      const auto locatedFrom = [&](int from) {
        for (size_t f = from; f < r.keyframes.size(); ++f)
          if (!r.lost[f] && std::abs(r.keyframes[f] - nearest(r.trajectory[f])) <= 1)
            return static_cast<int>(f);
        return -1;
      };
      if (a["trace"] > 0)
        for (size_t f = 0; f < r.keyframes.size(); ++f)
          std::printf("  frame %zu: x %.2f y %.2f yaw %.1f (true key-frame's %.1f) keyframe %d true %d match %d "
                      "confidence %.3f runner-up %d %.3f%s%s\n",
                      f, r.trajectory[f][0], r.trajectory[f][1], r.trajectory[f][2] * 180.0 / M_PI,
                      rec.keyframe_poses[nearest(r.trajectory[f])][2] * 180.0 / M_PI, r.keyframes[f],
                      nearest(r.trajectory[f]), r.matches[f].keyframe, r.matches[f].confidence,
                      r.matches[f].runner_up, r.matches[f].runner_up_confidence, r.matches[f].ambiguous ? " ambiguous" : "",
                      r.lost[f] ? " lost" : "");
      const int loc = locatedFrom(0);
      const double t_loc = loc < 0 ? -1.0 : loc / rate;
      locate_times.push_back(loc < 0 ? 1e9 : t_loc);
      located_in_time += loc >= 0 && t_loc <= 1.0 + 1e-9;
      // lost frames where the view was the path's (false) and within 1 s of the other view
      int first_lost = -1, found = -1, wrong_lost = 0;
      for (size_t f = 0; f < r.lost.size(); ++f)
      {
        const bool off_path = qs.other_scene && static_cast<int>(f) >= qs.other_from && static_cast<int>(f) < qs.other_to;
        const bool kidnapped = qs.kidnap_at >= 0 && static_cast<int>(f) >= qs.kidnap_at && static_cast<int>(f) < qs.kidnap_at + rate;
        if (r.lost[f] && off_path && first_lost < 0)
          first_lost = static_cast<int>(f);
        if (r.lost[f] && !off_path && !kidnapped && static_cast<int>(f) > rate &&
            !(qs.other_scene && static_cast<int>(f) < qs.other_to + rate))
          ++wrong_lost;
      }
      if (qs.other_scene)
      {
        lost_in_time += first_lost >= 0 && first_lost - qs.other_from <= rate;
        for (size_t f = qs.other_to; f < r.lost.size(); ++f)
          if (!r.lost[f])
          {
            found = static_cast<int>(f);
            break;
          }
        found_again += found >= 0 && found - qs.other_to <= rate;
      }
      double t_again = -1.0;  // [s] from the kidnapping or the end of the other view to the place known again
      if (qs.kidnap_at >= 0)
      {
        const int f = locatedFrom(qs.kidnap_at);
        t_again = f < 0 ? -1.0 : (f - qs.kidnap_at) / rate;
        found_again += f >= 0 && f - qs.kidnap_at <= rate;
      }
      if (qs.other_scene && found >= 0)
        t_again = (found - qs.other_to) / rate;
      false_lost += wrong_lost > 0;
      const bool reached_end = r.error.empty() && r.finished && r.final_position_error <= 0.15 && r.max_lateral_deviation <= 0.2;
      ends += reached_end;
      const bool ok = r.error.empty() && r.finished && r.in_order && r.reached == n;
      complete += ok;
      finals.push_back(r.final_position_error);
      lats.push_back(r.max_lateral_deviation);
      double cmin = 1.0;
      for (size_t f = 0; f < r.matches.size(); ++f)
        if (!r.lost[f])
          cmin = std::min(cmin, r.matches[f].confidence);
      std::printf("start key-frame %d y %+.2f m yaw %+.1f deg: located_s=%.1f again_s=%.1f keyframes_reached=%d/%d in_order=%d "
                  "final_position_error_m=%.3f max_lateral_deviation_m=%.3f lost_frames=%d false_lost_frames=%d "
                  "lowest_confidence_followed=%.2f%s%s\n",
                  st.keyframe, st.y, st.yaw, t_loc, t_again, r.reached, n, r.in_order ? 1 : 0, r.final_position_error,
                  r.max_lateral_deviation, static_cast<int>(std::count(r.lost.begin(), r.lost.end(), 1)), wrong_lost,
                  cmin, r.error.empty() ? "" : " error: ", r.error.c_str());
    }
    auto median = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return v[v.size() / 2];
    };
    std::printf("%d/%zu runs reached every key-frame in order; final error median %.3f max %.3f m; "
                "lateral deviation median %.3f max %.3f m\n",
                complete, starts.size(), median(finals), *std::max_element(finals.begin(), finals.end()),
                median(lats), *std::max_element(lats.begin(), lats.end()));
    std::printf("%d/%zu located within one key-frame in <= 1 s (median %.1f s); %d/%zu reached the end (<= 0.15 m, "
                "lateral <= 0.2 m); %zu with a false lost",
                located_in_time, starts.size(), median(locate_times), ends, starts.size(), static_cast<size_t>(false_lost));
    if (a["other"] > 0)
      std::printf("; lost within 1 s of the other view %d/%zu", lost_in_time, starts.size());
    if (a["other"] > 0 || a["kidnap"] > 0)
      std::printf("; found again within 1 s %d/%zu", found_again, starts.size());
    std::printf("\n");
    const bool starts_ok = a["starts"] > 0 || a["other"] > 0 || a["kidnap"] > 0;
    return (starts_ok ? ends : complete) == static_cast<int>(starts.size()) ? 0 : 1;
  }
  catch (const std::exception& e)
  {
    std::fprintf(stderr, "hbvs_path_study: %s\n", e.what());
    return 2;
  }
}
