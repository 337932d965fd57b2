"""The 3R collision checker: exact box distances, the lab's known cases, hand-computed margins,
and agreement of the batched path with a plain per-configuration python-fcl loop."""
import math

import fcl
import numpy as np
import pytest

from robot_3r_description.model import load_robot
from robot_3r_description.scene import Box, Scene, load_scene
from robot_3r_description import boxdist
from robot_3r_description.collision import (TOUCH_TOLERANCE, ArmCollisionChecker, FclLoopChecker,
                                         edge_configurations)

ARM_READY = [1.5093, 0.6072, 1.4052]
LAB_COLLIDING_GOAL = [1.38, 1.91, 0.51]


# ---------------------------------------------------------------------------- exact box distance
def random_box_pairs(rng, count, spread=0.6):
    """Random box pairs, a third of them with parallel axes (the fcl #508 trouble case) and thin
    beams like the arm's links among them."""
    from scipy.spatial.transform import Rotation  # here: only this file's worker pays the import

    ca = rng.uniform(-spread, spread, (count, 3))
    cb = rng.uniform(-spread, spread, (count, 3))
    ra = Rotation.random(count, random_state=int(rng.integers(1 << 31))).as_matrix()
    rb = Rotation.random(count, random_state=int(rng.integers(1 << 31))).as_matrix()
    third = count // 3
    rb[:third] = np.eye(3)  # oriented against axis-aligned (our obstacle case)
    ra[third:2 * third] = Rotation.from_euler(
        "y", rng.uniform(-np.pi, np.pi, (third, 1))).as_matrix()  # edges parallel to B's y axis
    rb[third:2 * third] = np.eye(3)
    ha = rng.uniform(0.02, 0.3, (count, 3))
    hb = rng.uniform(0.02, 0.3, (count, 3))
    ha[::4, :2] = 0.025  # link-like beams 0.05 x 0.05
    return ca, ra, ha, cb, rb, hb


def reference_distance(ca, ra, ha, cb, rb, hb, rng):
    """Independent distance: minimise ‖(ca + Ra(ha∘u)) - (cb + Rb(hb∘v))‖² over u, v ∈ [-1, 1]³
    with scipy's SLSQP (analytic gradient 2 Jᵀr, J = [Ra diag(ha), -Rb diag(hb)]) from two starts.
    The problem is convex and every point found is feasible, so the best value is an upper bound
    on the distance that converges to it."""
    from scipy.optimize import minimize

    jac = np.hstack([ra * ha, -rb * hb])

    def residual(x):
        return (ca + ra @ (ha * x[:3])) - (cb + rb @ (hb * x[3:]))

    best = math.inf
    for x0 in (np.zeros(6), rng.uniform(-1, 1, 6)):
        fit = minimize(lambda x: residual(x) @ residual(x), x0, jac=lambda x: 2 * jac.T @ residual(x),
                       bounds=[(-1, 1)] * 6, method="SLSQP", options={"ftol": 1e-18, "maxiter": 300})
        best = min(best, float(np.linalg.norm(residual(np.clip(fit.x, -1, 1)))))
    return best


def test_exact_distance_matches_scipy_on_random_pairs():
    rng = np.random.default_rng(2024)
    pairs = random_box_pairs(rng, 450)
    signed = boxdist.signed_distance(*pairs)
    apart = np.nonzero(signed > 0)[0]
    assert apart.size > 250  # enough separated pairs to mean something
    for i in apart:
        ref = reference_distance(*(x[i] for x in pairs), rng)
        # Never above a feasible point pair, and equal to the optimum.
        assert signed[i] <= ref + 1e-9
        assert signed[i] == pytest.approx(ref, abs=1e-7)


def test_distance_bounds_and_specialisations_agree():
    rng = np.random.default_rng(5)
    ca, ra, ha, cb, rb, hb = random_box_pairs(rng, 3000)
    eye = np.broadcast_to(np.eye(3), ra.shape)
    exact = boxdist.signed_distance(ca, ra, ha, cb, eye, hb)
    sat = boxdist.sat_max_gap(ca, ra, ha, cb, eye, hb)
    vert = boxdist.vertex_distance(ca, ra, ha, cb, eye, hb)
    apart = exact > 0
    assert np.all(sat[apart] <= exact[apart] + 1e-12)  # separating-axis gap: lower bound
    assert np.all(vert[apart] >= exact[apart] - 1e-12)  # vertex distances: upper bound
    axis = np.sqrt(boxdist.obb_axis_aabb_distance_sq(ca, ra, ha, cb, hb))
    assert np.all(axis >= np.maximum(exact, 0) - 1e-12)  # points inside A: upper bound too
    assert np.mean(axis[apart] < exact[apart] + 0.05) > 0.2  # and often a useful one
    aabb = np.sqrt(boxdist.aabb_gap_sq(ca, boxdist.aabb_half_extents(ra, ha), cb, hb))
    assert np.all(aabb <= np.maximum(exact, 0) + 1e-12)
    np.testing.assert_allclose(boxdist.obb_aabb_max_gap(ca, ra, ha, cb, hb), sat, atol=1e-12)
    np.testing.assert_allclose(boxdist.obb_aabb_vertex_distance(ca, ra, ha, cb, hb), vert, atol=1e-12)


def test_edge_distance_is_the_least_of_the_144_segment_distances():
    """edge_distance (matrix products, expanded squares) against segment_segment_distance of every
    edge pair written out (Ericson's formula on the differences), parallel edges included; the
    exact stage of the checker uses only the first, and the vertex bound it already has."""
    rng = np.random.default_rng(9)
    ca, ra, ha, cb, rb, hb = random_box_pairs(rng, 2000)
    ca, cb = ca + 3.0, cb + 3.0  # away from the origin: the centring is what keeps the digits
    for rot_b in (rb, np.broadcast_to(np.eye(3), ra.shape)):
        sa, da = boxdist.box_edges(ca, ra, ha)
        sb, db = boxdist.box_edges(cb, rot_b, hb)
        pairs = boxdist.segment_segment_distance(sa[:, :, None], da[:, :, None], sb[:, None], db[:, None])
        np.testing.assert_allclose(boxdist.edge_distance(ca, ra, ha, cb, rot_b, hb),
                                   pairs.min(axis=(1, 2)), rtol=0, atol=1e-12)
        apart = boxdist.sat_max_gap(ca, ra, ha, cb, rot_b, hb) > 0
        np.testing.assert_allclose(
            boxdist.separated_distance(ca[apart], ra[apart], ha[apart], cb[apart], rot_b[apart], hb[apart]),
            np.minimum(boxdist.vertex_distance(ca, ra, ha, cb, rot_b, hb), pairs.min(axis=(1, 2)))[apart],
            rtol=0, atol=1e-12)


def test_overlap_and_penetration_depth_agree_with_fcl():
    """fcl.collide decides overlap exactly as the separating-axis test does. fcl's box-box contact
    (ODE's dBoxBox) reports the depth along the axis it picks, preferring face normals over edge
    axes within a 5 % fudge factor, so it is never below the true minimum depth and at most 5 %
    above it; ours is the minimum over all 15 axes."""
    rng = np.random.default_rng(11)
    ca, ra, ha, cb, rb, hb = random_box_pairs(rng, 600, spread=0.25)
    signed = boxdist.signed_distance(ca, ra, ha, cb, rb, hb)
    overlapping = same_depth = 0
    for i in range(len(ca)):
        o1 = fcl.CollisionObject(fcl.Box(*(2 * ha[i])), fcl.Transform(ra[i], ca[i]))
        o2 = fcl.CollisionObject(fcl.Box(*(2 * hb[i])), fcl.Transform(rb[i], cb[i]))
        request = fcl.CollisionRequest(enable_contact=True, num_max_contacts=4)
        result = fcl.CollisionResult()
        hit = fcl.collide(o1, o2, request, result) > 0
        if abs(signed[i]) > 1e-9:
            assert hit == (signed[i] < 0), i
        if hit:
            overlapping += 1
            depth = max(c.penetration_depth for c in result.contacts)
            assert depth / 1.05 - 1e-9 <= -signed[i] <= depth + 1e-9, i
            same_depth += abs(depth + signed[i]) < 1e-9
    assert overlapping > 100 and same_depth > 0.8 * overlapping


def test_fcl_issue_508_case_is_exact_here():
    """link2 to the sparse post at (0, 0.6, 0.5) at q = 0: fcl says 0.5695 m; by hand the gaps are
    0.475 m in y and 0.305 m in z, so the distance is √(0.475² + 0.305²) = 0.5645 m."""
    checker = ArmCollisionChecker("sparse")
    distances = {(a, b): d for a, b, _kind, d in checker.signed_distances([0, 0, 0])}
    assert distances[("link2", "obstacle 1")] == pytest.approx(math.hypot(0.475, 0.305), abs=1e-12)


# ---------------------------------------------------------------------------- known facts
def test_lab_facts_sparse_and_dense():
    sparse = ArmCollisionChecker("sparse", clearance=0.1)
    dense = ArmCollisionChecker("dense", clearance=0.1)
    assert sparse.is_valid([0, 0, 0])
    # link1 stands 0.525 m from both posts (0.55 - 0.025 in y or x, overlapping in z).
    assert sparse.clearance([0, 0, 0]) == pytest.approx(0.525, abs=1e-12)
    assert not sparse.is_valid(LAB_COLLIDING_GOAL)
    assert sparse.clearance(LAB_COLLIDING_GOAL) == pytest.approx(-0.0198354, abs=1e-6)
    assert sparse.why_invalid(LAB_COLLIDING_GOAL) == "link3 is 0.020 m inside obstacle 1"
    assert sparse.is_valid(ARM_READY) and sparse.why_invalid(ARM_READY) == ""
    assert not dense.is_valid(ARM_READY)
    assert dense.why_invalid(ARM_READY).startswith("link3 is 0.022 m inside obstacle 4")
    assert dense.is_valid([0, 0, 0])


def test_self_collision_fold_into_link0():
    checker = ArmCollisionChecker("sparse")
    q = [0, 2.2, 1.6]
    assert not checker.is_valid(q)
    assert checker.clearance(q) > 0.1  # no obstacle involved
    assert checker.why_invalid(q) == "link3 collides with link0 (0.055 m deep)"
    assert ArmCollisionChecker("sparse", self_collision=False).is_valid(q)
    # Straight down through the pedestal into the platform: three pairs at once.
    reason = checker.why_invalid([0, 3.14, 0])
    assert "link3 collides with base_link" in reason and "link2 collides with link0" in reason


def test_joint_limits():
    checker = ArmCollisionChecker("sparse")
    assert not checker.is_valid([0, 3.2, 0])
    assert checker.why_invalid([0, 3.2, 0]) == "joint2 out of limits (3.2000 not in [-3.14, 3.14])"
    assert not checker.is_valid([np.nan, 0, 0])
    assert "joint1 is not a finite number" in checker.why_invalid([np.nan, 0, 0])
    np.testing.assert_array_equal(checker.valid([[0, 0, 0], [-3.15, 0, 0], [3.14, 0, 0]]),
                                  [True, False, True])


# ---------------------------------------------------------------------------- hand-computed margins
def post_scene(top_z):
    """A lab-size post (0.1 x 0.1 x 1.0) under the tip of link3 when the arm is stretched along +x.

    At q = [0, π/2, 0] link3 spans x ∈ [0.35, 0.70], y ∈ [0.075, 0.125], z ∈ [1.33, 1.38]
    (joint2 at height 1.355, beams 0.05 thick). A post centred at (0.62, 0.1) with its top at
    ``top_z`` sits right under link3's tip: their distance is 1.33 - top_z (face to face), and
    link2 (x ≤ 0.45, post x ≥ 0.57) is at least 0.12 m away.
    """
    return Scene("post", (Box(1, (0.62, 0.1, top_z - 0.5), (0.1, 0.1, 1.0)),))


STRETCHED = [0.0, np.pi / 2, 0.0]


@pytest.mark.parametrize("gap,valid_01,valid_0", [
    (0.0, False, False),  # touching
    (0.09, False, True),  # inside the 0.1 m margin
    (0.11, True, True),  # outside it
    (-0.03, False, False),  # cutting 3 cm into the post
])
def test_post_under_the_stretched_arm(gap, valid_01, valid_0):
    scene = post_scene(1.33 - gap)
    for fast in (True, False):
        checker = ArmCollisionChecker(scene, clearance=0.1, fast_path=fast)
        assert checker.clearance(STRETCHED) == pytest.approx(gap, abs=1e-12)
        assert checker.is_valid(STRETCHED) is valid_01
        assert ArmCollisionChecker(scene, clearance=0.0, fast_path=fast).is_valid(STRETCHED) is valid_0
    assert FclLoopChecker(scene, clearance=0.1).is_valid(STRETCHED) is valid_01
    message = ArmCollisionChecker(scene).why_invalid(STRETCHED)
    expected = {0.0: "link3 touches obstacle 1",
                0.09: "link3 is 0.090 m from obstacle 1 (clearance 0.100 m)",
                0.11: "", -0.03: "link3 is 0.030 m inside obstacle 1"}[gap]
    assert message == expected


def test_post_beside_the_turned_arm():
    """q = [π/2, 0, 0] turns the arm's 0.05 m joint offsets from +y to -x: link3 spans
    x ∈ [-0.125, -0.075], z ∈ [1.705, 2.055]. A post whose +x face is at x = -0.125 - d is d away."""
    q = [np.pi / 2, 0.0, 0.0]
    for d in (0.09, 0.11):
        scene = Scene("side", (Box(7, (-0.125 - d - 0.05, 0.0, 1.8), (0.1, 0.1, 1.0), name="wall"),))
        checker = ArmCollisionChecker(scene, clearance=0.1)
        assert checker.clearance(q) == pytest.approx(d, abs=1e-12)
        assert checker.is_valid(q) is (d > 0.1)
    assert checker.why_invalid(q) == ""
    scene = Scene("side", (Box(7, (-0.125 - 0.09 - 0.05, 0.0, 1.8), (0.1, 0.1, 1.0), name="wall"),))
    assert ArmCollisionChecker(scene).why_invalid(q) == "link3 is 0.090 m from wall (clearance 0.100 m)"


# ---------------------------------------------------------------------------- batched = reference
@pytest.mark.parametrize("scene_name,count", [("sparse", 2500), ("dense", 1500)])
def test_batched_agrees_with_fcl_loop(scene_name, count):
    rng = np.random.default_rng(hash(scene_name) % 1000)
    qs = rng.uniform(-3.2, 3.2, (count, 3))  # a few beyond ±3.14 on purpose
    for clearance in (0.1, 0.0):
        batched = ArmCollisionChecker(scene_name, clearance=clearance, chunk_size=257)
        reference = FclLoopChecker(scene_name, clearance=clearance)
        fast = batched.valid(qs)
        ref = reference.valid(qs)
        assert batched.checks == count
        mismatch = np.nonzero(fast != ref)[0]
        assert mismatch.size == 0, [(qs[i].tolist(), batched.why_invalid(qs[i])) for i in mismatch[:5]]
        assert 0.05 < fast.mean() < 0.95  # both outcomes well represented
        # One at a time gives the same answers as the batch.
        for i in range(0, count, 97):
            assert batched.is_valid(qs[i]) == fast[i]
    general = ArmCollisionChecker(scene_name, clearance=0.1, fast_path=False)
    np.testing.assert_array_equal(general.valid(qs[:400]),
                                  ArmCollisionChecker(scene_name).valid(qs[:400]))


def test_clearance_batched_and_margin_consistent():
    rng = np.random.default_rng(3)
    qs = rng.uniform(-3.14, 3.14, (300, 3))
    checker = ArmCollisionChecker("dense", clearance=0.1, self_collision=False)
    batch = checker.clearances(qs)
    single = np.array([checker.clearance(q) for q in qs])
    np.testing.assert_allclose(batch, single, atol=1e-12)
    # Without self-collision, valid ⇔ clearance ≥ margin.
    np.testing.assert_array_equal(checker.valid(qs), batch >= 0.1)


def test_empty_scene_only_self_collision_counts():
    checker = ArmCollisionChecker(Scene("free", ()))
    assert checker.clearance([0, 0, 0]) == math.inf
    assert checker.is_valid([1.0, 1.0, 1.0]) and not checker.is_valid([0, 2.2, 1.6])


# ---------------------------------------------------------------------------- edges
def test_edge_resolution_and_ends():
    q1, q2 = np.array([0.0, 0.0, 0.0]), np.array([0.3, -1.0, 0.05])
    path = edge_configurations(q1, q2, 0.1)
    assert path.shape == (11, 3)
    np.testing.assert_array_equal(path[0], q1)
    np.testing.assert_allclose(path[-1], q2, atol=1e-15)
    assert np.max(np.abs(np.diff(path, axis=0))) <= 0.1 + 1e-12
    assert edge_configurations(q1, [0.3, 0.0, 0.0], 0.1).shape == (4, 3)  # 0.3/0.1 is 3 steps
    assert edge_configurations(q1, q1, 0.1).shape == (2, 3)
    assert edge_configurations(q1, [0.35, 0, 0], 0.1).shape == (5, 3)
    with pytest.raises(ValueError, match="resolution"):
        edge_configurations(q1, q2, 0.0)
    with pytest.raises(ValueError, match="finite"):
        edge_configurations(q1, [np.nan, 0, 0], 0.1)


def test_motion_validity_and_counter():
    checker = ArmCollisionChecker("sparse", clearance=0.1)
    start = np.zeros(3)
    # Both ends free, but sweeping link3 down through the post at (0, 0.6, 0.5) in between.
    a, b = np.array([1.38, 1.6, 0.51]), np.array([1.38, 2.3, 0.51])
    assert checker.is_valid(a) and checker.is_valid(b)
    before = checker.checks
    assert not checker.is_motion_valid(a, b, 0.05)
    # every edge configuration is counted, plus any refinement next to near-margin ones
    assert checker.checks - before >= len(checker.edge(a, b, 0.05))
    assert checker.is_motion_valid(start, [0.5, 0.3, 0.2], 0.1)
    path = checker.edge(a, b, 0.05)
    np.testing.assert_array_equal(checker.valid(path), [checker.is_valid(q) for q in path])


def test_bad_arguments():
    with pytest.raises(ValueError, match="clearance"):
        ArmCollisionChecker("sparse", clearance=-0.1)
    with pytest.raises(ValueError, match="clearance"):
        ArmCollisionChecker("sparse", clearance=float("nan"))
    checker = ArmCollisionChecker(load_scene("sparse"), robot=load_robot())
    with pytest.raises(ValueError, match="shape"):
        checker.valid(np.zeros((4, 2)))
    assert TOUCH_TOLERANCE < 1e-6


# ---------------------------------------------------------------------------- benchmark script
def test_collision_benchmark_runs_and_reports_ratios(capsys):
    from robot_3r_planners.bench import collision_speed

    assert collision_speed.main(["--scene", "sparse", "--n", "300", "--seconds", "0.05",
                                 "--batch-sizes", "4", "--edges", "20"]) == 0
    out = capsys.readouterr().out
    assert "scene sparse: 2 obstacles, 10 box pairs, clearance 0.1 m" in out
    assert "batched ArmCollisionChecker.valid" in out and "plain loop, fcl signed distance" in out
    assert "batched, small calls (batch size: configurations/s): 4:" in out
    assert "edges near obstacles (20, one per call, 0.1 rad): plain " in out
    # the refined check never accepts an edge that fails the 0.01 rad re-check
    assert "failing the 0.01 rad re-check " in out and out.rstrip().split(" / ")[-1] == "0"


@pytest.mark.parametrize("argv,expected", [
    (["--n", "0"], "argument --n: expected a positive integer, got '0'"),
    (["--edges", "-3"], "argument --edges: expected an integer >= 0, got '-3'"),
    (["--seconds", "-1"], "argument --seconds: expected a positive number, got '-1'"),
    (["--clearance", "nan"], "argument --clearance: expected a number >= 0, got 'nan'"),
    (["--scene", "no_such.yaml"], "no_such.yaml: no such scene file"),
])
def test_collision_benchmark_rejects_bad_flags(capsys, argv, expected):
    from robot_3r_planners.bench import collision_speed

    with pytest.raises(SystemExit) as info:
        collision_speed.main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert expected in err and "Traceback" not in err
