// hbvs_servo: histogram-based visual servoing node (see servo_node.h and README).
#include "servo_node.h"

int main(int argc, char** argv)
{
  ros::init(argc, argv, "hbvs_servo");
  ros::NodeHandle nh, pnh("~");
  try
  {
    hbvs_ros::ServoNode node(nh, pnh);
    ros::spin();
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("hbvs_servo: %s", e.what());
    return 1;
  }
  return 0;
}
