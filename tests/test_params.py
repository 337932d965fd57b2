"""Planner parameters: the lab's names and defaults, descriptors, coercion and validation.

The pure functions are tested directly; declaration and run-time changes go through a real rclpy
node (no spinning needed: declare/set call the callbacks synchronously).
"""
import dataclasses
import math

import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter

from robot_3r_planners import params as pp

LOWER = np.full(3, -3.14)
UPPER = np.full(3, 3.14)

MANUAL_EXPAND_DIST_TEXT = (
    "Maximum distance (in radians) between nodes in the RRT* tree.\n"
    "Controls how far the tree grows in a single iteration.\n"
    "Recommended value: 0.1 - 0.5 radians.")

LAB_NAMES = {
    "planning_algorithm", "stop_if_plan_found", "verbose", "moveit_config_name", "def_group_state",
    "rrts_expand_dist", "rrts_path_resolution", "rrts_max_iter", "rrts_connect_circle_dist",
    "rrts_search_until_max_iter", "rrts_goal_sample_rate", "use_goal_biased_sampling",
    "goal_noise_sigma", "min_obs_dist", "collision_checker", "random_seed", "show_jsp_waypoints",
    "show_ee_path", "check_collision", "print_metrics", "max_planning_attempts", "stop_on_failure",
    "proximity_alert", "start_goal_collision", "goal_config",
}


@pytest.fixture(scope="module")
def ros():
    rclpy.init()
    yield
    rclpy.try_shutdown()


_counter = [0]


def make_node(ros, overrides=()):
    _counter[0] += 1
    return rclpy.create_node(f"param_test_{_counter[0]}",
                             parameter_overrides=[Parameter(n, value=v) for n, v in overrides])


# ----------------------------------------------------------------------------- table

def test_lab_parameters_and_defaults_of_both_nodes():
    sampling = pp.spec_by_name(pp.SAMPLING)
    informed = pp.spec_by_name(pp.INFORMED)
    assert LAB_NAMES <= set(sampling) and LAB_NAMES <= set(informed)
    assert {"planning_time", "velocity_scaling", "input_timeout"} <= set(sampling)
    lab_defaults = {"planning_algorithm": "rrt_star", "verbose": False, "rrts_expand_dist": 0.3,
                    "rrts_path_resolution": 0.1, "rrts_max_iter": 300,
                    "rrts_connect_circle_dist": 20, "rrts_goal_sample_rate": 0.3,
                    "use_goal_biased_sampling": False, "goal_noise_sigma": 0.05,
                    "min_obs_dist": 0.1, "collision_checker": "proximity", "random_seed": 42,
                    "show_jsp_waypoints": True, "show_ee_path": False, "check_collision": True,
                    "stop_on_failure": True, "def_group_state": "arm_ready",
                    "goal_config": [1.5093, 0.6072, 1.4052]}
    for name, value in lab_defaults.items():
        assert sampling[name].default == value, name
        assert informed[name].default == value, name
    # the informed node's own defaults (lab5_facts §4.1)
    assert (sampling["stop_if_plan_found"].default, informed["stop_if_plan_found"].default) == (True, False)
    assert (sampling["rrts_search_until_max_iter"].default,
            informed["rrts_search_until_max_iter"].default) == (False, True)
    assert (sampling["max_planning_attempts"].default,
            informed["max_planning_attempts"].default) == (1, 10)
    # the manual's Exercise 1 alias exists on the informed node only
    assert "use_goal_sampling" in informed and "use_goal_sampling" not in sampling
    # the straight start -> goal check is an addition, off on both nodes (the lab grows a tree)
    assert sampling["connect_start_to_goal"].default is False
    assert informed["connect_start_to_goal"].default is False
    assert "connect_start_to_goal" in pp.PLANNING_PARAMETERS
    # the lab is bound by iterations only: no wall-clock limit unless the user sets one
    assert sampling["planning_time"].default == 0.0 and informed["planning_time"].default == 0.0
    # after success a node keeps running and holds its latched path unless told to exit
    assert sampling["exit_after_plan"].default is False and informed["exit_after_plan"].default is False
    assert "exit_after_plan" not in pp.PLANNING_PARAMETERS


@pytest.mark.parametrize("algorithm, informed", [("rrt_star", False), ("rrt", False), ("rrt_star", True)])
def test_connect_start_to_goal_reaches_the_planner(algorithm, informed):
    """The node's planner takes the free straight line only when the parameter asks for it."""
    from robot_3r_description.model import load_robot
    from robot_3r_description.scene import load_scene
    from robot_3r_planners.arm_problem import arm_primitives
    from robot_3r_description.collision import ArmCollisionChecker
    from robot_3r_planners.core.termination import iteration_limit
    from robot_3r_planners.nodes.planner_node import make_sampling_planner

    robot = load_robot()
    primitives = arm_primitives(ArmCollisionChecker(load_scene("sparse"), robot, clearance=0.1), 0.1, robot)
    goal = np.array([1.51, 0.61, 1.41])  # the manual's goal; its straight line is free
    variant = pp.INFORMED if informed else pp.SAMPLING
    results = {}
    for connect in (True, False):
        params = pp.default_params(variant, planning_algorithm=algorithm, connect_start_to_goal=connect,
                                   use_goal_biased_sampling=True)
        planner = make_sampling_planner(np.zeros(3), goal, robot.lower, robot.upper, primitives, params,
                                        np.random.default_rng(params.random_seed), informed=informed)
        results[connect] = planner.solve(iteration_limit(params.rrts_max_iter))
    direct, grown = results[True], results[False]
    assert direct.solved and direct.iterations == 0 and direct.num_waypoints == 2
    assert direct.cost == pytest.approx(np.linalg.norm(goal))
    assert grown.solved and grown.iterations > 0 and grown.num_waypoints > 2
    assert grown.cost > direct.cost


def test_every_parameter_has_a_description_and_numeric_ones_a_range():
    for spec in pp.param_specs(pp.INFORMED):
        descriptor = spec.descriptor()
        assert len(descriptor.description) > 30, spec.name
        if spec.kind in (int, float) and spec.name not in ():
            ranges = list(descriptor.floating_point_range) + list(descriptor.integer_range)
            assert ranges, f"{spec.name} has no range"
            assert ranges[0].from_value <= spec.default <= ranges[0].to_value
    assert pp.spec_by_name()["rrts_expand_dist"].description == MANUAL_EXPAND_DIST_TEXT
    goal = pp.spec_by_name()["goal_config"].descriptor()
    assert "3" in goal.additional_constraints and "limits" in goal.additional_constraints
    choices = pp.spec_by_name()["collision_checker"].descriptor().additional_constraints
    assert "proximity" in choices and "bvol" in choices


def test_format_vector_matches_numpy_print_of_the_lab():
    assert pp.format_vector([1.38, 1.91, 0.51], 3) == "[1.38 1.91 0.51]"
    assert pp.format_vector([0.0, -0.001, 0.0], 2) == "[0. 0. 0.]"
    assert pp.format_vector([1.5093, 0.6072, 1.4052], 2) == "[1.51 0.61 1.41]"


# ----------------------------------------------------------------------------- coercion

def test_coerce_accepts_integers_and_angle_text():
    specs = pp.spec_by_name()
    assert pp.coerce_value(specs["goal_config"], [1, 0, 1]) == [1.0, 0.0, 1.0]
    assert pp.coerce_value(specs["rrts_expand_dist"], 1) == 1.0
    assert isinstance(pp.coerce_value(specs["rrts_expand_dist"], 1), float)
    goal = pp.coerce_value(specs["goal_config"], "pi/2, 0.61, 1.41")
    assert goal == pytest.approx([math.pi / 2, 0.61, 1.41])
    assert pp.coerce_value(specs["goal_config"], "[5pi/12 0 -pi/4]") == pytest.approx(
        [5 * math.pi / 12, 0.0, -math.pi / 4])


@pytest.mark.parametrize("name, value, words", [
    ("rrts_expand_dist", "big", "expects a number"),
    ("rrts_expand_dist", True, "expects a number"),
    ("check_collision", 1, "expects true or false"),
    ("rrts_max_iter", 2.5, "expects an integer"),
    ("goal_config", [1.0, "x", 2.0], "list of numbers"),
    ("goal_config", "1.0, __import__('os'), 2", "not a list of angles"),
])
def test_coerce_rejects_wrong_types_with_one_line(name, value, words):
    with pytest.raises(pp.ParameterError) as info:
        pp.coerce_value(pp.spec_by_name()[name], value)
    assert words in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize("goal, words", [
    ([1.0, 2.0], "must have 3 values"),
    ([1.0, 2.0, 3.0, 0.0], "must have 3 values"),
    ([], "got 0"),
    ([1.0, float("nan"), 0.0], "non-finite values (NaN or inf) for joint2"),
    ([1.0, 0.0, float("inf")], "for joint3"),
    ([3.2, 0.0, 0.0], "joint1 = 3.2 rad is outside its joint limits [-3.14, 3.14]"),
    ([0.0, -4.0, 0.0], "joint2 = -4 rad is outside"),
])
def test_goal_validation_messages(goal, words):
    with pytest.raises(pp.GoalConfigError) as info:
        pp.validate_goal_config(goal, LOWER, UPPER)
    assert words in str(info.value)


def test_goal_validation_accepts_the_limits_themselves():
    q = pp.validate_goal_config([3.14, -3.14, 0], LOWER, UPPER)
    assert q.tolist() == [3.14, -3.14, 0.0]


def test_check_value_ranges_and_choices():
    specs = pp.spec_by_name()
    with pytest.raises(pp.ParameterError, match="outside its range"):
        pp.check_value(specs["rrts_goal_sample_rate"], 1.5, LOWER, UPPER)
    with pytest.raises(pp.ParameterError, match="not one of: proximity, bvol"):
        pp.check_value(specs["collision_checker"], "fcl", LOWER, UPPER)
    with pytest.raises(pp.ParameterError, match="not a finite number"):
        pp.check_value(specs["rrts_expand_dist"], float("nan"), LOWER, UPPER)
    assert pp.check_value(specs["rrts_goal_sample_rate"], 1, LOWER, UPPER) == 1.0
    informed = pp.spec_by_name(pp.INFORMED)["planning_algorithm"]
    assert pp.check_value(informed, "informed_rrt_star", LOWER, UPPER) == "informed_rrt_star"
    with pytest.raises(pp.ParameterError, match="not one of: rrt_star, informed_rrt_star"):
        pp.check_value(informed, "rrt", LOWER, UPPER)
    assert pp.check_value(specs["planning_algorithm"], "rrt", LOWER, UPPER) == "rrt"


# ----------------------------------------------------------------------------- rclpy wiring

def test_declare_reads_defaults_into_frozen_snapshot(ros):
    node = make_node(ros)
    try:
        params = pp.declare_planner_parameters(node, pp.SAMPLING, LOWER, UPPER)
        assert params.goal_config == (1.5093, 0.6072, 1.4052)
        assert params.rrts_max_iter == 300 and params.stop_if_plan_found is True
        with pytest.raises(dataclasses.FrozenInstanceError):
            params.rrts_max_iter = 5  # frozen
        descriptor = node.describe_parameter("rrts_expand_dist")
        assert descriptor.description == MANUAL_EXPAND_DIST_TEXT
        assert descriptor.floating_point_range[0].from_value == pytest.approx(0.001)
    finally:
        node.destroy_node()


def test_declare_coerces_integer_overrides(ros):
    node = make_node(ros, [("goal_config", [1, 0, 1]), ("rrts_expand_dist", 1),
                           ("rrts_goal_sample_rate", 1)])
    try:
        params = pp.declare_planner_parameters(node, pp.SAMPLING, LOWER, UPPER)
        assert params.goal_config == (1.0, 0.0, 1.0)
        assert params.rrts_expand_dist == 1.0 and params.rrts_goal_sample_rate == 1.0
        assert node.get_parameter("goal_config").type_ == Parameter.Type.DOUBLE_ARRAY
    finally:
        node.destroy_node()


def test_named_state_is_the_goal_when_goal_config_is_not_given(ros):
    node = make_node(ros, [("def_group_state", "arm_up")])
    try:
        params = pp.declare_planner_parameters(
            node, pp.SAMPLING, LOWER, UPPER,
            {"arm_up": [0.0, 0.0, 0.0], "arm_ready": [1.5093, 0.6072, 1.4052]})
        assert params.goal_config == (0.0, 0.0, 0.0)
    finally:
        node.destroy_node()


@pytest.mark.parametrize("overrides, words", [
    ([("goal_config", [1.0, 2.0])], "goal_config must have 3 values"),
    ([("goal_config", [1.0, float("nan"), 2.0])], "non-finite"),
    ([("goal_config", [1.0, 0.0, 4.0])], "joint3 = 4 rad is outside"),
    ([("rrts_expand_dist", 0.0)], "rrts_expand_dist = 0.0 is outside its range"),
    ([("rrts_expand_dist", "far")], "expects a number"),
    ([("max_planning_attempts", 0)], "outside its range"),
])
def test_declare_rejects_bad_overrides(ros, overrides, words):
    node = make_node(ros, overrides)
    try:
        with pytest.raises(pp.ParameterError) as info:
            pp.declare_planner_parameters(node, pp.SAMPLING, LOWER, UPPER)
        assert words in str(info.value)
    finally:
        node.destroy_node()


def test_informed_alias_enables_goal_bias(ros):
    node = make_node(ros, [("use_goal_sampling", True)])
    try:
        params = pp.declare_planner_parameters(node, pp.INFORMED, LOWER, UPPER)
        assert params.use_goal_biased_sampling is True
        assert params.max_planning_attempts == 10 and params.stop_if_plan_found is False
    finally:
        node.destroy_node()


def test_runtime_changes_are_coerced_or_refused(ros):
    node = make_node(ros)
    try:
        pp.declare_planner_parameters(node, pp.SAMPLING, LOWER, UPPER)
        node.add_pre_set_parameters_callback(pp.make_pre_set_callback(pp.SAMPLING))
        node.add_on_set_parameters_callback(
            lambda ps: pp.validate_parameter_change(ps, pp.SAMPLING, LOWER, UPPER))
        ok = node.set_parameters([Parameter("goal_config", value=[1, 0, 1])])[0]
        assert ok.successful
        assert list(node.get_parameter("goal_config").value) == [1.0, 0.0, 1.0]
        for value, words in (([1.0, 2.0], "must have 3 values"),
                             ([0.0, float("nan"), 0.0], "non-finite"),
                             ([0.0, 0.0, -3.5], "outside its joint limits")):
            result = node.set_parameters([Parameter("goal_config", value=value)])[0]
            assert not result.successful and words in result.reason
        assert list(node.get_parameter("goal_config").value) == [1.0, 0.0, 1.0]
        refused = node.set_parameters([Parameter("collision_checker", value="fcl")])[0]
        assert not refused.successful and "proximity, bvol" in refused.reason
        ranged = node.set_parameters([Parameter("rrts_expand_dist", value=20.0)])[0]
        assert not ranged.successful
        assert node.set_parameters([Parameter("rrts_expand_dist", value=1)])[0].successful
        assert node.get_parameter("rrts_expand_dist").value == 1.0
    finally:
        node.destroy_node()
