"""An example plugin: a skill and a predicate of a team's own, registered with the same decorators as the
built-ins. Use it with ``tactic --plugin spin_plugin check docs/plugin-example/spin.tactic`` (with
``docs/plugin-example`` on PYTHONPATH), or install a package that declares the ``tactic_dsl.plugins`` entry
point."""

from __future__ import annotations

import math
from typing import Any

from runtime.stp.context import Context
from runtime.world.types import RobotAction
from tactic_dsl import Param, predicate, skill


@skill("Spin", params=[Param("speed", "angular_speed", default="4 rad/s", doc="turning speed"),
                       Param("turns", "number", default="1", doc="full turns before done")])
class Spin:
    """Turn on the spot for a number of full turns; done afterwards."""

    def enter(self, ctx: Context, args: dict[str, Any]) -> float:
        return 0.0  # V: the angle turned so far

    def tick(self, ctx: Context, args: dict[str, Any], turned: float) -> tuple[RobotAction, float, bool]:
        goal = 2 * math.pi * float(args["turns"])
        if turned >= goal:
            return RobotAction(), turned, False
        w = float(args["speed"])
        return RobotAction(w=w), turned + abs(ctx.robot.w) / 60.0, True


@predicate("ball_far", params=[Param("beyond", "length", default="2 m")],
           doc="The ball is farther than `beyond` from this robot.")
def ball_far(ctx: Context, beyond: float) -> bool:
    b, r = ctx.world.ball, ctx.robot
    return math.hypot(b.x - r.x, b.y - r.y) > beyond
