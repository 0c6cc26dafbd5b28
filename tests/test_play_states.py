"""Role references and plays as state machines (runtime/stp/plays.py): `role(NAME)` resolved after the cost-based
assignment; a play's states switch the roles' tactics, in `tactic sim`, the planner and scene runs alike."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from runtime.rollout import rollout
from runtime.scene import build_scene
from runtime.simulate import same_run
from runtime.stp.plays import RoleAgent, RoleState
from runtime.world.types import RobotId
from tactic_dsl import compile_file, compile_source
from tactic_dsl import model as m

ROOT = Path(__file__).resolve().parent.parent

GIVE_AND_GO = """
tactic passer(receiver: robot = robot(1)) {
  start get
  state get = GetBall() { when has_ball -> aim }
  state aim = TurnWithBall(target = receiver) { when done -> pass }
  state pass = Pass(receiver = receiver) { when done -> passed }
  success state passed
}
tactic catcher(spot: point = (1.5 m, 1 m)) {
  start wait
  state wait = Receive(position = spot) { when has_ball -> held }
  success state held
}
play give_and_go(spot: point = (1.5 m, 1 m)) {
  role giver = passer(receiver = role(taker))
  role taker = catcher(spot = spot)
}
scene s {
  ball at (-0.5 m, 0 m)
  robot 0 at (1.4 m, 0.9 m)
  robot 2 at (-1 m, 0 m)
  play give_and_go()
  duration 6 s
}
"""


def test_a_role_reference_is_the_robot_the_assignment_gave_the_role() -> None:
    """Robot 0 stands on the spot, so it gets the taker's role and the passer (robot 2) passes to robot 0:
    with a hard-coded `robot(1)` it would aim at a robot that is not there."""
    lib = compile_source(GIVE_AND_GO)
    run = build_scene(lib.scenes["s"], lib)
    who = {a.tactic.tactic.name: a.robot for a in run.controller.tactic_agents()}
    assert who == {"passer": RobotId("blue", 2), "catcher": RobotId("blue", 0)}
    giver = next(a for a in run.controller.tactic_agents() if a.tactic.tactic.name == "passer")
    assert giver.tactic.params["receiver"].expr == m.Call(func="robot", args={"id": m.Num(value=0.0)})
    ro = rollout(run, 0, 6.0)
    assert [s.target for s in ro.switches if s.robot == RobotId("blue", 0)][-1] == "held"  # the pass arrived


def test_the_library_pass_and_shoot_play_refers_to_its_shooter_by_role() -> None:
    lib = compile_file(ROOT / "examples" / "pass_and_shoot.scene")
    play = lib.plays["pass_and_shoot"]
    assert all(r.robot is None for r in play.roles)
    run = build_scene(lib.scenes["pass_and_shoot_play"], lib)
    passer = next(a for a in run.controller.tactic_agents() if a.tactic.tactic.name == "passer")
    shooter = next(a for a in run.controller.tactic_agents() if a.tactic.tactic.name == "receiver")
    assert passer.tactic.params["receiver"].expr == m.Call(func="robot", args={"id": m.Num(value=shooter.robot.id)})


TAKE_TURNS = """
tactic fetch() {
  start get
  state get = GetBall() { when has_ball -> hold }
  state hold = Wait(duration = 10 s) { when done -> get }
}
tactic mark(who: robot = self) {
  start near
  state near = GoTo(target = who, speed = 1 m/s) { after 20 s -> near }
}
play take_turns() {
  role first = fetch()
  role second = mark(who = role(first))
  start first_fetches
  state first_fetches {
    when has_ball(role(first)) -> swap
  }
  state swap {
    first = mark(who = role(second))
    second = fetch()
    after 2 s: 0.5 -> first_fetches, 0.5 -> swap
  }
}
scene s {
  ball at (1 m, 0 m)
  robot 0 at (0 m, 0 m)
  robot 1 at (-2 m, 1 m)
  play take_turns()
  duration 8 s
}
"""


def test_play_states_switch_the_roles_tactics() -> None:
    lib = compile_source(TAKE_TURNS)
    play = lib.plays["take_turns"]
    assert play.start == "first_fetches" and [s.name for s in play.states] == ["first_fetches", "swap"]
    assert m.Library.model_validate_json(lib.model_dump_json()) == lib  # `tactic compile` JSON loads back equal
    run = build_scene(lib.scenes["s"], lib)
    agents = run.controller.agents
    assert all(isinstance(a, RoleAgent) for a in agents)
    ro = rollout(run, 0, 4.0)
    plays = [s for s in ro.switches if s.tactic == "play take_turns"]
    assert plays and (plays[0].source, plays[0].target) == ("first_fetches", "swap")
    assert plays[0].why == "has_ball(role(first))"
    t = plays[0].t
    # on entering `swap`, robot 0 (first) starts `mark` and robot 1 (second) starts `fetch`, same frame
    entered = {(s.robot, s.tactic, s.target) for s in ro.switches if s.t == t and s.tactic != "play take_turns"}
    assert entered == {(RobotId("blue", 0), "mark", "near"), (RobotId("blue", 1), "fetch", "get")}
    # the play's state is part of every role's value
    rng = np.random.default_rng(0)
    ws = run.world.state()
    states = run.controller.initial(ws, rng)
    assert all(isinstance(s, RoleState) and s.play == 0 for s in states)


def test_roles_not_named_by_a_state_keep_running() -> None:
    src = TAKE_TURNS.replace("""    first = mark(who = role(second))
    second = fetch()
""", """    second = fetch()
""")
    lib = compile_source(src)
    ro = rollout(build_scene(lib.scenes["s"], lib), 0, 3.0)
    t = next(s.t for s in ro.switches if s.tactic == "play take_turns")
    restarted = {s.robot for s in ro.switches if s.t == t and s.why == "play state swap"}
    assert restarted == {RobotId("blue", 1)}  # robot 0 goes on with `fetch` (its own clause: get -> hold)


def test_a_probabilistic_play_clause_draws_from_the_run_generator() -> None:
    lib = compile_source(TAKE_TURNS)
    sc = lib.scenes["s"]
    a, b = rollout(build_scene(sc, lib), 3, 8.0), rollout(build_scene(sc, lib), 3, 8.0)
    assert same_run(a, b)  # same seed: the same run, bit for bit
    targets = set()
    for seed in range(12):
        ro = rollout(build_scene(sc, lib), seed, 8.0)
        targets |= {s.target for s in ro.switches if s.tactic == "play take_turns" and s.source == "swap"}
    assert targets == {"first_fetches", "swap"}  # both branches of `after 2 s: 0.5 -> ..., 0.5 -> ...`


CHOOSE = """
tactic go_to(spot: point = (0 m, 0 m)) {
  start go
  state go = GoTo(target = spot) { when done -> there }
  success state there
}
play choose() {
  role mover = go_to(spot = (0 m, 0 m))
  start wait
  state wait {
    after 0.2 s: 0.5 -> left, 0.5 -> right
  }
  state left {
    mover = go_to(spot = (-1 m, 1 m))
  }
  state right {
    mover = go_to(spot = (1 m, 1 m))
  }
}
scene s {
  ball at (3 m, -2 m)
  robot 0 at (0 m, 0 m)
  play choose()
  duration 5 s
  goal distance(robot(0), (1 m, 1 m)) < 5 cm
}
"""


def test_the_planner_searches_over_a_play_with_states() -> None:
    """The play's branch is a branch point of the search: the planner finds the runs that go `right` (each seed
    of a plain run goes one way), and the plan names the role's states."""
    from runtime.planner.plan import extract
    from runtime.planner.planners import BGTPlanner
    from runtime.planner.problem import Budget, Problem

    lib = compile_source(CHOOSE)
    problem = Problem.from_scene(build_scene(lib.scenes["s"], lib))
    res = BGTPlanner().solve(problem, Budget(iterations=3000), seed=2)
    assert res.solved and res.goal_node is not None
    assert res.tree.ctrl[res.goal_node][0].play == 2  # the play is in `right`
    plan = extract(problem, res)
    assert plan.solved and {s.commands["blue0"].state for s in plan.steps} >= {"go"}
