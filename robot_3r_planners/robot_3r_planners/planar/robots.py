"""The assignment's robots: freeBody (R^2 x S^1), the planar 2-link arm (the torus S^1 x S^1), the car.

Each robot is a C-space (a core :class:`~robot_3r_planners.core.Space`: metric, wrapping,
interpolation, sampling) and a footprint made of rectangles, so that the core's planners and the
batched SAT of :mod:`.sat` can work on it.
"""

from __future__ import annotations

import math

import numpy as np

from ..core import Space, se2_space, torus_space
from .world import WORLD_SIZE, rectangle_corners

#: freeBody and car footprint (length along the heading, width across it), metres.
BODY_SIZE = (0.5, 0.3)
#: Planar arm: base position, link lengths (m) and the width of the rectangles that model the links.
ARM_BASE = (10.0, 10.0)
ARM_LINK_LENGTHS = (2.0, 1.5)
ARM_LINK_WIDTH = 0.1
#: Car: distance from the rear axle (the bicycle model's reference point) to the front axle, and how
#: far the body reaches behind the rear axle.  The body is BODY_SIZE long, so the front overhang is
#: 0.5 - 0.4 - 0.05 = 0.05 m.
CAR_WHEELBASE = 0.4
CAR_REAR_OVERHANG = 0.05
#: Weight of the heading in the freeBody / car metric: the report weighs orientation half as much as
#: position ("we also weigh the orientation to have half the importance of position").
ANGLE_WEIGHT = 0.5

ROBOT_NAMES = ("freeBody", "arm", "car")
#: Configuration values each robot takes on the command line (the report's formats).
CONFIG_LABELS = {
    "freeBody": ("x", "y", "theta"),
    "arm": ("theta1", "theta2"),
    "car": ("x", "y", "theta", "steering"),
}


def wrap_angle(angle):
    """Map angles (any shape) to [-pi, pi): ``(a + pi) mod 2 pi - pi``, the report's wrapping rule."""
    return np.mod(np.asarray(angle, dtype=float) + math.pi, 2.0 * math.pi) - math.pi


class Robot:
    """A robot of the assignment: its C-space (a core ``Space``), metric and footprint (rectangles).

    The metric, interpolation, wrapping and sampling are those of ``self.space``
    (``robot_3r_planners.core.Space``), so the planners of the core and these scripts agree on them.
    Subclasses define ``footprint(Q) -> (centres (N, K, 2), angles (N, K), halves (K, 2))``.
    """

    name = ""
    labels: tuple[str, ...] = ()
    #: Default edge-check resolution (metric units) and steer step.
    default_resolution = 0.05
    default_step_size = 1.0
    space: Space

    @property
    def dim(self) -> int:
        return len(self.labels)

    # configuration space (delegated to the core's Space)
    def canonical(self, q) -> np.ndarray:
        """Wrap the angular coordinates into [-pi, pi)."""
        return self.space.wrap(np.asarray(q, dtype=float))

    def difference(self, q_from, q_to) -> np.ndarray:
        """Shortest displacement from ``q_from`` to ``q_to`` (angles the short way round); broadcasts."""
        return self.space.difference(q_from, q_to)

    def distance(self, q_a, q_b):
        """Metric ``||w * difference||_2`` (the core Space's), broadcasting over leading axes."""
        delta = self.difference(q_a, q_b) * self.space.weights
        return np.sqrt(np.sum(delta * delta, axis=-1))

    def interpolate(self, q_from, q_to, t) -> np.ndarray:
        """Configurations at fractions ``t`` (K,) along the shortest way, shape (K, d)."""
        return self.space.interpolate(np.asarray(q_from, dtype=float), np.asarray(q_to, dtype=float), np.asarray(t, dtype=float).reshape(-1))

    def lower(self) -> np.ndarray:
        return self.space.lower

    def upper(self) -> np.ndarray:
        return self.space.upper

    def sample(self, rng: np.random.Generator, n: int | None = None):
        """Uniform samples of the C-space box (one (d,) or (n, d))."""
        return self.space.sample(rng) if n is None else self.space.sample_many(rng, n)

    def in_bounds(self, Q) -> np.ndarray:
        """Inside the C-space box (for freeBody and car: the reference point inside the world)."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        return np.all(np.isfinite(Q) & (Q >= self.space.lower) & (Q <= self.space.upper), axis=1)

    @property
    def point_speed_bound(self) -> float:
        """L: no point of the robot moves more than L * d(q, q') between configurations q, q' on a
        straight C-space motion (a Lipschitz constant of the footprint in the metric, m per unit)."""
        raise NotImplementedError

    def footprint_cs(self, Q):
        """The robot's rectangles at configurations Q (N, d) as arrays (N, K): centre x, centre y,
        cos and sin of the rectangle's angle (half sizes in ``self.halves`` (K, 2))."""
        raise NotImplementedError

    def footprint(self, Q):
        """Centres (N, K, 2), angles (N, K) and half sizes (K, 2) of the robot's rectangles."""
        cx, cy, c, s = self.footprint_cs(np.atleast_2d(np.asarray(Q, dtype=float)))
        return np.stack([cx, cy], axis=-1), np.arctan2(s, c), self.halves

    def footprint_corners(self, q) -> list[np.ndarray]:
        """Corner arrays (4, 2) of the robot's rectangles at one configuration (for drawing)."""
        centres, angles, halves = self.footprint(np.atleast_2d(q))
        return [rectangle_corners(c[0], c[1], a, 2 * h[0], 2 * h[1]) for c, a, h in zip(centres[0], angles[0], halves)]


class FreeBody(Robot):
    """The 0.5 m x 0.3 m rectangle that translates and rotates freely: q = (x, y, theta), R^2 x S^1.

    Metric: d = sqrt(dx^2 + dy^2 + (ANGLE_WEIGHT * wrap(dtheta))^2), Euclidean position plus the
    wrapped angle weighted by one half (the report gives orientation half the importance of position;
    it added the two terms, we combine them as a weighted Euclidean norm, so that the PRM's KD-tree
    finds exactly the metric's nearest neighbours).
    Bounds: the centre (x, y) lies in the world square; the body may overhang the border, so the
    report's start (0, 0, 0) is valid.
    """

    name = "freeBody"
    labels = CONFIG_LABELS["freeBody"]
    default_resolution = 0.05
    default_step_size = 2.0

    def __init__(self, size=BODY_SIZE):
        self.size = tuple(size)
        self.halves = 0.5 * np.array([self.size], dtype=float)
        self.space = se2_space((0.0, 0.0), (WORLD_SIZE, WORLD_SIZE), heading_weight=ANGLE_WEIGHT)

    @property
    def point_speed_bound(self) -> float:
        """A body point at radius rho <= rho_max from the centre moves |dp| + rho_max |dtheta|; with
        |dp|^2 + (w dtheta)^2 <= d^2 the largest value is d sqrt(1 + (rho_max / w)^2) (Cauchy-Schwarz)."""
        rho = math.hypot(*self.size) / 2.0
        return math.sqrt(1.0 + (rho / ANGLE_WEIGHT) ** 2)

    def footprint_cs(self, Q):
        heading = Q[:, 2:3]
        return Q[:, 0:1], Q[:, 1:2], np.cos(heading), np.sin(heading)


class Arm(Robot):
    """Planar 2-link arm based at ARM_BASE, q = (theta1, theta2) on the torus S^1 x S^1.

    theta1 is link 1's angle from the x axis, theta2 link 2's angle relative to link 1 (forward
    kinematics: elbow = base + l1 (cos t1, sin t1), tip = elbow + l2 (cos(t1 + t2), sin(t1 + t2))).
    Metric: d = sqrt(wrap(dt1)^2 + wrap(dt2)^2), the report's angular distance on the torus; motions go
    the short way round.  Links are rectangles of their length and ARM_LINK_WIDTH.
    """

    name = "arm"
    labels = CONFIG_LABELS["arm"]
    default_resolution = 0.02
    default_step_size = 0.5

    def __init__(self, base=ARM_BASE, link_lengths=ARM_LINK_LENGTHS, link_width=ARM_LINK_WIDTH):
        self.base = np.asarray(base, dtype=float)
        self.link_lengths = tuple(float(v) for v in link_lengths)
        self.halves = 0.5 * np.array([[length, link_width] for length in self.link_lengths])
        self.space = torus_space(2)
        l1, l2 = self.link_lengths
        # Absolute link angles (t1, t1 + t2) = q @ _to_absolute; link centres: base + cos/sin of the
        # absolute angles @ _centre_lever (link 1 centre at l1/2, link 2 centre at l1 + l2/2).
        self._to_absolute = np.array([[1.0, 1.0], [0.0, 1.0]])
        self._centre_lever = np.array([[0.5 * l1, l1], [0.0, 0.5 * l2]])

    @property
    def reach(self) -> float:
        return sum(self.link_lengths)

    @property
    def point_speed_bound(self) -> float:
        """A point of link 2 at distance <= R = sqrt(l2^2 + (w/2)^2) from the elbow moves at most
        l1 |dt1| + R |dt1 + dt2| = |((l1 + R), R) . (dt1, dt2)| <= sqrt((l1 + R)^2 + R^2) d (Cauchy-Schwarz);
        link 1's points move less."""
        l1 = self.link_lengths[0]
        r = math.hypot(self.link_lengths[1], self.halves[1, 1])
        return math.sqrt((l1 + r) ** 2 + r ** 2)

    def joints(self, Q) -> np.ndarray:
        """Base, elbow and tip positions, shape (N, 3, 2)."""
        Q = np.atleast_2d(Q)
        l1, l2 = self.link_lengths
        a1, a12 = Q[:, 0], Q[:, 0] + Q[:, 1]
        elbow = self.base + l1 * np.stack([np.cos(a1), np.sin(a1)], axis=1)
        tip = elbow + l2 * np.stack([np.cos(a12), np.sin(a12)], axis=1)
        return np.stack([np.broadcast_to(self.base, elbow.shape), elbow, tip], axis=1)

    def footprint_cs(self, Q):
        absolute = Q @ self._to_absolute
        c, s = np.cos(absolute), np.sin(absolute)
        return self.base[0] + c @ self._centre_lever, self.base[1] + s @ self._centre_lever, c, s


class Car(Robot):
    """The rectangle as a car: state (x, y, theta, steering) with (x, y) the rear-axle midpoint.

    Kinematic bicycle model (LaValle, *Planning Algorithms* 2006, sec. 13.1.2.1, the simple car;
    Rajamani, *Vehicle Dynamics and Control* 2012, sec. 2.2):
        dx/dt = v cos(theta),  dy/dt = v sin(theta),  dtheta/dt = (v / L) tan(phi)
    with speed v, steering angle phi (|phi| <= max_steering) and wheelbase L = CAR_WHEELBASE.  The
    steering is the control held along the motion that reached the state; the metric is freeBody's on
    (x, y, theta), the steering counts only with the tiny weight STEERING_WEIGHT (the space needs a
    positive weight).
    """

    name = "car"
    labels = CONFIG_LABELS["car"]
    default_resolution = 0.05
    default_step_size = 1.0
    STEERING_WEIGHT = 1e-3

    def __init__(self, max_steering=0.6, speed=1.0, size=BODY_SIZE, wheelbase=CAR_WHEELBASE):
        self.size = tuple(size)
        self.halves = 0.5 * np.array([self.size], dtype=float)
        self.max_steering = float(max_steering)
        self.speed = float(speed)
        self.wheelbase = float(wheelbase)
        # The body centre is ahead of the rear axle by half the length minus the rear overhang.
        self.centre_offset = 0.5 * self.size[0] - CAR_REAR_OVERHANG
        self.space = Space([0.0, 0.0, -math.pi, -self.max_steering], [WORLD_SIZE, WORLD_SIZE, math.pi, self.max_steering],
                           wrapped=[False, False, True, False], weights=[1.0, 1.0, ANGLE_WEIGHT, self.STEERING_WEIGHT])

    @property
    def point_speed_bound(self) -> float:
        """Per metre driven a body point at distance <= rho from the rear axle moves at most
        1 + rho kappa_max (translation plus rotation, kappa_max = tan(phi_max) / L)."""
        rho = math.hypot(self.size[0] - CAR_REAR_OVERHANG, self.size[1] / 2.0)
        return 1.0 + rho * math.tan(self.max_steering) / self.wheelbase

    @property
    def min_turning_radius(self) -> float:
        """R = L / tan(phi_max), the tightest circle the rear axle can drive."""
        return self.wheelbase / math.tan(self.max_steering)

    def position_heading_error(self, Q, goal):
        """Distance of the rear axle from the goal position and absolute wrapped heading error."""
        Q = np.atleast_2d(Q)
        return np.hypot(Q[:, 0] - goal[0], Q[:, 1] - goal[1]), np.abs(wrap_angle(Q[:, 2] - goal[2]))

    def footprint_cs(self, Q):
        heading = Q[:, 2:3]
        c, s = np.cos(heading), np.sin(heading)
        return Q[:, 0:1] + self.centre_offset * c, Q[:, 1:2] + self.centre_offset * s, c, s

    def simulate(self, state, speeds, steerings, duration: float, dt: float) -> np.ndarray:
        """Forward-simulate constant controls (one per row of speeds/steerings) from ``state``.

        Returns (C, K + 1, 4) states at t = 0, dt, ..., duration.  With v and phi constant the bicycle
        model integrates in closed form, a circular arc of curvature kappa = tan(phi) / L (or a straight
        line when phi = 0):
            theta(t) = theta0 + v kappa t
            x(t) = x0 + (sin theta(t) - sin theta0) / kappa,   y(t) = y0 - (cos theta(t) - cos theta0) / kappa
        so the samples carry no integration drift whatever ``dt`` is.
        """
        state = np.asarray(state, dtype=float)
        speeds = np.asarray(speeds, dtype=float).reshape(-1, 1)
        steerings = np.asarray(steerings, dtype=float).reshape(-1, 1)
        steps = max(1, int(math.ceil(duration / dt - 1e-9)))
        t = np.linspace(0.0, duration, steps + 1)[None, :]
        kappa = np.tan(steerings) / self.wheelbase
        theta = state[2] + speeds * kappa * t
        straight = np.abs(kappa) < 1e-9
        safe = np.where(straight, 1.0, kappa)
        x = np.where(straight, state[0] + speeds * t * math.cos(state[2]), state[0] + (np.sin(theta) - math.sin(state[2])) / safe)
        y = np.where(straight, state[1] + speeds * t * math.sin(state[2]), state[1] - (np.cos(theta) - math.cos(state[2])) / safe)
        phi = np.broadcast_to(steerings, theta.shape)
        return np.stack([x, y, wrap_angle(theta), phi], axis=-1)


def make_robot(name: str, **options) -> Robot:
    """``freeBody`` | ``arm`` | ``car`` (car options: max_steering, speed)."""
    if name == "freeBody":
        return FreeBody()
    if name == "arm":
        return Arm()
    if name == "car":
        return Car(**options)
    raise ValueError(f"unknown robot {name!r} (choose from {', '.join(ROBOT_NAMES)})")
