"""The CS460 planar world is part of the installed package (issue 11 item 2): the benchmark builds its
``kind: cs460`` problems from ``robot_3r_planners.planar`` and its packaged maps, with nothing of the
source tree's ``concepts/`` folder."""
import json
import os
import shutil
import sys
import textwrap
from pathlib import Path

from rosutil import run

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("robot_3r_description", "robot_3r_planners", "robot_3r_trajectory", "robot_3r_sim")


def _pip_route_build(tmp_path: Path) -> Path:
    """What the pip route installs (setuptools build_py from pyproject.toml), built from a copy of the
    package folders only: no concepts/, no tests/, no git checkout around it."""
    source = tmp_path / "source"
    for name in PACKAGES:
        shutil.copytree(ROOT / name, source / name, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, source / name)
    lib = tmp_path / "lib"
    build = run([sys.executable, "-c", "from setuptools import setup; setup()", "build_py", "-d", str(lib)],
                cwd=str(source), timeout=180)
    assert build.returncode == 0, build.stdout[-2000:] + build.stderr[-2000:]
    shutil.rmtree(source)  # only the built library is left
    return lib


def test_installed_bench_runs_a_cs460_problem_without_the_concepts_folder(tmp_path):
    lib = _pip_route_build(tmp_path)
    assert sorted(p.name for p in (lib / "robot_3r_planners/planar/maps").iterdir()) == [
        f"Env{i}.txt" for i in range(1, 6)]
    work = tmp_path / "work"
    work.mkdir()
    script = textwrap.dedent("""\
        import importlib.util, json, sys
        from robot_3r_planners.bench import cli
        status = cli.main(["--problems", "cs460_env4_arm", "--planners", "ours.RRT", "ours.RRTstar",
                           "--budgets", "0.5", "--seeds", "2", "--jobs", "1", "--no-plots", "--no-progress",
                           "--out", "bench"])
        files = sorted({getattr(m, "__file__", None) or "" for n, m in sys.modules.items() if n.startswith("robot_3r")})
        print(json.dumps(dict(status=status, files=files, cs460=importlib.util.find_spec("cs460") is not None)))
        """)
    env = dict(os.environ, PYTHONPATH=str(lib))  # ahead of the editable install's source mapping
    completed = run([sys.executable, "-c", script], cwd=str(work), env=env, timeout=300)
    assert completed.returncode == 0, completed.stdout[-2000:] + completed.stderr[-2000:]
    assert "Traceback" not in completed.stderr
    outcome = json.loads(completed.stdout.strip().splitlines()[-1])
    assert outcome["status"] == 0 and outcome["cs460"] is False
    # every robot_3r module came from the built library, none from the repository (concepts/ included)
    assert outcome["files"] and all(f.startswith(str(lib)) for f in outcome["files"]), outcome["files"]
    assert any(f.endswith("robot_3r_planners/planar/problems.py") for f in outcome["files"])
    records = [json.loads(line) for line in (work / "bench" / "runs.jsonl").read_text().splitlines() if line.strip()]
    assert len(records) == 4 and {r["planner"] for r in records} == {"ours.RRT", "ours.RRTstar"}
    assert all(r["problem"] == "cs460_env4_arm" and r["scene"] == "Env4.txt" for r in records)
    assert all(r["status"] != "Crash" for r in records), [r["message"] for r in records]
    # the arm on Env4 is solved in well under 0.5 s (docs/benchmarks.md), and every path passes the re-check
    assert all(r["solved"] and r["valid"] for r in records), [(r["planner"], r["status"]) for r in records]
