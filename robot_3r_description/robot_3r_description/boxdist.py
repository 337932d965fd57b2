"""Exact distances between boxes, vectorised over many box pairs (numpy only).

Why this module exists: python-fcl 0.7 (libccd GJK) overestimates the distance between separated
boxes with parallel edges by up to ~0.1 m (fcl issue #508), which is the size of the planners'
clearance margin. Boxes are simple enough to get the exact answer with a handful of closed-form
tests, all written as array operations so that thousands of pairs cost a few numpy calls.

A box is (c, R, h): centre c (3,), rotation R (3, 3) whose columns are the box axes in world, and
half edge lengths h (3,). The box is {c + R·(h ∘ u) : u ∈ [-1, 1]³}. Every function takes arrays
with a leading pair dimension P (shapes (P, 3), (P, 3, 3), (P, 3)) that broadcast.

Three tools, from cheap to exact (see Ericson, *Real-Time Collision Detection*, 2005, §4.4 and §5.1):

1. ``aabb_gap_sq``: squared distance between world axis-aligned bounds of two boxes, a lower
   bound on the box distance (each box lies inside its bounds).
2. ``sat_max_gap``: the separating-axis theorem. For a unit axis n the projections of the boxes are
   intervals of radius r(n) = Σ_k h_k |n·R_k| around n·c, and their gap

       g(n) = |n·(c_B - c_A)| - r_A(n) - r_B(n)

   is a lower bound on the distance for every n. Two boxes are disjoint iff g(n) > 0 for one of
   the 15 axes {A's 3 face normals, B's 3 face normals, the 9 cross products of their edges}.
   When they overlap, every facet normal of the Minkowski difference A - B is one of those 15
   axes, so max_n g(n) = -(penetration depth) exactly: the signed distance of overlapping boxes.
3. ``separated_distance``: the exact distance of disjoint boxes. Closest points of two convex
   polytopes can always be chosen on a vertex-face or an edge-edge pair of features (a face-face
   or edge-face contact slides to an edge end or a face boundary without changing the distance),
   so the distance is the minimum of
       - the 8 + 8 vertex-to-box distances  ‖max(|R^T(p - c)| - h, 0)‖, and
       - the 12 x 12 segment-segment distances of the edges (Ericson §5.1.9).

``signed_distance`` combines 2 and 3: exact distance when separated, minus the penetration depth
when overlapping, 0 when touching.
"""
from __future__ import annotations

import numpy as np

__all__ = [
    "box_vertices",
    "box_edges",
    "aabb_half_extents",
    "aabb_gap_sq",
    "sat_max_gap",
    "point_box_distance",
    "segment_segment_distance",
    "separated_distance",
    "edge_distance",
    "vertex_distance",
    "signed_distance",
    "obb_aabb_max_gap",
    "obb_aabb_vertex_distance",
    "obb_axis_aabb_distance_sq",
]

# Corner sign patterns u ∈ {-1, 1}³ (8, 3) and the 12 edges as (start corner, free axis).
_SIGNS = np.array([[sx, sy, sz] for sx in (-1.0, 1.0) for sy in (-1.0, 1.0) for sz in (-1.0, 1.0)])
# Edge along axis k: start at a corner with u_k = -1; the other two signs run over 4 combinations.
_starts: list[int] = []
_axes: list[int] = []
for _k in range(3):
    for _i, _s in enumerate(_SIGNS):
        if _s[_k] < 0:
            _starts.append(_i)
            _axes.append(_k)
_EDGE_STARTS = np.array(_starts)
_EDGE_AXES = np.array(_axes)
del _k, _i, _s, _starts, _axes


def box_vertices(c, R, h) -> np.ndarray:
    """The 8 corners (P, 8, 3): c + R·(h ∘ u) for u ∈ {-1, 1}³."""
    c, R, h = np.asarray(c, float), np.asarray(R, float), np.asarray(h, float)
    local = _SIGNS * h[..., None, :]  # (P, 8, 3)
    return c[..., None, :] + np.einsum("...ij,...vj->...vi", R, local)


def box_edges(c, R, h) -> tuple[np.ndarray, np.ndarray]:
    """The 12 edges as segments start + s·direction, s ∈ [0, 1]: (P, 12, 3) starts and directions."""
    R, h = np.asarray(R, float), np.asarray(h, float)
    starts = box_vertices(c, R, h)[..., _EDGE_STARTS, :]
    # Direction of an edge along box axis k: 2 h_k R[:, k].
    axes = np.swapaxes(R, -1, -2)[..., _EDGE_AXES, :]  # (P, 12, 3) world axis vectors
    lengths = 2.0 * h[..., _EDGE_AXES]  # (P, 12)
    return starts, axes * lengths[..., None]


def aabb_half_extents(R, h) -> np.ndarray:
    """Half extents of the world axis-aligned bounds of a rotated box: e_i = Σ_k |R_ik| h_k."""
    return np.einsum("...ij,...j->...i", np.abs(R), h)


def aabb_gap_sq(ca, ea, cb, eb) -> np.ndarray:
    """Squared distance between two axis-aligned boxes (centres c, half extents e); 0 if they meet.

    d² = Σ_i max(|cb_i - ca_i| - ea_i - eb_i, 0)²
    """
    gap = np.maximum(np.abs(cb - ca) - ea - eb, 0.0)
    return np.einsum("...i,...i->...", gap, gap)


def sat_max_gap(ca, Ra, ha, cb, Rb, hb) -> np.ndarray:
    """max over the 15 separating axes of the projection gap g(n), shape (P,).

    > 0: the boxes are disjoint and their distance is at least this value;
    ≤ 0: they touch or overlap and the value is minus the penetration depth (exact).
    """
    ca, Ra, ha = np.asarray(ca, float), np.asarray(Ra, float), np.asarray(ha, float)
    cb, Rb, hb = np.asarray(cb, float), np.asarray(Rb, float), np.asarray(hb, float)
    shape = np.broadcast_shapes(ca.shape[:-1], Ra.shape[:-2], ha.shape[:-1], cb.shape[:-1],
                                Rb.shape[:-2], hb.shape[:-1])
    ua = np.broadcast_to(np.swapaxes(Ra, -1, -2), shape + (3, 3))  # rows = A's axes
    ub = np.broadcast_to(np.swapaxes(Rb, -1, -2), shape + (3, 3))
    cross = np.cross(ua[..., :, None, :], ub[..., None, :, :]).reshape(shape + (9, 3))
    norms = np.sqrt(np.einsum("...i,...i->...", cross, cross))
    usable = norms > 1e-9  # parallel edges: the cross axis vanishes and is covered by the faces
    cross = cross / np.where(usable, norms, 1.0)[..., None]
    axes = np.concatenate([ua, ub, cross], axis=-2)  # (P, 15, 3)
    t = np.broadcast_to(cb - ca, shape + (3,))
    ra = np.einsum("...nk,...k->...n", np.abs(np.einsum("...ni,...ki->...nk", axes, ua)),
                   np.broadcast_to(ha, shape + (3,)))
    rb = np.einsum("...nk,...k->...n", np.abs(np.einsum("...ni,...ki->...nk", axes, ub)),
                   np.broadcast_to(hb, shape + (3,)))
    gaps = np.abs(np.einsum("...ni,...i->...n", axes, t)) - ra - rb
    gaps[..., 6:] = np.where(usable, gaps[..., 6:], -np.inf)
    return gaps.max(axis=-1)


def point_box_distance(p, c, R, h) -> np.ndarray:
    """Distance from points p (..., 3) to the box (c, R, h); 0 inside. ‖max(|R^T(p - c)| - h, 0)‖."""
    local = np.einsum("...ji,...j->...i", R, p - c)
    gap = np.maximum(np.abs(local) - h, 0.0)
    return np.sqrt(np.einsum("...i,...i->...", gap, gap))


def _closest_parameters(a, b, c, e, f) -> tuple[np.ndarray, np.ndarray]:
    """(s, t) of the closest points of two segments from their dot products (see
    :func:`segment_segment_distance`): s clamped to [0, 1], the best t for it, clamped, and the
    best s again where t had to be clamped."""
    denom = a * e - b * b
    parallel = denom <= 1e-12 * a * e
    s = np.where(parallel, 0.0, np.clip((b * f - c * e) / np.where(parallel, 1.0, denom), 0.0, 1.0))
    t = (b * s + f) / e
    below, above = t < 0.0, t > 1.0
    t = np.clip(t, 0.0, 1.0)
    s = np.where(below, np.clip(-c / a, 0.0, 1.0), s)
    s = np.where(above, np.clip((b - c) / a, 0.0, 1.0), s)
    return s, t


def segment_segment_distance(p1, d1, p2, d2) -> np.ndarray:
    """Distance between segments p1 + s·d1 and p2 + t·d2 (s, t ∈ [0, 1]), vectorised.

    Ericson §5.1.9: minimise ‖r + s d1 - t d2‖² with r = p1 - p2. Unclamped,
    s = (b f - c e)/(a e - b²) with a = d1·d1, e = d2·d2, b = d1·d2, c = d1·r, f = d2·r;
    clamp s to [0, 1], take the best t = (b s + f)/e, and if t had to be clamped recompute the best
    s for that t. Parallel segments (a e - b² ≈ 0) start from s = 0, which is still exact.
    """
    r = p1 - p2
    a = np.einsum("...i,...i->...", d1, d1)
    e = np.einsum("...i,...i->...", d2, d2)
    b = np.einsum("...i,...i->...", d1, d2)
    c = np.einsum("...i,...i->...", d1, r)
    f = np.einsum("...i,...i->...", d2, r)
    s, t = _closest_parameters(a, b, c, e, f)
    diff = r + s[..., None] * d1 - t[..., None] * d2
    return np.sqrt(np.einsum("...i,...i->...", diff, diff))


#: m: edge pairs closer than this get their distance from the difference vector (see below)
NEAR_M = 1e-3


def _edge_pair_distances(pa, da, pb, db) -> np.ndarray:
    """:func:`segment_segment_distance` of every edge of A (..., m, 3) against every edge of B
    (..., n, 3): (..., m, n).

    The same formulas, with every dot product of an A edge and a B edge written as one matrix
    product of the edge arrays (r = pa - pb is never formed), and the squared distance expanded:
    ‖r + s d1 - t d2‖² = r·r + s² a + t² e + 2 s c - 2 t f - 2 s t b. About twice as fast on the
    12 x 12 pairs of a box pair. Callers pass coordinates centred near the boxes, and pairs
    closer than NEAR_M are recomputed from their difference vector, so no digits that matter
    are lost.
    """
    def dots(x, y):  # (..., m, 3) · (..., n, 3) -> (..., m, n)
        return np.matmul(x, np.swapaxes(y, -1, -2))

    a = np.einsum("...i,...i->...", da, da)[..., :, None]
    e = np.einsum("...i,...i->...", db, db)[..., None, :]
    b = dots(da, db)
    c = np.einsum("...i,...i->...", da, pa)[..., :, None] - dots(da, pb)  # d1·r
    f = dots(pa, db) - np.einsum("...i,...i->...", db, pb)[..., None, :]  # d2·r
    rr = (np.einsum("...i,...i->...", pa, pa)[..., :, None]
          + np.einsum("...i,...i->...", pb, pb)[..., None, :] - 2.0 * dots(pa, pb))
    s, t = _closest_parameters(a, b, c, e, f)
    squared = rr + s * (s * a + 2.0 * c) - t * (2.0 * f - t * e) - 2.0 * s * t * b
    # The expansion's rounding is absolute (~1e-16 m² for coordinates of a metre), so it is
    # relatively large for near contacts: under NEAR_M the distance comes from the difference
    # vector itself, as in segment_segment_distance (a few pairs, where the margins decide).
    near = np.nonzero(squared < NEAR_M * NEAR_M)
    if near[0].size:
        shape = squared.shape + (3,)
        diff = (np.broadcast_to(pa[..., :, None, :], shape)[near]
                - np.broadcast_to(pb[..., None, :, :], shape)[near]
                + s[near][:, None] * np.broadcast_to(da[..., :, None, :], shape)[near]
                - t[near][:, None] * np.broadcast_to(db[..., None, :, :], shape)[near])
        squared[near] = np.einsum("ki,ki->k", diff, diff)
    return np.sqrt(np.maximum(squared, 0.0))


def vertex_distance(ca, Ra, ha, cb, Rb, hb) -> np.ndarray:
    """min over the 16 vertex-to-box distances, (P,): an upper bound on the box distance."""
    va = box_vertices(ca, Ra, ha)
    vb = box_vertices(cb, Rb, hb)
    expand = lambda x: np.asarray(x, float)[..., None, :]  # noqa: E731  (broadcast over vertices)
    expand_r = lambda x: np.asarray(x, float)[..., None, :, :]  # noqa: E731
    d_ab = point_box_distance(va, expand(cb), expand_r(Rb), expand(hb)).min(axis=-1)
    d_ba = point_box_distance(vb, expand(ca), expand_r(Ra), expand(ha)).min(axis=-1)
    return np.minimum(d_ab, d_ba)


def separated_distance(ca, Ra, ha, cb, Rb, hb) -> np.ndarray:
    """Exact distance of disjoint boxes, (P,): min over vertex-box and edge-edge features.

    For overlapping boxes the value is meaningless (some feature distance can still be > 0);
    use :func:`signed_distance`.
    """
    return np.minimum(vertex_distance(ca, Ra, ha, cb, Rb, hb), edge_distance(ca, Ra, ha, cb, Rb, hb))


def edge_distance(ca, Ra, ha, cb, Rb, hb) -> np.ndarray:
    """min over the 12 x 12 edge-edge distances, (P,): an upper bound on the box distance, and
    with :func:`vertex_distance` the exact distance of disjoint boxes."""
    # Coordinates relative to A's centre: small numbers for the expanded squares.
    ca, cb = np.asarray(ca, float), np.asarray(cb, float)
    sa, da = box_edges(np.zeros_like(ca), Ra, ha)  # (P, 12, 3)
    sb, db = box_edges(cb - ca, Rb, hb)
    return _edge_pair_distances(sa, da, sb, db).min(axis=(-1, -2))  # (P, 12, 12) -> (P,)


def signed_distance(ca, Ra, ha, cb, Rb, hb) -> np.ndarray:
    """Signed distance of two boxes, (P,): exact distance if disjoint, -penetration depth if not."""
    gap = np.atleast_1d(sat_max_gap(ca, Ra, ha, cb, Rb, hb))
    out = gap.copy()
    apart = gap > 0.0
    if np.any(apart):
        shape = gap.shape
        args = [np.broadcast_to(np.asarray(x, float), shape + np.shape(x)[-k:])[apart]
                for x, k in ((ca, 1), (Ra, 2), (ha, 1), (cb, 1), (Rb, 2), (hb, 1))]
        out[apart] = separated_distance(*args)
    return out


# ---------------------------------------------------------------------------- OBB against AABB
# Cross axes e_j x u_k for (j, k) in {0,1,2}²; (j1, j2) and (k1, k2) are the cyclic successors.
_J = np.repeat(np.arange(3), 3)
_K = np.tile(np.arange(3), 3)
_J1, _J2 = (_J + 1) % 3, (_J + 2) % 3
_K1, _K2 = (_K + 1) % 3, (_K + 2) % 3


def obb_aabb_max_gap(ca, Ra, ha, cb, hb) -> np.ndarray:
    """:func:`sat_max_gap` for an oriented box A against an axis-aligned box B, (P,).

    The same 15 separating axes written out with R = Ra (column k = A's axis u_k in world),
    t = cb - ca and |R| elementwise, so that no 3x3 products are needed (Ericson §4.4.1 with B's
    frame = world), each gap divided by the length of its axis:

    * B's faces e_j:   |t_j| - hb_j - Σ_k ha_k |R_jk|
    * A's faces u_k:   |t·u_k| - ha_k - Σ_j hb_j |R_jk|
    * edges e_j x u_k (length √(1 - R_jk²)), with (j, j1, j2), (k, k1, k2) cyclic:
      |t_j2 R_j1k - t_j1 R_j2k| - (ha_k1 |R_jk2| + ha_k2 |R_jk1|) - (hb_j1 |R_j2k| + hb_j2 |R_j1k|)

    ``Ra`` must be a proper rotation (det +1), as forward kinematics gives.
    """
    t = cb - ca  # (P, 3)
    a = np.abs(Ra)
    face_b = np.abs(t) - hb - np.einsum("pjk,pk->pj", a, ha)
    face_a = np.abs(np.einsum("pj,pjk->pk", t, Ra)) - ha - np.einsum("pjk,pj->pk", a, hb)
    r_j1k, r_j2k = Ra[:, _J1, _K], Ra[:, _J2, _K]
    proj = np.abs(t[:, _J2] * r_j1k - t[:, _J1] * r_j2k)
    rad_a = ha[:, _K1] * a[:, _J, _K2] + ha[:, _K2] * a[:, _J, _K1]
    rad_b = hb[:, _J1] * np.abs(r_j2k) + hb[:, _J2] * np.abs(r_j1k)
    norm = np.sqrt(r_j1k * r_j1k + r_j2k * r_j2k)
    usable = norm > 1e-9
    edge = np.where(usable, (proj - rad_a - rad_b) / np.where(usable, norm, 1.0), -np.inf)
    return np.maximum(np.maximum(face_b.max(axis=1), face_a.max(axis=1)), edge.max(axis=1))


def obb_aabb_vertex_distance(ca, Ra, ha, cb, hb) -> np.ndarray:
    """:func:`vertex_distance` for an oriented box A against an axis-aligned box B, (P,)."""
    va = ca[:, None, :] + np.matmul(_SIGNS * ha[:, None, :], np.swapaxes(Ra, 1, 2))  # (P, 8, 3)
    gap = np.maximum(np.abs(va - cb[:, None, :]) - hb[:, None, :], 0.0)
    d_ab = np.sqrt((gap * gap).sum(axis=2)).min(axis=1)
    local = np.matmul(cb[:, None, :] + _SIGNS * hb[:, None, :] - ca[:, None, :], Ra)  # R^T(v - ca)
    gap = np.maximum(np.abs(local) - ha[:, None, :], 0.0)
    d_ba = np.sqrt((gap * gap).sum(axis=2)).min(axis=1)
    return np.minimum(d_ab, d_ba)


def obb_axis_aabb_distance_sq(ca, Ra, ha, cb, hb) -> np.ndarray:
    """Squared distance from an axis-aligned box B to three points of box A's long axis, (P,).

    The points are the two ends c_A ± h_l u_l of A's longest axis u_l and the point of that axis
    segment nearest to B's centre, c_A + clamp(u_l·(c_B - c_A), -h_l, h_l) u_l. They lie inside A,
    so each distance to B is achieved by a pair of points: an upper bound on the box distance that
    costs a few array operations, enough to prove most collisions of thin links without the
    separating-axis test.
    """
    long = np.argmax(ha, axis=1)
    rows = np.arange(ha.shape[0])
    u = Ra[rows, :, long]  # (P, 3) unit long axis in world
    half = ha[rows, long]
    s = np.einsum("pi,pi->p", u, cb - ca)
    np.clip(s, -half, half, out=s)
    k = np.stack((s, half, -half), axis=1)  # (P, 3) positions of the three points on the axis
    # gap of each point to B per world axis, all three points at once: (P, 3 points, 3)
    gap = np.abs(ca[:, None, :] + k[:, :, None] * u[:, None, :] - cb[:, None, :]) - hb[:, None, :]
    np.maximum(gap, 0.0, out=gap)
    return np.einsum("pki,pki->pk", gap, gap).min(axis=1)
