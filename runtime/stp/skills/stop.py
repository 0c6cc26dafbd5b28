"""Stop: brake to a standstill."""

from __future__ import annotations

from typing import Any

from tactic_dsl.registry import skill

from ...world.types import RobotAction
from ..context import Context
from .common import NoVars, is_stopped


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
