"""A* search on an occupancy grid of the configuration space (the lab manual's §2.2), plus BFS.

A C-grid discretises each joint into M cells; ``occupied[i, j, ...]`` is True for cells whose
configuration collides.  A* (Hart, Nilsson & Raphael, "A Formal Basis for the Heuristic
Determination of Minimum Cost Paths", IEEE Trans. SSC 4(2), 1968) finds a minimum-cost route of
free cells between two free cells:

1. Put the start on the *open* list (a binary heap) with g = 0 and priority f = g + h.
2. Pop the open entry with the smallest f.  An entry whose cell is already *closed*, or whose g is
   larger than the best g known for its cell, is stale and skipped (lazy deletion: improved cells
   are pushed again instead of being re-keyed in the heap).
3. If it is the goal, follow the parent links back to the start: that route is optimal.
4. Otherwise close the cell and relax every free neighbour: g' = g + step cost; if g' improves the
   neighbour's best g, record the parent and push the neighbour with f = g' + h.
5. When the open list runs empty, the goal is unreachable.

With a *consistent* heuristic (h(a) <= cost(a, b) + h(b)), a cell's g is final when it is popped,
so the closed set never needs re-opening.  The heuristics here are consistent:

* axis moves only (4-connected in 2-D, 2n-connected in n-D), unit cost: Manhattan distance
  h = Σ_k |Δ_k|;
* diagonal moves too (8-connected in 2-D), a move along k axes at once costing √k: with the
  per-axis gaps sorted as d_1 >= d_2 >= ... >= d_n (and d_{n+1} = 0),
  h = Σ_k (d_k − d_{k+1}) √k (the octile distance in 2-D: (√2 − 1) min + max);
* on a torus (joints that wrap around), each gap is min(|Δ_k|, M_k − |Δ_k|).

The input grid is only read: open, closed and parent bookkeeping lives in arrays of our own, so
the caller's grid (which may be read-only) is never used as a scratch pad.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections import deque
from dataclasses import dataclass, field
from typing import Optional, Sequence

import numpy as np

from .result import Status

__all__ = ["GridSearchResult", "astar", "bfs", "grid_heuristic", "free_components", "neighbour_offsets"]

@dataclass
class GridSearchResult:
    """Outcome of a grid search.

    ``path`` lists the cells from start to goal (None when there is none); ``cost`` is the sum of the
    step costs along it (``inf`` without a path).  ``closed`` and ``opened`` are boolean masks of the
    cells that were expanded and that were ever put on the open list (for plots and teaching).
    """

    status: Status
    path: Optional[list] = None
    cost: float = math.inf
    expanded: int = 0
    closed: Optional[np.ndarray] = field(default=None, repr=False)
    opened: Optional[np.ndarray] = field(default=None, repr=False)
    message: str = ""

    @property
    def found(self) -> bool:
        return self.path is not None


def neighbour_offsets(ndim: int, diagonal: bool = False) -> list:
    """Move offsets and their costs: axis moves (cost 1) and, with ``diagonal``, k-axis moves (cost √k)."""
    moves = []
    for offset in itertools.product((-1, 0, 1), repeat=ndim):
        axes = sum(1 for step in offset if step)
        if axes == 0 or (axes > 1 and not diagonal):
            continue
        moves.append((offset, math.sqrt(axes)))
    return moves


def grid_heuristic(cell: Sequence[int], goal: Sequence[int], shape: Sequence[int], diagonal: bool = False,
                   wrap: bool = False) -> float:
    """Consistent lower bound on the cost from ``cell`` to ``goal`` (see the module docstring)."""
    gaps = []
    for a, b, size in zip(cell, goal, shape):
        gap = abs(a - b)
        if wrap:
            gap = min(gap, size - gap)
        gaps.append(gap)
    if not diagonal:
        return float(sum(gaps))
    gaps.sort(reverse=True)
    gaps.append(0)
    return float(sum((gaps[k] - gaps[k + 1]) * math.sqrt(k + 1) for k in range(len(gaps) - 1)))


def _prepare(occupied, start, goal) -> tuple:
    grid = np.asarray(occupied, dtype=bool)
    if grid.ndim < 1 or grid.size == 0:
        raise ValueError(f"the occupancy grid must be a non-empty array, got shape {grid.shape}")
    cells = []
    for name, cell in (("start", start), ("goal", goal)):
        cell = tuple(int(index) for index in cell)
        if len(cell) != grid.ndim:
            raise ValueError(f"{name} cell {cell} has {len(cell)} indices, the grid has {grid.ndim} axes")
        if any(not 0 <= index < size for index, size in zip(cell, grid.shape)):
            raise ValueError(f"{name} cell {cell} lies outside the grid of shape {grid.shape}")
        cells.append(cell)
    return grid, cells[0], cells[1]


def _endpoint_failure(grid, start, goal) -> Optional[GridSearchResult]:
    if grid[start]:
        return GridSearchResult(Status.INVALID_START, message=f"Start cell {start} is in collision!")
    if grid[goal]:
        return GridSearchResult(Status.INVALID_GOAL, message=f"Goal cell {goal} is in collision!")
    return None


def _neighbours(cell, moves, shape, wrap):
    for offset, step_cost in moves:
        neighbour = []
        for index, step, size in zip(cell, offset, shape):
            value = index + step
            if wrap:
                value %= size
            elif not 0 <= value < size:
                break
            neighbour.append(value)
        else:
            yield tuple(neighbour), step_cost


def _trace(parent, goal) -> list:
    path = [goal]
    while parent[path[-1]] is not None:
        path.append(parent[path[-1]])
    path.reverse()
    return path


def astar(occupied, start, goal, diagonal: bool = False, wrap: bool = False) -> GridSearchResult:
    """Minimum-cost route of free cells from ``start`` to ``goal`` on the grid ``occupied`` (True = blocked).

    ``diagonal`` allows moves along several axes at once (8-connected in 2-D); ``wrap`` joins opposite
    grid edges (a torus, for joints that turn all the way round).  Default: axis moves of unit cost
    and the Manhattan heuristic, as in the manual.  Ties in f are broken towards the smaller h (the
    cell nearer the goal), then first come first served.
    """
    grid, start, goal = _prepare(occupied, start, goal)
    failure = _endpoint_failure(grid, start, goal)
    if failure is not None:
        return failure
    shape = grid.shape
    moves = neighbour_offsets(grid.ndim, diagonal)
    best_g = np.full(shape, np.inf)
    closed = np.zeros(shape, dtype=bool)
    opened = np.zeros(shape, dtype=bool)
    parent = {start: None}
    order = itertools.count()  # final tie-break keeps the heap from comparing cells

    def heuristic(cell):
        return grid_heuristic(cell, goal, shape, diagonal, wrap)

    best_g[start] = 0.0
    opened[start] = True
    start_h = heuristic(start)
    open_heap = [(start_h, start_h, next(order), 0.0, start)]
    expanded = 0
    while open_heap:
        _f, _h, _tie, g, cell = heapq.heappop(open_heap)
        if closed[cell] or g > best_g[cell]:
            continue  # stale entry: the cell was reached more cheaply later
        if cell == goal:
            return GridSearchResult(Status.EXACT_SOLUTION, _trace(parent, goal), g, expanded, closed, opened)
        closed[cell] = True
        expanded += 1
        for neighbour, step_cost in _neighbours(cell, moves, shape, wrap):
            if grid[neighbour] or closed[neighbour]:
                continue
            tentative = g + step_cost
            if tentative < best_g[neighbour]:
                best_g[neighbour] = tentative
                parent[neighbour] = cell
                opened[neighbour] = True
                h = heuristic(neighbour)
                heapq.heappush(open_heap, (tentative + h, h, next(order), tentative, neighbour))
    return GridSearchResult(Status.INFEASIBLE, None, math.inf, expanded, closed, opened,
                            message="No path found!")


def bfs(occupied, start, goal, wrap: bool = False) -> GridSearchResult:
    """Breadth-first search with axis moves of unit cost: the reference optimum A* must match."""
    grid, start, goal = _prepare(occupied, start, goal)
    failure = _endpoint_failure(grid, start, goal)
    if failure is not None:
        return failure
    moves = neighbour_offsets(grid.ndim, diagonal=False)
    parent = {start: None}
    queue = deque([start])
    while queue:
        cell = queue.popleft()
        if cell == goal:
            path = _trace(parent, goal)
            return GridSearchResult(Status.EXACT_SOLUTION, path, float(len(path) - 1), len(parent))
        for neighbour, _cost in _neighbours(cell, moves, grid.shape, wrap):
            if not grid[neighbour] and neighbour not in parent:
                parent[neighbour] = cell
                queue.append(neighbour)
    return GridSearchResult(Status.INFEASIBLE, None, math.inf, len(parent), message="No path found!")


def free_components(occupied, diagonal: bool = False, wrap: bool = False) -> tuple[np.ndarray, int]:
    """Label the connected regions of free cells: (labels, count), labels 1..count, 0 on blocked cells.

    Two free cells share a label exactly when a route of free cells joins them under the same moves
    A* uses, so different labels for start and goal prove that no route exists.
    """
    grid = np.asarray(occupied, dtype=bool)
    labels = np.zeros(grid.shape, dtype=int)
    moves = neighbour_offsets(grid.ndim, diagonal)
    count = 0
    for seed in zip(*np.nonzero(~grid)):
        seed = tuple(int(index) for index in seed)
        if labels[seed]:
            continue
        count += 1
        labels[seed] = count
        queue = deque([seed])
        while queue:
            cell = queue.popleft()
            for neighbour, _cost in _neighbours(cell, moves, grid.shape, wrap):
                if not grid[neighbour] and not labels[neighbour]:
                    labels[neighbour] = count
                    queue.append(neighbour)
    return labels, count
