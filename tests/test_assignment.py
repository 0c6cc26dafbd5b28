"""Role assignment by the Hungarian method (runtime/stp/assignment.py): the same assignment as the permutation
search it replaced, ties included; hysteresis; fewer robots than roles in a playbook's play."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from runtime.stp.assignment import assign, brute_force, choose_roles
from runtime.stp.registry import default_registry
from runtime.world.types import BallState, RobotId, RobotState, WorldState
from tactic_dsl import compile_source

coords = st.integers(-3, 3).map(float) | st.floats(-4.5, 4.5, allow_nan=False)


@st.composite
def problems(draw: st.DrawFn) -> np.ndarray:
    """Distances from 1-6 robots to at most as many roles' anchors; small integer grids give exact ties."""
    n_robots = draw(st.integers(1, 6))
    n_roles = draw(st.integers(1, n_robots))
    robots = [(draw(coords), draw(coords)) for _ in range(n_robots)]
    shared = draw(st.booleans())  # several roles at one anchor (the ball)
    first = (draw(coords), draw(coords))
    anchors = [first if shared and draw(st.booleans()) else (draw(coords), draw(coords)) for _ in range(n_roles)]
    return np.array([[math.hypot(rx - ax, ry - ay) for rx, ry in robots] for ax, ay in anchors])


@settings(max_examples=300, deadline=None)
@given(problems())
def test_the_assignment_is_the_permutation_search_s_for_up_to_six_robots(cost: np.ndarray) -> None:
    got, want = assign(cost), brute_force(cost)
    total = sum(cost[i, j] for i, j in enumerate(got))
    assert round(total, 9) == round(sum(cost[i, j] for i, j in enumerate(want)), 9)
    assert got == want  # the same robots too: ties go the same way (earlier roles get the nearer robots)


def test_eleven_robots_get_eleven_distinct_roles_at_least_total_cost() -> None:
    rng = np.random.default_rng(3)
    robots, anchors = rng.uniform(-4, 4, (11, 2)), rng.uniform(-4, 4, (11, 2))
    cost = np.hypot(robots[None, :, 0] - anchors[:, None, 0], robots[None, :, 1] - anchors[:, None, 1])
    got = assign(cost)
    assert sorted(got) == list(range(11))
    # no swap of two roles' robots lowers the total (2-opt optimality of the least total)
    for i in range(11):
        for k in range(i + 1, 11):
            assert cost[i, got[i]] + cost[k, got[k]] <= cost[i, got[k]] + cost[k, got[i]] + 1e-9


def test_hysteresis_keeps_a_role_s_robot_for_a_small_gain() -> None:
    # role 0 was on robot 1; robot 0 is now 0.2 m nearer: with 0.5 m of stickiness the role stays
    cost = [[1.0, 1.2], [3.0, 3.0]]
    assert assign(cost) == [0, 1]
    assert assign(cost, keep={0: 1}, stickiness=0.5) == [1, 0]
    assert assign(cost, keep={0: 1}, stickiness=0.1) == [0, 1]


SOURCE = """
tactic hold(spot: point = (0 m, 0 m)) {
  start go
  state go = GoTo(target = spot) { when done -> go }
}
play trio() {
  role first = hold(spot = (1 m, 0 m))
  role second = hold(spot = (-1 m, 0 m))
  role third = hold(spot = (0 m, 2 m))
}
"""


def _world(*xy: tuple[float, float]) -> WorldState:
    robots = {RobotId("blue", i): RobotState(x, y, 0.0, 0.0, 0.0, 0.0, False) for i, (x, y) in enumerate(xy)}
    return WorldState(0.0, BallState(0.0, 0.0, 0.0, 0.0, 0.0), robots)


def test_choose_roles_with_a_robot_missing_leaves_the_last_role_empty_in_a_partial_assignment() -> None:
    lib = compile_source(SOURCE)
    play, reg = lib.plays["trio"], default_registry()
    world = _world((1.1, 0.0), (-0.9, 0.0))
    robots = sorted(world.robots)
    chosen = choose_roles(play, {}, robots, world, reg, partial=True)
    assert chosen == {"first": RobotId("blue", 0), "second": RobotId("blue", 1)}
    full = _world((1.1, 0.0), (-0.9, 0.0), (0.0, 1.8))
    assert choose_roles(play, {}, sorted(full.robots), full, reg)["third"] == RobotId("blue", 2)
