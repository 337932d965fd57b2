"""RRT* and Informed RRT*.

Papers:
* S. Karaman, E. Frazzoli, "Sampling-based algorithms for optimal motion planning",
  IJRR 30(7), 2011, arXiv:1105.1186 (RRT*, the shrinking r-disc neighbourhood).
* J. D. Gammell, S. S. Srinivasa, T. D. Barfoot, "Informed RRT*", IROS 2014, arXiv:1404.2334
  (direct sampling of the ellipsoidal informed set once a solution exists; see ``informed.py``).

One iteration of :class:`RRTStar` runs the named steps of the lab manual / OMPL:

1. ``sample``           q_rand: uniform, goal-biased (manual eq. (2)) or informed (eqs. (3)–(5))
2. ``nearest``          q_nearest = argmin_v ‖v − q_rand‖
3. ``steer``            q_new = q_nearest moved toward q_rand by at most η (``expand_dist``);
                        if q_new = q_nearest (q_rand is a vertex already, e.g. the exact goal drawn
                        again) the iteration ends here, counted, without a zero-length edge
4. ``choose_parent``    among the vertices within r(n) of q_new, the one giving the lowest
                        cost-to-come cost(v) + ‖v − q_new‖ over a collision-free edge; candidates
                        are sorted by that cost and checked lazily, results cached
5. ``add``              q_new joins the tree under that parent
6. ``rewire``           every neighbour v with cost(q_new) + ‖q_new − v‖ < cost(v) and a free edge
                        gets q_new as its parent; the cost change is pushed down v's subtree
7. ``try_connect_goal`` a free straight edge q_new → goal within ``goal_connect_dist`` (the lab's
                        rule uses η) makes q_new a goal parent
8. ``prune``            (informed) vertices that cannot be on a better path, cost(v) + ‖v − goal‖
                        > c_best, are removed with their subtrees

The best cost is recomputed from all goal parents every iteration, so improvements that a rewire
makes to an existing goal path shrink c_best at once (PythonRobotics only looked at new vertices).

Goal regions (``problem.goal_region``, e.g. every collision-free IK branch of a tool position):
"the goal" in steps 7 and 8 is the region. Step 7 connects q_new to the nearest member it can
reach (or records it when q_new lies in a member's tolerance ball), the best cost is the cheapest
path into any member, pruning uses the distance to the nearest member (OMPL's
``GoalStates::distanceGoal``), and the informed set is the union of one ellipsoid per member
(``informed.py``). c_min is the distance to the nearest member. The result names the member
reached (``goal_index``, ``goal_name``).

Collision checking dominates the run time, and each call of the arm's checker has a fixed
overhead, so the edges of steps 4, 6 and 7 are handed to the checker together (see
``choose_parent``), and with ``sample_free`` step 1 checks a batch of samples in one call and
uses only the free ones.

:class:`InformedRRTStar` is a preset of :class:`RRTStar` (informed sampling + pruning switched on),
in the way OMPL's ``InformedRRTstar`` only configures ``RRTstar``.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Dict, Optional

import numpy as np

from .informed import InformedSampler
from .planner import Planner, default_range
from .problem import PlanningProblem, Primitives, unit_ball_volume
from .sampling import GoalBiasedSampler, UniformSampler
from .termination import SearchProgress
from .tree import Tree

__all__ = [
    "rrt_star_gamma",
    "rrt_star_radius",
    "rrt_star_k",
    "RRTStarSettings",
    "RRTStar",
    "InformedRRTStar",
]


def rrt_star_gamma(d: int, measure: float, rewire_factor: float = 1.1) -> float:
    """γ of the r-disc rule from the space's measure (OMPL ``RRTstar::calculateRewiringLowerBounds``).

    γ = rewire_factor · (2 (1 + 1/d) · μ(X) / ζ_d)^(1/d), with ζ_d the unit d-ball volume.
    Karaman & Frazzoli 2011 (arXiv:1105.1186) require γ > (2 (1 + 1/d))^(1/d) (μ(X_free)/ζ_d)^(1/d)
    for RRT*; OMPL uses μ(X) (an upper bound of μ(X_free)) and ``rewire_factor`` 1.1 as margin.
    (Solovey et al., ICRA 2020, show the tree proof needs a larger constant: keep rewire_factor ≥ 1.)
    """
    return rewire_factor * (2.0 * (1.0 + 1.0 / d) * measure / unit_ball_volume(d)) ** (1.0 / d)


def rrt_star_radius(n: int, d: int, *, max_radius: float = math.inf,
                    connect_circle_dist: Optional[float] = None, measure: Optional[float] = None,
                    rewire_factor: float = 1.1) -> float:
    """Neighbour radius r(n) of RRT* for a tree of n vertices in d dimensions.

    Both forms are r(n) = min(γ · (ln n / n)^(1/d), η), with n = |V| + 1 (the vertex about to be
    added counts, as in PythonRobotics and OMPL) and η = ``max_radius`` (the steer range):

    * the lab's form (``connect_circle_dist`` given): γ = connect_circle_dist, the lab's
      ``rrts_connect_circle_dist`` (default 20); the lab returns η while n ≤ 1
      (PythonRobotics ``RRTStar.find_near_nodes``, with the exponent 1/d instead of its ½);
    * the measure form (``measure`` given): γ = :func:`rrt_star_gamma` (d, μ, rewire_factor),
      Karaman & Frazzoli 2011 / OMPL.
    """
    if (connect_circle_dist is None) == (measure is None):
        raise ValueError("give exactly one of connect_circle_dist (lab form) or measure (gamma form)")
    if n <= 1:
        return float(max_radius)
    if connect_circle_dist is not None:
        gamma = float(connect_circle_dist)
    else:
        assert measure is not None  # exactly one of the two was given (checked above)
        gamma = rrt_star_gamma(d, float(measure), rewire_factor)
    return float(min(gamma * (math.log(n) / n) ** (1.0 / d), max_radius))


def rrt_star_k(n: int, d: int, rewire_factor: float = 1.1) -> int:
    """k-nearest variant: k(n) = ⌈k_rrt · ln n⌉, k_rrt = rewire_factor · 2^(d+1) · e · (1 + 1/d) (OMPL)."""
    k_rrt = rewire_factor * 2.0 ** (d + 1) * math.e * (1.0 + 1.0 / d)
    return int(math.ceil(k_rrt * math.log(max(n, 2))))


@dataclass(frozen=True)
class RRTStarSettings:
    """RRT* options. Left unset, they are derived from the space and the problem, never from a scene.

    The defaults and where they come from (d = dimension, μ(X) = the space's measure):

    * steer range η (``expand_dist`` None): 0.2 × the space's maximum extent, OMPL's
      ``getMaximumExtent() * 0.2`` (``SelfConfig::configurePlannerRange``); 2.175 rad for the arm;
    * neighbour radius (``radius_rule`` "gamma"): r(n) = min(γ (ln n / n)^(1/d), η) with
      γ = rewire_factor · (2 (1 + 1/d) μ(X) / ζ_d)^(1/d), ζ_d the unit d-ball volume
      (Karaman & Frazzoli 2011, Thm. 38, with μ(X) ≥ μ(X_free) as OMPL's
      ``calculateRewiringLowerBounds``; rewire_factor 1.1 as OMPL); 5.94 for the arm, so
      r = η up to n ≈ 100 and 1.13 rad at n = 1000. "k_nearest" uses :func:`rrt_star_k` instead;
    * goal bias ε = 0.05, OMPL's ``goal_bias`` default, drawn as the manual's eq. (2) with the
      lab's σ = 0.05 rad about the goal (σ = 0 is OMPL's exact goal; on the dense goals both solve
      the same, 28 and 29 of 30 runs at 1 s);
    * ``sample_free`` (None): q_rand from free-space batches of ``sample_batch`` states, one checker
      call per batch, except with the lab's radius rule ("lab"), which reproduces the lab's planner
      (q_rand from the whole box, so its iteration counts and figures stay the lab's).

    The lab's values (lab5_facts.md §4.1: η 0.3 rad, γ = ``rrts_connect_circle_dist`` 20, goal
    bias off) are what the planner nodes pass explicitly; any setting given overrides its default.
    """

    #: η, the longest tree edge a steer produces (lab ``rrts_expand_dist``, OMPL ``range``), rad;
    #: None → 0.2 × the space's maximum extent (:func:`~.planner.default_range`)
    expand_dist: Optional[float] = None
    #: "gamma" (γ from the measure), "lab" (γ = connect_circle_dist) or "k_nearest"
    radius_rule: str = "gamma"
    #: γ of the lab's radius rule (lab ``rrts_connect_circle_dist``)
    connect_circle_dist: float = 20.0
    #: safety factor of the γ / k rules (OMPL ``rewire_factor``)
    rewire_factor: float = 1.1
    #: use min(μ(X), λ(informed set)) as measure in the γ rule once a solution exists (OMPL)
    pruned_measure: bool = False
    #: goal-biased sampling, manual eq. (2) (lab ``use_goal_biased_sampling``)
    use_goal_biased_sampling: bool = True
    #: ε of eq. (2) (lab ``rrts_goal_sample_rate``; OMPL's goal_bias 0.05)
    goal_sample_rate: float = 0.05
    #: σ of eq. (2) in rad (lab ``goal_noise_sigma``); 0 samples the goal itself (OMPL)
    goal_noise_sigma: float = 0.05
    #: keep improving after the first solution (lab ``rrts_search_until_max_iter``)
    search_until_max_iter: bool = True
    #: how far from the goal a vertex may connect to it straight (None → expand_dist, the lab)
    goal_connect_dist: Optional[float] = None
    #: try the straight start → goal edge before growing the tree (free line = optimal path)
    connect_start_to_goal: bool = True
    #: direct ellipsoid sampling once a solution exists (Informed RRT*)
    informed_sampling: bool = False
    #: remove vertices that cannot improve the solution (Informed RRT*)
    prune: bool = False
    #: stop as soon as the best cost equals the lower bound d(start, goal): nothing can beat it
    stop_at_lower_bound: bool = True
    #: True (OMPL's default): check parent candidates lazily in cost order; False: check every
    #: neighbour edge in one batch (one checker call per iteration, pays off when a call is costly)
    delay_collision_checking: bool = True
    #: draw samples ``sample_batch`` at a time, check them in one call and use only the valid ones
    #: (q_rand from X_free, like OMPL's valid-state samplers): fewer wasted iterations when much
    #: of the space is in collision and a checker call has a fixed overhead. None → on, except
    #: with radius_rule "lab" (the lab's planner samples the whole box)
    sample_free: Optional[bool] = None
    sample_batch: int = 32

    def __post_init__(self):
        if self.expand_dist is not None and not (self.expand_dist > 0 and math.isfinite(self.expand_dist)):
            raise ValueError(f"expand_dist must be > 0, got {self.expand_dist}")
        if self.radius_rule not in ("lab", "gamma", "k_nearest"):
            raise ValueError(f"radius_rule must be 'lab', 'gamma' or 'k_nearest', got {self.radius_rule!r}")
        if not self.connect_circle_dist > 0:
            raise ValueError("connect_circle_dist must be > 0")
        if not self.rewire_factor >= 1.0:
            raise ValueError("rewire_factor must be >= 1")
        if not 0.0 <= self.goal_sample_rate <= 1.0:
            raise ValueError(f"goal_sample_rate must lie in [0, 1], got {self.goal_sample_rate}")
        if not self.goal_noise_sigma >= 0.0:
            raise ValueError("goal_noise_sigma must be >= 0")
        if self.goal_connect_dist is not None and not self.goal_connect_dist > 0:
            raise ValueError("goal_connect_dist must be > 0")
        if self.sample_batch < 1:
            raise ValueError("sample_batch must be >= 1")

    def replace(self, **changes) -> "RRTStarSettings":
        return dataclasses.replace(self, **changes)


#: cache key of the edge q_new → goal
GOAL = -2
#: a steer shorter than this (rad) adds nothing: q_new would duplicate q_nearest
ZERO_STEP = 1e-12


class RRTStar(Planner):
    """RRT* over a :class:`PlanningProblem` with :class:`Primitives`; see the module docstring.

    ``solve(termination)`` may be called again to continue the same search; :meth:`clear` restarts.
    """

    name = "RRTstar"
    settings_type = RRTStarSettings

    # -- state ---------------------------------------------------------------------------------
    def setup(self) -> None:
        s = self.settings
        if s.informed_sampling and not self.primitives.space.is_euclidean:
            raise ValueError("informed sampling needs a Euclidean space")
        #: η in use: the setting, or 0.2 × maximum extent when none was given
        self.expand_dist = default_range(self.primitives.space) if s.expand_dist is None else float(s.expand_dist)
        self.goal_connect_dist = self.expand_dist if s.goal_connect_dist is None else s.goal_connect_dist
        #: free-space sample batches in use (the setting, or on unless the lab's rule)
        self.sample_free = s.radius_rule != "lab" if s.sample_free is None else bool(s.sample_free)

    def clear(self) -> None:
        space = self.primitives.space
        self.tree = Tree(space, self.problem.start)
        # goal parents: vertex -> cost of its final edge to the goal (0 if it lies in the goal ball),
        # and the goal member that edge reaches
        self.goal_links: Dict[int, float] = {}
        self.goal_link_member: Dict[int, int] = {}
        self.best_vertex = -1
        self.uniform = UniformSampler(space)
        self.informed: Optional[InformedSampler] = None  # made by _use_goal_members if informed_sampling
        self._free_samples = np.empty((0, space.dimension))  # sample_free buffer, used from the end
        super().clear()

    def _use_goal_members(self, members: np.ndarray) -> None:
        """Plan towards these members of the goal region (the valid ones, once checked)."""
        s = self.settings
        space = self.primitives.space
        focused = self.informed.c_best if self.informed is not None else math.inf  # keep a focus()
        super()._use_goal_members(members)
        to_goals = space.distances(self.goals, self.problem.start)
        self.goal = self.goals[int(np.argmin(to_goals))]  # the nearest member
        self.c_min = float(np.min(to_goals))
        self.goal_biased = (GoalBiasedSampler(space, self.goals, s.goal_sample_rate, s.goal_noise_sigma)
                            if s.use_goal_biased_sampling else None)
        self.informed = (InformedSampler(space, self.problem.start, self.goals,
                                         goal_tolerance=self.problem.goal_tolerance)
                         if s.informed_sampling else None)
        if self.informed is not None and math.isfinite(focused):
            self.informed.update(focused)

    @property
    def free_samples(self) -> np.ndarray:
        """The ``sample_free`` buffer (a copy): valid samples drawn but not used yet, next last.

        With informed sampling every one of them lies in the current informed set: the buffer is
        re-filtered whenever c_best shrinks (:meth:`update_best`, :meth:`focus`).
        """
        return self._free_samples.copy()

    def focus(self, c_best: float) -> None:
        """Sample only states that can lie on a path cheaper than ``c_best`` (informed sampling).

        For the lab's attempt scheme: each attempt grows a fresh tree, focused by the best cost
        of the earlier attempts. The planner's own best cost is untouched, so this tree still
        reports its own (possibly worse) solution.
        """
        if self.informed is None:
            raise ValueError("focus() needs informed_sampling")
        self.informed.update(float(c_best))
        self._refilter_free_samples()

    def _refilter_free_samples(self) -> None:
        """Drop buffered samples outside the (shrunken) informed set."""
        if self.informed is not None and len(self._free_samples):
            self._free_samples = self._free_samples[self.informed.contains(self._free_samples)]

    # -- the named steps -----------------------------------------------------------------------
    def _sampler(self):
        if self.informed is not None and self.informed.active:
            return self.informed
        return self.goal_biased if self.goal_biased is not None else self.uniform

    def sample(self) -> Optional[np.ndarray]:
        """Step 1: q_rand (informed once a solution exists, else goal-biased or uniform).

        ``None`` when the informed sampler gave up, or (``sample_free``) when a whole batch of
        samples was in collision: the iteration then ends early, still counted.
        """
        sampler = self._sampler()
        if not self.sample_free:
            return sampler.sample(self.rng)  # informed: None after bounded failed attempts
        if len(self._free_samples) == 0:
            draws = sampler.sample_many(self.rng, self.settings.sample_batch)
            self._free_samples = draws[self.primitives.valid(draws)][::-1] if len(draws) else draws
            if len(self._free_samples) == 0:
                return None
        q, self._free_samples = self._free_samples[-1], self._free_samples[:-1]
        return q

    def nearest(self, q_rand: np.ndarray) -> int:
        """Step 2: index of the tree vertex nearest to q_rand."""
        return self.tree.nn.nearest(q_rand)

    def steer(self, i_nearest: int, q_rand: np.ndarray) -> np.ndarray:
        """Step 3: q_new at most η from q_nearest on the way to q_rand."""
        return self.primitives.steer(self.tree.state(i_nearest), q_rand, self.expand_dist)

    def near_radius(self) -> float:
        """r(n) for the current tree, n = |V| + 1 (see :func:`rrt_star_radius`)."""
        s = self.settings
        n = len(self.tree) + 1
        d = self.primitives.dimension
        if s.radius_rule == "lab":
            return rrt_star_radius(n, d, max_radius=self.expand_dist, connect_circle_dist=s.connect_circle_dist)
        measure = self.primitives.space.measure
        if s.pruned_measure and self.informed is not None:
            measure = self.informed.measure()
        return rrt_star_radius(n, d, max_radius=self.expand_dist, measure=measure, rewire_factor=s.rewire_factor)

    def near(self, q_new: np.ndarray, i_nearest: int):
        """Neighbour set of q_new (indices, distances); always contains q_nearest."""
        distances = self.tree.nn.distances(q_new)
        if self.settings.radius_rule == "k_nearest":
            k = rrt_star_k(len(self.tree) + 1, self.primitives.dimension, self.settings.rewire_factor)
            near, near_d = self.tree.nn.k_nearest(q_new, k, distances)
            keep = near_d <= self.expand_dist  # OMPL: never connect beyond the range
            near, near_d = near[keep], near_d[keep]
        else:
            near, near_d = self.tree.nn.within(q_new, self.near_radius(), distances)
        if i_nearest not in near:
            near = np.append(near, i_nearest)
            near_d = np.append(near_d, distances[i_nearest])
        return near, near_d

    def choose_parent(self, q_new: np.ndarray, near: np.ndarray, near_d: np.ndarray):
        """Step 4: lowest-cost parent over a free edge, checking candidates in cost order.

        Returns (parent or -1, cost-to-come, validity cache {vertex: edge free, GOAL: q_new → goal}).

        Every checker call has a fixed overhead, so the lazy check is batched speculatively: the
        cheapest candidate goes in one call together with the edges the rewire step will need if
        that candidate is the parent, and the edge q_new → goal when step 7 will try it. Only if
        the cheapest candidate is blocked are the others checked (one more call); the rewire set
        then only shrinks (c_new grows), so its edges are already cached.
        """
        tree = self.tree
        costs = tree.cost[near] + near_d
        order = np.argsort(costs, kind="stable")
        cache: Dict[int, bool] = {}
        states = tree.states
        if not self.settings.delay_collision_checking:  # eager: all edges, one call
            free = self.primitives.motions_valid(states[near], q_new)
            cache.update(zip(near.tolist(), free.tolist()))
            for position in order:
                if free[position]:
                    return int(near[position]), float(costs[position]), cache
            return -1, math.inf, cache
        first = int(near[order[0]])
        c_first = float(costs[order[0]])
        wanted = near[(c_first + near_d < tree.cost[near] - 1e-12) & (near != first)]
        batch_starts = states[np.concatenate(([first], wanted)).astype(int)]
        batch_ends = np.repeat(q_new[None, :], len(batch_starts), axis=0)
        k_goal, goal_d = self._nearest_goal(q_new)
        with_goal = self._goal_edge_wanted(c_first, goal_d)
        if with_goal:  # the edge to the nearest goal member
            batch_starts = np.vstack([batch_starts, q_new])
            batch_ends = np.vstack([batch_ends, self.goals[k_goal]])
        free = self.primitives.motions_valid(batch_starts, batch_ends).tolist()
        if with_goal:
            cache[GOAL] = free.pop()
        cache.update(zip([first] + wanted.tolist(), free))
        if cache[first]:
            return first, c_first, cache
        rest = [int(v) for v in near[order[1:]] if int(v) not in cache]
        if rest:
            more = self.primitives.motions_valid(states[rest], q_new)
            cache.update(zip(rest, more.tolist()))
        for position in order[1:]:
            v = int(near[position])
            if cache[v]:
                return v, float(costs[position]), cache
        return -1, math.inf, cache

    def _nearest_goal(self, q: np.ndarray):
        """(index into self.goals, distance) of the goal member nearest to q."""
        if len(self.goals) == 1:
            return 0, self.primitives.distance(q, self.goals[0])
        distances = self.primitives.distances(self.goals, q)
        k = int(np.argmin(distances))
        return k, float(distances[k])

    def _goal_edge_wanted(self, cost_to_come: float, goal_d: float) -> bool:
        """Would step 7 check the edge to the goal from a vertex with this cost and distance?"""
        if goal_d <= max(self.problem.goal_tolerance, 1e-12):
            return False  # in the goal region already: no edge needed
        return goal_d <= self.goal_connect_dist and cost_to_come + goal_d < self.best_cost

    def add(self, q_new: np.ndarray, parent: int, cost: float) -> int:
        """Step 5: insert q_new under its parent."""
        return self.tree.add(q_new, parent, cost)

    def rewire(self, i_new: int, near: np.ndarray, near_d: np.ndarray, cache: Dict[int, bool]) -> int:
        """Step 6: make q_new the parent of every neighbour it reaches more cheaply (free edge).

        Edge validity found in choose_parent is reused (edges are symmetric); the remaining
        candidates are checked in one batch. Returns the number of rewires.
        """
        tree = self.tree
        c_new = tree.cost[i_new]
        parent = tree.parent[i_new]
        improving = (c_new + near_d < tree.cost[near] - 1e-12) & (near != parent)
        if not improving.any():
            return 0
        candidates, candidate_d = near[improving], near_d[improving]
        unknown = [v for v in candidates.tolist() if v not in cache]
        if unknown:
            free = self.primitives.motions_valid(tree.states[unknown], tree.state(i_new))
            cache.update(zip(unknown, free.tolist()))
        count = 0
        for v, d in zip(candidates.tolist(), candidate_d.tolist()):
            # costs may have dropped since the test above (an earlier rewire moved v's ancestor)
            if cache[v] and c_new + d < tree.cost[v] - 1e-12:
                tree.set_parent(v, i_new, c_new + d)
                count += 1
        self.rewires += count
        return count

    def try_connect_goal(self, i: int, cache: Optional[Dict[int, bool]] = None) -> bool:
        """Step 7: record vertex i as a goal parent if a straight free edge reaches the goal.

        With several goal members: the nearest one whose edge is wanted and free (the cache holds
        the nearest member's edge, checked in step 4).
        """
        q = self.tree.state(i)
        k, d = self._nearest_goal(q)
        if d <= max(self.problem.goal_tolerance, 1e-12):
            self.goal_links[i] = 0.0  # the vertex itself is in the goal region
            self.goal_link_member[i] = k
            return True
        if len(self.goals) == 1:
            order, distances = [0], [d]
        else:
            member_distances = self.primitives.distances(self.goals, q)
            order = np.argsort(member_distances, kind="stable").tolist()
            distances = member_distances[order].tolist()
        for rank, (k, d) in enumerate(zip(order, distances)):
            if not self._goal_edge_wanted(float(self.tree.cost[i]), d):
                return False  # out of range, or cannot improve the solution (nor can farther members)
            free = cache.get(GOAL) if (cache is not None and rank == 0) else None
            if free is None:
                free = self.primitives.is_motion_valid(q, self.goals[k])
            if free:
                self.goal_links[i] = d
                self.goal_link_member[i] = k
                return True
        return False

    def update_best(self) -> bool:
        """Best solution over all goal parents with their *current* costs; True if it improved."""
        if not self.goal_links:
            return False
        vertices = np.fromiter(self.goal_links.keys(), int, len(self.goal_links))
        extra = np.fromiter(self.goal_links.values(), float, len(self.goal_links))
        totals = self.tree.cost[vertices] + extra
        j = int(np.argmin(totals))
        best = float(totals[j])
        self.best_vertex = int(vertices[j])
        if best < self.best_cost - 1e-12:
            self.best_cost = best
            if self.informed is not None:
                self.informed.update(best)
                self._refilter_free_samples()  # buffered samples must lie in the new informed set
            return True
        return False

    def _cost_to_go(self, states: np.ndarray) -> np.ndarray:
        """Admissible cost-to-go: max(0, distance to the nearest goal member − goal tolerance)."""
        if len(self.goals) == 1 and self.problem.goal_tolerance == 0.0:
            return self.primitives.distances(states, self.goals[0])
        nearest = np.min(np.stack([self.primitives.distances(states, g) for g in self.goals]), axis=0)
        return np.maximum(nearest - self.problem.goal_tolerance, 0.0)

    def prune(self) -> int:
        """Step 8: remove vertices with cost(v) + ‖v − goal‖ > c_best, and their subtrees.

        By the triangle inequality every descendant of such a vertex also fails the test, so the
        removed set is closed under descendants; the subtrees are added anyway against rounding.
        """
        tree = self.tree
        if not math.isfinite(self.best_cost):
            return 0
        alive = tree.nn.alive
        f = tree.cost + self._cost_to_go(tree.states)
        doomed = np.flatnonzero(alive & (f > self.best_cost * (1.0 + 1e-9)))
        # never the best path itself (it passes the test, but guard against rounding)
        protected = set()
        v = self.best_vertex
        while v >= 0:
            protected.add(v)
            v = tree.parent[v]
        protected.add(0)
        closed = set()
        for v in doomed.tolist():
            if v not in closed and v not in protected:
                closed.update(tree.subtree(v))  # a subtree of an unprotected vertex has none
        if not closed:
            return 0
        tree.remove(sorted(closed))
        for v in closed:
            self.goal_links.pop(v, None)
            self.goal_link_member.pop(v, None)
        return len(closed)

    def iterate(self) -> None:
        """One pass of steps 1–8."""
        q_rand = self.sample()
        if q_rand is None:
            return
        i_nearest = self.nearest(q_rand)
        q_new = self.steer(i_nearest, q_rand)
        if self.primitives.distance(self.tree.state(i_nearest), q_new) <= ZERO_STEP:
            # q_rand is already a vertex (typically the exact goal, drawn again by the goal
            # bias once the goal is in the tree): adding it would make a zero-length edge and a
            # duplicate vertex. The iteration still counts.
            return
        near, near_d = self.near(q_new, i_nearest)
        parent, cost, cache = self.choose_parent(q_new, near, near_d)
        if parent < 0:
            return  # no free edge from any neighbour: the iteration still counted
        i_new = self.add(q_new, parent, cost)
        self.rewire(i_new, near, near_d, cache)
        self.try_connect_goal(i_new, cache)

    # -- what the solve template asks ------------------------------------------------------------
    def start_search(self) -> None:
        """The start in a goal ball, or the straight start → goal edges (one checker call)."""
        k_goal, d_goal = self._nearest_goal(self.problem.start)
        if d_goal <= self.problem.goal_tolerance:
            self.goal_links[0], self.goal_link_member[0] = 0.0, k_goal
        elif self.settings.connect_start_to_goal:
            # free straight lines to the members (one checker call); the nearest free one wins
            free = self.primitives.motions_valid(self.problem.start[None, :], self.goals)
            if free.any():
                to_goals = self.primitives.distances(self.goals, self.problem.start)
                k_goal = int(np.flatnonzero(free)[np.argmin(to_goals[free])])
                self.goal_links[0], self.goal_link_member[0] = float(to_goals[k_goal]), k_goal
            else:
                self.try_connect_goal(0)
        else:
            self.try_connect_goal(0)

    def stop_reason(self, progress: SearchProgress) -> Optional[str]:
        """Anytime: after the first path only with ``search_until_max_iter`` and above c_min."""
        s = self.settings
        if not progress.solved:
            return None
        if not s.search_until_max_iter:
            return ""
        if s.stop_at_lower_bound and self.best_cost <= self.c_min * (1.0 + 1e-9) + 1e-12:
            return "the best path reached the straight-line lower bound"
        return None

    def improved_solution(self) -> None:
        """Step 8 after every improvement (Informed RRT*)."""
        if self.settings.prune:
            self.prune()

    def best_path(self) -> Optional[np.ndarray]:
        if self.best_vertex < 0:
            return None
        path = self.tree.path_to(self.best_vertex)
        if self.goal_links.get(self.best_vertex, 0.0) > 0.0:
            path = np.vstack([path, self.goals[self.goal_link_member[self.best_vertex]]])
        return path

    @property
    def best_goal_index(self) -> int:
        """Index in ``problem.goal_region`` of the member the best path reaches (-1: none yet)."""
        if self.best_vertex < 0 or self.best_vertex not in self.goal_link_member:
            return -1
        return int(self.goal_members[self.goal_link_member[self.best_vertex]])

    def solution(self):
        return self.best_path(), self.best_cost, self.best_goal_index

    def graph_size(self):
        return len(self.tree), self.tree.num_edges


class InformedRRTStar(RRTStar):
    """Informed RRT* = :class:`RRTStar` with informed sampling, pruning and anytime search on.

    Only the constructor differs (OMPL's ``InformedRRTstar`` is the same kind of preset): any
    setting can still be overridden, e.g. ``InformedRRTStar(problem, primitives, prune=False)``.
    """

    name = "InformedRRTstar"

    def __init__(self, problem: PlanningProblem, primitives: Primitives,
                 settings: Optional[RRTStarSettings] = None, rng=None, **overrides):
        preset = (settings or RRTStarSettings()).replace(
            informed_sampling=True, prune=True, search_until_max_iter=True)
        super().__init__(problem, primitives, preset, rng, **overrides)
