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
import zlib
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
# a size above this is a damaged file, not a message: vision and referee messages are UDP datagrams (< 64 KiB),
# our sent-commands records a few KiB. (The former 64 MiB let a 1.6 MB gzip log claim 1.6 GiB.)
MAX_MESSAGE = 1 << 20
READ_AHEAD_BYTES = 8 << 20  # what a replay keeps read ahead of the loop, at most
MAX_GAP = 1.0  # s: a longer gap between two messages of a replayed log is shortened to this (and reported)


class SslLogError(ValueError):
    """A file that is not a readable SSL log (says which file, where, and what to do)."""


@dataclass(frozen=True, slots=True)
class LogRecord:
    """One message of a log: receiver time (ns), message type, the protobuf bytes."""

    timestamp_ns: int
    type: int
    data: bytes

    @property
    def is_sent(self) -> bool:
        """Whether this is a sent-commands record of ours (without decoding it)."""
        return self.type == MESSAGE_UNKNOWN and self.data.startswith(SENT_TAG)

    @property
    def sent(self) -> tuple[str, list[RobotCommand]] | None:
        """The (team, commands) of a sent-commands record of ours; None for any other record. ValueError (with
        what is wrong) for a damaged one; :func:`read_log` checks each as it reads it."""
        if not self.is_sent:
            return None
        return _decode_sent(self.data[len(SENT_TAG):])


def _decode_sent(payload: bytes) -> tuple[str, list[RobotCommand]]:
    try:
        d = json.loads(payload)
        team, commands = d["team"], d["commands"]
        if team not in ("blue", "yellow") or not isinstance(commands, list):
            raise ValueError(f"team {team!r}, commands of type {type(commands).__name__}")
        return str(team), [RobotCommand.from_dict(c) for c in commands]
    except (ValueError, KeyError, TypeError, AttributeError, OverflowError) as e:
        raise ValueError(f"a sent-commands record that does not decode ({type(e).__name__}: {e})") from None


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
        except (OSError, EOFError, zlib.error) as e:
            raise SslLogError(f"{p}: truncated or damaged compressed data in the first 16 bytes of the log ({e})") \
                from None
        if len(head) < 16 or head[:12] != HEADER:
            raise SslLogError(f"{p}: not an SSL log file at byte 0 (it must start with 'SSL_LOG_FILE' and a "
                              f"version; got {head[:12]!r})")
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
            except (OSError, EOFError, gzip.BadGzipFile, zlib.error) as e:
                raise SslLogError(f"{p}: truncated or damaged compressed data after byte {offset} of the log "
                                  f"({e}): {hint}") from None
            if len(data) < size:
                raise SslLogError(f"{p}: truncated at byte {offset} (record {n + 1} has {len(data)} of {size} "
                                  f"bytes): {hint}")
            rec = LogRecord(ts, typ, data)
            if rec.is_sent:
                try:
                    _decode_sent(data[len(SENT_TAG):])
                except ValueError as e:
                    raise SslLogError(f"{p}: damaged at byte {offset} (record {n + 1}: {e})") from None
            n += 1
            offset += 16 + size
            yield rec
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

    Recording is optional, the radio is not: the loop only stamps and queues each record (``clock``: ns, default
    the wall clock, as SSL logs are stamped, read when the record is made); a writer thread writes them. A full
    queue drops the record (counted in ``dropped``); a sink that fails (a full disk, a removed folder) is aborted,
    its partial file removed, one line said through ``notify`` and ``failed`` set; the run goes on."""

    def __init__(self, sinks: Sequence[Any], clock: Callable[[], int] | None = None, *,
                 notify: Callable[[str], None] | None = None, queue_size: int = 8192) -> None:
        import queue
        import time

        self.sinks = list(sinks)
        self.clock = clock or time.time_ns
        self.notify = notify or _stderr_line
        self.dropped = 0  # records the writer could not keep up with
        self.required = False  # a failure ends the run (said so in its line; the caller stops the loop)
        self.errors: list[str] = []  # one line per failed sink
        self.failed = threading.Event()
        self._q: queue.Queue[Any] = queue.Queue(maxsize=queue_size)
        self._closed = False
        self._thread = threading.Thread(target=self._run, name="recorder", daemon=True)
        self._thread.start()

    def _put(self, item: Any) -> None:
        import queue

        if self._closed or not self.sinks:
            return
        try:
            self._q.put_nowait(item)
        except queue.Full:
            self.dropped += 1

    def received(self, typ: int, data: bytes) -> None:
        self._put((LogRecord(self.clock(), typ, bytes(data)), None, None))

    def sent(self, commands: Sequence[RobotCommand], team: str) -> None:
        self._put((sent_record(self.clock(), commands, team), None, None))

    def frame(self, record: Any, states: Callable[[], dict[str, str]] = dict) -> None:
        """The loop's ``on_frame``: sinks with a ``frame`` method (MCAP) get the frame and the tactic states
        (read now, in the loop's thread; written by the writer thread)."""
        for s in self.sinks:
            snap = getattr(s, "snapshot", None)
            if snap is not None:
                try:
                    data = snap(record, states)
                except Exception as e:  # the planner's view is optional too
                    self._fail(s, e)
                    continue
                if data is not None:
                    self._put((None, s, (self.clock(), data)))

    def _run(self) -> None:
        while True:
            item = self._q.get()
            if item is None:
                return
            rec, sink, frame = item
            for s in ([sink] if sink is not None else list(self.sinks)):
                if s not in self.sinks:
                    continue
                try:
                    if rec is not None:
                        s.write(rec)
                    else:
                        s.write_frame(*frame)
                except Exception as e:
                    self._fail(s, e)

    def _fail(self, sink: Any, e: BaseException) -> None:
        if sink not in self.sinks:
            return
        self.sinks.remove(sink)
        try:
            sink.abort()
        except Exception:
            pass
        why = e.strerror if isinstance(e, OSError) and e.strerror else f"{type(e).__name__}: {e}"
        self.errors.append(f"{getattr(sink, 'path', '?')}: {why}")
        then = "the run ends (--record-required)" if self.required else "the run goes on without it"
        self.failed.set()
        self.notify(f"--record {self.errors[-1]}: recording stopped; {then}")

    def close(self, timeout: float = 10.0) -> None:
        """Write what is queued (at most ``timeout`` s), then finish every file (renamed into place)."""
        if self._closed:
            return
        self._closed = True
        try:
            self._q.put(None, timeout=timeout)
        except Exception:
            pass
        self._thread.join(timeout)
        for s in list(self.sinks):
            try:
                s.close()
            except Exception as e:
                self._fail(s, e)


def _stderr_line(line: str) -> None:
    import sys

    try:
        print(line, file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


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
        try:
            self.inner.send(commands, team)  # the radio first: recording can neither delay nor prevent it
        finally:
            self.recorder.sent(commands, team)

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
                 lookahead: int = 2000, read_ahead_bytes: int = READ_AHEAD_BYTES, max_gap: float = MAX_GAP) -> None:
        self.path = Path(path)
        if speed is not None and not speed > 0:
            raise ValueError(f"replay speed must be positive, got {speed}")
        # the log is read as it plays (a match log is hundreds of MB); damage found before the replay starts
        # raises here, later damage ends the replay with ``error`` set
        self._it = (r for r in read_log(self.path)
                    if r.type in VISION_TYPES or r.type == MESSAGE_SSL_REFBOX_2013 or r.is_sent)
        self._buf: deque[LogRecord] = deque()
        self._buf_bytes = 0  # payload bytes in _buf: the read-ahead is bounded by read_ahead_bytes too
        self._sent_ts: deque[int] = deque()  # timestamps of the sent-commands records in _buf, in order
        self.read_ahead_bytes = read_ahead_bytes
        self.max_gap_ns = int(max_gap * 1e9)
        self.gaps = 0  # gaps longer than max_gap, shortened to it
        self.gap_skipped = 0.0  # s of log time they held
        self._skew = 0  # ns taken out of the log's times so far (the shortened gaps)
        self._read_ts: int | None = None  # the newest (shifted) log time read
        self._eof = False
        self.error: SslLogError | None = None
        self._fill(lookahead, raise_errors=True)
        if not any(r.type in VISION_TYPES for r in self._buf):
            raise SslLogError(f"{self.path}: no vision messages (types 2 or 4) in the first {len(self._buf)} messages "
                              "of the log: nothing to replay")
        self.speed = speed
        self.framed = speed is None and bool(self._sent_ts)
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
        while len(self._buf) < n and not self._eof and (self._buf_bytes < self.read_ahead_bytes or not self._buf):
            try:
                r = next(self._it)
            except StopIteration:
                self._eof = True
                break
            except SslLogError as e:
                self._eof = True
                if raise_errors:
                    raise
                self.error = e
                break
            r = self._shorten_gap(r)
            self._buf.append(r)
            self._buf_bytes += len(r.data)
            if r.is_sent:
                self._sent_ts.append(r.timestamp_ns)

    def _shorten_gap(self, r: LogRecord) -> LogRecord:
        """A gap longer than ``max_gap`` before ``r`` is shortened to it (a log of two sessions, a clock set
        while recording): the replay goes on instead of idling through it. Returns ``r`` on the shifted clock."""
        ts = r.timestamp_ns - self._skew
        if self._read_ts is not None and ts - self._read_ts > self.max_gap_ns:
            gap = ts - self._read_ts
            self.gaps += 1
            self.gap_skipped += (gap - self.max_gap_ns) / 1e9
            self._skew += gap - self.max_gap_ns
            ts = r.timestamp_ns - self._skew
        self._read_ts = ts if self._read_ts is None else max(self._read_ts, ts)
        return r if ts == r.timestamp_ns else LogRecord(ts, r.type, r.data)

    def _next_sent_ts(self) -> int:
        if not self._sent_ts:
            self._fill(len(self._buf) + 256)
        if self._sent_ts:
            return self._sent_ts[0]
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
        ts = r.timestamp_ns
        self._last_ts = ts
        if self.recorder is not None and not r.is_sent:  # a replay recorded again: what it replays
            self.recorder.received(r.type, r.data)
        if r.type == MESSAGE_SSL_REFBOX_2013:
            self.referee_rx.feed(r.data)
            self.referee_fed += 1
        elif r.type in VISION_TYPES:
            before = self.tracker.stats.detections
            self.tracker.feed(r.data, arrival=(ts - self.ts0) / 1e9)
            self.vision_fed += 1
            if self.tracker.stats.detections != before:
                self._last = self._now

    def _pop(self) -> LogRecord | None:
        if not self._buf:
            self._fill(256)
        if not self._buf:
            return None
        r = self._buf.popleft()
        self._buf_bytes -= len(r.data)
        if r.is_sent:
            self._sent_ts.popleft()
        return r

    def _peek_ts(self) -> int | None:
        """The (gap-shortened) log time of the next message, None at the end."""
        if not self._buf:
            self._fill(256)
        if not self._buf:
            return None
        return self._buf[0].timestamp_ns

    def advance(self, now: float) -> None:
        """Feed everything up to loop time ``now`` (framed: up to and including the next sent record)."""
        self._now = now
        if self._c0 is None:
            self._c0 = now
        if self.framed:
            while (r := self._pop()) is not None:
                self._feed(r)
                if r.is_sent:
                    break
        else:
            scale = self.speed if self.speed is not None else 1.0
            limit = self.ts0 + int((now - self._c0) * scale * 1e9)
            while (ts := self._peek_ts()) is not None and ts <= limit:
                r = self._pop()
                assert r is not None
                self._feed(r)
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
        gaps = f", {self.gaps} gaps over {self.max_gap_ns / 1e9:g} s shortened ({self.gap_skipped:.1f} s of log " \
            "time skipped)" if self.gaps else ""
        return f"log {self.i} messages replayed{gaps}, {self.tracker.stats.text()}"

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
