"""The native core against the Python core (issue 25), in one process: per world step, in microseconds.

    python benchmarks/native_core.py [--scene full_6v6] [--frames 300] [--repeat 3]

For each scene of benchmarks/scenes.tactic (default full_6v6 and full_11v11) it records a trace of the scene's
own play (its controller's actions, frame after frame, on the Python core) and times, over the trace's
snapshots:

* ``chipmunk``: ``substeps`` bare ``cpSpaceStep`` calls (Chipmunk's own C code, the floor of a step);
* ``bare``: ``SimWorld.bare_step`` (the canonical reset, the forces and the Chipmunk steps);
* ``step+state``: ``step(actions, dt)`` then ``state()``, the world's part of one planner expansion,
  on each core, and snapshot / restore;

and prints the ratios against the Python core measured in the same run, and Chipmunk's share of the native
step; then the tactics' rows: ``Controller.act`` on each core, per robot, and one expansion (restore, act,
step) against ``NativeController.expand``. A script, not a test (n5 adds the tree's rows).

The planner rows (``--planner-iterations``, default 2000): a BK-BGT search with an unreachable goal on each
planner core (the world and tactics on $TACTIC_CORE's), the search loop (selection, continuation, budget)
and the node insertion (``add``: the heuristic ``score`` and the bookkeeping, ``add-score``) in CPU us per
expansion, the fastest of ``--repeat``; and ``--memory-nodes N`` grows one N-node tree per core and reports
its bytes per node (the native tree's storage plus what tracemalloc sees of the Python side; the Python tree:
tracemalloc alone).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from runtime.planner import BGTPlanner, Budget, Problem  # noqa: E402
from runtime.planner.native_tree import NativeTree  # noqa: E402
from runtime.planner.tree import Tree  # noqa: E402
from runtime.scene import build_scene  # noqa: E402
from runtime.world.physics import SimWorld  # noqa: E402
from tactic_dsl import compile_condition, compile_paths  # noqa: E402

DT = 1 / 60


def scene_world(lib: Any, scene: str, core: str) -> tuple[SimWorld, Any]:
    """The scene's world on ``core`` (build_scene takes the core from $TACTIC_CORE) and its run."""
    old = os.environ.get("TACTIC_CORE")
    os.environ["TACTIC_CORE"] = core
    try:
        run = build_scene(lib.scenes[scene], lib)
    finally:
        if old is None:
            del os.environ["TACTIC_CORE"]
        else:
            os.environ["TACTIC_CORE"] = old
    assert run.world.core == core, f"asked for the {core} core, got {run.world.core}"
    return run.world, run


def trace(run: Any, frames: int) -> list[tuple[bytes, Any]]:
    """(snapshot, actions) per frame of the scene's play: what a planner expansion restores and steps."""
    w = run.world
    ctrl = run.controller
    rng = np.random.default_rng(1)
    cstate = ctrl.initial(w.state(), rng)
    out = []
    for _ in range(frames):
        ws = w.state()
        snap = w.snapshot()
        actions, cstate = ctrl.act(ws, cstate, rng)[:2]
        out.append((snap, [actions.get(rid) for rid in w.robot_ids]))  # in robot_ids order, as the planner's
        w.step(actions, DT)
    return out


def per_call(fn: Callable[[bytes, Any], None], world: SimWorld, tr: list[tuple[bytes, Any]], repeat: int) -> float:
    """Microseconds per call of ``fn`` over the trace (the restore before it untimed): each frame's fastest of
    ``repeat`` runs, averaged (the machine is shared: the minimum drops the runs another process interrupted)."""
    pc = time.perf_counter
    best = [float("inf")] * len(tr)
    for _ in range(repeat):
        for i, (snap, acts) in enumerate(tr):
            world.restore(snap)
            t0 = pc()
            fn(snap, acts)
            t = pc() - t0
            if t < best[i]:
                best[i] = t
    return sum(best) / len(tr) * 1e6


def bench(lib: Any, scene: str, frames: int, repeat: int) -> None:
    py, run = scene_world(lib, scene, "python")
    nat, _ = scene_world(lib, scene, "native")
    tr = trace(run, frames)
    # the recorded snapshots restore into both cores; sanity: the same step on both
    for snap, acts in tr[:: max(1, len(tr) // 20)]:
        py.restore(snap)
        nat.restore(snap)
        assert py.step(acts, DT) == nat.step(acts, DT) and py.snapshot() == nat.snapshot(), "cores differ"
    rows: dict[str, tuple[float, float]] = {}

    def both(name: str, make: Callable[[SimWorld], Callable[[bytes, Any], None]]) -> None:
        rows[name] = (per_call(make(py), py, tr, repeat), per_call(make(nat), nat, tr, repeat))

    def step_state(w: SimWorld) -> Callable[[bytes, Any], None]:
        def f(_s: bytes, acts: Any) -> None:
            w.step(acts, DT)
            w.state()
        return f

    both("step+state", step_state)
    both("step", lambda w: lambda _s, a: (w.step(a, DT), None)[1])
    both("snapshot", lambda w: lambda _s, _a: (w.snapshot(), None)[1])
    both("restore", lambda w: lambda s, _a: w.restore(s))
    both("bare_step", lambda w: lambda _s, _a: w.bare_step(DT))
    chip = per_call(lambda _s, _a: nat._nw.chipmunk_steps(DT), nat, tr, repeat)  # type: ignore[attr-defined]
    n = len(py.robot_ids)
    print(f"{scene}: {n} robots, {py.substeps} substeps, {len(tr)} recorded frames "
          f"(us per call, fastest of {repeat} per frame)")
    print(f"  {'':12s} {'python':>9s} {'native':>9s} {'speed-up':>9s}")
    for name, (a, b) in rows.items():
        print(f"  {name:12s} {a:9.2f} {b:9.2f} {a / b:8.1f}x")
    ss = rows["step+state"][1]
    print(f"  {'chipmunk':12s} {'':9s} {chip:9.2f}   (cpSpaceStep x {py.substeps}: the floor)")
    bare = rows["bare_step"][1]
    print(f"  Chipmunk + pymunk C (bare_step: reset, forces, steps) share of the native step+state: "
          f"{100 * bare / ss:.0f}%")
    print(f"  Chipmunk's share of the step+state: python {100 * chip / rows['step+state'][0]:.0f}%, "
          f"native {100 * chip / ss:.0f}%")
    print(f"  step+state+snapshot+restore: python {sum(rows[k][0] for k in ('step+state', 'snapshot', 'restore')):.1f}"
          f" us, native {sum(rows[k][1] for k in ('step+state', 'snapshot', 'restore')):.1f} us")


def planner_problem(lib: Any, scene: str) -> Problem:
    """The scene with a goal no node reaches and no horizon: every expansion of the budget is made."""
    return Problem.from_scene(build_scene(lib.scenes[scene], lib), compile_condition("false"), "false", horizon=None)


def planner_rows(lib: Any, scene: str, iterations: int, repeat: int) -> None:
    """The search loop's and the node insertion's us per expansion on both planner cores (same tree), in CPU
    time (the machine is shared: wall time counts the other processes)."""
    pc = time.process_time
    acc = {"expand": 0.0, "add": 0.0, "score": 0.0}
    expand, add_py, add_nat, score_at = Tree.expand, Tree._add, NativeTree._add, Problem.score_at

    def timed(fn: Callable[..., Any], key: str) -> Callable[..., Any]:
        def f(*a: Any) -> Any:
            t0 = pc()
            r = fn(*a)
            acc[key] += pc() - t0
            return r
        return f

    rows: dict[str, dict[str, float]] = {}
    nodes = {}
    Tree.expand, Tree._add, NativeTree._add, Problem.score_at = (  # type: ignore[method-assign]
        timed(expand, "expand"), timed(add_py, "add"), timed(add_nat, "add"), timed(score_at, "score"))
    try:
        for core in ("python", "native"):
            best: dict[str, float] = {}
            for _ in range(repeat):
                p = planner_problem(lib, scene)
                acc["expand"] = acc["add"] = acc["score"] = 0.0
                res = BGTPlanner(core=core).solve(p, Budget(iterations=iterations), seed=1, clock=pc)
                total = res.stats.elapsed  # from the loop's start (the tactics compiled, the root made)
                n = res.stats.iterations
                got = {"loop": (total - acc["expand"]) / n * 1e6, "add": acc["add"] / n * 1e6,
                       "score": acc["score"] / n * 1e6, "expansion": total / n * 1e6}
                got["add-score"] = got["add"] - got["score"]
                got["loop+add"] = got["loop"] + got["add"]
                for k, v in got.items():
                    best[k] = min(best.get(k, v), v)
                nodes[core] = (len(res.tree), [res.tree.snap[j] for j in range(0, len(res.tree), 97)],
                               res.best_node)
            rows[core] = best
    finally:
        Tree.expand, Tree._add, NativeTree._add, Problem.score_at = (  # type: ignore[method-assign]
            expand, add_py, add_nat, score_at)
    assert nodes["python"] == nodes["native"], "the planner cores grew different trees"
    print(f"  planner (BK-BGT, {iterations} expansions, us per expansion, fastest of {repeat}):")
    print(f"  {'':12s} {'python':>9s} {'native':>9s} {'speed-up':>9s}")
    for k in ("loop", "add", "score", "add-score", "loop+add", "expansion"):
        a, b = rows["python"][k], rows["native"][k]
        ratio = f"{a / b:8.1f}x" if b > 0 else "       -"  # 0: inside the native propagator, not timed apart
        print(f"  {k:12s} {a:9.2f} {b:9.2f} {ratio}")


def memory_rows(lib: Any, scene: str, n_nodes: int) -> None:
    """Bytes per node of an ``n_nodes`` tree on each planner core."""
    import tracemalloc

    for core in ("python", "native"):
        p = planner_problem(lib, scene)
        planner = BGTPlanner(core=core)
        tracemalloc.start()
        base = tracemalloc.get_traced_memory()[0]
        res = planner.solve(p, Budget(iterations=10 * n_nodes, nodes=n_nodes), seed=1)
        py_side = tracemalloc.get_traced_memory()[0] - base
        tracemalloc.stop()
        tree = res.tree
        native = tree.nbytes() if isinstance(tree, NativeTree) else 0
        n = len(tree)
        total = py_side + native
        print(f"  memory {core:6s}: {n} nodes, {total / 2**20:6.1f} MiB, {total / n:6.0f} B/node "
              f"(native storage {native / n:.0f} B/node, Python side {py_side / n:.0f} B/node)")
        del res, tree


def _scene_run(lib: Any, scene: str, core: str) -> Any:
    """The scene's run with its world and its controller on ``core``."""
    _, run = scene_world(lib, scene, core)
    run.controller.core = core
    return run


def tactics_bench(lib: Any, scene: str, frames: int, repeat: int) -> None:
    """The tactics' rows (n4): ``Controller.act`` on each core over the scene's own play, per call and per robot;
    and one planner expansion - restore a snapshot, act, step (the tree's own bookkeeping aside) - with Python's
    act and step against ``NativeController.expand`` (one call, the tactic states native between calls)."""
    from runtime.native.controller import native_controller

    run_p, run_n = _scene_run(lib, scene, "python"), _scene_run(lib, scene, "native")
    nat = native_controller(run_n.controller)
    w = run_p.world
    rng = np.random.default_rng(1)
    states = run_p.controller.initial(w.state(), rng)
    tr = []
    for _ in range(frames):
        tr.append((w.snapshot(), w.state(), states, rng.bit_generator.state))
        a, states = run_p.controller.act(w.state(), states, rng)[:2]
        w.step(a, DT)
    pc = time.perf_counter
    n = len(run_p.controller.agents)

    def timed(fn: Callable[[Any], None]) -> float:
        best = [float("inf")] * len(tr)
        g = np.random.default_rng()
        for _ in range(repeat):
            for i, fr in enumerate(tr):
                g.bit_generator.state = fr[3]
                t0 = pc()
                fn((fr, g))
                t = pc() - t0
                if t < best[i]:
                    best[i] = t
        return sum(best) / len(tr) * 1e6

    act_p = timed(lambda x: run_p.controller.act(x[0][1], x[0][2], x[1]))
    act_n = timed(lambda x: nat.act(x[0][1], x[0][2], x[1]))
    wp, wn = run_p.world, run_n.world
    nw: Any = wn

    def py_expand(x: Any) -> None:
        (snap, _, st, _), g = x
        wp.restore(snap)
        a = run_p.controller.act(wp.state(), st, g)[0]
        wp.step(a, DT)

    native_states = [nat.states_in(fr[2]) for fr in tr]
    index = {id(fr): k for k, fr in enumerate(tr)}

    def nat_expand(x: Any) -> None:
        fr, g = x
        nat.expand(nw._nw, fr[0], native_states[index[id(fr)]], wn.game, DT, g)

    exp_p = timed(py_expand)
    exp_n = timed(nat_expand) if nat.expand_refusal() is None else float("nan")
    print(f"{scene} tactics: {n} agents, {len(tr)} frames (us, fastest of {repeat} per frame)")
    print(f"  {'':22s} {'python':>9s} {'native':>9s} {'speed-up':>9s}")
    print(f"  {'act':22s} {act_p:9.2f} {act_n:9.2f} {act_p / act_n:8.1f}x")
    print(f"  {'act per robot':22s} {act_p / n:9.2f} {act_n / n:9.2f}")
    print(f"  {'restore+act+step':22s} {exp_p:9.2f} {exp_n:9.2f} {exp_p / exp_n:8.1f}x")
    print(f"  expansions per second (restore+act+step alone): python {1e6 / exp_p:,.0f}, native {1e6 / exp_n:,.0f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", action="append", help="scene(s) of benchmarks/scenes.tactic (default: 6v6, 11v11)")
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--planner-iterations", type=int, default=2000, help="expansions of the planner rows (0: none)")
    ap.add_argument("--memory-nodes", type=int, default=0, help="bytes per node of a tree this big (0: not run)")
    ap.add_argument("--no-world", action="store_true", help="only the planner rows")
    ap.add_argument("--no-tactics", action="store_true", help="without the tactics' rows (act, expand)")
    args = ap.parse_args()
    lib = compile_paths([Path(__file__).parent / "scenes.tactic"]).library
    for scene in args.scene or ["full_6v6", "full_11v11"]:
        if not args.no_world:
            bench(lib, scene, args.frames, args.repeat)
        else:
            print(f"{scene}:")
        if args.planner_iterations > 0:
            planner_rows(lib, scene, args.planner_iterations, args.repeat)
        if not args.no_tactics:
            tactics_bench(lib, scene, min(args.frames, 200), args.repeat)
        if args.memory_nodes > 0:
            memory_rows(lib, scene, args.memory_nodes)


if __name__ == "__main__":
    main()
