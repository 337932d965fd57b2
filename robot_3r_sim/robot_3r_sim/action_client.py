"""An rclpy ActionClient whose requests cannot lose their answers to another thread.

rclpy 7.1 (the Jazzy release on PyPI) sends a goal, cancel or result request first and only then
registers the future that waits for the answer. When an executor spins in another thread (a
test process, a benchmark, a GUI), a quick answer can be taken and handled in between: rclpy
logs "Ignoring unexpected goal response. There may be more than one action server ..." and the
future never completes. This is ros2/rclpy issue #1123; upstream fixed it with a lock (pull
request #1308 and its 2025 backports), which the wheels we install do not have yet.

:class:`SafeActionClient` does the same here: every request holds a lock from sending it to
registering its future, and :meth:`execute` (where answers are matched to futures) first passes
that lock. An answer can only be taken after its request was sent, so passing the lock then
means the future is registered; callbacks (feedback, done) still run without the lock held.
"""
from __future__ import annotations

import threading

from rclpy.action import ActionClient

__all__ = ["SafeActionClient"]


class SafeActionClient(ActionClient):
    """Drop-in :class:`rclpy.action.ActionClient` (same arguments) without the request race."""

    def __init__(self, *args, **kwargs):
        self._request_lock = threading.RLock()  # before super(): the waitable may run at once
        super().__init__(*args, **kwargs)

    def send_goal_async(self, *args, **kwargs):
        with self._request_lock:
            return super().send_goal_async(*args, **kwargs)

    def _cancel_goal_async(self, *args, **kwargs):
        with self._request_lock:
            return super()._cancel_goal_async(*args, **kwargs)

    def _get_result_async(self, *args, **kwargs):
        with self._request_lock:
            return super()._get_result_async(*args, **kwargs)

    async def execute(self, taken_data):
        # A request still between "sent" and "future registered" holds the lock: wait for it.
        with self._request_lock:
            pass
        return await super().execute(taken_data)
