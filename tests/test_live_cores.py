"""`tactic run`'s live loop on both cores (issue 25): on the native core the live planner really runs natively end
to end (its world, its controller's act, its tree and search loop), and in lockstep it sends the same commands as
the Python core, frame for frame, bit for bit."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest

from runtime import core
from runtime.planner import Budget, Problem
from runtime.planner.cli import load_scene
from runtime.planner.closed_loop import LivePlanner, scene_problem_factory
from runtime.planner.planners import BGTPlanner
from runtime.radio import MockTransport, run_loop
from runtime.radio.cli import _SceneSimSource
from runtime.scene import build_scene
from runtime.world.field import Field

ROOT = Path(__file__).resolve().parent.parent
ATTACKER = str(ROOT / "examples" / "attacker.scene")
SCENES = str(ROOT / "benchmarks" / "scenes.tactic")

native = pytest.mark.skipif(core.resolve("auto") != "native", reason="native extension not built or stale")


def _run(monkeypatch: pytest.MonkeyPatch, which: str, path: str, name: str | None, seed: int, iterations: int,
         frames: int) -> tuple[list[Any], LivePlanner]:
    """``tactic run --sim``'s loop in lockstep (virtual clock, ``iterations`` expansions per cycle) on ``which``
    core for ``frames`` frames; -> the frames the radio sent and the (closed) live planner."""
    monkeypatch.setenv("TACTIC_CORE", which)
    scene, lib = load_scene(path, name)
    start = build_scene(scene, lib)
    planner = LivePlanner(scene_problem_factory(scene, lib, scene.goal, "goal"), BGTPlanner(),
                          Budget(iterations=iterations), seed=seed, field=Field.division(scene.division),
                          threaded=False, scene_ids=start.world.robot_ids)
    problem = Problem.from_scene(build_scene(scene, lib), scene.goal, "goal")
    src = _SceneSimSource(problem, "blue", "blue", seed)
    ours = [r.id for r in problem.ours]
    radio = MockTransport()
    virtual = [0.0]
    try:
        run_loop(src, planner, radio, max_frames=frames, robot_ids=ours, budget=math.inf,
                 clock=lambda: virtual[0], sleep=lambda d: virtual.__setitem__(0, virtual[0] + max(d, 0.0)),
                 timer=lambda: 0.0)
        # what ran natively, checked while the planner's last tree and problem are alive
        if which == "native":
            tree = planner._tree
            assert tree is not None and type(tree).__name__ == "NativeTree", "the live planner's tree is not native"
            p = tree.problem
            assert getattr(p.world, "_nw", None) is not None, "the planner's world is not the native world"
            reasons = getattr(p.controller, "native_reasons", None)
            # every robot running a tactic acts natively (a scene's scripted path agents stay Python)
            assert reasons and all(r is None or "not a tactic" in r for r in reasons), f"not native: {reasons}"
            assert any(r is None for r in reasons)
    finally:
        planner.close()
    return radio.frames, planner


@native
@pytest.mark.parametrize(("path", "name", "seed", "iterations", "frames"), [
    (ATTACKER, None, 12, 20, 240),          # 1 v 1 and a keeper: a kick and a goal on the way
    (SCENES, "full_6v6", 3, 30, 90),        # every robot running a tactic
])
def test_lockstep_sends_the_same_commands_on_both_cores(monkeypatch, path, name, seed, iterations, frames):
    sent_py, pl_py = _run(monkeypatch, "python", path, name, seed, iterations, frames)
    sent_nat, pl_nat = _run(monkeypatch, "native", path, name, seed, iterations, frames)
    assert len(sent_py) >= frames  # and the stop frames at the end
    for k, (a, b) in enumerate(zip(sent_py, sent_nat, strict=True)):
        assert a == b, f"frame {k}: the cores sent different commands"
    assert (pl_nat.cycles, pl_nat.replans, pl_nat.solved_replans) == (pl_py.cycles, pl_py.replans,
                                                                      pl_py.solved_replans)
    assert list(pl_nat.prediction_error) == list(pl_py.prediction_error)
    assert pl_nat.idle_cycles == pl_py.idle_cycles
    # every live search expanded natively (the native propagator), not through the tree's Python expand
    searches = sum(pl_py.propagators.values())
    assert searches > 0 and pl_py.propagators == {"python": searches} and pl_nat.propagators == {"native": searches}


def test_run_on_an_unusable_core_is_a_usage_error(monkeypatch, capsys):
    """$TACTIC_CORE naming a core this install cannot run (an unknown name; the same path as a missing or stale
    extension) ends `tactic run` with the reason and the fix, exit 2 - it was a traceback from deep in the world."""
    from tactic_dsl.cli import main

    monkeypatch.setenv("TACTIC_CORE", "rust")
    assert main(["run", ATTACKER, "--sim", "--lockstep", "--seconds", "1"]) == 2
    err = capsys.readouterr().err
    assert "tactic: error: unknown core 'rust'" in err and "Traceback" not in err
