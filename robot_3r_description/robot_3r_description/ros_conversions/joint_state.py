"""sensor_msgs/JointState ⇄ a configuration q in a given joint order.

Joints are matched **by name**, never by message order: a publisher may list them in another order
or add joints of its own (a gripper), and the lab's ``msg.position`` in message order then breaks.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
from sensor_msgs.msg import JointState

from .time import ns_to_time

__all__ = ["MissingJointsError", "joint_state_to_q", "q_to_joint_state"]


class MissingJointsError(ValueError):
    """A message lacks one of the arm's joints (or its position)."""


def joint_state_to_q(msg: JointState, joint_names: Sequence[str]) -> np.ndarray:
    """Positions of ``joint_names`` (in that order) from a JointState, matched by name.

    Raises MissingJointsError (one line) when a joint is absent, the message has fewer positions
    than names, or a position is not finite.
    """
    index = {name: i for i, name in enumerate(msg.name)}
    missing = [name for name in joint_names if name not in index]
    if missing:
        raise MissingJointsError(
            f"joint_states has no {', '.join(missing)} (it lists {list(msg.name)})")
    if len(msg.position) < len(msg.name):
        raise MissingJointsError(
            f"joint_states lists {len(msg.name)} joints but only {len(msg.position)} positions")
    q = np.array([msg.position[index[name]] for name in joint_names], dtype=float)
    if not np.all(np.isfinite(q)):
        raise MissingJointsError(f"joint_states has non-finite positions {q.tolist()}")
    return q


def q_to_joint_state(joint_names: Sequence[str], q, velocities=None, stamp_ns: int = 0) -> JointState:
    """A JointState of ``q`` (and velocities, if given); effort stays empty (no dynamics here)."""
    msg = JointState()
    msg.header.stamp = ns_to_time(stamp_ns)
    msg.name = list(joint_names)
    msg.position = [float(x) for x in q]
    if velocities is not None:
        msg.velocity = [float(x) for x in velocities]
    return msg
