"""The transport interface every radio emitter implements, plus the in-memory and JSON-lines transports.

A transport takes one frame's commands for one team (``send``), returns whatever feedback arrived
since the last call without blocking (``poll_feedback``) and releases its resources (``close``).
Transports never raise on transient I/O errors during ``send``/``poll_feedback``: they count them in
``stats`` (a control loop must keep running to be able to send stop commands).
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import IO, Protocol, TypeVar, runtime_checkable

from google.protobuf.message import DecodeError, Message

from runtime.world.types import Team

from .commands import RobotCommand

M = TypeVar("M", bound=Message)


def parse_complete(msg: M, data: bytes) -> M:
    """Parse a datagram into ``msg``; ValueError if it is malformed or misses required fields."""
    name = msg.DESCRIPTOR.name
    try:
        msg.ParseFromString(data)
    except DecodeError as e:
        raise ValueError(f"malformed {name}: {e}") from None
    if not msg.IsInitialized():
        raise ValueError(f"{name} with missing required fields")
    return msg


@dataclass(frozen=True, slots=True)
class RobotFeedback:
    """What a simulator or robot reported about one robot (fields it does not report are None)."""

    team: Team | None
    id: int
    ball_contact: bool | None = None  # dribbler touches the ball (SSL simulation protocol)
    infrared: bool | None = None  # break-beam (grSim Robot_Status)
    flat_kick: bool | None = None
    chip_kick: bool | None = None


@dataclass(frozen=True, slots=True)
class SimulatorFault:
    """An error reported by a simulator (SSL simulation protocol ``SimulatorError``)."""

    code: str
    message: str = ""


@dataclass(slots=True)
class Feedback:
    """Everything received since the previous ``poll_feedback``."""

    robots: list[RobotFeedback] = field(default_factory=list)
    errors: list[SimulatorFault] = field(default_factory=list)

    def __bool__(self) -> bool:
        return bool(self.robots or self.errors)


@dataclass(slots=True)
class TransportStats:
    """Counters a transport keeps (cumulative)."""

    frames: int = 0  # send() calls
    commands: int = 0  # robot commands sent
    bytes: int = 0  # bytes written/sent
    send_errors: int = 0  # I/O errors while sending (the frame was lost)
    short_writes: int = 0  # writes that took only part of a frame batch (serial radio)
    feedback_packets: int = 0  # feedback datagrams decoded
    feedback_malformed: int = 0  # feedback datagrams that did not decode
    sim_errors: int = 0  # SimulatorError entries received
    last_error: str | None = None  # text of the most recent I/O error or simulator error

    def note_error(self, text: str) -> None:
        self.last_error = text


@runtime_checkable
class Transport(Protocol):
    """Where commands go: a simulator, a radio, a file."""

    name: str
    stats: TransportStats

    def send(self, commands: Sequence[RobotCommand], team: Team) -> None:
        """Emit one frame's commands for ``team``'s robots."""
        ...

    def poll_feedback(self) -> Feedback:
        """Non-blocking: feedback and errors received since the last call."""
        ...

    def close(self) -> None:
        """Release sockets/files; further sends are no-ops."""
        ...


class MockTransport:
    """Keeps every frame in memory; feedback to be returned can be queued with :meth:`push_feedback`."""

    name = "mock"

    def __init__(self) -> None:
        self.stats = TransportStats()
        self.frames: list[tuple[Team, list[RobotCommand]]] = []
        self.closed = False
        self._feedback = Feedback()

    def send(self, commands: Sequence[RobotCommand], team: Team) -> None:
        if self.closed:
            return
        self.frames.append((team, list(commands)))
        self.stats.frames += 1
        self.stats.commands += len(commands)

    def push_feedback(self, fb: Feedback) -> None:
        self._feedback.robots.extend(fb.robots)
        self._feedback.errors.extend(fb.errors)

    def poll_feedback(self) -> Feedback:
        fb, self._feedback = self._feedback, Feedback()
        self.stats.sim_errors += len(fb.errors)
        return fb

    def close(self) -> None:
        self.closed = True

    @property
    def last(self) -> dict[int, RobotCommand]:
        """The most recent frame's commands by robot id (empty before the first send)."""
        return {c.id: c for c in self.frames[-1][1]} if self.frames else {}

    def last_command(self, robot_id: int) -> RobotCommand | None:
        """The latest command sent to ``robot_id`` in any frame."""
        for _team, cmds in reversed(self.frames):
            for c in cmds:
                if c.id == robot_id:
                    return c
        return None


class JsonlTransport:
    """Dry run: one JSON object per frame, one line each, to a file or stdout (``path="-"``).

    Line format: ``{"seq": n, "t": wall_time_s, "team": "blue", "commands": [{"id": 0, "forward": ...,
    "left": ..., "angular": ..., "kick_speed": ..., "chip": false, "dribbler": false}, ...]}``.
    """

    name = "jsonl"

    def __init__(self, path: str = "-", *, stream: IO[str] | None = None,
                 clock: Callable[[], float] = time.time) -> None:
        self.stats = TransportStats()
        self.path = path
        self._clock = clock
        self._seq = 0
        self._own = False
        if stream is not None:
            self._out: IO[str] | None = stream
        elif path == "-":
            self._out = sys.stdout
        else:
            self._out = open(path, "a", encoding="utf-8")  # noqa: SIM115 - owned, closed in close()
            self._own = True

    def send(self, commands: Sequence[RobotCommand], team: Team) -> None:
        if self._out is None:
            return
        rec = {"seq": self._seq, "t": round(self._clock(), 6), "team": team,
               "commands": [c.to_dict() for c in commands]}
        line = json.dumps(rec, separators=(",", ":"), allow_nan=False) + "\n"
        self._seq += 1
        try:
            self._out.write(line)
            self._out.flush()
        except (OSError, ValueError) as e:
            self.stats.send_errors += 1
            self.stats.note_error(f"jsonl write failed: {e}")
            return
        self.stats.frames += 1
        self.stats.commands += len(commands)
        self.stats.bytes += len(line)

    def poll_feedback(self) -> Feedback:
        return Feedback()

    def close(self) -> None:
        if self._out is not None and self._own:
            self._out.close()
        self._out = None


def read_jsonl(path: str) -> list[tuple[Team, list[RobotCommand]]]:
    """Read back a file written by :class:`JsonlTransport` (for tests and replays)."""
    out: list[tuple[Team, list[RobotCommand]]] = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            if line.strip():
                rec = json.loads(line)
                out.append((rec["team"], [RobotCommand.from_dict(c) for c in rec["commands"]]))
    return out
