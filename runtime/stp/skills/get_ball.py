"""GetBall: approach the ball and capture it with the dribbler."""

from __future__ import annotations

from typing import Any, NamedTuple

from tactic_dsl.registry import Param, skill

from ...world.types import RobotAction
from ..context import Context
from .ball import _BEHIND, _FINAL, approach_ball
from .common import BALL_ACCEL, Point, _new, brake
from .pose import PI, PI0


class GetBallVars(NamedTuple):
    stage: int  # 0: going around the ball, 1: to the point behind it, 2: final approach
    pi: PI


_GETBALL_HELD = GetBallVars(_FINAL, PI0)


@skill("GetBall", params=[
    Param("speed", "speed", default="1.5 m/s", doc="approach speed"),
    Param("face", "point", default="opponent_goal", doc="approach the ball from the side opposite this point"),
])
class GetBall:
    """Approach the ball and capture it with the dribbler; done when the robot has the ball.

    The robot comes from behind the ball (the side opposite ``face``), going around it if needed and
    passing beside any robot in its way, and makes the last centimetres slowly with the dribbler on. A robot
    at the ball (holding it, or standing behind it) turns the approach just enough to keep clear of it:
    GetBall never pushes a robot off the ball. With the ball it stays put, dribbler on.
    """

    def enter(self, ctx: Context, args: dict[str, Any]) -> GetBallVars:
        return GetBallVars(_BEHIND, PI0)

    def tick(self, ctx: Context, args: dict[str, Any], v: GetBallVars) -> tuple[RobotAction, GetBallVars, bool]:
        return self.run(ctx, v, args["speed"], args["face"])

    def run(self, ctx: Context, v: GetBallVars, speed: float, face: Point) -> tuple[RobotAction, GetBallVars, bool]:
        if ctx.world.robots[ctx.me].has_ball:
            return brake(ctx, BALL_ACCEL, True), _GETBALL_HELD, False
        a, stage, pi = approach_ball(ctx, face, float(speed), v.stage, v.pi)
        return a, _new(GetBallVars, (stage, pi)), True
