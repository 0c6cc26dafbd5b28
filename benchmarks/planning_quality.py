"""Planning quality: how often each planner and mode reaches the goal within a fixed CPU budget, per scene, with
95% Wilson intervals over seeds (a script, not a test; issue 25).

Scenes: benchmarks/quality.tactic (a pass with an opponent in the lane, a wall of defenders, navigation through
standing robots, keeper saves, defence, the set pieces - kickoff, free kick, penalty, ball placement - with the
standard plays and a scripted referee and as open-play situations) and benchmarks/scenes.tactic
(score_vs_keeper, pass_vs_defenders, navigate through moving robots, full 6 v 6 and 11 v 11 with every robot
running a tactic).

Each run is one ``solve`` from the scene's start state with a budget of CPU seconds (``time.process_time``, the
process's own CPU: the machine may be shared; compiling the tactics is before the clock), seed 0..N-1; it
succeeds when the search finds a node in the goal set. Configurations are named (``--config``):

  bgt          BK-BGT as the planner's default is now (``BGTPlanner()``)
  bgt-plain    Zickler's plain rule (``continuation="busy", decision_frames=None``), the default before issue 11
  bgt-pw93     progressive widening with exponent 0.93 (the default from issue 11 until issue 25)
  rrt          BK-RRT
  NAME=PLANNER[:OPTION=VALUE,...]   any other, e.g. ``cand=bgt:widening=0.6,decision_frames=30``

``--compare BASE CANDIDATE`` applies the project's rule for a new default: a mode becomes the default only if it
is no worse on any scene beyond the intervals - the candidate is worse on a scene and budget when its interval
lies wholly below the base's (the two 95% intervals do not overlap). Exit 1 when it is worse anywhere.

``--core python|native|both`` runs every configuration on that core (the scene's world and controller and the
planner's loop and tree, through $TACTIC_CORE) and names it ``NAME@CORE``: ``--core both --compare bgt@python
bgt@native`` asks whether the native core is worse anywhere (at a CPU budget it should be better: more
expansions per second). Without it the core is $TACTIC_CORE's (auto: native when built) and names stay bare.

``--save FILE`` writes the results (JSON); ``--load FILE`` (repeatable) reads saved results instead of running
them, so configurations may run in separate processes and be compared afterwards.

Usage (2 shared cores: run it niced, modest seed counts):
  nice -n 10 python benchmarks/planning_quality.py --seeds 20 --config bgt --config bgt-pw93 --compare bgt-pw93 bgt
  python benchmarks/planning_quality.py --quick          # 3 seeds, 1/60 s and 0.1 s, four scenes
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from runtime import core as core_mod  # noqa: E402
from runtime.planner import Budget, Problem, make_planner  # noqa: E402
from runtime.planner.planners import PlannerBase  # noqa: E402
from runtime.scene import build_scene  # noqa: E402
from runtime.scenetest.stats import wilson_interval  # noqa: E402
from tactic_dsl import compile_paths  # noqa: E402

QUALITY = ROOT / "benchmarks" / "quality.tactic"
BENCH = ROOT / "benchmarks" / "scenes.tactic"
SCENES: tuple[tuple[Path, str], ...] = (
    (QUALITY, "pass_lane"), (QUALITY, "defender_wall"), (QUALITY, "navigate_standing"),
    (BENCH, "navigate"), (BENCH, "score_vs_keeper"), (BENCH, "pass_vs_defenders"),
    (QUALITY, "keeper_save"), (QUALITY, "defence"), (QUALITY, "kickoff"), (QUALITY, "free_kick"),
    (QUALITY, "penalty"), (QUALITY, "ball_placement"), (QUALITY, "kickoff_open"), (QUALITY, "free_kick_open"),
    (QUALITY, "penalty_open"), (BENCH, "full_6v6"), (BENCH, "full_11v11"),
)
BUDGETS = (1 / 60, 0.1, 1.0)
NAMED: dict[str, tuple[str, dict[str, Any]]] = {
    "bgt": ("bgt", {}),
    "bgt-plain": ("bgt", {"continuation": "busy", "decision_frames": None}),
    "bgt-pw93": ("bgt", {"widening": 0.93}),
    "rrt": ("rrt", {}),
}


def parse_config(text: str) -> tuple[str, str, dict[str, Any]]:
    """``NAME`` (one of NAMED) or ``NAME=PLANNER[:K=V,...]`` -> (name, planner, options)."""
    if "=" not in text.split(":")[0]:
        if text not in NAMED:
            raise SystemExit(f"unknown configuration {text!r}: use one of {', '.join(NAMED)} or NAME=PLANNER:K=V,...")
        return (text, *NAMED[text])
    name, _, spec = text.partition("=")
    planner, _, opts = spec.partition(":")
    options: dict[str, Any] = {}
    for kv in filter(None, opts.split(",")):
        k, _, v = kv.partition("=")
        options[k] = None if v == "None" else v if v in ("busy", "decision") else float(v)
    return name, planner, options


@dataclass
class Cell:
    """The runs of one configuration on one scene at one budget."""

    solved: int = 0
    runs: int = 0
    iterations: list[int] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)

    @property
    def interval(self) -> tuple[float, float]:
        return wilson_interval(self.solved, self.runs)

    def text(self) -> str:
        lo, hi = self.interval
        return f"{self.solved:>2}/{self.runs:<2} {100 * self.solved / max(1, self.runs):3.0f}% [{lo:.2f},{hi:.2f}]"


on_core = core_mod.using  # $TACTIC_CORE set inside (runtime/core.py)


def budget_name(b: float) -> str:
    return "1/60 s" if abs(b - 1 / 60) < 1e-9 else f"{b:g} s"


def run_cell(lib: Any, scene: str, factory: Callable[[], PlannerBase], seconds: float, seeds: int) -> Cell:
    cell = Cell()
    for seed in range(seeds):
        run = build_scene(lib.scenes[scene], lib)
        problem = Problem.from_scene(run)
        cell.runs += 1
        try:
            res = factory().solve(problem, Budget(iterations=10**9, seconds=seconds), seed, clock=time.process_time)
        except Exception as e:  # a scene the tactics cannot run: counted as not solved, reported
            cell.errors.append(f"{type(e).__name__}: {e}")
            continue
        cell.solved += res.solved
        cell.iterations.append(res.stats.iterations)
    return cell


def worse(base: Cell, cand: Cell) -> bool:
    """The candidate is worse beyond the intervals: its 95% interval lies wholly below the base's."""
    return cand.interval[1] < base.interval[0]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=20, help="seeds per cell (default 20)")
    ap.add_argument("--config", action="append", default=[], help="configuration to run (repeatable; default bgt, "
                    "bgt-plain, rrt)")
    ap.add_argument("--budget", action="append", type=float, default=[],
                    help="CPU seconds per solve (repeatable; default 1/60, 0.1 and 1)")
    ap.add_argument("--scene", action="append", default=[], help="only this scene (repeatable)")
    ap.add_argument("--compare", nargs=2, metavar=("BASE", "CANDIDATE"), help="is CANDIDATE worse than BASE anywhere?")
    ap.add_argument("--save", metavar="FILE", help="write the results as JSON")
    ap.add_argument("--load", action="append", default=[], metavar="FILE", help="read saved results (repeatable)")
    ap.add_argument("--quick", action="store_true", help="3 seeds, 1/60 s and 0.1 s, four scenes")
    ap.add_argument("--core", choices=["python", "native", "both"],
                    help="run every configuration on this core (both: on each), named NAME@CORE")
    args = ap.parse_args(argv)
    seeds = 3 if args.quick else args.seeds
    budgets = tuple(args.budget) or ((1 / 60, 0.1) if args.quick else BUDGETS)
    scenes = [s for s in SCENES if not args.scene or s[1] in args.scene]
    if args.quick and not args.scene:
        scenes = [s for s in scenes if s[1] in ("pass_lane", "score_vs_keeper", "navigate", "penalty")]
    if args.scene and len(scenes) != len(set(args.scene)):
        known = ", ".join(s[1] for s in SCENES)
        raise SystemExit(f"unknown scene in {args.scene}: the scenes are {known}")
    configs = [parse_config(c) for c in (args.config or ([] if args.load else ["bgt", "bgt-plain", "rrt"]))]
    cores: list[str | None] = [None] if args.core is None else ["python", "native"] if args.core == "both" \
        else [args.core]
    for c in cores:
        try:
            core_mod.resolve(c)
        except core_mod.CoreError as e:
            raise SystemExit(f"planning_quality: {e}") from None
    runs = [(name if c is None else f"{name}@{c}", planner, options, c) for name, planner, options in configs
            for c in cores]

    results: dict[str, dict[str, dict[str, Cell]]] = {}  # config -> scene -> budget -> cell
    meta: dict[str, dict[str, Any]] = {}
    for path in args.load:
        data = json.loads(Path(path).read_text())
        for name, by_scene in data["results"].items():
            results[name] = {s: {b: Cell(**c) for b, c in cells.items()} for s, cells in by_scene.items()}
        meta.update(data.get("configs", {}))
    if configs:
        print(f"# {seeds} seeds per cell, CPU budgets {', '.join(budget_name(b) for b in budgets)} "
              f"(time.process_time), pid {os.getpid()}, load {os.getloadavg()[0]:.1f}", flush=True)
    libs: dict[Path, Any] = {}
    for name, planner, options, c in runs:
        with on_core(c):
            meta[name] = {"planner": planner, "options": options, "core": core_mod.resolve(None)}
            make_planner(planner, **options)  # bad options fail here, before any run
        for path, scene in scenes:
            if path not in libs:
                res = compile_paths([path])
                if not res.ok:
                    raise SystemExit(f"{path} has errors")
                libs[path] = res.library
            for b in budgets:
                with on_core(c):
                    cell = run_cell(libs[path], scene, functools.partial(make_planner, planner, **options), b, seeds)
                results.setdefault(name, {}).setdefault(scene, {})[budget_name(b)] = cell
                med = statistics.median(cell.iterations) if cell.iterations else 0
                print(f"  {name:<16} {scene:<18} {budget_name(b):>7}  {cell.text()}  median {med:.0f} expansions"
                      + (f"  ({len(cell.errors)} errors: {cell.errors[0]})" if cell.errors else ""), flush=True)
    if args.save:
        out = {"seeds": seeds, "configs": meta,
               "results": {n: {s: {b: asdict(c) for b, c in cells.items()} for s, cells in by.items()}
                           for n, by in results.items()}}
        Path(args.save).write_text(json.dumps(out, indent=1) + "\n")
    names = list(results)
    all_budgets = sorted({b for by in results.values() for cells in by.values() for b in cells},
                         key=lambda t: 1 / 60 if t == "1/60 s" else float(t.split()[0]))
    all_scenes = [s for _, s in SCENES if any(s in by for by in results.values())]
    print()
    print("solved / seeds, rate, 95% Wilson interval; CPU budget per solve")
    for b in all_budgets:
        print(f"\n{b:>7}  " + "".join(f"{n:<24}" for n in names))
        for s in all_scenes:
            row = [results[n].get(s, {}).get(b) for n in names]
            print(f"  {s:<18} " + "".join(f"{c.text() if c else '-':<24}" for c in row))
    if not args.compare:
        return 0
    base, cand = args.compare
    for n in (base, cand):
        if n not in results:
            raise SystemExit(f"--compare: no results for {n!r} (have {', '.join(names)})")
    bad = []
    for s in all_scenes:
        for b in all_budgets:
            cb, cc = results[base].get(s, {}).get(b), results[cand].get(s, {}).get(b)
            if cb is not None and cc is not None and worse(cb, cc):
                bad.append(f"{s} at {b}: {cand} {cc.text()} against {base} {cb.text()}")
    print()
    if bad:
        print(f"{cand} is WORSE than {base} beyond the intervals on:")
        for line in bad:
            print(f"  {line}")
        return 1
    print(f"{cand} is no worse than {base} on any scene and budget beyond the intervals")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
