"""``Controller.act`` (one block per agent, written out for the controller's agents) gives what the loop over the
agents (``Controller.act_loop``) gives: the same actions, states, b_AND and switches, and the same draws from the
generator, frame by frame over rollouts of scenes with tactics, mirrored opponents, scripted paths and plays."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
from test_play_states import TAKE_TURNS  # noqa: E402

from runtime.rollout import rollout
from runtime.scene import build_scene
from runtime.stp.team import Controller
from runtime.world.types import RobotId, WorldState
from tactic_dsl import compile_paths, compile_source

ROOT = Path(__file__).resolve().parent.parent
FILES = [ROOT / "benchmarks" / "scenes.tactic", ROOT / "benchmarks" / "teams.tactic",
         ROOT / "examples" / "attacker.scene", ROOT / "examples" / "pass_and_shoot.scene",
         ROOT / "tactics" / "test_passing.scene"]


def _same_as_the_loop(c: Controller, frames: list[tuple[WorldState, tuple[object, ...]]], seed: int) -> int:
    rng = np.random.default_rng(seed)
    for ws, st in frames:
        twin = copy.deepcopy(rng)
        want = c.act_loop(ws, st, twin)
        got = c.act(ws, st, rng)
        assert repr(got) == repr(want), f"t = {ws.t}"
        assert rng.bit_generator.state == twin.bit_generator.state
    return len(frames)


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_act_matches_the_loop_over_the_agents(path: Path) -> None:
    lib = compile_paths([path]).library
    for name in sorted(lib.scenes):
        run = build_scene(lib.scenes[name], lib)
        frames: list[tuple[WorldState, tuple[object, ...]]] = []
        rollout(run, 1, min(2.0, lib.scenes[name].duration), on_frame=lambda ws, st, f=frames: f.append((ws, st)))
        assert _same_as_the_loop(run.controller, frames, 3) > 10


def test_act_matches_the_loop_with_a_play_with_states() -> None:
    lib = compile_source(TAKE_TURNS)
    run = build_scene(lib.scenes["s"], lib)
    frames: list[tuple[WorldState, tuple[object, ...]]] = []
    rollout(run, 2, 6.0, on_frame=lambda ws, st: frames.append((ws, st)))
    assert _same_as_the_loop(run.controller, frames, 5) > 300


def test_a_robot_off_the_field_keeps_its_state_and_gets_no_action() -> None:
    lib = compile_paths([FILES[0]]).library
    run = build_scene(lib.scenes["full_6v6"], lib)
    frames: list[tuple[WorldState, tuple[object, ...]]] = []
    rollout(run, 0, 0.5, on_frame=lambda ws, st: frames.append((ws, st)))
    ws, st = frames[-1]
    gone = RobotId("yellow", 5)
    part = WorldState(ws.t, ws.ball, {k: v for k, v in ws.robots.items() if k != gone})
    assert _same_as_the_loop(run.controller, [(part, st)], 6) == 1
    actions, states, _, _ = run.controller.act(part, st, np.random.default_rng(0))
    k = next(i for i, a in enumerate(run.controller.agents) if a.robot == gone)
    assert gone not in actions and len(actions) == 11 and states[k] is st[k]


def test_two_controllers_over_one_team_compile_each_tactic_once(monkeypatch: pytest.MonkeyPatch) -> None:
    """The live loop's planner and its reactive fallback are two controllers, each over its own agents (the search
    thread and the loop's share no tactic objects) with its own, equal, regions. Ticking them in turn must not
    recompile the tactics: it did, every frame, and a full team's loop ran at 5-9 Hz instead of 60 while a compile
    took ~85 ms."""
    from runtime.planner.closed_loop import scene_problem_factory
    from runtime.stp import codegen
    from tactic_dsl import compile_condition

    monkeypatch.setenv("TACTIC_CORE", "python")  # the Python core's compiled code (the native one compiles none)

    lib = compile_paths([FILES[0]]).library
    scene = lib.scenes["full_6v6"]
    run = build_scene(scene, lib)
    frames: list[tuple[WorldState, tuple[object, ...]]] = []
    rollout(run, 1, 0.5, on_frame=lambda ws, st: frames.append((ws, st)))
    make = scene_problem_factory(scene, lib, compile_condition("ball_in(opponent_goal)"), "ball_in(opponent_goal)")
    live = make(run.world.field, frames[0][0], ())
    assert live is not None
    planner_side, reactive = live.problem.controller, live.reactive
    assert planner_side is not reactive and planner_side.regions is not reactive.regions
    calls: list[str] = []
    compile_tactic = codegen.compile_tactic
    monkeypatch.setattr(codegen, "compile_tactic", lambda bt, ctx: calls.append(bt.tactic.name)
                        or compile_tactic(bt, ctx))
    alone = Controller(run.world.field, copy.deepcopy(list(live.reactive.agents)), specs=dict(reactive.specs))
    for k, (ws, st) in enumerate(frames):
        got = (planner_side if k % 2 else reactive).act(ws, st, np.random.default_rng(k))
        assert repr(got) == repr(alone.act(ws, st, np.random.default_rng(k))), f"t = {ws.t}"
    assert len(frames) > 20
    # one compile per bound tactic (12 robots) for each controller's own agents, and 12 for the deep copy's
    assert not {id(a) for a in planner_side.agents} & {id(a) for a in reactive.agents}
    assert len(calls) == 3 * 12, sorted(calls)
