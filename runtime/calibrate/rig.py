"""What `tactic calibrate` talks to: a *rig* takes one frame of commands for the robot under test, places the ball
and the robot when it can (grSim replacement packets), and returns what vision saw, raw (no tracking filter:
filters bias fits).

* :class:`UdpRig`: a simulator or real field over the project's own transports (``--radio`` URL, see
  :func:`runtime.radio.open_transport`) and vision receiver (``--vision`` URL); real clock and sleep.
* :class:`SimRig`: the built-in world standing in for a simulator, on an injected clock: commands go through
  :meth:`RobotCommand.to_action`, vision through real SSL-Vision packets (encoded and decoded again), optionally
  with seeded noise and a capture clock running slower than the local one (grSim's does, by ~2 %). Tests fit it
  and recover the values it was built with.
"""

from __future__ import annotations

import math
import socket
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from runtime.radio.commands import RobotCommand
from runtime.radio.proto import grSim_Packet_pb2, ssl_vision_wrapper_pb2
from runtime.world.types import BallState, RobotId, Team

__all__ = ["Detection", "Rig", "RigFault", "SimRig", "UdpRig", "decode_detections"]


class RigFault(RuntimeError):
    """The rig cannot go on (simulator error, robot outside the safe box, vision lost): the run stops."""


@dataclass(frozen=True, slots=True)
class Detection:
    """One camera frame, raw: capture time (s, mapped to the local clock), the robot under test and the ball."""

    t: float  # capture time on the local clock (capture clock + the smallest observed offset)
    t_capture: float  # as sent by vision
    t_recv: float  # local clock when received
    robot: tuple[float, float, float] | None  # x, y (m), heading (rad)
    ball: tuple[float, float] | None  # x, y (m)


def decode_detections(data: bytes, robot: RobotId, t_recv: float) -> tuple[float, tuple[float, float, float] | None,
                                                                           tuple[float, float] | None] | None:
    """(t_capture, robot pose, ball) from one SSL_WrapperPacket datagram; None if it has no usable detection."""
    pkt = ssl_vision_wrapper_pb2.SSL_WrapperPacket()
    try:
        pkt.ParseFromString(bytes(data))
    except Exception:  # malformed datagram: dropped (vision is lossy anyway)
        return None
    if not pkt.HasField("detection"):
        return None
    d = pkt.detection
    side = d.robots_blue if robot.team == "blue" else d.robots_yellow
    pose = None
    for r in side:
        if r.robot_id == robot.id and r.HasField("orientation") and math.isfinite(r.x + r.y + r.orientation):
            pose = (r.x / 1000.0, r.y / 1000.0, float(r.orientation))
    ball = None
    best = -1.0
    for b in d.balls:
        if b.confidence > best and math.isfinite(b.x + b.y):
            best, ball = b.confidence, (b.x / 1000.0, b.y / 1000.0)
    return float(d.t_capture), pose, ball


class Rig(Protocol):
    """A simulator or field the calibration drives, one frame at a time."""

    robot: RobotId
    period: float  # s between frames

    def frame(self, command: RobotCommand) -> list[Detection]:
        """Send ``command`` to the robot under test, wait one period, return the detections received."""
        ...

    def place(self, robot: tuple[float, float, float] | None = None,
              ball: tuple[float, float, float, float] | None = None) -> bool:
        """Teleport the robot (x, y, heading) and/or the ball (x, y, vx, vy); False if the rig cannot."""
        ...

    def now(self) -> float:
        """The local clock, s."""
        ...

    def faults(self) -> list[str]:
        """Errors the transport reported since the last call (a simulator error stops the run)."""
        ...

    def close(self) -> None: ...


@dataclass
class _Clock:
    """Capture clock -> local clock: plus the smallest ``t_recv - t_capture`` of the last ``window`` detections
    (a sliding minimum: a simulator running a little slower than real time, or stalling, must not pile up)."""

    window: int = 120
    recent: deque[float] = field(default_factory=deque)

    def map(self, t_capture: float, t_recv: float) -> float:
        self.recent.append(t_recv - t_capture)
        if len(self.recent) > self.window:
            self.recent.popleft()
        return t_capture + min(self.recent)


class UdpRig:
    """A real simulator or field: commands through a transport, raw detections from a vision receiver.

    Placement uses grSim replacement packets (``grsim://`` radio URLs); other transports cannot place, and the
    motions that need it ask the user (see :mod:`runtime.calibrate.motions`).
    """

    def __init__(self, transport: object, receiver: object, robot: RobotId, *, period: float = 1 / 60,
                 replacement: tuple[str, int] | None = None, clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        self.transport = transport
        self.receiver = receiver
        self.robot = robot
        self.period = period
        self._clock = clock
        self._sleep = sleep
        self._map = _Clock()
        self._next = clock()
        self._replacement = replacement
        self._sock: socket.socket | None = None
        if replacement is not None:
            self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)

    def now(self) -> float:
        return self._clock()

    def _drain(self) -> list[Detection]:
        out = []
        for data in self.receiver.poll():  # type: ignore[attr-defined]
            t_recv = self._clock()
            got = decode_detections(data, self.robot, t_recv)
            if got is None:
                continue
            tc, pose, ball = got
            out.append(Detection(self._map.map(tc, t_recv), tc, t_recv, pose, ball))
        return out

    def frame(self, command: RobotCommand) -> list[Detection]:
        self.transport.send([command], self.robot.team)  # type: ignore[attr-defined]
        self._next += self.period
        delay = self._next - self._clock()
        if delay > 0:
            self._sleep(delay)
        else:
            self._next = self._clock()
        return self._drain()

    def place(self, robot: tuple[float, float, float] | None = None,
              ball: tuple[float, float, float, float] | None = None) -> bool:
        if self._sock is None or self._replacement is None:
            return False
        pkt = grSim_Packet_pb2.grSim_Packet()
        if robot is not None:
            r = pkt.replacement.robots.add()
            r.id, r.yellowteam = self.robot.id, self.robot.team == "yellow"
            r.x, r.y, r.dir = robot[0], robot[1], math.degrees(robot[2])
            r.turnon = True
        if ball is not None:
            b = pkt.replacement.ball
            b.x, b.y, b.vx, b.vy = ball
        try:
            self._sock.sendto(pkt.SerializeToString(), self._replacement)
        except OSError as e:
            raise RigFault(f"cannot send a grSim replacement packet to {self._replacement}: {e}") from None
        return True

    def park_others(self, count: int = 16) -> bool:
        """Move every other robot (ids below ``count``, both teams) far outside the field and switch it off (a
        switched-off grSim robot stays a body where it is: it must be out of the way, not just invisible)."""
        if self._sock is None or self._replacement is None:
            return False
        pkt = grSim_Packet_pb2.grSim_Packet()
        for k, team in enumerate(("blue", "yellow")):
            for i in range(count):
                if (team, i) == (self.robot.team, self.robot.id):
                    continue
                r = pkt.replacement.robots.add()
                r.id, r.yellowteam, r.dir, r.turnon = i, team == "yellow", 0.0, False
                r.x, r.y = 20.0 + i, 20.0 + 5.0 * k
        try:
            self._sock.sendto(pkt.SerializeToString(), self._replacement)
        except OSError as e:
            raise RigFault(f"cannot send a grSim replacement packet to {self._replacement}: {e}") from None
        return True

    def faults(self) -> list[str]:
        fb = self.transport.poll_feedback()  # type: ignore[attr-defined]
        return [f"{e.code}: {e.message}" for e in fb.errors]

    def close(self) -> None:
        if self._sock is not None:
            self._sock.close()
            self._sock = None


@dataclass
class SimRig:
    """The built-in world as a simulator: each frame applies the command, steps ``period`` and publishes one
    vision frame (as SSL-Vision bytes, through :func:`decode_detections`), on a virtual clock. ``noise``: the
    standard deviation of the position noise (m) added to detections, from the seeded ``rng``. ``tick``: the
    local clock's advance per frame while the world (and its capture clock) steps ``period``."""

    world: object  # SimWorld / DelayedWorld
    robot: RobotId = RobotId("blue", 0)
    period: float = 1 / 60
    noise: float = 0.0
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    vision_latency: float = 0.0
    tick: float | None = None  # local seconds per frame (default ``period``): grSim steps 1/60 s per 17 ms tick
    _t: float = 0.0
    _map: _Clock = field(default_factory=_Clock)
    placements: int = 0

    def now(self) -> float:
        return self._t

    def frame(self, command: RobotCommand) -> list[Detection]:
        from runtime.radio.vision import encode_detection

        w = self.world
        w.step({self.robot: command.to_action()}, self.period)  # type: ignore[attr-defined]
        self._t += self.period if self.tick is None else self.tick
        rs = w.robot_state(self.robot)  # type: ignore[attr-defined]
        bs = w.ball_state()  # type: ignore[attr-defined]
        n = self.noise
        e = self.rng.normal(0.0, n, 4) if n > 0 else np.zeros(4)
        data = encode_detection(w.time, robots=[(self.robot, rs.x + e[0], rs.y + e[1], rs.theta)],  # type: ignore
                                balls=[(bs.x + e[2], bs.y + e[3])])
        got = decode_detections(data, self.robot, self._t + self.vision_latency)
        assert got is not None
        tc, pose, ball = got
        return [Detection(self._map.map(tc, self._t + self.vision_latency), tc, self._t + self.vision_latency,
                          pose, ball)]

    def place(self, robot: tuple[float, float, float] | None = None,
              ball: tuple[float, float, float, float] | None = None) -> bool:
        w = self.world
        if robot is not None:
            w.set_robot(self.robot, (robot[0], robot[1], robot[2]))  # type: ignore[attr-defined]
        if ball is not None:
            w.set_ball(BallState(*ball))  # type: ignore[attr-defined]
        self.placements += 1
        return True

    def faults(self) -> list[str]:
        return []

    def close(self) -> None:
        pass


def team_of(text: str) -> Team:
    if text not in ("blue", "yellow"):
        raise ValueError(f"team must be blue or yellow, got {text!r}")
    return text  # type: ignore[return-value]
