// hbvs_servo: histogram-based visual servoing node (see servo_node.h and README).
#include "servo_node.h"

#include <ros/callback_queue.h>

#include <csignal>

namespace
{
volatile std::sig_atomic_t g_signal = 0;
void onSignal(int sig) { g_signal = sig; }
}  // namespace

int main(int argc, char** argv)
{
  // SIGINT (Ctrl-C, roslaunch) and SIGTERM are handled here, not by roscpp: the node commands a zero
  // twist before it exits, so the robot does not keep its last command.
  ros::init(argc, argv, "hbvs_servo", ros::init_options::NoSigintHandler);
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  ros::NodeHandle nh, pnh("~");
  try
  {
    hbvs_ros::ServoNode node(nh, pnh);
    while (ros::ok() && g_signal == 0)
      ros::getGlobalCallbackQueue()->callAvailable(ros::WallDuration(0.01));
    if (ros::ok())
    {
      node.shutdown(g_signal == SIGTERM ? "SIGTERM" : "SIGINT");
      ros::shutdown();
    }
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("hbvs_servo: %s", e.what());
    return 1;
  }
  return 0;
}
