"""Planner outcome: a status enum (OMPL ``PlannerStatus``) and a result record (not a bare path).

The field names follow OMPL's benchmark properties in snake_case (``graph_states``,
``graph_motions``, ``time``, ...) so a benchmark can write them out unchanged.
"""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import List, Optional, Tuple

import numpy as np

__all__ = ["Status", "PlanResult", "path_cost"]


class Status(enum.Enum):
    """How a planning query ended (mirrors OMPL's ``PlannerStatus``)."""

    EXACT_SOLUTION = "exact solution"
    APPROXIMATE_SOLUTION = "approximate solution"
    TIMEOUT = "timeout"
    INVALID_START = "invalid start"
    INVALID_GOAL = "invalid goal"
    INFEASIBLE = "infeasible"
    ABORT = "abort"

    @property
    def solved(self) -> bool:
        return self is Status.EXACT_SOLUTION


def path_cost(path: np.ndarray, distance) -> float:
    """Sum of distances between consecutive waypoints (the lab's "Path cost")."""
    path = np.atleast_2d(path)
    return float(sum(distance(a, b) for a, b in zip(path[:-1], path[1:])))


@dataclass
class PlanResult:
    """Everything a planner reports about one ``solve`` call."""

    status: Status
    planner: str
    path: Optional[np.ndarray] = None  # (K, d) waypoints start … goal, or None
    cost: float = math.inf
    iterations: int = 0
    graph_states: int = 0  # tree / roadmap vertices at the end
    graph_motions: int = 0  # tree / roadmap edges at the end
    time: float = 0.0  # seconds spent in solve
    time_first_solution: float = math.nan
    iterations_first_solution: int = -1
    cost_first_solution: float = math.inf
    #: (time s, iteration, best cost) whenever the best cost changed, plus the last iteration
    progress: List[Tuple[float, int, float]] = field(default_factory=list)
    state_checks: int = 0  # configurations handed to the collision checker
    motion_checks: int = 0  # local paths (edges) checked
    rewires: int = 0
    message: str = ""
    #: which member of the problem's goal region the path ends at (or in whose ball it ends):
    #: its index in ``problem.goal_region`` and its name (e.g. an IK branch); -1 / "" unsolved
    goal_index: int = -1
    goal_name: str = ""

    @property
    def solved(self) -> bool:
        return self.status is Status.EXACT_SOLUTION and self.path is not None

    @property
    def num_waypoints(self) -> int:
        return 0 if self.path is None else len(self.path)

    def summary(self) -> str:
        """One line for logs."""
        first = ("" if math.isnan(self.time_first_solution)
                 else f", first {self.cost_first_solution:.3f} at {self.time_first_solution:.3f} s")
        cost = f"cost {self.cost:.3f}, " if self.path is not None else ""
        reached = f", reached {self.goal_name}" if self.goal_name not in ("", "goal") else ""
        return (f"{self.planner}: {self.status.value}, {cost}{self.num_waypoints} waypoints, "
                f"{self.iterations} iterations, {self.graph_states} states, {self.time:.3f} s{first}{reached}")
