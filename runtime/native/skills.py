"""The built-in skills run natively (native/src/skills/, issue 25): the same (action, V', busy) as their Python
``enter``/``run`` bit for bit, for every built-in (:data:`NATIVE_SKILLS`). Skills written in Python by users
(plugin skills, entry points) have no native twin: the native controller calls them back in Python for that robot.

This module is the Python side of that test API: a skill's arguments positionally in signature order (the order
compiled tactics pass them to ``run``), the robot's :class:`~runtime.stp.context.Context` giving the world (its
game situation included), field, robot, spec and ``entered_at``.
"""

from __future__ import annotations

from typing import Any

from ..core import native_module
from ..stp.context import Context
from ..world.spec import RobotSpec
from ..world.types import RobotAction

NATIVE_SKILLS: tuple[str, ...] = ("GoTo", "GetBall", "Dribble", "TurnWithBall", "Kick", "Chip", "Pass", "Receive",
                                  "Wait", "Block", "Stop", "Formation", "PlaceBall")
"""The built-in skills with a native twin, in the order runtime.stp.skills registers them."""


def _native() -> Any:
    mod = native_module()
    if mod is None:
        raise RuntimeError("the native core is not built: run scripts/build-native (or pip install -e .)")
    return mod


def _spec(ctx: Context) -> RobotSpec | None:
    return ctx.spec if isinstance(ctx.spec, RobotSpec) else None  # None: RobotSpec()'s limits, as the skills do


def _goal(ctx: Context) -> tuple[float, float]:
    return ctx.regions["opponent_goal"].anchor


def params() -> dict[str, list[str]]:
    """Each native skill's parameter names in signature order (the order of ``args`` below)."""
    return dict(_native().native_skills())


def enter(ctx: Context, skill: str, args: tuple[Any, ...]) -> Any:
    """The native ``enter`` of built-in ``skill`` for ``ctx``'s robot: its variables V (the skill's NamedTuple)."""
    return _native().skill_enter(skill, ctx.world, ctx.field, ctx.me, _spec(ctx), args, ctx.entered_at, _goal(ctx))


def tick(ctx: Context, skill: str, args: tuple[Any, ...], v: Any) -> tuple[RobotAction, Any, bool]:
    """The native ``run(ctx, V, *args)`` of built-in ``skill``: (action, V', busy)."""
    return _native().skill_tick(skill, ctx.world, ctx.field, ctx.me, _spec(ctx), args, v, ctx.entered_at,
                                _goal(ctx))  # type: ignore[no-any-return]


def bench(ctx: Context, skill: str, args: tuple[Any, ...], v: Any, n: int = 10000, with_obey: bool = False) -> float:
    """Seconds per native tick of ``skill`` on ``ctx`` (inputs converted once): the native side alone; ``with_obey``:
    and the controller's ``obey`` of its action (outside open play)."""
    return float(_native().skill_bench(skill, ctx.world, ctx.field, ctx.me, _spec(ctx), args, v, n, ctx.entered_at,
                                       _goal(ctx), with_obey))


def obey(ctx: Context, action: RobotAction) -> RobotAction:
    """``runtime.game.rules.obey`` natively for ``ctx``'s robot (the radius of its spec), as ``obey_rules`` calls it."""
    sp = ctx.spec if isinstance(ctx.spec, RobotSpec) else RobotSpec()
    return _native().rules_obey(ctx.world, ctx.field, ctx.me, action, radius=sp.radius)  # type: ignore[no-any-return]
