"""One benchmark run = one JSON record, named after OMPL's benchmark properties in snake_case.

OMPL's ``tools::Benchmark`` writes, per run, ``time``, ``memory``, ``status``, ``solved``,
``approximate solution``, ``solution length``, ``solution segments``, ``correct solution``,
``correct solution strict``, ``graph states``, ``graph motions``, ``valid segment fraction`` and
planner-specific extras, plus progress samples (``time``, ``best cost``, ``iterations``). The
record below uses those names with underscores (aesthetics.md §2 and §9), and adds the fields this
suite compares planners on: ``time_first_solution``, ``cost_first_solution``, ``best_cost``,
``iterations``, ``collision_checks`` and ``progress`` ([time, best_cost] pairs).

"correct solution" here: the returned path is collision-free at the planner's own edge
resolution; "correct solution strict": also at a resolution 10× finer (:func:`recheck_path`). A run
whose path fails the strict check is marked invalid (``valid`` false) and counts as unsolved in
the tables.
"""
from __future__ import annotations

import json
import math
from typing import Iterable, List, Optional, Sequence, Tuple

import numpy as np

from robot_3r_description.safe_yaml import read_text_file

#: largest runs.jsonl --from-runs reads (a 90 k-run sweep writes about 200 MB)
MAX_RUNS_BYTES = 1 << 30

__all__ = ["RECORD_FIELDS", "PROGRESS_FIELDS", "OMPL_STATUS", "make_record", "recheck_path", "write_jsonl",
           "read_jsonl", "finite_or_none", "default_family"]

#: Fields every record has (tests check them; the OMPL log exporter maps them to OMPL's names).
RECORD_FIELDS = (
    "experiment", "problem", "scene", "planner", "library", "checker", "seed", "time_limit",
    "solved", "valid", "status", "time", "memory",
    "time_first_solution", "cost_first_solution", "best_cost", "best_known_cost",
    "iterations", "graph_states", "graph_motions", "collision_checks", "motion_checks",
    "approximate_solution", "solution_length", "solution_segments", "solution_difference",
    "correct_solution", "correct_solution_strict", "valid_segment_fraction",
    "progress", "path", "settings", "message", "host", "date", "versions",
)
#: The progress columns ([time, best_cost] per sample).
PROGRESS_FIELDS = ("time", "best_cost")

#: OMPL's PlannerStatus enum, in its order (the log's "status" ENUM values are these indices).
OMPL_STATUS = ("Unknown status", "Invalid start", "Invalid goal", "Unrecognized goal type", "Timeout",
               "Approximate solution", "Exact solution", "Crash", "Abort", "Infeasible")


def default_family(problem: str) -> str:
    """A problem's family when its file names none: its name up to the first "_".

    ``lab_p1`` → lab, ``dense_g2`` → dense, ``cs460_env4_arm`` → cs460, ``generated_s12_003`` →
    generated. Records written before records carried ``family`` get theirs the same way.
    """
    return str(problem).split("_", 1)[0] or str(problem)


def finite_or_none(value) -> Optional[float]:
    """JSON has no inf/nan: unknown or infinite numbers are written as null."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def recheck_path(valid_states, motions_valid, path, start, goal, goal_tolerance: float = 0.0,
                 goal_distance=None) -> Tuple[bool, str]:
    """Re-validate a returned path: every waypoint valid, every edge valid, ends at start and goal.

    ``valid_states(Q) -> bool (N,)`` and ``motions_valid(A, B) -> bool (E,)`` are the checker's
    batched state and edge checks at the resolution to test (the runner passes 10× finer than the
    planner's for "correct solution strict"). Returns (ok, reason) with a one-line reason if not.
    """
    if path is None:
        return False, "no path"
    path = np.atleast_2d(np.asarray(path, float))
    if path.shape[0] < 1 or not np.all(np.isfinite(path)):
        return False, "empty or non-finite path"
    distance = goal_distance or (lambda a, b: float(np.linalg.norm(np.asarray(a) - np.asarray(b))))
    if distance(path[0], start) > 1e-6:
        return False, f"path starts at {np.round(path[0], 4).tolist()}, not at the start"
    if distance(path[-1], goal) > goal_tolerance + 1e-6:
        return False, f"path ends at {np.round(path[-1], 4).tolist()}, not at the goal"
    states_ok = np.asarray(valid_states(path), bool)
    if not states_ok.all():
        return False, f"waypoint {int(np.argmin(states_ok))} is in collision"
    if len(path) > 1:
        edges_ok = np.asarray(motions_valid(path[:-1], path[1:]), bool)
        if not edges_ok.all():
            return False, f"edge {int(np.argmin(edges_ok))} -> {int(np.argmin(edges_ok)) + 1} collides"
    return True, ""


def make_record(**values) -> dict:
    """A record with every field of :data:`RECORD_FIELDS` (missing ones None), numbers JSON-safe."""
    record = {name: values.get(name) for name in RECORD_FIELDS}
    for name, value in values.items():  # planner-specific extras are kept too
        record.setdefault(name, value)
    for name, value in list(record.items()):
        if isinstance(value, float) or isinstance(value, np.floating):
            record[name] = finite_or_none(value)
        elif isinstance(value, np.integer):
            record[name] = int(value)
        elif isinstance(value, np.bool_):
            record[name] = bool(value)
    return record


def write_jsonl(path, records: Iterable[dict], append: bool = False) -> None:
    with open(path, "a" if append else "w", encoding="utf-8") as stream:
        for record in records:
            stream.write(json.dumps(record, allow_nan=False) + "\n")


def read_jsonl(path) -> List[dict]:
    """Records of a runs.jsonl file (a malformed line raises ValueError naming the line)."""
    # Through the safe reader: a directory, FIFO or /dev/zero is refused at once, not read forever.
    text = read_text_file(path, MAX_RUNS_BYTES)
    records = []
    for number, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError as error:
            raise ValueError(f"{path}: line {number} is not JSON ({error.msg})") from None
    return records


def best_cost_at(progress: Sequence[Sequence[float]], t: float) -> float:
    """Best cost known at time t from a run's progress samples (inf before the first solution)."""
    best = math.inf
    for sample_time, cost in progress:
        if sample_time <= t and cost is not None:
            best = min(best, cost)
    return best
