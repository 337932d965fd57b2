"""The node shared by the two planners: inputs, planning attempts, log lines and outputs.

``sampling_based_planner`` (RRT*, node ``sampling_based_planner``) and ``informed_rrts_planner``
(Informed RRT*, node ``informed_rrt_star``) are both a :class:`PlannerNode` with a different
:class:`PlannerVariant`; the informed one also overrides the hooks that print its refinement lines and
the closing comparison block. The planning itself is the core's (no rclpy there): ``RRTStar`` /
``InformedRRTStar`` with the lab's parameters (``planning_preset`` lab, the default), ``RRT`` or
``RRTConnect`` (``planning_algorithm``), or with ``planning_preset:=auto`` the anytime planner of
``core.anytime`` (RRT-Connect's first path, simplified, refined by (Informed) RRT* seeded with it).

Data flow, one way::

    /joint_states (JointState) ──► start q, matched by joint name ─┐
    /obstacle_markers (MarkerArray, latched) ──► Scene ────────────┤
    goal_point (PointStamped) ──► goal_position ───────────────────┤
    parameters ──► PlannerParams (frozen) ─────────────────────────┴─► plan session
        attempt 1..max_planning_attempts, in a worker thread:
        RRTStar.solve(rrts_max_iter iterations [| planning_time] | cancel flag)
    ──► <ns>/jsp_path (JointTrajectory), <ns>/ee_path (nav_msgs/Path),
        planned_jsp_path_markers, ee_path_marker (MarkerArray)   all latched (transient_local)

Planning starts as soon as both inputs have arrived; while one is missing the node says which,
every ``input_timeout`` seconds, and keeps waiting. Each attempt's ``solve()`` runs in a worker
thread (:class:`PlanJob`), so the executor thread stays free while it plans: parameter services
answer, a change of a planning parameter (``goal_config``, ``rrts_*``, ...) cancels the running
attempt and starts a new plan from the current joint state, and Ctrl+C stops the search at its next
iteration (a :class:`~robot_3r_planners.core.termination.CancelFlag` in the termination condition)
and exits 0. Everything that touches ROS (logging the lab's lines, publishing) happens on the
executor thread; the worker only computes.

An attempt is bound by ``rrts_max_iter`` iterations, and by wall-clock time only when the user sets
``planning_time`` > 0: the lab's results then depend on the seed alone, never on the machine's load.

After success the node keeps running and holds the latched path (``exit_after_plan:=true``: exit 0
once the matched subscribers acknowledged it).

The goal is ``goal_config`` (joints) or ``goal_position`` (the tool's [x, y, z] in ``world``; every
collision-free branch of the closed-form IK becomes one member of a :class:`GoalRegion`, the
planner stops at the first it reaches and the log names the branches found, those in collision
and the one reached). goal_config's default (arm_ready) applies only when goal_position is not
given; both on the command line is an error (exit 2); at run time the goal set last wins, and a
PointStamped on ``goal_point`` (RViz's or Foxglove's "Publish Point") sets goal_position. A tool
goal that is unreachable or whose every branch collides ends the node with exit 2 when it was the
start-up goal, and is refused with a log line (the previous plan stays) when it came later.

A live scene: when /obstacle_markers changes (simple_obstacle_publisher's ``obstacle_updates``),
a running plan is cancelled and started again in the new scene, and a published path is checked
again: if it now collides, the node plans again from the current joint state; the log says why.

Log lines reproduce the lab's (lab5_facts.md §4.5/§4.6), e.g. ``Found a path on attempt 1!``,
``Waypoint: [0. 0. 0.]``, ``Num waypoints: 20``, ``Path cost: 3.827``,
``Goal configuration [1.38 1.91 0.51] is in collision!``.
"""

from __future__ import annotations

import math
import os
import threading
import time
from dataclasses import dataclass
from typing import Callable, Optional, Sequence

import numpy as np
from rclpy.duration import Duration
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)
from rclpy.task import Future
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Path
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from robot_3r_description import markers
from robot_3r_description.collision import ArmCollisionChecker
from robot_3r_description.ik import tool_ik
from robot_3r_description.model import load_robot
from robot_3r_description.motion import densify_path
from robot_3r_description.node_main import NodeArgumentParser, run_node
from robot_3r_planners import conversions, params as planner_params, path_markers
from robot_3r_planners.arm_problem import arm_primitives
from robot_3r_planners.core.planner import PlanningAttempts
from robot_3r_planners.core.problem import GoalRegion, PlanningProblem
from robot_3r_planners.core.result import PlanResult
from robot_3r_planners.core.anytime import AnytimeInformedRRTStar, AnytimeRRTStar, AnytimeSettings
from robot_3r_planners.core.rrt import RRT, RRTSettings
from robot_3r_planners.core.rrt_connect import RRTConnect, RRTConnectSettings
from robot_3r_planners.core.rrt_star import InformedRRTStar, RRTStar, RRTStarSettings
from robot_3r_planners.core.termination import (CancelFlag, Termination, any_of, cancel_flag,
                                                 iteration_limit, time_limit)
from robot_3r_planners.params import ParameterError, PlannerParams, format_vector

__all__ = [
    "LATCHED_QOS",
    "PlannerVariant",
    "SAMPLING_VARIANT",
    "INFORMED_VARIANT",
    "PlannerNode",
    "PlanJob",
    "explain_no_path",
    "rrt_star_settings",
    "make_sampling_planner",
    "run_planner_node",
    "EXIT_OK",
    "EXIT_PLANNING_FAILED",
    "EXIT_USAGE",
]

EXIT_OK = 0
EXIT_PLANNING_FAILED = 1
EXIT_USAGE = 2

#: Latched topics: a late subscriber (RViz, a recorder, the trajectory node) still gets the last one.
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: Step (rad) at which the joint-space path is sampled for the end-effector curve.
EE_PATH_STEP = 0.02
#: Period (s) of the planning timer and of the marker re-publication (the lab re-published at 1 Hz,
#: which RViz displays with the default volatile durability need).
TICK_PERIOD = 0.05
MARKER_PERIOD = 1.0
#: exit_after_plan: stay at least EXIT_LINGER_MIN s after publishing and EXIT_DISCOVERY_MIN s after
#: the node started (DDS discovery of subscribers that were already running: a plan can finish
#: before they are matched), and at most EXIT_ACK_TIMEOUT s after publishing waiting for every
#: subscription the ROS graph knows to be matched and to acknowledge the latched messages.
EXIT_LINGER_MIN = 1.0
EXIT_DISCOVERY_MIN = 3.0
EXIT_ACK_TIMEOUT = 5.0
#: How long Ctrl+C waits for the worker to leave solve() (one iteration takes milliseconds).
CANCEL_JOIN_TIMEOUT = 1.0

#: TEST HOOK, not a user setting: seconds of sleep added to every batched call of the collision
#: checker (``valid`` / ``valid_two``), to reproduce a slow or heavily loaded machine in tests
#: (tests/test_planner_node_lifecycle.py). The real checker still does all its work, only later.
TEST_CHECK_DELAY_ENV = "ROBOT_3R_TEST_CHECK_DELAY"


@dataclass(frozen=True)
class PlannerVariant:
    """What differs between the two planner nodes besides their hooks."""

    params_variant: str
    node_name: str
    executable: str
    topic_ns: str
    label: str
    ee_color: tuple


SAMPLING_VARIANT = PlannerVariant(planner_params.SAMPLING, "sampling_based_planner",
                                  "sampling_based_planner", "smpb_planner", "RRT*",
                                  path_markers.RRT_STAR_EE_COLOR)
INFORMED_VARIANT = PlannerVariant(planner_params.INFORMED, "informed_rrt_star",
                                  "informed_rrts_planner", "inf_smpb_planner", "Informed RRT*",
                                  path_markers.INFORMED_EE_COLOR)


def _show_value(value, name: str) -> str:
    """A parameter value for a log line: goal_config as a vector, floats to 4 significant digits."""
    if name in ("goal_config", "goal_position"):
        return format_vector(value, 4)
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def explain_no_path(params: PlannerParams, c_min: float, result: PlanResult) -> str:
    """Why an attempt ended without a path, in terms of the parameters (one line); a lab run's line
    ends with the remedy that needs no tuning, ``planning_preset:=auto``."""
    reason = _no_path_reason(params, c_min, result)
    if params.planning_preset == planner_params.LAB:
        reason += (" Or use planning_preset:=auto (RRT-Connect first path, settings derived from the "
                   "problem, refinement until planning_time).")
    return reason


def _no_path_reason(params: PlannerParams, c_min: float, result: PlanResult) -> str:
    eta = params.rrts_expand_dist
    resolution = params.rrts_path_resolution
    if params.planning_time > 0 and result.iterations < params.rrts_max_iter:
        return (f"planning_time {params.planning_time:.3g} s ran out after {result.iterations} "
                f"iterations ({result.graph_states} tree nodes) before a node connected to the "
                f"goal (rrts_max_iter = {params.rrts_max_iter}; planning_time:=0 removes the "
                f"limit).")
    if eta < resolution:
        needed = int(math.ceil(c_min / eta))
        return (f"rrts_expand_dist {eta:.3f} rad is below rrts_path_resolution {resolution:.3f} "
                f"rad: the tree grows at most {eta:.3f} rad per iteration and only a node within "
                f"{eta:.3f} rad of the goal may connect to it, so the goal {c_min:.3f} rad away "
                f"needs at least {needed} iterations that all extend straight toward it "
                f"({result.iterations} iterations ran, {result.graph_states} tree nodes). Use "
                f"rrts_expand_dist >= rrts_path_resolution (recommended 0.1 - 0.5 rad).")
    if params.use_goal_biased_sampling and params.rrts_goal_sample_rate >= 1.0:
        return (f"with rrts_goal_sample_rate 1.0 every sample lies near the goal, so the tree "
                f"only grows straight toward it and cannot go around the obstacles in the way "
                f"({result.iterations} iterations, {result.graph_states} tree nodes).")
    return (f"no tree node connected to the goal within rrts_max_iter = {params.rrts_max_iter} "
            f"iterations ({result.graph_states} tree nodes); try more iterations, goal-biased "
            f"sampling or another random_seed.")


def rrt_star_settings(params: PlannerParams) -> RRTStarSettings:
    """The core's RRT* settings for a node's parameters (the lab's names → the core's).

    Every setting whose core default is derived from the problem is given explicitly, so the
    nodes keep the lab's planner (η, γ rule, sampling of the whole box)."""
    return RRTStarSettings(
        expand_dist=params.rrts_expand_dist,
        radius_rule="lab",  # r = min(rrts_connect_circle_dist * (ln n / n)^(1/d), expand_dist)
        connect_circle_dist=float(params.rrts_connect_circle_dist),
        use_goal_biased_sampling=params.use_goal_biased_sampling,
        goal_sample_rate=params.rrts_goal_sample_rate,
        goal_noise_sigma=params.goal_noise_sigma,
        search_until_max_iter=params.rrts_search_until_max_iter,
        # Off by default: the lab's planner grows the tree even when the straight start-goal line
        # is free, or the manual's experiments (epsilon, expand distance) would all give 2 waypoints.
        connect_start_to_goal=params.connect_start_to_goal,
        sample_free=False,  # q_rand from the whole box, as the lab's planner draws it
    )


def auto_refine_settings(params: PlannerParams) -> RRTStarSettings:
    """The RRT* refinement settings of ``planning_preset:=auto``: the core's problem-derived rules
    (gamma radius from the space's measure, free-space sample batches) with the node's values of
    the parameters the preset sets; a given ``rrts_connect_circle_dist`` selects the lab's radius."""
    lab_radius = "rrts_connect_circle_dist" in params.explicit
    return RRTStarSettings(
        expand_dist=params.rrts_expand_dist,
        radius_rule="lab" if lab_radius else "gamma",
        connect_circle_dist=float(params.rrts_connect_circle_dist),
        use_goal_biased_sampling=params.use_goal_biased_sampling,
        goal_sample_rate=params.rrts_goal_sample_rate,
        goal_noise_sigma=params.goal_noise_sigma,
        search_until_max_iter=params.rrts_search_until_max_iter,
        connect_start_to_goal=params.connect_start_to_goal,
    )


def make_sampling_planner(start, goal, lower, upper, primitives, params: PlannerParams,
                          rng: np.random.Generator, informed: bool = False,
                          goal_region: Optional[GoalRegion] = None):
    """The planner for one start/goal query: RRT* (``planning_algorithm`` rrt_star), plain RRT
    (rrt), RRT-Connect (rrt_connect), or with ``informed`` the core's Informed RRT* preset (RRT* +
    direct ellipsoid sampling + pruning). With ``planning_preset`` auto, rrt_star and the informed
    node run the core's anytime planner instead: RRT-Connect's first path, simplified, then
    refined by (Informed) RRT* seeded with it (:mod:`robot_3r_planners.core.anytime`). With
    ``goal_region`` (e.g. the IK branches of a tool goal) the goal is that set."""
    if goal_region is not None:
        problem = PlanningProblem.with_goal_region(start, goal_region, lower, upper)
    else:
        problem = PlanningProblem(start=start, goal=goal, lower=lower, upper=upper)
    auto = params.planning_preset == planner_params.AUTO
    if auto and (informed or params.planning_algorithm == "rrt_star"):
        cls = AnytimeInformedRRTStar if informed else AnytimeRRTStar
        return cls(problem, primitives, AnytimeSettings(expand_dist=params.rrts_expand_dist,
                                                        refine=auto_refine_settings(params)), rng=rng)
    if params.planning_algorithm == "rrt_connect" and not informed:
        return RRTConnect(problem, primitives, RRTConnectSettings(
            expand_dist=params.rrts_expand_dist, connect_start_to_goal=params.connect_start_to_goal), rng=rng)
    if informed:
        return InformedRRTStar(problem, primitives, rrt_star_settings(params), rng=rng,
                               search_until_max_iter=params.rrts_search_until_max_iter)
    if params.planning_algorithm == "rrt":
        settings = RRTSettings(expand_dist=params.rrts_expand_dist,
                               use_goal_biased_sampling=params.use_goal_biased_sampling,
                               goal_sample_rate=params.rrts_goal_sample_rate,
                               goal_noise_sigma=params.goal_noise_sigma,
                               connect_start_to_goal=params.connect_start_to_goal)
        return RRT(problem, primitives, settings, rng=rng)
    return RRTStar(problem, primitives, rrt_star_settings(params), rng=rng)


@dataclass
class PlanSession:
    """One planning request: the inputs frozen at its start, and what the attempts produced."""

    params: PlannerParams
    start: np.ndarray
    goal: np.ndarray
    primitives: object
    rng: np.random.Generator
    checker: Optional[ArmCollisionChecker] = None
    planner: Optional[RRTStar] = None
    best_stamp: object = None  # node-clock time (builtin_interfaces/Time) the best path was found
    first_path: Optional[np.ndarray] = None
    goal_region: Optional[GoalRegion] = None  # the IK branches of a tool goal (goal = nearest one)
    #: the core's attempt policy (max_planning_attempts, stop_if_plan_found, c_min)
    attempts: Optional[PlanningAttempts] = None

    def __post_init__(self):
        if self.attempts is None:
            self.attempts = PlanningAttempts(self.params.max_planning_attempts,
                                             self.params.stop_if_plan_found, self.c_min)

    @property
    def c_min(self) -> float:
        return float(np.linalg.norm(self.goal - self.start))

    @property
    def max_attempts(self) -> int:
        return self.attempts.max_attempts

    @property
    def attempt(self) -> int:
        return self.attempts.attempt

    @property
    def results(self) -> list:
        return self.attempts.results

    @property
    def first(self) -> Optional[PlanResult]:
        return self.attempts.first

    @property
    def best(self) -> Optional[PlanResult]:
        return self.attempts.best


class PlanJob:
    """One attempt's ``planner.solve(termination)`` in a worker thread.

    The worker only computes: it never logs or publishes, so a Ctrl+C that shuts ROS down while it
    runs cannot make it touch a dead context. The executor thread starts the job, polls
    :meth:`done` and reads :attr:`result` (or :attr:`error`). :meth:`cancel` trips the
    :class:`CancelFlag` that is part of the termination condition, so the search ends at its next
    iteration.
    """

    def __init__(self, session: "PlanSession", planner, termination: Termination):
        self.session = session
        self.planner = planner
        self.flag: CancelFlag = cancel_flag()
        self.termination = any_of(termination, self.flag)
        self.result: Optional[PlanResult] = None
        self.error: Optional[BaseException] = None
        self._thread = threading.Thread(target=self._run, name="planning", daemon=True)

    def start(self) -> "PlanJob":
        self._thread.start()
        return self

    def _run(self) -> None:
        try:
            self.result = self.planner.solve(self.termination)
        except Exception as exc:  # reported by the executor thread
            self.error = exc

    def done(self) -> bool:
        return not self._thread.is_alive()

    @property
    def cancelled(self) -> bool:
        return self.flag.cancelled

    def cancel(self, timeout: float = 0.0) -> bool:
        """Ask the search to stop; wait up to ``timeout`` s for it. True once the worker is done."""
        self.flag.cancel()
        self._thread.join(timeout)
        return self.done()


class _SlowedChecker(ArmCollisionChecker):
    """TEST HOOK (see TEST_CHECK_DELAY_ENV): the real checker, ``delay`` s slower per call."""

    def __init__(self, *args, delay: float, **kwargs):
        super().__init__(*args, **kwargs)
        self.delay = delay

    def valid(self, qs, clearance=None):
        time.sleep(self.delay)
        return super().valid(qs, clearance)

    def valid_two(self, qs, clearance, clearance_hi, self_extra=0.0):
        time.sleep(self.delay)
        return super().valid_two(qs, clearance, clearance_hi, self_extra)


def _test_check_delay() -> float:
    """The TEST HOOK's delay in seconds (0 when unset or unusable)."""
    try:
        delay = float(os.environ.get(TEST_CHECK_DELAY_ENV, "0") or 0)
    except ValueError:
        return 0.0
    return delay if math.isfinite(delay) and delay > 0 else 0.0


class PlannerNode(Node):
    """Sampling-based joint-space planner node (RRT*); see the module docstring."""

    def __init__(self, variant: PlannerVariant = SAMPLING_VARIANT, **node_kwargs):
        super().__init__(variant.node_name, **node_kwargs)
        self.variant = variant
        self.get_logger().info(f"Initializing {variant.node_name} node...")
        self.robot = load_robot()
        #: parameters set at run time (with the command line's: PlannerParams.explicit)
        self.explicit_parameters: set = set()
        self.params = planner_params.declare_planner_parameters(
            self, variant.params_variant, self.robot.lower, self.robot.upper,
            self.robot.named_states)
        for name in sorted(planner_params.unknown_overrides(self)):
            self.get_logger().warning(
                f"Parameter {name} given on the command line is not a parameter of "
                f"{variant.node_name} and is ignored (see {variant.executable} --help).")
        # the goal is "the default" until the user gives one (command line or at run time)
        self._goal_given = "goal_config" in planner_params.overridden_names(self)
        #: the tool goal (goal_position) if it is the goal, else None (goal_config is)
        self._tool_goal: Optional[np.ndarray] = (np.array(self.params.goal_position)
                                                 if self.params.goal_position else None)
        self._tool_goal_at_start = self._tool_goal is not None  # refusing it exits 2
        self.add_pre_set_parameters_callback(
            planner_params.make_pre_set_callback(variant.params_variant))
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)

        #: resolves with the exit code when the node decides to stop (planning failure)
        self.finished = Future()
        self._start_q: Optional[np.ndarray] = None
        self._scene = None
        self._scene_size = -1
        self._joint_state_problem = ""
        self._waiting_since = self.get_clock().now()
        self._replan_requested = True
        self._session: Optional[PlanSession] = None
        self._job: Optional[PlanJob] = None
        self._published_path: Optional[np.ndarray] = None
        self._published_stamp = None
        self._marker_arrays: dict = {}
        self._exit_started: Optional[float] = None  # monotonic time exit_after_plan began waiting
        self._created = time.monotonic()

        ns = variant.topic_ns
        self.path_pub = self.create_publisher(JointTrajectory, f"{ns}/jsp_path", LATCHED_QOS)
        self.ee_path_pub = self.create_publisher(Path, f"{ns}/ee_path", LATCHED_QOS)
        self.waypoint_marker_pub = self.create_publisher(
            MarkerArray, "planned_jsp_path_markers", LATCHED_QOS)
        self.ee_marker_pub = self.create_publisher(MarkerArray, "ee_path_marker", LATCHED_QOS)
        self.tool_goal_marker_pub = self.create_publisher(MarkerArray, "tool_goal_marker", LATCHED_QOS)
        self.goal_point_sub = self.create_subscription(PointStamped, "goal_point",
                                                       self._on_goal_point, 10)

        self.joint_state_sub = self.create_subscription(
            JointState, "joint_states", self._on_joint_state, 10)
        self.scene_sub = self.create_subscription(
            MarkerArray, "obstacle_markers", self._on_obstacle_markers, LATCHED_QOS,
            event_callbacks=SubscriptionEventCallbacks(incompatible_qos=self._on_incompatible_qos))

        self.create_timer(TICK_PERIOD, self._tick)
        self.create_timer(MARKER_PERIOD, self._republish_markers)
        if self.params.verbose:
            self.get_logger().info(f"Random seed set to: {self.params.random_seed}")
        if _test_check_delay() > 0:
            self.get_logger().warning(
                f"TEST HOOK {TEST_CHECK_DELAY_ENV}={_test_check_delay():.3g}: every collision "
                "check sleeps that long (emulates a slow machine; unset it for real use).")

    # ------------------------------------------------------------------------------ inputs
    def _on_joint_state(self, msg: JointState) -> None:
        try:
            self._start_q = conversions.joint_state_to_q(msg, self.robot.joint_names)
            self._joint_state_problem = ""
        except conversions.MissingJointsError as exc:
            if str(exc) != self._joint_state_problem:
                self._joint_state_problem = str(exc)
                self.get_logger().warning(f"Ignoring a joint state: {exc}")

    def _on_obstacle_markers(self, msg: MarkerArray) -> None:
        try:
            scene = markers.scene_from_marker_array(msg)
        except ValueError as exc:
            self.get_logger().warning(f"Ignoring /obstacle_markers: {exc}")
            return
        old, self._scene = self._scene, scene
        change = markers.describe_scene_change(old, scene) if old is not None else ""
        if change:
            self._on_scene_changed(change)
        if len(scene) != self._scene_size:
            self._scene_size = len(scene)
            if self.params.verbose:
                self.get_logger().info(f"Received {len(scene)} obstacles.")

    def _on_scene_changed(self, change: str) -> None:
        """Replan when the scene changed under a pending plan, or under a published path that now
        collides (MoveIt's planning scene monitor does the same for its plans)."""
        log = self.get_logger()
        pending = self._session is not None or (self._job is not None and not self._job.done())
        if pending:
            if self._job is not None:
                self._job.cancel()  # the worker stops at its next iteration; its result is dropped
            self._session = None
            self._replan_requested = True
            log.info(f"Scene changed ({change}) while planning: cancelling the running plan and "
                     "planning again in the new scene.")
            return
        if self._published_path is None or self._replan_requested or self.finished.done() \
                or self._exit_started is not None:
            return
        params = self.params
        if not params.check_collision:
            log.info(f"Scene changed ({change}); check_collision is false: keeping the published path.")
            return
        checker = self.build_checker(params)
        primitives = self.build_primitives(params, checker)
        path = self._published_path
        ok = (primitives.motions_valid(path[:-1], path[1:]) if len(path) > 1
              else np.array([primitives.is_valid(path[0])]))
        if np.all(ok):
            log.info(f"Scene changed ({change}): the published path is still collision-free; keeping it.")
            return
        k = int(np.argmin(ok))
        steps = int(math.ceil(float(np.max(np.abs(path[k + 1] - path[k]))) / params.rrts_path_resolution)) + 1
        edge = np.linspace(path[k], path[k + 1], max(steps, 2))
        q = edge[int(np.argmin(checker.valid(edge)))]
        log.warning(f"Scene changed ({change}): the published path now collides between waypoints "
                    f"{k} and {k + 1}, at {format_vector(q, 3)} ({checker.why_invalid(q)}); planning "
                    "again from the current joint state.")
        self._replan_requested = True
        self._waiting_since = self.get_clock().now()

    def _on_goal_point(self, msg: PointStamped) -> None:
        """A clicked point (RViz/Foxglove "Publish Point"): the new tool goal, via goal_position."""
        log, topic = self.get_logger(), self.goal_point_sub.topic_name
        frame = msg.header.frame_id.lstrip("/") or markers.WORLD_FRAME
        if frame != markers.WORLD_FRAME:
            log.warning(f"Ignoring a point on {topic} in frame {frame!r}: tool goals are in frame "
                        f"{markers.WORLD_FRAME!r} (set the viewer's fixed frame to world).")
            return
        point = [msg.point.x, msg.point.y, msg.point.z]
        try:
            value = planner_params.validate_goal_position(point)
        except planner_params.ParameterError as exc:
            log.warning(f"Refusing the point on {topic}: {exc}")
            return
        log.info(f"Goal point on {topic}: {format_vector(value, 4)} m (frame world)")
        result = self.set_parameters([Parameter("goal_position", value=list(value))])[0]
        if not result.successful:
            log.warning(f"Refusing the point on {topic}: {result.reason}")

    def _on_incompatible_qos(self, info) -> None:
        self.get_logger().warning(
            "An /obstacle_markers publisher offers incompatible QoS: the planner subscribes with "
            "transient_local (latched) durability, so the publisher must offer transient_local "
            "too.")

    def _missing_inputs(self) -> list[str]:
        missing = []
        if self._start_q is None:
            hint = f" ({self._joint_state_problem})" if self._joint_state_problem else \
                " (start robot_3r_sim or robot_3r_bringup)"
            missing.append(f"{self.joint_state_sub.topic_name}: no joint state yet{hint}")
        if self._scene is None:
            missing.append(f"{self.scene_sub.topic_name}: no obstacle scene yet (start "
                           "simple_obstacle_publisher or robot_3r_bringup)")
        return missing

    # ------------------------------------------------------------------------------ parameters
    def _on_set_parameters(self, parameters: list[Parameter]):
        return planner_params.validate_parameter_change(
            parameters, self.variant.params_variant, self.robot.lower, self.robot.upper)

    def _after_set_parameters(self, parameters: list[Parameter]) -> None:
        names = {p.name for p in parameters}
        self.explicit_parameters |= names - planner_params.STATUS_PARAMETERS
        self.params = planner_params.read_planner_params(self, self.variant.params_variant)
        if "goal_config" in names:
            self._goal_given = True
            self._tool_goal, self._tool_goal_at_start = None, False
        if "goal_position" in names:
            self._tool_goal = np.array(self.params.goal_position) if self.params.goal_position else None
            self._tool_goal_at_start = False
        changed = sorted(names & planner_params.PLANNING_PARAMETERS)
        if changed:
            shown = ", ".join(f"{p.name}={_show_value(p.value, p.name)}"
                              for p in parameters if p.name in changed)
            if self._job is not None and not self._job.done():
                self._job.cancel()  # the worker stops at its next iteration; _tick then replans
                self.get_logger().info(f"Parameters changed ({shown}): cancelling the running "
                                       "plan and planning again.")
            else:
                self.get_logger().info(f"Parameters changed ({shown}): planning again.")
            self._session = None
            self._replan_requested = True
            self._waiting_since = self.get_clock().now()
        elif names & planner_params.DISPLAY_PARAMETERS and self._published_path is not None:
            self.publish_path(self._published_path, self._published_stamp)

    def _set_status(self, proximity_alert: bool, start_goal_collision: str) -> None:
        self.set_parameters([Parameter("proximity_alert", value=bool(proximity_alert)),
                             Parameter("start_goal_collision", value=start_goal_collision)])

    # ------------------------------------------------------------------------------ planning
    def _tick(self) -> None:
        """Executor-thread state machine: collect a finished attempt, start the next one, wait
        for inputs, or (exit_after_plan) wait for the subscribers before exiting."""
        if self.finished.done() or not self.context.ok():
            return
        if self._job is not None:
            if not self._job.done():
                return
            job, self._job = self._job, None
            if not job.cancelled and job.session is self._session:
                self._finish_attempt(job)
            return  # a cancelled attempt's result is dropped; the next tick replans
        if self._exit_started is not None:
            self._check_exit()
            return
        if self._session is not None:
            self._start_attempt(self._session)
            return
        if not self._replan_requested:
            return
        missing = self._missing_inputs()
        if missing:
            waited = (self.get_clock().now() - self._waiting_since).nanoseconds * 1e-9
            if waited >= self.params.input_timeout:
                for item in missing:
                    self.get_logger().warning(
                        f"Still waiting after {self.params.input_timeout:g} s for {item}; "
                        "planning starts once it arrives.")
                self._waiting_since = self.get_clock().now()
            return
        self._replan_requested = False
        self._begin_session()

    def cancel_planning(self, timeout: float = CANCEL_JOIN_TIMEOUT) -> bool:
        """Stop a running attempt (Ctrl+C, shutdown); True once no worker is left running."""
        job, self._job = self._job, None
        self._session = None
        return job is None or job.cancel(timeout)

    def build_checker(self, params: PlannerParams) -> Optional[ArmCollisionChecker]:
        """The arm's collision checker in the current scene (None with check_collision off)."""
        if not params.check_collision:
            return None
        delay = _test_check_delay()
        if delay > 0:
            return _SlowedChecker(self._scene, self.robot, clearance=params.clearance,
                                  self_collision=True, delay=delay)
        return ArmCollisionChecker(self._scene, self.robot, clearance=params.clearance,
                                   self_collision=True)

    def build_primitives(self, params: PlannerParams, checker: Optional[ArmCollisionChecker]):
        """Validity callbacks of the arm over ``checker`` (joint limits only without one)."""
        return arm_primitives(checker, params.rrts_path_resolution, self.robot)

    @staticmethod
    def _collision_report(q: np.ndarray, checker: Optional[ArmCollisionChecker],
                          clearance: float) -> tuple[str, bool]:
        """(why q is invalid, whether it is only too close: 0 <= distance < min_obs_dist)."""
        if checker is None:
            return "", False
        distance = checker.clearance(q)
        return checker.why_invalid(q), bool(0.0 <= distance < clearance)

    def _begin_session(self) -> None:
        params = self.params = planner_params.read_planner_params(self, self.variant.params_variant)
        log = self.get_logger()
        start = np.array(self._start_q, dtype=float)
        goal = params.goal
        if params.verbose:
            log.info(f"Planning to goal configuration: {format_vector(goal, 3)} using "
                     f"{params.planning_algorithm} algorithm.")
            log.info(f"Start configuration (from {self.joint_state_sub.topic_name}): "
                     f"{format_vector(start, 3)}; {len(self._scene)} obstacles.")
        self._warn_about_settings(params)
        if params.planning_preset == planner_params.AUTO:
            log.info(self._auto_preset_line(params))
        checker = self.build_checker(params)
        primitives = self.build_primitives(params, checker)
        region = None
        if self._tool_goal is not None:
            region = self._tool_goal_region(params, checker)
            if region is None:
                return
            goal = PlanningProblem.with_goal_region(start, region, self.robot.lower,
                                                    self.robot.upper).goal
        session = PlanSession(params=params, start=start, goal=goal, primitives=primitives,
                              rng=np.random.default_rng(params.random_seed), checker=checker,
                              goal_region=region)
        checks = (("Start", start),) if region is not None else (("Start", start), ("Goal", goal))
        for which, q in checks:
            if not primitives.is_valid(q):
                log.warning(f"{which} configuration {format_vector(q, 3)} is in collision!")
                reason, too_close = self._collision_report(q, checker, params.clearance)
                if reason:
                    log.warning(f"  {reason}")
                if which == "Goal" and not self._goal_given:
                    log.warning(
                        f"The default goal (def_group_state {params.def_group_state}, "
                        f"{format_vector(goal, 4)}) is in collision in this scene "
                        f"({len(self._scene)} obstacles on {self.scene_sub.topic_name}); give "
                        f"another goal with --ros-args -p goal_config:=\"[j1, j2, j3]\" (radians), "
                        f"or at run time: robot_3r_param set {self.get_fully_qualified_name()} "
                        f"goal_config \"[j1, j2, j3]\".")
                log.error(f"Could not find a path. {which} configuration in collision.")
                self._set_status(too_close, which.lower())
                self._planning_failed(session, permanent=True)
                return
        self._set_status(False, "")
        self._session = session

    def _tool_goal_region(self, params: PlannerParams,
                          checker: Optional[ArmCollisionChecker]) -> Optional[GoalRegion]:
        """The collision-free IK branches of the tool goal as a GoalRegion, logging the branches
        found, left out and in collision; None (refused, logged) when no branch is usable."""
        log = self.get_logger()
        target = self._tool_goal
        shown = format_vector(target, 4)
        ik = tool_ik(target)
        if not ik.reachable:
            return self._refuse_tool_goal(f"Goal position {shown} m is unreachable: {ik.reason}")
        configurations = ik.configurations
        free = (checker.valid(configurations) if checker is not None
                else np.ones(len(configurations), bool))
        found = ", ".join(f"{b} {format_vector(q, 3)}" for b, q in zip(ik.branches, configurations))
        log.info(f"Goal position {shown} m (frame world): {len(configurations)} IK branch(es) "
                 f"found: {found}" + (f" ({ik.singular})" if ik.singular else ""))
        for branch, why in ik.rejected:
            log.info(f"  IK branch {branch} left out: {why}")
        colliding = [f"{b} ({checker.why_invalid(q)})"
                     for b, q, ok in zip(ik.branches, configurations, free) if not ok]
        if colliding:
            log.warning(f"IK branches in collision: {'; '.join(colliding)}")
        if not np.any(free):
            inside = [b.label for b in self._scene.boxes
                      if np.all(np.abs(target - b.center) <= b.half_size)]
            why = (f"it lies inside {inside[0]}" if inside
                   else f"every one of its {len(configurations)} IK branches is in collision")
            return self._refuse_tool_goal(f"Goal position {shown} m is unusable: {why}.")
        names = tuple(b for b, ok in zip(ik.branches, free) if ok)
        log.info(f"Planning to {len(names)} collision-free IK branch(es): {', '.join(names)}")
        stamp = self.get_clock().now().to_msg()
        self.tool_goal_marker_pub.publish(markers.tool_goal_marker(target, stamp))
        return GoalRegion(configurations[free], names)

    def _refuse_tool_goal(self, message: str) -> None:
        """Log why a tool goal cannot be planned to: exit 2 for the start-up goal, else keep
        running with the previous plan."""
        log = self.get_logger()
        log.error(message)
        if self._tool_goal_at_start:
            self.finished.set_result(EXIT_USAGE)
        else:
            log.error("Refusing this goal; the previous plan (if any) stays published. Give "
                      "another goal_position or point on goal_point.")
        return None

    def _warn_about_settings(self, params: PlannerParams) -> None:
        log = self.get_logger()
        if not params.check_collision:
            log.warning("check_collision set to False: planning without collision checks, so "
                        "the path may pass through obstacles.")
        if params.use_goal_biased_sampling and params.rrts_goal_sample_rate >= 1.0:
            log.warning("rrts_goal_sample_rate is 1.0: every sample is drawn near the goal and "
                        "none explores the rest of the joint space (epsilon = 1 is not "
                        "recommended; the path is found only if the way to the goal is clear).")
        if params.rrts_expand_dist < params.rrts_path_resolution:
            log.warning(f"rrts_expand_dist {params.rrts_expand_dist:.4g} rad is below "
                        f"rrts_path_resolution {params.rrts_path_resolution:.4g} rad: the tree "
                        "grows in tiny steps and a path is unlikely to be found.")

    def _auto_preset_line(self, params: PlannerParams) -> str:
        """What planning_preset:=auto runs, with the values in use."""
        limit = (f"until planning_time {params.planning_time:g} s" if params.planning_time > 0
                 else f"for rrts_max_iter {params.rrts_max_iter} iterations")
        if self.variant.params_variant == planner_params.SAMPLING and params.planning_algorithm != "rrt_star":
            what = f"{params.planning_algorithm} {limit}"
        else:
            refine = "Informed RRT*" if self.variant.params_variant == planner_params.INFORMED else "RRT*"
            what = f"RRT-Connect first path, simplified, then {refine} refinement {limit}"
        return (f"planning_preset auto: {what} (rrts_expand_dist {params.rrts_expand_dist:.4g} rad, "
                f"goal bias {params.rrts_goal_sample_rate:g}, random_seed {params.random_seed}).")

    def make_planner(self, session: PlanSession):
        """The planner of the next attempt (here: a fresh tree for every attempt)."""
        return make_sampling_planner(session.start, session.goal, self.robot.lower,
                                     self.robot.upper, session.primitives, session.params,
                                     session.rng, informed=False, goal_region=session.goal_region)

    @staticmethod
    def _termination(params: PlannerParams) -> Termination:
        """rrts_max_iter iterations, and planning_time seconds only when the user set one.

        Iterations alone bind the lab's runs, so that a seed gives the same path on any machine
        (a wall-clock limit would cut a slow machine's search short). :class:`PlanJob` adds the
        cancel flag (Ctrl+C, a new request).
        """
        if params.planning_time > 0:
            return any_of(iteration_limit(params.rrts_max_iter), time_limit(params.planning_time))
        return iteration_limit(params.rrts_max_iter)

    def _start_attempt(self, session: PlanSession) -> None:
        session.attempts.begin()
        self.get_logger().info(f"Planning attempt {session.attempt}/{session.max_attempts}")
        session.planner = self.make_planner(session)
        self._job = PlanJob(session, session.planner, self._termination(session.params)).start()

    def _finish_attempt(self, job: PlanJob) -> None:
        session, params, log = job.session, job.session.params, self.get_logger()
        if job.error is not None:
            log.error(f"Planning attempt {session.attempt} raised "
                      f"{type(job.error).__name__}: {job.error}")
            self._planning_failed(session, permanent=True)
            return
        result = job.result
        improved = session.attempts.record(result)
        if params.verbose:
            log.info(f"Iteration {result.iterations}, number of nodes in tree: "
                     f"{result.graph_states}")
        if params.rrts_search_until_max_iter and result.iterations >= params.rrts_max_iter:
            log.info(f"Reached max iteration of {params.rrts_max_iter}")
        if result.solved:
            if session.first is result:
                session.first_path = np.array(result.path)
            if improved:
                session.best_stamp = self.get_clock().now().to_msg()
            self.on_attempt_solved(session, result, improved)
            if session.goal_region is not None and improved:
                log.info(f"Chosen IK branch: {result.goal_name} {format_vector(result.path[-1], 3)}"
                         f" (cost {result.cost:.3f})")
        else:
            self.on_attempt_failed(session, result)
        if params.print_metrics:  # after the lab's lines, so they read as in the manual
            log.info(f"Planning metrics: {result.iterations} iterations, {result.graph_states} "
                     f"tree nodes, {result.rewires} rewires, {result.state_checks} "
                     f"configurations collision-checked, {result.time:.3f} s")
        if session is not self._session:  # a hook ended or replaced the session
            return
        optimal = session.attempts.optimal
        if optimal and session.attempt < session.max_attempts and not params.stop_if_plan_found:
            # the straight line (e.g. connect_start_to_goal) is the shortest path there is
            log.info(f"Path cost {session.best.cost:.3f} equals the straight-line lower bound "
                     f"c_min = {session.c_min:.3f}: no further attempt can improve it.")
        if session.attempts.done:
            self._session = None
            if session.best is None:
                self._planning_failed(session, permanent=False)
            else:
                self.on_session_complete(session)
                if params.exit_after_plan:
                    self._begin_exit()

    # -- hooks (the informed node overrides these) ------------------------------------------
    def on_attempt_solved(self, session: PlanSession, result: PlanResult, improved: bool) -> None:
        """RRT*: print the lab's success block and publish whenever the path got better."""
        log = self.get_logger()
        log.info(f"Found a path on attempt {session.attempt}!")
        for q in result.path:
            log.info(f"Waypoint: {format_vector(q, 2)}")
        log.info(f"Num waypoints: {len(result.path)}")
        log.info(f"Path cost: {result.cost:.3f}")
        if improved:
            self.publish_path(result.path, session.best_stamp)

    def on_attempt_failed(self, session: PlanSession, result: PlanResult) -> None:
        log = self.get_logger()
        log.warning(f"Could not find a path (attempt {session.attempt}/{session.max_attempts})")
        log.warning(f"  {explain_no_path(session.params, session.c_min, result)}")

    def on_session_complete(self, session: PlanSession) -> None:
        """Called once a session has its final path (already published by the RRT* hook)."""
        if session.max_attempts > 1 and not session.params.stop_if_plan_found:
            best = session.best
            self.get_logger().info(
                f"Best path of {session.attempt} attempts: {best.num_waypoints} waypoints, "
                f"cost {best.cost:.3f}")

    # ------------------------------------------------------------------------------ failure
    def _planning_failed(self, session: PlanSession, permanent: bool) -> None:
        log = self.get_logger()
        self._session = None
        if session.max_attempts == 1:
            log.error("Planning failed on single attempt. Stopping further planning.")
        elif permanent:
            log.error(f"Planning failed: no attempt can succeed ({self._why_permanent(session)}). "
                      "Stopping further planning.")
        else:
            attempts = "attempt" if session.attempt == 1 else "attempts"
            log.error(f"Planning failed after {session.attempt} {attempts}. Stopping further "
                      "planning.")
        if session.params.stop_on_failure:
            self.on_stop_for_failure(session, permanent)
            log.error("Stopping node due to planning failure.")
            self.finished.set_result(EXIT_PLANNING_FAILED)
        else:
            log.info("stop_on_failure is false: the node keeps running; change a parameter "
                     "(e.g. goal_config) to plan again.")

    @staticmethod
    def _why_permanent(session: PlanSession) -> str:
        if session.attempt == 0:
            return "the start or goal configuration is in collision"
        return "the planner raised an error"

    def on_stop_for_failure(self, session: PlanSession, permanent: bool) -> None:
        """Hook: extra lines before the node stops after a failure (``permanent``: start or goal
        in collision, or an error, so no attempt was or could be made)."""

    # ------------------------------------------------------------------------------ exit_after_plan
    def _begin_exit(self) -> None:
        self._exit_started = time.monotonic()
        self.get_logger().info(
            f"exit_after_plan: exiting once every subscriber of {self.path_pub.topic_name} has "
            f"the latched path ({self.path_pub.get_subscription_count()} matched now; at most "
            f"{EXIT_ACK_TIMEOUT:.0f} s).")

    def _outputs(self):
        return (self.path_pub, self.ee_path_pub, self.waypoint_marker_pub, self.ee_marker_pub)

    def _delivered(self, pub) -> bool:
        """Every subscription of ``pub``'s topic in the graph is matched and has acknowledged."""
        known = self.count_subscribers(pub.topic_name)
        return pub.get_subscription_count() >= known and \
            pub.wait_for_all_acked(Duration(seconds=0))

    def _check_exit(self) -> None:
        """exit_after_plan: exit 0 once every subscriber has every latched message (reliable
        QoS) and the minimum linger has passed, or after EXIT_ACK_TIMEOUT."""
        now = time.monotonic()
        waited = now - self._exit_started
        if waited < EXIT_LINGER_MIN or now - self._created < EXIT_DISCOVERY_MIN:
            return
        acked = all(self._delivered(pub) for pub in self._outputs())
        if not acked and waited < EXIT_ACK_TIMEOUT:
            return
        count = self.path_pub.get_subscription_count()
        if acked and count == 0:
            self.get_logger().info(f"exit_after_plan: nobody subscribed to "
                                   f"{self.path_pub.topic_name}; exiting (the latched path ends "
                                   "with this process).")
        elif acked:
            self.get_logger().info(f"exit_after_plan: all {count} subscriber(s) of "
                                   f"{self.path_pub.topic_name} have the path; exiting.")
        else:
            self.get_logger().warning(f"exit_after_plan: not every one of the {count} "
                                      f"subscriber(s) acknowledged the path within "
                                      f"{EXIT_ACK_TIMEOUT:.0f} s; exiting anyway.")
        self.finished.set_result(EXIT_OK)

    # ------------------------------------------------------------------------------ outputs
    def publish_path(self, path: np.ndarray, stamp=None) -> None:
        """Publish the path as JointTrajectory and nav_msgs/Path, and (re)draw its markers.

        Every message carries ``stamp``, the node-clock time the path was planned (now if not
        given), so a recording shows when each path was made.
        """
        path = np.asarray(path, dtype=float)
        params = self.params
        if stamp is None:
            stamp = self.get_clock().now().to_msg()
        self._published_path, self._published_stamp = path, stamp
        self.path_pub.publish(conversions.path_to_joint_trajectory(
            path, self.robot.joint_names, self.robot.velocity_limit, params.velocity_scaling,
            stamp=stamp))
        dense = densify_path(path, EE_PATH_STEP)
        tool = self.robot.fk(dense)[self.robot.tool_link]
        self.ee_path_pub.publish(conversions.ee_path_msg(tool, "base_link", stamp))

        if params.show_jsp_waypoints:
            self._marker_arrays["waypoints"] = path_markers.planned_jsp_path_markers(
                self.robot, path, "base_link", stamp)
        elif "waypoints" in self._marker_arrays:  # switched off: clear what was drawn
            self._marker_arrays["waypoints"] = MarkerArray(
                markers=[path_markers.clear_markers(stamp=stamp)])
        if params.show_ee_path:
            self._marker_arrays["ee"] = path_markers.ee_path_marker(
                tool[:, :3, 3], self.variant.ee_color, "base_link", stamp)
        elif "ee" in self._marker_arrays:
            self._marker_arrays["ee"] = MarkerArray(markers=[path_markers.clear_markers(stamp=stamp)])
        self._republish_markers()
        if params.verbose:
            count = sum(len(a.markers) for a in self._marker_arrays.values())
            self.get_logger().info(
                f"Published MarkerArray with {count} markers for {len(path)} waypoints.")

    def _republish_markers(self) -> None:
        if "waypoints" in self._marker_arrays:
            self.waypoint_marker_pub.publish(self._marker_arrays["waypoints"])
        if "ee" in self._marker_arrays:
            self.ee_marker_pub.publish(self._marker_arrays["ee"])


# ---------------------------------------------------------------------------------- main
def build_parser(variant: PlannerVariant, description: str) -> NodeArgumentParser:
    """The ``--help`` of a planner node; its parameters come from the table that declares them."""
    executable = variant.executable
    node_info = (
        f"ROS node name: {variant.node_name}. Publishes {variant.topic_ns}/jsp_path "
        f"(trajectory_msgs/JointTrajectory), {variant.topic_ns}/ee_path (nav_msgs/Path), "
        "planned_jsp_path_markers, ee_path_marker and tool_goal_marker "
        "(visualization_msgs/MarkerArray), all latched; subscribes /joint_states, "
        "/obstacle_markers (replans when the scene changes under its plan) and goal_point "
        "(geometry_msgs/PointStamped in frame world: a new tool goal).")
    return NodeArgumentParser(
        executable, description + "\n\n" + node_info,
        planner_params.param_specs(variant.params_variant),
        examples=[f"{executable} --ros-args -p goal_config:=\"[1.51, 0.61, 1.41]\" -p check_collision:=True",
                  f"{executable} --ros-args -p goal_position:=\"[0.3, 0.4, 1.5]\"   "
                  "(tool goal in m, frame world; instead of goal_config)",
                  f"{executable} --ros-args -p planning_preset:=auto -p planning_time:=1.0   "
                  "(no tuning: RRT-Connect first path, simplified, refined for 1 s)",
                  f"(ROS 2 install: ros2 run robot_3r_planners {executable} --ros-args ...)"],
        notes="after success the node keeps running and holds the latched path until Ctrl+C; with "
              "-p exit_after_plan:=true it exits 0 once the matched subscribers got the path.\n\n"
              "exit codes: 0 stopped by Ctrl+C (or exit_after_plan), 1 planning failed with "
              "stop_on_failure, 2 bad parameter or --ros-args (also goal_config with goal_position, or "
              "a goal_position that is unreachable, NaN or whose every IK branch is in collision).",
        ros_args_example="--ros-args -p goal_config:=\"[1.51, 0.61, 1.41]\"")


def run_planner_node(node_factory: Callable[[], PlannerNode], variant: PlannerVariant,
                     description: str, args: Sequence[str] | None = None) -> int:
    """main() of a planner node: the project's one node entry point
    (:func:`robot_3r_description.node_main.run_node`); the exit code.

    It spins until the node is finished (``exit_after_plan``, a failure with ``stop_on_failure``)
    or a signal: Ctrl+C or SIGTERM at any moment (while the node is built, waits, plans or
    publishes) cancels the worker's search, which stops at its next iteration, and ends in the
    same clean shutdown with exit code 0. ``args``: the command line after the program name.
    """
    return run_node(variant.executable, node_factory, build_parser(variant, description), args=args,
                    user_errors=(ParameterError,),
                    exit_status=lambda node: int(node.finished.result()) if node.finished.done() else None,
                    before_destroy=lambda node: node.cancel_planning())
