"""Termination conditions: zero-argument callables that say "stop now" (OMPL's ``ptc``).

A planner never hard-codes when to stop; it receives a :class:`Termination` and evaluates it once at
the top of every loop pass, right after incrementing its iteration counter (so a pass that ends in
``continue`` still counts and no loop can spin forever, the hang aesthetics.md §1 describes).

Conditions that need the planner's state (iterations, best cost, solved) read it from a
:class:`SearchProgress` the planner hands over with :meth:`Termination.start` when ``solve`` begins;
``time_limit`` starts its clock there too. Combine with :func:`any_of` / :func:`all_of` (or ``|`` / ``&``).

Example::

    stop = any_of(iteration_limit(300), time_limit(1.0))
    result = planner.solve(stop)

A planner running in a worker thread is stopped from another thread with a :class:`CancelFlag`
(OMPL's ``PlannerTerminationCondition::terminate()``): the ROS planner nodes plan that way, so Ctrl+C
or a new request ends the running search within one iteration::

    cancel = cancel_flag()
    worker = threading.Thread(target=planner.solve, args=(iteration_limit(300) | cancel,))
    worker.start(); ...; cancel.cancel(); worker.join()
"""
from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass
from typing import Callable, Optional

__all__ = [
    "SearchProgress",
    "Termination",
    "iteration_limit",
    "time_limit",
    "cost_threshold",
    "exact_solution",
    "never",
    "CancelFlag",
    "cancel_flag",
    "any_of",
    "all_of",
    "as_termination",
]


@dataclass
class SearchProgress:
    """What a running planner exposes to its termination condition."""

    iterations: int = 0
    best_cost: float = math.inf
    solved: bool = False
    start_time: float = 0.0

    @property
    def elapsed(self) -> float:
        return time.perf_counter() - self.start_time


class Termination:
    """A stop condition; subclasses implement :meth:`__call__` (and :meth:`start` if stateful)."""

    description = "termination"

    def start(self, progress: SearchProgress) -> None:
        """Called once by the planner when ``solve`` begins."""
        self._progress = progress

    @property
    def progress(self) -> SearchProgress:
        progress = getattr(self, "_progress", None)
        if progress is None:
            raise RuntimeError(f"{self.description}: start(progress) was not called by the planner")
        return progress

    def __call__(self) -> bool:  # pragma: no cover - abstract
        raise NotImplementedError

    def __or__(self, other: "Termination") -> "Termination":
        return any_of(self, other)

    def __and__(self, other: "Termination") -> "Termination":
        return all_of(self, other)

    def __repr__(self) -> str:
        return self.description


class _Function(Termination):
    def __init__(self, predicate: Callable[[SearchProgress], bool], description: str):
        self._predicate = predicate
        self.description = description

    def __call__(self) -> bool:
        return bool(self._predicate(self.progress))


def iteration_limit(max_iterations: int) -> Termination:
    """Stop once the planner has completed ``max_iterations`` loop passes."""
    if max_iterations < 0:
        raise ValueError("max_iterations must be >= 0")
    limit = int(max_iterations)
    return _Function(lambda p: p.iterations >= limit, f"iteration_limit({limit})")


class _TimeLimit(Termination):
    def __init__(self, seconds: float):
        if not seconds >= 0:
            raise ValueError("time limit must be >= 0 seconds")
        self.seconds = float(seconds)
        self.description = f"time_limit({self.seconds:g} s)"
        self._deadline: Optional[float] = None  # perf_counter() value at which the time is up

    def start(self, progress: SearchProgress) -> None:
        super().start(progress)
        self._deadline = time.perf_counter() + self.seconds

    def __call__(self) -> bool:
        if self._deadline is None:  # used stand-alone: the clock starts at the first call
            self._deadline = time.perf_counter() + self.seconds
        return time.perf_counter() >= self._deadline


def time_limit(seconds: float) -> Termination:
    """Stop after ``seconds`` of wall-clock time from the start of ``solve``."""
    return _TimeLimit(seconds)


def cost_threshold(cost: float) -> Termination:
    """Stop once a solution of cost ≤ ``cost`` is known (OMPL's optimisation-objective threshold)."""
    threshold = float(cost)
    return _Function(lambda p: p.solved and p.best_cost <= threshold, f"cost_threshold({threshold:g})")


def exact_solution() -> Termination:
    """Stop at the first exact solution (OMPL ``exactSolnPlannerTerminationCondition``)."""
    return _Function(lambda p: p.solved, "exact_solution()")


def never() -> Termination:
    """Never stop by itself; only useful combined with other conditions."""
    return _Function(lambda p: False, "never()")


class CancelFlag(Termination):
    """Stop once :meth:`cancel` has been called, from any thread.

    The flag is a :class:`threading.Event`, so setting it in one thread and reading it in the
    planner's thread needs no further locking. Once set it stays set: a cancelled search is over
    (a new search gets a new flag).
    """

    description = "cancel_flag()"

    def __init__(self):
        self._event = threading.Event()

    def cancel(self) -> None:
        """Ask the planner to stop at its next termination check."""
        self._event.set()

    @property
    def cancelled(self) -> bool:
        return self._event.is_set()

    def __call__(self) -> bool:
        return self._event.is_set()


def cancel_flag() -> CancelFlag:
    """A condition another thread can trip with ``.cancel()`` (OMPL ``ptc.terminate()``)."""
    return CancelFlag()


class _Combination(Termination):
    def __init__(self, conditions, combine, word: str):
        if not conditions:
            raise ValueError(f"{word} needs at least one condition")
        self.conditions = tuple(as_termination(c) for c in conditions)
        self._combine = combine
        self.description = f"{word}(" + ", ".join(map(repr, self.conditions)) + ")"

    def start(self, progress: SearchProgress) -> None:
        super().start(progress)
        for condition in self.conditions:
            condition.start(progress)

    def __call__(self) -> bool:
        return self._combine(condition() for condition in self.conditions)


def any_of(*conditions) -> Termination:
    """Stop when any condition says stop."""
    return _Combination(conditions, any, "any_of")


def all_of(*conditions) -> Termination:
    """Stop only when every condition says stop."""
    return _Combination(conditions, all, "all_of")


class _Callable(Termination):
    def __init__(self, function: Callable[[], bool]):
        self._function = function
        self.description = getattr(function, "__name__", "callable")

    def __call__(self) -> bool:
        return bool(self._function())


def as_termination(condition: Optional[object]) -> Termination:
    """Accept a :class:`Termination`, a plain zero-argument callable, or ``None`` (an error)."""
    if isinstance(condition, Termination):
        return condition
    if callable(condition):
        return _Callable(condition)
    raise TypeError("a termination condition is required, e.g. iteration_limit(300) | time_limit(1.0)")
