"""The 60 Hz loop of `tactic run --sim` with a full team: a script, not a test.

    python benchmarks/team_loop.py [--seconds 8] [--scene full_6v6 ...] [--core python native] [--iterations 200]
                                   [--format json]

Runs the closed loop as `tactic run --sim` builds it (LivePlanner in its own thread, the built-in world as
the vision source, real time) on ``examples/attacker.scene`` (1 v 1: the baseline) and on the full-team scenes
of benchmarks/scenes.tactic (3 v 3, 6 v 6, 11 v 11: every robot runs a tactic), each for ``--seconds`` of wall
time with an unreachable goal, so every run lasts as long. Per scene: loop frames per second (and as a ratio
to the 1 v 1 run's, measured moments apart in this process), the p99 and largest gap between frame starts,
frames later than 1.5 periods, watchdog stop frames, the planner's expansions (per second of wall time and per
second of search) and the radio's commands per second, and how often tactics were compiled on each thread (a
compile costs ~85 ms for 12 robots: the loop thread must not pay it while it drives). Wall times move with the
machine's load; compare runs made moments apart.

Found with it (stop 13): the loop's planner and reactive controllers recompiled every tactic each time the
other had ticked it; full_6v6 ran at 5-9 Hz for seconds at a time (252-396 frames in 15 s). And, in runs of 30 s,
the cyclic collector's middle generation traversing the search tree for 0.7 s at a time (loop gaps of 0.3-0.7 s
on full_11v11): stalls of that kind show only in runs longer than ~10 s.
"""

from __future__ import annotations

import argparse
import collections
import gc
import json
import os
import statistics
import sys
import threading
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from runtime.planner import BGTPlanner, Budget, Problem  # noqa: E402
from runtime.planner.cli import load_scene  # noqa: E402
from runtime.planner.closed_loop import LivePlanner, live_interpreter, scene_problem_factory  # noqa: E402
from runtime.radio import MockTransport, run_loop  # noqa: E402
from runtime.radio.cli import _SceneSimSource  # noqa: E402
from runtime.scene import build_scene  # noqa: E402
from runtime.stp import codegen  # noqa: E402
from runtime.world.field import Field  # noqa: E402
from tactic_dsl import compile_condition  # noqa: E402

PERIOD = 1 / 60
SCENES = [("attacker_vs_keeper", ROOT / "examples" / "attacker.scene"),
          ("full_3v3", ROOT / "benchmarks" / "scenes.tactic"),
          ("full_6v6", ROOT / "benchmarks" / "scenes.tactic"),
          ("full_11v11", ROOT / "benchmarks" / "scenes.tactic")]


def run(name: str, path: Path, seconds: float, core: str = "auto", iterations: int = 200) -> dict[str, Any]:
    """One scene's loop on ``core`` (world, controller, planner tree and loop: $TACTIC_CORE) for ``seconds``."""
    old = os.environ.get("TACTIC_CORE")
    os.environ["TACTIC_CORE"] = core
    try:
        return _run(name, path, seconds, iterations) | {"core": core}
    finally:
        if old is None:
            os.environ.pop("TACTIC_CORE", None)
        else:
            os.environ["TACTIC_CORE"] = old


def _run(name: str, path: Path, seconds: float, iterations: int) -> dict[str, Any]:
    scene, lib = load_scene(str(path), name)
    goal = compile_condition("false", where="benchmark")
    start = build_scene(scene, lib)
    planner = LivePlanner(scene_problem_factory(scene, lib, goal, "none"), BGTPlanner(),
                          Budget(iterations=iterations, seconds=PERIOD), seed=scene.seed,
                          field=Field.division(scene.division), threaded=True, scene_ids=start.world.robot_ids)
    problem = Problem.from_scene(build_scene(scene, lib), goal, "none")
    src = _SceneSimSource(problem, "blue", "blue", scene.seed)
    ours = [r.id for r in Problem.from_scene(start, goal, "none").ours]
    starts: list[float] = []
    compiles: collections.Counter[str] = collections.Counter()
    compile_tactic = codegen.compile_tactic
    radio = MockTransport()

    def counted(bt: Any, ctx: Any) -> Any:
        compiles[threading.current_thread().name] += 1
        return compile_tactic(bt, ctx)

    gc.collect()
    codegen.compile_tactic = counted  # type: ignore[assignment]
    try:
        with live_interpreter():  # as tactic run
            rep = run_loop(src, planner, radio, duration=seconds, robot_ids=ours, budget=PERIOD,
                           on_frame=lambda rec: starts.append(rec.t))
    finally:
        codegen.compile_tactic = compile_tactic  # type: ignore[assignment]
        planner.close()
    gaps = [b - a for a, b in zip(starts, starts[1:], strict=False)]
    span = starts[-1] - starts[0] if len(starts) > 1 else 0.0
    return {"scene": name, "robots": len(start.world.robot_ids), "frames": rep.frames,
            "rate_hz": (len(starts) - 1) / span if span > 0 else 0.0,
            "gap_p99_ms": statistics.quantiles(gaps, n=100)[98] * 1e3 if len(gaps) >= 100 else 0.0,
            "gap_max_ms": max(gaps) * 1e3 if gaps else 0.0,
            "late_frames": sum(g > 1.5 * PERIOD for g in gaps), "stop_frames": rep.stop_frames,
            "trees": planner.replans, "reactive_frames": planner.reactive_frames,
            "expansions": planner.expansions, "expansions_per_s": planner.expansions / seconds,
            "expansions_per_search_s": planner.expansions / planner.search_time if planner.search_time else 0.0,
            "commands_per_s": radio.stats.commands / seconds,
            "compiles_loop_thread": compiles.get("MainThread", 0),
            "compiles_search_thread": compiles.get("planner", 0)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=8.0)
    ap.add_argument("--scene", action="append", help="full-team scene(s) of benchmarks/scenes.tactic "
                                                     "(default: full_3v3, full_6v6, full_11v11)")
    ap.add_argument("--core", nargs="+", choices=["auto", "python", "native"], default=["auto"],
                    help="the core(s) to run each scene on, one after the other (default auto)")
    ap.add_argument("--iterations", type=int, default=200, help="expansions per search cycle at most (as tactic run)")
    ap.add_argument("--format", choices=["text", "json"], default="text")
    args = ap.parse_args(argv)
    todo = SCENES[:1] + ([(s, SCENES[1][1]) for s in args.scene] if args.scene else SCENES[1:])
    rows = [run(name, path, args.seconds, c, args.iterations) for c in args.core for name, path in todo]
    for r in rows:
        base = next(b for b in rows if b["core"] == r["core"])["rate_hz"] or 1.0
        r["rate_ratio_to_1v1"] = r["rate_hz"] / base
    if args.format == "json":
        print(json.dumps(rows, indent=2))
        return 0
    print(f"`tactic run --sim` loop, {args.seconds:g} s of wall time per scene (period {PERIOD * 1e3:.1f} ms)")
    print(f"{'scene':<20}{'core':>7}{'robots':>7}{'frames':>7}{'Hz':>7}{'/1v1':>6}{'p99 gap':>10}{'max gap':>10}"
          f"{'late':>6}{'stops':>6}{'trees':>6}{'exp/s':>8}{'exp/search-s':>13}{'cmd/s':>7}"
          f"{'compiles loop/search':>22}")
    for r in rows:
        print(f"{r['scene']:<20}{r['core']:>7}{r['robots']:>7}{r['frames']:>7}{r['rate_hz']:>7.1f}{r['rate_ratio_to_1v1']:>6.2f}"
              f"{r['gap_p99_ms']:>8.1f}ms{r['gap_max_ms']:>8.1f}ms{r['late_frames']:>6}{r['stop_frames']:>6}"
              f"{r['trees']:>6}{r['expansions_per_s']:>8.0f}{r['expansions_per_search_s']:>13.0f}"
              f"{r['commands_per_s']:>7.0f}{r['compiles_loop_thread']:>12} / {r['compiles_search_thread']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
