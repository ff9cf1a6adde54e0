#include "servo_params.h"
#include "ros_utils.h"

#include <ros/package.h>
#include <XmlRpcValue.h>

namespace hbvs_ros
{
namespace
{
/// The private namespace as a hbvs::ParamSource (a number may be given as an integer).
class RosParams : public hbvs::ParamSource
{
public:
  explicit RosParams(const ros::NodeHandle& pnh) : pnh_(pnh) {}
  bool has(const std::string& key) const override { return pnh_.hasParam(key); }
  double number(const std::string& key) const override
  {
    XmlRpc::XmlRpcValue v;
    if (pnh_.hasParam(key) && pnh_.getParam(key, v) && v.getType() == XmlRpc::XmlRpcValue::TypeInt)
      return static_cast<int>(v);
    return required<double>(pnh_, key);
  }
  int integer(const std::string& key) const override { return required<int>(pnh_, key); }
  bool flag(const std::string& key) const override { return required<bool>(pnh_, key); }
  std::string text(const std::string& key) const override { return required<std::string>(pnh_, key); }

private:
  const ros::NodeHandle& pnh_;
};
}  // namespace

std::string configDir(const ros::NodeHandle& pnh)
{
  std::string dir = param<std::string>(pnh, "config_dir", "");
  if (dir.empty())
  {
    const std::string package = ros::package::getPath("hbvs");
    if (package.empty())
      throw std::invalid_argument("cannot find the package hbvs (ROS_PACKAGE_PATH) for its config/features/*.yaml: "
                                  "source the workspace's setup.bash, or set ~config_dir");
    dir = package + "/config";
  }
  return dir;
}

ServoParams readServoParams(const ros::NodeHandle& pnh)
{
  ServoParams p;
  const RosParams ros_params(pnh);
  hbvs::ServoSettings& s = p;
  s = hbvs::readSettings(ros_params, configDir(pnh));
  p.output_frame = required<std::string>(pnh, "output_frame");
  p.base_frame = required<std::string>(pnh, "base_frame");
  p.image_timeout = required<double>(pnh, "image_timeout");
  requireRange("image_timeout", p.image_timeout, 0.01, 3600.0);
  p.autostart = required<bool>(pnh, "autostart");
  p.desired_image = required<std::string>(pnh, "desired_image");
  p.keyframes = required<std::string>(pnh, "keyframes");
  if (!p.keyframes.empty() && p.feature.interaction_depth != "constant")
    throw std::invalid_argument("parameter ~interaction_depth = " + p.feature.interaction_depth +
                                ": path mode (~keyframes) uses the constant ~depth; set interaction_depth constant");
  if (!p.keyframes.empty() && !p.pioneer)
    throw std::invalid_argument("parameter ~keyframes: path mode drives a unicycle, set ~robot to pioneer");
  return p;
}
}  // namespace hbvs_ros
