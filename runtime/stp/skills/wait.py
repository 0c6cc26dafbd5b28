"""Wait: stand still facing the ball for a duration."""

from __future__ import annotations

from typing import Any, NamedTuple

from tactic_dsl.registry import Param, skill

from ...world.types import RobotAction
from ..context import Context
from .common import BALL_ACCEL, TURN_RATE, Point, _heading_to, _new, brake
from .pose import PI, PI0, pose_control


class HoldVars(NamedTuple):
    home: Point
    pi: PI


@skill("Wait", params=[Param("duration", "duration", default="1 s", doc="how long")])
class Wait:
    """Stand still (facing the ball) for a duration; done afterwards.

    The robot holds the spot where the state was entered (PI position control) and turns to face the ball.
    """

    def enter(self, ctx: Context, args: dict[str, Any]) -> HoldVars:
        r = ctx.robot
        return HoldVars((r.x, r.y), PI0)

    def tick(self, ctx: Context, args: dict[str, Any], v: HoldVars) -> tuple[RobotAction, HoldVars, bool]:
        return self.run(ctx, v, args["duration"])

    def run(self, ctx: Context, v: HoldVars, duration: float) -> tuple[RobotAction, HoldVars, bool]:
        r = ctx.world.robots[ctx.me]
        b = ctx.world.ball
        heading = _heading_to(r.x, r.y, b.x, b.y, r.theta)
        if r.has_ball:  # keep it: no turning on the spot with the ball
            return brake(ctx, BALL_ACCEL, True), v, ctx.elapsed < float(duration) - 1e-9
        vx, vy, w, pi = pose_control(ctx, v.home[0], v.home[1], heading, 1.0, TURN_RATE, v.pi)
        return (_new(RobotAction, (vx, vy, w, "field", 0.0, False, False)), _new(HoldVars, (v.home, pi)),
                ctx.elapsed < float(duration) - 1e-9)
