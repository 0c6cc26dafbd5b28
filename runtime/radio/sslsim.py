"""Official SSL simulation protocol: ``RobotControl`` to the team control port, ``RobotControlResponse`` back.

Blue robots are controlled on UDP 10301, yellow on 10302 (10300 is simulator control). Each command
datagram is answered on the same socket; answers are read without blocking in :meth:`poll_feedback`.
"""

from __future__ import annotations

import socket
from collections.abc import Sequence

from google.protobuf import unknown_fields
from google.protobuf.message import DecodeError

from runtime.world.types import Team

from .commands import RobotCommand
from .proto import (
    ssl_simulation_error_pb2,
    ssl_simulation_robot_control_pb2,
    ssl_simulation_robot_feedback_legacy_pb2,
    ssl_simulation_robot_feedback_pb2,
)
from .transport import Feedback, RobotFeedback, SimulatorFault, parse_complete
from .udp import UdpCommandSender, drain

SSLSIM_DEFAULT_HOST = "127.0.0.1"
SSLSIM_CONTROL_PORT = 10300
SSLSIM_TEAM_PORTS: dict[Team, int] = {"blue": 10301, "yellow": 10302}
DEFAULT_CHIP_ANGLE_DEG = 45.0
DEFAULT_DRIBBLER_RPM = 1000.0


def encode_robot_control(commands: Sequence[RobotCommand], chip_angle_deg: float = DEFAULT_CHIP_ANGLE_DEG,
                         dribbler_rpm: float = DEFAULT_DRIBBLER_RPM) -> bytes:
    """A serialized ``RobotControl``: one ``RobotCommand`` with ``MoveLocalVelocity`` per robot.

    ``kick_speed`` is the absolute ball speed; a chip sets ``kick_angle`` to ``chip_angle_deg``.
    The dribbler is sent as ``dribbler_rpm`` when on, 0 when off.
    """
    msg = ssl_simulation_robot_control_pb2.RobotControl()
    for c in commands:
        rc = msg.robot_commands.add()
        rc.id = c.id
        lv = rc.move_command.local_velocity
        lv.forward = c.forward
        lv.left = c.left
        lv.angular = c.angular
        rc.kick_speed = max(c.kick_speed, 0.0)
        rc.kick_angle = chip_angle_deg if (c.chip and c.kick_speed > 0) else 0.0
        rc.dribbler_speed = dribbler_rpm if c.dribbler else 0.0
    return msg.SerializeToString()


def decode_robot_control(data: bytes) -> list[RobotCommand]:
    """Decode a ``RobotControl`` (as a simulator would); raises ValueError if malformed.

    Only local-velocity moves are mapped back; robots with another move kind decode with zero velocity.
    """
    msg = parse_complete(ssl_simulation_robot_control_pb2.RobotControl(), data)
    out = []
    for rc in msg.robot_commands:
        fwd = left = ang = 0.0
        if rc.HasField("move_command") and rc.move_command.WhichOneof("command") == "local_velocity":
            lv = rc.move_command.local_velocity
            fwd, left, ang = lv.forward, lv.left, lv.angular
        out.append(RobotCommand(id=rc.id, forward=fwd, left=left, angular=ang, kick_speed=rc.kick_speed,
                                chip=rc.kick_angle > 0, dribbler=rc.dribbler_speed > 0))
    return out


def encode_robot_control_response(feedback: Sequence[RobotFeedback] = (),
                                  errors: Sequence[SimulatorFault] = ()) -> bytes:
    """Serialize a ``RobotControlResponse`` (current revision; used by tests and fake simulators)."""
    msg = ssl_simulation_robot_feedback_pb2.RobotControlResponse()
    for e in errors:
        msg.errors.add(code=e.code, message=e.message)
    for f in feedback:
        rf = msg.feedback.add(id=f.id)
        if f.ball_contact is not None:
            rf.dribbler_ball_contact = f.ball_contact
    return msg.SerializeToString()


def error_message(err: ssl_simulation_error_pb2.SimulatorError) -> str:
    """A ``SimulatorError``'s message in either revision: the current one has it in field 3 (field 2 is
    ``unsupported_capability``), the ER-Force simulator sends the older revision's field 2 string, which
    decodes as an unknown field (its errors used to arrive with the code only)."""
    if err.message:
        return err.message
    for f in unknown_fields.UnknownFieldSet(err):
        if f.field_number == 2 and f.wire_type == 2:  # length-delimited: the old revision's message string
            return bytes(f.data).decode("utf-8", errors="replace")
    return ""


def decode_robot_control_response(data: bytes, team: Team | None) -> Feedback:
    """Decode a ``RobotControlResponse``; raises ValueError if it is malformed.

    Both the current revision (``RobotFeedback.id`` is a uint32) and the older one still used by
    grSim (``id`` is a ``RobotId`` message) are understood.
    """
    cur = ssl_simulation_robot_feedback_pb2.RobotControlResponse()
    try:
        cur.ParseFromString(data)
        ok = cur.IsInitialized()
    except DecodeError:
        ok = False
    fb = Feedback()
    if ok:
        fb.errors = [SimulatorFault(code=e.code, message=error_message(e)) for e in cur.errors]
        fb.robots = [RobotFeedback(team=team, id=f.id,
                                   ball_contact=f.dribbler_ball_contact if f.HasField("dribbler_ball_contact")
                                   else None)
                     for f in cur.feedback]
        return fb
    old = ssl_simulation_robot_feedback_legacy_pb2.LegacyRobotControlResponse()
    try:
        old.ParseFromString(data)
    except DecodeError as e:
        raise ValueError(f"malformed RobotControlResponse: {e}") from None
    if not old.IsInitialized():
        raise ValueError("RobotControlResponse with missing required fields")
    fb.errors = [SimulatorFault(code=e.code, message=error_message(e)) for e in old.errors]
    for f in old.feedback:
        t: Team | None = "yellow" if f.id.team == 1 else "blue" if f.id.team == 2 else team
        contact = f.dribbler_ball_contact if f.HasField("dribbler_ball_contact") else None
        fb.robots.append(RobotFeedback(team=t, id=f.id.id, ball_contact=contact))
    return fb


class SslSimTransport(UdpCommandSender):
    """Sends ``RobotControl`` to an SSL-protocol simulator and reads its ``RobotControlResponse``s.

    ``port=None`` picks the team's control port (blue 10301, yellow 10302) at the first send.
    Simulator errors are counted in ``stats.sim_errors``, kept in ``stats.last_error`` and returned by
    :meth:`poll_feedback`.
    """

    name = "sslsim"
    what = "SSL simulator"

    def __init__(self, host: str = SSLSIM_DEFAULT_HOST, port: int | None = None, *,
                 chip_angle_deg: float = DEFAULT_CHIP_ANGLE_DEG, dribbler_rpm: float = DEFAULT_DRIBBLER_RPM,
                 sock: socket.socket | None = None) -> None:
        super().__init__(sock)
        self.host, self.port = host, port
        self.chip_angle_deg = chip_angle_deg
        self.dribbler_rpm = dribbler_rpm
        self._team: Team | None = None

    def send(self, commands: Sequence[RobotCommand], team: Team) -> None:
        if self._sock is None:
            return
        self._team = team
        port = self.port if self.port is not None else SSLSIM_TEAM_PORTS[team]
        data = encode_robot_control(commands, self.chip_angle_deg, self.dribbler_rpm)
        self._send_datagram(data, self.host, port, len(commands))

    def poll_feedback(self) -> Feedback:
        fb = Feedback()
        if self._sock is None:
            return fb
        for data in drain(self._sock, errors=self._icmp):
            try:
                got = decode_robot_control_response(data, self._team)
            except ValueError:
                self.stats.feedback_malformed += 1
                continue
            self.stats.feedback_packets += 1
            fb.robots.extend(got.robots)
            fb.errors.extend(got.errors)
        self._note_icmp(self.host)
        if fb.errors:
            self.stats.sim_errors += len(fb.errors)
            e = fb.errors[-1]
            self.stats.note_error(f"simulator error {e.code}: {e.message}")
        return fb

    def close(self) -> None:
        if self._sock is not None:
            self._sock.close()
        self._sock = None
