"""Shortest paths on a weighted graph (a PRM roadmap): A* and Dijkstra.

A* (Hart, Nilsson, Raphael 1968) pops the open vertex with the least f = g + h from a binary heap;
stale heap entries (a vertex whose g improved after it was pushed) are skipped when popped (lazy
deletion). With an admissible heuristic h (never above the true cost-to-go, e.g. the straight-line
distance to the goal in the space's metric) the first time the goal is popped its g is optimal.
Dijkstra is A* with h = 0.

The graph is an adjacency list: ``adjacency[v]`` is a list of (neighbour, edge cost) pairs.
"""
from __future__ import annotations

import heapq
import math
from typing import Callable, Collection, Iterable, List, Optional, Sequence, Tuple, Union

__all__ = ["astar_graph", "dijkstra_graph"]

Adjacency = Sequence[Sequence[Tuple[int, float]]]


def astar_graph(adjacency: Adjacency, source: int, target: Union[int, Collection[int]],
                heuristic: Optional[Callable[[int], float]] = None) -> Tuple[Optional[List[int]], float, int]:
    """Least-cost vertex sequence source … target.

    ``target`` may be a collection of vertices (a goal region): the search ends at the cheapest
    of them, provided the heuristic is admissible for the set (e.g. the distance to the nearest).
    Returns (path or None, cost (inf if unreachable), number of vertices expanded).
    """
    h = heuristic or (lambda v: 0.0)
    # one vertex (int or NumPy integer), or a collection of them
    targets = {int(t) for t in target} if isinstance(target, Iterable) else {int(target)}
    g = {source: 0.0}
    parent = {source: -1}
    closed = set()
    heap = [(h(source), 0.0, source)]
    expanded = 0
    while heap:
        _, g_v, v = heapq.heappop(heap)
        if v in closed or g_v > g.get(v, math.inf):
            continue  # stale entry
        closed.add(v)
        expanded += 1
        if v in targets:
            path = [v]
            while parent[path[-1]] != -1:
                path.append(parent[path[-1]])
            return path[::-1], g_v, expanded
        for w, cost in adjacency[v]:
            if w in closed:
                continue
            g_w = g_v + cost
            if g_w < g.get(w, math.inf):
                g[w] = g_w
                parent[w] = v
                heapq.heappush(heap, (g_w + h(w), g_w, w))
    return None, math.inf, expanded


def dijkstra_graph(adjacency: Adjacency, source: int, target: int) -> Tuple[Optional[List[int]], float, int]:
    """Dijkstra's algorithm (A* with a zero heuristic)."""
    return astar_graph(adjacency, source, target, None)
