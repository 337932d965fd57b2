# CS460 assignment (report §6): the planar 2-link arm (links 2.0 m and 1.5 m at (10, 10), C-space the
# torus S¹ × S¹) on map Env4, start (0, 0), goal (-1.7, -1.5), goal radius 0.1 rad. Built by the CS460
# world robot_3r_planners.planar (as the CS460 scripts); only our planners run on it (docs/benchmarks.md).
name: cs460_env4_arm
description: "CS460 Env4, 2-link arm on the torus: (0, 0) -> (-1.7, -1.5), goal radius 0.1"
kind: cs460
robot: arm
map: Env4.txt
start: [0.0, 0.0]
goal: [-1.7, -1.5]
goal_rad: 0.1
resolution: 0.02        # rad, the CS460 arm's default
best_known_cost: 2.8877  # best valid path of the 30 s runs (ours.RRTstar, seed 1); docs/benchmarks.md
settings:               # as concepts/rrt_star.py: step 0.5 rad, γ rule, goal bias 0.05 (exact goal)
  rrt_star: {expand_dist: 0.5, radius_rule: gamma, use_goal_biased_sampling: true,
             goal_sample_rate: 0.05, goal_noise_sigma: 0.0}
  rrt: {expand_dist: 0.5}
