# Built-in scene of robot_3r (format: README.md in this folder). Frame world, metres, RGBA colours.
# Posts: 0.1 x 0.1 x 1.0 m standing on the floor (z 0..1) at (0, 0.6) and (0.6, 0).
name: sparse
description: 'The lab''s default obstacles (simple_obstacle_publisher, is_dense:=false): two 1 m floor posts.'
boxes:
  - id: 1
    center: [0.0, 0.6, 0.5]
    size: [0.1, 0.1, 1.0]
    color: [1.0, 0.64, 0.0, 1.0]
    frame: world
  - id: 2
    center: [0.6, 0.0, 0.5]
    size: [0.1, 0.1, 1.0]
    color: [1.0, 0.64, 0.0, 1.0]
    frame: world
