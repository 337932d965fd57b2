"""RRT for the freeBody, the arm and the car-like robot (report sections 4.1 and 7).

LaValle, "Rapidly-exploring random trees: a new tool for path planning", TR 98-11, 1998.  The
search is the planning core's ``RRT`` (``robot_3r_planners.core.rrt``), whose iteration runs the
named steps

1. sample            q_rand uniform in the C-space, or the goal with probability ``--goal_bias``
2. nearest           q_nearest = argmin_v d(v, q_rand) in the robot's metric (wrapped angles)
3. steer             q_new = q_nearest moved toward q_rand by at most ``--step_size``
4. add               q_new joins the tree if the edge q_nearest -> q_new is free (checked at
                     ``--resolution``; for the arm the edge goes the short way round the torus)
5. try_connect_goal  q_new within ``--goal_rad`` of the goal, or a free straight edge to the goal
                     within one step, ends the search

and prints "Iteration i, nodes n, distance to goal d" as it goes.

The car (kinematic bicycle model, :class:`cs460.Car`) cannot move along straight C-space edges, so
:class:`CarRRT` replaces two steps of the core RRT and keeps the rest (sampling, nearest neighbour,
tree, termination, result):

3'. steer            forward-simulate the bicycle model from q_nearest for ``--step_size`` metres
                     with each of ``--controls`` steering angles in [-max, +max] (at ``--speed``; also
                     in reverse with ``--reverse``); keep the collision-free trajectory whose end is
                     nearest q_rand, or one that passes through the goal region (cut there)
5'. try_connect_goal the goal is reached when the rear axle is within ``--goal_rad`` of the goal
                     position AND the heading within ``--goal_heading_tol`` of the goal heading

Examples (from concepts/; both flag spellings work)::

    python rrt.py --robot freeBody --start 5 2.5 0 --goal 15 10 0 --goal_rad 0.1 --map Env3.txt
    python rrt.py --robot arm --start 0 0 --goal -1.8 -1.8 --goal_rad 0.1 --map Env4.txt
    python rrt.py -robot car -start 0 0 0 0 -goal 10 10 0 0 -goal_rad 0.5 -map Env1.txt
"""

from __future__ import annotations

import math
import sys

import cs460  # first: it checks the environment (project_env)
import numpy as np

from robot_3r_planners.core import RRT, RRTSettings



def make_planner(setup: cs460.Setup, seed: int, step_size: float | None = None, goal_bias: float = 0.05) -> RRT:
    """The core RRT configured for a freeBody or arm problem."""
    step = step_size or setup.robot.default_step_size
    return RRT(setup.problem, setup.primitives, rng=seed, expand_dist=step, use_goal_biased_sampling=goal_bias > 0,
               goal_sample_rate=goal_bias, goal_noise_sigma=0.0)


class CarRRT(RRT):
    """The core RRT with the steer and goal steps of a car (see the module docstring).

    ``trajectories[i]`` holds the simulated states (K, 4) of the motion from vertex i's parent to
    vertex i and ``controls[i]`` its (speed, steering, duration), so a path can be re-simulated and
    re-checked at any resolution.
    """

    name = "RRT (car)"

    def __init__(self, problem, primitives, car: cs460.Car, checker: cs460.CollisionChecker, *, rng=None,
                 step_length: float = 1.0, goal_bias: float = 0.05, controls: int = 7, reverse: bool = False,
                 heading_tolerance: float = 0.5, resolution: float = 0.05):
        # The car never joins two states by a straight edge: no start-goal shortcut, and the goal
        # tolerance is the only way into the goal (goal_connect_dist tiny).
        settings = RRTSettings(expand_dist=step_length, use_goal_biased_sampling=goal_bias > 0, goal_sample_rate=goal_bias,
                               goal_noise_sigma=0.0, goal_connect_dist=1e-12, connect_start_to_goal=False)
        super().__init__(problem, primitives, settings, rng=rng)
        self.car = car
        self.checker = checker
        self.heading_tolerance = float(heading_tolerance)
        steerings = np.linspace(-car.max_steering, car.max_steering, max(1, int(controls)))
        speeds = [car.speed, -car.speed] if reverse else [car.speed]
        self.control_set = np.array([(v, phi) for v in speeds for phi in steerings])
        self.duration = step_length / car.speed  # metres per extension / speed
        # States at most `resolution` metres apart along the arc, in whole steps of one extension.
        self.dt = self.duration / max(1, math.ceil(step_length / resolution - 1e-9))
        self.trajectories = {0: np.asarray(problem.start, dtype=float)[None, :]}
        self.controls = {}
        self._pending = None

    def in_goal(self, states) -> np.ndarray:
        """Position within goal_rad and heading within the tolerance (5')."""
        position_error, heading_error = self.car.position_heading_error(states, self.problem.goal)
        return (position_error <= self.problem.goal_tolerance) & (heading_error <= self.heading_tolerance)

    def steer(self, i_nearest: int, q_rand):
        """3': simulate every control from q_nearest, keep the best collision-free trajectory."""
        q_near = self.tree.state(i_nearest)
        trajectories = self.car.simulate(q_near, self.control_set[:, 0], self.control_set[:, 1], self.duration, self.dt)
        count, steps = trajectories.shape[:2]
        moving = trajectories[:, 1:].reshape(-1, 4)
        ok = self.primitives.motion_states_valid(moving).reshape(count, steps - 1)  # grown robot: the arcs between samples are covered
        # A trajectory is usable up to its first collision-free prefix that is the whole motion; one
        # entering the goal region is cut at the first goal state and preferred.
        free = ok.all(axis=1)
        goal_hit = self.in_goal(moving).reshape(count, steps - 1)
        # a prefix ending in the goal is acceptable if every state before it is free
        first_goal = np.where(goal_hit.any(axis=1), goal_hit.argmax(axis=1), steps)
        prefix_free = np.array([ok[c, : first_goal[c] + 1].all() if first_goal[c] < steps else False for c in range(count)])
        self._pending = None
        candidates = np.flatnonzero(prefix_free)
        if len(candidates):
            c = int(candidates[0])
            end = first_goal[c] + 1  # index in the trajectory (state 0 is q_near)
            self._pending = (trajectories[c, : end + 1], c, end * self.dt)
            return trajectories[c, end]
        candidates = np.flatnonzero(free)
        if len(candidates) == 0:
            return None
        ends = trajectories[candidates, -1]
        c = int(candidates[np.argmin(self.car.distance(ends, q_rand))])
        self._pending = (trajectories[c], c, self.duration)
        return trajectories[c, -1]

    def add(self, i_nearest: int, q_new) -> int:
        """4': the trajectory was checked in steer; add its end with the arc length as edge cost."""
        if q_new is None or self._pending is None:
            return -1
        trajectory, control, duration = self._pending
        speed, steering = self.control_set[control]
        cost = self.tree.cost[i_nearest] + abs(speed) * duration
        i_new = self.tree.add(q_new, i_nearest, cost)
        self.trajectories[i_new] = trajectory
        self.controls[i_new] = (float(speed), float(steering), float(duration))
        return i_new

    def try_connect_goal(self, i: int, max_distance=None) -> bool:
        """5': position and heading test only (a car cannot take a straight shortcut to the goal)."""
        if bool(self.in_goal(self.tree.state(i))[0]):
            self.goal_vertex, self.goal_edge = i, 0.0
            return True
        return False

    def path_trajectory(self, path_vertices) -> np.ndarray:
        """Concatenated simulated states along the tree path to the given vertices (for animation)."""
        pieces = [self.trajectories[path_vertices[0]]]
        for v in path_vertices[1:]:
            pieces.append(self.trajectories[v][1:])
        return np.concatenate(pieces)

    def path_vertices(self) -> list[int]:
        chain, v = [], self.goal_vertex
        while v != -1:
            chain.append(v)
            v = self.tree.parent[v]
        return chain[::-1]


def resimulate_path(planner: CarRRT, vertices, dt: float) -> np.ndarray:
    """Re-simulate the path's controls from the start at a time step ``dt`` (for re-checking)."""
    states = [np.asarray(planner.tree.state(vertices[0]), dtype=float)[None, :]]
    for v in vertices[1:]:
        speed, steering, duration = planner.controls[v]
        parent_state = planner.tree.state(planner.tree.parent[v])
        states.append(planner.car.simulate(parent_state, [speed], [steering], duration, dt)[0, 1:])
    return np.concatenate(states)


def main(argv=None) -> int:
    parser = cs460.make_parser(
        "rrt.py",
        "RRT for the freeBody, the arm or the car (bicycle model) on a map; prints progress (iteration, "
        "nodes, distance to goal), the path and its length; saves the tree (PNG) and the path animation "
        "(GIF) in the working directory.",
        "examples:\n"
        "  python rrt.py --robot freeBody --start 5 2.5 0 --goal 15 10 0 --goal_rad 0.1 --map Env3.txt\n"
        "  python rrt.py -robot arm -start 1.5 0 -goal 1.7 1 -goal_rad 0.1 -map Env3.txt\n"
        "  python rrt.py -robot car -start 0 0 0 0 -goal 10 10 0 0 -goal_rad 0.5 -map Env1.txt --max_steering 0.6\n"
        "exit status: 0 path found, 1 no path within the limits, 2 usage error",
    )
    cs460.add_problem_flags(parser)
    cs460.add_flag(parser, "max_iter", type=cs460.positive_int, default=5000, metavar="N", help="iteration limit (default 5000)")
    cs460.add_flag(parser, "time_limit", type=cs460.positive_float, default=60.0, metavar="S",
                   help="wall-clock limit in seconds (default 60)")
    cs460.add_flag(parser, "step_size", type=cs460.positive_float, default=None, metavar="ETA",
                   help="longest tree edge: freeBody 2.0 m, arm 0.5 rad, car metres driven per extension 1.0 (defaults)")
    cs460.add_flag(parser, "goal_bias", type=cs460.probability, default=0.05, metavar="P",
                   help="probability of sampling the goal (default 0.05)")
    cs460.add_flag(parser, "progress_every", type=cs460.nonnegative_int, default=50, metavar="N",
                   help="print progress every N iterations (0: never; default 50)")
    car = parser.add_argument_group("car-like robot")
    cs460.add_flag(car, "max_steering", type=cs460.positive_float, default=0.6, metavar="RAD",
                   help="maximum steering angle |phi| (default 0.6 rad, turning radius 0.58 m)")
    cs460.add_flag(car, "speed", type=cs460.positive_float, default=1.0, metavar="M_S", help="driving speed (default 1.0 m/s)")
    cs460.add_flag(car, "controls", type=cs460.positive_int, default=7, metavar="N",
                   help="steering angles tried per extension, evenly spaced in [-max, max] (default 7)")
    cs460.add_flag(car, "reverse", action="store_true", help="also try driving backwards")
    cs460.add_flag(car, "goal_heading_tol", type=cs460.positive_float, default=0.5, metavar="RAD",
                   help="heading tolerance of the goal test (default 0.5 rad)")
    args = parser.parse_args(cs460.normalise_argv(argv))
    cs460.use_backend(args.show)
    if args.max_steering >= math.pi / 2:
        parser.error(f"--max_steering must be below pi/2, got {args.max_steering:g}")

    robot = cs460.Car(max_steering=args.max_steering, speed=args.speed) if args.robot == "car" else None
    setup = cs460.setup_problem(parser, args, robot)
    if args.robot == "car":
        planner = CarRRT(setup.problem, setup.primitives, setup.robot, setup.checker, rng=args.seed,
                         step_length=args.step_size or setup.robot.default_step_size, goal_bias=args.goal_bias,
                         controls=args.controls, reverse=args.reverse, heading_tolerance=args.goal_heading_tol,
                         resolution=setup.resolution)
        # progress: the rear axle's distance to the goal position
        line = cs460.tree_progress(planner, setup.problem.goal,
                                   lambda states: setup.robot.position_heading_error(states, setup.problem.goal)[0])
    else:
        planner = make_planner(setup, args.seed, args.step_size, args.goal_bias)
        line = cs460.tree_progress(planner, setup.problem.goal)
    printer = cs460.ProgressPrinter(args.progress_every, line)
    result = planner.solve(cs460.termination_for(args.max_iter, args.time_limit, printer))
    status = cs460.report_result(setup, result, "RRT")
    if args.robot == "car":
        frames = planner.path_trajectory(planner.path_vertices()) if result.solved else None
        if result.solved:
            print(f"car: trajectory of {len(frames)} simulated states, {result.cost:.2f} m driven; final pose error "
                  f"{setup.robot.position_heading_error(frames[-1], setup.problem.goal)[0][0]:.3f} m, "
                  f"{setup.robot.position_heading_error(frames[-1], setup.problem.goal)[1][0]:.3f} rad")
        trajectories = [planner.trajectories[v] for v in range(1, len(planner.tree))]
        cs460.write_outputs(args, "rrt", setup, result, np.zeros((0, 2, 4)), trajectories=trajectories,
                            animation_frames=frames)
    else:
        cs460.write_outputs(args, "rrt", setup, result, cs460.tree_edges(planner.tree))
    return status


if __name__ == "__main__":
    from robot_3r_description import startup  # Ctrl+C and a closed pipe end quietly
    sys.exit(startup.run_main(lambda: main))
