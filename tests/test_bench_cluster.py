"""robot_3r_bench --cluster: the runs as Ray tasks on a real local Ray instance (2 CPUs).

What is checked: a sweep on the cluster gives the local pool's records (path, cost, iterations,
solved) for our planners, with a user's problem and scene file and a CS460 problem whose scripts
travel with the tasks; a task that raises becomes a "Crash" record with its message; Ctrl-C exits
130 with the finished runs kept and the Ray instance gone; without Ray, --cluster is one line and
exit 2. Nothing here asserts a timing. Ray is the optional 'cluster' extra: the tests that need it
are skipped when it cannot be imported.
"""
from __future__ import annotations

import importlib.util
import json
import os
import select
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from robot_3r_planners.bench.records import RECORD_FIELDS, read_jsonl
from rosutil import executable, run

HAS_RAY = importlib.util.find_spec("ray") is not None
needs_ray = pytest.mark.skipif(not HAS_RAY, reason="Ray is not importable (the optional 'cluster' extra: "
                               "pip install 'robot_3r[cluster]')")

#: the fields a planner decides; host, dates, timings and memory may differ between machines
PLANNER_FIELDS = ("status", "solved", "valid", "path", "best_cost", "iterations", "cost_first_solution",
                  "graph_states", "graph_motions", "message")

# a user's problem on a user's scene file (a copy of the dense scene) in the test's own folder
USER_PROBLEM = """\
name: my_ring
description: "test problem: a user's scene file, straight line blocked"
scene: my_ring_scene.yaml
start: [0.0, 0.0, 0.0]
goal: [-1.5, 1.5, 0.0]
resolution: 0.1
settings:
  rrt_star: {expand_dist: 1.0, radius_rule: gamma, use_goal_biased_sampling: true,
             goal_sample_rate: 0.1, goal_noise_sigma: 0.05}
  rrt: {expand_dist: 2.0}
"""

#: a Ray instance as a user starts one for the bench to join: 2 CPUs, a small object store
HEAD = """\
import logging, sys
import ray
# address="local": a new instance, whatever an earlier `ray start` left in /tmp/ray or RAY_ADDRESS says
context = ray.init(address="local", num_cpus=2, object_store_memory=200 * 1024 ** 2, include_dashboard=False,
                   log_to_driver=False, logging_level=logging.ERROR)
print(context.address_info["gcs_address"], flush=True)
sys.stdin.read()  # until the test closes stdin
ray.shutdown()
"""


def _processes() -> dict:
    """pid -> (parent pid, state) of every process now (from /proc)."""
    table = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as stream:
                fields = stream.read().rpartition(")")[2].split()
        except OSError:  # gone meanwhile
            continue
        table[int(entry)] = (int(fields[1]), fields[0])
    return table


def descendants(pid: int) -> set:
    """Living (non-zombie) descendants of a process."""
    table = _processes()
    found, frontier = set(), {pid}
    while frontier:
        frontier = {child for child, (parent, state) in table.items() if parent in frontier and state != "Z"} - found
        found |= frontier
    return found


def alive(pids) -> set:
    table = _processes()
    return {pid for pid in pids if pid in table and table[pid][1] != "Z"}


def wait_gone(pids, timeout: float = 60.0) -> set:
    deadline = time.monotonic() + timeout
    left = alive(pids)
    while left and time.monotonic() < deadline:
        time.sleep(0.2)
        left = alive(left)
    return left


@pytest.fixture(scope="module")
def ray_address(tmp_path_factory):
    """A local Ray instance started by the test (2 CPUs); stopped, with every process it started, at the end."""
    if not HAS_RAY:
        pytest.skip("Ray is not importable (the optional 'cluster' extra: pip install 'robot_3r[cluster]')")
    log = tmp_path_factory.mktemp("ray_head") / "stderr.txt"
    with open(log, "w") as stderr:
        head = subprocess.Popen([sys.executable, "-c", HEAD], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                stderr=stderr, text=True)
    started = set()
    try:
        ready, _, _ = select.select([head.stdout], [], [], 180.0)
        address = head.stdout.readline().strip() if ready else ""
        assert address, f"the Ray head did not report its address within 180 s: {log.read_text()[-2000:]}"
        started = descendants(head.pid)
        yield address
    finally:
        started |= descendants(head.pid)
        try:
            head.stdin.close()
            head.wait(timeout=60)
        except subprocess.TimeoutExpired:
            head.kill()
            head.wait()
        for pid in wait_gone(started, timeout=30):  # only what this fixture started, by pid
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


@pytest.fixture(scope="module")
def user_problem(tmp_path_factory):
    from robot_3r_description.scene import load_scene, scene_to_yaml

    folder = tmp_path_factory.mktemp("problems")
    (folder / "my_ring_scene.yaml").write_text(scene_to_yaml(load_scene("dense")))
    problem = folder / "my_ring.yaml"
    problem.write_text(USER_PROBLEM)
    return problem


def bench(*arguments, timeout=600, env=None, cwd=None, progress=False, fresh=False):
    return run(["robot_3r_bench", *map(str, arguments), *([] if progress else ["--no-progress"]), "--no-plots"],
               timeout=timeout, env=env, cwd=cwd, fresh=fresh)


def by_run(path) -> dict:
    return {(r["problem"], r["planner"], r["seed"]): r for r in read_jsonl(path)}


@needs_ray
@pytest.mark.slow
def test_cluster_records_equal_the_local_pools(ray_address, user_problem, tmp_path):
    """Same seeds, same iteration limits: the cluster's records equal the pool's in what the planner decides."""
    # (PRM*'s iterations are growth batches of 200 samples: one is enough, and the user problem)
    sweeps = [("trees", ["ours.RRT", "ours.RRTstar", "ours.InformedRRTstar"], 150, ["cs460_env4_arm"]),
              ("prm", ["ours.PRMstar"], 1, [])]
    for name, planners, iterations, shipped in sweeps:
        common = ["--problem", user_problem, *(["--problems", *shipped] if shipped else []), "--planners", *planners,
                  "--budgets", "120", "--iterations", iterations, "--seeds", "2"]
        # fresh processes (rosutil.run): two runs that must agree get a string-hash seed each
        local = bench(*common, "--jobs", "2", "--out", tmp_path / f"{name}_pool", fresh=True)
        assert local.returncode == 0, local.stderr
        # run from another folder: nothing of the task may depend on the working directory
        remote = bench(*common, "--cluster", f"ray://{ray_address}", "--out", tmp_path / f"{name}_ray",
                       cwd=tmp_path, fresh=True)
        assert remote.returncode == 0, remote.stderr
        assert "of the Ray cluster at" in remote.stdout
        pool, cluster = by_run(tmp_path / f"{name}_pool" / "runs.jsonl"), by_run(tmp_path / f"{name}_ray" / "runs.jsonl")
        expected = {("my_ring", p, s) for p in planners for s in (0, 1)} | \
                   {(problem, p, s) for problem in shipped for p in planners if p != "ours.InformedRRTstar"
                    for s in (0, 1)}
        assert set(pool) == set(cluster) == expected
        for key, record in cluster.items():
            assert set(RECORD_FIELDS) <= set(record)
            assert record["max_iterations"] == iterations
            assert record["status"] != "Crash", record["message"]
            different = [f for f in PLANNER_FIELDS if record[f] != pool[key][f]]
            assert not different, (key, different, [(pool[key][f], record[f]) for f in different])
        assert any(r["solved"] for r in cluster.values())
        assert any(r["iterations"] for r in cluster.values())
        if shipped:
            assert cluster[("cs460_env4_arm", "ours.RRT", 0)]["scene"] == "Env4.txt"
        assert cluster[("my_ring", planners[0], 0)]["scene"] == pool[("my_ring", planners[0], 0)]["scene"]
        summary = (tmp_path / f"{name}_ray" / "summary.md").read_text()
        assert "one Ray task per run" in summary


@needs_ray
def test_a_planner_that_raises_is_a_crash_record_on_the_cluster(ray_address, user_problem, tmp_path):
    """A planner error inside a task (here an unknown planner option) is one "Crash" record, the sweep goes on."""
    broken = tmp_path / "broken.yaml"
    broken.write_text(USER_PROBLEM.replace("name: my_ring", "name: broken")
                      .replace("my_ring_scene.yaml", str(user_problem.parent / "my_ring_scene.yaml"))
                      .replace("rrt: {expand_dist: 2.0}", "rrt: {expand_dist: 2.0, no_such_option: 1}"))
    completed = bench("--problem", broken, "--planners", "ours.RRT", "--budgets", "5", "--seeds", "1",
                      "--cluster", f"ray://{ray_address}", "--out", tmp_path / "out", progress=True)
    assert completed.returncode == 0, completed.stderr
    assert "] 1/1 runs, " in completed.stderr  # the pool's progress bar (a line per 10 % off a terminal)
    (record,) = read_jsonl(tmp_path / "out" / "runs.jsonl")
    assert record["status"] == "Crash" and not record["solved"] and record["path"] is None
    assert "no_such_option" in record["message"] and record["message"].startswith("TypeError")


@needs_ray
@pytest.mark.slow
def test_a_task_that_raises_on_the_worker_becomes_a_failed_record(ray_address, tmp_path):
    """The Ray task itself raising (its problem cannot be built on the worker), or its worker dying,
    gives a "Crash" record with the error, not a crashed sweep."""
    script = textwrap.dedent(f"""\
        import dataclasses, json, os
        from robot_3r_planners.bench import cluster, runner
        spec = runner.load_problem("dense_g1")
        payload = cluster.make_payload(spec, runner.build_setup(spec))
        # the same problem with a start far outside the joint limits: build_setup raises on the worker
        broken = cluster.ProblemPayload(spec=dataclasses.replace(spec, name="broken", start=[10.0, 0.0, 0.0]),
                                        scene=payload.scene)
        # a payload whose unpickling on the worker ends the process outright (no exception to catch)
        class EndsTheWorker:
            def __reduce__(self):
                return os._exit, (3,)
        cs460 = runner.load_problem("cs460_env4_arm")
        shipped = cluster.make_payload(cs460, runner.build_setup(cs460))
        dying = cluster.ProblemPayload(spec=dataclasses.replace(cs460, name="dying"), scene=EndsTheWorker(),
                                       files=shipped.files)
        tasks = [runner.Task("dense_g1", "ours.RRT", 30.0, 0, max_iterations=300),
                 runner.Task("broken", "ours.RRT", 30.0, 0, max_iterations=300),
                 runner.Task("dying", "ours.RRT", 30.0, 0, max_iterations=300)]
        records = []
        cluster.run_tasks(tasks, {{"dense_g1": payload, "broken": broken, "dying": dying}}, {ray_address!r},
                          records.append, progress=False)
        print(json.dumps(records))
        """)
    completed = run([sys.executable, "-c", script], timeout=300, cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    records = {r["problem"]: r for r in json.loads(completed.stdout.strip().splitlines()[-1])}
    assert set(records) == {"dense_g1", "broken", "dying"}
    failed = records["broken"]
    assert set(RECORD_FIELDS) <= set(failed)
    assert failed["status"] == "Crash" and failed["solved"] is False and failed["valid"] is False
    assert failed["message"].startswith("ProblemError: ") and "start" in failed["message"]
    assert "\n" not in failed["message"]
    assert failed["planner"] == "ours.RRT" and failed["seed"] == 0 and failed["time_limit"] == 30.0
    assert records["dense_g1"]["status"] != "Crash", records["dense_g1"]["message"]
    died = records["dying"]  # the worker process died: Ray's error, one line, no retry
    assert died["status"] == "Crash" and died["path"] is None and died["scene"] == "Env4.txt"
    assert "Error" in died["message"] and "\n" not in died["message"], died["message"]


@needs_ray
@pytest.mark.slow
def test_ctrl_c_cancels_the_cluster_sweep_and_keeps_the_finished_runs(user_problem, tmp_path):
    """SIGINT while a sweep runs on the bench's own local instance: exit 130, finished runs kept, no Ray left."""
    out = tmp_path / "out"
    runs = out / "runs.jsonl"
    command = [executable("robot_3r_bench"), "--problem", str(user_problem), "--planners", "ours.RRTstar",
               "--budgets", "1.5", "--seeds", "14", "--cluster", "ray", "--jobs", "2", "--no-progress",
               "--no-plots", "--out", str(out)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    ray_processes = set()
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and process.poll() is None:
            ray_processes |= descendants(process.pid)
            if runs.exists() and runs.read_text().count("\n") >= 1:
                break
            time.sleep(0.2)
        assert process.poll() is None, process.communicate()
        assert runs.exists() and runs.read_text().count("\n") >= 1, "no run finished within 240 s"
        ray_processes |= descendants(process.pid)
        process.send_signal(signal.SIGINT)
        stdout, stderr = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    assert process.returncode == 130, stderr
    records = read_jsonl(runs)
    assert 1 <= len(records) < 14
    assert all(set(RECORD_FIELDS) <= set(r) and r["planner"] == "ours.RRTstar" for r in records)
    assert f"interrupted; {len(records)} finished runs are in {runs}" in stderr
    assert "Traceback" not in stderr
    assert ray_processes, "the bench started no Ray processes"
    assert not wait_gone(ray_processes, timeout=60), "Ray processes of the bench outlived it"


HIDE_RAY = """\
# Test helper: make `import ray` fail in this interpreter, as when Ray is not installed.
import sys


class _NoRay:
    def find_spec(self, name, path=None, target=None):
        if name == "ray" or name.startswith("ray."):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return None


sys.meta_path.insert(0, _NoRay())
"""


def test_cluster_without_ray_is_one_line_and_exit_2(tmp_path):
    hide = tmp_path / "hide_ray"
    hide.mkdir()
    (hide / "sitecustomize.py").write_text(HIDE_RAY)
    env = {"PYTHONPATH": os.pathsep.join([str(hide)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])}
    probe = run([sys.executable, "-c", "import ray"], env=env, timeout=60)
    assert probe.returncode == 1 and "No module named 'ray'" in probe.stderr  # Ray really is unimportable there
    completed = bench("--problems", "lab_p1", "--planners", "ours.RRT", "--budgets", "0.2", "--seeds", "1",
                      "--cluster", "ray", "--out", tmp_path / "out", env=env, timeout=120)
    assert completed.returncode == 2
    lines = completed.stderr.strip().splitlines()
    assert len(lines) == 1, completed.stderr
    assert "--cluster needs Ray" in lines[0] and "pip install 'robot_3r[cluster]'" in lines[0]
    assert not (tmp_path / "out" / "runs.jsonl").exists()


@pytest.mark.parametrize("value", ["dask", "ray:", "ray://", "ray://host", "ray://host:99999", "ray://:6379"])
def test_bad_cluster_address_is_one_line_and_exit_2(value, tmp_path):
    completed = bench("--quick", "--cluster", value, "--out", tmp_path, timeout=60)
    assert completed.returncode == 2
    assert completed.stderr.count("\n") == 1 and "--cluster" in completed.stderr, completed.stderr


@needs_ray
def test_unreachable_cluster_is_one_line_and_exit_2(tmp_path):
    import socket

    with socket.socket() as probe:  # a port nothing listens on (bound, never listening)
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
        completed = bench("--problems", "lab_p1", "--planners", "ours.RRT", "--budgets", "0.2", "--seeds", "1",
                          "--cluster", f"ray://127.0.0.1:{port}", "--out", tmp_path, timeout=120)
    assert completed.returncode == 2
    assert completed.stderr.count("\n") == 1 and f"nothing answers at 127.0.0.1:{port}" in completed.stderr


def test_payload_needs_neither_the_problem_files_nor_the_source_tree(user_problem, tmp_path):
    """A task built from its payload alone: the user's files deleted, the tree's concepts/ out of reach."""
    import shutil

    folder = tmp_path / "copy"
    shutil.copytree(user_problem.parent, folder)
    script = textwrap.dedent(f"""\
        import json, os, shutil, sys
        from pathlib import Path
        from robot_3r_planners.bench import cluster, runner
        names = [{str(folder / "my_ring.yaml")!r}, "cs460_env4_arm"]
        specs = [runner.load_problem(n) for n in names]
        payloads = [cluster.make_payload(s, runner.build_setup(s)) for s in specs]
        # what a worker has: the installed package, the payloads, and nothing else of this machine
        shutil.rmtree({str(folder)!r})
        out = []
        for spec, payload in zip(specs, payloads):
            record = cluster.run_payload_task(runner.Task(spec.name, "ours.RRT", 30.0, 0, max_iterations=500), payload)
            out.append(dict(problem=record["problem"], scene=record["scene"], status=record["status"],
                            message=record["message"],
                            concepts=sorted(m for m, v in sys.modules.items() if "/concepts/" in (getattr(v, "__file__", None) or ""))))
        print(json.dumps(out))
        """)
    completed = run([sys.executable, "-c", script], timeout=180, cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    user, cs460 = json.loads(completed.stdout.strip().splitlines()[-1])
    assert not folder.exists()
    assert user["problem"] == "my_ring" and user["status"] != "Crash", user
    assert user["scene"] == str(folder / "my_ring_scene.yaml")  # the record names the user's file as before
    assert cs460["problem"] == "cs460_env4_arm" and cs460["status"] != "Crash", cs460
    assert cs460["scene"] == "Env4.txt"
    assert cs460["concepts"] == []  # built by the installed robot_3r_planners.planar, nothing of concepts/
