"""OMPL's planners (PyPI ``ompl`` 2.0 Python bindings) on our problems, with OUR collision checker.

The comparison is fair only with one collision model, so OMPL never sees a scene: it gets the
3R arm's ``ArmCollisionChecker`` in one of two ways (``checker`` argument):

``state``  a per-state ``StateValidityChecker`` (one Python call per configuration) and OMPL's own
           ``DiscreteMotionValidator``. Its step is set with ``setLongestValidSegmentFraction(r / E)``
           (E = ``getMaximumExtent()``), so an edge is checked every r rad, the problem's resolution,
           measured in the Euclidean norm. Ours measures r per joint (max-norm), so OMPL checks each
           edge at least as densely as we do (up to √3 × more states on diagonal edges): never less safe.
``edge``   a custom ``MotionValidator`` whose ``checkMotion`` hands the whole edge, discretised as
           our planners do, to one batched ``valid(Q)`` call; sampled states still go through the
           per-state checker.

Joint space: ``RealVectorStateSpace(3)`` with the problem's bounds; objective:
``PathLengthOptimizationObjective`` (Euclidean joint-space length, so costs equal ours). Its cost
threshold stays OMPL's default, so the optimising planners use their whole budget.

Seeds: ``ompl.util.RNG.setSeed(seed + 1)`` (OMPL ignores a seed of 0) before any OMPL object is
made; it only takes effect once per process, which is why the runner uses one process per run.

Progress: these bindings expose neither the intermediate-solution callback nor the planner
progress properties (their std::function signatures do not convert), so a run calls ``solve``
repeatedly in short slices (OMPL's ``solve`` continues the same search; ``timeBetweenUpdates``
plays this role in OMPL's own Benchmark) and reads the best solution after each slice. Times of
first solution are therefore upper bounds, exact to one slice (budget/40, at most 0.05 s);
RRTConnect stops at its first solution in a single call, so its time is exact.
"""
from __future__ import annotations

import math
import time

import numpy as np

__all__ = ["run_ompl", "slice_length"]


def slice_length(budget: float) -> float:
    """Length of one ``solve`` slice for a budget: budget / 40, at most 0.05 s (OMPL's default update period)."""
    return min(0.05, budget / 40.0)


def run_ompl(planner_name: str, checker_mode: str, setup, seed: int, budget: float) -> dict:
    """One OMPL run; returns the same outcome fields as the runner's runs of our planners."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_ERROR)
    ompl_seed = int(seed) + 1
    ou.RNG.setSeed(ompl_seed)  # first, before anything OMPL creates a generator

    problem, primitives = setup.problem, setup.primitives
    valid_batch = primitives.valid  # bounds + our checker (counts configurations)
    dimension = problem.dimension
    space = ob.RealVectorStateSpace(dimension)
    bounds = ob.RealVectorBounds(dimension)
    for i in range(dimension):
        bounds.setLow(i, float(problem.lower[i]))
        bounds.setHigh(i, float(problem.upper[i]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)

    def to_array(state) -> np.ndarray:
        return np.array([state[i] for i in range(dimension)])

    def is_state_valid(state) -> bool:
        return bool(valid_batch(to_array(state)[None, :])[0])

    si.setStateValidityChecker(is_state_valid)
    counts = {"valid": 0, "invalid": 0}
    if checker_mode == "state":
        space.setLongestValidSegmentFraction(primitives.resolution / space.getMaximumExtent())
    elif checker_mode == "edge":
        class BatchedEdgeValidator(ob.MotionValidator):
            """checkMotion = one batched call of our checker on the whole edge (our discretisation)."""

            def checkMotion(self, s1, s2, *last_valid):
                ok = bool(np.all(valid_batch(primitives.edge_states(to_array(s1), to_array(s2)))))
                counts["valid" if ok else "invalid"] += 1
                return ok

        validator = BatchedEdgeValidator(si)
        si.setMotionValidator(validator)
    else:
        raise ValueError(f"checker mode must be 'state' or 'edge', got {checker_mode!r}")
    si.setup()

    pdef = ob.ProblemDefinition(si)
    start, goal = si.allocState(), si.allocState()
    for i in range(dimension):
        start[i] = float(problem.start[i])
        goal[i] = float(problem.goal[i])
    pdef.setStartAndGoalStates(start, goal, max(problem.goal_tolerance, 1e-9))
    objective = ob.PathLengthOptimizationObjective(si)
    pdef.setOptimizationObjective(objective)
    planner = getattr(og, planner_name)(si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    settings = {}
    try:
        params = planner.params()
        for name in params.getParamNames():
            settings[name] = params.getParam(name).getValue()
    except Exception:  # parameter introspection differs between binding versions: settings stay empty
        pass
    settings.update(checker=checker_mode, longest_valid_segment=space.getLongestValidSegmentLength()
                    if checker_mode == "state" else None, resolution=primitives.resolution)

    progress, first_time, first_cost, best = [], math.nan, math.inf, math.inf
    status_text = "Timeout"
    began = time.perf_counter()
    deadline = began + budget
    step = slice_length(budget)
    while True:
        remaining = deadline - time.perf_counter()
        if remaining <= 1e-4:
            break
        # RRTConnect is not an optimising planner: one call, it returns at its first path
        status = planner.solve(remaining if planner_name == "RRTConnect" else min(step, remaining))
        status_text = str(status)
        now = time.perf_counter() - began
        if pdef.hasExactSolution():
            cost = pdef.getSolutionPath().length()
            if math.isnan(first_time):
                first_time, first_cost = now, cost
            if cost < best - 1e-12:
                best = cost
                progress.append([now, cost])
            if planner_name == "RRTConnect":
                break
    elapsed = time.perf_counter() - began
    solved = bool(pdef.hasExactSolution())
    path = None
    if pdef.hasSolution():
        geometric = pdef.getSolutionPath()
        path = np.array([to_array(geometric.getState(i)) for i in range(geometric.getStateCount())])
    if solved:
        progress.append([elapsed, best])
    data = ob.PlannerData(si)
    planner.getPlannerData(data)
    iterations = None
    for attribute in ("numIterations", "getIterationCount"):
        if hasattr(planner, attribute):
            try:
                iterations = int(getattr(planner, attribute)())
            except Exception:
                iterations = None
            break
    if checker_mode == "state":  # OMPL's DiscreteMotionValidator counts its own motions
        try:
            validator = si.getMotionValidator()
            counts = {"valid": int(validator.getValidMotionCount()), "invalid": int(validator.getInvalidMotionCount())}
        except Exception:
            counts = {"valid": None, "invalid": None}
    motion_checks = (counts["valid"] + counts["invalid"]) if counts["valid"] is not None else None
    status_names = {"Exact solution": "Exact solution", "Approximate solution": "Approximate solution",
                    "Timeout": "Timeout", "Invalid start": "Invalid start", "Invalid goal": "Invalid goal",
                    "Crash": "Crash", "Abort": "Abort", "Infeasible": "Infeasible"}
    status_text = "Exact solution" if solved else status_names.get(status_text, status_text)
    return dict(
        status=status_text, solved=solved, time=elapsed, path=path if solved else None,
        time_first_solution=first_time, cost_first_solution=first_cost, best_cost=best,
        iterations=iterations, graph_states=int(data.numVertices()), graph_motions=int(data.numEdges()),
        motion_checks=motion_checks, progress=progress, approximate_solution=bool(pdef.hasApproximateSolution()),
        solution_difference=0.0 if solved else None,
        valid_motions=counts["valid"], invalid_motions=counts["invalid"],
        settings=settings, ompl_seed=ompl_seed, message="" if solved else "no exact solution within the budget")
