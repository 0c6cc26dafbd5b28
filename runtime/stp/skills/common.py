"""Shared constants and small motion helpers of the built-in skills: the controller gains, geometry (wrap,
headings, norms), braking and the with-ball command (the robot pivoting about its dribbler point)."""

from __future__ import annotations

import math
from typing import NamedTuple

from tactic_dsl.registry import Param

from ...world.spec import RobotSpec
from ...world.types import RobotAction
from ..context import DEFAULT_SPEC, Context, robot_spec
from .inline import inlinable

Point = tuple[float, float]
_new = tuple.__new__  # NamedTuple values (actions, skill variables) without the keyword-parsing constructor
_hypot, _sqrt, _atan2, _copysign = math.hypot, math.sqrt, math.atan2, math.copysign

_SPEED = Param("speed", "speed", default="2 m/s", doc="top speed while driving")
_DEFAULT_SPEC = DEFAULT_SPEC  # (runtime.stp.context: what the tactic compiler specializes skills for)
_spec = robot_spec
BALL_RADIUS = 0.0215  # SSL ball; the skills aim the dribbler point at the ball's centre
DT = 1.0 / 60.0  # control period assumed on the first tick of a state (later: measured from world time)

# controller gains (SI). Position: P gain 1/s, braking fraction, integral gain 1/s^2 and its clamp m/s.
KP_POS = 5.0
BRAKE_FRACTION = 0.5
KI_POS = 2.0
I_POS_MAX = 0.05
I_POS_ZONE = 0.15  # the integral runs only this close to the target, m
# orientation: P gain 1/s, fraction of the angular acceleration limit, integral gain, clamp rad/s
KP_ANG = 8.0
ANG_BRAKE_FRACTION = 0.5
KI_ANG = 2.0
I_ANG_MAX = 0.2
I_ANG_ZONE = 0.3  # rad
TURN_RATE = 8.0  # top turning speed without the ball, rad/s
# "nearly stopped": a pose counts as reached only below these speeds
STOPPED_SPEED = 0.1
STOPPED_W = 0.5
# with the ball
BALL_ACCEL = 1.5  # linear acceleration while holding the ball, m/s^2
BALL_ANG_ACCEL = 10.0  # angular acceleration while holding the ball, rad/s^2
KP_BALL_ANG = 5.0
AIM_TURN_RATE = 3.0  # how fast Kick, Chip and Pass turn with the ball, rad/s
FINAL_APPROACH = 0.5  # GetBall's last few centimetres, m/s
DRIBBLER_RANGE = 0.5  # dribbler on when the ball is this close, m
RECEIVE_REACH = 0.6  # Receive fetches a slow ball this close to its waiting point, m
_DEG25, _DEG10 = math.radians(25), math.radians(10)  # GetBall's heading hysteresis




@inlinable
def wrap(a: float) -> float:
    """An angle wrapped to [-pi, pi)."""
    return (a + _PI) % _TAU - _PI


def hold_distance(sp: RobotSpec) -> float:
    """Robot centre to the ball's centre when the ball sits at the dribbler."""
    return sp.center_to_dribbler + BALL_RADIUS


def _dt(t: float, last: float) -> float:
    d = t - last
    return d if 0.0 < d <= 0.25 else DT


def _ramp(value: float, current: float, step: float) -> float:
    """``value`` but at most ``step`` away from ``current``."""
    if value > current + step:
        return current + step
    if value < current - step:
        return current - step
    return value


def _ramp2(vx: float, vy: float, cx: float, cy: float, step: float) -> tuple[float, float]:
    dx, dy = vx - cx, vy - cy
    n = math.hypot(dx, dy)
    if n > step:
        s = step / n
        return cx + dx * s, cy + dy * s
    return vx, vy


def _clamp_norm(x: float, y: float, cap: float) -> tuple[float, float]:
    n = math.hypot(x, y)
    if n > cap > 0.0:
        return x * cap / n, y * cap / n
    return x, y


def _heading_to(x: float, y: float, tx: float, ty: float, fallback: float) -> float:
    dx, dy = tx - x, ty - y
    if dx * dx + dy * dy < 1e-8:
        return fallback
    return math.atan2(dy, dx)


_PI, _TAU = math.pi, 2.0 * math.pi


def brake(ctx: Context, accel: float, dribbler: bool) -> RobotAction:
    """Slow down toward a standstill at ``accel`` (gently when holding the ball)."""
    r = ctx.world.robots[ctx.me]
    dt = DT
    vx, vy = _ramp2(0.0, 0.0, r.vx, r.vy, accel * dt)
    w = _ramp(0.0, r.w, BALL_ANG_ACCEL * dt)
    return _new(RobotAction, (vx, vy, w, "field", 0.0, False, dribbler))


def is_stopped(ctx: Context) -> bool:
    r = ctx.robot
    return math.hypot(r.vx, r.vy) <= 0.05 and abs(r.w) <= 0.2


def dribbler_point(ctx: Context) -> Point:
    r = ctx.robot
    h = hold_distance(_spec(ctx))
    return (r.x + h * math.cos(r.theta), r.y + h * math.sin(r.theta))


def with_ball_command(ctx: Context, pvx: float, pvy: float, w_des: float, accel: float, ang_accel: float
                      ) -> RobotAction:
    """Move the dribbler point (the ball) at (pvx, pvy) while turning at ``w_des``, keeping the ball.

    The robot's angular speed is ramped by ``ang_accel`` and its centre velocity is that of a body
    turning about the dribbler point, ramped by ``accel``: the held ball sees small accelerations.
    """
    r = ctx.world.robots[ctx.me]
    w = _ramp(w_des, r.w, ang_accel * DT)
    h = hold_distance(ctx.spec if isinstance(ctx.spec, RobotSpec) else _DEFAULT_SPEC)
    s, c = math.sin(r.theta), math.cos(r.theta)
    # the dribbler point's velocity now; ramp its change by ``accel`` (the turning part follows w)
    cur_px, cur_py = r.vx - r.w * h * s, r.vy + r.w * h * c
    pvx, pvy = _ramp2(pvx, pvy, cur_px, cur_py, accel * DT)
    # centre velocity of a rigid body whose dribbler point moves at pv while it turns at w
    cvx, cvy = pvx + w * h * s, pvy - w * h * c
    return _new(RobotAction, (cvx, cvy, w, "field", 0.0, False, True))


def turn_rate_with_ball(err: float, top: float) -> float:
    """Turning speed toward a heading error with the ball: braking profile and a proportional tail."""
    a = abs(err)
    return math.copysign(min(top, math.sqrt(2.0 * BALL_ANG_ACCEL * a), KP_BALL_ANG * a), err)


class NoVars(NamedTuple):
    t: float = -1.0
