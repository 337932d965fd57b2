"""Benchmark scripts that print measured figures and their ratios to the project's targets.

``collision_speed``: configurations/s of the batched collision checker vs a plain python-fcl loop
(``scripts/bench_collision``). ``planners``: the planning core on the lab's arm problems
(``scripts/bench_planners``). Tests never assert timings; these scripts only report them.
"""
