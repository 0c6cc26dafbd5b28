"""The game controller's TCP protocols: the auto-referee connection and the CI connection.

Both carry protobuf messages each preceded by its length as a varint (``sslconn`` in the league's
ssl-game-controller). Auto-referee (:10007, ``ssl_gc_rcon_autoref.proto``): the controller greets with a
``ControllerReply``, the client registers with an identifier (``AutoRefRegistration``), then sends
``AutoRefToController`` messages with game events, each answered by a reply. CI (:10009, ``ssl_gc_ci.proto``):
the client sends ``CiInput`` (the controller's clock in nanoseconds, tracker frames, API changes such as a new
command) and reads back ``CiOutput`` with the newest ``Referee`` message, so a test runs deterministically.
"""

from __future__ import annotations

import socket
from typing import Any

from google.protobuf.internal.decoder import _DecodeVarint  # type: ignore[attr-defined]
from google.protobuf.internal.encoder import _VarintBytes  # type: ignore[attr-defined]

from runtime.radio.proto import (
    ssl_gc_api_pb2,
    ssl_gc_change_pb2,
    ssl_gc_ci_pb2,
    ssl_gc_common_pb2,
    ssl_gc_rcon_autoref_pb2,
    ssl_gc_rcon_pb2,
    ssl_gc_state_pb2,
)

from .events import GameEvent, to_proto

AUTOREF_DEFAULT_PORT = 10007
CI_DEFAULT_PORT = 10009
_MAX_MESSAGE = 1 << 20


class RconError(RuntimeError):
    """The controller refused, closed the connection or sent something that does not decode."""


def delimited(data: bytes) -> bytes:
    """``data`` preceded by its length as a varint (one message on the stream)."""
    return bytes(_VarintBytes(len(data))) + data


class DelimitedStream:
    """Reads varint-length-delimited messages from a connected TCP socket (blocking, with its timeout)."""

    def __init__(self, sock: socket.socket) -> None:
        self.sock = sock
        self._buf = b""

    def _fill(self) -> None:
        try:
            chunk = self.sock.recv(65536)
        except TimeoutError:
            raise RconError("the game controller did not answer in time") from None
        if not chunk:
            raise RconError("the game controller closed the connection")
        self._buf += chunk

    def read(self) -> bytes:
        while True:
            try:
                n, pos = _DecodeVarint(self._buf, 0)
            except IndexError:  # not all of the length yet
                n, pos = -1, 0
            if n > _MAX_MESSAGE:
                raise RconError(f"message of {n} bytes announced: not a game controller stream")
            if n >= 0 and len(self._buf) >= pos + n:
                data, self._buf = self._buf[pos:pos + n], self._buf[pos + n:]
                return data
            self._fill()

    def send(self, msg: Any) -> None:
        self.sock.sendall(delimited(msg.SerializeToString()))


def _connect(host: str, port: int, timeout: float) -> socket.socket:
    try:
        sock = socket.create_connection((host, port), timeout=timeout)
    except OSError as e:
        raise RconError(f"cannot connect to the game controller at {host}:{port}: {e.strerror or e}") from None
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return sock


class AutoRefClient:
    """An auto-referee's connection to the game controller: :meth:`register` once, then :meth:`send` events."""

    def __init__(self, host: str = "127.0.0.1", port: int = AUTOREF_DEFAULT_PORT, *,
                 identifier: str = "tactic-dsl", timeout: float = 5.0) -> None:
        self.identifier = identifier
        self._sock = _connect(host, port, timeout)
        self._stream = DelimitedStream(self._sock)
        self.sent = 0
        self.rejected: list[str] = []

    def _reply(self) -> Any:
        msg = ssl_gc_rcon_autoref_pb2.ControllerToAutoRef()
        msg.ParseFromString(self._stream.read())
        return msg.controller_reply

    def register(self) -> None:
        """Read the greeting, send the registration; RconError if the controller rejects it."""
        self._reply()
        self._stream.send(ssl_gc_rcon_autoref_pb2.AutoRefRegistration(identifier=self.identifier))
        reply = self._reply()
        if reply.status_code != ssl_gc_rcon_pb2.ControllerReply.OK:
            raise RconError(f"the game controller rejected auto-referee {self.identifier!r}: {reply.reason}")

    def send(self, event: GameEvent) -> bool:
        """Send one game event; True if the controller accepted it (its reason is kept in :attr:`rejected`)."""
        msg = ssl_gc_rcon_autoref_pb2.AutoRefToController()
        msg.game_event.CopyFrom(to_proto(event))
        self._stream.send(msg)
        self.sent += 1
        reply = self._reply()
        if reply.status_code != ssl_gc_rcon_pb2.ControllerReply.OK:
            self.rejected.append(reply.reason)
            return False
        return True

    def close(self) -> None:
        self._sock.close()


_COMMAND = ssl_gc_state_pb2.Command.Type
_TEAMS = {"YELLOW": ssl_gc_common_pb2.YELLOW, "BLUE": ssl_gc_common_pb2.BLUE}
# Referee command name -> (state Command type, team suffix or None)
_COMMANDS: dict[str, str] = {"HALT": "HALT", "STOP": "STOP", "NORMAL_START": "NORMAL_START",
                             "FORCE_START": "FORCE_START", "PREPARE_KICKOFF": "KICKOFF",
                             "PREPARE_PENALTY": "PENALTY", "DIRECT_FREE": "DIRECT", "TIMEOUT": "TIMEOUT",
                             "BALL_PLACEMENT": "BALL_PLACEMENT"}


def command_change(command: str) -> Any:
    """An API ``Input`` that makes the controller issue ``command`` (a Referee command name)."""
    head, _, colour = command.rpartition("_")
    if colour in _TEAMS and head in _COMMANDS:
        kind, team = _COMMANDS[head], _TEAMS[colour]
    elif command in _COMMANDS:
        kind, team = _COMMANDS[command], ssl_gc_common_pb2.UNKNOWN
    else:
        raise ValueError(f"no game-controller command for {command!r}")
    change = ssl_gc_change_pb2.Change()
    change.new_command_change.command.type = _COMMAND.Value(kind)
    change.new_command_change.command.for_team = team
    return ssl_gc_api_pb2.Input(change=change)


class CiClient:
    """The CI connection: :meth:`tick` advances the controller's clock and returns the Referee it answers with."""

    def __init__(self, host: str = "127.0.0.1", port: int = CI_DEFAULT_PORT, *, timeout: float = 5.0) -> None:
        self._sock = _connect(host, port, timeout)
        self._stream = DelimitedStream(self._sock)

    def send(self, timestamp_ns: int, *, api_inputs: list[Any] | None = None, tracker: Any = None) -> None:
        msg = ssl_gc_ci_pb2.CiInput(timestamp=int(timestamp_ns))
        if api_inputs:
            msg.api_inputs.extend(api_inputs)
        if tracker is not None:
            msg.tracker_packet.CopyFrom(tracker)
        self._stream.send(msg)

    def read(self) -> Any:
        """The next ``CiOutput``'s Referee message (serialised bytes: decode with ``decode_referee``)."""
        out = ssl_gc_ci_pb2.CiOutput()
        out.ParseFromString(self._stream.read())
        if not out.HasField("referee_msg"):
            raise RconError("CI output without a referee message")
        return out.referee_msg.SerializeToString()

    def tick(self, timestamp_ns: int, *, api_inputs: list[Any] | None = None, tracker: Any = None) -> bytes:
        self.send(timestamp_ns, api_inputs=api_inputs, tracker=tracker)
        return self.read()

    def close(self) -> None:
        self._sock.close()


def tracker_packet(ws: Any, frame_number: int, *, source: str = "tactic-dsl", uuid: str = "tactic-dsl-tracker"
                   ) -> Any:
    """A ``TrackerWrapperPacket`` of a world state (SSL-Vision frame, metres): what the CI connection feeds the
    controller so it knows where the ball and the robots are (ball placement, its own checks)."""
    from runtime.radio.proto import ssl_vision_wrapper_tracked_pb2

    pkt = ssl_vision_wrapper_tracked_pb2.TrackerWrapperPacket(uuid=uuid, source_name=source)
    fr = pkt.tracked_frame
    fr.frame_number = frame_number
    fr.timestamp = float(ws.t)
    b = fr.balls.add()
    b.pos.x, b.pos.y, b.pos.z = ws.ball.x, ws.ball.y, ws.ball.z
    b.vel.x, b.vel.y, b.vel.z = ws.ball.vx, ws.ball.vy, 0.0
    b.visibility = 1.0
    for rid, r in sorted(ws.robots.items()):
        tr = fr.robots.add()
        tr.robot_id.id = rid.id
        tr.robot_id.team = _TEAMS[rid.team.upper()]
        tr.pos.x, tr.pos.y = r.x, r.y
        tr.orientation = r.theta
        tr.vel.x, tr.vel.y = r.vx, r.vy
        tr.vel_angular = r.w
        tr.visibility = 1.0
    return pkt
