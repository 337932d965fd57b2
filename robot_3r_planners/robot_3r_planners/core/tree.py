"""A search tree with explicit parent and children links (shared by RRT and RRT*).

Vertices are integers. Each keeps its state (in a :class:`LinearNeighbors` for nearest queries),
its parent, its children and its cost-to-come. Keeping the children explicitly makes a rewire
O(size of the moved subtree): the new cost is pushed down that subtree only, iteratively (no
recursion limit, no scan over every vertex).
"""
from __future__ import annotations

from typing import List

import numpy as np

from .nearest import LinearNeighbors
from .problem import Space

__all__ = ["Tree"]

NO_PARENT = -1


class Tree:
    def __init__(self, space: Space, root, capacity: int = 256):
        self.space = space
        self.nn = LinearNeighbors(space, capacity)
        self.parent: List[int] = []
        self.children: List[List[int]] = []
        self._cost = np.empty(max(1, int(capacity)))
        self.removed = 0
        self.add(root, NO_PARENT, 0.0)

    # -- size and access -------------------------------------------------------------------------
    def __len__(self) -> int:
        """Number of live vertices."""
        return self.nn.size - self.removed

    @property
    def slots(self) -> int:
        return self.nn.size

    @property
    def cost(self) -> np.ndarray:
        """Cost-to-come of every vertex slot (view)."""
        return self._cost[: self.nn.size]

    @property
    def states(self) -> np.ndarray:
        return self.nn.states

    def state(self, i: int) -> np.ndarray:
        return self.nn.states[i]

    @property
    def num_edges(self) -> int:
        return max(0, len(self) - 1)

    # -- modification ----------------------------------------------------------------------------
    def add(self, q, parent: int, cost: float) -> int:
        index = self.nn.add(q)
        if index == len(self._cost):
            grown = np.empty(2 * len(self._cost))
            grown[:index] = self._cost[:index]
            self._cost = grown
        self._cost[index] = cost
        self.parent.append(parent)
        self.children.append([])
        if parent != NO_PARENT:
            self.children[parent].append(index)
        return index

    def subtree(self, i: int) -> List[int]:
        """``i`` and all its descendants (iterative depth-first order)."""
        out, stack = [], [i]
        while stack:
            v = stack.pop()
            out.append(v)
            stack.extend(self.children[v])
        return out

    def set_parent(self, child: int, new_parent: int, new_cost: float) -> None:
        """Rewire ``child`` under ``new_parent`` and shift the cost of its whole subtree."""
        old_parent = self.parent[child]
        if old_parent != NO_PARENT:
            self.children[old_parent].remove(child)
        self.parent[child] = new_parent
        self.children[new_parent].append(child)
        delta = new_cost - self._cost[child]
        subtree = self.subtree(child)
        self._cost[subtree] += delta

    def remove(self, indices) -> None:
        """Remove vertices (with their subtrees, which must be included) from the tree."""
        indices = [int(i) for i in indices]
        gone = set(indices)
        for i in indices:
            p = self.parent[i]
            if p != NO_PARENT and p not in gone:
                self.children[p].remove(i)
            self.children[i] = []
            self.parent[i] = NO_PARENT
        self.nn.remove(indices)
        self.removed += len(indices)

    # -- queries ---------------------------------------------------------------------------------
    def path_to(self, i: int) -> np.ndarray:
        """States root … i, shape (K, d)."""
        chain = []
        while i != NO_PARENT:
            chain.append(i)
            i = self.parent[i]
        return self.nn.states[chain[::-1]].copy()

    def depth(self, i: int) -> int:
        n = 0
        while self.parent[i] != NO_PARENT:
            i = self.parent[i]
            n += 1
        return n
