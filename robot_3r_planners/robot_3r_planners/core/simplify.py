"""Path simplification after planning, as OMPL's ``PathSimplifier`` (and MoveIt after every plan).

A sampling planner's first path zig-zags. Three operations shorten it, named as OMPL's
(``reduceVertices``, ``shortcutPath``, ``collapseCloseVertices``), in snake_case:

* :meth:`PathSimplifier.reduce_vertices`  pick two vertices i < j at most ``range_ratio`` · K apart
  at random; when the straight edge q_i → q_j is free, the vertices between are dropped.
* :meth:`PathSimplifier.collapse_close_vertices`  the same test for the *closest* non-adjacent
  pair first (deterministic): loops and back-and-forth wiggles go first.
* :meth:`PathSimplifier.shortcut_path`  pick two random points along the path (uniform in arc
  length, so they may lie inside edges) and join them straight when that is free and shorter.

Every change is checked with the planner's own motion check, ``primitives.motions_valid`` (for
the 3R arm the refined edges of ``arm_edges.RefinedMotionValidator``), on every new edge, so a
simplified path is exactly as valid as a planned one. When ``shortcut_path`` splits an edge, the
two part-edges are re-checked too: a part of a checked edge has other checked states than the
whole edge. A change is kept only if the path gets no longer: removing vertices cannot lengthen
a path (triangle inequality of the metric), and a shortcut is kept only when it is shorter.

:func:`simplify_result` simplifies a :class:`~.result.PlanResult` in one call and returns the new
result with a :class:`SimplifyReport` (cost before / after). Random choices draw from the
``numpy.random.Generator`` built from ``rng``: the same seed gives the same path. A
``termination`` condition (OMPL's ptc, e.g. ``time_limit(0.5)``) bounds the time spent.

Example::

    result = RRTConnect(problem, primitives, rng=1).solve(time_limit(1.0))
    result, report = simplify_result(result, primitives, rng=1)
    print(report.summary())  # "simplified: cost <before> -> <after> (<x> % shorter), waypoints ..."
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from .problem import Primitives
from .result import PlanResult, path_cost
from .termination import SearchProgress, as_termination

__all__ = ["SimplifyReport", "PathSimplifier", "simplify_path", "simplify_result"]

#: relative margin below which a shortcut does not count as shorter (floating-point noise)
_SHORTER = 1e-12


@dataclass(frozen=True)
class SimplifyReport:
    """What one simplification did (cost = path length in the space's metric)."""

    cost_before: float
    cost_after: float
    waypoints_before: int
    waypoints_after: int
    #: local paths handed to the motion check while simplifying
    motion_checks: int
    time: float

    @property
    def cost_ratio(self) -> float:
        """cost_after / cost_before (1 for a path of length 0)."""
        return self.cost_after / self.cost_before if self.cost_before > 0 else 1.0

    def summary(self) -> str:
        return (f"simplified: cost {self.cost_before:.3f} -> {self.cost_after:.3f} "
                f"({100 * (1 - self.cost_ratio):.1f} % shorter), waypoints {self.waypoints_before} -> "
                f"{self.waypoints_after}, {self.motion_checks} motion checks, {self.time:.3f} s")


class PathSimplifier:
    """OMPL's PathSimplifier over the core's primitives; paths are (K, d) arrays, start … goal.

    The operations return a new array and never change the one they are given.
    """

    #: steps of one shortcut_path pass in simplify() (ending after a quarter of them in a row unchanged)
    shortcut_steps = 100

    def __init__(self, primitives: Primitives, rng=None):
        self.primitives = primitives
        self.rng = np.random.default_rng(rng)
        self._stop = lambda: False  # simplify(termination=...) sets it; checked before every step

    # -- helpers ---------------------------------------------------------------------------------
    def cost(self, path: np.ndarray) -> float:
        return path_cost(path, self.primitives.distance)

    def _edge_lengths(self, path: np.ndarray) -> np.ndarray:
        space = self.primitives.space
        return np.array([space.distance(a, b) for a, b in zip(path[:-1], path[1:])])

    def _free(self, a, b) -> bool:
        return bool(self.primitives.motions_valid(np.asarray(a, float)[None, :], np.asarray(b, float)[None, :])[0])

    @staticmethod
    def _steps(path: np.ndarray, max_steps: int, max_empty_steps: int) -> Tuple[int, int]:
        """OMPL's convention: 0 means "as many as the path has states"."""
        n = len(path)
        return (max_steps or n), (max_empty_steps or n)

    # -- the operations --------------------------------------------------------------------------
    def reduce_vertices(self, path, max_steps: int = 0, max_empty_steps: int = 0,
                        range_ratio: float = 0.33) -> np.ndarray:
        """OMPL ``reduceVertices``: join random vertex pairs straight, dropping the vertices between.

        Each step draws p1 uniform over the K vertices and p2 uniform within
        1 + round(K · range_ratio) of p1; pairs fewer than two apart are an empty step. The loop
        ends after ``max_steps`` steps or ``max_empty_steps`` steps in a row without a change.
        """
        path = np.array(path, float, copy=True)
        if not 0 < range_ratio <= 1:
            raise ValueError(f"range_ratio must lie in (0, 1], got {range_ratio}")
        steps, empty_limit = self._steps(path, max_steps, max_empty_steps)
        empty = 0
        for _ in range(steps):
            if len(path) < 3 or empty >= empty_limit or self._stop():
                break
            empty += 1
            last = len(path) - 1
            reach = 1 + int(math.floor(0.5 + len(path) * range_ratio))
            p1 = int(self.rng.integers(0, last + 1))
            p2 = int(self.rng.integers(max(p1 - reach, 0), min(last, p1 + reach) + 1))
            i, j = min(p1, p2), max(p1, p2)
            if j - i < 2:
                continue
            if self._free(path[i], path[j]):
                path = np.vstack([path[: i + 1], path[j:]])
                empty = 0
        return path

    def collapse_close_vertices(self, path, max_steps: int = 0, max_empty_steps: int = 0) -> np.ndarray:
        """OMPL ``collapseCloseVertices``: try the closest non-adjacent vertex pair first.

        Deterministic: pairs (i, j ≥ i + 2) are tried in order of d(q_i, q_j); a free straight
        edge drops the vertices between, a blocked one is not tried again.
        """
        path = np.array(path, float, copy=True)
        steps, empty_limit = self._steps(path, max_steps, max_empty_steps)
        space = self.primitives.space
        blocked = set()  # pairs of states (as bytes) known to be blocked
        empty = 0
        for _ in range(steps):
            if len(path) < 3 or empty >= empty_limit or self._stop():
                break
            empty += 1
            best, pair = math.inf, None
            for i in range(len(path) - 2):
                d = space.distances(path[i + 2:], path[i])
                for offset in np.argsort(d, kind="stable"):
                    j = i + 2 + int(offset)
                    if d[offset] >= best:
                        break
                    if (path[i].tobytes(), path[j].tobytes()) not in blocked:
                        best, pair = float(d[offset]), (i, j)
                        break
            if pair is None:
                break
            i, j = pair
            if self._free(path[i], path[j]):
                path = np.vstack([path[: i + 1], path[j:]])
                empty = 0
            else:
                blocked.add((path[i].tobytes(), path[j].tobytes()))
        return path

    def shortcut_path(self, path, max_steps: int = 0, max_empty_steps: int = 0, range_ratio: float = 0.33,
                      snap_to_vertex: float = 0.005) -> np.ndarray:
        """OMPL ``shortcutPath``: join two random points along the path when that is free and shorter.

        Each step draws arc-length positions s1 uniform over [0, L] and s2 within range_ratio · L
        of s1 (L the path length). A point within ``snap_to_vertex`` · L of a vertex is moved onto
        it. The new straight edge and the part-edges left of split edges are all checked (one
        batched call); the change is kept if every one is free and the path gets shorter.
        """
        path = np.array(path, float, copy=True)
        if not 0 < range_ratio <= 1:
            raise ValueError(f"range_ratio must lie in (0, 1], got {range_ratio}")
        steps, empty_limit = self._steps(path, max_steps, max_empty_steps)
        empty = 0
        for _ in range(steps):
            if len(path) < 3 or empty >= empty_limit or self._stop():
                break
            empty += 1
            arc = np.concatenate([[0.0], np.cumsum(self._edge_lengths(path))])
            if arc[-1] <= 0.0:
                break
            shortcut = self._shortcut(path, arc, range_ratio, snap_to_vertex)
            if shortcut is None:
                continue
            head_end, chain, tail_start = shortcut
            if self.primitives.motions_valid(chain[:-1], chain[1:]).all():
                path = np.vstack([path[:head_end], chain, path[tail_start + 1:]])
                empty = 0
        return path

    def _shortcut(self, path, arc, range_ratio: float, snap_to_vertex: float):
        """One random shortcut: (head_end, chain, tail_start), or None if it would not be shorter.

        The new path would be path[:head_end] + chain + path[tail_start + 1:]; chain runs from
        vertex head_end through the points drawn inside edges to vertex tail_start.
        """
        total = float(arc[-1])
        s1 = float(self.rng.uniform(0.0, total))
        s2 = float(np.clip(s1 + self.rng.uniform(-range_ratio, range_ratio) * total, 0.0, total))
        s1, s2 = min(s1, s2), max(s1, s2)
        (ea, qa, va) = self._point(path, arc, s1, snap_to_vertex * total)
        (eb, qb, vb) = self._point(path, arc, s2, snap_to_vertex * total)
        head_end = va if va >= 0 else ea  # last original vertex kept before the shortcut
        tail_start = vb if vb >= 0 else eb + 1  # first original vertex kept after it
        if tail_start - head_end < 2:
            return None  # no vertex between the two points: they lie on one straight edge
        inner = [q for q, v in ((qa, va), (qb, vb)) if v < 0]  # points inside edges become vertices
        chain = np.vstack([path[head_end][None, :], *(q[None, :] for q in inner), path[tail_start][None, :]])
        old = arc[tail_start] - arc[head_end]
        new = sum(self.primitives.distance(p, q) for p, q in zip(chain[:-1], chain[1:]))
        if not new < old * (1.0 - _SHORTER):
            return None
        return head_end, chain, tail_start

    def _point(self, path, arc, s: float, snap: float):
        """The state at arc length s: (edge index, state, vertex index if snapped onto one else -1)."""
        e = int(np.clip(np.searchsorted(arc, s, side="right") - 1, 0, len(path) - 2))
        if s - arc[e] <= snap:
            return e, path[e], e
        if arc[e + 1] - s <= snap:
            return e, path[e + 1], e + 1
        t = (s - arc[e]) / (arc[e + 1] - arc[e])
        return e, self.primitives.space.interpolate(path[e], path[e + 1], t), -1

    def simplify(self, path, rounds: int = 5, termination=None) -> np.ndarray:
        """OMPL ``simplify``'s order: reduce, collapse, reduce more, shortcut, repeated while it helps.

        A round that shortens the path by less than 1e-6 of its length ends the loop early;
        ``termination`` (e.g. ``time_limit(0.5)``, OMPL's ptc) is checked before every step.
        """
        if termination is not None:
            termination = as_termination(termination)
            termination.start(SearchProgress(start_time=time.perf_counter()))
            self._stop = termination
        try:
            path = np.array(path, float, copy=True)
            for _ in range(max(1, int(rounds))):
                before = self.cost(path)
                path = self.reduce_vertices(path)
                path = self.collapse_close_vertices(path)
                path = self.reduce_vertices(path)
                # a shortcut adds vertices inside edges, and first paths have few: OMPL's K steps
                # would end at once, so one pass gets at least shortcut_steps steps
                path = self.shortcut_path(path, max(self.shortcut_steps, len(path)),
                                          max(self.shortcut_steps // 4, len(path)))
                if self.cost(path) >= before * (1.0 - 1e-6) or self._stop():
                    break
            return path
        finally:
            self._stop = lambda: False


def simplify_path(path, primitives: Primitives, rng=None, rounds: int = 5,
                  termination=None) -> Tuple[np.ndarray, SimplifyReport]:
    """Simplify one path with :class:`PathSimplifier`; returns (new path, report)."""
    path = np.atleast_2d(np.asarray(path, float))
    simplifier = PathSimplifier(primitives, rng)
    checks0 = primitives.motion_checks
    started = time.perf_counter()
    before = simplifier.cost(path)
    simplified = simplifier.simplify(path, rounds, termination)
    after = simplifier.cost(simplified)
    report = SimplifyReport(cost_before=before, cost_after=after, waypoints_before=len(path),
                            waypoints_after=len(simplified), motion_checks=primitives.motion_checks - checks0,
                            time=time.perf_counter() - started)
    return simplified, report


def simplify_result(result: PlanResult, primitives: Primitives, rng=None, rounds: int = 5,
                    termination=None) -> Tuple[PlanResult, Optional[SimplifyReport]]:
    """A copy of ``result`` with its path simplified (``cost`` updated), and the report.

    An unsolved result is returned unchanged with report ``None``. ``cost_first_solution`` and
    ``progress`` keep the planner's own figures; the planner's counters are not changed either.
    Use the primitives the planner used, so the simplified path passes the same check.
    """
    if not result.solved:
        return result, None
    path, report = simplify_path(result.path, primitives, rng, rounds, termination)
    return dataclasses.replace(result, path=path, cost=report.cost_after,
                               progress=list(result.progress)), report
