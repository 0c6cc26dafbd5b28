"""Tactics in motion: the transition function g, probabilities over seeds, samples, plays, opponents and
reproducibility (runtime/stp/tactics.py, runtime/stp/team.py, runtime/rollout.py)."""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from runtime.rollout import rollout
from runtime.scene import SceneRun, build_scene
from runtime.simulate import same_run
from runtime.stp.tactics import TacticState
from runtime.world.types import RobotId, WorldState
from tactic_dsl import compile_file, compile_source

ROOT = Path(__file__).resolve().parent.parent
ME = RobotId("blue", 0)


def scene_run(src: str, name: str | None = None) -> SceneRun:
    lib = compile_source(src)
    sc = lib.scenes[name] if name else next(iter(lib.scenes.values()))
    return build_scene(sc, lib)


def first_targets(run: SceneRun, source: str, seeds: range, seconds: float) -> Counter[str]:
    counts: Counter[str] = Counter()
    for seed in seeds:
        ro = rollout(run, seed, seconds)
        sw = next(s for s in ro.switches if s.source == source)
        counts[sw.target] += 1
    return counts


def binomial_ok(k: int, n: int, p: float, z: float = 4.0) -> bool:
    """k successes of n within z standard deviations of n p (a 4-sigma bound: fails by chance ~6e-5)."""
    return abs(k - n * p) <= z * math.sqrt(n * p * (1 - p))


def test_branch_frequencies_match_probabilities() -> None:
    run = scene_run("""tactic t() { start a
      state a = Wait(duration = 0.05 s) { when done: 0.8 -> b, 0.2 -> c }
      state b = Wait(duration = 1 s)
      state c = Wait(duration = 1 s) }
    scene s { ball at (-3 m, 2.5 m) robot 0 at (0 m, 0 m) runs t() }""")
    n = 600
    counts = first_targets(run, "a", range(n), 0.2)
    assert counts["b"] + counts["c"] == n
    assert binomial_ok(counts["b"], n, 0.8), counts


def test_three_way_branch_chi_square() -> None:
    run = scene_run("""tactic t() { start a
      state a = Wait(duration = 0.02 s) { when done: 0.5 -> b, 0.3 -> c, 0.2 -> d }
      state b = Stop()
      state c = Stop()
      state d = Stop() }
    scene s { ball at (-3 m, 2.5 m) robot 0 at (0 m, 0 m) runs t() }""")
    n = 600
    counts = first_targets(run, "a", range(1000, 1000 + n), 0.1)
    expected = {"b": 0.5 * n, "c": 0.3 * n, "d": 0.2 * n}
    chi2 = sum((counts[k] - e) ** 2 / e for k, e in expected.items())
    assert chi2 < 18.4, (counts, chi2)  # chi-square, 2 degrees of freedom, p = 1e-4


def test_attacker_chooses_goal_or_teammate_by_p_goal() -> None:
    """The library attacker: with the ball, 0.8 toward the goal and 0.2 toward a teammate (first transition)."""
    lib = compile_file(ROOT / "tactics" / "attacker.tactic")
    src = """scene s { ball at (0.3 m, 0 m)
      robot 0 at (0 m, 0 m) runs attacker()
      robot 1 at (1 m, 1.5 m) }"""
    lib2 = compile_source(src.replace("runs attacker()", ""))
    sc = lib2.scenes["s"]
    robots = [p.model_copy(update={"behaviour": _runs("attacker")}) if p.id == 0 else p for p in sc.robots]
    run = build_scene(sc.model_copy(update={"robots": robots}), lib)
    n = 300
    counts = first_targets(run, "get_ball", range(n), 1.5)
    assert counts["aim_goal"] + counts["aim_teammate"] == n
    assert binomial_ok(counts["aim_goal"], n, 0.8), counts


def _runs(name: str) -> object:
    from tactic_dsl import model as m

    return m.Runs(tactic=name)


def test_probabilities_given_as_tactic_parameters() -> None:
    run = scene_run("""tactic t(p: number = 0.5) { start a
      state a = Wait(duration = 0.02 s) { when done: p -> b, 1 - p -> c }
      state b = Stop()
      state c = Stop() }
    scene s { ball at (-3 m, 2.5 m) robot 0 at (0 m, 0 m) runs t(p = 0.1) }""")
    n = 400
    counts = first_targets(run, "a", range(n), 0.1)
    assert binomial_ok(counts["b"], n, 0.1), counts


def test_first_clause_that_holds_fires_and_after_clauses_time_the_state() -> None:
    run = scene_run("""tactic t() { start a
      state a = Wait(duration = 5 s) {
        after 0.5 s -> b
        after 0.2 s -> c
      }
      state b = Wait(duration = 5 s) { when elapsed > 0.3 s -> d }
      state c = Stop()
      state d = Stop() }
    scene s { ball at (-3 m, 2.5 m) robot 0 at (0 m, 0 m) runs t() }""")
    ro = rollout(run, 0, 1.5)
    sw = [(s.source, s.target, round(s.t, 3)) for s in ro.switches]
    assert sw[0][:2] == ("a", "c") and 0.2 <= sw[0][2] <= 0.2 + 1.5 / 60
    assert len(sw) == 1
    assert ro.switches[0].why == "after 0.2 s"


def test_elapsed_restarts_on_entering_a_state() -> None:
    run = scene_run("""tactic t() { start a
      state a = Wait(duration = 0.3 s) { when done -> b }
      state b = Wait(duration = 0.3 s) { when done -> a } }
    scene s { ball at (-3 m, 2.5 m) robot 0 at (0 m, 0 m) runs t() }""")
    ro = rollout(run, 0, 2.0)
    times = [s.t for s in ro.switches]
    assert len(times) >= 5
    gaps = np.diff(times)
    # `done` is the busy flag of the previous tick: the clause fires one frame after the skill finished
    assert np.all((gaps >= 0.3) & (gaps <= 0.3 + 1 / 60 + 1e-9)), gaps


def test_samples_are_drawn_on_entry_and_kept() -> None:
    run = scene_run("""tactic t() { start go
      state go = GoTo(target ~ uniform(opponent_half), speed ~ uniform(0.5 m/s, 1 m/s)) {
        after 0.4 s -> go
      } }
    scene s { ball at (-3 m, 2.5 m) robot 0 at (0 m, 0 m) runs t() }""")
    rng = np.random.default_rng(3)
    world = run.world
    ws = world.state()
    states = run.controller.initial(ws, rng)
    seen: list[tuple[Any, ...]] = []
    for _ in range(int(2.0 * 60)):
        actions, states, _, _ = run.controller.act(ws, states, rng)
        ts = states[0]
        assert isinstance(ts, TacticState)
        if not seen or seen[-1] != ts.samples:
            seen.append(ts.samples)
        world.step(actions, 1 / 60)
        ws = world.state()
    # re-entered every 0.4 s: a new draw each time, constant in between
    assert 4 <= len(seen) <= 6
    for target, speed in seen:
        assert 0.0 <= target[0] <= 4.5 and -3.0 <= target[1] <= 3.0
        assert 0.5 <= speed <= 1.0
    assert len(set(seen)) == len(seen)


def test_tactic_state_is_an_immutable_value() -> None:
    """Every skill's variables are immutable (tuples), so planner nodes keep tactic states by reference."""
    names = ["GoTo(target = (1 m, 0 m))", "GetBall()", "Dribble(target = (1 m, 1 m))", "TurnWithBall(target = ball)",
             "Kick()", "Chip(target = (1 m, 1 m))", "Pass()", "Receive()", "Wait()", "Block()", "Stop()"]
    states = "\n".join(f"state s{i} = {call} {{ after 0.1 s -> s{(i + 1) % len(names)} }}"
                       for i, call in enumerate(names))
    run = scene_run(f"""tactic t() {{ start s0
      {states} }}
    scene s {{ ball at (0.5 m, 0 m) robot 0 at (0 m, 0 m) runs t() robot 1 at (1 m, 1 m) }}""")
    rng = np.random.default_rng(0)
    ws = run.world.state()
    st = run.controller.initial(ws, rng)
    kinds = set()
    for _ in range(int(len(names) * 0.1 * 60) + 10):
        actions, st, _, _ = run.controller.act(ws, st, rng)
        ts = st[0]
        hash(ts)  # hashable all the way down: tuples of numbers
        assert isinstance(ts.vars, tuple)
        kinds.add(type(ts.vars).__name__)
        run.world.step(actions, 1 / 60)
        ws = run.world.state()
    assert len(kinds) >= 6


def test_same_seed_same_run_bit_for_bit() -> None:
    path = ROOT / "examples" / "sampled_attacker.scene"
    lib = compile_file(path)
    sc = lib.scenes["sampled_attack"]
    a = rollout(build_scene(sc, lib), 7, 4.0)
    b = rollout(build_scene(sc, lib), 7, 4.0)  # a fresh world
    run = build_scene(sc, lib)
    rollout(run, 8, 2.0)
    c = rollout(run, 7, 4.0)  # the same world, rolled out again after another run
    assert same_run(a, b)
    assert same_run(a, c)
    assert [f.ball.x for f in a.frames] == [f.ball.x for f in c.frames]
    d = rollout(build_scene(sc, lib), 9, 4.0)
    assert not same_run(a, d)


def test_restoring_world_controller_and_generator_reproduces_the_future() -> None:
    """What a planner does: keep (world snapshot, tactic states, generator state), come back, go on."""
    lib = compile_file(ROOT / "examples" / "pass_and_shoot.scene")
    run = build_scene(lib.scenes["pass_and_shoot_play"], lib)
    world = run.world
    rng = np.random.default_rng(11)
    ws = world.state()
    states = run.controller.initial(ws, rng)

    def go(n: int) -> list[WorldState]:
        nonlocal ws, states
        out = []
        for _ in range(n):
            actions, states, _, _ = run.controller.act(ws, states, rng)
            world.step(actions, 1 / 60)
            ws = world.state()
            out.append(ws)
        return out

    go(90)
    saved = (world.snapshot(), states, rng.bit_generator.state, ws)
    first = go(120)
    go(45)  # wander off
    snap, states, rng.bit_generator.state, ws = saved
    world.restore(snap)
    again = go(120)
    assert first == again


def test_play_assigns_pinned_roles_then_nearest_to_the_ball() -> None:
    run = scene_run("""tactic idle() { start w  state w = Wait(duration = 1 s) }
    tactic chaser() { start g  state g = GetBall() }
    play p() {
      role keeper = idle() on robot 3
      role first = chaser()
      role second = idle()
    }
    scene s { ball at (1 m, 0 m)
      robot 1 at (-2 m, 0 m)
      robot 2 at (0.5 m, 0 m)
      robot 3 at (-4 m, 0 m)
      play p() }""")
    who = {a.tactic.tactic.name + ":" + str(a.robot.id) for a in run.controller.tactic_agents()}
    assert who == {"idle:3", "chaser:2", "idle:1"}


def test_opponent_tactic_sees_the_field_from_its_side() -> None:
    run = scene_run("""tactic t() { start go
      state go = GoTo(target = (1 m, 0.5 m), orientation = 0 deg) }
    scene s { ball at (2 m, 2 m) robot 0 at (-3 m, 0 m)
      opponent 0 at (0 m, 0 m) runs t() }""")
    ro = rollout(run, 0, 3.0)
    r = ro.frames[-1].robots[RobotId("yellow", 0)]
    # mirrored: its (1, 0.5) is our (-1, -0.5), its heading 0 is our 180 degrees
    assert math.hypot(r.x + 1, r.y + 0.5) < 0.02
    assert abs(abs(r.theta) - math.pi) < math.radians(2)


def test_scripted_opponents_follow_paths_and_velocity_profiles() -> None:
    run = scene_run("""scene s { ball at (-2 m, 2 m) robot 0 at (-3 m, 0 m)
      opponent 0 at (0 m, 0 m) path (0 m, 0 m) -> (1 m, 0 m) -> (1 m, 1 m) speed 1 m/s
      opponent 1 at (0 m, -2 m) drives (0.5 m/s, 0 m/s)
      opponent 2 at (2 m, 2 m) }""")
    ro = rollout(run, 0, 4.0)
    last = ro.frames[-1].robots
    p0 = last[RobotId("yellow", 0)]
    assert math.hypot(p0.x - 1, p0.y - 1) < 0.06
    p1 = last[RobotId("yellow", 1)]
    assert abs(p1.vx - 0.5) < 0.01 and p1.x > 1.5
    p2 = last[RobotId("yellow", 2)]
    assert (p2.x, p2.y) == pytest.approx((2.0, 2.0), abs=1e-6)


def test_terminal_states_stop_the_robot() -> None:
    run = scene_run("""tactic t() { start go
      state go = GoTo(target = (1 m, 0 m)) { after 0.5 s -> out }
      failure state out }
    scene s { ball at (-3 m, 2.5 m) robot 0 at (0 m, 0 m) runs t() }""")
    ro = rollout(run, 0, 2.0)
    assert [s.target for s in ro.switches] == ["out"]
    r = ro.frames[-1].robots[ME]
    assert math.hypot(r.vx, r.vy) < 1e-6
    agent = run.controller.tactic_agents()[0]
    assert agent.tactic.finished(TacticState(agent.tactic.states.index(agent.tactic.states[-1]), 0, (), None,
                                             False)) == "failure"
