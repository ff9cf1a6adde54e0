// hbvs_servo, path mode (key-frame navigation, paper V-C): the key-frame set and hbvs::PathFollower.
// The set is read when it is loaded (~keyframes, ~load_keyframes) and prepared (checked against the
// camera, its yaws estimated: ~0.1-0.2 s a key-frame at 640x480) on a thread of its own as soon as
// the camera's intrinsics are known; the image callback never waits for it.
#include "servo_mode.h"
#include "servo_node.h"

#include <algorithm>
#include <thread>

namespace hbvs_ros
{
void PathMode::load(const std::string& index)
{
  ServoNode& n = node_;
  hbvs::KeyframeSet set = hbvs::loadKeyframeSet(index, n.colour_input_, n.params_.path.feedforward);
  keyframes_ = std::move(set);
  error_.clear();
  follower_.reset();  // built on the next image once the set is prepared, with the camera's mount
  n.desired_ = keyframes_.images.front();
  ROS_INFO("hbvs_servo: path mode, %zu key-frames from %s", keyframes_.images.size(), index.c_str());
  startPreparation();
}

void PathMode::startPreparation()
{
  const ServoNode& n = node_;
  if (prepare_)
    prepare_->progress.cancel = true;  // its thread stops at the next key-frame; its result is dropped
  prepare_.reset();
  follower_.reset();
  if (!n.have_info_ || keyframes_.images.empty())
    return;  // started again once both are there
  const cv::Mat& k0 = keyframes_.images.front();
  const hbvs::CameraIntrinsics& camera = n.intrinsics_;
  if (k0.cols != camera.width || k0.rows != camera.height)
  {
    error_ = "key-frame set unusable: key-frame 0 is " + std::to_string(k0.cols) + "x" + std::to_string(k0.rows) +
             " but the camera's images are " + std::to_string(camera.width) + "x" + std::to_string(camera.height) +
             ": record the key-frames with this camera and resolution";
    return;
  }
  error_.clear();
  auto job = std::make_shared<PrepareJob>();
  job->progress.total = static_cast<int>(keyframes_.images.size());
  job->started = std::chrono::steady_clock::now();
  prepare_ = job;
  // The thread owns copies (cv::Mat shares the pixels, which nobody writes) and the job.
  std::thread([job, images = keyframes_.images, stamps = keyframes_.stamps, fp = n.fparams_, cam = camera,
               ff = n.params_.path.feedforward] {
    try
    {
      job->result = hbvs::prepareKeyframes(images, stamps, fp, cam, ff, &job->progress);
    }
    catch (const std::exception& e)
    {
      job->error = e.what();
    }
    job->took = std::chrono::duration<double>(std::chrono::steady_clock::now() - job->started).count();
    job->finished = true;  // release: result, error and took are written before
  }).detach();
}

bool PathMode::ready(const std_msgs::Header& header)
{
  ServoNode& n = node_;
  if (follower_)
    return true;
  if (!prepare_)
  {
    startPreparation();  // camera_info arrived since the set was loaded
    if (!prepare_)
    {
      if (!error_.empty())
        n.fault(error_, header);
      return false;
    }
  }
  if (!prepare_->finished)
  {
    n.state_ = ServoNode::IDLE;
    n.publishZero();
    n.publishStatus(header, "preparing key-frames: " + std::to_string(prepare_->progress.done.load()) + " of " +
                                std::to_string(prepare_->progress.total.load()));
    return false;
  }
  if (!prepare_->error.empty())
  {
    error_ = "key-frame set unusable: " + prepare_->error;
    prepare_.reset();
    n.fault(error_, header);
    return false;
  }
  if (!prepare_->reported)
  {
    prepare_->reported = true;
    ROS_INFO("hbvs_servo: %d key-frames prepared in %.2f s (off the image thread)", prepare_->progress.total.load(),
             prepare_->took);
  }
  return true;
}

void PathMode::restart()
{
  // ~start after the end of the path starts it over from its first key-frame.
  if (node_.servo_requested_ && node_.state_ == ServoNode::CONVERGED && follower_)
    follower_->reset();
}

void PathMode::setControl(const hbvs::ControlParams& control)
{
  if (follower_)
    follower_->setControl(control);
}

void PathMode::setFeature(const hbvs::FeatureParams& feature)
{
  if (follower_)
    follower_->setFeatureParams(feature);  // keeps its place on the path
}

void PathMode::status(hbvs::ServoStatus& s) const
{
  s.keyframe_index = follower_ ? follower_->keyframe() : 0;
  s.keyframe_count = static_cast<int>(keyframes_.images.size());
  s.keyframe_confidence = match_.confidence;
  s.keyframe_match = match_.keyframe;
  s.keyframe_ambiguous = match_.ambiguous;
}

bool PathMode::step(const cv::Mat& img, const std_msgs::Header& header, hbvs::Twist&, geometry_msgs::Twist& cmd)
{
  ServoNode& n = node_;
  if (!ready(header))
    return false;
  try
  {
    if (!follower_)
    {
      hbvs::Pose T_base_cam;
      std::string why;
      if (!n.lookupPose(n.params_.base_frame, header.frame_id, T_base_cam, why))
        throw std::invalid_argument(why);
      auto f = std::make_unique<hbvs::PathFollower>(n.fparams_, n.intrinsics_, n.cparams_, n.params_.path, T_base_cam);
      f->setPreparedKeyframes(prepare_->result);  // a few milliseconds: the slow part was prepared
      if (f->untrustedIntervals() > 0)
        ROS_WARN("hbvs_servo: %d of %d key-frame intervals have an untrusted yaw (confidence < "
                 "keyframe_min_yaw_confidence = %.2f: something moved in view, or too little texture): no "
                 "feed-forward there, the feedback law alone turns",
                 f->untrustedIntervals(), f->size() - 1, n.params_.path.min_yaw_confidence);
      follower_ = std::move(f);
    }
    const ServoNode::State before = n.state_;
    const hbvs::PathCommand c = follower_->step(img, n.stampOf(header));
    match_ = c.match;
    n.result_ = follower_->result();
    n.desired_ = follower_->currentKeyframe();
    char where[160];
    std::snprintf(where, sizeof where, "key-frame %d of %d matches best, confidence %.2f", c.match.keyframe + 1,
                  follower_->size(), c.match.confidence);
    if (c.lost)
    {
      n.state_ = ServoNode::LOST;
      const std::string why = std::string("lost: no key-frame matches the view (") + where + " < keyframe_lost_confidence " +
                              std::to_string(n.params_.path.lost_confidence).substr(0, 4) +
                              "): zero twist, searching the whole path";
      if (before != ServoNode::LOST)
        ROS_WARN("hbvs_servo: %s", why.c_str());
      n.publishZero();
      n.publishStatus(header, why);
      return false;
    }
    if (c.located)
    {
      if (c.match.ambiguous)
        ROS_WARN("hbvs_servo: on the path at key-frame %d (%s); key-frame %d looks alike (confidence %.2f)",
                 c.keyframe + 1, where, c.match.runner_up + 1, c.match.runner_up_confidence);
      else
        ROS_INFO("hbvs_servo: on the path at key-frame %d (%s)", c.keyframe + 1, where);
    }
    if (c.finished)
    {
      n.state_ = ServoNode::CONVERGED;
      ROS_INFO("hbvs_servo: reached the last key-frame (%d of %d)", c.keyframe + 1, follower_->size());
      n.publishZero();
      n.publishStatus(header, "path finished");
      return false;
    }
    cmd = geometry_msgs::Twist();
    cmd.linear.x = c.linear;
    cmd.angular.z = c.angular;
  }
  catch (const std::exception& e)
  {
    n.fault(e.what(), header);
    return false;
  }
  ++n.iteration_;
  n.state_ = ServoNode::SERVOING;
  return true;
}

double ServoNode::stampOf(const std_msgs::Header& header)
{
  if (!header.stamp.isZero())
    return header.stamp.toSec();
  ROS_WARN_ONCE("hbvs_servo: images on %s have no stamp (0): path mode's key-frames and the command limits "
                "are paced on the time of arrival instead; set the camera driver's stamps",
                image_sub_.getTopic().c_str());
  return ros::Time::now().toSec();
}

bool ServoNode::onLoadKeyframes(hbvs::SavePath::Request& req, hbvs::SavePath::Response& res)
{
  if (!params_.pioneer)
  {
    res.success = false;
    res.message = "path mode drives a unicycle: start hbvs_servo with ~robot pioneer";
    return true;
  }
  auto* path = dynamic_cast<PathMode*>(mode_.get());
  if (!path)
  {
    mode_ = std::make_unique<PathMode>(*this);
    path = static_cast<PathMode*>(mode_.get());
  }
  try
  {
    path->load(req.path);
    if (state_ == CONVERGED || state_ == FAULT)
      state_ = IDLE;
    res.success = true;
    res.message = "loaded " + std::to_string(path->size()) + " key-frames" +
                  (have_info_ ? "; preparing them (progress on ~status)" : "; prepared once camera_info arrives");
  }
  catch (const std::exception& e)
  {
    path->fail(std::string("key-frame set unusable: ") + e.what());
    res.success = false;
    res.message = path->error();
  }
  return true;
}

}  // namespace hbvs_ros
