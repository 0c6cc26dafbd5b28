"""The league's own log tools as peers (RoboCup-SSL/ssl-go-tools, installed by .ci/run through
.ci/install-ssl-go-tools into `$(go env GOPATH)/bin`): their converter and player read the logs `tactic run
--record` writes, and a log their recorder writes of `tactic run --sim --publish-vision` replays in
`tactic run --vision log://`. Nothing is skipped: without the tools these tests fail, saying how to install them."""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from runtime.radio.ssllog import MESSAGE_SSL_VISION_2014, read_log
from runtime.radio.vision import VisionReceiver
from tactic_dsl.cli import main

ROOT = Path(__file__).resolve().parent.parent
ATTACKER = str(ROOT / "examples" / "attacker.scene")
GROUP = "224.5.23.2"


def _tool(name: str) -> str:
    gopath = subprocess.run(["go", "env", "GOPATH"], capture_output=True, text=True).stdout.strip() \
        if _has_go() else os.path.expanduser("~/go")
    path = Path(gopath) / "bin" / name
    assert path.is_file(), f"{path} is missing: run `bash .ci/install-ssl-go-tools` (the league's ssl-go-tools)"
    return str(path)


def _has_go() -> bool:
    try:
        return subprocess.run(["go", "version"], capture_output=True).returncode == 0
    except OSError:
        return False


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def our_log(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("ours") / "run.log.gz"
    assert main(["run", ATTACKER, "--sim", "--lockstep", "--seconds", "1", "--iterations", "10",
                 "--record", str(path)]) in (0, 1)
    return path


def test_the_league_converter_reads_our_log(our_log, tmp_path):
    copy = tmp_path / our_log.name
    copy.write_bytes(our_log.read_bytes())
    out = subprocess.run([_tool("ssl-log-converter"), "-extractDetection", "-extractGeometry", str(copy)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert "Could not" not in out.stderr  # every vision message parsed
    lines = Path(str(copy) + ".txt").read_text().splitlines()
    ours = [r for r in read_log(our_log) if r.type == MESSAGE_SSL_VISION_2014]
    assert len(lines) == len(ours) > 50  # each of our vision records, as its detection or geometry
    dets = [json.loads(ln) for ln in lines if '"camera_id"' in ln]
    assert dets and all(d["robots_blue"] for d in dets)


def test_the_league_player_plays_our_log(our_log):
    port = _free_udp_port()
    rx = VisionReceiver(f"udp://{GROUP}:{port}")
    got: list[bytes] = []
    stop = threading.Event()

    def listen() -> None:
        while not stop.is_set():
            rx.wait(0.05)
            got.extend(rx.poll())

    t = threading.Thread(target=listen, daemon=True)
    t.start()
    try:
        out = subprocess.run([_tool("ssl-log-player"), "-file", str(our_log), "-vision-address", f"{GROUP}:{port}",
                              "-referee-enabled=false", "-vision-legacy-enabled=false",
                              "-vision-tracker-enabled=false"], capture_output=True, text=True, timeout=60)
        time.sleep(0.2)
    finally:
        stop.set()
        t.join(2)
        rx.close()
    assert out.returncode == 0, out.stderr
    ours = [r.data for r in read_log(our_log) if r.type == MESSAGE_SSL_VISION_2014]
    assert got == ours  # every vision message, in order, byte for byte


def test_a_league_recording_of_our_published_sim_replays_in_tactic_run(tmp_path):
    port = _free_udp_port()
    rec = subprocess.Popen([_tool("ssl-log-recorder"), "-vision-address", f"{GROUP}:{port}",
                            "-referee-enabled=false", "-vision-legacy-enabled=false",
                            "-vision-tracker-enabled=false"], cwd=tmp_path, stdout=subprocess.DEVNULL,
                           stderr=subprocess.PIPE, text=True)
    try:
        assert rec.stderr is not None
        line = rec.stderr.readline()  # "Listening on 224.5.23.2:PORT [...]": joined the group
        assert "Listening on" in line, line
        time.sleep(1.0)  # its receiver joins the group after saying so
        sim = subprocess.run([sys.executable, "-m", "tactic_dsl", "run", ATTACKER, "--sim", "--seconds", "1.5",
                              "--publish-vision", f"udp://{GROUP}:{port}"], capture_output=True, text=True,
                             timeout=120, cwd=ROOT)
        assert sim.returncode in (0, 1) and "Traceback" not in sim.stderr, sim.stderr
        time.sleep(0.3)
    finally:
        rec.send_signal(signal.SIGINT)
        rec.wait(10)
    logs = list(tmp_path.glob("*.log.gz"))
    assert len(logs) == 1
    theirs = [r for r in read_log(logs[0]) if r.type == MESSAGE_SSL_VISION_2014]
    assert len(theirs) > 30  # 1.5 s at 60 Hz, less what came before the recorder listened
    out = subprocess.run([sys.executable, "-m", "tactic_dsl", "run", ATTACKER, "--vision", f"log://{logs[0]}",
                          "--speed", "max", "--iterations", "10", "--radio", f"file://{tmp_path / 'cmds.bin'}"],
                         capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert out.returncode in (0, 1) and "Traceback" not in out.stderr, out.stderr
    assert "the log ended" in out.stdout and f"{len(theirs)} pkts" in out.stderr
    # a world in the frames (a stop for vision silence only where the recording itself has a gap: the published
    # sim had a late frame on a loaded machine)
    stops = re.search(r"(\d+) frames \(stopped\).*?watchdog stops: ([^;]*);", out.stderr)
    assert stops is not None
    # at most one frame without a world: the league recorder's log begins with a geometry-only packet (24 us
    # before the first detection), and 1 suite run in ~7 had one `no-world 1` frame (not traced further)
    no_world = re.search(r"no-world (\d+)", stops.group(2))
    assert no_world is None or int(no_world.group(1)) <= 1, stops.group(2)
    counts = [int(n) for n in re.findall(r"(\d+)", stops.group(2))]
    assert sum(counts) <= int(stops.group(1)) // 10
