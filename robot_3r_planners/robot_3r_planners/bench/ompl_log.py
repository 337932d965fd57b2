"""Write our run records in OMPL's benchmark log format (read by ``ompl_benchmark_statistics.py`` and Planner Arena).

Layout of one log (one experiment = one problem at one time limit), as OMPL's ``Benchmark::saveResultsToStream``
writes it (doc/markdown/benchmark.md)::

    OMPL version 2.0.1                       (here: "robot_3r_bench version <ompl or 0.0.0>")
    Experiment <name>
    <n> experiment properties                 "<name> <TYPE> = <value>" lines
    Running on <host>
    Starting at <date>
    <<<|                                      setup print-out
    ...
    |>>>
    <<<|                                      CPU information
    ...
    |>>>
    <seed> is the random seed
    <t> seconds per run
    <m> MB per run
    <r> runs per planner
    <T> seconds spent to collect the data
    1 enum types
    status|Unknown status|Invalid start|...
    <k> planners
    <planner name>
    <c> common properties                     "<name> = <value>" lines (the planner's settings)
    <p> properties for each run               "<property name> <TYPE>" lines
    <r> runs
    v1; v2; ...; vp;                          one line per run; empty / nan / inf = NULL
    <q> progress properties for each run      optional: "time REAL", "best cost REAL"
    <r> runs
    t,c,;t,c,;...                             one line per run
    .

Property names are written with spaces (``solution length``); the statistics script joins them
with underscores into column names, which gives back our JSONL field names.
"""
from __future__ import annotations

import math
import platform
from collections import OrderedDict
from pathlib import Path
from typing import Dict, List, Sequence

from .records import OMPL_STATUS

__all__ = ["RUN_PROPERTIES", "write_ompl_logs", "format_log", "read_log"]

#: (JSONL field, OMPL property name, TYPE)
RUN_PROPERTIES = (
    ("time", "time", "REAL"),
    ("memory", "memory", "REAL"),
    ("status_index", "status", "ENUM"),
    ("solved", "solved", "BOOLEAN"),
    ("approximate_solution", "approximate solution", "BOOLEAN"),
    ("solution_difference", "solution difference", "REAL"),
    ("solution_length", "solution length", "REAL"),
    ("solution_segments", "solution segments", "INTEGER"),
    ("correct_solution", "correct solution", "BOOLEAN"),
    ("correct_solution_strict", "correct solution strict", "BOOLEAN"),
    ("graph_states", "graph states", "INTEGER"),
    ("graph_motions", "graph motions", "INTEGER"),
    ("valid_segment_fraction", "valid segment fraction", "REAL"),
    ("iterations", "iterations", "INTEGER"),
    ("collision_checks", "collision checks", "INTEGER"),
    ("time_first_solution", "time first solution", "REAL"),
    ("cost_first_solution", "cost first solution", "REAL"),
    ("best_cost", "best cost", "REAL"),
    ("seed", "seed", "INTEGER"),
    ("valid", "valid", "BOOLEAN"),
)


def _value(value, kind: str) -> str:
    if value is None:
        return ""
    if kind == "BOOLEAN":
        return "1" if value else "0"
    if kind in ("INTEGER", "ENUM"):
        return str(int(value))
    value = float(value)
    return repr(value) if math.isfinite(value) else ""


def _setting(value) -> str:
    return str(value).replace("\n", " ")


def format_log(records: Sequence[dict], experiment: str, total_time: float) -> str:
    """One experiment's log text (all records must share problem and time limit)."""
    first = records[0]
    version = (first.get("versions") or {}).get("ompl", "0.0.0")
    seeds = sorted({r["seed"] for r in records})
    planners: Dict[str, List[dict]] = OrderedDict()
    for record in records:
        planners.setdefault(record["planner"], []).append(record)
    runs_per_planner = max(len(v) for v in planners.values())
    lines = [
        f"robot_3r_bench version {version}",
        f"Experiment {experiment}",
        "3 experiment properties",
        f"problem STRING = {first['problem']}",
        f"best_known_cost REAL = {_value(first.get('best_known_cost'), 'REAL') or 'nan'}",
        f"resolution REAL = {first.get('resolution')}",
        f"Running on {first.get('host') or platform.node()}",
        f"Starting at {min(r.get('date') or '' for r in records)}",
        "<<<|",
        f"problem {first['problem']}; planners run with the robot_3r collision checker; seeds {seeds[0]}..{seeds[-1]}",
        "|>>>",
        "<<<|",
        f"{platform.processor() or platform.machine()} ({platform.system()} {platform.release()})",
        "|>>>",
        f"{seeds[0]} is the random seed",
        f"{first['time_limit']} seconds per run",
        "4096 MB per run",
        f"{runs_per_planner} runs per planner",
        f"{total_time:.3f} seconds spent to collect the data",
        "1 enum types",
        "status|" + "|".join(OMPL_STATUS),
        f"{len(planners)} planners",
    ]
    for name, runs in planners.items():
        settings = runs[0].get("settings") or {}
        lines.append(name)
        lines.append(f"{len(settings)} common properties")
        lines += [f"{key} = {_setting(value)}" for key, value in sorted(settings.items())]
        lines.append(f"{len(RUN_PROPERTIES)} properties for each run")
        lines += [f"{label} {kind}" for _, label, kind in RUN_PROPERTIES]
        lines.append(f"{len(runs)} runs")
        for run in sorted(runs, key=lambda r: r["seed"]):
            lines.append("".join(f"{_value(run.get(key), kind)}; " for key, _, kind in RUN_PROPERTIES))
        lines.append("2 progress properties for each run")
        lines += ["time REAL", "best cost REAL"]
        lines.append(f"{len(runs)} runs")
        for run in sorted(runs, key=lambda r: r["seed"]):
            seen = set()
            samples = []
            for t, c in run.get("progress") or []:
                key = round(float(t), 6)
                if key in seen:  # (runid, time) is the progress table's primary key
                    continue
                seen.add(key)
                samples.append(f"{key!r},{float(c)!r},;")
            lines.append("".join(samples))
        lines.append(".")
    return "\n".join(lines) + "\n"


def write_ompl_logs(records: Sequence[dict], path, total_time: float = 0.0) -> List[Path]:
    """Write one log per (problem, time limit). With one experiment the log is ``path`` itself;
    with several, ``<stem>_<problem>_<budget>s<suffix>`` next to it. Returns the files written."""
    path = Path(path)
    groups: Dict[tuple, List[dict]] = OrderedDict()
    for record in records:
        groups.setdefault((record["problem"], record["time_limit"]), []).append(record)
    written = []
    for (problem, budget), runs in groups.items():
        target = path if len(groups) == 1 else path.with_name(f"{path.stem}_{problem}_{budget:g}s{path.suffix or '.log'}")
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(format_log(runs, f"{problem}_{budget:g}s", total_time), encoding="utf-8")
        written.append(target)
    return written


def read_log(path) -> dict:
    """Parse a log the way ``ompl_benchmark_statistics.py`` does (used by the tests to check the export).

    Returns {"experiment", "version", "time_limit", "enums", "planners": {name: {"settings", "properties",
    "runs": [[value or None, ...]], "progress": [[(t, cost), ...]]}}}.
    """
    with open(path, encoding="utf-8") as stream:
        lines = stream.read().split("\n")
    position = 0

    def next_line() -> str:
        nonlocal position
        if position >= len(lines):
            raise ValueError(f"{path}: unexpected end of the log at line {position + 1}")
        position += 1
        return lines[position - 1]

    def expect_block() -> str:
        if not next_line().startswith("<<<|"):
            raise ValueError(f"{path}: line {position}: expected <<<|")
        block = []
        while not (line := next_line()).startswith("|>>>"):
            block.append(line)
        return "\n".join(block)

    header = next_line().split()
    version = header[-1] if len(header) > 1 and header[1] == "version" else "0.0.0"
    experiment = next_line().split()[-1]
    line = next_line()
    properties = {}
    if line.split()[-2:] == ["experiment", "properties"]:
        for _ in range(int(line.split()[0])):
            name_type, value = next_line().split(" = ", 1)
            properties[name_type.split()[0]] = value
        line = next_line()
    if not line.startswith("Running"):
        raise ValueError(f"{path}: line {position}: expected 'Running on <host>'")
    if not next_line().startswith("Starting"):
        raise ValueError(f"{path}: line {position}: expected 'Starting at <date>'")
    expect_block()
    expect_block()
    int(next_line().split()[0])  # seed
    time_limit = float(next_line().split()[0])
    float(next_line().split()[0])  # memory
    int(next_line().split()[0])  # runs per planner
    float(next_line().split()[0])  # total time
    enums = {}
    for _ in range(int(next_line().split()[0])):
        parts = next_line().split("|")
        enums[parts[0]] = parts[1:]
    planners = OrderedDict()
    for _ in range(int(next_line().split()[0])):
        name = next_line()
        settings = [next_line() for _ in range(int(next_line().split()[0]))]
        props = []
        for _ in range(int(next_line().split()[0])):
            field = next_line().split()
            props.append(("_".join(field[:-1]), field[-1]))
        runs = []
        for _ in range(int(next_line().split()[0])):
            values = next_line().split("; ")[:-1]
            if len(values) != len(props):
                raise ValueError(f"{path}: line {position}: {len(values)} values for {len(props)} properties")
            runs.append([None if not v or v in ("nan", "inf") else float(v) for v in values])
        progress = []
        line = next_line().strip()
        if line != ".":
            count = int(line.split()[0])
            [next_line() for _ in range(count)]
            for _ in range(int(next_line().split()[0])):
                samples = []
                for sample in next_line().split(";")[:-1]:
                    values = sample.split(",")[:-1]
                    samples.append(tuple(float(v) for v in values))
                progress.append(samples)
            if next_line().strip() != ".":
                raise ValueError(f"{path}: line {position}: expected '.' closing planner {name}")
        planners[name] = {"settings": settings, "properties": props, "runs": runs, "progress": progress}
    return {"experiment": experiment, "version": version, "time_limit": time_limit, "enums": enums,
            "experiment_properties": properties, "planners": planners}
