# Dense scene (the lab's 10-post ring of radius 0.45 m). Goal G1 reaches out between two posts on
# the side away from the lab's goal; the straight joint-space line from zero hits a post.
# How the dense goals were chosen: docs/benchmarks.md ("Problems").
name: dense_g1
description: "dense G1: [0, 0, 0] -> [-1.5, 1.5, 0.0], end effector outside the post ring, straight line blocked"
kind: arm
scene: dense
start: [0.0, 0.0, 0.0]
goal: [-1.5, 1.5, 0.0]
clearance: 0.1
bounds: urdf
resolution: 0.1
best_known_cost: 2.2762  # best valid path of all runs (ours.InformedRRTstar, seed 6, a 5 s run of the full mode); docs/benchmarks.md
settings:               # our planners' dense-scene settings (chosen by a sweep: docs/benchmarks.md)
  rrt_star: {expand_dist: 1.0, radius_rule: gamma, use_goal_biased_sampling: true,
             goal_sample_rate: 0.1, goal_noise_sigma: 0.05, sample_free: true, sample_batch: 64}
  rrt: {expand_dist: 2.0}
