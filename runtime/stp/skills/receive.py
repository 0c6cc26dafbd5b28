"""Receive: wait facing the ball, move onto its path and catch it."""

from __future__ import annotations

import math
from typing import Any, NamedTuple

from tactic_dsl.registry import Param, skill

from ...world.types import RobotAction
from ..context import Context
from .ball import _BEHIND, approach_ball
from .common import (
    BALL_ACCEL,
    FINAL_APPROACH,
    RECEIVE_REACH,
    TURN_RATE,
    Point,
    _clamp_norm,
    _heading_to,
    _new,
    _spec,
    brake,
    hold_distance,
)
from .pose import PI, PI0, pose_control


class ReceiveVars(NamedTuple):
    home: Point  # where to wait
    pi: PI


@skill("Receive", params=[
    Param("position", "point", optional=True, doc="where to wait; left out: where the robot stands"),
    Param("speed", "speed", default="2 m/s", doc="top speed when moving to intercept"),
])
class Receive:
    """Wait at a point facing the ball, move onto the ball's path and catch it; done when it has the ball.

    When the ball rolls toward the robot (faster than 0.3 m/s, passing within 1 m of the waiting point)
    the robot puts its dribbler on the ball's path facing the ball, and gives way along the path as
    the ball arrives to soften the catch. A slow ball that stops within 0.6 m of the waiting point is
    fetched. The dribbler is on throughout.
    """

    def enter(self, ctx: Context, args: dict[str, Any]) -> ReceiveVars:
        pos = args.get("position")
        if pos is None:
            r = ctx.robot
            pos = (r.x, r.y)
        return ReceiveVars((float(pos[0]), float(pos[1])), PI0)

    def tick(self, ctx: Context, args: dict[str, Any], v: ReceiveVars) -> tuple[RobotAction, ReceiveVars, bool]:
        return self.run(ctx, v, args.get("position"), args["speed"])

    def run(self, ctx: Context, v: ReceiveVars, position: Point | None, speed: float
            ) -> tuple[RobotAction, ReceiveVars, bool]:
        r = ctx.world.robots[ctx.me]
        if r.has_ball:
            return brake(ctx, BALL_ACCEL, True), ReceiveVars(v.home, PI0), False
        sp = _spec(ctx)
        b = ctx.world.ball
        speed = float(speed)
        home = position or v.home
        hx, hy = home
        bs = math.hypot(b.vx, b.vy)
        hold = hold_distance(sp)
        if bs > 0.3:
            ux, uy = b.vx / bs, b.vy / bs
            # the point of the ball's path nearest to the waiting point (and to the robot's dribbler)
            s = (hx - b.x) * ux + (hy - b.y) * uy
            qx, qy = b.x + ux * s, b.y + uy * s
            off = math.hypot(qx - hx, qy - hy)
            if s > 0.0 and off < 1.0:
                heading = math.atan2(-uy, -ux)
                tx, ty = qx + ux * hold, qy + uy * hold
                vx, vy, w, pi = pose_control(ctx, tx, ty, heading, speed, TURN_RATE, v.pi)
                # give way as the ball comes: move with it at a fraction of its speed in the last 0.3 s
                gap = (r.x - b.x) * ux + (r.y - b.y) * uy - hold
                if gap < 0.3 * bs + 0.05:
                    give = 0.5 * bs
                    vx, vy = _clamp_norm(vx + ux * give, vy + uy * give, sp.max_speed)
                return _new(RobotAction, (vx, vy, w, "field", 0.0, False, True)), _new(ReceiveVars, (v.home, pi)), True
        heading = _heading_to(r.x, r.y, b.x, b.y, r.theta)
        if bs <= 0.5 and math.hypot(b.x - hx, b.y - hy) < RECEIVE_REACH:
            # a slow ball near the waiting point (a pass that came up short): take it
            a, _, pi = approach_ball(ctx, None, FINAL_APPROACH, _BEHIND, v.pi)
            return a, ReceiveVars(v.home, pi), True
        vx, vy, w, pi = pose_control(ctx, hx, hy, heading, speed, TURN_RATE, v.pi)
        return _new(RobotAction, (vx, vy, w, "field", 0.0, False, True)), _new(ReceiveVars, (v.home, pi)), True
