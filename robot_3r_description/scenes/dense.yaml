# Built-in scene of robot_3r (format: README.md in this folder). Frame world, metres, RGBA colours.
# Post k = i+1 at angle 36 deg * i on a 0.45 m ring: even i floor posts 0.1 x 0.1 x 1.0 (z 0..1),
# odd i platform posts 0.15 x 0.15 x 0.8 standing on the 0.755 m platform (z 0.755..1.555).
name: dense
description: 'The lab''s dense obstacles (is_dense:=true): 10 posts on a 0.45 m ring, floor posts at even angles, platform posts at odd angles.'
boxes:
  - id: 1
    center: [0.45, 0.0, 0.5]
    size: [0.1, 0.1, 1.0]
    color: [1.0, 0.64, 0.0, 1.0]
    frame: world
  - id: 2
    center: [0.364057647469, 0.264503363532, 1.155]
    size: [0.15, 0.15, 0.8]
    color: [1.0, 0.64, 0.0, 1.0]
    frame: world
  - id: 3
    center: [0.139057647469, 0.427975432333, 0.5]
    size: [0.1, 0.1, 1.0]
    color: [1.0, 0.64, 0.0, 1.0]
    frame: world
  - id: 4
    center: [-0.139057647469, 0.427975432333, 1.155]
    size: [0.15, 0.15, 0.8]
    color: [1.0, 0.64, 0.0, 1.0]
    frame: world
  - id: 5
    center: [-0.364057647469, 0.264503363532, 0.5]
    size: [0.1, 0.1, 1.0]
    color: [1.0, 0.64, 0.0, 1.0]
    frame: world
  - id: 6
    center: [-0.45, 0.0, 1.155]
    size: [0.15, 0.15, 0.8]
    color: [1.0, 0.64, 0.0, 1.0]
    frame: world
  - id: 7
    center: [-0.364057647469, -0.264503363532, 0.5]
    size: [0.1, 0.1, 1.0]
    color: [1.0, 0.64, 0.0, 1.0]
    frame: world
  - id: 8
    center: [-0.139057647469, -0.427975432333, 1.155]
    size: [0.15, 0.15, 0.8]
    color: [1.0, 0.64, 0.0, 1.0]
    frame: world
  - id: 9
    center: [0.139057647469, -0.427975432333, 0.5]
    size: [0.1, 0.1, 1.0]
    color: [1.0, 0.64, 0.0, 1.0]
    frame: world
  - id: 10
    center: [0.364057647469, -0.264503363532, 1.155]
    size: [0.15, 0.15, 0.8]
    color: [1.0, 0.64, 0.0, 1.0]
    frame: world
