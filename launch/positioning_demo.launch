<!-- Positioning demo (paper, V-A): the simulated gantry starts from the paper's initial error
     (14.4 cm, -17.7 cm, 1.3 cm, -28 deg, -18 deg, -2.4 deg) at 80 cm mean depth and servoes
     back to the desired image. Headless, lockstep; ends by itself when converged or at the
     time limit. Usage: roslaunch hbvs positioning_demo.launch feature:=hog -->
<launch>
  <arg name="feature" default="hs"/>
  <arg name="start" default="[0.144, -0.177, -0.787, -28.0, -18.0, -2.4]"/>
  <arg name="reference" default="[0.0, 0.0, -0.8, 0.0, 0.0, 0.0]"/>
  <arg name="time_limit" default="60.0"/>
  <arg name="results_dir" default=""/>
  <arg name="width" default="640"/>
  <arg name="height" default="480"/>
  <arg name="gain" default="5.0"/>
  <arg name="blur_sigma" default="6.0"/>
  <arg name="damping" default="adaptive"/>     <!-- config/servo.yaml's -->
  <arg name="law" default="hbvs"/>            <!-- hbvs: config/servo.yaml's law; paper: the paper's literal law -->
  <arg name="pyramid_level" default="-1"/>     <!-- -1: automatic (config/servo.yaml's); 0: full resolution -->
  <arg name="parallel_cells" default="false"/>
  <arg name="interaction_matrix" default="current"/>  <!-- current | esm | desired_bins -->
  <!-- the scene (config/scenes/<scene>.yaml; corner: two walls at an edge, 0.8 to 1.9 m) and the depth in the
       interaction matrix: constant (config/servo.yaml's depth), or the simulated RGB-D camera's per pixel
       (desired | current), with its noise [m at 1 m, as Z^2] and holes (config/sim.yaml's: none) -->
  <arg name="scene" default="gantry"/>
  <arg name="interaction_depth" default="constant"/>
  <arg name="depth_noise" default="0.0"/>
  <arg name="depth_holes" default="0.0"/>
  <!-- the robot's command limits (config/servo.yaml's: 0, none) and the simulated robot's latency and lag
       (config/sim.yaml's: 0, none), e.g. max_linear_acceleration:=0.5 max_angular_acceleration:=1.5 ramp_time:=0.5
       latency_frames:=2 velocity_time_constant:=0.1 -->
  <arg name="max_linear_acceleration" default="0.0"/>
  <arg name="max_angular_acceleration" default="0.0"/>
  <arg name="ramp_time" default="0.0"/>
  <arg name="latency_frames" default="0"/>
  <arg name="velocity_time_constant" default="0.0"/>
  <param name="/use_sim_time" value="true"/>
  <node pkg="hbvs" type="hbvs_sim" name="hbvs_sim" output="log" required="true">
    <rosparam command="load" file="$(find hbvs)/config/sim.yaml"/>
    <param name="scene" value="$(find hbvs)/config/scenes/$(arg scene).yaml"/>
    <param name="depth_noise" value="$(arg depth_noise)"/>
    <param name="depth_holes" value="$(arg depth_holes)"/>
    <param name="data_dir" value="$(find hbvs)/data"/>
    <param name="lockstep" value="true"/>
    <param name="width" value="$(arg width)"/>
    <param name="height" value="$(arg height)"/>
    <param name="latency_frames" value="$(arg latency_frames)"/>
    <param name="velocity_time_constant" value="$(arg velocity_time_constant)"/>
  </node>
  <node pkg="hbvs" type="hbvs_servo" name="hbvs_servo" output="log" required="true">
    <rosparam command="load" file="$(find hbvs)/config/servo.yaml"/>
    <rosparam command="load" file="$(find hbvs)/config/tuning/law.yaml"/>
    <rosparam command="load" file="$(find hbvs)/config/tuning/features.yaml"/>
    <rosparam command="load" file="$(find hbvs)/config/tuning/path.yaml"/>
    <param name="feature" value="$(arg feature)"/>
    <param name="gain" value="$(arg gain)"/>
    <param name="blur_sigma" value="$(arg blur_sigma)"/>
    <param name="damping" value="$(arg damping)"/>
    <param name="law" value="$(arg law)"/>
    <param name="pyramid_level" value="$(arg pyramid_level)"/>
    <param name="parallel_cells" value="$(arg parallel_cells)"/>
    <param name="interaction_matrix" value="$(arg interaction_matrix)"/>
    <param name="interaction_depth" value="$(arg interaction_depth)"/>
    <param name="max_linear_acceleration" value="$(arg max_linear_acceleration)"/>
    <param name="max_angular_acceleration" value="$(arg max_angular_acceleration)"/>
    <param name="ramp_time" value="$(arg ramp_time)"/>
  </node>
  <node pkg="hbvs" type="hbvs_positioning.py" name="hbvs_positioning" output="screen" required="true">
    <rosparam param="start" subst_value="true">$(arg start)</rosparam>
    <rosparam param="reference" subst_value="true">$(arg reference)</rosparam>
    <param name="time_limit" value="$(arg time_limit)"/>
    <param name="results_dir" value="$(arg results_dir)"/>
    <param name="feature" value="$(arg feature)"/>
  </node>
</launch>
