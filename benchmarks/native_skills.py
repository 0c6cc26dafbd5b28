"""Per-skill tick cost, Python ``run`` against the native tick (native/src/skills/, issue 25's <= 2 us per robot
per tick): one 6-v-6 world (ball rolling), each built-in skill's typical arguments, its variables after a few
ticks; open play and STOP (the rules' legal targets). The native figure is the tick alone (inputs converted once:
what the native tactic automaton pays), the Python one ``run`` as compiled tactics call it; ``+obey``: with the
controller's ``obey`` of the action (outside open play only).

    PYTHONPATH=$PWD python benchmarks/native_skills.py [--n 20000]
"""

from __future__ import annotations

import argparse
import math
import time
from typing import Any

from runtime.game.state import GameSituation, GameState
from runtime.native import skills as native_skills
from runtime.stp import skills as S
from runtime.stp.context import Context
from runtime.stp.skills import obey_rules
from runtime.world.field import Field
from runtime.world.spec import RobotSpec
from runtime.world.types import BallState, RobotId, RobotState, Team, WorldState

ME = RobotId("blue", 1)
GOAL = (4.5, 0.0)
ARGS: dict[str, tuple[Any, ...]] = {
    "GoTo": ((1.0, -1.0), None, 2.0, 0.02, math.radians(2), None),
    "GetBall": (1.5, GOAL),
    "Dribble": ((2.0, 1.0), 0.8, 0.05),
    "TurnWithBall": (GOAL, math.radians(3), 3.0),
    "Kick": (GOAL, 5.0, math.radians(3)),
    "Chip": (GOAL, 3.0, math.radians(3)),
    "Pass": (RobotId("blue", 2), 3.0, math.radians(3)),
    "Receive": ((0.5, 1.0), 2.0),
    "Wait": (1.0,),
    "Block": ((0.3, 0.2), (-4.5, 0.0), 0.5, 3.0),
    "Stop": (),
    "Formation": (1, 0.9, 3.0),
    "PlaceBall": ((0.0, 0.0), 0.05, 0.8, 0.15),
}
WITH_BALL = {"Dribble", "TurnWithBall"}


def world(game: GameSituation, has_ball: bool) -> WorldState:
    robots = {}
    sides: tuple[tuple[Team, float], ...] = (("blue", -1.0), ("yellow", 1.0))
    for team, s in sides:
        for i in range(6):
            robots[RobotId(team, i)] = RobotState(s * (0.4 + 0.6 * i), 0.9 * math.sin(i + s), 0.3 * i, 0.2, -0.1, 0.5)
    robots[ME] = RobotState(-0.3, 0.1, 0.2, 0.4, 0.1, 0.3, has_ball)
    return WorldState(12.0, BallState(0.3, 0.2, 0.6, -0.2), robots, game)


def per_tick_python(impl: Any, ctx: Context, v: Any, args: tuple[Any, ...], n: int) -> float:
    """The least of 5 timings of n / 5 ticks (the machine is shared: the least is the cost, the rest is waiting)."""
    run = impl.run
    best = math.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(n // 5):
            run(ctx, v, *args)
        best = min(best, (time.perf_counter() - t0) / (n // 5))
    return best


def per_tick_obey(ctx: Context, a: Any, n: int) -> float:
    """Python's ``obey_rules`` of one action, least of 5 (0 in open play: the controller does not call it)."""
    if ctx.world.game.state is GameState.running:
        return 0.0
    best = math.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(n // 5):
            obey_rules(ctx, a)
        best = min(best, (time.perf_counter() - t0) / (n // 5))
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20000, help="ticks timed per skill and game state")
    n = ap.parse_args().n
    field = Field()
    params = native_skills.params()
    spec = RobotSpec()
    print(f"{'skill':<13} {'state':<8} {'python us':>10} {'native us':>10} {'ratio':>7} {'+obey py':>9} "
          f"{'+obey nat':>9}")
    for state in (GameSituation(), GameSituation(state=GameState.stop, since=10.0, ball_in_play=False)):
        label = state.state.value
        for name in native_skills.NATIVE_SKILLS:
            impl = getattr(S, name)()
            args = ARGS[name]
            ctx = Context(world(state, name in WITH_BALL), field, field.regions, ME, entered_at=11.5, spec=spec)
            v = impl.enter(ctx, dict(zip(params[name], args, strict=True)))
            for _ in range(3):  # the variables of a running skill (PI time set, stages moved on)
                _, v, _ = impl.run(ctx, v, *args)
            py = per_tick_python(impl, ctx, v, args, n)
            nat = min(native_skills.bench(ctx, name, args, v, n // 5) for _ in range(5))
            # with the controller's obey of the action (obey_rules outside open play; nothing in open play)
            a = impl.run(ctx, v, *args)[0]
            ob = per_tick_obey(ctx, a, n) + py
            nat_ob = min(native_skills.bench(ctx, name, args, v, n // 5, with_obey=True) for _ in range(5))
            print(f"{name:<13} {label:<8} {py * 1e6:>10.2f} {nat * 1e6:>10.3f} {py / nat:>7.0f} {ob * 1e6:>9.2f} "
                  f"{nat_ob * 1e6:>9.3f}")


if __name__ == "__main__":
    main()
