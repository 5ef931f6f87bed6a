<?xml version="1.0"?>
<package format="2">
  <name>pss_bridge</name>
  <version>0.1.0</version>
  <description>Runs `pss bridge ros` as a ROS node, for rosrun and roslaunch: a robot's
    localisation, odometry and navigation goal as sync messages for a PSS server.</description>
  <maintainer email="pss@localhost">PSS developers</maintainer>
  <license>MIT</license>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
</package>
