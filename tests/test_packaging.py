"""Packaging and bootstrap checks (issue 2).

What scripts/bootstrap promises and what a real Jazzy workspace needs:

1. the control_msgs subset built into the venv is wire-identical to Jazzy's control_msgs:
   its RIHS01 type hashes, read from the compiled C type support and from the generated
   ``.json`` type descriptions, equal the published ones (control_msgs_facts.md §1.6);
2. a real rclpy ActionServer / ActionClient pair exchanges a FollowJointTrajectory goal;
3. the colcon route: the four ament_python packages build with ``colcon build
   --symlink-install`` against the venv, install the same console scripts as the pip
   route under ``lib/<pkg>/``, and ``scripts/control_msgs`` is left alone (COLCON_IGNORE);
4. the namespace-package trap: ``python -c "import robot_3r_planners"`` from the
   repository root finds the real package, not the empty outer folder.
"""
from __future__ import annotations

import ast
import ctypes
import importlib.metadata
import json
import os
import pathlib
import subprocess
import sys
import threading
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
VENV_BIN = pathlib.Path(sys.executable).parent
PACKAGES = ("robot_3r_description", "robot_3r_planners", "robot_3r_trajectory", "robot_3r_sim")

# Jazzy control_msgs 5.x hashes (control_msgs_facts.md §1.6), keyed by the ROS type name.
FJT_HASH = "RIHS01_738ebcb7a2d7cfa42f9f1001cc99ce3a4383d1cfe508015d9be8485e4b1c66f6"
JAZZY_HASHES = {
    "control_msgs/action/FollowJointTrajectory": FJT_HASH,
    "control_msgs/action/FollowJointTrajectory_Goal":
        "RIHS01_8a9060704b269608f5a340934cc26e66869dd14bdac29e2e7fd9ec8b9882d205",
    "control_msgs/action/FollowJointTrajectory_Result":
        "RIHS01_8002e99ed2c14c6faa522f2a93c26d744c5982f254f9e98ff9c6f19789bdb220",
    "control_msgs/action/FollowJointTrajectory_Feedback":
        "RIHS01_3fd0aaecf71725121ae1ff7f01098a5e0da581e672be18a6b2c286cb43d96b49",
    "control_msgs/action/FollowJointTrajectory_FeedbackMessage":
        "RIHS01_80398fcb9674a79081a9906e2ccf0c804dd7cb15e22e362e606ee87186beab71",
    "control_msgs/action/FollowJointTrajectory_SendGoal":
        "RIHS01_b13789dddc325a7a962825c45e28c77d37237ec129dd0c34dc5994562938c57f",
    "control_msgs/action/FollowJointTrajectory_GetResult":
        "RIHS01_e3ceb38e3e1867c8dc0f46014df26e90eb93422f27e9e97f936e07f94be4bc8b",
    "control_msgs/msg/JointTolerance":
        "RIHS01_c254f9cece0f3b733017b6990fd46d1326e25242d6b8844398c97d9a88e7d648",
    "control_msgs/msg/JointComponentTolerance":
        "RIHS01_739ea7566931944d33830fa10f1bf5e7a7fbdc3172bce7a7eaac642bd6e3ffa4",
}


# --- 1. type hashes -----------------------------------------------------------------

class _TypeHash(ctypes.Structure):
    """rosidl_type_hash_t (rosidl_runtime_c/type_hash.h)."""
    _fields_ = [("version", ctypes.c_uint8), ("value", ctypes.c_uint8 * 32)]


_GET_HASH = ctypes.CFUNCTYPE(ctypes.POINTER(_TypeHash), ctypes.c_void_p)


class _MessageTypeSupport(ctypes.Structure):
    """Leading fields of rosidl_message_type_support_t (Jazzy)."""
    _fields_ = [("typesupport_identifier", ctypes.c_char_p), ("data", ctypes.c_void_p),
                ("func", ctypes.c_void_p), ("get_type_hash_func", _GET_HASH)]


class _ServiceTypeSupport(ctypes.Structure):
    """Leading fields of rosidl_service_type_support_t (Jazzy)."""
    _fields_ = [("typesupport_identifier", ctypes.c_char_p), ("data", ctypes.c_void_p),
                ("func", ctypes.c_void_p), ("request_typesupport", ctypes.c_void_p),
                ("response_typesupport", ctypes.c_void_p), ("event_typesupport", ctypes.c_void_p),
                ("event_message_create_handle_function", ctypes.c_void_p),
                ("event_message_destroy_handle_function", ctypes.c_void_p),
                ("get_type_hash_func", _GET_HASH)]


class _ActionTypeSupport(ctypes.Structure):
    """Leading fields of rosidl_action_type_support_t (Jazzy)."""
    _fields_ = [("goal_service_type_support", ctypes.c_void_p),
                ("result_service_type_support", ctypes.c_void_p),
                ("cancel_service_type_support", ctypes.c_void_p),
                ("feedback_message_type_support", ctypes.c_void_p),
                ("status_message_type_support", ctypes.c_void_p),
                ("get_type_hash_func", _GET_HASH)]


def _type_support_hash(cls, struct) -> str:
    """RIHS string that the compiled C type support of ``cls`` reports.

    ``cls._TYPE_SUPPORT`` is a PyCapsule around a pointer to the type-support struct;
    its ``get_type_hash_func`` returns the hash baked in by rosidl_generator_type_description.
    """
    type(cls).__import_type_support__()
    capsule = cls._TYPE_SUPPORT
    get_pointer = ctypes.pythonapi.PyCapsule_GetPointer
    get_pointer.restype = ctypes.c_void_p
    get_pointer.argtypes = [ctypes.py_object, ctypes.c_char_p]
    address = get_pointer(capsule, None)
    support = ctypes.cast(address, ctypes.POINTER(struct)).contents
    type_hash = support.get_type_hash_func(address).contents
    assert type_hash.version == 1, f"unexpected RIHS version {type_hash.version}"
    return "RIHS01_" + bytes(type_hash.value).hex()


def _control_msgs_prefix() -> pathlib.Path:
    """Install prefix of the control_msgs in use (<prefix>/lib/pythonX.Y/site-packages/control_msgs)."""
    import control_msgs
    return pathlib.Path(control_msgs.__file__).resolve().parents[4]


def test_follow_joint_trajectory_hash_from_c_type_support():
    from control_msgs.action import FollowJointTrajectory as FJT
    from control_msgs.msg import JointComponentTolerance, JointTolerance

    measured = {
        "control_msgs/action/FollowJointTrajectory": _type_support_hash(FJT, _ActionTypeSupport),
        "control_msgs/action/FollowJointTrajectory_Goal": _type_support_hash(FJT.Goal, _MessageTypeSupport),
        "control_msgs/action/FollowJointTrajectory_Result": _type_support_hash(FJT.Result, _MessageTypeSupport),
        "control_msgs/action/FollowJointTrajectory_Feedback": _type_support_hash(FJT.Feedback, _MessageTypeSupport),
        "control_msgs/action/FollowJointTrajectory_FeedbackMessage":
            _type_support_hash(FJT.Impl.FeedbackMessage, _MessageTypeSupport),
        "control_msgs/action/FollowJointTrajectory_SendGoal":
            _type_support_hash(FJT.Impl.SendGoalService, _ServiceTypeSupport),
        "control_msgs/action/FollowJointTrajectory_GetResult":
            _type_support_hash(FJT.Impl.GetResultService, _ServiceTypeSupport),
        "control_msgs/msg/JointTolerance": _type_support_hash(JointTolerance, _MessageTypeSupport),
        "control_msgs/msg/JointComponentTolerance":
            _type_support_hash(JointComponentTolerance, _MessageTypeSupport),
    }
    assert measured["control_msgs/action/FollowJointTrajectory"] == FJT_HASH
    assert measured == JAZZY_HASHES


def test_follow_joint_trajectory_hash_in_generated_json():
    prefix = _control_msgs_prefix()
    description = json.loads((prefix / "share/control_msgs/action/FollowJointTrajectory.json").read_text())
    in_file = {entry["type_name"]: entry["hash_string"] for entry in description["type_hashes"]}
    assert in_file["control_msgs/action/FollowJointTrajectory"] == FJT_HASH
    for name, expected in JAZZY_HASHES.items():
        if name.startswith("control_msgs/action/"):
            assert in_file[name] == expected, name
    for msg in ("JointTolerance", "JointComponentTolerance"):
        entries = json.loads((prefix / f"share/control_msgs/msg/{msg}.json").read_text())["type_hashes"]
        assert {e["type_name"]: e["hash_string"] for e in entries} == {
            f"control_msgs/msg/{msg}": JAZZY_HASHES[f"control_msgs/msg/{msg}"]}


def test_result_constants_match_jazzy():
    from control_msgs.action import FollowJointTrajectory as FJT
    from control_msgs.msg import JointComponentTolerance as JCT

    assert (FJT.Result.SUCCESSFUL, FJT.Result.INVALID_GOAL, FJT.Result.INVALID_JOINTS,
            FJT.Result.OLD_HEADER_TIMESTAMP, FJT.Result.PATH_TOLERANCE_VIOLATED,
            FJT.Result.GOAL_TOLERANCE_VIOLATED) == (0, -1, -2, -3, -4, -5)
    assert (JCT.X_AXIS, JCT.Y_AXIS, JCT.Z_AXIS, JCT.TRANSLATION, JCT.ROTATION) == (1, 2, 3, 4, 5)


# --- 2. a real action round trip ----------------------------------------------------------

@pytest.mark.ros
def test_action_server_and_client_exchange_a_goal():
    import rclpy
    from builtin_interfaces.msg import Duration
    from control_msgs.action import FollowJointTrajectory as FJT
    from control_msgs.msg import JointTolerance
    from rclpy.action import ActionServer, GoalResponse
    from rclpy.executors import SingleThreadedExecutor
    from trajectory_msgs.msg import JointTrajectoryPoint

    # rclpy's ActionClient without its request race (robot_3r_sim/action_client.py)
    from robot_3r_sim.action_client import SafeActionClient as ActionClient

    received = {}

    def on_goal(goal):
        # Reject a trajectory without joints, as a controller would.
        return GoalResponse.ACCEPT if goal.trajectory.joint_names else GoalResponse.REJECT

    def execute(goal_handle):
        goal = goal_handle.request
        received["joint_names"] = list(goal.trajectory.joint_names)
        received["last_positions"] = list(goal.trajectory.points[-1].positions)
        received["tolerance"] = (goal.goal_tolerance[0].name, goal.goal_tolerance[0].position)
        feedback = FJT.Feedback(joint_names=goal.trajectory.joint_names)
        feedback.desired.positions = list(goal.trajectory.points[-1].positions)
        goal_handle.publish_feedback(feedback)
        goal_handle.succeed()
        return FJT.Result(error_code=FJT.Result.SUCCESSFUL,
                          error_string=f"followed {len(goal.trajectory.points)} points "
                                       f"of {','.join(goal.trajectory.joint_names)}")

    context = rclpy.Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    node = rclpy.create_node("packaging_fjt_probe", context=context)
    spinner = None
    try:
        server = ActionServer(node, FJT, "arm/follow_joint_trajectory", execute_callback=execute,
                              goal_callback=on_goal)
        client = ActionClient(node, FJT, "arm/follow_joint_trajectory")
        executor.add_node(node)
        spinner = threading.Thread(target=executor.spin, daemon=True)
        spinner.start()
        assert client.wait_for_server(timeout_sec=20.0), "action server never appeared"

        goal = FJT.Goal()
        goal.trajectory.joint_names = ["joint1", "joint2", "joint3"]
        goal.trajectory.points = [
            JointTrajectoryPoint(positions=[0.0, 0.0, 0.0], time_from_start=Duration(sec=0)),
            JointTrajectoryPoint(positions=[1.5093, 0.6072, 1.4052], velocities=[0.0] * 3,
                                 time_from_start=Duration(sec=2, nanosec=500_000_000)),
        ]
        goal.goal_tolerance = [JointTolerance(name="joint2", position=0.01)]
        goal.goal_time_tolerance = Duration(sec=1)
        feedback_seen = []

        goal_handle = _wait(client.send_goal_async(goal, feedback_callback=feedback_seen.append))
        assert goal_handle.accepted
        response = _wait(goal_handle.get_result_async())
        assert response.status == 4  # action_msgs/GoalStatus STATUS_SUCCEEDED
        assert response.result.error_code == FJT.Result.SUCCESSFUL
        assert response.result.error_string == "followed 2 points of joint1,joint2,joint3"
        assert received == {"joint_names": ["joint1", "joint2", "joint3"],
                            "last_positions": [1.5093, 0.6072, 1.4052],
                            "tolerance": ("joint2", 0.01)}
        deadline = time.monotonic() + 5.0
        while not feedback_seen and time.monotonic() < deadline:
            time.sleep(0.01)
        # Feedback travels on its own topic and may trail the result; it must still arrive.
        assert feedback_seen and list(feedback_seen[0].feedback.desired.positions) == [1.5093, 0.6072, 1.4052]

        rejected = _wait(client.send_goal_async(FJT.Goal()))
        assert not rejected.accepted
        server.destroy()
        client.destroy()
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        if spinner is not None:
            spinner.join(timeout=5.0)


def _wait(future, timeout=20.0):
    """Result of an rclpy future completed by the executor thread (raises on timeout)."""
    deadline = time.monotonic() + timeout
    while not future.done():
        if time.monotonic() > deadline:
            raise AssertionError("no answer from the action server within %.0f s" % timeout)
        time.sleep(0.005)
    return future.result()


# --- 3. the colcon route ----------------------------------------------------------

GUARD = "robot_3r_description.startup"


def _guarded_module(value: str) -> str:
    """The module a console script runs behind the start-up guard ("...startup:node.<module>")."""
    module, _, attr = value.partition(":")
    kind, _, target = attr.partition(".")
    assert module == GUARD and kind in ("node", "tool") and target, \
        f"{value!r} does not start behind the start-up guard {GUARD}"
    return target


def _pip_console_scripts() -> dict[str, set[str]]:
    """Console scripts of the pip distribution, grouped by the package their module is in."""
    by_package: dict[str, set[str]] = {}
    for entry in importlib.metadata.distribution("robot_3r").entry_points:
        if entry.group == "console_scripts":
            by_package.setdefault(_guarded_module(entry.value).split(".")[0], set()).add(entry.name)
    return by_package


def _colcon_console_scripts() -> dict[str, str]:
    """name -> entry point value of every console script in the four colcon setup.py files."""
    found = {}
    for package in PACKAGES:
        tree = ast.parse((ROOT / package / "setup.py").read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Dict):
                for key, value in zip(node.keys, node.values):
                    if isinstance(key, ast.Constant) and key.value == "console_scripts":
                        for item in value.elts:
                            name, _, target = item.value.partition("=")
                            found[name.strip()] = target.strip()
    return found


def test_every_console_script_starts_behind_the_guard_with_the_same_target_both_routes():
    import importlib.util

    pip = {e.name: e.value for e in importlib.metadata.distribution("robot_3r").entry_points
           if e.group == "console_scripts"}
    assert pip == _colcon_console_scripts()
    assert len(pip) == 11
    for name, value in pip.items():
        target = _guarded_module(value)
        spec = importlib.util.find_spec(target)
        assert spec is not None and spec.origin, f"{name}: no module {target}"
        assert "def main(" in pathlib.Path(spec.origin).read_text(), f"{name}: {target} has no main()"
    # The guard itself stays import-light: nothing beyond a few standard-library modules.
    tree = ast.parse((ROOT / "robot_3r_description/robot_3r_description/startup.py").read_text())
    typing_only = {id(n) for block in ast.walk(tree) if isinstance(block, ast.If)
                   and isinstance(block.test, ast.Name) and block.test.id == "TYPE_CHECKING"
                   for stmt in block.body for n in ast.walk(stmt)}  # never run: for mypy only
    imported = set()
    for n in ast.walk(tree):
        if id(n) in typing_only:
            continue
        if isinstance(n, ast.Import):
            imported |= {alias.name.split(".")[0] for alias in n.names}
        elif isinstance(n, ast.ImportFrom):
            imported.add(n.module.split(".")[0])
    assert imported <= {"__future__", "atexit", "gc", "importlib", "os", "select", "signal", "sys",
                        "threading", "time"}


def test_control_msgs_subset_is_hidden_from_colcon():
    assert (ROOT / "scripts/control_msgs/COLCON_IGNORE").is_file()
    assert (ROOT / "scripts/control_msgs/package.xml").is_file()


def test_package_manifests_parse_with_catkin_pkg():
    from catkin_pkg.package import parse_package

    names = {}
    for folder in (*PACKAGES, "scripts/control_msgs"):
        package = parse_package(str(ROOT / folder / "package.xml"))  # validates e-mails too
        names[folder] = (package.name, package.package_format)
        assert package.maintainers, folder
    assert names == {**{p: (p, 3) for p in PACKAGES}, "scripts/control_msgs": ("control_msgs", 3)}


def test_colcon_symlink_install_builds_the_four_packages(tmp_path):
    colcon = VENV_BIN / "colcon"
    if not colcon.exists():
        pytest.fail(f"colcon is missing from {VENV_BIN}: run scripts/bootstrap (test extra)")
    env = dict(os.environ)
    env["AMENT_PREFIX_PATH"] = sys.prefix
    env["PATH"] = f"{VENV_BIN}{os.pathsep}{env.get('PATH', '')}"
    env.pop("PYTHONPATH", None)
    env.pop("COLCON_PREFIX_PATH", None)
    build = subprocess.run(
        [str(colcon), "--log-base", str(tmp_path / "log"), "build", "--symlink-install",
         "--base-paths", str(ROOT), "--build-base", str(tmp_path / "build"),
         "--install-base", str(tmp_path / "install"), "--event-handlers", "console_direct-"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]

    install = tmp_path / "install"
    # Exactly our four packages: scripts/control_msgs (COLCON_IGNORE) and .venv stay out.
    built = sorted(p.name for p in install.iterdir() if p.is_dir())
    assert built == sorted(PACKAGES), build.stdout[-2000:]
    assert "control_msgs" not in build.stdout + build.stderr

    # Data files land in share/<pkg> (found there by resources.share_file via AMENT_PREFIX_PATH).
    share = install / "robot_3r_description/share/robot_3r_description"
    for data in ("urdf/robot_3r.urdf", "scenes/sparse.yaml", "scenes/dense.yaml"):
        assert (share / data).is_file(), data

    scripts = _pip_console_scripts()
    for package in PACKAGES:
        assert (install / package / "share" / package / "package.xml").is_file()
        assert (install / package / "share/ament_index/resource_index/packages" / package).exists()
        lib = install / package / "lib" / package
        installed = {p.name for p in lib.iterdir()} if lib.is_dir() else set()
        assert installed == scripts.get(package, set()), package

    # The manual's `ros2 launch robot_3r_bringup robot_3r_bringup.launch.py`: robot_3r_sim
    # registers the lab's package name and installs the launch file under it too.
    sim = install / "robot_3r_sim/share"
    assert (sim / "ament_index/resource_index/packages/robot_3r_bringup").exists()
    assert (sim / "robot_3r_bringup/launch/robot_3r_bringup.launch.py").is_file()
    assert (sim / "robot_3r_sim/launch/robot_3r_bringup.launch.py").is_file()

    # A real workspace user sources the install and runs the executable (ros2 run does the same).
    exe = install / "robot_3r_description/lib/robot_3r_description/simple_obstacle_publisher"
    run = subprocess.run(
        ["sh", "-c", '. "$1/setup.sh" && "$2" --help', "sh", str(install), str(exe)],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    assert "usage:" in run.stdout.lower()
    assert "Traceback" not in run.stdout + run.stderr


# --- 4. the namespace-package trap ---------------------------------------------------------

@pytest.mark.parametrize("package", PACKAGES)
def test_python_c_from_repo_root_imports_the_real_package(package):
    # python -c puts the current folder (the repository root) first on sys.path, where the
    # outer ament folder of the same name would otherwise import as an empty namespace package.
    out = subprocess.run(
        [sys.executable, "-c", f"import {package}; print({package}.__file__)"],
        cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    path = pathlib.Path(out.stdout.strip().splitlines()[-1])
    assert path.is_file(), out.stdout
    assert path.resolve() == (ROOT / package / package / "__init__.py").resolve()


def test_bootstrap_second_run_is_a_no_op():
    # The venv under test was made by scripts/bootstrap; a repeated run must find nothing to do.
    bootstrap = ROOT / "scripts/bootstrap"
    if pathlib.Path(sys.prefix).resolve() != (ROOT / ".venv").resolve():
        pytest.skip("tests run outside the repository's .venv; bootstrap manages only that one")
    for _ in range(2):  # the first run catches up if files changed since the last bootstrap
        out = subprocess.run(["bash", str(bootstrap)], cwd=ROOT, capture_output=True, text=True,
                             timeout=900, stdin=subprocess.DEVNULL)
        assert out.returncode == 0, out.stdout + out.stderr
    assert "[bootstrap] up to date" in out.stdout
    assert "pip:" not in out.stdout and "building" not in out.stdout


def test_bootstrap_rejects_unknown_arguments():
    out = subprocess.run(["bash", str(ROOT / "scripts/bootstrap"), "--frobnicate"],
                         capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines()[-1] == "scripts/bootstrap: error: unknown argument: --frobnicate"
