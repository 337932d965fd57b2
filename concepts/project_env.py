"""Stop a concept script with one line when it runs outside the project's virtual environment.

The manual says ``python3 coll_det.py ...``; with a system python3 that lacks numpy or the robot_3r
packages the first import would end in a traceback.  ``lab2r`` and ``cs460`` call :func:`require`
before importing anything else, and every script imports one of them first.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

#: What every concept script needs (the robot_3r packages come from ``scripts/bootstrap``).
NEEDED = ("numpy", "matplotlib", "robot_3r_description", "robot_3r_planners")


def require(names=NEEDED) -> None:
    """Exit with status 1 and one line on stderr when one of ``names`` cannot be imported."""
    missing = [name for name in names if importlib.util.find_spec(name) is None]
    if missing:
        prog = Path(sys.argv[0]).name or "python"
        sys.exit(f"{prog}: error: {', '.join(missing)} not importable by {sys.executable}; run the concept "
                 "scripts with the project's virtual environment (scripts/bootstrap, then "
                 "source .venv/bin/activate, or call .venv/bin/python)")
