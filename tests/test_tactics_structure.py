"""Structure inside tactics (issue 12): memory (`let`), named conditions, `stay`, a per-tactic timeout,
`after N tries` and sub-tactics, run by the runtime and kept in the planner's nodes."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from runtime.planner import BGTPlanner, Budget, Problem
from runtime.rollout import rollout
from runtime.scene import build_scene
from runtime.stp.tactics import TacticState
from tactic_dsl import compile_paths, compile_source
from tactic_dsl import model as m

ROOT = Path(__file__).resolve().parent.parent


def run(src: str, scene: str = "s", seconds: float = 3.0, seed: int = 0) -> tuple[Any, list[tuple[Any, ...]]]:
    lib = compile_source(src)
    sr = build_scene(lib.scenes[scene], lib)
    states: list[tuple[Any, ...]] = []
    ro = rollout(sr, seed, seconds, on_frame=lambda ws, st: states.append(st))
    return ro, states


def test_the_attacker_kicks_at_the_point_it_aimed_at() -> None:
    """The library's attacker keeps the aim drawn in aim_goal (memory) and kick_goal shoots at it."""
    lib = compile_paths([ROOT / "tactics" / "test_attacker.scene"]).library
    t = lib.tactics["attacker"]
    assert [x.name for x in t.memory] == ["aim"]
    kick = t.state("kick_goal")
    assert kick.call is not None and kick.call.args["target"] == m.Value(expr=m.MemRef(name="aim", slot=0))
    sr = build_scene(lib.scenes["attacker_alone"], lib)
    seen: list[TacticState] = []
    rollout(sr, 3, 4.0, on_frame=lambda ws, st: seen.append(st[0]))
    agent = sr.controller.agents[0]
    names = [agent.tactic.state_name(ts) for ts in seen]
    assert "kick_goal" in names
    aims = {ts.memory for ts, n in zip(seen, names, strict=True) if n in ("aim_goal", "kick_goal")}
    assert len(aims) == 1  # drawn once on entry to aim_goal, the same in kick_goal
    (x, y), = aims.pop()
    assert x == 4.5 and -0.5 <= y <= 0.5  # a point of the goal mouth (division B)


def test_memory_draws_are_seeded_and_kept_across_states() -> None:
    src = """
    tactic t() {
      let spot ~ uniform((1 m, -1 m), (1 m, 1 m))
      let visits = 0
      start a
      state a = Wait(duration = 0.1 s) { let visits = visits + 1 when done -> b }
      state b = GoTo(target = spot) { after 0.2 s -> a }
    }
    scene s { ball at (2 m, 2 m) robot 0 at (0 m, 0 m) runs t() }
    """
    firsts = []
    for seed in (0, 0, 1):
        _, states = run(src, seconds=1.0, seed=seed)
        mems = [st[0].memory for st in states]
        assert len({mm[0] for mm in mems}) == 1  # the spot, drawn at the start, is kept
        assert max(mm[1] for mm in mems) >= 3  # a counter counts the entries of `a`
        firsts.append(mems[0][0])
    assert firsts[0] == firsts[1] and firsts[0] != firsts[2]  # same seed same draw, another seed another


def test_after_n_tries_fires_on_the_next_entry() -> None:
    src = """
    tactic t() {
      start a
      state a = Wait(duration = 0.05 s) {
        after 2 tries -> out
        when done -> a
      }
      failure state out
    }
    scene s { ball at (2 m, 2 m) robot 0 at (0 m, 0 m) runs t() }
    """
    ro, _ = run(src, seconds=1.0)
    assert [(s.source, s.target, s.why) for s in ro.switches] == [
        ("a", "a", "done"), ("a", "a", "done"), ("a", "out", "after 2 tries")]


def test_a_timeout_ends_the_tactic_from_any_state() -> None:
    src = """
    tactic t() {
      timeout 0.5 s -> late
      start a
      state a = Block(distance = 0.3 m) { stay }
      failure state late
    }
    scene s { ball at (2 m, 2 m) robot 0 at (0 m, 0 m) runs t() }
    """
    ro, _ = run(src, seconds=1.0)
    assert [(s.source, s.target, s.why) for s in ro.switches] == [("a", "late", "timeout 0.5 s")]
    assert 0.5 <= ro.switches[0].t < 0.5 + 1.5 / 60


SUB = """
tactic child(wait: duration = 0.2 s) {
  let n = 7
  start w
  state w = Wait(duration = wait) { when done -> ok }
  success state ok
}
tactic parent() {
  start a
  state a = child(wait = 0.3 s) {
    when succeeded -> b
    when failed -> a
  }
  state b = Stop() { after 0.2 s -> a }
}
scene s { ball at (2 m, 2 m) robot 0 at (0 m, 0 m) runs parent() }
"""


def test_a_sub_tactic_runs_in_its_state_and_its_end_is_the_parents_event() -> None:
    ro, states = run(SUB, seconds=1.2)
    sw = [(s.tactic, s.source, s.target, s.why) for s in ro.switches]
    assert sw[:3] == [("child", "w", "ok", "done"), ("parent", "a", "b", "succeeded"), ("parent", "b", "a",
                                                                                        "after 0.2 s")]
    t_ok, t_b = ro.switches[0].t, ro.switches[1].t
    assert abs(t_ok - 0.3) < 1.5 / 60 and abs(t_b - t_ok - 1 / 60) < 1e-9  # the next frame
    ts = states[5][0]
    assert isinstance(ts.vars, TacticState) and ts.vars.memory == (7.0,)  # the child's state, its memory
    assert ts.busy
    lib = compile_source(SUB)
    sr = build_scene(lib.scenes["s"], lib)
    assert sr.controller.agents[0].tactic.state_name(ts) == "a/w"


def test_planner_nodes_hold_the_whole_stack() -> None:
    lib = compile_source(SUB.replace("scene s {", "scene s { goal x(self) > 5 m "))
    p = Problem.from_scene(build_scene(lib.scenes["s"], lib))
    res = BGTPlanner().solve(p, Budget(iterations=60), seed=1)
    ctrl = [res.tree.ctrl[j][0] for j in range(len(res.tree.ws))]
    nested = [ts for ts in ctrl if isinstance(ts.vars, TacticState)]
    assert nested and all(ts.state == 0 for ts in nested)
    assert any(ts.vars.state == 1 for ts in nested) or any(ts.state == 1 for ts in ctrl)


def test_a_memory_draw_is_a_branch_point_for_the_planner() -> None:
    """The only randomness is a `let ~` on entry to `go`: the node where it is drawn is stochastic (the
    planner re-expands it to widen), and without the draw no node is."""
    src = """
    tactic t() {
      start wait
      state wait = Wait(duration = 0.1 s) { when done -> go }
      state go = GoTo(target = spot) {
        LET
        when done -> wait
      }
    }
    scene s { ball at (2 m, 2 m) robot 0 at (0 m, 0 m) runs t() goal x(self) > 4 m }
    """
    drawn = src.replace("LET", "let spot ~ uniform((1 m, -1 m), (1 m, 1 m))")
    fixed = src.replace("LET", "let spot = (1 m, 0.5 m)")
    stochastic = []
    for text in (drawn, fixed):
        lib = compile_source(text)
        p = Problem.from_scene(build_scene(lib.scenes["s"], lib))
        res = BGTPlanner().solve(p, Budget(iterations=40), seed=2)
        stochastic.append(sum(res.tree.stochastic))
    assert stochastic[0] > 0 and stochastic[1] == 0


def test_named_conditions_mean_their_text() -> None:
    lib = compile_source("""
    tactic t() {
      condition near = distance(ball, self) < 0.5 m
      condition go = near and not has_ball
      start a
      state a = GetBall() { when go -> b }
      state b = Kick() { when done -> a }
    }""")
    direct = compile_source("""
    tactic t() {
      start a
      state a = GetBall() { when distance(ball, self) < 0.5 m and not has_ball -> b }
      state b = Kick() { when done -> a }
    }""")
    ca, cb = lib.tactics["t"].state("a").clauses[0], direct.tactics["t"].state("a").clauses[0]
    assert ca.condition == cb.condition and ca.text == "go"


def test_tactic_state_repr_without_memory_is_unchanged() -> None:
    assert repr(TacticState(1, 0.5, (), None, True)) == (
        "TacticState(state=1, entered_at=0.5, samples=(), vars=None, busy=True)")
    assert repr(TacticState(1, 0.5, (), None, True, (2.0,))).endswith("busy=True, memory=(2.0,))")


def test_memory_that_is_not_finite_is_an_error_naming_tactic_state_and_name() -> None:
    import pytest

    from runtime.stp.closures import EvaluationError

    lib = compile_source("""
    tactic t() {
      start a
      state a = Wait(duration = 0.1 s) { let r = 1 m / (x(ball) - x(ball)) when done -> a }
    }
    scene s { ball at (2 m, 2 m) robot 0 at (0 m, 0 m) runs t() }""")
    sr = build_scene(lib.scenes["s"], lib)
    with pytest.raises(EvaluationError, match=r"tactic `t`.*state `a`.*memory value `r` is not finite"):
        rollout(sr, 0, 0.5)


def test_the_compiled_model_with_memory_and_children_loads_back_equal() -> None:
    lib = compile_paths([ROOT / "tests" / "corpus" / "clean_structure.tactic"]).library
    striker = lib.tactics["striker"]
    assert set(striker.children) == {"shoot_once"} and striker.state("attack").kind == "tactic"
    assert striker.children["shoot_once"].timeout is not None
    assert m.Library.model_validate_json(lib.model_dump_json()) == lib
