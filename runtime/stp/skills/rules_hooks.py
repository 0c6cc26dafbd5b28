"""The game's rules where motion is made: ``obey_rules`` (every tactic's action outside open play) and
``legal_target`` (where to drive instead of a target the game state forbids), over runtime.game.rules."""

from __future__ import annotations

from ...game import rules
from ...game.state import GameState
from ...world.types import RobotAction
from ..context import Context
from .common import Point, _spec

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
