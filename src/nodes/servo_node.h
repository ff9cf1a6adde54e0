// hbvs_servo: histogram-based visual servoing node, a thin wrapper of the core.
//   servo_node.cpp       plumbing: input, camera_info, services, status, fault, watchdog
//   servo_mode.h         what an image does, behind one interface (ServoMode):
//     positioning_mode.cpp one image -> hbvs::PositioningLoop (feature, law, verdict) -> camera twist
//     path_mode.cpp        key-frame navigation over hbvs::PathFollower
//   servo_params.cpp     the parameters (config/; no defaults in code)
#pragma once

#include "servo_mode.h"
#include "servo_params.h"


#include <boost/thread/recursive_mutex.hpp>
#include <dynamic_reconfigure/server.h>
#include <hbvs/SavePath.h>
#include <hbvs/ServoConfig.h>
#include <hbvs/ServoStatus.h>
#include <hbvs/SetImage.h>
#include <image_transport/image_transport.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <std_srvs/SetBool.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <array>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

namespace hbvs_ros
{
/// Converts a ROS image to what a feature takes: CV_8UC3 (BGR) when `colour`, else CV_8UC1, or for
/// mono16 a CV_32FC1 plane of v / 256 (its 16 bits kept, the same for either byte order).
/// Accepts mono8, mono16, bgr8, rgb8, bgra8, rgba8; throws std::invalid_argument naming the
/// encoding otherwise, or when a colour image is needed from a gray stream. A mono8 image for a
/// gray feature, or a bgr8 one for a colour feature, is not copied: the result shares the message's
/// pixels and is valid while the caller holds `msg` (setDesired copies what it keeps).
cv::Mat toFeatureImage(const sensor_msgs::Image& msg, bool colour);
/// Converts a registered depth image (REP 118: 32FC1 [m] or 16UC1 [mm], 0 / NaN where there is no
/// reading; either byte order) into `out`, CV_32FC1 [m] (reused: no allocation once warm). Returns the
/// number of pixels with a reading. Throws std::invalid_argument naming the encoding or the malformation.
int toDepthImage(const sensor_msgs::Image& msg, cv::Mat& out);
/// The intrinsics of the images a camera_info describes (REP 104: its region of interest, then binned).
/// Returns "" or what is wrong with it (NaN, uncalibrated, an roi outside the sensor, ...).
std::string intrinsicsFromInfo(const sensor_msgs::CameraInfo& msg, hbvs::CameraIntrinsics& c);
/// Where a desired image file's depth image is (16UC1 [mm] PNG): "goal.png" -> "goal_depth.png".
std::string depthFileFor(const std::string& image_path);
/// interaction_depth desired / current: a colour image takes the depth image nearest to it in time,
/// within this much [s] (a depth stream further away, or stopped, is a fault).
constexpr double kDepthSync = 0.1;

class ServoNode
{
public:
  /// Reads and validates the parameters; throws std::invalid_argument naming the bad one.
  ServoNode(ros::NodeHandle& nh, ros::NodeHandle& pnh);
  /// Commands a zero twist, reports `why` on ~status (state idle) and waits a moment for both to go
  /// out: called on SIGINT / SIGTERM and when a nodelet is unloaded.
  void shutdown(const std::string& why);

private:
  friend class PositioningMode;
  friend class PathMode;
  enum State : uint8_t
  {
    IDLE = hbvs::ServoStatus::IDLE,
    SERVOING = hbvs::ServoStatus::SERVOING,
    CONVERGED = hbvs::ServoStatus::CONVERGED,
    FAULT = hbvs::ServoStatus::FAULT,
    STALLED = hbvs::ServoStatus::STALLED,
    AT_GOAL = hbvs::ServoStatus::AT_GOAL,
    LEFT_GOAL = hbvs::ServoStatus::LEFT_GOAL,
    LOST = hbvs::ServoStatus::LOST
  };
  void onImage(const sensor_msgs::ImageConstPtr& msg);
  void onCameraInfo(const sensor_msgs::CameraInfoConstPtr& msg);
  void onDepth(const sensor_msgs::ImageConstPtr& msg);
  void onDepthInfo(const sensor_msgs::CameraInfoConstPtr& msg);
  /// interaction_depth desired / current: the depth image of the colour image `colour` (of `size`) into
  /// depth_, the received one nearest in time within kDepthSync, checked against the colour camera
  /// (encoding, size, frame, camera_info, at least one reading); throws std::invalid_argument naming
  /// what to fix.
  void takeDepth(const std_msgs::Header& colour, cv::Size size);
  bool onSetDesired(hbvs::SetImage::Request& req, hbvs::SetImage::Response& res);
  bool onSaveDesired(hbvs::SavePath::Request& req, hbvs::SavePath::Response& res);
  bool onLoadDesired(hbvs::SavePath::Request& req, hbvs::SavePath::Response& res);
  bool onStart(std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res);
  bool onLoadKeyframes(hbvs::SavePath::Request& req, hbvs::SavePath::Response& res);
  void onReconfigure(hbvs::ServoConfig& cfg, uint32_t level);
  void onWatchdog(const ros::TimerEvent&);

  /// Installs a desired image (already converted) and, with interaction_depth desired / current, its
  /// depth image [m] (required then); throws std::invalid_argument.
  void setDesired(const cv::Mat& image, const cv::Mat& depth);
  void loadDesiredFile(const std::string& path);
  /// T_target_source from tf2 (latest); false (and `why`, naming both frames) when it is missing.
  bool lookupPose(const std::string& target, const std::string& source, hbvs::Pose& T_target_source,
                  std::string& why);
  /// Robot command from the camera twist; false (and `why`) when tf is missing.
  bool toRobotCommand(const hbvs::Twist& v_cam, const std::string& camera_frame, geometry_msgs::Twist& cmd,
                      std::string& why);
  void fault(const std::string& why, const std_msgs::Header& header);
  /// The image's stamp [s]; the time of arrival (warned once) when the driver leaves it at 0.
  double stampOf(const std_msgs::Header& header);
  /// The run starts over (new goal, start): the mode's, the iteration count and the verdict's sentence.
  void restart();
  void publishZero();
  /// params_.limits on the robot command, over the time since the previous image (shaper_; the speed
  /// bound from the law's gain in positioning mode on a gantry).
  void shapeCommand(geometry_msgs::Twist& cmd);
  /// The gain behind the shaper's speed bound: the positioning law's (v = -gain e), none for a
  /// unicycle, whose forward speed is no such law's.
  double shaperGain() const { return params_.pioneer ? 0.0 : cparams_.lambda; }
  void publishStatus(const std_msgs::Header& header, const std::string& message);
  void publishErrorImage(const std_msgs::Header& header, const cv::Mat& current);

  ros::NodeHandle nh_, pnh_;
  image_transport::ImageTransport it_;
  image_transport::Subscriber image_sub_;
  image_transport::Publisher error_pub_;
  ros::Subscriber info_sub_;
  image_transport::Subscriber depth_sub_;  // interaction_depth desired / current
  ros::Subscriber depth_info_sub_;
  ros::Publisher cmd_pub_, status_pub_;
  ros::ServiceServer set_srv_, save_srv_, load_srv_, start_srv_, keyframes_srv_;
  ros::Timer watchdog_;
  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  boost::recursive_mutex reconfigure_mutex_;  // given to the server, as updateConfig() is called
  std::unique_ptr<dynamic_reconfigure::Server<hbvs::ServoConfig>> reconfigure_;

  ServoParams params_;
  hbvs::FeatureParams& fparams_ = params_.feature;  // live-tuned: depth
  hbvs::ControlParams& cparams_ = params_.control;  // live-tuned: gain, mu
  std::unique_ptr<ServoMode> mode_;  // positioning (a desired image) or path (key-frames)
  hbvs::FeatureResult result_;  // the last frame's, for ~status
  hbvs::CameraIntrinsics intrinsics_;
  bool have_info_ = false;
  std::string info_error_ = "no camera_info received yet";
  cv::Mat desired_;  // as the feature takes it
  bool take_next_frame_ = false;
  int desired_count_ = 0;           // frames of the desired image's mean so far (desired_frames)
  cv::Mat desired_sum_, desired_mean_;

  State state_ = IDLE;
  std::string state_message_;  // the verdict's sentence (shown on ~status until the next start or goal)
  bool servo_requested_ = false;
  uint32_t iteration_ = 0;
  ros::Time last_image_;   // arrival of the last image
  ros::Time last_done_;    // end of the last image callback (the watchdog does not count the node's own work)
  hbvs::Twist last_v_ = hbvs::Twist::Zero();
  hbvs::CommandShaper shaper_;  // params_.limits on every published command
  double last_frame_stamp_ = 0.0, frame_dt_ = 0.0;  // stampOf the previous image [s]; the time since it [s]
  geometry_msgs::Twist last_cmd_;
  double last_time_ = 0.0;                         // image received -> twist published [s]
  std::array<double, 256> latencies_{};            // the last ones while servoing (a ring) ...
  std::array<double, 256> latency_scratch_{};      // ... and a copy for the percentiles (no allocation)
  size_t latency_count_ = 0;
  std::chrono::steady_clock::time_point t0_;       // when the current image was received
  bool colour_input_ = false;  // the feature needs colour

  // interaction_depth desired / current: the registered depth stream
  bool depth_input_ = false;    // interaction_depth is not constant: depth/image_raw is subscribed
  bool depth_every_frame_ = false;  // current: every frame takes its depth (desired: only the goal's)
  std::array<sensor_msgs::ImageConstPtr, 8> depth_ring_;  // the last depth images received (not copied)
  size_t depth_received_ = 0;
  hbvs::CameraIntrinsics depth_intrinsics_;
  std::string depth_info_error_ = "no depth camera_info received yet";
  cv::Mat depth_;           // this frame's depth image [m] (takeDepth)
  cv::Mat desired_depth_;   // the desired image's [m]
  float depth_missing_ = 0.0f;  // the fraction of depth_ without a reading
};
}  // namespace hbvs_ros
