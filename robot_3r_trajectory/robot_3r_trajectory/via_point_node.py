"""The via_point_trajectory node: turn via points into one FollowJointTrajectory goal (Exercise 2).

Node ``via_point_trajectory_node`` (executable ``via_point_trajectory``), the lab's
``ViaPointTrajectoryGenerator`` completed:

1. Via points come from ``via_points_source``: ``default`` = the lab's 19 via points (an RRT*
   path of the manual's Section 3), or ``planner`` = the latest trajectory_msgs/JointTrajectory
   on a planner's ``jsp_path`` topic (``planner_path_topic``, transient_local), as a real stack
   consumes the planner's output online. It waits at most ``planner_path_timeout`` s (default
   120, 0 = forever) for that path, says every 10 s what it waits for, and exits 1 with the reason
   when the time is up. ``cartesian`` = a straight tool line from where the tool is to
   ``cartesian_target`` (frame world, m), sampled every ``cartesian_step`` m and followed on the
   IK branch of the arm's current configuration (:mod:`robot_3r_description.cartesian`,
   MoveIt's computeCartesianPath): an unreachable target, a target inside an obstacle, or a line
   achieved only in part (fraction < 1: a collision, a joint limit, the reach, or a joint jump
   above ``cartesian_jump_threshold``) is one error line and exit 1; no partial line is sent.
2. ``time_parameterization`` times the via points: ``cubic`` (default) =
   :func:`robot_3r_trajectory.via_points.via_point_trajectory`'s piecewise cubic (each segment
   rest to rest over ``trajectory_duration`` s, ``points_per_segment`` samples, or durations from
   the URDF limits with ``time_from_limits``); ``spline`` = its continuous-acceleration spline
   (also what ``smooth:=true`` selects); ``toppra`` = the time-optimal trajectory along a spline
   through the via points under the URDF velocity and ``joint_limits.yaml`` acceleration limits
   (:mod:`robot_3r_trajectory.time_optimal`, TOPP-RA), sampled every 10 ms.
3. A 1 s timer named ``send_traj_goal_timer`` calls :meth:`send_trajectory_goal` (Exercise 2b);
   it waits for /joint_states, the planned path and the action server, sends ONE goal and cancels
   the timer at once, so no second goal is ever sent (Exercise 2c–d: a timer left running would
   keep sending, and every new goal preempts the one being executed).
4. The path is checked against the scene from /obstacle_markers with the exact collision checker:
   the node logs the minimum obstacle clearance and warns when it is below ``clearance_warning``
   (the planners' 0.1 m margin). A path that collides is not sent. The scene may change while
   the goal runs (simple_obstacle_publisher's ``obstacle_updates``): the rest of the trajectory,
   from the sample nearest the current joint state, is checked again, and if it now collides the
   node cancels the FollowJointTrajectory goal, says where and why, and exits 1.
5. ``via_point_markers``: white LINE_STRIP of the end-effector path, magenta sphere at each via
   point's end-effector position, in ``marker_frame``.

Exit status: 0 when the controller reports "Goal successfully reached!", 1 when the goal is
rejected, execution is aborted, the via points are unusable or no planned path came within
``planner_path_timeout``, or Ctrl+C came before the goal succeeded, 2 for bad parameters. With
``keep_running:=true`` the node keeps publishing its markers after a success until Ctrl-C.

Example::

    via_point_trajectory --ros-args -p via_points_source:=planner -p smooth:=true
    via_point_trajectory --ros-args -p via_points_source:=cartesian -p cartesian_target:="[0.4, 0.3, 1.5]" -p time_parameterization:=toppra
"""
from __future__ import annotations

import sys
import time

import numpy as np
from action_msgs.msg import GoalStatus
from control_msgs.action import FollowJointTrajectory
from geometry_msgs.msg import PoseStamped
from rclpy.action import ActionClient
from rclpy.exceptions import InvalidTopicNameException
from rclpy.node import Node
from rclpy.validate_topic_name import validate_topic_name
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from robot_3r_description.model import JOINT_NAMES, load_robot
from robot_3r_description.node_main import NodeArgumentParser, run_node
from robot_3r_description.parameters import ParamSpec, declare_parameters
from robot_3r_description.ik import ToolIK
from robot_3r_description.scene import Scene
from robot_3r_description.collision import ArmCollisionChecker
from robot_3r_description.cartesian import DEFAULT_JUMP_THRESHOLD, DEFAULT_STEP, arm_cartesian_path, line_distances
from robot_3r_description.markers import describe_scene_change, scene_from_marker_array
from robot_3r_description.ros_conversions.joint_state import MissingJointsError, joint_state_to_q
from robot_3r_trajectory.conversions import (
    joint_trajectory_to_via_points, samples_to_joint_trajectory, via_point_marker_array)
from robot_3r_trajectory.time_optimal import ToppraUnavailable, toppra_trajectory
from robot_3r_trajectory.via_points import lab_via_points, peak_rates, via_point_trajectory

NODE_NAME = "via_point_trajectory_node"
SOURCES = ("default", "planner", "cartesian")
#: time_parameterization values -> the words of the "Built a ... trajectory" line
TIMINGS = {"cubic": "rest-to-rest cubic", "spline": "smooth spline", "toppra": "time-optimal (TOPP-RA)"}
PLANNER_TOPICS = ("inf_smpb_planner/jsp_path", "smpb_planner/jsp_path")
DEFAULT_ACTION = "/threedofbot_joint_trajectory_controller/follow_joint_trajectory"
#: Largest joint difference (rad) between the robot and the first via point treated as "there".
START_TOLERANCE = 1e-3
#: Samples per segment for the end-effector line and the clearance check.
DENSE_POINTS_PER_SEGMENT = 25

#: Timer ticks (s) to wait for /obstacle_markers before sending without a clearance check.
OBSTACLE_WAIT_TICKS = 2
#: ... and while a node publishes /obstacle_markers (latched: its message is on the way, only late
#: on a busy machine), up to this many ticks before giving up on it.
OBSTACLE_PUBLISHER_WAIT_TICKS = 30
#: Default of planner_path_timeout (s). The Informed RRT* node's default plan (10 attempts) takes
#: about 1.5 s on a quiet 2-core machine but 26 s under a load average of 15, after a start-up of
#: up to 20 s there (measured with scripts/demo, which starts planner and this node together);
#: 120 s covers that twice over and leaves time to type the planner's command in a second
#: terminal, while a script that forgot to start a planner still fails within two minutes.
PLANNER_PATH_TIMEOUT = 120.0
#: Period (s) of the "still waiting for a planned path" line.
PATH_WAIT_LOG_PERIOD = 10.0

EXIT_SUCCESS, EXIT_FAILURE, EXIT_USAGE = 0, 1, 2


class ParameterValueError(ValueError):
    """A parameter value the node cannot work with (one-line message, exit 2)."""


#: The node's parameters: declared from this table (descriptors with ranges) and listed by --help.
PARAMETERS = (
    ParamSpec("trajectory_duration", 2.0,
              "Duration of every segment between two via points, in seconds (ignored when "
              "time_from_limits is true)", low=0.01, high=600.0),
    ParamSpec("points_per_segment", 10,
              "Points sampled on each segment, both ends included; the first point of every later "
              "segment is left out because it repeats the previous segment's last one", low=2, high=1000),
    ParamSpec("controller_action_topic", DEFAULT_ACTION,
              "FollowJointTrajectory action served by the trajectory controller"),
    ParamSpec("marker_scale", 0.05,
              "Via-point sphere diameter in metres; the end-effector line is 0.3 times as wide",
              low=0.001, high=1.0),
    ParamSpec("marker_frame", "world", "Frame the via-point markers are stamped in (the robot's world frame)"),
    ParamSpec("via_points_source", "default",
              "Where the via points come from: 'default' = the lab's 19 via points, 'planner' = the "
              "latest JointTrajectory on planner_path_topic, 'cartesian' = a straight tool line to "
              "cartesian_target", choices=SOURCES),
    ParamSpec("planner_path_topic", PLANNER_TOPICS[0],
              "Planned path topic used with via_points_source 'planner': 'inf_smpb_planner/jsp_path' "
              "(informed_rrts_planner) or 'smpb_planner/jsp_path' (sampling_based_planner)"),
    ParamSpec("smooth", False,
              "false: every segment starts and ends at rest (the lab); true: clamped cubic spline with "
              "continuous velocity and acceleration through the via points"),
    ParamSpec("time_from_limits", False,
              "true: give every segment the shortest duration that respects the URDF velocity limit "
              "and the 0.8 rad/s^2 acceleration limit instead of trajectory_duration"),
    ParamSpec("time_parameterization", "cubic",
              "How the via points are timed: 'cubic' = rest-to-rest cubic segments (trajectory_duration "
              "each, or time_from_limits), 'spline' = the clamped cubic spline (what smooth:=true selects), "
              "'toppra' = time-optimal along a spline through the via points within the URDF velocity and "
              "joint_limits.yaml acceleration limits (TOPP-RA; ignores trajectory_duration, "
              "points_per_segment and time_from_limits)", choices=tuple(TIMINGS)),
    ParamSpec("cartesian_step", DEFAULT_STEP,
              "With via_points_source 'cartesian': distance in metres between two samples of the tool "
              "line (MoveIt's eef_step)", low=0.0001, high=1.0),
    ParamSpec("cartesian_jump_threshold", DEFAULT_JUMP_THRESHOLD,
              "With via_points_source 'cartesian': the line stops where a joint would move more than "
              "this many radians between two samples (MoveIt's revolute jump threshold); 0 = no check",
              low=0.0, high=6.3),
    ParamSpec("cartesian_target", None,
              "With via_points_source 'cartesian': the tool target [x, y, z] in metres, frame "
              "world, e.g. \"[0.4, 0.3, 1.5]\" (text such as \"'0.4, 0, 1.5'\" is accepted too)",
              dynamic_typing=True),
    ParamSpec("clearance_warning", 0.1,
              "Warn when the trajectory passes closer than this to an obstacle, in metres (the "
              "planners' min_obs_dist)", low=0.0, high=1.0),
    ParamSpec("obstacle_topic", "/obstacle_markers", "MarkerArray of CUBE obstacles used for the clearance check"),
    ParamSpec("planner_path_timeout", PLANNER_PATH_TIMEOUT,
              "With via_points_source 'planner': seconds to wait for the planned path on "
              "planner_path_topic before giving up with exit code 1; 0 waits forever", low=0.0, high=86400.0),
    ParamSpec("keep_running", False,
              "false: exit when the goal finishes (0 on success); true: keep publishing the markers "
              "after a success until Ctrl-C"),
)


class ViaPointTrajectoryNode(Node):
    """Builds the via-point trajectory, sends it once, reports the controller's result."""

    def __init__(self):
        super().__init__(NODE_NAME)
        self._declare_parameters()
        self.robot = load_robot()
        self.joint_names = list(JOINT_NAMES)
        self.exit_code: int | None = None   # set when the node is done; main() returns it
        self.q0: np.ndarray | None = None    # current joint positions from /joint_states
        self.planned_via_points: np.ndarray | None = None
        self.cartesian = None                # CartesianPath, with via_points_source 'cartesian'
        self.scene = None
        self.plan = None                     # ViaPointTrajectory, built once the via points are known
        self.dense_times = np.zeros(0)       # the trajectory sampled finely: markers, clearance check
        self.dense_q = np.zeros((0, 3))
        self.markers: MarkerArray | None = None
        self.goal_sent = False
        self.goal_handle = None              # the accepted goal, until its result arrives
        self._goal_accepted_at = 0.0         # monotonic time the goal was accepted
        self._progress = 0                   # index of the dense sample the arm was last nearest
        self.abort_reason = ""               # why this node cancelled its goal
        self.result_succeeded = False
        self.clearance_checked = False
        self.clearance_ok = False
        self._waiting_logged: set[str] = set()
        self._obstacle_ticks = 0
        self._started = time.monotonic()     # planner_path_timeout counts from here
        self._path_wait_logged = -1          # last PATH_WAIT_LOG_PERIOD slot that was logged

        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                             reliability=ReliabilityPolicy.RELIABLE)
        self.create_subscription(JointState, "/joint_states", self.joint_state_callback, 10)
        self.create_subscription(MarkerArray, self.obstacle_topic, self.obstacle_callback, latched)
        if self.source == "planner":
            self.create_subscription(JointTrajectory, self.planner_path_topic, self.planned_path_callback, latched)
        self.marker_pub = self.create_publisher(MarkerArray, "via_point_markers", latched)
        self.ee_pose_pub = self.create_publisher(PoseStamped, "via_point/ee_pose", latched)
        self.action_client = ActionClient(self, FollowJointTrajectory, self.action_topic)

        # Exercise 2b: the 1 s timer that sends the goal; cancelled as soon as the goal is sent.
        self.send_traj_goal_timer = self.create_timer(1.0, self.send_trajectory_goal)
        self.marker_timer = self.create_timer(1.0, self.publish_markers)
        if self.cartesian_target is not None and self.source != "cartesian":
            self.get_logger().warn("cartesian_target is ignored unless via_points_source:=cartesian")
        if self.source == "default":
            self.get_logger().info("Using the lab's 19 default via points")
        elif self.source == "cartesian":
            self.get_logger().info(
                f"Using a straight tool line to {np.round(self.cartesian_target, 4).tolist()} m (frame world), "
                f"steps of {self.cartesian_step:g} m on the IK branch of the current configuration")
        else:
            self.get_logger().info(f"Using the planned path on {self.resolve_topic_name(self.planner_path_topic)}")

    # ---------------------------------------------------------------- parameters
    def _declare_parameters(self) -> None:
        v = declare_parameters(self, PARAMETERS)
        self.duration = v["trajectory_duration"]
        self.points_per_segment = v["points_per_segment"]
        self.action_topic = v["controller_action_topic"]
        self.marker_scale = v["marker_scale"]
        self.marker_frame = v["marker_frame"]
        self.source = v["via_points_source"]
        self.planner_path_topic = v["planner_path_topic"]
        self.smooth = v["smooth"]
        self.time_from_limits = v["time_from_limits"]
        self.time_parameterization = v["time_parameterization"]
        self.cartesian_step = v["cartesian_step"]
        self.cartesian_jump_threshold = v["cartesian_jump_threshold"]
        self.cartesian_target = _parse_target(v["cartesian_target"])
        self.clearance_warning = v["clearance_warning"]
        self.obstacle_topic = v["obstacle_topic"]
        self.planner_path_timeout = v["planner_path_timeout"]
        self.keep_running = v["keep_running"]
        if self.source not in SOURCES:
            raise ParameterValueError(f"via_points_source must be one of {list(SOURCES)}, got {self.source!r}")
        if self.time_parameterization not in TIMINGS:
            raise ParameterValueError(f"time_parameterization must be one of {list(TIMINGS)}, "
                                      f"got {self.time_parameterization!r}")
        if self.smooth and self.time_parameterization == "toppra":
            raise ParameterValueError("smooth:=true selects the 'spline' timing; it cannot be combined with "
                                      "time_parameterization:=toppra")
        self.timing = "spline" if self.smooth else self.time_parameterization
        if self.source == "cartesian" and self.cartesian_target is None:
            raise ParameterValueError("via_points_source 'cartesian' needs cartesian_target:=\"[x, y, z]\" "
                                      "(metres, frame world)")
        for name in ("controller_action_topic", "planner_path_topic", "obstacle_topic"):
            value = self.get_parameter(name).value
            try:
                validate_topic_name(value)
            except InvalidTopicNameException as exc:
                first_line = str(exc).strip().splitlines()[0] if str(exc).strip() else "invalid"
                reason = first_line.split(":", 1)[-1].strip().rstrip(":")
                raise ParameterValueError(f"{name} {value!r} is not a valid topic name ({reason})") from None
        if not self.marker_frame.strip():
            raise ParameterValueError("marker_frame must not be empty")

    # ---------------------------------------------------------------- inputs
    def joint_state_callback(self, msg: JointState) -> None:
        try:
            q = joint_state_to_q(msg, self.joint_names)
        except MissingJointsError:
            return  # another publisher's joints: wait for a state of ours
        first = self.q0 is None
        self.q0 = q
        if first:
            self.get_logger().info(f"Updated q0 with joint states: {np.round(self.q0, 4).tolist()}")

    def planned_path_callback(self, msg: JointTrajectory) -> None:
        if self.goal_sent:
            return
        try:
            points = joint_trajectory_to_via_points(msg, self.joint_names)
        except ValueError as exc:
            # The planner publishes its path once (latched): waiting for a better one would hang.
            self._fail(f"The planned path on {self.resolve_topic_name(self.planner_path_topic)} is unusable: {exc}")
            return
        self.planned_via_points = points
        self.plan = None  # rebuild from the newest path
        self.get_logger().info(f"Received a planned path with {len(points)} waypoints")

    def obstacle_callback(self, msg: MarkerArray) -> None:
        try:
            scene = scene_from_marker_array(msg)
        except ValueError as exc:
            self.get_logger().warn(f"Ignoring obstacles on {self.obstacle_topic}: {exc}")
            return
        first, old = self.scene is None, self.scene
        self.scene = scene
        if first:
            self.get_logger().info(f"Received {len(scene.boxes)} obstacles on {self.obstacle_topic}")
        change = "" if first else describe_scene_change(old, scene)
        if change and not self.goal_sent:
            self.clearance_checked = False  # check the trajectory against the new scene before sending
        if change and self.goal_handle is not None and not self.abort_reason:
            self.check_remaining_path(change)
        if self.plan is not None and not self.clearance_checked:
            self.check_clearance()

    # ---------------------------------------------------------------- trajectory
    def cartesian_via_points(self) -> np.ndarray | None:
        """The straight tool line from the current configuration, or None (and exit 1) when the
        target is unreachable, in collision on every branch, or the line is achieved only in part."""
        checker = ArmCollisionChecker(self.scene if self.scene is not None else Scene("no obstacles"),
                                      robot=self.robot, clearance=0.0)
        where = np.round(self.cartesian_target, 4).tolist()
        ik = ToolIK(self.robot).solve(self.cartesian_target)
        if not ik.reachable:
            self._fail(f"Cartesian target {where} is unreachable: {ik.reason}")
            return None
        free = checker.valid(ik.configurations)
        self.get_logger().info(ik.summary() + "; in collision: " + (", ".join(
            b for b, ok in zip(ik.branches, free) if not ok) or "none"))
        if not free.any():
            reasons = "; ".join(f"{s.branch}: {checker.why_invalid(s.q)}" for s in ik.solutions)
            self._fail(f"Cartesian target {where} is inside an obstacle: every IK branch collides ({reasons})")
            return None
        self.cartesian = arm_cartesian_path(self.q0, self.cartesian_target, checker=checker,
                                            step=self.cartesian_step,
                                            jump_threshold=self.cartesian_jump_threshold)
        self.get_logger().info(self.cartesian.summary())
        if not self.cartesian.complete:
            self._fail(f"Cartesian path achieved only fraction {self.cartesian.fraction:.3f} of the line "
                       f"({self.cartesian.stop}): {self.cartesian.reason}; not sending a partial path")
            return None
        if self.cartesian.path.shape[0] < 2:
            self._fail(f"The tool is already at the Cartesian target {where}; nothing to do")
            return None
        if self.timing == "cubic":
            self.get_logger().warn(
                f"Rest-to-rest cubics stop the arm at each of the {self.cartesian.path.shape[0]} samples of the "
                "line; time_parameterization:=toppra moves along it at the limits without stopping")
        return self.cartesian.path

    def _via_points(self) -> np.ndarray | None:
        if self.source == "cartesian":
            return self.cartesian_via_points()
        points = lab_via_points() if self.source == "default" else self.planned_via_points
        if points is None:
            return None
        if np.max(np.abs(points[0] - self.q0)) > START_TOLERANCE:
            # A controller takes a first point at t = 0 as is: the arm would jump. Start from where it is.
            self.get_logger().warn(
                f"The robot is at {np.round(self.q0, 3).tolist()}, not at the first via point "
                f"{np.round(points[0], 3).tolist()}; adding a segment from the current state")
            points = np.vstack([self.q0, points])
        return points

    def build_trajectory(self) -> bool:
        """Build the trajectory, markers and clearance report; False (and exit code 1) if unusable."""
        points = self._via_points()
        if points is None:  # the reason is logged
            return False
        outside = [i for i, q in enumerate(points) if not self.robot.within_limits(q)]
        if outside:
            i = outside[0]
            return self._fail(f"Via point {i} {np.round(points[i], 3).tolist()} is outside the joint limits "
                              f"[{self.robot.lower.min():.2f}, {self.robot.upper.max():.2f}] rad")
        limits = (self.robot.velocity_limit, self.robot.acceleration_limit) if self.time_from_limits else (None, None)
        try:
            if self.timing == "toppra":
                self.plan = toppra_trajectory(points, self.robot.velocity_limit, self.robot.acceleration_limit)
            else:
                self.plan = via_point_trajectory(points, self.duration, self.points_per_segment,
                                                 smooth="spline" if self.timing == "spline" else None,
                                                 velocity_limit=limits[0], acceleration_limit=limits[1])
        except (ValueError, ToppraUnavailable) as exc:
            return self._fail(f"Cannot build a trajectory through the via points: {exc}")
        if self.timing == "toppra":  # 10 ms samples: at most 0.0125 rad apart
            self.dense_times, self.dense_q = self.plan.samples.times, self.plan.samples.positions
        else:
            self.dense_times = np.concatenate([np.linspace(s.t0, s.tf, DENSE_POINTS_PER_SEGMENT)
                                               for s in self.plan.trajectory.segments])
            self.dense_q = self.plan.trajectory.position(self.dense_times)
        ee_path = self.robot.tool_positions(self.dense_q)
        via_ee = self.robot.tool_positions(points)
        self.markers = via_point_marker_array(ee_path, via_ee, self.marker_frame, self.marker_scale)
        pose = PoseStamped()
        pose.header.frame_id = self.marker_frame
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (float(x) for x in via_ee[-1])
        pose.pose.orientation.w = 1.0
        self.ee_pose_pub.publish(pose)
        self.publish_markers()
        v_peak = self.plan.peak_velocity if self.timing == "toppra" else peak_rates(self.plan.trajectory)[0]
        too_fast = np.nonzero(v_peak > self.robot.velocity_limit + 1e-9)[0]
        if too_fast.size:
            j = int(too_fast[np.argmax(v_peak[too_fast])])
            self.get_logger().warn(
                f"The trajectory needs {v_peak[j]:.3f} rad/s on {self.joint_names[j]}, above the URDF velocity "
                f"limit {self.robot.velocity_limit[j]:.2f} rad/s; the controller may reject it (use a longer "
                "trajectory_duration or time_from_limits:=true)")
        self.get_logger().info(
            f"Built a {TIMINGS[self.timing]} trajectory through {len(points)} via points: {self.plan.num_points} "
            f"points over {self.plan.duration:.2f} s")
        if self.timing == "toppra":
            self.get_logger().info(
                f"TOPP-RA: optimum {self.plan.optimal_duration:.2f} s on {self.plan.gridpoints} grid points, "
                f"slowed down x{self.plan.stretch:.3f} so that the executed quintics keep the limits; peaks "
                f"{np.round(self.plan.peak_velocity, 3).tolist()} rad/s (limit "
                f"{np.round(self.robot.velocity_limit, 3).tolist()}), {np.round(self.plan.peak_acceleration, 3).tolist()} "
                f"rad/s^2 (limit {np.round(self.robot.acceleration_limit, 3).tolist()})")
        if self.cartesian is not None:
            off = float(np.max(line_distances(ee_path, self.cartesian.points[0], self.cartesian.target)))
            self.get_logger().info(f"The timed trajectory keeps the tool within {1000 * off:.2f} mm of the line "
                                   f"(IK branch {self.cartesian.branch})")
        return True

    def check_clearance(self) -> bool:
        """Log the smallest obstacle distance along the trajectory; False if it collides.

        Rest-to-rest cubic segments move along the straight joint-space edges between via points
        (q_i + s(t)·Δq), so they sweep the same configurations a planner checked; a smooth spline
        leaves those edges, which is why the check runs on the trajectory itself, densely sampled.
        """
        checker = ArmCollisionChecker(self.scene, robot=self.robot, clearance=0.0)
        self.clearance_checked = True
        self.clearance_ok = False
        distances = checker.clearances(self.dense_q)
        valid = checker.valid(self.dense_q)  # also catches self-collision
        if not np.isfinite(distances).any() and valid.all():
            self.get_logger().info("The scene has no obstacles; nothing to keep clear of")
            self.clearance_ok = True
            return True
        k = int(np.argmin(distances)) if valid.all() else int(np.argmin(valid))
        where = f"at t = {self.dense_times[k]:.2f} s, q = {np.round(self.dense_q[k], 3).tolist()}"
        if not valid.all():
            self.get_logger().error(f"The trajectory collides {where}: {checker.why_invalid(self.dense_q[k])}")
            return False
        closest = float(distances[k])
        pair = min((d, a, b) for a, b, kind, d in checker.signed_distances(self.dense_q[k]) if kind == "obstacle")
        message = (f"Minimum obstacle clearance along the trajectory: {closest:.3f} m "
                   f"({pair[1]} to {pair[2]} {where})")
        if closest < self.clearance_warning:
            self.get_logger().warn(f"{message}; closer than the planners' {self.clearance_warning:.3f} m clearance")
        else:
            self.get_logger().info(message)
        self.clearance_ok = True
        return True

    def check_remaining_path(self, change: str) -> None:
        """The scene changed under a running goal: cancel it if the rest of the trajectory collides.

        Where the arm is: the dense sample nearest to the last joint state, searched forward from
        the previous match and no further than 1 s ahead of the schedule (so a path that comes
        back near an earlier configuration cannot be mistaken for its end).
        """
        elapsed = time.monotonic() - self._goal_accepted_at
        last = int(np.searchsorted(self.dense_times, elapsed + 1.0, side="right"))
        window = self.dense_q[self._progress:max(last, self._progress + 1)]
        if self.q0 is not None and len(window):
            self._progress += int(np.argmin(np.max(np.abs(window - self.q0), axis=1)))
        rest = self.dense_q[self._progress:]
        if self.q0 is not None:
            rest = np.vstack([self.q0, rest])
        checker = ArmCollisionChecker(self.scene, robot=self.robot, clearance=0.0)
        valid = checker.valid(rest)
        if valid.all():
            self.get_logger().info(f"Scene changed ({change}): the rest of the trajectory is still "
                                   "collision-free")
            return
        k = int(np.argmin(valid))
        t = self.dense_times[min(self._progress + max(k - 1, 0), len(self.dense_times) - 1)]
        self.abort_reason = (f"the scene changed ({change}) and the remaining trajectory collides at "
                             f"t = {t:.2f} s, q = {np.round(rest[k], 3).tolist()}: {checker.why_invalid(rest[k])}")
        self.get_logger().error(f"Cancelling the trajectory goal: {self.abort_reason}")
        self.goal_handle.cancel_goal_async()

    # ---------------------------------------------------------------- sending
    def _wait(self, key: str, message: str, warn: bool = False) -> None:
        """Log a waiting message (the lab prints "Waiting for joint states..." on every tick)."""
        if key == "joint_states" or key not in self._waiting_logged:
            # Two call sites: rclpy's logger caches each call site's severity and raises
            # "Logger severity cannot be changed between calls" if one line logs at two levels.
            if warn:
                self.get_logger().warning(message)
            else:
                self.get_logger().info(message)
            self._waiting_logged.add(key)

    def _path_publishers(self) -> str:
        """Who publishes the planner path topic, for the waiting and timeout lines."""
        topic = self.resolve_topic_name(self.planner_path_topic)
        names = sorted({info.node_name for info in self.get_publishers_info_by_topic(topic)})
        if names:
            return (f"{', '.join(names)} publishes it but has sent no path yet (still planning, "
                    "or its planning failed)")
        others = [t for t in PLANNER_TOPICS if self.resolve_topic_name(t) != topic
                  and self.count_publishers(self.resolve_topic_name(t))]
        if others:
            return (f"no node publishes it, but {self.resolve_topic_name(others[0])} has a "
                    f"publisher: set planner_path_topic:={others[0]}")
        return ("no node publishes it yet: start informed_rrts_planner (or sampling_based_planner "
                "with planner_path_topic:=smpb_planner/jsp_path)")

    def _wait_for_planned_path(self) -> bool:
        """True while the planned path is missing; logs every PATH_WAIT_LOG_PERIOD s and ends the
        node (exit 1) once planner_path_timeout has passed."""
        if self.source != "planner" or self.planned_via_points is not None:
            return False
        topic = self.resolve_topic_name(self.planner_path_topic)
        waited = time.monotonic() - self._started
        limit = self.planner_path_timeout
        if limit > 0 and waited >= limit:
            self._fail(f"No planned path on {topic} within planner_path_timeout = {limit:g} s: "
                       f"{self._path_publishers()}. Start the planner before or together with "
                       "this node, or raise planner_path_timeout (0 waits forever).")
            return True
        slot = int(waited // PATH_WAIT_LOG_PERIOD)
        if slot != self._path_wait_logged:
            self._path_wait_logged = slot
            budget = f"{waited:.0f} s of {limit:g} s" if limit > 0 else f"{waited:.0f} s, no limit"
            self.get_logger().info(f"Waiting for a planned path on {topic} ({budget}): "
                                   f"{self._path_publishers()}")
        return True

    def _keep_waiting_for_obstacles(self) -> bool:
        """True (and a waiting line) while the scene is missing and worth waiting for.

        Obstacles are latched, so a publisher started together with us delivers them within a
        moment: OBSTACLE_WAIT_TICKS when nobody publishes the topic yet, and as long as
        OBSTACLE_PUBLISHER_WAIT_TICKS while a publisher exists (its message is on the way).
        """
        if self.scene is not None:
            return False
        publishing = self.count_publishers(self.resolve_topic_name(self.obstacle_topic)) > 0
        limit = OBSTACLE_PUBLISHER_WAIT_TICKS if publishing else OBSTACLE_WAIT_TICKS
        if self._obstacle_ticks >= limit:
            return False
        self._obstacle_ticks += 1
        self._wait("obstacles", f"Waiting for obstacles on {self.obstacle_topic}...")
        return True

    def send_trajectory_goal(self) -> None:
        """Timer callback (send_traj_goal_timer): send the trajectory once everything is there."""
        if self.goal_sent:
            self.get_logger().info("Goal already active; skipping send.")
            return
        waiting_for_path = self._wait_for_planned_path()
        if self.exit_code is not None:  # planner_path_timeout is up
            return
        if self.q0 is None:
            self._wait("joint_states", "Waiting for joint states...")
            return
        if waiting_for_path:
            return
        if self.plan is None:
            if self.source == "cartesian" and self._keep_waiting_for_obstacles():
                return  # the line is collision-checked: give the scene a moment
            self.clearance_checked = False
            if not self.build_trajectory():
                return
        if self._keep_waiting_for_obstacles():
            return
        if self.scene is not None and not self.clearance_checked:
            self.check_clearance()
        if self.clearance_checked and not self.clearance_ok:
            self._fail("Not sending a trajectory that collides with an obstacle")
            return
        if not self.action_client.server_is_ready():
            self._wait("server", "Trajectory controller action server not available", warn=True)
            return
        if self.scene is None:
            self.get_logger().info(f"No obstacles on {self.obstacle_topic}; checking clearance if they arrive")
        goal = FollowJointTrajectory.Goal()
        goal.trajectory = samples_to_joint_trajectory(self.plan.samples, self.joint_names)
        self.get_logger().info(f"Sending {self.plan.num_points}-point VIA trajectory to controller")
        future = self.action_client.send_goal_async(goal)
        future.add_done_callback(self.goal_response_callback)
        self.goal_sent = True
        # Exercise 2c: stop the timer right away, so exactly one goal is ever sent.
        self.send_traj_goal_timer.cancel()

    def goal_response_callback(self, future) -> None:
        goal_handle = future.result()
        if not goal_handle.accepted:
            # A rejected goal carries no result; the controller logs its reason.
            self._fail("Trajectory goal rejected by controller (its log says why)")
            return
        self.get_logger().info("Trajectory goal accepted")
        self.goal_handle, self._goal_accepted_at, self._progress = goal_handle, time.monotonic(), 0
        goal_handle.get_result_async().add_done_callback(self.get_result_callback)

    def get_result_callback(self, future) -> None:
        response = future.result()
        result = response.result
        self.goal_handle = None
        if self.abort_reason:
            self._fail(f"Trajectory execution aborted by {NODE_NAME}: {self.abort_reason} "
                       f"(controller status {response.status}: {result.error_string or 'no reason given'})")
            return
        if response.status == GoalStatus.STATUS_SUCCEEDED and result.error_code == result.SUCCESSFUL:
            self.get_logger().info(result.error_string or "Goal successfully reached!")
            self.result_succeeded = True
            if not self.keep_running:
                self.exit_code = EXIT_SUCCESS
            return
        status = {GoalStatus.STATUS_ABORTED: "aborted", GoalStatus.STATUS_CANCELED: "canceled"}.get(
            response.status, f"status {response.status}")
        self._fail(f"Trajectory execution {status} (error_code {result.error_code}): "
                   f"{result.error_string or 'no reason given'}")

    def _fail(self, message: str) -> bool:
        self.get_logger().error(message)
        self.send_traj_goal_timer.cancel()
        self.exit_code = EXIT_FAILURE
        return False

    def publish_markers(self) -> None:
        if self.markers is None:
            return
        stamp = self.get_clock().now().to_msg()
        for marker in self.markers.markers:
            marker.header.stamp = stamp
        self.marker_pub.publish(self.markers)


def _parse_target(value) -> np.ndarray | None:
    """cartesian_target as three finite floats (a double/integer array, or text "x, y, z"), or None."""
    if value is None:
        return None
    shown = repr(value) if len(repr(value)) <= 60 else repr(value)[:57] + "..."
    if isinstance(value, str):
        parts = value.strip().strip("[]").replace(",", " ").split()
    elif isinstance(value, (list, tuple)) or hasattr(value, "tolist"):
        parts = list(value)
    else:
        parts = []
    try:
        if any(isinstance(v, bool) for v in parts):
            raise ValueError
        target = np.array([float(v) for v in parts], dtype=float)
    except (TypeError, ValueError):
        target = np.empty(0)
    if target.shape != (3,) or not np.all(np.isfinite(target)):
        raise ParameterValueError(f"cartesian_target must be three finite numbers [x, y, z] in metres "
                                  f"(frame world), got {shown}")
    return target


def build_parser() -> NodeArgumentParser:
    return NodeArgumentParser("via_point_trajectory", __doc__.strip(), PARAMETERS,
                              ros_args_example="--ros-args -p via_points_source:=planner")


def main(args=None) -> int:
    """``args``: the command line after the program name (default ``sys.argv[1:]``)."""
    return run_node(
        "via_point_trajectory", ViaPointTrajectoryNode, build_parser(), args=args,
        user_errors=(ParameterValueError, InvalidTopicNameException),
        exit_status=lambda node: node.exit_code,
        # Ctrl-C after a success with keep_running is a normal end; before the result it is not.
        interrupted=lambda node: EXIT_SUCCESS if node is not None and node.result_succeeded else EXIT_FAILURE)


if __name__ == "__main__":
    sys.exit(main())
