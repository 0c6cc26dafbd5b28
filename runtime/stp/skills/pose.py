"""The pose controller (DESIGN section 3, Algorithm 2): PI position and orientation control, the integrator
state ``PI`` the skills keep in their variables V, and ``pose_core``, the one written-out form every skill drives
with."""

from __future__ import annotations

import math
from typing import Any, NamedTuple

from ...world.spec import RobotSpec
from ..context import Context
from .common import (
    _DEFAULT_SPEC,
    _PI,
    _TAU,
    ANG_BRAKE_FRACTION,
    BRAKE_FRACTION,
    DT,
    I_ANG_MAX,
    I_ANG_ZONE,
    I_POS_MAX,
    I_POS_ZONE,
    KI_ANG,
    KI_POS,
    KP_ANG,
    KP_POS,
    STOPPED_SPEED,
    STOPPED_W,
    _clamp_norm,
    _copysign,
    _hypot,
    _new,
    _spec,
    _sqrt,
    wrap,
)
from .inline import inlinable, written_out


class PI(NamedTuple):
    """Integrator state of the pose controller, kept in the skill's variables V."""

    t: float = -1.0  # world time of the last tick (-1: none yet)
    ix: float = 0.0  # integrated position error, m s
    iy: float = 0.0
    ia: float = 0.0  # integrated heading error, rad s


PI0 = PI()


def position_control(ctx: Context, tx: float, ty: float, vmax: float, pi: PI, dt: float
                     ) -> tuple[float, float, float, float]:
    """ControlePosicao: field-frame velocity toward (tx, ty) that brakes to stop there; -> (vx, vy, ix, iy)."""
    sp = _spec(ctx)
    r = ctx.robot
    ex, ey = tx - r.x, ty - r.y
    d = math.hypot(ex, ey)
    top = min(vmax, sp.max_speed)
    v = min(top, math.sqrt(2.0 * BRAKE_FRACTION * sp.max_decel * d), KP_POS * d)
    if d > 1e-9:
        vx, vy = v * ex / d, v * ey / d
    else:
        vx = vy = 0.0
    ix, iy = pi.ix, pi.iy
    if d < I_POS_ZONE:
        ix, iy = _clamp_norm(ix + ex * dt, iy + ey * dt, I_POS_MAX / KI_POS)
    else:
        ix = iy = 0.0
    vx, vy = _clamp_norm(vx + KI_POS * ix, vy + KI_POS * iy, top)
    return vx, vy, ix, iy


def orientation_control(ctx: Context, heading: float, wmax: float, pi: PI, dt: float) -> tuple[float, float]:
    """ControleOrientacao: turning speed toward ``heading`` that brakes to stop there; -> (w, ia)."""
    sp = _spec(ctx)
    e = wrap(heading - ctx.robot.theta)
    a = abs(e)
    top = min(wmax, sp.max_angular_speed)
    w = math.copysign(min(top, math.sqrt(2.0 * ANG_BRAKE_FRACTION * sp.max_angular_accel * a), KP_ANG * a), e)
    ia = pi.ia
    if a < I_ANG_ZONE:
        ia = max(-I_ANG_MAX / KI_ANG, min(I_ANG_MAX / KI_ANG, ia + e * dt))
    else:
        ia = 0.0
    w = max(-top, min(top, w + KI_ANG * ia))
    return w, ia


def pose_control(ctx: Context, tx: float, ty: float, heading: float, vmax: float, wmax: float, pi: PI
                 ) -> tuple[float, float, float, PI]:
    """Both PI controllers of Algorithm 2 at once; -> (vx, vy, w, PI').

    The same laws as ``position_control`` and ``orientation_control``, inlined (``pose_core``): this runs
    for every robot in every frame the planner simulates.
    """
    sp = ctx.spec if isinstance(ctx.spec, RobotSpec) else _DEFAULT_SPEC
    w = ctx.world
    return pose_core(w.t, w.robots[ctx.me], sp, tx, ty, heading, vmax, wmax, pi)


PoseLimits = tuple[float, float, float, float]
_I_POS_CAP = I_POS_MAX / KI_POS  # the integral clamps of pose_law, as position_control computes them
_I_ANG_LIM = I_ANG_MAX / KI_ANG


@inlinable
def pose_limits(sp: RobotSpec, vmax: float, wmax: float) -> PoseLimits:
    """What the pose controller (``pose_law``) takes from the robot's spec and the speed caps, computed once
    for a skill whose caps are constant: (top speed, ``2 a`` of the braking profile, top turning speed, ``2 alpha``);
    ``min`` written out, products in the order ``position_control`` and ``orientation_control`` compute them."""
    top = sp.max_speed
    if vmax < top:
        top = vmax
    wtop = sp.max_angular_speed
    if wmax < wtop:
        wtop = wmax
    return (top, 2.0 * BRAKE_FRACTION * sp.max_decel, wtop, 2.0 * ANG_BRAKE_FRACTION * sp.max_angular_accel)


@inlinable
def pose_law(t: float, rx: float, ry: float, rtheta: float, tx: float, ty: float, heading: float, top: float,
             brake: float, wtop: float, ang_brake: float, pi: PI) -> tuple[float, float, float, PI]:
    """The pose controller, the one definition of it: the float operations of ``position_control`` and
    ``orientation_control`` in their order (``min`` and the clamps written out, constant quotients computed once)
    for a robot at (rx, ry, rtheta) at world time ``t``, with the limits of ``pose_limits``; -> (vx, vy, w, PI').
    Written into ``pose_core`` and Block's run (``inline.written_out``), and from there into compiled tactics."""
    d_t = t - pi[0]
    dt = d_t if 0.0 < d_t <= 0.25 else DT
    # position
    ex = tx - rx
    ey = ty - ry
    d = _hypot(ex, ey)
    v = top
    q = _sqrt(brake * d)
    if q < v:
        v = q
    q = KP_POS * d
    if q < v:
        v = q
    if d > 1e-9:
        vx = v * ex / d
        vy = v * ey / d
    else:
        vx = vy = 0.0
    if d < I_POS_ZONE:
        x = pi[1] + ex * dt
        y = pi[2] + ey * dt
        n = _hypot(x, y)
        if n > _I_POS_CAP > 0.0:
            ix = x * _I_POS_CAP / n
            iy = y * _I_POS_CAP / n
        else:
            ix, iy = x, y
    else:
        ix = iy = 0.0
    x = vx + KI_POS * ix
    y = vy + KI_POS * iy
    n = _hypot(x, y)
    if n > top > 0.0:
        vx = x * top / n
        vy = y * top / n
    else:
        vx, vy = x, y
    # orientation
    e = (heading - rtheta + _PI) % _TAU - _PI
    a = abs(e)
    m = wtop
    q = _sqrt(ang_brake * a)
    if q < m:
        m = q
    q = KP_ANG * a
    if q < m:
        m = q
    w = _copysign(m, e)
    if a < I_ANG_ZONE:
        ia = pi[3] + e * dt
        ia = -_I_ANG_LIM if ia < -_I_ANG_LIM else _I_ANG_LIM if ia > _I_ANG_LIM else ia
    else:
        ia = 0.0
    w += KI_ANG * ia
    w = -wtop if w < -wtop else wtop if w > wtop else w
    return vx, vy, w, _new(PI, (t, ix, iy, ia))


@written_out
def pose_core(t: float, r: Any, sp: RobotSpec, tx: float, ty: float, heading: float, vmax: float, wmax: float,
              pi: PI) -> tuple[float, float, float, PI]:
    """``pose_control`` for robot state ``r`` at world time ``t``: ``pose_law`` with ``pose_limits`` (both
    written in: one call)."""
    top, brake, wtop, ang_brake = pose_limits(sp, vmax, wmax)
    rx, ry, rtheta = r[0], r[1], r[2]
    return pose_law(t, rx, ry, rtheta, tx, ty, heading, top, brake, wtop, ang_brake, pi)


def positioned(ctx: Context, tx: float, ty: float, heading: float, tol: float, atol: float) -> bool:
    """EstaPosicionado and EstaOrientado, and nearly stopped."""
    r = ctx.robot
    return (math.hypot(tx - r.x, ty - r.y) <= tol and abs(wrap(heading - r.theta)) <= atol
            and math.hypot(r.vx, r.vy) <= STOPPED_SPEED and abs(r.w) <= STOPPED_W)
