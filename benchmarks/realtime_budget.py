"""The real-time budget of issue 25, every row of its table, on both cores in one process (a script, not a test).

    python benchmarks/realtime_budget.py [--quick] [--format json] [--core python|native|both] [--modes]

Every figure is CPU time (``time.process_time``) measured in this process, each row on the Python core and on
the native core (runtime/core.py; the scene's world, its controller and the planner's loop and tree all on that
core, set through $TACTIC_CORE), against two baselines measured here too on the same 6 v 6 tree snapshots:

  * the bare Chipmunk step: ``substeps`` calls of Chipmunk's own ``cpSpaceStep`` (NativeWorld.chipmunk_steps,
    pymunk's C library called natively), the floor of any expansion on either core;
  * the bare batched expansion on each core: restore a snapshot, the canonical reset, the force buffer, the
    Chipmunk substeps, snapshot (``SimWorld.bare_step``) - an expansion with no tactics, servo or bookkeeping.

Rows (issue 25's goals):

  * BK-BGT expansions per CPU-second on ``full_6v6`` (Division B, all 12 robots running tactics), goal
    unreachable and no horizon so that the tree really grows;
  * Chipmunk's own C code as a share of one 6 v 6 expansion (the bare Chipmunk step / the expansion);
  * cost per expansion against the robots running tactics: ``score_vs_keeper`` (1 v 1), ``full_3v3``,
    ``full_6v6``, ``full_11v11`` (Division A), with the least-squares slope per extra robot;
  * 11 v 11 Division A expansions per CPU-second;
  * BK-BGT success within one frame (1/60 s of CPU) on ``score_vs_keeper`` over 40 seeds, Wilson 95 % interval
    (``--modes``: the other BK-BGT modes and BK-RRT too);
  * resident memory of a 50,000-node BK-BGT tree on ``full_6v6`` (each core in a fresh subprocess, so that
    neither reuses the other's freed memory; bytes per node by part for the Python tree);
  * ``tactic check tactics examples`` and ``tactic --help``: CPU time of a subprocess (user + system; issue 11).

Scenes are in benchmarks/scenes.tactic. Rates move with the load of the machine (2 shared cores; the load is
printed): the ratios between the cores and to the baselines, measured moments apart in the same process, move
less. benchmarks/native_core.py breaks one step, act and expansion down further (wall time, per call).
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

from runtime import core as core_mod  # noqa: E402
from runtime.planner import BGTPlanner, Budget, Problem, RRTPlanner  # noqa: E402
from runtime.scene import build_scene  # noqa: E402
from tactic_dsl import compile_condition, compile_paths  # noqa: E402

CPU = time.process_time
FRAME = 1.0 / 60.0
SIZES = (("score_vs_keeper", "1v1"), ("full_3v3", "3v3"), ("full_6v6", "6v6"), ("full_11v11", "11v11 Div A"))
CORES = ("python", "native")
MODES = (("BK-BGT Zickler's plain rule (mu=100, continuation=busy, no widening at decisions)",
          {"continuation": "busy", "decision_frames": None}),
         ("BK-BGT mu=0.2, continuation=decision, no widening at decisions",
          {"mu": 0.2, "continuation": "decision", "decision_frames": None}),
         ("BK-BGT mu=0.2, continuation=decision, max_continuation=42, no widening at decisions",
          {"mu": 0.2, "continuation": "decision", "decision_frames": None, "max_continuation": 42}),
         ("BK-RRT", {"rrt": True}))


on_core = core_mod.using  # $TACTIC_CORE set inside (runtime/core.py)


def load() -> Any:
    res = compile_paths([ROOT / "benchmarks" / "scenes.tactic"])
    if not res.ok:
        for d in res.diagnostics.items:
            print(d, file=sys.stderr)
        raise SystemExit("benchmarks/scenes.tactic has errors")
    return res.library


def problem(lib: Any, name: str, grow: bool) -> Problem:
    """The scene's problem on $TACTIC_CORE's core; ``grow``: goal unreachable and no horizon, so that a tree
    grows to its budget."""
    run = build_scene(lib.scenes[name], lib)
    if grow:
        return Problem.from_scene(run, compile_condition("false"), "false", horizon=None)
    return Problem.from_scene(run)


def tactic_robots(p: Problem) -> int:
    return len(p.controller.tactic_agents())


def planner_cost(lib: Any, name: str, iterations: int, repeats: int, core: str) -> tuple[float, Any]:
    """CPU microseconds per BK-BGT expansion on ``core`` (best of ``repeats`` solves), and the last result."""
    best = math.inf
    res = None
    with on_core(core):
        for r in range(repeats):
            p = problem(lib, name, grow=True)
            gc.collect()
            res = BGTPlanner(core=core).solve(p, Budget(iterations=iterations), seed=r, clock=CPU)
            best = min(best, res.stats.elapsed / res.stats.iterations)
    assert res is not None
    world_core = res.tree.problem.world.core
    if world_core != core:
        raise SystemExit(f"realtime_budget: {name} ran its world on the {world_core} core, not on {core}")
    return best * 1e6, res


def _snapshots(res: Any, count: int) -> tuple[Any, list[bytes]]:
    """The world of ``res``'s tree and ``count`` of its node snapshots (seeded choice)."""
    tree = res.tree
    snaps = [tree.snap[i] for i in range(len(tree))]
    rng = np.random.default_rng(1)
    return tree.problem.world, [snaps[int(k)] for k in rng.integers(0, len(snaps), count)]


def _push(world: Any, on: bool) -> None:
    """A fixed, non-zero force set in the world's force buffer (robots pushed about, as a servo would), or zeros."""
    forces = world._forces
    for k in range(3, 3 * (len(world.robot_ids) + 1)):
        forces[k] = (0.5 if k % 3 != 2 else 0.01) if on else 0.0


def _best_rate(body: Any, order: list[bytes], seconds: float) -> float:
    """CPU seconds per item of ``body(order)`` (repeated for ~seconds/3), best of 3."""
    best = math.inf
    for _ in range(3):
        n = 0
        t0 = CPU()
        while True:
            body(order)
            n += len(order)
            el = CPU() - t0
            if el > seconds / 3:
                break
        best = min(best, el / n)
    return best


def bare_cost(res: Any, seconds: float) -> float:
    """CPU microseconds per bare batched expansion (restore, bare_step, snapshot) on the world of ``res``."""
    world, order = _snapshots(res, 4096)

    def body(snaps: list[bytes]) -> None:
        for s in snaps:
            world.restore(s)
            world.bare_step(FRAME)
            world.snapshot()

    _push(world, True)
    try:
        return _best_rate(body, order, seconds) * 1e6
    finally:
        _push(world, False)


def chipmunk_cost(res: Any, seconds: float) -> float:
    """CPU microseconds of ``substeps`` bare ``cpSpaceStep`` calls (Chipmunk's own C code, one frame) on the
    native world of ``res``: a restore then 8 frames of Chipmunk steps, less the restore alone, per frame."""
    world, order = _snapshots(res, 1024)
    nw = world._nw
    k = 8

    def steps(snaps: list[bytes]) -> None:
        for s in snaps:
            world.restore(s)
            for _ in range(k):
                nw.chipmunk_steps(FRAME)

    def restores(snaps: list[bytes]) -> None:
        for s in snaps:
            world.restore(s)

    both = _best_rate(steps, order, seconds)
    alone = _best_rate(restores, order, seconds / 4)
    return max(0.0, both - alone) / k * 1e6


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    if n == 0:
        return 0.0, 1.0
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


def one_frame(lib: Any, seeds: int, core: str, **solve_options: Any) -> tuple[int, int, float]:
    """(solved, seeds, median expansions) for BK-BGT on ``core`` (``solve_options``: its options, or
    ``rrt=True`` for BK-RRT, ``max_continuation=N`` for the problem's cap on a forced chain) on
    score_vs_keeper with one frame of CPU each."""
    with on_core(core):
        warm = problem(lib, "score_vs_keeper", grow=False)
        BGTPlanner(core=core).solve(warm, Budget(iterations=200), seed=10_000, clock=CPU)  # warm caches
        solved = 0
        its = []
        for seed in range(seeds):
            p = problem(lib, "score_vs_keeper", grow=False)
            gc.collect()
            opts = dict(solve_options)
            if "max_continuation" in opts:
                p.max_continuation = opts.pop("max_continuation")
            planner = RRTPlanner(core=core) if opts.pop("rrt", False) else BGTPlanner(core=core, **opts)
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
    the problem, the generator and the per-node views are not the nodes' memory; a native tree's storage
    as ``native PART``: its columns, snapshot records, the arena's unused room and index, free sets...)."""
    n = len(tree)
    seen: set[int] = {id(tree.problem), id(tree.rng)}
    skip = ("problem", "rng", "listeners", "_watch", "core")
    parts: dict[str, float] = {}
    core: Any = getattr(tree, "core", None)
    if hasattr(core, "nbytes_parts"):  # the native storage by part (store.rs nbytes_parts)
        for k, v in core.nbytes_parts().items():
            if k != "whole_snapshots":
                parts[f"native {k}"] = v / n
    elif hasattr(tree, "nbytes"):
        parts["native"] = tree.nbytes() / n
    for k, v in vars(tree).items():
        if k in skip or type(v).__name__ == "_Column":
            continue
        size = v.nbytes if isinstance(v, np.ndarray) else _deep(v, seen)
        if size >= n:
            parts[k.lstrip("_")] = size / n
    return dict(sorted(parts.items(), key=lambda kv: -kv[1]))


def memory(lib: Any, nodes: int, core: str) -> tuple[float, int, dict[str, float]]:
    """(resident bytes a tree of ``nodes`` nodes adds on full_6v6 on ``core``, nodes, bytes per node by part)."""
    with on_core(core):
        p = problem(lib, "full_6v6", grow=True)
        gc.collect()
        before = _rss()
        res = BGTPlanner(core=core).solve(p, Budget(iterations=10 * nodes, nodes=nodes), seed=0, clock=CPU)
        gc.collect()
        used = _rss() - before
    return used, len(res.tree), node_parts(res.tree)


def memory_child(nodes: int, core: str) -> dict[str, Any]:
    """``memory`` in a fresh subprocess (this script with ``--memory-child``): the resident set of one tree alone."""
    r = subprocess.run([sys.executable, __file__, "--memory-child", core, str(nodes)], cwd=ROOT,
                       capture_output=True, text=True, check=False)
    if r.returncode != 0:
        raise SystemExit(f"the memory row on the {core} core failed:\n{r.stderr.strip()}")
    return json.loads(r.stdout.strip().splitlines()[-1])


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


def slope(pairs: list[tuple[int, float]]) -> float:
    """Least-squares microseconds per extra robot with a tactic over (robots, us) pairs."""
    xs = [r for r, _ in pairs]
    ys = [u for _, u in pairs]
    mx, my = statistics.fmean(xs), statistics.fmean(ys)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True)) / sum((x - mx) ** 2 for x in xs)


def measure_core(lib: Any, core: str, quick: bool, seeds: int, modes: bool) -> tuple[dict[str, Any], Any]:
    """Every row but memory on ``core``: its figures, and the 6 v 6 result (whose tree the baselines step)."""
    iters = 1000 if quick else 3000
    cost: dict[str, tuple[int, float]] = {}
    res6 = None
    for name, label in SIZES:
        us, res = planner_cost(lib, name, iters, 1 if quick else 3, core)
        cost[label] = (tactic_robots(res.tree.problem), us)
        if name == "full_6v6":
            res6 = res
    assert res6 is not None
    reasons = res6.tree.problem.controller.native_reasons or []
    python_path = sorted({r for r in reasons if r is not None})
    bare = bare_cost(res6, 1.0 if quick else 3.0)
    solved, n, med_its = one_frame(lib, seeds, core)
    out: dict[str, Any] = {
        "bare_expansion_us": bare,
        "tree_type": type(res6.tree).__name__,
        "propagator_6v6": getattr(res6.stats, "propagator", None),  # the native loop's expansion: native or why not
        "agents_on_python_path_6v6": (sum(r is not None for r in reasons) if core == "native" else None),
        "python_path_reasons_6v6": python_path,
        "cost_us": {k: {"robots_with_tactics": r, "us": u} for k, (r, u) in cost.items()},
        "expansions_per_cpu_second_6v6": 1e6 / cost["6v6"][1],
        "expansions_per_cpu_second_11v11": 1e6 / cost["11v11 Div A"][1],
        "us_per_extra_robot": slope(list(cost.values())),
        "one_frame": {"solved": solved, "seeds": n, "rate": solved / n, "wilson95": list(wilson(solved, n)),
                      "median_expansions": med_its},
    }
    if modes:
        out["one_frame_other_modes"] = {}
        for label, opts in MODES:
            k, m_, med = one_frame(lib, seeds, core, **opts)
            out["one_frame_other_modes"][label] = {"solved": k, "seeds": m_, "rate": k / m_,
                                                   "wilson95": list(wilson(k, m_)), "median_expansions": med}
    return out, res6


GOALS: tuple[tuple[str, str, str, Any], ...] = (
    # (key, figure, goal text, test on a core's figures)
    ("eps6", "BK-BGT expansions per CPU-second, 6v6 all 12 with tactics", ">= 25,000",
     lambda f: f["expansions_per_cpu_second_6v6"] >= 25_000),
    ("chip", "Chipmunk's own C code as a share of one 6v6 expansion", ">= 25 %",
     lambda f: f["chipmunk_share_6v6"] >= 0.25),
    ("slope", "cost per extra robot with a tactic", "<= 2 us", lambda f: f["us_per_extra_robot"] <= 2.0),
    ("eps11", "11v11 Division A expansions per CPU-second", ">= 12,000",
     lambda f: f["expansions_per_cpu_second_11v11"] >= 12_000),
    ("frame", "BK-BGT solves score_vs_keeper within 1/60 s CPU", ">= 75 %", lambda f: f["one_frame"]["rate"] >= 0.75),
    ("mem", "50,000-node tree, 6v6, resident", "<= 40 MiB",
     lambda f: f["tree"]["resident_bytes"] * 50_000 / max(1, f["tree"]["nodes"]) <= 40 * 2**20),
)


def cell(key: str, f: dict[str, Any]) -> str:
    """One core's measured text for a goal row."""
    if key == "eps6":
        return f"{f['expansions_per_cpu_second_6v6']:,.0f} ({f['cost_us']['6v6']['us']:.1f} us)"
    if key == "chip":
        return f"{100 * f['chipmunk_share_6v6']:.1f} %"
    if key == "slope":
        return f"{f['us_per_extra_robot']:.2f} us"
    if key == "eps11":
        return f"{f['expansions_per_cpu_second_11v11']:,.0f} ({f['cost_us']['11v11 Div A']['us']:.1f} us)"
    if key == "frame":
        o = f["one_frame"]
        lo, hi = o["wilson95"]
        return f"{100 * o['rate']:.0f} % [{100 * lo:.0f},{100 * hi:.0f}] of {o['seeds']}"
    t = f["tree"]
    return f"{t['resident_bytes'] / 2**20:.1f} MiB / {t['nodes']:,}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer seeds and iterations, a 10,000-node tree")
    ap.add_argument("--seeds", type=int, default=40, help="seeds of the one-frame row (default 40)")
    ap.add_argument("--core", choices=["both", *CORES], default="both", help="the cores to measure (default both)")
    ap.add_argument("--modes", action="store_true", help="the one-frame row for the other BK-BGT modes and BK-RRT")
    ap.add_argument("--format", choices=["text", "json"], default="text")
    ap.add_argument("--memory-child", nargs=2, metavar=("CORE", "NODES"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.memory_child:
        mcore, mnodes = args.memory_child
        used, got, parts = memory(load(), int(mnodes), mcore)
        print(json.dumps({"nodes": got, "resident_bytes": used, "bytes_per_node": used / max(got, 1),
                          "bytes_per_node_by_part": parts}))
        return
    cores = CORES if args.core == "both" else (args.core,)
    if "native" in cores:
        try:
            core_mod.resolve("native")
        except core_mod.CoreError as e:
            raise SystemExit(f"realtime_budget: {e} (or measure one core: --core python)") from None
    quick = args.quick
    seeds = min(args.seeds, 10) if quick else args.seeds
    lib = load()
    load0 = os.getloadavg()
    out: dict[str, Any] = {"python": platform.python_version(), "pymunk": pymunk.version, "quick": quick,
                           "load_before": list(load0), "cores": {}}
    results: dict[str, Any] = {}
    for c in cores:
        out["cores"][c], results[c] = measure_core(lib, c, quick, seeds, args.modes)
    # the baseline: Chipmunk's own steps on a native world over the 6 v 6 tree's snapshots
    chip = None
    if "native" in cores:
        chip = chipmunk_cost(results["native"], 1.0 if quick else 3.0)
    elif core_mod.native_module() is not None:
        with on_core("native"):
            _, r = planner_cost(lib, "full_6v6", 300, 1, "native")
        chip = chipmunk_cost(r, 1.0 if quick else 3.0)
    out["chipmunk_step_us"] = chip
    nodes = 10_000 if quick else 50_000
    for c in cores:
        f = out["cores"][c]
        f["chipmunk_share_6v6"] = (chip or math.nan) / f["cost_us"]["6v6"]["us"]
        f["tree"] = memory_child(nodes, c)
    out["check_cpu_s"] = child_cpu(["check", "tactics", "examples"], 3)
    out["help_cpu_s"] = child_cpu(["--help"], 3)
    out["load_after"] = list(os.getloadavg())
    out["goals"] = {key: {"figure": fig, "goal": goal, "met": {c: bool(test(out["cores"][c])) for c in cores}}
                    for key, fig, goal, test in GOALS}
    if args.format == "json":
        print(json.dumps(out, indent=1))
        return
    report(out, cores)


def report(out: dict[str, Any], cores: tuple[str, ...]) -> None:
    """The text table: one row per goal, a column per core, the ratios native / python."""
    la, lb = out["load_before"], out["load_after"]
    print(f"real-time budget (issue 25), CPU time, python {out['python']}, pymunk {out['pymunk']}"
          + (" [quick]" if out["quick"] else "") + f"; load {la[0]:.1f} -> {lb[0]:.1f} (1-min average, 2 cores)")
    chip = out["chipmunk_step_us"]
    if chip is not None:
        print(f"bare Chipmunk step (cpSpaceStep x substeps, one frame), 6v6: {chip:.2f} us")
    for c in cores:
        b = out["cores"][c]["bare_expansion_us"]
        print(f"bare batched expansion on the {c} core (restore + reset + forces + substeps + save): {b:.1f} us")
    print()
    head = "".join(f"{c:>28}" for c in cores) + ("      speed-up" if len(cores) == 2 else "")
    print(f"{'figure':<58} {'goal':>10}{head}")
    for key, fig, goal, _ in GOALS:
        met = out["goals"][key]["met"]
        cells = "".join(f"{cell(key, out['cores'][c]) + (' ok' if met[c] else ' NOT'):>28}" for c in cores)
        extra = ""
        if len(cores) == 2:
            p, n = out["cores"]["python"], out["cores"]["native"]
            ratio = {"eps6": n["expansions_per_cpu_second_6v6"] / p["expansions_per_cpu_second_6v6"],
                     "eps11": n["expansions_per_cpu_second_11v11"] / p["expansions_per_cpu_second_11v11"],
                     "slope": p["us_per_extra_robot"] / n["us_per_extra_robot"]
                     if n["us_per_extra_robot"] > 0 else math.inf,
                     "mem": p["tree"]["bytes_per_node"] / n["tree"]["bytes_per_node"]
                     if n["tree"]["bytes_per_node"] > 0 else math.inf}.get(key)
            extra = f"  {ratio:8.1f}x" if ratio is not None else ""
        print(f"{fig:<58} {goal:>10}{cells}{extra}")
    print()
    for c in cores:
        f = out["cores"][c]
        per = ", ".join(f"{k} {v['us']:.1f}" for k, v in f["cost_us"].items())
        rob = ", ".join(str(v["robots_with_tactics"]) for v in f["cost_us"].values())
        bare = f["bare_expansion_us"]
        print(f"{c}: us per expansion {per} (robots with tactics {rob}); 6v6 ratio to its bare expansion "
              f"{bare / f['cost_us']['6v6']['us']:.3f}")
        o = f["one_frame"]
        if c == "native":
            why = "; ".join(f["python_path_reasons_6v6"])
            print(f"  6v6: {f['agents_on_python_path_6v6']} agents on the Python path{': ' + why if why else ''}; "
                  f"tree {f['tree_type']}; expansion: {f.get('propagator_6v6') or 'Python per node'}")
        print(f"  one frame: median {o['median_expansions']:.0f} expansions fit in 1/60 s of CPU (BK-BGT default)")
        for label, r in f.get("one_frame_other_modes", {}).items():
            lo_, hi_ = r["wilson95"]
            print(f"  {label}: {100 * r['rate']:.0f} % [{100 * lo_:.0f}, {100 * hi_:.0f}] of {r['seeds']}, "
                  f"median {r['median_expansions']:.0f} expansions")
        t = f["tree"]
        print(f"  tree: {t['nodes']:,} nodes, {t['bytes_per_node']:,.0f} B/node resident; by part: "
              + ", ".join(f"{k} {v:,.0f}" for k, v in t["bytes_per_node_by_part"].items() if v >= 1))
    print(f"`tactic check tactics examples` {out['check_cpu_s']:.2f} CPU s (issue 11: <= 0.3), "
          f"`tactic --help` {out['help_cpu_s']:.2f} CPU s (<= 0.15)")


if __name__ == "__main__":
    main()
