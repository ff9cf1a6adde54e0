<!-- Visual-path navigation (paper, V-C), headless: the simulated Pioneer drives the scripted ~18.6 m
     corridor path while the camera stream is recorded into a rosbag; key-frames are taken at
     1.5 Hz (scripts/hbvs_keyframes.py); then, from a start offset, under 60 % illumination and a
     moving occluder, hbvs_servo (path mode, HOG, rotation only, fixed forward speed) follows them.
     Prints keyframes_reached=<k>/<n> final_position_error_m=<x> max_lateral_deviation_m=<y> and
     writes results/visual_path.png. Ends by itself. -->
<launch>
  <arg name="results_dir" default="$(find hbvs)/results"/>
  <arg name="mode" default="both"/>  <!-- record | follow | both -->
  <arg name="speed" default="0.3"/>
  <arg name="start" default="[0.0, 0.05, 3.0]"/>
  <arg name="illumination" default="0.6"/>
  <arg name="occluder" default="true"/>
  <arg name="feedforward" default="true"/>  <!-- the follower's tuning: config/visual_path_servo.yaml -->
  <param name="/use_sim_time" value="true"/>
  <node pkg="hbvs" type="hbvs_sim" name="hbvs_sim" output="log" required="true">
    <rosparam command="load" file="$(find hbvs)/config/sim.yaml"/>
    <rosparam command="load" file="$(find hbvs)/config/visual_path_sim.yaml"/>
    <param name="scene" value="$(find hbvs)/config/scenes/corridor.yaml"/>
    <param name="data_dir" value="$(find hbvs)/data"/>
  </node>
  <node pkg="hbvs" type="hbvs_servo" name="hbvs_servo" output="log" required="true">
    <rosparam command="load" file="$(find hbvs)/config/servo.yaml"/>
    <rosparam command="load" file="$(find hbvs)/config/tuning/law.yaml"/>
    <rosparam command="load" file="$(find hbvs)/config/tuning/features.yaml"/>
    <rosparam command="load" file="$(find hbvs)/config/tuning/path.yaml"/>
    <rosparam command="load" file="$(find hbvs)/config/visual_path_servo.yaml"/>
    <param name="forward_speed" value="$(arg speed)"/>
    <param name="keyframe_feedforward" value="$(arg feedforward)"/>
    <remap from="cmd_vel" to="servo_cmd_vel"/>
  </node>
  <node pkg="hbvs" type="hbvs_visual_path.py" name="hbvs_visual_path" output="screen" required="true">
    <param name="mode" value="$(arg mode)"/>
    <param name="results_dir" value="$(arg results_dir)"/>
    <param name="speed" value="$(arg speed)"/>
    <param name="rate" value="10"/>
    <rosparam param="start" subst_value="true">$(arg start)</rosparam>
    <param name="illumination" value="$(arg illumination)"/>
    <param name="occluder" value="$(arg occluder)"/>
  </node>
</launch>
