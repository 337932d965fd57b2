"""scripts/demo: plan, execute, record and draw one motion of the 3R arm, headless, in one command.

The whole stack runs as real ROS 2 processes on a private DDS domain:

1. ``robot_3r_bringup`` — the kinematic simulator (``/joint_states``, the
   FollowJointTrajectory action), ``simple_obstacle_publisher`` and ``robot_geom_publisher``;
2. ``robot_3r_record`` — records every topic we publish into ``out/demo.mcap``;
3. ``informed_rrts_planner`` — Informed RRT* from the arm's state to the goal (default arm_ready),
   publishes the path on ``inf_smpb_planner/jsp_path``;
4. ``via_point_trajectory`` with ``via_points_source:=planner`` — turns the planned waypoints into
   rest-to-rest cubic segments timed from the URDF limits (``--timing`` chooses the spline or
   TOPP-RA instead) and sends them to the simulator.

With ``--cartesian X Y Z`` there is no planner: ``via_point_trajectory`` with
``via_points_source:=cartesian`` moves the tool on a straight line from where it is to (X, Y, Z)
(frame ``world``, m), on the IK branch of the arm's start, timed by TOPP-RA unless ``--timing``
says otherwise. The summary names the time parameterisation, and the IK branch and the fraction
of the line for a Cartesian run.

Then ``out/demo.png`` (obstacles, arm at start and goal, planned and executed end-effector paths)
and ``out/demo.gif`` (plus ``out/demo.mp4`` with imageio-ffmpeg) are drawn from the recording by
:mod:`robot_3r_sim.tools.render`, and a summary is printed. Process logs go to ``out/logs/``.
"""
from __future__ import annotations

import argparse
import os
import pathlib
import random
import re
import subprocess
import sys
import time

import numpy as np

from robot_3r_description.cli_types import OneLineArgumentParser
from robot_3r_description.expr import AngleExpressionError, parse_angle, shield_negative_angles
from robot_3r_description.processes import stop_process, stop_processes

#: A goal that is free (0.1 m clearance) in the dense ring and that Informed RRT* reaches; the
#: lab's arm_ready is inside post 4 there (lab5_facts.md, surprise 7).
DENSE_DEFAULT_GOAL = (-1.5, 0.6, 1.4)
EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2
#: --timing -> (via_point_trajectory parameters, the summary's words)
TIMINGS = ("cubic", "spline", "toppra")
TIMING_PARAMETERS = {
    "cubic": (["time_parameterization:=cubic", "time_from_limits:=true"],
              "rest-to-rest cubics timed from the URDF limits"),
    "spline": (["time_parameterization:=spline", "time_from_limits:=true"],
               "clamped cubic spline timed from the URDF limits"),
    "toppra": (["time_parameterization:=toppra"],
               "TOPP-RA, time-optimal within the velocity and joint_limits.yaml acceleration limits"),
}


class DemoError(RuntimeError):
    """A step of the demo failed; the message is one line for the user."""


def _repo_root() -> pathlib.Path:
    return pathlib.Path(__file__).resolve().parents[3]  # <repo>/robot_3r_sim/robot_3r_sim/bringup/demo.py


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineArgumentParser(
        prog="scripts/demo",
        description="Run the robot_3r stack headless once: simulator, obstacles, Informed RRT* to a goal, "
                    "the via-point trajectory of the planned path, and a recorder; then write out/demo.mcap, "
                    "out/demo.png and out/demo.gif (and out/demo.mp4 with imageio-ffmpeg) and print a summary.",
        epilog="examples:\n"
               "  scripts/demo\n"
               "  scripts/demo --dense\n"
               "  scripts/demo --goal 1.2 0.5 'pi/3' --seed 7\n"
               "  scripts/demo --goal -pi/2 0.6 1.4 --dense --out /tmp/run\n"
               "  scripts/demo --timing toppra\n"
               "  scripts/demo --cartesian 0.4 0.3 1.5",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dense", action="store_true", help="the 10-post ring instead of the lab's 2 posts")
    parser.add_argument("--goal", nargs=3, metavar=("Q1", "Q2", "Q3"), default=None,
                        help="goal joint angles in rad, numbers or expressions such as pi/3 "
                             f"(default: arm_ready, or {list(DENSE_DEFAULT_GOAL)} with --dense)")
    parser.add_argument("--cartesian", nargs=3, metavar=("X", "Y", "Z"), type=float, default=None,
                        help="instead of planning: move the tool on a straight line to (X, Y, Z) in frame "
                             "world, metres (via_points_source:=cartesian)")
    parser.add_argument("--timing", choices=TIMINGS, default=None,
                        help="time parameterisation of the trajectory: cubic (rest-to-rest, from the URDF "
                             "limits), spline (smooth, from the limits) or toppra (time-optimal); default "
                             "cubic, toppra with --cartesian")
    parser.add_argument("--seed", type=int, default=42, help="planner random_seed (default: 42)")
    parser.add_argument("--out", type=pathlib.Path, default=None, help="output folder (default: out/)")
    parser.add_argument("--fps", type=float, default=10.0, help="animation frames per second (default: 10)")
    parser.add_argument("--max-frames", type=int, default=100, help="most animation frames (default: 100)")
    parser.add_argument("--no-animation", action="store_true", help="skip the GIF/MP4 (faster)")
    parser.add_argument("--timeout", type=float, default=240.0,
                        help="give up after this many seconds (default: 240)")
    return parser


def _parse_goal(parser, texts) -> np.ndarray | None:
    if texts is None:
        return None
    try:
        return np.array([parse_angle(t) for t in texts])
    except AngleExpressionError as exc:
        parser.error(f"--goal: {exc}")


def ros_environment() -> dict:
    """This process's environment with a private ROS domain on localhost for the demo's nodes."""
    env = dict(os.environ)
    if "ROS_DOMAIN_ID" not in env:
        # Another demo or a user's nodes on the default domain must not hear (or answer) ours.
        env["ROS_DOMAIN_ID"] = str(random.SystemRandom().randint(1, 101))
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    profile = _repo_root() / "tests" / "fastdds_fast_discovery.xml"
    if "FASTRTPS_DEFAULT_PROFILES_FILE" not in env and profile.is_file():
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(profile)  # discovery in ms instead of ~2 s
    env["PYTHONUNBUFFERED"] = "1"
    env.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
    return env


class Child:
    """One of the demo's processes, output to a log file, stopped with SIGINT → SIGTERM → SIGKILL."""

    def __init__(self, name: str, argv: list[str], env: dict, log_dir: pathlib.Path):
        self.name = name
        self.log_path = log_dir / f"{name}.log"
        self._log = open(self.log_path, "w")
        bin_dir = pathlib.Path(sys.executable).parent
        executable = bin_dir / argv[0]
        self.proc = subprocess.Popen([str(executable)] + argv[1:], stdout=self._log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, env=env, start_new_session=True)

    def output(self) -> str:
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text(errors="replace")

    def wait_for(self, pattern: str, deadline: float) -> re.Match:
        regex = re.compile(pattern, re.MULTILINE)
        while True:
            match = regex.search(self.output())
            if match:
                return match
            if self.proc.poll() is not None:
                raise DemoError(f"{self.name} exited ({self.proc.returncode}) early; see {self.log_path}")
            if time.monotonic() > deadline:
                raise DemoError(f"timed out waiting for {self.name}; see {self.log_path}")
            time.sleep(0.05)

    def stop(self) -> int | None:
        stop_process(self.proc, group=True)
        self._log.close()
        return self.proc.returncode


def stop_all(children: list[Child]) -> None:
    """Stop every child at the same time (each one takes up to a second to shut down)."""
    stop_processes([child.proc for child in children], group=True)
    for child in children:
        child.stop()


def _auto_preset(args) -> bool:
    """The planner runs with planning_preset:=auto for --dense or --goal; the lab run keeps the lab's."""
    return bool(args.dense or args.goal is not None)


def _check_goal(goal: np.ndarray, dense: bool) -> None:
    """The goal must be within the joint limits and collision-free with the planners' 0.1 m clearance."""
    from robot_3r_description.collision import ArmCollisionChecker

    checker = ArmCollisionChecker("dense" if dense else "sparse", clearance=0.1)
    if not checker.is_valid(goal):
        scene = "dense" if dense else "sparse"
        raise ValueError(f"goal {np.round(goal, 4).tolist()} is not valid in the {scene} scene: "
                         f"{checker.why_invalid(goal)}")


def _float_list(values) -> str:
    """A ROS double-array parameter value; fixed-point so that every entry parses as a double."""
    return "[" + ", ".join(f"{float(v):.10f}" for v in values) + "]"


def _planner_summary(log: str) -> dict:
    """Cost, waypoints and planning time from the informed planner's log lines."""
    summary = {}
    cost = re.search(r"Final Informed RRT\* solution cost: ([0-9.]+)", log)
    waypoints = re.search(r"Publishing final path with (\d+) waypoints", log)
    attempt_times = [float(t) for t in re.findall(r"Planning metrics: .*?, ([0-9.]+) s$", log, re.MULTILINE)]
    attempts = re.findall(r"Planning attempt (\d+)/(\d+)", log)
    if cost:
        summary["cost"] = float(cost.group(1))
    if waypoints:
        summary["waypoints"] = int(waypoints.group(1))
    if attempt_times:
        summary["planning_time"] = sum(attempt_times)
    if attempts:
        summary["attempts"] = int(attempts[-1][0])
    return summary


def machine_line(load_before: float | None) -> str:
    """CPU count and load, printed with the timings: they depend on both (a loaded 2-core box plans
    several times slower than a quiet one)."""
    cpus = os.cpu_count() or 1
    if load_before is None:  # os.getloadavg is missing on some platforms
        return f"{cpus} CPUs"
    return (f"{cpus} CPUs, 1-min load average {load_before:.2f} before the run, "
            f"{os.getloadavg()[0]:.2f} after")


def _load_average() -> float | None:
    try:
        return os.getloadavg()[0]
    except (AttributeError, OSError):
        return None


def run_demo(args, goal: np.ndarray | None) -> int:
    from robot_3r_description.model import load_robot

    began = time.monotonic()
    load_before = _load_average()
    deadline = began + args.timeout
    robot = load_robot()
    target = None if args.cartesian is None else np.array(args.cartesian, dtype=float)
    timing = args.timing or ("toppra" if target is not None else "cubic")
    if target is None:
        if goal is None:
            goal = np.array(DENSE_DEFAULT_GOAL) if args.dense else np.array(robot.named_states["arm_ready"])
        if not robot.within_limits(goal):
            raise ValueError(f"goal {np.round(goal, 4).tolist()} is outside the joint limits "
                             f"[{robot.lower.min():.2f}, {robot.upper.max():.2f}] rad")
        _check_goal(goal, args.dense)

    out = (args.out or pathlib.Path("out")).resolve()
    logs = out / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    mcap_path = out / "demo.mcap"
    if mcap_path.exists():
        mcap_path.unlink()
    env = ros_environment()
    scene = "dense" if args.dense else "sparse"
    what = (f"goal {np.round(goal, 4).tolist()}, seed {args.seed}" if target is None
            else f"Cartesian target {np.round(target, 4).tolist()} m")
    print(f"[demo] scene {scene}, {what}, timing {timing}, "
          f"ROS_DOMAIN_ID {env['ROS_DOMAIN_ID']}; logs in {os.path.relpath(logs)}")

    children: list[Child] = []

    def start(name, argv):
        child = Child(name, argv, env, logs)
        children.append(child)
        return child

    result_line, via_code = "not run", None
    try:
        # Everything starts at once: each node waits for what it needs (joint states, obstacles,
        # the planned path), and the recorder picks up latched topics whenever it subscribes.
        bringup = start("bringup", ["robot_3r_bringup", "--is_dense", "true" if args.dense else "false",
                                    "--run_headless", "true",
                                    # keep every joint state for the recording, even on a busy machine
                                    "--ros-args", "-p", "joint_states_depth:=200"])
        recorder = start("recorder", ["robot_3r_record", "-o", str(mcap_path), "--discovery-period", "0.05"])
        planner = None if target is not None else start("planner", [
            "informed_rrts_planner", "--ros-args",
            "-p", f"goal_config:={_float_list(goal)}",
            "-p", f"random_seed:={int(args.seed)}",
            # The manual's Exercise 1 command: goal-biased first tree, then
            # informed refinement (uniform sampling alone leaves a long
            # first path that 10 x 300 iterations cannot fully straighten).
            "-p", "use_goal_biased_sampling:=true"]
            # A scene or goal the lab's parameters were not made for: the problem-derived
            # preset (RRT-Connect first path, simplification, informed refinement).
            + (["-p", "planning_preset:=auto"] if _auto_preset(args) else []))
        source = (["via_points_source:=planner"] if target is None else
                  ["via_points_source:=cartesian", f"cartesian_target:={_float_list(target)}"])
        via_argv = ["via_point_trajectory", "--ros-args"]
        for parameter in source + TIMING_PARAMETERS[timing][0]:
            via_argv += ["-p", parameter]
        via = start("via_point_trajectory", via_argv)
        recorder.wait_for(r"^Recording /joint_states ", deadline)
        print("[demo] planning with Informed RRT* ..." if planner is not None else
              "[demo] following the straight tool line ...")
        while via.proc.poll() is None:
            if planner is not None and planner.proc.poll() is not None and \
                    "Publishing final path" not in planner.output():
                raise DemoError(f"the planner stopped without a path; see {planner.log_path}")
            if bringup.proc.poll() is not None:
                raise DemoError(f"the simulator stopped; see {bringup.log_path}")
            if time.monotonic() > deadline:
                raise DemoError(f"no result within {args.timeout:g} s; see {logs}")
            time.sleep(0.1)
        via_code = via.proc.returncode
        via_log = via.output()
        results = re.findall(r"\] \[via_point_trajectory_node\]: (Goal successfully reached!|"
                             r"Trajectory goal rejected.*|Trajectory execution.*|The trajectory collides.*|"
                             r"Cartesian .*)$",
                             via_log, re.MULTILINE)
        result_line = results[-1] if results else f"exit code {via_code}"
        recorder.stop()
        if not recorder.output().count("Wrote "):
            raise DemoError(f"the recorder did not close {mcap_path}; see {recorder.log_path}")
    finally:
        stop_all(children)
    executed_at = time.monotonic()

    planner_info = {} if planner is None else _planner_summary((logs / "planner.log").read_text(errors="replace"))
    via_log = (logs / "via_point_trajectory.log").read_text(errors="replace")
    built = re.search(r"through (\d+) via points: (\d+) points over ([0-9.]+) s", via_log)
    line = re.search(r"Cartesian path to .*\((\d+) steps of ([0-9.e-]+) m on ([\w/]+)\): fraction ([0-9.]+)",
                     via_log)
    clearance = re.search(r"Minimum obstacle clearance along the trajectory: ([0-9.]+) m", via_log)

    from robot_3r_sim.tools import render
    recording = render.load_recording(mcap_path)
    title = (f"robot_3r demo: Informed RRT* to {np.round(goal, 2).tolist()} ({scene} scene)" if target is None
             else f"robot_3r demo: Cartesian line to {np.round(target, 3).tolist()} m ({scene} scene)")
    if "cost" in planner_info and "waypoints" in planner_info:
        title += f"\npath cost {planner_info['cost']:.3f} rad, {planner_info['waypoints']} waypoints, seed {args.seed}"
    written = [render.render_png(recording, robot, out / "demo.png", title=title)]
    if not args.no_animation:
        written += render.render_animation(recording, robot, out, "demo", fps=args.fps,
                                           max_frames=args.max_frames)
    if target is None:
        final_error = f"{float(np.max(np.abs(recording.end - goal))):.2e} rad"
    else:
        final_error = f"{float(np.linalg.norm(robot.tool_positions(recording.end)[0] - target)):.2e} m"

    print("[demo] summary")
    if planner is not None:
        preset = "planning_preset auto, " if _auto_preset(args) else ""
        print(f"  planner:          informed_rrts_planner (Informed RRT*, {preset}seed {args.seed})")
    else:
        print(f"  Cartesian target: {np.round(target, 4).tolist()} m (frame world), no planner")
    if line:
        print(f"  Cartesian line:   fraction {float(line.group(4)):.3f} of {line.group(1)} steps of "
              f"{float(line.group(2)):g} m")
        print(f"  IK branch:        {line.group(3)} (the start configuration's)")
    if "cost" in planner_info:
        print(f"  path cost:        {planner_info['cost']:.3f} rad")
    if "waypoints" in planner_info:
        print(f"  waypoints:        {planner_info['waypoints']}")
    if "planning_time" in planner_info:
        print(f"  planning time:    {planner_info['planning_time']:.2f} s "
              f"({planner_info.get('attempts', '?')} attempts)")
    print(f"  timing:           time_parameterization:={timing}")
    if built:
        print(f"  trajectory:       {built.group(2)} points over {float(built.group(3)):.2f} s "
              f"({TIMING_PARAMETERS[timing][1]})")
    if clearance:
        print(f"  min clearance:    {float(clearance.group(1)):.3f} m")
    print(f"  execution:        {result_line}")
    print(f"  final {'joint' if target is None else 'tool'} error: {final_error}")
    for path in [mcap_path] + written:
        print(f"  wrote             {os.path.relpath(path)}")
    print(f"  wall time:        {time.monotonic() - began:.1f} s "
          f"(stack {executed_at - began:.1f} s, drawing {time.monotonic() - executed_at:.1f} s)")
    print(f"  machine:          {machine_line(load_before)}")
    return EXIT_OK if via_code == 0 else EXIT_FAILED


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(shield_negative_angles(list(sys.argv[1:] if argv is None else argv)))
    goal = _parse_goal(parser, args.goal)
    if args.cartesian is not None:
        if args.goal is not None:
            parser.error("--cartesian and --goal exclude each other (a tool line needs no planned goal)")
        if not all(np.isfinite(args.cartesian)):
            parser.error(f"--cartesian must be three finite numbers (m), got {args.cartesian}")
    if args.seed < 0:
        parser.error("--seed must be >= 0")
    if not (np.isfinite(args.fps) and args.fps > 0):
        parser.error("--fps must be a positive number")
    if not 2 <= args.max_frames <= 2000:
        parser.error("--max-frames must be between 2 and 2000")
    if not (np.isfinite(args.timeout) and args.timeout > 0):
        parser.error("--timeout must be a positive number of seconds")
    try:
        return run_demo(args, goal)
    except ValueError as exc:
        print(f"scripts/demo: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except DemoError as exc:
        print(f"scripts/demo: error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("scripts/demo: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
