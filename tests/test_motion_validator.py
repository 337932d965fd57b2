"""The motion-validator seam: Primitives ask their validator, Space.edges_states is the one discretiser.

The core's DiscreteMotionValidator, the 3R arm's RefinedMotionValidator and the CS460 world's
SATMotionValidator are installed at construction; nothing is set on the primitives afterwards.
"""
import dataclasses
import pathlib
import sys

import numpy as np
import pytest

from robot_3r_planners.arm_edges import RefinedMotionValidator
from robot_3r_planners.arm_problem import arm_primitives, make_arm_setup
from robot_3r_planners.bench import runner
from robot_3r_description.collision import ArmCollisionChecker, edge_configurations
from robot_3r_description.motion import densify_path
from robot_3r_planners.core import Primitives, euclidean_space, make_primitives, torus_space
from robot_3r_planners.core.problem import DiscreteMotionValidator, MotionValidator

CONCEPTS = pathlib.Path(__file__).resolve().parent.parent / "concepts"
if str(CONCEPTS) not in sys.path:
    sys.path.insert(0, str(CONCEPTS))

import cs460  # noqa: E402

FIELDS = {f.name for f in dataclasses.fields(Primitives)}


class Recorder(MotionValidator):
    """Accepts an edge when its end's first coordinate is below 0.5; remembers what it was handed."""

    def __init__(self):
        self.calls = []

    def motions_valid(self, primitives, starts, ends):
        self.calls.append((starts.shape, ends.shape))
        primitives.count_state_checks(2 * len(starts))
        return ends[:, 0] < 0.5


def test_primitives_hand_edges_to_their_validator():
    validator = Recorder()
    primitives = make_primitives(euclidean_space([-1, -1], [1, 1]), motion_validator=validator)
    assert primitives.motion_validator is validator
    assert primitives.is_motion_valid([0, 0], [0.4, 0]) and not primitives.is_motion_valid([0, 0], [0.6, 0])
    # one start against three ends is broadcast before the validator sees it
    np.testing.assert_array_equal(primitives.motions_valid([0, 0], [[0.1, 0], [0.7, 0], [0.2, 0]]),
                                  [True, False, True])
    assert validator.calls == [((1, 2), (1, 2)), ((1, 2), (1, 2)), ((3, 2), (3, 2))]
    assert primitives.motion_checks == 5 and primitives.state_checks == 10
    assert primitives.motions_valid(np.zeros((0, 2)), [0, 0]).shape == (0,)
    assert not primitives.path_valid([[0, 0], [0.2, 0], [0.9, 0]])
    with pytest.raises(TypeError, match="MotionValidator"):
        make_primitives(euclidean_space([0], [1]), motion_validator=lambda p, a, b: True)


def test_the_default_validator_checks_the_edges_states_of_the_space():
    space = torus_space(2)
    seen = []

    def valid_batch(states):
        seen.append(states.copy())
        return np.linalg.norm(states, axis=1) > 1.2

    primitives = make_primitives(space, valid_batch=valid_batch, resolution=0.05)
    assert isinstance(primitives.motion_validator, DiscreteMotionValidator)
    rng = np.random.default_rng(3)
    starts, ends = space.sample_many(rng, 40), space.sample_many(rng, 40)
    batched = primitives.motions_valid(starts, ends)
    states, counts = space.edges_states(starts, ends, 0.05)
    np.testing.assert_array_equal(seen[0], states)  # one checker call, the discretiser's states
    assert primitives.state_checks == counts.sum() and primitives.motion_checks == 40
    expected = [valid_batch(space.edge_states(a, b, 0.05)).all() for a, b in zip(starts, ends)]
    np.testing.assert_array_equal(batched, expected)
    assert 0 < batched.sum() < 40  # both answers occur
    np.testing.assert_array_equal([primitives.is_motion_valid(a, b) for a, b in zip(starts, ends)], batched)


def test_edges_states_steps_and_wrap():
    space = torus_space(2)
    a, b = np.array([3.0, 0.0]), np.array([-3.0, 0.0])  # the short way crosses ±π
    states, counts = space.edges_states(a, b, 0.1)
    assert counts.tolist() == [int(np.ceil((2 * np.pi - 6.0) / 0.1))]
    assert np.all(states >= -np.pi) and np.all(states < np.pi)
    np.testing.assert_allclose(states[-1], b)
    np.testing.assert_array_equal(space.edge_states(a, b, 0.1), states)
    # 0.3 / 0.1 is 3 steps, not 4 (the relative slack); a zero-length edge still has its end
    line = euclidean_space([-1, -1], [1, 1])
    assert line.edges_states([[0, 0], [0, 0]], [[0.3, 0], [0, 0]], 0.1)[1].tolist() == [3, 1]


def test_the_arm_and_the_cs460_discretisations_are_the_spaces():
    a, b = np.array([0.1, -0.2, 0.3]), np.array([0.9, 0.4, -1.0])
    space = euclidean_space([-3.14] * 3, [3.14] * 3)
    states, _ = space.edges_states(a, b, 0.1, "max")
    np.testing.assert_array_equal(edge_configurations(a, b, 0.1), np.vstack([a, states]))
    path = np.array([a, b, [0.0, 0.0, 0.0]])
    dense = densify_path(path, 0.05)
    np.testing.assert_array_equal(dense, np.vstack([path[:1], space.edges_states(path[:-1], path[1:], 0.05)[0]]))
    assert np.max(np.linalg.norm(np.diff(dense, axis=0), axis=1)) <= 0.05 + 1e-12
    robot = cs460.make_robot("arm")
    checker = cs460.CollisionChecker(robot, [])
    q1, q2 = np.array([3.0, 0.5]), np.array([-3.0, -0.5])
    inner, _ = robot.space.edges_states(q1, q2, 0.02)
    np.testing.assert_array_equal(checker.edge(q1, q2, 0.02), np.vstack([q1, inner]))
    np.testing.assert_array_equal(cs460.densify(robot, [q1, q2], 0.02), np.vstack([q1, inner]))


def test_arm_primitives_install_the_refined_validator_at_construction():
    checker = ArmCollisionChecker("dense", clearance=0.1)
    primitives = arm_primitives(checker, 0.1)
    assert isinstance(primitives.motion_validator, RefinedMotionValidator)
    assert set(vars(primitives)) == FIELDS  # nothing set on the dataclass besides its fields
    rng = np.random.default_rng(0)
    starts = primitives.space.sample_many(rng, 60)
    ends = starts + rng.normal(0.0, 0.4, starts.shape)
    before = checker.checks
    ok = primitives.motions_valid(starts, ends)
    assert primitives.state_checks == checker.checks - before > 2 * 60  # every refined configuration counted
    assert primitives.motion_checks == 60
    outside = ~primitives.inside(ends)
    assert outside.any() and not ok[outside].any()
    np.testing.assert_array_equal(ok[~outside], checker.motions_valid(starts[~outside], ends[~outside], 0.1))
    plain = arm_primitives(None, 0.1)
    assert isinstance(plain.motion_validator, DiscreteMotionValidator) and set(vars(plain)) == FIELDS


def test_cs460_primitives_bring_their_own_validator():
    robot = cs460.make_robot("freeBody")
    checker = cs460.CollisionChecker(robot, [cs460.Obstacle(10, 10, 0.3, 4, 1)])
    primitives = cs460.make_primitives(checker, robot.default_resolution)
    assert type(primitives) is Primitives and isinstance(primitives.motion_validator, cs460.SATMotionValidator)
    assert set(vars(primitives)) == FIELDS
    rng = np.random.default_rng(5)
    starts = robot.sample(rng, 80)
    ends = robot.canonical(starts + rng.normal(0.0, 2.0, starts.shape))
    before = checker.checks
    ok = primitives.motions_valid(starts, ends)
    assert primitives.state_checks == checker.checks - before == robot.space.edges_states(starts, ends, 0.05)[1].sum()
    np.testing.assert_array_equal(ok, checker.motions_valid(starts, ends, robot.default_resolution))
    assert 0 < ok.sum() < 80
    exact = checker.motions_valid(starts, ends, robot.default_resolution, conservative=False)
    assert np.all(exact[ok])
    # an edge 1 cm above the obstacle: its states are free, the grown footprint (2.9 cm) is not
    wall = cs460.CollisionChecker(robot, [cs460.Obstacle(10, 10, 0, 4, 1)])
    near = cs460.make_primitives(wall, robot.default_resolution)
    a, b = np.array([5.0, 10.66, 0.0]), np.array([15.0, 10.66, 0.0])
    assert wall.motions_valid(a, b, 0.05, conservative=False)[0] and wall.valid(near.edge_states(a, b)).all()
    assert not near.is_motion_valid(a, b)
    # states along a non-straight motion (the car's arcs) get the grown footprint too
    assert wall.valid([10.0, 10.66, 0.0])[0] and not near.motion_states_valid([[10.0, 10.66, 0.0]])[0]
    assert near.motion_states_valid([[5.0, 12.0, 0.0]]).all()


def test_no_setup_sets_attributes_on_the_primitives():
    setup = make_arm_setup("sparse", start=[0, 0, 0], goal="arm_ready")
    assert set(vars(setup.primitives)) == FIELDS
    spec = dataclasses.replace(runner.load_problem("lab_p1"), bounds=[[-1.0, -1.0, -1.0], [2.0, 2.0, 2.0]])
    bench = runner.build_setup(spec)
    assert set(vars(bench.primitives)) == FIELDS
    np.testing.assert_array_equal(bench.primitives.space.upper, [2.0, 2.0, 2.0])
    assert isinstance(bench.primitives.motion_validator, RefinedMotionValidator)
    assert not bench.primitives.is_motion_valid([0, 0, 0], [2.5, 0, 0])
