"""Built-in primitive skills: the operator f of a skill (C, D, f), registered with their signatures.

Signatures (parameters, types, units, defaults, docs) live in the decorators: the compiler checks
tactic files against them and docs/skills.md is generated from them.

Each skill class is instantiated once per bound tactic and keeps no per-robot state: ``enter(ctx, args)``
returns the skill's variables V (an immutable NamedTuple), ``tick(ctx, args, V)`` returns
``(action, V', busy)``. The built-ins also have ``run(ctx, V, *arguments)`` with the arguments in signature
order, which the compiled tactics call without building an argument dict (runtime.stp.codegen); ``tick`` is
``run`` with the arguments taken from the dict. A skill may also offer ``specialized_run(spec, fixed)``: its ``run``
for one robot's spec and the arguments that are constant in a state (``fixed``), as (function of (ctx, V, the
other arguments), their names) or None; the compiled tactics call it instead of ``run`` (the same values, tested).
Constants C are the call's arguments plus the robot's spec
(``ctx.spec``: speed, acceleration and turning limits); samples from D are drawn by the tactic runtime when the
state is entered and arrive in ``args`` like any other argument. Motion commands are field-frame
velocities (the world's servo turns them into force and torque, as the robot firmware does).

The controllers (DESIGN section 3, the source document's Algorithm 2):

* position: a speed profile that can still stop at the target, ``v = min(vmax, sqrt(2 a d), kp d)``
  with ``a`` half the robot's braking limit, along the error direction, plus an integral term near
  the target (PI); the integral is clamped (anti-windup) and kept in V.
* orientation: the same shape on the wrapped heading error (``sqrt(2 alpha |e|)``, ``k |e|``) plus an
  integral term.
* with the ball: the robot pivots about its dribbler point (the ball) instead of its centre, and its
  linear and angular accelerations are ramped gently, so the dribbler can hold the ball.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

from tactic_dsl.registry import Param, skill

from ..game import rules
from ..game.state import GameState
from ..world.spec import RobotSpec
from ..world.types import RobotAction, RobotId
from .context import Context

Point = tuple[float, float]
_new = tuple.__new__  # NamedTuple values (actions, skill variables) without the keyword-parsing constructor
_hypot, _sqrt, _atan2, _copysign = math.hypot, math.sqrt, math.atan2, math.copysign

_SPEED = Param("speed", "speed", default="2 m/s", doc="top speed while driving")
_DEFAULT_SPEC = RobotSpec()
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


# ---- small geometry helpers ---------------------------------------------------------------


def wrap(a: float) -> float:
    """An angle wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _spec(ctx: Context) -> RobotSpec:
    sp = ctx.spec
    return sp if isinstance(sp, RobotSpec) else _DEFAULT_SPEC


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


def pose_core(t: float, r: Any, sp: RobotSpec, tx: float, ty: float, heading: float, vmax: float, wmax: float,
              pi: PI) -> tuple[float, float, float, PI]:
    """``pose_control`` for robot state ``r`` at world time ``t``: the float operations of
    ``position_control`` and ``orientation_control`` in their order (``min`` and the clamps written out,
    constant quotients computed once)."""
    d_t = t - pi[0]
    dt = d_t if 0.0 < d_t <= 0.25 else DT
    # position
    ex = tx - r[0]
    ey = ty - r[1]
    d = _hypot(ex, ey)
    top = sp.max_speed
    if vmax < top:
        top = vmax
    v = top
    q = _sqrt(2.0 * BRAKE_FRACTION * sp.max_decel * d)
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
    e = (heading - r[2] + _PI) % _TAU - _PI
    a = abs(e)
    wtop = sp.max_angular_speed
    if wmax < wtop:
        wtop = wmax
    m = wtop
    q = _sqrt(2.0 * ANG_BRAKE_FRACTION * sp.max_angular_accel * a)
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


PoseLimits = tuple[float, float, float, float]


def pose_limits(sp: RobotSpec, vmax: float, wmax: float) -> PoseLimits:
    """What the pose controller (``pose_core``) takes from the robot's spec and the speed caps, computed once
    for a skill whose caps are constant: (top speed, ``2 a`` of the braking profile, top turning speed, ``2 alpha``);
    ``min`` written out, products in the order ``position_control`` and ``orientation_control`` compute them."""
    top = sp.max_speed
    if vmax < top:
        top = vmax
    wtop = sp.max_angular_speed
    if wmax < wtop:
        wtop = wmax
    return (top, 2.0 * BRAKE_FRACTION * sp.max_decel, wtop, 2.0 * ANG_BRAKE_FRACTION * sp.max_angular_accel)


_PI, _TAU = math.pi, 2.0 * math.pi
_I_POS_CAP = I_POS_MAX / KI_POS  # the integral clamps of pose_core, as position_control computes them
_I_ANG_LIM = I_ANG_MAX / KI_ANG


def positioned(ctx: Context, tx: float, ty: float, heading: float, tol: float, atol: float) -> bool:
    """EstaPosicionado and EstaOrientado, and nearly stopped."""
    r = ctx.robot
    return (math.hypot(tx - r.x, ty - r.y) <= tol and abs(wrap(heading - r.theta)) <= atol
            and math.hypot(r.vx, r.vy) <= STOPPED_SPEED and abs(r.w) <= STOPPED_W)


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


def _segment_distance(px: float, py: float, x0: float, y0: float, x1: float, y1: float) -> float:
    """Distance from a point to a segment."""
    dx, dy = x1 - x0, y1 - y0
    n2 = dx * dx + dy * dy
    u = 0.0 if n2 == 0.0 else max(0.0, min(1.0, ((px - x0) * dx + (py - y0) * dy) / n2))
    return math.hypot(px - (x0 + u * dx), py - (y0 + u * dy))


def predict_ball(ctx: Context, horizon: float) -> Point:
    """Where the ball will be after ``horizon`` seconds, rolling straight and slowing down."""
    b = ctx.world.ball
    s = math.hypot(b.vx, b.vy)
    if s < 1e-6 or horizon <= 0.0:
        return (b.x, b.y)
    dec = 0.5
    t = min(horizon, s / dec)
    travel = s * t - 0.5 * dec * t * t
    return (b.x + b.vx / s * travel, b.y + b.vy / s * travel)


# ---- the game's rules ----------------------------------------------------------------------

_RUNNING = GameState.running


def obey_rules(ctx: Context, action: RobotAction) -> RobotAction:
    """``action`` made to keep the rules of the game state in ``ctx.world.game`` (runtime.game.rules.obey): the
    controller calls it for every tactic's robot outside open play, so every skill obeys STOP's speed and ball
    distance, the kickoff halves, the placement corridor, ... by itself (TIGERs limit the speed inside their move
    skill the same way). The same object in open play."""
    w = ctx.world
    g = w.game
    if g.state is _RUNNING:
        return action
    return rules.obey(g, w, ctx.field, ctx.me, action, radius=_spec(ctx).radius)


def legal_target(ctx: Context, tx: float, ty: float) -> Point:
    """Where to drive instead of (tx, ty) so as to keep the game's rules (the nearest legal point with a margin);
    (tx, ty) itself in open play."""
    w = ctx.world
    g = w.game
    if g.state is _RUNNING:
        return (tx, ty)
    return rules.legal_point(g, w, ctx.field, ctx.me, (tx, ty), radius=_spec(ctx).radius)


# ---- GoTo ------------------------------------------------------------------------------------


class GoToVars(NamedTuple):
    heading: float | None  # final heading resolved on entry (None: from `face` each tick)
    pi: PI


@skill("GoTo", params=[
    Param("target", "point", doc="where to drive"),
    Param("orientation", "angle", optional=True, doc="final heading; left out: face the direction of travel's end"),
    _SPEED,
    Param("tolerance", "length", default="2 cm", doc="position reached within this distance"),
    Param("angle_tolerance", "angle", default="2 deg", doc="heading reached within this angle"),
    Param("face", "point", optional=True, doc="instead of an orientation, end facing this point"),
])
class GoTo:
    """Drive to a pose with PI position and orientation control; done when positioned and oriented.

    The final heading is ``orientation`` when given, else facing ``face`` (evaluated every tick), else the
    direction from where the state was entered to the target (the current heading when already there).
    Done when within ``tolerance`` and ``angle_tolerance`` and nearly stopped (below 0.1 m/s and
    0.5 rad/s); the robot keeps holding the pose afterwards.
    """

    def enter(self, ctx: Context, args: dict[str, Any]) -> GoToVars:
        if args.get("orientation") is not None:
            return GoToVars(float(args["orientation"]), PI0)
        if args.get("face") is not None:
            return GoToVars(None, PI0)
        r = ctx.robot
        tx, ty = args["target"]
        if math.hypot(tx - r.x, ty - r.y) < 0.05:
            return GoToVars(r.theta, PI0)
        return GoToVars(math.atan2(ty - r.y, tx - r.x), PI0)

    def tick(self, ctx: Context, args: dict[str, Any], v: GoToVars) -> tuple[RobotAction, GoToVars, bool]:
        return self.run(ctx, v, args["target"], args.get("orientation"), args["speed"], args["tolerance"],
                        args["angle_tolerance"], args.get("face"))

    def run(self, ctx: Context, v: GoToVars, target: Point, orientation: Any, speed: float, tolerance: float,
            angle_tolerance: float, face: Point | None) -> tuple[RobotAction, GoToVars, bool]:
        tx, ty = target
        w = ctx.world
        if w.game.state is not _RUNNING:  # a target the game's rules forbid: the nearest legal one
            tx, ty = legal_target(ctx, tx, ty)
        r = w.robots[ctx.me]
        heading = v.heading
        if heading is None:
            fx, fy = face  # type: ignore[misc]
            heading = _heading_to(tx, ty, fx, fy, r.theta)
        sp = ctx.spec if isinstance(ctx.spec, RobotSpec) else _DEFAULT_SPEC
        vx, vy, wr, pi = pose_core(w.t, r, sp, tx, ty, heading, float(speed), TURN_RATE, v.pi)
        # positioned(): within the tolerances and nearly stopped
        done = (_hypot(tx - r.x, ty - r.y) <= float(tolerance)
                and abs(wrap(heading - r.theta)) <= float(angle_tolerance)
                and _hypot(r.vx, r.vy) <= STOPPED_SPEED and abs(r.w) <= STOPPED_W)
        return _new(RobotAction, (vx, vy, wr, "field", 0.0, False, False)), _new(GoToVars, (v.heading, pi)), not done


# ---- GetBall ---------------------------------------------------------------------------------

_AROUND, _BEHIND, _FINAL = 0, 1, 2


class GetBallVars(NamedTuple):
    stage: int  # 0: going around the ball, 1: to the point behind it, 2: final approach
    pi: PI


_GETBALL_HELD = GetBallVars(_FINAL, PI0)


def approach_ball(ctx: Context, face: Point | None, speed: float, stage: int, pi: PI
                  ) -> tuple[RobotAction, int, PI]:
    """Drive to the ball so as to end with the dribbler on it facing ``face`` (None: as the robot comes).

    Stages: go around the ball when on the wrong side, then to a point 12 cm behind it on the line from
    ``face`` through the ball, then a slow final approach with the dribbler on (following a moving ball).
    When that point is beyond a wall (the ball lies against it) the robot comes straight at the wall.
    (``predict_ball``, ``wrap`` and ``_segment_distance`` are written out here, operation for operation.)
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
    bs = _hypot(ball_vx, ball_vy)
    if bs < 1e-6 or horizon <= 0.0:
        bx, by = ball_x, ball_y
    else:
        t = bs / 0.5
        if not t < horizon:
            t = horizon
        travel = bs * t - 0.5 * 0.5 * t * t
        bx, by = ball_x + ball_vx / bs * travel, ball_y + ball_vy / bs * travel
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
    herr = abs((heading - rtheta + _PI) % _TAU - _PI)
    sx, sy = bx - ux * back, by - uy * back  # the point behind the ball
    # clear = _segment_distance(bx, by, rx, ry, sx, sy) - (radius + ball radius)
    dx, dy = sx - rx, sy - ry
    n2 = dx * dx + dy * dy
    if n2 == 0.0:
        u = 0.0
    else:
        u = ((bx - rx) * dx + (by - ry) * dy) / n2
        if not u < 1.0:
            u = 1.0
        if not u > 0.0:
            u = 0.0
    clear = _hypot(bx - (rx + u * dx), by - (ry + u * dy)) - (sp.radius + BALL_RADIUS)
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


# ---- Dribble and TurnWithBall ----------------------------------------------------------------


class NoVars(NamedTuple):
    t: float = -1.0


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
        a = with_ball_command(ctx, vmag * ex / d, vmag * ey / d, w, BALL_ACCEL, BALL_ANG_ACCEL)
        return a, v, True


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


# ---- Kick, Chip, Pass ------------------------------------------------------------------------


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


# ---- Receive ---------------------------------------------------------------------------------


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


# ---- Wait, Block, Stop -----------------------------------------------------------------------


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


@skill("Block", finishes=False, params=[
    Param("threat", "point", default="ball", doc="what to block"),
    Param("guard", "point", default="own_goal", doc="what to protect"),
    Param("distance", "length", default="0.5 m", doc="distance from the guarded point along the line"),
    Param("speed", "speed", default="3 m/s", doc="top speed"),
])
class Block:
    """Stay on the line between the threat and the guarded point; never done.

    The robot drives to the point ``distance`` from ``guard`` toward ``threat`` (closer when the threat
    itself is nearer than that, keeping a body's width from it) and faces the threat.
    """

    def enter(self, ctx: Context, args: dict[str, Any]) -> PI:
        return PI0

    def tick(self, ctx: Context, args: dict[str, Any], v: PI) -> tuple[RobotAction, PI, bool]:
        return self.run(ctx, v, args["threat"], args["guard"], args["distance"], args["speed"])

    def run(self, ctx: Context, v: PI, threat: Point, guard: Point, distance: float, speed: float
            ) -> tuple[RobotAction, PI, bool]:
        w = ctx.world
        r = w.robots[ctx.me]
        sp = ctx.spec if isinstance(ctx.spec, RobotSpec) else _DEFAULT_SPEC
        # block_point(threat, guard, distance, radius), written out
        gx, gy = guard
        qx, qy = threat[0], threat[1]
        dx, dy = qx - gx, qy - gy
        n = _hypot(dx, dy)
        if n < 1e-6:
            tx, ty = gx, gy
        else:
            reach = n - (sp.radius + 0.05)
            if not reach > 0.0:
                reach = 0.0
            dist = float(distance)
            if reach < dist:
                dist = reach
            tx, ty = gx + dx / n * dist, gy + dy / n * dist
        hx, hy = qx - r.x, qy - r.y
        heading = r.theta if hx * hx + hy * hy < 1e-8 else _atan2(hy, hx)
        vx, vy, wr, pi = pose_core(w.t, r, sp, tx, ty, heading, float(speed), TURN_RATE, v)
        return _new(RobotAction, (vx, vy, wr, "field", 0.0, False, False)), pi, True

    def specialized_run(self, sp: RobotSpec, fixed: dict[str, Any]) -> tuple[Any, tuple[str, ...]] | None:
        """``run`` for one robot's spec with ``distance`` and ``speed`` constant: -> (function of (ctx, V, threat,
        guard), their names). The same operations as ``run`` on the same values, with ``pose_core`` written
        out and the limits as constants (this runs for most robots of a full team in every simulated frame).
        The function is ``_BLOCK_RUN`` with the constants filled in; its text is its ``__tactic_source__``, which
        the compiled tactics write into the state's own function (runtime.stp.codegen)."""
        if "distance" not in fixed or "speed" not in fixed:
            return None
        top, brake, wtop, ang_brake = pose_limits(sp, float(fixed["speed"]), TURN_RATE)
        consts = {"distance": float(fixed["distance"]), "body": sp.radius + 0.05, "top": top, "brake": brake,
                  "wtop": wtop, "ang_brake": ang_brake}
        if not all(math.isfinite(c) for c in consts.values()):
            return None  # written as literals below; the general run handles what is left
        return source_function(_BLOCK_RUN.format(**{k: repr(c) for k, c in consts.items()}), "run"), ("threat", "guard")


def source_function(text: str, name: str) -> Any:
    """The function ``name`` defined by ``text`` (fixed text of this module with constants filled in, nothing from
    any file), in a namespace of this module's helpers; the text is kept as its ``__tactic_source__``."""
    key = (text, name)
    fn = _SOURCE_FUNCTIONS.get(key)
    if fn is None:
        ns = dict(_TEMPLATE_NS)
        exec(compile(text, f"<skills {name}>", "exec"), ns)
        fn = _SOURCE_FUNCTIONS[key] = ns[name]
        fn.__tactic_source__ = text
    return fn


_SOURCE_FUNCTIONS: dict[tuple[str, str], Any] = {}  # made once per text (they keep nothing between calls)


# Block's run for constant distance, speed and spec (``Block.specialized_run``): pose_core written out, its limits
# ({top}, {brake}: ``2 a`` of the braking profile, {wtop}, {ang_brake}) and ``sp.radius + 0.05`` ({body}) as
# literals. The names it reads besides its parameters and locals are those of _TEMPLATE_NS.
_BLOCK_RUN = """
def run(ctx, v, threat, guard):
    w = ctx.world
    r = w.robots[ctx.me]
    gx, gy = guard
    qx, qy = threat[0], threat[1]
    dx, dy = qx - gx, qy - gy
    n = _hypot(dx, dy)
    if n < 1e-6:
        tx, ty = gx, gy
    else:
        reach = n - {body}
        if not reach > 0.0:
            reach = 0.0
        dist = {distance}
        if reach < dist:
            dist = reach
        tx, ty = gx + dx / n * dist, gy + dy / n * dist
    rx, ry, rtheta = r[0], r[1], r[2]
    hx, hy = qx - rx, qy - ry
    heading = rtheta if hx * hx + hy * hy < 1e-8 else _atan2(hy, hx)
    t = w.t
    d_t = t - v[0]
    dt = d_t if 0.0 < d_t <= 0.25 else DT
    ex = tx - rx
    ey = ty - ry
    d = _hypot(ex, ey)
    s = {top}
    q = _sqrt({brake} * d)
    if q < s:
        s = q
    q = KP_POS * d
    if q < s:
        s = q
    if d > 1e-9:
        vx = s * ex / d
        vy = s * ey / d
    else:
        vx = vy = 0.0
    if d < I_POS_ZONE:
        x = v[1] + ex * dt
        y = v[2] + ey * dt
        m = _hypot(x, y)
        if m > _I_POS_CAP > 0.0:
            ix = x * _I_POS_CAP / m
            iy = y * _I_POS_CAP / m
        else:
            ix, iy = x, y
    else:
        ix = iy = 0.0
    x = vx + KI_POS * ix
    y = vy + KI_POS * iy
    m = _hypot(x, y)
    if m > {top} > 0.0:
        vx = x * {top} / m
        vy = y * {top} / m
    else:
        vx, vy = x, y
    e = (heading - rtheta + _PI) % _TAU - _PI
    a = abs(e)
    s = {wtop}
    q = _sqrt({ang_brake} * a)
    if q < s:
        s = q
    q = KP_ANG * a
    if q < s:
        s = q
    wr = _copysign(s, e)
    if a < I_ANG_ZONE:
        ia = v[3] + e * dt
        ia = -_I_ANG_LIM if ia < -_I_ANG_LIM else _I_ANG_LIM if ia > _I_ANG_LIM else ia
    else:
        ia = 0.0
    wr += KI_ANG * ia
    wr = -{wtop} if wr < -{wtop} else {wtop} if wr > {wtop} else wr
    return _new(RobotAction, (vx, vy, wr, "field", 0.0, False, False)), _new(PI, (t, ix, iy, ia)), True
"""


def block_point(threat: Point, guard: Point, distance: float, radius: float) -> Point:
    """The point on the segment guard -> threat at ``distance`` from guard (at most up to the threat)."""
    gx, gy = guard
    dx, dy = threat[0] - gx, threat[1] - gy
    n = math.hypot(dx, dy)
    if n < 1e-6:
        return (gx, gy)
    dist = min(distance, max(0.0, n - (radius + 0.05)))
    return (gx + dx / n * dist, gy + dy / n * dist)


@skill("Stop", params=[])
class Stop:
    """Brake to a standstill, dribbler off; done when stopped."""

    def enter(self, ctx: Context, args: dict[str, Any]) -> NoVars:
        return NoVars()

    def tick(self, ctx: Context, args: dict[str, Any], v: NoVars) -> tuple[RobotAction, NoVars, bool]:
        return self.run(ctx, v)

    def run(self, ctx: Context, v: NoVars) -> tuple[RobotAction, NoVars, bool]:
        return _STOP_FIELD, v, not is_stopped(ctx)


_STOP_FIELD = RobotAction(0.0, 0.0, 0.0, "field")


# ---- the standard plays' skills: Formation, PlaceBall ------------------------------------------------------

FORMATION_CLEAR = 0.3  # m: a robot taking its formation place keeps its edge this far from the ball
_KICKOFF_SPOTS = ((-0.9, 1.2), (-0.9, -1.2), (-1.8, 0.0), (-1.8, 1.6), (-1.8, -1.6), (-2.7, 0.8), (-2.7, -0.8),
                  (-0.9, 2.2), (-0.9, -2.2), (-2.7, 2.0))  # own half, outside the centre circle (team frame, m)
_SPREAD = (0.0, 0.5, -0.5, 1.0, -1.0, 1.5, -1.5, 2.0, -2.0, 2.5)  # the places side by side, m or (around the ball) rad


def formation_spot(ctx: Context, slot: int, distance: float) -> Point:
    """Place ``slot`` of the standard formation for the game state in ``ctx.world.game``, before the rules make it
    legal: our kickoff or theirs, spots in our half; a penalty, a line 1.4 m behind the ball (for theirs, between
    the ball and their goal); otherwise an arc ``distance`` from the ball on its side of our goal."""
    w = ctx.world
    st = w.game.state
    b = w.ball
    k = int(slot) % len(_SPREAD)
    hl = ctx.field.half_length
    if st in (GameState.prepare_kickoff_us, GameState.prepare_kickoff_them, GameState.kickoff_us,
              GameState.kickoff_them):
        x, y = _KICKOFF_SPOTS[k]
        return (x * hl / 4.5, y)
    if st in (GameState.prepare_penalty_us, GameState.penalty_us):
        return (b.x - rules.PENALTY_BEHIND - 0.4, b.y + _SPREAD[k])
    if st in (GameState.prepare_penalty_them, GameState.penalty_them):
        return (b.x + rules.PENALTY_BEHIND + 0.4, b.y + _SPREAD[k])
    a = math.atan2(-b.y, -hl - b.x) + _SPREAD[k]
    lx, ly = hl - 0.15, ctx.field.half_width - 0.15
    x, y = b.x + distance * math.cos(a), b.y + distance * math.sin(a)
    return (max(-lx, min(lx, x)), max(-ly, min(ly, y)))


@skill("Formation", finishes=False, params=[
    Param("slot", "number", default="0", whole=True, doc="which place of the formation: 0, 1, 2, ..."),
    Param("distance", "length", default="0.9 m", doc="how far from the ball the places around it are"),
    Param("speed", "speed", default="3 m/s", doc="top speed (the rules cap it under STOP)"),
])
class Formation:
    """Hold place ``slot`` of the standard formation of the game state, facing the ball; never done.

    At a kickoff (ours or theirs) the places are spots in our half outside the centre circle; at a penalty a
    line 1.4 m behind the ball; otherwise (STOP, a free kick, ball placement) an arc ``distance`` from the ball
    toward our goal, slot 0 on the ball-goal line and the others alternately beside it. The place is then made
    legal for the game state (runtime.game.rules: the ball's 0.5 m, the placement corridor, the defense areas,
    the halves), so the robot keeps the rules by itself; on the way it keeps 0.3 m from the ball (at our own
    placement or free kick no rule would stop it from pushing the ball).
    """

    def enter(self, ctx: Context, args: dict[str, Any]) -> PI:
        return PI0

    def tick(self, ctx: Context, args: dict[str, Any], v: PI) -> tuple[RobotAction, PI, bool]:
        return self.run(ctx, v, args["slot"], args["distance"], args["speed"])

    def run(self, ctx: Context, v: PI, slot: float, distance: float, speed: float) -> tuple[RobotAction, PI, bool]:
        w = ctx.world
        r = w.robots[ctx.me]
        tx, ty = formation_spot(ctx, int(slot), float(distance))
        tx, ty = legal_target(ctx, tx, ty)
        b = w.ball
        heading = _heading_to(tx, ty, b.x, b.y, r.theta)
        sp = _spec(ctx)
        vx, vy, wr, pi = pose_core(w.t, r, sp, tx, ty, heading, float(speed), TURN_RATE, v)
        if _hypot(r.x - b.x, r.y - b.y) < FORMATION_CLEAR + 1.0:  # never through the ball on the way to its place
            vx, vy = rules.keep_out(rules.Zone("formation", "disk", b.x, b.y, FORMATION_CLEAR, vx=b.vx, vy=b.vy),
                                    r.x, r.y, vx, vy, sp.radius)
        return _new(RobotAction, (vx, vy, wr, "field", 0.0, False, False)), pi, True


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


# what the functions made from this module's templates (source_function) read besides their own names
_TEMPLATE_NS: dict[str, Any] = {
    "__builtins__": {"abs": abs}, "_hypot": _hypot, "_sqrt": _sqrt, "_atan2": _atan2, "_copysign": _copysign,
    "_new": _new, "RobotAction": RobotAction, "PI": PI, "DT": DT, "KP_POS": KP_POS, "KI_POS": KI_POS,
    "I_POS_ZONE": I_POS_ZONE, "_I_POS_CAP": _I_POS_CAP, "KP_ANG": KP_ANG, "KI_ANG": KI_ANG, "I_ANG_ZONE": I_ANG_ZONE,
    "_I_ANG_LIM": _I_ANG_LIM, "_PI": _PI, "_TAU": _TAU}
