# Dense scene (the lab's 10-post ring of radius 0.45 m). Goal G3 turns joint 1 almost half a turn and reaches over the back;
# the straight joint-space line from zero hits a post.
# How the dense goals were chosen: docs/benchmarks.md ("Problems"). No settings: our planners run
# on their problem-derived defaults, as OMPL's on theirs (the sweep of the old settings: docs/benchmarks.md).
name: dense_g3
description: "dense G3: [0, 0, 0] -> [-3.0, -1.25, -0.5], end effector outside the post ring, straight line blocked"
kind: arm
scene: dense
start: [0.0, 0.0, 0.0]
goal: [-3.0, -1.25, -0.5]
clearance: 0.1
bounds: urdf
resolution: 0.1
best_known_cost: 3.4111  # best valid path of all runs (ours.InformedRRTstar, seed 8, a 5 s run of the full mode); docs/benchmarks.md
