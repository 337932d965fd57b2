"""Run the bench's tasks on a Ray cluster (``robot_3r_bench --cluster ray[://ADDRESS]``).

Every run is one Ray task, and every task runs in a fresh worker process (``max_calls=1``): OMPL
seeds its generator once per process, exactly why the local pool uses ``maxtasksperchild=1``.
Records come back as the tasks finish and go through the same callback as the local pool's
(written to runs.jsonl at once, progress bar), so a Ctrl-C keeps every finished run.

The workers need only the installed package (and ``ompl`` for the OMPL planners), not the source
tree nor the problem files: each problem travels to the cluster once (``ray.put``) as a
:class:`ProblemPayload` holding the parsed problem, its loaded scene, and for the CS460 problems the
text of its map file, which a worker writes into a temporary folder before building the problem
(the CS460 world itself, ``robot_3r_planners.planar``, is part of the installed package).

Addresses: ``ray`` starts a private Ray instance on this machine and stops it at the end;
``ray://auto`` joins the cluster this machine is a node of (``ray start``); ``ray://HOST:PORT``
joins the cluster whose head's GCS listens at HOST:PORT (``ray start --head`` prints it, 6379 by
default); this machine must be a node of that cluster (run the bench on the head node or after
``ray start --address=HOST:PORT``). See docs/benchmarks.md.
"""
from __future__ import annotations

import dataclasses
import logging
import socket
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Dict, Optional, Sequence

from . import runner
from .records import OMPL_STATUS, make_record

__all__ = ["LOCAL", "ClusterError", "ProblemPayload", "parse_cluster", "ray_missing", "make_payload",
           "setup_from_payload", "run_payload_task", "failed_record", "run_tasks"]

#: ``--cluster ray``: a private Ray instance on this machine.
LOCAL = "local"
#: Object store of the private instance: the payloads and records are small (a few MB in all).
LOCAL_OBJECT_STORE_BYTES = 200 * 1024 ** 2


class ClusterError(RuntimeError):
    """Ray missing or the cluster unreachable (one line for the user)."""


def parse_cluster(text: str) -> str:
    """``ray`` → :data:`LOCAL`; ``ray://auto`` → ``auto``; ``ray://HOST:PORT`` → ``HOST:PORT``."""
    if text == "ray":
        return LOCAL
    if text.startswith("ray://"):
        address = text[len("ray://"):]
        if address == "auto":
            return address
        host, _, port = address.rpartition(":")
        if host and port.isdigit() and 0 < int(port) < 65536:
            return address
    raise ValueError(f"--cluster: expected ray, ray://auto or ray://HOST:PORT, got {text!r}")


def ray_missing() -> Optional[str]:
    """None if Ray can be imported, else the one-line reason."""
    try:
        import ray  # noqa: F401
    except ImportError as error:
        return (f"--cluster needs Ray, which cannot be imported here ({error}); install the 'cluster' "
                "extra: pip install 'robot_3r[cluster]' (or pip install ray)")
    return None


@dataclass
class ProblemPayload:
    """A problem as it travels to a worker: nothing in it refers to files on the submitting machine."""

    spec: runner.ProblemSpec
    scene: object = None  # robot_3r_description.scene.Scene for arm problems
    #: relative path → text, unpacked into a temporary folder on the worker (a CS460 problem's map)
    files: Dict[str, str] = field(default_factory=dict)


def make_payload(spec: runner.ProblemSpec, setup: runner.BenchSetup) -> ProblemPayload:
    """The payload of a problem already built here (so every file it names has been read once)."""
    if spec.kind == "arm":
        return ProblemPayload(spec=spec, scene=setup.checker.scene)
    from ..planar import resolve_map

    map_path = Path(resolve_map(spec.map))
    return ProblemPayload(spec=spec, files={f"maps/{map_path.name}": map_path.read_text(encoding="utf-8")})


def setup_from_payload(payload: ProblemPayload) -> runner.BenchSetup:
    """Build the problem on a worker from its payload alone (ProblemError if it is unusable)."""
    spec = payload.spec
    if spec.kind == "arm":
        return runner.build_setup(spec, scene=payload.scene)
    with tempfile.TemporaryDirectory(prefix="robot_3r_bench_") as folder:
        for name, text in payload.files.items():
            target = Path(folder, name)
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(text, encoding="utf-8")
        map_name = Path(spec.map).name
        setup = runner.build_setup(dataclasses.replace(spec, map=str(Path(folder, "maps", map_name))))
    return dataclasses.replace(setup, spec=spec)  # records name the map as the problem file does


def run_payload_task(task: runner.Task, payload: ProblemPayload) -> dict:
    """The body of one Ray task: build the problem, run the task, return its record."""
    return runner.run_task(task, setup_from_payload(payload))


def failed_record(task: runner.Task, spec: runner.ProblemSpec, message: str) -> dict:
    """The record of a task that raised or whose worker died: status "Crash", the message kept."""
    planner = task.planner
    return make_record(
        experiment=task.experiment, problem=task.problem,
        scene=str(spec.scene) if spec.kind == "arm" else spec.map, planner=planner,
        library="ompl" if planner.startswith("ompl.") else "robot_3r",
        checker=planner.partition("/")[2] or "batched", seed=task.seed, time_limit=task.time_limit,
        solved=False, valid=False, status="Crash", status_index=OMPL_STATUS.index("Crash"),
        best_known_cost=spec.best_known_cost, progress=[], path=None, settings={}, message=message,
        resolution=spec.resolution, max_iterations=task.max_iterations, host=None,
        date=time.strftime("%Y-%m-%dT%H:%M:%S"))


def _error_message(error: BaseException) -> str:
    """One line: the task's own exception where Ray kept it, else Ray's error."""
    cause = getattr(error, "cause", None)
    if isinstance(cause, BaseException):
        error = cause
    text = str(error).strip().splitlines()
    return f"{type(error).__name__}: {text[0] if text else ''}".rstrip(": ")


def _connect(ray, address: str, cpus: int, logs: bool):
    """ray.init for a private local instance or an existing cluster; ClusterError if that fails."""
    quiet = dict(log_to_driver=logs, logging_level=logging.INFO if logs else logging.ERROR)
    target = address
    if address == "auto":
        try:  # the address `ray start` left in Ray's temp folder (or RAY_ADDRESS), as ray.init reads it
            from ray._private.services import canonicalize_bootstrap_address

            target = canonicalize_bootstrap_address("auto") or address
        except Exception:  # a Ray without that helper, or nothing found: ray.init says why
            target = address
    if target not in (LOCAL, "auto"):
        # ray.init retries an unreachable GCS for minutes (a stale `ray start` address too): find out
        # first whether anything listens there
        host, _, port = target.rpartition(":")
        try:
            socket.create_connection((host, int(port)), timeout=5.0).close()
        except (OSError, ValueError) as error:
            raise ClusterError(f"nothing answers at {target} ({getattr(error, 'strerror', None) or error}): is "
                               "`ray start --head` running there, and is that its GCS port (6379 by default)?") from None
    try:
        if address == LOCAL:
            # address="local": a new instance even when RAY_ADDRESS names a cluster
            ray.init(address="local", num_cpus=cpus, object_store_memory=LOCAL_OBJECT_STORE_BYTES,
                     include_dashboard=False, **quiet)
        else:
            ray.init(address=address, **quiet)
    except (ConnectionError, RuntimeError, ValueError, OSError) as error:
        raise ClusterError(f"cannot start or join {describe_cluster(address)}: {_error_message(error)}") from None


def run_tasks(tasks: Sequence[runner.Task], payloads: Dict[str, ProblemPayload], address: str,
              on_record: Callable[[dict], None], progress: bool = True, cpus: int = 1, logs: bool = False,
              on_start: Optional[Callable[[int], None]] = None) -> None:
    """Run the tasks as Ray tasks (one fresh worker process each), records to ``on_record`` as they finish.

    ``cpus``: the private instance's CPUs (address :data:`LOCAL`); ``on_start(cluster_cpus)`` is
    called once connected. A KeyboardInterrupt cancels the outstanding tasks (killing their
    workers), disconnects (stopping a private instance) and is re-raised.
    """
    import ray

    pending: Dict[object, runner.Task] = {}
    try:
        _connect(ray, address, cpus, logs)
        if on_start is not None:
            on_start(int(ray.cluster_resources().get("CPU", 0)))
        # max_calls=1: a fresh worker per run; max_retries=0: a run whose worker died is a Crash record,
        # not silently run again (its seed would crash it again)
        remote = ray.remote(num_cpus=1, max_calls=1, max_retries=0)(run_payload_task)
        refs = {name: ray.put(payload) for name, payload in payloads.items()}
        bar = runner.ProgressBar(len(tasks)) if progress else None
        # longest budgets first, as the local pool: the cluster stays busy until the end
        for task in sorted(tasks, key=lambda t: -t.time_limit):
            pending[remote.remote(task, refs[task.problem])] = task
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=len(pending), timeout=0.5)
            for ref in ready:
                task = pending.pop(ref)
                try:
                    record = ray.get(ref)
                except ray.exceptions.RayError as error:
                    record = failed_record(task, payloads[task.problem].spec, _error_message(error))
                on_record(record)
                if bar is not None:
                    bar.update(f"({record['problem']} {record['planner']})")
    except BaseException:
        for ref in pending:
            try:
                ray.cancel(ref, force=True)
            except Exception:  # already finished or the cluster is gone: nothing left to cancel
                pass
        raise
    finally:
        ray.shutdown()


def describe_cluster(address: str) -> str:
    """How the summary names where the runs ran."""
    if address == LOCAL:
        return f"a local Ray instance on {socket.gethostname()}"
    return "the Ray cluster this machine is a node of" if address == "auto" else f"the Ray cluster at {address}"
