"""Where one planner expansion spends its time: restore, tactics (controller.act), step, state(), validity,
snapshot, node insertion, goal check and the search loop, in microseconds per expansion.

    python benchmarks/expansion_breakdown.py [--scene navigate] [--iterations 3000]

Times the pieces of ``Tree.expand`` (the same calls in the same order; "add" includes the node's heuristic
score) on a BK-BGT search with an
unreachable goal and no horizon, on the scenes of benchmarks/scenes.tactic. A script, not a test.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from runtime.planner import BGTPlanner, Budget, Problem  # noqa: E402
from runtime.planner import tree as tree_module  # noqa: E402
from runtime.scene import build_scene  # noqa: E402
from tactic_dsl import compile_condition, compile_paths  # noqa: E402

PIECES = ("restore", "act", "step", "state", "valid", "snap", "add", "goal")


def breakdown(scene: str, iterations: int) -> tuple[float, dict[str, float], int]:
    lib = compile_paths([Path(__file__).parent / "scenes.tactic"]).library
    run = build_scene(lib.scenes[scene], lib)
    p = Problem.from_scene(run, compile_condition("false"), "false", horizon=None)
    w = p.world
    acc = dict.fromkeys(PIECES, 0.0)
    pc = time.perf_counter
    Tree = tree_module.Tree

    def expand(self: tree_module.Tree, i: int) -> tree_module.Expansion:
        t0 = pc()
        rec = self._recent.get(i)
        if rec is not None:
            ws_i, ctrl_i = rec[0], rec[1]
            if not w.holds(ws_i):
                w.restore(self.snap[i])
        else:
            w.restore(self.snap[i])
            ws_i = w.state()
            ctrl_i = self.tactic_states(i)
        t1 = pc()
        watch = self._watch
        watch.rng = self.rng
        watch.used = False
        actions, ctrl, busy, sw = p.controller.act(ws_i, ctrl_i, watch)  # type: ignore[arg-type]
        t2 = pc()
        contacts = w.step(actions, p.dt)
        t3 = pc()
        ws = w.state()
        t4 = pc()
        bad = p.validity.allows(ws_i, ws, contacts)
        t5 = pc()
        self.expansions += 1
        if bad is not None:
            self._refuse(bad)
            if self.children[i] == 0 and not self.stochastic[i]:
                self._first_expansion(i, watch.used)
            return tree_module.Expansion(None, False, False)
        snap = w.snapshot()
        t6 = pc()
        j = self._add(i, ws, snap, ctrl, busy, actions, sw, watch.used)
        t7 = pc()
        goal = p.reached(ws)
        t8 = pc()
        for k, a, b in zip(PIECES, (t0, t1, t2, t3, t4, t5, t6, t7), (t1, t2, t3, t4, t5, t6, t7, t8), strict=True):
            acc[k] += b - a
        return tree_module.Expansion(j, goal, busy)

    original = Tree.expand
    Tree.expand = expand  # type: ignore[method-assign]
    try:
        t0 = pc()
        res = BGTPlanner().solve(p, Budget(iterations=iterations), seed=1)
        total = pc() - t0
    finally:
        Tree.expand = original  # type: ignore[method-assign]
    n = res.stats.iterations
    return total / n * 1e6, {k: v / n * 1e6 for k, v in acc.items()}, n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", action="append", help="scene(s) of benchmarks/scenes.tactic (default: four)")
    ap.add_argument("--iterations", type=int, default=3000)
    args = ap.parse_args()
    for scene in args.scene or ["navigate", "score_vs_keeper", "pass_vs_defenders", "full_6v6"]:
        total, parts, n = breakdown(scene, args.iterations)
        physics = parts["restore"] + parts["step"] + parts["state"] + parts["snap"]
        loop = total - sum(parts.values())
        print(f"{scene}: {total:.1f} us per expansion over {n} expansions")
        for k, v in parts.items():
            print(f"  {k:8s} {v:6.1f} us")
        print(f"  loop     {loop:6.1f} us   (search loop: selection, forced continuation, budget checks)")
        share = 100 * (1 - physics / total)
        print(f"  outside physics (everything but restore, step, state(), snapshot): {share:.0f}%")


if __name__ == "__main__":
    main()
