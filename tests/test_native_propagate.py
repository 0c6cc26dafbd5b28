"""The native propagator (issue 25; native/src/tree/propagate.rs, runtime/planner/native_tree.py): a solve whose
every expansion runs in Rust (restore, native tactics, step, validity, heuristic, goal) gives the Python core's
results bit for bit - the same nodes, plans (paths, actions, tactic states), stats, refusals and replays - for
BK-BGT and BK-RRT over the benchmark and example scenes and several seeds; and it is chosen only when the whole
problem is native, with the reason on ``Result.stats.propagator`` otherwise."""

from __future__ import annotations

from typing import Any

import pytest
from test_native_tree import BENCH, EXAMPLES, both, problem, signature

from runtime import core
from runtime.planner import BGTPlanner, Budget, RRTPlanner
from runtime.planner.problem import Rules

native = core.native_module()
pytestmark = pytest.mark.skipif(native is None or not hasattr(native, "solve_propagate"),
                                reason="the native core is not built (scripts/build-native)")



@pytest.fixture(autouse=True)
def _native_worlds(monkeypatch: pytest.MonkeyPatch) -> None:
    """The scenes' worlds and controllers on the native core (the comparisons name the planner's core), also in
    the suite's run with TACTIC_CORE=python."""
    monkeypatch.setenv(core.ENV, "native")


SCENES = [(BENCH / "scenes.tactic", s) for s in ("navigate", "score_vs_keeper", "pass_vs_defenders", "full_3v3",
                                                 "full_6v6")]
SCENES += [(EXAMPLES / "attacker.scene", None), (EXAMPLES / "pass_and_shoot.scene", None)]


@pytest.mark.parametrize("file,scene", SCENES, ids=[s or f.stem for f, s in SCENES])
@pytest.mark.parametrize("planner", ["bgt", "rrt"])
def test_native_expansions_grow_the_python_tree(file: Any, scene: str | None, planner: str) -> None:
    for seed in (0, 7, 11):
        a, b = both(lambda: problem(file, scene), Budget(iterations=200), seed, rrt=planner == "rrt")
        assert b.stats.propagator == "native", b.stats.propagator
        assert a.stats.propagator == ""
        assert signature(a) == signature(b), f"seed {seed}"


@pytest.mark.parametrize("options", [dict(continuation="busy", decision_frames=None), dict(mu=0.5),
                                     dict(widening=0.93, decision_frames=10.0)],
                         ids=["zickler", "widen-often", "dense-widening"])
def test_bgt_modes_widening_and_duplicates(options: dict[str, Any]) -> None:
    for seed in (1, 2):
        a, b = both(lambda: problem(EXAMPLES / "attacker.scene"), Budget(iterations=500), seed, **options)
        assert b.stats.propagator == "native" and signature(a) == signature(b)


def test_goals_of_every_heuristic_form_and_refusals() -> None:
    """and/or/not, comparisons, ball_in, inside, has_ball and a plain condition in the goal; a horizon that
    exhausts the tree; strict validity rules that refuse children (walls, defense areas, collisions)."""
    goals = ["ball_in(opponent_goal()) or (x(ball()) > 2.0 m and not has_ball(self))",
             "inside(self, opponent_defense_area()) and distance(ball(), self) < 0.3 m",
             "has_ball(self) or ball_speed() >= 4.0 m/s"]
    for g in goals:
        for seed in (3, 5):
            a, b = both(lambda g=g: problem(BENCH / "scenes.tactic", "pass_vs_defenders", goal=g),
                        Budget(iterations=250), seed)
            assert b.stats.propagator == "native" and signature(a) == signature(b), (g, seed)
    a, b = both(lambda: problem(BENCH / "scenes.tactic", "score_vs_keeper", horizon=1.0), Budget(iterations=3000), 4)
    assert signature(a) == signature(b) and a.stop.startswith("no node can be extended")

    def strict() -> Any:
        p = problem(BENCH / "scenes.tactic", "full_6v6")
        p.validity.rules = Rules(max_collision_speed=0.05, opponent_defense_area=True)
        p.validity.__post_init__()
        return p

    a, b = both(strict, Budget(iterations=300), 9)
    assert b.stats.propagator == "native" and signature(a) == signature(b)
    assert a.stats.rejected > 0 and a.tree.refused == b.tree.refused


def test_a_search_below_a_node_of_an_existing_tree() -> None:
    for planner in (BGTPlanner, RRTPlanner):
        sigs = []
        for c in ("python", "native"):
            p = problem(BENCH / "scenes.tactic", "pass_vs_defenders")
            pl = planner(core=c)
            first = pl.solve(p, Budget(iterations=200), 1)
            root = first.path[len(first.path) // 2]
            n = len(first.tree)
            again = pl.solve(p, Budget(iterations=200), 2, tree=first.tree, root=root, score_from=n)
            sigs.append((signature(first)[:22], signature(again)[:22]))
        assert sigs[0] == sigs[1]


def test_python_expansions_and_why_when_not_all_native() -> None:
    """A tree listener needs each node in Python: the tree's own expand runs, and the stats say why."""
    p = problem(BENCH / "scenes.tactic", "navigate")
    seen: list[int] = []
    pl = BGTPlanner(core="native")
    import numpy as np

    from runtime.planner.native_tree import NativeTree

    tree = NativeTree(p, np.random.default_rng(0))
    tree.listeners.append(seen.append)
    res = pl.solve(p, Budget(iterations=50), 0, tree=tree)
    assert res.stats.propagator.startswith("python: the tree has listeners") and len(seen) == len(tree) - 1



@pytest.mark.parametrize("state", ["stop", "halt", "direct_free_them", "ball_placement_them", "prepare_kickoff_them",
                                   "kickoff_us", "penalty_them"])
def test_the_game_states_rules_refuse_the_same_children(state: str) -> None:
    """Outside open play the validity checks the game's rules (rules.py ``violations``) natively: the same
    refusals (ball distance under the opponent's free kick and placement), trees and plans."""
    from runtime.game.state import GameSituation, GameState

    def make() -> Any:
        p = problem(BENCH / "scenes.tactic", "full_6v6")
        p.world.set_game(GameSituation(state=GameState(state), placement_target=(0.5, 0.5)))
        p.set_start()
        return p

    refused = 0
    for seed in (0, 3):
        a, b = both(make, Budget(iterations=200), seed)
        assert b.stats.propagator == "native" and signature(a) == signature(b), seed
        assert a.tree.refused == b.tree.refused
        refused += a.stats.rejected
    if state in ("direct_free_them", "ball_placement_them"):
        assert refused > 0  # the ball-distance rule really refused children here


@pytest.mark.parametrize("options", [dict(widening=0.93, decision_frames=10.0), {}], ids=["dense-widening", "default"])
def test_long_solves_past_the_recent_records(options: dict[str, Any]) -> None:
    """3,000 expansions (past the Python tree's 1,024 recent records, with duplicate checks of old siblings and
    nodes whose states were freed natively): the same tree, plan, actions and tactic states. Only the count of
    Python replays differs: the Python core replays old nodes during the search, the native one keeps their
    states natively and replays none there."""
    for seed in (1, 2):
        a, b = both(lambda: problem(EXAMPLES / "attacker.scene", goal="false", horizon=None),
                    Budget(iterations=3000), seed, **options)
        assert b.stats.propagator == "native" and len(b.tree) > 2000
        assert signature(a)[:-1] == signature(b)[:-1], seed
