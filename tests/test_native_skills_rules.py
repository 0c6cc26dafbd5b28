"""The game's rules natively (native/src/rules.rs) as runtime/game/rules.py has them, bit for bit: the zones of a
robot, ``obey`` (what the controller makes of every command outside open play), ``legal_point`` (the skills'
targets) - over random worlds in every game state, with the goalkeeper and the kicker given or not, commands in
the field and robot frames, with and without a kick."""

from __future__ import annotations

import math
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_native_skills import hexed, worlds

from runtime import core
from runtime.game import rules
from runtime.world.types import RobotAction, RobotId

native: Any = core.native_module()
pytestmark = pytest.mark.skipif(native is None, reason="the native core is not built (scripts/build-native)")


def options(draw: Any, world: Any, me: RobotId) -> dict[str, Any]:
    ours = [rid for rid in world.robots if rid.team == me.team]
    return {"keeper": draw(st.none() | st.sampled_from([rid.id for rid in ours] + [11])),
            "kicker": draw(st.none() | st.sampled_from(ours)),
            "radius": draw(st.sampled_from([rules.ROBOT_RADIUS, 0.085]))}


@given(data=st.data())
@settings(max_examples=400, deadline=None)
def test_zones_are_pythons(data: st.DataObject) -> None:
    draw: Any = data.draw
    world, field, me = draw(worlds())
    opt = options(draw, world, me)
    want = [tuple(z) for z in rules.zones(world.game, world, field, me, **opt)]
    got = native.rules_zones(world, field, me, **opt)
    assert hexed(tuple(got)) == hexed(tuple(want))



@given(data=st.data())
@settings(max_examples=600, deadline=None)
def test_obey_is_pythons(data: st.DataObject) -> None:
    draw: Any = data.draw
    world, field, me = draw(worlds())
    opt = options(draw, world, me)
    opt["margin"] = draw(st.sampled_from([rules.MARGIN, 0.0, 0.05]))
    sp = st.floats(-4, 4)
    action = RobotAction(draw(sp), draw(sp), draw(st.floats(-10, 10)), draw(st.sampled_from(["field", "robot"])),
                         draw(st.sampled_from([0.0, 3.0, 6.5])), draw(st.booleans()), draw(st.booleans()))
    want = rules.obey(world.game, world, field, me, action, **opt)
    got = native.rules_obey(world, field, me, action, **opt)
    assert hexed(got) == hexed(want), (world, me, action, opt)


@given(data=st.data())
@settings(max_examples=600, deadline=None)
def test_legal_point_is_pythons(data: st.DataObject) -> None:
    draw: Any = data.draw
    world, field, me = draw(worlds())
    opt = options(draw, world, me)
    opt["margin"] = draw(st.sampled_from([rules.MARGIN, 0.0, 0.3]))
    b = world.ball
    point = draw(st.one_of(st.tuples(st.floats(-6, 6), st.floats(-4, 4)),
                           st.tuples(st.floats(b.x - 0.6, b.x + 0.6), st.floats(b.y - 0.6, b.y + 0.6)),
                           st.just((b.x, b.y)), st.just((-field.half_length, 0.0))))
    want = rules.legal_point(world.game, world, field, me, point, **opt)
    got = native.rules_legal_point(world, field, me, point, **opt)
    assert hexed(tuple(got)) == hexed(tuple(want)), (world, me, point, opt)


def test_halt_stops_and_stop_caps_the_speed() -> None:
    """Two rules a user relies on, natively: HALT gives a standstill, STOP at most 1.35 m/s, no kick under STOP."""
    from runtime.game.state import GameSituation, GameState
    from runtime.world.field import Field
    from runtime.world.types import BallState, RobotState, WorldState

    me = RobotId("blue", 1)
    f = Field()
    for state, speed in ((GameState.halt, 0.0), (GameState.stop, rules.OBEY_SPEED)):
        w = WorldState(3.0, BallState(3.0, 2.0), {me: RobotState(-2.0, -1.0, 0.0)}, GameSituation(state=state))
        a = native.rules_obey(w, f, me, RobotAction(3.0, 0.0, 1.0, "field", 5.0))
        assert math.hypot(a.vx, a.vy) == pytest.approx(speed) and a.kick_speed == 0.0


ODD = st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -0.0, 5e-324])


@given(data=st.data())
@settings(max_examples=300, deadline=None)
def test_obey_odd_commands_as_python(data: st.DataObject) -> None:
    """A command with a NaN, infinite or huge component (a skill fed odd arguments): obey gives Python's values."""
    draw: Any = data.draw
    world, field, me = draw(worlds())
    sp = st.floats(-4, 4)
    parts = [draw(sp), draw(sp), draw(st.floats(-10, 10)), draw(st.sampled_from([0.0, 3.0]))]
    parts[draw(st.integers(0, 3))] = draw(ODD)
    action = RobotAction(parts[0], parts[1], parts[2], draw(st.sampled_from(["field", "robot"])), parts[3])
    want = rules.obey(world.game, world, field, me, action)
    assert hexed(native.rules_obey(world, field, me, action)) == hexed(want), (world, me, action)
