# P1 with the goal typed in the lab manual, [1.51, 0.61, 1.41] (arm_ready rounded to 2 decimals).
name: lab_p1_manual_goal
description: "lab P1, manual goal: sparse scene, [0, 0, 0] -> [1.51, 0.61, 1.41], straight line free"
kind: arm
scene: sparse
start: [0.0, 0.0, 0.0]
goal: [1.51, 0.61, 1.41]
clearance: 0.1
bounds: urdf
resolution: 0.1
best_known_cost: 2.1541 # the straight line (exact lower bound)
settings:
  rrt_star: {expand_dist: 0.3, radius_rule: lab, connect_circle_dist: 20.0}
