<!-- hbvs_servo on a real camera: any driver publishing <camera>/<image> and <camera>/camera_info.
     Runs in one nodelet manager (zero-copy images; give the driver's manager with manager:=... and
     start_manager:=false to share it): image_proc/rectify (rectify:=true) turns the driver's image
     into <camera>/image_rect, and hbvs/ServoNodelet servoes on it. The desired image comes from a
     file (desired_image:=/path.png) or the services (~set_desired_image, ~load_desired_image); the
     servo moves only after ~start (or autostart:=true).
       roslaunch hbvs servo_camera.launch camera:=/my_cam robot:=gantry output_frame:=base_link
     An RGB-D camera: its depth registered to the colour camera (32FC1 [m] or 16UC1 [mm]) gives every
     pixel its depth in the interaction matrix, e.g. a RealSense (rs_camera.launch align_depth:=true):
       roslaunch hbvs servo_camera.launch camera:=/camera image:=color/image_raw interaction_depth:=desired
                 depth_registered:=aligned_depth_to_color
     (openni2 / freenect: depth_registered:=depth_registered, their default). The desired image then
     takes its depth from the camera (~set_desired_image with an empty image) or from goal_depth.png beside
     desired_image:=goal.png (~save_desired_image writes both).
     Stop: rosservice call /my_cam/hbvs_servo/start false (zero twist), or Ctrl-C (zero twist, then exit).
     Safety: max_linear / max_angular (servo_config) saturate every twist; no image for
     image_timeout seconds commands zero. -->
<launch>
  <arg name="camera" default="/camera"/>             <!-- the driver's namespace -->
  <arg name="image" default="image_raw"/>            <!-- its image topic in that namespace (e.g. image_color) -->
  <arg name="rectify" default="true"/>               <!-- false: the driver's images are already rectified -->
  <arg name="robot" default="gantry"/>               <!-- gantry: 6-DoF twist; pioneer: yaw rate of base_frame -->
  <arg name="feature" default="hog"/>                <!-- hog survives light changes; hs needs a colour image -->
  <arg name="depth" default="0.8"/>                  <!-- the scene's mean depth [m] -->
  <arg name="interaction_depth" default="constant"/>  <!-- constant (depth above) | desired | current: an RGB-D camera's depth -->
  <arg name="depth_registered" default="depth_registered"/>  <!-- the registered depth's namespace in the driver's: image_raw + camera_info -->
  <arg name="desired_image" default=""/>
  <arg name="output_frame" default=""/>              <!-- gantry: "" publishes the camera twist -->
  <arg name="base_frame" default="base_link"/>
  <arg name="cmd_vel" default="/cmd_vel"/>
  <arg name="autostart" default="false"/>
  <!-- what the robot accepts of a command (docs/nodes.md); on a real robot a soft start by default:
       the values with which every feature still converges from the demo's start (docs/results.md) -->
  <arg name="max_linear_acceleration" default="0.5"/>   <!-- [m/s^2], 0: no limit -->
  <arg name="max_angular_acceleration" default="1.5"/>  <!-- [rad/s^2], 0: no limit -->
  <arg name="ramp_time" default="0.5"/>                 <!-- [s], 0: no ramp -->
  <arg name="servo_config" default="$(find hbvs)/config/servo.yaml"/>
  <arg name="manager" default="hbvs_manager"/>
  <arg name="start_manager" default="true"/>

  <group ns="$(arg camera)">
    <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"/>
    <node if="$(arg rectify)" pkg="nodelet" type="nodelet" name="hbvs_rectify"
          args="load image_proc/rectify $(arg manager)">
      <remap from="image_mono" to="$(arg image)"/>
    </node>
    <node pkg="nodelet" type="nodelet" name="hbvs_servo" args="load hbvs/ServoNodelet $(arg manager)" output="screen">
      <rosparam command="load" file="$(find hbvs)/config/tuning/law.yaml"/>
      <rosparam command="load" file="$(find hbvs)/config/tuning/features.yaml"/>
      <rosparam command="load" file="$(find hbvs)/config/tuning/path.yaml"/>
      <rosparam command="load" file="$(arg servo_config)"/>
      <param name="feature" value="$(arg feature)"/>
      <param name="robot" value="$(arg robot)"/>
      <param name="depth" value="$(arg depth)"/>
      <param name="interaction_depth" value="$(arg interaction_depth)"/>
      <param name="desired_image" value="$(arg desired_image)"/>
      <param name="output_frame" value="$(arg output_frame)"/>
      <param name="base_frame" value="$(arg base_frame)"/>
      <param name="autostart" value="$(arg autostart)"/>
      <param name="max_linear_acceleration" value="$(arg max_linear_acceleration)"/>
      <param name="max_angular_acceleration" value="$(arg max_angular_acceleration)"/>
      <param name="ramp_time" value="$(arg ramp_time)"/>
      <remap if="$(arg rectify)" from="image_raw" to="image_rect"/>
      <remap unless="$(arg rectify)" from="image_raw" to="$(arg image)"/>
      <remap from="cmd_vel" to="$(arg cmd_vel)"/>
      <remap from="depth/image_raw" to="$(arg depth_registered)/image_raw"/>
      <remap from="depth/camera_info" to="$(arg depth_registered)/camera_info"/>
    </node>
  </group>
</launch>
