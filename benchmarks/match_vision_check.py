"""An independent check of a match's report: listen to the simulator's vision yourself, count goals and ball-outs.

    python benchmarks/match_vision_check.py --vision udp://224.5.23.2:10020 --referee udp://224.5.23.1:10003 \\
        --until-file report.json --compare report.json

It shares no code with the auto-referee or the vision tracker: its own socket on the vision address, the raw
SSL-Vision packets (the ball of the newest camera frame that saw one, the field's lines from the geometry), and
a ball-line watcher: the whole ball beyond a touch line or goal line after it had been inside the field is one
crossing (a goal when it crossed a goal line between the posts); the next one counts only once the ball was back
0.1 m inside the field (the placement or the referee put it there). With ``--referee`` it also hears the game
controller and marks each crossing with the command in force (only crossings while the ball is in play -
NORMAL_START, FORCE_START, a free kick - are events an auto-referee reports).

``--compare REPORT``: match each in-play crossing with the report's ``ball_events`` (same kind, capture times
within ``--tolerance`` s) and print both lists; exit 0 when every one has its partner, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import select
import socket
import struct
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from runtime.radio.proto import ssl_gc_referee_message_pb2, ssl_vision_wrapper_pb2  # noqa: E402

IN_PLAY = ("NORMAL_START", "FORCE_START", "DIRECT_FREE_BLUE", "DIRECT_FREE_YELLOW", "INDIRECT_FREE_BLUE",
           "INDIRECT_FREE_YELLOW")
BALL_RADIUS = 0.0215


@dataclass
class Crossing:
    t: float  # capture time (the simulator's clock), s
    kind: str  # POSSIBLE_GOAL | BALL_LEFT_FIELD_TOUCH_LINE | BALL_LEFT_FIELD_GOAL_LINE
    x: float
    y: float
    command: str | None = None  # the referee's command in force (None: no referee heard)

    @property
    def in_play(self) -> bool:
        return self.command is None or self.command in IN_PLAY


@dataclass
class BallLineWatcher:
    """Ball positions in, crossings out. ``half_length``/``half_width``: the field lines (m); ``goal_width``."""

    half_length: float = 6.0
    half_width: float = 4.5
    goal_width: float = 1.8
    rearm: float = 0.1
    crossings: list[Crossing] = field(default_factory=list)
    frames: int = 0  # ball positions fed
    packets: int = 0  # vision packets received
    referee_packets: int = 0
    _armed: bool = False
    _last: tuple[float, float] | None = None

    def feed(self, t: float, x: float, y: float, command: str | None = None) -> Crossing | None:
        self.frames += 1
        hl, hw = self.half_length, self.half_width
        out_x, out_y = abs(x) > hl + BALL_RADIUS, abs(y) > hw + BALL_RADIUS
        last, self._last = self._last, (x, y)
        if not self._armed:
            if abs(x) < hl - self.rearm and abs(y) < hw - self.rearm:
                self._armed = True
            return None
        if not (out_x or out_y):
            return None
        self._armed = False
        if out_x:  # where it crossed the goal line: between the last inside position and this one
            py = y
            if last is not None and abs(x - last[0]) > 1e-9:
                f = (math.copysign(hl, x) - last[0]) / (x - last[0])
                py = last[1] + max(0.0, min(1.0, f)) * (y - last[1])
            kind = "POSSIBLE_GOAL" if abs(py) < self.goal_width / 2 else "BALL_LEFT_FIELD_GOAL_LINE"
            if out_y and kind != "POSSIBLE_GOAL":  # over the corner: the line it crossed first
                kind = "BALL_LEFT_FIELD_GOAL_LINE" if abs(x) - hl > abs(y) - hw else "BALL_LEFT_FIELD_TOUCH_LINE"
        else:
            kind = "BALL_LEFT_FIELD_TOUCH_LINE"
        c = Crossing(t, kind, x, y, command)
        self.crossings.append(c)
        return c


def _socket(url: str) -> socket.socket:
    """A non-blocking socket on ``udp://HOST:PORT`` (joined to the group when HOST is multicast)."""
    hostport = url.removeprefix("udp://").split("?")[0]
    host, _, port = hostport.rpartition(":")
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    if hasattr(socket, "SO_REUSEPORT"):
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
    if 224 <= int(host.split(".")[0]) <= 239:
        s.bind(("", int(port)))
        for iface in ("0.0.0.0", "127.0.0.1"):
            try:
                s.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP,
                             struct.pack("4s4s", socket.inet_aton(host), socket.inet_aton(iface)))
            except OSError:
                pass
    else:
        s.bind((host, int(port)))
    s.setblocking(False)
    return s


def listen(vision: str, referee: str | None, until_file: str | None, seconds: float | None) -> BallLineWatcher:
    """Listen until ``until_file`` exists (or ``seconds`` pass, or Ctrl-C); the watcher with its crossings."""
    vs = _socket(vision)
    rs = _socket(referee) if referee else None
    w = BallLineWatcher()
    command: str | None = None
    names = ssl_gc_referee_message_pb2.Referee.Command
    t0 = time.monotonic()
    newest = -math.inf
    try:
        while True:
            if seconds is not None and time.monotonic() - t0 > seconds:
                break
            if until_file and os.path.exists(until_file):
                break
            ready, _, _ = select.select([s for s in (vs, rs) if s is not None], [], [], 0.2)
            if rs is not None and rs in ready:
                while True:
                    try:
                        data = rs.recv(65536)
                    except BlockingIOError:
                        break
                    w.referee_packets += 1
                    ref = ssl_gc_referee_message_pb2.Referee()
                    try:
                        ref.ParseFromString(data)
                        command = names.Name(ref.command)
                    except Exception:
                        continue
            if vs in ready:
                while True:
                    try:
                        data = vs.recv(65536)
                    except BlockingIOError:
                        break
                    w.packets += 1
                    pkt = ssl_vision_wrapper_pb2.SSL_WrapperPacket()
                    try:
                        pkt.ParseFromString(data)
                    except Exception:
                        continue
                    if pkt.HasField("geometry"):
                        g = pkt.geometry.field
                        w.half_length, w.half_width = g.field_length / 2000.0, g.field_width / 2000.0
                        w.goal_width = g.goal_width / 1000.0
                    if pkt.HasField("detection") and pkt.detection.balls:
                        d = pkt.detection
                        if d.t_capture < newest:
                            continue  # an older frame of another camera
                        newest = d.t_capture
                        b = max(d.balls, key=lambda b: b.confidence)
                        w.feed(d.t_capture, b.x / 1000.0, b.y / 1000.0, command)
    except KeyboardInterrupt:
        pass
    finally:
        vs.close()
        if rs is not None:
            rs.close()
    return w


def compare(crossings: list[Crossing], report: dict[str, Any], tolerance: float) -> tuple[list[Any], list[Any]]:
    """(listener crossings in play without a report event, report events without a crossing)."""
    events = [e for e in report.get("ball_events", []) if e.get("capture") is not None]
    used: set[int] = set()
    missing = []
    for c in (c for c in crossings if c.in_play):
        match = next((k for k, e in enumerate(events) if k not in used and e["kind"] == c.kind
                      and abs(e["capture"] - c.t) <= tolerance), None)
        if match is None:
            missing.append(c)
        else:
            used.add(match)
    extra = [e for k, e in enumerate(events) if k not in used]
    return missing, extra


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vision", default="udp://224.5.23.2:10020")
    ap.add_argument("--referee", default=None, help="the game controller's address, e.g. udp://224.5.23.1:10003")
    ap.add_argument("--until-file", default=None, help="stop listening when this file exists (the match's report)")
    ap.add_argument("--seconds", type=float, default=None, help="stop listening after this many seconds")
    ap.add_argument("--compare", default=None, help="the match's JSON report to compare with")
    ap.add_argument("--tolerance", type=float, default=0.5, help="seconds between the two times of one event")
    ap.add_argument("-o", "--output", default=None, help="write the crossings as JSON here")
    a = ap.parse_args()
    w = listen(a.vision, a.referee, a.until_file, a.seconds)
    rows = [{"t": round(c.t, 3), "kind": c.kind, "x": round(c.x, 3), "y": round(c.y, 3), "command": c.command,
             "in_play": c.in_play} for c in w.crossings]
    if a.output:
        Path(a.output).write_text(json.dumps(rows, indent=1) + "\n")
    counts: dict[str, int] = {}
    for c in w.crossings:
        if c.in_play:
            counts[c.kind] = counts.get(c.kind, 0) + 1
    print(f"listener: {w.packets} vision packets ({w.frames} ball positions), {w.referee_packets} referee packets; "
          f"{len(w.crossings)} crossings, in play: {json.dumps(counts, sort_keys=True)}")
    for r in rows:
        print(f"  {r['t']:10.3f}  {r['kind']:<28} ({r['x']:+.2f}, {r['y']:+.2f})  {r['command']}")
    if not a.compare:
        return 0
    if a.until_file == a.compare:
        time.sleep(0.5)  # the report is written atomically; give its writer a moment
    report = json.loads(Path(a.compare).read_text())
    rc: dict[str, int] = {}
    for e in report.get("ball_events", []):
        rc[e["kind"]] = rc.get(e["kind"], 0) + 1
    causes = [g.get("cause") for g in report.get("goals", [])]
    print(f"report:   {len(report.get('ball_events', []))} ball events: {json.dumps(rc, sort_keys=True)}; score "
          f"{report['score']}, goals {causes.count('ball')} from the ball, {causes.count('awarded')} awarded")
    missing, extra = compare(w.crossings, report, a.tolerance)
    for c in missing:
        print(f"  only the listener saw: {c.kind} at {c.t:.3f} ({c.x:+.2f}, {c.y:+.2f}) under {c.command}")
    for e in extra:
        print(f"  only the report has: {e['kind']} at {e['capture']:.3f} {e.get('location')}")
    print("MATCH" if not missing and not extra else "DIFFER")
    return 0 if not missing and not extra else 1


if __name__ == "__main__":
    sys.exit(main())
