"""Bring up the 3R arm for a real ROS 2 Jazzy workspace (``ros2 launch robot_3r_sim robot_3r_bringup.launch.py``).

Same arguments as the lab's robot_3r_bringup (lab5_facts.md §8), with our kinematic simulator in
place of Gazebo + ros2_control:

- ``robot_3r_sim``: /joint_states and the FollowJointTrajectory action of
  threedofbot_joint_trajectory_controller;
- ``robot_state_publisher``: TF of the arm from the URDF and /joint_states (for RViz);
- if ``launch_planning_nodes``: ``simple_obstacle_publisher`` (passes ``is_dense``) and
  ``robot_geom_publisher``;
- unless ``run_headless``: RViz with ``view_3r_tf_obs.rviz``, or ``view_3r_tf_obs_ex.rviz``
  (adds /via_point_markers) when ``exercise`` is true.

Examples::

    ros2 launch robot_3r_sim robot_3r_bringup.launch.py run_headless:=false
    ros2 launch robot_3r_sim robot_3r_bringup.launch.py is_dense:=true exercise:=true run_headless:=false

Without a ROS install, ``robot_3r_bringup`` runs the same nodes from pip (see its --help).
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue


def _is(name, value):
    """A launch condition text: the argument ``name`` equals ``value`` (case-insensitive)."""
    return ["'", LaunchConfiguration(name), f"'.lower() == '{value}'"]


def generate_launch_description():
    description_share = get_package_share_directory('robot_3r_description')
    with open(os.path.join(description_share, 'urdf', 'robot_3r.urdf'), encoding='utf-8') as f:
        robot_description = f.read()
    rviz_plain = os.path.join(description_share, 'rviz', 'view_3r_tf_obs.rviz')
    rviz_exercise = os.path.join(description_share, 'rviz', 'view_3r_tf_obs_ex.rviz')

    arguments = [
        DeclareLaunchArgument(
            'launch_planning_nodes', default_value='true', choices=['true', 'false'],
            description='Start simple_obstacle_publisher and robot_geom_publisher '
                        '(the planners themselves are started separately).'),
        DeclareLaunchArgument(
            'run_headless', default_value='true', choices=['true', 'false'],
            description='true: no GUI; false: also start RViz with our config.'),
        DeclareLaunchArgument(
            'is_dense', default_value='false', choices=['true', 'false'],
            description='Obstacle scene: false = the 2 posts, true = the 10-post ring '
                        '(passed to simple_obstacle_publisher).'),
        DeclareLaunchArgument(
            'exercise', default_value='false', choices=['true', 'false'],
            description='Use the exercise RViz config, which adds the /via_point_markers display.'),
    ]

    planning = IfCondition(LaunchConfiguration('launch_planning_nodes'))
    nodes = [
        Node(package='robot_3r_sim', executable='robot_3r_sim', name='robot_3r_sim',
             output='screen'),
        Node(package='robot_state_publisher', executable='robot_state_publisher',
             name='robot_state_publisher', output='screen',
             parameters=[{'robot_description': robot_description}]),
        Node(package='robot_3r_description', executable='simple_obstacle_publisher',
             name='simple_obstacle_publisher', output='screen', condition=planning,
             parameters=[{'is_dense': ParameterValue(LaunchConfiguration('is_dense'),
                                                     value_type=bool)}]),
        Node(package='robot_3r_description', executable='robot_geom_publisher',
             name='robot_geom_publisher', output='screen', condition=planning),
        Node(package='rviz2', executable='rviz2', name='rviz2', output='log',
             arguments=['-d', rviz_plain],
             condition=IfCondition(PythonExpression(
                 _is('run_headless', 'false') + [' and '] + _is('exercise', 'false')))),
        Node(package='rviz2', executable='rviz2', name='rviz2', output='log',
             arguments=['-d', rviz_exercise],
             condition=IfCondition(PythonExpression(
                 _is('run_headless', 'false') + [' and '] + _is('exercise', 'true')))),
    ]
    return LaunchDescription(arguments + nodes)
