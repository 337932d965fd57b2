"""RRT, the rapidly-exploring random tree.

Paper: S. M. LaValle, "Rapidly-exploring random trees: a new tool for path planning",
TR 98-11, Computer Science Dept., Iowa State University, 1998.

One iteration:

1. ``sample``           q_rand, uniform or goal-biased (manual eq. (2); σ = 0 is OMPL's goal_bias)
2. ``nearest``          q_nearest = argmin_v d(v, q_rand)
3. ``steer``            q_new = q_nearest moved toward q_rand by at most η (``expand_dist``);
                        a zero-length step (q_rand already a vertex) ends the iteration
4. ``add``              if the edge q_nearest → q_new is free, q_new joins the tree
5. ``try_connect_goal`` a free straight edge q_new → goal within ``goal_connect_dist`` ends the search

With a goal region (``problem.goal_region``: several goal states, e.g. IK branches, or a
tolerance ball) step 5 connects to the nearest member it can reach and the search ends at the
first member reached; the result names it (``goal_index``, ``goal_name``).

Defaults, when a setting is not given (derived from the space, never from a scene): η = 0.2 ×
the space's maximum extent (OMPL's ``getMaximumExtent() * 0.2``; 2.175 rad for the arm), goal
bias ε = 0.05 with the goal itself (OMPL's ``goal_bias``), goal connection within η.

Distances and steering come from the primitives, so on a torus (a 2-link arm) or on R² × S¹ the tree
grows the short way round the angles. RRT is not asymptotically optimal (Karaman & Frazzoli 2011):
it returns the first path it finds.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .planner import Planner, default_range
from .sampling import GoalBiasedSampler, UniformSampler
from .tree import Tree

__all__ = ["RRTSettings", "RRT"]


@dataclass(frozen=True)
class RRTSettings:
    """RRT options; a setting left at None is derived from the space in :meth:`RRT.setup`."""

    #: η, the longest edge a steer produces (OMPL ``range``); None → 0.2 × the space's maximum
    #: extent (OMPL's ``getMaximumExtent() * 0.2``, :func:`~.planner.default_range`)
    expand_dist: Optional[float] = None
    #: goal-biased sampling, manual eq. (2)
    use_goal_biased_sampling: bool = True
    #: ε of eq. (2) (OMPL's default goal_bias is 0.05)
    goal_sample_rate: float = 0.05
    #: σ of eq. (2); 0 samples the goal itself
    goal_noise_sigma: float = 0.0
    #: how far from the goal a vertex may connect to it straight (None → expand_dist)
    goal_connect_dist: Optional[float] = None
    #: try the straight start → goal edge first
    connect_start_to_goal: bool = True

    def __post_init__(self):
        if self.expand_dist is not None and not (self.expand_dist > 0 and math.isfinite(self.expand_dist)):
            raise ValueError(f"expand_dist must be > 0, got {self.expand_dist}")
        if self.goal_connect_dist is not None and not self.goal_connect_dist > 0:
            raise ValueError("goal_connect_dist must be > 0")

    def replace(self, **changes) -> "RRTSettings":
        return dataclasses.replace(self, **changes)


class RRT(Planner):
    """LaValle's RRT; ``solve(termination)`` returns at the first path or when told to stop."""

    name = "RRT"
    settings_type = RRTSettings

    def setup(self) -> None:
        s = self.settings
        #: η in use: the setting, or 0.2 × maximum extent when none was given
        self.expand_dist = default_range(self.primitives.space) if s.expand_dist is None else float(s.expand_dist)
        self.goal_connect_dist = self.expand_dist if s.goal_connect_dist is None else s.goal_connect_dist

    def clear(self) -> None:
        self.tree = Tree(self.primitives.space, self.problem.start)
        self.goal_vertex = -1
        self.goal_edge = 0.0
        self.goal_member = -1  # index into self.goals of the member reached
        super().clear()

    def _use_goal_members(self, members) -> None:
        super()._use_goal_members(members)
        s = self.settings
        self.sampler = (GoalBiasedSampler(self.primitives.space, self.goals, s.goal_sample_rate, s.goal_noise_sigma)
                        if s.use_goal_biased_sampling else UniformSampler(self.primitives.space))

    # -- the named steps -----------------------------------------------------------------------
    def sample(self) -> np.ndarray:
        return self.sampler.sample(self.rng)

    def nearest(self, q_rand) -> int:
        return self.tree.nn.nearest(q_rand)

    def steer(self, i_nearest: int, q_rand) -> np.ndarray:
        return self.primitives.steer(self.tree.state(i_nearest), q_rand, self.expand_dist)

    def motion_valid(self, q_from, q_to) -> bool:
        """Is the local path q_from → q_to free? (Override with :meth:`steer` for other local
        planners, e.g. forward simulation of a car-like robot.)"""
        return self.primitives.is_motion_valid(q_from, q_to)

    def edge_cost(self, q_from, q_to) -> float:
        return self.primitives.distance(q_from, q_to)

    def add(self, i_nearest: int, q_new) -> int:
        """Add q_new under q_nearest if the edge is free; -1 otherwise."""
        q_nearest = self.tree.state(i_nearest)
        if not self.motion_valid(q_nearest, q_new):
            return -1
        cost = self.tree.cost[i_nearest] + self.edge_cost(q_nearest, q_new)
        return self.tree.add(q_new, i_nearest, cost)

    def try_connect_goal(self, i: int, max_distance: Optional[float] = None) -> bool:
        """Step 5: vertex i in a goal ball, or a free edge to the nearest reachable goal member."""
        q = self.tree.state(i)
        distances = self.primitives.distances(self.goals, q)
        order = np.argsort(distances, kind="stable").tolist()
        if distances[order[0]] <= max(self.problem.goal_tolerance, 1e-12):
            self.goal_vertex, self.goal_edge, self.goal_member = i, 0.0, order[0]
            return True
        limit = self.goal_connect_dist if max_distance is None else max_distance
        for k in order:
            if distances[k] > limit:
                break
            if self.motion_valid(q, self.goals[k]):
                self.goal_vertex, self.goal_edge, self.goal_member = i, self.edge_cost(q, self.goals[k]), k
                return True
        return False

    def iterate(self) -> bool:
        """Steps 1–5; True once the goal is reached."""
        q_rand = self.sample()
        i_nearest = self.nearest(q_rand)
        q_new = self.steer(i_nearest, q_rand)
        if self.primitives.distance(self.tree.state(i_nearest), q_new) <= 1e-12:
            return False  # q_rand is already a vertex: no zero-length edge, the iteration counts
        i_new = self.add(i_nearest, q_new)
        return i_new >= 0 and self.try_connect_goal(i_new)

    # -- what the solve template asks ------------------------------------------------------------
    def start_search(self) -> None:
        """The straight start → goal edge first (any length), or the start inside a goal ball."""
        direct = math.inf if self.settings.connect_start_to_goal else None
        self.try_connect_goal(0, direct)

    def update_best(self) -> bool:
        """RRT stops at its first path: the best cost is set once, when the goal is reached."""
        if self.goal_vertex < 0 or math.isfinite(self.best_cost):
            return False
        self.best_cost = float(self.tree.cost[self.goal_vertex] + self.goal_edge)
        return True

    def solution(self):
        path = self.tree.path_to(self.goal_vertex)
        if self.goal_edge > 0.0:
            path = np.vstack([path, self.goals[self.goal_member]])
        return path, self.best_cost, int(self.goal_members[self.goal_member])

    def graph_size(self):
        return len(self.tree), self.tree.num_edges
