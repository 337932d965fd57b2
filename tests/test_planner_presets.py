"""planning_preset (issue 12 item 6) and planning_algorithm:=rrt_connect (item 2) on the planner nodes.

The presets' parameter values and the planners they build are checked without ROS; the nodes run for
real (simulator, obstacle publisher, planner over DDS) for the log lines and the paths."""
from __future__ import annotations

import re

import numpy as np
import pytest

from ros_fixtures import planner

from robot_3r_planners import params as P
from robot_3r_planners.arm_problem import make_arm_setup
from robot_3r_planners.core import (AnytimeInformedRRTStar, AnytimeRRTStar, RRTConnect, RRTStar, iteration_limit,
                                    make_primitives)
from robot_3r_planners.core.result import PlanResult, Status
from robot_3r_planners.nodes.planner_node import explain_no_path, make_sampling_planner

G1 = [-1.5, 1.5, 0.0]
OPEN_SPARSE = [2.0, -0.5, 1.0]


# ------------------------------------------------------------------------------ without ROS

def test_lab_is_the_default_and_keeps_the_table_defaults():
    for variant in (P.SAMPLING, P.INFORMED):
        lab = P.default_params(variant)
        assert lab.planning_preset == "lab"
        specs = P.spec_by_name(variant)
        assert lab.rrts_expand_dist == specs["rrts_expand_dist"].default == 0.3
        assert lab.planning_time == 0.0 and lab.rrts_max_iter == 300
    assert P.spec_by_name()["planning_preset"].descriptor().read_only


@pytest.mark.parametrize("variant", [P.SAMPLING, P.INFORMED])
def test_auto_sets_the_documented_values_and_explicit_parameters_override(variant):
    auto = P.default_params(variant, planning_preset="auto")
    for name, value in P.AUTO_PRESET.items():
        assert getattr(auto, name) == value, name
    assert auto.rrts_expand_dist == pytest.approx(0.2 * np.sqrt(3) * 2 * np.pi, abs=1e-4)  # OMPL's range
    # every auto value is named in the parameter's description (the documentation)
    description = P.spec_by_name(variant)["planning_preset"].description
    for name in P.AUTO_PRESET:
        assert name in description, name
    given = P.default_params(variant, planning_preset="auto", planning_time=2.5, rrts_expand_dist=0.5,
                             max_planning_attempts=3)
    assert (given.planning_time, given.rrts_expand_dist, given.max_planning_attempts) == (2.5, 0.5, 3)
    assert given.rrts_max_iter == P.AUTO_PRESET["rrts_max_iter"]
    with pytest.raises(P.ParameterError):
        P.default_params(variant, planning_preset="fast")


def test_each_preset_and_algorithm_builds_its_planner():
    setup = make_arm_setup("dense", start=[0, 0, 0], goal=G1)
    problem, primitives = setup.problem, setup.primitives

    def build(variant=P.SAMPLING, informed=False, **changes):
        params = P.default_params(variant, **changes)
        return make_sampling_planner(problem.start, problem.goal, problem.lower, problem.upper, primitives,
                                     params, np.random.default_rng(0), informed=informed)

    assert type(build()) is RRTStar
    assert type(build(planning_algorithm="rrt_connect")) is RRTConnect
    assert build(planning_algorithm="rrt_connect").expand_dist == 0.3  # the node's rrts_expand_dist
    auto = build(planning_preset="auto")
    assert type(auto) is AnytimeRRTStar and auto.expand_dist == pytest.approx(2.1766, abs=1e-3)
    assert auto.settings.refine.radius_rule == "gamma" and auto.settings.refine.goal_sample_rate == 0.05
    informed = build(P.INFORMED, informed=True, planning_preset="auto")
    assert type(informed) is AnytimeInformedRRTStar
    # an explicit rrts_connect_circle_dist selects the lab's radius rule inside the auto preset
    lab_radius = build(planning_preset="auto", rrts_connect_circle_dist=30)
    assert lab_radius.settings.refine.radius_rule == "lab"
    assert lab_radius.settings.refine.connect_circle_dist == 30.0


def test_auto_paths_are_valid_at_ten_times_finer_resolution():
    setup = make_arm_setup("dense", start=[0, 0, 0], goal=G1)
    problem = setup.problem
    fine = make_primitives(setup.primitives.space, valid_batch=setup.checker.valid, resolution=0.01,
                           step_norm="max")
    params = P.default_params(planning_preset="auto")
    planner = make_sampling_planner(problem.start, problem.goal, problem.lower, problem.upper, setup.primitives,
                                    params, np.random.default_rng(3))
    result = planner.solve(iteration_limit(120))
    assert result.solved and fine.path_valid(result.path)
    np.testing.assert_array_equal(result.path[-1], G1)


def test_a_lab_failure_names_the_auto_preset_among_the_remedies():
    failed = PlanResult(status=Status.TIMEOUT, planner="RRTstar", iterations=300, graph_states=120)
    lab = explain_no_path(P.default_params(), 2.0, failed)
    assert "try more iterations" in lab and "planning_preset:=auto" in lab
    auto = explain_no_path(P.default_params(planning_preset="auto", planning_time=0.0), 2.0, failed)
    assert "planning_preset:=auto" not in auto


# ------------------------------------------------------------------------------ real nodes

# `world` (the simulator and the obstacle publisher) is the fixture of tests/ros_fixtures.py.


@pytest.mark.slow
def test_rrt_connect_node_plans_a_sparse_goal_and_logs_like_the_others(world):
    world(dense=False)
    with planner("sampling_based_planner", f"goal_config:={OPEN_SPARSE}", "planning_algorithm:=rrt_connect",
                 "verbose:=true") as node:
        node.wait_for(r"Path cost: \d+\.\d{3}|Planning failed", timeout=120)
        node.wait_for(r"Planning metrics: \d+ iterations, \d+ tree nodes, 0 rewires", timeout=30)
        out = node.output
        assert "Planning to goal configuration: [ 2.  -0.5  1. ] using rrt_connect algorithm." in out, out
        assert "Found a path on attempt 1!" in out
        waypoints = re.findall(r"Waypoint: \[([^\]]*)\]", out)
        assert np.allclose([float(v) for v in waypoints[0].split()], [0, 0, 0])
        assert np.allclose([float(v) for v in waypoints[-1].split()], OPEN_SPARSE, atol=0.01)
        assert "planning_preset auto" not in out


@pytest.mark.slow
@pytest.mark.parametrize("executable", ["sampling_based_planner", "informed_rrts_planner"])
def test_auto_preset_node_plans_a_dense_goal_with_explicit_planning_time(world, executable):
    world(dense=True)
    with planner(executable, f"goal_config:={G1}", "planning_preset:=auto", "planning_time:=0.5") as node:
        refine = "Informed RRT*" if executable == "informed_rrts_planner" else "RRT*"
        node.wait_for(re.escape(f"planning_preset auto: RRT-Connect first path, simplified, then {refine} "
                                "refinement until planning_time 0.5 s (rrts_expand_dist 2.175 rad"), timeout=60)
        node.wait_for(r"Path cost: \d+\.\d{3}|Planning failed|Publishing final path", timeout=120)
        out = node.output
        assert "Planning failed" not in out, out
        assert "Found a path on attempt 1!" in out
        if executable == "informed_rrts_planner":
            node.wait_for(r"Publishing final path with \d+ waypoints", timeout=60)
            assert "First RRT-Connect solution cost:" in node.output


@pytest.mark.slow
def test_a_failing_lab_run_logs_planning_preset_auto(world):
    world(dense=True)
    node = planner("sampling_based_planner", f"goal_config:={G1}", "rrts_max_iter:=20")
    code = node.wait_exit(timeout=180)
    out = node.output
    assert code == 1, out
    line = next(line for line in out.splitlines() if "try more iterations" in line)
    assert "planning_preset:=auto" in line
    assert "Planning failed on single attempt. Stopping further planning." in out
