"""Shared pieces of the CS460 planning-assignment scripts (environments, robots, SAT, metrics, CLI).

The scripts ``environments.py``, ``nearest_neighbors.py``, ``collision_checking.py``, ``prm.py``,
``rrt.py``, ``rrt_star.py`` and ``compare_planners.py`` import this module; the planners themselves
(PRM, RRT, RRT*) come from the planning core ``robot_3r_planners.core``.  This file holds what is
specific to the assignment's 2-D world:

* the world: a 20 m x 20 m square with obstacles that are rotated rectangles ``(x, y, theta, width,
  height)``; ``(x, y)`` is the rectangle's centre and ``theta`` its rotation in radians;
* the map text format (one obstacle a line, see ``concepts/CS460.md``);
* the Separating Axis Theorem for rotated rectangles, once as the readable per-pair test of the
  report and once batched over many configurations and obstacles at a time (the planners spend most
  of their time here, so the batched version is what they use);
* the three robots ``freeBody`` (a 0.5 m x 0.3 m rectangle, C-space R^2 x S^1), ``arm`` (two links of
  2.0 m and 1.5 m based at (10, 10), C-space the torus S^1 x S^1) and ``car`` (the rectangle driven by
  the kinematic bicycle model);
* metrics (wrapped angles), the motion validator (edges checked with a grown footprint), path length;
* plotting and animation helpers (matplotlib; the scripts pick the Agg backend unless ``--show``);
* command-line parsing that accepts the report's single-dash long flags (``-robot arm``) as well as
  the usual double-dash ones (``--robot arm``), and turns every usage error into one line + exit 2.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import project_env

project_env.require()

import numpy as np  # noqa: E402  (after the environment check)

# argparse types (one set for every CLI); the CS460 scripts use them as cs460.<name>
from robot_3r_description.cli_types import nonnegative_float as non_negative_float
from robot_3r_description.cli_types import nonnegative_int, positive_float, positive_int
from robot_3r_description.cli_types import probability as probability
from robot_3r_description.expr import angle_type, shield_negative_angles
from robot_3r_description.safe_yaml import InputFileError, read_text_file
from robot_3r_planners.core import (PlanningProblem, PlanResult, Primitives, Space, Termination, any_of, iteration_limit,
                                    se2_space, time_limit, torus_space)
from robot_3r_planners.core.problem import MotionValidator

HERE = Path(__file__).resolve().parent
#: Folder with the shipped maps Env1.txt .. Env5.txt and the example configuration files.
MAPS_DIR = HERE / "maps"

#: The world is the square [0, WORLD_SIZE] x [0, WORLD_SIZE] (metres).
WORLD_SIZE = 20.0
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


# --------------------------------------------------------------------------------------------------
# Angles


def wrap_angle(angle):
    """Map angles (any shape) to [-pi, pi): ``(a + pi) mod 2 pi - pi``, the report's wrapping rule."""
    return np.mod(np.asarray(angle, dtype=float) + math.pi, 2.0 * math.pi) - math.pi


# --------------------------------------------------------------------------------------------------
# Obstacles and maps


@dataclass(frozen=True)
class Obstacle:
    """A rotated rectangle: centre ``(x, y)``, rotation ``theta`` (rad), ``width`` along its own x axis
    and ``height`` along its own y axis (metres)."""

    x: float
    y: float
    theta: float
    width: float
    height: float

    def corners(self) -> np.ndarray:
        """The four corners (4, 2), counter-clockwise."""
        return rectangle_corners(self.x, self.y, self.theta, self.width, self.height)


class MapFormatError(ValueError):
    """A map file that cannot be read; the message is one line naming the file and line."""


def rectangle_corners(x, y, theta, width, height) -> np.ndarray:
    """Corners of rotated rectangles, shape ``(..., 4, 2)`` counter-clockwise from (-w/2, -h/2).

    corner = centre + R(theta) @ (+-w/2, +-h/2), R the 2-D rotation matrix.
    """
    x, y, theta, width, height = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (x, y, theta, width, height)))
    local = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    lx = local[:, 0] * width[..., None]
    ly = local[:, 1] * height[..., None]
    c, s = np.cos(theta)[..., None], np.sin(theta)[..., None]
    return np.stack([x[..., None] + c * lx - s * ly, y[..., None] + s * lx + c * ly], axis=-1)


_NUMBER_SPLIT = re.compile(r"[\s,]+")
#: An ASCII decimal number (or nan/inf, refused later as "not finite"); float() alone would also
#: take '１２' (full-width digits) and '1_0'.
ASCII_NUMBER = re.compile(r"[-+]?(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?|(?i:nan|inf|infinity))",
                          re.ASCII)
#: Largest map or configurations file read (the shipped ones are under 1 kB).
MAX_TEXT_FILE_BYTES = 256 * 1024
#: Most obstacles in a map file (the generator's own limit is 500).
MAX_MAP_OBSTACLES = 2000


def parse_obstacle_line(text: str, where: str) -> Obstacle | None:
    """Parse one map line: ``x y theta width height`` (the report's ``(x, y, theta, w, h)`` tuple form
    with parentheses and commas is accepted too).  Blank lines and ``#`` comments give ``None``."""
    body = text.split("#", 1)[0].strip()
    if not body:
        return None
    body = body.replace("(", " ").replace(")", " ").strip(" ,")
    fields = [f for f in _NUMBER_SPLIT.split(body) if f]
    if len(fields) != 5:
        raise MapFormatError(f"{where}: expected 5 numbers 'x y theta width height', got {len(fields)}: {text.strip()[:80]!r}")
    if not all(ASCII_NUMBER.fullmatch(f) for f in fields):
        raise MapFormatError(f"{where}: not a number in {text.strip()[:80]!r} (expected 'x y theta width height')")
    values = [float(f) for f in fields]
    if not all(math.isfinite(v) for v in values):
        raise MapFormatError(f"{where}: values must be finite: {text.strip()!r}")
    if values[3] <= 0.0 or values[4] <= 0.0:
        raise MapFormatError(f"{where}: width and height must be positive: {text.strip()!r}")
    return Obstacle(*values)


def scene_from_file(filename) -> list[Obstacle]:
    """Read a map file (one obstacle a line, ``x y theta width height``) into a list of obstacles.

    Raises ``FileNotFoundError`` for a missing file and :class:`MapFormatError` naming the line for a
    malformed one, or the reason for a file that is not a small text file (binary, a directory or
    FIFO, over :data:`MAX_TEXT_FILE_BYTES` or :data:`MAX_MAP_OBSTACLES`)."""
    path = Path(filename)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such map file")
    try:
        text = read_text_file(path, max_bytes=MAX_TEXT_FILE_BYTES)
    except InputFileError as error:
        raise MapFormatError(str(error)) from None
    obstacles = []
    for number, line in enumerate(text.splitlines(), start=1):
        obstacle = parse_obstacle_line(line, f"{path.name} line {number}")
        if obstacle is not None:
            obstacles.append(obstacle)
            if len(obstacles) > MAX_MAP_OBSTACLES:
                raise MapFormatError(f"{path.name} line {number}: more than {MAX_MAP_OBSTACLES} obstacles")
    return obstacles


def scene_to_file(env, filename, header: str | None = None) -> Path:
    """Write obstacles to ``filename``, one ``x y theta width height`` line each (4 decimals)."""
    path = Path(filename)
    lines = []
    if header:
        lines += [f"# {line}".rstrip() for line in header.splitlines()]
    lines.append("# x y theta width height  (centre in m, rotation in rad, size in m)")
    for o in env:
        lines.append(f"{o.x:.4f} {o.y:.4f} {o.theta:.4f} {o.width:.4f} {o.height:.4f}")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def resolve_map(name: str) -> Path:
    """Find a map given on the command line: as a path, else in ``concepts/maps/`` (so that the report's
    ``-map Env3.txt`` works from ``concepts/``).  Raises ``FileNotFoundError`` with a one-line message."""
    candidates = [Path(name), MAPS_DIR / name]
    for candidate in candidates:
        if candidate.exists():  # a directory, FIFO or device is refused by scene_from_file, with the reason
            return candidate
    shipped = ", ".join(sorted(p.name for p in MAPS_DIR.glob("Env*.txt")))
    raise FileNotFoundError(f"unknown map file {name!r} (looked in the working directory and {MAPS_DIR}; shipped maps: {shipped})")


# --------------------------------------------------------------------------------------------------
# Separating Axis Theorem


def edge_normals(corners: np.ndarray) -> np.ndarray:
    """Normals of a convex polygon's edges (n, 2); they are the candidate separating axes."""
    edges = np.roll(corners, -1, axis=0) - corners
    return np.stack([-edges[:, 1], edges[:, 0]], axis=1)


def project(corners: np.ndarray, axis: np.ndarray) -> tuple[float, float]:
    """Interval ``[min, max]`` of the polygon's corners projected on ``axis``."""
    values = corners @ axis
    return float(values.min()), float(values.max())


def polygons_overlap(corners_a: np.ndarray, corners_b: np.ndarray) -> bool:
    """SAT for two convex polygons, as the report describes it (one pair at a time).

    Two convex shapes are disjoint iff some axis separates them, and for polygons it is enough to try
    the normals of their edges (Gottschalk, Lin & Manocha 1996, "OBBTree"; Ericson, *Real-Time
    Collision Detection* 2005, sec. 5.2.1).  Touching counts as overlapping.
    """
    for axis in np.vstack([edge_normals(corners_a), edge_normals(corners_b)]):
        min_a, max_a = project(corners_a, axis)
        min_b, max_b = project(corners_b, axis)
        if max_a < min_b or max_b < min_a:
            return False
    return True


def separated(dx, dy, ca, sa, ha1, ha2, cb, sb, hb1, hb2):
    """SAT core for oriented rectangles A and B (all arguments broadcast): True where separated.

    A has unit axes u_a = (ca, sa), v_a = (-sa, ca) and half sizes (ha1, ha2); B likewise; (dx, dy)
    is B's centre minus A's.  An axis L separates them iff |d.L| > r_a(L) + r_b(L), where a
    rectangle's projection radius is r(L) = h1 |u.L| + h2 |v.L|.  The four candidate axes are u_a,
    v_a, u_b, v_b; with c = |u_a.u_b| = |v_a.v_b| and s = |u_a.v_b| = |v_a.u_b|:
        u_a: |d.u_a| > ha1 + hb1 c + hb2 s        v_a: |d.v_a| > ha2 + hb1 s + hb2 c
        u_b: |d.u_b| > hb1 + ha1 c + ha2 s        v_b: |d.v_b| > hb2 + ha1 s + ha2 c
    (Gottschalk, Lin & Manocha 1996; Ericson, *Real-Time Collision Detection* 2005, sec. 4.4.1,
    in 2-D).  Touching counts as overlapping (not separated).
    """
    c = np.abs(ca * cb + sa * sb)
    s = np.abs(sa * cb - ca * sb)
    sep = np.abs(dx * ca + dy * sa) > ha1 + hb1 * c + hb2 * s
    sep |= np.abs(dy * ca - dx * sa) > ha2 + hb1 * s + hb2 * c
    sep |= np.abs(dx * cb + dy * sb) > hb1 + ha1 * c + ha2 * s
    sep |= np.abs(dy * cb - dx * sb) > hb2 + ha1 * s + ha2 * c
    return sep


def boxes_overlap(centre_a, angle_a, half_a, centre_b, angle_b, half_b) -> np.ndarray:
    """Batched SAT for oriented rectangles given by centre (..., 2), angle (...) and half sizes
    (..., 2); all arguments broadcast.  True where they overlap or touch (see :func:`separated`)."""
    centre_a, centre_b = np.asarray(centre_a, dtype=float), np.asarray(centre_b, dtype=float)
    half_a, half_b = np.asarray(half_a, dtype=float), np.asarray(half_b, dtype=float)
    return ~separated(centre_b[..., 0] - centre_a[..., 0], centre_b[..., 1] - centre_a[..., 1],
                      np.cos(angle_a), np.sin(angle_a), half_a[..., 0], half_a[..., 1],
                      np.cos(angle_b), np.sin(angle_b), half_b[..., 0], half_b[..., 1])


class ObstacleSet:
    """Obstacles as arrays for the batched SAT: centres (M, 2), angles (M,), half sizes (M, 2), and
    the cosines, sines and bounding-circle radii computed once."""

    def __init__(self, obstacles):
        self.obstacles = tuple(obstacles)
        m = len(self.obstacles)
        self.centres = np.array([[o.x, o.y] for o in self.obstacles], dtype=float).reshape(m, 2)
        self.angles = np.array([o.theta for o in self.obstacles], dtype=float).reshape(m)
        self.halves = 0.5 * np.array([[o.width, o.height] for o in self.obstacles], dtype=float).reshape(m, 2)
        self.radii = np.hypot(self.halves[:, 0], self.halves[:, 1])
        self.x, self.y = self.centres[:, 0].copy(), self.centres[:, 1].copy()
        self.cos, self.sin = np.cos(self.angles), np.sin(self.angles)
        self.h1, self.h2 = self.halves[:, 0].copy(), self.halves[:, 1].copy()

    def __len__(self):
        return len(self.obstacles)

    def subset(self, mask) -> "ObstacleSet":
        return ObstacleSet([o for o, keep in zip(self.obstacles, mask) if keep])


# --------------------------------------------------------------------------------------------------
# Robots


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


# --------------------------------------------------------------------------------------------------
# Collision checking


class CollisionChecker:
    """Validity of configurations and motions of one robot among one map's obstacles (batched SAT).

    ``valid(Q)`` checks many configurations in one vectorised SAT call (N configurations x K robot
    rectangles x M obstacles); ``motions_valid`` discretises many edges at a resolution (the core's
    ``Space.edges_states``, the robot's metric) and checks all their configurations in one such call.
    ``checks`` counts the configurations checked.

    Motions are checked conservatively: between two checked states of an edge (at most ``resolution``
    apart) no point of the robot strays further than L * resolution / 2 from where it is at the nearer
    of the two (L = ``robot.point_speed_bound``), so checking the states with the robot's rectangles
    grown by that margin proves the whole continuous motion free, at any finer resolution too
    (:func:`edge_margin`).  States themselves (start, goal, samples) are checked exactly.
    """

    #: Largest margin the arm's obstacle prefilter allows for (metres).
    MAX_MARGIN = 0.5

    def __init__(self, robot: Robot, obstacles):
        self.robot = robot
        self.obstacles = obstacles if isinstance(obstacles, ObstacleSet) else ObstacleSet(obstacles)
        self.checks = 0
        # The arm never leaves the disc of radius `reach` around its base: obstacles beyond that disc
        # (plus the link half width) cannot collide, so they are left out of every check.
        if isinstance(robot, Arm) and len(self.obstacles):
            gap = np.linalg.norm(self.obstacles.centres - robot.base, axis=1) - self.obstacles.radii
            self._near = self.obstacles.subset(gap <= robot.reach + robot.halves[0, 1] + self.MAX_MARGIN)
        else:
            self._near = self.obstacles
        halves = robot.halves
        self._h1, self._h2 = halves[:, 0:1], halves[:, 1:2]  # (K, 1): broadcast against (N, K, M)
        self._robot_radii = np.hypot(halves[:, 0], halves[:, 1])

    def collisions(self, Q) -> np.ndarray:
        """(N, M) bool: which obstacles each configuration's footprint overlaps (all obstacles)."""
        return self._collisions(np.atleast_2d(np.asarray(Q, dtype=float)), self.obstacles)

    def _collisions(self, Q, obstacles: ObstacleSet, margin: float = 0.0) -> np.ndarray:
        """(N, M) overlaps of the robot's K rectangles at Q, each side grown by ``margin``, with the
        obstacles (batched SAT)."""
        cx, cy, c, s = self.robot.footprint_cs(Q)
        # Robot rectangles (N, K, 1) against obstacles (M,) -> (N, K, M).
        dx = obstacles.x - cx[..., None]
        dy = obstacles.y - cy[..., None]
        # Broad phase: bounding circles that do not meet cannot overlap; skip the SAT when no pair is close.
        reach = (self._robot_radii + margin * math.sqrt(2.0))[:, None] + obstacles.radii
        close = dx * dx + dy * dy <= reach * reach
        if not close.any():
            return np.zeros((len(Q), len(obstacles)), dtype=bool)
        sep = separated(dx, dy, c[..., None], s[..., None], self._h1 + margin, self._h2 + margin,
                        obstacles.cos, obstacles.sin, obstacles.h1, obstacles.h2)
        return (close & ~sep).any(axis=1)

    def collision_free(self, Q, margin: float = 0.0) -> np.ndarray:
        """(N,) bool: no obstacle overlaps (the robot grown by ``margin``); bounds are not checked
        (the core's Primitives check them)."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        self.checks += len(Q)
        if not len(self._near):
            return np.ones(len(Q), dtype=bool)
        if margin > self.MAX_MARGIN:
            raise ValueError(f"margin {margin} exceeds {self.MAX_MARGIN}: use a finer resolution")
        return ~self._collisions(Q, self._near, margin).any(axis=1)

    def valid(self, Q) -> np.ndarray:
        """(N,) bool: in bounds and collision-free."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        self.checks += len(Q)
        ok = self.robot.in_bounds(Q)
        if len(self._near) and ok.any():
            ok[ok] = ~self._collisions(Q[ok], self._near).any(axis=1)
        return ok

    def is_valid(self, q) -> bool:
        return bool(self.valid(q)[0])

    def why_invalid(self, q) -> str:
        """Human explanation of why ``q`` is invalid ('' when it is valid)."""
        q = np.asarray(q, dtype=float)
        if not self.robot.in_bounds(q)[0]:
            if isinstance(self.robot, Car) and abs(q[3]) > self.robot.max_steering:
                return f"steering {q[3]:g} exceeds the maximum steering angle {self.robot.max_steering:g} rad"
            return f"position ({q[0]:g}, {q[1]:g}) is outside the {WORLD_SIZE:g} m x {WORLD_SIZE:g} m world"
        hits = np.flatnonzero(self.collisions(q)[0])
        if len(hits):
            listed = ", ".join(f"#{i + 1} at ({self.obstacles.obstacles[i].x:.2f}, {self.obstacles.obstacles[i].y:.2f})" for i in hits)
            return f"it collides with obstacle {listed} of the map"
        return ""

    def edge(self, q_from, q_to, resolution: float) -> np.ndarray:
        """Configurations along the shortest motion, at most ``resolution`` apart, both ends included."""
        configs, _ = self.robot.space.edges_states(q_from, q_to, resolution)
        return np.vstack([np.asarray(q_from, dtype=float), configs])

    def is_motion_valid(self, q_from, q_to, resolution: float) -> bool:
        return bool(self.motions_valid(np.asarray(q_from, dtype=float)[None], np.asarray(q_to, dtype=float)[None], resolution)[0])

    def motions_valid(self, starts, ends, resolution: float, conservative: bool = True) -> np.ndarray:
        """(N,) bool: validity of the motions starts[i] -> ends[i] (the starts are not re-checked).

        ``conservative`` grows the robot by :func:`edge_margin` (a proof for the continuous motion);
        without it the discrete states are checked exactly (what a finer re-check does)."""
        starts = np.atleast_2d(np.asarray(starts, dtype=float))
        ends = np.atleast_2d(np.asarray(ends, dtype=float))
        if len(starts) == 0 or len(ends) == 0:
            return np.zeros(0, dtype=bool)
        configs, counts = self.robot.space.edges_states(starts, ends, resolution)
        margin = edge_margin(self.robot, resolution) if conservative else 0.0
        ok = self.robot.in_bounds(configs) & self.collision_free(configs, margin)
        # An edge is free when none of its configurations collides.
        return np.logical_and.reduceat(ok, np.cumsum(counts) - counts)


def edge_margin(robot: Robot, resolution: float) -> float:
    """Growth of the robot's rectangles that makes a discrete edge check conservative: a state between
    two checked states at most ``resolution`` apart is within resolution / 2 of one of them, so no
    robot point is further than L * resolution / 2 from that state's footprint (L the robot's
    ``point_speed_bound``); growing each rectangle side by that much covers it."""
    return 0.5 * robot.point_speed_bound * resolution


@dataclass(frozen=True)
class SATMotionValidator(MotionValidator):
    """The CS460 world's motion validator (the core's seam, OMPL ``setMotionValidator``): conservative edges.

    An edge's states are the core's (``Space.edges_states`` at ``primitives.resolution``), checked
    with the robot grown by :func:`edge_margin` (``CollisionChecker.motions_valid``), so an accepted
    edge is free along its whole length, not only at its states. Every edge of a call goes to the
    checker in one batched SAT call.
    """

    checker: CollisionChecker

    def motions_valid(self, primitives: Primitives, starts, ends) -> np.ndarray:
        before = self.checker.checks
        ok = self.checker.motions_valid(starts, ends, primitives.resolution)
        primitives.count_state_checks(self.checker.checks - before)
        return ok

    def motion_states_valid(self, primitives: Primitives, states) -> np.ndarray:
        """States along a motion (the car's simulated trajectory): bounds, and the conservative (grown)
        collision test."""
        primitives.count_state_checks(len(states))
        inside = primitives.inside(states)
        ok = np.zeros(len(states), dtype=bool)
        if inside.any():
            ok[inside] = self.checker.collision_free(states[inside], edge_margin(self.checker.robot, primitives.resolution))
        return ok


def make_primitives(checker: CollisionChecker, resolution: float) -> Primitives:
    """Bind a map's collision checker to the core's planner interface (states exact, edges conservative)."""
    return Primitives(space=checker.robot.space, valid_batch=checker.collision_free, resolution=float(resolution),
                      motion_validator=SATMotionValidator(checker))


# --------------------------------------------------------------------------------------------------
# Metrics


def path_length(robot: Robot, path) -> float:
    """Sum of the robot-metric distances between consecutive configurations of a path."""
    path = np.asarray(path, dtype=float)
    if len(path) < 2:
        return 0.0
    return float(np.sum(robot.distance(path[:-1], path[1:])))


def path_is_valid(checker: CollisionChecker, path, resolution: float) -> bool:
    """Every configuration of ``path`` and every motion between consecutive ones is valid at
    ``resolution`` (the tests pass a resolution 10x finer than the planner's)."""
    path = np.asarray(path, dtype=float)
    if len(path) == 0 or not checker.valid(path).all():
        return False
    if len(path) == 1:
        return True
    return bool(np.all(checker.motions_valid(path[:-1], path[1:], resolution, conservative=False)))


def densify(robot: Robot, path, resolution: float) -> np.ndarray:
    """The path with intermediate configurations at most ``resolution`` apart (for animation)."""
    path = np.atleast_2d(np.asarray(path, dtype=float))
    if len(path) < 2:
        return path
    configs, _ = robot.space.edges_states(path[:-1], path[1:], resolution)
    return np.vstack([path[:1], configs])


# --------------------------------------------------------------------------------------------------
# Command line


class OneLineParser(argparse.ArgumentParser):
    """argparse with one-line errors (``prog: error: ...``, exit code 2) instead of usage + error."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


#: Dashes that PDFs make of "--": em dash and en dash (the report prints "—robot" and "–robot").
_TYPOGRAPHIC_DASHES = re.compile(r"^[\u2014\u2013]+")


def normalise_argv(argv) -> list[str]:
    """Prepare argv: typographic dashes at the start of a flag become ``--``; negative angle
    expressions (``-pi/2``) are shielded from argparse (robot_3r_description.expr)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    argv = [_TYPOGRAPHIC_DASHES.sub("--", a) if _TYPOGRAPHIC_DASHES.match(a) and len(a) > 1 else a for a in argv]
    return shield_negative_angles(argv)


def make_parser(prog: str, description: str, example: str) -> OneLineParser:
    return OneLineParser(
        prog=prog,
        description=description,
        epilog=example,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        allow_abbrev=False,
    )


def add_flag(parser: argparse.ArgumentParser, name: str, **kwargs):
    """Add a long flag under both spellings, ``-name`` (the report's) and ``--name``."""
    return parser.add_argument(f"-{name}", f"--{name}", dest=name, **kwargs)


def add_problem_flags(parser, robots=ROBOT_NAMES, goal_rad: float | None = 0.1):
    """Flags shared by the planners: robot, start, goal, map, goal radius, seed, output options."""
    add_flag(parser, "robot", choices=robots, required=True, help="robot: " + " | ".join(robots))
    add_flag(parser, "start", nargs="+", type=angle_type, required=True, metavar="V",
             help="start configuration: freeBody x y theta | arm theta1 theta2 | car x y theta steering "
                  "(angles in rad; expressions like pi/2 allowed)")
    add_flag(parser, "goal", nargs="+", type=angle_type, required=True, metavar="V",
             help="goal configuration, same format as --start")
    add_flag(parser, "map", required=True, metavar="FILE",
             help="map file (a path, or a name in concepts/maps/, e.g. Env3.txt)")
    if goal_rad is not None:
        add_flag(parser, "goal_rad", type=non_negative_float, default=goal_rad, metavar="R",
                 help=f"goal radius in the robot's metric (default {goal_rad})")
    add_flag(parser, "seed", type=nonnegative_int, default=0, help="seed of the random generator (default 0)")
    add_flag(parser, "resolution", type=positive_float, default=None, metavar="RES",
             help="edge collision-check resolution in metric units (default: freeBody/car 0.05, arm 0.02)")
    add_output_flags(parser)


def add_output_flags(parser):
    add_flag(parser, "no_animation", action="store_true", help="do not write the GIF animation")
    add_flag(parser, "show", action="store_true", help="also open the figures in a window (default: headless, files only)")
    add_flag(parser, "out_prefix", default=None, metavar="NAME",
             help="prefix of the files written in the working directory (default: derived from script, map and robot)")
    add_flag(parser, "frames", type=positive_int, default=60, metavar="N",
             help="maximum number of animation frames (default 60; the GIF stays small)")
    add_flag(parser, "save_path", default=None, metavar="FILE",
             help="also write the path (the car: its simulated trajectory) to FILE, one configuration per line, full precision")


def check_configuration(parser, checker: CollisionChecker, values, which: str) -> np.ndarray:
    """Validate a start/goal from the command line: count, bounds, collisions -> parser.error (exit 2)."""
    robot = checker.robot
    if len(values) != robot.dim:
        parser.error(f"--{which} takes {robot.dim} values for {robot.name} ({' '.join(robot.labels)}), got {len(values)}")
    q = robot.canonical(np.asarray(values, dtype=float))
    if not checker.is_valid(q):
        parser.error(f"{which} configuration {format_config(values)} is invalid: {checker.why_invalid(q)}")
    return q


def load_map_or_exit(parser, name: str) -> list[Obstacle]:
    try:
        return scene_from_file(resolve_map(name))
    except FileNotFoundError as error:
        parser.error(str(error).strip('"'))
    except MapFormatError as error:
        parser.error(f"malformed map: {error}")
    except (OSError, UnicodeDecodeError) as error:
        parser.error(f"cannot read map {name!r}: {error}")


def format_config(q) -> str:
    return "(" + ", ".join(f"{float(v):.3g}" for v in q) + ")"


# --------------------------------------------------------------------------------------------------
# Plotting


def use_backend(show: bool) -> None:
    """Headless (Agg) unless the user asked for windows; called by each script's main()."""
    import matplotlib

    if not show:
        matplotlib.use("Agg")


def draw_obstacles(ax, obstacles, color="0.35"):
    from matplotlib.patches import Polygon

    for o in obstacles:
        ax.add_patch(Polygon(o.corners(), closed=True, facecolor=color, edgecolor="black", linewidth=0.6, alpha=0.9))


def setup_workspace_axes(ax, title: str = ""):
    ax.set_xlim(0, WORLD_SIZE)
    ax.set_ylim(0, WORLD_SIZE)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if title:
        ax.set_title(title, fontsize=9)


def draw_robot(ax, robot: Robot, q, color="tab:blue", alpha=0.8, linewidth=0.8):
    """Draw the robot's rectangles at configuration q; returns the patches."""
    from matplotlib.patches import Polygon

    patches = []
    for corners in robot.footprint_corners(q):
        patch = Polygon(corners, closed=True, facecolor=color, edgecolor="black", linewidth=linewidth, alpha=alpha)
        ax.add_patch(patch)
        patches.append(patch)
    return patches


def cspace_segments(robot: Robot, pairs) -> np.ndarray:
    """Line segments (S, 2, 2) that draw C-space edges (first two coordinates).  On the torus an edge
    that wraps is drawn twice, from each end along the shortest way: the axes limits clip the parts
    that leave [-pi, pi), so the edge appears split at the border, as it is on the torus."""
    pairs = np.asarray(pairs, dtype=float).reshape(-1, 2, robot.dim)
    a, b = pairs[:, 0], pairs[:, 1]
    delta = robot.difference(a, b)
    out = [np.stack([a[:, :2], (a + delta)[:, :2]], axis=1)]
    wraps = np.any(np.abs((a + delta) - b)[:, :2] > 1e-9, axis=1)
    if wraps.any():
        out.append(np.stack([(b - delta)[wraps, :2], b[wraps, :2]], axis=1))
    return np.concatenate(out)


def workspace_point(robot: Robot, Q) -> np.ndarray:
    """Where to draw configurations in the workspace: the arm's tip, else the position."""
    Q = np.atleast_2d(Q)
    if isinstance(robot, Arm):
        return robot.joints(Q)[:, 2]
    return Q[:, :2]


def save_figure(fig, filename: str) -> str:
    path = Path(filename).resolve()
    fig.savefig(path, dpi=100)
    return str(path)


def finish_figure(fig, filename: str | None, show: bool = False) -> str | None:
    """Save ``fig`` (when ``filename`` is given), open it in a window when ``show``, then close it so
    that long runs do not pile up figures.  Returns the absolute file name, or None when not saved."""
    import matplotlib.pyplot as plt

    saved = save_figure(fig, filename) if filename else None
    if show:
        plt.show()
    plt.close(fig)
    return saved


def animate_path(robot: Robot, obstacles, path, filename: str, max_frames: int = 60, title: str = "",
                 trajectory=None, fps: int = 10) -> str:
    """Write a small GIF of the robot following ``path`` (densified), or ``trajectory`` when given
    (the car's simulated states).  Returns the absolute file name."""
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    frames = np.asarray(trajectory if trajectory is not None else densify(robot, path, robot.default_step_size / 5), dtype=float)
    if len(frames) > max_frames:
        frames = frames[np.unique(np.linspace(0, len(frames) - 1, max_frames).round().astype(int))]
    fig, ax = plt.subplots(figsize=(4, 4))
    setup_workspace_axes(ax, title)
    draw_obstacles(ax, obstacles)
    trace = workspace_point(robot, frames)
    ax.plot(trace[:, 0], trace[:, 1], color="tab:green", linewidth=1)
    draw_robot(ax, robot, frames[0], color="tab:purple", alpha=0.4)
    draw_robot(ax, robot, frames[-1], color="tab:orange", alpha=0.4)
    fig.tight_layout()
    moving = []

    def update(i):
        for patch in moving:
            patch.remove()
        moving.clear()
        moving.extend(draw_robot(ax, robot, frames[i], color="tab:blue", alpha=0.9))
        return moving

    animation = FuncAnimation(fig, update, frames=len(frames), blit=False)
    path_out = Path(filename).resolve()
    animation.save(path_out, writer=PillowWriter(fps=fps), dpi=80)
    plt.close(fig)
    return str(path_out)


# --------------------------------------------------------------------------------------------------
# The course report's problems (every command it prints; the tests run them all)

#: The report's planner commands, as printed (single- and double-dash spellings both occur).
REPORT_PLANNER_COMMANDS = (
    # 4 PRM (figures 21-28)
    "prm.py -robot freeBody -start 0 0 0 -goal 16 10 0 -map Env3.txt",
    "prm.py -robot freeBody -start 2 10 0 -goal 9 16 0 -map Env3.txt",
    "prm.py -robot arm -start 1.5 0 -goal 1.7 1 -map Env3.txt",
    "prm.py -robot arm -start 2 0 -goal 1.2 0.7 -map Env3.txt",
    "prm.py -robot freeBody -start 0 0 0 -goal 16 12 0 -map Env4.txt",
    "prm.py -robot freeBody -start 2 10 0 -goal 9 16 0 -map Env4.txt",
    "prm.py -robot arm -start 0 0 -goal 1.7 0 -map Env4.txt",
    "prm.py --robot arm --start 2 0 --goal -1.2 0.7 --map Env4.txt",
    # 4.1 RRT (figures 29-42)
    "rrt.py --robot freeBody --start 5 2.5 0 --goal 15 10 0 --goal_rad 0.1 --map Env3.txt",
    "rrt.py -robot freeBody -start 5 15 0 -goal 15 1 0 -goal_rad 0.1 -map Env3.txt",
    "rrt.py -robot arm -start 1.5 0 -goal 1.7 1 -goal_rad 0.1 -map Env3.txt",
    "rrt.py -robot arm -start 1.5 0 -goal -7 1 -goal_rad 0.1 -map Env3.txt",
    "rrt.py -robot freeBody -start 2.5 7.5 0 -goal 15 15 0 -goal_rad 0.1 -map Env4.txt",
    "rrt.py -robot freeBody -start 2.5 7.5 0 -goal 16 5 0 -goal_rad 0.1 -map Env4.txt",
    "rrt.py --robot arm --start 0 0 --goal 1.7 1 --goal_rad 0.1 --map Env4.txt",
    "rrt.py --robot arm --start 0 0 --goal -1.8 -1.8 --goal_rad 0.1 --map Env4.txt",
    # 5 RRT* (figures 43-50)
    "rrt_star.py -robot freeBody -start 2.5 1 0 -goal 17.5 17.5 0 -goal_rad 0.1 -map Env3.txt",
    "rrt_star.py -robot freeBody -start 2.5 1 0 -goal 12.5 5 0 -goal_rad 0.1 -map Env3.txt",
    "rrt_star.py --robot arm --start 0 0 --goal -1.7 1 --goal_rad 0.1 --map Env4.txt",
    "rrt_star.py -robot arm -start 0 0 -goal -1.8 -1.8 -goal_rad 0.1 -map Env4.txt",
    # 7 car-like robot (figures 66-75)
    "rrt.py -robot car -start 0 0 0 0 -goal 10 10 0 0 -goal_rad 0.5 -map Env1.txt",
    "rrt.py -robot car -start 0 0 0 0 -goal 15 10 0 0 -goal_rad 0.5 -map Env2.txt",
    "rrt.py -robot car -start 2.5 2.5 0 0 -goal 15 15 0 0 -goal_rad 0.5 -map Env3.txt",
    "rrt.py -robot car -start 5 1 0 0 -goal 15 15 0 0 -goal_rad 0.5 -map Env4.txt",
    "rrt.py -robot car -start 2.5 1 0 0 -goal 15 13 0 0 -goal_rad 0.5 -map Env5.txt",
)

#: Section 6's five comparison problems (each run with PRM, RRT and RRT*).
COMPARISON_PROBLEMS = (
    "-robot freeBody -start 0 0 0 -goal 10 10 0 -goal_rad 0.1 -map Env1.txt",
    "-robot arm -start 0 0 -goal 2 2 -goal_rad 0.1 -map Env2.txt",
    "-robot freeBody -start 2.5 2.5 0 -goal 2.5 15 0 -goal_rad 0.1 -map Env3.txt",
    "-robot arm -start 0 0 -goal -1.7 -1.5 -goal_rad 0.1 -map Env4.txt",
    "-robot freeBody -start 2.5 1 0 -goal 15 16.1 0 -goal_rad 0.1 -map Env5.txt",
)


@dataclass(frozen=True)
class Problem:
    """A planning problem in the report's terms."""

    robot: str
    start: tuple[float, ...]
    goal: tuple[float, ...]
    map: str
    goal_rad: float = 0.1


def parse_problem(command: str) -> Problem:
    """Read robot, start, goal, goal radius and map out of a report command line (no script needed)."""
    tokens = command.split()
    if tokens and tokens[0].endswith(".py"):
        tokens = tokens[1:]
    values: dict[str, list[str]] = {}
    key = None
    for token in tokens:
        if re.match(r"^--?[A-Za-z_]", token):
            key = token.lstrip("-")
            values[key] = []
        elif key is not None:
            values[key].append(token)
    return Problem(
        robot=values["robot"][0],
        start=tuple(float(v) for v in values["start"]),
        goal=tuple(float(v) for v in values["goal"]),
        map=values["map"][0],
        goal_rad=float(values.get("goal_rad", ["0.1"])[0]),
    )


# --------------------------------------------------------------------------------------------------
# Running a core planner from a script (shared by prm.py, rrt.py, rrt_star.py, compare_planners.py)

#: Exit status when the planner ran but found no path (usage errors exit with 2).
EXIT_NO_PATH = 1
#: What a path length measures, per robot.
PATH_UNITS = {"freeBody": "m + 0.5 rad metric", "arm": "rad", "car": "m driven"}


@dataclass
class Setup:
    """Everything a planner script needs for one problem."""

    robot: Robot
    obstacles: list
    checker: CollisionChecker
    primitives: Primitives
    problem: PlanningProblem
    map_name: str
    resolution: float


def setup_problem(parser, args, robot: Robot | None = None) -> Setup:
    """Map, robot, validated start/goal (one-line error + exit 2 otherwise), core problem and primitives."""
    obstacles = load_map_or_exit(parser, args.map)
    robot = robot or make_robot(args.robot)
    checker = CollisionChecker(robot, obstacles)
    start = check_configuration(parser, checker, args.start, "start")
    goal = check_configuration(parser, checker, args.goal, "goal")
    resolution = args.resolution or robot.default_resolution
    coarsest = 2.0 * CollisionChecker.MAX_MARGIN / robot.point_speed_bound
    if resolution > coarsest:
        parser.error(f"--resolution {resolution:g} is too coarse for {robot.name} (at most {coarsest:.3g}: the edge "
                     f"check grows the robot by {robot.point_speed_bound:.3g} x resolution / 2)")
    problem = PlanningProblem(start=start, goal=goal, lower=robot.lower(), upper=robot.upper(),
                              goal_tolerance=float(getattr(args, "goal_rad", 0.0) or 0.0))
    return Setup(robot, obstacles, checker, make_primitives(checker, resolution), problem, Path(args.map).stem, resolution)


def build_problem(problem: Problem, robot: Robot | None = None, resolution: float | None = None) -> Setup:
    """Setup for a report problem (no command line; errors raise ValueError)."""
    obstacles = scene_from_file(resolve_map(problem.map))
    robot = robot or make_robot(problem.robot)
    checker = CollisionChecker(robot, obstacles)
    start, goal = robot.canonical(problem.start), robot.canonical(problem.goal)
    for which, q in (("start", start), ("goal", goal)):
        if not checker.is_valid(q):
            raise ValueError(f"{which} {format_config(q)} of {problem} is invalid: {checker.why_invalid(q)}")
    resolution = resolution or robot.default_resolution
    planning = PlanningProblem(start=start, goal=goal, lower=robot.lower(), upper=robot.upper(), goal_tolerance=problem.goal_rad)
    return Setup(robot, obstacles, checker, make_primitives(checker, resolution), planning, Path(problem.map).stem, resolution)


class ProgressPrinter(Termination):
    """A termination condition that never stops the search but prints its progress.

    The core planners evaluate their termination condition once per iteration; combined first in
    ``any_of(printer, limits...)`` this prints ``line(iteration)`` every ``every`` iterations
    without touching the planners' code.
    """

    description = "progress printer"

    def __init__(self, every: int, line, stream=None):
        self.every = int(every)
        self.line = line
        self.stream = stream or sys.stdout
        self.last = -1  # last iteration printed

    def __call__(self) -> bool:
        iteration = self.progress.iterations
        if self.every > 0 and iteration > 0 and iteration % self.every == 0 and iteration != self.last:
            self.last = iteration
            print(self.line(iteration), file=self.stream, flush=True)
        return False


def tree_progress(planner, goal, goal_distances=None):
    """Progress line of a core tree planner: iteration, nodes, distance of the newest vertex to the
    goal and of the closest one.  ``goal_distances(states)`` defaults to the robot's metric."""

    def line(iteration: int) -> str:
        tree = planner.tree
        d = goal_distances(tree.states) if goal_distances else tree.nn.distances(goal)
        return (f"Iteration {iteration}, nodes: {len(tree)}, distance to goal: {float(d[tree.nn.size - 1]):.3f} "
                f"(closest {float(np.min(d)):.3f})")

    return line


def termination_for(max_iter: int, time_limit_s: float, printer: ProgressPrinter | None = None) -> Termination:
    """Iteration limit OR wall-clock limit (the printer first, so it sees every iteration)."""
    limits = [iteration_limit(max_iter), time_limit(time_limit_s)]
    return any_of(printer, *limits) if printer is not None else any_of(*limits)


def report_result(setup: Setup, result: PlanResult, planner_name: str) -> int:
    """Print the outcome (report-style last line) and return the exit status."""
    print(f"Iteration: {result.iterations}, Nodes: {result.graph_states}")
    if result.solved:
        print(f"{planner_name}: path found with {len(result.path)} waypoints, length {result.cost:.3f} "
              f"({PATH_UNITS[setup.robot.name]}), in {result.time:.3f} s "
              f"({result.state_checks} configurations collision-checked)")
        for q in result.path:
            print(f"  waypoint {format_config(q)}")
        return 0
    print(f"No path found: {planner_name} stopped after {result.iterations} iterations and {result.time:.2f} s "
          f"({result.message})", flush=True)
    return EXIT_NO_PATH


def output_name(args, script: str, setup: Setup, kind: str, extension: str) -> str:
    prefix = args.out_prefix or f"{script}_{setup.map_name}_{setup.robot.name}"
    return f"{prefix}_{kind}.{extension}"


def draw_cspace_obstacles(ax, checker: CollisionChecker, cells: int = 200):
    """Shade the arm's C-obstacle (a grid of configurations checked in one batched call)."""
    grid = np.linspace(-math.pi, math.pi, cells, endpoint=False) + math.pi / cells
    t1, t2 = np.meshgrid(grid, grid, indexing="xy")
    free = checker.collision_free(np.stack([t1.ravel(), t2.ravel()], axis=1)).reshape(cells, cells)
    ax.imshow(~free, origin="lower", extent=(-math.pi, math.pi, -math.pi, math.pi), cmap="Greys", vmin=0, vmax=2.5,
              interpolation="nearest")


def plot_search(setup: Setup, edges, path, filename: str, title: str, nodes=None, trajectories=None, show=False) -> str:
    """Roadmap or tree with the path: the workspace for freeBody/car, the C-space torus (and the
    workspace) for the arm.  ``edges`` (E, 2, d) pairs of configurations; ``trajectories`` (car) a
    list of (K, 4) state arrays drawn instead of straight edges."""
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    robot = setup.robot
    path = None if path is None else np.asarray(path, dtype=float)
    if isinstance(robot, Arm):
        fig, (ax, ax_w) = plt.subplots(1, 2, figsize=(11, 5.5))
        draw_cspace_obstacles(ax, setup.checker)
        if len(edges):
            ax.add_collection(LineCollection(cspace_segments(robot, edges), colors="tab:blue", linewidths=0.5, alpha=0.6))
        if nodes is not None and len(nodes):
            ax.plot(nodes[:, 0], nodes[:, 1], ".", color="tab:blue", markersize=2)
        if path is not None and len(path) > 1:
            pairs = np.stack([path[:-1], path[1:]], axis=1)
            ax.add_collection(LineCollection(cspace_segments(robot, pairs), colors="tab:green", linewidths=2.0))
        ax.plot(*setup.problem.start, "o", color="tab:purple", label="start")
        ax.plot(*setup.problem.goal, "*", color="tab:orange", markersize=12, label="goal")
        ax.set_xlim(-math.pi, math.pi)
        ax.set_ylim(-math.pi, math.pi)
        ax.set_aspect("equal")
        ax.set_xlabel("theta1 (rad)")
        ax.set_ylabel("theta2 (rad)")
        ax.set_title(title + "\nC-space (grey: C-obstacle; the torus wraps at the edges)", fontsize=9)
        ax.legend(loc="lower left", fontsize=8)
        setup_workspace_axes(ax_w, "workspace: arm along the path")
        draw_obstacles(ax_w, setup.obstacles)
        if path is not None:
            for q in path:
                draw_robot(ax_w, robot, q, color="tab:green", alpha=0.35, linewidth=0.4)
        draw_robot(ax_w, robot, setup.problem.start, color="tab:purple", alpha=0.9)
        draw_robot(ax_w, robot, setup.problem.goal, color="tab:orange", alpha=0.9)
    else:
        fig, ax = plt.subplots(figsize=(6, 6))
        setup_workspace_axes(ax, title)
        draw_obstacles(ax, setup.obstacles)
        if trajectories is not None:
            ax.add_collection(LineCollection([t[:, :2] for t in trajectories], colors="tab:blue", linewidths=0.5, alpha=0.6))
        elif len(edges):
            ax.add_collection(LineCollection(np.asarray(edges)[:, :, :2], colors="tab:blue", linewidths=0.5, alpha=0.6))
        if nodes is not None and len(nodes):
            ax.plot(nodes[:, 0], nodes[:, 1], ".", color="tab:blue", markersize=2)
        if path is not None:
            ax.plot(path[:, 0], path[:, 1], "-", color="tab:green", linewidth=2.0)
        draw_robot(ax, robot, setup.problem.start, color="tab:purple", alpha=0.9)
        draw_robot(ax, robot, setup.problem.goal, color="tab:orange", alpha=0.9)
    fig.tight_layout()
    return finish_figure(fig, filename, show)


def tree_edges(tree) -> np.ndarray:
    """(E, 2, d) parent/child configuration pairs of a core Tree's live vertices."""
    alive = tree.nn.alive
    children = [i for i in range(tree.slots) if alive[i] and tree.parent[i] >= 0]
    if not children:
        return np.zeros((0, 2, tree.states.shape[1]))
    parents = [tree.parent[i] for i in children]
    return np.stack([tree.states[parents], tree.states[children]], axis=1)


def write_outputs(args, script: str, setup: Setup, result: PlanResult, edges, nodes=None, trajectories=None,
                  animation_frames=None, title_extra: str = "") -> None:
    """Save the search figure (PNG) and, unless --no_animation, the path animation (GIF); print where."""
    title = (f"{script}: {setup.robot.name} on {setup.map_name}, iteration {result.iterations}, "
             f"nodes {result.graph_states}{title_extra}")
    drawn_path = animation_frames if animation_frames is not None else result.path  # the car's path is its trajectory
    if args.save_path and result.solved:
        np.savetxt(args.save_path, drawn_path, fmt="%.17g",
                   header=f"{script} {setup.robot.name} on {setup.map_name}: " + " ".join(setup.robot.labels))
        print(f"path written to {Path(args.save_path).resolve()}")
    png = plot_search(setup, edges, drawn_path, output_name(args, script, setup, "search", "png"), title,
                      nodes=nodes, trajectories=trajectories, show=args.show)
    print(f"search figure saved to {png}")
    if result.solved and not args.no_animation:
        gif = animate_path(setup.robot, setup.obstacles, result.path, output_name(args, script, setup, "path", "gif"),
                           max_frames=args.frames, title=f"{setup.robot.name} on {setup.map_name}",
                           trajectory=animation_frames)
        print(f"path animation saved to {gif}")
