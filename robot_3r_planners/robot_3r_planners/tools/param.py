"""robot_3r_param: list, get, describe, dump and set the parameters of a running node.

A stand-in for ``ros2 param`` where ros2cli is not installed (the pip route): it talks to the node's
standard parameter services through rclpy's ``AsyncParameterClient``, so it works against any ROS 2
node, and prints what ``ros2 param`` prints::

    robot_3r_param describe /sampling_based_planner rrts_expand_dist
    Parameter name: rrts_expand_dist
      Type: double
      Description: Maximum distance (in radians) between nodes in the RRT* tree.
    ...

``list``, ``get``, ``describe`` and ``dump`` ask again every 2 s while no answer came (Fast DDS can
drop the reply to a node's first requests, see :func:`robot_3r_description.node_main.answer_of`);
``set`` asks once.

Exit codes: 0 success, 1 node not found / parameter not declared / set refused / timeout,
2 bad command line, 130 Ctrl+C, 141 output cut off by a closed pipe (``robot_3r_param list /n | head``).
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Sequence

import yaml

from robot_3r_description.cli_types import OneLineArgumentParser, positive_float
from robot_3r_description.node_main import RESEND_PERIOD, answer_of, init_ros, split_ros_args

EXAMPLES = """\
examples:
  robot_3r_param list /sampling_based_planner
  robot_3r_param get /sampling_based_planner rrts_expand_dist
  robot_3r_param describe /sampling_based_planner rrts_expand_dist
  robot_3r_param dump /informed_rrt_star > informed.yaml
  robot_3r_param set /sampling_based_planner goal_config "[1.0, 0.5, 1.2]"

The same as `ros2 param <verb> ...` in a ROS 2 install. Values for `set` are read as YAML, like
ros2cli does: 1 is an integer, 1.0 a double, [1.0, 0.5] a double array, true a boolean.
Trailing `--ros-args ...` are passed to rclpy (e.g. --ros-args -r __ns:=/robot).
"""

# ParameterType values → the words `ros2 param` uses.
_TYPE_NAMES = {
    0: "not set", 1: "boolean", 2: "integer", 3: "double", 4: "string", 5: "byte array",
    6: "boolean array", 7: "integer array", 8: "double array", 9: "string array",
}
_GET_WORDS = {
    1: "Boolean value is:", 2: "Integer value is:", 3: "Double value is:", 4: "String value is:",
    5: "Byte values are:", 6: "Boolean values are:", 7: "Integer values are:",
    8: "Double values are:", 9: "String values are:",
}


class ToolError(Exception):
    """A failure to report on one line with exit code 1."""


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineArgumentParser(
        prog="robot_3r_param",
        description="List, get, describe, dump or set the parameters of a running ROS 2 node "
                    "(a stand-in for `ros2 param` without ros2cli).",
        epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--timeout", type=positive_float, default=5.0, metavar="SECONDS",
                        help="how long to wait for the node's parameter services and for each "
                             "answer (default 5)")
    verbs = parser.add_subparsers(dest="verb", required=True, metavar="VERB")
    node_help = "name of the node, e.g. /sampling_based_planner (leading / optional)"

    p = verbs.add_parser("list", help="names of all declared parameters")
    p.add_argument("node", help=node_help)
    p = verbs.add_parser("get", help="value of one parameter")
    p.add_argument("node", help=node_help)
    p.add_argument("name", help="parameter name")
    p = verbs.add_parser("describe", help="type, description and constraints of parameters")
    p.add_argument("node", help=node_help)
    p.add_argument("names", nargs="+", help="parameter names")
    p = verbs.add_parser("dump", help="all parameters as a ROS 2 parameter YAML file (stdout)")
    p.add_argument("node", help=node_help)
    p = verbs.add_parser("set", help="set one parameter (value read as YAML)")
    p.add_argument("node", help=node_help)
    p.add_argument("name", help="parameter name")
    p.add_argument("value", help="new value, e.g. 0.5, true, \"[1.0, 0.5, 1.2]\"")
    return parser


def absolute_node_name(name: str) -> str:
    return name if name.startswith("/") else "/" + name


def format_descriptor(descriptor) -> str:
    """The text ``ros2 param describe`` prints for one ParameterDescriptor."""
    lines = [f"Parameter name: {descriptor.name}",
             f"  Type: {_TYPE_NAMES.get(descriptor.type, str(descriptor.type))}"]
    if descriptor.description:
        lines.append(f"  Description: {descriptor.description}")
    lines.append("  Constraints:")
    if descriptor.read_only:
        lines.append("    Read only: true")
    ranges = list(descriptor.floating_point_range) + list(descriptor.integer_range)
    if ranges:
        lines.append(f"    Min value: {ranges[0].from_value}")
        lines.append(f"    Max value: {ranges[0].to_value}")
        if ranges[0].step:
            lines.append(f"    Step: {ranges[0].step}")
    if descriptor.additional_constraints:
        lines.append(f"    Additional constraints: {descriptor.additional_constraints}")
    return "\n".join(lines)


def _python_value(value_msg):
    from rclpy.parameter import parameter_value_to_python
    value = parameter_value_to_python(value_msg)
    if not isinstance(value, (bool, int, float, str)) and value is not None:
        value = list(value)
    return value


class ParamTool:
    """One short-lived hidden node with a parameter client for the remote node."""

    def __init__(self, remote: str, timeout: float):
        import rclpy
        from rclpy.parameter_client import AsyncParameterClient
        self._rclpy = rclpy
        self.remote = absolute_node_name(remote)
        self.timeout = timeout
        from rclpy.exceptions import InvalidServiceNameException
        self.node = rclpy.create_node(f"_robot_3r_param_{os.getpid()}")
        try:
            self.client = AsyncParameterClient(self.node, self.remote)
        except InvalidServiceNameException:
            self.node.destroy_node()
            raise ToolError(f"invalid node name {remote!r}: use letters, digits, '_' and '/' "
                            "(e.g. /sampling_based_planner)") from None

    def close(self) -> None:
        self.node.destroy_node()

    def _wait(self, send, what: str, resend: bool = True):
        """The answer to ``send()``; a read-only request (``resend``) is sent again while none came."""
        future = answer_of(send, lambda t: self._rclpy.spin_once(self.node, timeout_sec=t), self.timeout,
                           RESEND_PERIOD if resend else self.timeout)
        if future is None:
            raise ToolError(f"timed out after {self.timeout:g} s waiting for {what} from "
                            f"{self.remote}")
        if future.exception() is not None:
            raise ToolError(f"{what} from {self.remote} failed: {future.exception()}")
        return future.result()

    def connect(self) -> None:
        if not self.client.wait_for_services(timeout_sec=self.timeout):
            raise ToolError(f"Node not found: {self.remote} (no parameter services after "
                            f"{self.timeout:g} s; is it running on this ROS_DOMAIN_ID?)")

    def names(self) -> list[str]:
        return sorted(self._wait(self.client.list_parameters, "the parameter list").result.names)

    def _require(self, names: Sequence[str]) -> None:
        declared = set(self.names())
        unknown = [n for n in names if n not in declared]
        if unknown:
            raise ToolError(f"Parameter not declared on {self.remote}: {', '.join(unknown)}")

    def values(self, names: Sequence[str]) -> list:
        self._require(names)
        response = self._wait(lambda: self.client.get_parameters(list(names)), "parameter values")
        return list(response.values)

    def describe(self, names: Sequence[str]) -> list:
        self._require(names)
        response = self._wait(lambda: self.client.describe_parameters(list(names)),
                              "parameter descriptions")
        return list(response.descriptors)

    def set(self, name: str, text: str):
        from rcl_interfaces.msg import Parameter as ParameterMsg
        from rclpy.parameter import get_parameter_value
        self._require([name])
        message = ParameterMsg(name=name, value=get_parameter_value(text))
        response = self._wait(lambda: self.client.set_parameters([message]), "the set result",
                              resend=False)
        return response.results[0]


def run(args: argparse.Namespace) -> int:
    tool = ParamTool(args.node, args.timeout)
    try:
        tool.connect()
        if args.verb == "list":
            for name in tool.names():
                print(f"  {name}")
        elif args.verb == "get":
            value = tool.values([args.name])[0]
            print(_GET_WORDS.get(value.type, "Value is:"), _python_value(value))
        elif args.verb == "describe":
            for descriptor in tool.describe(args.names):
                print(format_descriptor(descriptor))
        elif args.verb == "dump":
            names = tool.names()
            values = tool.values(names)
            params = {name: _python_value(v) for name, v in zip(names, values)}
            print(yaml.safe_dump({tool.remote: {"ros__parameters": params}},
                                 default_flow_style=False, sort_keys=True), end="")
        elif args.verb == "set":
            result = tool.set(args.name, args.value)
            if not result.successful:
                reason = f": {result.reason}" if result.reason else ""
                print(f"Setting parameter failed{reason}", file=sys.stderr)
                return 1
            print("Set parameter successful")
        return 0
    finally:
        tool.close()


def main(argv: Sequence[str] | None = None) -> int:
    """``argv``: the command line after the program name (default ``sys.argv[1:]``)."""
    ours, ros = split_ros_args(list(sys.argv[1:] if argv is None else argv))
    args = build_parser().parse_args(ours)
    import rclpy

    # No signal take-over: Ctrl+C is a plain KeyboardInterrupt (from the start-up guard) that
    # ends the running wait; exit status 130 as for any interrupted tool.
    init_ros("robot_3r_param", ros, take_signals=False)
    try:
        return run(args)
    except ToolError as exc:
        print(f"robot_3r_param: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    finally:
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
