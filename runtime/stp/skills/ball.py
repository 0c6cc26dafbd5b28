"""Ball prediction and the approach to the ball: ``predict_ball`` and ``approach_ball`` (GetBall, Kick, Chip,
Pass, Receive and PlaceBall come to the ball the same way), with its detours around robots in the way."""

from __future__ import annotations

import math
from typing import Any

from ...world.spec import RobotSpec
from ...world.types import RobotAction, RobotId
from ..context import Context
from .common import (
    _DEFAULT_SPEC,
    _DEG10,
    _DEG25,
    _PI,
    _TAU,
    BALL_RADIUS,
    DRIBBLER_RANGE,
    FINAL_APPROACH,
    TURN_RATE,
    Point,
    _atan2,
    _clamp_norm,
    _copysign,
    _hypot,
    _new,
    _sqrt,
    wrap,
)
from .inline import inlinable, written_out
from .pose import PI, pose_core


@inlinable
def _segment_distance(px: float, py: float, x0: float, y0: float, x1: float, y1: float) -> float:
    """Distance from a point to a segment (the clamp of the foot's parameter to [0, 1] written out as the
    comparisons ``max(0.0, min(1.0, u))`` makes)."""
    dx, dy = x1 - x0, y1 - y0
    n2 = dx * dx + dy * dy
    if n2 == 0.0:
        u = 0.0
    else:
        u = ((px - x0) * dx + (py - y0) * dy) / n2
        if not u < 1.0:
            u = 1.0
        if not u > 0.0:
            u = 0.0
    return _hypot(px - (x0 + u * dx), py - (y0 + u * dy))


@inlinable
def _rolled(x: float, y: float, vx: float, vy: float, horizon: float) -> Point:
    """Where a ball at (x, y) rolling at (vx, vy) is after ``horizon`` seconds, straight and slowing down at
    0.5 m/s^2 (``min(horizon, s / 0.5)`` written out)."""
    s = _hypot(vx, vy)
    if s < 1e-6 or horizon <= 0.0:
        px, py = x, y
    else:
        t = s / 0.5
        if not t < horizon:
            t = horizon
        travel = s * t - 0.5 * 0.5 * t * t
        px, py = x + vx / s * travel, y + vy / s * travel
    return px, py


@written_out
def predict_ball(ctx: Context, horizon: float) -> Point:
    """Where the ball will be after ``horizon`` seconds, rolling straight and slowing down."""
    b = ctx.world.ball
    x, y, vx, vy = b.x, b.y, b.vx, b.vy
    return _rolled(x, y, vx, vy, horizon)


_AROUND, _BEHIND, _FINAL = 0, 1, 2


def _clear_of_holders(robots: Any, me: RobotId, bx: float, by: float, ux: float, uy: float, hold: float,
                      radius: float) -> Point:
    """The approach direction (unit ``(ux, uy)``, from behind the ball toward where it will face) turned just
    enough that the robot's last stretch - from the point behind the ball (``hold + 12 cm``) to the ball at its
    dribbler (``hold``) - keeps ``2 * radius + 2 cm`` from the centre of every other robot. GetBall came from
    behind the ball whoever stood there: it pushed a robot holding the ball 0.34 m and never got the ball."""
    need = 2.0 * radius + 0.03
    back = hold + 0.12
    reach = back + need
    for rid, o in robots.items():
        ox, oy = o[0] - bx, o[1] - by
        if abs(ox) > reach or abs(oy) > reach or rid == me:
            continue
        a = _hypot(ox, oy)
        if a >= reach or a < 1e-6:
            continue
        # the least angle theta between the way out of the ball (-u) and the robot (o - b) that keeps every
        # point b - s u, hold <= s <= back, `need` from o (law of cosines at both ends; the foot of the
        # perpendicular where it falls inside)
        theta = 0.0
        for s_ in (hold, back):
            c = (a * a + s_ * s_ - need * need) / (2.0 * a * s_)
            if c < 1.0:
                t_ = math.acos(c) if c > -1.0 else _PI
                if t_ > theta:
                    theta = t_
        if a > need:
            t_ = math.asin(need / a)
            if hold <= a * math.cos(t_) <= back and t_ > theta:
                theta = t_
        elif a * math.cos(theta) > hold:  # the foot would fall inside, nearer than need: pass it
            theta = math.acos(hold / a)
        alpha = _atan2(oy, ox)
        beta = _atan2(-uy, -ux)
        off = (beta - alpha + _PI) % _TAU - _PI
        if abs(off) >= theta:
            continue
        beta = alpha + (theta if off >= 0.0 else -theta)
        ux, uy = -math.cos(beta), -math.sin(beta)
    return ux, uy


def _detour(robots: Any, me: RobotId, rx: float, ry: float, tx: float, ty: float, bx: float, by: float,
            radius: float) -> Point:
    """Where to drive on the way to (tx, ty): a point beside the first robot in the way (passing it a
    little beyond its centre), else the target itself. Robots near the target or the ball are left to the
    approach. GetBall drove straight through a teammate standing between it and the ball; in grSim the two
    bodies locked together for the rest of the run."""
    dx, dy = tx - rx, ty - ry
    n2 = dx * dx + dy * dy
    if n2 < 1e-6:
        return tx, ty
    clear = 2.0 * radius + 0.06  # centre to centre
    keep = clear + 0.1
    best = 1.0
    wx = wy = 0.0
    for rid, o in robots.items():
        # u first: most robots are not beside the path (the test for the robot itself comes after)
        u = ((o[0] - rx) * dx + (o[1] - ry) * dy) / n2
        if not 0.0 < u < best or rid == me:
            continue
        ox, oy = o[0] - rx, o[1] - ry
        px, py = u * dx - ox, u * dy - oy  # from the robot in the way to the closest point of the path
        dist = _hypot(px, py)
        if dist >= clear or _hypot(o[0] - tx, o[1] - ty) < keep or _hypot(o[0] - bx, o[1] - by) < keep:
            continue
        if dist < 1e-6:  # dead ahead: pass on the left
            px, py, dist = -dy, dx, _sqrt(n2)
        k, f = (clear + 0.05) / dist, 0.1 / _sqrt(n2)
        best, wx, wy = u, o[0] + px * k + dx * f, o[1] + py * k + dy * f
    return (wx, wy) if best < 1.0 else (tx, ty)


_LIMITS: list[Any] = [None, None, (0.0, 0.0)]  # the last (field, spec) and its wall limits


def _wall_limits(fld: Any, sp: RobotSpec) -> tuple[float, float]:
    """How far from the centre a robot's centre can be before touching the walls (less 1.5 cm)."""
    if fld is not _LIMITS[0] or sp is not _LIMITS[1]:
        _LIMITS[:] = [fld, sp, (fld.wall_x - sp.radius - 0.015, fld.wall_y - sp.radius - 0.015)]
    return _LIMITS[2]  # type: ignore[no-any-return]


@written_out
def approach_ball(ctx: Context, face: Point | None, speed: float, stage: int, pi: PI
                  ) -> tuple[RobotAction, int, PI]:
    """Drive to the ball so as to end with the dribbler on it facing ``face`` (None: as the robot comes).

    Stages: go around the ball when on the wrong side, then to a point 12 cm behind it on the line from
    ``face`` through the ball, then a slow final approach with the dribbler on (following a moving ball).
    When that point is beyond a wall (the ball lies against it) the robot comes straight at the wall.
    (``_rolled``, ``wrap`` and ``_segment_distance`` are written in from their definitions: inline.written_out.)
    """
    sp = ctx.spec if isinstance(ctx.spec, RobotSpec) else _DEFAULT_SPEC
    w = ctx.world
    r = w.robots[ctx.me]
    rx, ry, rtheta = r[0], r[1], r[2]
    ball_x, ball_y, ball_vx, ball_vy, _ = w.ball  # the ball's fields, unpacked once
    hold = sp.center_to_dribbler + BALL_RADIUS
    d_ball = _hypot(ball_x - rx, ball_y - ry)
    # predict_ball(ctx, min(1.0, d_ball / max(speed, 0.5)))
    q = 0.5 if 0.5 > speed else speed
    q = d_ball / q
    horizon = q if q < 1.0 else 1.0
    bx, by = _rolled(ball_x, ball_y, ball_vx, ball_vy, horizon)
    if face is None:
        ux, uy = bx - rx, by - ry
    else:
        ux, uy = face[0] - bx, face[1] - by
    n = _hypot(ux, uy)
    if n < 1e-6:
        ux, uy, n = math.cos(rtheta), math.sin(rtheta), 1.0
    ux, uy = ux / n, uy / n
    back = hold + 0.12
    # the point behind the ball must be reachable: near a wall, come straight at the wall instead
    fld = ctx.field
    lim_x, lim_y = _LIMITS[2] if fld is _LIMITS[0] and sp is _LIMITS[1] else _wall_limits(fld, sp)
    out_x, out_y = abs(bx - ux * back) > lim_x, abs(by - uy * back) > lim_y
    if out_x or out_y:
        ux = _copysign(1.0, bx) if out_x else 0.0
        uy = _copysign(1.0, by) if out_y else 0.0
        n = _hypot(ux, uy)
        ux, uy = ux / n, uy / n
    ux, uy = _clear_of_holders(w.robots, ctx.me, bx, by, ux, uy, hold, sp.radius)
    heading = _atan2(uy, ux)
    relx, rely = rx - bx, ry - by
    along = relx * ux + rely * uy  # < 0: behind the ball
    lat = -relx * uy + rely * ux
    turn = heading - rtheta
    herr = wrap(turn)
    herr = abs(herr)
    sx, sy = bx - ux * back, by - uy * back  # the point behind the ball
    clear = _segment_distance(bx, by, rx, ry, sx, sy)
    clear = clear - (sp.radius + BALL_RADIUS)
    # stage changes, with hysteresis
    if stage == _FINAL:
        if abs(lat) > 0.06 or herr > _DEG25 or along > -hold + 0.04 or along < -(hold + 0.35):
            stage = _BEHIND
    if stage != _FINAL:
        if stage == _AROUND:
            stage = _BEHIND if clear > 0.06 else _AROUND
        elif clear < 0.03 and along > -(hold + 0.03):
            stage = _AROUND
        else:
            stage = _BEHIND
        if stage == _BEHIND and abs(lat) < 0.025 and herr < _DEG10 and along > -(hold + 0.25):
            stage = _FINAL
    dribbler = d_ball < DRIBBLER_RANGE
    if stage == _AROUND:
        side = 1.0 if lat >= 0.0 else -1.0
        c = hold + 0.2
        tx, ty = bx - ux * back - uy * side * c, by - uy * back + ux * side * c
    else:
        tx, ty = sx, sy
    if stage != _FINAL:
        tx, ty = _detour(w.robots, ctx.me, rx, ry, tx, ty, bx, by, sp.radius)
        vx, vy, wr, pi = pose_core(w.t, r, sp, tx, ty, heading, speed, TURN_RATE, pi)
        return _new(RobotAction, (vx, vy, wr, "field", 0.0, False, dribbler)), stage, pi
    # final approach: aim the dribbler a few millimetres into the ball, slowly, moving with the ball
    tx, ty = ball_x - ux * (hold - 0.01), ball_y - uy * (hold - 0.01)
    vx, vy, wr, pi = pose_core(w.t, r, sp, tx, ty, heading, min(speed, FINAL_APPROACH), TURN_RATE, pi)
    vx, vy = _clamp_norm(vx + ball_vx, vy + ball_vy, sp.max_speed)
    return _new(RobotAction, (vx, vy, wr, "field", 0.0, False, True)), stage, pi
