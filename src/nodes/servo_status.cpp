// hbvs_servo's reports: ~status (hbvs/ServoStatus), ~error_image, and the camera's watchdog.
#include "servo_node.h"
#include "ros_utils.h"

#include <cv_bridge/cv_bridge.h>
#include <opencv2/imgproc.hpp>
#include <sensor_msgs/image_encodings.h>
#include <tf2_eigen/tf2_eigen.h>

#include <algorithm>

namespace enc = sensor_msgs::image_encodings;

namespace hbvs_ros
{
void ServoNode::publishErrorImage(const std_msgs::Header& header, const cv::Mat& current)
{
  cv::Mat a, b, d;
  if (current.channels() == 3)
    cv::cvtColor(current, a, cv::COLOR_BGR2GRAY);
  else
    a = current;
  if (desired_.channels() == 3)
    cv::cvtColor(desired_, b, cv::COLOR_BGR2GRAY);
  else
    b = desired_;
  // I - I*, mapped to mono8 as 128 + (I - I*) / 2 (a 16-bit camera's float frames and an 8-bit goal mix)
  cv::Mat af, bf;
  a.convertTo(af, CV_32F);
  b.convertTo(bf, CV_32F);
  cv::addWeighted(af, 0.5, bf, -0.5, 128.0, d, CV_8U);
  error_pub_.publish(cv_bridge::CvImage(header, enc::MONO8, d).toImageMsg());
}

void ServoNode::publishStatus(const std_msgs::Header& header, const std::string& message)
{
  static const char* names[] = {"idle", "servoing", "converged", "fault", "stalled", "at_goal", "left_goal", "lost"};
  hbvs::ServoStatus s;
  s.header = header;
  s.state = state_;
  s.state_name = names[state_];
  s.feature = fparams_.type;
  s.message = message;
  s.cost = result_.cost;
  s.cell_errors.assign(result_.error.data(), result_.error.data() + result_.error.size());
  s.valid_cells = result_.valid_cells;
  s.depth_missing = depth_input_ ? depth_missing_ : 0.0f;
  mode_->status(s);
  s.iteration = iteration_;
  s.computation_time = last_time_;
  const size_t n = std::min(latency_count_, latencies_.size());
  if (n > 0)
  {
    std::copy(latencies_.begin(), latencies_.begin() + n, latency_scratch_.begin());
    auto at = [&](double q) {
      auto it = latency_scratch_.begin() + static_cast<long>(std::min(n - 1, static_cast<size_t>(q * n)));
      std::nth_element(latency_scratch_.begin(), it, latency_scratch_.begin() + n);
      return *it;
    };
    s.latency_median = at(0.5);
    s.latency_p90 = at(0.9);
  }
  s.camera_velocity = tf2::toMsg(last_v_);
  s.command = last_cmd_;
  s.converged = state_ == CONVERGED;
  status_pub_.publish(s);
}

void ServoNode::onWatchdog(const ros::TimerEvent&)
{
  if (!servo_requested_)
    return;  // the camera's watchdog speaks in every state of a started servo, a verdict's too
  const ros::Time now = ros::Time::now();
  if (last_image_.isZero())
    last_image_ = now;  // start counting from the first tick
  const double age = (now - std::max(last_image_, last_done_)).toSec();
  if (age > params_.image_timeout)
  {
    std_msgs::Header h;
    h.stamp = now;
    const std::string no_image =
        "no image on " + image_sub_.getTopic() + " for " + std::to_string(age) + " s: commanding zero velocity";
    fault(mode_->error().empty() ? no_image : mode_->error() + "; " + no_image, h);
  }
}
}  // namespace hbvs_ros
