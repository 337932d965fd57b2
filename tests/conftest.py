"""Shared pytest set-up.

Every test run gets its own ROS domain (random ``ROS_DOMAIN_ID``, discovery limited to
localhost) and a Fast DDS profile with fast initial announcements, so that test runs never
see each other's nodes and processes discover each other in milliseconds. Child processes
started by the tests inherit this environment.
"""
import faulthandler
import os
import pathlib
import random
import sys

import pytest

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent

faulthandler.enable()

if "ROS_DOMAIN_ID" not in os.environ or os.environ.get("ROBOT_3R_TEST_KEEP_DOMAIN") != "1":
    # 0..101 are the safe domain ids for Fast DDS ports; avoid 0 (the default domain).
    os.environ["ROS_DOMAIN_ID"] = str(random.SystemRandom().randint(1, 101))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", str(HERE / "fastdds_fast_discovery.xml"))
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("PYTHONUNBUFFERED", "1")
os.environ.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")

# Helpers shared by the test modules live next to this file (rosutil.py, recording.py).
sys.path.insert(0, str(HERE))

pytest_plugins = ["recording"]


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
