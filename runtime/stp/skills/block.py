"""Block: stay on the line between a threat and the guarded point; its specialized run for the compiled
tactics (``Block.specialized_run``)."""

from __future__ import annotations

import math
from typing import Any

from tactic_dsl.registry import Param, skill

from ...world.spec import RobotSpec
from ...world.types import RobotAction
from ..context import Context
from .common import _DEFAULT_SPEC, TURN_RATE, Point, _atan2, _hypot, _new
from .pose import PI, PI0, pose_core, pose_limits
from .templates import source_function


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
