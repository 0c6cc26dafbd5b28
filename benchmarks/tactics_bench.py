"""Cost of the tactics on full teams: controller.act per frame and per robot, and BK-BGT expansions per CPU-second,
for the compiled tactics against the reference interpreter in the same process (a script, not a test).

    python benchmarks/tactics_bench.py [--frames 600] [--repeat 3] [--iterations 3000] [--scene NAME ...]

Scenes (benchmarks/teams.tactic): 1 v 1, 3 v 3 and Division B 6 v 6, every robot running a tactic (goalkeeper,
defenders, attackers; the opponents' tactics mirrored). ``act``: the scene is rolled out for --frames frames
(seed 0) and every recorded (world, tactic states) pair is acted on again --repeat times; CPU time
(``time.process_time``) per act call and per robot with a tactic. ``expansion``: a BK-BGT search with an
unreachable goal and no horizon for --iterations expansions (seed 1), CPU time per expansion, best of --repeat
searches; the tactics are compiled (their first tick) before the clock starts. The slope over the scenes is
the cost of one more robot running a tactic.
"""

from __future__ import annotations

import argparse
import gc
import platform
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from runtime import tactics as tactics_module  # noqa: E402
from runtime.planner import BGTPlanner, Budget, Problem  # noqa: E402
from runtime.rollout import rollout  # noqa: E402
from runtime.scene import SceneRun, build_scene  # noqa: E402
from tactic_dsl import compile_condition, compile_paths  # noqa: E402

SCENES = ("teams_1v1", "teams_3v3", "teams_6v6")
MODES = ("reference", "compiled") if hasattr(tactics_module, "reference_tactics") else ("current",)


def scene_run(lib: Any, name: str, mode: str) -> SceneRun:
    run = build_scene(lib.scenes[name], lib)
    if mode == "reference":
        tactics_module.reference_tactics(run.controller)
    return run


def act_cost(run: SceneRun, frames: int, repeat: int) -> float:
    """CPU seconds per controller.act over the recorded frames of a rollout."""
    samples: list[tuple[Any, Any]] = []
    ro = rollout(run, 0, frames / 60.0, on_frame=lambda ws, st: samples.append((ws, st)))
    assert len(ro.frames) == len(samples) + 1
    act = run.controller.act
    rng = np.random.default_rng(0)
    best = float("inf")
    gc.collect()
    for _ in range(repeat):
        t0 = time.process_time()
        for ws, st in samples:
            act(ws, st, rng)
        best = min(best, (time.process_time() - t0) / len(samples))
    return best


def expansion_cost(lib: Any, name: str, mode: str, iterations: int, repeat: int) -> float:
    """CPU seconds per BK-BGT expansion (best of ``repeat`` searches, each on a freshly built scene)."""
    best = float("inf")
    for _ in range(repeat):
        run = scene_run(lib, name, mode)
        ws = run.world.state()
        warm = np.random.default_rng(0)
        run.controller.act(ws, run.controller.initial(ws, warm), warm)  # the tactics compile on their first tick
        p = Problem.from_scene(run, compile_condition("false"), "false", horizon=None)
        gc.collect()
        t0 = time.process_time()
        res = BGTPlanner().solve(p, Budget(iterations=iterations), seed=1)
        best = min(best, (time.process_time() - t0) / res.stats.iterations)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=600)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--iterations", type=int, default=3000)
    ap.add_argument("--scene", action="append", help="scene(s) of benchmarks/teams.tactic (default: all)")
    args = ap.parse_args()
    lib = compile_paths([ROOT / "benchmarks" / "teams.tactic"]).library
    scenes = list(dict.fromkeys(args.scene or SCENES))
    print(f"tactics benchmark: CPU time, {args.frames} frames x {args.repeat} for act, {args.iterations} "
          f"BK-BGT expansions (python {platform.python_version()})")
    rows: dict[str, dict[str, tuple[float, float, int]]] = {}
    for name in scenes:
        for mode in MODES:
            run = scene_run(lib, name, mode)
            n = len(run.controller.tactic_agents())
            a = act_cost(run, args.frames, args.repeat)
            e = expansion_cost(lib, name, mode, args.iterations, args.repeat)
            rows.setdefault(name, {})[mode] = (a, e, n)
            print(f"  {name:10s} {mode:9s} robots with tactics {n:2d}   act {a * 1e6:7.1f} us "
                  f"({a * 1e6 / n:5.2f} us per robot)   expansion {e * 1e6:7.1f} us = {1 / e:7.0f} /CPU-s")
        if len(MODES) == 2:
            (ra, re_, _), (ca, ce, _) = rows[name]["reference"], rows[name]["compiled"]
            print(f"  {name:10s} compiled / reference: act {ca / ra:.2f}, expansion {ce / re_:.2f} "
                  f"(expansions per CPU-second x{re_ / ce:.2f})")
    if len({rows[s][MODES[0]][2] for s in scenes}) >= 2:
        for mode in MODES:
            pts = [(rows[s][mode][2], rows[s][mode][1] * 1e6) for s in scenes]
            xs, ys = np.array([p[0] for p in pts], float), np.array([p[1] for p in pts], float)
            slope = float(np.polyfit(xs, ys, 1)[0])
            print(f"  {mode:9s} cost per extra robot with a tactic (least-squares slope of expansion us over "
                  f"robots): {slope:.1f} us")


if __name__ == "__main__":
    main()
