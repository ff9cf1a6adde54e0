<!-- The planar-scene simulator alone. In lockstep it waits lockstep_timeout per frame for a
     cmd_vel reply; without a servo use lockstep:=false (real time). -->
<launch>
  <arg name="robot" default="gantry"/>
  <arg name="scene" default="$(find hbvs)/config/scenes/gantry.yaml"/>
  <arg name="lockstep" default="false"/>
  <arg name="width" default="640"/>
  <arg name="height" default="480"/>
  <param name="/use_sim_time" value="$(arg lockstep)"/>
  <node pkg="hbvs" type="hbvs_sim" name="hbvs_sim" output="screen" required="true">
    <rosparam command="load" file="$(find hbvs)/config/sim.yaml"/>
    <param name="robot" value="$(arg robot)"/>
    <param name="scene" value="$(arg scene)"/>
    <param name="data_dir" value="$(find hbvs)/data"/>
    <param name="lockstep" value="$(arg lockstep)"/>
    <param name="width" value="$(arg width)"/>
    <param name="height" value="$(arg height)"/>
  </node>
</launch>
