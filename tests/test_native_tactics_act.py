"""``Controller.act`` on the native core (native/src/controller.rs, runtime/native/controller.py) against the
Python ``act``: every scene of examples/ and tactics/ run frame by frame on one world, both controllers from the
same start and seed - the same actions (values, types, robots in order), next states, b_AND, switches and
generator state every frame, with the referee's scripted restarts (rules, mirrored opponents, directors); and the
generator is touched in the same frames only (the planner's DrawWatch)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from runtime import core
from runtime.game.state import RUNNING
from runtime.planner.tree import DrawWatch
from runtime.scene import build_scene
from runtime.stp.closures import EvaluationError
from tactic_dsl import compile_paths

native: Any = core.native_module()
pytestmark = pytest.mark.skipif(native is None, reason="the native core is not built (pip install -e .)")

ROOT = Path(__file__).resolve().parent.parent
LIB = compile_paths([ROOT / "examples", ROOT / "tactics"]).library
SCENES = sorted(LIB.scenes)


def _act(c: Any, ws: Any, states: Any, rng: Any) -> Any:
    try:
        return c.act(ws, states, rng)
    except (EvaluationError, ZeroDivisionError, KeyError) as e:
        return e


def run_both(name: str, seed: int, frames: int, callbacks: bool) -> tuple[int, int, list[str | None]]:
    """Run the scene under its Python controller, the native one beside it on the same pictures; -> (frames
    compared, switches seen, the native controller's reasons for the Python path)."""
    from runtime.native.controller import native_controller

    run_p = build_scene(LIB.scenes[name], LIB)
    run_n = build_scene(LIB.scenes[name], LIB)
    nat = native_controller(run_n.controller, callbacks=callbacks)
    world = run_p.world
    script = run_p.referee
    if script is not None:
        script.reset()
        world.set_game(script.of(world.state()))
    else:
        world.set_game(RUNNING)
    ws = world.state()
    g_p, g_n = np.random.default_rng(seed), np.random.default_rng(seed)
    s_p = run_p.controller.initial(ws, g_p)
    s_n = run_n.controller.initial(ws, g_n)
    assert repr(s_n) == repr(s_p)
    switches = 0
    for i in range(frames):
        # the planner's watch: any use of the generator counts as a draw (a frame that drew nothing is replayed
        # with a generator that refuses every use), so the native core may touch it only to draw
        w_p, w_n = DrawWatch(g_p), DrawWatch(g_n)
        out_p = _act(run_p.controller, ws, s_p, w_p)
        out_n = _act(nat, ws, s_p, w_n)
        assert w_n.used == w_p.used, (name, i, w_p.used)
        if isinstance(out_p, Exception):
            assert type(out_n) is type(out_p) and str(out_n) == str(out_p), (name, i, out_p, out_n)
            return i, switches, nat.python_reasons()
        assert not isinstance(out_n, Exception), (name, i, out_n)
        a_p, n_p, b_p, sw_p = out_p
        a_n, n_n, b_n, sw_n = out_n
        assert list(a_n) == list(a_p), (name, i)
        for rid in a_p:
            assert tuple(a_n[rid]) == tuple(a_p[rid]), (name, i, rid, a_p[rid], a_n[rid])
            assert [type(x) for x in a_n[rid]] == [type(x) for x in a_p[rid]], (name, i, rid)
        assert repr(n_n) == repr(n_p), (name, i)
        assert b_n == b_p and sw_n == sw_p, (name, i)
        assert g_n.bit_generator.state == g_p.bit_generator.state, (name, i)
        switches += len(sw_p)
        s_p = n_p
        world.step(a_p, 1 / 60)
        ws = world.state()
        if script is not None:
            game = script.of(ws)
            if game != ws.game:
                world.set_game(game)
                ws = world.state()
    return frames, switches, nat.python_reasons()


@pytest.mark.parametrize("name", SCENES)
def test_scenes_act_natively_as_in_python(name: str) -> None:
    frames, _, reasons = run_both(name, 3, 240, callbacks=True)
    assert frames > 30, name
    assert any(r is None for r in reasons), reasons  # the native automaton ran some of the robots


@pytest.mark.parametrize("name", SCENES[:6])
def test_agents_not_native_take_the_python_path_and_say_why(name: str) -> None:
    frames, _, reasons = run_both(name, 5, 60, callbacks=False)
    assert frames > 30
    assert all(r is None or "Python" in r or "not a" in r for r in reasons), reasons


EXPAND_SCENES = ["full_6v6", "full_11v11", "score_vs_keeper", "pass_vs_defenders", "navigate"]
BENCH = compile_paths([ROOT / "benchmarks" / "scenes.tactic"]).library


@pytest.mark.parametrize("name", EXPAND_SCENES)
def test_one_native_expansion_is_restore_act_step_as_in_python(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """``NativeController.expand``: restore a snapshot, act over the world's picture, step - in one call, the
    tactic states native between calls; against Python's restore, state, act and step on the same snapshots."""
    from runtime.native.controller import native_controller

    monkeypatch.setenv(core.ENV, "native")  # the scenes' worlds on the native core also in the suite's python run

    run_p = build_scene(BENCH.scenes[name], BENCH)
    run_n = build_scene(BENCH.scenes[name], BENCH)
    run_p.controller.core = "python"
    assert run_n.world.core == "native"
    nat = native_controller(run_n.controller)
    assert nat.expand_refusal() is None, nat.expand_refusal()
    wp, wn = run_p.world, run_n.world
    nw: Any = wn
    rng = np.random.default_rng(7)
    states = run_p.controller.initial(wp.state(), rng)
    frames = []
    for _ in range(90):  # the scene's own play: snapshots and tactic states to expand from
        frames.append((wp.snapshot(), states, rng.bit_generator.state))
        a, states = run_p.controller.act(wp.state(), states, rng)[:2]
        wp.step(a, 1 / 60)
    draws = 0
    for snap, st, gs in frames[::3]:
        g_p, g_n = np.random.default_rng(), np.random.default_rng()
        g_p.bit_generator.state = g_n.bit_generator.state = gs
        wp.restore(snap)
        w_p, w_n = DrawWatch(g_p), DrawWatch(g_n)
        a, s_p, b_p, sw_p = run_p.controller.act(wp.state(), st, w_p)  # type: ignore[arg-type]
        wp.step(a, 1 / 60)
        s_n, b_n, sw_n, _ = nat.expand(nw._nw, snap, nat.states_in(st), wn.game, 1 / 60, w_n)
        nw._ws = None  # (the native world moved under the SimWorld)
        assert wn.snapshot() == wp.snapshot(), name
        assert repr(nat.states_out(s_n)) == repr(s_p) and b_n == b_p and sw_n == sw_p, name
        assert g_n.bit_generator.state == g_p.bit_generator.state and w_n.used == w_p.used, name
        draws += w_p.used
    assert len(frames[::3]) == 30


def test_an_expansion_with_a_director_is_refused_and_says_why() -> None:
    from runtime.native.controller import native_controller

    run = build_scene(LIB.scenes["referee_walks_the_team_through_a_game"], LIB)  # a playbook chooses the plays
    nat = native_controller(run.controller)
    assert nat.expand_refusal() == "a director (play or playbook) chooses the tactics in Python"
    st = run.controller.initial(run.world.state(), np.random.default_rng(0))
    with pytest.raises(ValueError, match="an agent is not native"):
        nat.states_in(st)
