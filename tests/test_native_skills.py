"""Every built-in skill natively (native/src/skills/) gives Python's (action, V', busy) bit for bit: hypothesis over
random worlds (robots of both teams near and far, on the ball's path, a ball still, rolling, fast or held, against
a wall), every game state, each skill's argument ranges and variables, and multi-tick runs that feed the variables
back as a tactic does. Floats are compared by ``float.hex()``, values with their types (NamedTuple names, bool vs
int)."""

from __future__ import annotations

import math
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from runtime import core
from runtime.game.state import GameSituation, GameState
from runtime.native import skills as native_skills
from runtime.stp import skills as S
from runtime.stp.context import Context
from runtime.world.field import Field
from runtime.world.spec import RobotSpec
from runtime.world.types import BallState, RobotAction, RobotId, RobotState, WorldState

native = core.native_module()
pytestmark = pytest.mark.skipif(native is None, reason="the native core is not built (scripts/build-native)")

SKILLS = {name: getattr(S, name)() for name in native_skills.NATIVE_SKILLS}
PARAMS = dict(native.native_skills()) if native is not None else {}
FIELDS = (Field(), Field.division("A"))
SPECS = (RobotSpec(), None, RobotSpec(radius=0.085, center_to_dribbler=0.07, max_speed=2.2, max_decel=3.0,
                                      max_angular_speed=9.0, max_angular_accel=20.0, max_kick_speed=5.0,
                                      max_chip_speed=3.0))


def hexed(x: Any) -> Any:
    """A value with every float as its hex and every container with its type's name (exact comparison)."""
    if isinstance(x, float):
        return x.hex()
    if isinstance(x, tuple):
        return (type(x).__name__, tuple(hexed(i) for i in x))
    return (type(x).__name__, x)


def small(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.one_of(st.just(0.0), st.floats(lo, hi), st.sampled_from([1e-7, -1e-7, 1e-10]))


@st.composite
def worlds(draw: st.DrawFn) -> tuple[WorldState, Field, RobotId]:
    field = draw(st.sampled_from(FIELDS))
    wx, wy = field.wall_x - 0.02, field.wall_y - 0.02
    bx = draw(st.one_of(st.floats(-wx, wx), st.sampled_from([wx - 0.05, -wx + 0.05, 0.0])))
    by = draw(st.one_of(st.floats(-wy, wy), st.sampled_from([wy - 0.05, -wy + 0.05, 0.0])))
    kind = draw(st.sampled_from(["still", "rolling", "fast", "tiny"]))
    if kind == "still":
        bvx = bvy = 0.0
    elif kind == "tiny":
        bvx, bvy = draw(st.floats(-1e-6, 1e-6)), draw(st.floats(-1e-6, 1e-6))
    else:
        top = 1.0 if kind == "rolling" else 6.5
        bvx, bvy = draw(st.floats(-top, top)), draw(st.floats(-top, top))
    ball = BallState(bx, by, bvx, bvy, draw(st.sampled_from([0.0, 0.1])))
    me_team = draw(st.sampled_from(["blue", "yellow"]))
    robots: dict[RobotId, RobotState] = {}
    for team in ("blue", "yellow"):
        ids = draw(st.lists(st.integers(0, 11), min_size=1 if team == me_team else 0, max_size=6, unique=True))
        for i in sorted(ids):
            where = draw(st.sampled_from(["far", "near", "at"]))
            if where == "far":
                x, y = draw(st.floats(-wx, wx)), draw(st.floats(-wy, wy))
            elif where == "near":
                x, y = bx + draw(st.floats(-0.6, 0.6)), by + draw(st.floats(-0.6, 0.6))
            else:  # at the dribbler distance, facing the ball or not
                a = draw(st.floats(-math.pi, math.pi))
                d = draw(st.floats(0.08, 0.12))
                x, y = bx - d * math.cos(a), by - d * math.sin(a)
            theta = draw(st.one_of(st.floats(-math.pi, math.pi), st.just(math.atan2(by - y, bx - x))))
            robots[RobotId(team, i)] = RobotState(x, y, theta, draw(small(-3, 3)), draw(small(-3, 3)),
                                                  draw(small(-8, 8)), draw(st.booleans()))
    me = draw(st.sampled_from([rid for rid in robots if rid.team == me_team]))
    state = draw(st.sampled_from(list(GameState)))
    target = draw(st.none() | st.tuples(st.floats(-4, 4), st.floats(-3, 3)))
    t = draw(st.floats(0.0, 300.0))
    game = GameSituation(state=state, since=t - draw(st.floats(0.0, 5.0)), ball_in_play=draw(st.booleans()),
                         placement_target=target, our_goalkeeper=draw(st.none() | st.integers(0, 11)))
    if draw(st.integers(0, 3)) == 0:
        game = GameSituation()  # open play, the default world's
    return WorldState(t, ball, robots, game), field, me


def points(world: WorldState) -> st.SearchStrategy[tuple[float, float]]:
    b = world.ball
    return st.one_of(st.tuples(st.floats(-5, 5), st.floats(-3.5, 3.5)),
                     st.tuples(st.floats(b.x - 0.5, b.x + 0.5), st.floats(b.y - 0.5, b.y + 0.5)),
                     st.sampled_from([(b.x, b.y)] + [(r.x, r.y) for r in world.robots.values()]))


def args_for(draw: st.DrawFn, skill: str, world: WorldState, me: RobotId) -> tuple[Any, ...]:
    pt = points(world)
    speed = st.floats(0.05, 4.0)
    if skill == "GoTo":
        return (draw(pt), draw(st.none() | st.floats(-4, 4)), draw(speed), draw(st.floats(0, 0.3)),
                draw(st.floats(0, 0.5)), draw(st.none() | pt))
    if skill == "GetBall":
        return (draw(speed), draw(pt))
    if skill == "Dribble":
        return (draw(pt), draw(speed), draw(st.floats(0, 0.3)))
    if skill == "TurnWithBall":
        return (draw(pt), draw(st.floats(0, 0.3)), draw(st.floats(0.1, 6)))
    if skill in ("Kick", "Chip"):
        return (draw(pt), draw(st.floats(0.5, 8)), draw(st.floats(0.001, 0.3)))
    if skill == "Pass":
        who = st.one_of(st.sampled_from(list(world.robots)), st.just(RobotId(me.team, 99)), pt)
        return (draw(who), draw(st.floats(0.5, 8)), draw(st.floats(0.001, 0.3)))
    if skill == "Receive":
        return (draw(st.none() | pt), draw(speed))
    if skill == "Wait":
        return (draw(st.floats(0, 3)),)
    if skill == "Block":
        return (draw(pt), draw(pt), draw(st.floats(0, 2)), draw(speed))
    if skill == "Stop":
        return ()
    if skill == "Formation":
        return (draw(st.one_of(st.integers(-3, 25), st.floats(-3, 25))), draw(st.floats(0.2, 2)), draw(speed))
    if skill == "PlaceBall":
        return (draw(pt), draw(st.floats(0.01, 0.3)), draw(speed), draw(st.floats(0, 0.5)))
    raise AssertionError(skill)


def pis(draw: st.DrawFn, t: float) -> S.PI:
    if draw(st.booleans()):
        return S.PI0
    return S.PI(t - draw(st.sampled_from([1 / 60, 0.01, 0.3, 0.0])), draw(st.floats(-0.03, 0.03)),
                draw(st.floats(-0.03, 0.03)), draw(st.floats(-0.1, 0.1)))


def random_vars(draw: st.DrawFn, skill: str, t: float, v: Any) -> Any:
    """The entered variables, or ones a tactic might hold in the middle of the skill."""
    if draw(st.booleans()):
        return v
    pi = pis(draw, t)
    if skill == "GoTo":
        return S.GoToVars(v.heading, pi)
    if skill == "GetBall":
        return S.GetBallVars(draw(st.integers(0, 2)), pi)
    if skill in ("Kick", "Chip", "Pass"):
        return S.KickVars(draw(st.booleans()), draw(st.integers(0, 2)), pi)
    if skill in ("Receive", "Wait"):
        return type(v)(v.home, pi)
    if skill in ("Block", "Formation"):
        return pi
    if skill == "PlaceBall":
        return S.PlaceVars(draw(st.integers(0, 3)), draw(st.integers(0, 2)), t - draw(st.floats(0, 1)), pi)
    return v


def advance(draw: st.DrawFn, world: WorldState, me: RobotId, a: RobotAction) -> WorldState:
    """The next frame: time on, our robot moved as commanded (roughly), the ball rolled, possession maybe changed."""
    dt = draw(st.sampled_from([1 / 60, 1 / 60, 0.01, 0.3]))
    r = world.robots[me]
    vx, vy = (a.vx, a.vy) if a.frame == "field" else (0.0, 0.0)
    robots = dict(world.robots)
    robots[me] = RobotState(r.x + vx * dt, r.y + vy * dt, r.theta + a.w * dt, vx, vy, a.w,
                            draw(st.booleans()) if draw(st.integers(0, 4)) == 0 else r.has_ball)
    b = world.ball
    ball = BallState(b.x + b.vx * dt, b.y + b.vy * dt, b.vx * 0.99, b.vy * 0.99, b.z)
    return WorldState(world.t + dt, ball, robots, world.game)


@pytest.mark.parametrize("skill", native_skills.NATIVE_SKILLS)
@given(data=st.data())
@settings(max_examples=60, deadline=None)
def test_skill_is_bit_identical(skill: str, data: st.DataObject) -> None:
    draw: Any = data.draw
    world, field, me = draw(worlds())
    args = args_for(draw, skill, world, me)
    spec = draw(st.sampled_from(SPECS))
    entered = world.t - draw(st.floats(0, 4))
    impl = SKILLS[skill]
    ctx = Context(world, field, field.regions, me, entered_at=entered, spec=spec)
    v = impl.enter(ctx, dict(zip(PARAMS[skill], args, strict=True)))
    assert hexed(native_skills.enter(ctx, skill, args)) == hexed(v)
    v = random_vars(draw, skill, world.t, v)
    for _ in range(draw(st.integers(1, 6))):
        want = impl.run(ctx, v, *args)
        got = native_skills.tick(ctx, skill, args, v)
        assert hexed(got) == hexed(want), (skill, ctx.world, args, v)
        a, v, _busy = want
        ctx = Context(advance(draw, ctx.world, me, a), field, field.regions, me, entered_at=entered, spec=spec)


def test_every_builtin_skill_is_native() -> None:
    """The native list is the registry's built-ins with their parameters in signature order (the order compiled
    tactics pass them); a new built-in without a native twin fails here."""
    from tactic_dsl.registry import REGISTRY

    builtin = {n: [p.name for p in sig.params] for n, sig in REGISTRY.skills.items()
               if sig.impl is not None and sig.impl.__module__.startswith("runtime.stp.skills")}
    assert builtin == PARAMS
    assert tuple(PARAMS) == native_skills.NATIVE_SKILLS


def test_bad_input_is_a_clear_error() -> None:
    f = Field()
    me = RobotId("blue", 0)
    w = WorldState(0.0, BallState(0.0, 0.0), {me: RobotState(0.0, 0.0, 0.0)})
    ctx = Context(w, f, f.regions, me)
    with pytest.raises(ValueError, match="Spin.*not a built-in skill"):
        native_skills.enter(ctx, "Spin", ())
    with pytest.raises(ValueError, match=r"GoTo: expected 6 arguments \(target, orientation"):
        native_skills.enter(ctx, "GoTo", ((1.0, 0.0),))
    with pytest.raises(ValueError, match="argument speed: expected a number"):
        native_skills.tick(ctx, "Block", ((1.0, 0.0), (0.0, 0.0), 0.5, None), S.PI0)
    with pytest.raises(ValueError, match="not in the world"):
        native_skills.enter(Context(w, f, f.regions, RobotId("yellow", 3)), "Stop", ())
