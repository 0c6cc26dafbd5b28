"""Formation: hold a place of the standard formation of the game state (the standard plays)."""

from __future__ import annotations

import math
from typing import Any

from tactic_dsl.registry import Param, skill

from ...game import rules
from ...game.state import GameState
from ...world.types import RobotAction
from ..context import Context
from .common import TURN_RATE, Point, _heading_to, _hypot, _new, _spec
from .pose import PI, PI0, pose_core
from .rules_hooks import legal_target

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
