"""Cartesian paths: the tool on a straight line, followed on one IK branch (MoveIt's computeCartesianPath).

MoveIt's ``computeCartesianPath`` (moveit_core ``CartesianInterpolator``) moves the tool from its
current pose to a target along a straight line: it samples the line every ``max_step`` metres,
solves IK at every sample seeded with the previous solution, and stops at the first sample whose
solution is invalid or jumps too far in joint space, returning the *fraction* of the line achieved
(1.0 = all of it). This module does the same for a tool *position* (robot_3r's three joints fix the
tool position, not its orientation), with a closed-form IK instead of a seeded numerical one:

1. The line p(λ) = p₀ + λ (p_target − p₀), λ ∈ [0, 1], p₀ = FK(q_start), is sampled at
   N = ⌈‖p_target − p₀‖ / step⌉ equal steps (so no step is longer than ``step``).
2. The **branch** is the start configuration's own (the IK solution of p₀ nearest q_start); every
   sample takes that branch's solution, each joint moved by the multiple of 2π that puts it nearest
   the previous sample (continuity). Staying on one branch is what seeding a numerical solver with
   the previous solution does, without its risk of hopping to another branch near a singularity.
3. The walk stops at the first sample that is

   * **unreachable** on the branch (out of reach, or the branch itself is beyond a joint limit),
   * beyond a **joint limit** (continuing would need a joint past ``lower``/``upper``),
   * **discontinuous**: some joint would move more than ``jump_threshold`` rad in one step (MoveIt's
     absolute ``revolute_jump_threshold``; 0 disables the test). A 1 cm step moves a joint by at
     most 0.1 rad wherever the tool is at least 0.1 m from the joint's axis; large steps appear
     near singularities (the arm fully stretched, the tool near joint1's axis), where a real arm
     would need very high joint speeds,
   * in **collision**: the sample, or a configuration on the joint-space segment from the previous
     sample (checked every ``resolution`` rad in the largest joint, as the planners' motion
     validator), is invalid for ``valid``.

   The result keeps the samples up to the last good one and says why it stopped.

Everything robot-specific is injected (``fk``, ``ik``, ``valid``, ``why_invalid``, the limits);
:func:`arm_cartesian_path`'s defaults are this package's (the URDF FK, the closed-form IK,
``collision.ArmCollisionChecker``). It lives with the world model, below the planners, because
the via-point node follows such lines without planning (``via_points_source:=cartesian``). No rclpy.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from .motion import edges_states

__all__ = ["DEFAULT_STEP", "DEFAULT_JUMP_THRESHOLD", "STOP_REASONS", "CartesianPath", "cartesian_path",
           "line_distances", "arm_cartesian_path"]

#: Default sample spacing on the line (m), as MoveIt tutorials' eef_step of 1 cm.
DEFAULT_STEP = 0.01
#: Default largest joint move (rad) between two samples; see the module docstring.
DEFAULT_JUMP_THRESHOLD = 0.5
#: Largest joint step (rad) between two collision-checked configurations of one segment.
DEFAULT_RESOLUTION = 0.02
#: Why a walk ended: "" = the whole line; the rest as in the module docstring.
STOP_REASONS = ("", "invalid start", "unreachable", "joint limit", "discontinuity", "collision")


@dataclass(frozen=True)
class CartesianPath:
    """The part of the line that was achieved.

    ``path`` (M, n) joint configurations, ``path[0]`` the start; ``points`` (M, 3) their tool
    positions on the line; ``requested`` (N + 1, 3) every sample of the whole line; ``fraction``
    = (M − 1) / N (1.0 when the line has zero length); ``branch`` the IK branch followed; ``stop``
    one of :data:`STOP_REASONS` and ``reason`` the sentence that explains it ("" when complete).
    """

    start: np.ndarray
    target: np.ndarray
    step: float
    branch: str
    path: np.ndarray
    points: np.ndarray
    requested: np.ndarray
    fraction: float
    stop: str
    reason: str

    @property
    def complete(self) -> bool:
        return self.stop == ""

    def summary(self) -> str:
        """One line for logs."""
        done = (f"Cartesian path to {_fmt(self.target)} ({self.requested.shape[0] - 1} steps of "
                f"{self.step:g} m on {self.branch or 'no branch'}): fraction {self.fraction:.3f}")
        return done if self.complete else f"{done}; stopped: {self.reason}"


def _fmt(values) -> str:
    return "[" + ", ".join(f"{v:.4f}" for v in values) + "]"


def _as_point(value, name: str) -> np.ndarray:
    try:
        point = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        point = np.empty(0)
    if point.shape != (3,) or not np.all(np.isfinite(point)):
        raise ValueError(f"{name} must be three finite numbers (x, y, z in m), got {value!r}")
    return point


def line_distances(points, a, b) -> np.ndarray:
    """Distance (m) of every point (N, 3) from the segment a–b (for checking a tool path)."""
    points = np.atleast_2d(np.asarray(points, float))
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    length2 = float(d @ d)
    lam = np.zeros(len(points)) if length2 == 0 else np.clip((points - a) @ d / length2, 0.0, 1.0)
    return np.linalg.norm(points - (a + lam[:, None] * d), axis=1)


def _wrap(delta: np.ndarray) -> np.ndarray:
    """Angles in [−π, π)."""
    return np.remainder(delta + math.pi, 2.0 * math.pi) - math.pi


def _branch_solution(result, branch: str):
    """The configuration of ``branch`` in an IK result, or (None, why). At a singularity the branch
    may be reported under the name of the branch it coincides with: that one is the same state."""
    solution = result.solution(branch)
    if solution is not None:
        return solution.q, ""
    why = result.why_not(branch)
    twin = next((s for s in result.solutions if f"coincides with {s.branch}" in why), None)
    if twin is not None:
        return twin.q, ""
    return None, why


def cartesian_path(start, target, *, fk: Callable, ik: Callable, step: float = DEFAULT_STEP,
                   jump_threshold: float = DEFAULT_JUMP_THRESHOLD,
                   valid: Optional[Callable] = None, why_invalid: Optional[Callable] = None,
                   lower=None, upper=None, resolution: float = DEFAULT_RESOLUTION) -> CartesianPath:
    """Follow the straight tool line from FK(``start``) to ``target`` (see the module docstring).

    fk: configurations (N, n) -> tool positions (N, 3).
    ik: a tool position (3,) -> an IK result with ``solutions`` (each with ``branch`` and ``q``),
        ``solution(branch)`` and ``why_not(branch)`` (as ``robot_3r_description.ik.IKResult``).
    valid: configurations (N, n) -> (N,) bool (None: no collision checks); why_invalid: q -> str.
    lower, upper: joint limits (None: not checked here; ``ik`` and ``valid`` may still check them).
    Raises ValueError for a target that is not three finite numbers or a bad step/threshold.
    """
    q_start = np.asarray(start, dtype=float).reshape(-1)
    if q_start.size == 0 or not np.all(np.isfinite(q_start)):
        raise ValueError(f"the start configuration must be finite numbers, got {start!r}")
    p_target = _as_point(target, "a Cartesian target")
    for name, value, low in (("step", step, 0.0), ("resolution", resolution, 0.0)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > low):
            raise ValueError(f"{name} must be a positive number of {'m' if name == 'step' else 'rad'}, got {value!r}")
    if not (math.isfinite(jump_threshold) and jump_threshold >= 0):
        raise ValueError(f"jump_threshold must be >= 0 rad (0 = no check), got {jump_threshold!r}")
    p_start = np.asarray(fk(q_start[None, :]), float).reshape(-1, 3)[0]
    length = float(np.linalg.norm(p_target - p_start))
    steps = int(math.ceil(length / step - 1e-9)) if length > 0 else 0
    requested = p_start + np.linspace(0.0, 1.0, steps + 1)[:, None] * (p_target - p_start)

    def result(branch, path, stop="", reason=""):
        path = np.asarray(path, float).reshape(-1, q_start.size)
        fraction = 1.0 if steps == 0 and not stop else (path.shape[0] - 1) / max(steps, 1)
        return CartesianPath(q_start, p_target, float(step), branch, path, requested[:path.shape[0]],
                             requested, float(fraction), stop, reason)

    if valid is not None and not bool(np.asarray(valid(q_start[None, :])).reshape(-1)[0]):
        why = why_invalid(q_start) if why_invalid is not None else "invalid"
        return result("", q_start[None, :], "invalid start", f"the start configuration {_fmt(q_start)} is invalid: {why}")
    start_ik = ik(p_start)
    if not start_ik.solutions:
        return result("", q_start[None, :], "invalid start", f"no IK solution at the start's tool position: {start_ik.reason}")
    nearest = min(start_ik.solutions, key=lambda s: float(np.max(np.abs(_wrap(s.q - q_start)))))
    branch = nearest.branch

    # 1. IK on the branch, sample by sample, until unreachable / beyond a limit / a jump.
    walked = [q_start]
    stop, reason = "", ""
    for k in range(1, steps + 1):
        q_branch, why = _branch_solution(ik(requested[k]), branch)
        where = f"sample {k} of {steps} at {_fmt(requested[k])}"
        if q_branch is None:
            stop = "joint limit" if "limit" in why else "unreachable"
            reason = f"{where} has no {branch} solution: {why}"
            break
        previous = walked[-1]
        q = previous + _wrap(q_branch - previous)  # the 2π-equivalent nearest the previous sample
        if lower is not None and upper is not None:
            outside = np.flatnonzero((q < np.asarray(lower)) | (q > np.asarray(upper)))
            if outside.size:
                j = int(outside[0])
                stop = "joint limit"
                reason = (f"{where}: joint{j + 1} would have to reach {q[j]:.4f} rad on {branch}, beyond its "
                          f"limits [{np.asarray(lower)[j]:.2f}, {np.asarray(upper)[j]:.2f}]")
                break
        jump = np.abs(q - previous)
        if jump_threshold > 0 and jump.max() > jump_threshold:
            j = int(np.argmax(jump))
            stop = "discontinuity"
            reason = (f"{where}: joint{j + 1} would jump {jump[j]:.4f} rad in one step, more than "
                      f"jump_threshold {jump_threshold:g} rad (a singularity is near)")
            break
        walked.append(q)
    path = np.array(walked)

    # 2. Validity of every sample and of the joint-space segments between them, in one batch.
    if valid is not None and path.shape[0] > 1:
        starts, ends = path[:-1], path[1:]
        # the planners' edge states (max-norm steps of at most `resolution` rad), sample k excluded
        states, counts = edges_states(starts, ends, resolution, "max")
        owner = np.repeat(np.arange(1, path.shape[0]), counts)  # the sample each state leads to
        ok = np.asarray(valid(states), bool).reshape(-1)
        if not ok.all():
            bad = int(np.argmin(ok))
            k = int(owner[bad])
            why = why_invalid(states[bad]) if why_invalid is not None else "invalid"
            on = "at" if bad == int(np.cumsum(counts)[k - 1]) - 1 else "on the way to"
            stop = "collision"
            reason = (f"collision {on} sample {k} of {steps} at {_fmt(requested[k])}, q = {_fmt(states[bad])}: {why}")
            path = path[:k]
    return result(branch, path, stop, reason)


def arm_cartesian_path(start, target, checker=None, robot=None, **options) -> CartesianPath:
    """:func:`cartesian_path` for robot_3r: URDF FK, the closed-form IK, the joint limits and, when
    given, an ``ArmCollisionChecker``'s ``valid``/``why_invalid``."""
    from .ik import ToolIK  # imported on use: the model loads yourdfpy (~2 s)
    from .model import load_robot

    robot = robot if robot is not None else (checker.robot if checker is not None else load_robot())
    solver = ToolIK(robot)
    if checker is not None:
        options.setdefault("valid", checker.valid)
        options.setdefault("why_invalid", checker.why_invalid)
    return cartesian_path(start, target, fk=robot.tool_positions, ik=solver.solve,
                          lower=robot.lower, upper=robot.upper, **options)
