"""Referee packets and the guard: HALT stops everything, STOP caps speed, keeps distance, blocks kicks."""

from __future__ import annotations

import math
import socket
import time

import pytest

from runtime.radio import (
    RefereeGuard,
    RefereeReceiver,
    RefereeState,
    RobotCommand,
    encode_referee,
    robot_to_field,
)
from runtime.radio.udp import UdpAddress
from runtime.world.types import BallState, RobotId, RobotState, WorldState


def world(robots: dict[int, tuple[float, float, float]], ball=(0.0, 0.0)) -> WorldState:
    return WorldState(
        t=0.0,
        ball=BallState(*ball),
        robots={RobotId("blue", i): RobotState(x, y, th) for i, (x, y, th) in robots.items()}
        | {RobotId("yellow", 0): RobotState(0.3, 0.0, 0.0)},
    )


def test_no_referee_lets_everything_through():
    g = RefereeGuard("blue")
    cmds = [RobotCommand(id=0, forward=3.0, kick_speed=6.0)]
    assert g.apply(cmds, None) == cmds and g.mode == "free"


def test_halt_stops_everything():
    g = RefereeGuard("blue")
    g.update(RefereeState("HALT"))
    cmds = [
        RobotCommand(id=i, forward=1.0, left=0.5, angular=3.0, kick_speed=5.0, dribbler=True)
        for i in range(4)
    ]
    out = g.apply(cmds, world({0: (1.0, 1.0, 0.0)}))
    assert [c.id for c in out] == [0, 1, 2, 3] and all(c.is_stop for c in out)
    assert g.stats.halt_frames == 1 and g.stats.commands_changed == 4
    g.update(None)  # no new packet: the last command stays in force
    assert g.mode == "halt"


def test_stop_caps_speed_and_blocks_kicks():
    g = RefereeGuard("blue")
    g.update(RefereeState("STOP"))
    out = g.apply(
        [RobotCommand(id=0, forward=3.0, left=1.0, kick_speed=4.0, dribbler=True)],
        world({0: (-3.0, 2.0, 0.0)}),
    )
    c = out[0]
    assert math.hypot(c.forward, c.left) == pytest.approx(1.4) and c.kick_speed == 0.0
    assert c.forward / c.left == pytest.approx(3.0)
    assert g.stats.kicks_blocked == 1


def test_stop_keeps_distance_from_the_ball():
    g = RefereeGuard("blue")
    g.update(RefereeState("STOP"))
    heading = 1.0
    # robot 0.62 m from the ball (inside the 0.5 + 0.09 + margin zone) driving straight at it: no approach
    near = world({0: (0.62, 0.0, heading)})
    fwd, left = (
        math.cos(math.pi - heading),
        math.sin(math.pi - heading),
    )  # field velocity (-1, 0) in robot frame
    (c,) = g.apply([RobotCommand(id=0, forward=fwd, left=left)], near)
    vx, vy = robot_to_field(c.forward, c.left, heading)
    assert vx >= -1e-9  # no component toward the ball (which is at -x)
    # tangential motion is kept
    (c2,) = g.apply(
        [RobotCommand(id=0, forward=math.cos(math.pi / 2 - heading), left=math.sin(math.pi / 2 - heading))],
        near,
    )
    vx2, vy2 = robot_to_field(c2.forward, c2.left, heading)
    assert vy2 == pytest.approx(1.0) and vx2 == pytest.approx(0.0, abs=1e-9)
    # a robot inside 0.5 m (+ radius) is pushed out even when told to stand still
    (c3,) = g.apply([RobotCommand(id=0)], world({0: (0.0, 0.3, 0.0)}))
    vx3, vy3 = robot_to_field(c3.forward, c3.left, 0.0)
    assert vy3 > 0.4 and abs(vx3) < 1e-9
    assert g.stats.pushed_out == 1
    # far from the ball: untouched
    far = [RobotCommand(id=0, forward=1.0)]
    assert g.apply(far, world({0: (3.0, 0.0, 0.0)})) == far


def test_ball_placement_of_the_other_team_is_a_stop():
    g = RefereeGuard("blue")
    g.update(RefereeState("BALL_PLACEMENT_YELLOW"))
    assert g.mode == "stop"
    g.update(RefereeState("BALL_PLACEMENT_BLUE"))
    assert g.mode == "free"
    g.update(RefereeState("NORMAL_START"))
    assert g.mode == "free"


def test_receiver_over_loopback_counts_malformed():
    rx = RefereeReceiver(UdpAddress("127.0.0.1", 0))
    port = rx._sock.getsockname()[1]
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    tx.sendto(b"\xff\x01", ("127.0.0.1", port))
    tx.sendto(encode_referee("STOP", command_counter=3), ("127.0.0.1", port))
    tx.sendto(encode_referee("HALT", command_counter=4), ("127.0.0.1", port))
    tx.close()
    st = None
    for _ in range(400):
        st = rx.poll()
        if st is not None and st.command == "HALT":
            break
        time.sleep(0.005)
    assert st is not None and (st.command, st.command_counter) == ("HALT", 4)
    assert rx.malformed == 1 and rx.packets == 3
    assert rx.feed(encode_referee("STOP")[:3]) is None and rx.state.command == "HALT"
    rx.close()
