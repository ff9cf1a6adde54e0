// hbvs_servo, path mode (key-frame navigation, paper V-C): the key-frame set and hbvs::PathFollower.
#include "servo_node.h"

namespace hbvs_ros
{
void ServoNode::loadKeyframes(const std::string& index)
{
  hbvs::KeyframeSet set = hbvs::loadKeyframeSet(index, colour_input_, params_.path.feedforward);
  keyframes_ = std::move(set);
  follower_.reset();  // built on the next image, with the camera's intrinsics and mount
  desired_ = keyframes_.images.front();
  ROS_INFO("hbvs_servo: path mode, %zu key-frames from %s", keyframes_.images.size(), index.c_str());
}

bool ServoNode::pathStep(const cv::Mat& img, const std_msgs::Header& header, geometry_msgs::Twist& cmd)
{
  try
  {
    if (!follower_)
    {
      const cv::Mat& k0 = keyframes_.images.front();
      if (k0.cols != intrinsics_.width || k0.rows != intrinsics_.height)
        throw std::invalid_argument("key-frame set unusable: key-frame 0 is " + std::to_string(k0.cols) + "x" +
                                    std::to_string(k0.rows) + " but the camera's images are " +
                                    std::to_string(intrinsics_.width) + "x" + std::to_string(intrinsics_.height) +
                                    ": record the key-frames with this camera and resolution");
      hbvs::Pose T_base_cam;
      std::string why;
      if (!lookupPose(params_.base_frame, header.frame_id, T_base_cam, why))
        throw std::invalid_argument(why);
      auto f = std::make_unique<hbvs::PathFollower>(fparams_, intrinsics_, cparams_, params_.path, T_base_cam);
      f->setKeyframes(keyframes_.images, keyframes_.stamps);  // throws when they do not fit the camera
      follower_ = std::move(f);
    }
    const hbvs::PathCommand c = follower_->step(img);
    result_ = follower_->result();
    desired_ = follower_->currentKeyframe();
    if (c.finished)
    {
      state_ = CONVERGED;
      ROS_INFO("hbvs_servo: reached the last key-frame (%d of %d)", c.keyframe + 1, follower_->size());
      return false;
    }
    cmd = geometry_msgs::Twist();
    cmd.linear.x = c.linear;
    cmd.angular.z = c.angular;
  }
  catch (const std::exception& e)
  {
    fault(e.what(), header);
    return false;
  }
  return true;
}

bool ServoNode::onLoadKeyframes(hbvs::SavePath::Request& req, hbvs::SavePath::Response& res)
{
  if (!params_.pioneer)
  {
    res.success = false;
    res.message = "path mode drives a unicycle: start hbvs_servo with ~robot pioneer";
    return true;
  }
  path_mode_ = true;
  try
  {
    loadKeyframes(req.path);
    path_error_.clear();
    if (state_ == CONVERGED || state_ == FAULT)
      state_ = IDLE;
    res.success = true;
    res.message = "loaded " + std::to_string(keyframes_.images.size()) + " key-frames";
  }
  catch (const std::exception& e)
  {
    path_error_ = std::string("key-frame set unusable: ") + e.what();
    res.success = false;
    res.message = path_error_;
  }
  return true;
}

}  // namespace hbvs_ros
