"""The closed loop's search beside the 60 Hz sender (issue 10): plans start where the robots will be, and a
plan's end stays searchable instead of ending the branch."""

from __future__ import annotations

import math
from collections.abc import Callable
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
from runtime.world.types import RobotId, WorldState

ATTACKER = str(Path(__file__).resolve().parent.parent / "examples" / "attacker.scene")


def _attacker() -> tuple[object, object, object]:
    scene, lib = load_scene(ATTACKER, None)
    return scene, lib, build_scene(scene, lib)


def _inline(iterations: int, seed: int = 7) -> tuple[LivePlanner, object]:
    """The attacker scene's live planner searching inline (``threaded=False``), and the scene's start."""
    scene, lib, start = _attacker()
    return LivePlanner(scene_problem_factory(scene, lib, scene.goal, "goal"), BGTPlanner(),
                       Budget(iterations=iterations), seed=seed, field=Field.division("B"), threaded=False,
                       scene_ids=start.world.robot_ids), start


def test_the_end_of_a_plan_stays_searchable():
    """A plan continued along busy tactics (the attacker's GetBall is busy for ~2 s) ended in a busy leaf that
    was never selectable: every later search below the executed node found nothing to extend (0 expansions
    per frame in `tactic run --sim` after the first). The plan's end is a selectable leaf, and a search from
    the plan's first node extends the tree."""
    planner, start = _inline(10)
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



def _lockstep(search: BGTPlanner, seed: int, iterations: int, max_frames: int,
              until: Callable[[_SceneSimSource], bool] | None = None) -> tuple[LivePlanner, _SceneSimSource]:
    """The attacker scene's closed loop in lockstep (a virtual clock; each cycle searches ``iterations``)
    against the built-in world, run for ``max_frames`` (or until ``until(source)``); the caller closes it."""
    scene, lib, start = _attacker()
    planner = LivePlanner(scene_problem_factory(scene, lib, scene.goal, "goal"), search,
                          Budget(iterations=iterations), seed=seed, field=Field.division("B"), threaded=False,
                          scene_ids=start.world.robot_ids)
    src = _SceneSimSource(Problem.from_scene(build_scene(scene, lib), scene.goal, "goal"), "blue", "blue", seed)
    virtual = [0.0]
    try:
        run_loop(src, planner, MockTransport(), max_frames=max_frames, robot_ids=[0], budget=math.inf,
                 until=(lambda ws: until(src)) if until is not None else None, clock=lambda: virtual[0],
                 sleep=lambda d: virtual.__setitem__(0, virtual[0] + max(d, 0.0)), timer=lambda: 0.0)
    except BaseException:
        planner.close()
        raise
    return planner, src


def test_plan_steps_are_made_once_per_node_and_equal_the_tree():
    """Each cycle publishes the plan from the robots' node on; a node's step never changes, so it is made once
    per tree (decoding every state of a path of a few hundred nodes on every cycle took more of a cycle than
    its search). The published steps are the ones made for their nodes, and each equals the tree's own."""
    planner, _ = _lockstep(BGTPlanner(), 7, 40, 60)
    try:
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
    search = _StopLog()
    planner, _ = _lockstep(search, 1, 60, 200)
    try:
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


class _Nudged(_SceneSimSource):
    """The built-in world, with our robot's velocity nudged by ``nudge`` m/s (along its motion) one frame after
    the first kick: what the firmware servo does in real time when the robot stands almost still after the kick
    frame's zero command - the model picks the acceleration or the deceleration limit (4 or 5 m/s^2) by the sign
    of dv . v, and the radio's field -> robot -> field rotation changes v in its last bits (1/60 m/s apart)."""

    def __init__(self, *args: object, nudge: float = 1 / 60) -> None:
        super().__init__(*args)  # type: ignore[arg-type]
        self.nudge = nudge
        self.kicked: int | None = None
        self.nudged_at: int | None = None

    def poll(self, now: float):  # type: ignore[no-untyped-def]
        ws = super().poll(now)
        if self.kicked is None and math.hypot(ws.ball.vx, ws.ball.vy) > 2.0:
            self.kicked = self.steps
        elif self.kicked is not None and self.nudged_at is None and self.steps == self.kicked + 1:
            self.nudged_at = self.steps
            rid = RobotId("blue", 0)
            r = ws.robots[rid]
            s = math.hypot(r.vx, r.vy)
            ux, uy = (r.vx / s, r.vy / s) if s > 1e-9 else (math.cos(r.theta), math.sin(r.theta))
            robots = dict(ws.robots)
            robots[rid] = r._replace(vx=r.vx + self.nudge * ux, vy=r.vy + self.nudge * uy)
            self.world.observe(WorldState(ws.t, ws.ball, robots))
            ws = self.world.state()
        return ws


def test_a_world_that_leaves_an_exact_prediction_gets_a_new_tree_that_predicts_it_exactly():
    """In real time the built-in world left the followed plan by 1/60 m/s after a kick (the servo's limit flip,
    above); the tree was kept (its tolerance is 3 cm of position), planned the shot from where it believed the
    robot was, and the keeper saved it in execution (one run in 20 idle). Here (lockstep, seed 1) the same nudge
    made the old loop miss the goal in 600 frames with predictions off by up to 3.8 cm, where the unnudged run
    scores at frame ~373. A world that has followed the predictions exactly gets a new tree as soon as it
    leaves them (by more than ``resync``), started from the observed bodies with the prediction's hidden state
    (dribbler holds, kick recharge) and the rest of the followed plan re-simulated: predictions are exact again
    and the run scores (this run also meets the flip itself once, near the shot, and resynchronises there)."""
    scene, lib, start = _attacker()
    planner = LivePlanner(scene_problem_factory(scene, lib, scene.goal, "goal"), BGTPlanner(),
                          Budget(iterations=60), seed=1, field=Field.division("B"), threaded=False,
                          scene_ids=start.world.robot_ids)
    src = _Nudged(Problem.from_scene(build_scene(scene, lib), scene.goal, "goal"), "blue", "blue", 1)
    virtual = [0.0]
    after: list[tuple[float, int]] = []  # per frame from the nudge on: the followed step's error, new trees so far

    def on_frame(rec: object) -> None:
        if src.nudged_at is not None:
            after.append((max(planner.prediction_error), getattr(planner, "resyncs", 0)))
            planner.prediction_error = (0.0, 0.0, 0.0)

    try:
        rep = run_loop(src, planner, MockTransport(), max_frames=600, robot_ids=[0], budget=math.inf,
                       clock=lambda: virtual[0], sleep=lambda d: virtual.__setitem__(0, virtual[0] + max(d, 0.0)),
                       timer=lambda: 0.0, until=lambda ws: src.reached, on_frame=on_frame)
    finally:
        planner.close()
    assert src.nudged_at is not None and rep.controller_errors == 0 and rep.stop_frames == 0
    assert after[0][0] > 0.01  # the frame of the nudge: the step was chosen from a state 1/60 m/s off
    # every frame off the prediction starts a new tree (the nudge, and the flip itself where the run meets it),
    # and the steps followed between them are exact
    off = [k for k, (err, _) in enumerate(after) if err > 1e-9]
    assert all(after[k][1] == (after[k - 1][1] if k else 0) + 1 for k in off)
    assert len(off) <= 3 and planner.resyncs == len(off)
    assert src.reached and rep.reason == "goal"


def test_more_search_on_the_same_observation_keeps_its_new_tree():
    """The worker searches the newest frame again while no new one has come (and no goal is known). A tree just
    started from that frame was dropped and started again on the second cycle (the step that went out was from
    an older plan, and the new plan starts one frame later): a second tree on every such frame in real-time runs
    (one in two runs on an idle machine), its first search thrown away. Now the second cycle searches on."""
    planner, start = _inline(20)
    seen = []
    cycle = planner._cycle

    def spy(obs):  # type: ignore[no-untyped-def]
        seen.append(obs)
        return cycle(obs)

    planner._cycle = spy  # type: ignore[method-assign]
    ws = start.world.state()
    planner(ws)
    planner.commit(True)
    assert planner.replans == 1 and planner._plan is not None
    root, size = planner._plan.root, len(planner._tree or ())
    assert planner._cycle(seen[-1])
    assert planner.replans == 1 and len(planner._tree or ()) > size and planner._plan.root == root


def test_observing_a_world_keeps_what_no_observation_shows():
    """``SimWorld.observe`` teleports the bodies like ``set_state`` but keeps the dribbler hold (while the
    observation still shows the ball at the robot) and the kick recharge: a new tree started from an observation
    near its prediction is the same world, not one where the dribbler lets go and the kicker is ready."""
    scene, lib, start = _attacker()
    w = start.world
    rid = RobotId("blue", 0)
    r = w.state().robots[rid]
    spec = w.robot_specs[rid]
    w.set_ball((r.x + spec.center_to_dribbler + w.ball_spec.radius, r.y))  # at the dribbler
    k = w._index[rid]
    w._held[k], w._cooldown[k] = True, 0.25
    ws = w.state()
    assert ws.robots[rid].has_ball
    w.observe(ws)
    assert w.holds_ball(rid) and not w.kicker_ready(rid)
    w.set_state(ws)
    assert not w.holds_ball(rid) and w.kicker_ready(rid)


def test_predictions_stay_exact_through_a_kick_and_the_shot_scores():
    """Seed 12 at 20 expansions per frame: after the first kick the attacker, stopped, was sent the plan's
    field-frame command through the radio's robot frame; the round trip left its velocity a rounding residue
    of the other sign from the planner's, the servo braked (4 m/s^2) in one world and accelerated (5 m/s^2) in
    the other, the prediction drifted to 7.4 cm and 4.85 m/s, 17 trees were built and the run never scored.
    Now one tree's plan is followed with predictions exact to rounding and the goal is reached."""
    planner, src = _lockstep(BGTPlanner(), 12, 20, 480, until=lambda src: src.reached)
    planner.close()
    assert src.reached
    assert planner.replans == 1
    assert max(planner.prediction_error) < 1e-9  # the radio's frame round trip rounds: 1e-14 m


def test_the_search_thread_compiles_a_new_world_before_the_loop_drives_with_it(monkeypatch):
    """A full team's tactics take ~0.3 s to compile. The loop thread must not pay that in the first frame it
    drives with a new planner world (it did: every full-team run began with a watchdog overrun); the search
    thread compiles them before it hands the world over."""
    import threading
    import time

    from runtime.stp import codegen

    scene, lib = load_scene(str(Path(__file__).resolve().parent.parent / "benchmarks" / "scenes.tactic"),
                            "full_6v6")
    run = build_scene(scene, lib)
    planner = LivePlanner(scene_problem_factory(scene, lib, scene.goal, "goal"), BGTPlanner(),
                          Budget(iterations=20), seed=3, field=Field.division("B"), threaded=True,
                          scene_ids=run.world.robot_ids)
    where: list[str] = []
    compile_tactic = codegen.compile_tactic
    monkeypatch.setattr(codegen, "compile_tactic", lambda bt, ctx: where.append(threading.current_thread().name)
                        or compile_tactic(bt, ctx))
    from runtime.native import controller as native_ctl  # the native core builds its automata instead

    build = native_ctl.native_controller
    monkeypatch.setattr(native_ctl, "native_controller", lambda c, **kw: where.append(threading.current_thread().name)
                        or build(c, **kw))
    ws = run.world.state()
    try:
        assert planner(ws) == {}  # the world is being built
        for _ in range(2000):
            if planner._live is not None:
                break
            time.sleep(0.005)
            assert planner(ws) == {} or planner._live is not None
        assert planner._live is not None
        assert planner(ws)  # driving
    finally:
        planner.close()
    assert where and "MainThread" not in where, where


def test_no_plan_is_made_from_a_frame_the_loop_idled():
    """While the search thread builds the planner's world the loop idles (our robots get stop commands). A plan
    searched from such a frame assumes its steps go out from the next frame on; the loop joined it frames
    later, its predictions 0.4-3 cm off (the threaded case of the test above failed so in a full run). The world
    is built and handed over, and the search waits for a frame the loop drove."""
    from runtime.planner.closed_loop import _Obs

    planner, start = _inline(20)
    ws = start.world.state()
    key = (Field.division("B"), tuple(sorted(ws.robots)))
    assert planner._cycle(_Obs(ws, 1, None, key, (), None)) is False
    assert planner._wlive is not None and planner._wlive.key == key
    assert planner._plan is None and planner._tree is None


def test_a_step_from_elsewhere_is_grafted_where_the_world_is():
    """A frame the loop drove with something other than the newest plan's step (the tactics, until the first
    plan arrives) leaves the robots off that plan's next node. The search goes on from the step that went out,
    grafted where the world is, not from the plan's next node (which put predictions up to 3 cm off)."""
    from runtime.planner.closed_loop import _Obs
    from runtime.world.types import RobotAction

    planner, start = _inline(20)
    ws = start.world.state()
    assert planner(ws)  # frame 1: the tactics drive (no plan yet); the search grafts that step
    planner.commit(True)
    first = planner._plan
    assert first is not None and first.frame0 == 2
    tree = planner._tree
    assert tree is not None
    n0, n1 = first.node_at(2), first.node_at(3)
    us = planner._live.problem.ours[0]
    stop = RobotAction()
    assert tree.action[n1][us] != stop  # the plan drives on; the loop sends a stop instead
    obs = _Obs(tree.ws[n0], 2, first.steps[0].ctrl, planner._live.key, (), planner._live,
               sent={us: stop}, after=first.steps[0].ctrl)
    assert planner._cycle(obs)
    plan = planner._plan
    assert plan.tree == first.tree and plan.frame0 == 3
    assert plan.root != n1 and tree.parent[plan.root] == n0 and tree.action[plan.root][us] == stop


def test_a_dropped_tree_is_freed_without_the_cyclic_collector():
    """The loop frees a dropped tree in chunks, beside the 60 Hz sender. The tree's per-node views held it in a
    reference cycle, so what was left of every dropped tree (the window of recent nodes' world states) waited
    for a cyclic collection; with a full team those took 0.7-0.9 s in the search thread, holding the
    interpreter, and the loop sent nothing meanwhile."""
    import gc
    import weakref

    planner, start = _inline(50)
    ws = start.world.state()
    planner(ws)
    planner.commit(True)
    tree = planner._tree
    assert tree is not None and len(tree) > 50
    gone = weakref.ref(tree)
    was = gc.isenabled()
    gc.disable()
    try:
        planner._release(tree)
        planner._tree = None
        del tree
        assert gone() is None  # freed by reference counting alone
    finally:
        if was:
            gc.enable()
