"""BK-BGT and BK-RRT on small problems. The tactic uses a test skill registered in a private copy of the
registry, so these tests exercise the planner, not the built-in skills."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from runtime.planner import BGTPlanner, Budget, Problem, RRTPlanner, extract, load_plan, replay
from runtime.scene import build_scene
from tactic_dsl.compiler import compile_condition, compile_paths

DATA = Path(__file__).parent / "planner_data"
sys.path.insert(0, str(DATA))
from drive_skill import REG  # noqa: E402

LIB = compile_paths([DATA / "drive.tactic"], registry=REG)
assert LIB.ok, LIB.diagnostics.items


def problem(scene: str) -> Problem:
    run = build_scene(LIB.library.scenes[scene], LIB.library, REG)
    return Problem.from_scene(run)


@pytest.mark.parametrize("planner", [BGTPlanner(), RRTPlanner()], ids=["bgt", "rrt"])
def test_small_problem_solved_and_replays(planner):
    p = problem("reach")
    res = planner.solve(p, Budget(iterations=8000), seed=3)
    assert res.solved
    assert p.reached(res.tree.ws[res.goal_node])
    plan = extract(p, res)
    assert plan.solved and plan.steps and plan.duration > 0
    assert all("blue0" in s.commands for s in plan.steps)
    assert load_plan(plan.model_dump_json()) == plan
    fresh = problem("reach")
    reached, states = replay(plan, fresh, fresh.world)
    assert reached
    assert len(states) <= len(plan.steps) + 1


def test_same_seed_same_plan_and_other_seed_differs():
    plans = [extract(p, BGTPlanner().solve(p, Budget(iterations=3000), seed=s)).model_dump_json(
        exclude={"stats": {"elapsed", "expansions_per_second"}})
        for s, p in ((7, problem("reach")), (7, problem("reach")), (8, problem("reach")))]
    assert plans[0] == plans[1]
    assert plans[0] != plans[2]


def test_invalid_states_never_enter_the_tree():
    p = problem("near_defense")
    res = RRTPlanner().solve(p, Budget(iterations=4000), seed=1)
    area = p.world.field.regions["own_defense_area"]
    me = p.me
    assert res.rejections["defense_area"] > 0
    assert not any(area.contains(ws.robots[me].x, ws.robots[me].y) for ws in res.tree.ws)


def test_iteration_and_node_budgets_respected():
    p = problem("impossible")
    res = BGTPlanner().solve(p, Budget(iterations=500), seed=0)
    assert res.stats.iterations == 500 and len(res.tree) <= 501
    p = problem("impossible")
    res = BGTPlanner().solve(p, Budget(iterations=10_000, nodes=300), seed=0)
    assert len(res.tree) == 300


def test_time_budget_respected_with_injected_clock():
    ticks = iter(range(10**9))
    p = problem("impossible")
    res = RRTPlanner().solve(p, Budget(iterations=10**6, seconds=100.0), seed=0,
                             clock=lambda: float(next(ticks)))
    assert not res.solved
    assert res.stats.iterations < 10**6


def test_unreachable_goal_is_a_clean_failure_with_best_node():
    p = problem("impossible")
    res = BGTPlanner().solve(p, Budget(iterations=1500), seed=2)
    assert not res.solved and res.goal_node is None
    assert 0 <= res.best_node < len(res.tree)
    best = res.tree.ws[res.best_node].robots[p.me]
    root = res.tree.ws[0].robots[p.me]
    assert best.x > root.x  # the best node got closer to the unreachable point at +x
    plan = extract(p, res)
    assert not plan.solved and plan.best_score < 0


@pytest.mark.parametrize("planner", [BGTPlanner(), RRTPlanner()], ids=["bgt", "rrt"])
def test_a_deterministic_future_is_expanded_once_up_to_the_horizon(planner):
    p = problem("deterministic")
    res = planner.solve(p, Budget(iterations=5000), seed=0)
    frames = round(3.0 / p.dt)
    assert not res.solved
    assert len(res.tree) == frames + 1  # one chain, root to horizon: no duplicated child anywhere
    assert res.stats.iterations == frames  # and the search stopped by itself, well inside its budget
    assert max(ws.t for ws in res.tree.ws) == pytest.approx(3.0)


def test_nodes_that_drew_random_numbers_are_the_branch_points():
    p = problem("reach")
    res = BGTPlanner().solve(p, Budget(iterations=3000), seed=4)
    tree = res.tree
    branching = [i for i in range(len(tree)) if tree.children[i] > 1]
    assert branching and all(tree.stochastic[i] for i in branching)
    assert not any(tree.exhausted[i] and tree.children[i] > 1 for i in range(len(tree)))


def _plan_json(p, res) -> str:
    return extract(p, res).model_dump_json(exclude={"stats": {"elapsed", "expansions_per_second"}})


def test_a_second_solve_starts_from_the_start_state():
    """The world is the planner's simulator, not the root: solving twice gives the same plan and counts."""
    p = problem("reach")
    first = BGTPlanner().solve(p, Budget(iterations=1500), seed=1)
    second = BGTPlanner().solve(p, Budget(iterations=1500), seed=1)
    assert second.tree.ws[0] == first.tree.ws[0] and second.tree.ws[0].t == 0.0
    assert _plan_json(p, second) == _plan_json(p, first)
    assert second.rejections == first.rejections
    assert first.stop == "goal reached" if first.solved else first.stop.startswith("iteration budget")


def test_a_start_state_that_breaks_a_rule_may_leave_the_violation():
    p = problem("starts_in_defense_area")
    area = p.world.field.regions["own_defense_area"]
    res = BGTPlanner().solve(p, Budget(iterations=400), seed=0)
    tree = res.tree
    assert tree.root_violations == {("defense_area", "blue0")}
    assert len(tree) > 100  # not frozen at the start
    inside = [area.contains(ws.robots[p.me].x, ws.robots[p.me].y) for ws in tree.ws]
    assert inside[0] and not inside[-1]
    for j in range(1, len(tree)):  # once out, never back in
        assert not inside[j] or inside[tree.parent[j]]


def test_the_search_says_why_it_stopped_early():
    p = problem("runs_into_defense_area")
    res = BGTPlanner().solve(p, Budget(iterations=1000), seed=0)
    assert not res.solved and len(res.tree) == 1 and res.stats.iterations == 1
    assert res.stop == ("no node can be extended: every expansion of the start state was refused: "
                        "1 children refused by the defense_area rule for blue0")
    p = problem("deterministic")
    res = BGTPlanner().solve(p, Budget(iterations=5000), seed=0)
    assert res.stop.startswith(  # the dead end explains itself and says how to give the planner a choice
        "no node can be extended: the tactics made no random choice, so there was one way to play them out and it "
        "was followed to its end (past the horizon, or refused). The planner searches over the tactics' random "
        "choices: give one a sampled argument (`Kick(target ~ uniform(opponent_goal_mouth))`) or a probabilistic "
        "branch (`when done: 0.7 -> shoot, 0.3 -> pass`)")
    res = BGTPlanner().solve(p, Budget(iterations=20), seed=0)
    assert res.stop == "iteration budget (20) spent"


def test_the_goalkeeper_is_marked_by_the_scene_and_can_be_overridden():
    from runtime.world.types import RobotId

    run = build_scene(LIB.library.scenes["keeper_in_its_area"], LIB.library, REG)
    assert run.goalkeeper == RobotId("blue", 1)
    keeper = Problem.from_scene(run)
    assert keeper.goalkeeper == RobotId("blue", 1)
    res = BGTPlanner().solve(keeper, Budget(iterations=300), seed=0)
    assert res.rejections["defense_area"] == 0  # the keeper roams its area
    none = Problem.from_scene(build_scene(LIB.library.scenes["keeper_in_its_area"], LIB.library, REG),
                              goalkeeper=None)
    res = BGTPlanner().solve(none, Budget(iterations=300), seed=0)
    assert res.rejections["defense_area"] > 0
    assert build_scene(LIB.library.scenes["reach"], LIB.library, REG).goalkeeper is None


def test_planners_by_name_from_the_registry():
    from runtime.planner import PLANNERS, PlannerBase, make_planner, register_planner
    from runtime.planner.cli import register_commands

    assert make_planner("bgt", mu=5.0).mu == 5.0  # type: ignore[attr-defined]
    with pytest.raises(ValueError, match="unknown planner 'nope'"):
        make_planner("nope")

    class Oldest(PlannerBase):
        name = "oldest"

        def select(self, tree):  # the lowest selectable index
            free = tree.free_leaves.items + tree.free_internal.items
            return min(free) if free else -1

    register_planner("oldest", Oldest)
    try:
        import argparse

        ap = argparse.ArgumentParser()
        register_commands(ap.add_subparsers())
        args = ap.parse_args(["plan", "x.tactic", "--planner", "oldest"])
        assert args.planner == "oldest"
        res = make_planner("oldest").solve(problem("reach"), Budget(iterations=300), seed=0)
        assert res.planner == "oldest" and res.stats.iterations == 300
    finally:
        del PLANNERS["oldest"]


def test_replayed_tactic_states_and_actions_equal_the_kept_ones():
    """Nodes keep tactic states and actions only where they cannot be recomputed; replaying the others from
    the nearest kept ancestor gives exactly what the expansions computed (a tree that keeps everything)."""
    import numpy as np

    from runtime.planner import Tree

    bench = compile_paths([Path(__file__).parent.parent / "benchmarks" / "scenes.tactic"]).library
    for scene in ("pass_vs_defenders", "score_vs_keeper"):
        trees = []
        for keep in (False, True):
            p = Problem.from_scene(build_scene(bench.scenes[scene], bench), compile_condition("false"), "false",
                                   horizon=8.0)
            tree = Tree(p, np.random.default_rng(2), keep_all=keep)
            BGTPlanner().solve(p, Budget(iterations=2500), seed=2, tree=tree)
            trees.append(tree)
        lean, full = trees
        assert len(lean) == len(full) > 2000
        assert len(lean._ctrl) < len(lean) / 4  # most nodes keep no tactic states
        for j in range(len(full)):
            assert lean.ws[j] == full.ws[j]
            assert lean.ctrl[j] == full.ctrl[j], j
            assert lean.action[j] == full.action[j], j
        assert lean.replayed > 1000 and full.replayed == 0


def test_decision_continuation_runs_chains_to_the_cap():
    """continuation="decision": chains run on through non-busy frames; they stop only at the cap, the horizon
    or a refused state, so the selectable leaves are the chain ends at the cap (without progressive widening,
    which also ends a chain where its decision is due)."""
    p = problem("reach")
    res = BGTPlanner(0.2, continuation="decision", decision_frames=None).solve(p, Budget(iterations=3000), seed=3)
    tree = res.tree
    assert all(tree.chain[j] == p.max_continuation for j in tree.free_leaves.items)
    assert all(tree.chain[j] > 0 for j in range(1, len(tree)))  # no chain restarts at a non-busy frame
    plain = BGTPlanner(continuation="busy", decision_frames=None)
    busy = plain.solve(problem("reach"), Budget(iterations=3000), seed=3).tree
    assert any(busy.chain[j] == 0 for j in range(1, len(busy)))
    with pytest.raises(ValueError, match="continuation"):
        BGTPlanner(continuation="sometimes")


def test_tactic_plan_exits_3_when_the_open_loop_replay_misses(capsys, tmp_path):
    """examples/goalkeeper.scene: the search's plan relies on the opponent attacker's random choice, which the
    open-loop replay draws afresh; `tactic plan` says so and exits 3 (0 with --no-replay, which skips it)."""
    from tactic_dsl.cli import main

    f = str(Path(__file__).resolve().parent.parent / "examples" / "goalkeeper.scene")
    assert main(["plan", f, "-q", "--iterations", "2000"]) == 3
    out, err = capsys.readouterr()
    assert "solved" in out and "open-loop replay MISSES the goal" in out
    assert "MISSES the goal (exit 3)" in err and "yellow0 attacker get_ball -> aim_goal" in err
    assert main(["plan", f, "-q", "--iterations", "2000", "--no-replay", "-o", str(tmp_path / "p.json")]) == 0
