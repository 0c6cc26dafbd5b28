"""`tactic eval`: sweeps over seeds and parameters, parameter checking, the report, plots, Ctrl-C."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from runtime.scenetest.monte_carlo import _split_values
from tactic_dsl.cli import main

CHOOSER = """
tactic chooser(p: number = 0.5, speed: speed = 1 m/s, label: bool = true) {
  start wait
  state wait = Wait(duration = 0.1 s) {
    when done: p -> right, 1 - p -> left
  }
  state right = GoTo(target = (1 m, 0 m), speed = speed) {
    when done -> arrived
  }
  state left = GoTo(target = (-1 m, 0 m), speed = speed) {
    when done -> arrived
  }
  success state arrived
}
"""

SCENE = """use "chooser.tactic"

scene choose {
  ball at (2 m, 2 m)
  robot 0 at (0 m, 0 m) runs chooser()
  duration 1 s
  goal x(self) > 0.9 m
  expect eventually x(self) > 0.1 m within 1 s with probability >= 0.3 over 20 seeds
  expect never x(self) < -0.3 m
}

scene other {
  ball at (2 m, 2 m)
  robot 0 at (0 m, 0 m) runs chooser(p = 1)
  duration 1 s
  expect eventually x(self) > 0.1 m within 1 s
}
"""


@pytest.fixture
def project(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    (tmp_path / "pyproject.toml").write_text("")
    (tmp_path / "chooser.tactic").write_text(CHOOSER)
    (tmp_path / "test_choose.scene").write_text(SCENE)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def run_eval(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, dict | str, str]:  # type: ignore[type-arg]
    code = main(["eval", "test_choose.scene", *args])
    out, err = capsys.readouterr()
    if "--format" in args and "json" in args and out.strip():
        return code, json.loads(out), err
    return code, out, err


def counts(data: dict) -> list[list[tuple[int, int]]]:  # type: ignore[type-arg]
    return [[(r["successes"], r["seeds"]) for r in p["results"]] for p in data["points"]]


def test_sweep_rows_match_separate_runs(project: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, data, _ = run_eval(capsys, "--scene", "choose", "--seeds", "30", "--param", "p=0,0.5,1", "--workers",
                             "0", "--format", "json")
    assert code == 0
    assert isinstance(data, dict)
    assert [p["params"] for p in data["points"]] == [{"chooser.p": v} for v in ("0", "0.5", "1")]
    labels = [e["label"] for e in data["expectations"]]
    assert len(labels) == 3 and labels[2].startswith("goal: eventually x(self) > 0.9 m")
    sweep = counts(data)
    for i, v in enumerate(("0", "0.5", "1")):
        c, one, _ = run_eval(capsys, "--scene", "choose", "--seeds", "30", "--param", f"chooser.p={v}", "--workers",
                             "0", "--format", "json")
        assert c == 0 and isinstance(one, dict)
        assert counts(one) == [sweep[i]]
    # p = 0 never goes right, p = 1 always does; 0.5 in between; `never x < -0.3 m` is the complement
    assert sweep[0][0] == (0, 30) and sweep[2][0] == (30, 30)
    assert 0 < sweep[1][0][0] < 30
    assert sweep[1][1] == sweep[1][0]
    mid = data["points"][1]["results"][0]
    assert len(mid["failed_seeds"]) == 30 - mid["successes"]
    assert mid["median_time"] is not None and 0.1 < mid["median_time"] < 1.0
    lo, hi = mid["interval"]
    assert lo < mid["rate"] < hi


def test_process_pool_gives_the_serial_results(project: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ("--scene", "choose", "--seeds", "16", "--param", "p=0.25,0.75", "--format", "json")
    c1, serial, _ = run_eval(capsys, *args, "--workers", "0")
    c2, pool, _ = run_eval(capsys, *args, "--workers", "2")
    assert c1 == c2 == 0 and isinstance(serial, dict) and isinstance(pool, dict)
    assert serial["points"] == pool["points"]


def test_text_report_and_results_file(project: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run_eval(capsys, "--scene", "choose", "--seeds", "8", "--param", "speed=0.5m/s,150 cm/s",
                              "--workers", "0", "-o", "res.json")
    assert code == 0, err
    assert isinstance(out, str)
    assert "8 seeds per point (0..7), 2 point(s)" in out
    assert re.search(r"^0\.5m/s\s+line 8: eventually x\(self\) > 0\.1 m within 1 s\s+\d/8\s+0\.\d{3}\s+\[", out, re.M)
    assert "150 cm/s" in out and "95% Wilson" in out
    data = json.loads((project / "res.json").read_text())
    assert data["seeds_total"] == 16 and data["seeds_done"] == 16 and not data["interrupted"]
    assert data["parameters"] == [{"name": "chooser.speed", "values": ["0.5m/s", "150 cm/s"]}]


@pytest.mark.parametrize(("param", "message"), [
    ("q=0,1", "no parameter `q`"),
    ("sped=1m/s", "did you mean `speed`?"),
    ("chooser.spede=1m/s", "did you mean `chooser.speed`?"),
    ("speed=1m,2m/s", "must be a speed, this is a length"),
    ("speed=2", "must be a speed, this is a plain number"),
    ("p=0,1.5", "probabilities 1.5, -0.5"),
    ("p=0,abc", "unknown name `abc`"),
    ("p=0,,1", "an empty value"),
    ("p", "write NAME=V1,V2,..."),
    ("speed=-1m/s", "`speed` of `GoTo` in state `right` of `chooser` would be -1 m/s"),
    ("label=1", "must be a condition"),
])
def test_bad_parameters_are_usage_errors(project: Path, capsys: pytest.CaptureFixture[str], param: str,
                                         message: str) -> None:
    code, out, err = run_eval(capsys, "--scene", "choose", "--seeds", "4", "--param", param)
    assert code == 2
    assert message in err
    assert "Traceback" not in err and out == ""


def test_other_usage_errors(project: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run_eval(capsys, "--seeds", "4")
    assert code == 2 and "pick a scene with --scene NAME" in err
    code, _, err = run_eval(capsys, "--scene", "chose", "--seeds", "4")
    assert code == 2 and "did you mean `choose`?" in err
    code, _, err = run_eval(capsys, "--scene", "choose", "--seeds", "4", "--executor", "rey")
    assert code == 2 and "unknown executor `rey`" in err
    code, _, err = run_eval(capsys, "--scene", "choose", "--seeds", "4", "--executor", "ray://nohost")
    assert code == 2 and "ray://HOST:PORT" in err
    code, _, err = run_eval(capsys, "--scene", "choose", "--seeds", "4", "--plot", "x.pdf")
    assert code == 2 and ".svg or .png" in err
    code, _, err = run_eval(capsys, "--scene", "choose", "--seeds", "0")
    assert code == 2 and "at least 1" in err
    code, _, err = run_eval(capsys, "--scene", "choose", "--seeds", "2", "--param", "p=0", "--param", "chooser.p=1")
    assert code == 2 and "given twice" in err
    code, _, err = run_eval(capsys, "--scene", "other", "--seeds", "2", "--planner", "bgt")
    assert code == 2 and "--planner needs a goal" in err


def test_skill_ranges_of_the_registry_apply(capsys: pytest.CaptureFixture[str]) -> None:
    scene = str(Path(__file__).parents[1] / "tactics" / "test_attacker.scene")
    code = main(["eval", scene, "--scene", "attacker_with_teammate", "--seeds", "3", "--param", "kick_speed=5m/s,8m/s"])
    err = capsys.readouterr().err
    assert code == 2
    assert "kick_speed=8m/s: `speed` of `Kick` in state `kick_goal` of `attacker` is 8 m/s, but it is at most" in err


def test_split_values_keeps_points_together() -> None:
    assert _split_values("(1 m, 2 m),(0 m, 0 m)") == ["(1 m, 2 m)", "(0 m, 0 m)"]
    assert _split_values("4m/s, 5 m/s") == ["4m/s", "5 m/s"]


def test_plot_has_one_series_per_expectation(project: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("matplotlib")
    code, out, err = run_eval(capsys, "--scene", "choose", "--seeds", "4", "--param", "p=0,1", "--workers", "0",
                              "--plot", "sweep.svg")
    assert code == 0, err
    svg = (project / "sweep.svg").read_text()
    assert len(set(re.findall(r'id="series-0-(\d+)"', svg))) == 3  # two expectations and the goal
    assert "heatmap-" not in svg
    code, out, err = run_eval(capsys, "--scene", "choose", "--seeds", "4", "--param", "p=0,1", "--param",
                              "speed=1m/s,2m/s", "--workers", "0", "--plot", "grid.svg")
    assert code == 0, err
    svg = (project / "grid.svg").read_text()
    assert len(set(re.findall(r'id="series-0-(\d+)"', svg))) == 3
    assert len(set(re.findall(r'id="series-1-(\d+)"', svg))) == 3
    assert len(set(re.findall(r'id="heatmap-(\d+)"', svg))) == 3
    code, _, err = run_eval(capsys, "--scene", "choose", "--seeds", "2", "--workers", "0", "--plot", "one.png")
    assert code == 0, err
    assert (project / "one.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_plots_title_and_labels_are_inside_the_picture(project: Path, capsys: pytest.CaptureFixture[str],
                                                            monkeypatch: pytest.MonkeyPatch) -> None:
    """The title was cut at both edges of a one-parameter plot (wider than the figure): now wrapped and laid out."""
    pytest.importorskip("matplotlib")
    from runtime.scenetest import monte_carlo

    seen: list[object] = []
    real = monte_carlo.write_plot
    monkeypatch.setattr(monte_carlo, "write_plot", lambda ev, path: (seen.append(ev), real(ev, path))[1])
    long_name = "the_chooser_goes_right_most_of_the_time"  # the title is wider than the figure
    (project / "test_long.scene").write_text(SCENE.replace("scene choose {", f"scene {long_name} {{"))
    code = main(["eval", "test_long.scene", "--scene", long_name, "--seeds", "2", "--param", "p=0,1",
                 "--workers", "0", "--plot", "sweep.svg"])
    assert code == 0, capsys.readouterr().err
    fig = monte_carlo.plot_figure(seen[0])  # type: ignore[arg-type]
    fig.canvas.draw()
    box = fig.bbox
    texts = [fig._suptitle, *(t for ax in fig.axes for t in (ax.xaxis.label, ax.yaxis.label, ax.title))]
    for text in texts:
        if text is None or not text.get_text():
            continue
        ext = text.get_window_extent()
        assert box.x0 <= ext.x0 and ext.x1 <= box.x1 and box.y0 <= ext.y0 and ext.y1 <= box.y1, text.get_text()
    assert "95% Wilson" in " ".join(fig._suptitle.get_text().split())


def test_eval_help_prints_a_plain_percent(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["eval", "--help"])
    out = capsys.readouterr().out
    assert "95% Wilson" in " ".join(out.split()) and "%%" not in out


def _interrupt(cmd: list[str], cwd: Path, ready: bytes) -> tuple[int, str, str]:
    """Start ``cmd``, wait until its stderr matches ``ready`` (seeds are running), send SIGINT, collect what
    it printed."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in [str(Path(__file__).parents[1]),
                                                                   os.environ.get("PYTHONPATH", "")] if p))
    p = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    assert p.stderr is not None
    seen = b""
    while not re.search(ready, seen):
        chunk = p.stderr.read1(4096)  # type: ignore[attr-defined]
        if not chunk:
            break
        seen += chunk
    p.send_signal(signal.SIGINT)
    out, err = p.communicate()
    return p.returncode, out.decode(), (seen + err).decode(errors="replace")


def test_ctrl_c_prints_partial_results_and_exits_130(project: Path) -> None:
    code, out, err = _interrupt([sys.executable, "-m", "tactic_dsl", "eval", "test_choose.scene", "--scene", "choose",
                                 "--seeds", "5000", "--param", "p=0,1", "--progress"], project,
                                rb"\| *[1-9]\d*/10000")
    assert code == 130, err
    assert "INTERRUPTED: partial results" in out
    done = int(re.search(r"(\d+)/10000 seed runs", out).group(1))  # type: ignore[union-attr]
    assert 1 <= done < 10000
    assert "line 8: eventually x(self) > 0.1 m" in out and "95% Wilson" in out
    assert "Traceback" not in err


def test_pytest_plugin_exits_2_on_ctrl_c(project: Path) -> None:
    big = SCENE.split("scene other")[0].replace("over 20 seeds", "over 10000 seeds")
    (project / "test_big.scene").write_text(big)
    code, out, err = _interrupt([sys.executable, "-m", "pytest", "-v", "-p", "no:cacheprovider", "test_big.scene"],
                                project, rb"\[scene seeds [1-9]")
    assert code == 2, out + err
    assert "KeyboardInterrupt" in out
    assert "passed" not in out
