"""robot_3r_sim: a kinematic 3R arm that serves FollowJointTrajectory like the lab's JTC.

It replaces Gazebo + ros2_control (joint_state_broadcaster + threedofbot_joint_trajectory_controller)
with one node and a child process:

- ``/joint_states`` (sensor_msgs/JointState, position and velocity) at ``publish_rate`` Hz, from
  the child process's node ``joint_state_broadcaster`` (:mod:`robot_3r_sim.joint_state_clock`);
- the action ``/threedofbot_joint_trajectory_controller/follow_joint_trajectory`` with
  joint_trajectory_controller's acceptance checks, interpolation, tolerances, results,
  preemption and cancel (see :mod:`robot_3r_sim.execution` for the rules and their source);
- the controller's fire-and-forget topic ``<controller>/joint_trajectory``.

"Kinematic" means the arm is exactly where the trajectory says: actual = desired at every
update. The update runs on a timer on the node's clock (``use_sim_time`` works) at the publish
rate: it takes trajectories up and monitors the goal by sampling the plan itself. The child
samples the same plan on its own timer, so every published JointState stamp is a sample time of
the spline.

Threads: a MultiThreadedExecutor runs the two timers (each in its own mutually exclusive group)
and the action callbacks (reentrant) in parallel; all shared state is guarded by one lock, and
only one goal is ever active. An execute callback does not loop or sleep: it waits on an event
that the update timer sets when the goal ends and the child has published the state the result
reports on. While the arm is idle (no goal, held, nothing pending) both timers sleep and a new
trajectory wakes them (``_sleep_if_idle``): an idle simulator used 0.9 s of CPU per 10 s, now 0.1 s.

What keeps ``/joint_states`` on time whatever arrives (issue 13):

- they come from another process: taking a 100 000-point goal off the wire is one C call that
  holds this process's GIL for ~150 ms, which no thread here can get past. The update only
  queues each change of plan for the child (a sender thread writes it to the child's stdin);
- a goal is prepared (validated, interpolated, checked for feasibility) in its goal callback, on
  an executor thread and outside the lock; the update only takes the prepared spline up, O(1);
- preemption decides the old goal's end at once and never waits for its execute callback;
- the action services keep :data:`ACTION_QUEUE_DEPTH` requests, so a burst of 100 goals is
  answered, every one accepted or rejected with a logged reason;
- ``max_trajectory_points`` bounds what one goal may ask for;
- :func:`keep_update_path_responsive` tunes the GIL switch interval and the garbage collector, so
  that feedback and results stay on time here while a huge goal is deserialised.
"""
from __future__ import annotations

import gc
import os
import signal
import sys
import threading
from dataclasses import dataclass, field

import numpy as np
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_services_default
from trajectory_msgs.msg import JointTrajectory

from control_msgs.action import FollowJointTrajectory
from robot_3r_description.model import load_robot
from robot_3r_description.parameters import declare_parameters

from . import conversions as conv
from . import execution as ex
from . import joint_state_clock as jsc
from ._cli import ParamDoc, make_parser, run_node

DEFAULT_ACTION = "/threedofbot_joint_trajectory_controller/follow_joint_trajectory"

#: the per-joint rows of :func:`parameter_table` in ``--help``, where the joints are not loaded yet
JOINT_PLACEHOLDER = "<joint>"


def parameter_table(joints=(JOINT_PLACEHOLDER,)) -> tuple[ParamDoc, ...]:
    """The simulator's parameters (declared from these rows, and ``--help`` written from them).

    The per-joint tolerances ``constraints.<joint>.trajectory``/``.goal`` are generated for
    ``joints`` (the URDF's when the node declares them; once, as ``<joint>``, in ``--help``).
    """
    tolerance = {"low": 0.0, "high": 1e6}
    per_joint = []
    for joint in joints:
        label = "joint1..3" if joint == JOINT_PLACEHOLDER else joint
        per_joint += [
            ParamDoc(f"constraints.{joint}.trajectory", 0.0,
                     f"default path position tolerance of {label} in rad (0 = not checked)", **tolerance),
            ParamDoc(f"constraints.{joint}.goal", 0.0,
                     f"default goal position tolerance of {label} in rad (0 = not checked)", **tolerance),
        ]
    return (
        ParamDoc("publish_rate", 100.0, "Hz of /joint_states and of the simulation update",
                 low=1.0, high=1000.0),
        ParamDoc("initial_positions", [0.0, 0.0, 0.0],
                 "start configuration joint1..3 in rad (the manual's figures assume zeros)"),
        ParamDoc("action_name", DEFAULT_ACTION, "FollowJointTrajectory action served (read-only)",
                 read_only=True),
        ParamDoc("action_monitor_rate", 20.0, "Hz of action feedback (read-only)",
                 low=0.1, high=1000.0, read_only=True),
        ParamDoc("constraints.goal_time", 0.0,
                 "default goal_time_tolerance in s (0 = wait for the goal tolerance forever)", **tolerance),
        ParamDoc("constraints.stopped_velocity_tolerance", 0.01,
                 "default goal velocity tolerance in rad/s", **tolerance),
        *per_joint,
        ParamDoc("allow_nonzero_velocity_at_trajectory_end", False,
                 "accept trajectories whose last point still moves"),
        ParamDoc("enforce_velocity_limits", True,
                 "reject goals that need more than the URDF velocity limit (or jump at the start)"),
        ParamDoc("enforce_acceleration_limits", False,
                 "also reject goals that need more than joint_limits.yaml's max_acceleration (for joints "
                 "with has_acceleration_limits); off by default, as in JTC, which has no such check, and "
                 "because the lab's rest-to-rest cubics exceed 0.8 rad/s^2 (time_parameterization:=toppra "
                 "respects it)"),
        ParamDoc("joint_states_depth", 10,
                 "history depth of the reliable /joint_states publisher (read-only); raise it "
                 "(e.g. 200) when recording on a busy machine so no sample is overwritten",
                 low=1, high=10000, read_only=True),
        ParamDoc("max_trajectory_points", 100_000,
                 "goals and topic trajectories with more points are rejected; "
                 "100 000 points take a few seconds to accept, most of it rclpy's deserialisation",
                 low=1, high=10_000_000),
    )


#: the table as ``--help`` shows it (per-joint rows once, as ``<joint>``)
PARAMETERS = parameter_table()

#: history depth of the action's goal, result and cancel services: holds a burst of 100 goals
#: with their result and cancel requests (rclpy's default of 10 answered 12-16 of 50 goals)
ACTION_QUEUE_DEPTH = 256

#: longest wait in the constructor for the joint_state_broadcaster child to publish, s (it takes
#: ~0.5 s on a quiet machine, a few s on a loaded one)
BROADCASTER_START_S = 30.0

#: a goal this long is frozen out of the garbage collector's full collections once prepared
LARGE_GOAL_POINTS = 10_000


class SimConfigError(ValueError):
    """A parameter value the simulator cannot start with (one-line message)."""


#: GIL switch interval of a simulator process, s (CPython's default is 0.005)
SWITCH_INTERVAL = 0.001
#: young (generation 1) collections before an automatic full one (CPython's default is 10)
FULL_COLLECTION_THRESHOLD = 10_000


def keep_update_path_responsive() -> None:
    """Process-wide interpreter settings that keep the update timer on time (issue 13).

    ``/joint_states`` do not depend on them any more (another process publishes them), but the
    goal monitoring, feedback and results do. The update timer shares the GIL with the threads
    that prepare goals, and two CPython defaults let a big goal hold it up for far longer than
    one 10 ms period:

    - a thread that wants the GIL waits up to the switch interval (5 ms) for a busy thread to let
      go, several times per update (timer dispatch, the callback, the publish): 1 ms here;
    - a full garbage collection walks every tracked object with the GIL held. rclpy turns a
      100 000-point goal into about 300 000 Python objects, and while it did so about eight full
      collections ran, the last ones 0.3-0.5 s long. Full collections now wait for 10 000 young
      collections instead of 10, and what is alive at start-up is frozen out of them
      (``gc.freeze``; so is each large goal once prepared, see ``_on_goal``). Young collections
      stay as they are: they only walk recent objects. Acyclic garbage is freed by reference
      counting as always; only reference cycles wait longer.
    """
    sys.setswitchinterval(SWITCH_INTERVAL)
    young, middle, _ = gc.get_threshold()
    gc.set_threshold(young, middle, FULL_COLLECTION_THRESHOLD)
    gc.freeze()


@dataclass
class _Goal:
    """Book-keeping of one accepted goal."""

    handle: object
    trajectory: ex.Trajectory
    tolerances: ex.Tolerances
    executing: bool = False
    outcome: ex.Outcome | None = None
    done: threading.Event = field(default_factory=threading.Event)  # outcome decided and shown
    concluded: bool = False  # the outcome was handed to rclpy (succeed/abort/canceled)
    feedback: tuple | None = None  # (stamp_ns, t_ns, desired, actual, error)


class KinematicArmSim(Node):
    """The simulator node (see the module docstring)."""

    def __init__(self, stop: threading.Event | None = None, **kwargs):
        """``stop``: the program's stop request (a Ctrl+C), which ends the wait for the
        broadcaster to publish; other keywords go to rclpy's Node."""
        super().__init__("robot_3r_sim", **kwargs)
        # First of all, so that the child's start-up (~1 s) overlaps this node's.
        self._broadcaster = jsc.BroadcasterProcess()
        try:
            self._set_up(stop)
        except BaseException:
            self._broadcaster.close()
            raise

    def _set_up(self, stop: threading.Event | None) -> None:
        self._robot = load_robot()
        self._joints = tuple(self._robot.joint_names)
        self._limits = ex.Limits.from_robot(self._robot)
        self._declare_parameters()

        initial = np.asarray(self.get_parameter("initial_positions").value, float)
        if initial.shape != (len(self._joints),) or not np.all(np.isfinite(initial)):
            raise SimConfigError(f"initial_positions must be {len(self._joints)} finite numbers, "
                                 f"got {initial.tolist()}")
        bad = self._robot.limit_violations(initial)
        if bad:
            raise SimConfigError(f"initial_positions {initial.tolist()}: " + "; ".join(bad))

        self._lock = threading.Lock()  # the state the update timer uses
        # Serialises goal state changes (accept/preempt/conclude); the update timer never takes
        # it, so the rclpy calls made under it (status publishing) never delay an update.
        self._transitions = threading.Lock()
        self._state = ex.hold(initial)  # the arm at the last update
        self._pending: ex.Trajectory | None = None  # waiting for take-up by the next update
        self._timeline = jsc.Timeline(self._state)  # what the arm does when, as the child knows it
        self._active: _Goal | None = None
        self._goals: dict[bytes, _Goal] = {}
        self._prepared: dict[int, tuple] = {}
        self._closing = False
        self._seq = 0  # number of the last change of plan sent to the broadcaster
        # Decided goals whose result waits for the broadcaster: (goal, stamp, seq) = released
        # once it has published a state stamped >= stamp from a plan numbered >= seq.
        self._releases: list[tuple[_Goal, int, int]] = []
        self._ready_parts: set[str] = set()
        self._sleeping = False  # update and feedback timers stopped while idle (_sleep_if_idle)

        group = ReentrantCallbackGroup()
        rate = self.get_parameter("publish_rate").value
        monitor_rate = self.get_parameter("action_monitor_rate").value
        action_name = self.get_parameter("action_name").value
        self._broadcaster.start(
            jsc.child_config(self, publish_rate=rate, joints=self._joints, state=self._state,
                             joint_states_depth=self.get_parameter("joint_states_depth").value),
            on_ready=lambda: self._ready("broadcaster"), on_lost=self._on_broadcaster_lost)
        # Its own mutually exclusive group: an update never overlaps the previous one; the action
        # callbacks (reentrant) run alongside.
        self._update_timer = self.create_timer(1.0 / rate, self._update,
                                               callback_group=MutuallyExclusiveCallbackGroup())
        self._monitor_timer = self.create_timer(1.0 / monitor_rate, self._publish_feedback,
                                                callback_group=MutuallyExclusiveCallbackGroup())
        services = QoSProfile(history=qos_profile_services_default.history,
                              depth=ACTION_QUEUE_DEPTH,
                              reliability=qos_profile_services_default.reliability,
                              durability=qos_profile_services_default.durability)
        self._server = ActionServer(
            self, FollowJointTrajectory, action_name, execute_callback=self._execute,
            goal_callback=self._on_goal, handle_accepted_callback=self._on_accepted,
            cancel_callback=self._on_cancel, callback_group=group,
            goal_service_qos_profile=services, result_service_qos_profile=services,
            cancel_service_qos_profile=services)
        controller = action_name.rsplit("/", 1)[0] if "/" in action_name.strip("/") else ""
        topic = f"{controller}/joint_trajectory" if controller else "joint_trajectory"
        self._topic_sub = self.create_subscription(JointTrajectory, topic, self._on_topic, 10,
                                                   callback_group=group)
        keep_update_path_responsive()
        self._ready_text = (f"robot_3r_sim ready: /joint_states at {rate:g} Hz, action "
                            f"{action_name}, topic {topic}, start {initial.tolist()}")
        # Ready when constructed, as before the child existed (bringup prints "running" next).
        ready = self._broadcaster.wait_ready(BROADCASTER_START_S, stop)
        if not ready and not (stop is not None and stop.is_set()):
            self.get_logger().warning(f"the {jsc.NODE_NAME} process is not publishing after "
                                      f"{BROADCASTER_START_S:g} s; going on without waiting")
        self._ready("node")

    def _ready(self, part: str) -> None:
        """Log "ready" once both this node and the broadcaster (publishing) are up."""
        with self._lock:
            self._ready_parts.add(part)
            if self._ready_parts != {"node", "broadcaster"}:
                return
            self._ready_parts.add("logged")
        self.get_logger().info(self._ready_text)

    def _on_broadcaster_lost(self, status: int) -> None:
        """The child ended while this node runs: without /joint_states there is no simulator."""
        if self._closing:
            return
        self.get_logger().error(
            f"the {jsc.NODE_NAME} process ended (status {status}), so /joint_states stopped; "
            "stopping robot_3r_sim")
        os.kill(os.getpid(), signal.SIGTERM)  # the program's own stop path (its signal handler)

    # ------------------------------------------------------------------ parameters
    def _declare_parameters(self) -> None:
        declare_parameters(self, parameter_table(self._joints))

    def _default_tolerances(self) -> ex.Tolerances:
        p = self.get_parameter
        return ex.default_tolerances(
            len(self._joints),
            path_position=[p(f"constraints.{j}.trajectory").value for j in self._joints],
            goal_position=[p(f"constraints.{j}.goal").value for j in self._joints],
            stopped_velocity_tolerance=p("constraints.stopped_velocity_tolerance").value,
            goal_time=p("constraints.goal_time").value)

    # ------------------------------------------------------------------ acceptance
    def _check(self, msg: JointTrajectory) -> ex.Trajectory:
        """Validate a trajectory and check it against the arm's state now (GoalRejected).

        Everything expensive happens here, on the calling executor thread and without the lock:
        validation, the segments between the points (kept with the trajectory for take-up),
        the feasibility check on the exact spline.
        """
        limit = self.get_parameter("max_trajectory_points").value
        if len(msg.points) > limit:
            raise ex.GoalRejected(
                f"Trajectory has {len(msg.points)} points, more than max_trajectory_points "
                f"({limit}); send it in parts or raise the parameter.")
        raw = conv.trajectory_from_msg(msg)
        now = self.get_clock().now().nanoseconds
        allow_moving_end = self.get_parameter("allow_nonzero_velocity_at_trajectory_end").value
        trajectory = ex.validate_trajectory(
            raw, self._joints, self._limits, now,
            allow_nonzero_velocity_at_trajectory_end=allow_moving_end)
        with self._lock:
            state = self._timeline.state_at(now)  # also right while the update timer sleeps
        start = trajectory.stamp_ns or now
        plan = ex.SplineTrajectory(trajectory, start, now, state)
        ex.check_feasibility(
            plan, self._limits, state,
            enforce_velocity_limits=self.get_parameter("enforce_velocity_limits").value,
            enforce_acceleration_limits=self.get_parameter("enforce_acceleration_limits").value)
        return trajectory

    def _prepare(self, goal_request) -> tuple[ex.Trajectory, ex.Tolerances]:
        """Validate a goal (GoalRejected) and resolve its tolerances (JTC only logs bad ones)."""
        trajectory = self._check(goal_request.trajectory)
        tolerances, problem = ex.resolve_tolerances(
            self._default_tolerances(), self._joints,
            conv.tolerance_entries(goal_request.path_tolerance),
            conv.tolerance_entries(goal_request.goal_tolerance),
            conv.duration_to_ns(goal_request.goal_time_tolerance) * 1e-9)
        if problem:
            self.get_logger().warning(problem)
        return trajectory, tolerances

    def _on_goal(self, goal_request) -> GoalResponse:
        self.get_logger().info("Received new action goal")
        try:
            prepared = self._prepare(goal_request)
        except ex.GoalRejected as exc:
            self.get_logger().error(f"Rejected goal: {exc}")
            return GoalResponse.REJECT
        with self._lock:
            self._prepared[id(goal_request)] = prepared
        if len(goal_request.trajectory.points) >= LARGE_GOAL_POINTS:
            gc.freeze()  # its objects stay out of full collections (keep_update_path_responsive)
        self.get_logger().info("Accepted new action goal")
        return GoalResponse.ACCEPT

    def _on_accepted(self, goal_handle) -> None:
        """Make an accepted goal the active one, preempting the previous one (JTC semantics).

        JTC aborts the old goal ("Current goal preempted by new incoming action.") before the new
        one becomes active, and replaces the trajectory outright. Here the old goal's outcome is
        decided and its ABORTED state set at once, then the new goal is executed; nothing waits
        for the old goal's execute callback, which only hands its result over (at once, its
        outcome being decided). Goal state changes are serialised by ``_transitions``.
        """
        with self._lock:
            prepared = self._prepared.pop(id(goal_handle.request), None)
        outcome = None
        if prepared is None:  # rclpy passed another request object: validate again
            try:
                prepared = self._prepare(goal_handle.request)
            except ex.GoalRejected as exc:
                prepared = (None, None)
                outcome = ex.Outcome("aborted", ex.INVALID_GOAL, str(exc))
        goal = _Goal(goal_handle, *prepared, outcome=outcome)
        key = bytes(goal_handle.goal_id.uuid)
        with self._transitions:
            preempted = None
            with self._lock:
                self._goals[key] = goal
                if outcome is not None:
                    goal.done.set()
                elif self._active is not None and self._active.outcome is None:
                    # The arm keeps moving along the old trajectory until the new one is taken
                    # up at the next update, which then starts from the current state (JTC:
                    # replaced outright, no deceleration for the old goal).
                    preempted = self._active
                    self._finish(preempted, ex.PREEMPTED)
            if preempted is not None:
                self.get_logger().warning(ex.PREEMPTED_STRING)
                self._conclude(preempted)
            goal_handle.execute()
            if outcome is None:
                with self._lock:
                    self._active = goal
                    goal.executing = True
                    self._pending = goal.trajectory
                    self._wake()

    def _on_cancel(self, goal_handle) -> CancelResponse:
        self.get_logger().info("Got request to cancel goal")
        return CancelResponse.ACCEPT

    def _on_topic(self, msg: JointTrajectory) -> None:
        """JTC's topic interface: validated alike, replaces the trajectory, no result."""
        try:
            trajectory = self._check(msg)
        except ex.GoalRejected as exc:
            self.get_logger().error(f"Dropped trajectory from topic: {exc}")
            return
        with self._lock:
            self._pending = trajectory
            self._wake()

    # ------------------------------------------------------------------ execution
    def _finish(self, goal: _Goal, outcome: ex.Outcome, stamp_ns: int | None = None) -> None:
        """Decide a goal's outcome (lock held); its execute callback hands the result over, at
        once, or (``stamp_ns``: the update that decided it) once the broadcaster has published
        the state at that time (see :meth:`_release_results`)."""
        goal.outcome = outcome
        if self._active is goal:
            self._active = None
        if stamp_ns is None or self._closing:
            goal.done.set()
        else:
            self._releases.append((goal, stamp_ns, self._seq))
            self._broadcaster.request_report(stamp_ns, self._seq)

    def _release_results(self) -> None:
        """Hand over the results whose state the broadcaster has published (lock held): a client
        that gets a result and then reads /joint_states sees the state it reports on."""
        stamp, seq = self._broadcaster.published
        waiting = []
        for goal, at, needed in self._releases:
            if stamp >= at and seq >= needed:
                goal.done.set()
            else:
                waiting.append((goal, at, needed))
        self._releases = waiting

    def _change_plan(self, now: int, trajectory: ex.Trajectory | None) -> int:
        """Take ``trajectory`` up, or hold (None), from a moment just ahead (lock held): add the
        change to the timeline, queue it for the broadcaster (never blocks); its effective time.

        Ahead by :func:`joint_state_clock.lead_ns`, so that the broadcaster has the change before
        it takes effect and publishes exactly this timeline's state at every stamp. The plan
        starts from the state the timeline gives at that moment (JTC: the state at take-up).
        """
        plan = None
        effective = now + jsc.lead_ns(len(trajectory.times) if trajectory is not None else 0)
        if trajectory is not None:
            plan = ex.SplineTrajectory(trajectory, trajectory.stamp_ns or effective, effective,
                                       self._timeline.state_at(effective))
        held = ex.hold(self._timeline.state_at(effective).positions)
        self._timeline.add((effective, plan, held))
        self._seq += 1
        self._broadcaster.send(self._seq, (effective, plan, held))
        return effective

    def _conclude(self, goal: _Goal) -> None:
        """Hand a decided outcome to rclpy once: succeed/abort/canceled (``_transitions`` held)."""
        if goal.concluded:
            return
        goal.concluded = True
        outcome, handle = goal.outcome, goal.handle
        try:
            if outcome.status == "succeeded":
                handle.succeed()
                self.get_logger().info(ex.SUCCESS_STRING)
            elif outcome.status == "canceled":
                handle.canceled()
                self.get_logger().info("Canceled goal: holding position")
            else:
                handle.abort()
                if outcome.error_code != ex.INVALID_GOAL:
                    self.get_logger().error(f"{outcome.error_string}: {outcome.detail}")
        except Exception as exc:  # the action server is going away (shutdown)
            self.get_logger().debug(f"Could not set the goal's final state: {exc}")

    def _execute(self, goal_handle):
        """Wait until the goal's outcome is decided (update timer, preemption, shutdown), then
        hand its result over."""
        key = bytes(goal_handle.goal_id.uuid)
        with self._lock:
            goal = self._goals[key]
        while not goal.done.wait(0.5):
            if self._closing:
                with self._lock:
                    if goal.outcome is None:
                        self._finish(goal, ex.Outcome("aborted", ex.INVALID_GOAL,
                                                      "Simulator shutting down."))
                    goal.done.set()  # also when it waited for the broadcaster
        with self._transitions:
            self._conclude(goal)
        result = FollowJointTrajectory.Result()
        result.error_code = goal.outcome.error_code
        result.error_string = goal.outcome.error_string
        with self._lock:
            self._goals.pop(key, None)
        return result

    def _update(self) -> None:
        """One simulation cycle: take up, sample, monitor the goal, tell the broadcaster.

        The arm's state is the timeline's (kinematic): the plan in effect sampled now. A cancel
        holds, and a new trajectory starts from, where the timeline leads at the change's time.
        """
        with self._lock:
            now = self.get_clock().now().nanoseconds
            self._release_results()
            goal = self._active
            if goal is not None and goal.executing and goal.handle.is_cancel_requested:
                self._pending = None
                self._finish(goal, ex.CANCELED, self._change_plan(now, None))
                goal = None
            if self._pending is not None:
                trajectory, self._pending = self._pending, None
                self._change_plan(now, trajectory)
            plan, _ = self._timeline.at(now)
            self._state = self._timeline.state_at(now)  # kinematic: actual = desired
            self._timeline.forget_before(now)
            if (plan is not None and goal is not None and goal.executing
                    and plan.trajectory is goal.trajectory):  # the goal's plan is in effect
                desired = actual = self._state
                t = plan.relative_time(now)
                error = desired - actual
                outcome = ex.monitor(t, plan.end_time, error, goal.tolerances, self._joints)
                goal.feedback = (now, now - plan.start_ns, desired, actual, error)
                if outcome is not None and outcome.status == "aborted":
                    # JTC does not write this cycle's command and holds (just ahead, as always).
                    self._finish(goal, outcome, self._change_plan(now, None))
                elif outcome is not None:
                    # Its result goes out once the broadcaster has published this state.
                    self._finish(goal, outcome, now)
            self._sleep_if_idle(plan, now)

    def _sleep_if_idle(self, plan, now: int) -> None:
        """Stop the update timer while nothing can change (lock held, called by the update).

        Idle: no goal, nothing to take up or hand over, the arm held (no plan, or past the plan's
        last point, where it holds) and no change of plan ahead. The broadcaster child publishes
        /joint_states on its own timer meanwhile; an idle update would only sample the same hold
        100 times a second (about a tenth of a core in rclpy's executor). The feedback timer
        stops itself at its next tick. :meth:`_wake` restarts both when a trajectory arrives.

        Each timer is cancelled only inside its own callback (each has a mutually exclusive
        group): a timer cancelled by another thread after the executor found it ready makes
        rclpy's take fail ("timer is canceled") and the executor stop.
        """
        if ((plan is None or now >= plan.end_ns) and self._active is None and self._pending is None
                and not self._releases and self._timeline.settled):
            self._update_timer.cancel()
            self._sleeping = True

    def _wake(self) -> None:
        """Restart the timers that sleep while idle (lock held); the first update comes one
        period later, as the next tick would have."""
        if self._sleeping:
            self._sleeping = False
            self._update_timer.reset()
            self._monitor_timer.reset()  # cancelled by itself, or still running: a new period
            if self.executor is not None:
                self.executor.wake()  # a wait in progress would not see the timer come back

    def _publish_feedback(self) -> None:
        with self._lock:
            if self._sleeping:
                self._monitor_timer.cancel()  # its own callback: see _sleep_if_idle
                return
            goal = self._active
            if goal is None or goal.feedback is None or goal.outcome is not None:
                return
            stamp, t_ns, desired, actual, error = goal.feedback
        fb = FollowJointTrajectory.Feedback()
        fb.header.stamp = conv.ns_to_time(stamp)
        fb.joint_names = list(self._joints)
        fb.desired = conv.point_msg(desired, t_ns)
        fb.actual = conv.point_msg(actual, t_ns)
        fb.error = conv.point_msg(error, t_ns)
        try:
            goal.handle.publish_feedback(fb)
        except Exception:  # the goal ended between the lock and here; nothing to report
            pass

    def end_goals(self) -> None:
        """Abort every goal still open (at shutdown), so their execute callbacks return."""
        self._closing = True
        self._broadcaster.expect_end()
        with self._lock:
            for goal, _, _ in self._releases:
                goal.done.set()
            self._releases = []
            for goal in list(self._goals.values()):
                if goal.outcome is None:
                    self._finish(goal, ex.Outcome("aborted", ex.INVALID_GOAL,
                                                  "Simulator shutting down."))

    def destroy_node(self):
        self.end_goals()
        self._server.destroy()
        self._broadcaster.close()
        return super().destroy_node()


def build_parser():
    return make_parser(
        "robot_3r_sim",
        "Kinematic simulator of the 3R arm: publishes /joint_states and serves "
        "FollowJointTrajectory like the lab's joint_trajectory_controller.",
        PARAMETERS, "robot_3r_sim --ros-args -p initial_positions:=\"[0.0, 0.5, 0.5]\"")


def main(args=None) -> int:
    """``args``: the command line after the program name (default ``sys.argv[1:]``)."""
    return run_node("robot_3r_sim", KinematicArmSim, build_parser(), args=args, user_errors=(SimConfigError,),
                    pass_stop=True,  # the constructor's wait for its broadcaster child ends on Ctrl+C
                    make_executor=lambda: MultiThreadedExecutor(num_threads=4),
                    before_init=jsc.fork_ahead,  # its broadcaster child, by fork while it may
                    before_destroy=lambda node: node.end_goals())  # waiting execute callbacks return


if __name__ == "__main__":
    sys.exit(main())
