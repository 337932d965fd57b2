"""The generated problem family (bench/generate.py, robot_3r_bench --generate) and the per-family table.

Real parts throughout: the project's collision checker at a finer resolution than the generator
used, the files read back with the bench's own loaders, one real bench run on a generated problem.
No timing is asserted.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from robot_3r_description.model import load_robot
from robot_3r_description.scene import load_scene
from robot_3r_planners.bench import cli, runner
from robot_3r_planners.bench.generate import (FULL_MODE_COUNT, FULL_MODE_SEED, GENERATED_FAMILY, GenerationError,
                                              generate, problem_name, write_problems)
from robot_3r_planners.bench.plots import family_aggregates, family_table, problem_table
from robot_3r_planners.bench.records import default_family, read_jsonl
from robot_3r_description.collision import ArmCollisionChecker, edge_configurations
from rosutil import run

SEED = 5


@pytest.fixture(scope="module")
def three():
    """Three problems of seed 5 (about a second each)."""
    return generate(3, SEED)


@pytest.fixture(scope="module")
def written(three, tmp_path_factory):
    out = tmp_path_factory.mktemp("generated")
    return out, write_problems(three, out)


def test_start_and_goal_are_valid_and_the_straight_line_is_blocked_at_a_finer_resolution(three):
    robot = load_robot()
    for problem in three:
        checker = ArmCollisionChecker(problem.scene, robot=robot, clearance=problem.clearance)
        ends = np.array([problem.start, problem.goal])
        assert checker.valid(ends).all(), problem.name
        assert robot.within_limits(ends).all(), problem.name
        # 10x finer than the planner's resolution, at the problem's clearance: some state collides
        fine = edge_configurations(problem.start, problem.goal, problem.resolution / 10)
        assert not checker.valid(fine).all(), f"{problem.name}: straight line free"
        # and it really touches something (clearance 0), not just the margin
        touching = ArmCollisionChecker(problem.scene, robot=robot, clearance=0.0)
        assert not touching.valid(fine).all(), problem.name
        assert problem.straight_distance == pytest.approx(float(np.linalg.norm(ends[1] - ends[0])))
        assert problem.straight_distance >= 1.5
        assert 3 <= len(problem.scene) <= 8
        assert problem.name == problem_name(SEED, problem.index)


def test_same_seed_same_files_other_seed_other_problems(three, written, tmp_path):
    out, files = written
    # the command line writes the same bytes as the function; and problem k does not depend on N
    completed = run(["robot_3r_bench", "--generate", "2", "--seed", str(SEED), "--out", str(tmp_path / "cli")],
                    timeout=180)
    assert completed.returncode == 0, completed.stderr
    printed = completed.stdout.strip().splitlines()
    assert [p.rsplit("/", 2)[-2:] for p in printed] == [
        ["scenes", f"{problem_name(SEED, 0)}.yaml"], ["problems", f"{problem_name(SEED, 0)}.yaml"],
        ["scenes", f"{problem_name(SEED, 1)}.yaml"], ["problems", f"{problem_name(SEED, 1)}.yaml"]]
    for path in files[:4]:
        again = tmp_path / "cli" / path.parent.name / path.name
        assert again.read_bytes() == path.read_bytes(), path.name
    other = generate(1, SEED + 1)[0]
    assert other.scene_yaml() != three[0].scene_yaml()
    assert (other.start, other.goal) != (three[0].start, three[0].goal)


def test_the_files_load_with_the_bench_loaders(three, written):
    out, files = written
    problems = [p for p in files if p.parent.name == "problems"]
    assert len(problems) == 3 and len(files) == 6
    for generated, path in zip(three, problems):
        spec = runner.load_problem(path)
        assert spec.name == generated.name and spec.family == GENERATED_FAMILY
        assert spec.start == list(generated.start) and spec.goal == list(generated.goal)
        assert spec.settings == {}  # defaults only: nothing tuned on the held-out family
        scene = load_scene(spec.scene)
        assert [(b.id, b.center.tolist(), b.size.tolist()) for b in scene] == \
            [(b.id, b.center.tolist(), b.size.tolist()) for b in generated.scene]
        setup = runner.build_setup(spec)  # refuses an invalid start or goal
        start, goal = np.array([generated.start]), np.array([generated.goal])
        assert not setup.fine_motions_valid(start, goal)[0]
        assert not setup.contact_motions_valid(start, goal)[0]


def test_a_tiny_run_on_generated_problems_gives_records_and_the_family_table(written, tmp_path):
    out, files = written
    problems = [p for p in files if p.parent.name == "problems"][:2]
    # --problem takes several files, as a shell glob DIR/problems/*.yaml hands them over
    completed = run(["robot_3r_bench", "--problem", *map(str, problems), "--planners", "ours.RRTConnect",
                     "--budgets", "1", "--seeds", "1", "--jobs", "2", "--out", str(tmp_path), "--no-plots",
                     "--no-progress"], timeout=180)
    assert completed.returncode == 0, completed.stderr
    records = read_jsonl(tmp_path / "runs.jsonl")
    assert sorted(r["problem"] for r in records) == sorted(p.stem for p in problems)
    for record in records:
        assert record["family"] == GENERATED_FAMILY
        assert record["planner"] == "ours.RRTConnect" and record["collision_checks"] > 0
        if record["valid"]:  # a detour: longer than the blocked straight line
            path = np.array(record["path"])
            assert len(path) > 2 and record["best_cost"] > float(np.linalg.norm(path[-1] - path[0]))
    summary = (tmp_path / "summary.md").read_text()
    assert "## Per family" in summary
    solved = sum(r["valid"] for r in records)
    # no OMPL planner in this run: no reference, so no ratios
    assert (f"| generated | 1 | ours.RRTConnect | 2 | {solved}/2 ({50 * solved} %) | — | — | — | — |"
            in summary), summary


def _record(problem, planner, seed, cost, first, family=None, budget=1.0):
    record = dict(problem=problem, planner=planner, seed=seed, time_limit=budget, valid=cost is not None,
                  solved=cost is not None, best_cost=cost, cost_first_solution=cost, time_first_solution=first,
                  contact_free_strict=True if cost is not None else None, iterations=1, graph_states=1,
                  collision_checks=10, time=1.0)
    if family:
        record["family"] = family
    return record


def test_the_per_family_aggregate_on_hand_checkable_records():
    records = []
    # generated_a: OMPL's best is BITstar (median 2.0); RRTConnect/edge first path median 0.1 s
    for seed, (ours, bit, connect) in enumerate([(2.2, 2.0, 3.0), (2.1, 2.1, 3.1), (None, 1.9, 2.9)]):
        records += [_record("generated_a", "ours.X", seed, ours, 0.2 if ours else None, GENERATED_FAMILY),
                    _record("generated_a", "ompl.BITstar/edge", seed, bit, 0.3, GENERATED_FAMILY),
                    _record("generated_a", "ompl.RRTConnect/edge", seed, connect, 0.1, GENERATED_FAMILY)]
    # generated_b: ours unsolved on 2 of 3 seeds (median ∞); OMPL's best RRTConnect (median 4.0, first 0.05 s)
    for seed, (ours, connect) in enumerate([(3.0, 4.0), (None, 4.0), (None, 5.0)]):
        records += [_record("generated_b", "ours.X", seed, ours, 0.01 if ours else None, GENERATED_FAMILY),
                    _record("generated_b", "ompl.RRTConnect/edge", seed, connect, 0.05, GENERATED_FAMILY)]
    # no family field: falls back to the name's prefix (an old runs.jsonl)
    records += [_record("dense_g9", "ours.X", 0, 3.0, 0.2), _record("dense_g9", "ompl.RRTConnect/edge", 0, 6.0, 0.1)]
    rows = {(r["family"], r["planner"]): r for r in family_aggregates(records)}
    ours = rows[(GENERATED_FAMILY, "ours.X")]
    # solved: 2 of 3 on a, 1 of 3 on b
    assert (ours["solved"], ours["runs"], ours["problems"]) == (3, 6, 2)
    assert ours["solved_percent"] == pytest.approx(50.0)
    # cost: a: median(2.2, 2.1, ∞) = 2.2 over BITstar's 2.0 = 1.1; b: ∞ / 4.0 = ∞; median(1.1, ∞) = ∞
    assert ours["cost_ratio"] == math.inf and ours["worst_cost_ratio"] == math.inf
    assert (ours["cost_ratios"], ours["cost_at_most_1"], ours["cost_at_most_102"]) == (2, 0, 0)
    # first path: a: median(0.2, 0.2, ∞) / 0.1 = 2; b: ∞ / 0.05; median = ∞
    assert ours["first_time_ratio"] == math.inf
    connect = rows[(GENERATED_FAMILY, "ompl.RRTConnect/edge")]
    # RRTConnect: a: 3.0 / 2.0 = 1.5; b: it is OMPL's best there: 1.0; median 1.25
    assert connect["cost_ratio"] == pytest.approx(1.25) and connect["worst_cost_ratio"] == pytest.approx(1.5)
    assert (connect["cost_at_most_1"], connect["cost_at_most_102"]) == (1, 1)
    assert connect["first_time_ratio"] == pytest.approx(1.0) and connect["solved_percent"] == 100.0
    bit = rows[(GENERATED_FAMILY, "ompl.BITstar/edge")]
    assert (bit["problems"], bit["cost_ratio"], bit["first_time_ratio"]) == (1, pytest.approx(1.0), pytest.approx(3.0))
    dense = rows[("dense", "ours.X")]
    assert dense["cost_ratio"] == pytest.approx(0.5) and dense["first_time_ratio"] == pytest.approx(2.0)
    table = family_table(records)
    assert "| generated | 1 | ours.X | 2 | 3/6 (50 %) | ∞ | 0/2 / 0/2 | ∞ | ∞ |" in table
    assert "| generated | 1 | ompl.RRTConnect/edge | 2 | 6/6 (100 %) | 1.250 | 1/2 / 1/2 | 1.500 | 1.000 |" in table
    assert "| dense | 1 | ours.X | 1 | 1/1 (100 %) | 0.500 | 1/1 / 1/1 | 0.500 | 2.000 |" in table
    # the per-problem rows behind those medians: only families of two or more problems, only ours.*
    rows = problem_table(records).splitlines()[2:]
    assert rows == [
        "| generated_a | 1 | ours.X | 2/3 | 2.200 | ompl.BITstar/edge (2.000) | 1.100 | 0.2000 | 0.1000 | 2.000 |",
        "| generated_b | 1 | ours.X | 1/3 | — | ompl.RRTConnect/edge (4.000) | ∞ | — | 0.0500 | ∞ |"]


def test_family_keys_of_problem_files(tmp_path):
    assert runner.load_problem("dense_g1").family == "dense"
    assert runner.load_problem("lab_p1_manual_goal").family == "lab"
    assert default_family("cs460_env2_arm") == "cs460" and default_family("plain") == "plain"
    mine = tmp_path / "mine.yaml"
    mine.write_text("name: my_case\nfamily: shelves\nscene: sparse\nstart: [0, 0, 0]\ngoal: arm_ready\n")
    assert runner.load_problem(mine).family == "shelves"
    mine.write_text("name: my_case\nfamily: [1]\nscene: sparse\nstart: [0, 0, 0]\ngoal: arm_ready\n")
    with pytest.raises(runner.ProblemError, match="family must be a non-empty name"):
        runner.load_problem(mine)


def test_the_full_mode_includes_twenty_generated_problems_and_the_quick_mode_two():
    assert FULL_MODE_COUNT >= 20
    paths = [f"/x/problems/{problem_name(FULL_MODE_SEED, k)}.yaml" for k in range(FULL_MODE_COUNT)]
    full = cli._groups(cli.make_parser().parse_args([]), runner.builtin_problems(), paths)
    group = next(g for g in full if g["problems"] == paths)
    assert group["budgets"] == [1.0] and "ours" in group["planners"] and "ompl.RRTConnect/edge" in group["planners"]
    assert len(group["seeds"]) == 10
    quick = cli._groups(cli.make_parser().parse_args(["--quick"]), runner.builtin_problems(), paths[:2])
    assert any(g["problems"] == paths[:2] and g["budgets"] == [0.25] for g in quick)
    # naming problems explicitly leaves the generated family out
    named = cli._groups(cli.make_parser().parse_args(["--problems", "dense_g1"]), runner.builtin_problems(), paths)
    assert [g["problems"] for g in named] == [["dense_g1"], ["dense_g1"]]


def test_the_caps_of_the_rejection_sampling_give_a_clear_error():
    with pytest.raises(GenerationError, match=r"problem 0 of seed 0: no scene found in 2 attempts \(2 no valid pair"):
        generate(1, 0, min_distance=20.0, max_scene_attempts=2, max_pair_attempts=5)  # 20 rad: longer than any line
    with pytest.raises(ValueError, match="the number of problems must be an integer >= 1"):
        generate(0, 1)
    with pytest.raises(ValueError, match="the seed must be an integer >= 0"):
        generate(1, -1)


@pytest.mark.parametrize("argv, message", [
    (["--generate", "0"], ["argument --generate", "'0'"]),
    (["--generate", "-3"], ["argument --generate", "'-3'"]),
    (["--generate", "many"], ["argument --generate", "'many'"]),
    (["--generate", "5000"], ["argument --generate: at most 1000 problems, got 5000"]),
    (["--generate", "2", "--seed", "-1"], ["argument --seed", "'-1'"]),
    (["--generate", "2", "--seed", "1.5"], ["argument --seed", "'1.5'"]),
    (["--seed", "3"], ["--seed is the generator's seed and needs --generate N"]),
])
def test_bad_generate_arguments_are_one_line_and_exit_2(argv, message, tmp_path, capsys):
    with pytest.raises(SystemExit) as raised:
        cli.main(["--out", str(tmp_path), *argv])
    lines = capsys.readouterr().err.strip().splitlines()
    assert raised.value.code == 2
    assert len(lines) == 1 and lines[0].startswith("robot_3r_bench: error: "), lines
    assert all(part in lines[0] for part in message), lines
    assert not any(tmp_path.iterdir())  # nothing written


def test_the_written_problem_file_is_what_the_docs_describe(three, written):
    out, files = written
    lines = files[1].read_text().splitlines()
    assert lines[2:4] == [f"name: {problem_name(SEED, 0)}", "family: generated"]
    assert f"scene: ../scenes/{problem_name(SEED, 0)}.yaml" in lines and "best_known_cost: null" in lines
    assert f"start: {json.dumps(list(three[0].start))}" in lines and "resolution: 0.1" in lines
