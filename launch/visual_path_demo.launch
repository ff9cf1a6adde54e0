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
  <arg name="gain" default="30.0"/>
  <arg name="switch_ratio" default="0.95"/>
  <arg name="max_angular" default="1.0"/>
  <arg name="max_frames" default="10"/>
  <arg name="solve_forward" default="false"/>  <!-- key-frames come every 6.7 frames at 10 Hz / 1.5 Hz -->
  <param name="/use_sim_time" value="true"/>
  <node pkg="hbvs" type="hbvs_sim" name="hbvs_sim" output="log" required="true">
    <rosparam command="load" file="$(find hbvs)/config/sim.yaml"/>
    <param name="robot" value="pioneer"/>
    <param name="scene" value="$(find hbvs)/config/scenes/corridor.yaml"/>
    <param name="data_dir" value="$(find hbvs)/data"/>
    <param name="width" value="320"/>
    <param name="height" value="240"/>
    <param name="encoding" value="mono8"/>
    <param name="rate" value="10"/>
    <param name="occluder_speed" value="0.15"/>
  </node>
  <node pkg="hbvs" type="hbvs_servo" name="hbvs_servo" output="log" required="true">
    <rosparam command="load" file="$(find hbvs)/config/servo.yaml"/>
    <param name="robot" value="pioneer"/>
    <param name="feature" value="hog"/>
    <param name="forward_speed" value="$(arg speed)"/>
    <param name="depth" value="2.0"/>
    <param name="blur_sigma" value="2.0"/>
    <param name="max_angular" value="$(arg max_angular)"/>
    <param name="keyframe_end_frames" value="3"/>
    <param name="gain" value="$(arg gain)"/>
    <param name="keyframe_switch_ratio" value="$(arg switch_ratio)"/>
    <param name="keyframe_max_frames" value="$(arg max_frames)"/>
    <param name="pioneer_solve_forward" value="$(arg solve_forward)"/>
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
