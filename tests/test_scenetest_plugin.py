"""The scene-test pytest plugin, run on scene files in a scratch directory (pytester)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

WANDER = """
tactic wander() {
  start go
  state go = GoTo(target = (1 m, 0 m)) {
    when done -> rest
  }
  state rest = Wait(duration = 1 s) {
    when done -> go
  }
}
"""

PASSING = """use "wander.tactic"

scene rolls {
  ball at (0.1 m, 0 m) moving (1 m/s, 0 m/s)
  robot 0 at (-1 m, 1 m)
  duration 2 s
  expect eventually x(ball) > 0.5 m within 2 s
  expect never ball_in(own_half)
  expect x(ball) > 0.3 m at 1 s with probability >= 0.5 over 3 seeds
}

scene walks {
  ball at (2 m, 2 m)
  robot 0 at (-1 m, 0 m) runs wander()
  duration 3 s
  expect eventually distance(self, (1 m, 0 m)) < 5 cm within 3 s
  expect always x(self) < 1.1 m
}
"""

FAILING = """use "wander.tactic"

scene walks_too_little {
  ball at (2 m, 2 m)
  robot 0 at (-1 m, 0 m) runs wander()
  duration 3 s
  expect eventually x(self) > 2 m within 3 s
}
"""


@pytest.fixture
def scenes(pytester: pytest.Pytester) -> pytest.Pytester:
    pytester.makefile(".tactic", wander=WANDER)
    return pytester


def test_passing_scene_file(scenes: pytest.Pytester) -> None:
    scenes.makefile(".scene", test_ok=PASSING)
    res = scenes.runpytest("-v", "--scene-workers", "0")
    res.assert_outcomes(passed=5)
    assert res.ret == 0
    res.stdout.fnmatch_lines([
        "*test_ok.scene::rolls::line7-eventually PASSED*",
        "*test_ok.scene::rolls::line8-never PASSED*",
        "*test_ok.scene::rolls::line9-at PASSED*",
        "*test_ok.scene::walks::line16-eventually PASSED*",
        "*test_ok.scene::walks::line17-always PASSED*",
    ])
    # the statistical reading of multi-seed expectations is shown for passes too
    res.stdout.fnmatch_lines(["*scene expectations over seeds*", "PASS*3/3*rate 1.00*95% CI*>= 0.5*line9-at"])


def test_failing_scene_file_reports_seed_time_values_timeline_and_picture(scenes: pytest.Pytester) -> None:
    scenes.makefile(".scene", test_bad_walk=FAILING)
    res = scenes.runpytest("--scene-workers", "0")
    res.assert_outcomes(failed=1)
    assert res.ret == 1
    out = res.stdout.str()
    assert "FAIL on seed 0" in out
    assert "did not hold within 3 s" in out
    assert "at 3.00 s (the deadline):" in out
    assert re.search(r"\[false\] x\(self\) > 2 m +with x\(self\) = 0\.9\d+ m", out), out
    assert "never held; closest: x(self) = " in out
    assert "skill timeline of seed 0:" in out
    assert "wander: starts in go [GoTo]" in out
    assert re.search(r"blue0 +wander: go -> rest \[Wait\] +when done", out), out
    assert "---- the expectation failed here ----" in out
    m = re.search(r"picture: (\S+\.svg)", out)
    assert m, out
    picture = Path(m.group(1))
    if not picture.is_absolute():
        picture = scenes.path / picture
    assert picture.is_file()
    assert picture.parent.name == ".tactic-test-reports"
    assert picture.read_text().startswith("<svg")
    assert "rerun: pytest 'test_bad_walk.scene::walks_too_little::line7-eventually'" in out
    assert "Traceback" not in out


def test_probabilistic_failure_gives_rate_interval_and_failing_seeds(scenes: pytest.Pytester) -> None:
    scenes.makefile(".scene", test_prob="""
scene coin {
  ball at (0 m, 0 m) moving (1 m/s, 0 m/s)
  robot 0 at (-1 m, 1 m)
  duration 1 s
  expect x(ball) > 3 m at 1 s with probability >= 0.5 over 4 seeds
}
""")
    res = scenes.runpytest("--scene-workers", "0")
    assert res.ret == 1
    out = res.stdout.str()
    assert "0/4 seeds held: observed rate 0.00 (95% Wilson interval [0.00, 0.49]); required >= 0.5 -> FAIL" in out
    assert "seeds that failed: 0 (1.00 s), 1 (1.00 s), 2 (1.00 s), 3 (1.00 s)" in out
    assert "first failing seed 0:" in out


def test_malformed_scene_file_is_reported_at_line_and_column_without_traceback(scenes: pytest.Pytester) -> None:
    scenes.makefile(".scene", test_broken="""scene broken {
  ball at (0 m, 0 m)
  robot 0 at (1 m) runs wander()
  expect eventually has_ball within 3 s
}
""")
    res = scenes.runpytest("--scene-workers", "0")
    assert res.ret == pytest.ExitCode.INTERRUPTED  # a collection error
    out = res.stdout.str()
    assert "test_broken.scene:3:15: error[E015]: a robot's position must be a point (x, y), this is a length" in out
    assert "3 |   robot 0 at (1 m) runs wander()" in out
    assert "test_broken.scene:3:25: error[E010]: unknown tactic `wander`" in out
    assert "ERROR test_broken.scene" in out
    assert "Traceback" not in out and "scenetest" not in out


def test_syntax_error_is_reported_at_its_position(scenes: pytest.Pytester) -> None:
    scenes.makefile(".scene", test_syntax="scene s {\n  ball at (0 m, 0 m\n}\n")
    res = scenes.runpytest()
    assert res.ret == pytest.ExitCode.INTERRUPTED
    assert "test_syntax.scene:3:1: error[E001]: unexpected symbol `}`" in res.stdout.str()
    assert "Traceback" not in res.stdout.str()


def test_only_test_scene_files_are_collected(scenes: pytest.Pytester) -> None:
    scenes.makefile(".scene", other=PASSING)  # not test_*.scene
    res = scenes.runpytest()
    assert res.ret == pytest.ExitCode.NO_TESTS_COLLECTED


def test_seeds_run_in_worker_processes_with_the_same_results(scenes: pytest.Pytester) -> None:
    scenes.makefile(".scene", test_ok=PASSING, test_bad_walk=FAILING)
    serial = scenes.runpytest("--scene-workers", "0", "-rA")
    pooled = scenes.runpytest("--scene-workers", "2", "-rA")
    serial.assert_outcomes(passed=5, failed=1)
    pooled.assert_outcomes(passed=5, failed=1)

    def verdicts(res: pytest.RunResult) -> list[str]:
        return sorted(line for line in res.outlines if line.startswith(("PASSED", "FAILED")))

    assert verdicts(serial) == verdicts(pooled)


def test_scene_error_fails_the_item_with_its_message(scenes: pytest.Pytester) -> None:
    scenes.makefile(".tactic", follow="""
tactic follow() {
  start go
  state go = GoTo(target = robot(5)) {}
}
""")
    scenes.makefile(".scene", test_missing="""
use "follow.tactic"
scene nobody_to_follow {
  ball at (0 m, 0 m)
  robot 0 at (1 m, 0 m) runs follow()
  expect eventually has_ball within 1 s
}
""")
    res = scenes.runpytest("--scene-workers", "0")
    assert res.ret == 2  # a check error of the file: a collection error, as for any other diagnostic
    out = res.stdout.str()
    assert "E051" in out and "does not place as robot 5" in out  # found when checked, before running (issue 12)
    assert "Traceback" not in out


def test_plan_expectation(scenes: pytest.Pytester) -> None:
    scenes.makefile(".scene", test_plan="""
scene rolls {
  ball at (0 m, 0 m) moving (1 m/s, 0 m/s)
  robot 0 at (-1 m, 1 m)
  expect plan reaches x(ball) > 0.5 m within 200 iterations
  expect plan reaches x(ball) > 2 m within 50 iterations
}
""")
    res = scenes.runpytest("--scene-workers", "0")
    res.assert_outcomes(passed=1, failed=1)
    out = res.stdout.str()
    assert "no plan reaching `x(ball) > 2 m` within 50 iterations" in out
    assert "[false] x(ball) > 2 m" in out


def test_python_api_through_the_fixture(scenes: pytest.Pytester) -> None:
    scenes.makefile(".scene", walks=PASSING)
    scenes.makepyfile(test_api="""
from runtime.scenetest import expectation

def test_walks(scene_runner):
    r = scene_runner.run("walks.scene", "walks", line=16)
    r.assert_passed()
    assert r.outcomes[0].time < 3.0

def test_custom_expectation(scene_runner):
    e = expectation("eventually", "x(self) > 0.5 m", time=3.0, probability=0.9, seeds=3)
    r = scene_runner.run("walks.scene", "walks", e)
    assert r.passed and r.reading.successes == 3

def test_failing_custom_expectation(scene_runner):
    e = expectation("always", "x(self) < 0 m")
    r = scene_runner.run("walks.scene", "walks", e)
    assert not r.passed
    assert "is first false at" in r.report()
    assert r.failure is not None and r.failure.picture is not None and r.failure.picture.is_file()

def test_whole_scene(scene_runner):
    results = scene_runner.run_scene("walks.scene")
    assert [r.passed for r in results] == [True] * 5
""")
    res = scenes.runpytest("--scene-workers", "0")
    res.assert_outcomes(passed=4)
