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

native: Any = core.native_module()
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


U = st.floats(0.0, 1.0)  # strategies made once (building them per draw is most of hypothesis' cost)
SIGNED = st.floats(-1.0, 1.0)
ANGLE = st.floats(-math.pi, math.pi)
IDX = st.integers(0, 1 << 16)
BOOL = st.booleans()
OPT = st.integers(0, 3)
BALL_KIND = st.sampled_from(["still", "still", "rolling", "fast", "tiny"])
WHERE = st.sampled_from(["far", "near", "at", "behind", "behind"])
SPECIAL = st.sampled_from([0.0, 0.0, 1e-7, -1e-7, 1e-10])
STATES = st.sampled_from(list(GameState))
IDS = st.lists(st.integers(0, 11), max_size=6, unique=True)


def pick(draw: Any, items: list[Any]) -> Any:
    return items[draw(IDX) % len(items)]


def between(draw: Any, lo: float, hi: float) -> float:
    return lo + (hi - lo) * draw(U)


def small(draw: Any, top: float) -> float:
    return draw(SPECIAL) if draw(OPT) == 0 else top * draw(SIGNED)


@st.composite
def worlds(draw: Any) -> tuple[WorldState, Field, RobotId]:
    """A world in the team frame: the ball anywhere (against a wall too) still, rolling or fast; robots of both
    teams far, near the ball, at it (dribbler distance) or behind it toward +x (GetBall's and Kick's last stage)."""
    field = pick(draw, list(FIELDS))
    wx, wy = field.wall_x - 0.02, field.wall_y - 0.02
    bx = pick(draw, [wx - 0.05, -wx + 0.05, 0.0]) if draw(OPT) == 0 else wx * draw(SIGNED)
    by = pick(draw, [wy - 0.05, -wy + 0.05, 0.0]) if draw(OPT) == 0 else wy * draw(SIGNED)
    kind = draw(BALL_KIND)
    if kind == "still":
        bvx = bvy = 0.0
    elif kind == "tiny":
        bvx, bvy = 1e-6 * draw(SIGNED), 1e-6 * draw(SIGNED)
    else:
        top = 1.0 if kind == "rolling" else 6.5
        bvx, bvy = top * draw(SIGNED), top * draw(SIGNED)
    ball = BallState(bx, by, bvx, bvy, pick(draw, [0.0, 0.0, 0.1]))
    me_team = pick(draw, ["blue", "yellow"])
    robots: dict[RobotId, RobotState] = {}
    for team in ("blue", "yellow"):
        ids = draw(IDS)
        if team == me_team and not ids:
            ids = [draw(IDX) % 12]
        for i in sorted(ids):
            where = draw(WHERE)
            if where == "far":
                x, y = wx * draw(SIGNED), wy * draw(SIGNED)
            elif where == "near":
                x, y = bx + 0.6 * draw(SIGNED), by + 0.6 * draw(SIGNED)
            elif where == "at":
                a, d = draw(ANGLE), between(draw, 0.08, 0.12)
                x, y = bx - d * math.cos(a), by - d * math.sin(a)
            else:
                x, y = bx - between(draw, 0.09, 0.45), by + 0.03 * draw(SIGNED)
            theta = draw(ANGLE) if draw(OPT) == 0 else math.atan2(by - y, bx - x) + small(draw, 0.3)
            robots[RobotId(team, i)] = RobotState(x, y, theta, small(draw, 3.0), small(draw, 3.0), small(draw, 8.0),
                                                  draw(BOOL))
    me = pick(draw, [rid for rid in robots if rid.team == me_team])
    t = 300.0 * draw(U)
    if draw(OPT) == 0:
        return WorldState(t, ball, robots), field, me  # open play, the default world's situation
    target = (4.0 * draw(SIGNED), 3.0 * draw(SIGNED)) if draw(BOOL) else None
    game = GameSituation(state=draw(STATES), since=t - 5.0 * draw(U), ball_in_play=draw(BOOL),
                         placement_target=target, our_goalkeeper=pick(draw, [None, 0, 1, 2, 5, 11]))
    return WorldState(t, ball, robots, game), field, me


def point(draw: Any, world: WorldState, me: RobotId) -> tuple[float, float]:
    """Anywhere, near the ball, the ball, a robot, our dribbler point, or straight ahead of the ball (+x)."""
    b = world.ball
    r = world.robots[me]
    k = draw(IDX) % 6
    if k == 0:
        return (5.0 * draw(SIGNED), 3.5 * draw(SIGNED))
    if k == 1:
        return (b.x + 0.5 * draw(SIGNED), b.y + 0.5 * draw(SIGNED))
    if k == 2:
        return pick(draw, [(b.x, b.y)] + [(q.x, q.y) for q in world.robots.values()])
    if k == 3:
        h = 0.0945 + 0.01 * draw(SIGNED)
        return (r.x + h * math.cos(r.theta), r.y + h * math.sin(r.theta))
    if k == 4:
        return (b.x + between(draw, 0.5, 3.0), b.y)
    return (r.x + 2.0 * math.cos(r.theta), r.y + 2.0 * math.sin(r.theta))  # straight ahead: aimed


def args_for(draw: Any, skill: str, world: WorldState, me: RobotId) -> tuple[Any, ...]:
    def pt() -> tuple[float, float]:
        return point(draw, world, me)

    def opt_pt() -> tuple[float, float] | None:
        return None if draw(BOOL) else pt()

    speed = between(draw, 0.05, 4.0)
    if skill == "GoTo":
        return (pt(), None if draw(BOOL) else 4.0 * draw(SIGNED), speed, between(draw, 0, 0.3),
                between(draw, 0, 0.5), opt_pt())
    if skill == "GetBall":
        return (speed, pt())
    if skill == "Dribble":
        return (pt(), speed, between(draw, 0, 0.3))
    if skill == "TurnWithBall":
        return (pt(), between(draw, 0, 0.3), between(draw, 0.1, 6))
    if skill in ("Kick", "Chip"):
        return (pt(), between(draw, 0.5, 8), between(draw, 0.001, 0.3))
    if skill == "Pass":
        k = draw(OPT)
        who = pt() if k == 0 else RobotId(me.team, 99) if k == 1 else pick(draw, list(world.robots))
        return (who, between(draw, 0.5, 8), between(draw, 0.001, 0.3))
    if skill == "Receive":
        return (opt_pt(), speed)
    if skill == "Wait":
        return (between(draw, 0, 3),)
    if skill == "Block":
        return (pt(), pt(), between(draw, 0, 2), speed)
    if skill == "Stop":
        return ()
    if skill == "Formation":
        slot = draw(IDX) % 29 - 3 if draw(BOOL) else between(draw, -3, 25)
        return (slot, between(draw, 0.2, 2), speed)
    if skill == "PlaceBall":
        return (pt(), between(draw, 0.01, 0.3), speed, between(draw, 0, 0.5))
    raise AssertionError(skill)


def pis(draw: Any, t: float) -> S.PI:
    if draw(BOOL):
        return S.PI0
    return S.PI(t - pick(draw, [1 / 60, 0.01, 0.3, 0.0]), 0.03 * draw(SIGNED), 0.03 * draw(SIGNED), 0.1 * draw(SIGNED))


STAGE3 = st.integers(0, 2)
STAGE4 = st.integers(0, 3)


def random_vars(draw: Any, skill: str, t: float, v: Any) -> Any:
    """The entered variables, or ones a tactic might hold in the middle of the skill."""
    if draw(BOOL):
        return v
    pi = pis(draw, t)
    if skill == "GoTo":
        return S.GoToVars(v.heading, pi)
    if skill == "GetBall":
        return S.GetBallVars(draw(STAGE3), pi)
    if skill in ("Kick", "Chip", "Pass"):
        return S.KickVars(draw(BOOL), draw(STAGE3), pi)
    if skill in ("Receive", "Wait"):
        return type(v)(v.home, pi)
    if skill in ("Block", "Formation"):
        return pi
    if skill == "PlaceBall":
        return S.PlaceVars(draw(STAGE4), draw(STAGE3), t - draw(U), pi)
    return v


def advance(draw: Any, world: WorldState, me: RobotId, a: RobotAction) -> WorldState:
    """The next frame: time on, our robot moved as commanded (roughly), the ball rolled, possession maybe changed."""
    dt = pick(draw, [1 / 60, 1 / 60, 0.01, 0.3])
    r = world.robots[me]
    vx, vy = (a.vx, a.vy) if a.frame == "field" else (0.0, 0.0)
    robots = dict(world.robots)
    robots[me] = RobotState(r.x + vx * dt, r.y + vy * dt, r.theta + a.w * dt, vx, vy, a.w,
                            draw(BOOL) if draw(OPT) == 0 else r.has_ball)
    b = world.ball
    ball = BallState(b.x + b.vx * dt, b.y + b.vy * dt, b.vx * 0.99, b.vy * 0.99, b.z)
    return WorldState(world.t + dt, ball, robots, world.game)


def staged(draw: Any, skill: str, world: WorldState, me: RobotId, args: tuple[Any, ...]) -> WorldState:
    """The world arranged for the skill's last stage: our robot just behind a still or slow ball on the line from
    its aim point (GetBall's, Kick's final approach and kick, PlaceBall's carry and release), or at its GoTo
    target; robots near the ball removed (they would turn the approach), our robot stopped or not."""
    b = world.ball
    aims: dict[str, Any] = {}
    if skill == "GetBall":
        aims[skill] = args[1]
    elif skill in ("Kick", "Chip", "PlaceBall") or (skill == "Pass" and not isinstance(args[0], RobotId)):
        aims[skill] = args[0]
    r = world.robots[me]
    stopped = draw(BOOL)
    v = (0.0, 0.0, 0.0) if stopped else (small(draw, 0.5), small(draw, 0.5), small(draw, 2.0))
    if skill == "GoTo":
        tx, ty = args[0]
        x, y, theta = tx + 0.04 * draw(SIGNED), ty + 0.04 * draw(SIGNED), r.theta
    elif skill in aims:
        fx, fy = aims[skill]
        n = math.hypot(fx - b.x, fy - b.y)
        ux, uy = ((fx - b.x) / n, (fy - b.y) / n) if n > 1e-6 else (1.0, 0.0)
        d = 0.0945 + between(draw, -0.01, 0.3)
        lat = 0.03 * draw(SIGNED)
        x, y = b.x - ux * d - uy * lat, b.y - uy * d + ux * lat
        theta = math.atan2(uy, ux) + 0.15 * draw(SIGNED)
        slow = 0.3 * draw(SIGNED) if draw(OPT) == 0 else 0.0
        b = BallState(b.x, b.y, slow, slow * draw(SIGNED), 0.0)
    else:
        return world
    robots = {rid: q for rid, q in world.robots.items() if rid == me or math.hypot(q.x - b.x, q.y - b.y) > 0.7}
    robots[me] = RobotState(x, y, theta, *v, draw(BOOL) if draw(OPT) == 0 else False)
    return WorldState(world.t, b, robots, world.game)


TICKS = st.integers(1, 8)
SPEC_I = st.integers(0, len(SPECS) - 1)


@pytest.mark.parametrize("skill", native_skills.NATIVE_SKILLS)
@given(data=st.data())
@settings(max_examples=150, deadline=None)
def test_skill_is_bit_identical(skill: str, data: st.DataObject) -> None:
    draw: Any = data.draw
    world, field, me = draw(worlds())
    args = args_for(draw, skill, world, me)
    if draw(BOOL):
        world = staged(draw, skill, world, me, args)
    spec = SPECS[draw(SPEC_I)]
    entered = world.t - 4.0 * draw(U)
    impl = SKILLS[skill]
    ctx = Context(world, field, field.regions, me, entered_at=entered, spec=spec)
    v = impl.enter(ctx, dict(zip(PARAMS[skill], args, strict=True)))
    assert hexed(native_skills.enter(ctx, skill, args)) == hexed(v)
    v = random_vars(draw, skill, world.t, v)
    for _ in range(draw(TICKS)):
        try:
            want = impl.run(ctx, v, *args)
        except ZeroDivisionError:  # Dribble toward its own dribbler point while moving: the same error natively
            with pytest.raises(ZeroDivisionError):
                native_skills.tick(ctx, skill, args, v)
            return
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


@given(data=st.data())
@settings(max_examples=150, deadline=None)
def test_block_matches_its_specialized_run(data: st.DataObject) -> None:
    """Compiled tactics call Block's ``specialized_run`` (distance and speed constant) instead of ``run``: the native
    Block gives its values too."""
    draw: Any = data.draw
    world, field, me = draw(worlds())
    threat, guard = point(draw, world, me), point(draw, world, me)
    distance, speed = between(draw, 0, 2), between(draw, 0.05, 4.0)
    spec = SPECS[draw(SPEC_I)] or RobotSpec()
    special = S.Block().specialized_run(spec, {"distance": distance, "speed": speed})
    assert special is not None and special[1] == ("threat", "guard")
    fn = special[0]
    ctx = Context(world, field, field.regions, me, spec=spec)
    v = random_vars(draw, "Block", world.t, S.PI0)
    got = native_skills.tick(ctx, "Block", (threat, guard, distance, speed), v)
    assert hexed(got) == hexed(fn(ctx, v, threat, guard))


ODD = st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e300, -0.0, 5e-324])


@given(data=st.data())
@settings(max_examples=300, deadline=None)
def test_odd_numbers_as_python(data: st.DataObject) -> None:
    """An argument NaN, infinite, huge or subnormal: the same values as Python (a NaN from math.atan2 is CPython's
    positive one; Formation's int(1e300) % 10 exact), or the same exception when Python raises."""
    draw: Any = data.draw
    skill = draw(st.sampled_from(native_skills.NATIVE_SKILLS))
    world, field, me = draw(worlds())
    args = list(args_for(draw, skill, world, me))
    if args:
        i = draw(st.integers(0, len(args) - 1))
        if isinstance(args[i], float | int) and not isinstance(args[i], bool):
            args[i] = draw(ODD)
        elif isinstance(args[i], tuple) and not isinstance(args[i], RobotId):
            args[i] = (draw(ODD), args[i][1]) if draw(BOOL) else (args[i][0], draw(ODD))
    ctx = Context(world, field, field.regions, me, spec=None)
    impl = SKILLS[skill]
    try:
        v = impl.enter(ctx, dict(zip(PARAMS[skill], args, strict=True)))
        want = impl.run(ctx, v, *args)
    except (ValueError, ZeroDivisionError, OverflowError) as e:
        with pytest.raises((ValueError, ZeroDivisionError)):
            native_skills.tick(ctx, skill, tuple(args), native_skills.enter(ctx, skill, tuple(args)))
        assert not isinstance(e, ZeroDivisionError) or skill in ("Dribble", "PlaceBall")
        return
    assert hexed(native_skills.enter(ctx, skill, tuple(args))) == hexed(v)
    assert hexed(native_skills.tick(ctx, skill, tuple(args), v)) == hexed(want), (skill, args)


def test_dribble_onto_its_own_target_while_moving_brakes_on_both_cores() -> None:
    """The ball held exactly on the target by a robot still moving: Dribble brakes with it (it divided by zero
    before, which stopped the robot's tactic and the run)."""
    me = RobotId("blue", 0)
    field = Field.division("B")
    robot = RobotState(0.0, 0.0, 0.0, 1.0, 0.0, 0.0, True)
    probe = Context(WorldState(0.0, BallState(0.0, 0.0), {me: robot}), field, field.regions, me, spec=None)
    target = S.dribbler_point(probe)
    world = WorldState(0.0, BallState(*target), {me: robot})
    ctx = Context(world, field, field.regions, me, spec=None)
    args = (target, 1.0, 0.05)
    v = S.Dribble().enter(ctx, dict(zip(PARAMS["Dribble"], args, strict=True)))
    a, _v, busy = S.Dribble().run(ctx, v, *args)
    assert busy and a.dribbler and (a.vx, a.vy) != (1.0, 0.0)
    assert hexed(native_skills.tick(ctx, "Dribble", args, v)) == hexed((a, _v, busy))
