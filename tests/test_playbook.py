"""Playbooks at run time (runtime/stp/playbook.py): the entry of highest priority that applies runs, the hold
time keeps it against entries of no higher priority, the roles are assigned again when a robot leaves, and a
scene's scripted referee switches the plays as it goes."""

from __future__ import annotations

import numpy as np

from runtime.game.state import GameSituation, GameState
from runtime.rollout import rollout
from runtime.scene import build_scene
from runtime.stp.playbook import PlaybookAgent, PlaybookState
from runtime.world.types import BallState, RobotId, RobotState, WorldState
from tactic_dsl import compile_source

SOURCE = """
tactic hold(spot: point = (0 m, 0 m)) {
  start go
  state go = GoTo(target = spot) { stay }
}
tactic chase() {
  start get
  state get = GetBall() { stay }
}
play stand() {
  role a = hold(spot = (-1 m, 0 m))
  role b = hold(spot = (-1 m, 1 m))
}
play attack() {
  role striker = chase()
  role back = hold(spot = (-2 m, 0 m))
}
playbook standard {
  when halted -> stand() priority 100
  when stopped -> stand() priority 10
  when running -> attack() hold 0.5 s
  otherwise -> stand()
}
scene s {
  ball at (1 m, 0 m)
  robot 0 at (-1 m, -1 m)
  robot 1 at (-2 m, 1 m)
  robot 2 at (0.5 m, 0 m)
  playbook standard
  duration 3 s
  referee stop at 1 s
  referee force_start at 2 s
}
"""

B0, B1, B2 = (RobotId("blue", i) for i in range(3))


def _world(t: float, state: GameState = GameState.running, robots: tuple[RobotId, ...] = (B0, B1, B2)
           ) -> WorldState:
    at = {B0: (-1.0, -1.0), B1: (-2.0, 1.0), B2: (0.5, 0.0)}
    game = GameSituation(state=state, since=0.0) if state != GameState.running else GameSituation.running()
    return WorldState(t, BallState(1.0, 0.0, 0.0, 0.0, 0.0),
                      {r: RobotState(*at[r], 0.0, 0.0, 0.0, 0.0, False) for r in robots}, game)


def _setup():  # type: ignore[no-untyped-def]
    lib = compile_source(SOURCE)
    run = build_scene(lib.scenes["s"], lib)
    ctl = run.controller
    assert all(isinstance(a, PlaybookAgent) for a in ctl.agents)
    return ctl, np.random.default_rng(0)


def _plays(states: tuple[PlaybookState, ...]) -> str:
    ctl_names = {0: "halt", 1: "stop", 2: "attack", 3: "otherwise"}
    return ctl_names[states[0].entry]


def _roles(ctl, states) -> dict[RobotId, str]:  # type: ignore[no-untyped-def]
    d = ctl.agents[0].director
    out = {}
    for a, s in zip(ctl.agents, states, strict=True):
        out[a.robot] = next((name for name, r in s.chosen if r == a.robot), "-")
    assert d is not None
    return out


def test_the_applicable_entry_of_highest_priority_runs_and_every_robot_without_a_role_stands_still():
    ctl, rng = _setup()
    w = _world(0.0)
    states = ctl.initial(w, rng)
    actions, states, _, switches = ctl.act(w, states, rng)
    assert _plays(states) == "attack"
    assert [s.why for s in switches if s.tactic == "playbook standard"] == ["running"]
    roles = _roles(ctl, states)
    assert roles[B2] == "striker" and roles[B1] == "back" and roles[B0] == "-"  # nearest the ball / the spot
    assert actions[B0].vx == actions[B0].vy == 0.0
    _, states, _, _ = ctl.act(_world(1 / 60, GameState.halt), states, rng)
    assert _plays(states) == "halt"  # priority 100: at once, whatever the hold time


def test_the_hold_time_keeps_the_entry_against_one_of_no_higher_priority():
    ctl, rng = _setup()
    states = ctl.initial(_world(0.0), rng)
    _, states, _, _ = ctl.act(_world(0.0), states, rng)
    assert _plays(states) == "attack"
    # their free kick: only `otherwise` (priority 0, as attack's) applies; attack holds for 0.5 s
    _, states, _, _ = ctl.act(_world(0.2, GameState.direct_free_them), states, rng)
    assert _plays(states) == "attack"
    _, states, _, _ = ctl.act(_world(0.6, GameState.direct_free_them), states, rng)
    assert _plays(states) == "otherwise"
    # STOP (priority 10) preempts at once
    _, states, _, _ = ctl.act(_world(0.62, GameState.running), states, rng)
    assert _plays(states) == "attack"
    _, states, _, _ = ctl.act(_world(0.64, GameState.stop), states, rng)
    assert _plays(states) == "stop"


def test_a_robot_that_leaves_has_its_role_given_to_another_and_the_others_keep_theirs():
    ctl, rng = _setup()
    states = ctl.initial(_world(0.0), rng)
    _, states, _, _ = ctl.act(_world(0.0), states, rng)
    before = _roles(ctl, states)
    assert before[B2] == "striker"
    kept = states[1].inner
    _, states, _, switches = ctl.act(_world(1 / 60, robots=(B0, B1)), states, rng)
    after = _roles(ctl, states)
    assert after[B0] == "striker" and after[B1] == "back"
    assert states[1].inner is not None and states[1].inner[0] == kept[0]  # B1 kept its role and tactic state
    assert any(s.why.startswith("robots changed") for s in switches)


def test_a_scripted_referee_switches_the_plays_of_a_scene():
    lib = compile_source(SOURCE)
    run = build_scene(lib.scenes["s"], lib)
    ro = rollout(run, 0, 2.2)
    book = [(round(s.t, 2), s.target) for s in ro.switches if s.tactic == "playbook standard"]
    assert book == [(0.0, "attack"), (1.0, "stand [stopped]"), (2.0, "attack")]
    starts = {(s.robot, s.tactic, s.why) for s in ro.switches
              if s.t == 0.0 and s.source == "(start)" and not s.tactic.startswith("playbook")}
    assert starts == {(B2, "chase", "play attack, role striker"), (B1, "hold", "play attack, role back")}


def test_a_robot_seen_again_by_the_live_loop_starts_unchosen_and_gets_a_role():
    ctl, rng = _setup()
    states = ctl.initial(_world(0.0, robots=(B0, B1)), rng)
    states = (states[0], states[1], None)  # the loop's value for a robot it has not seen yet
    _, states, _, _ = ctl.act(_world(0.0, robots=(B0, B1)), states, rng)
    assert states[2].role == -1 and {name for name, _ in states[0].chosen} == {"striker", "back"}
    fresh = ctl.agents[2].initial(None, rng)  # type: ignore[arg-type]
    _, states, _, _ = ctl.act(_world(1 / 60), (states[0], states[1], fresh), rng)
    assert states[0].entry == states[1].entry == 2 and states[2].role == -1  # the play's two roles are taken


def test_a_playbook_s_goalkeeper_is_the_robot_its_plays_pin_the_keeper_role_on():
    src = SOURCE.replace("  role a = hold(spot = (-1 m, 0 m))", "  role keeper = hold(spot = (-4 m, 0 m)) on robot 1")
    src = src.replace("  role back = hold(spot = (-2 m, 0 m))",
                      "  role goalkeeper = hold(spot = (-4 m, 0 m)) on robot 1")
    lib = compile_source(src)
    assert build_scene(lib.scenes["s"], lib).goalkeeper == B1
    lib = compile_source(src.replace("(-4 m, 0 m)) on robot 1\n  role b", "(-4 m, 0 m)) on robot 0\n  role b"))
    assert build_scene(lib.scenes["s"], lib).goalkeeper is None  # two plays, two keepers: none is sure


def test_tactic_sim_puts_a_playbook_named_on_the_command_line_on_a_scene(tmp_path, capsys):
    from runtime.cli import register_commands  # noqa: F401  (the command is `tactic sim NAME --scene FILE`)
    from tactic_dsl.cli import main

    f = tmp_path / "s.scene"
    f.write_text(SOURCE.replace("  playbook standard\n", "  play stand()\n"), encoding="utf-8")
    assert main(["sim", "standard", "--scene", str(f), "--seconds", "0.1"]) == 0
    out = capsys.readouterr().out
    assert "playbook standard (plays attack, stand)" in out and "playbook standard  (start)" in out


def test_a_role_named_as_in_the_old_play_keeps_its_robot_for_a_small_gain():
    src = SOURCE.replace("  role a = hold(spot = (-1 m, 0 m))\n  role b = hold(spot = (-1 m, 1 m))",
                         "  role striker = hold(spot = (0.4 m, 0 m))\n  role back = hold(spot = (-1.5 m, -0.1 m))")
    lib = compile_source(src)
    ctl = build_scene(lib.scenes["s"], lib).controller
    rng = np.random.default_rng(0)
    states = ctl.initial(_world(0.0), rng)
    _, states, _, _ = ctl.act(_world(0.0), states, rng)
    assert _roles(ctl, states) == {B0: "-", B1: "back", B2: "striker"}  # attack: back at (-2, 0) nearest B1
    # STOP: stand's back spot is 0.18 m nearer B0 (1.03 m) than B1 (1.21 m); B1 was the back: it stays
    _, states, _, _ = ctl.act(_world(0.1, GameState.stop), states, rng)
    assert _plays(states) == "stop" and _roles(ctl, states) == {B0: "-", B1: "back", B2: "striker"}
    # without the old play, the nearer robot takes it
    assert dict(ctl.agents[0].director.assign(1, _world(0.1, GameState.stop), None))["back"] == B0


def test_the_referee_s_goalkeeper_takes_the_keeper_role_when_it_changes():
    src = SOURCE.replace("  role back = hold(spot = (-2 m, 0 m))", "  role keeper = hold(spot = (-4 m, 0 m))")
    lib = compile_source(src)
    ctl = build_scene(lib.scenes["s"], lib).controller
    rng = np.random.default_rng(0)
    states = ctl.initial(_world(0.0), rng)
    _, states, _, _ = ctl.act(_world(0.0), states, rng)
    assert _roles(ctl, states)[B1] == "keeper"  # nearest (-4, 0)
    w = _world(1 / 60)
    w = WorldState(w.t, w.ball, w.robots, GameSituation(our_goalkeeper=0))
    _, states, _, switches = ctl.act(w, states, rng)
    assert _roles(ctl, states)[B0] == "keeper" and _plays(states) == "attack"
    assert any("goalkeeper changed" in s.why for s in switches)


STATES = """
tactic hold(spot: point = (0 m, 0 m)) {
  start go
  state go = GoTo(target = spot) { stay }
}
play swap() {
  role first = hold(spot = (1 m, 0 m))
  role second = hold(spot = (-1 m, 0 m))
  start one
  state one {
    after 0.05 s -> two
  }
  state two {
    first = hold(spot = (-1 m, 0 m))
    second = hold(spot = (1 m, 0 m))
  }
}
playbook book {
  otherwise -> swap()
}
scene s {
  robot 0 at (1 m, 0.5 m)
  robot 1 at (-1 m, 0.5 m)
  playbook book
}
"""


def test_a_play_with_states_runs_its_state_machine_under_a_playbook():
    lib = compile_source(STATES)
    run = build_scene(lib.scenes["s"], lib)
    ro = rollout(run, 0, 0.2)
    play = [(s.source, s.target) for s in ro.switches if s.tactic == "play swap"]
    assert play == [("one", "two")]
    restarted = {s.robot for s in ro.switches if s.why == "play state two"}
    assert restarted == {B0, B1}
