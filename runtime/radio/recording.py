"""`tactic run --record FILE` and `--vision log://FILE`: the glue between the loop and the recording formats.

:func:`open_recorder` opens one sink per ``--record`` file (``.mcap``: runtime.radio.mcaprec, anything else an
SSL log, gzip for ``.gz``) and wraps the loop's vision receiver, referee and transport so that what the run
received and sent is written; a built-in world (``--sim``) is recorded as the detection and geometry packets
SSL-Vision would have sent of it. :func:`open_log_replay` parses ``log://PATH`` for a :class:`LogPlayer`.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from runtime.world.types import RobotId, Team, WorldState

from .ssllog import (
    MESSAGE_SSL_VISION_2014,
    LogPlayer,
    Recorder,
    RecordingReceiver,
    RecordingReferee,
    RecordingTransport,
    SslLogWriter,
)
from .vision import encode_detection, encode_geometry

GEOMETRY_EVERY = 60  # frames between geometry packets of a recorded built-in world (SSL-Vision: ~1 s)


def parse_speed(text: str | None) -> float | None:
    """``--speed``: ``max`` -> None (as fast as the loop runs), else a positive factor of real time."""
    if text is None:
        return 1.0
    if text.strip().lower() == "max":
        return None
    try:
        v = float(text)
    except ValueError:
        raise ValueError(f"--speed takes a positive number or `max`, not `{text}`") from None
    if not (v > 0 and v < 1e6):
        raise ValueError(f"--speed takes a positive number or `max`, not `{text}`")
    return v


def log_path(url: str) -> str | None:
    """The file of a ``log://PATH`` vision URL (None for other URLs)."""
    if not url.startswith("log://"):
        return None
    path = url[len("log://"):]
    if not path:
        raise ValueError(f"bad vision URL {url!r}: log:// needs a file, e.g. log://match.log.gz")
    return path


def open_log_replay(url: str, team: Team, speed: float | None, attack_positive_x: bool | None) -> LogPlayer:
    path = log_path(url)
    assert path is not None
    return LogPlayer(path, team, speed=speed, attack_positive_x=attack_positive_x)


class RecordingSimSource:
    """The built-in world as SSL-Vision would have sent it: each frame a detection packet (and geometry
    every ``GEOMETRY_EVERY`` frames) is recorded; everything else is the wrapped source's."""

    def __init__(self, inner: Any, recorder: Recorder, field: Any) -> None:
        self.inner = inner
        self.recorder = recorder
        self.field = field
        self.n = 0

    def poll(self, now: float) -> WorldState | None:
        ws: WorldState | None = self.inner.poll(now)
        if ws is not None:
            if self.n % GEOMETRY_EVERY == 0:
                self.recorder.received(MESSAGE_SSL_VISION_2014, encode_geometry(self.field))
            robots = [(rid, r.x, r.y, r.theta) for rid, r in sorted(ws.robots.items(), key=_key)]
            self.recorder.received(MESSAGE_SSL_VISION_2014, encode_detection(
                ws.t, frame_number=self.n, robots=robots, balls=[(ws.ball.x, ws.ball.y)]))
            self.n += 1
        return ws

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)


def _key(item: tuple[RobotId, Any]) -> tuple[str, int]:
    return item[0].team, item[0].id


def remove_stale_parts(path: str | os.PathLike[str]) -> list[Path]:
    """Remove the partial files (``.NAME.PID.part``) that runs killed while recording to ``path`` left behind
    (their process is gone); returns them. A live run's partial file is left alone."""
    p = Path(path)
    removed = []
    for part in p.parent.glob(f".{glob_escape(p.name)}.*.part"):
        pid_text = part.name[len(p.name) + 2:-len(".part")]
        if not pid_text.isdigit() or int(pid_text) == os.getpid() or _alive(int(pid_text)):
            continue
        try:
            part.unlink()
            removed.append(part)
        except OSError:
            pass
    return removed


def glob_escape(name: str) -> str:
    import glob

    return glob.escape(name)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def open_recorder(paths: Sequence[str], meta: dict[str, Any], notify: Any = None) -> Recorder:
    """One sink per file: ``.mcap`` -> MCAP (needs the ``record`` extra), else an SSL log. Partial files a
    killed run left for the same names are removed first (said through ``notify``)."""
    sinks: list[Any] = []
    for p in paths:
        for part in remove_stale_parts(p):
            if notify is not None:
                notify(f"--record: removed `{part}`, the partial file of a run that was killed while recording")
    try:
        for p in paths:
            if p.lower().endswith(".mcap"):
                from .mcaprec import McapSink

                sinks.append(McapSink(p, meta))
            else:
                sinks.append(SslLogWriter(p))
    except BaseException:
        for s in sinks:
            abort = getattr(s, "abort", None)
            if abort is not None:
                abort()
        raise
    return Recorder(sinks, notify=notify)


def check_record_paths(paths: Sequence[str]) -> None:
    for p in paths:
        parent = Path(p).parent
        if not parent.is_dir():
            raise ValueError(f"--record: folder `{parent}` does not exist")
        if os.path.isdir(p):
            raise ValueError(f"--record: `{p}` is a folder")


def wrap(recorder: Recorder, source: Any, referee: Any, transport: Any, *, sim: bool,
         field: Any = None) -> tuple[Any, Any, Any]:
    """The loop's (source, referee, transport) with everything received and sent going to ``recorder``."""
    if sim:
        source = RecordingSimSource(source, recorder, field)
    elif getattr(source, "receiver", None) is not None:
        source.receiver = RecordingReceiver(source.receiver, recorder)
    if referee is not None and hasattr(referee, "_sock"):
        referee = RecordingReferee(referee, recorder)
    transport = RecordingTransport(transport, recorder)
    return source, referee, transport
