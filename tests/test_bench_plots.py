"""bench/plots.py: what the cost-over-time plot shows with few seeds and with runs past the limit."""
import numpy as np
from PIL import Image

from robot_3r_planners.bench import plots

ORANGE = np.array([255, 127, 14])  # tab10 colour 1: the second algorithm (here OMPL's RRTstar)


def record(planner, seed, solved_at, cost, budget=0.25):
    """One runs.jsonl record with just the fields the plot reads."""
    solved = solved_at is not None
    return {"problem": "p", "planner": planner, "seed": seed, "time_limit": budget, "solved": solved,
            "valid": solved, "best_known_cost": 2.0, "time": max(budget, solved_at or 0.0),
            "progress": [[solved_at, cost]] if solved else []}


def orange_share(path) -> float:
    pixels = np.asarray(Image.open(path).convert("RGB")).astype(int)
    top = pixels[: pixels.shape[0] * 2 // 3]  # the cost panel (the success panel is below)
    return float(np.mean(np.all(np.abs(top - ORANGE) <= 60, axis=2)))


def test_two_seeds_draw_each_run(tmp_path):
    # One OMPL seed has a path, the other has none: with two seeds there are no quartiles to
    # speak of, and the solved run must show up in the cost panel as a line of its own.
    records = [record("ours.RRTstar", 0, 0.01, 2.3), record("ours.RRTstar", 1, 0.02, 2.2),
               record("ompl.RRTstar/edge", 0, 0.05, 2.4), record("ompl.RRTstar/edge", 1, None, None),
               record("ours.PRMstar", 0, 0.6, 2.1)]  # past the limit: the time axis reaches it
    png = plots.plot_cost_vs_time(records, "p", tmp_path / "two.png")
    assert orange_share(png) > 2e-4
    without = plots.plot_cost_vs_time(records[:2] + records[3:], "p", tmp_path / "none.png")
    assert orange_share(without) < orange_share(png) / 3  # only the legend entry is left


def test_quartiles_are_used_from_five_seeds_on():
    assert plots.MIN_SEEDS_FOR_QUARTILES == 5
    assert plots.quartiles([3.0, 1.0, 2.0, None, 4.0]) == (2.0, 3.0, 4.0)  # unsolved counts as +inf
