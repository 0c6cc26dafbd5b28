"""What a skill or a world function sees when it runs: the world, the robot it runs on, time in state."""

from __future__ import annotations

import math
from dataclasses import dataclass
from dataclasses import field as dc_field
from typing import Any

from ..world.field import Field, Region
from ..world.spec import RobotSpec
from ..world.types import RobotId, RobotState, WorldState


@dataclass(slots=True)
class Context:
    world: WorldState
    field: Field
    regions: dict[str, Region]
    me: RobotId
    entered_at: float = 0.0  # world time when the active state was entered
    busy: bool = True  # the active skill's busy flag b (``done`` is ``not busy``)
    spec: Any = None  # the robot's RobotSpec (limits the skills respect)
    memory: tuple[Any, ...] = ()  # the active tactic's memory (values of its `let`s, by slot)
    outcome: str | None = None  # in a state running a sub-tactic: "success" / "failure" once the child ended
    # world queries shared by the robots that see the same world picture (runtime.stp.codegen): valid for memo_world
    memo: dict[int, Any] = dc_field(default_factory=dict)
    memo_world: Any = None

    def new_memo(self, world: WorldState) -> dict[int, Any]:
        """A fresh memo of shared world queries for ``world`` (this context's own)."""
        self.memo_world = world
        self.memo = {}
        return self.memo

    @property
    def elapsed(self) -> float:
        return self.world.t - self.entered_at

    @property
    def robot(self) -> RobotState:
        return self.world.robots[self.me]

    def position(self, who: RobotId) -> tuple[float, float]:
        r = self.world.robots[who]
        return (r.x, r.y)

    def teammates(self) -> list[RobotId]:
        return [k for k in self.world.robots if k.team == self.me.team and k != self.me]

    def opponents(self) -> list[RobotId]:
        return [k for k in self.world.robots if k.team != self.me.team]

    def nearest(self, candidates: list[RobotId], x: float, y: float) -> RobotId | None:
        best, best_d = None, math.inf
        for k in candidates:
            r = self.world.robots[k]
            d = math.hypot(r.x - x, r.y - y)
            if d < best_d:
                best, best_d = k, d
        return best


DEFAULT_SPEC = RobotSpec()  # the limits of a robot without a spec of its own


def robot_spec(ctx: Context) -> RobotSpec:
    """The spec the skills use for the context's robot (its own, else ``DEFAULT_SPEC``); the tactic compiler
    specializes skills for it."""
    sp = ctx.spec
    return sp if isinstance(sp, RobotSpec) else DEFAULT_SPEC
