<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>robot_3r_sim</name>
  <version>0.1.0</version>
  <description>Kinematic 3R simulator serving FollowJointTrajectory, bringup, MCAP recorder and renderer.</description>
  <maintainer email="maintainers@robot3r.dev">robot_3r maintainers</maintainer>
  <license>MIT</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>robot_3r_description</exec_depend>
  <!-- Only the layer that starts everything needs the planners: the demo (bringup/demo.py, scripts/demo)
       runs the informed_rrts_planner executable. No module of this package imports
       robot_3r_planners (tests/test_layering.py); the simulator and its tools import
       robot_3r_description only. -->
  <exec_depend>robot_3r_planners</exec_depend>
  <!-- Also for the starting layer only: the demo runs the via_point_trajectory executable. The
       simulator interpolates with robot_3r_description.polynomial, not this package. -->
  <exec_depend>robot_3r_trajectory</exec_depend>
  <exec_depend>control_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rviz2</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>

  <!-- From PyPI (no rosdep keys): yourdfpy, python-fcl, mcap, mcap-ros2-support;
       `pip install yourdfpy python-fcl mcap mcap-ros2-support` (see README). -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
