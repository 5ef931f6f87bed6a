<!-- pss bridge ros beside a navigation stack:
     ROS_PACKAGE_PATH=$PWD/samples/ros:$ROS_PACKAGE_PATH roslaunch pss_bridge bridge.launch \
       server:=http://pss-host:8080 token:=$PSS_SYNC_TOKEN
     Inside a robot's namespace (<group ns="rhino">) the robot id is the namespace. -->
<launch>
  <arg name="server" default="http://127.0.0.1:8080"/>
  <arg name="token" default=""/>
  <arg name="period" default="1"/>
  <arg name="pose" default="amcl_pose"/>
  <arg name="odom" default="odom"/>
  <arg name="goal" default="move_base/current_goal"/>
  <node pkg="pss_bridge" type="pss_bridge" name="pss_bridge" output="screen"
        args="--server $(arg server) --period $(arg period) --pose $(arg pose) --odom $(arg odom) --goal $(arg goal)">
    <env name="PSS_SYNC_TOKEN" value="$(arg token)" if="$(eval token != '')"/>
  </node>
</launch>
