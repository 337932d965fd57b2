"""Parameters of the two planner nodes: declarations, validation and a frozen snapshot.

Both nodes (``sampling_based_planner`` and the Informed RRT* node ``informed_rrt_star``) declare the
parameter set of the ENEE467 lab-5 planners with the lab's names and defaults, and a few additions
(``planning_time``, ``connect_start_to_goal``, ``velocity_scaling``, ``exit_after_plan``,
``input_timeout`` and, on
the informed node, the alias ``use_goal_sampling`` that the manual's Exercise 1 command passes).
Every parameter carries a ``ParameterDescriptor`` with a description (``ros2 param describe``
prints it) and a range where one applies; rclpy enforces the ranges on every set.

The flow is one-way, as everywhere in the project: the node declares the parameters once with
:func:`declare_planner_parameters`, reads them into the frozen :class:`PlannerParams` with
:func:`read_planner_params`, and hands that snapshot to the planning code. Changes at run time pass
through :func:`validate_parameter_change` (the node's on-set callback), so a bad ``goal_config`` is
refused with a reason instead of breaking the next plan.

Numbers are accepted in the forms people type: ``goal_config:="[1, 0, 1]"`` (an integer array to
ROS) becomes ``[1.0, 0.0, 1.0]``, ``rrts_expand_dist:=1`` becomes ``1.0``, and a goal given as text
(``goal_config:="'pi/2, 0.61, 1.41'"``) goes through the safe angle parser, never ``eval``.
"""

from __future__ import annotations

import array
import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.parameter import Parameter

from robot_3r_description import parameters
from robot_3r_description.expr import AngleExpressionError, parse_angle

__all__ = [
    "ARM_READY",
    "LAB",
    "AUTO",
    "PRESETS",
    "AUTO_PRESET",
    "preset_values",
    "SAMPLING",
    "INFORMED",
    "ParamSpec",
    "PlannerParams",
    "ParameterError",
    "GoalConfigError",
    "param_specs",
    "spec_by_name",
    "coerce_value",
    "validate_goal_config",
    "validate_goal_position",
    "GoalPositionError",
    "declare_planner_parameters",
    "default_params",
    "unknown_overrides",
    "overridden_names",
    "read_planner_params",
    "validate_parameter_change",
    "format_vector",
    "PLANNING_PARAMETERS",
    "DISPLAY_PARAMETERS",
    "STATUS_PARAMETERS",
]

#: SRDF group state ``arm_ready`` of robot_3r, the lab's default goal (rad).
ARM_READY = (1.5093, 0.6072, 1.4052)

#: Variant keys: which node the parameter set is for.
SAMPLING = "sampling"
INFORMED = "informed"

_JOINTS = ("joint1", "joint2", "joint3")

#: Values of ``planning_preset``: the lab manual's planner (default) or problem-derived defaults.
LAB, AUTO = "lab", "auto"
PRESETS = (LAB, AUTO)
#: The parameter values of the auto preset (those a user did not give); rrts_expand_dist is derived
#: from the joint limits (:func:`preset_values`).
AUTO_PRESET = {
    "planning_time": 1.0,
    "rrts_max_iter": 10_000_000,
    "use_goal_biased_sampling": True,
    "rrts_goal_sample_rate": 0.05,
    "connect_start_to_goal": True,
    "rrts_search_until_max_iter": True,
    "max_planning_attempts": 1,
    "stop_if_plan_found": True,
}


def preset_values(preset: str, lower: Sequence[float], upper: Sequence[float]) -> dict[str, Any]:
    """The parameter values a preset sets (lab: none, the table's defaults are the lab's).

    auto's ``rrts_expand_dist`` is OMPL's range default, 0.2 x the maximum extent of the joint
    space (the length of its diagonal, ||upper - lower||): 2.175 rad for the arm's +-3.14 rad joints.
    """
    if preset == LAB:
        return {}
    if preset != AUTO:
        raise ParameterError(f"planning_preset must be one of {', '.join(PRESETS)}, got {preset!r}")
    extent = float(np.linalg.norm(np.asarray(upper, float) - np.asarray(lower, float)))
    return dict(AUTO_PRESET, rrts_expand_dist=round(0.2 * extent, 4))


class ParameterError(ValueError):
    """A parameter value the node cannot work with; the message is one line meant for the user."""


class GoalConfigError(ParameterError):
    """``goal_config`` has the wrong length, a non-finite value or a joint outside its limits."""


class GoalPositionError(ParameterError):
    """``goal_position`` is not 3 finite numbers, or no IK branch reaches it within the limits."""


@dataclass(frozen=True)
class ParamSpec(parameters.ParamSpec):
    """A row of the planner nodes' table: robot_3r_description's parameter row (name, default,
    description, range, choices; it builds the descriptor and the ``--help`` line) plus the
    differences of the Informed RRT* node.

    ``informed_default``/``informed_choices`` override the default/choices on the Informed RRT*
    node; ``variants`` are the nodes that declare the parameter. :func:`param_specs` resolves them
    into plain rows for one node.
    """

    informed_default: Any = None
    informed_choices: tuple[str, ...] | None = None
    variants: tuple[str, ...] = (SAMPLING, INFORMED)

    def default_for(self, variant: str) -> Any:
        if variant == INFORMED and self.informed_default is not None:
            return self.informed_default
        return self.default


# The table of parameters. Order = declaration order = the order `robot_3r_param list` shows.
# Descriptions say what the value does in THIS implementation; where the lab's behaviour differs, the
# difference is stated (e.g. check_collision:=false plans without checks instead of failing).
_SPECS: tuple[ParamSpec, ...] = (
    ParamSpec(
        "planning_algorithm", "rrt_star",
        "Planner run by the node: rrt_star (RRT* with rewiring, the lab's planner), rrt (plain "
        "RRT: first path, no rewiring) or rrt_connect (RRT-Connect, Kuffner & LaValle 2000: a tree "
        "from the start and one from the goal joined by a greedy connect; first path, no "
        "rewiring; its step is rrts_expand_dist). The Informed RRT* node always runs RRT* with "
        "informed sampling and accepts rrt_star or informed_rrt_star (same meaning) here.",
        choices=("rrt_star", "rrt", "rrt_connect"), informed_choices=("rrt_star", "informed_rrt_star")),
    ParamSpec(
        "planning_preset", "lab",
        "Chosen at start-up. lab (default): the lab manual's parameters and planner, every manual "
        "command and figure as documented. auto: settings derived from the problem, not from a "
        "scene: the first path comes from RRT-Connect, is simplified (OMPL's PathSimplifier) and "
        "then refined by RRT* (Informed RRT* on the informed node) until planning_time; the "
        "parameters a user did not give take the auto values planning_time 1.0 s, rrts_max_iter "
        "10000000, rrts_expand_dist 0.2 x the joint space's maximum extent (2.175 rad, OMPL's "
        "range), use_goal_biased_sampling true, rrts_goal_sample_rate 0.05, "
        "connect_start_to_goal true, rrts_search_until_max_iter true, max_planning_attempts 1, "
        "stop_if_plan_found true, "
        "and RRT*'s neighbour radius follows the gamma rule of the space's measure unless "
        "rrts_connect_circle_dist is given. Parameters given explicitly override the preset.",
        choices=PRESETS, read_only=True),
    ParamSpec(
        "stop_if_plan_found", True,
        "Stop planning as soon as one attempt finds a valid path (the node keeps running and its "
        "path and markers stay latched). When false, all max_planning_attempts attempts run and "
        "the best path is published.",
        informed_default=False),
    ParamSpec(
        "verbose", False,
        "Log details: the random seed, received inputs, tree size per attempt, collision "
        "explanations and timing."),
    ParamSpec(
        "moveit_config_name", "robot_3r_moveit_config",
        "Name of the lab's MoveIt configuration package. Kept for compatibility with the lab's "
        "commands; this implementation reads joint limits and named states from the "
        "robot_3r_description package instead."),
    ParamSpec(
        "def_group_state", "arm_ready",
        "Named group state (SRDF) used as the goal when goal_config is not given: arm_ready "
        "(1.5093, 0.6072, 1.4052) or arm_up (0, 0, 0).",
        choices=("arm_ready", "arm_up")),
    ParamSpec(
        "rrts_expand_dist", 0.3,
        "Maximum distance (in radians) between nodes in the RRT* tree.\n"
        "Controls how far the tree grows in a single iteration.\n"
        "Recommended value: 0.1 - 0.5 radians.",
        low=0.001, high=10.0,
        constraints="Like OMPL's range / maximum waypoint distance. It also caps the RRT* "
                    "neighbour radius and is the distance within which a tree node may connect to "
                    "the goal. Must be at least rrts_path_resolution for a path to be found."),
    ParamSpec(
        "rrts_path_resolution", 0.1,
        "Resolution (radians per cell side length) at which every tree edge is checked for "
        "collisions: configurations are tested every rrts_path_resolution radians along the "
        "straight joint-space segment.",
        low=0.001, high=1.0),
    ParamSpec(
        "rrts_max_iter", 300,
        "Maximum number of RRT* iterations (samples drawn) per planning attempt. With "
        "planning_time > 0 an attempt also stops when that time runs out.",
        low=1, high=10_000_000),
    ParamSpec(
        "rrts_connect_circle_dist", 20,
        "Constant gamma of the RRT* neighbour radius r = gamma * (ln n / n)^(1/d) (Karaman & "
        "Frazzoli 2011, d = 3 joints, n = tree size), in radians; r is capped at rrts_expand_dist.",
        low=3, high=1000,
        constraints="Must exceed 2 (1 + 1/d)^(1/d) = 2.20 for d = 3, the lab's assertion."),
    ParamSpec(
        "rrts_search_until_max_iter", False,
        "Keep iterating after the first path is found, until rrts_max_iter (or planning_time), "
        "rewiring the tree to shorten the path. When false an attempt returns its first path.",
        informed_default=True),
    ParamSpec(
        "rrts_goal_sample_rate", 0.3,
        "Goal bias epsilon of goal-biased sampling (manual equation (2)), like OMPL's goal_bias: "
        "with probability epsilon a sample is drawn near the goal, otherwise uniformly from the "
        "joint limits. Used only when use_goal_biased_sampling is true. 1.0 is allowed but not "
        "recommended (the tree then never explores).",
        low=0.0, high=1.0),
    ParamSpec(
        "use_goal_biased_sampling", False,
        "Enable goal-biased sampling with rate rrts_goal_sample_rate and spread goal_noise_sigma. "
        "On the Informed RRT* node it applies until the first path is found; informed (ellipsoid) "
        "sampling takes over afterwards."),
    ParamSpec(
        "use_goal_sampling", False,
        "Alias of use_goal_biased_sampling (the manual's Exercise 1 command passes "
        "use_goal_sampling:=True). Either one set to true enables goal-biased sampling.",
        variants=(INFORMED,)),
    ParamSpec(
        "goal_noise_sigma", 0.05,
        "Standard deviation (radians) of the Gaussian noise added to each joint of a goal-biased "
        "sample (the delta of manual equation (2)); samples are clipped to the joint limits.",
        low=0.0, high=1.0),
    ParamSpec(
        "min_obs_dist", 0.1,
        "Minimum clearance (metres) between the arm links and any obstacle: a configuration closer "
        "than this counts as in collision (used with collision_checker proximity).",
        low=0.0, high=1.0),
    ParamSpec(
        "collision_checker", "proximity",
        "Collision test: proximity (exact box-box distance, closer than min_obs_dist counts as a "
        "collision) or bvol (overlap of the bounding boxes only, min_obs_dist ignored).",
        choices=("proximity", "bvol")),
    ParamSpec(
        "random_seed", 42,
        "Seed of the planner's random number generator (numpy Generator), for reproducible "
        "results: the same seed and inputs give the same path. Do not change this for the lab's "
        "figures.",
        low=0, high=2**31 - 1),
    ParamSpec(
        "show_jsp_waypoints", True,
        "Publish the planned joint-space waypoints as link-box markers on planned_jsp_path_markers "
        "(start purple, goal blue, intermediate configurations black)."),
    ParamSpec(
        "show_ee_path", False,
        "Publish the end-effector (tool_link) path as a LINE_STRIP marker on ee_path_marker (green "
        "for RRT*, magenta for Informed RRT*)."),
    ParamSpec(
        "check_collision", True,
        "Check configurations and edges against the obstacles. When false the node warns and plans "
        "without any collision checks, so the path may pass through obstacles."),
    ParamSpec(
        "print_metrics", True,
        "Log planning metrics after each attempt: iterations, tree nodes, collision checks and "
        "time."),
    ParamSpec(
        "max_planning_attempts", 1,
        "Number of planning attempts (each builds a new tree) before giving up. On the Informed "
        "RRT* node the best cost carries over between attempts and narrows the sampling ellipsoid.",
        low=1, high=1000, informed_default=10),
    ParamSpec(
        "stop_on_failure", True,
        "Shut the node down (exit code 1) when planning fails permanently: start or goal in "
        "collision, or no path within max_planning_attempts. When false the node keeps running and "
        "plans again when a parameter changes."),
    ParamSpec(
        "proximity_alert", False,
        "Status written by the planner: true when the last plan found the start or goal closer "
        "than min_obs_dist to an obstacle. Values set from outside are overwritten."),
    ParamSpec(
        "start_goal_collision", "",
        "Status written by the planner: 'start' or 'goal' when that configuration was in "
        "collision in the last plan, '' otherwise. Values set from outside are overwritten."),
    ParamSpec(
        "planning_time", 0.0,
        "Wall-clock limit (seconds) of one planning attempt, on top of rrts_max_iter. 0 (the "
        "default) means no time limit: an attempt runs exactly rrts_max_iter iterations, so a "
        "seed gives the same path on any machine, however loaded. A limit > 0 makes the result "
        "depend on the machine's speed.",
        low=0.0, high=3600.0),
    ParamSpec(
        "connect_start_to_goal", False,
        "Before growing the tree, check the straight joint-space line from the start to the goal; "
        "if it is collision-free it is the shortest possible path (cost = ||q_goal - q_start||, "
        "2 waypoints) and planning ends at once. Off by default, as in the lab's planner, which "
        "always grows the tree: the manual's waypoint counts and costs (epsilon and "
        "rrts_expand_dist experiments) need that. Turn it on for the fastest and shortest path "
        "when the line is free (e.g. start [0, 0, 0] to arm_ready in the sparse scene)."),
    ParamSpec(
        "velocity_scaling", 0.5,
        "Fraction of the URDF joint velocity limit (1.25 rad/s) used to time the published "
        "JointTrajectory: each segment lasts as long as its slowest joint needs.",
        low=0.01, high=1.0),
    ParamSpec(
        "exit_after_plan", False,
        "false (a ROS node's usual behaviour): after a successful plan keep running, holding the "
        "latched path and markers for late subscribers, until Ctrl+C. true: exit with code 0 once "
        "every subscriber on the ROS graph has acknowledged the latched path (at least 1 s "
        "after publishing and 3 s after start-up, for discovery; at most 5 s after publishing); "
        "a subscriber that starts after the exit gets nothing, so start the consumers "
        "(via_point_trajectory, a recorder) first."),
    ParamSpec(
        "input_timeout", 5.0,
        "Seconds to wait for /joint_states and /obstacle_markers before logging which one is "
        "still missing (the node keeps waiting and plans as soon as both have arrived).",
        low=0.1, high=3600.0),
    ParamSpec(
        "goal_config", list(ARM_READY),
        "Goal configuration [joint1, joint2, joint3] in radians. Integers ([1, 0, 1]) and angle "
        "text ('pi/2, 0.61, 1.41') are accepted. Defaults to the named state def_group_state "
        "(arm_ready). Changing it at run time starts a new plan.",
        constraints="Exactly 3 finite values within the joint limits [-3.14, 3.14] rad."),
    ParamSpec(
        "goal_position", [],
        "Tool goal [x, y, z] in metres, frame world: the planner plans to every collision-free "
        "IK branch of it (robot_3r_description.ik) and stops at the first it reaches (a goal "
        "region). The alternative to goal_config: give one of the two (both on the command line "
        "is an error); goal_config's default applies only when goal_position is not given. At "
        "run time the goal set last wins; a PointStamped on goal_point sets this parameter.",
        constraints="Unset ([]), or 3 finite values of a reachable tool position in metres."),
)

#: Parameters whose change at run time starts a new plan.
PLANNING_PARAMETERS = frozenset({
    "planning_algorithm", "def_group_state", "rrts_expand_dist", "rrts_path_resolution",
    "rrts_max_iter", "rrts_connect_circle_dist", "rrts_search_until_max_iter",
    "rrts_goal_sample_rate", "use_goal_biased_sampling", "use_goal_sampling", "goal_noise_sigma",
    "min_obs_dist", "collision_checker", "random_seed", "check_collision", "max_planning_attempts",
    "stop_if_plan_found", "planning_time", "connect_start_to_goal", "goal_config",
    "goal_position",
})
#: Parameters whose change only re-publishes the markers / trajectory of the current path.
DISPLAY_PARAMETERS = frozenset({"show_jsp_waypoints", "show_ee_path", "velocity_scaling"})
#: Parameters the planner writes itself (never trigger anything).
STATUS_PARAMETERS = frozenset({"proximity_alert", "start_goal_collision"})


def param_specs(variant: str = SAMPLING) -> tuple[ParamSpec, ...]:
    """The parameter table of one node, with that node's defaults filled in."""
    if variant not in (SAMPLING, INFORMED):
        raise ValueError(f"unknown planner variant {variant!r}")
    out = []
    for spec in _SPECS:
        if variant not in spec.variants:
            continue
        choices = spec.choices
        if variant == INFORMED and spec.informed_choices is not None:
            choices = spec.informed_choices
        out.append(dataclasses.replace(spec, default=spec.default_for(variant), choices=choices,
                                       informed_default=None, informed_choices=None))
    return tuple(out)


def spec_by_name(variant: str = SAMPLING) -> dict[str, ParamSpec]:
    return {spec.name: spec for spec in param_specs(variant)}


@dataclass(frozen=True)
class PlannerParams:
    """Snapshot of a planner node's parameters, as plain Python values."""

    planning_algorithm: str
    planning_preset: str
    stop_if_plan_found: bool
    verbose: bool
    moveit_config_name: str
    def_group_state: str
    rrts_expand_dist: float
    rrts_path_resolution: float
    rrts_max_iter: int
    rrts_connect_circle_dist: int
    rrts_search_until_max_iter: bool
    rrts_goal_sample_rate: float
    use_goal_biased_sampling: bool
    goal_noise_sigma: float
    min_obs_dist: float
    collision_checker: str
    random_seed: int
    show_jsp_waypoints: bool
    show_ee_path: bool
    check_collision: bool
    print_metrics: bool
    max_planning_attempts: int
    stop_on_failure: bool
    proximity_alert: bool
    start_goal_collision: str
    planning_time: float
    connect_start_to_goal: bool
    velocity_scaling: float
    exit_after_plan: bool
    input_timeout: float
    goal_config: tuple[float, float, float]
    goal_position: tuple[float, ...] = ()
    #: names the user gave (command line, params file or a set at run time), e.g. to tell the auto
    #: preset's gamma rule from a given rrts_connect_circle_dist
    explicit: frozenset = frozenset()

    @property
    def goal(self) -> np.ndarray:
        return np.array(self.goal_config, dtype=float)

    @property
    def clearance(self) -> float:
        """Clearance handed to the collision checker: min_obs_dist for proximity, 0 for bvol."""
        return float(self.min_obs_dist) if self.collision_checker == "proximity" else 0.0


def format_vector(values: Iterable[float], decimals: int) -> str:
    """numpy's print of ``round(values, decimals)``: ``[1.38 1.91 0.51]``, ``[0. 0. 0.]``.

    Adding 0.0 turns a rounded -0.0 into 0.0, so a tiny negative angle prints as ``0.``.
    """
    return str(np.round(np.asarray(list(values), dtype=float), decimals) + 0.0)


# --------------------------------------------------------------------------------------------
# Coercion and validation (pure functions; the node wires them into rclpy).
# --------------------------------------------------------------------------------------------

def _type_name(value: Any) -> str:
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "integer"
    if isinstance(value, float):
        return "double"
    if isinstance(value, str):
        return "string"
    if isinstance(value, (list, tuple, np.ndarray, array.array)):
        return "array"
    return type(value).__name__


def _goal_from_text(text: str) -> list[float]:
    """``'pi/2, 0.61, 1.41'`` or ``'[pi/2 0.61 1.41]'`` → floats, through the safe angle parser."""
    body = text.strip()
    if body.startswith("[") and body.endswith("]"):
        body = body[1:-1]
    parts = [p for p in body.replace(",", " ").split() if p]
    try:
        return [parse_angle(p) for p in parts]
    except AngleExpressionError as exc:
        raise GoalConfigError(f"goal_config {text!r} is not a list of angles: {exc}") from None


def coerce_value(spec: ParamSpec, value: Any) -> Any:
    """Bring a user-given value to the parameter's declared type, or raise ParameterError.

    Accepted conversions: integer → double for double parameters; integer array or text → double
    array for ``goal_config``. Everything else must already have the declared type.
    """
    kind = spec.kind
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(
                f"parameter {spec.name} expects a number (double), got {_type_name(value)} "
                f"{value!r}")
        return float(value)
    if kind is bool:
        if not isinstance(value, bool):
            raise ParameterError(
                f"parameter {spec.name} expects true or false, got {_type_name(value)} {value!r}")
        return value
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                return int(value)
            raise ParameterError(
                f"parameter {spec.name} expects an integer, got {_type_name(value)} {value!r}")
        return value
    if kind is str:
        if not isinstance(value, str):
            raise ParameterError(
                f"parameter {spec.name} expects a string, got {_type_name(value)} {value!r}")
        return value
    # double array (goal_config)
    if value is None:  # `goal_config:=[]` reaches rclpy as "not set"
        return []
    if isinstance(value, str):
        return _goal_from_text(value)
    if isinstance(value, (list, tuple, np.ndarray, array.array)):
        items = list(value)
        if any(isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer,
                                                                      np.floating))
               for v in items):
            raise ParameterError(
                f"parameter {spec.name} expects a list of numbers, got {list(items)!r}")
        return [float(v) for v in items]
    raise ParameterError(
        f"parameter {spec.name} expects a list of numbers, got {_type_name(value)} {value!r}")


def validate_goal_config(values: Sequence[float], lower: Sequence[float],
                         upper: Sequence[float]) -> np.ndarray:
    """Check a goal: 3 values, all finite, each within its joint's limits (ends included).

    Returns the goal as a float array; raises GoalConfigError with one line naming the problem.
    """
    q = np.asarray(list(values), dtype=float)
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    shown = "[" + ", ".join(f"{v:g}" for v in q) + "]"
    if q.shape != (len(_JOINTS),):
        raise GoalConfigError(
            f"goal_config must have 3 values [joint1, joint2, joint3], got {q.size}: {shown}")
    if not np.all(np.isfinite(q)):
        bad = ", ".join(_JOINTS[i] for i in np.flatnonzero(~np.isfinite(q)))
        raise GoalConfigError(f"goal_config {shown} has non-finite values (NaN or inf) for {bad}")
    outside = np.flatnonzero((q < lower) | (q > upper))
    if outside.size:
        i = int(outside[0])
        raise GoalConfigError(
            f"goal_config {shown}: {_JOINTS[i]} = {q[i]:g} rad is outside its joint limits "
            f"[{lower[i]:g}, {upper[i]:g}] rad")
    return q


def validate_goal_position(values: Sequence[float]) -> tuple[float, ...]:
    """Check a tool goal: unset (empty), or 3 finite numbers (m, frame world) that the arm reaches
    on at least one IK branch within its joint limits (closed-form IK, robot_3r_description.ik).

    Returns the goal as a tuple; raises GoalPositionError with one line saying why it is refused.
    Collisions are not checked here: they need the scene (the node checks every branch).
    """
    p = np.asarray(list(values), dtype=float)
    if p.size == 0:
        return ()
    shown = "[" + ", ".join(f"{v:g}" for v in p) + "]"
    if p.shape != (3,):
        raise GoalPositionError(
            f"goal_position must have 3 values [x, y, z] in metres (frame world), got {p.size}: {shown}")
    if not np.all(np.isfinite(p)):
        bad = ", ".join("xyz"[i] for i in np.flatnonzero(~np.isfinite(p)))
        raise GoalPositionError(f"goal_position {shown} has non-finite values (NaN or inf) for {bad}")
    from robot_3r_description.ik import tool_ik  # closed form; loads the URDF once

    ik = tool_ik(p)
    if not ik.reachable:
        raise GoalPositionError(f"goal_position {shown} m is unreachable: {ik.reason}")
    return tuple(float(v) for v in p)


def _check_range(spec: ParamSpec, value: Any) -> None:
    if spec.low is None or spec.high is None or spec.kind not in (int, float):
        return
    if not (spec.low <= value <= spec.high):
        raise ParameterError(
            f"parameter {spec.name} = {value} is outside its range [{spec.low}, {spec.high}]")


def check_value(spec: ParamSpec, value: Any, lower: Sequence[float],
                upper: Sequence[float]) -> Any:
    """Coerce and fully validate one value (type, range, choices, goal); return the coerced value."""
    value = coerce_value(spec, value)
    if spec.kind is float and not math.isfinite(value):
        raise ParameterError(f"parameter {spec.name} = {value} is not a finite number")
    _check_range(spec, value)
    if spec.choices and value not in spec.choices:
        raise ParameterError(
            f"parameter {spec.name} = {value!r} is not one of: {', '.join(spec.choices)}")
    if spec.name == "goal_config":
        value = [float(v) for v in validate_goal_config(value, lower, upper)]
    if spec.name == "goal_position":
        value = list(validate_goal_position(value))
    return value


# --------------------------------------------------------------------------------------------
# rclpy wiring
# --------------------------------------------------------------------------------------------

def _overrides(node) -> Mapping[str, Parameter]:
    """Values given with ``--ros-args -p`` or a params file (rclpy keeps them on the node)."""
    return getattr(node, "_parameter_overrides", {}) or {}


def overridden_names(node) -> set[str]:
    """Names given with ``--ros-args -p`` or a params file (e.g. to tell a default goal from a
    chosen one)."""
    return set(_overrides(node))


def unknown_overrides(node) -> list[str]:
    """Names given with ``-p`` (or a params file) that the node has not declared (typos, or
    ``use_goal_sampling`` on the RRT* node): rclpy would ignore them silently."""
    return [name for name in _overrides(node) if not node.has_parameter(name)]


def declare_planner_parameters(node, variant: str, lower: Sequence[float],
                               upper: Sequence[float],
                               named_states: Mapping[str, Sequence[float]] | None = None
                               ) -> PlannerParams:
    """Declare the node's parameters (with descriptors) and return the validated snapshot.

    Command-line overrides are coerced and validated here first, so a wrong value gives one clear
    ``ParameterError`` instead of an rclpy exception. When ``goal_config`` is not given, the goal is
    the named state ``def_group_state``.
    """
    specs = param_specs(variant)
    overrides = _overrides(node)
    given: dict[str, Any] = {}
    for spec in specs:
        if spec.name in overrides:
            given[spec.name] = check_value(spec, overrides[spec.name].value, lower, upper)

    if given.get("goal_position") and "goal_config" in given:
        raise GoalPositionError(
            "give either goal_config (joints, rad) or goal_position (tool [x, y, z], m, frame world), "
            "not both")
    named_states = dict(named_states or {})
    preset = preset_values(given.get("planning_preset", LAB), lower, upper)
    for spec in specs:
        value = given.get(spec.name, preset.get(spec.name, spec.default))
        if spec.name == "goal_config" and "goal_config" not in given:
            state = given.get("def_group_state", spec_by_name(variant)["def_group_state"].default)
            if state in named_states:
                value = [float(v) for v in named_states[state]]
        if spec.name == "goal_position":
            # Unset is a value of its own (NOT_SET): ROS has no empty double array, and rclpy's
            # parameter services answer for an unset parameter only if it is dynamically typed.
            # The on-set callback still admits nothing but 3 numbers (or unset).
            descriptor = spec.descriptor()
            descriptor.dynamic_typing = True
            node.declare_parameter(spec.name, value or None, descriptor, ignore_override=True)
            continue
        # ignore_override: the (coerced) override is already in `value`.
        node.declare_parameter(spec.name, value, spec.descriptor(), ignore_override=True)
    return read_planner_params(node, variant)


def read_planner_params(node, variant: str = SAMPLING) -> PlannerParams:
    """Read the declared parameters into a :class:`PlannerParams`."""
    values: dict[str, Any] = {}
    names = {spec.name for spec in param_specs(variant)}
    for name in names:
        values[name] = node.get_parameter(name).value
    if variant == INFORMED:
        alias = bool(values.pop("use_goal_sampling"))
        values["use_goal_biased_sampling"] = bool(values["use_goal_biased_sampling"]) or alias
    values["goal_config"] = tuple(float(v) for v in values["goal_config"])
    values["goal_position"] = tuple(float(v) for v in (values["goal_position"] or ()))
    values["explicit"] = frozenset(overridden_names(node) | set(getattr(node, "explicit_parameters", ())))
    return PlannerParams(**values)


def default_params(variant: str = SAMPLING, **changes: Any) -> PlannerParams:
    """A node's parameters without ROS: its defaults with ``changes`` applied (and validated).

    For scripts and tests that run the planners the way a node would, e.g.
    ``default_params(use_goal_biased_sampling=True, rrts_goal_sample_rate=0.5)``.
    """
    specs = spec_by_name(variant)
    values = {name: spec.default for name, spec in specs.items()}
    values.update(preset_values(changes.get("planning_preset", LAB), [-math.pi] * 3, [math.pi] * 3))
    for name, value in changes.items():
        if name not in specs:
            raise ParameterError(f"unknown parameter {name!r}")
        values[name] = check_value(specs[name], value, [-math.pi] * 3, [math.pi] * 3)
    if variant == INFORMED:
        alias = bool(values.pop("use_goal_sampling"))  # popped first: `or` would skip it
        values["use_goal_biased_sampling"] = bool(values["use_goal_biased_sampling"]) or alias
    values["goal_config"] = tuple(float(v) for v in values["goal_config"])
    values["goal_position"] = tuple(float(v) for v in (values["goal_position"] or ()))
    values["explicit"] = frozenset(changes)
    return PlannerParams(**values)


def make_pre_set_callback(variant: str) -> Callable[[list[Parameter]], list[Parameter]]:
    """Pre-set callback: convert integers to doubles (``goal_config [1, 0, 1]``, ``rrts_expand_dist 1``).

    rclpy checks the declared type after this callback, so ``ros2 param set ... goal_config
    "[1, 0, 1]"`` is accepted instead of failing with a type error. Values that cannot be
    converted are passed through unchanged and refused by the type check or the on-set callback.
    """
    specs = spec_by_name(variant)

    def pre_set(parameters: list[Parameter]) -> list[Parameter]:
        result = []
        for parameter in parameters:
            spec = specs.get(parameter.name)
            if spec is not None and spec.kind in (float, int, list):
                try:
                    parameter = Parameter(parameter.name, value=coerce_value(spec, parameter.value))
                except ParameterError:
                    pass
            result.append(parameter)
        return result

    return pre_set


def validate_parameter_change(parameters: Iterable[Parameter], variant: str,
                              lower: Sequence[float], upper: Sequence[float]
                              ) -> SetParametersResult:
    """On-set callback body: accept the change or refuse it with a one-line reason."""
    specs = spec_by_name(variant)
    parameters = list(parameters)
    names = {p.name for p in parameters}
    if {"goal_config", "goal_position"} <= names:
        return SetParametersResult(successful=False, reason=(
            "set goal_config or goal_position, not both at once (the one set last is the goal)"))
    for parameter in parameters:
        spec = specs.get(parameter.name)
        if spec is None:
            continue
        try:
            check_value(spec, parameter.value, lower, upper)
        except ParameterError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
    return SetParametersResult(successful=True)
