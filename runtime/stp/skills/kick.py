"""Kick, Chip and Pass: get the ball, aim with it and kick (``kick_tick``, shared by the three)."""

from __future__ import annotations

from typing import Any, NamedTuple

from tactic_dsl.registry import Param, skill

from ...world.spec import RobotSpec
from ...world.types import RobotAction, RobotId
from ..context import Context
from .ball import _BEHIND, _FINAL, approach_ball
from .common import (
    _DEFAULT_SPEC,
    AIM_TURN_RATE,
    BALL_ACCEL,
    BALL_ANG_ACCEL,
    Point,
    _heading_to,
    brake,
    with_ball_command,
    wrap,
)
from .pose import PI, PI0
from .turn_with_ball import aim_with_ball


class KickVars(NamedTuple):
    fired: bool  # the kick was commanded with the ball at the kicker
    stage: int
    pi: PI


def kick_tick(ctx: Context, target: Point, speed: float, tol: float, chip: bool, v: KickVars
              ) -> tuple[RobotAction, KickVars, bool]:
    """Get the ball if needed (facing the target), turn with it until aimed, then kick.

    Busy until the kick is fired with the ball at the kicker: the world releases the ball during that
    frame, so on the next tick the ball has left and ``done`` holds.
    """
    r = ctx.world.robots[ctx.me]
    sp = ctx.spec if isinstance(ctx.spec, RobotSpec) else _DEFAULT_SPEC
    if r.has_ball:
        err = wrap(_heading_to(r.x, r.y, target[0], target[1], r.theta) - r.theta)
        # aimed; while still turning toward the aim, wait for half the tolerance (a straighter kick)
        settling = err * r.w > 0.0 and abs(r.w) > 0.02 and abs(err) > 0.5 * tol
        if abs(err) <= tol and abs(r.w) < 1.5 and not settling:
            ks = min(speed, sp.max_chip_speed if chip else sp.max_kick_speed)
            a = with_ball_command(ctx, 0.0, 0.0, 0.0, BALL_ACCEL, BALL_ANG_ACCEL)
            a = a._replace(kick_speed=ks, chip=chip, dribbler=False)
            return a, KickVars(True, _FINAL, PI0), False
        a, _ = aim_with_ball(ctx, target, tol, AIM_TURN_RATE)
        return a, KickVars(v.fired, _FINAL, PI0), True
    if v.fired:  # the ball has left: done; slow down
        return brake(ctx, sp.max_decel, False), v, False
    a, stage, pi = approach_ball(ctx, target, 1.5, v.stage, v.pi)
    return a, KickVars(False, stage, pi), True


@skill("Kick", params=[
    Param("target", "point", default="opponent_goal", doc="where to kick"),
    Param("speed", "speed", default="5 m/s", doc="ball speed (at most 6.5 m/s)", max="6.5 m/s"),
    Param("tolerance", "angle", default="3 deg", doc="kick only when aimed within this angle"),
])
class Kick:
    """Aim at the target, then kick the ball along the heading; done when the ball has left.

    Holding the ball, the robot turns with it until aimed; without it, it first gets the ball from
    behind (facing the target). The kick speed is clamped to the robot's ``max_kick_speed``.
    """

    def enter(self, ctx: Context, args: dict[str, Any]) -> KickVars:
        return KickVars(False, _BEHIND, PI0)

    def tick(self, ctx: Context, args: dict[str, Any], v: KickVars) -> tuple[RobotAction, KickVars, bool]:
        return self.run(ctx, v, args["target"], args["speed"], args["tolerance"])

    def run(self, ctx: Context, v: KickVars, target: Point, speed: float, tolerance: float
            ) -> tuple[RobotAction, KickVars, bool]:
        return kick_tick(ctx, target, float(speed), float(tolerance), False, v)


@skill("Chip", params=[
    Param("target", "point", doc="where the ball should land"),
    Param("speed", "speed", default="3 m/s", doc="chip speed (at most 4 m/s)", max="4 m/s"),
    Param("tolerance", "angle", default="3 deg", doc="chip only when aimed within this angle"),
])
class Chip:
    """Aim at the target, then chip the ball over robots; done when the ball has left.

    Like Kick, with the chip kicker: ``speed`` is the launch speed (clamped to ``max_chip_speed``),
    at the robot's chip angle.
    """

    def enter(self, ctx: Context, args: dict[str, Any]) -> KickVars:
        return KickVars(False, _BEHIND, PI0)

    def tick(self, ctx: Context, args: dict[str, Any], v: KickVars) -> tuple[RobotAction, KickVars, bool]:
        return self.run(ctx, v, args["target"], args["speed"], args["tolerance"])

    def run(self, ctx: Context, v: KickVars, target: Point, speed: float, tolerance: float
            ) -> tuple[RobotAction, KickVars, bool]:
        return kick_tick(ctx, target, float(speed), float(tolerance), True, v)


def _receiver_point(ctx: Context, who: Any) -> Point:
    if isinstance(who, RobotId) and who != ctx.me and who in ctx.world.robots:
        q = ctx.world.robots[who]
        return (q.x, q.y)
    if isinstance(who, tuple) and not isinstance(who, RobotId):
        return who
    return ctx.regions["opponent_goal"].anchor


@skill("Pass", params=[
    Param("receiver", "robot", default="nearest_teammate", doc="who receives"),
    Param("speed", "speed", default="3 m/s", doc="pass speed (at most 6.5 m/s)", max="6.5 m/s"),
    Param("tolerance", "angle", default="3 deg", doc="pass only when aimed within this angle"),
])
class Pass:
    """Aim at a teammate and kick the ball to it; done when the ball has left.

    A Kick toward the receiver's current position. With no teammate (``nearest_teammate`` is the robot
    itself) the ball is passed toward the opponent goal.
    """

    def enter(self, ctx: Context, args: dict[str, Any]) -> KickVars:
        return KickVars(False, _BEHIND, PI0)

    def tick(self, ctx: Context, args: dict[str, Any], v: KickVars) -> tuple[RobotAction, KickVars, bool]:
        return self.run(ctx, v, args["receiver"], args["speed"], args["tolerance"])

    def run(self, ctx: Context, v: KickVars, receiver: Any, speed: float, tolerance: float
            ) -> tuple[RobotAction, KickVars, bool]:
        return kick_tick(ctx, _receiver_point(ctx, receiver), float(speed), float(tolerance), False, v)
