# The lab's problem P1 (lab manual §3): sparse scene, start at zero, goal the SRDF state arm_ready.
# With the URDF's collision origins the straight joint-space line is free, so the optimum is its
# length, ‖arm_ready − 0‖ = 2.1497 rad.
name: lab_p1
description: "lab P1: sparse scene, [0, 0, 0] -> arm_ready [1.5093, 0.6072, 1.4052], straight line free"
kind: arm
scene: sparse
start: [0.0, 0.0, 0.0]
goal: arm_ready
clearance: 0.1          # m, the lab's min_obs_dist
bounds: urdf            # the URDF joint limits (±3.14 rad); or [[lo, lo, lo], [hi, hi, hi]]
resolution: 0.1         # rad, the lab's rrts_path_resolution (largest step per joint on an edge)
best_known_cost: 2.1497 # the straight line (exact lower bound)
settings:               # our planners: the lab's RRT* defaults (rrts_expand_dist 0.3, γ = 20)
  rrt_star: {expand_dist: 0.3, radius_rule: lab, connect_circle_dist: 20.0}
