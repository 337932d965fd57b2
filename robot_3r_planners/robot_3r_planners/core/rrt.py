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

Distances and steering come from the primitives, so on a torus (a 2-link arm) or on R² × S¹ the tree
grows the short way round the angles. RRT is not asymptotically optimal (Karaman & Frazzoli 2011):
it returns the first path it finds.
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .problem import PlanningProblem, Primitives, invalid_goal_message
from .result import PlanResult, Status
from .sampling import GoalBiasedSampler, UniformSampler
from .termination import SearchProgress, Termination, as_termination
from .tree import Tree

__all__ = ["RRTSettings", "RRT"]


@dataclass(frozen=True)
class RRTSettings:
    #: η, the longest edge a steer produces (OMPL ``range``)
    expand_dist: float = 0.3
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
        if not (self.expand_dist > 0 and math.isfinite(self.expand_dist)):
            raise ValueError(f"expand_dist must be > 0, got {self.expand_dist}")
        if self.goal_connect_dist is not None and not self.goal_connect_dist > 0:
            raise ValueError("goal_connect_dist must be > 0")

    def replace(self, **changes) -> "RRTSettings":
        return dataclasses.replace(self, **changes)


class RRT:
    """LaValle's RRT; ``solve(termination)`` returns at the first path or when told to stop."""

    name = "RRT"

    def __init__(self, problem: PlanningProblem, primitives: Primitives,
                 settings: Optional[RRTSettings] = None, rng=None, **overrides):
        if problem.dimension != primitives.dimension:
            raise ValueError("problem and primitives have different dimensions")
        self.problem = problem
        self.primitives = primitives
        self.settings = (settings or RRTSettings()).replace(**overrides)
        self.rng = np.random.default_rng(rng)
        self.goal_connect_dist = (self.settings.expand_dist if self.settings.goal_connect_dist is None
                                  else self.settings.goal_connect_dist)
        self.tree = Tree(primitives.space, problem.start)
        self.goal_vertex = -1
        self.goal_edge = 0.0
        self.goal_member = -1  # index into self.goals of the member reached
        self._use_goal_members(np.arange(len(problem.goal_region)))

    def _use_goal_members(self, members) -> None:
        """Plan towards these members of the goal region (the valid ones, once checked)."""
        s = self.settings
        self.goal_members = np.asarray(members, int)  # indices into problem.goal_region
        self.goals = self.problem.goal_region.states[self.goal_members]
        self.sampler = (GoalBiasedSampler(self.primitives.space, self.goals, s.goal_sample_rate, s.goal_noise_sigma)
                        if s.use_goal_biased_sampling else UniformSampler(self.primitives.space))

    # -- the named steps -----------------------------------------------------------------------
    def sample(self) -> np.ndarray:
        return self.sampler.sample(self.rng)

    def nearest(self, q_rand) -> int:
        return self.tree.nn.nearest(q_rand)

    def steer(self, i_nearest: int, q_rand) -> np.ndarray:
        return self.primitives.steer(self.tree.state(i_nearest), q_rand, self.settings.expand_dist)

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
        q_rand = self.sample()
        i_nearest = self.nearest(q_rand)
        q_new = self.steer(i_nearest, q_rand)
        if self.primitives.distance(self.tree.state(i_nearest), q_new) <= 1e-12:
            return False  # q_rand is already a vertex: no zero-length edge, the iteration counts
        i_new = self.add(i_nearest, q_new)
        return i_new >= 0 and self.try_connect_goal(i_new)

    # -- driver --------------------------------------------------------------------------------
    def solve(self, termination: Termination) -> PlanResult:
        termination = as_termination(termination)
        start_time = time.perf_counter()
        progress = SearchProgress(start_time=start_time)
        termination.start(progress)
        checks0 = (self.primitives.state_checks, self.primitives.motion_checks)
        result = PlanResult(status=Status.TIMEOUT, planner=self.name)
        status = None
        if not self.primitives.is_valid(self.problem.start):
            status, message = Status.INVALID_START, "start configuration is invalid (in collision or out of bounds)"
        elif not (members_valid := self.primitives.valid(self.goals)).any():
            status, message = Status.INVALID_GOAL, invalid_goal_message(self.problem.goal_region)
        else:
            if not members_valid.all() and self.goal_vertex < 0:  # plan to the valid members only
                self._use_goal_members(self.goal_members[members_valid])
            direct = math.inf if self.settings.connect_start_to_goal else None
            solved = self.goal_vertex >= 0 or self.try_connect_goal(0, direct)
            while not solved:
                if termination():
                    break
                progress.iterations += 1
                solved = self.iterate()
            if solved:
                status, message = Status.EXACT_SOLUTION, "solved"
                path = self.tree.path_to(self.goal_vertex)
                if self.goal_edge > 0.0:
                    path = np.vstack([path, self.goals[self.goal_member]])
                result.path = path
                result.goal_index = int(self.goal_members[self.goal_member])
                result.goal_name = self.problem.goal_region.names[result.goal_index]
                result.cost = float(self.tree.cost[self.goal_vertex] + self.goal_edge)
                result.time_first_solution = time.perf_counter() - start_time
                result.iterations_first_solution = progress.iterations
                result.cost_first_solution = result.cost
                result.progress.append((result.time_first_solution, progress.iterations, result.cost))
            else:
                status, message = Status.TIMEOUT, "no solution before the termination condition (timeout)"
        result.status = status
        result.message = message
        result.time = time.perf_counter() - start_time
        result.iterations = progress.iterations
        result.graph_states = len(self.tree)
        result.graph_motions = self.tree.num_edges
        result.state_checks = self.primitives.state_checks - checks0[0]
        result.motion_checks = self.primitives.motion_checks - checks0[1]
        return result
