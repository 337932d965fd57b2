"""The Separating Axis Theorem for rotated rectangles, per pair (as the report) and batched.

Two convex shapes are disjoint iff some axis separates their projections; for polygons the edge
normals are enough (Gottschalk, Lin & Manocha 1996, "OBBTree"; Ericson, *Real-Time Collision
Detection* 2005, sec. 4.4.1 and 5.2.1). :func:`polygons_overlap` is the readable pair-by-pair test
of the report; :func:`separated` is the same test written for arrays, so that one call checks N
configurations x K robot rectangles x M obstacles (the planners spend most of their time there).
"""

from __future__ import annotations

import numpy as np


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
