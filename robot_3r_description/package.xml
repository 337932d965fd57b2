<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>robot_3r_description</name>
  <version>0.1.0</version>
  <description>The world model of the 3R arm: URDF, scene files, joint limits and RViz configs; Python loader, batched forward kinematics, IK, the collision checker and box distance, edge discretisation, the cubic/quintic polynomials a JointTrajectory is interpolated with, scene/marker conversions and safe angle-expression parsing.</description>
  <maintainer email="maintainers@robot3r.dev">robot_3r maintainers</maintainer>
  <license>MIT</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- node_main.py and nodes/: the obstacle and geometry publishers -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <!-- markers.py: the scene and the arm's link boxes as visualization_msgs/MarkerArray -->
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <!-- ros_conversions/: Duration/Time, JointState (sensor_msgs) and JointTrajectory ⇄ arrays -->
  <exec_depend>trajectory_msgs</exec_depend>

  <!-- From PyPI (no rosdep keys): yourdfpy, python-fcl, mcap, mcap-ros2-support;
       `pip install yourdfpy python-fcl mcap mcap-ros2-support` (see README). -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
