"""Shared pytest set-up.

Every test run gets its own ROS domain (random ``ROS_DOMAIN_ID``, discovery limited to
localhost) and a Fast DDS profile with fast initial announcements, so that test runs never
see each other's nodes and processes discover each other in milliseconds. Child processes
started by the tests inherit this environment.
"""
import faulthandler
import fcntl
import os
import pathlib
import random
import sys
import tempfile

import pytest

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent

faulthandler.enable()
#: s one test may take before its worker dumps every thread's stack and exits (the test then fails
#: as "worker crashed" and the run goes on). faulthandler's timer is C code: it fires even when a
#: thread blocked inside a C call holds the GIL, where pytest-timeout's Python handler never runs.
TEST_WATCHDOG_S = float(os.environ.get("ROBOT_3R_TEST_WATCHDOG", "900"))



#: The files that take longest (wall clock, measured on 2 cores with 4 workers), longest first.
#: They are collected first, so that pytest-xdist (``--dist loadfile`` hands out whole files in
#: collection order) starts them first; in alphabetical order via_point_node and end_to_end came
#: last and the run ended with one or two workers busy for two minutes.
SLOW_FILES_FIRST = (
    "test_via_point_node.py", "test_end_to_end.py", "test_planner_node_lifecycle.py",
    "test_planner_nodes.py", "test_startup_signals.py", "test_cs460_scripts.py",
    "test_bench_cluster.py", "test_recorder_recovery.py", "test_demo.py", "test_anytime_planner.py",
    "test_sim_faults.py", "test_edge_refinement.py", "test_tool_goals.py", "test_render.py",
)


def pytest_collection_modifyitems(session, config, items):
    """Run the slow files first (see SLOW_FILES_FIRST); the others keep their order."""
    rank = {name: k for k, name in enumerate(SLOW_FILES_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: order within files


def _claim_domain_id() -> int:
    """A ROS domain id no other test run on this machine holds (an flock per id in /tmp).

    1..101 are the ids whose Fast DDS ports are always valid; 0 (everyone's default) is avoided.
    The lock file stays open, so the id is held until this pytest process exits.
    """
    ids = list(range(1, 102))
    random.SystemRandom().shuffle(ids)
    for domain in ids:
        handle = open(os.path.join(tempfile.gettempdir(), f"robot_3r_ros_domain_{domain}.lock"), "w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        _DOMAIN_LOCKS.append(handle)
        return domain
    return ids[0]  # every id taken: share one rather than fail


_DOMAIN_LOCKS: list = []
if os.environ.get("ROBOT_3R_TEST_KEEP_DOMAIN") != "1" or "ROS_DOMAIN_ID" not in os.environ:
    os.environ["ROS_DOMAIN_ID"] = str(_claim_domain_id())
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(HERE / "fastdds_fast_discovery.xml"))
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("PYTHONUNBUFFERED", "1")
# a child that dies of a fatal signal (SIGSEGV, SIGABRT) prints every thread's Python stack first
os.environ.setdefault("PYTHONFAULTHANDLER", "1")
os.environ.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")

# Helpers shared by the test modules live next to this file (rosutil.py, recording.py).
sys.path.insert(0, str(HERE))

pytest_plugins = ["recording", "ros_fixtures"]


@pytest.fixture(scope="session")
def repo_root() -> pathlib.Path:
    """The repository root."""
    return ROOT


@pytest.fixture(scope="session")
def artifacts_dir() -> pathlib.Path:
    """Git-ignored folder where tests leave their MCAP recordings and pictures."""
    path = ROOT / "artifacts"
    path.mkdir(exist_ok=True)
    return path


@pytest.fixture(autouse=True)
def _watchdog():
    """A hung test ends its worker after TEST_WATCHDOG_S with all stacks on stderr, never the run."""
    faulthandler.dump_traceback_later(TEST_WATCHDOG_S, exit=True)
    yield
    faulthandler.cancel_dump_traceback_later()
