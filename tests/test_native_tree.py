"""The native planner tree and search loop (issue 25; native/src/tree/, runtime/planner/native_tree.py) give
the Python planners' results bit for bit: the same nodes (parents, snapshots), plans (paths, actions), stats
and stop reasons for BK-BGT and BK-RRT over the benchmark and example scenes and several seeds; and the
core choice of ``BGTPlanner(core=...)`` and ``tactic plan --core``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from runtime import core
from runtime.planner import BGTPlanner, Budget, Problem, RRTPlanner
from runtime.planner.tree import Tree
from runtime.scene import build_scene
from tactic_dsl import compile_condition, compile_paths

native = core.native_module()
pytestmark = pytest.mark.skipif(native is None or not hasattr(native, "TreeCore"),
                                reason="the native core is not built (scripts/build-native)")
ROOT = Path(__file__).resolve().parent.parent
BENCH = ROOT / "benchmarks"
EXAMPLES = ROOT / "examples"
_LIBS: dict[Path, Any] = {}


def problem(file: Path, scene: str | None = None, goal: str | None = None, horizon: float | None = -1.0) -> Problem:
    lib = _LIBS.get(file)
    if lib is None:
        lib = _LIBS[file] = compile_paths([file]).library
    sc = lib.scenes[scene] if scene else next(iter(lib.scenes.values()))
    run = build_scene(sc, lib)
    if goal is None and sc.goal is not None:
        return Problem.from_scene(run, horizon=horizon)
    return Problem.from_scene(run, compile_condition(goal or "false"), goal or "false", horizon=horizon)


def signature(res: Any) -> tuple[Any, ...]:
    """Everything a user of a Result sees: the tree's nodes, the plan, the statistics, why it stopped."""
    t = res.tree
    n = len(t)
    st = res.stats
    return (res.solved, res.goal_node, res.best_node, res.best_score.hex(), st.iterations, st.nodes, st.rejected,
            st.widen, st.deepen, res.stop, dict(res.rejections), list(t.parent), [t.snap[j] for j in range(n)],
            [t.score[j].hex() for j in range(n)], list(t.chain), list(t.stochastic), list(t.exhausted),
            sorted(t.free_leaves.items), sorted(t.free_internal.items), res.path,
            [t.actions(j) for j in res.path[1:]], [t.ctrl[j] for j in res.path], t.replayed)


def both(make: Any, budget: Budget, seed: int, **kw: Any) -> tuple[Any, Any]:
    """Solve the problem ``make()`` builds with the planner ``kw`` describes, once on each core."""
    out = []
    for c in ("python", "native"):
        planner = (RRTPlanner if kw.get("rrt") else BGTPlanner)(
            core=c, **{k: v for k, v in kw.items() if k != "rrt"})
        res = planner.solve(make(), budget, seed)
        assert type(res.tree).__name__ == ("Tree" if c == "python" else "NativeTree")
        out.append(res)
    return out[0], out[1]


SCENES: list[tuple[Path, str | None]] = [
    (BENCH / "scenes.tactic", s) for s in ("navigate", "score_vs_keeper", "pass_vs_defenders", "full_3v3", "full_6v6")]
SCENES += [(BENCH / "quality.tactic", s) for s in ("pass_lane", "keeper_save", "kickoff", "free_kick_open")]
SCENES += [(EXAMPLES / f"{s}.scene", None) for s in ("attacker", "pass_and_shoot", "restart_free_kick_us")]


@pytest.mark.parametrize("file,scene", SCENES, ids=[s or f.stem for f, s in SCENES])
@pytest.mark.parametrize("planner", ["bgt", "rrt"])
def test_both_cores_grow_the_same_tree(file: Path, scene: str | None, planner: str) -> None:
    for seed in (0, 7):
        a, b = both(lambda: problem(file, scene), Budget(iterations=150), seed, rrt=planner == "rrt")
        assert signature(a) == signature(b), f"seed {seed}"


@given(st.integers(0, 2**32 - 1), st.sampled_from(["navigate", "score_vs_keeper", "pass_vs_defenders"]),
       st.sampled_from(["bgt", "rrt"]), st.integers(1, 120))
@settings(max_examples=12, deadline=None)
def test_any_seed_and_budget_grow_the_same_tree(seed: int, scene: str, planner: str, iterations: int) -> None:
    a, b = both(lambda: problem(BENCH / "scenes.tactic", scene), Budget(iterations=iterations), seed,
                rrt=planner == "rrt")
    assert signature(a) == signature(b)


@pytest.mark.parametrize("options", [dict(continuation="busy", decision_frames=None), dict(mu=0.5),
                                     dict(widening=0.93, decision_frames=10.0)],
                         ids=["zickler", "widen-often", "dense-widening"])
def test_bgt_modes_and_goals(options: dict[str, Any]) -> None:
    for seed in (1, 2, 3):
        a, b = both(lambda: problem(EXAMPLES / "attacker.scene"), Budget(iterations=600), seed, **options)
        assert signature(a) == signature(b)
    assert a.stats.deepen > 0 and (a.stats.widen > 0 or options.get("continuation") == "busy")


def test_node_budget_horizon_and_exhausted_trees() -> None:
    a, b = both(lambda: problem(BENCH / "scenes.tactic", "score_vs_keeper", horizon=1.0), Budget(iterations=5000),
                4)
    assert signature(a) == signature(b) and a.stop.startswith("no node can be extended")
    a, b = both(lambda: problem(BENCH / "scenes.tactic", "navigate"), Budget(iterations=5000, nodes=77), 4)
    assert signature(a) == signature(b) and a.stats.nodes == 77


def test_a_time_budget_on_the_same_clock_stops_at_the_same_expansion() -> None:
    """The time budget is read every 16 expansions on both cores; with a clock that ticks per reading the
    two stop at the same expansion."""
    out = []
    for c in ("python", "native"):
        ticks = iter(np.arange(0.0, 100.0, 0.25))
        res = BGTPlanner(core=c).solve(problem(BENCH / "scenes.tactic", "navigate"),
                                       Budget(iterations=10**6, seconds=5.0), 5,
                                       clock=lambda t=ticks: float(next(t)))  # type: ignore[misc]
        out.append(res)
    assert out[0].stop == "time budget (5 s) spent"
    assert signature(out[0]) == signature(out[1]) and out[0].stats.iterations == 16 * 19


@pytest.mark.parametrize("planner", ["bgt", "rrt"])
def test_a_search_below_a_node_of_an_existing_tree(planner: str) -> None:
    """The closed loop's second search: the same tree, ``root`` a node of it, the best node from ``score_from``."""
    sigs = []
    for c in ("python", "native"):
        p = problem(BENCH / "scenes.tactic", "pass_vs_defenders")
        pl = RRTPlanner(core=c) if planner == "rrt" else BGTPlanner(core=c)
        first = pl.solve(p, Budget(iterations=200), 1)
        root = first.path[len(first.path) // 2]
        n = len(first.tree)
        again = pl.solve(p, Budget(iterations=200), 2, tree=first.tree, root=root, score_from=n)
        below = again.path[again.path.index(root):]
        assert again.tree is first.tree and all(first.tree.descends(j, root) for j in below)
        sigs.append((signature(first)[:11], signature(again)))
    assert sigs[0] == sigs[1]


def test_a_subclass_that_changes_selection_runs_the_python_loop() -> None:
    class Newest(BGTPlanner):
        def select(self, tree: Tree) -> int:
            return max(tree.free_leaves.items, default=-1)

    a = Newest(core="python").solve(problem(BENCH / "scenes.tactic", "navigate"), Budget(iterations=100), 0)
    b = Newest(core="native").solve(problem(BENCH / "scenes.tactic", "navigate"), Budget(iterations=100), 0)
    assert type(b.tree) is Tree and signature(a) == signature(b)


def test_native_storage_per_node() -> None:
    """The native tree stores a 6 v 6 node in ~600 bytes, less than its 861-byte snapshot (differences to the
    extrapolation of the parent's snapshot, arena.rs), so 50,000 nodes fit the 40 MiB of issue 25; every
    snapshot reads back."""
    p = problem(BENCH / "scenes.tactic", "full_6v6", horizon=None)
    res = BGTPlanner(core="native").solve(p, Budget(iterations=1500), 0)
    tree: Any = res.tree
    n, snap = len(tree), tree.core.snap_len
    per_node = (tree.nbytes() - tree.core.chunk_bytes) / n  # the arena's last chunk is allocated whole
    assert n == 1501 and snap == 861 and per_node < 0.8 * snap
    assert 50_000 * per_node + tree.core.chunk_bytes < 40 * 2**20
    for j in range(0, n, 37):  # against the world's own snapshot of the state it reads back to
        p.world.restore(tree.snap[j])
        assert p.world.snapshot() == tree.snap[j] and p.world.state() == tree.ws[j]


def _deep_bytes(objs: Any) -> int:
    """Bytes of the objects and of everything they hold, each object once (sys.getsizeof: a NativeStates
    reports its native states too)."""
    import sys

    seen: set[int] = set()
    stack, total = list(objs), 0
    while stack:
        o = stack.pop()
        if id(o) in seen or o is None or isinstance(o, (bool, type)):
            continue
        seen.add(id(o))
        total += sys.getsizeof(o)
        if isinstance(o, dict):
            stack.extend(o.values())
        elif isinstance(o, (list, tuple)):
            stack.extend(o)
        elif hasattr(o, "__dict__"):
            stack.append(o.__dict__)
        elif hasattr(o, "__slots__"):
            stack.extend(getattr(o, s) for s in o.__slots__ if hasattr(o, s))
    return total


def test_kept_records_stay_native_until_read(monkeypatch: pytest.MonkeyPatch) -> None:
    """A native solve hands the tactic states the tree keeps (draws, selectable nodes, checkpoints), the
    actions of edges that drew and the edges' state switches back natively, and the tree makes them Python's
    only when read: on 6 v 6 under half the bytes of the Python objects (issue 25's 50,000-node memory row),
    the same values when read."""
    runs = []
    for c in ("native", "python"):
        monkeypatch.setenv(core.ENV, c)  # each core's world (the suite's run may be on either)
        p = problem(BENCH / "scenes.tactic", "full_6v6", horizon=None)
        res = BGTPlanner(core=c).solve(p, Budget(iterations=3000), 0)
        assert c == "python" or res.stats.propagator == "native"
        runs.append(res.tree)
    nat, py = runs
    kept = sorted(j for j in nat._ctrl if j)
    assert kept == sorted(j for j in py._ctrl if j) and len(kept) > 20
    raw = [dict.__getitem__(nat._ctrl, j) for j in kept]
    assert {type(v).__name__ for v in raw} == {"NativeStates"}
    native_bytes = _deep_bytes(raw) / len(kept)
    python_bytes = _deep_bytes([py._ctrl[j] for j in kept]) / len(kept)
    assert native_bytes < python_bytes / 2, (native_bytes, python_bytes)
    assert [nat.ctrl[j] for j in kept] == [py.ctrl[j] for j in kept]
    old = [j for j in kept if j not in nat._recent]  # (the newest nodes' states are read from their records)
    assert old and all(type(dict.__getitem__(nat._ctrl, j)) is tuple for j in old)  # read: Python's from then on
    drew = sorted(nat._act)  # the actions of the edges that drew: natively too, the same when read
    assert drew == sorted(py._act) and drew
    assert {type(dict.__getitem__(nat._act, j)).__name__ for j in drew} == {"ActionRow"}
    assert _deep_bytes([dict.__getitem__(nat._act, j) for j in drew]) < _deep_bytes([py._act[j] for j in drew]) / 2
    assert [nat.action[j] for j in drew] == [py.action[j] for j in drew]
    switched = sorted(nat._switch)  # the edges' state switches: natively, the same Switches when read
    assert switched == sorted(py._switch) and switched
    assert {type(dict.__getitem__(nat._switch, j)).__name__ for j in switched} == {"SwitchRow"}
    assert [nat.switches[j] for j in range(len(nat))] == [py.switches[j] for j in range(len(py))]


def test_columns_and_sets_behave_like_the_python_trees() -> None:
    from runtime.planner.native_tree import NativeTree

    p = problem(BENCH / "scenes.tactic", "navigate")
    tree = NativeTree(p, np.random.default_rng(0))
    ex = tree.expand(0)
    assert ex.node == 1 and len(tree) == 2 and list(tree.parent) == [-1, 0] and tree.parent[-1] == 0
    with pytest.raises(IndexError, match="node 5 not in a tree of 2 nodes"):
        tree.depth[5]
    tree.exhausted[1] = True
    assert tree.exhausted[1] == 1 and not tree.continues(1)
    with pytest.raises(ValueError, match="snapshot of 3 bytes"):
        tree.core.add(0, b"abc", False, False, False, 0.0)
    tree.free_leaves.add(1)
    assert 1 in tree.free_leaves and tree.free_leaves.pos == {1: 0} and len(tree.free_internal) == 0
    assert tree.free_leaves.choice(np.random.default_rng(0)) == 1


def test_tactic_plan_core_option(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                 monkeypatch: pytest.MonkeyPatch) -> None:
    """`tactic plan --core python|native` (the global option, $TACTIC_CORE): the same plan and summary."""
    from tactic_dsl.cli import main

    monkeypatch.setenv(core.ENV, "auto")  # main sets it from --core; restored after the test
    scene = str(EXAMPLES / "attacker.scene")
    plans = []
    for c, before in (("python", False), ("native", True)):  # --core after the command, and before it
        out = tmp_path / f"{c}.json"
        rest = [scene, "-q", "--iterations", "300", "--no-replay", "--format", "json", "-o", str(out)]
        argv = ["--core", c, "plan", *rest] if before else ["plan", *rest, "--core", c]
        assert main(argv) in (0, 1)
        assert BGTPlanner().core == c
        summary = json.loads(capsys.readouterr().out)
        plan = json.loads(out.read_text())
        for d in (summary, plan, plan.get("stats", {})):
            for k in ("elapsed", "time", "expansions_per_second"):
                d.pop(k, None)  # CPU time: not comparable
        plans.append((plan, summary))
    assert plans[0] == plans[1]
    monkeypatch.setattr(core, "_native", None)
    monkeypatch.setattr(core, "_tried", True)
    monkeypatch.setattr(core, "_why", "no module named runtime._native")
    assert main(["plan", scene, "-q", "--iterations", "10", "--core", "native"]) == 2
    err = capsys.readouterr().err
    assert "the native core is not usable" in err and "--core python" in err
    with pytest.raises(core.CoreError, match="not usable"):
        BGTPlanner(core="native")


def test_replays_on_the_native_tree_equal_the_kept_records() -> None:
    """The native tree keeps tactic states and actions where the Python tree does: replaying the others gives
    what a tree that keeps everything holds, and what the Python tree gives."""
    from runtime.planner.native_tree import NativeTree

    trees = []
    for cls, keep in ((NativeTree, False), (NativeTree, True), (Tree, False)):
        p = problem(BENCH / "scenes.tactic", "pass_vs_defenders", goal="false", horizon=8.0)
        tree = cls(p, np.random.default_rng(2), keep_all=keep)
        BGTPlanner(core="native" if cls is NativeTree else "python").solve(p, Budget(iterations=1600), 2, tree=tree)
        trees.append(tree)
    lean, full, py = trees
    assert len(lean) == len(full) == len(py) > 1200 and len(lean._ctrl) == len(py._ctrl) < len(lean) / 4
    for j in range(len(full)):
        assert lean.ws[j] == full.ws[j] == py.ws[j]
        assert lean.ctrl[j] == full.ctrl[j] == py.ctrl[j], j
        assert lean.action[j] == full.action[j] == py.action[j], j
    assert lean.replayed == py.replayed > 100 and full.replayed == 0


def test_the_python_loop_over_a_native_tree_and_grafted_steps() -> None:
    """A native tree behaves as the Python one under the Python loop (its columns and sets are views), and a
    sent step grafts the same child (the live loop's first node)."""
    from runtime.planner.native_tree import NativeTree

    sigs = []
    for cls in (Tree, NativeTree):
        p = problem(EXAMPLES / "attacker.scene")
        tree = cls(p, np.random.default_rng(1))
        ctrl = tree.tactic_states(0)
        acts = p.controller.act(tree.ws[0], ctrl, np.random.default_rng(2))[0]
        g = tree.graft_sent(0, {rid: a for rid, a in acts.items() if rid in p.ours}, ctrl)
        assert g == 1 and tree.selectable(g)
        res = BGTPlanner(core="python").solve(p, Budget(iterations=300), 3, tree=tree, root=g, score_from=2)
        sigs.append(signature(res))
    assert sigs[0] == sigs[1]
    planner = BGTPlanner(core="native")
    p = problem(EXAMPLES / "attacker.scene")
    tree = planner.new_tree(p, np.random.default_rng(1))
    assert isinstance(tree, NativeTree) and isinstance(BGTPlanner(core="python").new_tree(p, np.random.default_rng(1)),
                                                       Tree)


def test_an_error_in_an_expansion_comes_out_of_the_native_loop_as_raised() -> None:
    """A tactic's error inside the native loop reaches the caller as the Python exception it was (tactic plan
    turns an EvaluationError into a diagnostic), and the tree stays usable."""
    from runtime.planner.native_tree import NativeTree
    from runtime.stp.closures import EvaluationError

    p = problem(BENCH / "scenes.tactic", "navigate")
    tree = NativeTree(p, np.random.default_rng(0))
    calls = []
    expand = tree.expand

    def failing(i: int) -> Any:
        calls.append(i)
        if len(calls) == 5:
            raise EvaluationError("distance(me, nobody): no robot `nobody`")
        return expand(i)

    tree.expand = failing  # type: ignore[method-assign]
    with pytest.raises(EvaluationError, match="no robot `nobody`"):
        BGTPlanner(core="native").solve(p, Budget(iterations=100), 0, tree=tree)
    assert len(tree) == 5 and tree.path(4) == [0, 1, 2, 3, 4]
    tree.expand = expand  # type: ignore[method-assign]
    tree.resume(4)  # the chain the error cut short (as after a budget's end)
    res = BGTPlanner(core="native").solve(p, Budget(iterations=10), 1, tree=tree)
    assert res.stats.iterations == 10 and len(tree) == 15


def test_core_before_the_command_in_a_fresh_process(tmp_path: Path) -> None:
    """`tactic --core native plan ...`: the option's value is not taken for the command's name (the command's
    module is imported only when named)."""
    import os
    import subprocess
    import sys

    env = dict(os.environ, PYTHONPATH=str(ROOT))
    r = subprocess.run([sys.executable, "-m", "tactic_dsl", "--core", "native", "plan",
                        str(EXAMPLES / "attacker.scene"), "-q", "--iterations", "20", "--no-replay",
                        "-o", str(tmp_path / "p.json")],
                       capture_output=True, text=True, env=env, cwd=tmp_path)
    assert r.returncode in (0, 1), r.stderr
    assert json.loads((tmp_path / "p.json").read_text())["stats"]["iterations"] == 20
