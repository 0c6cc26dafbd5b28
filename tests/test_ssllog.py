"""SSL log files (runtime.radio.ssllog): the league's byte layout, round trips, truncated and foreign files,
recording a loopback run and replaying it into the loop, and `tactic run --record` / `--vision log://`."""

from __future__ import annotations

import gzip
import json
import math
import re
import struct
from pathlib import Path

import pytest

from runtime.radio import GrSimTransport, MockTransport, VisionSource, run_loop
from runtime.radio.commands import RobotCommand
from runtime.radio.referee import encode_referee
from runtime.radio.ssllog import (
    MESSAGE_SSL_INDEX_2021,
    MESSAGE_SSL_REFBOX_2013,
    MESSAGE_SSL_VISION_2014,
    LogPlayer,
    LogRecord,
    Recorder,
    RecordingReceiver,
    RecordingTransport,
    SslLogError,
    SslLogWriter,
    read_log,
    sent_record,
    write_log,
)
from runtime.radio.vision import VisionReceiver, VisionTracker, encode_detection, encode_geometry
from runtime.world.field import Field
from runtime.world.types import RobotAction, RobotId, WorldState

ROOT = Path(__file__).resolve().parent.parent
ATTACKER = str(ROOT / "examples" / "attacker.scene")


def _records() -> list[LogRecord]:
    out = [LogRecord(1_000_000_000, MESSAGE_SSL_VISION_2014, encode_geometry(Field()))]
    for k in range(30):
        t = 1_000_000_000 + (k + 1) * 16_666_667
        out.append(LogRecord(t, MESSAGE_SSL_VISION_2014, encode_detection(
            100.0 + k / 60, frame_number=k, robots=[(RobotId("blue", 0), -1.0 + k * 0.01, 0.5, 0.1)],
            balls=[(0.2, -0.1 * k)])))
        if k % 10 == 0:
            out.append(LogRecord(t + 1000, MESSAGE_SSL_REFBOX_2013, encode_referee("STOP", command_counter=k)))
        out.append(sent_record(t + 2000, [RobotCommand(0, forward=0.25 * k, angular=-1.5)], "blue"))
    return out


@pytest.mark.parametrize("name", ["run.log", "run.log.gz"])
def test_round_trip_same_messages_and_timestamps(tmp_path, name):
    recs = _records()
    p = write_log(tmp_path / name, recs)
    assert list(read_log(p)) == recs
    raw = p.read_bytes()
    if name.endswith(".gz"):
        assert raw[:2] == b"\x1f\x8b"
        raw = gzip.decompress(raw)
    # the league's layout: 'SSL_LOG_FILE', int32 version 1, then int64 ns / int32 type / int32 size, big-endian
    assert raw[:16] == b"SSL_LOG_FILE\x00\x00\x00\x01"
    ts, typ, size = struct.unpack(">qii", raw[16:32])
    assert (ts, typ, size) == (recs[0].timestamp_ns, MESSAGE_SSL_VISION_2014, len(recs[0].data))
    assert raw[32:32 + size] == recs[0].data
    sent = [r.sent for r in recs if r.sent is not None]
    assert sent[3] == ("blue", [RobotCommand(0, forward=0.75, angular=-1.5)])


@pytest.mark.parametrize("name", ["cut.log", "cut.log.gz"])
def test_a_truncated_log_ends_with_a_clear_message(tmp_path, name):
    full = write_log(tmp_path / ("full" + name[3:]), _records())
    data = full.read_bytes()
    for cut in (len(data) - 1, len(data) - 7, len(data) // 2, 20):
        p = tmp_path / name
        p.write_bytes(data[:cut])
        with pytest.raises(SslLogError) as e:
            list(read_log(p))
        text = str(e.value)
        assert str(p) in text and ("truncated" in text) and "byte" in text


def test_not_a_log_other_version_and_an_index_record(tmp_path):
    p = tmp_path / "x.log"
    p.write_bytes(b"hello world, not a log at all")
    with pytest.raises(SslLogError, match="not an SSL log file"):
        list(read_log(p))
    p.write_bytes(b"SSL_LOG_FILE" + struct.pack(">i", 2))
    with pytest.raises(SslLogError, match="version 2"):
        list(read_log(p))
    recs = _records()[:5]
    body = b"".join(struct.pack(">qii", r.timestamp_ns, r.type, len(r.data)) + r.data for r in recs)
    index = struct.pack(">qii", 0, MESSAGE_SSL_INDEX_2021, 8) + struct.pack(">q", 16)  # ssl-go-tools appends one
    p.write_bytes(b"SSL_LOG_FILE" + struct.pack(">i", 1) + body + index + b"\x00\x00\x00")
    assert list(read_log(p)) == recs
    with pytest.raises(SslLogError, match="cannot open"):
        list(read_log(tmp_path / "missing.log"))


def test_writer_is_atomic_and_abort_leaves_nothing(tmp_path):
    w = SslLogWriter(tmp_path / "a.log.gz")
    w.write(_records()[0])
    assert not (tmp_path / "a.log.gz").exists()
    w.close()
    assert len(list(read_log(tmp_path / "a.log.gz"))) == 1
    w = SslLogWriter(tmp_path / "b.log")
    w.abort()
    assert list(tmp_path.iterdir()) == [tmp_path / "a.log.gz"]


def test_player_feeds_vision_and_referee_by_time(tmp_path):
    p = write_log(tmp_path / "m.log", [r for r in _records() if r.sent is None])  # a match log: nothing sent
    player = LogPlayer(p, "blue", speed=None)
    assert not player.framed
    src, ref = player.source(), player.referee()
    seen = []
    while not player.finished.is_set():
        now = player.clock()
        st = ref.poll()
        ws = src.poll(now)
        seen.append((ws, st))
        player.sleep(1 / 60)
    assert player.vision_fed == 31 and player.referee_fed == 3
    assert seen[-1][1] is not None and seen[-1][1].command == "STOP" and seen[-1][1].command_counter == 20
    ws = seen[-1][0]
    assert ws is not None and math.isclose(ws.robots[RobotId("blue", 0)].x, -1.0 + 0.29, abs_tol=0.02)


# ---- a loopback run recorded, then replayed ------------------------------------------------------

def _to_ball(ws: WorldState) -> dict[RobotId, RobotAction]:
    """A deterministic controller: blue 0 drives toward the ball and turns to face it."""
    r = ws.robots.get(RobotId("blue", 0))
    if r is None:
        return {}
    dx, dy = ws.ball.x - r.x, ws.ball.y - r.y
    d = math.hypot(dx, dy) or 1.0
    s = min(1.0, d)
    w = math.remainder(math.atan2(dy, dx) - r.theta, 2 * math.pi) * 2.0
    return {RobotId("blue", 0): RobotAction(s * dx / d, s * dy / d, w, "field")}


def test_recorded_loopback_run_replayed_drives_the_same_commands(tmp_path):
    """A run against the loopback fake simulator (real UDP, 60 Hz, 4 cameras) is recorded through the
    recording receiver and transport `tactic run --record` uses; replayed at max speed, the loop sees the
    same world in the same frames and sends the very same commands."""
    from test_radio_fakesim import FakeProcess, free_port

    port = free_port()
    fake = FakeProcess(port)
    log = tmp_path / "loop.log.gz"
    rec = Recorder([SslLogWriter(log)])
    try:
        source = VisionSource(tracker=VisionTracker("blue"),
                              receiver=RecordingReceiver(VisionReceiver(f"udp://127.0.0.1:{port}"), rec))
        transport = RecordingTransport(GrSimTransport("127.0.0.1", fake.port("cmd")), rec)
        # (watchdogs that time the machine itself, overrun and vision silence, off: this is about what the loop saw)
        live = run_loop(source, _to_ball, transport, team="blue", duration=1.5, robot_ids=[0], budget=math.inf,
                        vision_timeout=math.inf, install_signal_handlers=False)
        source.close()
        transport.close()
    finally:
        rec.close()
        fake.result()
    sent = [r.sent for r in read_log(log) if r.sent is not None]
    assert live.frames > 40 and len(sent) == live.frames + live.final_stops_sent
    moving = [c for _, cmds in sent[:live.frames] for c in cmds if not c.is_stop]
    assert len(moving) > 30  # the robot really drove

    player = LogPlayer(log, "blue", speed=None)
    assert player.framed
    mock = MockTransport()
    run_loop(player.source(), _to_ball, mock, team="blue", referee=player.referee(), robot_ids=[0], budget=math.inf,
             vision_timeout=math.inf, clock=player.clock, sleep=player.sleep, stop_event=player.finished,
             install_signal_handlers=False)
    replayed = [cmds for _, cmds in mock.frames]
    assert replayed[:live.frames] == [cmds for _, cmds in sent[:live.frames]]


# ---- the CLI ----------------------------------------------------------------------------------------

def _cli(args: list[str]) -> int:
    from tactic_dsl.cli import main

    return main(args)


def test_cli_records_a_sim_run_and_replays_it(tmp_path, capsys):
    """`tactic run --sim --lockstep --record x.log.gz` writes the built-in world as vision plus what was sent;
    `--vision log://x.log.gz --speed max` replays it (twice: the same commands, a virtual clock); a truncated
    copy ends with a clear message and exit 1."""
    log = tmp_path / "run.log.gz"
    code = _cli(["run", ATTACKER, "--lockstep", "--seconds", "2", "--record", str(log)])
    capsys.readouterr()
    assert code in (0, 1)
    recs = list(read_log(log))
    kinds = {r.type for r in recs}
    assert MESSAGE_SSL_VISION_2014 in kinds and any(r.sent for r in recs)
    outs = []
    for k in range(2):
        again = tmp_path / f"replay{k}.log"
        code = _cli(["run", ATTACKER, "--vision", f"log://{log}", "--speed", "max", "--iterations", "50",
                     "--record", str(again), "--animation", str(tmp_path / "replay.html")])
        out = capsys.readouterr()
        assert "Traceback" not in out.err and "log ended" in out.out.splitlines()[-1] or "goal" in out.out
        # the recording has no referee messages: no referee was heard, none fell silent (no STOP rules)
        assert "referee silent" not in out.err.lower() + out.out.lower()
        outs.append([r.sent for r in read_log(again) if r.sent is not None])
    assert len(outs[0]) > 100 and outs[0] == outs[1]
    page = (tmp_path / "replay.html").read_text()  # the replay's animation: who did what, when
    assert '"kind":"switch"' in page or '"kind":"kick"' in page
    assert "get_ball" in page
    assert any(not c.is_stop for _, cmds in outs[0] for c in cmds)
    cut = tmp_path / "cut.log.gz"
    cut.write_bytes(log.read_bytes()[: log.stat().st_size // 2])
    code = _cli(["run", ATTACKER, "--vision", f"log://{cut}"])
    out = capsys.readouterr()
    assert code == 1 and "Traceback" not in out.err
    assert "truncated" in out.err and str(cut) in out.err


def test_cli_usage_errors(tmp_path, capsys):
    assert _cli(["run", ATTACKER, "--speed", "max"]) == 2
    assert "--speed goes with --vision log://" in capsys.readouterr().err
    assert _cli(["run", ATTACKER, "--vision", "log://x.log", "--speed", "fast"]) == 2
    assert "--speed takes a positive number" in capsys.readouterr().err
    assert _cli(["run", ATTACKER, "--record", str(tmp_path / "no" / "x.log")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert _cli(["run", ATTACKER, "--vision", f"log://{tmp_path / 'none.log'}"]) == 1
    assert "cannot open the log" in capsys.readouterr().err


def _match_log(path: Path, seconds: float = 3.0) -> Path:
    """A log as a game logger writes it at a match: 4 cameras of a Division A field with 11 robots a team,
    geometry every 30 frames, referee messages (STOP, then FORCE_START, blue on the positive half), tracker
    packets (type 5) the replay skips, and the index ssl-go-tools appends. None of our sent-commands records."""
    from test_radio_fakesim import FakeSim

    sim = FakeSim(0)
    sent: list[bytes] = []

    class _Out:
        def sendto(self, data: bytes, addr: object) -> None:
            sent.append(data)

        def close(self) -> None:
            pass

    real_out, sim.out = sim.out, _Out()
    real_out.close()
    w = SslLogWriter(path)
    t_ns = 1_700_000_000_000_000_000
    try:
        for k in range(int(seconds * 60)):
            sim.world.step({RobotId("yellow", 3): RobotAction(0.5, 0.0, 0.0, "field")}, 1 / 60)
            sent.clear()
            sim._publish()
            sim.frames += 1
            for d in sent:
                w.write(LogRecord(t_ns, MESSAGE_SSL_VISION_2014, d))
                t_ns += 1_000_000
            if k % 30 == 0:
                cmd = "STOP" if k < 60 else "FORCE_START"
                w.write(LogRecord(t_ns, MESSAGE_SSL_REFBOX_2013, encode_referee(
                    cmd, command_counter=0 if k < 60 else 1, blue_team_on_positive_half=True)))
                w.write(LogRecord(t_ns, 5, b"\x0a\x03abc"))  # a TrackerWrapperPacket: not ours to read
            t_ns += 16_666_667 - 4_000_000
    finally:
        w.close()
        sim._threads = []  # never started: only the sockets to close
        sim.close()
    raw = gzip.decompress(path.read_bytes())
    raw += struct.pack(">qii", 0, MESSAGE_SSL_INDEX_2021, 8) + struct.pack(">q", 16) + struct.pack(">q", len(raw))
    path.write_bytes(gzip.compress(raw))
    return path


def test_a_match_log_replays_into_the_loop(tmp_path, capsys):
    """A match log (4 cameras, 22 robots, referee, tracker packets, an index) replays without errors at max speed
    and at 4x real time; the referee's side (blue on the positive half) turns the field for us; the run ends
    with the log and its animation shows the robots the log holds."""
    log = _match_log(tmp_path / "match.log.gz")
    for speed in ("max", "4"):
        html = tmp_path / f"m{speed}.html"
        code = _cli(["run", ATTACKER, "--vision", f"log://{log}", "--speed", speed, "--iterations", "30",
                     "--animation", str(html)])
        out = capsys.readouterr()
        assert "Traceback" not in out.err
        last = out.out.splitlines()[-1]
        assert "the log ended after" in last and code in (0, 1), last
        assert "vision reports a 12 x 9 m field" in out.err
        data = html.read_text()
        assert '"name":"yellow10"' in data and '"name":"blue10"' in data
        assert re.search(r'"wx":6\.[0-9]+,', data)  # the Division A field (12 m) from the log's geometry
        doc = json.loads(re.search(r"const D = (\{.*?\});\n", data).group(1))
        # blue defends the positive half (referee): the picture is turned, blue 5 (x = -2.2 m in the log) is at +x
        assert doc["pose"][-1]["blue5"][0] == pytest.approx(2.2, abs=0.05)


def test_cli_records_a_loopback_run_received_and_sent(tmp_path, capsys):
    """`tactic run --vision udp://... --radio grsim://... --record` against the loopback fake simulator writes the
    datagrams received (4 cameras, geometry) and every frame sent; the recording replays at max speed."""
    from test_radio_fakesim import FakeProcess, free_port

    fake = FakeProcess(free_port())
    log = tmp_path / "live.log.gz"
    try:
        code = _cli(["run", ATTACKER, "--vision", f"udp://127.0.0.1:{fake.vision_port}", "--radio",
                     f"grsim://127.0.0.1:{fake.port('cmd')}", "--seconds", "1.5", "--record", str(log)])
    finally:
        fake.result()
    out = capsys.readouterr()
    assert code in (0, 1) and "Traceback" not in out.err
    recs = list(read_log(log))
    frames = int(re.search(r"(\d+) frames \(", out.err).group(1))
    assert sum(1 for r in recs if r.sent is not None) == frames + 3  # each frame, then the three final stops
    from runtime.radio.proto import ssl_vision_wrapper_pb2

    cams = set()
    for r in recs:
        if r.type == MESSAGE_SSL_VISION_2014:
            p = ssl_vision_wrapper_pb2.SSL_WrapperPacket.FromString(r.data)
            if p.HasField("detection"):
                cams.add(p.detection.camera_id)
    assert cams == {0, 1, 2, 3}
    code = _cli(["run", ATTACKER, "--vision", f"log://{log}", "--speed", "max", "--iterations", "30"])
    out = capsys.readouterr()
    assert "Traceback" not in out.err and "the log ended after" in out.out.splitlines()[-1]


def test_damage_found_during_a_replay_ends_it_with_the_message(tmp_path, capsys):
    """The log is read as it plays: damage past the first messages ends the replay (robots stopped) with the
    file and offset, exit 1; the player keeps what it fed before."""
    full = write_log(tmp_path / "long.log", _records() * 4)
    cut = tmp_path / "cut.log"
    cut.write_bytes(full.read_bytes()[:-10])
    player = LogPlayer(cut, "blue", speed=None, lookahead=20)
    src, ref = player.source(), player.referee()
    while not player.finished.is_set():
        ref.poll()
        src.poll(player.clock())
    assert player.error is not None and "truncated at byte" in str(player.error) and player.vision_fed > 100
    log = _match_log(tmp_path / "match.log.gz", seconds=9)
    data = log.read_bytes()
    (tmp_path / "late.log").write_bytes(gzip.decompress(data)[:-4000])
    code = _cli(["run", ATTACKER, "--vision", f"log://{tmp_path / 'late.log'}", "--speed", "max", "--iterations", "5"])
    out = capsys.readouterr()
    assert code == 1 and "Traceback" not in out.err
    assert "the replay stopped at damage in the log after" in out.out and "truncated at byte" in out.out
