"""The planner base (OMPL ``base::Planner``) and the multi-attempt policy.

Every planner of the core is a :class:`Planner`. The base owns what all of them share, in OMPL's
vocabulary:

* the constructor: problem, primitives, settings (a frozen dataclass, overridden by keyword),
  ``rng`` = ``numpy.random.default_rng(rng)`` (a seed, a Generator or None: every random choice
  is drawn from it);
* :meth:`setup`: settings derived from the problem when not given (e.g. :func:`default_range`);
* :meth:`clear`: forget the search (a fresh tree/roadmap, the same settings and rng);
* :meth:`solve` (termination): the template every planner runs,

  1. start and goal checks (once per search): an invalid start or an all-invalid goal region is
     ``INVALID_START`` / ``INVALID_GOAL``; invalid members of a region are dropped;
  2. ``start_search()``: the planner's first move (roots, a straight start → goal try);
  3. until the planner is done (:meth:`stop_reason`) or ``termination()`` says stop: count the
     iteration, ``iterate()``, ``update_best()``; an improvement is recorded (first solution,
     ``progress``) and handed to ``improved_solution()``;
  4. the :class:`PlanResult`: status, path, cost, counters of the checker and of the search.

A planner implements only its own steps: ``clear``, ``start_search``, ``iterate``,
``update_best``, ``solution`` and ``graph_size`` (and ``stop_reason`` if it keeps improving after
the first path). ``solve`` may be called again to continue the same search.

:class:`PlanningAttempts` is the lab's repeated-attempts policy (``max_planning_attempts``,
``stop_if_plan_found``): the planner nodes step it one attempt at a time, :meth:`PlanningAttempts.run`
runs it in one call.
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Callable, List, Optional, Tuple

import numpy as np

from .problem import GoalRegion, PlanningProblem, Primitives, invalid_goal_message
from .result import PlanResult, Status
from .termination import SearchProgress, Termination, as_termination

__all__ = ["default_range", "Planner", "PlanningAttempts"]

#: the range of the RRT family as a fraction of the space's maximum extent (OMPL
#: ``SelfConfig::configurePlannerRange``: ``getMaximumExtent() * 0.2``)
RANGE_FRACTION = 0.2


def default_range(space) -> float:
    """Steer range η when none is given: 0.2 × the space's maximum extent (OMPL's default).

    For the 3R arm (±3.14 rad per joint) that is 0.2 · √3 · 6.28 = 2.175 rad. It depends on the
    space only, never on a scene.
    """
    return RANGE_FRACTION * space.maximum_extent


class Planner:
    """Base of the core's planners; see the module docstring for the ``solve`` template."""

    #: name in results and logs (OMPL ``getName``)
    name = "Planner"
    #: the frozen settings dataclass of the planner (it has ``replace(**changes)``)
    settings_type: type  # set by every subclass

    def __init__(self, problem: PlanningProblem, primitives: Primitives, settings=None, rng=None, **overrides):
        if problem.dimension != primitives.dimension:
            raise ValueError("problem and primitives have different dimensions")
        self.problem = problem
        self.primitives = primitives
        self.settings = (settings or self.settings_type()).replace(**overrides)
        self.rng = np.random.default_rng(rng)
        self.setup()
        self.clear()

    # -- OMPL's life cycle -------------------------------------------------------------------------
    def setup(self) -> None:
        """Derive what the settings leave open from the space and the problem (OMPL ``setup``)."""

    def clear(self) -> None:
        """Forget the search: ``solve`` starts from scratch (settings and rng stay).

        Subclasses build their tree or roadmap and call this.
        """
        self.best_cost = math.inf
        self.rewires = 0
        self.total_iterations = 0
        self._inputs_checked = False
        self._use_goal_members(np.arange(len(self.goal_region)))

    @property
    def goal_region(self) -> GoalRegion:
        """The problem's goal region; ``PlanningProblem`` always fills it ({goal} when none was given)."""
        region = self.problem.goal_region
        assert region is not None, "PlanningProblem.__post_init__ sets goal_region"
        return region

    def _use_goal_members(self, members) -> None:
        """Plan towards these members of the goal region (the valid ones, once checked)."""
        self.goal_members = np.asarray(members, int)  # indices into problem.goal_region
        self.goals = self.goal_region.states[self.goal_members]  # (K, d)

    def resolved_settings(self):
        """The settings in use: every setting left at None replaced by the value :meth:`setup`
        derived for it (an attribute of the same name), e.g. ``expand_dist`` = 0.2 × extent."""
        derived = {f.name: getattr(self, f.name) for f in dataclasses.fields(self.settings)
                   if getattr(self.settings, f.name) is None and hasattr(self, f.name)}
        return dataclasses.replace(self.settings, **derived)

    # -- the planner's own steps (overridden) ------------------------------------------------------
    def start_search(self) -> None:
        """Once per search, after the start and goal checks (e.g. roots, a direct start → goal try)."""

    def iterate(self) -> Optional[bool]:  # pragma: no cover - abstract
        """One iteration of the planner's loop; the template ignores a returned value (RRT's: goal reached)."""
        raise NotImplementedError

    def update_best(self) -> bool:  # pragma: no cover - abstract
        """Bring ``best_cost`` up to date; True if it improved."""
        raise NotImplementedError

    def improved_solution(self) -> None:
        """Called after every improvement of ``best_cost`` (e.g. pruning)."""

    def solution(self) -> Optional[Tuple[np.ndarray, float, int]]:  # pragma: no cover - abstract
        """(path start … goal, its cost, index in ``problem.goal_region`` of the member reached), or None."""
        raise NotImplementedError

    def graph_size(self) -> Tuple[int, int]:  # pragma: no cover - abstract
        """(states, motions) of the tree or roadmap (OMPL's ``graph states`` / ``graph motions``)."""
        raise NotImplementedError

    def stop_reason(self, progress: SearchProgress) -> Optional[str]:
        """None to go on; a (possibly empty) message to end the search. Default: at the first path."""
        return "" if progress.solved else None

    # -- the template --------------------------------------------------------------------------------
    def _check_inputs(self) -> Optional[Tuple[Status, str]]:
        """Step 1: the start must be valid and so must one goal member (the others are dropped).

        Start and members go to the checker in one batched call (a call has a fixed overhead).
        """
        valid = self.primitives.valid(np.vstack([self.problem.start[None, :], self.goals]))
        if not valid[0]:
            return Status.INVALID_START, "start configuration is invalid (in collision or out of bounds)"
        members_valid = valid[1:]
        if not members_valid.any():
            return Status.INVALID_GOAL, invalid_goal_message(self.goal_region)
        if not members_valid.all():
            self._use_goal_members(self.goal_members[members_valid])
        return None

    def solve(self, termination: Termination) -> PlanResult:
        """Search until the planner is done or ``termination`` says stop; see the module docstring."""
        termination = as_termination(termination)
        start_time = time.perf_counter()
        progress = SearchProgress(start_time=start_time, best_cost=self.best_cost,
                                  solved=math.isfinite(self.best_cost))
        termination.start(progress)
        counters = (self.primitives.state_checks, self.primitives.motion_checks, self.rewires)
        result = PlanResult(status=Status.TIMEOUT, planner=self.name)
        message = None
        if not self._inputs_checked:
            refused = self._check_inputs()
            if refused is not None:
                return self._finish(result, refused[0], refused[1], progress, counters)
            self._inputs_checked = True
            self.start_search()
            self._record(result, progress)
        while True:
            message = self.stop_reason(progress)
            if message is not None or termination():
                break
            progress.iterations += 1  # before anything that can end the pass early
            self.iterate()
            self._record(result, progress)
        self.total_iterations += progress.iterations
        status = Status.EXACT_SOLUTION if progress.solved else Status.TIMEOUT
        return self._finish(result, status, message, progress, counters)

    def _record(self, result: PlanResult, progress: SearchProgress) -> None:
        """After a step: note an improvement of the best cost (first solution, progress)."""
        if not self.update_best():
            return
        now = time.perf_counter() - progress.start_time
        if not progress.solved:
            progress.solved = True
            result.time_first_solution = now
            result.iterations_first_solution = progress.iterations
            result.cost_first_solution = self.best_cost
        progress.best_cost = self.best_cost
        result.progress.append((now, progress.iterations, self.best_cost))
        self.improved_solution()

    def _finish(self, result: PlanResult, status: Status, message: Optional[str], progress: SearchProgress,
                counters) -> PlanResult:
        """Step 4: fill the result."""
        result.status = status
        result.time = time.perf_counter() - progress.start_time
        result.iterations = progress.iterations
        result.graph_states, result.graph_motions = self.graph_size()
        result.state_checks = self.primitives.state_checks - counters[0]
        result.motion_checks = self.primitives.motion_checks - counters[1]
        result.rewires = self.rewires - counters[2]
        if status is Status.EXACT_SOLUTION:
            found = self.solution()
            assert found is not None, "an exact solution has a path"
            result.path, result.cost, result.goal_index = found
            result.goal_name = self.goal_region.names[result.goal_index]
            if not result.progress or result.progress[-1][1] != progress.iterations:
                result.progress.append((result.time, progress.iterations, self.best_cost))
        result.message = message or ("solved" if status is Status.EXACT_SOLUTION
                                     else f"no solution before the termination condition ({status.value})")
        return result


@dataclass
class PlanningAttempts:
    """The lab's attempt policy: plan again (a fresh search) after a failed attempt.

    Attempts go on until ``max_attempts`` were made, or a path was found and ``stop_if_plan_found``,
    or the best path costs ``lower_bound`` (the straight-line distance c_min: no attempt can do
    better). A caller steps it (:meth:`begin`, a planner's ``solve``, :meth:`record`, :attr:`done`),
    as the planner nodes do between executor ticks, or calls :meth:`run`.
    """

    max_attempts: int
    stop_if_plan_found: bool = True
    lower_bound: float = 0.0
    attempt: int = 0
    results: List[PlanResult] = field(default_factory=list)
    first: Optional[PlanResult] = None
    best: Optional[PlanResult] = None

    def __post_init__(self):
        if self.max_attempts < 1:
            raise ValueError(f"max_attempts must be >= 1, got {self.max_attempts}")

    def begin(self) -> int:
        """Start the next attempt; returns its number (1 …)."""
        self.attempt += 1
        return self.attempt

    def record(self, result: PlanResult) -> bool:
        """Note an attempt's result; True if it is the new best path."""
        self.results.append(result)
        if not result.solved:
            return False
        if self.first is None:
            self.first = result
        improved = self.best is None or result.cost < self.best.cost - 1e-12
        if improved:
            self.best = result
        return improved

    @property
    def optimal(self) -> bool:
        """The best path costs the lower bound: no further attempt can improve it."""
        return self.best is not None and self.best.cost <= self.lower_bound * (1.0 + 1e-9) + 1e-12

    @property
    def done(self) -> bool:
        return ((self.best is not None and self.stop_if_plan_found) or self.optimal
                or self.attempt >= self.max_attempts)

    def run(self, make_planner: Callable[[int], Planner],
            termination: Callable[[], Termination]) -> Optional[PlanResult]:
        """All attempts in one call: ``make_planner(attempt)`` each time, a fresh ``termination()``.

        Returns the best result (None when no attempt found a path).
        """
        while not self.done:
            attempt = self.begin()
            self.record(make_planner(attempt).solve(termination()))
        return self.best
