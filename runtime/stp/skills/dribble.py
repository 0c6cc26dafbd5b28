"""Dribble: move with the ball held by the dribbler to a point."""

from __future__ import annotations

import math
from typing import Any

from tactic_dsl.registry import Param, skill

from ...world.types import RobotAction
from ..context import Context
from .common import (
    BALL_ACCEL,
    BALL_ANG_ACCEL,
    KP_POS,
    STOPPED_SPEED,
    NoVars,
    Point,
    _heading_to,
    _spec,
    brake,
    dribbler_point,
    turn_rate_with_ball,
    with_ball_command,
    wrap,
)


@skill("Dribble", params=[
    Param("target", "point", doc="where to take the ball"),
    Param("speed", "speed", default="0.8 m/s", doc="top speed with the ball"),
    Param("tolerance", "length", default="5 cm", doc="target reached within this distance"),
])
class Dribble:
    """Move with the ball held by the dribbler to a point; done at the point (busy while the ball is held).

    The ball (the dribbler point) is taken to the target: the robot turns toward the target about the
    ball, drives forward only when roughly facing it, and accelerates and brakes gently (1.5 m/s^2,
    10 rad/s^2) so the dribbler keeps the ball. Done when the ball is within ``tolerance`` of the
    target and the robot nearly stopped. Without the ball it brakes and waits (the tactic decides).
    """

    TURN = 2.0  # rad/s

    def enter(self, ctx: Context, args: dict[str, Any]) -> NoVars:
        return NoVars()

    def tick(self, ctx: Context, args: dict[str, Any], v: NoVars) -> tuple[RobotAction, NoVars, bool]:
        return self.run(ctx, v, args["target"], args["speed"], args["tolerance"])

    def run(self, ctx: Context, v: NoVars, target: Point, speed: float, tolerance: float
            ) -> tuple[RobotAction, NoVars, bool]:
        r = ctx.world.robots[ctx.me]
        if not r.has_ball:
            return brake(ctx, BALL_ACCEL, True), v, True
        tx, ty = target
        px, py = dribbler_point(ctx)
        ex, ey = tx - px, ty - py
        d = math.hypot(ex, ey)
        tol = float(tolerance)
        if d <= tol and math.hypot(r.vx, r.vy) <= STOPPED_SPEED:
            return with_ball_command(ctx, 0.0, 0.0, 0.0, BALL_ACCEL, BALL_ANG_ACCEL), v, False
        # face the target from the robot centre (the line through the ball)
        err = wrap(_heading_to(r.x, r.y, tx, ty, r.theta) - r.theta) if d > 0.1 else 0.0
        w = turn_rate_with_ball(err, self.TURN)
        top = min(float(speed), _spec(ctx).max_speed)
        vmag = min(top, math.sqrt(2.0 * 0.8 * BALL_ACCEL * d), KP_POS * 0.5 * d)
        vmag *= max(0.0, math.cos(err)) ** 4 if abs(err) < math.pi / 2 else 0.0
        if d == 0.0:  # the ball is on the target while the robot still moves: brake with it (no direction to go)
            return with_ball_command(ctx, 0.0, 0.0, w, BALL_ACCEL, BALL_ANG_ACCEL), v, True
        a = with_ball_command(ctx, vmag * ex / d, vmag * ey / d, w, BALL_ACCEL, BALL_ANG_ACCEL)
        return a, v, True
