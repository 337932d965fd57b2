"""robot_3r_render: turn a recorded MCAP of a robot_3r run into a picture and an animation.

Reads the topics our nodes publish (any that are present):

===========================  ===================================  ==================================
topic                        type                                 drawn as
===========================  ===================================  ==================================
/joint_states                sensor_msgs/JointState               arm at start and end, executed
                                                                  end-effector path, the animation
/obstacle_markers            visualization_msgs/MarkerArray       obstacle boxes
<planner>/jsp_path           trajectory_msgs/JointTrajectory      planned end-effector path (FK along
                                                                  the straight joint-space edges)
/via_point_markers           visualization_msgs/MarkerArray       via points (magenta); its EE line
                                                                  as the "Cartesian line" when it is
                                                                  straight (via_points_source
                                                                  cartesian)
/tool_goal_marker            visualization_msgs/MarkerArray       the planners' tool goal
                                                                  (goal_position), a cross
/goal_point                  geometry_msgs/PointStamped           a clicked tool goal (frame world),
                                                                  a cross (tool_goal_marker wins)
===========================  ===================================  ==================================

and writes ``<stem>.png`` (3-D view: obstacles, arm at start and goal, planned and executed
end-effector paths) and ``<stem>.gif`` (the arm moving among the obstacles; also ``<stem>.mp4``
when imageio-ffmpeg is installed) into the output folder. The animation covers the time the arm
moves (plus a short margin) with at most ``--max-frames`` frames; longer motions are shown faster
than real time.

Example::

    robot_3r_record -o run.mcap            # in one terminal, while the arm moves
    robot_3r_render run.mcap -o out/ --fps 10 --max-frames 60
"""
from __future__ import annotations

import argparse
import os
import pathlib
import sys
from dataclasses import dataclass, field

import numpy as np

from robot_3r_description.cli_types import OneLineArgumentParser, int_at_least, positive_float

__all__ = ["Recording", "RecordingError", "load_recording", "describe_recording", "render_png",
           "render_animation", "main"]

#: Joint speed (rad/s) above which the arm counts as moving (trims idle time from the animation).
MOVING_SPEED = 1e-3
#: Seconds shown before the motion starts and after it ends.
ANIMATION_MARGIN = 0.5

# The planned path is a thin dashed dark line drawn over the executed path, which is a wide pale
# band: when execution follows the plan exactly (it does, to 1e-6 rad) both stay visible.
# Purple, not the via points' magenta: in scripts/demo the via points are the planned waypoints.
PLANNED_COLOR = "#4a148c"
EXECUTED_COLOR = "#1f5fd0"
GOAL_COLOR = "#ffc107"
TOOL_TARGET_COLOR = "#e65100"
CARTESIAN_COLOR = "#00897b"
#: An EE line whose points all lie this close (m) to the chord from its first to its last point is
#: drawn as a Cartesian line. The via-point node follows IK samples of the line 1 cm apart; its
#: timed trajectory (TOPP-RA spline) leaves the line between them by under 0.5 mm (measured on
#: scripts/demo --cartesian 0.4 0.3 1.5), a planned joint-space path by centimetres.
STRAIGHT_TOLERANCE = 1e-3
# Drawing order (the axes' computed_zorder is off, so these hold): boxes, then the paths, then
# the markers, so that neither the arm at the goal nor a post hides the goal star.
_Z_BOXES, _Z_EXECUTED, _Z_PLANNED, _Z_MARKERS = 1, 2, 3, 4
# Vertex order of a box's six faces, corners indexed by the bits (x, y, z) of 0..7.
_FACES = ((0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5))
_CORNER_SIGNS = np.array([[(i >> 2) & 1, (i >> 1) & 1, i & 1] for i in range(8)], dtype=float) * 2 - 1


class RecordingError(ValueError):
    """The file is missing, not an MCAP, or holds nothing we can draw (one-line message).

    ``status`` is the exit status: 2 for a file that cannot be read as MCAP (bad input), 1 for a
    readable recording with nothing to draw.
    """

    def __init__(self, message: str, status: int = 2):
        super().__init__(message)
        self.status = status


@dataclass
class Recording:
    """What a recording holds, as plain arrays (times in seconds from the first message)."""

    path: pathlib.Path
    joint_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    joint_positions: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    obstacles: list = field(default_factory=list)          # robot_3r_description.scene.Box
    planned_path: np.ndarray | None = None                 # (K, 3) joint-space waypoints
    planned_topic: str | None = None
    via_ee_points: np.ndarray | None = None                # (M, 3) magenta spheres
    via_ee_path: np.ndarray | None = None                  # (L, 3) the via-point node's EE line
    tool_target: np.ndarray | None = None                  # (3,) tool goal in world, metres
    recovered: str | None = None                           # the file was damaged: what was kept

    @property
    def cartesian_line(self) -> np.ndarray | None:
        """The via-point node's EE line if it is a straight tool line (a Cartesian path), else None."""
        line = self.via_ee_path
        if line is None or len(line) < 2 or np.linalg.norm(line[-1] - line[0]) < 1e-6:
            return None
        chord = (line[-1] - line[0]) / np.linalg.norm(line[-1] - line[0])
        offsets = (line - line[0]) - np.outer((line - line[0]) @ chord, chord)
        return line if float(np.max(np.linalg.norm(offsets, axis=1))) <= STRAIGHT_TOLERANCE else None

    @property
    def start(self) -> np.ndarray:
        return self.joint_positions[0]

    @property
    def end(self) -> np.ndarray:
        return self.joint_positions[-1]

    def moving_interval(self) -> tuple[float, float]:
        """First and last time the arm moves, widened by ANIMATION_MARGIN (whole span if still)."""
        t, q = self.joint_times, self.joint_positions
        if t.size < 2:
            return float(t[0]), float(t[0])
        speed = np.max(np.abs(np.diff(q, axis=0)), axis=1) / np.maximum(np.diff(t), 1e-9)
        moving = np.nonzero(speed > MOVING_SPEED)[0]
        if moving.size == 0:
            return float(t[0]), float(t[-1])
        return (max(float(t[0]), float(t[moving[0]]) - ANIMATION_MARGIN),
                min(float(t[-1]), float(t[moving[-1] + 1]) + ANIMATION_MARGIN))

    def positions_at(self, times) -> np.ndarray:
        """Joint positions at ``times`` by linear interpolation of the recorded states."""
        times = np.asarray(times, dtype=float)
        return np.stack([np.interp(times, self.joint_times, self.joint_positions[:, j])
                         for j in range(self.joint_positions.shape[1])], axis=-1)


def load_recording(path, joint_names=None) -> Recording:
    """Read the topics listed in the module docstring from an MCAP file.

    The file goes through :func:`robot_3r_sim.tools.mcap_io.scan_mcap` (size cap, MCAP magic, record
    by record): a recording cut short by a crash is drawn from the messages that survive, and
    ``recording.recovered`` says how many that were.
    """
    from .mcap_io import McapFileError, scan_mcap

    path = pathlib.Path(path)
    try:  # before the heavy imports: a bad file is refused at once
        scan = scan_mcap(path)
    except McapFileError as exc:
        raise RecordingError(str(exc)) from None
    except OSError as exc:
        raise RecordingError(f"cannot read {path}: {exc.strerror}") from None
    if not scan.messages and not scan.intact:  # e.g. the magic followed by garbage
        raise RecordingError(f"{path} is not a readable MCAP file: {scan.describe()}")

    from geometry_msgs.msg import PointStamped
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory
    from visualization_msgs.msg import MarkerArray

    from robot_3r_description.model import JOINT_NAMES
    from robot_3r_description.markers import scene_from_marker_array

    names = list(joint_names or JOINT_NAMES)
    recording = Recording(path)
    if not scan.intact:
        recording.recovered = f"recovered {len(scan.messages)} messages from {path} ({scan.describe()})"

    def decode(message, cls, topic):
        try:
            return deserialize_message(message.data, cls)
        except RuntimeError:  # rclpy: "failed to deserialize ROS message"
            raise RecordingError(f"{path}: a message on {topic} is not a valid {cls.__name__}") from None

    stamps, rows = [], []
    obstacle_msg = path_msg = via_msg = goal_marker_msg = goal_point_msg = None
    for message in sorted(scan.messages, key=lambda m: m.log_time):
        channel = scan.channels[message.channel_id]
        schema = scan.schemas.get(channel.schema_id)
        kind = schema.name if schema is not None else ""
        if kind == "sensor_msgs/msg/JointState" and channel.topic.endswith("joint_states"):
            msg = decode(message, JointState, channel.topic)
            positions = dict(zip(msg.name, msg.position))
            if all(n in positions for n in names):
                stamps.append(message.log_time * 1e-9)
                rows.append([positions[n] for n in names])
        elif kind == "visualization_msgs/msg/MarkerArray" and channel.topic.endswith("obstacle_markers"):
            obstacle_msg = (message, channel.topic)
        elif kind == "visualization_msgs/msg/MarkerArray" and channel.topic.endswith("via_point_markers"):
            via_msg = (message, channel.topic)
        elif kind == "visualization_msgs/msg/MarkerArray" and channel.topic.endswith("tool_goal_marker"):
            goal_marker_msg = (message, channel.topic)
        elif kind == "geometry_msgs/msg/PointStamped" and channel.topic.endswith("goal_point"):
            goal_point_msg = (message, channel.topic)
        elif kind == "trajectory_msgs/msg/JointTrajectory" and channel.topic.endswith("jsp_path"):
            path_msg = (message, channel.topic)
            recording.planned_topic = channel.topic
    if not rows:
        raise RecordingError(f"{path} holds no /joint_states messages with {names}", status=1)
    order = np.argsort(stamps, kind="stable")
    recording.joint_times = np.asarray(stamps)[order] - stamps[int(order[0])]
    recording.joint_positions = np.asarray(rows, dtype=float)[order]
    if obstacle_msg is not None:
        recording.obstacles = list(scene_from_marker_array(decode(obstacle_msg[0], MarkerArray,
                                                                  obstacle_msg[1])).boxes)
    if path_msg is not None:
        trajectory = decode(path_msg[0], JointTrajectory, path_msg[1])
        index = [list(trajectory.joint_names).index(n) for n in names if n in trajectory.joint_names]
        if len(index) == len(names) and trajectory.points:
            recording.planned_path = np.array([[p.positions[i] for i in index] for p in trajectory.points])
    if via_msg is not None:
        markers = decode(via_msg[0], MarkerArray, via_msg[1]).markers
        spheres = [m for m in markers if m.type == m.SPHERE]
        if spheres:
            recording.via_ee_points = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z]
                                                for m in spheres])
        lines = [m for m in markers if m.type == m.LINE_STRIP and len(m.points) >= 2]
        if lines:
            recording.via_ee_path = np.array([[p.x, p.y, p.z] for p in lines[0].points])
    if goal_point_msg is not None:
        point = decode(goal_point_msg[0], PointStamped, goal_point_msg[1])
        target = np.array([point.point.x, point.point.y, point.point.z])
        if point.header.frame_id.lstrip("/") in ("", "world") and np.all(np.isfinite(target)):
            recording.tool_target = target
    if goal_marker_msg is not None:  # what the planner accepted, rather than what was clicked
        spheres = [m for m in decode(goal_marker_msg[0], MarkerArray, goal_marker_msg[1]).markers
                   if m.type == m.SPHERE and m.action == m.ADD]
        if spheres:
            p = spheres[0].pose.position
            recording.tool_target = np.array([p.x, p.y, p.z])
    return recording


# -------------------------------------------------------------------------------- drawing
#: Links that never move (their boxes are drawn with the obstacles and cut to the view like them).
STATIC_LINKS = ("base_link", "link0")


def _box_faces(pose: np.ndarray, size) -> list[np.ndarray]:
    """The six faces (4×3 vertex arrays) of a box of ``size`` at the 4×4 ``pose``."""
    corners = _CORNER_SIGNS * (np.asarray(size, dtype=float) / 2.0)
    world = corners @ pose[:3, :3].T + pose[:3, 3]
    return [world[list(face)] for face in _FACES]


def _clipped_aabb_faces(center, size, bounds) -> list[np.ndarray]:
    """Faces of an axis-aligned box cut to the view box ``bounds`` (none if it lies outside).

    mplot3d does not clip polygons to the axes, so a tall post or the 1 m base box would spill
    out of a zoomed-in view; cutting the box itself keeps every face inside.
    """
    lo = np.maximum(np.asarray(center) - np.asarray(size) / 2.0, bounds[0])
    hi = np.minimum(np.asarray(center) + np.asarray(size) / 2.0, bounds[1])
    if np.any(hi <= lo):
        return []
    pose = np.eye(4)
    pose[:3, 3] = (lo + hi) / 2.0
    return _box_faces(pose, hi - lo)


def _link_rgb(link: str) -> tuple:
    from robot_3r_description.markers import LINK_COLORS
    return tuple(LINK_COLORS.get(link, (0.5, 0.5, 0.5, 1.0))[:3])


def _arm_faces(robot, q, alpha: float = 1.0) -> tuple[list[np.ndarray], list]:
    """Faces and RGBA colours of the moving link boxes (link1..link3) at configuration ``q``."""
    poses = robot.link_box_poses(np.asarray(q, dtype=float))[0]
    faces, colors = [], []
    for box, pose in zip(robot.link_boxes, poses):
        if box.link in STATIC_LINKS:
            continue
        box_faces = _box_faces(pose, box.size)
        faces += box_faces
        colors += [_link_rgb(box.link) + (alpha,)] * len(box_faces)
    return faces, colors


def _static_faces(recording: Recording, robot, bounds) -> tuple[list[np.ndarray], list]:
    """Obstacles and the fixed robot boxes (base, pedestal), cut to the view."""
    faces, colors = [], []
    poses = robot.link_box_poses(np.zeros(len(robot.joint_names)))[0]
    for box, pose in zip(robot.link_boxes, poses):
        if box.link in STATIC_LINKS:
            box_faces = _clipped_aabb_faces(pose[:3, 3], box.size, bounds)
            faces += box_faces
            colors += [_link_rgb(box.link) + (1.0,)] * len(box_faces)
    for box in recording.obstacles:
        rgb = tuple(box.color[:3]) if box.color is not None else (1.0, 0.64, 0.0)
        box_faces = _clipped_aabb_faces(box.center, box.size, bounds)
        faces += box_faces
        colors += [rgb + (0.85,)] * len(box_faces)
    return faces, colors


def _planned_ee_path(robot, waypoints: np.ndarray, step: float = 0.02) -> np.ndarray:
    """End-effector positions along the straight joint-space edges between planned waypoints."""
    from robot_3r_description.motion import densify_path
    return robot.tool_positions(densify_path(waypoints, step))


def _view_bounds(recording: Recording, robot, extra=(), margin: float = 0.3) -> tuple[np.ndarray, np.ndarray]:
    """The view box: moving links at start and end, every end-effector point and the obstacles'
    top faces, plus a margin; z never below 0 (the floor). Whatever lies below is cut off.
    """
    chunks = [robot.tool_positions(recording.joint_positions)]
    for box in recording.obstacles:
        top = np.asarray(box.center) + np.asarray(box.size) / 2.0
        bottom = np.asarray(box.center) - np.asarray(box.size) / 2.0
        chunks.append(np.array([[bottom[0], bottom[1], top[2]], top]))
    for q in (recording.start, recording.end):
        chunks.append(np.vstack(_arm_faces(robot, q)[0]))
    chunks += [np.asarray(e) for e in extra if e is not None and len(e)]
    points = np.vstack(chunks)
    lo, hi = points.min(axis=0) - margin, points.max(axis=0) + margin
    lo[2] = max(0.0, lo[2])
    return lo, hi


def _setup_axes(fig, title: str, bounds):
    lo, hi = bounds
    ax = fig.add_subplot(111, projection="3d")
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(hi - lo), zoom=1.0)
    # room for every line of the title (the demo's has two)
    fig.subplots_adjust(left=0.0, right=0.97, bottom=0.06, top=0.95 - 0.035 * title.count("\n"))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.view_init(elev=24, azim=-60)
    ax.set_title(title, fontsize=10)
    # Draw in zorder, not by mplot3d's per-artist depth guess: a path or the goal star behind a
    # box face would otherwise vanish. Faces stay depth-sorted within their one collection.
    ax.computed_zorder = False
    return ax


def describe_recording(recording: Recording) -> str:
    """A title saying what the recording shows (used when no title is given)."""
    start, end = recording.moving_interval()
    parts = []
    if recording.planned_path is not None:
        source = (recording.planned_topic or "").strip("/").split("/")[0]
        planner = {"inf_smpb_planner": "Informed RRT*", "smpb_planner": "RRT*"}.get(source, "planned")
        parts.append(f"{planner} path ({len(recording.planned_path)} waypoints) and its execution")
    elif recording.via_ee_points is not None:
        parts.append(f"via-point trajectory through {len(recording.via_ee_points)} via points")
    else:
        parts.append("recorded motion")
    if recording.cartesian_line is not None:
        parts.append(f"Cartesian line of {np.linalg.norm(recording.cartesian_line[-1] - recording.cartesian_line[0]):.3f} m")
    if recording.tool_target is not None:
        parts.append("tool target [" + ", ".join(f"{v:.3f}" for v in recording.tool_target) + "]")
    if recording.obstacles:
        parts.append(f"{len(recording.obstacles)} obstacles")
    parts.append(f"{end - start:.1f} s")
    return "robot_3r: " + ", ".join(parts)


def render_png(recording: Recording, robot, out_path, title: str | None = None) -> pathlib.Path:
    """3-D picture: obstacles, the arm at start (faint) and at the end, planned and executed EE paths."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    goal = recording.planned_path[-1] if recording.planned_path is not None else recording.end
    planned = _planned_ee_path(robot, recording.planned_path) if recording.planned_path is not None else None
    fig = plt.figure(figsize=(7.0, 6.0), dpi=100)
    target = None if recording.tool_target is None else recording.tool_target[None, :]
    bounds = _view_bounds(recording, robot, (planned, recording.via_ee_points, recording.cartesian_line, target))
    title = title or describe_recording(recording)
    ax = _setup_axes(fig, title, bounds)
    # One collection for every box face: mplot3d sorts faces by depth only within a collection.
    faces, colors = _static_faces(recording, robot, bounds)
    for q, alpha in ((recording.start, 0.3), (goal, 0.95)):
        arm_faces, arm_colors = _arm_faces(robot, q, alpha)
        faces += arm_faces
        colors += arm_colors
    ax.add_collection3d(Poly3DCollection(faces, facecolors=colors, edgecolors=(0, 0, 0, 0.35), linewidths=0.2,
                                         zorder=_Z_BOXES))
    executed = robot.tool_positions(recording.joint_positions)
    ax.plot(*executed.T, color=EXECUTED_COLOR, linewidth=6.0, alpha=0.35, solid_capstyle="round",
            label="executed EE path", zorder=_Z_EXECUTED)
    if recording.via_ee_points is not None:
        ax.scatter(*recording.via_ee_points.T, color="magenta", s=30, depthshade=False, label="via points",
                   zorder=_Z_EXECUTED)  # under the planned line: in the demo they are its waypoints
    if planned is not None:
        waypoints = robot.tool_positions(recording.planned_path)
        ax.plot(*planned.T, color=PLANNED_COLOR, linestyle=(0, (4, 2)), linewidth=1.5, label="planned EE path",
                zorder=_Z_PLANNED)
        ax.scatter(*waypoints.T, color=PLANNED_COLOR, s=8, depthshade=False, zorder=_Z_MARKERS)
    ax.scatter(*executed[0], color="k", edgecolors="white", linewidths=0.8, marker="o", s=45, depthshade=False,
               label="start", zorder=_Z_MARKERS)
    ax.scatter(*robot.tool_positions(goal)[0], color=GOAL_COLOR, edgecolors="k", linewidths=1.0, marker="*",
               s=260, depthshade=False, label="goal", zorder=_Z_MARKERS + 1)
    if recording.cartesian_line is not None:
        ax.plot(*recording.cartesian_line.T, color=CARTESIAN_COLOR, linewidth=2.0, label="Cartesian line",
                zorder=_Z_PLANNED)
    if target is not None:  # over the star: the star is where the tool got, the cross where it was sent
        ax.scatter(*target[0], color=TOOL_TARGET_COLOR, marker="x", s=140, linewidths=2.0, depthshade=False,
                   label="tool target", zorder=_Z_MARKERS + 2)
    ax.legend(loc="upper left", fontsize=8)
    out_path = pathlib.Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_path, metadata={"Title": title})  # also in the PNG's text chunk, for tools and tests
    plt.close(fig)
    return out_path


def ffmpeg_available() -> bool:
    """True when imageio-ffmpeg (which ships its own ffmpeg binary) is installed and usable."""
    try:
        import imageio_ffmpeg
        imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return False
    return True


def render_frames(recording: Recording, robot, fps: float = 10.0, max_frames: int = 60):
    """RGB frames (H, W, 3 uint8) of the arm moving, and the playback speed-up over real time.

    Every frame is drawn once; the GIF and the MP4 are then written from the same pixels.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    start, end = recording.moving_interval()
    real_time_frames = int(np.floor((end - start) * fps)) + 1
    count = max(2, min(int(max_frames), real_time_frames))
    times = np.linspace(start, end, count)
    configurations = recording.positions_at(times)
    ee_trail = robot.tool_positions(configurations)
    speedup = (end - start) / max((count - 1) / fps, 1e-9)

    planned = _planned_ee_path(robot, recording.planned_path) if recording.planned_path is not None else None
    fig = plt.figure(figsize=(5.6, 4.8), dpi=80)
    bounds = _view_bounds(recording, robot, (planned,))
    ax = _setup_axes(fig, "", bounds)
    if planned is not None:
        ax.plot(*planned.T, color=PLANNED_COLOR, linestyle=(0, (4, 2)), linewidth=1.2)
    static_faces, static_colors = _static_faces(recording, robot, bounds)
    arm_faces, arm_colors = _arm_faces(robot, configurations[0])
    # One collection for obstacles and arm, so that mplot3d sorts all faces by depth together.
    boxes = Poly3DCollection(static_faces + arm_faces, facecolors=static_colors + arm_colors,
                             edgecolors=(0, 0, 0, 0.35), linewidths=0.2)
    ax.add_collection3d(boxes)
    (trail,) = ax.plot([], [], [], color=EXECUTED_COLOR, linewidth=1.4)
    frames = []
    for k in range(count):
        boxes.set_verts(static_faces + _arm_faces(robot, configurations[k])[0])
        trail.set_data_3d(*ee_trail[: k + 1].T)
        label = f"t = {times[k] - start:5.2f} s"
        if speedup > 1.01:
            label += f"  (played ×{speedup:.1f})"
        ax.set_title(label, fontsize=10)
        fig.canvas.draw()
        frames.append(np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy())
    plt.close(fig)
    return frames, speedup


def render_animation(recording: Recording, robot, out_dir, stem: str = "run", fps: float = 10.0,
                     max_frames: int = 60, mp4: bool | None = None) -> list[pathlib.Path]:
    """``<stem>.gif`` (and ``<stem>.mp4`` when ``mp4`` is True, or None and imageio-ffmpeg is installed)."""
    from PIL import Image

    if mp4 and not ffmpeg_available():
        raise RecordingError("MP4 output needs imageio-ffmpeg (pip install imageio-ffmpeg)")
    frames, _speedup = render_frames(recording, robot, fps, max_frames)
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    gif = out_dir / f"{stem}.gif"
    images = [Image.fromarray(frame) for frame in frames]
    # A shared adaptive palette keeps the GIF small; the last frame is held for a second.
    palette = images[len(images) // 2].quantize(colors=128)
    images = [image.quantize(palette=palette, dither=Image.Dither.NONE) for image in images]
    durations = [int(round(1000 / fps))] * (len(images) - 1) + [1000]
    images[0].save(gif, save_all=True, append_images=images[1:], duration=durations, loop=0, optimize=False)
    written = [gif]
    if mp4 is None:
        mp4 = ffmpeg_available()
    if mp4:
        import imageio_ffmpeg
        video = out_dir / f"{stem}.mp4"
        height, width = frames[0].shape[:2]
        writer = imageio_ffmpeg.write_frames(str(video), (width, height), fps=fps, macro_block_size=16,
                                             ffmpeg_log_level="error")
        writer.send(None)  # start the encoder
        for frame in frames:
            writer.send(np.ascontiguousarray(frame))
        writer.close()
        written.append(video)
    return written


# -------------------------------------------------------------------------------- CLI
def build_parser() -> argparse.ArgumentParser:
    parser = OneLineArgumentParser(
        prog="robot_3r_render",
        description="Draw a recorded robot_3r run (MCAP): a 3-D PNG of obstacles, arm at start and goal,\n"
                    "planned and executed end-effector paths, and a GIF (plus MP4 with imageio-ffmpeg)\n"
                    "of the arm moving.",
        epilog="examples:\n"
               "  robot_3r_render out/demo.mcap -o out/ --fps 10 --max-frames 60\n"
               "  robot_3r_render ex2.mcap -o out/ --title 'Exercise 2: 19 via points, dense scene'",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    # Defaults are written into each help text (no ArgumentDefaultsHelpFormatter: it would print
    # "(default: None)" after the options whose default is derived from the MCAP file).
    parser.add_argument("mcap", help="recorded MCAP file (e.g. from robot_3r_record or scripts/demo)")
    parser.add_argument("-o", "--output-dir", default=None,
                        help="folder for the pictures (default: the MCAP file's folder)")
    parser.add_argument("--stem", default=None,
                        help="file name stem of the outputs (default: the MCAP file's, e.g. ex2 for ex2.mcap)")
    parser.add_argument("--title", default=None,
                        help="title of the PNG (default: what the recording shows, e.g. 'robot_3r: via-point "
                             "trajectory through 19 via points, 10 obstacles, 11.3 s')")
    parser.add_argument("--fps", type=positive_float, default=10.0,
                        help="animation frames per second (default: 10)")
    parser.add_argument("--max-frames", type=int_at_least(2, 2000), default=100,
                        help="most frames in the animation; longer motions play faster than real time "
                             "(default: 100)")
    parser.add_argument("--no-animation", action="store_true", help="write only the PNG")
    parser.add_argument("--mp4", choices=("auto", "yes", "no"), default="auto",
                        help="also write an MP4: auto = when imageio-ffmpeg is installed (default: auto)")
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    source = pathlib.Path(args.mcap)
    out_dir = pathlib.Path(args.output_dir) if args.output_dir else source.parent
    stem = args.stem or source.stem
    try:
        recording = load_recording(source)  # first: a bad file is refused in well under a second
        if recording.recovered:
            print(f"robot_3r_render: {recording.recovered}", flush=True)
        from robot_3r_description.model import load_robot
        robot = load_robot()
        written = [render_png(recording, robot, out_dir / f"{stem}.png", title=args.title)]
        if not args.no_animation:
            written += render_animation(recording, robot, out_dir, stem, fps=args.fps, max_frames=args.max_frames,
                                        mp4={"auto": None, "yes": True, "no": False}[args.mp4])
    except RecordingError as exc:
        print(f"robot_3r_render: error: {exc}", file=sys.stderr)
        return exc.status
    except KeyboardInterrupt:
        return 130
    for path in written:
        print(f"wrote {os.path.relpath(path)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
