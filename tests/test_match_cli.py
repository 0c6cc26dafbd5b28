"""`tactic match` from the command line: the report, the files it writes, usage errors, Ctrl-C."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from runtime.match.cli import parse_duration
from runtime.radio.referee import decode_referee
from runtime.radio.ssllog import MESSAGE_SSL_REFBOX_2013, MESSAGE_SSL_VISION_2014, read_log

ROOT = Path(__file__).resolve().parents[1]


def tactic(*args: str, **kw) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "tactic_dsl", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=300, **kw)


def test_durations():
    assert parse_duration("5min") == 300.0 and parse_duration("90") == 90.0 and parse_duration("2.5 s") == 2.5
    for bad in ("five", "-3s", "0"):
        try:
            parse_duration(bad)
        except ValueError as e:
            assert "duration" in str(e)
        else:
            raise AssertionError(bad)


def test_a_short_match_writes_its_report_log_and_animation(tmp_path):
    log, page, out = tmp_path / "m.log.gz", tmp_path / "m.html", tmp_path / "r.json"
    r = tactic("match", "--half", "8s", "--half-time", "1s", "--seed", "4", "--format", "json", "-o", str(out),
               "--record", str(log), "--animation", str(page), "-q")
    assert r.returncode == 0, r.stderr
    rep = json.loads(out.read_text())
    assert rep["completed"] and rep["seed"] == 4 and rep["division"] == "B"
    assert set(rep["score"]) == {"blue", "yellow"} and rep["restarts"][0]["command"] == "KICKOFF_BLUE"
    assert rep["frames"] > 2 * 8 * 60
    recs = list(read_log(log))
    vision = [x for x in recs if x.type == MESSAGE_SSL_VISION_2014]
    refs = [decode_referee(x.data) for x in recs if x.type == MESSAGE_SSL_REFBOX_2013]
    assert len(vision) >= rep["frames"] and refs
    assert refs[-1].stage in ("NORMAL_SECOND_HALF", "POST_GAME")
    html = page.read_text()
    assert html.startswith("<!DOCTYPE html>") or "<html" in html[:200]
    assert "prepare kickoff blue 0:0" in html and "running 0:0" in html


def test_usage_errors_exit_2():
    r = tactic("match", "--half", "soon")
    assert r.returncode == 2 and "duration" in r.stderr
    r = tactic("match", "--record", "m.txt")
    assert r.returncode == 2 and "--record" in r.stderr
    r = tactic("match", "--robots", "9")
    assert r.returncode == 2 and "division B allows 1 to 6" in r.stderr
    r = tactic("match", "--blue-play", "nothing_like_it")
    assert r.returncode == 1 and "no play `nothing_like_it`" in r.stderr


def test_ctrl_c_ends_with_the_report_so_far(tmp_path):
    log = tmp_path / "m.log"
    p = subprocess.Popen([sys.executable, "-m", "tactic_dsl", "match", "--format", "json", "-q", "--record",
                          str(log)], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         env=os.environ | {"PYTHONUNBUFFERED": "1"})
    # the log is opened once the teams are compiled and the match is set up (on loaded cores that took more
    # than the 6 s this test once slept): then it plays (the match is 10 minutes of simulated time). The log is
    # written to a hidden .part file and appears under its name only at the end: wait for the .part file
    for _ in range(600):
        if any(tmp_path.glob(".m.log.*.part")) or log.exists() or p.poll() is not None:
            break
        time.sleep(0.2)
    time.sleep(1.0)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    rep = json.loads(out)
    assert rep["interrupted"] and not rep["completed"] and rep["frames"] > 0


def test_the_summary_picture_shows_the_goals_shots_possession_and_halves(tmp_path):
    import xml.etree.ElementTree as ET

    pic, out = tmp_path / "m.svg", tmp_path / "r.json"
    # seed 3, 2 x 30 s: yellow scores at 28.0 s (the shortest seeded match with a goal we found)
    r = tactic("match", "--half", "30s", "--half-time", "1s", "--seed", "3", "--format", "json", "-o", str(out),
               "--summary", str(pic), "-q")
    assert r.returncode == 0, r.stderr
    rep = json.loads(out.read_text())
    assert rep["goals"], "the seeded match has no goal any more: pick a seed that scores"
    svg = ET.parse(pic).getroot()
    assert svg.tag == "{http://www.w3.org/2000/svg}svg"
    by_class: dict[str, list] = {}
    for e in svg.iter():
        by_class.setdefault(e.get("class") or "", []).append(e)
    goals = [(e.get("data-team"), float(e.get("data-t"))) for e in by_class["goal"]]
    assert goals == [(g["team"], g["t"]) for g in rep["goals"]]
    score = f"{rep['score']['blue']}:{rep['score']['yellow']}"
    assert score in by_class["goal"][-1].find("{http://www.w3.org/2000/svg}title").text
    shots = {e.get("data-team") for e in by_class["shot"]}
    assert {g["team"] for g in rep["goals"]} <= shots  # the scoring kick was a shot
    stages = [e.get("data-stage") for e in by_class["stage"]]
    assert stages == ["NORMAL_FIRST_HALF", "NORMAL_HALF_TIME", "NORMAL_SECOND_HALF", "POST_GAME"]
    shares = [(float(e.get("data-blue")), float(e.get("data-yellow"))) for e in by_class["possession"]]
    assert all(b + y <= 1.0 + 1e-9 for b, y in shares) and any(b > 0 for b, _ in shares) \
        and any(y > 0 for _, y in shares)
    r = tactic("match", "--summary", str(tmp_path / "m.png"))
    assert r.returncode == 2 and "--summary" in r.stderr and ".svg" in r.stderr
