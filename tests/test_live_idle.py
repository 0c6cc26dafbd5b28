"""The live planner's search waits for the next frame when nothing below the robots can be extended (issue 25):
it spun instead, tens of thousands of empty cycles in a 25 s `tactic run --sim` of full_11v11 (53,482 of 53,709
on the native core, whose faster search exhausts a branch sooner), each holding the interpreter and a core."""

from __future__ import annotations

import time
from pathlib import Path

from runtime.planner import Budget
from runtime.planner.cli import load_scene
from runtime.planner.closed_loop import LivePlanner, scene_problem_factory
from runtime.planner.live import _Obs
from runtime.planner.planners import BGTPlanner
from runtime.scene import build_scene
from runtime.world.field import Field

# one robot driving to a fixed point: no random choice, so the tree is a single chain, 1 s (the horizon) long
STILL = """
tactic still() {
  start go
  state go = GoTo(target = (1 m, 0 m), speed = 1 m/s)
}

scene still {
  division B
  ball at (0 m, 2 m)
  robot 0 at (-1 m, 0 m) facing 0 deg runs still()
  goal ball_in(opponent_goal)
  duration 1 s
}
"""


def _planner(tmp_path: Path, threaded: bool, scene_path: str | None = None, continuous: bool = True
             ) -> tuple[LivePlanner, object, list[_Obs]]:
    """The still scene's (or ``scene_path``'s) live planner (20 expansions a cycle), its start, and the
    observations it was handed."""
    path = tmp_path / "still.tactic"
    path.write_text(STILL)
    scene, lib = load_scene(scene_path or str(path), None)
    start = build_scene(scene, lib)
    planner = LivePlanner(scene_problem_factory(scene, lib, scene.goal, "goal"), BGTPlanner(), Budget(iterations=20),
                          seed=7, field=Field.division("B"), threaded=threaded, scene_ids=start.world.robot_ids,
                          continuous=continuous)
    seen: list[_Obs] = []
    post = planner._post

    def keep(obs: _Obs) -> None:
        seen.append(obs)
        post(obs)

    planner._post = keep  # type: ignore[method-assign]
    return planner, start, seen


def test_a_cycle_that_finds_nothing_to_extend_says_so(tmp_path):
    """More search on the same observation goes on while the chain has frames left, then reports that there is
    nothing to search (the worker then waits for a frame) and keeps reporting it without expanding."""
    planner, start, seen = _planner(tmp_path, threaded=False)
    planner(start.world.state())
    planner.commit(True)  # the first inline cycle: 20 expansions of the 60-frame chain
    assert planner._plan is not None and not planner._plan.solved
    results = [planner._cycle(seen[-1]) for _ in range(6)]
    assert results[0] is True  # frames were left to extend
    first_idle = results.index(False)
    assert all(r is False for r in results[first_idle:])
    n, expansions = len(planner._tree), planner.expansions
    assert planner._cycle(seen[-1]) is False
    assert (len(planner._tree), planner.expansions) == (n, expansions)  # nothing more was expanded
    assert planner.idle_cycles == len(results) - first_idle + 1
    assert planner._tree.ws[n - 1].t >= start.world.state().t + 1.0 - 1e-9  # the chain reached the horizon


def test_the_search_thread_waits_for_a_frame_when_nothing_is_left(tmp_path):
    """Threaded: once the chain is explored the search thread runs no cycle until the loop hands it a frame."""
    planner, start, _ = _planner(tmp_path, threaded=True)
    ws = start.world.state()
    try:
        for _ in range(2000):  # the search thread builds the planner's world; the loop idles meanwhile
            if planner(ws):
                break
            planner.commit(True)
            time.sleep(0.005)
        planner.commit(True)  # a frame the loop drove
        for _ in range(2000):
            if planner.idle_cycles:
                break
            time.sleep(0.005)
        assert planner.idle_cycles >= 1
        cycles = planner.cycles
        time.sleep(0.2)  # spinning, the thread ran hundreds of cycles in this time
        assert planner.cycles == cycles
        planner(ws)
        planner.commit(True)  # a new frame: the search runs again
        for _ in range(2000):
            if planner.cycles > cycles:
                break
            time.sleep(0.005)
        assert planner.cycles > cycles
    finally:
        planner.close()


def test_per_frame_search_runs_one_cycle_per_frame(tmp_path):
    """`tactic run --search per-frame`: the attacker scene has plenty left to search, yet after a frame's cycle the
    search thread waits for the next frame (continuous, it runs on cycle after cycle)."""
    attacker = str(Path(__file__).resolve().parent.parent / "examples" / "attacker.scene")
    planner, start, _ = _planner(tmp_path, threaded=True, scene_path=attacker, continuous=False)
    ws = start.world.state()
    try:
        for _ in range(2000):  # the search thread builds the planner's world; the loop idles meanwhile
            if planner(ws):
                break
            planner.commit(True)
            time.sleep(0.005)
        planner.commit(True)  # a frame the loop drove
        for _ in range(2000):
            if planner._plan is not None:
                break
            time.sleep(0.005)
        assert planner._plan is not None and not planner._plan.solved
        cycles = planner.cycles
        time.sleep(0.2)
        assert planner.cycles == cycles and planner.idle_cycles == 0
        planner(ws)
        planner.commit(True)
        for _ in range(2000):
            if planner.cycles > cycles:
                break
            time.sleep(0.005)
        time.sleep(0.2)
        assert planner.cycles == cycles + 1
    finally:
        planner.close()
