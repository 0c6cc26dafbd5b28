"""The loop and its files under faults (issue 26): a script, not a test. Runs every case and prints its figures.

    python benchmarks/faults.py [--only CASE[,CASE...]] [--trials 20] [--format json]

Cases (each a real `tactic run` process or a real-time loop over real UDP, on wall time; figures move with the
machine's load):
  disk      N1: --record on a 200 KB tmpfs (root: mounted here), the disk full from the start of the run:
            one line per file, the final stops on the radio, no partial file; --record-required: exit 6
  flood     N2: 510 robots / 2,351 balls per packet at 60 Hz and ~9,500 packets/s from another process: the
            loop's rate during the flood, or the time from the flood's start to the first stop and its reason
  silence   vision silence to the first all-stop, --trials times with one core busy (a spinning process)
  logs      N3-N6: damaged logs (cut at many offsets, gzip damage, huge size claims, a gzip bomb, bad
            sent-commands records, garbage) replayed by `tactic run --vision log://`: exit 1 with file and byte,
            peak RSS of each replay; a 100-year gap at --speed max; F3: --speed max against the log's duration
  sim       F1: the simulator (a fake camera process) killed mid-run, with and without --seconds: time from the
            kill to the end of `tactic run` and its exit code
  options   N7/N9: an unresolvable radio host and bad option values: exit 2 naming the option
  kill      N8: SIGKILL while recording, then the next start: partial files removed
  summary   N10: send errors to a closed port and late frames in the end summary
  league    the league's ssl-go-tools read our log and we read theirs (tests/test_league_log_tools.py)
Every case also counts tracebacks in what the processes printed (the issue's bar: 0 over all cases).
"""

from __future__ import annotations

import argparse
import gzip
import json
import math
import os
import random
import resource
import shutil
import signal
import socket
import statistics
import struct
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from runtime.radio import MockTransport, VisionSource, VisionTracker, run_loop  # noqa: E402
from runtime.radio.ssllog import HEADER, MESSAGE_SSL_VISION_2014, MESSAGE_UNKNOWN, SENT_TAG, read_log  # noqa: E402
from runtime.radio.vision import VisionReceiver, encode_detection  # noqa: E402
from runtime.world.types import RobotAction, RobotId  # noqa: E402

ATTACKER = str(ROOT / "examples" / "attacker.scene")
TRACEBACKS = [0]
ENV = dict(os.environ, PYTHONPATH=str(ROOT))


def tactic(*argv: str, timeout: float = 120, **kw: Any) -> tuple[int, str, str, float, float]:
    """`tactic ARGV` as a process: (exit code, stdout, stderr, wall seconds, peak RSS MiB)."""
    t0 = time.monotonic()
    p = subprocess.Popen([sys.executable, "-m", "tactic_dsl", *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, env=ENV, cwd=ROOT, **kw)
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate()
        out += "\n[timed out]"
    TRACEBACKS[0] += (out + err).count("Traceback")
    return p.returncode, out, err, time.monotonic() - t0, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


# ---- N1: a full disk -----------------------------------------------------------------------------------------

def case_disk(args: argparse.Namespace) -> dict[str, Any]:
    mnt = Path(tempfile.mkdtemp(prefix="faults-disk-"))
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=200k", "tmpfs", str(mnt)],
                             capture_output=True).returncode == 0
    out: dict[str, Any] = {"tmpfs": mounted}
    try:
        (mnt / "filler").write_bytes(bytes(185_000) if mounted else b"")
        for required in (False, True):
            radio = mnt.parent / f"{mnt.name}-radio.jsonl"
            argv = ["run", ATTACKER, "--sim", "--seconds", "3", "--keep-running", "--record", str(mnt / "x.log.gz"),
                    "--record", str(mnt / "x.mcap"), "--radio", f"jsonl://{radio}"]
            if required:
                argv.append("--record-required")
            code, so, se, wall, _ = tactic(*argv)
            frames = [json.loads(ln) for ln in radio.read_text().splitlines()]
            last3 = frames[-3:]
            key = "required" if required else "default"
            out[key] = {
                "exit": code, "record_lines": sum(1 for ln in se.splitlines() if ln.startswith("--record")),
                "final_stops": all(all(c["forward"] == 0 and c["left"] == 0 and c["angular"] == 0
                                       for c in f["commands"]) for f in last3) and len(frames) >= 3,
                "radio_frames": len(frames), "left_behind": sorted(p.name for p in mnt.iterdir() if p.name != "filler"),
                "last_line": so.strip().splitlines()[-1] if so.strip() else "",
            }
            radio.unlink()
    finally:
        if mounted:
            subprocess.run(["umount", str(mnt)])
        shutil.rmtree(mnt, ignore_errors=True)
    return out


# ---- N2: floods ------------------------------------------------------------------------------------------------

FLOOD_SENDER = r"""
import socket, sys, time
sys.path.insert(0, sys.argv[1])
from runtime.radio.vision import encode_detection
from runtime.world.types import RobotId
port, kind, start, stop = int(sys.argv[2]), sys.argv[3], float(sys.argv[4]), float(sys.argv[5])
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
robots = [(RobotId("blue", 0), 0.0, 0.0, 0.0)]
print("ready", flush=True)
t0 = time.time(); k = 0
while True:
    t = time.time() - t0
    if t > stop + 0.5:
        break
    flood = start <= t <= stop
    if flood and kind == "robots":
        pkt = encode_detection(1000 + t, frame_number=k, robots=[(RobotId("blue" if i % 2 else "yellow", i % 700),
                               0.01 * i, 0.0, 0.0) for i in range(510)], balls=[(1.0, 0.0)])
    elif flood and kind == "balls":
        pkt = encode_detection(1000 + t, frame_number=k, robots=robots, balls=[(0.001 * i, 0.0) for i in range(2351)])
    else:
        pkt = encode_detection(1000 + t, frame_number=k, robots=robots, balls=[(1.0, 0.0)])
    if flood and kind == "packets":
        for _ in range(158):  # ~9,500 packets/s
            s.sendto(pkt, ("127.0.0.1", port))
        time.sleep(1 / 60)
    else:
        s.sendto(pkt, ("127.0.0.1", port))
        time.sleep(1 / 60)
    k += 1
"""


class TimedTransport(MockTransport):
    """Keeps when each frame went out (monotonic) and whether it stopped every robot."""

    def __init__(self) -> None:
        super().__init__()
        self.times: list[tuple[float, bool]] = []

    def send(self, commands, team):  # type: ignore[no-untyped-def]
        self.times.append((time.monotonic(), all(c.is_stop for c in commands)))
        super().send(commands, team)


def forward(world):  # type: ignore[no-untyped-def]
    return {RobotId("blue", 0): RobotAction(vx=0.5, frame="robot")}


def case_flood(args: argparse.Namespace) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for kind in ("robots", "balls", "packets"):
        port = free_port()
        rx = VisionReceiver(f"udp://127.0.0.1:{port}")
        src = VisionSource(VisionTracker("blue"), rx)
        tx = TimedTransport()
        records: list[Any] = []
        sender = subprocess.Popen([sys.executable, "-c", FLOOD_SENDER, str(ROOT), str(port), kind, "1.0", "3.0"],
                                  stdout=subprocess.PIPE, text=True)
        assert sender.stdout is not None and sender.stdout.readline().strip() == "ready"
        t_start = time.monotonic()
        run_loop(src, forward, tx, duration=3.5, robot_ids=[0], install_signal_handlers=False,
                 on_frame=lambda r, keep=records: keep.append((time.monotonic(), r.watchdog)), budget=4 / 60)
        sender.wait()
        rx.close()
        flood0, flood1 = t_start + 1.2, t_start + 3.0  # the flood's window (its first 0.2 s to start it)
        during = [t for t, _ in records if flood0 <= t <= flood1]
        rate = (len(during) - 1) / (during[-1] - during[0]) if len(during) > 1 else 0.0
        stops = [(t, w) for t, w in records if flood0 - 0.2 <= t <= flood1 and w is not None]
        gaps = [b - a for a, b in zip(during, during[1:], strict=False)]
        out[kind] = {"rate_hz": round(rate, 1), "longest_gap_ms": round(max(gaps, default=0) * 1e3, 1),
                     "stop_frames": len(stops), "first_stop_ms_after_flood":
                     round((stops[0][0] - (t_start + 1.0)) * 1e3, 1) if stops else None,
                     "reasons": sorted({w for _, w in stops}), "vision": src.tracker.stats.text(),
                     "holds_55_hz": rate >= 55}
    return out


# ---- vision silence under load ---------------------------------------------------------------------------------

def case_silence(args: argparse.Namespace) -> dict[str, Any]:
    busy = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    figures: list[float] = []  # the first all-stop frame after the last packet, whatever its reason
    silence_stop: list[float] = []  # the first frame stopped for vision silence
    others: list[list[str]] = []  # other stop reasons after the last packet (a late loop, an overrun)
    try:
        for _ in range(args.trials):
            port = free_port()
            rx = VisionReceiver(f"udp://127.0.0.1:{port}")
            src = VisionSource(VisionTracker("blue"), rx)
            tx = TimedTransport()
            last_sent = [0.0]
            stop = threading.Event()

            def camera(port: int = port, stop: threading.Event = stop, last_sent: list[float] = last_sent) -> None:
                s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                t0 = time.monotonic()
                k = 0
                while time.monotonic() - t0 < 0.6 and not stop.is_set():
                    s.sendto(encode_detection(100 + k / 60, frame_number=k, robots=[(RobotId("blue", 0), 0, 0, 0)]),
                             ("127.0.0.1", port))
                    last_sent[0] = time.monotonic()
                    k += 1
                    time.sleep(1 / 60)
                s.close()

            cam = threading.Thread(target=camera, daemon=True)
            cam.start()
            reasons: list[tuple[float, str | None]] = []
            run_loop(src, forward, tx, duration=1.0, robot_ids=[0], install_signal_handlers=False, pace=src,
                     budget=4 / 60, on_frame=lambda r, keep=reasons: keep.append((time.monotonic(), r.watchdog)))
            stop.set()
            cam.join()
            rx.close()
            after = [t for t, stopped in tx.times if t > last_sent[0] and stopped]
            figures.append((after[0] - last_sent[0]) * 1e3 if after else math.inf)
            silent = [t for t, w in reasons if t > last_sent[0] and w == "vision-silent"]
            silence_stop.append((silent[0] - last_sent[0]) * 1e3 if silent else math.inf)
            others.append(sorted({w for t, w in reasons if t > last_sent[0] and w not in (None, "vision-silent")}))
    finally:
        busy.kill()
        busy.wait()
    return {"trials": len(figures), "within_100_ms": sum(1 for f in figures if f <= 100),
            "ms": [round(f, 1) for f in figures], "max_ms": round(max(figures), 1),
            "median_ms": round(statistics.median(figures), 1),
            "vision_silent_stop_ms": [round(f, 1) for f in silence_stop],
            "vision_silent_within_100_ms": sum(1 for f in silence_stop if f <= 100),
            "other_stop_reasons": sorted({w for ws in others for w in ws})}


# ---- N3-N6, F3: logs -----------------------------------------------------------------------------------------

def _rec(ts: int, typ: int, data: bytes) -> bytes:
    return struct.pack(">qii", ts, typ, len(data)) + data


def _vision_log(frames: int, sent: bool = False, t0_ns: int = 1_000_000_000, header: bool = True) -> bytes:
    out = [HEADER + struct.pack(">i", 1)] if header else []
    for k in range(frames):
        ts = t0_ns + k * 16_666_667
        out.append(_rec(ts, MESSAGE_SSL_VISION_2014, encode_detection(
            10 + k / 60, frame_number=k, robots=[(RobotId("blue", 0), -1 + 0.01 * k, 0.5, 0)], balls=[(0.2, 0)])))
        if sent:
            out.append(_rec(ts + 1000, MESSAGE_UNKNOWN, SENT_TAG + b'{"team":"blue","commands":[]}'))
    return b"".join(out)


def damaged_logs(folder: Path, rng: random.Random) -> list[tuple[str, Path]]:
    """(kind, path) of damaged logs: cuts, flips, gzip damage, size claims, a gzip bomb, bad sent records."""
    good = _vision_log(240, sent=True)
    logs: list[tuple[str, Path]] = []

    def put(kind: str, name: str, data: bytes) -> None:
        p = folder / name
        p.write_bytes(data)
        logs.append((kind, p))

    for i, cut in enumerate(sorted(rng.sample(range(20, len(good) - 1), 12))):
        put("cut", f"cut{i}.log", good[:cut])
    gz = gzip.compress(good, mtime=0)
    for i, cut in enumerate(sorted(rng.sample(range(30, len(gz) - 1), 8))):
        put("gzip-cut", f"gzcut{i}.log.gz", gz[:cut])
    for i in range(10):
        b = bytearray(gz)
        at = rng.randrange(20, len(b) - 8)
        b[at:at + 16] = bytes(rng.randrange(256) for _ in range(16))
        put("gzip-damage", f"gzdmg{i}.log.gz", bytes(b))
    b = bytearray(gz)
    b[-8] ^= 0xFF
    put("gzip-crc", "crc.log.gz", bytes(b))
    head = good[:16 + 3 * 200]
    for i, size in enumerate((64 << 20, 2 << 20, -5)):
        put("size-claim", f"claim{i}.log", head + struct.pack(">qii", 2_000_000_000, MESSAGE_SSL_VISION_2014, size)
            + bytes(1000))
    with gzip.open(folder / "bomb.log.gz", "wb", compresslevel=6) as f:  # 400 MB of zeros in a 0.4 MB .gz
        f.write(_vision_log(20, sent=True))
        zeros = _rec(3_000_000_000, MESSAGE_SSL_VISION_2014, bytes((1 << 20) - 64))
        for _ in range(400):
            f.write(zeros)
    # (not damaged: valid records of 1 MiB of zeros each, replayed through; measured for its memory below)
    for i, payload in enumerate((b"{not json", b'{"team":"blue"}', b'{"team":"red","commands":[]}',
                                 b'{"team":"blue","commands":[{"id":"x"}]}', b'{"team":"blue","commands":[7]}')):
        put("sent-record", f"sent{i}.log", good[:16 + 3000] + _rec(5_000_000_000, MESSAGE_UNKNOWN, SENT_TAG + payload)
            + good[16 + 3000:16 + 6000])
    for i in range(5):
        put("garbage", f"garbage{i}.log", bytes(rng.randrange(256) for _ in range(rng.randrange(1, 4000))))
    return logs


def _record_boundary_cut(path: Path) -> bool:
    """A cut exactly at a record boundary is a shorter, undamaged log."""
    try:
        list(read_log(path))
        return True
    except Exception:
        return False


def case_logs(args: argparse.Namespace) -> dict[str, Any]:
    folder = Path(tempfile.mkdtemp(prefix="faults-logs-"))
    out: dict[str, Any] = {}
    try:
        logs = damaged_logs(folder, random.Random(26))
        results = []
        for kind, p in logs:
            if _record_boundary_cut(p):
                continue
            code, so, se, wall, _ = tactic("run", ATTACKER, "--vision", f"log://{p}", "--speed", "max",
                                           "--iterations", "5", "--radio", f"file://{folder / 'cmds.bin'}",
                                           timeout=300)
            text = so + se
            results.append({"kind": kind, "file": p.name, "exit": code, "named": p.name in text and "byte" in text,
                            "wall_s": round(wall, 1)})
        out["damaged"] = {"logs": len(results), "exit_1": sum(r["exit"] == 1 for r in results),
                          "file_and_byte": sum(r["named"] for r in results),
                          "bad": [r for r in results if r["exit"] != 1 or not r["named"]]}
        # peak RSS: the gzip bomb and a big valid log, each alone in a fresh process
        big = folder / "big.log"
        big.write_bytes(_vision_log(60 * 120, sent=False))  # 2 minutes at 60 Hz
        rss = {}
        for name in ("bomb.log.gz", "big.log"):
            code, so, se, wall, peak = _rss_run(folder / name, folder)
            rss[name] = {"exit": code, "peak_rss_mib": round(peak, 1), "wall_s": round(wall, 1)}
        out["rss"] = rss
        # N3: a 100-year gap at --speed max
        year = int(365.25 * 86400e9)
        (folder / "gap.log").write_bytes(_vision_log(120) + _vision_log(120, t0_ns=100 * year, header=False))
        code, so, se, wall, _ = tactic("run", ATTACKER, "--vision", f"log://{folder / 'gap.log'}", "--speed", "max",
                                       "--iterations", "5", "--radio", f"file://{folder / 'cmds.bin'}", timeout=300)
        out["gap_100_years"] = {"exit": code, "wall_s": round(wall, 1), "line": so.strip().splitlines()[-1]}
        # F3: --speed max against the log's duration (a recorded 5.7 s run)
        run_log = folder / "run.log.gz"
        tactic("run", ATTACKER, "--sim", "--lockstep", "--seconds", "5.7", "--keep-running", "--record", str(run_log))
        seconds = _span(run_log)
        # the replay itself (log reading, framing, tracking, the loop) with a controller that costs nothing
        from runtime.radio.ssllog import LogPlayer

        player = LogPlayer(run_log, "blue", speed=None)
        t0 = time.perf_counter()
        rep = run_loop(player.source(), forward, MockTransport(), referee=player.referee(), clock=player.clock,
                       sleep=player.sleep, stop_event=player.finished, robot_ids=[0], budget=math.inf,
                       install_signal_handlers=False)
        took = time.perf_counter() - t0
        out["speed_max_replay_machinery"] = {"log_s": round(seconds, 2), "wall_s": round(took, 3),
                                             "frames": rep.frames, "x_real_time": round(seconds / took, 1)}
        for iters in ("200", "30"):
            code, so, se, wall, _ = tactic("run", ATTACKER, "--vision", f"log://{run_log}", "--speed", "max",
                                           "--iterations", iters, "--radio", f"file://{folder / 'cmds.bin'}")
            startup = _startup()
            out[f"speed_max_{iters}_iterations"] = {"log_s": round(seconds, 2), "wall_s": round(wall, 2),
                                                    "wall_minus_startup_s": round(wall - startup, 2),
                                                    "startup_s": round(startup, 2), "exit": code}
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return out


def _span(path: Path) -> float:
    ts = [r.timestamp_ns for r in read_log(path)]
    return (ts[-1] - ts[0]) / 1e9


_STARTUP: list[float] = []


def _startup() -> float:
    """Seconds `tactic run --help`-like start-up costs (import and compile): a replay of one frame."""
    if not _STARTUP:
        t0 = time.monotonic()
        subprocess.run([sys.executable, "-c", "import runtime.radio.cli, runtime.planner.closed_loop"], env=ENV,
                       cwd=ROOT)
        _STARTUP.append(time.monotonic() - t0)
    return _STARTUP[0]


def _rss_run(log: Path, folder: Path) -> tuple[int, str, str, float, float]:
    t0 = time.monotonic()
    p = subprocess.Popen([sys.executable, "-m", "tactic_dsl", "run", ATTACKER, "--vision", f"log://{log}", "--speed",
                          "max", "--iterations", "5", "--radio", f"file://{folder / 'cmds.bin'}"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=ENV, cwd=ROOT)
    out_b, err_b = b"", b""
    out_b, err_b = p.stdout.read(), p.stderr.read()  # type: ignore[union-attr]
    _, status, ru = os.wait4(p.pid, 0)
    out, err = out_b.decode(), err_b.decode()
    TRACEBACKS[0] += (out + err).count("Traceback")
    return os.waitstatus_to_exitcode(status), out, err, time.monotonic() - t0, ru.ru_maxrss / 1024


# ---- F1: a dead simulator ----------------------------------------------------------------------------------------

CAMERA = r"""
import socket, sys, time
sys.path.insert(0, sys.argv[1])
from runtime.radio.vision import encode_detection, encode_geometry
from runtime.world.field import Field
from runtime.world.types import RobotId
port = int(sys.argv[2])
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
robots = [(RobotId("blue", 0), -0.5, -0.5, 0.0), (RobotId("blue", 1), 2.5, -1.5, 1.57),
          (RobotId("yellow", 0), 4.3, 0.0, 3.14), (RobotId("yellow", 1), 2.5, 2.0, 0.0)]
k = 0
while True:
    if k % 60 == 0:
        s.sendto(encode_geometry(Field.division("B")), ("127.0.0.1", port))
    s.sendto(encode_detection(time.time(), frame_number=k, robots=robots, balls=[(1.0, 0.5)]), ("127.0.0.1", port))
    k += 1
    time.sleep(1 / 60)
"""


def case_sim(args: argparse.Namespace) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for label, extra in (("with --seconds 25", ["--seconds", "25"]), ("without --seconds", [])):
        vport, rport = free_port(), free_port()
        sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sink.bind(("127.0.0.1", rport))
        cam = subprocess.Popen([sys.executable, "-c", CAMERA, str(ROOT), str(vport)])
        run = subprocess.Popen([sys.executable, "-m", "tactic_dsl", "run", ATTACKER, "--vision",
                                f"udp://127.0.0.1:{vport}", "--radio", f"grsim://127.0.0.1:{rport}", "--status",
                                "--wait-vision", "60", *extra],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV, cwd=ROOT)
        err_lines: list[str] = []
        running = threading.Event()

        def read_err(stream: Any = run.stderr, keep: list[str] = err_lines, ev: threading.Event = running) -> None:
            for ln in stream:
                keep.append(ln)
                if "| running" in ln:
                    ev.set()

        reader = threading.Thread(target=read_err, daemon=True)
        reader.start()
        running.wait(60)  # the status line says the loop drives
        time.sleep(2.0)  # two seconds of running
        cam.kill()
        t_kill = time.monotonic()
        try:
            run.wait(timeout=30)
        except subprocess.TimeoutExpired:
            run.kill()
            run.wait()
        t_end = time.monotonic()
        so = run.stdout.read() if run.stdout is not None else ""
        reader.join(5)
        se = "".join(err_lines)
        cam.wait()
        sink.close()
        TRACEBACKS[0] += (so + se).count("Traceback")
        out[label] = {"exit": run.returncode, "ended_s_after_kill": round(t_end - t_kill, 2),
                      "line": so.strip().splitlines()[-1] if so.strip() else ""}
    return out


# ---- N7/N9 options, N8 kill, N10 summary ------------------------------------------------------------------------

BAD_OPTIONS: list[tuple[list[str], str]] = [
    (["--seconds", "nan"], "--seconds"), (["--seconds", "inf"], "--seconds"), (["--seconds", "-1"], "--seconds"),
    (["--seconds", "0"], "--seconds"), (["--seconds", "x"], "--seconds"), (["--wait-vision", "nan"], "--wait-vision"),
    (["--wait-vision", "0"], "--wait-vision"), (["--vision-timeout", "inf"], "--vision-timeout"),
    (["--vision-timeout", "-0.1"], "--vision-timeout"), (["--place-timeout", "nan"], "--place-timeout"),
    (["--vision-lost", "0"], "--vision-lost"), (["--vision-lost", "nan"], "--vision-lost"),
    (["--iterations", "0"], "--iterations"), (["--iterations", "1.5"], "--iterations"),
    (["--iterations", "-3"], "--iterations"), (["--seed", "x"], "--seed"), (["--team", "red"], "--team"),
    (["--side", "up"], "--side"), (["--speed", "nan", "--vision", "log://x.log"], "--speed"),
    (["--speed", "0", "--vision", "log://x.log"], "--speed"), (["--speed", "-1", "--vision", "log://x.log"], "--speed"),
    (["--speed", "inf", "--vision", "log://x.log"], "--speed"), (["--speed", "2"], "--speed"),
    (["--vision", "log://"], "log://"), (["--vision", "udp://1.2.3.4:99999"], "99999"),
    (["--vision", "tcp://x"], "tcp"), (["--radio", "grsim://no-such-host.invalid"], "no-such-host.invalid"),
    (["--radio", "sslsim://no-such-host.invalid"], "no-such-host.invalid"), (["--radio", "bogus://x"], "bogus"),
    (["--radio", "grsim://x?status=zz"], "status"), (["--radio", "serial:///dev/x?baud=0"], "baud"),
    (["--radio", "grsim://h:70000"], "70000"), (["--record", "/no/such/folder/x.log"], "/no/such/folder"),
    (["--record", "/tmp"], "--record"), (["--animation", "x.png"], "--animation"),
    (["--lockstep", "--vision", "udp://127.0.0.1:1"], "--lockstep"),
    (["--sim", "--vision", "udp://127.0.0.1:1"], "--sim"),
    (["--place"], "--place"), (["--publish-vision", "udp://x:1", "--vision", "udp://127.0.0.1:1"], "--publish-vision"),
    (["--publish-vision", "udp://224.5.23.2:0"], "--publish-vision"), (["--referee", "udp://1.2.3.4:99999"], "99999"),
    (["--referee", "udp://1.1.1.1:1", "--vision", "log://x.log"], "--referee"), (["--spec", "/no/spec"], "/no/spec"),
    (["--scene", "nosuchscene"], "nosuchscene"),
]


def case_options(args: argparse.Namespace) -> dict[str, Any]:
    bad = []
    for argv, word in BAD_OPTIONS:
        code, so, se, wall, _ = tactic("run", ATTACKER, *argv, "--seconds", "0.2") if "--seconds" not in argv \
            else tactic("run", ATTACKER, *argv)
        if code not in (1, 2) or word not in so + se or "Traceback" in so + se:
            bad.append({"argv": argv, "exit": code, "said": (se or so).strip().splitlines()[-1:]})
    code, so, se, wall, _ = tactic("run", ATTACKER, "--vision", "udp://127.0.0.1:1", "--radio", "grsim://nohost")
    return {"invocations": len(BAD_OPTIONS), "named_and_exit_1_or_2": len(BAD_OPTIONS) - len(bad), "bad": bad,
            "nohost": {"exit": code, "wall_s": round(wall, 2), "said": se.strip().splitlines()[-1][:120]}}


def case_kill(args: argparse.Namespace) -> dict[str, Any]:
    folder = Path(tempfile.mkdtemp(prefix="faults-kill-"))
    try:
        record = ["--record", str(folder / "a.log.gz"), "--record", str(folder / "a.mcap")]
        p = subprocess.Popen([sys.executable, "-m", "tactic_dsl", "run", ATTACKER, "--sim", "--seconds", "30",
                              "--keep-running", *record], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             env=ENV, cwd=ROOT)
        time.sleep(7)
        p.send_signal(signal.SIGKILL)
        p.wait()
        parts = sorted(x.name for x in folder.iterdir())
        code, so, se, wall, _ = tactic("run", ATTACKER, "--sim", "--seconds", "0.3", *record)
        after = sorted(x.name for x in folder.iterdir())
        return {"after_kill": parts, "next_start_said": [ln for ln in se.splitlines() if "removed" in ln],
                "after_next_start": after, "exit": code}
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def case_summary(args: argparse.Namespace) -> dict[str, Any]:
    """The radio writes to a full disk (jsonl on a full tmpfs): every frame's send fails inside the transport."""
    mnt = Path(tempfile.mkdtemp(prefix="faults-summary-"))
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mnt)],
                             capture_output=True).returncode == 0
    try:
        if mounted:
            with open(mnt / "filler", "wb") as f:
                try:
                    f.write(bytes(1 << 20))
                except OSError:
                    pass
        code, so, se, wall, _ = tactic("run", ATTACKER, "--sim", "--seconds", "2", "--radio",
                                       f"jsonl://{mnt / 'cmds.jsonl'}")
    finally:
        if mounted:
            subprocess.run(["umount", str(mnt)])
        shutil.rmtree(mnt, ignore_errors=True)
    line = next((ln for ln in se.splitlines() if "frames (" in ln), "")
    return {"tmpfs": mounted, "exit": code, "send_errors_reported": "send errors" in line,
            "late_frames_reported_when_any": "late frames" in line or "late" not in line, "summary": line[-400:]}


def case_league(args: argparse.Namespace) -> dict[str, Any]:
    p = subprocess.run([sys.executable, "-m", "pytest", "-q", "tests/test_league_log_tools.py"], capture_output=True,
                       text=True, env=ENV, cwd=ROOT)
    TRACEBACKS[0] += p.stdout.count("Traceback (most recent call last)") if p.returncode else 0
    return {"exit": p.returncode, "result": p.stdout.strip().splitlines()[-1]}


CASES = {"disk": case_disk, "flood": case_flood, "silence": case_silence, "logs": case_logs, "sim": case_sim,
         "options": case_options, "kill": case_kill, "summary": case_summary, "league": case_league}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", help="comma-separated cases (default all): " + ", ".join(CASES))
    ap.add_argument("--trials", type=int, default=20, help="vision-silence trials (default 20)")
    ap.add_argument("--format", choices=["text", "json"], default="text")
    args = ap.parse_args()
    names = args.only.split(",") if args.only else list(CASES)
    results: dict[str, Any] = {}
    for name in names:
        t0 = time.monotonic()
        results[name] = CASES[name](args)
        results[name]["case_wall_s"] = round(time.monotonic() - t0, 1)
        if args.format == "text":
            print(f"== {name}\n{json.dumps(results[name], indent=1)}", flush=True)
    results["tracebacks"] = TRACEBACKS[0]
    if args.format == "json":
        print(json.dumps(results, indent=1))
    else:
        print(f"== tracebacks over all cases: {TRACEBACKS[0]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
