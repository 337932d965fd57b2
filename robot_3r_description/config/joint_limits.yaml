# Joint limits of robot_3r (from the lab's URDF and its MoveIt config joint_limits.yaml).
# Positions in rad, velocities in rad/s, accelerations in rad/s^2.
# The URDF carries position and velocity limits; the acceleration limit exists only here
# (URDF has no field for it), exactly as in MoveIt's joint_limits.yaml.
default_velocity_scaling_factor: 0.1
default_acceleration_scaling_factor: 0.1
joint_limits:
  joint1:
    min_position: -3.14
    max_position: 3.14
    has_velocity_limits: true
    max_velocity: 1.25
    has_acceleration_limits: true
    max_acceleration: 0.8
  joint2:
    min_position: -3.14
    max_position: 3.14
    has_velocity_limits: true
    max_velocity: 1.25
    has_acceleration_limits: true
    max_acceleration: 0.8
  joint3:
    min_position: -3.14
    max_position: 3.14
    has_velocity_limits: true
    max_velocity: 1.25
    has_acceleration_limits: true
    max_acceleration: 0.8
