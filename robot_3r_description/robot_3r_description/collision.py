"""The 3R arm's collision checker: obstacles with a clearance margin, self-collision, joint limits.

What counts as a collision (the lab's "proximity" checker, §4.4 of the lab facts, with its two
gaps fixed: the collision origins, and the self-collision it never checked):

* every link box link1..link3 is placed at its URDF **collision origin** (the lab forgot the
  0.2 / 0.2 / 0.125 m offsets and checked boxes centred on the joints);
* a configuration is invalid when the signed distance d of any of link1..link3 to any obstacle is
  below the clearance margin ``min_obs_dist`` (0.1 m by default):  d < min_obs_dist; with a
  margin of 0, when the boxes touch or overlap (d < TOUCH_TOLERANCE = 1e-9 m, for float rounding);
* self-collision: every pair of robot boxes that the SRDF does not disable (adjacent links and the
  lab's "Never" pairs) must not touch: for robot_3r that is link2 and link3 against base_link and
  link0 (the arm folding back onto its own pedestal);
* every joint inside its limits.

Two implementations live here:

:class:`ArmCollisionChecker` is the fast one the planners use. ``valid(Q)`` checks N
configurations without a Python loop per configuration, in three stages of increasing cost, each
run only on the box pairs the previous stage could not decide:

1. batched forward kinematics, then world axis-aligned bounds (AABBs) of every link box; if the
   AABB distance (a lower bound on the box distance) already reaches the margin, the pair is fine;
   if three points on the link's long axis come closer than the margin (an upper bound), it is a
   collision;
2. the separating-axis test (``boxdist.sat_max_gap``) gives a tighter lower bound, and proves
   overlap (gap ≤ 0), which is a collision;
3. what is left (0 < lower bound < margin) gets an upper bound from the 16 vertex-to-box distances
   (below the margin: collision), and, if still undecided, the exact distance including the 144
   edge-edge pairs (``boxdist.separated_distance``).

Edges: ``motions_valid(starts, ends, resolution)`` (and ``is_motion_valid`` for one edge) checks
the edge's configurations at ``resolution`` (``motion.edges_states``, max-norm steps) and
refines the steps next to configurations within tau = 0.1 m/rad · resolution of the margin, so that
an accepted edge keeps the margin between its checked configurations too (the planners' paths then
pass a re-check at a 10x finer resolution; the scheme and the measured dip figures are in its
docstring). The planners reach it through their motion validator,
``robot_3r_planners.arm_edges.RefinedMotionValidator``. ``valid_two`` answers at two margins in one
pass for it, and ``valid(qs, clearance=...)`` overrides the margin for one call.

Distances are exact (``boxdist`` module): python-fcl's box-box distance overestimates some
separations by up to ~0.1 m (fcl issue #508), which near a 0.1 m margin would accept
configurations that are too close.

:class:`FclLoopChecker` is the straightforward per-configuration python-fcl loop: the reference the
tests compare against (``fcl.collide`` for overlap) and the baseline of the speed benchmark
(``robot_3r_planners/bench/collision_speed.py``).
"""
from __future__ import annotations

import math
import numbers

import fcl
import numpy as np

from . import boxdist
from .model import RobotModel, load_robot
from .motion import edges_states
from .scene import Scene, load_scene

__all__ = ["ArmCollisionChecker", "FclLoopChecker", "OBSTACLE_LINKS", "TOUCH_TOLERANCE",
           "EDGE_DIP_PER_RAD", "EDGE_REFINE_LEVELS", "EDGE_REFINE_FACTOR", "edge_configurations"]

#: Links tested against obstacles (the lab's planners: every link except base_link, link0, world).
OBSTACLE_LINKS = ("link1", "link2", "link3")
#: Boxes closer than this (m) count as touching, so that a zero margin still rejects contact
#: despite float rounding (cos(pi/2) is 6e-17, not 0).
TOUCH_TOLERANCE = 1e-9
#: Bound on the clearance dip between two edge configurations r rad apart, per rad (m/rad): tau(r)
#: = EDGE_DIP_PER_RAD · r; measured in ArmCollisionChecker.motions_valid's docstring.
EDGE_DIP_PER_RAD = 0.1
#: Refinement rounds of an edge check, each splitting the steps next to a near-margin configuration
#: into EDGE_REFINE_FACTOR steps: 0.1 rad → 0.01 → 0.001 rad.
EDGE_REFINE_LEVELS = 2
EDGE_REFINE_FACTOR = 10


def edge_configurations(q1, q2, resolution: float) -> np.ndarray:
    """Configurations along the straight joint-space segment q1 → q2, both ends included.

    q1 followed by ``motion.edges_states`` with max-norm steps: K = ceil(‖q2 - q1‖∞ /
    resolution) steps (at least 1), q_k = q1 + (k/K)(q2 - q1) for k = 0..K, so consecutive
    configurations are at most ``resolution`` apart in every joint, as the lab's path_resolution
    intends. Returns an array (K+1, 3).
    """
    a = np.asarray(q1, dtype=float).reshape(-1)
    b = np.asarray(q2, dtype=float).reshape(-1)
    if a.shape != b.shape:
        raise ValueError(f"edge ends must have the same shape, got {a.shape} and {b.shape}")
    if not (np.isfinite(resolution) and resolution > 0):
        raise ValueError(f"resolution must be a positive number, got {resolution}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ValueError("edge ends must be finite")
    states, _ = edges_states(a, b, resolution, "max")
    return np.vstack([a[None, :], states])


class ArmCollisionChecker:
    """Batched validity checker of robot_3r configurations in a box scene.

    Parameters
    ----------
    scene : Scene, or a name/path for ``load_scene`` ("sparse", "dense", "my.yaml").
    robot : RobotModel (default ``load_robot()``).
    clearance : the margin ``min_obs_dist`` in metres (≥ 0): signed distance of link1..link3 to an
        obstacle below it is a collision. 0 means touching or overlapping only.
    self_collision : also check the non-disabled robot link pairs.
    self_clearance : margin for self-collision pairs (default 0: touching/overlap only).
    chunk_size : configurations processed per numpy batch (keeps arrays in cache).
    fast_path : use the OBB-against-AABB formulas where they apply (default); False sends every
        pair through the general OBB-OBB code (same answers, slower; used by the tests).

    Attributes
    ----------
    checks : number of configurations checked so far (every call adds its configurations).
    min_obs_dist : the obstacle clearance margin.
    pairs : tuple of (robot link, other body label, kind) for every tested pair; kind is
        "obstacle" or "self".
    """

    def __init__(self, scene, robot: RobotModel | None = None, clearance: float = 0.1,
                 self_collision: bool = True, self_clearance: float = 0.0,
                 chunk_size: int = 2048, fast_path: bool = True):
        self.robot = robot if robot is not None else load_robot()
        self.scene = scene if isinstance(scene, Scene) else load_scene(scene)
        for name, value in (("clearance", clearance), ("self_clearance", self_clearance)):
            if isinstance(value, bool) or not isinstance(value, numbers.Real) \
                    or not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        if int(chunk_size) < 1:
            raise ValueError(f"chunk_size must be >= 1, got {chunk_size!r}")
        self.min_obs_dist = float(clearance)
        self.self_clearance = float(self_clearance)
        self.self_collision = bool(self_collision)
        self.chunk_size = int(chunk_size)
        self.fast_path = bool(fast_path)
        self.checks = 0
        self._build_bodies()

    # ------------------------------------------------------------------ set-up
    def _build_bodies(self) -> None:
        """Index every box (robot boxes first, then obstacles) and list the pairs to test.

        Pairs of a moving robot box against a fixed axis-aligned box (all obstacles, and base_link /
        link0 for self-collision) take the fast OBB-AABB path; any other pair (two moving links,
        or a rotated fixed box, which robot_3r does not have) takes the general OBB-OBB path.
        """
        robot = self.robot
        boxes = robot.link_boxes
        n_robot = len(boxes)
        self._robot_links = tuple(b.link for b in boxes)
        self._moving = np.array([b.link not in robot.static_links for b in boxes])
        self._moving_index = np.cumsum(self._moving) - 1  # robot box -> index among moving boxes
        self._moving_links = tuple(link for link, m in zip(self._robot_links, self._moving) if m)
        self._coll_rot = np.array([b.origin_transform[:3, :3] for b in boxes])  # (5, 3, 3)
        self._coll_pos = np.array([b.origin_transform[:3, 3] for b in boxes])  # (5, 3)
        self._coll_rot_is_eye = [bool(np.array_equal(r, np.eye(3))) for r in self._coll_rot]
        obstacles = self.scene.boxes
        self._labels = self._robot_links + tuple(b.label for b in obstacles)
        self._half = np.concatenate([np.array([b.half_size for b in boxes]),
                                     self.scene.half_sizes]).reshape(-1, 3)  # (B, 3)
        self._moving_half = self._half[:n_robot][self._moving]  # (nm, 3)
        self._moving_half_col = self._moving_half[:, :, None]  # (nm, 3, 1) for |R| h products
        # Static poses: robot boxes at any q (only static ones are used) and obstacles (R = I).
        static_poses = robot.link_box_poses(np.zeros(3))[0]
        n_bodies = n_robot + len(obstacles)
        self._static_c = np.zeros((n_bodies, 3))
        self._static_r = np.tile(np.eye(3), (n_bodies, 1, 1))
        self._static_c[:n_robot] = static_poses[:, :3, 3]
        self._static_r[:n_robot] = static_poses[:, :3, :3]
        self._static_c[n_robot:] = self.scene.centers
        is_static = np.concatenate([~self._moving, np.ones(len(obstacles), dtype=bool)])
        axis_aligned = np.array([np.array_equal(r, np.eye(3)) for r in self._static_r])
        ia, ib, margin, kinds = [], [], [], []
        for link in OBSTACLE_LINKS:
            for k in range(len(obstacles)):
                ia.append(self._robot_links.index(link))
                ib.append(n_robot + k)
                margin.append(self.min_obs_dist)
                kinds.append("obstacle")
        if self.self_collision:
            for a, b in robot.self_collision_pairs():
                if a in robot.static_links:  # name the moving link first in messages
                    a, b = b, a
                ia.append(self._robot_links.index(a))
                ib.append(self._robot_links.index(b))
                margin.append(self.self_clearance)
                kinds.append("self")
        self._ia = np.array(ia, dtype=int).reshape(-1)
        self._ib = np.array(ib, dtype=int).reshape(-1)
        # Invalid iff d < m with m = max(margin, TOUCH_TOLERANCE): one strict test for all cases.
        self._margin = np.maximum(np.array(margin, dtype=float), TOUCH_TOLERANCE)
        self._kinds = tuple(kinds)
        self.pairs = tuple((self._labels[a], self._labels[b], kind)
                           for a, b, kind in zip(ia, ib, kinds))
        self._obstacle_pairs = np.array([k == "obstacle" for k in kinds], dtype=bool)
        # Pairs of two fixed boxes never change: decide them once, here.
        a_static = is_static[self._ia]
        b_static = is_static[self._ib]
        both_static = a_static & b_static
        self._static_ok = True
        if np.any(both_static):
            idx = np.nonzero(both_static)[0]
            d = boxdist.signed_distance(self._static_c[self._ia[idx]], self._static_r[self._ia[idx]],
                                        self._half[self._ia[idx]], self._static_c[self._ib[idx]],
                                        self._static_r[self._ib[idx]], self._half[self._ib[idx]])
            self._static_ok = bool(np.all(d >= self._margin[idx]))
        # ia is always a robot box; the fast path needs it moving and ib fixed and axis-aligned.
        fast = (~a_static) & b_static & axis_aligned[self._ib] & self.fast_path
        general = (~both_static) & (~fast)
        self._fast = np.nonzero(fast)[0]
        self._general = np.nonzero(general)[0]
        self._fast_a = self._moving_index[self._ia[self._fast]]  # index among moving boxes
        self._fast_cb = self._static_c[self._ib[self._fast]]  # (Kf, 3)
        self._fast_hb = self._half[self._ib[self._fast]]
        self._fast_m = self._margin[self._fast]
        self._margin_cache = {(self.min_obs_dist, 0.0): (self._margin, self._fast_m)}

    def _margins(self, clearance, self_extra: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """(margin per pair, margin per fast pair) with the obstacle margin set to ``clearance``
        and the self-collision margins raised by ``self_extra``."""
        if clearance is None and self_extra == 0.0:
            return self._margin, self._fast_m
        key = (self.min_obs_dist if clearance is None else float(clearance), float(self_extra))
        found = self._margin_cache.get(key)
        if found is None:
            if not (math.isfinite(key[0]) and key[0] >= 0):
                raise ValueError(f"clearance must be a finite number >= 0, got {clearance!r}")
            margin = np.where(self._obstacle_pairs, max(key[0], TOUCH_TOLERANCE),
                              np.maximum(self._margin, self.self_clearance + key[1]))
            found = (margin, margin[self._fast])
            if len(self._margin_cache) < 16:  # a few margins are in use at a time (edge refinement)
                self._margin_cache[key] = found
        return found

    # ------------------------------------------------------------------ geometry
    def _moving_frames(self, qs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Centres (N, nm, 3) and rotations (N, nm, 3, 3) of the moving robot boxes."""
        rp = self.robot._chain_rotations_positions(qs)  # same owner, no broadcasts
        n, nm = qs.shape[0], len(self._moving_links)
        centres, rots = np.empty((n, nm, 3)), np.empty((n, nm, 3, 3))
        for k, i in enumerate(np.nonzero(self._moving)[0]):
            rot, pos = rp[self._robot_links[i]]
            # Box pose = link frame · collision origin: R_box = R_link R_o, c = R_link o + p_link.
            centres[:, k] = rot @ self._coll_pos[i] + pos
            rots[:, k] = rot if self._coll_rot_is_eye[i] else rot @ self._coll_rot[i]
        return centres, rots

    def _box_frames(self, qs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Centres (N, B, 3) and rotations (N, B, 3, 3) of every body for configurations qs."""
        n = qs.shape[0]
        centres = np.broadcast_to(self._static_c, (n,) + self._static_c.shape).copy()
        rots = np.broadcast_to(self._static_r, (n,) + self._static_r.shape).copy()
        if np.any(self._moving):
            mc, mr = self._moving_frames(qs)
            centres[:, self._moving.nonzero()[0]] = mc
            rots[:, self._moving.nonzero()[0]] = mr
        return centres, rots

    def _pair_arrays(self, centres, rots, rows, pairs):
        """Gather the two boxes of the (configuration row, pair) combinations."""
        ia, ib = self._ia[pairs], self._ib[pairs]
        return (centres[rows, ia], rots[rows, ia], self._half[ia],
                centres[rows, ib], rots[rows, ib], self._half[ib])

    @staticmethod
    def _decide(ok, ok_hi, rows, m, m_hi, boxes, sat_fn, vertex_fn, edge_fn) -> None:
        """Stages 2-3 for undecided (row, pair) combinations at two margins m ≤ m_hi.

        Invalid at margin m means d < m for the signed distance d; a collision clears ok[row], a
        distance below m_hi clears ok_hi[row]. With ok_hi is ok and m_hi is m this is the plain
        one-margin test (the second condition of every step is then the first).
        """
        sat = sat_fn(*boxes)  # lower bound when > 0, exact (-depth) when ≤ 0, so ≤ 0 is a hit
        hit = sat <= 0.0
        ok[rows[hit]] = False
        open_ = (~hit) & (sat < m_hi) & ok[rows]  # rows already invalid need no more work
        if not np.any(open_):
            return
        rows, m, m_hi, sat = rows[open_], m[open_], m_hi[open_], sat[open_]
        boxes = tuple(x[open_] for x in boxes)
        upper = vertex_fn(*boxes)  # an achieved distance: an upper bound on d
        hit = upper < m
        ok[rows[hit]] = False
        ok_hi[rows[upper < m_hi]] = False
        # still open: the m test (sat < m ≤ upper) or the m_hi test (sat < m_hi ≤ upper)
        open_ = ok[rows] & ((~hit & (sat < m)) | ((upper >= m_hi) & ok_hi[rows]))
        if not np.any(open_):
            return
        # Stage 3, the exact distance of disjoint boxes: min(vertex distance, edge distance).
        # The vertex distance is `upper`, and on every open row it is >= m (else the row is
        # invalid already) and >= m_hi where ok_hi is still undecided: only the edges are left.
        rows, m, m_hi = rows[open_], m[open_], m_hi[open_]
        edges = edge_fn(*(x[open_] for x in boxes))
        ok[rows[edges < m]] = False
        ok_hi[rows[edges < m_hi]] = False

    def _valid_chunk(self, qs: np.ndarray, margins=None, margins_hi=None):
        """Validity of in-limit configurations qs (n, 3): the three-stage test described above.

        ``margins`` = (per pair, per fast pair) margin arrays (default: the checker's own). With
        ``margins_hi`` (larger or equal margins) returns (valid at margins, valid at margins_hi),
        one pass for both, else the validity array.
        """
        all_margin, fast_margin = margins if margins is not None else (self._margin, self._fast_m)
        n = qs.shape[0]
        ok = np.full(n, self._static_ok, dtype=bool)
        if margins_hi is None:
            ok_hi, all_hi, fast_hi = ok, all_margin, fast_margin
        else:
            ok_hi = ok.copy()
            all_hi, fast_hi = margins_hi
        if n == 0 or not self._static_ok or (self._fast.size == 0 and self._general.size == 0):
            return ok if margins_hi is None else (ok, ok_hi)
        mc, mr = self._moving_frames(qs)
        if self._fast.size:
            fa, cb, hb, margin = self._fast_a, self._fast_cb, self._fast_hb, fast_margin
            # Stage 1: world AABB of each moving box, e_i = Σ_k |R_ik| h_k, against the fixed box.
            if n <= 16:
                # small batches (one edge): numpy's fixed cost per operation dominates, so a few
                # whole-array operations win
                extent = np.matmul(np.abs(mr), self._moving_half_col)[..., 0]  # (n, nm, 3)
                gap = np.abs(mc[:, fa] - cb) - extent[:, fa] - hb  # (n, Kf, 3)
                np.maximum(gap, 0.0, out=gap)
                lb_sq = np.einsum("nki,nki->nk", gap, gap)
            else:
                # large batches: per axis on (n, Kf) arrays, small trailing axes make reductions slow
                ar = np.abs(mr)
                h = self._moving_half
                lb_sq = np.zeros((n, fa.size))
                for i in range(3):
                    extent = ar[:, :, i, 0] * h[:, 0] + ar[:, :, i, 1] * h[:, 1] + ar[:, :, i, 2] * h[:, 2]
                    gap = np.abs(mc[:, fa, i] - cb[:, i]) - extent[:, fa] - hb[:, i]
                    np.maximum(gap, 0.0, out=gap)
                    lb_sq += gap * gap
            rows, pairs = np.nonzero(lb_sq < fast_hi * fast_hi)
            if rows.size:
                a = fa[pairs]
                boxes = (mc[rows, a], mr[rows, a], self._moving_half[a], cb[pairs], hb[pairs])
                # Stage 1b: points on the link's long axis closer than the margin prove a hit.
                m, m_hi = margin[pairs], fast_hi[pairs]
                axis_sq = boxdist.obb_axis_aabb_distance_sq(*boxes)
                hit = axis_sq < m * m
                ok[rows[hit]] = False
                ok_hi[rows[axis_sq < m_hi * m_hi]] = False
                keep = ~hit & ok[rows]
                rows, pairs = rows[keep], pairs[keep]
                boxes = tuple(x[keep] for x in boxes)
            if rows.size:
                self._decide(ok, ok_hi, rows, margin[pairs], fast_hi[pairs], boxes,
                             boxdist.obb_aabb_max_gap, boxdist.obb_aabb_vertex_distance, self._aabb_edges)
        if self._general.size and np.any(ok):
            centres, rots = self._box_frames(qs)
            k = self._general.size
            rows = np.repeat(np.arange(n), k)
            pairs = np.tile(self._general, n)
            keep = ok[rows]
            rows, pairs = rows[keep], pairs[keep]
            boxes = self._pair_arrays(centres, rots, rows, pairs)
            self._decide(ok, ok_hi, rows, all_margin[pairs], all_hi[pairs], boxes, boxdist.sat_max_gap,
                         boxdist.vertex_distance, boxdist.edge_distance)
        if margins_hi is None:
            return ok
        ok_hi &= ok
        return ok, ok_hi

    @staticmethod
    def _aabb_edges(ca, ra, ha, cb, hb) -> np.ndarray:
        return boxdist.edge_distance(ca, ra, ha, cb, np.eye(3), hb)

    # ------------------------------------------------------------------ public API
    @staticmethod
    def _batch(q) -> np.ndarray:
        arr = np.asarray(q, dtype=float)
        if arr.ndim == 1:
            arr = arr[None, :]
        if arr.ndim != 2 or arr.shape[1] != 3:
            raise ValueError(f"configurations must have shape (3,) or (N, 3), got {np.shape(q)}")
        return arr

    def valid(self, qs, clearance: float | None = None) -> np.ndarray:
        """Validity of many configurations at once: bool array (N,) for qs of shape (N, 3).

        ``clearance`` overrides the obstacle margin for this call (None: ``min_obs_dist``); the
        edge refinement asks at two margins, c and c + tau.
        """
        qs = self._batch(qs)
        margins = self._margins(clearance)
        self.checks += qs.shape[0]
        ok = np.all((qs >= self.robot.lower) & (qs <= self.robot.upper), axis=1)  # NaN fails too
        if ok.all():  # the common case: no index gathering
            for start in range(0, qs.shape[0], self.chunk_size):
                ok[start:start + self.chunk_size] = self._valid_chunk(qs[start:start + self.chunk_size],
                                                                      margins)
            return ok
        idx = np.nonzero(ok)[0]
        for start in range(0, idx.size, self.chunk_size):
            part = idx[start:start + self.chunk_size]
            ok[part] = self._valid_chunk(qs[part], margins)
        return ok

    def valid_two(self, qs, clearance: float, clearance_hi: float,
                  self_extra: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Validity at two obstacle margins clearance ≤ clearance_hi in one pass: two bool (N,).

        The same answers as ``valid(qs, clearance)`` and ``valid(qs, clearance_hi)``, but the
        bounds and exact distances of each box pair are computed once. ``self_extra`` ≥ 0 raises
        the self-collision margins of the second answer too (the edge refinement's "far from
        every contact", obstacle or self).
        """
        if not clearance_hi >= clearance:
            raise ValueError(f"clearance_hi must be >= clearance, got {clearance_hi} < {clearance}")
        if not (math.isfinite(self_extra) and self_extra >= 0):
            raise ValueError(f"self_extra must be a finite number >= 0, got {self_extra!r}")
        qs = self._batch(qs)
        lo, hi = self._margins(clearance), self._margins(clearance_hi, self_extra)
        self.checks += qs.shape[0]
        ok = np.all((qs >= self.robot.lower) & (qs <= self.robot.upper), axis=1)  # NaN fails too
        ok_hi = ok.copy()
        idx = np.nonzero(ok)[0]
        for start in range(0, idx.size, self.chunk_size):
            part = idx[start:start + self.chunk_size]
            ok[part], ok_hi[part] = self._valid_chunk(qs[part], lo, hi)
        return ok, ok_hi

    def is_valid(self, q) -> bool:
        """Validity of one configuration q (3,)."""
        return bool(self.valid(np.asarray(q, dtype=float).reshape(1, -1))[0])

    def edge(self, q1, q2, resolution: float) -> np.ndarray:
        """The configurations checked for the straight edge q1 → q2 (see edge_configurations)."""
        return edge_configurations(q1, q2, resolution)

    def is_motion_valid(self, q1, q2, resolution: float, clearance: float | None = None) -> bool:
        """Whether the straight edge q1 → q2 is free: :meth:`motions_valid` for one edge."""
        return bool(self.motions_valid(q1, q2, resolution, clearance)[0])

    def motions_valid(self, starts, ends, resolution: float, clearance: float | None = None,
                      levels: int = EDGE_REFINE_LEVELS, factor: int = EDGE_REFINE_FACTOR) -> np.ndarray:
        """Validity of many straight edges starts[i] → ends[i] (both ends checked): bool (E,).

        Why not just the configurations of ``edge(q1, q2, resolution)``: between two checked
        configurations the links still move, and a path that hugs the margin c dips below it there
        (no contact, but a re-check at a 10x finer resolution fails). Adaptive refinement, fully
        deterministic, most edges costing one batched call:

        1. check the ``edge`` configurations (steps of at most r = ``resolution``, max-norm) at
           c + tau(r), and the self-collision pairs at their margin + tau(r): those that pass are
           *far*; the others are checked at the plain margins: *invalid* (the edge is rejected)
           or *near*; (two links of the arm approach each other between samples as a link and
           an obstacle do: without the self margin an edge could pass link3 through link0);
        2. every step next to a near configuration is split into ``factor`` = 10 (r → r/10) and
           its configurations are classified the same way with tau(r/10); ``levels`` = 2 rounds;
        3. a configuration still near at the last level (0.001 rad steps, within tau = 0.1 mm of
           the margin) rejects the edge: it cannot be shown free in between.

        Each round is one batched ``valid_two`` call (both margins in one pass) over all edges.

        Two neighbours that are both far keep the edge between them valid at c, as long as
        tau(r) bounds the dip of the clearance between configurations r apart. tau(r) =
        ``EDGE_DIP_PER_RAD`` · r = 0.1 m/rad · r, i.e. 0.01 m at r = 0.1 rad, measured (dense
        scene, 2000 random edges starting at 0.08-0.25 m from an obstacle, exact clearance at
        101 points per edge): the largest dip min(d(q_a), d(q_b)) - min_t d(q(t)) was 4.8 mm
        for steps of 0.1 rad (99.9 % below 2.0 mm) and 0.037 mm for steps of 0.01 rad, so the
        bound has a factor 2 to spare at 0.1 rad and 27 at 0.01 rad. (The worst case the geometry
        allows, every link point at full speed, is about 1 m/rad · r / 2; it is never reached
        because the clearance is smooth almost everywhere: dips shrink like r².)
        """
        a = np.atleast_2d(np.asarray(starts, dtype=float))
        b = np.atleast_2d(np.asarray(ends, dtype=float))
        if a.shape[-1] != 3 or b.shape[-1] != 3 or a.ndim != 2 or b.ndim != 2:
            raise ValueError(f"edge ends must have shape (3,) or (E, 3), got {np.shape(starts)} "
                             f"and {np.shape(ends)}")
        a, b = np.broadcast_arrays(a, b)
        if not (np.isfinite(resolution) and resolution > 0):
            raise ValueError(f"resolution must be a positive number, got {resolution}")
        c = self.min_obs_dist if clearance is None else float(clearance)
        n_edges = a.shape[0]
        ok = np.ones(n_edges, dtype=bool)
        if n_edges == 0:
            return ok
        delta = b - a
        # Level 0: one interval per edge, [0, 1] in the steps of motion.edges_states (max-norm).
        edge = np.arange(n_edges)
        t0, t1 = np.zeros(n_edges), np.ones(n_edges)
        level0, parts = edges_states(a, b, resolution, "max")
        step = resolution
        # the previous round's step starts, near flags and points (read from level 1 on)
        left, near, last_qs = np.empty(0, dtype=int), np.empty(0, dtype=bool), np.empty((0, a.shape[1]))
        for level in range(levels + 1):
            counts = parts + 1
            first = np.cumsum(counts) - counts
            owner = np.repeat(np.arange(edge.size), counts)  # interval of every point
            t = t0[owner] + (t1 - t0)[owner] * ((np.arange(owner.size) - first[owner]) / parts[owner])
            e = edge[owner]
            if level == 0:  # each edge's start, then its edges_states (the same t = k / K)
                qs = np.empty((owner.size, a.shape[1]))
                qs[first] = a
                later = np.ones(owner.size, dtype=bool)
                later[first] = False
                qs[later] = level0
            else:  # a step split into `factor` equal parts of t: refinement, not a new resolution
                qs = a[e] + t[:, None] * delta[e]
            tau = EDGE_DIP_PER_RAD * step
            if level == 0:
                free, far = self.valid_two(qs, c, c + tau, tau)
            else:
                # The ends of a split step are last level's points: far ones stay far (tau only
                # shrinks), near ones are checked again, once even if two steps share them.
                j = np.arange(owner.size) - first[owner]
                end = (j == 0) | (j == parts[owner])
                src = np.where(j == 0, left[owner], left[owner] + 1)  # last level's index (ends)
                again_at = np.nonzero(end & near[src])[0]
                again, which = np.unique(src[again_at], return_inverse=True)
                inner = np.nonzero(~end)[0]
                got_free, got_far = self.valid_two(np.concatenate([qs[inner], last_qs[again]]), c,
                                                     c + tau, tau)
                free, far = np.ones(owner.size, dtype=bool), np.ones(owner.size, dtype=bool)
                free[inner], far[inner] = got_free[:inner.size], got_far[:inner.size]
                free[again_at], far[again_at] = got_free[inner.size + which], got_far[inner.size + which]
            ok[e[~free]] = False
            near = free & ~far
            if level == levels:  # too close to the margin to be sure at the finest step
                ok[e[near]] = False
            if level == levels or not near.any():
                break
            # Steps (left point i, right point i + 1) inside one interval next to a near point.
            left = np.ones(owner.size, dtype=bool)
            left[first + parts] = False  # the last point of an interval starts no step
            left = np.nonzero(left)[0]
            split = (near[left] | near[left + 1]) & ok[e[left]]
            if not split.any():
                break
            left = left[split]
            last_qs = qs
            edge, t0, t1 = e[left], t[left], t[left + 1]
            parts = np.full(left.size, int(factor))
            step = step / int(factor)
        return ok

    def signed_distances(self, q) -> list[tuple[str, str, str, float]]:
        """Exact signed distance of every tested pair for one configuration.

        Returns (robot link, other body, kind, distance in m) tuples, kind "obstacle" or "self";
        negative distances are penetration depths. Joint limits are not looked at.
        """
        qs = self._batch(q)[:1]
        if self._ia.size == 0:
            return []
        centres, rots = self._box_frames(qs)
        k = self._ia.size
        dist = boxdist.signed_distance(*self._pair_arrays(centres, rots, np.zeros(k, dtype=int),
                                                          np.arange(k)))
        return [(a, b, kind, float(d)) for (a, b, kind), d in zip(self.pairs, dist)]

    def clearance(self, q) -> float:
        """Minimum signed distance (m) of link1..link3 to the obstacles (inf with no obstacles)."""
        values = [d for _a, _b, kind, d in self.signed_distances(q) if kind == "obstacle"]
        return min(values) if values else math.inf

    def clearances(self, qs) -> np.ndarray:
        """Batched :meth:`clearance`: (N,) exact minimum obstacle distances for qs (N, 3)."""
        qs = self._batch(qs)
        pairs = np.nonzero(self._obstacle_pairs)[0]
        out = np.full(qs.shape[0], math.inf)
        if pairs.size == 0:
            return out
        step = max(1, self.chunk_size // 8)
        for start in range(0, qs.shape[0], step):
            part = qs[start:start + step]
            centres, rots = self._box_frames(part)
            rows = np.repeat(np.arange(part.shape[0]), pairs.size)
            cols = np.tile(pairs, part.shape[0])
            dist = boxdist.signed_distance(*self._pair_arrays(centres, rots, rows, cols))
            out[start:start + part.shape[0]] = dist.reshape(part.shape[0], pairs.size).min(axis=1)
        return out

    def why_invalid(self, q) -> str:
        """Why one configuration is invalid, in words; "" if it is valid.

        e.g. "link3 is 0.020 m inside obstacle 1", "link2 is 0.042 m from obstacle 3 (clearance
        0.100 m)", "link3 collides with link0", "joint2 out of limits (3.2000 not in [-3.14, 3.14])".
        Several reasons are joined with "; ", the joint limits first, then the deepest contact.
        """
        qs = self._batch(q)[:1]
        reasons = list(self.robot.limit_violations(qs[0]))
        if reasons:
            return "; ".join(reasons)
        found = []
        for (a, b, kind, d), m in zip(self.signed_distances(qs[0]), self._margin):
            if d >= m:
                continue
            if kind == "self":
                text = f"{a} collides with {b}"
                if d < -TOUCH_TOLERANCE:
                    text += f" ({-d:.3f} m deep)"
            elif d < -TOUCH_TOLERANCE:
                text = f"{a} is {-d:.3f} m inside {b}"
            elif d <= TOUCH_TOLERANCE:
                text = f"{a} touches {b}"
            else:
                text = f"{a} is {d:.3f} m from {b} (clearance {m:.3f} m)"
            found.append((d, text))
        found.sort(key=lambda item: item[0])
        return "; ".join(text for _d, text in found)

    def __repr__(self) -> str:
        return (f"ArmCollisionChecker(scene={self.scene.name!r}, clearance={self.min_obs_dist}, "
                f"self_collision={self.self_collision}, checks={self.checks})")


class FclLoopChecker:
    """A plain per-configuration python-fcl loop: the reference and the benchmark baseline.

    For each configuration: forward kinematics, set the transforms of the fcl link boxes, then one
    fcl query per pair, as the lab's planners do.

    mode="collide": ``fcl.collide`` decides overlap (what fcl does right); if the boxes are apart
        and the margin is positive, the exact ``boxdist`` distance decides the margin. This is the
        independent reference the tests hold the batched checker to.
    mode="distance": the lab's "proximity" checker: fcl signed distance < margin. Fast-ish but
        inherits fcl issue #508 (some separations overestimated), so it is a speed baseline only.
    """

    def __init__(self, scene, robot: RobotModel | None = None, clearance: float = 0.1,
                 self_collision: bool = True, mode: str = "collide"):
        if mode not in ("collide", "distance"):
            raise ValueError(f"mode must be 'collide' or 'distance', got {mode!r}")
        self.robot = robot if robot is not None else load_robot()
        self.scene = scene if isinstance(scene, Scene) else load_scene(scene)
        self.min_obs_dist = float(clearance)
        self.mode = mode
        self.checks = 0
        boxes = {b.link: b for b in self.robot.link_boxes}
        self._boxes = boxes
        self._objects = {link: fcl.CollisionObject(fcl.Box(*box.size), fcl.Transform())
                         for link, box in boxes.items()}
        static = self.robot.link_box_poses(np.zeros(3))[0]
        for i, box in enumerate(self.robot.link_boxes):
            self._objects[box.link].setTransform(fcl.Transform(static[i, :3, :3], static[i, :3, 3]))
        self._obstacles = [(b, fcl.CollisionObject(fcl.Box(*b.size), fcl.Transform(b.center)))
                           for b in self.scene.boxes]
        self._self_pairs = self.robot.self_collision_pairs() if self_collision else ()
        self._moving = [b.link for b in self.robot.link_boxes
                        if b.link not in self.robot.static_links]

    def _place(self, q) -> dict[str, np.ndarray]:
        poses = self.robot.link_box_poses(np.asarray(q, dtype=float))[0]
        out = {}
        for i, box in enumerate(self.robot.link_boxes):
            out[box.link] = poses[i]
            if box.link in self._moving:
                self._objects[box.link].setTransform(fcl.Transform(poses[i, :3, :3], poses[i, :3, 3]))
        return out

    def _pair_boxes(self, poses):
        """(link, obstacle) box pairs of one configuration, as boxdist arrays."""
        a_c, a_r, a_h, b_c, b_h = [], [], [], [], []
        for link in OBSTACLE_LINKS:
            for box, _obs in self._obstacles:
                a_c.append(poses[link][:3, 3])
                a_r.append(poses[link][:3, :3])
                a_h.append(self._boxes[link].half_size)
                b_c.append(box.center)
                b_h.append(box.half_size)
        return (np.array(a_c), np.array(a_r), np.array(a_h), np.array(b_c),
                np.broadcast_to(np.eye(3), (len(b_c), 3, 3)), np.array(b_h))

    @staticmethod
    def _collide(o1, o2) -> bool:
        return fcl.collide(o1, o2, fcl.CollisionRequest(), fcl.CollisionResult()) > 0

    def is_valid(self, q) -> bool:
        """Validity of one configuration, one fcl call per pair."""
        self.checks += 1
        if not self.robot.within_limits(q):
            return False
        poses = self._place(q)
        margin = max(self.min_obs_dist, TOUCH_TOLERANCE)
        for link in OBSTACLE_LINKS:
            obj = self._objects[link]
            for _box, obs in self._obstacles:
                if self.mode == "distance":
                    request = fcl.DistanceRequest(enable_signed_distance=True)
                    if fcl.distance(obj, obs, request, fcl.DistanceResult()) < margin:
                        return False
                elif self._collide(obj, obs):
                    return False
        if self.mode == "collide" and margin > TOUCH_TOLERANCE and self._obstacles:
            # No overlap: the exact distances of this configuration's pairs decide the margin.
            if np.min(boxdist.separated_distance(*self._pair_boxes(poses))) < margin:
                return False
        for a, b in self._self_pairs:
            if self._collide(self._objects[a], self._objects[b]):
                return False
        return True

    def valid(self, qs) -> np.ndarray:
        """The loop over configurations (no batching on purpose)."""
        return np.array([self.is_valid(q) for q in np.asarray(qs, dtype=float)], dtype=bool)
