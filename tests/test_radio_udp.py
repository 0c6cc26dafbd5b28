"""Loopback UDP: a fake simulator thread receives grSim and SSL-simulation packets and answers feedback."""

from __future__ import annotations

import queue
import socket
import threading
import time

import pytest

from runtime.radio import (
    GrSimTransport,
    RobotCommand,
    RobotFeedback,
    SimulatorFault,
    SslSimTransport,
    decode_grsim_packet,
    decode_robot_control,
    encode_robot_control_response,
)
from runtime.radio.grsim import encode_robots_status


class FakeSimulator:
    """A UDP server on 127.0.0.1 (ephemeral port) that decodes what it gets and optionally answers."""

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.port = self.sock.getsockname()[1]
        self.received: queue.Queue = queue.Queue()
        self.decode_errors = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self) -> FakeSimulator:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        self.sock.close()

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                data, addr = self.sock.recvfrom(65536)
            except TimeoutError:
                continue
            except OSError:
                return
            try:
                if self.kind == "grsim":
                    self.received.put(decode_grsim_packet(data))
                    continue
                cmds = decode_robot_control(data)
            except ValueError:
                self.decode_errors += 1
                continue
            self.received.put(cmds)
            errors = [SimulatorFault("KICK_TOO_FAST", f"robot {c.id}") for c in cmds if c.kick_speed > 6.0]
            fb = [RobotFeedback(team=None, id=c.id, ball_contact=c.dribbler) for c in cmds]
            self.sock.sendto(encode_robot_control_response(fb, errors), addr)


def poll_until(transport, pred, tries: int = 400):
    """Poll non-blocking feedback until ``pred`` holds (bounded number of short waits, no timing asserts)."""
    got = []
    for _ in range(tries):
        fb = transport.poll_feedback()
        got.append(fb)
        if pred(got):
            return got
        time.sleep(0.005)
    pytest.fail("no feedback arrived from the fake simulator")


def test_grsim_packets_reach_a_listener():
    with FakeSimulator("grsim") as sim:
        t = GrSimTransport("127.0.0.1", sim.port, clock=lambda: 42.0)
        cmds = [
            RobotCommand(id=0, forward=1.0, left=0.5, angular=-1.0, dribbler=True),
            RobotCommand(id=3, kick_speed=4.0, chip=True),
        ]
        t.send(cmds, "yellow")
        frame = sim.received.get(timeout=5)
        t.close()
    assert frame.team == "yellow" and frame.timestamp == 42.0
    assert frame.commands[0] == cmds[0]
    assert frame.commands[1].id == 3 and frame.commands[1].chip
    assert frame.commands[1].kick_speed == pytest.approx(4.0, rel=1e-6)
    assert t.stats.frames == 1 and t.stats.commands == 2 and sim.decode_errors == 0


def test_grsim_robot_status_feedback():
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()
    t = GrSimTransport("127.0.0.1", 9, status_port=port)  # port 9: nobody listens; ICMP errors are counted
    t.send([RobotCommand(id=1)], "blue")
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    tx.sendto(
        encode_robots_status(
            [RobotFeedback(team=None, id=1, infrared=True, flat_kick=False, chip_kick=False)]
        ),
        ("127.0.0.1", port),
    )
    tx.sendto(b"\xff\xff", ("127.0.0.1", port))
    tx.close()
    got = poll_until(t, lambda fbs: sum(len(f.robots) for f in fbs) >= 1 and t.stats.feedback_malformed >= 1)
    robots = [r for f in got for r in f.robots]
    t.close()
    assert robots[0] == RobotFeedback(team="blue", id=1, infrared=True, flat_kick=False, chip_kick=False)


def test_sslsim_commands_and_feedback_roundtrip():
    with FakeSimulator("sslsim") as sim:
        t = SslSimTransport("127.0.0.1", sim.port)
        cmds = [
            RobotCommand(id=2, forward=0.75, left=-0.25, angular=3.0, dribbler=True),
            RobotCommand(id=5, kick_speed=6.5),
        ]
        t.send(cmds, "blue")
        got_cmds = sim.received.get(timeout=5)
        fbs = poll_until(t, lambda fbs: any(f.robots for f in fbs))
        t.close()
    assert got_cmds[0] == cmds[0]
    assert got_cmds[1].kick_speed == pytest.approx(6.5) and not got_cmds[1].chip
    robots = [r for f in fbs for r in f.robots]
    errors = [e for f in fbs for e in f.errors]
    assert {r.id: r.ball_contact for r in robots} == {2: True, 5: False}
    assert all(r.team == "blue" for r in robots)
    assert errors == [SimulatorFault("KICK_TOO_FAST", "robot 5")]
    assert t.stats.sim_errors == 1 and "KICK_TOO_FAST" in (t.stats.last_error or "")
    assert t.stats.feedback_packets >= 1


def test_sslsim_picks_team_port_and_survives_nobody_listening():
    t = SslSimTransport("127.0.0.1")  # no port: 10301 for blue
    t.send([RobotCommand(id=0)], "blue")
    for _ in range(20):
        t.poll_feedback()  # never raises, even when ICMP port-unreachable comes back
    assert t.stats.frames == 1
    t.close()
    t.send([RobotCommand(id=0)], "blue")  # closed: ignored
    assert t.poll_feedback().robots == []
