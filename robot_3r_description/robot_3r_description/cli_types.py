"""The argparse ``type=`` validators of every robot_3r command line, in one place.

argparse calls ``type(text)`` for each value; an ``ArgumentTypeError`` becomes the one-line usage
error ``prog: error: argument --x: <message>`` with exit status 2 (never a traceback). The standard
validators below all say what was expected and echo what was typed, e.g.
``argument --seed: expected an integer >= 0, got '-1'``; :func:`checked` builds a validator with
other wording where a program's messages are part of its documented behaviour.

Angles go through the project's safe expression parser (:mod:`robot_3r_description.expr`), never
``eval``. Floats must be finite: ``nan`` and ``inf`` are not a time budget or a step size.
"""
from __future__ import annotations

import argparse
import math
import sys
from typing import Any, Callable, Optional

from robot_3r_description.expr import angle_type

__all__ = ["OneLineArgumentParser", "checked", "positive_int", "nonnegative_int", "seed", "int_at_least", "positive_float",
           "nonnegative_float", "finite_float", "probability", "boolean", "angle", "angle_type"]


class OneLineArgumentParser(argparse.ArgumentParser):
    """argparse whose usage errors are the one line ``prog: error: message`` (exit status 2), without
    the usage block above it: the line says what is wrong, ``--help`` says the rest."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")

    def print_help(self, file=None):
        # argparse's own print_help swallows OSError: a --help longer than the stdout buffer into a
        # closed pipe then ended with status 0 instead of the start-up guard's 141 (SIGPIPE).
        (file or sys.stdout).write(self.format_help())


def checked(convert: Callable[[str], Any], accept: Callable[[Any], bool], rejected: str,
            unparsable: Optional[str] = None, name: Optional[str] = None) -> Callable[[str], Any]:
    """An argparse type: ``convert(text)``, then ``accept(value)`` must hold.

    ``rejected`` (a value out of range) and ``unparsable`` (``convert`` raised ValueError; default
    ``rejected``) are format templates with the fields ``text`` (as typed) and ``value``.
    ``name`` is what argparse calls the type in its own messages.
    """
    def parse(text: str):
        try:
            value = convert(text)
        except (TypeError, ValueError):
            raise argparse.ArgumentTypeError((unparsable or rejected).format(text=text, value=None)) from None
        if not accept(value):
            raise argparse.ArgumentTypeError(rejected.format(text=text, value=value))
        return value

    parse.__name__ = name or str(getattr(convert, "__name__", "value"))
    return parse


def _finite(value: float) -> bool:
    return math.isfinite(value)


def int_at_least(minimum: int, maximum: Optional[int] = None) -> Callable[[str], int]:
    """An integer in [minimum, maximum]; an upper bound keeps a typo such as ``--M 100000000`` from
    asking numpy for petabytes instead of giving a usage error."""
    if maximum is None:
        wanted = "a positive integer" if minimum == 1 else f"an integer >= {minimum}"
        return checked(int, lambda v: v >= minimum, f"expected {wanted}, got {{text!r}}",
                       name=f"integer >= {minimum}")
    return checked(int, lambda v: minimum <= v <= maximum,
                   f"expected an integer in [{minimum}, {maximum}], got {{text!r}}",
                   name=f"integer in [{minimum}, {maximum}]")


#: counts: iterations, samples, trials, frames
positive_int = int_at_least(1)
#: counts where 0 means "none" or "off"
nonnegative_int = int_at_least(0)
#: random seeds (numpy's generators refuse negative ones)
seed = nonnegative_int

positive_float = checked(float, lambda v: _finite(v) and v > 0, "expected a positive number, got {text!r}",
                         name="positive number")
nonnegative_float = checked(float, lambda v: _finite(v) and v >= 0, "expected a number >= 0, got {text!r}",
                            name="number >= 0")
finite_float = checked(float, _finite, "expected a finite number, got {text!r}",
                       "expected a number, got {text!r}", name="number")
probability = checked(float, lambda v: 0.0 <= v <= 1.0, "expected a number in [0, 1], got {text!r}",
                      name="probability")

_TRUE = ("true", "t", "yes", "y", "1", "on")
_FALSE = ("false", "f", "no", "n", "0", "off")


def boolean(text) -> bool:
    """'true'/'false' (also t/f, 1/0, yes/no, y/n, on/off), case-insensitive, as ROS and the lab write them."""
    if isinstance(text, bool):
        return text
    value = str(text).strip().lower()
    if value in _TRUE:
        return True
    if value in _FALSE:
        return False
    raise argparse.ArgumentTypeError(f"expected true or false, got {text!r}")


#: a joint angle in radians as an expression (``pi/2``, ``-np.pi/6``, ``1.51``); safe parser, no eval
angle = angle_type
