"""robot_3r_bringup (the pip route's launch): same arguments as the launch file, both as plain
flags and as ``--ros-args -p``, all nodes in one process, clean stop on SIGINT/SIGTERM."""
from __future__ import annotations

import importlib.util
import signal

import pytest

pytest.importorskip("rclpy")

from rosutil import NodeProcess, run  # noqa: E402

pytestmark = pytest.mark.ros

READY = r"^robot_3r_bringup: running "


def stop_cleanly(proc: NodeProcess, sig=signal.SIGINT) -> None:
    proc.proc.send_signal(sig)
    assert proc.wait_exit(timeout=10) == 0, proc.output
    proc.wait_for(r"^robot_3r_bringup: stopped", timeout=5)
    assert "Traceback" not in proc.output


@pytest.mark.parametrize("argv, count", [
    ([], 2),
    (["--is_dense", "true"], 10),
    (["--ros-args", "-p", "is_dense:=true"], 10),
    (["--is_dense", "false", "--ros-args", "-p", "is_dense:=true"], 2),  # plain flag wins
], ids=["default", "flag", "ros-args", "flag-wins"])
def test_scene_argument_both_ways(argv, count):
    with NodeProcess(["robot_3r_bringup"] + argv) as proc:
        proc.wait_for(READY, timeout=30)
        proc.wait_for(rf"Published {count} obstacle markers", timeout=10)
        assert "robot_3r_sim ready" in proc.output
        assert "Publishing robot geometry for robot_3r with 5 links" in proc.output
        stop_cleanly(proc)


def test_runs_all_nodes_and_records(mcap_recorder):
    rec = mcap_recorder(["/joint_states", "/obstacle_markers", "/robot_description",
                         "/robot_link_markers"])
    with NodeProcess(["robot_3r_bringup", "--is_dense", "true"]) as proc:
        proc.wait_for(READY, timeout=30)
        for topic in ("/joint_states", "/obstacle_markers", "/robot_description",
                      "/robot_link_markers"):
            rec.wait_for_topic(topic)
        messages = rec.stop()
        stop_cleanly(proc, signal.SIGTERM)
    assert len(messages["/obstacle_markers"][-1].msg.markers) == 10
    assert messages["/robot_description"][-1].msg.data.lstrip().startswith("<")
    assert len(messages["/robot_link_markers"][-1].msg.markers) == 5
    js = messages["/joint_states"][-1].msg
    assert list(js.name) == ["joint1", "joint2", "joint3"] and list(js.position) == [0.0] * 3


def test_without_planning_nodes_only_the_simulator_runs():
    with NodeProcess(["robot_3r_bringup", "--launch_planning_nodes", "false"]) as proc:
        line = proc.wait_for(READY + r"(.*) \(", timeout=30)
        assert line.group(1) == "robot_3r_sim"
        assert "obstacle markers" not in proc.output
        stop_cleanly(proc)


def test_gui_request_without_ros_install_runs_headless_with_a_notice():
    with NodeProcess(["robot_3r_bringup", "--run_headless", "false", "--exercise", "true"]) as proc:
        proc.wait_for(r"not found \(no ROS install here\): running headless", timeout=30)
        proc.wait_for(READY, timeout=10)
        stop_cleanly(proc)


@pytest.mark.parametrize("argv, message", [
    (["--is_dense", "maybe"], "argument --is_dense: expected true or false, got 'maybe'"),
    (["--ros-args", "-p", "run_headless:=perhaps"], "-p run_headless:=perhaps: expected true or false"),
    (["--scene_file", "/no/such/scene.yaml"], "robot_3r_bringup: error: /no/such/scene.yaml: no such scene file"),
    (["--foxglove_port", "0"], "--foxglove_port must be 1..65535"),
])
def test_bad_arguments_one_line_nonzero(argv, message):
    proc = run(["robot_3r_bringup"] + argv, timeout=60)
    assert proc.returncode == 2
    last = [line for line in proc.stderr.splitlines() if line.strip()][-1]
    assert message in last
    assert "Traceback" not in proc.stderr


@pytest.mark.skipif(importlib.util.find_spec("foxglove") is not None,
                    reason="foxglove-sdk is installed")
def test_foxglove_without_the_sdk_says_how_to_install():
    proc = run(["robot_3r_bringup", "--foxglove"], timeout=60)
    assert proc.returncode == 2
    assert "pip install foxglove-sdk" in proc.stderr


def test_help_documents_both_forms():
    proc = run(["robot_3r_bringup", "--help"], timeout=60)
    assert proc.returncode == 0
    for text in ("--launch_planning_nodes", "--run_headless", "--is_dense", "--exercise",
                 "--ros-args -p is_dense:=true", "examples:"):
        assert text in proc.stdout
