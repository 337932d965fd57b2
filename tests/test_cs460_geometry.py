"""CS460 planar world (robot_3r_planners.planar) and the map generator script: SAT, maps, robots, metrics,
conservative edge checks."""
import math
import pathlib
import sys

import numpy as np
import pytest

CONCEPTS = pathlib.Path(__file__).resolve().parent.parent / "concepts"
if str(CONCEPTS) not in sys.path:
    sys.path.insert(0, str(CONCEPTS))

import environments  # noqa: E402
from robot_3r_planners import planar  # noqa: E402


def random_rectangle(rng):
    return (rng.uniform(0, 4, 2), rng.uniform(-4, 4), rng.uniform(0.05, 1.5, 2))


def test_batched_sat_matches_pairwise_sat_and_corner_containment():
    rng = np.random.default_rng(1)
    overlaps = 0
    for _ in range(2000):
        (ca, ta, ha), (cb, tb, hb) = random_rectangle(rng), random_rectangle(rng)
        corners_a = planar.rectangle_corners(*ca, ta, *(2 * ha))
        corners_b = planar.rectangle_corners(*cb, tb, *(2 * hb))
        pairwise = planar.polygons_overlap(corners_a, corners_b)
        batched = bool(planar.boxes_overlap(ca, ta, ha, cb, tb, hb))
        assert pairwise == batched
        overlaps += pairwise
        # independent witness: a corner of one inside the other implies overlap
        for inner, (c, t, h) in ((corners_a, (cb, tb, hb)), (corners_b, (ca, ta, ha))):
            local = (inner - c) @ np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
            if np.any(np.all(np.abs(local) < h - 1e-9, axis=1)):
                assert pairwise
    assert 200 < overlaps < 1800  # both outcomes were exercised


def test_sat_known_cases():
    # two unit squares 1.2 apart: separated; rotated 45 degrees the corner reaches over: overlap
    assert not planar.boxes_overlap([0, 0], 0.0, [0.5, 0.5], [1.2, 0], 0.0, [0.5, 0.5])
    assert planar.boxes_overlap([0, 0], 0.0, [0.5, 0.5], [1.2, 0], math.pi / 4, [0.5, 0.5])
    # touching edges count as collision
    assert planar.boxes_overlap([0, 0], 0.0, [0.5, 0.5], [1.0, 0], 0.0, [0.5, 0.5])
    # a thin diagonal rectangle whose bounding box overlaps a square but which misses it
    assert not planar.boxes_overlap([0, 0], math.pi / 4, [1.5, 0.05], [1.0, -1.0], 0.0, [0.3, 0.3])


def test_wrap_angle_range_and_values():
    angles = np.linspace(-20, 20, 1001)
    wrapped = planar.wrap_angle(angles)
    assert np.all(wrapped >= -math.pi) and np.all(wrapped < math.pi)
    assert np.allclose(np.cos(wrapped), np.cos(angles)) and np.allclose(np.sin(wrapped), np.sin(angles))
    assert planar.wrap_angle(-7.0) == pytest.approx(-7.0 + 2 * math.pi)


def test_arm_metric_wraps_around_the_torus():
    arm = planar.Arm()
    assert arm.distance(np.array([3.1, 0.0]), np.array([-3.1, 0.0])) == pytest.approx(2 * math.pi - 6.2)
    assert arm.distance(np.array([0.0, 0.0]), np.array([-7.0, 0.0])) == pytest.approx(abs(-7.0 + 2 * math.pi))
    # the interpolated motion goes through +-pi, not through 0
    states = arm.interpolate([3.0, 0.0], [-3.0, 0.0], np.linspace(0, 1, 11))
    assert np.all(np.abs(states[:, 0]) >= 3.0 - 1e-9)


def test_free_body_metric_and_bounds():
    body = planar.FreeBody()
    assert body.distance(np.array([0, 0, 3.1]), np.array([3, 4, -3.1])) == pytest.approx(math.hypot(5, 0.5 * (2 * math.pi - 6.2)))
    assert body.in_bounds([[0, 0, 0], [20, 20, 1], [-0.01, 5, 0], [5, 20.01, 0]]).tolist() == [True, True, False, False]


def test_arm_forward_kinematics():
    arm = planar.Arm()
    joints = arm.joints([[0.0, 0.0], [math.pi / 2, -math.pi / 2]])
    assert np.allclose(joints[0], [[10, 10], [12, 10], [13.5, 10]])
    assert np.allclose(joints[1], [[10, 10], [10, 12], [11.5, 12]])
    centres, angles, halves = arm.footprint([[math.pi / 2, -math.pi / 2]])
    assert np.allclose(centres[0], [[10, 11], [10.75, 12]]) and np.allclose(angles[0], [math.pi / 2, 0])
    assert np.allclose(halves, [[1.0, 0.05], [0.75, 0.05]])


def test_checker_names_the_problem():
    checker = planar.CollisionChecker(planar.FreeBody(), [planar.Obstacle(5, 5, 0.3, 2, 1)])
    assert checker.why_invalid([5, 5, 0]).startswith("it collides with obstacle #1")
    assert "outside" in checker.why_invalid([21, 5, 0])
    assert checker.why_invalid([1, 1, 0]) == ""


def test_conservative_edges_stay_valid_at_finer_resolution():
    """An edge accepted with the grown robot is free when re-checked exactly 20x finer."""
    rng = np.random.default_rng(3)
    obstacles = environments.generate_environment(12, rng)
    for robot in (planar.FreeBody(), planar.Arm()):
        checker = planar.CollisionChecker(robot, obstacles)
        resolution = robot.default_resolution
        starts = robot.sample(rng, 600)
        ends = starts + robot.difference(starts, robot.sample(rng, 600)) * 0.15
        ends = robot.canonical(ends)
        keep = checker.valid(starts) & checker.valid(ends)
        starts, ends = starts[keep], ends[keep]
        coarse = checker.motions_valid(starts, ends, resolution)
        fine = checker.motions_valid(starts, ends, resolution / 20, conservative=False)
        assert coarse.sum() > 50
        assert np.all(fine[coarse])


def test_point_speed_bound_is_a_lipschitz_bound():
    rng = np.random.default_rng(4)
    for robot in (planar.FreeBody(), planar.Arm()):
        a = robot.sample(rng, 500)
        b = robot.canonical(a + rng.normal(0, 0.01, a.shape))
        moved = np.array([np.max(np.linalg.norm(np.concatenate(robot.footprint_corners(p)) - np.concatenate(robot.footprint_corners(q)), axis=1))
                          for p, q in zip(a, b)])
        assert np.all(moved <= robot.point_speed_bound * robot.distance(a, b) + 1e-9)


def test_car_closed_form_matches_fine_euler_integration():
    car = planar.Car(max_steering=0.6, speed=1.0)
    start = np.array([2.0, 3.0, 0.4, 0.0])
    exact = car.simulate(start, [1.0, 1.0, -1.0], [0.5, 0.0, -0.3], duration=2.0, dt=0.5)
    for controls, trajectory in zip([(1.0, 0.5), (1.0, 0.0), (-1.0, -0.3)], exact):
        v, phi = controls
        x, y, theta = start[:3]
        dt = 1e-4
        for _ in range(int(round(2.0 / dt))):
            x, y, theta = x + v * math.cos(theta) * dt, y + v * math.sin(theta) * dt, theta + v / car.wheelbase * math.tan(phi) * dt
        assert trajectory[-1, :2] == pytest.approx([x, y], abs=1e-3)
        assert planar.wrap_angle(trajectory[-1, 2] - theta) == pytest.approx(0.0, abs=1e-3)
        assert np.all(trajectory[:, 3] == phi)


def test_map_round_trip_and_formats(tmp_path):
    obstacles = [planar.Obstacle(1.5, 2.25, -0.5, 1.0, 2.0), planar.Obstacle(10, 10, 3.0, 0.5, 0.75)]
    path = planar.scene_to_file(obstacles, tmp_path / "m.txt", header="two obstacles")
    assert planar.scene_from_file(path) == obstacles
    # the report's tuple form and comments are read too
    (tmp_path / "t.txt").write_text("# comment\n(1.5, 2.25, -0.5, 1.0, 2.0)\n\n10, 10, 3.0, 0.5, 0.75  # trailing\n")
    assert planar.scene_from_file(tmp_path / "t.txt") == obstacles


@pytest.mark.parametrize("line, fragment", [
    ("1 2 3 4", "expected 5 numbers"),
    ("1 2 x 4 5", "not a number"),
    ("1 2 3 -4 5", "must be positive"),
    ("1 2 3 nan 5", "finite"),
])
def test_malformed_map_line_names_the_line(tmp_path, line, fragment):
    (tmp_path / "bad.txt").write_text(f"5 5 0 1 1\n# ok\n{line}\n")
    with pytest.raises(planar.MapFormatError) as error:
        planar.scene_from_file(tmp_path / "bad.txt")
    assert "bad.txt line 3" in str(error.value) and fragment in str(error.value)
    assert "\n" not in str(error.value)


def test_generator_places_non_overlapping_rectangles_and_keeps_poses_free():
    rng = np.random.default_rng(7)
    keep = [("freeBody", (10.0, 10.0, 0.0)), ("arm", (0.0, 0.0))]
    env = environments.generate_environment(20, rng, keep_free=keep)
    assert len(env) == 20
    for i, a in enumerate(env):
        for b in env[i + 1:]:
            assert not planar.polygons_overlap(a.corners(), b.corners())
        assert np.all((a.corners() >= 0) & (a.corners() <= planar.WORLD_SIZE))
    assert planar.CollisionChecker(planar.FreeBody(), env).is_valid([10, 10, 0])
    assert planar.CollisionChecker(planar.Arm(), env).is_valid([0, 0])
    with pytest.raises(RuntimeError, match="placed only"):
        environments.generate_environment(100, np.random.default_rng(0), max_attempts=150)


def test_shipped_maps_are_the_generator_output(tmp_path):
    written = environments.make_maps(tmp_path)
    counts = {1: 1, 2: 3, 3: 8, 4: 12, 5: 20}
    for path in written:
        shipped = planar.MAPS_DIR / path.name
        assert path.read_text() == shipped.read_text()
        assert len(planar.scene_from_file(shipped)) == counts[int(path.stem[3:])]


def test_every_report_start_and_goal_is_valid_on_the_shipped_maps():
    for command in planar.REPORT_PLANNER_COMMANDS + planar.COMPARISON_PROBLEMS:
        setup = planar.build_problem(planar.parse_problem(command))  # raises on an invalid start/goal
        assert setup.checker.is_valid(setup.problem.start) and setup.checker.is_valid(setup.problem.goal)
