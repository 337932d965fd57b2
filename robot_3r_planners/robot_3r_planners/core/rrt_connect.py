"""RRT-Connect: two trees, one from the start and one from the goal, joined by a greedy CONNECT.

Paper: J. J. Kuffner, S. M. LaValle, "RRT-Connect: An efficient approach to single-query path
planning", ICRA 2000. The paper's procedures, as named there (and in OMPL's ``RRTConnect``):

``RRT_CONNECT_PLANNER(q_init, q_goal)``
    T_a ← tree rooted at q_init, T_b ← tree rooted at q_goal; then, once per iteration:

    1. ``RANDOM_CONFIG``  q_rand, uniform over the space (no goal bias: the goal tree is the bias)
    2. ``EXTEND(T_a, q_rand)``  one step of at most η from T_a's nearest vertex toward q_rand;
       returns *Trapped* (edge in collision), *Advanced* (q_new added) or *Reached* (q_new = q_rand)
    3. ``CONNECT(T_b, q_new)``  if step 2 was not Trapped: EXTEND T_b toward q_new over and over
       until it is no longer *Advanced*; *Reached* means the trees meet at q_new
    4. ``PATH(T_a, T_b)``  on Reached: root of the start tree … q_new … root of the goal tree
    5. ``SWAP(T_a, T_b)``  the trees exchange roles, so both explore and both connect

EXTEND steps by η = ``expand_dist`` (OMPL ``range``); left unset it is OMPL's default
0.2 × the space's maximum extent (``Space.maximum_extent``), derived from the space, not a scene.
Batched EXTENDs (``extend_batch`` = K, default 3): an iteration draws K configurations and EXTENDs
T_a toward each from the tree as it stands, their K edges checked in one batched call; steps 3–4
then run for each new vertex in turn until one CONNECT reaches. Why: a checker call costs a fixed
overhead plus a share per state, and most EXTENDs toward a uniform sample are Trapped, so one call
for K of them is cheaper than K calls (first path on the tuning problems, ``generate(20, 3)`` ×
20 seeds, CPU time: median ratio to K = 1 0.82 with K = 3, total 0.72). K = 1 is the paper's
iteration exactly.

CONNECT's steps lie on one straight line (each new vertex is the nearest to q_new, being η
closer than the previous nearest), so their edges are checked in one batched call and the valid
prefix is added: the same tree as edge-by-edge EXTENDs, with fewer calls of the checker.

Goal regions (``problem.goal_region``, e.g. every collision-free IK branch of one tool position):
the goal tree is a forest with one root per valid member, as OMPL's RRTConnect adds every goal
state it samples to its goal tree. CONNECT from the start side therefore reaches the *nearest*
branch of the forest, whichever member's it is; the result names the member whose root the path
ends at (``goal_index``, ``goal_name``). The path ends at the member itself, also when the region
has a tolerance (a member is always in its own ball).

RRT-Connect is not asymptotically optimal: it returns its first path (simplify it with
``core.simplify``, as OMPL and MoveIt do).
"""
from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass
from typing import List, Optional, Tuple

import numpy as np

from .planner import Planner, default_range
from .result import path_cost
from .sampling import UniformSampler
from .tree import NO_PARENT, Tree

__all__ = ["RRTConnectSettings", "RRTConnect", "ExtendStatus", "default_range"]


class ExtendStatus(enum.Enum):
    """Outcome of EXTEND / CONNECT (Kuffner & LaValle 2000)."""

    TRAPPED = "trapped"
    ADVANCED = "advanced"
    REACHED = "reached"


@dataclass(frozen=True)
class RRTConnectSettings:
    #: η, the longest edge one EXTEND adds (OMPL ``range``); None → 0.2 × maximum extent (OMPL)
    expand_dist: Optional[float] = None
    #: try the straight start → goal edge first (a free line is the path, no tree needed)
    connect_start_to_goal: bool = True
    #: states of every new edge checked first, in OMPL's bisection order, before the whole edge
    #: (``Primitives.probe_motions``); 0 checks each edge whole at once. Most EXTENDs toward a
    #: uniform sample are blocked, and a probe of 4 states (the end, the middle, the quarters) finds
    #: 95 % of the blocked 2.2 rad edges (the arm on generated scenes of seed 3) at a fifth of the states
    probe: int = 4
    #: EXTENDs per iteration (see the module docstring), their edges checked together; 1 is the
    #: paper's iteration (one q_rand, one EXTEND)
    extend_batch: int = 3

    def __post_init__(self):
        if self.expand_dist is not None and not (self.expand_dist > 0 and math.isfinite(self.expand_dist)):
            raise ValueError(f"expand_dist must be > 0, got {self.expand_dist}")
        if self.probe < 0:
            raise ValueError(f"probe must be >= 0, got {self.probe}")
        if self.extend_batch < 1:
            raise ValueError(f"extend_batch must be >= 1, got {self.extend_batch}")

    def replace(self, **changes) -> "RRTConnectSettings":
        return dataclasses.replace(self, **changes)


class RRTConnect(Planner):
    """Kuffner & LaValle's RRT-Connect; ``solve(termination)`` returns at the first path or when told to stop."""

    name = "RRTConnect"
    settings_type = RRTConnectSettings
    #: the tree that EXTENDs and the one that CONNECTs; SWAP exchanges them (set in start_search())
    tree_a: Tree
    tree_b: Tree

    def setup(self) -> None:
        s = self.settings
        self.expand_dist = default_range(self.primitives.space) if s.expand_dist is None else float(s.expand_dist)
        self.sampler = UniformSampler(self.primitives.space)

    def clear(self) -> None:
        self.start_tree = Tree(self.primitives.space, self.problem.start)
        self.goal_tree: Optional[Tree] = None  # rooted at the valid goal members in start_search()
        #: goal-tree root vertex → index of its member in problem.goal_region
        self.root_member: dict = {}
        self.found: Optional[Tuple[np.ndarray, int]] = None  # (path, member) once the trees met
        super().clear()

    # -- the named steps -----------------------------------------------------------------------
    def random_config(self) -> np.ndarray:
        """RANDOM_CONFIG: a uniform sample of the space."""
        return self.sampler.sample(self.rng)

    def random_configs(self, n: int) -> np.ndarray:
        """RANDOM_CONFIG n times (the same draws as n calls of :meth:`random_config`)."""
        return self.sampler.sample_many(self.rng, n)

    def extend(self, tree: Tree, q) -> Tuple[ExtendStatus, int]:
        """EXTEND(T, q): one step of at most η from T's nearest vertex toward q.

        Returns the status and the vertex now standing at the step's end (-1 when Trapped).
        """
        return self.extend_many(tree, np.asarray(q, float)[None, :])[0]

    def extend_many(self, tree: Tree, qs: np.ndarray) -> List[Tuple[ExtendStatus, int]]:
        """EXTEND(T, q) for every row q of qs from T as it stands, the edges checked in one call.

        Each q is extended from its nearest vertex among those T had before this call; the
        new vertices are added in the order of qs. Returns (status, vertex) per q, as :meth:`extend`.
        """
        p = self.primitives
        near = [tree.nn.nearest(q) for q in qs]
        outcome: List[Tuple[ExtendStatus, int]] = [(ExtendStatus.TRAPPED, -1)] * len(qs)
        steps, targets = [], []  # EXTENDs that need an edge: (row, q_new)
        for row, (q, i_near) in enumerate(zip(qs, near)):
            if p.distance(tree.state(i_near), q) <= 1e-12:
                outcome[row] = (ExtendStatus.REACHED, i_near)  # q is a vertex already: no edge
            else:
                steps.append(row)
                targets.append(p.steer(tree.state(i_near), q, self.expand_dist))
        if not steps:
            return outcome
        q_new = np.array(targets)
        q_near = tree.states[[near[row] for row in steps]]
        free = p.motions_valid(q_near, q_new, self.settings.probe)
        for row, q_step, ok in zip(steps, q_new, free.tolist()):
            if not ok:
                continue
            i_near = near[row]
            i_new = tree.add(q_step, i_near, tree.cost[i_near] + p.distance(tree.state(i_near), q_step))
            reached = p.distance(q_step, qs[row]) <= 1e-12
            outcome[row] = (ExtendStatus.REACHED if reached else ExtendStatus.ADVANCED), i_new
        return outcome

    def connect(self, tree: Tree, q) -> Tuple[ExtendStatus, int]:
        """CONNECT(T, q): EXTEND T toward q until it is no longer Advanced.

        The repeated steps go from T's nearest vertex straight toward q, η at a time, so their
        edges are checked together: first a probe of every edge (one call, ``probe`` states each),
        then the edges before the first one the probe rejects, whole (one call); the vertices up to
        the first invalid edge are added. That is the tree of edge-by-edge EXTENDs, which stop at
        the first blocked step, without checking the steps behind it.
        Returns the status and the last vertex added (or the nearest one, -1 if none was added).
        """
        i_near = tree.nn.nearest(q)
        q_near = tree.state(i_near)
        d = self.primitives.distance(q_near, q)
        if d <= 1e-12:
            return ExtendStatus.REACHED, i_near
        steps = int(math.ceil(d / self.expand_dist * (1.0 - 1e-12)))
        fractions = np.minimum(np.arange(1, steps + 1) * self.expand_dist / d, 1.0)
        states = np.atleast_2d(self.primitives.interpolate(q_near, q, fractions))
        states[-1] = q  # the last step ends exactly at q
        chain = np.vstack([q_near[None, :], states])
        valid_steps = steps
        probe = self.settings.probe
        if probe > 0:
            maybe = self.primitives.probe_motions(chain[:-1], chain[1:], probe)
            valid_steps = steps if maybe.all() else int(np.argmin(maybe))
        if valid_steps > 0:
            ok = self.primitives.motions_valid(chain[:valid_steps], chain[1:valid_steps + 1])
            valid_steps = valid_steps if ok.all() else int(np.argmin(ok))
        i = i_near
        for k in range(valid_steps):
            i = tree.add(chain[k + 1], i, tree.cost[i] + self.primitives.distance(chain[k], chain[k + 1]))
        if valid_steps == steps:
            return ExtendStatus.REACHED, i
        return (ExtendStatus.ADVANCED if valid_steps > 0 else ExtendStatus.TRAPPED), i

    def path(self, tree_a: Tree, i_a: int, tree_b: Tree, i_b: int) -> Tuple[np.ndarray, int]:
        """PATH(T_a, T_b): start … meeting state … goal member, and that member's index.

        ``i_a`` and ``i_b`` stand at the same state (the meeting point), one in each tree.
        """
        if tree_a is self.goal_tree:
            tree_a, i_a, tree_b, i_b = tree_b, i_b, tree_a, i_a
        to_meeting = tree_a.path_to(i_a)
        from_meeting = tree_b.path_to(i_b)[::-1]  # meeting state … goal root
        root = i_b
        while tree_b.parent[root] != NO_PARENT:
            root = tree_b.parent[root]
        return np.vstack([to_meeting, from_meeting[1:]]), self.root_member[root]

    def iterate(self) -> None:
        """One iteration: steps 1–5 for ``extend_batch`` configurations; ``found`` holds (path,
        member) once the trees meet."""
        q_rands = self.random_configs(self.settings.extend_batch)
        for status, i_new in self.extend_many(self.tree_a, q_rands):
            if status is ExtendStatus.TRAPPED:
                continue
            status, i_other = self.connect(self.tree_b, self.tree_a.state(i_new))
            if status is ExtendStatus.REACHED:
                self.found = self.path(self.tree_a, i_new, self.tree_b, i_other)
                break
        self.swap()

    def swap(self) -> None:
        """SWAP(T_a, T_b)."""
        self.tree_a, self.tree_b = self.tree_b, self.tree_a

    # -- what the solve template asks ------------------------------------------------------------
    def start_search(self) -> None:
        """Root the goal tree at the valid members; try the straight start → goal edges."""
        self._root_goal_tree(self.goal_members)
        if self.settings.connect_start_to_goal:
            self.found = self._direct(self.goal_members)

    def _root_goal_tree(self, members: np.ndarray) -> None:
        """T_b: one root per goal member (indices into problem.goal_region)."""
        region = self.goal_region
        self.goal_tree = Tree(self.primitives.space, region.states[members[0]])
        self.root_member = {0: int(members[0])}
        for k in members[1:]:
            self.root_member[self.goal_tree.add(region.states[k], NO_PARENT, 0.0)] = int(k)
        self.tree_a, self.tree_b = self.start_tree, self.goal_tree

    def _direct(self, members: np.ndarray) -> Optional[Tuple[np.ndarray, int]]:
        """The straight start → member edge, nearest free member first (one batched check)."""
        goals = self.goal_region.states[members]
        free = self.primitives.motions_valid(self.problem.start[None, :], goals, self.settings.probe)
        if not free.any():
            return None
        distances = self.primitives.distances(goals, self.problem.start)
        k = int(np.flatnonzero(free)[np.argmin(distances[free])])
        return np.vstack([self.problem.start, goals[k]]), int(members[k])

    def update_best(self) -> bool:
        if self.found is None or math.isfinite(self.best_cost):
            return False
        self.best_cost = path_cost(self.found[0], self.primitives.distance)
        return True

    def solution(self):
        path, member = self.found
        return path, self.best_cost, member

    def graph_size(self) -> Tuple[int, int]:
        trees: List[Tree] = [self.start_tree] + ([self.goal_tree] if self.goal_tree is not None else [])
        states = sum(len(t) for t in trees)
        roots = 1 + (len(self.root_member) if self.goal_tree is not None else 0)
        return states, states - roots
