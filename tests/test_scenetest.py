"""Scene-test internals: the statistical reading, expectation semantics on rollouts, explanations,
executors and job pickling."""

from __future__ import annotations

import math
import pickle

import pytest

from runtime.rollout import rollout
from runtime.scene import build_scene
from runtime.scenetest import (
    ProcessExecutor,
    SceneRunner,
    SeedJob,
    SerialExecutor,
    expectation,
    jobs_for,
    run_job,
    seeds_of,
    wilson_interval,
)
from runtime.scenetest.explain import explain, pretty
from runtime.scenetest.judge import TimelineEntry, judge
from runtime.scenetest.runner import TIMELINE_LIMIT, _clip_timeline
from runtime.scenetest.stats import read
from tactic_dsl import compile_condition, compile_source

# ---- statistics -------------------------------------------------------------------------------------


def test_wilson_interval_known_values() -> None:
    lo, hi = wilson_interval(8, 10)
    assert lo == pytest.approx(0.4902, abs=1e-4) and hi == pytest.approx(0.9433, abs=1e-4)
    lo, hi = wilson_interval(45, 50)
    assert lo == pytest.approx(0.7864, abs=1e-4) and hi == pytest.approx(0.9565, abs=1e-4)
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(10, 10)[1] == 1.0
    assert wilson_interval(10, 10)[0] == pytest.approx(0.7225, abs=1e-4)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson_interval(11, 10)


@pytest.mark.parametrize("k", range(0, 21))
def test_wilson_interval_contains_the_observed_rate(k: int) -> None:
    lo, hi = wilson_interval(k, 20)
    assert 0.0 <= lo <= k / 20 <= hi <= 1.0


def test_verdict_is_on_the_observed_rate_and_the_interval_tells_how_clear() -> None:
    r = read(8, 10, ">=", 0.8)
    assert r.passed and r.confidence == "inconclusive"
    assert "8/10 seeds held: observed rate 0.80 (95% Wilson interval [0.49, 0.94])" in r.describe()
    assert not read(7, 10, ">=", 0.8).passed
    assert read(50, 50, ">=", 0.5).confidence == "clear"
    assert not read(2, 50, ">=", 0.5).passed and read(2, 50, ">=", 0.5).confidence == "clear"
    assert read(1, 20, "<=", 0.1).passed
    assert not read(3, 20, "<", 0.15).passed
    assert read(5, 10, "==", 0.5).passed and not read(4, 10, "==", 0.5).passed
    assert read(4, 10, "!=", 0.5).passed
    assert not read(0, 0).passed


# ---- expectations on rollouts ------------------------------------------------------------------------

SCENE = """
scene roll {
  ball at (0.1 m, 0 m) moving (1 m/s, 0 m/s)
  robot 0 at (-1 m, 1 m)
  duration 2 s
  expect eventually x(ball) > 0.5 m within 2 s
  expect eventually x(ball) > 3 m within 1.5 s
  expect always x(ball) < 0.4 m
  expect never ball_speed < 0.5 m/s
  expect x(ball) > 0.3 m at 0.5 s
  expect x(ball) > 0.3 m at 0.1 s
}
"""


@pytest.fixture(scope="module")
def rolled():  # type: ignore[no-untyped-def]
    lib = compile_source(SCENE, "roll.scene")
    sc = lib.scenes["roll"]
    run = build_scene(sc, lib)
    ro = rollout(run, 0, 2.0)
    return run, ro, judge(run, ro, sc.expects)


def test_eventually_reports_the_first_time(rolled) -> None:  # type: ignore[no-untyped-def]
    run, ro, out = rolled
    o = out[0]
    assert o.held
    first = next(f.t for f in ro.frames if f.ball.x > 0.5)
    assert o.time == first


def test_eventually_missed_reports_the_deadline_and_closest_approach(rolled) -> None:  # type: ignore[no-untyped-def]
    _run, _ro, out = rolled
    o = out[1]
    assert not o.held and o.time == 1.5
    assert o.values[0] == "at 1.50 s (the deadline):"
    assert any("[false] x(ball) > 3 m" in v for v in o.values)
    assert any(v.startswith("`x(ball) > 3 m` never held; closest: x(ball) = ") for v in o.values)


def test_always_and_never_report_the_first_violation(rolled) -> None:  # type: ignore[no-untyped-def]
    _run, ro, out = rolled
    always, never = out[2], out[3]
    assert not always.held and always.time == next(f.t for f in ro.frames if not f.ball.x < 0.4)
    assert "is first false at" in always.reason
    slow = next(f.t for f in ro.frames if math.hypot(f.ball.vx, f.ball.vy) < 0.5)
    assert not never.held and never.time == slow
    assert any("ball_speed = " in v for v in never.values)


def test_at_uses_the_frame_nearest_the_time(rolled) -> None:  # type: ignore[no-untyped-def]
    _run, _ro, out = rolled
    assert out[4].held and out[4].time == pytest.approx(0.5, abs=1 / 120)
    assert not out[5].held and out[5].time == pytest.approx(0.1, abs=1 / 120)


def test_explain_prints_leaves_with_values() -> None:
    lib = compile_source(SCENE, "roll.scene")
    run = build_scene(lib.scenes["roll"], lib)
    cond = compile_condition("distance(ball, own_goal) < 0.5 m or not ball_in(opponent_half)")
    lines = explain(cond, run.context(run.world.state()), run.registry)
    assert lines[0] == "[false] distance(ball, own_goal) < 0.5 m or not ball_in(opponent_half)"
    assert lines[1] == "  [false] distance(ball, own_goal) < 0.5 m    with distance(ball, own_goal) = 4.6 m"
    assert lines[2].startswith("  [true] ball_in(opponent_half)    with ball = (0.1 m, 0 m)")
    assert pretty(compile_condition("x(ball) > 2 * (1 m + 0.5 m)")) == "x(ball) > 2 * (1 m + 0.5 m)"


def test_seeds_and_jobs() -> None:
    lib = compile_source(SCENE.replace("expect x(ball) > 0.3 m at 0.1 s",
                                       "expect x(ball) > 0.3 m at 0.1 s with probability >= 0.5 over 3 seeds"),
                         "roll.scene")
    sc = lib.scenes["roll"].model_copy(update={"seed": 7})
    assert seeds_of(sc, sc.expects[0]) == [7]
    assert seeds_of(sc, sc.expects[-1]) == [7, 8, 9]
    jobs = jobs_for("roll.scene", sc, sc.expects)
    # one rollout per seed judges every expectation that uses the seed
    assert [(j.seed, len(j.expectations)) for j in jobs] == [(7, 6), (8, 1), (9, 1)]
    back = pickle.loads(pickle.dumps(jobs[0]))
    assert back.key == jobs[0].key


def test_run_job_never_raises(tmp_path) -> None:  # type: ignore[no-untyped-def]
    e = expectation("eventually", "has_ball", time=1.0)
    res = run_job(SeedJob(str(tmp_path / "missing.scene"), "s", 0, (e,)))
    assert res.error is not None and "No such file" in res.error
    f = tmp_path / "one.scene"
    f.write_text(SCENE)
    res = run_job(SeedJob(str(f), "nope", 0, (e,)))
    assert res.error is not None and "no scene `nope` (scenes: roll)" in res.error


# ---- executors ----------------------------------------------------------------------------------------


def _square(x: int) -> int:
    return x * x


def test_executors_keep_input_order() -> None:
    items = list(range(12))
    assert list(SerialExecutor().map(_square, items)) == [x * x for x in items]
    pool = ProcessExecutor(2)
    try:
        assert list(pool.map(_square, items)) == [x * x for x in items]
    finally:
        pool.close()


def test_runner_results_do_not_depend_on_the_executor(tmp_path) -> None:  # type: ignore[no-untyped-def]
    f = tmp_path / "roll.scene"
    f.write_text(SCENE)
    with SceneRunner(workers=0, report_dir=tmp_path / "r") as a, SceneRunner(workers=2, report_dir=tmp_path / "r") as b:
        ra, rb = a.run_scene(f), b.run_scene(f)
    assert [(r.passed, [o.time for o in r.outcomes]) for r in ra] == [(r.passed, [o.time for o in r.outcomes])
                                                                        for r in rb]
    failed = [r for r in ra if not r.passed]
    assert failed and all(r.failure is not None and r.failure.picture is not None for r in failed)
    assert all(r.failure.note is None for r in failed)  # type: ignore[union-attr]  # the re-run reproduced


def test_long_timelines_keep_the_start_and_the_failing_time() -> None:
    entries = [TimelineEntry(0.1 * i, "blue0", "t", "a", "b", "GoTo", "done", 1.0) for i in range(200)]
    lines = _clip_timeline(entries, 10.0)
    assert len(lines) < TIMELINE_LIMIT + 5
    assert lines[0] == entries[0].render()
    assert any("the expectation failed here" in x for x in lines)
    assert any("switches left out" in x for x in lines)
