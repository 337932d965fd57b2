"""Scene files: the lab's sparse and dense obstacles, the YAML format and its one-line errors."""
import math

import numpy as np
import pytest

from robot_3r_description.scene import (DEFAULT_COLOR, Box, Scene, SceneError, load_scene,
                                        scene_to_yaml)

ORANGE = (1.0, 0.64, 0.0, 1.0)


def test_sparse_scene_is_the_labs():
    scene = load_scene("sparse")
    assert scene.name == "sparse" and scene.ids == (1, 2)
    np.testing.assert_array_equal(scene.centers, [(0.0, 0.6, 0.5), (0.6, 0.0, 0.5)])
    for box in scene:
        np.testing.assert_array_equal(box.size, (0.1, 0.1, 1.0))
        np.testing.assert_array_equal(box.color, ORANGE)
        assert box.frame == "world" and box.label == f"obstacle {box.id}"


def test_dense_scene_is_the_labs_ring():
    scene = load_scene("dense")
    assert scene.ids == tuple(range(1, 11))
    for i, box in enumerate(scene):
        angle = math.radians(36.0 * i)
        floor = i % 2 == 0
        np.testing.assert_allclose(box.center, (0.45 * math.cos(angle), 0.45 * math.sin(angle),
                                                0.5 if floor else 1.155), atol=1e-12)
        np.testing.assert_array_equal(box.size, (0.1, 0.1, 1.0) if floor else (0.15, 0.15, 0.8))
        np.testing.assert_array_equal(box.color, ORANGE)
        assert box.frame == "world"
    # The table in the lab's facts (4 decimals).
    np.testing.assert_allclose(scene.box(4).center, (-0.1391, 0.4280, 1.155), atol=5e-5)
    np.testing.assert_allclose(scene.box(10).center, (0.3641, -0.2645, 1.155), atol=5e-5)
    np.testing.assert_allclose(scene.box(2).lower[2], 0.755)
    np.testing.assert_allclose(scene.box(2).upper[2], 1.555)


def test_round_trip_through_yaml(tmp_path):
    scene = Scene("mine", (Box(3, (0.1, 0.2, 0.3), (1.0, 2.0, 0.5), (0.1, 0.2, 0.3, 0.4), name="wall"),
                           Box(7, (-1.0, 0.0, 0.25), (0.5, 0.5, 0.5)),
                           # repr(1e-05) is '1e-05': text in YAML 1.1, a number for our loader
                           Box(9, (1e-05, -2e-07, 3e+20), (1e-05, 0.5, 0.5))), "a test scene")
    path = tmp_path / "mine.yaml"
    path.write_text(scene_to_yaml(scene))
    back = load_scene(str(path))
    assert back.name == "mine" and back.description == "a test scene" and back.ids == (3, 7, 9)
    assert back.box(3).name == "wall" and back.box(3).label == "wall"
    np.testing.assert_array_equal(back.box(7).color, DEFAULT_COLOR)
    for a, b in zip(scene, back):
        np.testing.assert_array_equal(a.center, b.center)
        np.testing.assert_array_equal(a.size, b.size)
    for name in ("sparse", "dense"):
        original = load_scene(name)
        (tmp_path / f"{name}.yaml").write_text(scene_to_yaml(original))
        again = load_scene(str(tmp_path / f"{name}.yaml"))
        np.testing.assert_array_equal(again.centers, original.centers)
        np.testing.assert_array_equal(again.half_sizes, original.half_sizes)


def test_minimal_entry_and_empty_scene(tmp_path):
    path = tmp_path / "min.yaml"
    path.write_text("boxes:\n  - {id: 0, center: [1, 2, 3], size: [1, 1, 1]}\n")
    scene = load_scene(path)
    assert scene.name == "min" and scene.ids == (0,)
    np.testing.assert_array_equal(scene.box(0).color, DEFAULT_COLOR)
    empty = tmp_path / "empty.yaml"
    empty.write_text("name: free\nboxes: []\n")
    assert len(load_scene(empty)) == 0
    assert load_scene(empty).centers.shape == (0, 3)


GOOD = "  - {id: 1, center: [0, 0.6, 0.5], size: [0.1, 0.1, 1.0]}\n"
BAD_CASES = [
    (GOOD + "  - {id: 2, size: [0.1, 0.1, 1.0]}\n", "entry 2: missing key 'center'"),
    ("  - {id: 1, center: [0, 0.6], size: [0.1, 0.1, 1.0]}\n",
     "entry 1: center must be a list of 3 numbers, got [0, 0.6]"),
    ("  - {id: 1, center: [0, 0.6, 0.5], size: [0.1, 0.0, 1.0]}\n",
     "entry 1: size must be 3 positive numbers, got [0.1, 0.0, 1.0]"),
    ("  - {id: 1, center: [0, 0.6, 0.5], size: [0.1, -0.1, 1.0]}\n", "entry 1: size must be 3 positive"),
    ("  - {id: 1, center: [0, .nan, 0.5], size: [0.1, 0.1, 1.0]}\n", "entry 1: center must be finite"),
    ("  - {id: 1, center: [0, .inf, 0.5], size: [0.1, 0.1, 1.0]}\n", "entry 1: center must be finite"),
    ("  - {id: 1, center: [0, 'a', 0.5], size: [0.1, 0.1, 1.0]}\n",
     "entry 1: center[1] must be a number, got the text 'a'"),
    ("  - {id: 1, center: [0, 0, 0], size: ['1e300', 1, 1]}\n",
     "entry 1: size[0] must be a number, got the text '1e300' (quoted, or not a number in YAML)"),
    ("  - {id: 1, center: [0, 0, 1e400], size: [1, 1, 1]}\n", "entry 1: center must be finite"),
    ("  - {id: 1, center: [0, 0, 0], size: [1, 1, 1], center: [1, 1, 1]}\n", "duplicate key 'center'"),
    (GOOD + GOOD, "entry 2: duplicate id 1 (also entry 1)"),
    ("  - {id: 1.5, center: [0, 0, 0], size: [1, 1, 1]}\n", "entry 1: id must be an integer"),
    ("  - {id: true, center: [0, 0, 0], size: [1, 1, 1]}\n", "entry 1: id must be an integer"),
    ("  - {id: 1, centre: [0, 0, 0], size: [1, 1, 1]}\n", "entry 1: unknown key 'centre'"),
    ("  - {id: 1, center: [0, 0, 0], size: [1, 1, 1], frame: base}\n", "entry 1: frame must be 'world'"),
    ("  - {id: 1, center: [0, 0, 0], size: [1, 1, 1], color: [1, 0, 0]}\n",
     "entry 1: color must be a list of 4 numbers"),
    ("  - {id: 1, center: [0, 0, 0], size: [1, 1, 1], color: [2, 0, 0, 1]}\n",
     "entry 1: color values must be in [0, 1]"),
    ("  - 42\n", "entry 1: must be a mapping"),
]


@pytest.mark.parametrize("body,expected", BAD_CASES)
def test_malformed_entries_give_one_line_naming_file_and_entry(tmp_path, body, expected):
    path = tmp_path / "bad.yaml"
    path.write_text("name: bad\nboxes:\n" + body)
    with pytest.raises(SceneError) as info:
        load_scene(str(path))
    message = str(info.value)
    assert message.startswith(f"{path}: ")
    assert expected in message
    assert "\n" not in message


@pytest.mark.parametrize("text,expected", [
    ("boxes:\n  - {id: 1, center: [0, 0, 0]\n", "YAML syntax error at line"),
    ("- 1\n- 2\n", "top level must be a mapping"),
    ("name: x\n", "missing top-level key 'boxes'"),
    ("boxes: 3\n", "'boxes' must be a list"),
    ("obstacles: []\nboxes: []\n", "unknown top-level key 'obstacles'"),
    ("", "empty file (a scene needs at least 'boxes: []')"),
    ("# only a comment\n", "empty file"),
    ("description: [1, 2]\nboxes: []\n", "'description' must be text, got [1, 2]"),
])
def test_malformed_files(tmp_path, text, expected):
    path = tmp_path / "broken.yaml"
    path.write_text(text)
    with pytest.raises(SceneError, match=None) as info:
        load_scene(path)
    assert str(info.value).startswith(f"{path}: ") and expected in str(info.value)
    assert "\n" not in str(info.value)


def test_unknown_scene_name():
    with pytest.raises(SceneError) as info:
        load_scene("no_such_scene")
    assert str(info.value) == "no_such_scene: no such scene file (built-in scenes: sparse, dense)"
    assert isinstance(info.value, ValueError)


def test_numbers_with_an_exponent_but_no_dot_are_numbers(tmp_path):
    """YAML 1.1 (PyYAML) reads 1e300 and even 1.0e300 as text; scene files read them as JSON does."""
    path = tmp_path / "exp.yaml"
    path.write_text("boxes:\n  - {id: 1, center: [1e-1, -2E-1, 1.0e0], size: [1e0, 5e-1, 2.5E+0]}\n")
    box = load_scene(path).boxes[0]
    assert box.center.tolist() == [0.1, -0.2, 1.0]
    assert box.size.tolist() == [1.0, 0.5, 2.5]


def test_box_limit(tmp_path):
    from robot_3r_description.scene import MAX_BOXES
    line = "  - {{id: {}, center: [0, 0, 0], size: [1, 1, 1]}}\n"
    at_limit = tmp_path / "at_limit.yaml"
    at_limit.write_text("boxes:\n" + "".join(line.format(i) for i in range(MAX_BOXES)))
    assert len(load_scene(at_limit)) == MAX_BOXES
    over = tmp_path / "over.yaml"
    over.write_text("boxes:\n" + "".join(line.format(i) for i in range(MAX_BOXES + 1)))
    with pytest.raises(SceneError) as info:
        load_scene(over)
    assert str(info.value) == (f"{over}: {MAX_BOXES + 1} boxes, more than the limit of {MAX_BOXES} "
                               "boxes in a scene")
