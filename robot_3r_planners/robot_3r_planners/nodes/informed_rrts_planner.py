"""informed_rrts_planner: the lab's Informed RRT* node (manual Exercise 1), node ``informed_rrt_star``.

Run (pip route, as the manual's ``ros2 run robot_3r_planners informed_rrts_planner ...``)::

    informed_rrts_planner --ros-args -p goal_config:="[1.51, 0.61, 1.41]" \\
        -p check_collision:=True -p show_ee_path:=True -p use_goal_sampling:=True

Informed RRT* (Gammell, Srinivasa & Barfoot, IROS 2014) is RRT* whose sampler changes once a path
of cost c_best exists: samples are then drawn directly from the ellipsoid of configurations that can
still lie on a shorter path (manual equations (3)-(5), implemented in
:mod:`robot_3r_planners.core.informed`)::

    c_min    = ||q_start - q_goal||                  (4)
    b        = sqrt(c_best^2 - c_min^2) / 2          (3)   semi-minor axes; semi-major a = c_best/2
    q_ellipse = R_align . L_scale . q_unit + q_centre (5)

What this node adds to the RRT* node (:mod:`robot_3r_planners.nodes.planner_node`):

* attempts are refinement rounds of ONE search: every attempt runs another ``rrts_max_iter``
  iterations on the same tree, so c_best (and the ellipsoid) carries over and the cost never grows;
  once c_best equals the lower bound c_min (the straight line, e.g. with ``connect_start_to_goal``)
  the remaining attempts are skipped, since none can improve it;
* defaults ``max_planning_attempts`` 10, ``rrts_search_until_max_iter`` true, ``stop_if_plan_found``
  false; ``use_goal_sampling`` is accepted as an alias of ``use_goal_biased_sampling`` (goal bias
  applies until the first path exists);
* the lab's lines: ``Informed sampling initialized: c_min=..., b=...``, ``Updated c_best: A -> B``,
  ``Current best Informed RRT* cost: X``, and after the last attempt the comparison block of the
  first RRT* solution and the final Informed RRT* solution; only then is the path published, with a
  magenta end-effector line.
"""

from __future__ import annotations

import sys

from robot_3r_planners.core.result import PlanResult
from robot_3r_planners.nodes.planner_node import (INFORMED_VARIANT, PlannerNode, PlanSession,
                                                  make_sampling_planner, run_planner_node)
from robot_3r_planners import params as planner_params
from robot_3r_planners.params import format_vector

DESCRIPTION = ("Informed RRT* joint-space path planner for the 3R arm (lab 5, Exercise 1): finds a "
               "path with RRT*, then refines it over max_planning_attempts rounds sampling only the "
               "informed ellipsoid, and publishes the final path. With connect_start_to_goal:=true "
               "a collision-free straight start-goal line is taken at once (it is optimal, so "
               "the refinement rounds end immediately). planning_preset:=auto: no tuning for any "
               "goal (RRT-Connect first path, simplified, Informed RRT* refinement in the ellipse "
               "of its cost until planning_time).")

RULE = "=" * 80
THIN_RULE = "-" * 80


class InformedRRTStarPlanner(PlannerNode):
    """The Informed RRT* planner node (node name ``informed_rrt_star``)."""

    def __init__(self, **node_kwargs):
        super().__init__(INFORMED_VARIANT, **node_kwargs)

    def make_planner(self, session: PlanSession):
        """One Informed RRT* search for the whole session: later attempts continue it."""
        if session.planner is None:
            session.planner = make_sampling_planner(session.start, session.goal, self.robot.lower,
                                            self.robot.upper, session.primitives, session.params,
                                            session.rng, informed=True,
                                            goal_region=session.goal_region)
        return session.planner

    def on_attempt_solved(self, session: PlanSession, result: PlanResult, improved: bool) -> None:
        log = self.get_logger()
        informed = session.planner.informed
        if session.first is result:
            log.info(f"Found a path on attempt {session.attempt}!")
            log.info(f"Informed sampling initialized: c_min={informed.c_min:.3f}, "
                     f"b={informed.b:.3f}")
        elif improved:
            previous = session.results[-2].cost if len(session.results) > 1 else result.cost
            if f"{previous:.3f}" != f"{result.cost:.3f}":  # gains below the printed precision
                log.info(f"Updated c_best: {previous:.3f} -> {result.cost:.3f}")
        if session.attempt < session.max_attempts and not session.params.stop_if_plan_found:
            log.info(f"Current best Informed RRT* cost: {result.cost:.3f}")

    def on_session_complete(self, session: PlanSession) -> None:
        log = self.get_logger()
        first_path, first_cost = session.first_path, session.first.cost
        final = session.best
        # auto preset: the first path is RRT-Connect's (core.anytime); lab: the first RRT* tree's
        first = "RRT-Connect" if session.params.planning_preset == planner_params.AUTO else "RRT*"
        log.info(RULE)
        log.info("PLANNING COMPLETE - SOLUTION COMPARISON")
        log.info(RULE)
        log.info(f"First {first} solution cost: {first_cost:.3f}")
        log.info(f"First {first} waypoint count: ({len(first_path)}):")
        log.info(THIN_RULE)
        log.info(f"Final Informed RRT* solution cost: {final.cost:.3f} "
                 f"(improvement: {first_cost - final.cost:.3f})")
        log.info(f"Final Informed RRT* waypoint count: ({len(final.path)}):")
        for i, q in enumerate(final.path):
            log.info(f"  [{i}] {format_vector(q, 3)}")
        log.info(RULE)
        log.info(f"Publishing final path with {len(final.path)} waypoints")
        self.publish_path(final.path, session.best_stamp)

    def on_stop_for_failure(self, session: PlanSession, permanent: bool) -> None:
        """The lab's closing line, said only when it is true (several attempts failed)."""
        if not permanent and session.attempt > 1:
            self.get_logger().error("Scheduling node shutdown due to repeated planning failures.")


def main(args=None) -> int:
    return run_planner_node(InformedRRTStarPlanner, INFORMED_VARIANT, DESCRIPTION, args)


if __name__ == "__main__":
    sys.exit(main())
