<?xml version="1.0"?>
<package format="3">
  <name>hbvs</name>
  <version>0.1.0</version>
  <description>
    Histogram-based visual servoing (Bateux and Marchand, IEEE RA-L 2017): a ROS-free core
    (smoothed histograms, Matusita distance, analytic interaction matrices, Levenberg-Marquardt
    law, planar-scene renderer, camera kinematics), the hbvs_servo node, and the hbvs_sim
    image-warping simulator.
  </description>
  <maintainer email="hbvs@example.org">hbvs maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>

  <depend>roscpp</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>rosgraph_msgs</depend>
  <depend>image_transport</depend>
  <depend>cv_bridge</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_eigen</depend>
  <depend>rosbag</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>roslib</depend>
  <depend>libopencv-dev</depend>
  <depend>eigen</depend>
  <depend>yaml-cpp</depend>

  <exec_depend>rospy</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>image_proc</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>benchmark</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
