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
from .inline import specialized, written_out
from .pose import PI, PI0, pose_law, pose_limits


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
        sp = ctx.spec if isinstance(ctx.spec, RobotSpec) else _DEFAULT_SPEC
        top, brake, wtop, ang_brake = pose_limits(sp, float(speed), TURN_RATE)
        return _block_run(ctx, v, threat, guard, float(distance), sp.radius + 0.05, top, brake, wtop, ang_brake)

    def specialized_run(self, sp: RobotSpec, fixed: dict[str, Any]) -> tuple[Any, tuple[str, ...]] | None:
        """``run`` for one robot's spec with ``distance`` and ``speed`` constant: -> (function of (ctx, V, threat,
        guard), their names). ``_block_run`` with the spec's limits, the distance and the body width as literals
        (``inline.specialized``: the same operations as ``run`` on the same values; this runs for most robots of a
        full team in every simulated frame); its text is its ``__tactic_source__``, which the compiled tactics
        write into the state's own function (runtime.stp.codegen)."""
        if "distance" not in fixed or "speed" not in fixed:
            return None
        top, brake, wtop, ang_brake = pose_limits(sp, float(fixed["speed"]), TURN_RATE)
        consts = {"distance": float(fixed["distance"]), "body": sp.radius + 0.05, "top": top, "brake": brake,
                  "wtop": wtop, "ang_brake": ang_brake}
        if not all(math.isfinite(c) for c in consts.values()):
            return None  # written as literals; the general run handles what is left
        return specialized(_block_run, consts, "run"), ("threat", "guard")


@written_out
def _block_run(ctx: Context, v: PI, threat: Point, guard: Point, distance: float, body: float, top: float,
               brake: float, wtop: float, ang_brake: float) -> tuple[RobotAction, PI, bool]:
    """Block's run with the pose controller's limits (``pose_limits``: top, brake, wtop, ang_brake) and the body
    width ``sp.radius + 0.05`` given: ``block_point`` and ``pose_law`` written in (``inline.written_out``)."""
    w = ctx.world
    r = w.robots[ctx.me]
    gx, gy = guard
    qx, qy = threat[0], threat[1]
    dx, dy = qx - gx, qy - gy
    n = _hypot(dx, dy)
    if n < 1e-6:
        tx, ty = gx, gy
    else:
        reach = n - body
        if not reach > 0.0:
            reach = 0.0
        dist = distance
        if reach < dist:
            dist = reach
        tx, ty = gx + dx / n * dist, gy + dy / n * dist
    rx, ry, rtheta = r[0], r[1], r[2]
    hx, hy = qx - rx, qy - ry
    heading = rtheta if hx * hx + hy * hy < 1e-8 else _atan2(hy, hx)
    t = w.t
    vx, vy, wr, pi = pose_law(t, rx, ry, rtheta, tx, ty, heading, top, brake, wtop, ang_brake, v)
    return _new(RobotAction, (vx, vy, wr, "field", 0.0, False, False)), pi, True


def block_point(threat: Point, guard: Point, distance: float, radius: float) -> Point:
    """The point on the segment guard -> threat at ``distance`` from guard (at most up to the threat)."""
    gx, gy = guard
    dx, dy = threat[0] - gx, threat[1] - gy
    n = math.hypot(dx, dy)
    if n < 1e-6:
        return (gx, gy)
    dist = min(distance, max(0.0, n - (radius + 0.05)))
    return (gx + dx / n * dist, gy + dy / n * dist)
