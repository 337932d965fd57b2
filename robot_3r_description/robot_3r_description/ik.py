"""Closed-form inverse kinematics of robot_3r's tool position (numpy only, no ROS).

Three revolute joints fix the three coordinates of the tool, so the position problem has a finite
set of solutions, found in closed form; no numerical fallback is needed.

Derivation, from ``urdf/robot_3r.urdf`` (lab5_facts.md §1): joint1 turns about the world z axis at
height z₁ = 0.955 m; joint2 sits 0.4 m above it and 0.05 m along link1's y, joint3 another 0.4 m
up and 0.05 m along y, both turning about y; the tool is 0.3 m above joint3. A turn about y maps
(0, 0, L) to (L sin θ, 0, L cos θ) and leaves y alone, so in link1's frame the tool is at

    p₁ = (r, d, z₂ + h),   r = L₂ sin q₂ + L₃ sin(q₂ + q₃),   h = L₂ cos q₂ + L₃ cos(q₂ + q₃)

with L₂ = 0.4 m, L₃ = 0.3 m, the side offset d = 0.05 + 0.05 = 0.1 m and z₂ = 0.4 m, and in the
world p = (0, 0, z₁) + Rz(q₁) p₁. For a target (x, y, z):

1. **joint1** (an arm with a shoulder offset, as the PUMA's): Rz keeps lengths, so
   x² + y² = r² + d², giving r = ±√(x² + y² − d²), one sign per *shoulder branch*, and
   q₁ = atan2(y, x) − atan2(d, r). A target closer than d to the z axis is out of reach.
2. **joints 2 and 3**: what is left is a planar 2R arm in link1's (h, r) plane, h = z − z₁ − z₂.
   The law of cosines gives cos q₃ = (r² + h² − L₂² − L₃²) / (2 L₂ L₃), so q₃ = ±acos(…), one sign
   per *elbow branch*, and q₂ = atan2(r, h) − atan2(L₃ sin q₃, L₂ + L₃ cos q₃)
   (e.g. Spong, Hutchinson, Vidyasagar, *Robot Modeling and Control*, §5.3, with the angles
   measured from the vertical). √(r² + h²) is the tool's distance from joint2's axis, so the
   reachable shell is |L₂ − L₃| ≤ √(r² + h²) ≤ L₂ + L₃.

Branch names: *shoulder_left* is r > 0 (link1's x axis points towards the target; seen from
above, the arm's 0.1 m side offset lies left of the line from the base to the target),
*shoulder_right* is r < 0 (joint1 turned about half a turn further, the arm reaching back over
the shoulder). *elbow_up* has joint3 above the line from joint2 to the tool (q₃ > 0 on the left
shoulder, q₃ < 0 on the right one), *elbow_down* below it.

Every candidate is wrapped into the joint limits where a 2π-equivalent fits (else it is rejected
with the joint and its value), checked against the URDF forward kinematics
(:meth:`RobotModel.tool_positions`) to ``tolerance`` (1e-9 m), and branches that coincide at a
singularity (tool exactly d from the z axis: the shoulder branches; arm fully stretched or folded:
the elbow branches) are reported once. The lengths are not typed in here: :class:`ArmGeometry`
reads them from the model's FK and checks the closed form against it, so a URDF of another shape
is refused instead of solved wrongly.
"""
from __future__ import annotations

import dataclasses
import functools
import math
from typing import Optional, Tuple

import numpy as np

from .model import RobotModel, RobotModelError, load_robot

__all__ = ["BRANCHES", "ArmGeometry", "IKSolution", "IKResult", "ToolIK", "tool_ik"]

#: the four solution branches, in the order they are reported
BRANCHES = ("shoulder_left/elbow_up", "shoulder_left/elbow_down",
            "shoulder_right/elbow_up", "shoulder_right/elbow_down")
#: two branches closer than this (rad, every joint) are one solution (a singular target); the
#: square roots near a singularity turn rounding errors of 1e-16 into angle errors of ~1e-8 rad
SAME_BRANCH = 1e-6
#: slack (m) on the reach checks so that a target exactly on the boundary is solved, not refused
REACH_SLACK = 1e-10


@dataclasses.dataclass(frozen=True)
class ArmGeometry:
    """The lengths of the derivation above, in metres (read from the URDF by :meth:`from_model`)."""

    z_shoulder: float  # z₁ + z₂: height of joint2's axis over the world origin
    offset: float  # d: side offset of the tool plane from joint1's axis
    upper_arm: float  # L₂: joint2 → joint3
    forearm: float  # L₃: joint3 → tool

    @property
    def max_reach(self) -> float:
        return self.upper_arm + self.forearm

    @property
    def min_reach(self) -> float:
        return abs(self.upper_arm - self.forearm)

    def tool_position(self, q) -> np.ndarray:
        """The closed-form forward kinematics p = (0, 0, z₁) + Rz(q₁) p₁ for q (N, 3) -> (N, 3)."""
        q = np.atleast_2d(np.asarray(q, float))
        q1, q2, q23 = q[:, 0], q[:, 1], q[:, 1] + q[:, 2]
        r = self.upper_arm * np.sin(q2) + self.forearm * np.sin(q23)
        h = self.upper_arm * np.cos(q2) + self.forearm * np.cos(q23)
        c, s = np.cos(q1), np.sin(q1)
        return np.column_stack([c * r - s * self.offset, s * r + c * self.offset, self.z_shoulder + h])

    @classmethod
    def from_model(cls, model: RobotModel) -> "ArmGeometry":
        """Read the lengths from the FK at q = 0 and check the closed form on probe configurations."""
        frames = model.fk(np.zeros(3))
        joint1, joint2, joint3 = (frames[link][0, :3, 3] for link in ("link1", "link2", "link3"))
        tool = frames[model.tool_link][0, :3, 3]
        geometry = cls(z_shoulder=float(joint2[2]), offset=float(tool[1] - joint1[1]),
                       upper_arm=float(joint3[2] - joint2[2]), forearm=float(tool[2] - joint3[2]))
        probes = np.random.default_rng(0).uniform(-math.pi, math.pi, (64, 3))
        probes = np.vstack([np.zeros(3), np.eye(3), probes])
        error = np.max(np.abs(geometry.tool_position(probes) - model.tool_positions(probes)))
        if not error < 1e-12 or joint1[0] != 0.0 or joint1[1] != 0.0:
            raise RobotModelError(f"{model.urdf_path}: the closed-form IK needs robot_3r's joint layout "
                                  f"(z, y, y axes, offsets as in robot_3r.urdf); FK differs by {error:.3g} m")
        return geometry


@dataclasses.dataclass(frozen=True)
class IKSolution:
    """One joint configuration putting the tool on the target."""

    branch: str  # one of BRANCHES
    q: np.ndarray  # (3,) rad, inside the joint limits
    error: float  # ‖FK(q) − target‖ in metres (URDF forward kinematics)


@dataclasses.dataclass(frozen=True)
class IKResult:
    """All solutions of one target, and why the other branches are not among them.

    ``reason`` is empty when the target is reachable; otherwise it says why no branch exists at
    all (out of reach by how much, too close to the axis). ``rejected`` maps each branch that is
    not a solution to its reason (beyond a joint limit, coinciding with another branch at a
    singularity). ``singular`` names the singularity the target lies on, if any.
    """

    target: np.ndarray
    solutions: Tuple[IKSolution, ...]
    rejected: Tuple[Tuple[str, str], ...] = ()
    reason: str = ""
    singular: str = ""

    @property
    def reachable(self) -> bool:
        return bool(self.solutions)

    @property
    def branches(self) -> Tuple[str, ...]:
        return tuple(s.branch for s in self.solutions)

    @property
    def configurations(self) -> np.ndarray:
        """The solutions as an array (K, 3), in branch order (K = 0 when unreachable)."""
        return np.array([s.q for s in self.solutions]).reshape(-1, 3)

    def solution(self, branch: str) -> Optional[IKSolution]:
        """The solution of one branch, or None."""
        return next((s for s in self.solutions if s.branch == branch), None)

    def why_not(self, branch: str) -> str:
        """Why ``branch`` is not a solution ('' if it is)."""
        if self.solution(branch) is not None:
            return ""
        return dict(self.rejected).get(branch, self.reason)

    def summary(self) -> str:
        """One line for logs."""
        where = "[" + ", ".join(f"{v:.4f}" for v in self.target) + "]"
        if not self.reachable:
            return f"IK {where}: unreachable: {self.reason}"
        found = ", ".join(f"{s.branch} [{s.q[0]:.4f}, {s.q[1]:.4f}, {s.q[2]:.4f}]" for s in self.solutions)
        rejected = "".join(f"; {b}: {why}" for b, why in self.rejected)
        singular = f" ({self.singular})" if self.singular else ""
        return f"IK {where}: {len(self.solutions)} solution(s){singular}: {found}{rejected}"


def _format_q(q) -> str:
    return "[" + ", ".join(f"{v:.4f}" for v in q) + "]"


class ToolIK:
    """Closed-form tool-position IK for one :class:`RobotModel` (see the module docstring)."""

    def __init__(self, model: Optional[RobotModel] = None, tolerance: float = 1e-9):
        self.model = model if model is not None else load_robot()
        self.geometry = ArmGeometry.from_model(self.model)
        if not tolerance > 0:
            raise ValueError(f"tolerance must be > 0, got {tolerance}")
        self.tolerance = float(tolerance)

    def _into_limits(self, q: np.ndarray):
        """q with every angle moved by a multiple of 2π into the limits, or (None, reason)."""
        out = np.empty(3)
        for i, (name, value, lo, hi) in enumerate(zip(self.model.joint_names, q, self.model.lower,
                                                      self.model.upper)):
            wrapped = math.remainder(value, 2.0 * math.pi)  # in [−π, π]
            fits = [v for v in (wrapped, wrapped - 2 * math.pi, wrapped + 2 * math.pi) if lo <= v <= hi]
            if not fits:
                return None, (f"{name} = {wrapped:.4f} rad is beyond its limits [{lo:.2f}, {hi:.2f}] "
                              f"(no 2π-equivalent fits)")
            out[i] = min(fits, key=abs)
        return out, ""

    def solve(self, target) -> IKResult:
        """Every branch for the tool position ``target`` (x, y, z) in frame ``world``, metres.

        Raises ValueError for a target that is not three finite numbers.
        """
        try:
            p = np.asarray(target, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            p = np.empty(0)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            shown = repr(target) if len(repr(target)) <= 80 else repr(target)[:77] + "..."
            raise ValueError(f"an IK target must be three finite numbers (x, y, z in m), got {shown}")
        g = self.geometry
        x, y, z = p
        rho = math.hypot(x, y)
        if rho < g.offset - REACH_SLACK:
            where = ("on joint1's axis" if rho < 1e-12
                     else f"{rho:.4f} m from joint1's axis (the world z axis)")
            return IKResult(p, (), reason=(f"out of reach: the target is {where}; the {g.offset:.2f} m side offset "
                                           f"keeps the tool at least {g.offset:.2f} m from that axis "
                                           f"(short by {g.offset - rho:.4f} m)"))
        r_abs = math.sqrt(max(rho * rho - g.offset * g.offset, 0.0))
        h = z - g.z_shoulder
        planar = math.hypot(r_abs, h)  # the tool's distance from joint2's axis
        if planar > g.max_reach + REACH_SLACK:
            return IKResult(p, (), reason=(f"out of reach by {planar - g.max_reach:.4f} m: the target is "
                                           f"{planar:.4f} m from joint2's axis, the arm reaches {g.max_reach:.2f} m"))
        if planar < g.min_reach - REACH_SLACK:
            return IKResult(p, (), reason=(f"out of reach by {g.min_reach - planar:.4f} m: the target is "
                                           f"{planar:.4f} m from joint2's axis, the folded arm keeps the tool "
                                           f"{g.min_reach:.2f} m away"))
        cos_q3 = (planar * planar - g.upper_arm ** 2 - g.forearm ** 2) / (2.0 * g.upper_arm * g.forearm)
        q3_abs = math.acos(min(1.0, max(-1.0, cos_q3)))
        phi = math.atan2(y, x)
        candidates = []
        for shoulder, sign in (("shoulder_left", 1.0), ("shoulder_right", -1.0)):
            r = sign * r_abs
            q1 = phi - math.atan2(g.offset, r)
            for elbow, elbow_sign in (("elbow_up", 1.0), ("elbow_down", -1.0)):
                q3 = sign * elbow_sign * q3_abs  # elbow up: q3 > 0 on the left shoulder, < 0 on the right
                q2 = math.atan2(r, h) - math.atan2(g.forearm * math.sin(q3), g.upper_arm + g.forearm * math.cos(q3))
                candidates.append((f"{shoulder}/{elbow}", np.array([q1, q2, q3])))
        why_rejected: dict[str, str] = {}  # branch -> why it is not a solution
        singular: list[str] = []
        # distinct branches (branch, raw q); those within the limits (branch, q)
        kept: list[tuple[str, np.ndarray]] = []
        inside: list[tuple[str, np.ndarray]] = []
        for branch, q_raw in candidates:
            twin = next((b for b, q in kept if np.max(np.abs(np.remainder(q - q_raw + math.pi, 2 * math.pi)
                                                               - math.pi)) < SAME_BRANCH), None)
            if twin is not None:
                kind = "shoulder" if twin.split("/")[0] != branch.split("/")[0] else "elbow"
                why = ("the target is exactly the side offset from joint1's axis" if kind == "shoulder"
                       else "the arm is fully stretched" if cos_q3 > 0 else "the arm is fully folded")
                why_rejected[branch] = f"coincides with {twin} ({kind} singularity: {why})"
                if f"{kind} singularity: {why}" not in singular:
                    singular.append(f"{kind} singularity: {why}")
                continue
            kept.append((branch, q_raw))
            q, why = self._into_limits(q_raw)
            if q is None:
                why_rejected[branch] = why
            else:
                inside.append((branch, q))
        solutions = []
        if inside:  # the URDF forward kinematics of all candidates in one call
            configurations = np.array([q for _, q in inside])
            reached = self.model.fk_rotations_positions(configurations)[self.model.tool_link][1]
            for (branch, q), tool in zip(inside, reached):
                error = float(np.linalg.norm(tool - p))
                if error <= self.tolerance:
                    solutions.append(IKSolution(branch, q, error))
                else:
                    why_rejected[branch] = (f"forward-kinematics check failed: {_format_q(q)} misses the target "
                                        f"by {error:.3g} m")
        rejected = tuple((b, why_rejected[b]) for b in BRANCHES if b in why_rejected)
        reason = "" if solutions else "every branch is beyond a joint limit: " + "; ".join(
            f"{b}: {w}" for b, w in rejected)
        return IKResult(p, tuple(solutions), tuple(rejected), reason, "; ".join(singular))


@functools.lru_cache(maxsize=1)
def _default_ik() -> ToolIK:
    return ToolIK()


def tool_ik(target, model: Optional[RobotModel] = None) -> IKResult:
    """Every IK branch of ``target`` (x, y, z in frame ``world``, m) for robot_3r (default model)."""
    solver = _default_ik() if model is None else ToolIK(model)
    return solver.solve(target)
