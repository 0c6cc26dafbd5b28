"""World functions that tactics rely on for shots at goal: ball_toward and ball_crossing."""

from __future__ import annotations

import pytest

from runtime.stp.context import Context
from runtime.stp.predicates import ball_crossing, ball_toward
from runtime.world.field import Field
from runtime.world.types import BallState, RobotId, RobotState, WorldState

FIELD = Field.division("B")
REG = FIELD.regions
ME = RobotId("blue", 0)


def ctx(x: float, y: float, vx: float, vy: float) -> Context:
    ws = WorldState(0.0, BallState(x, y, vx, vy), {ME: RobotState(-4.3, 0.0, 0.0)})
    return Context(ws, FIELD, REG, ME)


@pytest.mark.parametrize("ball,expected", [
    ((-2.0, 0.0, -3.0, 0.0), True),  # straight at our goal
    ((-2.0, 0.0, 3.0, 0.0), False),  # away from it
    ((-2.0, 1.5, -3.0, -1.2), True),  # angled into the mouth
    ((-2.0, 1.5, -3.0, 0.0), False),  # passes wide of the post
    ((-2.0, 0.0, -0.1, 0.0), False),  # too slow
])
def test_ball_toward_own_goal(ball, expected):
    assert ball_toward(ctx(*ball), REG["own_goal"], 0.1, 0.3) is expected


def test_ball_crossing_is_where_the_path_meets_the_goal_line():
    x, y = ball_crossing(ctx(-2.5, 1.0, -2.5, -1.0), REG["own_goal_mouth"])
    assert x == pytest.approx(-4.5)
    assert y == pytest.approx(0.2)


def test_ball_crossing_clamps_to_the_segment_and_falls_back_to_its_centre():
    _, y = ball_crossing(ctx(-2.5, 2.0, -2.0, 0.5), REG["own_goal_mouth"])
    assert y == pytest.approx(0.5)  # the path meets the line above the post: clamped to the post
    assert ball_crossing(ctx(-2.5, 0.3, 2.0, 0.0), REG["own_goal_mouth"]) == REG["own_goal_mouth"].anchor
