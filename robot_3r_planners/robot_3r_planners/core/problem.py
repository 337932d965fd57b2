"""Planning problem and primitives: the only things a planner knows about the world.

The split follows OMPL's vocabulary:

* :class:`Space` plays the role of a ``StateSpace``: bounds, metric (``distance``), interpolation,
  uniform sampling and the measure (volume) used by the RRT* radius rule. Some coordinates may be
  angles that wrap around (a torus for a 2-link arm, the heading of an R^2 x S^1 body); distance
  and interpolation then take the short way round.
* :class:`Primitives` adds validity: ``is_valid(q)`` (OMPL ``StateValidityChecker``) and
  ``is_motion_valid(a, b)``, which asks the primitives' :class:`MotionValidator` (OMPL's seam
  ``SpaceInformation::setMotionValidator``), with batched variants so that a collision checker that
  checks many configurations at once (the 3R arm's) is called once per edge, or once per *set* of edges.
* :class:`MotionValidator` decides whether the local path between two states is valid, the start
  assumed valid (OMPL ``ompl/base/MotionValidator.h``). The core ships :class:`DiscreteMotionValidator`
  (OMPL ``DiscreteMotionValidator``): the states of :meth:`Space.edges_states` at ``resolution``,
  each checked for validity. A problem with a better edge test brings its own validator (the 3R
  arm's refinement near the clearance margin, ``robot_3r_planners.arm_edges``; the CS460 world's
  grown-footprint test, ``robot_3r_planners.planar.SATMotionValidator``); the planners never know
  which one they have.
* :class:`PlanningProblem` is data only: start, goal, bounds and a goal tolerance.
* :class:`GoalRegion` is the goal as a set of states with a tolerance ball around each (OMPL's
  ``GoalStates``; one state with tolerance 0 is OMPL's ``GoalState``). A query may have several
  goal members, e.g. every collision-free IK branch of one tool position; its distance to a state
  is the distance to the *nearest* member, as ``GoalStates::distanceGoal``.

Nothing here knows about robots, ROS or plotting; ``robot_3r_planners.arm_problem`` binds the arm's
collision checker to these primitives.
"""
from __future__ import annotations

import collections
import functools
import math
from dataclasses import dataclass, field
from typing import Callable, Optional, Sequence, Tuple

import numpy as np

from robot_3r_description import motion

__all__ = [
    "GoalRegion",
    "PlanningProblem",
    "invalid_goal_message",
    "Space",
    "Primitives",
    "MotionValidator",
    "DiscreteMotionValidator",
    "euclidean_space",
    "torus_space",
    "se2_space",
    "make_primitives",
    "unit_ball_volume",
    "bisection_order",
]


def unit_ball_volume(d: int) -> float:
    """Volume ζ_d of the unit d-ball, ζ_d = π^(d/2) / Γ(d/2 + 1)."""
    return math.pi ** (d / 2.0) / math.gamma(d / 2.0 + 1.0)


@functools.lru_cache(maxsize=256)
def bisection_order(n: int) -> np.ndarray:
    """The n states of a discretised edge (index i at t = (i + 1) / n) in the order OMPL's
    ``DiscreteMotionValidator::checkMotion`` visits them: the end first, then the middle of every
    interval not yet split, breadth first (½, then ¼ and ¾, …). Obstacles that block an edge
    usually cover several neighbouring states, so early states of this order find them soonest.
    """
    order = [n - 1]
    intervals = collections.deque([(0, n)])  # step positions: 0 = the start (valid), n = the end
    while intervals:
        lo, hi = intervals.popleft()
        if hi - lo < 2:
            continue
        mid = (lo + hi) // 2
        order.append(mid - 1)
        intervals.append((lo, mid))
        intervals.append((mid, hi))
    result = np.array(order, int)
    result.setflags(write=False)
    return result


def _as_vector(values, name: str, dimension: Optional[int] = None) -> np.ndarray:
    array = np.asarray(values, dtype=float).reshape(-1)
    if dimension is not None and array.shape != (dimension,):
        raise ValueError(f"{name} must have {dimension} values, got {array.size}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {array.tolist()}")
    return array


@dataclass(frozen=True)
class GoalRegion:
    """The goal as K member states, each the centre of a ball of radius ``tolerance`` (OMPL GoalStates).

    A state is in the region when it lies within ``tolerance`` of some member (tolerance 0: it is
    a member). ``names`` label the members in results and logs (e.g. the IK branch names);
    a single member is called ``"goal"``, several ``"goal_0"``, ``"goal_1"``, … by default.
    """

    states: np.ndarray
    names: Tuple[str, ...] = ()
    tolerance: float = 0.0

    def __post_init__(self):
        states = np.array(self.states, dtype=float)  # a copy: it is made read-only below
        if states.ndim == 1:
            states = states[None, :]
        if states.ndim != 2 or len(states) == 0 or states.shape[1] == 0:
            raise ValueError(f"a goal region needs at least one state of shape (d,), "
                             f"got shape {np.shape(self.states)}")
        if not np.all(np.isfinite(states)):
            raise ValueError("goal region states must be finite")
        states.setflags(write=False)
        names = tuple(str(n) for n in self.names) or (
            ("goal",) if len(states) == 1 else tuple(f"goal_{k}" for k in range(len(states))))
        if len(names) != len(states):
            raise ValueError(f"a goal region of {len(states)} states needs {len(states)} names, got {len(names)}")
        if len(set(names)) != len(names):
            raise ValueError(f"goal region names must be distinct, got {list(names)}")
        if not (self.tolerance >= 0.0 and math.isfinite(self.tolerance)):
            raise ValueError("goal tolerance must be a finite value >= 0")
        object.__setattr__(self, "states", states)
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "tolerance", float(self.tolerance))

    @classmethod
    def ball(cls, centre, radius: float, name: str = "goal") -> "GoalRegion":
        """A tolerance ball: every state within ``radius`` of ``centre`` is a goal."""
        return cls(np.asarray(centre, float)[None, :], (name,), radius)

    def __len__(self) -> int:
        return len(self.states)

    @property
    def dimension(self) -> int:
        return self.states.shape[1]

    def member_distances(self, space: "Space", q) -> np.ndarray:
        """Distance from q to every member state, (K,)."""
        return space.distances(self.states, q)

    def nearest(self, space: "Space", q) -> int:
        """Index of the member nearest to q."""
        return int(np.argmin(self.member_distances(space, q)))

    def distance_goal(self, space: "Space", q) -> float:
        """Distance from q to the region: max(0, min_k d(q, g_k) − tolerance) (OMPL ``distanceGoal``).

        A lower bound of the cost of any path from q into the region: the admissible cost-to-go.
        """
        return max(0.0, float(np.min(self.member_distances(space, q))) - self.tolerance)

    def cost_to_go(self, space: "Space", states: np.ndarray) -> np.ndarray:
        """:meth:`distance_goal` of every row of ``states`` (N, d) -> (N,)."""
        states = np.atleast_2d(states)
        nearest = np.min(np.stack([space.distances(states, g) for g in self.states]), axis=0)
        return np.maximum(nearest - self.tolerance, 0.0)

    def reached(self, space: "Space", q) -> int:
        """Index of the (nearest) member whose ball holds q, or -1 (1e-12 slack for tolerance 0)."""
        distances = self.member_distances(space, q)
        k = int(np.argmin(distances))
        return k if distances[k] <= max(self.tolerance, 1e-12) else -1


def invalid_goal_message(region: GoalRegion) -> str:
    """Why a planner refuses a goal whose every member is invalid (one line)."""
    if len(region) == 1:
        return "goal configuration is invalid (in collision or out of bounds)"
    return (f"every goal region member is invalid (in collision or out of bounds): "
            f"{', '.join(region.names)}")


@dataclass(frozen=True)
class PlanningProblem:
    """Start, goal and bounds of one query.

    ``goal_tolerance`` > 0 makes the goal a ball: a tree state within that distance of ``goal``
    counts as reaching it (the path then ends at that state).

    ``goal_region`` (a :class:`GoalRegion`) makes the goal a set of states: build such problems
    with :meth:`with_goal_region`. ``goal`` is then the member nearest to the start, kept so that
    code written for one goal still reads one; the planners use the whole region. Without a
    region, ``goal_region`` is the one-member region {goal} with ``goal_tolerance``.
    """

    start: np.ndarray
    goal: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    goal_tolerance: float = 0.0
    goal_region: Optional[GoalRegion] = None

    def __post_init__(self):
        lower = _as_vector(self.lower, "lower")
        d = lower.size
        upper = _as_vector(self.upper, "upper", d)
        if np.any(upper <= lower):
            raise ValueError("every upper bound must exceed its lower bound")
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)
        object.__setattr__(self, "start", _as_vector(self.start, "start", d))
        object.__setattr__(self, "goal", _as_vector(self.goal, "goal", d))
        if not (self.goal_tolerance >= 0.0 and math.isfinite(self.goal_tolerance)):
            raise ValueError("goal_tolerance must be a finite value >= 0")
        region = self.goal_region
        if region is None:
            region = GoalRegion(self.goal[None, :], ("goal",), self.goal_tolerance)
        else:
            if region.dimension != d:
                raise ValueError(f"goal region states must have {d} values, got {region.dimension}")
            if not np.any(np.all(region.states == self.goal, axis=1)):
                raise ValueError("goal must be one of the goal region's states (use PlanningProblem.with_goal_region)")
            if self.goal_tolerance not in (0.0, region.tolerance):
                raise ValueError("goal_tolerance and the goal region's tolerance differ")
            object.__setattr__(self, "goal_tolerance", region.tolerance)
        object.__setattr__(self, "goal_region", region)

    @classmethod
    def with_goal_region(cls, start, region: GoalRegion, lower, upper) -> "PlanningProblem":
        """A problem whose goal is ``region``; ``goal`` becomes its member nearest to ``start``."""
        start = np.asarray(start, float).reshape(-1)
        if start.shape != (region.dimension,):
            raise ValueError(f"start must have {region.dimension} values, got {start.size}")
        nearest = region.states[int(np.argmin(np.linalg.norm(region.states - start, axis=1)))]
        return cls(start=start, goal=nearest, lower=lower, upper=upper, goal_tolerance=region.tolerance,
                   goal_region=region)

    @property
    def dimension(self) -> int:
        return self.lower.size


class Space:
    """A box of R^d in which selected coordinates are angles that wrap around.

    Parameters
    ----------
    lower, upper:
        Bounds per coordinate. For a wrapped coordinate they are one period, e.g. (-π, π).
    wrapped:
        Boolean mask of the coordinates that wrap (period ``upper - lower``).
    weights:
        Per-coordinate metric weights, distance = ‖w ⊙ Δ‖₂ with Δ the (shortest) difference.
        The default is the plain Euclidean metric.
    """

    def __init__(self, lower, upper, wrapped=None, weights=None):
        self.lower = _as_vector(lower, "lower")
        self.dimension = self.lower.size
        self.upper = _as_vector(upper, "upper", self.dimension)
        if np.any(self.upper <= self.lower):
            raise ValueError("every upper bound must exceed its lower bound")
        self.wrapped = (np.zeros(self.dimension, bool) if wrapped is None
                        else np.asarray(wrapped, bool).reshape(self.dimension))
        self.weights = (np.ones(self.dimension) if weights is None
                        else _as_vector(weights, "weights", self.dimension))
        if np.any(self.weights <= 0):
            raise ValueError("metric weights must be > 0")
        self.period = np.where(self.wrapped, self.upper - self.lower, 0.0)
        self._any_wrapped = bool(self.wrapped.any())
        self._unit_weights = bool(np.all(self.weights == 1.0))

    # -- metric ---------------------------------------------------------------------------------
    @property
    def is_euclidean(self) -> bool:
        """True for a plain box of R^d (no wrapping, unit weights): ellipsoid sampling applies."""
        return not self._any_wrapped and self._unit_weights

    def difference(self, a, b) -> np.ndarray:
        """Shortest coordinate difference b − a (wrapped coordinates go the short way round).

        Works on broadcastable arrays, e.g. ``a`` (N, d) and ``b`` (d,).
        """
        delta = np.asarray(b, float) - np.asarray(a, float)
        if self._any_wrapped:
            period = self.period
            wrapped_delta = delta - period * np.round(delta / np.where(self.wrapped, period, 1.0))
            delta = np.where(self.wrapped, wrapped_delta, delta)
        return delta

    def distance(self, a, b) -> float:
        """Distance between two states."""
        delta = self.difference(a, b)
        if not self._unit_weights:
            delta = delta * self.weights
        return float(math.sqrt(float(np.dot(delta, delta))))

    def distances(self, states: np.ndarray, q) -> np.ndarray:
        """Distances from every row of ``states`` (N, d) to ``q`` (vectorised, for nearest search)."""
        delta = self.difference(states, q)
        if not self._unit_weights:
            delta = delta * self.weights
        return np.sqrt(np.einsum("ij,ij->i", delta, delta))

    def wrap(self, q) -> np.ndarray:
        """Map wrapped coordinates back into [lower, upper)."""
        q = np.asarray(q, float)
        if not self._any_wrapped:
            return q
        shifted = self.lower + np.mod(q - self.lower, np.where(self.wrapped, self.period, 1.0))
        return np.where(self.wrapped, shifted, q)

    def interpolate(self, a, b, t):
        """State at fraction ``t`` ∈ [0, 1] of the way from ``a`` to ``b`` (short way for angles).

        ``t`` may be an array of shape (K,), giving K states (K, d).
        """
        a = np.asarray(a, float)
        delta = self.difference(a, b)
        t = np.asarray(t, float)
        if t.ndim == 0:
            return self.wrap(a + float(t) * delta)
        return self.wrap(a[None, :] + t[:, None] * delta[None, :])

    def steer(self, a, b, max_distance: float) -> np.ndarray:
        """Move from ``a`` toward ``b`` by at most ``max_distance`` (RRT's "extend")."""
        d = self.distance(a, b)
        if d <= max_distance:
            return np.array(b, float, copy=True)
        return self.interpolate(a, b, max_distance / d)

    # -- sampling and measure -------------------------------------------------------------------
    def contains(self, q) -> bool:
        q = np.asarray(q, float)
        return bool(np.all(np.isfinite(q)) and np.all(q >= self.lower) and np.all(q <= self.upper))

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """Uniform sample of the box."""
        return rng.uniform(self.lower, self.upper)

    def sample_many(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return rng.uniform(self.lower, self.upper, size=(int(n), self.dimension))

    def enforce_bounds(self, q) -> np.ndarray:
        """Clip bounded coordinates into the box and wrap the angles (OMPL ``enforceBounds``)."""
        return self.wrap(np.where(self.wrapped, q, np.clip(q, self.lower, self.upper)))

    @property
    def measure(self) -> float:
        """Lebesgue measure μ(X) of the space in metric units (product of weighted side lengths)."""
        return float(np.prod((self.upper - self.lower) * self.weights))

    @property
    def maximum_extent(self) -> float:
        """Largest possible distance between two states (OMPL ``getMaximumExtent``)."""
        sides = np.where(self.wrapped, 0.5, 1.0) * (self.upper - self.lower) * self.weights
        return float(np.linalg.norm(sides))

    def edge_steps(self, starts: np.ndarray, ends: np.ndarray, resolution: float,
                   step_norm: str = "metric") -> np.ndarray:
        """Number of equal steps n per edge so that each step is ≤ ``resolution``: n = max(1, ⌈L / r⌉).

        ``step_norm`` "metric": L measured with :meth:`distance` (OMPL's ``validSegmentCount``);
        "max": L is the largest single-coordinate change (the lab's "radians per cell side length",
        the 3R arm's ``rrts_path_resolution``). :func:`robot_3r_description.motion.edge_steps` on
        this space's differences and weights.
        """
        return motion.edge_steps(self.difference(starts, ends), resolution, step_norm, self.weights)

    def edge_states(self, a, b, resolution: float, step_norm: str = "metric") -> np.ndarray:
        """:meth:`edges_states` of the one edge a → b: its states (n, d), ``a`` excluded, ``b`` included."""
        return self.edges_states(a, b, resolution, step_norm)[0]

    def edges_states(self, starts: np.ndarray, ends: np.ndarray, resolution: float,
                     step_norm: str = "metric"):
        """Discretise many straight local paths at once: (states (Σn, d), n per edge (E,)), edge after edge.

        The project's one discretiser, :func:`robot_3r_description.motion.edges_states` (the world
        checker below the planners uses it too), in this space: differences the short way round,
        states wrapped, steps measured with the space's weights. ``starts`` and ``ends`` are (E, d),
        or one of them (d,) against the other's E rows; edge i gets n_i = :meth:`edge_steps` equal
        steps, its states at t = 1/n_i, 2/n_i, …, 1 (``starts[i]`` excluded: a motion validator
        assumes it valid, as OMPL's does). The motion validators, the re-checks of returned paths
        and the drawing of a path all take their states from there; why the resolution matters is
        in its docstring (LaValle 2006, sec. 5.3.4).
        """
        return motion.edges_states(starts, ends, resolution, step_norm, difference=self.difference,
                                   wrap=self.wrap, weights=self.weights)


def euclidean_space(lower, upper) -> Space:
    """A box of R^d with the Euclidean metric (the 3R arm's joint space: limits ±3.14 rad)."""
    return Space(lower, upper)


def torus_space(dimension: int, lower: float = -math.pi, upper: float = math.pi) -> Space:
    """The flat torus (S^1)^d of d continuous joints, e.g. a 2-link arm without joint limits."""
    return Space(np.full(dimension, lower), np.full(dimension, upper), wrapped=np.ones(dimension, bool))


def se2_space(lower_xy: Sequence[float], upper_xy: Sequence[float], heading_weight: float = 1.0) -> Space:
    """R^2 × S^1 (x, y, θ) of a planar rigid body; θ wraps in [-π, π) with metric weight ``heading_weight``."""
    lower = [lower_xy[0], lower_xy[1], -math.pi]
    upper = [upper_xy[0], upper_xy[1], math.pi]
    return Space(lower, upper, wrapped=[False, False, True], weights=[1.0, 1.0, heading_weight])


class MotionValidator:
    """Decides whether the straight local path between two states is valid (OMPL ``MotionValidator``).

    OMPL separates the two questions a sampling planner asks: is a state valid
    (``StateValidityChecker``), and is the motion between two states valid (``MotionValidator``,
    installed with ``SpaceInformation::setMotionValidator``; ``ompl/base/MotionValidator.h``). The
    second is where a problem can do better than checking states: refine near obstacles (the 3R
    arm), or grow the robot so that checked states cover the motion between them (CS460).

    A validator is handed to :class:`Primitives` (``motion_validator=``) and called with them, so it
    reads the space, the resolution and the state checker from there and keeps no reference back.
    Subclasses implement :meth:`motions_valid`; :meth:`motion_states_valid` has a default.
    """

    def motions_valid(self, primitives: "Primitives", starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """bool (E,): whether starts[i] → ends[i] is valid; both (E, d), E ≥ 1, starts assumed valid.

        A validator that checks states without ``primitives.valid`` reports how many with
        ``primitives.count_state_checks`` (the counters of a plan result).
        """
        raise NotImplementedError

    def motion_states_valid(self, primitives: "Primitives", states: np.ndarray) -> np.ndarray:
        """bool (N,): states a motion passes through that is not a straight edge (a car's simulated arc),
        checked as this validator checks the inside of an edge. Default: plain state validity."""
        return primitives.valid(states)


@dataclass(frozen=True)
class DiscreteMotionValidator(MotionValidator):
    """The core's validator: the edge's :meth:`Space.edges_states` at ``primitives.resolution``, all valid.

    OMPL's ``DiscreteMotionValidator`` checks the same states (n = ⌈L / longest valid segment⌉
    equal steps, start excluded), one by one; here every state of every edge of a call goes to the
    checker in one batched ``valid`` call. A free edge is only as sure as its resolution: see
    :meth:`Space.edges_states`.
    """

    def motions_valid(self, primitives: "Primitives", starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        states, counts = primitives.space.edges_states(starts, ends, primitives.resolution, primitives.step_norm)
        ok = primitives.valid(states)
        return np.logical_and.reduceat(ok, np.cumsum(counts) - counts)


@dataclass
class Primitives:
    """The callbacks a planner uses, with counters of the collision checks it made.

    Build it with :func:`make_primitives`. ``valid_batch(Q (N, d)) -> bool (N,)`` is the one
    validity callback; edges go to ``motion_validator`` (default :class:`DiscreteMotionValidator`),
    which is handed whole edges, or several edges, at once. Everything is fixed at construction:
    to change the space or the validator, build new primitives.
    """

    space: Space
    valid_batch: Callable[[np.ndarray], np.ndarray]
    #: longest step between two checked states of an edge, measured with ``step_norm``
    resolution: float = 0.1
    #: how the step length of an edge check is measured: "metric" or "max" (see Space.edge_steps)
    step_norm: str = "metric"
    #: number of states handed to the validity checker
    state_checks: int = field(default=0)
    #: number of local paths (edges) checked
    motion_checks: int = field(default=0)
    #: decides the edges (OMPL ``setMotionValidator``)
    motion_validator: MotionValidator = field(default_factory=DiscreteMotionValidator)

    @property
    def dimension(self) -> int:
        return self.space.dimension

    # -- metric passthroughs (planners call these, not the space directly) ----------------------
    def sample(self, rng: np.random.Generator) -> np.ndarray:
        return self.space.sample(rng)

    def distance(self, a, b) -> float:
        return self.space.distance(a, b)

    def distances(self, states, q) -> np.ndarray:
        return self.space.distances(states, q)

    def interpolate(self, a, b, t):
        return self.space.interpolate(a, b, t)

    def steer(self, a, b, max_distance: float) -> np.ndarray:
        return self.space.steer(a, b, max_distance)

    # -- validity --------------------------------------------------------------------------------
    def valid(self, states: np.ndarray) -> np.ndarray:
        """Batched state validity, bounds included."""
        states = np.atleast_2d(np.asarray(states, float))
        self.state_checks += len(states)
        inside = self.inside(states)
        result = np.zeros(len(states), bool)
        if inside.any():
            result[inside] = np.asarray(self.valid_batch(states[inside]), bool).reshape(-1)
        return result

    def inside(self, states: np.ndarray) -> np.ndarray:
        """bool (N,): states (N, d) inside the space's bounds (no checker call, nothing counted)."""
        return np.all((states >= self.space.lower) & (states <= self.space.upper), axis=1)

    def count_state_checks(self, n: int) -> None:
        """Add ``n`` states that a motion validator checked without :meth:`valid`."""
        self.state_checks += int(n)

    def is_valid(self, q) -> bool:
        return bool(self.valid(np.asarray(q, float)[None, :])[0])

    def is_motion_valid(self, a, b, probe: int = 0) -> bool:
        """Local path a → b, asked of the motion validator (``a`` is assumed valid); ``probe``: see
        :meth:`motions_valid`."""
        return bool(self.motions_valid(a, b, probe)[0])

    def edge_states(self, a, b) -> np.ndarray:
        """The states the discrete check visits along a → b (``a`` excluded, ``b`` included)."""
        return self.space.edge_states(a, b, self.resolution, self.step_norm)

    def motions_valid(self, starts: np.ndarray, ends: np.ndarray, probe: int = 0) -> np.ndarray:
        """Several edges in one validator call: result[i] tells whether starts[i] → ends[i] is free.

        One start (or end) against several ends (or starts) broadcasts. ``probe`` > 0 first asks
        :meth:`probe_motions` (one batched state check of a few states per edge); only the edges
        it does not reject go to the motion validator. The answers are the same, since the
        validator checks those states too; the cost is lower when many edges are blocked.
        """
        starts = np.atleast_2d(np.asarray(starts, float))
        ends = np.atleast_2d(np.asarray(ends, float))
        if len(starts) == 0 or len(ends) == 0:
            return np.zeros(0, bool)
        starts, ends = np.broadcast_arrays(starts, ends)
        self.motion_checks += len(starts)
        if probe <= 0:
            return np.asarray(self.motion_validator.motions_valid(self, starts, ends), bool)
        ok = self.probe_motions(starts, ends, probe)
        if ok.any():
            ok[ok] = np.asarray(self.motion_validator.motions_valid(self, starts[ok], ends[ok]), bool)
        return ok

    def probe_motions(self, starts: np.ndarray, ends: np.ndarray, probe: int) -> np.ndarray:
        """bool (E,): False for an edge one of whose first ``probe`` states in :func:`bisection_order`
        is invalid (the edge is blocked), True otherwise (not decided: ask the motion validator).

        Why: the checker is batched, so it cannot stop at an edge's first invalid state as OMPL's
        per-state ``DiscreteMotionValidator`` does; a checker call costs a fixed overhead plus a
        share per state, so checking a long blocked edge whole wastes most of its states. One call
        on the end, the middle and the quarter points (``probe`` 4) finds most blocked edges; the
        full check then runs only on the others. Edges of at most ``probe`` states are not probed
        (the validator checks them whole at the same price). The probed states are states the
        validator checks (:meth:`Space.edges_states` at this resolution), so a valid edge is never
        rejected; a validator that looks between those states can still reject the rest.
        """
        starts, ends = np.broadcast_arrays(np.atleast_2d(np.asarray(starts, float)),
                                           np.atleast_2d(np.asarray(ends, float)))
        ok = np.ones(len(starts), bool)
        delta = self.space.difference(starts, ends)
        counts = motion.edge_steps(delta, self.resolution, self.step_norm, self.space.weights)
        probed = np.flatnonzero(counts > probe)
        if probed.size == 0:
            return ok
        if probed.size == 1:  # the common case (one EXTEND): no gathering
            k = int(probed[0])
            n = int(counts[k])
            t = (bisection_order(n)[:probe] + 1) / n
            states = self.space.wrap(starts[k] + t[:, None] * delta[k])
            ok[k] = bool(self.valid(states).all())
            return ok
        t = np.concatenate([(bisection_order(int(n))[:probe] + 1) / n for n in counts[probed].tolist()])
        owner = np.repeat(probed, probe)
        states = self.space.wrap(starts[owner] + t[:, None] * delta[owner])
        free = self.valid(states)
        ok[probed] = np.logical_and.reduceat(free, np.arange(0, free.size, probe))
        return ok

    def motion_states_valid(self, states: np.ndarray) -> np.ndarray:
        """States along a motion that is not a straight edge, checked as the validator checks edges."""
        return np.asarray(self.motion_validator.motion_states_valid(self, np.atleast_2d(np.asarray(states, float))),
                          bool)

    def path_valid(self, path: np.ndarray) -> bool:
        """Every state and every edge of a path (K, d) is valid at this resolution."""
        path = np.atleast_2d(path)
        if not self.is_valid(path[0]):
            return False
        if len(path) == 1:
            return True
        return bool(np.all(self.motions_valid(path[:-1], path[1:])))

    def reset_counters(self) -> None:
        self.state_checks = 0
        self.motion_checks = 0


def make_primitives(space: Space, is_valid: Optional[Callable[[np.ndarray], bool]] = None,
                    valid_batch: Optional[Callable[[np.ndarray], np.ndarray]] = None,
                    resolution: float = 0.1, step_norm: str = "metric",
                    motion_validator: Optional[MotionValidator] = None) -> Primitives:
    """Bundle a space with a validity checker and a motion validator.

    Give ``valid_batch(Q) -> bool (N,)`` when the checker is vectorised (preferred), else
    ``is_valid(q) -> bool``; with neither, every state inside the bounds is free.
    ``resolution`` is the longest step between two checked states of an edge, in metric units
    (``step_norm`` "metric") or per coordinate (``step_norm`` "max"). ``motion_validator``
    defaults to :class:`DiscreteMotionValidator`.
    """
    if step_norm not in ("metric", "max"):
        raise ValueError(f"step_norm must be 'metric' or 'max', got {step_norm!r}")
    if not (resolution > 0 and math.isfinite(resolution)):
        raise ValueError(f"resolution must be > 0, got {resolution}")
    if motion_validator is not None and not isinstance(motion_validator, MotionValidator):
        raise TypeError(f"motion_validator must be a MotionValidator, got {type(motion_validator).__name__}")
    if valid_batch is None:
        if is_valid is None:
            def valid_batch(states):
                return np.ones(len(states), bool)
        else:
            point_check = is_valid

            def valid_batch(states):
                return np.fromiter((bool(point_check(q)) for q in states), bool, len(states))
    return Primitives(space=space, valid_batch=valid_batch, resolution=float(resolution), step_norm=step_norm,
                      motion_validator=motion_validator or DiscreteMotionValidator())
