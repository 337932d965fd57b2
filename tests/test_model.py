"""robot_3r_description: URDF content, resources lookup, limits, named states and batched FK."""
import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from robot_3r_description import resources
from robot_3r_description.model import JOINT_NAMES, RobotModelError, load_robot


@pytest.fixture(scope="module")
def robot():
    return load_robot()


@pytest.fixture(scope="module")
def reference_urdf(robot):
    """yourdfpy's own scene graph, the independent FK reference."""
    import yourdfpy  # here: only this file's worker pays its import (trimesh, SciPy)

    return yourdfpy.URDF.load(str(robot.urdf_path), build_scene_graph=True, load_meshes=False)


def test_share_file_finds_package_data():
    path = resources.share_file("robot_3r_description", "urdf", "robot_3r.urdf")
    assert path.is_file() and path.name == "robot_3r.urdf"
    assert resources.share_file("robot_3r_description", "scenes", "dense.yaml").is_file()


def test_share_file_error_names_what_was_searched():
    with pytest.raises(FileNotFoundError) as info:
        resources.share_file("robot_3r_description", "urdf", "nope.urdf")
    message = str(info.value)
    assert "robot_3r_description/urdf/nope.urdf" in message
    assert str(pathlib.Path(sys.prefix) / "share" / "robot_3r_description") in message


def test_share_file_uses_ament_prefix_path(tmp_path, monkeypatch):
    target = tmp_path / "share" / "some_other_pkg" / "config" / "x.yaml"
    target.parent.mkdir(parents=True)
    target.write_text("a: 1\n")
    monkeypatch.setenv("AMENT_PREFIX_PATH", f"/nonexistent_prefix:{tmp_path}")
    assert resources.share_file("some_other_pkg", "config", "x.yaml") == target


def test_urdf_structure(reference_urdf):
    robot = reference_urdf.robot
    assert robot.name == "robot_3r"
    assert [link.name for link in robot.links] == ["world", "base_link", "link0", "link1", "link2",
                                             "link3", "tool_link"]
    joints = {j.name: j for j in robot.joints}
    assert [j.name for j in robot.joints] == ["base_joint", "dummy_joint", "joint1", "joint2",
                                              "joint3", "tool_joint"]
    for name, axis in (("joint1", (0, 0, 1)), ("joint2", (0, 1, 0)), ("joint3", (0, 1, 0))):
        j = joints[name]
        assert j.type == "revolute"
        np.testing.assert_array_equal(j.axis, axis)
        assert (j.limit.lower, j.limit.upper, j.limit.effort, j.limit.velocity) == (-3.14, 3.14, 10, 1.25)
    assert joints["joint1"].dynamics is None
    assert float(joints["joint2"].dynamics.damping) == 0.7
    assert float(joints["joint3"].dynamics.damping) == 0.7
    for name in ("base_joint", "dummy_joint", "tool_joint"):
        assert joints[name].type == "fixed"
    np.testing.assert_allclose(joints["dummy_joint"].origin[:3, 3], (0, 0, 0.755))
    np.testing.assert_allclose(joints["joint2"].origin[:3, 3], (0, 0.05, 0.4))
    np.testing.assert_allclose(joints["tool_joint"].origin[:3, 3], (0, 0, 0.3))
    masses = {link.name: link.inertial.mass for link in robot.links if link.inertial is not None}
    assert masses == {"base_link": 15, "link0": 7, "link1": 2, "link2": 2, "link3": 2, "tool_link": 0.0001}


def test_link_boxes_and_materials(robot, reference_urdf):
    expected = {
        "base_link": ((1, 1, 0.755), (0, 0, 0.3775), (0.2, 0.2, 0.2, 1)),
        "link0": ((0.35, 0.35, 0.2), (0, 0, 0.1), (0, 0, 0, 1)),
        "link1": ((0.05, 0.05, 0.5), (0, 0, 0.2), (0.8, 0, 0, 1)),
        "link2": ((0.05, 0.05, 0.5), (0, 0, 0.2), (0, 0.8, 0, 1)),
        "link3": ((0.05, 0.05, 0.35), (0, 0, 0.125), (0, 0, 0.8, 1)),
    }
    assert [b.link for b in robot.link_boxes] == list(expected)
    materials = {m.name: m.color.rgba for m in reference_urdf.robot.materials}
    for box in robot.link_boxes:
        size, origin, rgba = expected[box.link]
        np.testing.assert_allclose(box.size, size)
        np.testing.assert_allclose(box.origin, origin)
        link = reference_urdf.link_map[box.link]
        np.testing.assert_allclose(link.visuals[0].geometry.box.size, size)
        np.testing.assert_allclose(link.visuals[0].origin[:3, 3], origin)
        np.testing.assert_allclose(materials[link.visuals[0].material.name], rgba)


def test_limits_named_states_and_disabled_pairs(robot):
    assert robot.joint_names == JOINT_NAMES
    np.testing.assert_array_equal(robot.lower, [-3.14] * 3)
    np.testing.assert_array_equal(robot.upper, [3.14] * 3)
    np.testing.assert_array_equal(robot.velocity_limit, [1.25] * 3)
    np.testing.assert_array_equal(robot.acceleration_limit, [0.8] * 3)
    np.testing.assert_array_equal(robot.limits, [[-3.14, 3.14]] * 3)
    np.testing.assert_array_equal(robot.named_states["arm_up"], [0, 0, 0])
    np.testing.assert_array_equal(robot.named_states["arm_ready"], [1.5093, 0.6072, 1.4052])
    pairs = {tuple(sorted(p)) for p in robot.disabled_collision_pairs}
    assert pairs == {("base_link", "link0"), ("base_link", "link1"), ("link0", "link1"),
                     ("link1", "link2"), ("link1", "link3"), ("link2", "link3")}
    assert robot.self_collision_pairs() == (("base_link", "link2"), ("base_link", "link3"),
                                            ("link0", "link2"), ("link0", "link3"))
    with pytest.raises(ValueError):
        robot.lower[0] = 0.0  # the cached model is shared: read-only


def test_tool_and_frames_at_zero(robot):
    np.testing.assert_allclose(robot.tool_positions([0, 0, 0]), [[0, 0.10, 2.055]], atol=1e-12)
    frames = robot.fk(np.zeros(3))
    expected = {"base_link": (0, 0, 0), "link0": (0, 0, 0.755), "link1": (0, 0, 0.955),
                "link2": (0, 0.05, 1.355), "link3": (0, 0.10, 1.755), "tool_link": (0, 0.10, 2.055)}
    for link, xyz in expected.items():
        assert frames[link].shape == (1, 4, 4)
        np.testing.assert_allclose(frames[link][0, :3, 3], xyz, atol=1e-12)
    # The lab's link_poses table (geometry centres at q = 0, collision origins applied).
    centres = robot.link_box_poses([0, 0, 0])[0, :, :3, 3]
    np.testing.assert_allclose(centres, [(0, 0, 0.3775), (0, 0, 0.855), (0, 0, 1.155),
                                         (0, 0.05, 1.555), (0, 0.10, 1.880)], atol=1e-12)


def test_fk_matches_yourdfpy_on_random_configurations(robot, reference_urdf):
    rng = np.random.default_rng(7)
    qs = rng.uniform(-3.14, 3.14, size=(60, 3))
    frames = robot.fk(qs)
    boxes = robot.link_box_poses(qs)
    for i, q in enumerate(qs):
        reference_urdf.update_cfg(dict(zip(JOINT_NAMES, q)))
        for link in robot.links[1:]:
            ref = reference_urdf.get_transform(frame_to=link, frame_from="world")
            np.testing.assert_allclose(frames[link][i], ref, atol=1e-9, rtol=0)
        for k, box in enumerate(robot.link_boxes):
            ref = reference_urdf.get_transform(frame_to=box.link, frame_from="world") @ \
                reference_urdf.link_map[box.link].collisions[0].origin
            np.testing.assert_allclose(boxes[i, k], ref, atol=1e-9, rtol=0)


def test_rotation_position_form_matches_fk(robot):
    qs = np.random.default_rng(3).uniform(-3.14, 3.14, size=(20, 3))
    frames = robot.fk(qs)
    for link, (rot, pos) in robot.fk_rotations_positions(qs).items():
        assert rot.shape == (20, 3, 3) and pos.shape == (20, 3)
        np.testing.assert_allclose(rot, frames[link][:, :3, :3], atol=1e-12)
        np.testing.assert_allclose(pos, frames[link][:, :3, 3], atol=1e-12)
        np.testing.assert_allclose(rot @ np.swapaxes(rot, 1, 2), np.broadcast_to(np.eye(3), rot.shape),
                                   atol=1e-12)  # proper rotations


def test_fk_known_pose(robot):
    # joint2 = pi/2 lays the arm along +x (rotation about +y takes z to x).
    tool = robot.tool_positions([0, np.pi / 2, 0])[0]
    np.testing.assert_allclose(tool, (0.7, 0.10, 0.955 + 0.4), atol=1e-12)
    tool = robot.tool_positions([np.pi / 2, np.pi / 2, 0])[0]  # joint1 turns that to +y
    np.testing.assert_allclose(tool, (-0.10, 0.7, 1.355), atol=1e-12)


def test_batch_shapes_and_limits(robot):
    qs = np.zeros((5, 3))
    assert robot.link_box_poses(qs).shape == (5, 5, 4, 4)
    assert robot.tool_positions(qs).shape == (5, 3)
    assert robot.within_limits([0, 0, 0]) is True
    assert robot.within_limits([3.15, 0, 0]) is False
    assert robot.within_limits([0, np.nan, 0]) is False
    np.testing.assert_array_equal(robot.within_limits([[0, 0, 0], [0, 0, -3.2], [3.14, -3.14, 0]]),
                                  [True, False, True])
    assert robot.limit_violations([0, 3.5, 0]) == ["joint2 out of limits (3.5000 not in [-3.14, 3.14])"]
    with pytest.raises(ValueError, match="shape"):
        robot.fk([0, 0])


def test_load_robot_is_cached_and_reports_bad_files(tmp_path):
    assert load_robot() is load_robot()
    with pytest.raises(RobotModelError, match="no such URDF file"):
        load_robot(tmp_path / "missing.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(RobotModelError, match="bad.urdf"):
        load_robot(bad)


def _limits_text(robot):
    return pathlib.Path(robot.urdf_path).parent.parent.joinpath("config", "joint_limits.yaml").read_text()


@pytest.mark.parametrize("edit,fragment", [
    (lambda t: t.replace("max_acceleration: 0.8", "max_acceleration: fast", 1),
     "bad joint limits file: joint1: max_acceleration must be a number, got 'fast'"),
    (lambda t: t.replace("max_acceleration: 0.8", "max_acceleration: -1", 1),
     "joint1: max_acceleration must be a positive finite number, got -1"),
    (lambda t: t.replace("  joint2:", "  joint9:", 1), "needs joint_limits: joint2: max_acceleration"),
    (lambda t: t.replace("joint1:\n", "joint1: &j\n", 1) + "extra: *j\n",
     "YAML anchors and aliases (&name, *name) are not allowed at line"),
    (lambda t: "", "needs joint_limits: joint1: max_acceleration"),
])
def test_bad_joint_limits_file_is_one_line(robot, tmp_path, edit, fragment):
    from robot_3r_description.model import RobotModel
    limits = tmp_path / "joint_limits.yaml"
    limits.write_text(edit(_limits_text(robot)))
    with pytest.raises(RobotModelError) as info:
        RobotModel(robot.urdf_path, None, limits)
    message = str(info.value)
    assert message.startswith(f"{limits}: ") and fragment in message and "\n" not in message


def test_urdf_files_that_are_not_urdf(robot, tmp_path):
    entity = tmp_path / "laughs.urdf"
    entity.write_text('<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY a "ha">'
                      '<!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">]>\n<robot name="&b;"/>\n')
    binary = tmp_path / "binary.urdf"
    binary.write_bytes(b"<robot>\x00\x01\x02</robot>")
    broken = tmp_path / "broken.urdf"
    broken.write_text(robot.urdf_xml[:len(robot.urdf_xml) // 2])
    cases = [(entity, "XML entity declarations are not allowed"),
             (binary, "NUL byte at offset 7: a binary file, not text"),
             (tmp_path, "is a directory, not a file"),
             (broken, "cannot parse URDF: ")]
    for path, fragment in cases:
        with pytest.raises(RobotModelError) as info:
            load_robot(path)
        message = str(info.value)
        assert message.startswith(f"{path}: ") and fragment in message and "\n" not in message, message


def _model_facts(model) -> dict:
    """Everything a node reads from the model, as plain values (FK at fixed configurations too)."""
    qs = np.random.default_rng(7).uniform(-3.0, 3.0, (20, 3))
    return {"name": model.name, "links": model.links, "tool": model.tool_link,
            "limits": model.limits.tolist(), "velocity": model.velocity_limit.tolist(),
            "acceleration": model.acceleration_limit.tolist(),
            "boxes": [(b.link, b.size.tolist(), b.origin_transform.tolist()) for b in model.link_boxes],
            "named": {k: v.tolist() for k, v in model.named_states.items()},
            "pairs": model.self_collision_pairs(),
            "fk": {link: t.tolist() for link, t in model.fk(qs).items()}}


def test_the_urdf_extract_cache_gives_the_parsed_model_without_yourdfpy(robot, tmp_path, monkeypatch):
    """First load: parsed with yourdfpy and cached; a new process then builds the same model from
    the cache without importing yourdfpy (its trimesh/SciPy imports are most of a node's start)."""
    from robot_3r_description.model import RobotModel
    cache = tmp_path / "cache"
    monkeypatch.setenv("ROBOT_3R_CACHE_DIR", str(cache))
    srdf, limits = (resources.share_file("robot_3r_description", "config", name)
                    for name in ("robot_3r.srdf", "joint_limits.yaml"))
    parsed = RobotModel(robot.urdf_path, srdf, limits)
    entries = list(cache.glob("urdf-*.json"))
    assert len(entries) == 1
    script = ("import json, sys\n"
              "from robot_3r_description.model import load_robot\n"
              "model = load_robot()\n"
              "print(json.dumps(['yourdfpy' in sys.modules, 'trimesh' in sys.modules]))\n")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         env={**os.environ, "ROBOT_3R_CACHE_DIR": str(cache)}, timeout=120)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == [False, False]
    cached = RobotModel(robot.urdf_path, srdf, limits)  # in this process: from the entry too
    assert _model_facts(cached) == _model_facts(parsed) == _model_facts(robot)
    entries[0].write_text("{\"version\": 1, \"name\"")  # damaged: parsed again and rewritten
    assert _model_facts(RobotModel(robot.urdf_path, srdf, limits)) == _model_facts(parsed)
    assert json.loads(entries[0].read_text())["name"] == "robot_3r"


def test_the_cache_follows_the_urdf_text_and_keeps_no_failures(robot, tmp_path, monkeypatch):
    """An edited URDF is a new entry with the edited values (never a stale model); a URDF that
    fails to build leaves no entry; an empty ROBOT_3R_CACHE_DIR turns the cache off."""
    from robot_3r_description.model import RobotModel
    cache = tmp_path / "cache"
    monkeypatch.setenv("ROBOT_3R_CACHE_DIR", str(cache))
    RobotModel(robot.urdf_path, None, None)
    assert "upper=\"3.14\"" in robot.urdf_xml
    edited = tmp_path / "edited.urdf"
    edited.write_text(robot.urdf_xml.replace("upper=\"3.14\"", "upper=\"2.5\"", 1))
    assert RobotModel(edited, None, None).upper[0] == 2.5
    assert len(list(cache.glob("urdf-*.json"))) == 2
    assert RobotModel(edited, None, None).upper[0] == 2.5  # from its own entry
    no_joint = tmp_path / "no_joint3.urdf"
    no_joint.write_text(robot.urdf_xml.replace("name=\"joint3\"", "name=\"joint9\"", 1))
    with pytest.raises(RobotModelError, match="missing joints"):
        RobotModel(no_joint, None, None)
    assert len(list(cache.glob("urdf-*.json"))) == 2
    off = tmp_path / "off"
    monkeypatch.setenv("ROBOT_3R_CACHE_DIR", "")
    monkeypatch.setenv("XDG_CACHE_HOME", str(off))
    assert RobotModel(edited, None, None).upper[0] == 2.5
    assert not off.exists()
