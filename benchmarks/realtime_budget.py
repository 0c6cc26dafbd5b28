"""The real-time budget of issue 11, every row of its table, in CPU time (a script, not a test).

    python benchmarks/realtime_budget.py [--quick] [--format json]

All planner figures are measured in this process with ``time.process_time`` and set against the *bare
batched expansion* measured here too, on the same 6 v 6 world: restore a tree node's snapshot, the canonical
reset (part of an exact restore), the force buffer, 4 Chipmunk substeps, snapshot - what an expansion costs
with no tactics, servo, ball model, contacts, checks or bookkeeping (``SimWorld.bare_step``). Rows:

  * BK-BGT expansions per CPU-second on ``full_6v6`` (Division B, all 12 robots running tactics), goal
    unreachable and no horizon so that the tree really grows; and that rate as a ratio to the bare expansion;
  * cost per expansion against the robots running tactics: ``score_vs_keeper`` (1 v 1), ``full_3v3``,
    ``full_6v6``, ``full_11v11`` (Division A), with the least-squares slope per extra robot;
  * BK-BGT success within one frame (1/60 s of CPU) on ``score_vs_keeper`` over 40 seeds, Wilson 95 % interval;
  * resident memory of a 50,000-node BK-BGT tree on ``full_6v6`` (and bytes per node by part);
  * ``tactic check tactics examples`` and ``tactic --help``: CPU time of a subprocess (user + system).

Scenes are in benchmarks/scenes.tactic. Rates move with the load of the machine (2 cores shared): the ratios
to the bare expansion, measured moments apart in the same process, move less.
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
import pymunk  # noqa: E402

from runtime.planner import BGTPlanner, Budget, Problem, RRTPlanner  # noqa: E402
from runtime.scene import build_scene  # noqa: E402
from tactic_dsl import compile_condition, compile_paths  # noqa: E402

CPU = time.process_time
FRAME = 1.0 / 60.0
SIZES = (("score_vs_keeper", "1v1"), ("full_3v3", "3v3"), ("full_6v6", "6v6"), ("full_11v11", "11v11 Div A"))


def load() -> Any:
    res = compile_paths([ROOT / "benchmarks" / "scenes.tactic"])
    if not res.ok:
        for d in res.diagnostics.items:
            print(d, file=sys.stderr)
        raise SystemExit("benchmarks/scenes.tactic has errors")
    return res.library


def problem(lib: Any, name: str, grow: bool) -> Problem:
    """The scene's problem; ``grow``: goal unreachable and no horizon, so that a tree grows to its budget."""
    run = build_scene(lib.scenes[name], lib)
    if grow:
        return Problem.from_scene(run, compile_condition("false"), "false", horizon=None)
    return Problem.from_scene(run)


def tactic_robots(p: Problem) -> int:
    return len(p.controller.tactic_agents())


def planner_cost(lib: Any, name: str, iterations: int, repeats: int) -> tuple[float, Any]:
    """CPU microseconds per BK-BGT expansion (best of ``repeats`` solves), and the last result."""
    best = math.inf
    res = None
    for r in range(repeats):
        p = problem(lib, name, grow=True)
        gc.collect()
        res = BGTPlanner().solve(p, Budget(iterations=iterations), seed=r, clock=CPU)
        best = min(best, res.stats.elapsed / res.stats.iterations)
    return best * 1e6, res


def bare_cost(res: Any, seconds: float) -> float:
    """CPU microseconds per bare batched expansion on the world of ``res`` (its tree's snapshots), best of 3."""
    tree = res.tree
    world = tree.problem.world
    snaps = [tree.snapshot(i) for i in range(len(tree))] if hasattr(tree, "snapshot") else list(tree.snap)
    rng = np.random.default_rng(1)
    order = [snaps[int(k)] for k in rng.integers(0, len(snaps), 4096)]
    forces = world._forces  # a fixed, non-zero force set: robots pushed about, as a servo would
    for k in range(3, 3 * (len(world.robot_ids) + 1)):
        forces[k] = 0.5 if k % 3 != 2 else 0.01
    dt = FRAME
    best = math.inf
    for _ in range(3):
        n = 0
        t0 = CPU()
        while True:
            for s in order:
                world.restore(s)
                world.bare_step(dt)
                world.snapshot()
            n += len(order)
            el = CPU() - t0
            if el > seconds / 3:
                break
        best = min(best, el / n)
    for k in range(3 * (len(world.robot_ids) + 1)):
        forces[k] = 0.0
    return best * 1e6


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    if n == 0:
        return 0.0, 1.0
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


def one_frame(lib: Any, seeds: int, **solve_options: Any) -> tuple[int, int, float]:
    """(solved, seeds, median expansions) for BK-BGT (``solve_options``: its options, or ``rrt=True`` for
    BK-RRT, ``max_continuation=N`` for the problem's cap on a forced chain) on score_vs_keeper with one
    frame of CPU each."""
    warm = problem(lib, "score_vs_keeper", grow=False)
    BGTPlanner().solve(warm, Budget(iterations=200), seed=10_000, clock=CPU)  # warm caches
    solved = 0
    its = []
    for seed in range(seeds):
        p = problem(lib, "score_vs_keeper", grow=False)
        gc.collect()
        opts = dict(solve_options)
        if "max_continuation" in opts:
            p.max_continuation = opts.pop("max_continuation")
        planner = RRTPlanner() if opts.pop("rrt", False) else BGTPlanner(**opts)
        res = planner.solve(p, Budget(iterations=10**9, seconds=FRAME), seed=seed, clock=CPU)
        solved += res.solved
        its.append(res.stats.iterations)
    return solved, seeds, statistics.median(its)


def _rss() -> int:
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError):
        return 0


def _deep(obj: Any, seen: set[int]) -> int:
    """Bytes of obj and everything it holds that was not counted before (ids in ``seen``)."""
    total = 0
    stack = [obj]
    while stack:
        o = stack.pop()
        if id(o) in seen or o is None or isinstance(o, (bool, type)):
            continue
        seen.add(id(o))
        total += sys.getsizeof(o)
        if isinstance(o, dict):
            stack.extend(o.keys())
            stack.extend(o.values())
        elif isinstance(o, (list, tuple, set, frozenset)):
            stack.extend(o)
        elif hasattr(o, "__slots__"):
            for cls in type(o).__mro__:
                for s in getattr(cls, "__slots__", ()):
                    if hasattr(o, s):
                        stack.append(getattr(o, s))
        elif hasattr(o, "__dict__"):
            stack.append(o.__dict__)
    return total


def node_parts(tree: Any) -> dict[str, float]:
    """Bytes per node by attribute of the tree (each object counted once, in the order of the attributes;
    the problem, the generator and the per-node views are not the nodes' memory)."""
    n = len(tree)
    seen: set[int] = {id(tree.problem), id(tree.rng)}
    skip = ("problem", "rng", "listeners", "_watch")
    parts: dict[str, float] = {}
    for k, v in vars(tree).items():
        if k in skip or type(v).__name__ == "_Column":
            continue
        size = v.nbytes if isinstance(v, np.ndarray) else _deep(v, seen)
        if size >= n:
            parts[k.lstrip("_")] = size / n
    return dict(sorted(parts.items(), key=lambda kv: -kv[1]))


def memory(lib: Any, nodes: int) -> tuple[float, int, dict[str, float]]:
    """(resident bytes a tree of ``nodes`` nodes adds on full_6v6, nodes, bytes per node by part)."""
    p = problem(lib, "full_6v6", grow=True)
    gc.collect()
    before = _rss()
    res = BGTPlanner().solve(p, Budget(iterations=10 * nodes, nodes=nodes), seed=0, clock=CPU)
    gc.collect()
    used = _rss() - before
    parts = node_parts(res.tree)
    return used, len(res.tree), parts


def child_cpu(args: list[str], repeats: int) -> float:
    """Median CPU seconds (user + system) of a subprocess ``python -m tactic_dsl ARGS``, after one warm-up run
    that writes the bytecode caches (a shell with PYTHONDONTWRITEBYTECODE would otherwise time the compiler)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    subprocess.run([sys.executable, "-m", "tactic_dsl", *args], cwd=ROOT, env=env, check=False,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    times = []
    for _ in range(repeats):
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run([sys.executable, "-m", "tactic_dsl", *args], cwd=ROOT, env=env, check=False,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        times.append(r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer seeds and iterations, a 10,000-node tree")
    ap.add_argument("--seeds", type=int, default=40, help="seeds of the one-frame row (default 40)")
    ap.add_argument("--format", choices=["text", "json"], default="text")
    args = ap.parse_args()
    quick = args.quick
    seeds = min(args.seeds, 10) if quick else args.seeds
    iters = 1000 if quick else 3000
    lib = load()
    out: dict[str, Any] = {"python": platform.python_version(), "pymunk": pymunk.version}

    cost: dict[str, tuple[int, float]] = {}
    res6 = None
    for name, label in SIZES:
        us, res = planner_cost(lib, name, iters, 1 if quick else 3)
        cost[label] = (tactic_robots(res.tree.problem), us)
        if name == "full_6v6":
            res6 = res
    assert res6 is not None
    bare = bare_cost(res6, 1.0 if quick else 3.0)
    eps6 = 1e6 / cost["6v6"][1]
    xs = [r for r, _ in cost.values()]
    ys = [u for _, u in cost.values()]
    mx, my = statistics.fmean(xs), statistics.fmean(ys)
    slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True)) / sum((x - mx) ** 2 for x in xs)
    solved, n, med_its = one_frame(lib, seeds)
    lo, hi = wilson(solved, n)
    modes = {}  # the other modes, for comparison (docs/planner.md)
    for label, opts in (("BK-BGT Zickler's plain rule (mu=100, continuation=busy, no widening at decisions)",
                         {"continuation": "busy", "decision_frames": None}),
                        ("BK-BGT mu=0.2, continuation=decision, no widening at decisions",
                         {"mu": 0.2, "continuation": "decision", "decision_frames": None}),
                        ("BK-BGT mu=0.2, continuation=decision, max_continuation=42, no widening at decisions",
                         {"mu": 0.2, "continuation": "decision", "decision_frames": None, "max_continuation": 42}),
                        ("BK-RRT", {"rrt": True})):
        k, m_, med = one_frame(lib, seeds, **opts)
        modes[label] = {"solved": k, "seeds": m_, "rate": k / m_, "wilson95": list(wilson(k, m_)),
                        "median_expansions": med}
    nodes = 10_000 if quick else 50_000
    used, got, parts = memory(lib, nodes)
    check = child_cpu(["check", "tactics", "examples"], 3)
    helps = child_cpu(["--help"], 3)

    out.update({
        "bare_expansion_us": bare, "bare_expansions_per_cpu_second": 1e6 / bare,
        "bgt_expansions_per_cpu_second_6v6": eps6, "ratio_to_bare_6v6": bare / cost["6v6"][1],
        "cost_us": {k: {"robots_with_tactics": r, "us": u, "ratio_to_bare": bare / u} for k, (r, u) in cost.items()},
        "us_per_extra_robot": slope,
        "one_frame": {"solved": solved, "seeds": n, "rate": solved / n, "wilson95": [lo, hi],
                      "median_expansions": med_its},
        "one_frame_other_modes": modes,
        "tree": {"nodes": got, "resident_bytes": used, "bytes_per_node": used / max(got, 1),
                 "bytes_per_node_by_part": parts},
        "check_cpu_s": check, "help_cpu_s": helps,
    })
    if args.format == "json":
        print(json.dumps(out, indent=1))
        return
    print(f"real-time budget (issue 11), CPU time (python {out['python']}, pymunk {out['pymunk']})"
          + (" [quick]" if quick else ""))
    print(f"bare batched expansion (restore + reset + forces + 4 substeps + save), 6v6: {bare:.1f} us "
          f"= {1e6 / bare:,.0f} /CPU-s")
    print()
    print(f"{'figure':<58} {'goal':>12} {'measured':>30}")

    def row(fig: str, goal: str, got_: str, ok: bool) -> None:
        print(f"{fig:<58} {goal:>12} {got_:>30}  {'ok' if ok else 'NOT MET'}")

    row("BK-BGT expansions per CPU-second, 6v6 all tactics", ">= 8,000", f"{eps6:,.0f} ({cost['6v6'][1]:.0f} us)",
        eps6 >= 8000)
    row("  ratio to the bare batched expansion", ">= 0.20", f"{bare / cost['6v6'][1]:.3f}",
        bare / cost["6v6"][1] >= 0.2)
    per = ", ".join(f"{k} {u:.0f}" for k, (_, u) in cost.items())
    row("cost per expansion vs robots with tactics (us)", "<= 8 us/rob", f"{slope:.1f} us per robot", slope <= 8)
    print(f"  {per} us  (robots with tactics {', '.join(str(r) for r, _ in cost.values())}; ratios to bare "
          + ", ".join(f"{bare / u:.3f}" for _, u in cost.values()) + ")")
    row("BK-BGT success within one frame, score_vs_keeper", ">= 50 %",
        f"{100 * solved / n:.0f} % [{100 * lo:.0f}, {100 * hi:.0f}] of {n}", solved / n >= 0.5)
    print(f"  median {med_its:.0f} expansions fit in 1/60 s of CPU (default: mu = 100, widening at decisions, "
          "continuation to the next decision)")
    for label, r in modes.items():
        lo_, hi_ = r["wilson95"]
        print(f"  {label}: {100 * r['rate']:.0f} % [{100 * lo_:.0f}, {100 * hi_:.0f}] of {r['seeds']}, "
              f"median {r['median_expansions']:.0f} expansions")
    row(f"resident memory of a {got:,}-node tree, 6v6", "<= 150 MB" if got >= 50_000 else "-",
        f"{used / 2**20:.0f} MiB ({used / max(got, 1):,.0f} B/node)", used * 50_000 / max(got, 1) <= 150e6)
    print("  bytes per node by part: " + ", ".join(f"{k} {v:,.0f}" for k, v in parts.items() if v >= 1))
    row("`tactic check tactics examples`, CPU s", "<= 0.3", f"{check:.2f}", check <= 0.3)
    row("`tactic --help`, CPU s", "<= 0.15", f"{helps:.2f}", helps <= 0.15)


if __name__ == "__main__":
    main()
