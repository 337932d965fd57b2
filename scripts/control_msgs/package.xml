<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <!--
    Subset of control_msgs 5.8.0 (ROS 2 Jazzy): FollowJointTrajectory and the two
    tolerance messages it uses, with the same fields, so the type hashes match the
    real package. scripts/bootstrap builds it into a pip venv that has no ROS install.
    COLCON_IGNORE keeps it out of a real Jazzy workspace, which uses
    ros-jazzy-control-msgs instead.
  -->
  <name>control_msgs</name>
  <version>5.8.0</version>
  <description>FollowJointTrajectory subset of control_msgs for a pip-installed ROS 2 Jazzy (wire-identical to control_msgs 5.8.0)</description>
  <maintainer email="maintainers@robot3r.dev">robot_3r maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>action_msgs</depend>
  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>
  <depend>trajectory_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
