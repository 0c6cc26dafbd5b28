"""Benchmark of the planners (BK-BGT, BK-RRT) against the reactive tactic alone (a script, not a test).

Scenes are in benchmarks/scenes.tactic, written in the tactic language:
  navigate           - GoTo with sampled targets through opponents on looping paths; distance(self, (3, 1)) < 0.2 m
  score_vs_keeper    - our attacker against an opponent goalkeeper; ball_in(opponent_goal)
  pass_vs_defenders  - play pass_and_shoot against a goalkeeper and two defenders; ball_in(opponent_goal)

Prints, all measured in this process:
  * per scene and method, over --seeds seeds at an equal budget of --iterations expansions: success rate,
    median wall seconds to the solution and median plan seconds (simulated time of the solution). The
    reactive baseline is a rollout of the scene's tactics with no search for as many frames as the
    iteration budget; it succeeds when the goal holds within those frames;
  * expansions/s of the planner against the bare physics expansion (restore + step + snapshot with fixed
    actions on the same world) as the ceiling, and the fraction of planner time spent outside physics;
  * memory per tree node (tracemalloc) and for a 50,000-node tree.

Usage: python benchmarks/planner_bench.py [--seeds N] [--iterations N] [--quick]
"""

from __future__ import annotations

import argparse
import gc
import os
import platform
import statistics
import sys
import time
import tracemalloc
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pymunk

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from runtime.planner import BGTPlanner, Budget, Problem, RRTPlanner  # noqa: E402
from runtime.planner.tree import Tree  # noqa: E402
from runtime.rollout import rollout  # noqa: E402
from runtime.scene import SceneRun, build_scene  # noqa: E402
from runtime.world.types import RobotAction  # noqa: E402
from tactic_dsl import compile_condition, compile_paths  # noqa: E402

SCENES = ("navigate", "score_vs_keeper", "pass_vs_defenders")
METHODS = ("BK-BGT", "BK-RRT", "reactive")


@dataclass
class Cell:
    solved: int = 0
    runs: int = 0
    wall: list[float] = field(default_factory=list)  # wall seconds of the solved runs
    plan: list[float] = field(default_factory=list)  # simulated seconds of the solved runs
    errors: list[str] = field(default_factory=list)
    iterations: int = 0
    elapsed: float = 0.0

    def row(self) -> str:
        rate = f"{self.solved}/{self.runs} ({100 * self.solved / self.runs:3.0f}%)" if self.runs else "-"
        wall = f"{statistics.median(self.wall):8.3f}" if self.wall else f"{'-':>8}"
        plan = f"{statistics.median(self.plan):8.2f}" if self.plan else f"{'-':>8}"
        return f"{rate:>14} {wall} {plan}"


def load():
    res = compile_paths([ROOT / "benchmarks" / "scenes.tactic"])
    if not res.ok:
        for d in res.diagnostics.items:
            print(d, file=sys.stderr)
        raise SystemExit("benchmarks/scenes.tactic has errors")
    return res.library


def fresh(lib, name: str) -> tuple[SceneRun, Problem]:
    run = build_scene(lib.scenes[name], lib)
    return run, Problem.from_scene(run)


def run_planner(lib, name: str, method: str, seed: int, iterations: int, cell: Cell) -> None:
    _, problem = fresh(lib, name)
    planner = BGTPlanner() if method == "BK-BGT" else RRTPlanner()
    cell.runs += 1
    try:
        res = planner.solve(problem, Budget(iterations=iterations), seed)
    except Exception as e:  # a skill not working yet: the scene fails, the benchmark goes on
        cell.errors.append(f"{type(e).__name__}: {e}")
        return
    cell.iterations += res.stats.iterations
    cell.elapsed += res.stats.elapsed
    if res.solved:
        cell.solved += 1
        cell.wall.append(res.stats.elapsed)
        tree = res.tree
        cell.plan.append(tree.ws[res.goal_node].t - tree.ws[0].t)


def run_reactive(lib, name: str, seed: int, iterations: int, cell: Cell) -> None:
    run, problem = fresh(lib, name)
    cell.runs += 1
    t0 = time.perf_counter()
    try:
        out = rollout(run, seed, iterations * problem.dt, problem.dt, stop=problem.reached)
    except Exception as e:
        cell.errors.append(f"{type(e).__name__}: {e}")
        return
    wall = time.perf_counter() - t0
    if out.stopped_at is not None:
        cell.solved += 1
        cell.wall.append(wall)
        cell.plan.append(out.stopped_at - out.frames[0].t)


def rate(fn, seconds: float) -> float:
    """Calls per second of fn (best of three runs of about seconds/3 each)."""
    n = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        el = time.perf_counter() - t0
        if el > 0.05:
            break
        n *= 2
    per_run = max(1, int(n * (seconds / 3) / el))
    best = 0.0
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(per_run):
            fn()
        best = max(best, per_run / (time.perf_counter() - t0))
    return best


def ceiling(lib, name: str, seconds: float, grow: int = 600) -> tuple[float, float, int]:
    """(planner expansions/s, bare physics expansions/s on the same world, iterations) for one scene.

    The bare expansion restores a saved tree node, steps the same world with fixed actions (the actions
    recorded on the tree's edges, replayed in turn) and takes a snapshot: what an expansion costs with no
    tactics, no checks and no bookkeeping."""
    _, problem = fresh(lib, name)
    res = BGTPlanner().solve(problem, Budget(iterations=grow, nodes=None), seed=0)
    planner_rate = res.stats.expansions_per_second
    tree = res.tree
    world = problem.world
    snaps = tree.snap
    acts = [a for a in tree.action[1:] if a] or [{rid: RobotAction() for rid in world.robot_ids}]
    rng = np.random.default_rng(1)
    order = rng.integers(0, len(snaps), 4096)
    k = [0]
    dt = problem.dt

    def bare() -> None:
        i = k[0] = (k[0] + 1) & 4095
        world.restore(snaps[order[i]])
        world.step(acts[i % len(acts)], dt)
        world.snapshot()

    return planner_rate, rate(bare, seconds), res.stats.iterations


def memory(lib, name: str, nodes: int) -> tuple[float, int, float]:
    """(bytes per node, nodes, seconds): tracemalloc over a tree grown by BK-BGT to ``nodes`` nodes."""
    run = build_scene(lib.scenes[name], lib)
    problem = Problem.from_scene(run, compile_condition("false"), "false", horizon=None)
    planner = BGTPlanner()
    gc.collect()
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    t0 = time.perf_counter()
    rng = np.random.default_rng(0)
    tree = Tree(problem, rng)
    res = planner.solve(problem, Budget(iterations=10 * nodes, nodes=nodes), seed=0, tree=tree)
    gc.collect()
    used = tracemalloc.get_traced_memory()[0] - base
    tracemalloc.stop()
    n = len(res.tree)
    return used / n, n, time.perf_counter() - t0


def _rss() -> int:
    """Resident set size of this process in bytes (Linux /proc), 0 elsewhere."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError):
        return 0


def memory_rss(lib, name: str, nodes: int) -> tuple[float, int, float]:
    """(bytes, nodes, seconds): resident memory a real tree of ``nodes`` nodes adds (no tracing); the goal
    is unreachable and there is no horizon, so the tree really grows to ``nodes``."""
    run = build_scene(lib.scenes[name], lib)
    problem = Problem.from_scene(run, compile_condition("false"), "false", horizon=None)
    gc.collect()
    before = _rss()
    t0 = time.perf_counter()
    res = BGTPlanner().solve(problem, Budget(iterations=10 * nodes, nodes=nodes), seed=0)
    gc.collect()
    used = _rss() - before
    n = len(res.tree)
    del res
    return used, n, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20, help="seeds per scene and method (default 20)")
    ap.add_argument("--iterations", type=int, default=5000, help="expansion budget per solve (default 5000)")
    ap.add_argument("--quick", action="store_true", help="3 seeds, 1500 iterations, short ceiling, small memory tree")
    ap.add_argument("--scenes", nargs="*", default=list(SCENES), choices=SCENES)
    args = ap.parse_args()
    if args.quick:
        args.seeds, args.iterations = min(args.seeds, 3), min(args.iterations, 1500)
    lib = load()
    seeds = range(args.seeds)
    dt = 1 / 60
    print(f"planner benchmark: {args.seeds} seeds x {args.iterations} iterations "
          f"(= {args.iterations * dt:.1f} s simulated for the reactive rollout), dt = 1/60 s "
          f"(python {platform.python_version()}, pymunk {pymunk.version})")
    cells: dict[tuple[str, str], Cell] = {}
    for name in args.scenes:
        for method in METHODS:
            cell = cells[name, method] = Cell()
            for seed in seeds:
                if method == "reactive":
                    run_reactive(lib, name, seed, args.iterations, cell)
                else:
                    run_planner(lib, name, method, seed, args.iterations, cell)
    print()
    print(f"{'scene':<18} {'method':<9} {'success':>14} {'wall s':>8} {'plan s':>8} {'exp/s':>8}"
          "   (medians over solved runs)")
    for (name, method), c in cells.items():
        eps = f"{c.iterations / c.elapsed:8.0f}" if c.elapsed > 0 else f"{'':>8}"
        print(f"{name:<18} {method:<9} {c.row()} {eps}")
    errors = {k: c.errors for k, c in cells.items() if c.errors}
    for (name, method), errs in errors.items():
        print(f"  NOTE {name}/{method}: {len(errs)} runs raised (skills not working yet?): {errs[0]}")

    print()
    print("expansion rate vs the physics ceiling (bare restore + step + snapshot, fixed actions, same world):")
    secs = 1.0 if args.quick else 3.0
    for name in args.scenes:
        try:
            planner_rate, bare, _ = ceiling(lib, name, secs)
        except Exception as e:
            print(f"  {name:<18} failed: {type(e).__name__}: {e}")
            continue
        outside = max(0.0, 1.0 - planner_rate / bare)  # planner time per expansion minus physics time per expansion
        print(f"  {name:<18} planner {planner_rate:8.0f} /s   ceiling {bare:8.0f} /s   ratio {planner_rate / bare:.2f}"
              f"   time outside physics {100 * outside:3.0f}%")
    print("  (time outside physics = 1 - ratio: the planner's time per expansion beyond the bare physics expansion;"
          " aim <= 50%)")

    print()
    n = 2000 if args.quick else 10000
    try:
        per_node, got, el = memory(lib, "pass_vs_defenders", n)
        print(f"memory (tracemalloc, BK-BGT tree on pass_vs_defenders): {per_node / 1024:.2f} KiB per node "
              f"over {got} nodes ({el:.1f} s with tracing)")
        print(f"  50,000-node tree: {per_node * 50000 / 2**20:.0f} MiB (extrapolated linearly from {got} nodes)")
        if not args.quick:
            used, got, el = memory_rss(lib, "pass_vs_defenders", 50000)
            print(f"  50,000-node tree measured: {used / 2**20:.0f} MiB of resident memory for {got} nodes "
                  f"({used / max(got, 1) / 1024:.2f} KiB per node; built in {el:.1f} s)")
    except Exception as e:
        print(f"memory measurement failed: {type(e).__name__}: {e}")


if __name__ == "__main__":
    main()
