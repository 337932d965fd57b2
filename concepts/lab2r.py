"""Shared pieces of the manual's §2 scripts: the planar 2R arm, its obstacles, the C-grid, CLI and figures.

The running example of the lab manual (§2): a planar arm with two revolute joints, links of
length l1 = l2 = 1 m drawn as line segments base → elbow → tip, joint limits (−π/2, π/2) on both
joints, and one obstacle in the plane (an axis-aligned rectangle or a circle).

Forward kinematics (planar 2R)::

    elbow = (l1 cos θ1,                   l1 sin θ1)
    tip   = elbow + (l2 cos(θ1 + θ2),     l2 sin(θ1 + θ2))

Collision model.  A configuration collides when one of the two link segments comes within the
clearance margin ``margin`` (metres) of the obstacle: ``distance(link, obstacle) <= margin``.  The
distance is exact (segment–rectangle and segment–circle), so ``margin = 0`` is the exact
intersection test.  The default margin is the lab's ``EPS_OBS = 0.055``, applied as a real distance
in metres.  (The original scripts applied it to the circle in metres but, for the rectangle, to the
dimensionless Liang–Barsky clip parameters, which grows the rectangle by an amount that depends on
the link's direction; see ``astar_search.py --help``.)

Everything here is vectorised over many configurations: arrays of shape (N, 2) in, (N,) out.
This module is imported by the concept scripts next to it; it has no side effects on import.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import project_env

project_env.require()

import numpy as np

# argparse types (one set for every CLI); the lab scripts use them as lab2r.<name>
from robot_3r_description.cli_types import boolean as str2bool
from robot_3r_description.cli_types import finite_float, nonnegative_float, positive_float
from robot_3r_description.cli_types import int_at_least as int_at_least
from robot_3r_description.expr import angle_type, shield_negative_angles

# ------------------------------------------------------------------ defaults (lab5 utils/params.py)

LINK_LENGTHS = (1.0, 1.0)
JOINT_LIMITS = (-math.pi / 2, math.pi / 2)
RECT_OBS = (0.05, 1.25, 0.75, 0.75)  # bottom-left x, y, width, height (m)
RECT_OBS_ASTAR = (1.5, 0.0, 0.75, 0.75)
EPS_OBS = 0.055  # clearance margin (m)
M_GRID = 100  # C-grid cells per joint
M_WKSP = 50  # C-space cells per joint for the tree plots
SEED = 42


def circle_from_rect(rect) -> tuple[float, float, float]:
    """The lab's default circle: centred in the rectangle, radius min(width, height) / 2."""
    x, y, width, height = rect
    return (x + width / 2, y + height / 2, min(width, height) / 2)


CIRC_OBS = circle_from_rect(RECT_OBS)  # (0.425, 1.625, 0.375)
CIRC_OBS_ASTAR = circle_from_rect(RECT_OBS_ASTAR)  # (1.875, 0.375, 0.375)

OBSTACLE_COLOR = "gray"
PATH_COLOR = "#FD3DB5"
VALID_PATH_COLOR = "#4616a0"
INVALID_PATH_COLOR = "#ff0000"
LINK_COLORS = ("#1f77b4", "#ff7f0e")


# ------------------------------------------------------------------ kinematics

def forward_kinematics(q, link_lengths=LINK_LENGTHS) -> np.ndarray:
    """Base, elbow and tip positions for configurations ``q`` ((2,) or (N, 2)) → (N, 3, 2)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    l1, l2 = link_lengths
    theta1, theta12 = q[:, 0], q[:, 0] + q[:, 1]
    points = np.zeros((q.shape[0], 3, 2))
    points[:, 1, 0] = l1 * np.cos(theta1)
    points[:, 1, 1] = l1 * np.sin(theta1)
    points[:, 2, 0] = points[:, 1, 0] + l2 * np.cos(theta12)
    points[:, 2, 1] = points[:, 1, 1] + l2 * np.sin(theta12)
    return points


def _point_segment_distance(points, seg_a, seg_b) -> np.ndarray:
    """Distance from points (N, 2) to segments a→b (N, 2): clamp the projection parameter to [0, 1]."""
    ab = seg_b - seg_a
    length2 = np.einsum("ij,ij->i", ab, ab)
    t = np.einsum("ij,ij->i", points - seg_a, ab) / np.where(length2 > 0, length2, 1.0)
    t = np.clip(t, 0.0, 1.0)
    closest = seg_a + t[:, None] * ab
    return np.linalg.norm(points - closest, axis=1)


@dataclass(frozen=True)
class Rect:
    """Axis-aligned rectangle given by its bottom-left corner (x, y), width and height (m)."""

    x: float
    y: float
    width: float
    height: float
    kind = "rect"
    label = "rectangular"

    @property
    def corners(self) -> np.ndarray:
        x0, y0, x1, y1 = self.x, self.y, self.x + self.width, self.y + self.height
        return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])

    def segments_intersect(self, seg_a, seg_b) -> np.ndarray:
        """Exact segment–rectangle overlap by Liang–Barsky clipping of a + t(b − a), t ∈ [0, 1].

        Per axis the segment is inside the slab for t between (lo − a)/d and (hi − a)/d; the segment
        meets the rectangle when the intersection of both t-intervals with [0, 1] is non-empty.
        A segment parallel to an axis (d = 0) is inside that slab for all t or for none.
        """
        t_low = np.zeros(seg_a.shape[0])
        t_high = np.ones(seg_a.shape[0])
        bounds = ((self.x, self.x + self.width), (self.y, self.y + self.height))
        with np.errstate(divide="ignore", invalid="ignore"):
            for axis, (low, high) in enumerate(bounds):
                start, delta = seg_a[:, axis], seg_b[:, axis] - seg_a[:, axis]
                parallel = delta == 0.0
                t1 = (low - start) / delta
                t2 = (high - start) / delta
                enter = np.where(parallel, np.where((start >= low) & (start <= high), -np.inf, np.inf),
                                 np.minimum(t1, t2))
                leave = np.where(parallel, np.where((start >= low) & (start <= high), np.inf, -np.inf),
                                 np.maximum(t1, t2))
                t_low = np.maximum(t_low, enter)
                t_high = np.minimum(t_high, leave)
        return t_low <= t_high

    def segment_distance(self, seg_a, seg_b) -> np.ndarray:
        """Exact distance between segments (N, 2)→(N, 2) and the rectangle (0 when they overlap).

        Two disjoint convex polygons in the plane are closest at a vertex of one of them, so the
        distance is the minimum over: the segment's end points to the rectangle, and the
        rectangle's corners to the segment.
        """
        low = np.array([self.x, self.y])
        high = low + np.array([self.width, self.height])

        def point_box(points):
            gap = np.maximum(np.maximum(low - points, points - high), 0.0)
            return np.linalg.norm(gap, axis=1)

        candidates = [point_box(seg_a), point_box(seg_b)]
        candidates += [_point_segment_distance(np.broadcast_to(corner, seg_a.shape), seg_a, seg_b)
                       for corner in self.corners]
        distance = np.min(candidates, axis=0)
        return np.where(self.segments_intersect(seg_a, seg_b), 0.0, distance)

    def bounds(self):
        return np.array([self.x, self.y]), np.array([self.x + self.width, self.y + self.height])

    def patch(self, **style):
        from matplotlib.patches import Rectangle

        return Rectangle((self.x, self.y), self.width, self.height, **style)

    def describe(self) -> str:
        return f"rectangle at ({self.x}, {self.y}), {self.width} m x {self.height} m"


@dataclass(frozen=True)
class Circle:
    """Disc with centre (cx, cy) and radius r (m)."""

    cx: float
    cy: float
    r: float
    kind = "circle"
    label = "circular"

    def centre_distance(self, seg_a, seg_b) -> np.ndarray:
        """Distance from the centre to the segments (what the manual prints as "Min. dist")."""
        centre = np.broadcast_to(np.array([self.cx, self.cy]), seg_a.shape)
        return _point_segment_distance(centre, seg_a, seg_b)

    def segment_distance(self, seg_a, seg_b) -> np.ndarray:
        """Exact distance between segments and the disc: centre distance minus r, at least 0."""
        return np.maximum(self.centre_distance(seg_a, seg_b) - self.r, 0.0)

    def bounds(self):
        return np.array([self.cx - self.r, self.cy - self.r]), np.array([self.cx + self.r, self.cy + self.r])

    def patch(self, **style):
        from matplotlib.patches import Circle as CirclePatch

        return CirclePatch((self.cx, self.cy), self.r, **style)

    def describe(self) -> str:
        return f"circle centred at ({self.cx}, {self.cy}), radius {self.r} m"


def link_distances(obstacle, q, link_lengths=LINK_LENGTHS, centre=False) -> np.ndarray:
    """Distance of each link to the obstacle, shape (N, 2); ``centre`` gives a circle's centre distance."""
    points = forward_kinematics(q, link_lengths)
    measure = obstacle.centre_distance if centre else obstacle.segment_distance
    return np.stack([measure(points[:, 0], points[:, 1]), measure(points[:, 1], points[:, 2])], axis=1)


def in_collision(obstacle, q, link_lengths=LINK_LENGTHS, margin=EPS_OBS) -> np.ndarray:
    """True where a link comes within ``margin`` metres of the obstacle (``distance <= margin``)."""
    return np.min(link_distances(obstacle, q, link_lengths), axis=1) <= margin


def joint_grid(joint_limits=JOINT_LIMITS, cells=M_GRID) -> np.ndarray:
    """Cell centres of the C-grid per joint: ``linspace(lo, hi, M)``, cell (i, j) ↔ (θ[i], θ[j])."""
    return np.linspace(joint_limits[0], joint_limits[1], cells)


def cspace_grid(obstacle, link_lengths=LINK_LENGTHS, joint_limits=JOINT_LIMITS, cells=M_GRID,
                margin=EPS_OBS) -> tuple[np.ndarray, np.ndarray]:
    """Occupancy of the C-grid: (θ, occupied) with occupied[i, j] for q = (θ[i], θ[j])."""
    theta = joint_grid(joint_limits, cells)
    theta1, theta2 = np.meshgrid(theta, theta, indexing="ij")
    q = np.stack([theta1.ravel(), theta2.ravel()], axis=1)
    return theta, in_collision(obstacle, q, link_lengths, margin).reshape(cells, cells)


# ------------------------------------------------------------------ command line

class LabArgumentParser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors are one line on stderr and exit code 2."""

    def __init__(self, **kwargs):
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(**kwargs)

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")

    def parse_lab_args(self, argv=None):
        """Parse ``argv`` after the two copy-paste repairs described in :func:`normalise_argv`."""
        return self.parse_args(normalise_argv(sys.argv[1:] if argv is None else argv))


_CONTINUATION = re.compile(r"^\s+(--[A-Za-z_]+)$")


def normalise_argv(argv):
    """Accept the manual's commands as printed.

    * ``-np.pi/2`` typed without the manual's quoting trick becomes ``" -np.pi/2"`` (argparse would
      take it for an option).
    * A PDF line break pasted as ``\\ --max_iter`` reaches us as the single argument ``" --max_iter"``;
      the blank is dropped so the flag is recognised.
    """
    argv = [(_CONTINUATION.match(arg).group(1) if _CONTINUATION.match(arg) else arg) for arg in argv]
    return shield_negative_angles(argv)


def bool_flag(parser, name, default, help_text):
    parser.add_argument(name, type=str2bool, nargs="?", const=True, default=default, metavar="BOOL",
                        help=f"{help_text} (true/false; the flag alone means true; default {default})")


def add_arm_flags(parser, with_limits=True):
    parser.add_argument("--link_lengths", type=positive_float, nargs=2, default=list(LINK_LENGTHS),
                        metavar=("L1", "L2"), help="link lengths in m (default 1.0 1.0)")
    if with_limits:
        parser.add_argument("--joint_limits", type=angle_type, nargs=2, default=list(JOINT_LIMITS),
                            metavar=("LOW", "HIGH"),
                            help='joint limits in rad, the same for both joints (default " -np.pi/2" np.pi/2)')


def add_obstacle_flags(parser, rect_default=RECT_OBS, circ_default=None, margin=True):
    circ_default = circle_from_rect(rect_default) if circ_default is None else circ_default
    parser.add_argument("--obstacle_type", choices=("rect", "circle"), default="rect",
                        help="obstacle shape (default rect)")
    parser.add_argument("--rect_params", type=finite_float, nargs=4, default=list(rect_default),
                        metavar=("X", "Y", "W", "H"),
                        help=f"rectangle: bottom-left x, y, width, height in m (default {fmt(rect_default)})")
    parser.add_argument("--circ_params", type=finite_float, nargs=3, default=list(circ_default),
                        metavar=("CX", "CY", "R"),
                        help=f"circle: centre x, y and radius in m (default {fmt(circ_default)})")
    if margin:
        parser.add_argument("--margin", type=nonnegative_float, default=EPS_OBS,
                            help=f"clearance margin in m: a link closer than this to the obstacle "
                                 f"collides; 0 = exact intersection test (default {EPS_OBS}, the lab's EPS_OBS)")


def add_figure_flags(parser, save_default=False, show_default=True):
    bool_flag(parser, "--save_fig", save_default, "write the figures as PNG files in the working directory")
    bool_flag(parser, "--show_fig", show_default,
              "open a window; without a display the figure is saved to a PNG instead")


def check_common(parser, args):
    """Semantic checks argparse cannot express; each failure is a one-line usage error (exit 2)."""
    if hasattr(args, "joint_limits") and not args.joint_limits[0] < args.joint_limits[1]:
        parser.error(f"--joint_limits: lower limit must be below the upper one, got {fmt(args.joint_limits)}")
    if hasattr(args, "rect_params") and not (args.rect_params[2] > 0 and args.rect_params[3] > 0):
        parser.error(f"--rect_params: width and height must be > 0, got {fmt(args.rect_params)}")
    if hasattr(args, "circ_params") and not args.circ_params[2] > 0:
        parser.error(f"--circ_params: radius must be > 0, got {fmt(args.circ_params)}")


def make_obstacle(args):
    return Rect(*args.rect_params) if args.obstacle_type == "rect" else Circle(*args.circ_params)


def fmt(values, digits=4) -> str:
    return "[" + ", ".join(f"{float(v):.{digits}g}" for v in values) + "]"


# ------------------------------------------------------------------ figures

_NON_INTERACTIVE = {"agg", "pdf", "ps", "svg", "pgf", "cairo", "template", "module://matplotlib_inline.backend_inline"}


def pyplot():
    """Import pyplot lazily (``--help`` and usage errors stay fast and need no display)."""
    import matplotlib

    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        matplotlib.use("Agg")  # no display: render off-screen instead of failing to open a window
    import matplotlib.pyplot as plt

    return plt


def has_display() -> bool:
    plt = pyplot()
    return plt.get_backend().lower() not in _NON_INTERACTIVE


def finish_figures(figures, args):
    """Save and/or show ``figures`` ({file stem: Figure}) as the --save_fig/--show_fig flags ask.

    --save_fig true writes every figure as <stem>.png in the working directory.  --show_fig opens
    the windows when there is a display; without one (SSH, CI, MPLBACKEND=Agg) the figures are saved
    instead, so asking to see a figure never ends in nothing.  Each written path is printed.
    """
    plt = pyplot()
    show = getattr(args, "show_fig", False)
    interactive = show and has_display()
    if getattr(args, "save_fig", False) or (show and not interactive):
        reason = "" if getattr(args, "save_fig", False) else " (no display; --show_fig false skips this)"
        for stem, figure in figures.items():
            path = Path.cwd() / f"{stem}.png"
            figure.savefig(path, dpi=100, bbox_inches="tight")
            print(f"Saved figure: {path}{reason}")
    if interactive:
        plt.show()
    for figure in figures.values():
        plt.close(figure)


def draw_obstacle(ax, obstacle, **style):
    style = {"facecolor": OBSTACLE_COLOR, "edgecolor": "black", "alpha": 0.6, **style}
    ax.add_patch(obstacle.patch(**style))


def draw_arm(ax, q, link_lengths, color=None, alpha=1.0, label=None, linewidth=4):
    points = forward_kinematics(q, link_lengths)[0]
    colors = LINK_COLORS if color is None else (color, color)
    for link in range(2):
        ax.plot(points[link:link + 2, 0], points[link:link + 2, 1], "-", color=colors[link], alpha=alpha,
                linewidth=linewidth, solid_capstyle="round", label=label if link == 0 else None)
    ax.plot(points[:2, 0], points[:2, 1], "o", color="black", markersize=6, alpha=alpha)
    ax.plot(points[2, 0], points[2, 1], "s", color="black", markersize=5, alpha=alpha)


def setup_workspace_axes(ax, link_lengths, title, obstacle=None):
    """Square, equal-aspect axes that hold the arm's reach (dotted circle) and the obstacle."""
    reach = sum(link_lengths) * 1.1
    low, high = np.array([-reach, -reach]), np.array([reach, reach])
    if obstacle is not None:
        obs_low, obs_high = obstacle.bounds()
        low, high = np.minimum(low, obs_low - 0.1), np.maximum(high, obs_high + 0.1)
    centre, half = (low + high) / 2, np.max(high - low) / 2
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title)
    ax.add_patch(_reach_circle(sum(link_lengths)))


def _reach_circle(radius):
    from matplotlib.patches import Circle as CirclePatch

    return CirclePatch((0, 0), radius, fill=False, linestyle=":", edgecolor="black", alpha=0.4)


def draw_cspace(ax, theta, occupied, title, cmap_free="white"):
    """Shade the C-obstacle cells of a grid (theta per joint, occupied[i, j]) in the (θ1, θ2) plane."""
    from matplotlib.colors import ListedColormap

    step = theta[1] - theta[0] if len(theta) > 1 else 1.0
    extent = (theta[0] - step / 2, theta[-1] + step / 2, theta[0] - step / 2, theta[-1] + step / 2)
    ax.imshow(occupied.T.astype(float), origin="lower", extent=extent, cmap=ListedColormap([cmap_free, OBSTACLE_COLOR]),
              vmin=0, vmax=1, interpolation="nearest", aspect="equal")
    ax.set_xlabel(r"$\theta_1$ (rad)")
    ax.set_ylabel(r"$\theta_2$ (rad)")
    ax.set_title(title)
