"""Faults of the loop's files and inputs (issue 26): a recorder on a full disk, partial files of killed runs,
damaged and hostile logs, gaps in a replay, a late loop, a dead simulator, unresolvable radio hosts, bad options.
Lean: fake clocks, few frames; the measured figures are in benchmarks/faults.py."""

from __future__ import annotations

import errno
import gzip
import json
import math
import os
import struct
from pathlib import Path

import pytest
from fake_clock import FakeClock

from runtime.radio import MockTransport, VisionSource, VisionTracker, run_loop
from runtime.radio.commands import RobotCommand
from runtime.radio.loop import LATE, VISION_SILENT
from runtime.radio.recording import open_recorder, remove_stale_parts
from runtime.radio.ssllog import (
    HEADER,
    MESSAGE_SSL_VISION_2014,
    MESSAGE_UNKNOWN,
    SENT_TAG,
    LogPlayer,
    LogRecord,
    Recorder,
    RecordingTransport,
    SslLogError,
    SslLogWriter,
    read_log,
    sent_record,
    write_log,
)
from runtime.radio.vision import encode_detection
from runtime.world.field import Field
from runtime.world.types import RobotAction, RobotId
from tactic_dsl.cli import main

ROOT = Path(__file__).resolve().parent.parent
ATTACKER = str(ROOT / "examples" / "attacker.scene")


def forward(world):
    return {RobotId("blue", 0): RobotAction(vx=1.0, frame="robot")}


class Camera(VisionSource):
    """A fake camera at the loop's rate until ``silent_after`` (loop clock)."""

    def __init__(self, silent_after: float = math.inf) -> None:
        super().__init__(VisionTracker("blue"))
        self.silent_after = silent_after

    def poll(self, now):
        if now <= self.silent_after:
            self.feed([encode_detection(500.0 + now, robots=[(RobotId("blue", 0), 0.0, 0.0, 0.0)],
                                        balls=[(1.0, 0.0)])], now)
        return self.tracker.world_state()


class _FullDisk(SslLogWriter):
    """An SSL log writer whose disk fills after ``room`` records."""

    def __init__(self, path, room: int) -> None:
        super().__init__(path)
        self.room = room

    def write(self, rec):
        if self.records >= self.room:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        super().write(rec)


def test_a_full_disk_stops_recording_with_one_line_and_the_final_stops_go_out(tmp_path):
    lines: list[str] = []
    rec = Recorder([_FullDisk(tmp_path / "x.log", room=20)], notify=lines.append)
    tx = MockTransport()
    clk = FakeClock()
    rep = run_loop(Camera(), forward, RecordingTransport(tx, rec), clock=clk, sleep=clk.sleep, max_frames=60,
                   robot_ids=[0], install_signal_handlers=False)
    rec.close()
    assert rep.frames == 60 and rep.final_stops_sent == 3 and rep.send_failures == 0
    assert len(tx.frames) == 63 and all(c.is_stop for _, cmds in tx.frames[-3:] for c in cmds)
    assert not all(c.is_stop for _, cmds in tx.frames[:60] for c in cmds)  # the run went on driving
    assert len(lines) == 1 and "No space left on device" in lines[0] and "x.log" in lines[0]
    assert rec.failed.is_set() and os.listdir(tmp_path) == []  # no partial file, no file


def test_partial_files_of_killed_runs_are_removed_on_the_next_start(tmp_path):
    target = tmp_path / "run.mcap"
    dead = tmp_path / ".run.mcap.999999999.part"  # no such process
    live = tmp_path / f".run.mcap.{os.getpid() + 0}.part"
    other = tmp_path / ".other.log.999999999.part"
    for p in (dead, live, other):
        p.write_bytes(b"x")
    assert remove_stale_parts(target) == [dead]
    assert live.exists() and other.exists()
    notes: list[str] = []
    rec = open_recorder([str(tmp_path / "other.log")], {}, notify=notes.append)
    rec.close()
    assert not other.exists() and (tmp_path / "other.log").exists() and "killed" in notes[0]


def _log_bytes(records: list[LogRecord]) -> bytes:
    out = HEADER + struct.pack(">i", 1)
    for r in records:
        out += struct.pack(">qii", r.timestamp_ns, r.type, len(r.data)) + r.data
    return out


def _vision(k: int, t_ns: int) -> LogRecord:
    return LogRecord(t_ns, MESSAGE_SSL_VISION_2014, encode_detection(
        10.0 + k / 60, frame_number=k, robots=[(RobotId("blue", 0), 0.01 * k, 0.0, 0.0)], balls=[(0.5, 0.0)]))


@pytest.mark.parametrize("damage", ["gzip-crc", "gzip-garbage", "huge-record", "sent-json", "sent-keys"])
def test_damaged_logs_name_the_file_and_the_byte(tmp_path, damage):
    recs = [_vision(k, 1_000_000_000 + k * 16_666_667) for k in range(40)]
    path = tmp_path / ("d.log.gz" if damage.startswith("gzip") else "d.log")
    if damage == "huge-record":
        raw = _log_bytes(recs[:5]) + struct.pack(">qii", 2_000_000_000, MESSAGE_SSL_VISION_2014, 64 << 20)
    elif damage.startswith("sent"):
        bad = SENT_TAG + (b"{not json" if damage == "sent-json" else json.dumps({"team": "blue"}).encode())
        raw = _log_bytes(recs[:5] + [LogRecord(2_000_000_000, MESSAGE_UNKNOWN, bad)] + recs[5:])
    else:
        raw = bytearray(gzip.compress(_log_bytes(recs), mtime=0))
        if damage == "gzip-crc":
            raw[-8] ^= 0xFF
        else:
            mid = len(raw) // 2
            raw[mid:mid + 40] = bytes(40)
        raw = bytes(raw)
    path.write_bytes(raw)
    with pytest.raises(SslLogError, match=rf"{path.name}.*byte \d+"):
        list(read_log(path))


def test_damaged_log_in_tactic_run_exits_1_without_traceback(tmp_path, capsys):
    recs = [_vision(k, 1_000_000_000 + k * 16_666_667) for k in range(200)]
    raw = bytearray(gzip.compress(_log_bytes(recs), mtime=0))
    raw[len(raw) // 2: len(raw) // 2 + 64] = bytes(64)
    path = tmp_path / "damaged.log.gz"
    path.write_bytes(bytes(raw))
    code = main(["run", ATTACKER, "--vision", f"log://{path}", "--speed", "max", "--iterations", "5"])
    captured = capsys.readouterr()
    assert code == 1 and "Traceback" not in captured.err + captured.out
    assert "damaged.log.gz" in captured.err + captured.out and "byte" in captured.err + captured.out


def test_a_100_year_gap_is_shortened_and_reported(tmp_path):
    year = int(365.25 * 86400e9)
    recs = [_vision(k, 1_000_000_000 + k * 16_666_667) for k in range(30)]
    recs += [_vision(30 + k, 100 * year + k * 16_666_667) for k in range(30)]
    path = write_log(tmp_path / "gap.log", recs)
    player = LogPlayer(path, "blue", speed=None)
    rep = run_loop(player.source(), forward, MockTransport(), referee=player.referee(), clock=player.clock,
                   sleep=player.sleep, stop_event=player.finished, robot_ids=[0], budget=math.inf,
                   install_signal_handlers=False, max_frames=10_000)
    assert rep.reason == "stopped" and rep.frames < 200
    assert player.gaps == 1 and player.gap_skipped > 99 * 365 * 86400


def test_read_ahead_is_bounded_in_bytes(tmp_path):
    recs = [LogRecord(1_000_000_000 + k, MESSAGE_SSL_VISION_2014, encode_detection(
        10.0 + k / 60, frame_number=k, robots=[(RobotId("blue", i % 16), 0.1 * i, 0.0, 0.0) for i in range(16)]))
        for k in range(400)]
    path = write_log(tmp_path / "big.log", recs)
    size = len(recs[0].data)
    player = LogPlayer(path, "blue", speed=None, read_ahead_bytes=50 * size)
    assert len(player._buf) <= 51 and player._buf_bytes <= 51 * size


def test_sent_record_round_trip_still_decodes(tmp_path):
    cmds = [RobotCommand(0, forward=0.5)]
    path = write_log(tmp_path / "s.log", [_vision(0, 1), sent_record(2, cmds, "blue")])
    assert [r.sent for r in read_log(path) if r.is_sent] == [("blue", cmds)]


def test_a_late_frame_stops_the_robots_with_a_reason():
    clk = FakeClock()
    records = []

    def slow_once(world):
        if len(records) == 20:
            clk.t += 0.2  # the loop's own thread was held up 200 ms
        return forward(world)

    tx = MockTransport()
    rep = run_loop(Camera(), slow_once, tx, clock=clk, sleep=clk.sleep, max_frames=40, robot_ids=[0],
                   on_frame=records.append, budget=1.0, install_signal_handlers=False)
    late = [r for r in records if r.watchdog == LATE]
    assert len(late) == 1 and late[0].frame == 21 and all(c.is_stop for c in late[0].commands)
    assert rep.late_stops == 1 and "stopped for lateness 1" in rep.summary()


def test_a_dead_simulator_ends_the_run_within_its_bound():
    clk = FakeClock()
    rep = run_loop(Camera(silent_after=1.0), forward, MockTransport(), clock=clk, sleep=clk.sleep,
                   robot_ids=[0], vision_lost_after=1.0, install_signal_handlers=False)
    assert rep.reason == "vision-lost" and 1.95 <= rep.vision_lost_at <= 2.05
    assert rep.watchdog[VISION_SILENT] >= 50  # stopped from 80 ms of silence on


@pytest.mark.parametrize("argv, word", [
    (["--seconds", "nan"], "--seconds"), (["--seconds", "inf"], "--seconds"),
    (["--wait-vision", "-1"], "--wait-vision"),
    (["--vision-timeout", "0"], "--vision-timeout"), (["--place-timeout", "nan"], "--place-timeout"),
    (["--vision-lost", "x"], "--vision-lost"), (["--iterations", "0"], "--iterations"),
    (["--speed", "nan", "--vision", "log://x.log"], "--speed"),
    (["--vision", "udp://127.0.0.1:1", "--radio", "grsim://no-such-host.invalid"], "no-such-host.invalid"),
])
def test_bad_options_are_usage_errors_naming_the_option(argv, word, capsys):
    with pytest.raises(SystemExit) as e:
        raise SystemExit(main(["run", ATTACKER, *argv]))
    err = capsys.readouterr().err
    assert e.value.code == 2 and word in err and "Traceback" not in err


def test_the_world_is_one_instant_across_cameras():
    """Camera 0 sees a 5 m/s ball, camera 1 (8 ms later) only a robot: the ball is predicted to camera 1's
    instant (it was 4 cm behind, over the planner's 3 cm tolerance)."""
    tr = VisionTracker("blue")
    for k in range(30):
        t = 100.0 + k / 60
        tr.feed(encode_detection(t, camera_id=0, balls=[(5.0 * (t - 100.0), 0.0)]))
        tr.feed(encode_detection(t + 0.008, camera_id=1, robots=[(RobotId("blue", 0), -1.0, 0.0, 0.0)]))
    ws = tr.world_state()
    assert ws is not None and abs(ws.ball.x - 5.0 * (29 / 60 + 0.008)) < 0.005


def test_a_flood_of_detections_is_capped_and_counted():
    tr = VisionTracker("blue")
    flood = encode_detection(1.0, robots=[(RobotId("blue", i % 16), 0.01 * i, 0.0, 0.0) for i in range(510)],
                             balls=[(0.001 * i, 0.0) for i in range(2351)])
    tr.feed(flood)
    assert tr.stats.dropped_detections == (510 - 16) + (2351 - 16)
    assert len(tr.world_state().robots) == 16
    src = VisionSource(VisionTracker("blue"))
    src.feed([encode_detection(1.0 + k / 1000, robots=[(RobotId("blue", 0), 0, 0, 0)]) for k in range(500)], 0.0)
    assert src.tracker.stats.dropped_packets == 500 - 32 and src.tracker.stats.detections == 32


def test_a_field_mismatch_is_said_only_when_it_matters():
    from dataclasses import replace

    from runtime.planner.closed_loop import field_differences

    a = Field.division("A")
    assert field_differences(replace(a, center_radius=0.495), a) == []
    assert field_differences(Field.division("B"), a)[0].startswith("length 9 m (scene 12 m)")


def test_the_loop_and_the_search_share_no_tactic_objects():
    """The reactive fallback (loop thread) and the search (its own thread) each have their own agents."""
    from runtime.planner.cli import load_scene
    from runtime.planner.closed_loop import scene_problem_factory
    from runtime.scene import build_scene

    scene, lib = load_scene(ATTACKER, None)
    ws = build_scene(scene, lib).world.state()
    live = scene_problem_factory(scene, lib, scene.goal, "goal")(Field(), ws, ())
    assert live is not None
    searched, reactive = live.problem.controller.agents, live.reactive.agents
    assert len(searched) == len(reactive)
    assert not {id(a) for a in searched} & {id(a) for a in reactive}
    pairs = zip(searched, reactive, strict=True)
    assert all(getattr(a, "tactic", None) is None or a.tactic is not b.tactic for a, b in pairs)


def test_search_errors_reach_the_loop_in_order_and_close_stops_the_thread():
    from runtime.planner import BGTPlanner, Budget
    from runtime.planner.cli import load_scene
    from runtime.planner.closed_loop import LivePlanner, scene_problem_factory

    scene, lib = load_scene(ATTACKER, None)
    planner = LivePlanner(scene_problem_factory(scene, lib, scene.goal, "goal"), BGTPlanner(),
                          Budget(iterations=20), seed=1, field=Field(), threaded=True)
    planner._errors.put(ValueError("first"))
    planner._errors.put(KeyError("second"))
    with pytest.raises(ValueError, match="first"):
        planner(None)  # type: ignore[arg-type]
    with pytest.raises(KeyError, match="second"):
        planner(None)  # type: ignore[arg-type]
    planner._ensure_thread()
    planner.close()
    assert planner._thread is not None and not planner._thread.is_alive()


def test_a_blocked_status_stream_and_a_failing_frame_hook_hold_nothing():
    """A status pipe nobody reads blocks its writer thread, not the loop; an on_frame that raises is counted."""
    import threading

    class Blocked:
        def __init__(self) -> None:
            self.release = threading.Event()
            self.done = 0

        def write(self, text: str) -> int:
            self.release.wait(10)
            self.done += 1
            return len(text)

        def flush(self) -> None:
            pass

        def isatty(self) -> bool:
            return False

    def hook(rec):
        raise OSError(errno.ENOSPC, "No space left on device")

    clk = FakeClock()
    stream = Blocked()
    tx = MockTransport()
    rep = run_loop(Camera(), forward, tx, clock=clk, sleep=clk.sleep, max_frames=120, robot_ids=[0], status=True,
                   status_stream=stream, status_every=0.1, on_frame=hook, install_signal_handlers=False)
    written_meanwhile = stream.done
    stream.release.set()
    assert written_meanwhile == 0  # the loop ran its 120 frames while the first write was still blocked
    assert rep.frames == 120 and rep.final_stops_sent == 3 and rep.hook_failures == 120
    assert "frame-hook failures" in rep.summary()
