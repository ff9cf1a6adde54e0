<library path="lib/libhbvs_nodelets">
  <class name="hbvs/ServoNodelet" type="hbvs_ros::ServoNodelet" base_class_type="nodelet::Nodelet">
    <description>hbvs_servo as a nodelet: histogram-based visual servoing (same parameters and topics).</description>
  </class>
  <class name="hbvs/SimNodelet" type="hbvs_ros::SimNodelet" base_class_type="nodelet::Nodelet">
    <description>hbvs_sim as a nodelet: the planar-scene image simulator (same parameters and topics).</description>
  </class>
</library>
