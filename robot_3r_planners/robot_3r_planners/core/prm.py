"""PRM and PRM*: probabilistic roadmaps queried with A*.

Papers:
* L. E. Kavraki, P. Švestka, J.-C. Latombe, M. H. Overmars, "Probabilistic roadmaps for path
  planning in high-dimensional configuration spaces", IEEE T-RA 12(4), 1996 (PRM).
* S. Karaman, E. Frazzoli 2011, arXiv:1105.1186 (PRM*: k(n) = ⌈k_PRM · ln n⌉ with
  k_PRM > e (1 + 1/d); OMPL uses k_PRM = e (1 + 1/d), plain PRM uses a fixed k = 10).

Steps (repeated in batches until a path exists or the termination condition says stop):

1. ``sample``   draw a batch of states, keep the valid ones (one batched validity call)
2. ``connect``  link each new vertex to its k nearest vertices (or all within ``radius``), found with
                a scipy ``cKDTree`` in the space's metric (wrapped angles are periodic), when the
                straight edge is free; all candidate edges of a batch are checked together
3. ``query``    A* over the roadmap from the start vertex to the goal vertex, heuristic = distance
                to the goal (admissible: the metric is a lower bound of any path's length)

With a goal region (``problem.goal_region``) every member is a roadmap vertex (1 … K) and so is
every vertex within the goal tolerance of a member; A* searches to the cheapest of them, with the
distance to the nearest member, minus the tolerance, as heuristic. The result names the member.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import List, Optional, Set, Tuple

import numpy as np

from .graph_search import astar_graph
from .nearest import kd_coordinates, kd_tree
from .planner import Planner
from .problem import PlanningProblem, Primitives
from .termination import SearchProgress

__all__ = ["prm_star_k", "PRMSettings", "PRM", "PRMStar"]


def prm_star_k(n: int, d: int) -> int:
    """PRM* neighbour count k(n) = ⌈e (1 + 1/d) ln n⌉ (Karaman & Frazzoli 2011; OMPL PRMstar)."""
    return int(math.ceil(math.e * (1.0 + 1.0 / d) * math.log(max(n, 2))))


@dataclass(frozen=True)
class PRMSettings:
    #: "k_nearest" (fixed k), "radius" (all within ``radius``) or "star" (k from :func:`prm_star_k`)
    connection: str = "k_nearest"
    k: int = 10
    radius: float = 1.0
    #: states drawn per growth step
    batch_size: int = 200
    #: stop at the first roadmap path (else grow until the termination condition)
    stop_at_first_solution: bool = True

    def __post_init__(self):
        if self.connection not in ("k_nearest", "radius", "star"):
            raise ValueError(f"connection must be 'k_nearest', 'radius' or 'star', got {self.connection!r}")
        if self.k < 1 or self.batch_size < 1 or not self.radius > 0:
            raise ValueError("k and batch_size must be >= 1 and radius > 0")

    def replace(self, **changes) -> "PRMSettings":
        return dataclasses.replace(self, **changes)


class PRM(Planner):
    """Multi-batch PRM over the primitives; vertex 0 is the start, vertices 1 … K the goal members."""

    name = "PRM"
    settings_type = PRMSettings

    def clear(self) -> None:
        self.states = np.empty((0, self.primitives.dimension))
        self.adjacency: List[List[Tuple[int, float]]] = []
        self._tried: Set[Tuple[int, int]] = set()  # vertex pairs whose edge was already checked
        self.num_edges = 0
        self.samples_drawn = 0
        self.best_vertices: Optional[List[int]] = None  # the best roadmap path found
        self._query = (None, math.inf)  # the last query's (vertices, cost)
        super().clear()

    # -- the named steps -----------------------------------------------------------------------
    def sample(self, n: int) -> np.ndarray:
        """Step 1: n uniform states, the invalid ones dropped."""
        candidates = self.primitives.space.sample_many(self.rng, n)
        self.samples_drawn += n
        return candidates[self.primitives.valid(candidates)]

    def _neighbour_count(self) -> int:
        if self.settings.connection == "star":
            return prm_star_k(len(self.states), self.primitives.dimension)
        return self.settings.k

    def connect(self, first_new: int) -> int:
        """Step 2: try edges from the vertices first_new… to their neighbours; returns edges added."""
        space = self.primitives.space
        tree = kd_tree(space, self.states)
        queries, _ = kd_coordinates(space, self.states[first_new:])
        pairs = []
        if self.settings.connection == "radius":
            neighbour_lists = tree.query_ball_point(queries, self.settings.radius)
        else:
            k = min(self._neighbour_count() + 1, len(self.states))  # +1: a vertex finds itself
            _, idx = tree.query(queries, k=k)
            neighbour_lists = np.atleast_2d(idx).reshape(len(queries), -1).tolist()
        for offset, neighbours in enumerate(neighbour_lists):
            v = first_new + offset
            for w in neighbours:
                w = int(w)
                if w == v or w >= len(self.states):
                    continue
                key = (v, w) if v < w else (w, v)
                if key not in self._tried:
                    self._tried.add(key)
                    pairs.append(key)
        if not pairs:
            return 0
        pair_array = np.asarray(pairs, int)
        added = 0
        for chunk in np.array_split(pair_array, max(1, len(pair_array) // 512)):  # bounded batch size
            a, b = self.states[chunk[:, 0]], self.states[chunk[:, 1]]
            free = self.primitives.motions_valid(a, b)
            for (v, w), ok in zip(chunk.tolist(), free.tolist()):
                if ok:
                    cost = self.primitives.distance(self.states[v], self.states[w])
                    self.adjacency[v].append((w, cost))
                    self.adjacency[w].append((v, cost))
                    added += 1
        self.num_edges += added
        return added

    def add_vertices(self, states: np.ndarray) -> None:
        first_new = len(self.states)
        self.states = np.vstack([self.states, states])
        self.adjacency.extend([] for _ in range(len(states)))
        self.connect(first_new)

    def goal_vertices(self, cost_to_go: Optional[np.ndarray] = None) -> List[int]:
        """The member vertices 1 … K and, with a goal tolerance, every vertex inside a member's ball."""
        members = list(range(1, 1 + len(self.goals)))
        if self.problem.goal_tolerance <= 0.0:
            return members
        h = self._cost_to_go() if cost_to_go is None else cost_to_go
        return sorted(set(members) | {int(v) for v in np.flatnonzero(h <= 0.0)})

    def _cost_to_go(self) -> np.ndarray:
        """Admissible heuristic of every vertex: max(0, distance to the nearest member − tolerance)."""
        space = self.primitives.space
        nearest = np.min(np.stack([space.distances(self.states, g) for g in self.goals]), axis=0)
        return np.maximum(nearest - self.problem.goal_tolerance, 0.0)

    def query(self):
        """Step 3: A* from vertex 0 (start) to the goal vertices; (vertex list or None, cost)."""
        h = self._cost_to_go()
        path, cost, _ = astar_graph(self.adjacency, 0, self.goal_vertices(h), lambda v: float(h[v]))
        return path, cost

    def reached_member(self, vertex: int) -> int:
        """Index in ``problem.goal_region`` of the member a path ending at ``vertex`` reaches."""
        if 1 <= vertex <= len(self.goals):
            k = vertex - 1
        else:
            k = int(np.argmin(self.primitives.space.distances(self.goals, self.states[vertex])))
        return int(self.goal_members[k])

    def iterate(self) -> None:
        """One growth batch: steps 1–3."""
        self.add_vertices(self.sample(self.settings.batch_size))
        self._query = self.query()

    # -- what the solve template asks ------------------------------------------------------------
    def start_search(self) -> None:
        """The roadmap starts as the start and the valid goal members, connected where free."""
        self.add_vertices(np.vstack([self.problem.start, self.goals]))
        self._query = self.query()

    def update_best(self) -> bool:
        vertices, cost = self._query
        if vertices is None or not cost < self.best_cost - 1e-12:
            return False
        self.best_vertices, self.best_cost = vertices, float(cost)
        return True

    def stop_reason(self, progress: SearchProgress) -> Optional[str]:
        return "" if progress.solved and self.settings.stop_at_first_solution else None

    def solution(self):
        path = self.states[self.best_vertices].copy()
        cost = float(sum(self.primitives.distance(a, b) for a, b in zip(path[:-1], path[1:])))
        return path, cost, self.reached_member(self.best_vertices[-1])

    def graph_size(self):
        return len(self.states), self.num_edges


class PRMStar(PRM):
    """PRM* = PRM with k(n) = ⌈e (1 + 1/d) ln n⌉ neighbours (a preset)."""

    name = "PRMstar"

    def __init__(self, problem: PlanningProblem, primitives: Primitives,
                 settings: Optional[PRMSettings] = None, rng=None, **overrides):
        preset = (settings or PRMSettings()).replace(connection="star")
        super().__init__(problem, primitives, preset, rng, **overrides)
