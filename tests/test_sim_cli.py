"""`tactic sim`: timeline, trajectory JSON, picture and animation, example scenes, exit codes."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tactic_dsl.cli import main
from tactic_dsl.compiler import compile_paths

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"


def sim(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(["sim", *argv, "-q"])
    out, err = capsys.readouterr()
    return code, out, err


def test_writes_trajectory_picture_and_animation_and_prints_the_timeline(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    traj, svg, anim = tmp_path / "run.json", tmp_path / "field.svg", tmp_path / "run.html"
    code, out, err = sim(capsys, str(EXAMPLES / "attacker.scene"), "--seconds", "3", "--seed", "1",
                         "-o", str(traj), "--picture", str(svg), "--animation", str(anim))
    assert code == 0, err
    assert "Traceback" not in err
    # the timeline: start states, then switches with who, when, from, to, probability and why
    assert "blue0" in out and "attacker" in out and "get_ball" in out
    assert "start" in out
    assert "when has_ball" in out
    assert "0.80" in out
    doc = json.loads(traj.read_text())
    assert doc["format"] == "tactic-sim-trajectory" and doc["version"] == 1
    assert doc["seed"] == 1 and doc["scene"]["name"] == "attacker_vs_keeper"
    assert len(doc["frames"]) == 3 * 60 + 1
    fr = doc["frames"][0]
    assert set(fr["robots"]) == {"blue0", "blue1", "yellow0", "yellow1"}
    assert len(fr["robots"]["blue0"]) == len(doc["columns"]["robot"])
    assert len(fr["ball"]) == len(doc["columns"]["ball"])
    assert fr["states"]["blue0"] == "get_ball"
    assert "actions" in fr and "actions" not in doc["frames"][-1]
    sw = doc["switches"][0]
    assert set(sw) == {"t", "robot", "tactic", "from", "to", "why", "probability"}
    assert doc["goal"]["text"] == "ball_in(opponent_goal)"
    text = svg.read_text()
    assert text.startswith("<svg") and text.rstrip().endswith("</svg>")
    assert "<polyline" in text and "#1f5fd6" in text  # paths in team colours
    page = anim.read_text()
    assert page.startswith("<!DOCTYPE html>") and "requestAnimationFrame" in page
    for f in (traj, svg, anim):
        assert f"wrote {f}" in out


def test_same_seed_same_trajectory_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scene = str(EXAMPLES / "sampled_attacker.scene")
    a, b, c = tmp_path / "a.json", tmp_path / "b.json", tmp_path / "c.json"
    for path, seed in ((a, "5"), (b, "5"), (c, "6")):
        code, _, err = sim(capsys, scene, "--seconds", "3", "--seed", seed, "-o", str(path))
        assert code == 0, err
    assert a.read_bytes() == b.read_bytes()
    assert a.read_bytes() != c.read_bytes()


def test_json_format(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = sim(capsys, str(EXAMPLES / "passing.scene"), "--seconds", "2", "--format", "json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["start"] == {"blue0": "get_ball", "blue1": "wait"}
    assert any(s["from"] == "get_ball" and s["to"] == "aim" for s in doc["switches"])
    assert doc["end"]["t"] == pytest.approx(2.0)


def _library_names() -> tuple[set[str], set[str]]:
    res = compile_paths([ROOT / "tactics"])
    assert res.ok
    return set(res.library.tactics), set(res.library.plays)


def test_examples_cover_every_tactic_and_play_of_the_library() -> None:
    tactics, plays = _library_names()
    res = compile_paths([EXAMPLES])
    assert res.ok, [d.message for d in res.diagnostics]
    used_t: set[str] = set()
    used_p: set[str] = set()
    for sc in res.library.scenes.values():
        if sc.play is not None:
            used_p.add(sc.play.tactic)
            used_t.update(r.tactic for r in res.library.plays[sc.play.tactic].roles)
        for p in sc.robots:
            if p.behaviour is not None and p.behaviour.kind == "runs":
                used_t.add(p.behaviour.tactic)
    assert tactics <= used_t, tactics - used_t
    assert plays <= used_p, plays - used_p


@pytest.mark.parametrize("scene", sorted(p.name for p in EXAMPLES.glob("*.scene")))
def test_every_example_scene_runs(scene: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    svg = tmp_path / "f.svg"
    code, out, err = sim(capsys, str(EXAMPLES / scene), "--seconds", "2", "--picture", str(svg))
    assert code == 0, err
    assert "Traceback" not in err
    assert "start" in out and svg.exists()


def test_a_tactic_or_play_name_replaces_the_scene_assignment(capsys: pytest.CaptureFixture[str]) -> None:
    scene = str(EXAMPLES / "goalkeeper.scene")
    code, out, err = sim(capsys, "attacker", "--scene", scene, "--seconds", "1")
    assert code == 0, err
    assert "blue0    tactic attacker" in out
    code, out, err = sim(capsys, "pass_and_shoot", "--scene", str(EXAMPLES / "passing.scene"), "--lib",
                         str(ROOT / "tactics"), "--seconds", "1")
    assert code == 0, err
    assert "blue0    tactic passer" in out and "blue1    tactic receiver" in out
    # a tactic file that declares one tactic, on a scene of another file
    code, out, err = sim(capsys, str(ROOT / "tactics" / "goalkeeper.tactic"), "--scene",
                         str(EXAMPLES / "attacker.scene"), "--seconds", "1")
    assert code == 0, err
    assert "blue0    tactic goalkeeper" in out


def test_scene_by_name_from_a_folder(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = sim(capsys, str(EXAMPLES), "--scene", "defence", "--seconds", "1")
    assert code == 0, err
    assert "scene `defence`" in out
    code, _, err = sim(capsys, str(EXAMPLES))
    assert code == 2 and "pick a scene" in err


def test_usage_errors_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scene = str(EXAMPLES / "attacker.scene")
    cases = [
        ["missing.scene"],
        ["attackr", "--scene", scene],
        [scene, "--picture", str(tmp_path / "x.png")],
        [scene, "-o", str(tmp_path / "no" / "such" / "dir.json")],
        [scene, "--seconds", "-1"],
        [scene, "--scene", "nope"],
        [str(EXAMPLES), "--scene", "nope"],
    ]
    for argv in cases:
        code, _, err = sim(capsys, *argv)
        assert code == 2, (argv, err)
        assert err.startswith("tactic: error:") and "Traceback" not in err


def test_errors_in_user_files_exit_1_with_diagnostics(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.scene"
    bad.write_text("scene s {\n  robot 0 at (0 m, 0 m) runs nope()\n}\n")
    code, _, err = sim(capsys, str(bad))
    assert code == 1
    assert "bad.scene:2:" in err and "unknown tactic `nope`" in err and "Traceback" not in err
    # compiles, but cannot be set up: a play needing a robot the scene does not have on our side
    lib = ROOT / "tactics" / "attacker.tactic"
    one = tmp_path / "one.scene"
    one.write_text(f'use "{lib}"\nscene one {{ robot 3 at (1 m, 0 m) runs attacker() }}\n')
    code, _, err = sim(capsys, "attacker", "--scene", str(one), "--robot", "1")
    assert code == 1 and "no robot 1" in err


def test_the_installed_command(tmp_path: Path) -> None:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    out = tmp_path / "t.json"
    p = subprocess.run([sys.executable, "-m", "tactic_dsl.cli", "sim", str(EXAMPLES / "defender.scene"),
                        "--seconds", "1", "-o", str(out)], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "scene `defence`" in p.stdout
    assert json.loads(out.read_text())["version"] == 1


def test_a_tactic_runs_on_an_empty_field_without_a_scene(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`tactic sim FILE.tactic --tactic NAME`: our robot 1 m behind the ball on the centre spot, no opponents;
    the library attacker scores on the empty field."""
    traj = tmp_path / "run.json"
    code, out, err = sim(capsys, str(ROOT / "tactics" / "attacker.tactic"), "--tactic", "attacker", "-o", str(traj))
    assert code == 0, err
    assert "attacker on an empty field" in out and "scored" in out
    doc = json.loads(traj.read_text())
    assert [r["name"] for r in doc["robots"]] == ["blue0"]
    first = doc["frames"][0]
    assert first["ball"][:2] == [0.0, 0.0] and first["robots"]["blue0"][:2] == [-1.0, 0.0]
    assert doc["finished"]["blue0"]["state"] == "scored"
    code, out, err = sim(capsys, str(ROOT / "tactics" / "attacker.tactic"), "--tactic", "attacker", "--robot", "3",
                         "--seconds", "0.5")
    assert code == 0 and "blue3" in out, err


def test_tactic_option_errors_are_usage_errors(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, _, err = sim(capsys, str(ROOT / "tactics" / "attacker.tactic"), "--tactic", "atacker")
    assert code == 2 and "did you mean `attacker`" in err
    f = tmp_path / "needs.tactic"
    f.write_text("tactic t(spot: point) {\n  start a\n  state a = GoTo(target = spot) { when done -> a }\n}\n")
    code, _, err = sim(capsys, str(f), "--tactic", "t")
    assert code == 2 and "`spot` (no default)" in err
    code, _, err = sim(capsys, "attacker", "--tactic", "attacker")
    assert code == 2 and "--tactic NAME goes with the file" in err
