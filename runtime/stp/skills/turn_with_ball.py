"""TurnWithBall: pivot about the ball until facing a target (``aim_with_ball``, also Kick's aim)."""

from __future__ import annotations

import math
from typing import Any

from tactic_dsl.registry import Param, skill

from ...world.types import RobotAction
from ..context import Context
from .common import BALL_ACCEL, BALL_ANG_ACCEL, NoVars, Point, turn_rate_with_ball, with_ball_command, wrap


@skill("TurnWithBall", params=[
    Param("target", "point", doc="point to face"),
    Param("tolerance", "angle", default="3 deg", doc="aimed within this angle"),
    Param("angular_speed", "angular_speed", default="3 rad/s", doc="turning speed (fast turns lose the ball)"),
])
class TurnWithBall:
    """Turn around the ball keeping it at the dribbler until facing the target; done when aimed.

    The robot pivots about its dribbler point (the ball stays where it is) with gently ramped angular
    speed. Done when the heading is within ``tolerance`` of the target's direction and the turn has
    nearly stopped (below 1 rad/s). A target on top of the robot counts as aimed.
    """

    def enter(self, ctx: Context, args: dict[str, Any]) -> NoVars:
        return NoVars()

    def tick(self, ctx: Context, args: dict[str, Any], v: NoVars) -> tuple[RobotAction, NoVars, bool]:
        return self.run(ctx, v, args["target"], args["tolerance"], args["angular_speed"])

    def run(self, ctx: Context, v: NoVars, target: Point, tolerance: float, angular_speed: float
            ) -> tuple[RobotAction, NoVars, bool]:
        a, aimed = aim_with_ball(ctx, target, float(tolerance), float(angular_speed))
        return a, v, not aimed


def aim_with_ball(ctx: Context, target: Point, tol: float, rate: float) -> tuple[RobotAction, bool]:
    """Pivot about the ball toward ``target``; -> (action, aimed and nearly still)."""
    r = ctx.world.robots[ctx.me]
    tx, ty = target
    if math.hypot(tx - r.x, ty - r.y) < 0.1:
        err = 0.0
    else:
        err = wrap(math.atan2(ty - r.y, tx - r.x) - r.theta)
    w = turn_rate_with_ball(err, rate)
    a = with_ball_command(ctx, 0.0, 0.0, w, BALL_ACCEL, BALL_ANG_ACCEL)
    return a, abs(err) <= tol and abs(r.w) < 1.0
