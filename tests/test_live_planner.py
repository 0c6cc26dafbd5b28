"""The closed loop's search beside the 60 Hz sender (issue 10): plans start where the robots will be, and a
plan's end stays searchable instead of ending the branch."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from runtime.planner import Budget, Problem
from runtime.planner.cli import load_scene
from runtime.planner.closed_loop import LivePlanner, scene_problem_factory
from runtime.planner.planners import BGTPlanner
from runtime.planner.tree import Tree
from runtime.radio import MockTransport, run_loop
from runtime.radio.cli import _SceneSimSource
from runtime.scene import build_scene
from runtime.world.field import Field

ATTACKER = str(Path(__file__).resolve().parent.parent / "examples" / "attacker.scene")


def _attacker() -> tuple[object, object, object]:
    scene, lib = load_scene(ATTACKER, None)
    return scene, lib, build_scene(scene, lib)


def test_the_end_of_a_plan_stays_searchable():
    """A plan continued along busy tactics (the attacker's GetBall is busy for ~2 s) ended in a busy leaf that
    was never selectable: every later search below the executed node found nothing to extend (0 expansions
    per frame in `tactic run --sim` after the first). The plan's end is a selectable leaf, and a search from
    the plan's first node extends the tree."""
    scene, lib, start = _attacker()
    planner = LivePlanner(scene_problem_factory(scene, lib, scene.goal, "goal"), BGTPlanner(),
                          Budget(iterations=10), seed=7, field=Field.division("B"), threaded=False,
                          scene_ids=start.world.robot_ids)
    ws = start.world.state()
    planner(ws)
    planner.commit(True)  # one inline search cycle on this frame
    plan, tree = planner._plan, planner._tree
    assert plan is not None and tree is not None and not plan.solved and len(plan.steps) >= 30
    end = plan.steps[-1].node
    assert tree.busy[end] and tree.selectable(end)
    live = planner._live
    assert live is not None
    again = BGTPlanner().solve(live.problem, Budget(iterations=10), 2, tree=tree, root=plan.steps[0].node)
    assert again.stats.iterations == 10 and "no node can be extended" not in again.stop


def test_a_sent_step_is_grafted_with_the_others_moving_on():
    """A new tree starts from the observed frame plus the step that already went out, so its plan begins
    where the robots will be next frame (the old plans assumed one more frame of their own action)."""
    scene, lib, start = _attacker()
    problem = Problem.from_scene(start, scene.goal, "goal")
    tree = Tree(problem, np.random.default_rng(1))
    ctrl = tree.tactic_states(0)
    ours = {rid: a for rid, a in problem.controller.act(tree.ws[0], ctrl, np.random.default_rng(2))[0].items()
            if rid in problem.ours}
    g = tree.graft_sent(0, ours, ctrl)
    assert g is not None and tree.parent[g] == 0 and tree.selectable(g)
    expanded = tree.expand(0).node
    assert expanded is not None
    # same actions from the same state: the grafted child is the tactics' own child, opponents included
    assert tree.ws[g].robots == tree.ws[expanded].robots and tree.ws[g].ball == tree.ws[expanded].ball


@pytest.mark.parametrize("threaded", [False, True])
def test_followed_steps_start_where_their_plan_predicted(threaded):
    """In the built-in world (no noise, no delay) each followed plan step starts from exactly the state its
    plan predicted - position, velocity and heading - until the first contact with the ball (Chipmunk's
    contact cache is not part of a snapshot). The old loop drifted to 2.5 cm off in the first second (one
    frame of acceleration too many), and missed the ball by it at the kick."""
    scene, lib, start = _attacker()
    planner = LivePlanner(scene_problem_factory(scene, lib, scene.goal, "goal"), BGTPlanner(),
                          Budget(iterations=40, seconds=None if not threaded else 1 / 60), seed=7,
                          field=Field.division("B"), threaded=threaded, scene_ids=start.world.robot_ids)
    exec_problem = Problem.from_scene(build_scene(scene, lib), scene.goal, "goal")
    src = _SceneSimSource(exec_problem, "blue", "blue", 7)
    timing = {}
    if not threaded:
        virtual = [0.0]
        timing = {"clock": lambda: virtual[0], "sleep": lambda d: virtual.__setitem__(0, virtual[0] + max(d, 0.0)),
                  "timer": lambda: 0.0}
    try:
        rep = run_loop(src, planner, MockTransport(), max_frames=100, robot_ids=[0], budget=math.inf, **timing)
    finally:
        planner.close()
    assert rep.stop_frames == 0 and rep.controller_errors == 0
    assert planner.followed >= (50 if not threaded else 20)
    dp, dv, dh = planner.prediction_error
    # lockstep: exact. Threaded on a loaded machine, a plan may reach the loop after the robots went on along
    # an older one; the new tree carries the steps of that one it expects, but other late joins are within the
    # follow tolerance (0.1 m). Still far below the old systematic 2.5 cm drift.
    tol = 1e-6 if not threaded else 5e-3
    assert dp < tol and dv < 10 * tol and dh < tol



def test_plan_steps_are_made_once_per_node_and_equal_the_tree():
    """Each cycle publishes the plan from the robots' node on; a node's step never changes, so it is made once
    per tree (decoding every state of a path of a few hundred nodes on every cycle took more of a cycle than
    its search). The published steps are the ones made for their nodes, and each equals the tree's own."""
    scene, lib, start = _attacker()
    planner = LivePlanner(scene_problem_factory(scene, lib, scene.goal, "goal"), BGTPlanner(),
                          Budget(iterations=40), seed=7, field=Field.division("B"), threaded=False,
                          scene_ids=start.world.robot_ids)
    exec_problem = Problem.from_scene(build_scene(scene, lib), scene.goal, "goal")
    src = _SceneSimSource(exec_problem, "blue", "blue", 7)
    virtual = [0.0]
    timing = {"clock": lambda: virtual[0], "sleep": lambda d: virtual.__setitem__(0, virtual[0] + max(d, 0.0)),
              "timer": lambda: 0.0}
    try:
        run_loop(src, planner, MockTransport(), max_frames=60, robot_ids=[0], budget=math.inf, **timing)
        plan, tree = planner._plan, planner._tree
        assert plan is not None and tree is not None and planner.cycles >= 50 and len(plan.steps) >= 30
        made = planner._steps
        for st in plan.steps:
            assert made[st.node] is st
            assert st.expect == tree.ws[tree.parent[st.node]] and st.ctrl == tree.ctrl[st.node]
            assert st.action == (tree.action[st.node] or {})
    finally:
        planner.close()


class _StopLog(BGTPlanner):
    """BK-BGT that keeps why each search stopped."""

    def __init__(self) -> None:
        super().__init__()
        self.stops: list[str] = []

    def solve(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        res = super().solve(*args, **kwargs)
        self.stops.append(res.stop)
        return res


def test_a_chain_cut_short_by_the_budget_goes_on_in_the_next_search():
    """A forced chain (GetBall is busy for ~2 s) cut short by a search's budget ended in a leaf that was never
    selectable, and the plan was continued by re-expanding the robots' node: below the robots there was no
    node to extend ("no node can be extended" in 74 of 260 cycles of a seed-1 lockstep run, every cycle of an
    8 s real-time run that never scored: 39,000 nodes, all copies of the tactics' one deterministic future).
    Now every search below the robots' node extends the tree, and a node that drew nothing has one child."""
    scene, lib, start = _attacker()
    search = _StopLog()
    planner = LivePlanner(scene_problem_factory(scene, lib, scene.goal, "goal"), search,
                          Budget(iterations=60), seed=1, field=Field.division("B"), threaded=False,
                          scene_ids=start.world.robot_ids)
    exec_problem = Problem.from_scene(build_scene(scene, lib), scene.goal, "goal")
    src = _SceneSimSource(exec_problem, "blue", "blue", 1)
    virtual = [0.0]
    timing = {"clock": lambda: virtual[0], "sleep": lambda d: virtual.__setitem__(0, virtual[0] + max(d, 0.0)),
              "timer": lambda: 0.0}
    try:
        run_loop(src, planner, MockTransport(), max_frames=200, robot_ids=[0], budget=math.inf, **timing)
        tree = planner._tree
        assert tree is not None and len(search.stops) >= 10
        assert not [s for s in search.stops if "no node can be extended" in s]
        assert all(tree.children[j] <= 1 for j in range(len(tree)) if not tree.stochastic[j])
    finally:
        planner.close()


def test_a_search_resumes_the_chain_its_budget_cut():
    """A search cut short inside a forced chain leaves the chain's end selectable: a second search on the same
    tree, below that chain, goes on from it."""
    scene, lib, start = _attacker()
    problem = Problem.from_scene(start, scene.goal, "goal")
    res = BGTPlanner().solve(problem, Budget(iterations=25), 3)
    tree = res.tree
    end = len(tree) - 1
    assert tree.busy[end] and tree.chain[end] < problem.max_continuation and tree.selectable(end)
    again = BGTPlanner().solve(problem, Budget(iterations=25), 4, tree=tree, root=tree.parent[end])
    assert again.stats.iterations == 25 and "no node can be extended" not in again.stop
