"""Closed-form tool-position IK of robot_3r: round trips through the URDF FK, branches, reasons."""
import math

import numpy as np
import pytest

from robot_3r_description.ik import BRANCHES, ArmGeometry, ToolIK, tool_ik
from robot_3r_description.model import RobotModelError, load_robot, share_file

MODEL = load_robot()
IK = ToolIK(MODEL)


def geometric_branch(q):
    """The branch of q from the link frames alone (independent of the IK's sign conventions)."""
    frames = MODEL.fk(q)
    joint1 = frames["link1"][0]
    joint2, joint3 = frames["link2"][0, :3, 3], frames["link3"][0, :3, 3]
    tool = frames["tool_link"][0, :3, 3]
    r = (joint1[:3, :3].T @ (tool - joint1[:3, 3]))[0]  # tool along link1's x axis
    shoulder = "shoulder_left" if r > 0 else "shoulder_right"
    # the arm's plane (link1's x-z plane), its horizontal axis u pointing the way the arm reaches
    u = np.sign(r) * joint1[:3, 0]
    a = np.array([u @ (tool - joint2), tool[2] - joint2[2]])
    b = np.array([u @ (joint3 - joint2), joint3[2] - joint2[2]])
    elbow = "elbow_up" if a[0] * b[1] - a[1] * b[0] > 0 else "elbow_down"  # joint3 left of joint2→tool
    return f"{shoulder}/{elbow}"


def test_geometry_is_read_from_the_urdf():
    g = IK.geometry
    assert (g.z_shoulder, g.offset, g.upper_arm, g.forearm) == pytest.approx((1.355, 0.1, 0.4, 0.3), abs=1e-12)
    assert (g.min_reach, g.max_reach) == pytest.approx((0.1, 0.7))


def test_round_trips_on_thousands_of_random_configurations_find_every_branch():
    rng = np.random.default_rng(2026)
    qs = rng.uniform(MODEL.lower, MODEL.upper, (3000, 3))
    targets = MODEL.tool_positions(qs)
    found = dict.fromkeys(BRANCHES, 0)
    solutions = 0
    for q, target in zip(qs, targets):
        result = IK.solve(target)
        assert result.reachable and result.reason == ""
        configurations = result.configurations
        # every solution is inside the limits and puts the tool on the target (URDF FK, 1e-9 m)
        assert MODEL.within_limits(configurations).all()
        assert np.all(np.linalg.norm(MODEL.tool_positions(configurations) - target, axis=1) <= 1e-9)
        # each branch at most once, and every branch either solved or rejected with a reason
        assert len(set(result.branches)) == len(result.branches)
        assert sorted(result.branches + tuple(b for b, _ in result.rejected)) == sorted(BRANCHES)
        assert all(why for _, why in result.rejected)
        # the configuration we started from is among them, under its geometric branch name
        branch = geometric_branch(q)
        solution = result.solution(branch)
        assert solution is not None, (q, result.summary())
        assert np.max(np.abs(solution.q - q)) < 1e-7
        # and every other solution's name matches its geometry too
        for s in result.solutions:
            assert geometric_branch(s.q) == s.branch
        found[branch] += 1
        solutions += len(result.solutions)
    assert min(found.values()) > 500, found
    assert solutions > 3.5 * len(qs)  # almost every target has all four branches


def test_branches_beyond_a_joint_limit_are_excluded_with_the_joint_named():
    rng = np.random.default_rng(7)
    excluded = 0
    for joint in range(3):
        for _ in range(50):
            q = rng.uniform(MODEL.lower, MODEL.upper)
            q[joint] = rng.choice([-1.0, 1.0]) * rng.uniform(3.1401, math.pi - 1e-4)  # just beyond ±3.14
            result = IK.solve(MODEL.tool_positions(q)[0])
            branch = geometric_branch(q)
            assert result.solution(branch) is None
            why = result.why_not(branch)
            assert f"joint{joint + 1} = " in why and "beyond its limits [-3.14, 3.14]" in why
            assert MODEL.within_limits(result.configurations).all()
            excluded += 1
    assert excluded == 150
    # joint1 at 3.1412: both left-shoulder branches are gone, the right ones remain
    result = IK.solve(MODEL.tool_positions([3.1412, 0.5, 0.6])[0])
    assert result.branches == ("shoulder_right/elbow_up", "shoulder_right/elbow_down")
    assert "joint1 = 3.1412 rad is beyond its limits" in result.why_not("shoulder_left/elbow_up")


def test_unreachable_targets_say_why_and_by_how_much():
    far = tool_ik([1.5, 0.0, 1.5])
    planar = math.hypot(math.sqrt(1.5 ** 2 - 0.1 ** 2), 1.5 - 1.355)
    assert not far.reachable and far.configurations.shape == (0, 3)
    assert f"out of reach by {planar - 0.7:.4f} m" in far.reason and "reaches 0.70 m" in far.reason
    assert far.why_not("shoulder_left/elbow_up") == far.reason
    axis = tool_ik([0.0, 0.0, 1.6])
    assert not axis.reachable and "on joint1's axis" in axis.reason and "short by 0.1000 m" in axis.reason
    near_axis = tool_ik([0.03, -0.04, 1.6])
    assert "0.0500 m from joint1's axis" in near_axis.reason and "short by 0.0500 m" in near_axis.reason
    folded = tool_ik([0.1, 0.0, 1.36])
    assert not folded.reachable and "folded arm" in folded.reason and "out of reach by 0.0950 m" in folded.reason
    assert "unreachable" in far.summary()


def test_singular_targets_report_the_coinciding_branches():
    # q = 0: arm straight up, tool exactly 0.1 m from the axis: every branch is the same one
    up = IK.solve(MODEL.tool_positions(np.zeros(3))[0])
    assert up.branches == ("shoulder_left/elbow_up",) and np.allclose(up.solutions[0].q, 0.0, atol=1e-7)
    assert "elbow singularity: the arm is fully stretched" in up.singular and "shoulder singularity" in up.singular
    assert "coincides with shoulder_left/elbow_up" in up.why_not("shoulder_right/elbow_down")
    # stretched but away from the axis: one solution per shoulder
    stretched = IK.solve(MODEL.tool_positions([0.4, 0.9, 0.0])[0])
    assert stretched.branches == ("shoulder_left/elbow_up", "shoulder_right/elbow_up")
    assert stretched.singular == "elbow singularity: the arm is fully stretched"
    assert "coincides with shoulder_left/elbow_up" in stretched.why_not("shoulder_left/elbow_down")
    assert np.all(np.linalg.norm(MODEL.tool_positions(stretched.configurations) - stretched.target, axis=1) <= 1e-9)
    # a regular target is not singular
    assert IK.solve([0.5, 0.3, 1.2]).singular == ""


@pytest.mark.parametrize("bad", [[math.nan, 0.0, 1.0], [0.0, math.inf, 1.0], [0.1, 0.2], "abc"])
def test_non_finite_or_malformed_targets_are_refused(bad):
    with pytest.raises(ValueError, match="three finite numbers"):
        tool_ik(bad)


def test_a_urdf_of_another_shape_is_refused(tmp_path):
    text = share_file("robot_3r_description", "urdf", "robot_3r.urdf").read_text()
    tool_origin = ('<joint name="tool_joint" type="fixed">\n    <parent link="link3"/>\n'
                   '    <child link="tool_link"/>\n    <origin xyz="0 0 0.3"')
    assert tool_origin in text
    path = tmp_path / "bent.urdf"
    path.write_text(text.replace(tool_origin, tool_origin.replace("0 0 0.3", "0.1 0 0.3")))
    with pytest.raises(RobotModelError, match="closed-form IK"):
        ArmGeometry.from_model(load_robot(path))
