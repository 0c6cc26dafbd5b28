"""SSL log files (the league's format, read by ssl-logtools / ssl-go-tools): recording and replaying a run.

A file is the 12-byte ``SSL_LOG_FILE`` header and a big-endian int32 version (1), then records of
int64 receiver timestamp (ns), int32 message type, int32 size and that many bytes of a protobuf message:
type 2/4 an ``SSL_WrapperPacket`` (vision), type 3 a ``Referee`` message. Plain or gzip (the name ends in
``.gz``, or the first bytes are the gzip magic when reading). A record of type 6 (``MESSAGE_SSL_INDEX_2021``)
starts the index some tools append; reading stops there.

What ``tactic run --record run.log.gz`` adds: the commands it sent, as type 1 (``MESSAGE_UNKNOWN``, which
the league's tools skip) records whose payload is ``SENT_TAG`` followed by one JSON object
``{"team": ..., "commands": [RobotCommand.to_dict(), ...]}``. One sent record ends each loop frame, which
lets a replay at ``--speed max`` cut the received messages into exactly the frames of the recorded run.

:class:`LogPlayer` replays a log into the control loop: :meth:`LogPlayer.source` is a world source
(vision through a :class:`VisionTracker`), :meth:`LogPlayer.referee` a referee receiver, and with
``speed=None`` (max) :meth:`LogPlayer.clock` / :meth:`LogPlayer.sleep` are the loop's virtual clock.
"""

from __future__ import annotations

import gzip
import json
import os
import struct
import threading
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from runtime.world.types import Team, WorldState

from .commands import RobotCommand
from .referee import RefereeReceiver, RefereeState
from .transport import Feedback
from .vision import VisionTracker

HEADER = b"SSL_LOG_FILE"
VERSION = 1
MESSAGE_BLANK = 0
MESSAGE_UNKNOWN = 1
MESSAGE_SSL_VISION_2010 = 2
MESSAGE_SSL_REFBOX_2013 = 3
MESSAGE_SSL_VISION_2014 = 4
MESSAGE_SSL_VISION_TRACKER_2020 = 5
MESSAGE_SSL_INDEX_2021 = 6
VISION_TYPES = (MESSAGE_SSL_VISION_2010, MESSAGE_SSL_VISION_2014)
SENT_TAG = b"tactic-dsl/sent-commands\n"
_RECORD = struct.Struct(">qii")
MAX_MESSAGE = 64 << 20  # a size above this is a damaged file, not a message


class SslLogError(ValueError):
    """A file that is not a readable SSL log (says which file, where, and what to do)."""


@dataclass(frozen=True, slots=True)
class LogRecord:
    """One message of a log: receiver time (ns), message type, the protobuf bytes."""

    timestamp_ns: int
    type: int
    data: bytes

    @property
    def sent(self) -> tuple[str, list[RobotCommand]] | None:
        """The (team, commands) of a sent-commands record of ours; None for any other record."""
        if self.type != MESSAGE_UNKNOWN or not self.data.startswith(SENT_TAG):
            return None
        d = json.loads(self.data[len(SENT_TAG):])
        return str(d["team"]), [RobotCommand.from_dict(c) for c in d["commands"]]


def sent_record(timestamp_ns: int, commands: Sequence[RobotCommand], team: str) -> LogRecord:
    payload = json.dumps({"team": team, "commands": [c.to_dict() for c in commands]}, separators=(",", ":"))
    return LogRecord(timestamp_ns, MESSAGE_UNKNOWN, SENT_TAG + payload.encode())


class SslLogWriter:
    """Writes an SSL log; gzip when the name ends in ``.gz``. The file appears (atomically) at :meth:`close`."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self._tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.part")
        raw: IO[bytes] = open(self._tmp, "wb")  # noqa: SIM115 - closed in close()
        self._raw = raw
        self._out: IO[bytes] = raw
        if self.path.name.endswith(".gz"):
            self._out = gzip.GzipFile(fileobj=raw, mode="wb", mtime=0)  # type: ignore[assignment]
        self._out.write(HEADER + struct.pack(">i", VERSION))
        self._lock = threading.Lock()
        self.records = 0
        self.closed = False

    def write(self, rec: LogRecord) -> None:
        with self._lock:
            if self.closed:
                return
            self._out.write(_RECORD.pack(rec.timestamp_ns, rec.type, len(rec.data)) + rec.data)
            self.records += 1

    def close(self) -> None:
        with self._lock:
            if self.closed:
                return
            self.closed = True
            if self._out is not self._raw:
                self._out.close()
            self._raw.close()
            os.replace(self._tmp, self.path)

    def abort(self) -> None:
        """Drop the partial file (nothing appears at ``path``)."""
        with self._lock:
            self.closed = True
            try:
                if self._out is not self._raw:
                    self._out.close()
                self._raw.close()
            finally:
                self._tmp.unlink(missing_ok=True)


def _open_read(path: Path) -> IO[bytes]:
    try:
        raw = open(path, "rb")  # noqa: SIM115 - returned
    except OSError as e:
        raise SslLogError(f"{path}: cannot open the log: {e.strerror or e}") from None
    magic = raw.read(2)
    raw.seek(0)
    if magic == b"\x1f\x8b":
        return gzip.GzipFile(fileobj=raw, mode="rb")  # type: ignore[return-value]
    return raw


def read_log(path: str | os.PathLike[str]) -> Iterator[LogRecord]:
    """The records of an SSL log, in file order. Raises :class:`SslLogError` on a file that is not an SSL log,
    has another version, or ends inside a record (truncated): the message names the file and byte offset."""
    p = Path(path)
    f = _open_read(p)
    hint = "the file ends inside a record (cut off while it was written or copied?); " \
        "records before it are usable with a copy cut at that offset"
    try:
        try:
            head = f.read(16)
        except (OSError, EOFError) as e:
            raise SslLogError(f"{p}: truncated or damaged compressed data in the first 16 bytes of the log ({e})") \
                from None
        if len(head) < 16 or head[:12] != HEADER:
            raise SslLogError(f"{p}: not an SSL log file (it must start with 'SSL_LOG_FILE' and a version; "
                              f"got {head[:12]!r})")
        (version,) = struct.unpack(">i", head[12:])
        if version != VERSION:
            raise SslLogError(f"{p}: SSL log version {version}, only version {VERSION} is supported")
        offset = 16
        n = 0
        while True:
            try:
                rh = f.read(16)
                if not rh:
                    return
                if len(rh) < 16:
                    raise SslLogError(f"{p}: truncated at byte {offset} (record {n + 1}: {len(rh)} of 16 header "
                                      f"bytes): {hint}")
                ts, typ, size = _RECORD.unpack(rh)
                if typ == MESSAGE_SSL_INDEX_2021:
                    return
                if size < 0 or size > MAX_MESSAGE:
                    raise SslLogError(f"{p}: damaged at byte {offset} (record {n + 1} claims {size} bytes)")
                data = f.read(size)
            except (OSError, EOFError, gzip.BadGzipFile) as e:
                raise SslLogError(f"{p}: truncated or damaged compressed data after byte {offset} of the log "
                                  f"({e}): {hint}") from None
            if len(data) < size:
                raise SslLogError(f"{p}: truncated at byte {offset} (record {n + 1} has {len(data)} of {size} "
                                  f"bytes): {hint}")
            n += 1
            offset += 16 + size
            yield LogRecord(ts, typ, data)
    finally:
        f.close()


def write_log(path: str | os.PathLike[str], records: Sequence[LogRecord]) -> Path:
    w = SslLogWriter(path)
    for r in records:
        w.write(r)
    w.close()
    return w.path


# ---- recording a run -----------------------------------------------------------------------------


class Recorder:
    """Where a run's messages go: any of an SSL log writer and an MCAP writer (``runtime.radio.mcaprec``).

    ``clock``: nanoseconds for each record (default the wall clock, as SSL logs are stamped)."""

    def __init__(self, sinks: Sequence[Any], clock: Callable[[], int] | None = None) -> None:
        import time

        self.sinks = list(sinks)
        self.clock = clock or time.time_ns

    def received(self, typ: int, data: bytes) -> None:
        rec = LogRecord(self.clock(), typ, bytes(data))
        for s in self.sinks:
            s.write(rec)

    def sent(self, commands: Sequence[RobotCommand], team: str) -> None:
        rec = sent_record(self.clock(), commands, team)
        for s in self.sinks:
            s.write(rec)

    def frame(self, record: Any, states: Callable[[], dict[str, str]] = dict) -> None:
        """The loop's ``on_frame``: sinks with a ``frame`` method (MCAP) get the frame and the tactic states."""
        for s in self.sinks:
            f = getattr(s, "frame", None)
            if f is not None:
                f(self.clock(), record, states)

    def close(self) -> None:
        for s in self.sinks:
            s.close()


class RecordingReceiver:
    """A vision receiver that also records every datagram it hands on (type 4)."""

    def __init__(self, inner: Any, recorder: Recorder) -> None:
        self.inner = inner
        self.recorder = recorder

    def poll(self) -> list[bytes]:
        out = self.inner.poll()
        for d in out:
            self.recorder.received(MESSAGE_SSL_VISION_2014, d)
        return list(out)

    def wait(self, timeout: float) -> None:
        self.inner.wait(timeout)

    def close(self) -> None:
        self.inner.close()


class RecordingReferee:
    """A :class:`RefereeReceiver` whose every datagram is recorded (type 3) before it is used."""

    def __init__(self, inner: RefereeReceiver, recorder: Recorder) -> None:
        self.inner = inner
        self.recorder = recorder

    def poll(self) -> RefereeState | None:
        from .udp import drain

        sock = self.inner._sock
        if sock is not None:
            for d in drain(sock):
                self.recorder.received(MESSAGE_SSL_REFBOX_2013, d)
                self.inner.feed(d)
        return self.inner.state

    def close(self) -> None:
        self.inner.close()


class RecordingTransport:
    """A transport that records each frame it sends (a sent-commands record), then sends it."""

    def __init__(self, inner: Any, recorder: Recorder) -> None:
        self.inner = inner
        self.recorder = recorder
        self.name = inner.name
        self.stats = inner.stats

    def send(self, commands: Sequence[RobotCommand], team: Team) -> None:
        self.recorder.sent(commands, team)
        self.inner.send(commands, team)

    def poll_feedback(self) -> Feedback:
        fb: Feedback = self.inner.poll_feedback()
        return fb

    def close(self) -> None:
        self.inner.close()

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)


# ---- replaying a log -----------------------------------------------------------------------------


class LogPlayer:
    """Replays an SSL log into the control loop (``tactic run --vision log://FILE``).

    ``speed``: a factor of real time (1: as recorded) with the loop's real clock, or None (max): the loop
    runs on :meth:`clock` / :meth:`sleep`, a virtual clock. At max speed a log with our sent-commands
    records is cut into the recorded loop frames (each frame's received messages end at its sent record, and
    the frame's clock is the record's time), so the loop sees exactly what the recorded run saw; a log without
    them (a match log) advances by the loop's frame period. Messages other than vision and referee are skipped.
    """

    def __init__(self, path: str | os.PathLike[str], team: Team, *, speed: float | None = 1.0,
                 attack_positive_x: bool | None = True, tracker: VisionTracker | None = None,
                 lookahead: int = 2000) -> None:
        self.path = Path(path)
        if speed is not None and not speed > 0:
            raise ValueError(f"replay speed must be positive, got {speed}")
        # the log is read as it plays (a match log is hundreds of MB); damage found before the replay starts
        # raises here, later damage ends the replay with ``error`` set
        self._it = (r for r in read_log(self.path)
                    if r.type in VISION_TYPES or r.type == MESSAGE_SSL_REFBOX_2013 or r.sent is not None)
        self._buf: deque[LogRecord] = deque()
        self._eof = False
        self.error: SslLogError | None = None
        self._fill(lookahead, raise_errors=True)
        if not any(r.type in VISION_TYPES for r in self._buf):
            raise SslLogError(f"{self.path}: no vision messages (types 2 or 4) in the first {lookahead} messages "
                              "of the log: nothing to replay")
        self.speed = speed
        self.framed = speed is None and any(r.sent is not None for r in self._buf)
        self.ts0 = self._buf[0].timestamp_ns
        self.tracker = tracker or VisionTracker(team, attack_positive_x=attack_positive_x)
        self.referee_rx = _referee_state()
        self.i = 0  # messages fed
        self.vision_fed = 0
        self.referee_fed = 0
        self.finished = threading.Event()  # the whole log has been fed (the loop's stop_event)
        self._virtual = 0.0
        self._c0: float | None = None
        self._now = 0.0
        self._last: float | None = None
        self._last_ts = self.ts0
        self._referee_ahead = False  # the referee advanced this frame already (it is polled first)
        self.recorder: Recorder | None = None  # --record during a replay: the replayed messages go there too

    def _fill(self, n: int, raise_errors: bool = False) -> None:
        while len(self._buf) < n and not self._eof:
            try:
                self._buf.append(next(self._it))
            except StopIteration:
                self._eof = True
            except SslLogError as e:
                self._eof = True
                if raise_errors:
                    raise
                self.error = e

    def _next_sent_ts(self) -> int:
        for r in self._buf:
            if r.sent is not None:
                return r.timestamp_ns
        while not self._eof:
            self._fill(len(self._buf) + 256)
            for r in list(self._buf)[-256:]:
                if r.sent is not None:
                    return r.timestamp_ns
        return self._buf[-1].timestamp_ns if self._buf else self._last_ts

    def clock(self) -> float:
        """The virtual clock (speed max): framed, the time of the frame about to be replayed."""
        if self.framed:
            return (self._next_sent_ts() - self.ts0) / 1e9
        return self._virtual

    def sleep(self, d: float) -> None:
        if not self.framed:
            self._virtual += max(0.0, d)

    def _feed(self, r: LogRecord) -> None:
        self.i += 1
        self._last_ts = r.timestamp_ns
        if self.recorder is not None and r.sent is None:  # a replay recorded again: what it replays
            self.recorder.received(r.type, r.data)
        if r.type == MESSAGE_SSL_REFBOX_2013:
            self.referee_rx.feed(r.data)
            self.referee_fed += 1
        elif r.type in VISION_TYPES:
            before = self.tracker.stats.detections
            self.tracker.feed(r.data, arrival=(r.timestamp_ns - self.ts0) / 1e9)
            self.vision_fed += 1
            if self.tracker.stats.detections != before:
                self._last = self._now

    def _pop(self) -> LogRecord | None:
        if not self._buf:
            self._fill(256)
        return self._buf.popleft() if self._buf else None

    def advance(self, now: float) -> None:
        """Feed everything up to loop time ``now`` (framed: up to and including the next sent record)."""
        self._now = now
        if self._c0 is None:
            self._c0 = now
        if self.framed:
            while (r := self._pop()) is not None:
                self._feed(r)
                if r.sent is not None:
                    break
        else:
            scale = self.speed if self.speed is not None else 1.0
            limit = self.ts0 + int((now - self._c0) * scale * 1e9)
            while True:
                if not self._buf:
                    self._fill(256)
                if not self._buf or self._buf[0].timestamp_ns > limit:
                    break
                self._feed(self._buf.popleft())
        if not self._buf:
            self._fill(1)
            if not self._buf:
                self.finished.set()

    def loop_clock(self) -> Callable[[], float]:
        """What the referee reads as the loop's time (the virtual clock at max speed)."""
        return self.clock if self.speed is None else _monotonic

    def source(self) -> LogSource:
        return LogSource(self)

    def referee(self) -> LogReferee:
        return LogReferee(self)

    def status(self) -> str:
        return f"log {self.i} messages replayed, {self.tracker.stats.text()}"

    def close(self) -> None:
        pass


def _referee_state() -> RefereeReceiver:
    """A referee receiver without a socket (fed from the log)."""
    import socket

    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)  # unbound: never receives
    rx = RefereeReceiver(sock=s)
    s.close()
    rx._sock = None
    return rx


class LogSource:
    """The world source of a :class:`LogPlayer` (in place of a VisionSource: ``tracker``, ``poll``, ...)."""

    def __init__(self, player: LogPlayer) -> None:
        self.player = player
        self.tracker = player.tracker

    def poll(self, now: float) -> WorldState | None:
        p = self.player
        if p._referee_ahead:
            p._referee_ahead = False
        else:
            p.advance(now)
        return self.tracker.world_state()

    def last_update(self) -> float | None:
        return self.player._last

    def on_referee(self, blue_team_on_positive_half: bool | None) -> None:
        self.tracker.set_sides(blue_team_on_positive_half)

    def status(self) -> str:
        return self.player.status()

    def close(self) -> None:
        pass


class LogReferee:
    """The referee of a :class:`LogPlayer`: polled first in each loop frame, it advances the log to the
    frame's time; the state in force is the newest referee message replayed."""

    def __init__(self, player: LogPlayer) -> None:
        self.player = player
        self._clock = player.loop_clock()

    def poll(self) -> RefereeState | None:
        p = self.player
        p.advance(self._clock())
        p._referee_ahead = True
        return p.referee_rx.state

    def close(self) -> None:
        pass


def _monotonic() -> float:
    import time

    return time.monotonic()


def describe(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Counts per message type and the time span of a log (``tactic`` tools and tests)."""
    counts: dict[int, int] = {}
    first = last = None
    for r in read_log(path):
        counts[r.type] = counts.get(r.type, 0) + 1
        first = r.timestamp_ns if first is None else first
        last = r.timestamp_ns
    return {"counts": counts, "seconds": ((last or 0) - (first or 0)) / 1e9}


__all__ = ["HEADER", "VERSION", "LogPlayer", "LogRecord", "LogReferee", "LogSource", "Recorder",
           "RecordingReceiver", "RecordingReferee", "RecordingTransport", "SslLogError", "SslLogWriter", "describe",
           "read_log", "sent_record", "write_log"]
