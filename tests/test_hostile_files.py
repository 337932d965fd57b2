"""Hostile input files (issue 13): every file the project reads fails fast with one line.

The corpus is generated here, in a temporary folder: deep nesting, "billion laughs" aliases in each
scene field, a huge comment file, 100 001 boxes, binary data, NUL bytes, invalid UTF-8, an empty
file, a directory, a FIFO, /dev/zero, a missing file, 1e300 without a dot and full-width digits.
Each case goes through the loader functions (load_scene, load_problem, scene_from_file) and a
selection through the real executables: exit 2, exactly one line on stderr naming the file and the
problem, no traceback, within a generous time bound.
"""
from __future__ import annotations

import dataclasses
import os
import pathlib
import random
import sys
import time

import pytest

from robot_3r_description.safe_yaml import MAX_DEPTH, InputFileError, load_yaml_text
from robot_3r_description.scene import MAX_BOXES, SceneError, load_scene
from rosutil import run

ROOT = pathlib.Path(__file__).resolve().parent.parent
CONCEPTS = ROOT / "concepts"
if str(CONCEPTS) not in sys.path:
    sys.path.insert(0, str(CONCEPTS))

#: In-process loading of any corpus file (the real figure is milliseconds; the machine is busy).
LOAD_BOUND_S = 3.0
#: One executable run, process start included (rclpy's import alone takes 1-2 s on a busy box).
RUN_BOUND_S = 30.0

BOX = "{{id: {}, center: [0.0, 0.6, 0.5], size: [0.1, 0.1, 1.0]}}"


def _laughs(field: str) -> str:
    """A billion-laughs scene: 9 levels of 9 aliases (9^9 = 387 million 'lol's) put into ``field``."""
    lines = ['l0: &l0 "lol"']
    for level in range(1, 10):
        lines.append(f"l{level}: &l{level} [" + ", ".join([f"*l{level - 1}"] * 9) + "]")
    body = "\n".join(lines) + "\n"
    if field in ("name", "description"):
        return body + f"{field}: *l9\nboxes: []\n"
    entry = {"id": "1", "center": "[0, 0, 0]", "size": "[1, 1, 1]", "name": "post"}
    entry[{"box_name": "name"}.get(field, field)] = "*l9"
    return body + "boxes:\n  - {" + ", ".join(f"{k}: {v}" for k, v in entry.items()) + "}\n"


@dataclasses.dataclass
class Case:
    name: str
    path: str
    fragment: str  # must appear in the one-line message


def build_scene_corpus(folder: pathlib.Path) -> list[Case]:
    """Write the hostile scene files into ``folder``; return the cases (path, expected message)."""
    cases = []

    def text(name: str, content: str, fragment: str) -> None:
        path = folder / name
        path.write_text(content, encoding="utf-8")
        cases.append(Case(name, str(path), fragment))

    def raw(name: str, content: bytes, fragment: str) -> None:
        path = folder / name
        path.write_bytes(content)
        cases.append(Case(name, str(path), fragment))

    text("deep_flow.yaml", "boxes: " + "[" * 50_000 + "]" * 50_000 + "\n",
         f"nested deeper than {MAX_DEPTH} levels")
    text("deep_block.yaml", "".join("  " * i + "a:\n" for i in range(200)) + "  " * 200 + "x\n",
         f"nested deeper than {MAX_DEPTH} levels")
    for field in ("size", "center", "id", "box_name", "name", "description"):
        text(f"laughs_{field}.yaml", _laughs(field), "YAML anchors and aliases (&name, *name) are not allowed")
    text("comments_50MiB_scale.yaml", "boxes: []\n" + ("#" * 99 + "\n") * 11_000,
         "file too large (1100010 bytes; the limit is 1 MiB)")
    text("boxes_100001.yaml", "boxes:\n" + "".join(f"  - {BOX.format(i)}\n" for i in range(100_001)),
         "file too large (")
    text("boxes_over_cap.yaml", "boxes:\n" + "".join(f"  - {BOX.format(i)}\n" for i in range(MAX_BOXES + 1)),
         f"{MAX_BOXES + 1} boxes, more than the limit of {MAX_BOXES} boxes in a scene")
    text("many_values.yaml", "boxes: [" + "0, " * 60_000 + "0]\n", "values (the limit for one file)")
    rng = random.Random(13)
    noise = bytes(rng.randrange(256) for _ in range(4096))
    raw("binary.yaml", b"\x7fELF" + noise, "NUL byte at offset")
    raw("nul.yaml", b"boxes: []\n\x00\n", "NUL byte at offset 10: a binary file, not text")
    raw("latin1.yaml", "name: café\nboxes: []\n".encode("latin-1"),
        "not UTF-8 text (byte 0xe9 at offset 9)")
    text("empty.yaml", "", "empty file (a scene needs at least 'boxes: []')")
    text("exp_quoted.yaml", "boxes:\n  - {id: 1, center: [0, 0, 0], size: ['1e300', 1, 1]}\n",
         "entry 1: size[0] must be a number, got the text '1e300'")
    text("exp_overflow.yaml", "boxes:\n  - {id: 1, center: [0, 0, 1e400], size: [1, 1, 1]}\n",
         "entry 1: center must be finite")
    text("fullwidth.yaml", "boxes:\n  - {id: 1, center: [0, 0, 0], size: [１２, 1, 1]}\n",
         "entry 1: size[0] must be a number, got the text '１２'")
    text("python_tag.yaml", "boxes: !!python/object/apply:os.system ['touch pwned']\n",
         "YAML tag '!!python/object/apply:os.system' is not supported")
    text("duplicate_key.yaml", "boxes:\n  - {id: 1, center: [0, 0, 0], size: [1, 1, 1], size: [2, 2, 2]}\n",
         "duplicate key 'size'")
    directory = folder / "a_directory.yaml"
    directory.mkdir()
    cases.append(Case("directory", str(directory), "is a directory, not a file"))
    fifo = folder / "fifo.yaml"
    os.mkfifo(fifo)
    cases.append(Case("fifo", str(fifo), "is a FIFO, not a regular file"))
    cases.append(Case("dev_zero", "/dev/zero", "is a device, not a regular file"))
    cases.append(Case("missing", str(folder / "missing.yaml"), "no such scene file"))
    return cases


@pytest.fixture(scope="module")
def scene_corpus(tmp_path_factory):
    folder = tmp_path_factory.mktemp("hostile_scenes")
    return {case.name: case for case in build_scene_corpus(folder)}


SCENE_CASES = ["deep_flow.yaml", "deep_block.yaml"] + [
    f"laughs_{f}.yaml" for f in ("size", "center", "id", "box_name", "name", "description")] + [
    "comments_50MiB_scale.yaml", "boxes_100001.yaml", "boxes_over_cap.yaml", "many_values.yaml",
    "binary.yaml", "nul.yaml", "latin1.yaml", "empty.yaml", "exp_quoted.yaml", "exp_overflow.yaml",
    "fullwidth.yaml", "python_tag.yaml", "duplicate_key.yaml", "directory", "fifo", "dev_zero", "missing"]


def assert_one_line(message: str, case: Case) -> None:
    assert "\n" not in message and len(message) < 400, message
    assert message.startswith(f"{case.path}: "), message
    assert case.fragment in message, message


@pytest.mark.parametrize("name", SCENE_CASES)
def test_scene_loader_refuses_with_one_line(scene_corpus, name):
    case = scene_corpus[name]
    start = time.monotonic()
    with pytest.raises(SceneError) as info:
        load_scene(case.path)
    elapsed = time.monotonic() - start
    assert_one_line(str(info.value), case)
    assert elapsed < LOAD_BOUND_S, f"{name}: {elapsed:.2f} s"


def test_corpus_names_are_all_tested(tmp_path):
    assert sorted(c.name for c in build_scene_corpus(tmp_path)) == sorted(SCENE_CASES)


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads files whatever their mode")
def test_unreadable_file(tmp_path):
    path = tmp_path / "secret.yaml"
    path.write_text("boxes: []\n")
    path.chmod(0)
    with pytest.raises(SceneError) as info:
        load_scene(path)
    assert str(info.value) == f"{path}: cannot read: Permission denied"


def test_a_scene_at_the_limits_still_loads_fast(tmp_path):
    """The limits must not refuse what they promise: MAX_BOXES full boxes, 1 MiB with comments."""
    entry = ("  - id: {0}\n    name: box_{0}\n    center: [0.1, 0.2, 0.3]\n    size: [0.1, 0.1, 1.0]\n"
             "    color: [1.0, 0.64, 0.0, 1.0]\n    frame: world\n")
    body = "boxes:\n" + "".join(entry.format(i) for i in range(MAX_BOXES))
    path = tmp_path / "full.yaml"
    path.write_text(body + "# padding\n" * ((1024 * 1024 - len(body)) // 10))
    assert path.stat().st_size <= 1024 * 1024
    start = time.monotonic()
    scene = load_scene(path)
    assert time.monotonic() - start < 2 * LOAD_BOUND_S
    assert len(scene) == MAX_BOXES and scene.box(MAX_BOXES - 1).name == f"box_{MAX_BOXES - 1}"


def test_numbers_without_a_dot_are_read_as_numbers_everywhere():
    """1e300 is text in YAML 1.1 (PyYAML); our loader reads JSON-style numbers as numbers."""
    value = load_yaml_text("a: [1e300, -2E-3, 1.0e5, '1e300', 1.5, 12, 0x10, .inf]\n")
    assert value == {"a": [1e300, -0.002, 1e5, "1e300", 1.5, 12, 16, float("inf")]}


def test_loader_never_recurses(tmp_path):
    """Deep nesting is refused from the event stream: even under a tiny recursion limit."""
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(200)
    try:
        with pytest.raises(InputFileError, match="nested deeper"):
            load_yaml_text("[" * 5000 + "]" * 5000, "x.yaml")
        with pytest.raises(InputFileError, match="nested deeper"):
            load_yaml_text("".join("  " * i + "- \n" for i in range(100)), "x.yaml")
    finally:
        sys.setrecursionlimit(limit)


# ------------------------------------------------------------------ problem and map files
def _problem(body: str) -> str:
    return "name: hostile\nscene: sparse\nstart: [0.0, 0.0, 0.0]\n" + body


def build_problem_corpus(folder: pathlib.Path, scenes: dict) -> list[Case]:
    cases = []

    def text(name, content, fragment):
        (folder / name).write_text(content, encoding="utf-8")
        cases.append(Case(name, str(folder / name), fragment))

    text("p_deep.yaml", _problem("goal: " + "[" * 50_000 + "]" * 50_000 + "\n"),
         f"cannot read the problem: nested deeper than {MAX_DEPTH} levels")
    text("p_laughs.yaml", _laughs("name").replace("boxes: []\n", "") + "scene: sparse\nstart: [0, 0, 0]\ngoal: *l9\n",
         "cannot read the problem: YAML anchors and aliases")
    text("p_fullwidth.yaml", _problem("goal: ['１', 0.0, 0.0]\n"), "non-ASCII digit '１' (U+FF11)")
    text("p_too_large.yaml", _problem("goal: [1.0, 0.0, 0.0]\n") + "#\n" * 140_000,
         "cannot read the problem: file too large (")
    text("p_scene_laughs.yaml", _problem("goal: [1.0, 0.0, 0.0]\n").replace(
        "scene: sparse", f"scene: {scenes['laughs_size.yaml'].path}"),
        "scene: " + scenes["laughs_size.yaml"].path + ": YAML anchors and aliases")
    (folder / "p_binary.yaml").write_bytes(b"name: x\x00\xff")
    cases.append(Case("p_binary.yaml", str(folder / "p_binary.yaml"), "NUL byte at offset 7"))
    cases.append(Case("p_fifo", scenes["fifo"].path, "cannot read the problem: is a FIFO, not a regular file"))
    cases.append(Case("p_dev_zero", "/dev/zero", "cannot read the problem: is a device"))
    cases.append(Case("p_directory", scenes["directory"].path, "cannot read the problem: is a directory"))
    return cases


@pytest.fixture(scope="module")
def problem_corpus(tmp_path_factory, scene_corpus):
    folder = tmp_path_factory.mktemp("hostile_problems")
    return {case.name: case for case in build_problem_corpus(folder, scene_corpus)}


PROBLEM_CASES = ["p_deep.yaml", "p_laughs.yaml", "p_fullwidth.yaml", "p_too_large.yaml", "p_scene_laughs.yaml",
                 "p_binary.yaml", "p_fifo", "p_dev_zero", "p_directory"]


@pytest.mark.parametrize("name", PROBLEM_CASES)
def test_problem_loader_refuses_with_one_line(problem_corpus, name):
    from robot_3r_description.model import load_robot
    from robot_3r_planners.bench import runner
    from robot_3r_description.collision import ArmCollisionChecker  # noqa: F401  (imports out of the timing)

    load_robot()
    case = problem_corpus[name]
    start = time.monotonic()
    with pytest.raises(runner.ProblemError) as info:
        runner.build_setup(runner.load_problem(case.path))
    assert time.monotonic() - start < LOAD_BOUND_S
    assert_one_line(str(info.value), case)


def test_problem_reads_exponent_numbers(tmp_path):
    from robot_3r_planners.bench import runner

    path = tmp_path / "exp.yaml"
    path.write_text(_problem("goal: [1.0, 0.0, 0.0]\nresolution: 5e-2\nclearance: 1E-1\n"))
    spec = runner.load_problem(path)
    assert (spec.resolution, spec.clearance) == (0.05, 0.1)


@pytest.mark.parametrize("content, fragment", [
    (b"1 2 0 1 1\n\x00\x01\x02", "NUL byte at offset 10"),
    ("5 5 0 1 1\n１２ 1 0 1 1\n".encode(), "line 2: not a number in '１２ 1 0 1 1'"),
    (b"1 2 0 1 1\n" * 30_000, "file too large ("),
    (b"1 2 0 1 1\n" * 2_001, "line 2001: more than 2000 obstacles"),
    ("1 2 0 1 1 # caf\u00e9\n".encode("latin-1"), "not UTF-8 text"),
])
def test_map_files_are_refused_with_one_line(tmp_path, content, fragment):
    import cs460

    path = tmp_path / "map.txt"
    path.write_bytes(content)
    start = time.monotonic()
    with pytest.raises(cs460.MapFormatError) as info:
        cs460.scene_from_file(path)
    assert time.monotonic() - start < LOAD_BOUND_S
    assert "\n" not in str(info.value) and fragment in str(info.value), str(info.value)


def test_map_special_files_are_refused(scene_corpus):
    import cs460

    for name, fragment in (("fifo", "is a FIFO"), ("dev_zero", "is a device"), ("directory", "is a directory")):
        with pytest.raises(cs460.MapFormatError, match=fragment):
            cs460.scene_from_file(cs460.resolve_map(scene_corpus[name].path))


# ------------------------------------------------------------------ the real executables
def _run_one_line(argv, case: Case, prog: str, cwd=None):
    start = time.monotonic()
    result = run(argv, timeout=RUN_BOUND_S + 30, cwd=cwd)
    elapsed = time.monotonic() - start
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2, (result.returncode, result.stderr[-2000:])
    assert "Traceback" not in result.stderr and "RecursionError" not in result.stderr
    assert len(lines) == 1, result.stderr[-2000:]
    assert lines[0].startswith(f"{prog}: error: ") and case.path in lines[0], lines[0]
    assert case.fragment in lines[0], lines[0]
    assert elapsed < RUN_BOUND_S, f"{prog} took {elapsed:.1f} s"
    return lines[0], elapsed


@pytest.mark.slow
@pytest.mark.parametrize("name", ["deep_flow.yaml", "laughs_size.yaml", "boxes_100001.yaml", "fifo"])
def test_obstacle_publisher_exits_2_with_one_line(scene_corpus, name):
    case = scene_corpus[name]
    _run_one_line(["simple_obstacle_publisher", "--ros-args", "-p", f"scene_file:={case.path}"], case,
                  "simple_obstacle_publisher")


@pytest.mark.slow
@pytest.mark.parametrize("name", ["laughs_description.yaml"])
def test_bringup_exits_2_naming_the_file(scene_corpus, name):
    """robot_3r_bringup starts the simulator before the obstacle publisher reads the scene, so the
    simulator's "ready" log line may come first; the error itself is one line and the last."""
    case = scene_corpus[name]
    start = time.monotonic()
    result = run(["robot_3r_bringup", "--scene_file", case.path], timeout=RUN_BOUND_S + 30)
    elapsed = time.monotonic() - start
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr[-2000:]
    errors = [line for line in lines if "error" in line]
    assert errors == [lines[-1]] and lines[-1].startswith("robot_3r_bringup: error: "), lines
    assert case.path in lines[-1] and case.fragment in lines[-1], lines[-1]
    assert all(line.startswith("[INFO]") for line in lines[:-1]), lines
    assert elapsed < RUN_BOUND_S


@pytest.mark.slow
@pytest.mark.parametrize("name", ["p_deep.yaml", "p_laughs.yaml", "p_scene_laughs.yaml", "p_dev_zero"])
def test_bench_exits_2_with_one_line(problem_corpus, tmp_path, name):
    case = problem_corpus[name]
    _run_one_line(["robot_3r_bench", "--problem", case.path, "--planners", "ours.RRT", "--out", str(tmp_path)],
                  case, "robot_3r_bench")


@pytest.mark.slow
def test_concept_scripts_exit_2_with_one_line(scene_corpus, tmp_path):
    bad_map = tmp_path / "binary_map.txt"
    bad_map.write_bytes(b"1 2 0 1 1\n\x00\x01")
    _run_one_line([sys.executable, str(CONCEPTS / "prm.py"), "-robot", "arm", "-start", "0", "0", "-goal", "1", "1",
                   "-map", str(bad_map)], Case("map", str(bad_map), "NUL byte at offset 10"), "prm.py", cwd=tmp_path)
    fifo = scene_corpus["fifo"]
    _run_one_line([sys.executable, str(CONCEPTS / "nearest_neighbors.py"), "--configs", fifo.path],
                  Case("fifo", fifo.path, "is a FIFO, not a regular file"), "nearest_neighbors.py", cwd=tmp_path)
    start = time.monotonic()
    result = run([sys.executable, str(CONCEPTS / "coll_det.py"), "--config", "１", "0"], timeout=RUN_BOUND_S + 30,
                 cwd=tmp_path)
    assert result.returncode == 2 and time.monotonic() - start < RUN_BOUND_S
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "non-ASCII digit '１' (U+FF11)" in lines[0], result.stderr


@pytest.mark.slow
@pytest.mark.parametrize("name, fragment", [("dev_zero", "is a device, not a regular file")])
def test_robot_geom_publisher_exits_2_with_one_line(scene_corpus, name, fragment):
    case = dataclasses.replace(scene_corpus[name], fragment=fragment)
    _run_one_line(["robot_geom_publisher", "--ros-args", "-p", f"urdf_file:={case.path}"], case,
                  "robot_geom_publisher")
