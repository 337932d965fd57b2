"""The simulator package's command-line front: robot_3r_description's one node entry point.

Everything lives in :mod:`robot_3r_description.node_main` (``--ros-args`` split, signals,
spin, executor teardown) and :mod:`robot_3r_description.parameters` (the parameter table that
declares the descriptors and writes ``--help``); the names here are what this package's
executables and tests import.
"""
from __future__ import annotations

from typing import Sequence

from robot_3r_description.node_main import (NodeArgumentParser, init_ros, run_node,
                                            single_threaded_executor, spin_until, split_ros_args,
                                            stop_executor)
from robot_3r_description.parameters import ParamSpec

__all__ = ["ParamDoc", "ParamSpec", "make_parser", "init_ros", "run_node", "single_threaded_executor",
           "spin_until", "split_ros_args", "stop_executor"]

#: a row of a parameter table (the simulator's name for it)
ParamDoc = ParamSpec


def make_parser(prog: str, description: str, params: Sequence[ParamSpec], example: str
                ) -> NodeArgumentParser:
    return NodeArgumentParser(prog, description, params, [example])
