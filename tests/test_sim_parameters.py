"""The simulator's one parameter table: the rows it declares (descriptors with ranges and
read_only, per-joint rows generated for the URDF's joints) are the rows ``--help`` is written from.
"""
from __future__ import annotations

import pytest

pytest.importorskip("rcl_interfaces")

from robot_3r_description.parameters import parameter_help
from robot_3r_sim import sim_node

JOINTS = ("joint1", "joint2", "joint3")


def test_declared_rows_carry_the_ranges_read_only_and_per_joint_descriptions():
    rows = sim_node.parameter_table(JOINTS)
    descriptors = {spec.name: spec.descriptor() for spec in rows}
    assert [n for n in descriptors if n.startswith("constraints.joint")] == [
        "constraints.joint1.trajectory", "constraints.joint1.goal",
        "constraints.joint2.trajectory", "constraints.joint2.goal",
        "constraints.joint3.trajectory", "constraints.joint3.goal"]
    assert "of joint2 in rad" in descriptors["constraints.joint2.goal"].description
    rate = descriptors["publish_rate"].floating_point_range[0]
    assert (rate.from_value, rate.to_value) == (1.0, 1000.0)
    depth = descriptors["joint_states_depth"].integer_range[0]
    assert (depth.from_value, depth.to_value, depth.step) == (1, 10000, 1)
    assert descriptors["max_trajectory_points"].integer_range[0].to_value == 10_000_000
    read_only = sorted(n for n, d in descriptors.items() if d.read_only)
    assert read_only == ["action_monitor_rate", "action_name", "joint_states_depth"]
    # every row but the per-joint ones is the same row in --help
    helped = {spec.name: spec for spec in sim_node.PARAMETERS}
    assert {n: s for n, s in helped.items() if "<joint>" not in n} == {
        s.name: s for s in rows if not s.name.startswith("constraints.joint")}


def test_help_shows_the_per_joint_rows_once_with_their_range():
    text = parameter_help(sim_node.PARAMETERS)
    assert "constraints.<joint>.trajectory (default 0.0)" in text
    assert "constraints.joint1" not in text
    assert "Range: [1.0, 1000.0]" in text  # publish_rate, from the same row that declares it
