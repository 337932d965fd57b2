"""The CS460 planar world (course assignment 2): maps, SAT geometry, robots, collision checking.

The planners (PRM, RRT, RRT*) come from :mod:`robot_3r_planners.core`; this package is the world they
plan in, one idea a module:

* :mod:`.world` the 20 m x 20 m square, rotated-rectangle obstacles, map files (the shipped
  ``maps/Env1.txt`` .. ``Env5.txt``);
* :mod:`.sat` the Separating Axis Theorem, per pair and batched;
* :mod:`.robots` freeBody, the 2-link arm and the car (C-space, metric, footprint);
* :mod:`.checker` the batched collision checker, its conservative motion validator and the path
  metrics;
* :mod:`.problems` the report's problems and :func:`build_problem`, used by the concept scripts
  (``concepts/*.py``) and the benchmark's ``kind: cs460`` problems.

Plotting and the scripts' command lines live with the scripts (``concepts/cs460.py``).
"""

from .checker import (CollisionChecker, SATMotionValidator, densify, edge_margin, make_primitives, path_is_valid,
                      path_length)
from .problems import COMPARISON_PROBLEMS, REPORT_PLANNER_COMMANDS, Problem, Setup, build_problem, format_config, parse_problem
from .robots import (ANGLE_WEIGHT, ARM_BASE, ARM_LINK_LENGTHS, ARM_LINK_WIDTH, BODY_SIZE, CAR_REAR_OVERHANG, CAR_WHEELBASE,
                     CONFIG_LABELS, ROBOT_NAMES, Arm, Car, FreeBody, Robot, make_robot, wrap_angle)
from .sat import ObstacleSet, boxes_overlap, edge_normals, polygons_overlap, project, separated
from .world import (ASCII_NUMBER, MAPS_DIR, MAX_MAP_OBSTACLES, MAX_TEXT_FILE_BYTES, WORLD_SIZE, MapFormatError, Obstacle,
                    parse_obstacle_line, rectangle_corners, resolve_map, scene_from_file, scene_to_file)

__all__ = [
    "ANGLE_WEIGHT", "ARM_BASE", "ARM_LINK_LENGTHS", "ARM_LINK_WIDTH", "ASCII_NUMBER", "BODY_SIZE", "CAR_REAR_OVERHANG",
    "CAR_WHEELBASE", "COMPARISON_PROBLEMS", "CONFIG_LABELS", "MAPS_DIR", "MAX_MAP_OBSTACLES", "MAX_TEXT_FILE_BYTES",
    "REPORT_PLANNER_COMMANDS", "ROBOT_NAMES", "WORLD_SIZE", "Arm", "Car", "CollisionChecker", "FreeBody", "MapFormatError",
    "Obstacle", "ObstacleSet", "Problem", "Robot", "SATMotionValidator", "Setup", "boxes_overlap", "build_problem",
    "densify", "edge_margin", "edge_normals", "format_config", "make_primitives", "make_robot", "parse_obstacle_line",
    "parse_problem", "path_is_valid", "path_length", "polygons_overlap", "project", "rectangle_corners", "resolve_map",
    "scene_from_file", "scene_to_file", "separated", "wrap_angle",
]
