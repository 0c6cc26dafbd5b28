"""A scripted game controller for tests and by-hand runs: sends ``Referee`` packets (the game controller's wire
format, runtime.radio.referee.encode_referee) to a UDP address at a steady rate, following a script.

Script: steps separated by ``;``, each ``T COMMAND SOURCE COUNTER [X,Y]`` (T: seconds from the start; the
command is sent from then on, repeated, with advancing packet timestamps, as the game controller does; X,Y: the
designated position in metres, SSL-Vision coordinates, for a ball placement) or ``T -`` (silence from T).
Example, a controller restart with HALT then 2 s of silence::

    python tests/referee_sender.py --to 127.0.0.1:10003 \\
        --script "0 STOP A 5; 3 FORCE_START A 6; 4 HALT B 0; 4.5 -; 6.5 STOP B 1" --seconds 8
"""

from __future__ import annotations

import argparse
import socket
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from runtime.radio.referee import TeamInfo, encode_referee  # noqa: E402


@dataclass(frozen=True)
class Step:
    t: float
    command: str | None  # None: silence
    source: str = "A"
    counter: int = 0
    target: tuple[float, float] | None = None


def parse_script(text: str) -> list[Step]:
    """``T COMMAND SOURCE COUNTER`` or ``T -`` steps separated by ``;`` (ValueError with the bad step)."""
    steps = []
    for part in text.split(";"):
        words = part.split()
        if not words:
            continue
        try:
            if len(words) == 2 and words[1] == "-":
                steps.append(Step(float(words[0]), None))
            elif len(words) in (4, 5):
                target = None
                if len(words) == 5:
                    x, y = words[4].split(",")
                    target = (float(x), float(y))
                steps.append(Step(float(words[0]), words[1], words[2], int(words[3]), target))
            else:
                raise ValueError
        except ValueError:
            raise ValueError(f"bad script step `{part.strip()}`: want `T COMMAND SOURCE COUNTER [X,Y]` or `T -`") \
                from None
    return sorted(steps, key=lambda s: s.t)


class RefereeSender:
    """Sends the script in a thread from :meth:`start`; ``sent`` lists (wall time, step) of every packet."""

    def __init__(self, address: tuple[str, int], steps: list[Step], *, rate: float = 20.0,
                 goalkeeper: int = 0, clock: Any = None) -> None:
        self.address, self.steps, self.period = address, steps, 1.0 / rate
        self.goalkeeper = goalkeeper
        self.clock = clock  # the script's clock (default the wall's): e.g. a simulator's, see VisionClock
        self.sent: list[tuple[float, Step]] = []
        self.t0 = 0.0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)

    def step_at(self, t: float) -> Step | None:
        cur = None
        for s in self.steps:
            if s.t <= t:
                cur = s
        return cur

    def packet(self, step: Step, now: float) -> bytes:
        assert step.command is not None
        info = TeamInfo(goalkeeper=self.goalkeeper)
        return encode_referee(step.command, command_counter=step.counter, packet_timestamp=int(now * 1e6),
                              command_timestamp=int((self.t0 + step.t) * 1e6), source=step.source,
                              designated_position=step.target, blue=info, yellow=TeamInfo())

    def send_once(self, now: float | None = None) -> Step | None:
        now = time.time() if now is None else now
        t = self.clock() if self.clock is not None else now - self.t0
        step = self.step_at(t)
        if step is not None and step.command is not None:
            self._sock.sendto(self.packet(step, now), self.address)
            self.sent.append((now, step))
        return step

    def start(self) -> RefereeSender:
        self.t0 = time.time()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()
        return self

    def _run(self) -> None:
        nxt = time.time()
        while not self._stop.is_set():
            self.send_once()
            nxt += self.period
            self._stop.wait(max(0.0, nxt - time.time()))

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)
        self._sock.close()


class VisionClock:
    """The script's time on a simulator's clock: seconds of SSL-Vision capture time since the first detection
    frame heard on ``url`` (a grSim slower than the wall then gets each step its simulated seconds)."""

    def __init__(self, url: str) -> None:
        from runtime.radio.vision import VisionReceiver, VisionTracker

        self.rx, self.tracker = VisionReceiver(url), VisionTracker("blue")

    def __call__(self) -> float:
        for d in self.rx.poll():
            self.tracker.feed(d)
        ws = self.tracker.world_state()
        return ws.t if ws is not None else 0.0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--to", default="224.5.23.1:10003", help="HOST:PORT to send to (default the referee group)")
    ap.add_argument("--script", required=True, help="steps `T COMMAND SOURCE COUNTER` or `T -`, `;`-separated")
    ap.add_argument("--rate", type=float, default=20.0, help="packets per second (default 20)")
    ap.add_argument("--seconds", type=float, default=10.0, help="how long to run, on the script's clock (default 10)")
    ap.add_argument("--goalkeeper", type=int, default=0, help="blue's goalkeeper in TeamInfo (default 0)")
    ap.add_argument("--vision-clock", metavar="URL", help="run the script on the capture clock of the vision on "
                    "URL (e.g. udp://224.5.23.2:10020, a simulator slower than real time) instead of the wall's")
    args = ap.parse_args(argv)
    host, _, port = args.to.rpartition(":")
    try:
        steps = parse_script(args.script)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    clock = VisionClock(args.vision_clock) if args.vision_clock else None
    s = RefereeSender((host, int(port)), steps, rate=args.rate, goalkeeper=args.goalkeeper, clock=clock)
    if host.startswith("224."):
        s._sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 1)
    s.start()
    try:
        while (clock() if clock is not None else time.time() - s.t0) < args.seconds:
            time.sleep(0.05)
    except KeyboardInterrupt:
        return 130
    finally:
        s.stop()
    print(f"sent {len(s.sent)} packets", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
