"""Tables (summary.md) and plots (cost_vs_time_<problem>.png) from run records.

Statistics over the seeds of one (problem, planner, time limit):

* success = runs with a path that also passed the strict re-check (``valid``); invalid paths are
  counted separately and never as solved;
* medians and quartiles of time to first solution, first cost and best cost are taken over ALL
  runs, an unsolved run counting as +inf (so a median is finite only if at least half the seeds
  solved; "—" otherwise). That is stricter than Planner Arena, which drops the NULLs.
"""
from __future__ import annotations

import math
from collections import OrderedDict
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np

from .records import best_cost_at, default_family

__all__ = ["group_runs", "quartiles", "summary_markdown", "plot_cost_vs_time", "target_table", "family_aggregates",
           "family_table", "problem_table", "RRT_CONNECT_REFERENCE"]


def group_runs(records: Sequence[dict]) -> Dict[tuple, List[dict]]:
    """(problem, time_limit, planner) → records, in first-seen order."""
    groups: Dict[tuple, List[dict]] = OrderedDict()
    for record in records:
        groups.setdefault((record["problem"], record["time_limit"], record["planner"]), []).append(record)
    return groups


def quartiles(values: Sequence[Optional[float]]) -> tuple:
    """(q1, median, q3) with None/nan read as +inf (unsolved)."""
    data = np.array([math.inf if v is None or (isinstance(v, float) and math.isnan(v)) else float(v) for v in values])
    if data.size == 0:
        return (math.inf, math.inf, math.inf)
    # 'inverted_cdf' keeps the values real run values (no averaging with inf)
    return tuple(float(np.quantile(data, q, method="inverted_cdf")) for q in (0.25, 0.5, 0.75))


def _fmt(value: float, digits: int = 3) -> str:
    return "—" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def _solved_values(runs, key):
    return [r.get(key) if r.get("valid") else None for r in runs]


def planner_stats(runs: Sequence[dict]) -> dict:
    n = len(runs)
    solved = sum(1 for r in runs if r.get("valid"))
    invalid = sum(1 for r in runs if r.get("solved") and not r.get("valid"))
    contact = sum(1 for r in runs if r.get("solved") and not r.get("valid") and r.get("contact_free_strict") is False)
    first_t = quartiles(_solved_values(runs, "time_first_solution"))
    first_c = quartiles(_solved_values(runs, "cost_first_solution"))
    best_c = quartiles(_solved_values(runs, "best_cost"))
    # the same with the paths that only dip under the clearance margin counted as solved
    loose = [r.get("best_cost") if r.get("solved") and r.get("contact_free_strict") else None for r in runs]
    best_loose = quartiles(loose)
    solved_loose = sum(1 for v in loose if v is not None)

    def median(key):  # None (not reported by the planner) is left out
        values = [r[key] for r in runs if r.get(key) is not None]
        return float(np.median(values)) if values else math.nan
    checks_per_s = float(np.median([(r.get("collision_checks") or 0) / r["time"] for r in runs if r.get("time")]))
    return dict(n=n, solved=solved, invalid=invalid, contact=contact, best_loose=best_loose, solved_loose=solved_loose, first_t=first_t, first_c=first_c, best_c=best_c,
                iterations=median("iterations"), graph_states=median("graph_states"),
                collision_checks=median("collision_checks"), checks_per_s=checks_per_s)


def summary_markdown(records: Sequence[dict], header: str = "") -> str:
    """The tables of summary.md: one per (problem, time limit), one row per planner."""
    lines = [header] if header else []
    by_problem: Dict[str, Dict[float, Dict[str, List[dict]]]] = OrderedDict()
    for (problem, budget, planner), runs in group_runs(records).items():
        by_problem.setdefault(problem, OrderedDict()).setdefault(budget, OrderedDict())[planner] = runs
    for problem, budgets in by_problem.items():
        any_run = next(iter(next(iter(budgets.values())).values()))[0]
        best_known = any_run.get("best_known_cost")
        lines.append(f"\n### {problem}\n")
        lines.append(f"best-known cost: {_fmt(best_known, 4)}" + ("" if best_known else " (none stored)"))
        for budget in sorted(budgets):
            lines.append(f"\n**time limit {budget:g} s**\n")
            lines.append("| planner | solved | invalid (contact) | t first s (q1–q3) | first cost | best cost (q1–q3) | "
                         "best ÷ best-known | iterations | graph states | collision checks | checks/s |")
            lines.append("|---|---|---|---|---|---|---|---|---|---|---|")
            for planner, runs in budgets[budget].items():
                s = planner_stats(runs)
                ratio = (_fmt(s["best_c"][1] / best_known, 3) if best_known and math.isfinite(s["best_c"][1])
                         else "—")
                lines.append(
                    f"| {planner} | {s['solved']}/{s['n']} | {s['invalid']} ({s['contact']}) | "
                    f"{_fmt(s['first_t'][1])} ({_fmt(s['first_t'][0])}–{_fmt(s['first_t'][2])}) | "
                    f"{_fmt(s['first_c'][1])} | {_fmt(s['best_c'][1])} ({_fmt(s['best_c'][0])}–{_fmt(s['best_c'][2])}) | "
                    f"{ratio} | {_fmt(s['iterations'], 0)} | {_fmt(s['graph_states'], 0)} | {_fmt(s['collision_checks'], 0)} | "
                    f"{s['checks_per_s']:.0f} |")
    return "\n".join(lines) + "\n"


def target_table(records: Sequence[dict], problems: Sequence[str]) -> str:
    """Ours vs OMPL's best planner per (problem, budget): median best costs and their ratio.

    "ours" = the better of ours.RRTstar / ours.InformedRRTstar / ours.PRMstar by median best cost;
    "OMPL best" = the best OMPL planner with the same (our) checker, over both checker modes.
    The last three columns repeat the comparison counting paths that only dip under the clearance
    margin between checked states (no contact at 10× finer resolution) as solved.
    """
    groups = group_runs(records)
    lines = ["| problem | time limit s | ours best planner | solved | median best cost | ÷ best-known | "
             "OMPL best planner | solved | median best cost | ours ÷ OMPL | contact-free only: ours | OMPL | ratio |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    keys = sorted({(p, b) for p, b, _ in groups if p in problems}, key=lambda k: (problems.index(k[0]), k[1]))
    for problem, budget in keys:
        entries = {planner: planner_stats(runs) for (p, b, planner), runs in groups.items()
                   if p == problem and b == budget}
        best_known = next(r for (p, b, _), runs in groups.items() if p == problem for r in runs).get("best_known_cost")

        def pick(prefix, entries=entries):
            candidates = [(s["best_c"][1], -s["solved"], name) for name, s in entries.items()
                          if name.startswith(prefix) and name != "ours.RRT"]
            return min(candidates) if candidates else None

        ours, ompl = pick("ours."), pick("ompl.")
        if ours is None:
            continue
        ours_s = entries[ours[2]]
        row = [problem, f"{budget:g}", ours[2], f"{ours_s['solved']}/{ours_s['n']}", _fmt(ours[0]),
               _fmt(ours[0] / best_known) if best_known and math.isfinite(ours[0]) else "—"]
        if ompl is not None:
            ompl_s = entries[ompl[2]]
            ratio = _fmt(ours[0] / ompl[0]) if math.isfinite(ours[0]) and math.isfinite(ompl[0]) else "—"
            row += [ompl[2], f"{ompl_s['solved']}/{ompl_s['n']}", _fmt(ompl[0]), ratio]
        else:
            row += ["—", "—", "—", "—"]
        # second view: margin dips accepted (a path is rejected only if it really touches an obstacle)
        loose = {}
        for prefix in ("ours.", "ompl."):
            candidates = [(s["best_loose"][1], -s["solved_loose"], name) for name, s in entries.items()
                          if name.startswith(prefix) and name != "ours.RRT"]
            loose[prefix] = min(candidates) if candidates else None
        cells = []
        for prefix in ("ours.", "ompl."):
            entry = loose[prefix]
            cells.append("—" if entry is None else
                         f"{_fmt(entry[0])} ({entry[2]}, {entries[entry[2]]['solved_loose']}/{entries[entry[2]]['n']})")
        both = loose["ours."] and loose["ompl."] and math.isfinite(loose["ours."][0]) and math.isfinite(loose["ompl."][0])
        cells.append(_fmt(loose["ours."][0] / loose["ompl."][0]) if both else "—")
        row += cells
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


#: The first-path reference of the per-family table (the first name present is used per problem).
RRT_CONNECT_REFERENCE = ("ompl.RRTConnect/edge", "ompl.RRTConnect/state")


def _ratio(value: float, reference: float) -> Optional[float]:
    """value ÷ reference of two medians (inf = unsolved): None when the reference is unsolved."""
    if not math.isfinite(reference) or reference <= 0:
        return None
    return value / reference  # inf when the planner's median is unsolved


def _references(entries: Dict[str, dict]):
    """(median best cost of OMPL's best planner, median t first of RRTConnect, that best planner's name)
    on one problem, from its planner_stats by planner name (inf / "" when absent or unsolved)."""
    ompl = {name: s["best_c"][1] for name, s in entries.items() if name.startswith("ompl.")}
    best = min(ompl, key=lambda name: ompl[name]) if ompl else ""
    connect = next((entries[name]["first_t"][1] for name in RRT_CONNECT_REFERENCE if name in entries), math.inf)
    return (ompl[best] if best else math.inf), connect, best


def problem_table(records: Sequence[dict], prefix: str = "ours.") -> str:
    """Per problem (families of two or more problems) and time limit, one row per planner named
    ``prefix``…: solved, median best cost ÷ OMPL's best planner's (named), median t first ÷
    RRTConnect's: the rows behind the per-family medians of :func:`family_aggregates`."""
    groups = group_runs(records)
    problems: Dict[tuple, Dict[str, dict]] = OrderedDict()
    families: Dict[str, set] = {}
    for (problem, budget, planner), runs in groups.items():
        problems.setdefault((problem, budget), OrderedDict())[planner] = planner_stats(runs)
        families.setdefault(runs[0].get("family") or default_family(problem), set()).add(problem)
    shown = {p for members in families.values() if len(members) >= 2 for p in members}
    lines = ["| problem | time limit s | planner | solved | median cost | OMPL best (median cost) | cost ÷ OMPL best | "
             "median t first s | RRTConnect t first s | t first ÷ RRTConnect |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for (problem, budget), entries in problems.items():
        if problem not in shown:
            continue
        best_cost, connect, best = _references(entries)
        for planner, stats in entries.items():
            if not planner.startswith(prefix):
                continue
            cost, first = stats["best_c"][1], stats["first_t"][1]
            cost_ratio, first_ratio = _ratio(cost, best_cost), _ratio(first, connect)
            lines.append(
                f"| {problem} | {budget:g} | {planner} | {stats['solved']}/{stats['n']} | {_fmt(cost)} | "
                f"{best or '—'} ({_fmt(best_cost)}) | {'—' if cost_ratio is None else _fmt_ratio(cost_ratio)} | "
                f"{_fmt(first, 4)} | {_fmt(connect, 4)} | {'—' if first_ratio is None else _fmt_ratio(first_ratio)} |")
    return "\n".join(lines) + "\n"


def family_aggregates(records: Sequence[dict]) -> List[dict]:
    """Per (family, time limit, planner): solved share and medians over the family's problems of two ratios.

    For each problem of the family, with medians over its seeds (unsolved = +inf, as in every table):

    * cost ratio = the planner's median best cost ÷ the median best cost of OMPL's best planner on
      that problem (the ompl.* planner with the lowest median there; so OMPL's best scores 1.0);
    * first-path ratio = the planner's median time to its first path ÷ that of
      ompl.RRTConnect/edge (else /state) on the problem.

    A problem where the reference is unsolved (or absent) has no ratio and is left out of that
    median; an unsolved planner against a solved reference is +inf. The family figure is the plain
    median (numpy.median) of the per-problem ratios. solved = valid runs ÷ runs over all the family's
    problems. The family of a record is its ``family`` field, else records.default_family(problem).
    """
    groups = group_runs(records)
    families: Dict[tuple, Dict[str, Dict[str, dict]]] = OrderedDict()
    for (problem, budget, planner), runs in groups.items():
        family = runs[0].get("family") or default_family(problem)
        families.setdefault((family, budget), OrderedDict()).setdefault(problem, OrderedDict())[planner] = \
            planner_stats(runs)
    rows = []
    for (family, budget), problems in families.items():
        references = {problem: _references(entries)[:2] for problem, entries in problems.items()}
        planners = list(OrderedDict.fromkeys(name for entries in problems.values() for name in entries))
        for planner in planners:
            mine = {p: entries[planner] for p, entries in problems.items() if planner in entries}
            costs = [r for r in (_ratio(s["best_c"][1], references[p][0]) for p, s in mine.items()) if r is not None]
            firsts = [r for r in (_ratio(s["first_t"][1], references[p][1]) for p, s in mine.items()) if r is not None]
            runs = sum(s["n"] for s in mine.values())
            solved = sum(s["solved"] for s in mine.values())
            rows.append(dict(
                family=family, time_limit=budget, planner=planner, problems=len(mine), runs=runs, solved=solved,
                solved_percent=100.0 * solved / runs if runs else math.nan,
                cost_ratios=len(costs), cost_ratio=float(np.median(costs)) if costs else math.nan,
                cost_at_most_1=sum(1 for r in costs if r <= 1.0 + 1e-12),
                cost_at_most_102=sum(1 for r in costs if r <= 1.02 + 1e-12),
                worst_cost_ratio=max(costs) if costs else math.nan,
                first_ratios=len(firsts), first_time_ratio=float(np.median(firsts)) if firsts else math.nan))
    return rows


def _fmt_ratio(value: float) -> str:
    """A ratio cell: ∞ when the planner's median is unsolved, — when there is no ratio at all."""
    return "∞" if value == math.inf else _fmt(value)


def family_table(records: Sequence[dict]) -> str:
    """The per-family table of summary.md (one row per family, time limit and planner); ∞ = unsolved."""
    lines = ["| family | time limit s | planner | problems | solved | median cost ÷ OMPL best | "
             "≤ 1.00 / ≤ 1.02 × OMPL best | worst cost ratio | median t first ÷ RRTConnect |",
             "|---|---|---|---|---|---|---|---|---|"]
    for row in family_aggregates(records):
        counts = (f"{row['cost_at_most_1']}/{row['cost_ratios']} / {row['cost_at_most_102']}/{row['cost_ratios']}"
                  if row["cost_ratios"] else "—")
        lines.append(
            f"| {row['family']} | {row['time_limit']:g} | {row['planner']} | {row['problems']} | "
            f"{row['solved']}/{row['runs']} ({row['solved_percent']:.0f} %) | "
            f"{_fmt_ratio(row['cost_ratio'])} | {counts} | {_fmt_ratio(row['worst_cost_ratio'])} | "
            f"{_fmt_ratio(row['first_time_ratio'])} |")
    return "\n".join(lines) + "\n"


#: Fewer seeds than this and the plot draws every run instead of median and quartiles: with 2
#: seeds the 'inverted_cdf' median is the better run, the quartiles are the two runs, and one
#: unsolved seed removes the band; single runs say more.
MIN_SEEDS_FOR_QUARTILES = 5


def plot_cost_vs_time(records: Sequence[dict], problem: str, path, dpi: int = 80) -> Optional[Path]:
    """Median and quartiles of the best cost over time per planner (top), success rate over time (bottom).

    Uses the runs of the largest time limit of the problem; with fewer than
    MIN_SEEDS_FOR_QUARTILES seeds each run is drawn as its own thin line instead. The time axis
    reaches the slowest run, so that a run that overshoots the limit (PRM* finishes its batch)
    shows as solved, as it does in the tables. Returns the file, or None without runs.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = [r for r in records if r["problem"] == problem]
    if not runs:
        return None
    budget = max(r["time_limit"] for r in runs)
    runs = [r for r in runs if r["time_limit"] == budget]
    planners = list(OrderedDict.fromkeys(r["planner"] for r in runs))
    seeds = len(runs) // max(1, len(planners))
    each_run = seeds < MIN_SEEDS_FOR_QUARTILES
    end = max([budget] + [float(r["time"]) for r in runs if r.get("time")])
    times = np.geomspace(min(1e-3, budget / 100), end, 160)
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6.4), sharex=True,
                                         gridspec_kw={"height_ratios": [2.2, 1]})
    palette = plt.get_cmap("tab10")
    # one colour per algorithm: OMPL's two checker variants share it (dashed: edge, dotted: state)
    bases = list(OrderedDict.fromkeys(name.split("/")[0] for name in planners))
    best_known = runs[0].get("best_known_cost")
    highest = 0.0
    for planner in planners:
        mine = [r for r in runs if r["planner"] == planner]
        costs = np.array([[best_cost_at(r["progress"], t) if r.get("valid") else math.inf for t in times]
                          for r in mine])
        q1, q2, q3 = (np.quantile(costs, q, axis=0, method="inverted_cdf") for q in (0.25, 0.5, 0.75))
        style = "-" if planner.startswith("ours.") else ("--" if planner.endswith("/edge") else ":")
        colour = palette(bases.index(planner.split("/")[0]) % 10)
        if each_run:
            solved_runs = [row for row in costs if np.isfinite(row).any()]
            for k, row in enumerate(solved_runs):
                shown = np.isfinite(row)
                highest = max(highest, float(np.max(row[shown])))
                top.plot(times[shown], row[shown], style, color=colour, linewidth=1.0, alpha=0.85,
                         label=f"{planner} ({len(solved_runs)}/{len(mine)} solved)" if k == 0 else None)
            if not solved_runs:
                top.plot([], [], style, color=colour, label=f"{planner} (0/{len(mine)} solved)")
        elif np.isfinite(q2).any():
            shown = np.isfinite(q2)
            highest = max(highest, float(np.max(q2[shown])))
            top.plot(times[shown], q2[shown], style, color=colour, label=planner, linewidth=1.6)
            band = np.isfinite(q3)
            top.fill_between(times[band], q1[band], q3[band], color=colour, alpha=0.12, linewidth=0)
        else:
            top.plot([], [], style, color=colour, label=f"{planner} (median unsolved)")
        success = np.mean(np.isfinite(costs), axis=0)
        bottom.plot(times, 100 * success, style, color=colour, linewidth=1.4)
    if best_known:
        top.axhline(best_known, color="black", linewidth=0.8, alpha=0.6)
        top.text(times[0], best_known, " best known", va="bottom", fontsize=7)
        if highest > 0:  # a far-off first path must not squash the interesting range
            top.set_ylim(0.98 * best_known, min(highest * 1.02, 1.6 * best_known))
    if end > budget:
        for axes in (top, bottom):
            axes.axvline(budget, color="black", linewidth=0.8, alpha=0.4)
        bottom.text(budget, 50, " time limit", fontsize=7, alpha=0.7)
    top.set_ylabel("best cost (rad), each run" if each_run else "best cost (rad), median & IQR")
    spread = (f"{seeds} seeds: each run drawn (too few seeds for quartiles)" if each_run else f"{seeds} seeds")
    top.set_title(f"{problem}: {spread}, time limit {budget:g} s\n"
                  "solid: ours; dashed: OMPL + our batched edge check; dotted: OMPL + our per-state check",
                  fontsize=8)
    top.grid(True, alpha=0.3)
    top.legend(fontsize=6.5, loc="center left", bbox_to_anchor=(1.01, 0.4))
    bottom.set_xscale("log")
    bottom.set_xlabel("time (s)")
    bottom.set_ylabel("solved (%)")
    bottom.set_ylim(-5, 105)
    bottom.grid(True, alpha=0.3)
    figure.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=dpi)
    plt.close(figure)
    return path
