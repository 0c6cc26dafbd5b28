"""Issue 23's first "Done when", as a test: `tactic run examples/attacker.scene --sim --referee udp://...` with a
scripted game controller on the wire (tests/referee_sender.py): under STOP every frame commits and after the
first 2 s no robot of ours is faster than 1.5 m/s or nearer than 0.5 m to the ball; a controller restart (new
source, counter 0) with HALT stops every robot within one frame; 2 s of referee silence is reported; a ball
vision never saw is never chased. Lockstep (simulated time): the sender speaks from the loop's frame hook."""

from __future__ import annotations

import math
import socket
import threading
import time
from pathlib import Path

from referee_sender import RefereeSender, parse_script

from runtime.radio import cli as run_cli
from runtime.world.types import RobotId

ROOT = Path(__file__).resolve().parent.parent
ATTACKER = str(ROOT / "examples" / "attacker.scene")
SCRIPT = "0 STOP A 5; 3 FORCE_START A 6; 4 HALT B 0; 4.5 -; 6.5 STOP B 1"


def free_port() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def run_tactic(argv: list[str], on_frame):
    """`tactic run ARGV` through cmd_run's own steps, with a frame hook (the world and commands of each frame)."""
    import argparse

    from runtime.planner.closed_loop import live_interpreter
    from runtime.radio import run_loop

    p = argparse.ArgumentParser()
    run_cli.register_commands(p.add_subparsers())
    args = p.parse_args(["run", *argv])
    run = run_cli._check_options(args)
    run_cli._open_io(run)
    try:
        run_cli._build_planner(run)
        run.timing = run_cli._timing(run)
        opts = run_cli._loop_options(run)
        opts["on_frame"] = on_frame
        with live_interpreter():
            report = run_loop(run.source, run.controller, run.transport, **opts)
    finally:
        run.planner.close()
        run_cli._close(run.transport, run.source, run.referee)
    return report


def test_attacker_under_stop_restart_halt_and_silence() -> None:
    port = free_port()
    sender = RefereeSender(("127.0.0.1", port), parse_script(SCRIPT))
    records = []
    sends: list[tuple[int, str]] = []

    def hook(rec) -> None:  # the game controller on the loop's (simulated) clock, 20 packets a second
        records.append(rec)
        if rec.frame % 3 == 0:
            step = sender.send_once(now=rec.t)
            if step is not None and step.command is not None:
                sends.append((rec.frame, step.command))

    sender.t0 = 0.0
    report = run_tactic([ATTACKER, "--sim", "--lockstep", "--iterations", "40", "--seconds", "7.5",
                         "--keep-running", "--referee", f"udp://127.0.0.1:{port}"], hook)
    sender.stop()
    ours = [RobotId("blue", 0), RobotId("blue", 1)]
    # STOP: every frame commits (the tactics run under the guard)
    assert report.game_frames["stop"] > 170 and report.committed["stop"] == report.game_frames["stop"]
    settled = [r for r in records if 2.0 <= r.t < 3.0 and r.world.game.state.value == "stop"]
    assert len(settled) > 50
    fastest = max(math.hypot(r.world.robots[i].vx, r.world.robots[i].vy) for r in settled for i in ours)
    nearest = min(math.hypot(r.world.robots[i].x - r.world.ball.x, r.world.robots[i].y - r.world.ball.y)
                  for r in settled for i in ours)
    assert fastest <= 1.5 and nearest - 0.09 >= 0.5, (fastest, nearest)
    # the restart: source B's HALT (counter 0) is in force from the frame after the one it was sent in
    sent_halt = next(f for f, c in sends if c == "HALT")
    first_halt = next(r.frame for r in records if r.world is not None and r.world.game.state.value == "halt")
    assert first_halt == sent_halt + 1 and report.robots
    assert any(not c.is_stop for c in records[first_halt - 1].commands)  # it was moving the frame before
    for r in records[first_halt:first_halt + 30]:
        assert {c.id for c in r.commands} == report.robots and all(c.is_stop for c in r.commands)
    # 2 s of silence (4.5 s to 6.5 s) reported; the HALT heard last stays in force meanwhile
    assert report.referee_silences == 1 and 1.9 <= report.referee_silent_max <= 2.2
    assert "REFEREE SILENT 1 time(s)" in report.summary()
    assert all(r.world.game.state.value == "halt" for r in records if 4.1 <= r.t < 6.5)
    assert records[-1].world.game.state.value == "stop" and report.guarded >= 0


def test_vision_that_never_saw_the_ball_drives_no_robot(capsys) -> None:
    """Live vision showing robots but never the ball: every command is a stop (watchdog no-ball)."""
    from runtime.radio.vision import encode_detection, encode_geometry
    from runtime.world.field import Field

    vision_port, radio_port = free_port(), free_port()
    radio = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    radio.bind(("127.0.0.1", radio_port))
    radio.settimeout(0.05)
    stop = threading.Event()
    got: list[bytes] = []

    def camera() -> None:
        out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        robots = [(RobotId("blue", 0), -0.5, -0.5, 0.0), (RobotId("blue", 1), 2.5, -1.5, 1.57)]
        frame = 0
        while not stop.is_set():
            if frame % 30 == 0:
                out.sendto(encode_geometry(Field.division("B")), ("127.0.0.1", vision_port))
            out.sendto(encode_detection(time.time(), frame_number=frame, robots=robots, balls=[]),
                       ("127.0.0.1", vision_port))
            frame += 1
            try:
                got.append(radio.recv(65536))
            except TimeoutError:
                pass
            time.sleep(1 / 60)
        out.close()

    cam = threading.Thread(target=camera, daemon=True)
    cam.start()
    try:
        code = run_cli.cmd_run(_args([ATTACKER, "--vision", f"udp://127.0.0.1:{vision_port}", "--radio",
                                      f"grsim://127.0.0.1:{radio_port}", "--seconds", "0.8"]))
    finally:
        stop.set()
        cam.join(2)
        radio.close()
    from runtime.radio.proto import grSim_Packet_pb2

    speeds = []
    for data in got:
        pkt = grSim_Packet_pb2.grSim_Packet()
        pkt.ParseFromString(data)
        speeds += [abs(c.veltangent) + abs(c.velnormal) + abs(c.velangular) for c in pkt.commands.robot_commands]
    assert code == 1 and len(speeds) > 10 and max(speeds) == 0.0
    assert "no-ball" in capsys.readouterr().err


def _args(argv: list[str]):
    import argparse

    p = argparse.ArgumentParser()
    run_cli.register_commands(p.add_subparsers())
    return p.parse_args(["run", *argv])


def test_run_reports_game_states_and_guard_corrections_as_json(capsys) -> None:
    """`tactic run --format json`: one JSON object with the frames per game state, the commits and the guard's
    corrections by rule (here under a steady STOP from the scripted game controller)."""
    import json

    from tactic_dsl.cli import main

    port = free_port()
    sender = RefereeSender(("127.0.0.1", port), parse_script("0 STOP A 1"), rate=200.0).start()
    time.sleep(0.15)
    try:
        code = main(["run", ATTACKER, "--sim", "--lockstep", "--iterations", "20", "--seconds", "1",
                     "--referee", f"udp://127.0.0.1:{port}", "--format", "json"])
    finally:
        sender.stop()
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    rep = out["report"]
    assert out["exit"] == code == 1 and out["scene"] == "attacker_vs_keeper"
    # the referee's socket opens with the run and the sender sends every 5 ms: the frames before its first
    # packet is heard are open play (--lockstep runs frames as fast as it can: at 50 ms, 3 frames on the Python
    # core and 14, later all 60, on the native one came first); every frame from then on is STOP, and each commits
    before = rep["frames"] - rep["game_frames"]["stop"]
    assert 0 <= before <= rep["frames"] // 3 and rep["game_frames"].get("running", 0) == before, rep["game_frames"]
    assert rep["game_frames"]["stop"] == rep["committed"]["stop"] == rep["frames"] - before
    assert isinstance(rep["guard"], dict) and isinstance(rep["guard_after_grace"], dict)
    assert rep["referee_silences"] == 0 and "referee" in rep["referee_text"]
