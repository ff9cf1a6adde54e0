// hbvs_sim: planar-scene image simulator (see sim_node.h and README).
#include "sim_node.h"

int main(int argc, char** argv)
{
  ros::init(argc, argv, "hbvs_sim");
  ros::NodeHandle nh, pnh("~");
  try
  {
    hbvs_ros::SimNode node(nh, pnh);
    ros::AsyncSpinner spinner(2);  // commands and services, beside the render loop
    spinner.start();
    node.run();
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("hbvs_sim: %s", e.what());
    return 1;
  }
  return 0;
}
