"""The ``main()`` of the single-node executables of this package: robot_3r_description's one node
entry point (:func:`robot_3r_description.node_main.run_node`: our flags, ``--ros-args``, signals,
spin, one-line errors with exit status 2, shutdown), under the name the publishers call."""
from __future__ import annotations

import argparse
from typing import Callable, Optional, Sequence

from rclpy.node import Node

from robot_3r_description.node_main import run_node


def run_single_node(prog: str, make_node: Callable[[], Node], parser: argparse.ArgumentParser,
                    user_errors: tuple = (), args: Optional[Sequence[str]] = None) -> int:
    """Run ``make_node()`` until Ctrl+C or SIGTERM; return the process exit status.

    ``user_errors`` are the exception types that mean "bad input" (a malformed scene file, an
    unreadable URDF): they and rejected ROS parameter overrides are reported in one line.
    """
    return run_node(prog, make_node, parser, args=args, user_errors=user_errors)
