"""BK-BGT's progressive widening at decision nodes (``BGTPlanner(decision_frames=K)``): a sampled decision
is re-sampled once about K frames below it are explored, instead of being followed to the horizon."""

from __future__ import annotations

from pathlib import Path

import pytest

from runtime.planner import BGTPlanner, Budget, Problem
from runtime.scene import build_scene
from tactic_dsl.compiler import compile_paths

ROOT = Path(__file__).resolve().parent.parent
BENCH = compile_paths([ROOT / "benchmarks" / "scenes.tactic"]).library


def problem(scene: str) -> Problem:
    return Problem.from_scene(build_scene(BENCH.scenes[scene], BENCH))


def first_decision(tree) -> int:
    return next(j for j in range(len(tree)) if tree.stochastic[j])


def frames_below(tree, d: int) -> int:
    """Nodes below decision d before the next decision (the frames its sampled outcomes were followed)."""
    n = 0
    for j in range(d + 1, len(tree)):
        k = tree.parent[j]
        while k != d and not tree.stochastic[k]:
            k = tree.parent[k]
        n += k == d
    return n


@pytest.mark.parametrize("seed", [2, 3, 4])
def test_the_aim_is_resampled_every_few_dozen_frames(seed):
    """On score_vs_keeper the attacker's aim (drawn at frame 77) is the first decision. The plain mu rule
    follows the first aim's branch on (one child at 400 expansions); with decision_frames=50 the decision
    gets another child each time about 50 more frames below it are explored, and never falls more than one
    widening behind that allowance."""
    plain = BGTPlanner().solve(problem("score_vs_keeper"), Budget(iterations=400), seed=seed)
    if not plain.solved:
        assert plain.tree.children[first_decision(plain.tree)] == 1
    res = BGTPlanner(decision_frames=50).solve(problem("score_vs_keeper"), Budget(iterations=400), seed=seed)
    tree = res.tree
    d = first_decision(tree)
    assert tree.depth[d] == 77
    n = frames_below(tree, d)
    allowed = 1 + int((n / 50) ** 0.85)
    assert tree.children[d] >= allowed - 1
    if not res.solved:
        assert tree.children[d] >= 3 and n / tree.children[d] < 120


def test_decisions_that_come_often_keep_deep_rollouts():
    """navigate decides every ~31 frames (a GoTo cut at 0.5 s): no decision gets 50 frames below it before
    the next one, so the mode searches as the plain rule does and reaches the goal in the same tree."""
    a = BGTPlanner().solve(problem("navigate"), Budget(iterations=5000), seed=1)
    b = BGTPlanner(decision_frames=50).solve(problem("navigate"), Budget(iterations=5000), seed=1)
    assert a.solved and b.solved
    assert b.stats.iterations <= 2 * a.stats.iterations


def test_the_tree_index_follows_a_tree_grown_across_solves():
    """The anytime loop solves again on the same tree: the per-decision frame counts cover every node."""
    p = problem("score_vs_keeper")
    planner = BGTPlanner(decision_frames=50)
    first = planner.solve(p, Budget(iterations=120), seed=5)
    again = planner.solve(p, Budget(iterations=120), seed=6, tree=first.tree)
    tree = again.tree
    assert len(planner._zone) == len(tree)
    d = first_decision(tree)
    assert planner._below[d] == frames_below(tree, d)


def test_decision_frames_must_be_positive():
    with pytest.raises(ValueError, match="decision_frames"):
        BGTPlanner(decision_frames=0)
