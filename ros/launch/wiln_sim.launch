<!-- The whole stack against the simulator: wiln_sim (sensors on ROS topics, /clock) + wiln_mapper +
     wiln_path_follower, optionally rviz. Teach and repeat through the services (docs/ros.md):
       rosservice call /start_recording; rosservice call /wiln_sim/drive_operator
       ... when /wiln_sim/state says OPERATOR_DONE: rosservice call /stop_recording
       rosservice call /wiln_sim/reset_to_start; rosservice call /load_map_traj; rosservice call /play_line -->
<launch>
  <arg name="db" default="$(env HOME)/wiln_maps.db"/>
  <arg name="map_name" default="sim-C"/>
  <arg name="path" default="C"/>                  <!-- the world's path the operator drives: A, B or C -->
  <arg name="world_seed" default="3"/>
  <arg name="operator_duration" default="60"/>    <!-- s of scripted teach driving; 0 = the whole path -->
  <arg name="azimuth_step_deg" default="0.2"/>    <!-- 0.8: a 4x lighter lidar for a slow machine -->
  <arg name="rate" default="1.0"/>                <!-- real-time factor of the simulator -->
  <arg name="rviz" default="false"/>

  <param name="/use_sim_time" value="true"/>

  <node pkg="wiln" type="wiln_sim" name="wiln_sim" output="screen" required="true">
    <param name="path" value="$(arg path)"/>
    <param name="world_seed" value="$(arg world_seed)"/>
    <param name="rate" value="$(arg rate)"/>
    <param name="operator_duration" value="$(arg operator_duration)"/>
    <!-- lock-step: a sweep is published once the mapper acknowledged the previous one -->
    <param name="sync_topic" value="/diagnostics"/>
    <param name="sim/lidar/azimuth_step_deg" value="$(arg azimuth_step_deg)"/>
  </node>

  <node pkg="wiln" type="wiln_mapper" name="wiln_mapper" output="screen" required="true">
    <remap from="points" to="/lidar/points"/>
    <remap from="imu" to="/imu/data"/>
    <remap from="wheel_odom" to="/wheel_odom"/>
    <param name="db" value="$(arg db)"/>
    <param name="map_name" value="$(arg map_name)"/>
    <!-- the simulated Warthog's extrinsics (config/sim.yaml), T_robot_sensor as x y z roll pitch yaw -->
    <rosparam param="prior/extrinsics/robot_to_lidar">[0.75, 0, 1.15, 0, 0, 0]</rosparam>
    <rosparam param="prior/extrinsics/robot_to_imu">[0, 0, 0.4, 0, 0, 0]</rosparam>
    <param name="prior/odometry/track_width" value="1.24"/>
  </node>

  <node pkg="wiln" type="wiln_path_follower" name="wiln_path_follower" output="screen" required="true"/>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find wiln)/launch/wiln.rviz"/>
</launch>
