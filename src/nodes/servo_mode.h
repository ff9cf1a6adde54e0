// hbvs_servo's modes: what an image does. The node (servo_node.cpp) is the plumbing: input,
// camera_info, services, status, faults, the command's limits; a mode turns one checked image into a
// command, behind this one interface.
//   PositioningMode (positioning_mode.cpp): one desired image, hbvs::PositioningLoop
//   PathMode (path_mode.cpp): a key-frame set, hbvs::PathFollower (paper, V-C)
#pragma once

#include "hbvs/keyframes.h"
#include "hbvs/path_follower.h"
#include "hbvs/positioning_loop.h"

#include <geometry_msgs/Twist.h>
#include <hbvs/ServoStatus.h>
#include <opencv2/core.hpp>
#include <std_msgs/Header.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <string>

namespace hbvs_ros
{
class ServoNode;

class ServoMode
{
public:
  virtual ~ServoMode() = default;
  /// One image (converted and checked against the camera): the camera twist `v` and the robot
  /// command `cmd`. Returns false when nothing is to be published: the mode has then reported, through
  /// the node, a fault, a verdict, a wait or the end of the path (and commanded zero).
  virtual bool step(const cv::Mat& img, const std_msgs::Header& header, hbvs::Twist& v, geometry_msgs::Twist& cmd) = 0;
  /// The goal or the camera changed: rebuild before the next step.
  virtual void invalidate() = 0;
  /// Every image, before the node's checks of the goal and the start: builds what the next step
  /// needs; throws std::invalid_argument naming what to fix (the node reports it as a fault).
  virtual void prepare() = 0;
  /// The run starts over (a new goal, ~start, a fault).
  virtual void restart() = 0;
  /// Live gain and mu, or depth (dynamic_reconfigure); throws std::invalid_argument.
  virtual void setControl(const hbvs::ControlParams& control) = 0;
  virtual void setFeature(const hbvs::FeatureParams& feature) = 0;
  /// The mode's part of ~status.
  virtual void status(hbvs::ServoStatus& s) const = 0;
  /// A fault that lasts until the mode's input changes (an unusable key-frame set), "" when none.
  virtual const std::string& error() const = 0;
  /// The goal is a path of key-frames (not a desired image): its end is final until ~start.
  virtual bool followsPath() const = 0;
};

class PositioningMode : public ServoMode
{
public:
  explicit PositioningMode(ServoNode& node) : node_(node) {}
  bool step(const cv::Mat& img, const std_msgs::Header& header, hbvs::Twist& v, geometry_msgs::Twist& cmd) override;
  void invalidate() override { dirty_ = true; }
  void prepare() override;
  void restart() override;
  void setControl(const hbvs::ControlParams& control) override;
  void setFeature(const hbvs::FeatureParams& feature) override;
  void status(hbvs::ServoStatus& s) const override;
  const std::string& error() const override { return none_; }
  bool followsPath() const override { return false; }

private:
  ServoNode& node_;
  std::unique_ptr<hbvs::PositioningLoop> loop_;  // feature, law and verdict
  bool dirty_ = true;
  std::string none_;
};

class PathMode : public ServoMode
{
public:
  explicit PathMode(ServoNode& node) : node_(node) {}
  /// Loads the key-frame set (keyframes.yaml written by hbvs_keyframes.py) and prepares it for the
  /// camera off the image thread; throws std::invalid_argument naming the file and the problem.
  void load(const std::string& index);
  /// The set is unusable: a lasting fault (error()) until another set is loaded.
  void fail(const std::string& why) { error_ = why; }
  size_t size() const { return keyframes_.images.size(); }
  bool step(const cv::Mat& img, const std_msgs::Header& header, hbvs::Twist& v, geometry_msgs::Twist& cmd) override;
  void invalidate() override { startPreparation(); }
  void prepare() override {}  // the set is prepared off the image thread; step() waits for it
  void restart() override;
  void setControl(const hbvs::ControlParams& control) override;
  void setFeature(const hbvs::FeatureParams& feature) override;
  void status(hbvs::ServoStatus& s) const override;
  const std::string& error() const override { return error_; }
  bool followsPath() const override { return true; }

private:
  /// (Re)starts preparing the set for the current camera, off the image thread.
  void startPreparation();
  /// True once the set is prepared; else the zero twist and the progress (or the fault) are published.
  bool ready(const std_msgs::Header& header);
  ServoNode& node_;
  std::string error_;  // non-empty: the key-frame set is unusable, a lasting fault
  hbvs::KeyframeSet keyframes_;
  std::unique_ptr<hbvs::PathFollower> follower_;  // built once the set is prepared and the mount known
  hbvs::PlaceMatch match_;  // the last image's place on the path
  struct PrepareJob
  {
    hbvs::PrepareProgress progress;
    std::atomic<bool> finished{false};  // set by its thread after result / error
    hbvs::PreparedKeyframes result;
    std::string error;
    bool reported = false;
    std::chrono::steady_clock::time_point started;
    double took = 0.0;  // [s], written by its thread
  };
  std::shared_ptr<PrepareJob> prepare_;  // the set being (or last) prepared for the current camera
};
}  // namespace hbvs_ros
