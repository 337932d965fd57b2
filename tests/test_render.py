"""robot_3r_render on a real recording (simulator + obstacle publisher + via-point node)."""
import pathlib
import re

import numpy as np
import pytest
from PIL import Image

from recording import Recording
from robot_3r_description.model import load_robot
from robot_3r_sim.tools import render
from robot_3r_trajectory.via_points import lab_via_points
from rosutil import NodeProcess, run

ORANGE = np.array([255, 163, 0])   # obstacle colour (1.0, 0.64, 0.0)
MAGENTA = np.array([255, 0, 255])  # via points
GOAL = np.array([255, 193, 7])     # render.GOAL_COLOR
PLANNED = np.array([0x4A, 0x14, 0x8C])  # render.PLANNED_COLOR
EXECUTED_BAND = np.array([177, 199, 239])  # render.EXECUTED_COLOR at alpha 0.35 over white


@pytest.fixture(scope="module")
def recorded_run(artifacts_dir):
    """One real run: dense posts, the lab's 19 via points at 0.6 s per segment, recorded to MCAP."""
    path = artifacts_dir / "test_render_run.mcap"
    rec = Recording(path, None, ["--discovery-period", "0.05"])
    try:
        with NodeProcess(["robot_3r_bringup", "--is_dense", "true"]) as stack:
            stack.wait_for(r"robot_3r_sim ready", timeout=60)
            rec.wait_for_topic("/joint_states")
            rec.wait_for_message("/joint_states")  # matched the broadcaster, not only subscribed
            with NodeProcess(["via_point_trajectory", "--ros-args", "-p", "trajectory_duration:=0.6"]) as via:
                via.wait_for(r"Goal successfully reached!", timeout=60)
                assert via.wait_exit(timeout=15) == 0
            rec.wait_for_topic("/via_point_markers", timeout=5)
        rec.stop()
    finally:
        rec.process.stop()
    return path


def color_fraction(image: np.ndarray, color: np.ndarray, tolerance: int = 40) -> float:
    return float(np.mean(np.all(np.abs(image[:, :, :3].astype(int) - color) <= tolerance, axis=2)))


def test_missing_file_is_a_usage_error(tmp_path):
    result = run(["robot_3r_render", str(tmp_path / "nope.mcap")], timeout=60)
    assert result.returncode == 2
    assert result.stderr.strip().splitlines()[-1] == f"robot_3r_render: error: no such file: {tmp_path / 'nope.mcap'}"


def test_a_file_that_is_not_mcap_is_one_line_and_exit_2(tmp_path):
    bogus = tmp_path / "notes.mcap"
    bogus.write_text("this is not an MCAP file\n")
    result = run(["robot_3r_render", str(bogus), "-o", str(tmp_path)], timeout=60)
    assert result.returncode == 2  # bad input
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "is not a readable MCAP file" in lines[0]
    assert not list(tmp_path.glob("*.png"))


@pytest.mark.parametrize("flag", [["--fps", "0"], ["--max-frames", "1"], ["--max-frames", "many"]])
def test_bad_option_values_exit_2(tmp_path, flag):
    result = run(["robot_3r_render", str(tmp_path / "x.mcap"), *flag], timeout=60)
    assert result.returncode == 2 and "error:" in result.stderr


def test_recording_is_read_back(recorded_run):
    recording = render.load_recording(recorded_run)
    assert len(recording.obstacles) == 10
    np.testing.assert_allclose(recording.end, lab_via_points()[-1], atol=1e-6)
    np.testing.assert_allclose(recording.via_ee_points, load_robot().tool_positions(lab_via_points()), atol=1e-9)
    start, end = recording.moving_interval()
    assert 10.3 <= end - start <= 12.0  # 18 segments × 0.6 s plus the margins


def test_recording_without_joint_states_is_refused(recorded_run, tmp_path):
    from mcap.reader import make_reader
    from mcap.writer import Writer

    # Copy every channel except /joint_states into a new file.
    stripped = tmp_path / "no_joints.mcap"
    with open(recorded_run, "rb") as source, open(stripped, "wb") as target:
        writer = Writer(target)
        writer.start(profile="ros2")
        schemas, channels = {}, {}
        for schema, channel, message in make_reader(source).iter_messages():
            if channel.topic == "/joint_states":
                continue
            if schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(channel.topic, channel.message_encoding,
                                                               schemas[schema.id], channel.metadata)
            writer.add_message(channels[channel.id], message.log_time, message.data, message.publish_time)
        writer.finish()
    result = run(["robot_3r_render", str(stripped), "-o", str(tmp_path)], timeout=60)
    assert result.returncode == 1
    assert result.stderr.strip() == f"robot_3r_render: error: {stripped} holds no /joint_states messages with " \
                                    "['joint1', 'joint2', 'joint3']"


def test_png_and_animation_are_written(recorded_run, tmp_path):
    result = run(["robot_3r_render", str(recorded_run), "-o", str(tmp_path), "--stem", "run",
                  "--fps", "8", "--max-frames", "12"], timeout=180)
    assert result.returncode == 0, result.stderr
    png = np.asarray(Image.open(tmp_path / "run.png").convert("RGB"))
    assert png.shape[0] >= 400 and png.shape[1] >= 400
    assert color_fraction(png, ORANGE) > 0.01      # the ten posts are drawn
    assert color_fraction(png, MAGENTA, 30) > 0.0002  # and the via points
    gif = Image.open(tmp_path / "run.gif")
    assert gif.n_frames == 12
    frames = []
    for k in (0, gif.n_frames - 1):
        gif.seek(k)
        frames.append(np.asarray(gif.convert("RGB"), dtype=int))
    assert np.abs(frames[0] - frames[1]).sum() > 0  # the arm moved between first and last frame
    written = [pathlib.Path(line.split(" ", 1)[1]).name for line in result.stdout.splitlines()]
    assert written[:2] == ["run.png", "run.gif"]
    if render.ffmpeg_available():
        assert (tmp_path / "run.mp4").stat().st_size > 1000
        assert written[2] == "run.mp4"


def test_no_animation_writes_only_the_png(recorded_run, tmp_path):
    result = run(["robot_3r_render", str(recorded_run), "-o", str(tmp_path), "--no-animation"], timeout=120)
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"{recorded_run.stem}.png"]


def test_default_title_says_what_the_recording_shows(recorded_run, tmp_path):
    recording = render.load_recording(recorded_run)
    title = render.describe_recording(recording)
    assert re.fullmatch(r"robot_3r: via-point trajectory through 19 via points, 10 obstacles, 1[01]\.\d s", title), title
    result = run(["robot_3r_render", str(recorded_run), "-o", str(tmp_path), "--no-animation"], timeout=120)
    assert result.returncode == 0, result.stderr
    assert Image.open(tmp_path / f"{recorded_run.stem}.png").info["Title"] == title
    result = run(["robot_3r_render", str(recorded_run), "-o", str(tmp_path), "--stem", "ex2", "--no-animation",
                  "--title", "Exercise 2: 19 via points"], timeout=120)
    assert result.returncode == 0, result.stderr
    assert Image.open(tmp_path / "ex2.png").info["Title"] == "Exercise 2: 19 via points"


def test_goal_star_and_planned_path_stay_visible_when_execution_follows_the_plan(recorded_run, tmp_path):
    # As in scripts/demo: the executed path lies exactly on the planned one and the arm at the goal
    # covers the goal. The plan here is the via points that were executed.
    recording = render.load_recording(recorded_run)
    recording.planned_path = lab_via_points()
    png_path = render.render_png(recording, load_robot(), tmp_path / "planned.png")
    png = np.asarray(Image.open(png_path).convert("RGB"))
    assert color_fraction(png, GOAL, 20) > 1e-4         # the goal star, drawn over the arm
    assert color_fraction(png, PLANNED, 15) > 2e-4      # the dashed planned line, over the executed band
    assert color_fraction(png, EXECUTED_BAND, 12) > 2e-4  # the executed band shows beside it
