"""BK-BGT's progressive widening at decision nodes (``BGTPlanner(decision_frames=K)``, the default K = 50): a
sampled decision is re-sampled once about K frames below it are explored, instead of being followed to the
horizon; a deterministic branch drawn again is dropped."""

from __future__ import annotations

from pathlib import Path

import pytest

from runtime.core import native_module
from runtime.planner import BGTPlanner, Budget, Problem
from runtime.planner.planners import WIDENING_EXPONENT
from runtime.scene import build_scene
from tactic_dsl.compiler import compile_paths

ROOT = Path(__file__).resolve().parent.parent
BENCH = compile_paths([ROOT / "benchmarks" / "scenes.tactic"]).library


def ZICKLER() -> BGTPlanner:  # noqa: N802 - the plain rule, as a planner factory
    """Zickler's plain mu rule with forced continuation while busy (the project's BK-BGT before)."""
    return BGTPlanner(continuation="busy", decision_frames=None)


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
    with n frames below it gets 1 + (n / 50) ** WIDENING_EXPONENT children (1 + sqrt(n / 50) by default), and
    never falls more than one widening behind that allowance."""
    plain = ZICKLER().solve(problem("score_vs_keeper"), Budget(iterations=400), seed=seed)
    if not plain.solved:
        assert plain.tree.children[first_decision(plain.tree)] == 1
    res = BGTPlanner().solve(problem("score_vs_keeper"), Budget(iterations=400), seed=seed)
    tree = res.tree
    d = first_decision(tree)
    assert tree.depth[d] == 77
    n = frames_below(tree, d)
    allowed = 1 + int((n / 50) ** WIDENING_EXPONENT)
    assert tree.children[d] >= allowed - 1
    if not res.solved:
        assert tree.children[d] >= 3 and n / tree.children[d] < 120


def test_decisions_that_come_often_keep_deep_rollouts():
    """navigate decides every ~31 frames (a GoTo cut at 0.5 s): no decision gets 50 frames below it before
    the next one, so the mode searches as the plain rule does and reaches the goal in the same tree."""
    a = ZICKLER().solve(problem("navigate"), Budget(iterations=5000), seed=1)
    b = BGTPlanner().solve(problem("navigate"), Budget(iterations=5000), seed=1)
    assert a.solved and b.solved
    assert b.stats.iterations <= 2 * a.stats.iterations


@pytest.mark.parametrize("core", ["python", "native"])
def test_the_tree_index_follows_a_tree_grown_across_solves(core):
    """The anytime loop solves again on the same tree: the per-decision frame counts cover every node."""
    if core == "native" and native_module() is None:
        pytest.skip("the native core is not built")
    p = problem("score_vs_keeper")
    planner = BGTPlanner(core=core)
    first = planner.solve(p, Budget(iterations=120), seed=5)
    again = planner.solve(p, Budget(iterations=120), seed=6, tree=first.tree)
    tree = again.tree
    d = first_decision(tree)
    if core == "python":
        assert len(planner._zone) == len(tree)
        assert planner._below[d] == frames_below(tree, d)
    else:  # the native tree keeps the index (its decision per node, frames below each decision)
        assert tree.core.widening_of(d)[1] == frames_below(tree, d)
        for j in range(1, len(tree)):  # each node's decision: its nearest ancestor whose expansion drew
            k = tree.parent[j]
            while k >= 0 and not tree.stochastic[k]:
                k = tree.parent[k]
            assert tree.core.widening_of(j)[0] == k


def test_a_deterministic_branch_drawn_again_is_dropped():
    """score_vs_keeper has no teammate: the attacker's 0.2 branch toward one is the same every time it is
    drawn. Its first draw stays in the tree; later draws are dropped (and never selected), so no two kept
    children of a decision are the same state."""
    planner = BGTPlanner()
    tree = planner.solve(problem("score_vs_keeper"), Budget(iterations=1500), seed=43).tree
    assert planner.duplicates >= 1
    d = first_decision(tree)
    kept = [j for j in range(len(tree)) if tree.parent[j] == d and not (tree.exhausted[j] and tree.children[j] == 0)]
    dropped = [j for j in range(len(tree)) if tree.parent[j] == d and j not in kept]
    assert len(dropped) == planner.duplicates and not any(tree.selectable(j) for j in dropped)
    states = [(tree.snap[j], repr(tree.ctrl[j])) for j in kept]
    assert len(set(states)) == len(states)
    assert all((tree.snap[j], repr(tree.ctrl[j])) in states for j in dropped)


def test_decision_frames_must_be_positive():
    with pytest.raises(ValueError, match="decision_frames"):
        BGTPlanner(decision_frames=0)
