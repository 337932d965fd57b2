"""Anytime planning that starts fast: RRT-Connect's first path, simplified, then refined by (Informed) RRT*.

The optimising planners of the core (:class:`~.rrt_star.RRTStar`, :class:`~.rrt_star.InformedRRTStar`)
grow one tree from the start: their first path comes late when the way to the goal is narrow.
:class:`AnytimeRRTStar` composes three existing parts of the core, each as its source describes it:

1. **first phase**: :class:`~.rrt_connect.RRTConnect` (Kuffner & LaValle, ICRA 2000), two trees and
   a greedy CONNECT, run unchanged on the planner's rng until the trees meet. Its iterations are
   the composed planner's iterations, so the first path arrives at exactly the iteration (and with
   the same checks) a stand-alone RRT-Connect of the same seed finds it.
2. **simplification**: :class:`~.simplify.PathSimplifier` (OMPL's ``PathSimplifier``: reduce
   vertices, collapse close vertices, shortcut), with the same motion check. The raw path is the
   first solution (its time is RRT-Connect's); the simplified one is the first improvement.
3. **restarts**, alternating with step 4 until the end: more RRT-Connect searches, each a fresh
   pair of trees whose samples come from the refinement's informed set (the ellipse of the best
   cost so far, shrinking with it; uniform for plain RRT*), ended at its first path or after
   ``restart_iterations`` = 400 iterations. A path found is simplified (one round) and seeded into
   the tree below when it is shorter. A restart iteration runs whenever the restarts have made
   no more motion checks than the refinement, so each gets half of the planning work, however
   long the budget (``restarts`` caps their number; None: no cap). Why: RRT*'s rewiring improves
   the way around the obstacles its tree already goes, and reaches a different, shorter way only
   late; a restart inside the ellipse finds one in a few dozen iterations when it exists (OMPL's
   ``AnytimePathShortening`` alternates planners and shortcutting for the same reason).
   Measured on the tuning sets ``generate(20, 3)``, ``generate(20, 13)`` and ``generate(20, 14)``
   (docs/benchmarks.md, "Third pass"): six restarts run first, one after the other, took the
   whole second on the hardest problems (a restart of 400 iterations that finds no path took a
   fifth of it there) and ended early on the easy ones; in turns, the median cost ratio to OMPL's
   best stayed 0.974 and the problems above 1.02 went from 2 to 1 of 60.
4. **refinement**: an :class:`~.rrt_star.RRTStar` (``informed`` → the Informed RRT* preset of
   Gammell, Srinivasa & Barfoot, IROS 2014) whose tree is *seeded* with the simplified path: its
   vertices are inserted as a chain from the start, the last one a goal vertex, so c_best is the
   simplified cost before the first refinement sample and informed sampling draws from the
   ellipse { x : ‖x − x_start‖ + ‖x_goal − x‖ ≤ c_best } at once. RRT*'s rewiring then shortens
   that path; the cost never rises (the seeded path stays in the tree until a cheaper one
   replaces it as best, pruning keeps the best path). Every better path the refinement finds is
   shortened too (one simplifier round, ``reshorten``) and seeded into the tree the same way when
   that is shorter, while the simplifier has made no more motion checks than the refinement: a
   new way around an obstacle arrives with RRT*'s zig-zags, and shortcuts remove them at once.

The restarts and the refinement run until the termination condition (e.g. ``time_limit(1.0)``) or until the best
cost equals the straight-line lower bound. All settings left unset are the core's problem-derived
defaults (η = 0.2 × maximum extent for both phases, γ rule, goal bias 0.05, free-sample batches).

OMPL composes planners the same way in spirit (its ``AnytimePathShortening`` runs planners and
shortcuts their paths); this module is the core's own small version of that idea.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Optional, Tuple

import numpy as np

from .planner import Planner, default_range
from .problem import PlanningProblem, Primitives
from .result import PlanResult, path_cost
from .rrt_connect import RRTConnect, RRTConnectSettings
from .rrt_star import InformedRRTStar, RRTStar, RRTStarSettings
from .simplify import PathSimplifier
from .termination import SearchProgress, Termination, as_termination

__all__ = ["AnytimeSettings", "AnytimeRRTStar", "AnytimeInformedRRTStar"]

#: phases of the search
CONNECT, RESTART, REFINE = "connect", "restart", "refine"


@dataclass(frozen=True)
class AnytimeSettings:
    """Settings of :class:`AnytimeRRTStar`; unset values are derived from the problem."""

    #: η of both phases (OMPL ``range``); None → 0.2 × the space's maximum extent
    expand_dist: Optional[float] = None
    #: refinement by Informed RRT* (True) or plain RRT* (False)
    informed: bool = False
    #: simplify the first path before the refinement (OMPL PathSimplifier)
    simplify: bool = True
    #: rounds of PathSimplifier.simplify on the first path (each: reduce, collapse, reduce, shortcut);
    #: a third to fifth round rarely shortens it further and costs the refinement its time
    simplify_rounds: int = 2
    #: the refinement's RRT* settings (its expand_dist is replaced by this planner's η)
    refine: RRTStarSettings = field(default_factory=RRTStarSettings)
    #: shorten every better path the refinement finds (one PathSimplifier round) and seed the
    #: shortened path into its tree, as long as the simplifier has made no more motion checks than
    #: the refinement (the balance of planning and shortening of OMPL's AnytimePathShortening)
    reshorten: bool = True
    #: most informed RRT-Connect searches after the first path (module docstring, step 3);
    #: None: as many as fit in half of the planning work, 0: none
    restarts: Optional[int] = None
    #: iterations after which a restart without a path gives up
    restart_iterations: int = 400

    def __post_init__(self):
        if self.expand_dist is not None and not (self.expand_dist > 0 and math.isfinite(self.expand_dist)):
            raise ValueError(f"expand_dist must be > 0, got {self.expand_dist}")
        if self.simplify_rounds < 1:
            raise ValueError("simplify_rounds must be >= 1")
        if (self.restarts is not None and self.restarts < 0) or self.restart_iterations < 1:
            raise ValueError("restarts must be >= 0 and restart_iterations >= 1")

    def replace(self, **changes) -> "AnytimeSettings":
        return dataclasses.replace(self, **changes)


class AnytimeRRTStar(Planner):
    """RRT-Connect first path → PathSimplifier → RRT* refinement seeded with it; see the module docstring."""

    name = "AnytimeRRTstar"
    settings_type = AnytimeSettings

    def setup(self) -> None:
        s = self.settings
        self.expand_dist = default_range(self.primitives.space) if s.expand_dist is None else float(s.expand_dist)

    def clear(self) -> None:
        self.phase = CONNECT
        self.connect = RRTConnect(self.problem, self.primitives,
                                  RRTConnectSettings(expand_dist=self.expand_dist), rng=self.rng)
        self.star: Optional[RRTStar] = None
        self.raw_path: Optional[np.ndarray] = None  # RRT-Connect's path, before simplification
        self.simplified_cost = math.inf
        self._termination: Optional[Termination] = None
        #: motion checks of the planning after the first path (refinement and restarts), of the
        #: restarts alone, and of the shortening of the refinement's paths
        self.refine_checks = 0
        self.restart_checks = 0
        self.shorten_checks = 0
        #: restarts started so far, the one running (None once ``restarts`` have run), its
        #: iterations, and how many restart paths were shorter than the tree's best and seeded
        self.restarts_done = 0
        self.restart: Optional[RRTConnect] = None
        self._restart_iterations = 0
        self.restart_paths_seeded = 0
        super().clear()

    @property
    def informed(self):
        """The refinement's InformedSampler (None before the first path or without ``informed``)."""
        return self.star.informed if self.star is not None else None

    def solve(self, termination) -> PlanResult:
        """The base template; the termination is kept so the simplification stops with it too."""
        self._termination = as_termination(termination)
        return super().solve(self._termination)

    # -- the solve template's steps ----------------------------------------------------------------
    def start_search(self) -> None:
        """Phase 1 plans towards the valid goal members the base checked; the straight edge first."""
        self.connect._use_goal_members(self.goal_members)
        self.connect._inputs_checked = True
        self.connect.start_search()

    def _refinement(self) -> RRTStar:
        """Phase 2's RRT*; ``_start_refinement`` makes it when it leaves the CONNECT phase."""
        assert self.star is not None, "the refinement phase starts with _start_refinement()"
        return self.star

    def _first_path(self) -> Tuple[np.ndarray, int]:
        """RRT-Connect's (path, goal member); phase 2 and a solution exist only once it is found."""
        assert self.connect.found is not None, "RRT-Connect has not found a path yet"
        return self.connect.found

    def iterate(self) -> None:
        if self.phase == CONNECT:
            self.connect.iterate()
            return
        checks = self.primitives.motion_checks
        if self.phase == RESTART:
            self._restart_step()
            self.restart_checks += self.primitives.motion_checks - checks
        else:
            star = self._refinement()
            star.iterate()
            self.rewires = star.rewires
        # planning work either way (the balance of the reshortening in update_best)
        self.refine_checks += self.primitives.motion_checks - checks
        self._take_turns()

    def _take_turns(self) -> None:
        """The next iteration's phase: a restart while the restarts have made no more motion
        checks than the refinement (half of the planning work each), else the refinement."""
        if self.restart is not None and self.restart_checks <= self.refine_checks - self.restart_checks:
            self.phase = RESTART
        else:
            self.phase = REFINE

    def update_best(self) -> bool:
        if self.phase == CONNECT:
            if self.connect.found is None:
                return False
            self.best_cost = path_cost(self.connect.found[0], self.primitives.distance)
            return True  # the raw path is the first solution; improved_solution() starts phase 2
        star = self._refinement()
        star.update_best()
        if star.best_cost < self.best_cost - 1e-12:
            if self.settings.reshorten and self.settings.simplify and self.shorten_checks <= self.refine_checks:
                self._reshorten(star)
            self.best_cost = star.best_cost
            return True
        return False

    def improved_solution(self) -> None:
        if self.phase == CONNECT:
            self._start_refinement()
        elif self._refinement().settings.prune:
            self._refinement().prune()

    def stop_reason(self, progress: SearchProgress) -> Optional[str]:
        if self.phase == CONNECT:
            return None
        star = self._refinement()
        if star.best_cost < self.best_cost - 1e-12:
            return None  # the simplified path is not adopted yet: one more pass records it
        return star.stop_reason(progress)

    def solution(self):
        if self.star is not None and self.star.best_cost <= self.best_cost:
            return self.star.solution()
        path, member = self._first_path()
        return path, self.best_cost, member

    def graph_size(self) -> Tuple[int, int]:
        states, motions = self.connect.graph_size()
        if self.restart is not None:
            more = self.restart.graph_size()
            states, motions = states + more[0], motions + more[1]
        if self.star is not None:
            states, motions = states + len(self.star.tree), motions + self.star.tree.num_edges
        return states, motions

    # -- phase 2 -------------------------------------------------------------------------------------
    def _simplify(self, path: np.ndarray, rounds: int) -> np.ndarray:
        """PathSimplifier on the planner's rng, stopped by the search's termination too."""
        # a plain callable, not the Termination: simplify() would start() that again on its own
        # progress, and the search's iteration limit would then never be reached
        termination = self._termination
        stop = (lambda: termination()) if termination is not None else None
        return PathSimplifier(self.primitives, self.rng).simplify(path, rounds, stop)

    def _member_index(self, member) -> int:
        """Index in ``star.goals`` (the valid goal members) of a found path's goal member."""
        return int(np.flatnonzero(self.goal_members == member)[0])

    def _seed(self, star: RRTStar, path: np.ndarray, k: int) -> None:
        """Insert path[1:] into the refinement's tree as a chain from its root; the last vertex (in
        the goal region, member k of ``star.goals``) becomes a goal vertex."""
        tree = star.tree
        i = 0
        for q in path[1:]:
            i = tree.add(q, i, tree.cost[i] + self.primitives.distance(tree.state(i), q))
        star.goal_links[i], star.goal_link_member[i] = 0.0, k
        star.update_best()

    def _reshorten(self, star: RRTStar) -> None:
        """Shorten the refinement's new best path (one round) and seed it when that is shorter."""
        path = star.best_path()
        if path is None or len(path) < 3:
            return
        k = star.goal_link_member[star.best_vertex]
        checks = self.primitives.motion_checks
        shorter = self._simplify(path, 1)
        self.shorten_checks += self.primitives.motion_checks - checks
        if path_cost(shorter, self.primitives.distance) < star.best_cost - 1e-12:
            self._seed(star, shorter, k)

    def _start_refinement(self) -> None:
        """Simplify the first path and seed an (Informed) RRT* tree with it."""
        path, member = self._first_path()
        self.raw_path = path
        if self.settings.simplify and len(path) > 2:
            path = self._simplify(path, self.settings.simplify_rounds)
        self.simplified_cost = path_cost(path, self.primitives.distance)
        cls = InformedRRTStar if self.settings.informed else RRTStar
        star = cls(self.problem, self.primitives, self.settings.refine, rng=self.rng, expand_dist=self.expand_dist)
        star._use_goal_members(self.goal_members)
        star._inputs_checked = True
        self._seed(star, path, self._member_index(member))
        if star.settings.prune:
            star.prune()
        self.star = star
        self._next_restart()  # and whose turn it is: a restart or the refinement

    # -- phase 3: restarts ---------------------------------------------------------------------------
    def _next_restart(self) -> None:
        """Start the next restart, unless ``restarts`` have run; then choose whose turn it is."""
        cap = self.settings.restarts
        if cap is not None and self.restarts_done >= cap:
            self.restart = None
            self._take_turns()
            return
        self.restarts_done += 1
        rc = RRTConnect(self.problem, self.primitives,
                        RRTConnectSettings(expand_dist=self.expand_dist, connect_start_to_goal=False),
                        rng=self.rng)
        rc._use_goal_members(self.goal_members)
        rc._inputs_checked = True
        rc.start_search()
        if self.informed is not None:
            rc.sampler = self.informed  # the ellipse of the best cost, shrinking with it
        self.restart, self._restart_iterations = rc, 0
        self._take_turns()

    def _restart_step(self) -> None:
        """One iteration of the running restart; at its path (or its limit) seed and go on."""
        rc = self.restart
        assert rc is not None, "a restart runs only in the RESTART phase"
        rc.iterate()
        self._restart_iterations += 1
        if rc.found is None and self._restart_iterations < self.settings.restart_iterations:
            return
        if rc.found is not None:
            path, member = rc.found
            if self.settings.simplify and len(path) > 2:
                path = self._simplify(path, 1)
            star = self._refinement()
            if path_cost(path, self.primitives.distance) < star.best_cost - 1e-12:
                self._seed(star, path, self._member_index(member))
                self.restart_paths_seeded += 1
        self._next_restart()


class AnytimeInformedRRTStar(AnytimeRRTStar):
    """:class:`AnytimeRRTStar` with the Informed RRT* refinement (``informed=True``)."""

    name = "AnytimeInformedRRTstar"

    def __init__(self, problem: PlanningProblem, primitives: Primitives,
                 settings: Optional[AnytimeSettings] = None, rng=None, **overrides):
        preset = (settings or AnytimeSettings()).replace(informed=True)
        super().__init__(problem, primitives, preset, rng, **overrides)
