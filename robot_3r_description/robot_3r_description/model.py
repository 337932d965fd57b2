"""The 3R arm as a Python object: joint limits, named states, collision boxes and batched FK.

The URDF is parsed with yourdfpy (the reference URDF reader); from it we keep, for every joint, its
parent/child links, its fixed origin transform ``T_origin`` (4x4), its axis ``a`` and its limits,
and for every link its box collision geometry. Forward kinematics is then our own, vectorised over
many configurations at once, because planners evaluate tens of thousands of configurations per
second and a Python loop per configuration (what yourdfpy's scene graph does) is far too slow.

Forward kinematics of a serial chain (e.g. Lynch & Park, *Modern Robotics*, ch. 4, in the
"product of local transforms" form URDF uses)::

    T_world_child = T_world_parent · T_origin(joint) · M(joint, q)

    M = Rot(a, q)    for revolute joints, with Rodrigues' formula
        Rot(a, q) = I + sin(q)·[a]x + (1 - cos(q))·[a]x²
    M = Trans(q·a)   for prismatic joints
    M = I            for fixed joints

Each step is done for all N configurations at once on arrays of shape (N, 4, 4).

Start-up cost: yourdfpy imports trimesh and SciPy, about 0.7 s of CPU that every node loading
the model would pay. What the model keeps of the parse (the "extract": names, joint origins, axes,
limits, collision boxes) is therefore cached as JSON under ``$ROBOT_3R_CACHE_DIR`` (default
``$XDG_CACHE_HOME/robot_3r`` or ``~/.cache/robot_3r``), keyed by the SHA-256 of the URDF text, the
installed yourdfpy (its file's size and time) and :data:`EXTRACT_VERSION`; another URDF, another
yourdfpy or a damaged entry means a new parse. ``ROBOT_3R_CACHE_DIR=`` (empty) always parses.

Acceleration limits are not part of URDF: they come from ``config/joint_limits.yaml`` (the lab's
MoveIt joint_limits.yaml, max_acceleration 0.8 rad/s²). Named states (arm_up, arm_ready) and the
disabled self-collision pairs come from ``config/robot_3r.srdf``.
"""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import os
import pathlib
import tempfile
import xml.etree.ElementTree as ET
import importlib.util
from typing import Any

import numpy as np

from .resources import share_file
from .safe_yaml import InputFileError, brief, load_yaml_file, read_text_file

__all__ = [
    "JOINT_NAMES",
    "COLLISION_LINKS",
    "LinkBox",
    "RobotModel",
    "RobotModelError",
    "load_robot",
]

PACKAGE = "robot_3r_description"
JOINT_NAMES = ("joint1", "joint2", "joint3")
#: Links that carry a collision box, from the base up (the lab's RigidBodyGeom order).
COLLISION_LINKS = ("base_link", "link0", "link1", "link2", "link3")
#: Largest URDF file read (the shipped one is a few kB; URDFs with inline comments stay far below).
MAX_URDF_BYTES = 4 << 20
#: Format of the cached URDF extract; bump it whenever :func:`_extract` keeps something new.
EXTRACT_VERSION = 1


class RobotModelError(ValueError):
    """The URDF/SRDF/limits files cannot be read or do not describe the expected arm."""


@dataclasses.dataclass(frozen=True)
class LinkBox:
    """A box collision shape attached to a link.

    ``size`` is the full edge lengths (x, y, z) in metres; ``origin`` the box centre in the link
    frame (the URDF ``<collision><origin xyz>``); ``origin_transform`` the whole 4x4 collision
    origin (its rotation is the identity for this robot, but we keep it so that a URDF with ``rpy``
    on a collision origin is still handled right).
    """

    link: str
    size: np.ndarray
    origin: np.ndarray
    origin_transform: np.ndarray = dataclasses.field(default_factory=lambda: np.eye(4), repr=False)

    @property
    def half_size(self) -> np.ndarray:
        """Half edge lengths, the form box-distance formulas use."""
        return 0.5 * self.size


@dataclasses.dataclass(frozen=True)
class _Joint:
    name: str
    kind: str  # "fixed" | "revolute" | "continuous" | "prismatic"
    parent: str
    child: str
    origin: np.ndarray  # (4, 4)
    axis: np.ndarray  # (3,) unit vector
    q_index: int  # column of q for actuated joints, -1 for fixed


def _readonly(array) -> np.ndarray:
    out = np.array(array, dtype=float)
    out.setflags(write=False)
    return out


@dataclasses.dataclass(frozen=True)
class _UrdfJoint:
    """One ``<joint>`` of the extract, as yourdfpy read it (origin 4x4 and axis as lists)."""

    name: str
    type: str
    parent: str
    child: str
    axis: list | None
    origin: list | None
    limit: list | None  # [lower, upper, velocity], any of them None


def _extract(urdf) -> dict[str, Any]:
    """What :class:`RobotModel` keeps of a yourdfpy ``URDF``, as plain JSON-able data."""
    def matrix(value) -> list | None:
        return None if value is None else np.asarray(value, dtype=float).tolist()

    links = []
    for link in urdf.robot.links:
        coll = link.collisions[0] if link.collisions else None
        box = None if coll is None or coll.geometry.box is None else coll.geometry.box.size
        links.append({"name": link.name, "box": matrix(box),
                      "box_origin": matrix(np.eye(4) if coll is None or coll.origin is None
                                           else coll.origin)})
    joints = [{"name": j.name, "type": j.type, "parent": j.parent, "child": j.child,
               "axis": matrix(j.axis), "origin": matrix(j.origin),
               "limit": None if j.limit is None else [j.limit.lower, j.limit.upper,
                                                      j.limit.velocity]}
              for j in urdf.robot.joints]
    return {"version": EXTRACT_VERSION, "name": urdf.robot.name, "links": links, "joints": joints}


def _cache_file(urdf_xml: str) -> pathlib.Path | None:
    """Where the extract of this URDF text is cached; None when caching is off."""
    folder = os.environ.get("ROBOT_3R_CACHE_DIR")
    if folder is None:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        folder = os.path.join(base, "robot_3r")
    if not folder:
        return None
    try:  # the installed reader: a new yourdfpy (a new file) may read the same text differently
        origin = importlib.util.find_spec("yourdfpy").origin  # type: ignore[union-attr]
        st = os.stat(origin)  # type: ignore[arg-type]
        reader = f"{origin}:{st.st_size}:{st.st_mtime_ns}"
    except (AttributeError, TypeError, ImportError, OSError):
        reader = "?"
    key = hashlib.sha256(f"{EXTRACT_VERSION}\0{reader}\0{urdf_xml}".encode()).hexdigest()
    return pathlib.Path(folder) / f"urdf-{key[:32]}.json"


def _read_cached_extract(path: pathlib.Path | None) -> dict[str, Any] | None:
    """The cached extract, or None if there is none or it is damaged (then the URDF is parsed)."""
    if path is None:
        return None
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("version") != EXTRACT_VERSION:
        return None
    return data


def _write_cached_extract(path: pathlib.Path, extract: dict[str, Any]) -> None:
    """Write atomically (a reader never sees half a file); a read-only cache is no error."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".urdf-", suffix=".tmp")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump(extract, f)
        os.replace(tmp, path)
    except OSError:
        pass


class RobotModel:
    """Kinematic and collision description of robot_3r (read-only once built).

    Attributes
    ----------
    name : robot name from the URDF (``robot_3r``).
    joint_names : the actuated joints, in the order of a configuration vector q.
    lower, upper, velocity_limit, acceleration_limit : arrays of shape (3,).
    limits : (3, 2) array of (lower, upper) rows.
    named_states : dict name -> q (3,), from the SRDF group states (arm_up, arm_ready).
    link_boxes : tuple of :class:`LinkBox`, one per link with a collision box (base_link .. link3).
    disabled_collision_pairs : frozenset of frozenset({link_a, link_b}) never checked for
        self-collision (adjacent links and the lab's "Never" pairs).
    links : every link name, root first; ``root_link`` is ``world``; ``tool_link`` the tool frame.
    static_links : links fixed to the world whatever q is (world, base_link, link0).
    urdf_path, urdf_xml : where the URDF came from and its text (for /robot_description).
    """

    def __init__(self, urdf_path: pathlib.Path, srdf_path: pathlib.Path | None,
                 limits_path: pathlib.Path | None):
        self.urdf_path = pathlib.Path(urdf_path)
        if not os.path.exists(self.urdf_path):
            raise RobotModelError(f"{self.urdf_path}: no such URDF file")
        try:
            self.urdf_xml = read_text_file(self.urdf_path, max_bytes=MAX_URDF_BYTES)
        except InputFileError as exc:
            raise RobotModelError(str(exc)) from None
        if "<!ENTITY" in self.urdf_xml:  # entity expansion is XML's billion laughs; URDF needs none
            raise RobotModelError(f"{self.urdf_path}: XML entity declarations are not allowed")
        cache = _cache_file(self.urdf_xml)
        cached = _read_cached_extract(cache)
        urdf = self._parse() if cached is None else cached
        self.name = urdf["name"]
        self._build_chain(urdf)
        self._build_boxes(urdf)
        self._read_limits(urdf, limits_path)
        self._read_srdf(srdf_path)
        if cached is None and cache is not None:  # only extracts that built a model are kept
            _write_cached_extract(cache, urdf)

    def _parse(self) -> dict[str, Any]:
        """The extract of the URDF, parsed with yourdfpy (imported here: see the module docstring)."""
        try:  # well-formed first: yourdfpy logs a bad file on stderr before it raises
            ET.fromstring(self.urdf_xml.encode("utf-8"))
            import yourdfpy

            urdf = yourdfpy.URDF.load(str(self.urdf_path), build_scene_graph=False,
                                      load_meshes=False)
        except Exception as exc:  # lxml and yourdfpy raise several types for bad XML/URDF
            reason = str(exc).splitlines()[0][:200] if str(exc) else type(exc).__name__
            raise RobotModelError(f"{self.urdf_path}: cannot parse URDF: {reason}") from None
        return _extract(urdf)

    # ------------------------------------------------------------------ construction
    def _build_chain(self, urdf) -> None:
        joints = [_UrdfJoint(**j) for j in urdf["joints"]]
        children = {uj.child for uj in joints}
        roots = [link["name"] for link in urdf["links"] if link["name"] not in children]
        if len(roots) != 1:
            raise RobotModelError(f"{self.urdf_path}: expected one root link, found {roots}")
        self.root_link = roots[0]
        missing = [n for n in JOINT_NAMES if n not in {uj.name for uj in joints}]
        if missing:
            raise RobotModelError(f"{self.urdf_path}: missing joints {missing}")
        # Topological order: a joint comes after the joint that produces its parent link.
        by_parent: dict[str, list] = {}
        for uj in joints:
            by_parent.setdefault(uj.parent, []).append(uj)
        ordered: list[_UrdfJoint] = []
        frontier = [self.root_link]
        while frontier:
            link = frontier.pop(0)
            for uj in by_parent.get(link, []):
                ordered.append(uj)
                frontier.append(uj.child)
        chain = []
        for uj in ordered:
            if uj.type not in ("fixed", "revolute", "continuous", "prismatic"):
                raise RobotModelError(f"{self.urdf_path}: joint {uj.name}: type {uj.type} unsupported")
            axis = np.array(uj.axis if uj.axis is not None else (1.0, 0.0, 0.0), dtype=float)
            if uj.type != "fixed":
                axis = axis / np.linalg.norm(axis)
            origin = np.array(uj.origin if uj.origin is not None else np.eye(4), dtype=float)
            q_index = JOINT_NAMES.index(uj.name) if uj.name in JOINT_NAMES else -1
            if uj.type != "fixed" and q_index < 0:
                raise RobotModelError(f"{self.urdf_path}: unexpected moving joint {uj.name}")
            chain.append(_Joint(uj.name, uj.type, uj.parent, uj.child, _readonly(origin),
                                _readonly(axis), q_index))
        self._chain = tuple(chain)
        consts = []
        for j in chain:  # per joint: origin rotation/offset, identity flag, K = [axis]x and K²
            x, y, z = j.axis
            k1 = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
            consts.append((j.origin[:3, :3].copy(), j.origin[:3, 3].copy(),
                           bool(np.array_equal(j.origin[:3, :3], np.eye(3))), k1, k1 @ k1))
        self._chain_consts = tuple(consts)
        # Links whose pose never changes (no moving joint between them and the root).
        static = {self.root_link}
        for j in chain:
            if j.kind == "fixed" and j.parent in static:
                static.add(j.child)
        self.static_links = frozenset(static)
        self.links = (self.root_link,) + tuple(j.child for j in chain)
        self.tool_link = "tool_link" if "tool_link" in self.links else self.links[-1]
        self.joint_names = JOINT_NAMES

    def _build_boxes(self, urdf) -> None:
        boxes = []
        for name in COLLISION_LINKS:
            link = next((link for link in urdf["links"] if link["name"] == name), None)
            if link is None or link["box"] is None:
                raise RobotModelError(f"{self.urdf_path}: link {name} needs a box collision shape")
            origin = np.array(link["box_origin"], dtype=float)
            boxes.append(LinkBox(name, _readonly(link["box"]), _readonly(origin[:3, 3]),
                                 _readonly(origin)))
        self.link_boxes = tuple(boxes)
        self.box_links = tuple(b.link for b in boxes)

    def _read_limits(self, urdf, limits_path) -> None:
        lower, upper, vel = [], [], []
        limits = {j["name"]: j["limit"] for j in urdf["joints"]}
        for name in JOINT_NAMES:
            limit = limits[name]
            if limit is None or limit[0] is None or limit[1] is None:
                raise RobotModelError(f"{self.urdf_path}: joint {name} has no position limits")
            lower.append(limit[0])
            upper.append(limit[1])
            vel.append(np.nan if limit[2] is None else limit[2])
        acc = [np.inf] * len(JOINT_NAMES)
        if limits_path is not None:
            try:
                data = load_yaml_file(limits_path, max_bytes=64 * 1024)
            except InputFileError as exc:
                raise RobotModelError(str(exc)) from None
            for i, name in enumerate(JOINT_NAMES):
                try:
                    entry = data["joint_limits"][name]
                    if entry.get("has_acceleration_limits", True):
                        value = entry["max_acceleration"]
                        if isinstance(value, bool) or not isinstance(value, (int, float)):
                            raise ValueError(f"max_acceleration must be a number, got {brief(value)}")
                        if not value > 0.0 or not np.isfinite(value):
                            raise ValueError(f"max_acceleration must be a positive finite number, "
                                             f"got {brief(value)}")
                        acc[i] = float(value)
                except (KeyError, TypeError, AttributeError):
                    raise RobotModelError(f"{limits_path}: bad joint limits file: needs "
                                          f"joint_limits: {name}: max_acceleration") from None
                except ValueError as exc:
                    raise RobotModelError(f"{limits_path}: bad joint limits file: {name}: {exc}") from None
        self.lower = _readonly(lower)
        self.upper = _readonly(upper)
        self.velocity_limit = _readonly(vel)
        self.acceleration_limit = _readonly(acc)
        self.limits = _readonly(np.column_stack([self.lower, self.upper]))

    def _read_srdf(self, srdf_path) -> None:
        states: dict[str, np.ndarray] = {}
        disabled: set[frozenset] = set()
        if srdf_path is not None:
            try:
                root = ET.parse(str(srdf_path)).getroot()
            except (OSError, ET.ParseError) as exc:
                raise RobotModelError(f"{srdf_path}: cannot parse SRDF: {exc}") from None
            for state in root.iter("group_state"):
                state_name = state.get("name")
                if not state_name:
                    raise RobotModelError(f"{srdf_path}: a group_state has no name")
                values: dict[str, float] = {}
                for j in state.iter("joint"):
                    joint, text = j.get("name"), j.get("value")
                    try:
                        values[str(joint)] = float(str(text))
                    except ValueError:
                        raise RobotModelError(f"{srdf_path}: group_state {state_name}: joint {joint} has "
                                              f"value {brief(text)}, not a number") from None
                if set(values) != set(JOINT_NAMES):
                    raise RobotModelError(f"{srdf_path}: group_state {state_name} "
                                          f"must set {', '.join(JOINT_NAMES)}")
                states[state_name] = _readonly([values[n] for n in JOINT_NAMES])
            for pair in root.iter("disable_collisions"):
                disabled.add(frozenset((pair.get("link1"), pair.get("link2"))))
        self.named_states = states
        self.disabled_collision_pairs = frozenset(disabled)

    # ------------------------------------------------------------------ queries
    def self_collision_pairs(self) -> tuple[tuple[str, str], ...]:
        """Pairs of collision-box links that must be checked: all pairs minus the disabled ones."""
        pairs = []
        for i, a in enumerate(self.box_links):
            for b in self.box_links[i + 1:]:
                if frozenset((a, b)) not in self.disabled_collision_pairs:
                    pairs.append((a, b))
        return tuple(pairs)

    @staticmethod
    def _as_batch(q) -> np.ndarray:
        """q of shape (3,) or (N, 3) -> float array (N, 3)."""
        arr = np.asarray(q, dtype=float)
        if arr.ndim == 1:
            arr = arr[None, :]
        if arr.ndim != 2 or arr.shape[1] != len(JOINT_NAMES):
            raise ValueError(f"configurations must have shape (3,) or (N, 3), got {np.shape(q)}")
        return arr

    def _chain_rotations_positions(self, qs: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """(R, p) of every link for qs (N, 3); links fixed to the world get one (3, 3), (3,) pair.

        The same chain as :meth:`fk`, kept as (R, p) pairs because that is cheaper than 4x4
        products: R_child = R_parent R_origin M_R, p_child = p_parent + R_parent p_origin (+ the
        prismatic offset). Rodrigues' R_parent·Rot(a, q) is expanded as
        R_parent + sin q (R_parent K) + (1 - cos q)(R_parent K²) with K = [a]x precomputed.
        Fixed links are not broadcast to N: the collision checker never needs them per q, and
        numpy's per-call overhead matters when N is small.
        """
        sin, one_minus_cos = np.sin(qs)[:, :, None, None], (1.0 - np.cos(qs))[:, :, None, None]
        # Links fixed to the root keep constant (R, p): no per-configuration products for them.
        out = {self.root_link: (np.eye(3), np.zeros(3))}
        for j, (o_rot, o_pos, o_is_eye, k1, k2) in zip(self._chain, self._chain_consts):
            rot_p, pos_p = out[j.parent]
            pos = pos_p + rot_p @ o_pos
            rot = rot_p if o_is_eye else rot_p @ o_rot
            if j.kind in ("revolute", "continuous"):
                i = j.q_index
                rot = rot + sin[:, i] * (rot @ k1) + one_minus_cos[:, i] * (rot @ k2)
            elif j.kind == "prismatic":
                pos = pos + (rot @ j.axis) * qs[:, j.q_index, None]
            out[j.child] = (rot, pos)
        return out

    def fk_rotations_positions(self, q) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """World rotation (N, 3, 3) and position (N, 3) of every link, for q (3,) or (N, 3).

        See :meth:`_chain_rotations_positions` for the formulas. Links fixed to the world come as
        read-only broadcast views: copy them before modifying.
        """
        qs = self._as_batch(q)
        n = qs.shape[0]
        return {link: (np.broadcast_to(rot, (n, 3, 3)), np.broadcast_to(pos, (n, 3)))
                for link, (rot, pos) in self._chain_rotations_positions(qs).items()}

    def fk(self, q) -> dict[str, np.ndarray]:
        """World transforms of every link: dict link -> array (N, 4, 4), for q (3,) or (N, 3).

        A single configuration also gives N = 1 (index ``[0]`` for the 4x4 matrix).
        """
        qs = self._as_batch(q)
        frames = {}
        for link, (rot, pos) in self._chain_rotations_positions(qs).items():
            t = np.zeros((qs.shape[0], 4, 4))
            t[:, :3, :3] = rot
            t[:, :3, 3] = pos
            t[:, 3, 3] = 1.0
            frames[link] = t
        return frames

    def link_box_poses(self, q) -> np.ndarray:
        """World poses of the collision boxes: (N, len(link_boxes), 4, 4), box centre + orientation.

        Pose = T_world_link · T_collision_origin: the box centre sits at its URDF collision origin
        (0.2 m along link1/link2, 0.125 m along link3), not at the joint.
        """
        frames = self.fk(q)
        return np.stack([frames[b.link] @ b.origin_transform for b in self.link_boxes], axis=1)

    def tool_positions(self, q) -> np.ndarray:
        """Tool-frame (tool_link) positions in world, (N, 3)."""
        return self.fk(q)[self.tool_link][:, :3, 3]

    def within_limits(self, q):
        """True where every joint is inside [lower, upper] (NaN counts as outside).

        Returns a bool for q of shape (3,), a bool array (N,) for q of shape (N, 3).
        """
        arr = np.asarray(q, dtype=float)
        qs = self._as_batch(arr)
        ok = np.all((qs >= self.lower) & (qs <= self.upper), axis=1)
        return bool(ok[0]) if arr.ndim == 1 else ok

    def limit_violations(self, q) -> list[str]:
        """Human-readable reasons why a single configuration breaks the joint limits."""
        qs = self._as_batch(q)[0]
        out = []
        for name, value, lo, hi in zip(self.joint_names, qs, self.lower, self.upper):
            if not np.isfinite(value):
                out.append(f"{name} is not a finite number ({value})")
            elif value < lo or value > hi:
                out.append(f"{name} out of limits ({value:.4f} not in [{lo:.2f}, {hi:.2f}])")
        return out

    def __repr__(self) -> str:
        return f"RobotModel({self.name!r}, urdf={str(self.urdf_path)!r})"


@functools.lru_cache(maxsize=8)
def _load_cached(urdf_path: str) -> RobotModel:
    srdf = share_file(PACKAGE, "config", "robot_3r.srdf")
    limits = share_file(PACKAGE, "config", "joint_limits.yaml")
    return RobotModel(pathlib.Path(urdf_path), srdf, limits)


def load_robot(urdf_path=None) -> RobotModel:
    """The robot model (cached per URDF path). Default: the package's ``urdf/robot_3r.urdf``.

    Named states, disabled collision pairs and acceleration limits always come from the package's
    ``config/robot_3r.srdf`` and ``config/joint_limits.yaml``.
    """
    path = share_file(PACKAGE, "urdf", "robot_3r.urdf") if urdf_path is None else urdf_path
    return _load_cached(str(pathlib.Path(path).resolve()))
