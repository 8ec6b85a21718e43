<!-- wiln on a Warthog-like robot: lidar (Robosense RS-32), IMU (XSens MTi-10), wheel odometry of the
     diff-drive controller. Topic names are those of the WILN Warthog; change the args for another robot.
     Extrinsics: T_robot_sensor (x y z roll pitch yaw, m and rad) as wiln parameters, and the same transforms
     on /tf_static for rviz (publish_static_tf, needs tf2_ros's static_transform_publisher: Debian tf2-tools). -->
<launch>
  <arg name="points" default="/rslidar_points"/>
  <arg name="imu" default="/MTI_imu/data"/>
  <arg name="wheel_odom" default="/warthog_velocity_controller/odom"/>
  <arg name="cmd_vel" default="/cmd_vel"/>
  <arg name="db" default="$(env HOME)/wiln_maps.db"/>
  <arg name="map_name" default="map"/>
  <arg name="config" default=""/>                 <!-- a wiln YAML; empty: the compiled-in config/wiln.yaml -->
  <arg name="robot_frame" default="base_link"/>
  <arg name="odom_frame" default="odom"/>
  <arg name="lidar_x" default="0.75"/> <arg name="lidar_y" default="0"/> <arg name="lidar_z" default="1.15"/>
  <arg name="lidar_roll" default="0"/> <arg name="lidar_pitch" default="0"/> <arg name="lidar_yaw" default="0"/>
  <arg name="imu_x" default="0"/> <arg name="imu_y" default="0"/> <arg name="imu_z" default="0.4"/>
  <arg name="imu_roll" default="0"/> <arg name="imu_pitch" default="0"/> <arg name="imu_yaw" default="0"/>
  <arg name="track_width" default="1.24"/>
  <arg name="publish_static_tf" default="false"/>

  <node pkg="wiln" type="wiln_mapper" name="wiln_mapper" output="screen" required="true">
    <remap from="points" to="$(arg points)"/>
    <remap from="imu" to="$(arg imu)"/>
    <remap from="wheel_odom" to="$(arg wheel_odom)"/>
    <param name="db" value="$(arg db)"/>
    <param name="map_name" value="$(arg map_name)"/>
    <param if="$(eval config != '')" name="config" value="$(arg config)"/>
    <param name="robot_frame" value="$(arg robot_frame)"/>
    <param name="odom_frame" value="$(arg odom_frame)"/>
    <rosparam param="prior/extrinsics/robot_to_lidar" subst_value="true">
      [$(arg lidar_x), $(arg lidar_y), $(arg lidar_z), $(arg lidar_roll), $(arg lidar_pitch), $(arg lidar_yaw)]</rosparam>
    <rosparam param="prior/extrinsics/robot_to_imu" subst_value="true">
      [$(arg imu_x), $(arg imu_y), $(arg imu_z), $(arg imu_roll), $(arg imu_pitch), $(arg imu_yaw)]</rosparam>
    <param name="prior/odometry/track_width" value="$(arg track_width)"/>
  </node>

  <node pkg="wiln" type="wiln_path_follower" name="wiln_path_follower" output="screen" required="true">
    <remap from="cmd_vel" to="$(arg cmd_vel)"/>
    <param if="$(eval config != '')" name="config" value="$(arg config)"/>
  </node>

  <group if="$(arg publish_static_tf)">
    <!-- static_transform_publisher takes x y z yaw pitch roll -->
    <node pkg="tf2_ros" type="static_transform_publisher" name="lidar_tf"
          args="$(arg lidar_x) $(arg lidar_y) $(arg lidar_z) $(arg lidar_yaw) $(arg lidar_pitch) $(arg lidar_roll) $(arg robot_frame) lidar"/>
    <node pkg="tf2_ros" type="static_transform_publisher" name="imu_tf"
          args="$(arg imu_x) $(arg imu_y) $(arg imu_z) $(arg imu_yaw) $(arg imu_pitch) $(arg imu_roll) $(arg robot_frame) imu"/>
  </group>
</launch>
