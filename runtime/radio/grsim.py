"""grSim legacy command protocol: ``grSim_Packet`` datagrams to grSim's command port (default 20011)."""

from __future__ import annotations

import math
import socket
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from runtime.world.types import Team

from .commands import RobotCommand
from .proto import grSim_Packet_pb2, grSim_Robotstatus_pb2
from .transport import Feedback, RobotFeedback, parse_complete
from .udp import UdpAddress, UdpCommandSender, drain, receiver_socket

GRSIM_DEFAULT_HOST = "127.0.0.1"
GRSIM_DEFAULT_PORT = 20011
GRSIM_STATUS_PORTS = {"blue": 30011, "yellow": 30012}
DEFAULT_CHIP_ANGLE_DEG = 45.0


def encode_grsim_commands(commands: Sequence[RobotCommand], team: Team, timestamp: float,
                          chip_angle_deg: float = DEFAULT_CHIP_ANGLE_DEG) -> bytes:
    """A serialized ``grSim_Packet`` carrying ``grSim_Commands`` for ``team``.

    Velocities are sent as veltangent (forward), velnormal (left), velangular; ``wheelsspeed`` is false.
    A straight kick sets ``kickspeedx`` to the ball speed; a chip splits the ball speed at
    ``chip_angle_deg`` above the ground into ``kickspeedx`` (horizontal) and ``kickspeedz`` (vertical).
    """
    pkt = grSim_Packet_pb2.grSim_Packet()
    cmds = pkt.commands
    cmds.timestamp = float(timestamp)
    cmds.isteamyellow = team == "yellow"
    a = math.radians(chip_angle_deg)
    for c in commands:
        rc = cmds.robot_commands.add()
        rc.id = c.id
        if c.kick_speed > 0 and c.chip:
            rc.kickspeedx = c.kick_speed * math.cos(a)
            rc.kickspeedz = c.kick_speed * math.sin(a)
        else:
            rc.kickspeedx = max(c.kick_speed, 0.0)
            rc.kickspeedz = 0.0
        rc.veltangent = c.forward
        rc.velnormal = c.left
        rc.velangular = c.angular
        rc.spinner = c.dribbler
        rc.wheelsspeed = False
    return pkt.SerializeToString()


@dataclass(frozen=True, slots=True)
class GrSimFrame:
    """A decoded ``grSim_Packet`` command frame (what a grSim-like receiver sees)."""

    team: Team
    timestamp: float
    commands: list[RobotCommand]


def decode_grsim_packet(data: bytes) -> GrSimFrame:
    """Decode a ``grSim_Packet`` (raises ValueError if it is malformed or carries no commands)."""
    pkt = parse_complete(grSim_Packet_pb2.grSim_Packet(), data)
    if not pkt.HasField("commands"):
        raise ValueError("grSim_Packet without commands")
    out = []
    for rc in pkt.commands.robot_commands:
        chip = rc.kickspeedz > 0
        kick = math.hypot(rc.kickspeedx, rc.kickspeedz) if chip else rc.kickspeedx
        out.append(RobotCommand(id=rc.id, forward=rc.veltangent, left=rc.velnormal, angular=rc.velangular,
                                kick_speed=kick, chip=chip, dribbler=rc.spinner))
    return GrSimFrame(team="yellow" if pkt.commands.isteamyellow else "blue",
                      timestamp=pkt.commands.timestamp, commands=out)


def encode_robots_status(status: Sequence[RobotFeedback]) -> bytes:
    """Serialize grSim's ``Robots_Status`` (used by tests and fake simulators)."""
    msg = grSim_Robotstatus_pb2.Robots_Status()
    for r in status:
        msg.robots_status.add(robot_id=r.id, infrared=bool(r.infrared), flat_kick=bool(r.flat_kick),
                              chip_kick=bool(r.chip_kick))
    return msg.SerializeToString()


def decode_robots_status(data: bytes, team: Team | None) -> list[RobotFeedback]:
    """Decode grSim's ``Robots_Status`` (raises ValueError if malformed)."""
    msg = parse_complete(grSim_Robotstatus_pb2.Robots_Status(), data)
    return [RobotFeedback(team=team, id=r.robot_id, infrared=r.infrared, flat_kick=r.flat_kick,
                          chip_kick=r.chip_kick)
            for r in msg.robots_status]


class GrSimTransport(UdpCommandSender):
    """Sends ``grSim_Packet`` datagrams to grSim; optionally listens for its ``Robots_Status``.

    ``status_port``: grSim sends robot status to 30011 (blue) / 30012 (yellow) on the host it runs on;
    pass that port to read it in :meth:`poll_feedback` (``grsim://...?status=auto`` picks the team's port).
    """

    name = "grsim"
    what = "grSim"

    def __init__(self, host: str = GRSIM_DEFAULT_HOST, port: int = GRSIM_DEFAULT_PORT, *,
                 status_port: int | None = None, chip_angle_deg: float = DEFAULT_CHIP_ANGLE_DEG,
                 clock: Callable[[], float] = time.time, sock: socket.socket | None = None) -> None:
        super().__init__(sock)
        self.host, self.port = host, port
        self.chip_angle_deg = chip_angle_deg
        self._clock = clock
        self._status: socket.socket | None = None
        self._status_team: Team | None = None
        if status_port is not None:
            self._status = receiver_socket(UdpAddress("0.0.0.0", status_port))

    def send(self, commands: Sequence[RobotCommand], team: Team) -> None:
        if self._sock is None:
            return
        self._status_team = team
        data = encode_grsim_commands(commands, team, self._clock(), self.chip_angle_deg)
        self._send_datagram(data, self.host, self.port, len(commands))

    def poll_feedback(self) -> Feedback:
        fb = Feedback()
        if self._sock is not None:
            # grSim does not answer on the command socket; only ICMP errors show up here
            drain(self._sock, errors=self._icmp)
        self._note_icmp(f"{self.host}:{self.port}")
        if self._status is not None:
            for data in drain(self._status):
                try:
                    fb.robots.extend(decode_robots_status(data, self._status_team))
                    self.stats.feedback_packets += 1
                except ValueError:
                    self.stats.feedback_malformed += 1
        return fb

    def close(self) -> None:
        for s in (self._sock, self._status):
            if s is not None:
                s.close()
        self._sock = self._status = None
