"""GoTo: drive to a pose with PI position and orientation control."""

from __future__ import annotations

import math
from typing import Any, NamedTuple

from tactic_dsl.registry import Param, skill

from ...world.spec import RobotSpec
from ...world.types import RobotAction
from ..context import Context
from .common import _DEFAULT_SPEC, _SPEED, STOPPED_SPEED, STOPPED_W, TURN_RATE, Point, _heading_to, _hypot, _new, wrap
from .pose import PI, PI0, pose_core
from .rules_hooks import _RUNNING, legal_target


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
