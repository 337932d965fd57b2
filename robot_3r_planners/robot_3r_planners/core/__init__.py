"""Planning core: problems, primitives, termination conditions, results and the planners.

No ROS, no plotting: the nodes, benchmark and concept scripts import from here.
"""
from .anytime import AnytimeInformedRRTStar, AnytimeRRTStar, AnytimeSettings
from .informed import (InformedSampler, ellipsoid_centre, ellipsoid_transform, rotation_to_world_frame,
                       sample_unit_ball)
from .nearest import LinearNeighbors, kd_tree
from .planner import Planner, PlanningAttempts, default_range
from .prm import PRM, PRMSettings, PRMStar, prm_star_k
from .problem import (GoalRegion, PlanningProblem, Primitives, Space, euclidean_space, make_primitives,
                      se2_space, torus_space, unit_ball_volume)
from .result import PlanResult, Status, path_cost
from .rrt import RRT, RRTSettings
from .rrt_connect import RRTConnect, RRTConnectSettings
from .rrt_star import InformedRRTStar, RRTStar, RRTStarSettings, rrt_star_gamma, rrt_star_k, rrt_star_radius
from .simplify import PathSimplifier, SimplifyReport, simplify_path, simplify_result
from .termination import (SearchProgress, Termination, all_of, any_of, cost_threshold, exact_solution,
                          iteration_limit, never, time_limit)

__all__ = [
    "AnytimeInformedRRTStar", "AnytimeRRTStar", "AnytimeSettings",
    "InformedSampler", "ellipsoid_centre", "ellipsoid_transform", "rotation_to_world_frame", "sample_unit_ball",
    "LinearNeighbors", "kd_tree",
    "Planner", "PlanningAttempts", "default_range",
    "PRM", "PRMSettings", "PRMStar", "prm_star_k",
    "GoalRegion", "PlanningProblem", "Primitives", "Space", "euclidean_space", "make_primitives", "se2_space",
    "torus_space",
    "unit_ball_volume",
    "PlanResult", "Status", "path_cost",
    "RRT", "RRTSettings",
    "RRTConnect", "RRTConnectSettings",
    "PathSimplifier", "SimplifyReport", "simplify_path", "simplify_result",
    "InformedRRTStar", "RRTStar", "RRTStarSettings", "rrt_star_gamma", "rrt_star_k", "rrt_star_radius",
    "SearchProgress", "Termination", "all_of", "any_of", "cost_threshold", "exact_solution", "iteration_limit",
    "never", "time_limit",
]
