"""The parameter table of a ROS node: one row per parameter, read twice.

A node declares its parameters from the table (:func:`declare_parameters`: each row becomes
``declare_parameter(name, default, descriptor)``, so ``ros2 param describe`` prints the row's
description and rclpy enforces its range), and its ``--help`` is generated from the same rows
(:func:`parameter_help`). A description therefore cannot drift from what ``--help`` says.

rcl_interfaces is imported only when a descriptor is built, so the table itself (and ``--help``)
needs no ROS installation.
"""
from __future__ import annotations

import textwrap
from dataclasses import dataclass
from typing import Any, Sequence

__all__ = ["ParamSpec", "declare_parameters", "parameter_help", "format_default"]


@dataclass(frozen=True)
class ParamSpec:
    """One declared parameter: name, default, description and optional constraints.

    ``default`` fixes the ROS type (bool, int, float, str or a list; None with ``dynamic_typing``:
    unset, any type). ``low``/``high`` become an IntegerRange or FloatingPointRange in the
    descriptor (both ends allowed), which rclpy enforces on every set; ``choices`` are quoted in
    ``additional_constraints`` (the node checks them); ``constraints`` is further text for it.
    """

    name: str
    default: Any
    description: str
    low: float | int | None = None
    high: float | int | None = None
    choices: tuple[str, ...] = ()
    constraints: str = ""
    read_only: bool = False
    dynamic_typing: bool = False

    @property
    def kind(self) -> type:
        """Python type of the value (bool before int: bool is a subclass of int)."""
        for kind in (bool, int, float, str):
            if isinstance(self.default, kind):
                return kind
        return list

    def constraint_text(self) -> str:
        text = self.constraints
        if self.choices:
            text = (text + " " if text else "") + "One of: " + ", ".join(self.choices) + "."
        return text

    def descriptor(self):
        """The rcl_interfaces/ParameterDescriptor of this row."""
        from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

        descriptor = ParameterDescriptor(description=self.description,
                                         additional_constraints=self.constraint_text(),
                                         read_only=self.read_only, dynamic_typing=self.dynamic_typing)
        if self.low is not None and self.high is not None:
            if self.kind is int:
                descriptor.integer_range = [IntegerRange(
                    from_value=int(self.low), to_value=int(self.high), step=1)]
            elif self.kind is float:
                descriptor.floating_point_range = [FloatingPointRange(
                    from_value=float(self.low), to_value=float(self.high), step=0.0)]
        return descriptor


def declare_parameters(node, specs: Sequence[ParamSpec]) -> dict[str, Any]:
    """Declare every row on ``node`` (in table order); {name: value} after the overrides."""
    return {spec.name: node.declare_parameter(spec.name, spec.default, spec.descriptor()).value
            for spec in specs}


def format_default(value: Any) -> str:
    """A default as one types it after ``-p name:=``: ``true``, ``0.3``, ``[0.0, 0.0, 0.0]``."""
    if value is None:
        return "unset"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, str):
        return repr(value) if value == "" else value
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(format_default(v) for v in value) + "]"
    return str(value)


def parameter_help(specs: Sequence[ParamSpec], width: int = 100) -> str:
    """The ``--help`` block of a parameter table: ``name (default X)`` and the description,
    its range and its constraints, wrapped at spaces only (never inside ``time-optimal`` or
    ``--ros-args``)."""
    lines = ["ROS parameters (name, default; set with --ros-args -p NAME:=VALUE):"]
    for spec in specs:
        lines.append(f"  {spec.name} (default {format_default(spec.default)})")
        text = " ".join(spec.description.split())
        if text and text[-1] not in ".!?":
            text += "."
        if spec.low is not None and spec.high is not None:
            text += f" Range: [{spec.low}, {spec.high}]."
        if spec.constraint_text():
            text += " " + " ".join(spec.constraint_text().split())
        lines.append(textwrap.fill(text, width=width, initial_indent="      ",
                                   subsequent_indent="      ", break_on_hyphens=False))
    return "\n".join(lines)
