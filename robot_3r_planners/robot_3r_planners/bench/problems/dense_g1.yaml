# Dense scene (the lab's 10-post ring of radius 0.45 m). Goal G1 reaches out between two posts on
# the side away from the lab's goal; the straight joint-space line from zero hits a post.
# How the dense goals were chosen: docs/benchmarks.md ("Problems"). No settings: our planners run
# on their problem-derived defaults, as OMPL's on theirs (the sweep of the old settings: docs/benchmarks.md).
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
