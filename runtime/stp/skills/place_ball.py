"""PlaceBall: bring the ball to a target, release it and back off (ball placement)."""

from __future__ import annotations

import math
from typing import Any, NamedTuple

from tactic_dsl.registry import Param, skill

from ...world.types import RobotAction
from ..context import Context
from .ball import _BEHIND, approach_ball
from .common import BALL_ACCEL, TURN_RATE, NoVars, Point, _atan2, _hypot, _new, _spec, brake, hold_distance, is_stopped
from .dribble import Dribble
from .pose import PI, PI0, pose_core

_GET, _CARRY, _RELEASE, _BACK = 0, 1, 2, 3


class PlaceVars(NamedTuple):
    stage: int  # 0: get the ball, 1: dribble it to the target, 2: release it, 3: back off
    approach: int  # approach_ball's stage while getting the ball
    since: float  # world time the stage began
    pi: PI


@skill("PlaceBall", params=[
    Param("target", "point", doc="where the ball is to be placed (e.g. placement_target)"),
    Param("tolerance", "length", default="5 cm", doc="the ball counts as there within this distance"),
    Param("speed", "speed", default="0.8 m/s", doc="top speed with the ball"),
    Param("back_off", "length", default="0.15 m", doc="how far the robot backs away from the placed ball"),
])
class PlaceBall:
    """Bring the ball to a target, release it and back off; done when the ball lies within ``tolerance`` of
    the target and the robot is ``back_off`` away from it (ball placement: 0.15 m of the target in 30 s).

    The robot gets the ball facing the target, dribbles it there (Dribble's gentle ramps), stops with it, turns
    the dribbler off, waits 0.3 s and backs straight away facing the ball. A ball lost on the way, or one that
    rolls off the target after the release, is fetched again.
    """

    def enter(self, ctx: Context, args: dict[str, Any]) -> PlaceVars:
        return PlaceVars(_GET, _BEHIND, ctx.world.t, PI0)

    def tick(self, ctx: Context, args: dict[str, Any], v: PlaceVars) -> tuple[RobotAction, PlaceVars, bool]:
        return self.run(ctx, v, args["target"], args["tolerance"], args["speed"], args["back_off"])

    def run(self, ctx: Context, v: PlaceVars, target: Point, tolerance: float, speed: float, back_off: float
            ) -> tuple[RobotAction, PlaceVars, bool]:
        w = ctx.world
        r = w.robots[ctx.me]
        b = w.ball
        t = w.t
        tx, ty = float(target[0]), float(target[1])
        tol = float(tolerance)
        sp = _spec(ctx)
        hold = hold_distance(sp)
        off = _hypot(b.x - tx, b.y - ty)
        stage = v.stage
        if stage == _BACK and off > max(2.0 * tol, 0.1):
            stage = _GET  # it rolled away: fetch it again
        if stage == _GET and off <= tol and _hypot(b.vx, b.vy) < 0.1 and not r.has_ball:
            stage = _BACK  # already there
        if stage == _GET and r.has_ball:
            stage = _CARRY
        if stage == _CARRY and not r.has_ball:
            stage = _GET
        if stage != v.stage:
            v = PlaceVars(stage, _BEHIND, t, PI0)
        if stage == _GET:
            a, approach, pi = approach_ball(ctx, (tx, ty), 1.0, v.approach, v.pi)
            return a, PlaceVars(stage, approach, v.since, pi), True
        if stage == _CARRY:
            a, _, busy = _DRIBBLE.run(ctx, _NO_VARS, (tx, ty), speed, min(tol, 0.04))
            if not busy:
                return brake(ctx, BALL_ACCEL, False), PlaceVars(_RELEASE, _BEHIND, t, PI0), True
            return a, v, True
        if stage == _RELEASE:
            if t - v.since < 0.3 or not is_stopped(ctx):
                return brake(ctx, BALL_ACCEL, False), v, True
            v = PlaceVars(_BACK, _BEHIND, t, PI0)
        # back off: straight away from the ball, facing it
        dx, dy = r.x - b.x, r.y - b.y
        n = _hypot(dx, dy)
        ux, uy = (dx / n, dy / n) if n > 1e-6 else (-math.cos(r.theta), -math.sin(r.theta))
        want = hold + float(back_off)
        bx, by = b.x + ux * want, b.y + uy * want
        heading = _atan2(-uy, -ux)
        vx, vy, wr, pi = pose_core(t, r, sp, bx, by, heading, 0.5, TURN_RATE, v.pi)
        done = n >= want - 0.02 and off <= tol
        return _new(RobotAction, (vx, vy, wr, "field", 0.0, False, False)), PlaceVars(_BACK, _BEHIND, v.since, pi), \
            not done


_DRIBBLE = Dribble()
_NO_VARS = NoVars()
