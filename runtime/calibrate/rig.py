"""What `tactic calibrate` talks to: a *rig* takes one frame of commands for the robot under test, places the ball
and the robot when it can (grSim replacement packets), and returns what vision saw, raw (no tracking filter:
filters bias fits).

* :class:`UdpRig`: a simulator or real field over the project's own transports (``--radio`` URL, see
  :func:`runtime.radio.open_transport`) and vision receiver (``--vision`` URL); real clock and sleep. It places
  through a placer: :class:`GrSimPlacer` (grSim replacement packets on its command port) or
  :class:`SslSimPlacer` (SSL simulation protocol ``SimulatorControl`` teleports on port 10300: the ER-Force
  simulator, and grSim, which speaks it too).
* :class:`PromptRig`: a real field. Around any rig, it cannot teleport: it asks a person to put the ball down
  (the calibration drives the robot to its start poses itself, and kicks the ball for the ball shots).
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
from runtime.radio.proto import (
    grSim_Packet_pb2,
    ssl_gc_common_pb2,
    ssl_simulation_control_pb2,
    ssl_vision_wrapper_pb2,
)
from runtime.world.types import BallState, RobotId, Team

__all__ = ["Detection", "Rig", "RigFault", "SimRig", "UdpRig", "GrSimPlacer", "SslSimPlacer", "PromptRig",
           "decode_detections"]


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
    can_teleport: bool  # place() can put the robot somewhere (else the calibration drives it there)
    can_throw: bool  # place() can give the ball a velocity (else the ball shots are kicks)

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


Pose = tuple[float, float, float]
BallPlace = tuple[float, float, float, float]


def _off_spot(rid: RobotId) -> tuple[float, float]:
    """Where a robot that is not under test is parked: far outside the walls, one spot per robot (a
    switched-off grSim robot stays a body where it is)."""
    return (20.0 + rid.id, 20.0 if rid.team == "blue" else 25.0)


class GrSimPlacer:
    """grSim replacement packets (``grSim_Packet.replacement``) on grSim's command port."""

    name = "grSim replacement"

    def __init__(self, addr: tuple[str, int]) -> None:
        self.addr = addr
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)

    def _send(self, pkt: grSim_Packet_pb2.grSim_Packet) -> None:
        try:
            self._sock.sendto(pkt.SerializeToString(), self.addr)
        except OSError as e:
            raise RigFault(f"cannot send a grSim replacement packet to {self.addr}: {e}") from None

    def place(self, rid: RobotId, robot: Pose | None, ball: BallPlace | None) -> None:
        pkt = grSim_Packet_pb2.grSim_Packet()
        if robot is not None:
            pkt.replacement.robots.add(x=robot[0], y=robot[1], dir=math.degrees(robot[2]), id=rid.id,
                                       yellowteam=rid.team == "yellow", turnon=True)
        if ball is not None:
            b = pkt.replacement.ball
            b.x, b.y, b.vx, b.vy = ball
        self._send(pkt)

    def park(self, others: list[RobotId]) -> None:
        pkt = grSim_Packet_pb2.grSim_Packet()
        for r in others:
            x, y = _off_spot(r)
            pkt.replacement.robots.add(x=x, y=y, dir=0.0, id=r.id, yellowteam=r.team == "yellow", turnon=False)
        self._send(pkt)

    def faults(self) -> list[str]:
        return []

    def close(self) -> None:
        self._sock.close()


class SslSimPlacer:
    """SSL simulation protocol teleports: ``SimulatorCommand{control{teleport_robot, teleport_ball}}`` to the
    simulator control port (10300). Full states are sent (some simulators ignore partial teleports); errors in
    the ``SimulatorResponse`` (grSim answers every command, the ER-Force simulator only on errors) are faults."""

    name = "SSL simulation control"

    def __init__(self, addr: tuple[str, int]) -> None:
        self.addr = addr
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.setblocking(False)
        self.responses = 0

    @staticmethod
    def _team(rid: RobotId) -> int:
        return ssl_gc_common_pb2.Team.Value("YELLOW" if rid.team == "yellow" else "BLUE")

    @staticmethod
    def encode(rid: RobotId, robot: Pose | None, ball: BallPlace | None,
               off: tuple[RobotId, ...] = ()) -> bytes:
        cmd = ssl_simulation_control_pb2.SimulatorCommand()
        ctl = cmd.control
        if robot is not None:
            t = ctl.teleport_robot.add(x=robot[0], y=robot[1], orientation=robot[2], v_x=0.0, v_y=0.0,
                                       v_angular=0.0, present=True)
            t.id.id, t.id.team = rid.id, SslSimPlacer._team(rid)
        for r in off:
            x, y = _off_spot(r)
            t = ctl.teleport_robot.add(x=x, y=y, orientation=0.0, present=False)
            t.id.id, t.id.team = r.id, SslSimPlacer._team(r)
        if ball is not None:
            b = ctl.teleport_ball
            b.x, b.y, b.z, b.vx, b.vy, b.vz = ball[0], ball[1], 0.0, ball[2], ball[3], 0.0
        return cmd.SerializeToString()

    def _send(self, data: bytes) -> None:
        try:
            self._sock.sendto(data, self.addr)
        except OSError as e:
            raise RigFault(f"cannot send a SimulatorCommand to {self.addr}: {e}") from None

    def place(self, rid: RobotId, robot: Pose | None, ball: BallPlace | None) -> None:
        self._send(self.encode(rid, robot, ball))

    def park(self, others: list[RobotId]) -> None:
        self._send(self.encode(others[0], None, None, tuple(others)) if others else b"")

    def faults(self) -> list[str]:
        out = []
        while True:
            try:
                data = self._sock.recv(65536)
            except (BlockingIOError, InterruptedError):
                break
            except OSError as e:  # e.g. ICMP port unreachable: nothing listens on the control port
                out.append(f"simulator control {self.addr[0]}:{self.addr[1]}: {e}")
                break
            self.responses += 1
            resp = ssl_simulation_control_pb2.SimulatorResponse()
            try:
                resp.ParseFromString(data)
            except Exception:  # a reply we cannot read is no fault of the run
                continue
            out += [f"{e.code}: {e.message}" for e in resp.errors]
        return out

    def close(self) -> None:
        self._sock.close()


class UdpRig:
    """A real simulator or field: commands through a transport, raw detections from a vision receiver, placement
    through ``placer`` (None: this rig cannot place; wrap it in :class:`PromptRig` for a real field)."""

    def __init__(self, transport: object, receiver: object, robot: RobotId, *, period: float = 1 / 60,
                 replacement: tuple[str, int] | None = None, placer: GrSimPlacer | SslSimPlacer | None = None,
                 clock: Callable[[], float] = time.monotonic, sleep: Callable[[float], None] = time.sleep) -> None:
        self.transport = transport
        self.receiver = receiver
        self.robot = robot
        self.period = period
        self._clock = clock
        self._sleep = sleep
        self._map = _Clock()
        self._next = clock()
        if placer is None and replacement is not None:
            placer = GrSimPlacer(replacement)
        self.placer = placer
        self.can_teleport = self.can_throw = placer is not None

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

    def place(self, robot: Pose | None = None, ball: BallPlace | None = None) -> bool:
        if self.placer is None:
            return False
        self.placer.place(self.robot, robot, ball)
        return True

    def park_others(self, count: int = 16) -> bool:
        """Move every other robot (ids below ``count``, both teams) far outside the field and switch it off (a
        switched-off grSim robot stays a body where it is: it must be out of the way, not just invisible)."""
        if self.placer is None:
            return False
        others = [RobotId(team, i) for team in ("blue", "yellow") for i in range(count)  # type: ignore[arg-type]
                  if (team, i) != (self.robot.team, self.robot.id)]
        self.placer.park(others)
        return True

    def faults(self) -> list[str]:
        fb = self.transport.poll_feedback()  # type: ignore[attr-defined]
        out = [f"{e.code}: {e.message}" for e in fb.errors]
        if self.placer is not None:
            out += self.placer.faults()
        return out

    def close(self) -> None:
        if self.placer is not None:
            self.placer.close()
            self.placer = None


class PromptRig:
    """A real field around ``inner`` (any rig): nothing can be teleported. A ball placement asks a person
    (``ask``: shows the text, returns when they are done; ``input`` on a terminal); the calibration checks the
    ball with vision and drives the robot to its start poses itself. A moving ball cannot be placed: the ball
    shots become kicks by the robot."""

    can_teleport = False
    can_throw = False

    def __init__(self, inner: Rig, ask: Callable[[str], object]) -> None:
        self.inner = inner
        self.ask = ask
        self.robot = inner.robot
        self.period = inner.period
        self.prompts = 0

    def frame(self, command: RobotCommand) -> list[Detection]:
        return self.inner.frame(command)

    def now(self) -> float:
        return self.inner.now()

    def place(self, robot: Pose | None = None, ball: BallPlace | None = None) -> bool:
        if robot is not None or ball is None or ball[2] != 0.0 or ball[3] != 0.0:
            return False
        self.prompts += 1
        self.ask(f"put the ball down at x = {ball[0]:.2f} m, y = {ball[1]:.2f} m (SSL-Vision field "
                 "coordinates), step out of the box, then press Enter")
        return True

    def faults(self) -> list[str]:
        return self.inner.faults()

    def close(self) -> None:
        self.inner.close()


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
    can_teleport: bool = True
    can_throw: bool = True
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
