<!-- Offline check of a recorded path and a parameter set, without a simulator or a robot: the
     recorded camera stream (a bag with /image_raw, /camera_info and /tf, as visual_path_demo.launch
     or `rosbag record /image_raw /camera_info /tf /tf_static` writes it) is played into hbvs_servo in
     path mode, open loop. The servo publishes the twist stream it would command on /cmd_vel and its
     state (key-frame index, cost, command) on /hbvs_servo/status; both are recorded into `out`.
     Replaying the very drive the key-frames were taken from, the key-frame index must walk through
     the whole set and the yaw rate follow the recorded turns.
       roslaunch hbvs visual_path_replay.launch bag:=path.bag keyframes:=keyframes/keyframes.yaml -->
<launch>
  <arg name="bag"/>
  <arg name="keyframes"/>
  <arg name="out" default="/tmp/hbvs_replay.bag"/>  <!-- its directory must exist -->
  <arg name="servo_config" default="$(find hbvs)/config/visual_path_servo.yaml"/>
  <arg name="rate" default="1.0"/>  <!-- playback speed factor -->
  <param name="/use_sim_time" value="true"/>
  <node pkg="hbvs" type="hbvs_servo" name="hbvs_servo" output="screen">
    <rosparam command="load" file="$(find hbvs)/config/servo.yaml"/>
    <rosparam command="load" file="$(find hbvs)/config/tuning/law.yaml"/>
    <rosparam command="load" file="$(find hbvs)/config/tuning/features.yaml"/>
    <rosparam command="load" file="$(find hbvs)/config/tuning/path.yaml"/>
    <rosparam command="load" file="$(arg servo_config)"/>
    <param name="keyframes" value="$(arg keyframes)"/>
    <param name="autostart" value="true"/>
  </node>
  <node pkg="rosbag" type="record" name="record" args="-O $(arg out) /cmd_vel /hbvs_servo/status"/>
  <!-- give the servo and the recorder a moment to subscribe, then play; the launch ends with the bag -->
  <node pkg="rosbag" type="play" name="play" required="true"
        args="--clock --delay 3 --rate $(arg rate) $(arg bag) --topics /image_raw /camera_info /tf /tf_static"/>
</launch>
