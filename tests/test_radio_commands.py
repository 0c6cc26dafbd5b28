"""Command model: frame conversion, clamping (counted), NaN/inf never sent."""

from __future__ import annotations

import math

import pytest

from runtime.radio import (
    ClampStats,
    CommandLimits,
    RobotCommand,
    build_command,
    build_commands,
    clamp_command,
    field_to_robot,
    robot_to_field,
)
from runtime.world.types import BallState, RobotAction, RobotId, RobotState, WorldState

LIM = CommandLimits()


def test_field_to_robot_conversion():
    # robot facing +y: a field velocity toward +y is straight ahead, toward +x is to its right
    assert field_to_robot(0.0, 1.0, math.pi / 2) == pytest.approx((1.0, 0.0))
    assert field_to_robot(1.0, 0.0, math.pi / 2) == pytest.approx((0.0, -1.0))
    for h in (-2.0, 0.3, 3.0):
        assert robot_to_field(*field_to_robot(0.7, -0.2, h), h) == pytest.approx((0.7, -0.2))
    c = build_command(4, RobotAction(vx=-1.0, vy=0.0, frame="field", w=0.5), math.pi, LIM)
    assert (c.forward, c.left, c.angular) == pytest.approx((1.0, 0.0, 0.5))


def test_robot_frame_passes_through_without_heading():
    c = build_command(
        1, RobotAction(vx=0.4, vy=-0.3, w=1.0, kick_speed=2.0, chip=True, dribbler=True), None, LIM
    )
    assert c == RobotCommand(
        id=1, forward=0.4, left=-0.3, angular=1.0, kick_speed=2.0, chip=True, dribbler=True
    )


def test_clamps_are_applied_and_counted():
    st = ClampStats()
    c = clamp_command(RobotCommand(id=2, forward=4.0, left=3.0, angular=-30.0, kick_speed=9.0), LIM, st)
    assert math.hypot(c.forward, c.left) == pytest.approx(3.0)
    assert c.forward / c.left == pytest.approx(4.0 / 3.0)  # direction kept
    assert c.angular == -20.0 and c.kick_speed == 6.5
    assert (st.speed, st.angular, st.kick, st.nonfinite) == (1, 1, 1, 0)
    assert st.total == 3 and st.by_robot == {2: 3}
    chip = clamp_command(RobotCommand(id=2, kick_speed=5.0, chip=True), LIM, st)
    assert chip.kick_speed == 4.0 and st.kick == 2
    neg = clamp_command(RobotCommand(id=2, kick_speed=-1.0), LIM, st)
    assert neg.kick_speed == 0.0 and st.kick == 3
    ok = RobotCommand(id=1, forward=1.0, angular=1.0, kick_speed=3.0)
    assert clamp_command(ok, LIM, st) is ok
    assert st.commands == 4
    assert "kick 3" in st.summary()


def test_a_command_at_a_limit_but_for_rounding_is_neither_clamped_nor_counted():
    """A skill driving at full speed scales its direction to the limit, and the product can come out 1 ulp above
    it: a full-team run counted 22 'speed clamps' in 8 s, every one 3.0000000000000004 m/s against 3.0."""
    x, y = -0.15885683833831, -0.4821664994140733
    n = math.hypot(x, y)
    vx, vy = x * 3.0 / n, y * 3.0 / n  # pose_core's scaling to `top` = 3 m/s
    assert math.hypot(vx, vy) > 3.0
    st = ClampStats()
    cmd = RobotCommand(id=4, forward=vx, left=vy, angular=math.nextafter(20.0, 21.0),
                       kick_speed=math.nextafter(6.5, 7.0))
    assert clamp_command(cmd, LIM, st) is cmd
    assert st.total == 0
    over = RobotCommand(id=4, forward=3.0 * (1 + 1e-6))
    assert clamp_command(over, LIM, st).forward == 3.0 and st.speed == 1  # a real excess still is


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_nonfinite_values_become_zero_and_are_counted(bad):
    st = ClampStats()
    c = clamp_command(RobotCommand(id=0, forward=bad, left=1.0, angular=bad, kick_speed=bad), LIM, st)
    assert (c.forward, c.left, c.angular, c.kick_speed) == (0.0, 0.0, 0.0, 0.0)
    assert st.nonfinite == 1
    c2 = build_command(0, RobotAction(vx=1.0, vy=bad, frame="field"), 0.0, LIM, st)
    assert all(math.isfinite(v) for v in (c2.forward, c2.left, c2.angular, c2.kick_speed))
    assert st.nonfinite == 2


def test_field_action_without_heading_is_a_counted_stop():
    st = ClampStats()
    c = build_command(3, RobotAction(vx=1.0, frame="field"), None, LIM, st)
    assert c.is_stop and st.no_heading == 1
    c = build_command(3, RobotAction(vx=1.0, frame="field"), math.nan, LIM, st)
    assert c.is_stop and st.no_heading == 2


def test_build_commands_only_for_our_team_sorted():
    world = WorldState(
        t=0.0,
        ball=BallState(0, 0),
        robots={RobotId("blue", 1): RobotState(0, 0, 0.0), RobotId("yellow", 1): RobotState(1, 0, 0.0)},
    )
    acts = {
        RobotId("blue", 3): RobotAction(vx=1.0),
        RobotId("blue", 1): RobotAction(vx=1.0, frame="field"),
        RobotId("yellow", 1): RobotAction(vx=1.0),
    }
    cmds = build_commands(acts, world, "blue", LIM)
    assert [c.id for c in cmds] == [1, 3]


def test_limits_from_robot_spec():
    spec_mod = pytest.importorskip("runtime.world.spec")
    spec = spec_mod.RobotSpec(max_speed=2.5, max_angular_speed=10.0, max_kick_speed=6.0, max_chip_speed=3.0)
    lim = CommandLimits.from_spec(spec)
    assert lim == CommandLimits(max_speed=2.5, max_angular=10.0, max_kick=6.0, max_chip=3.0)
    assert CommandLimits.from_spec(object()) == CommandLimits()
