"""Cost of the tactics on full teams: controller.act per frame and per robot with a tactic, and BK-BGT expansions
per CPU-second, for the compiled tactics (runtime.stp.codegen) against the reference closures in the same process,
and optionally against an earlier checkout of the code (a script, not a test).

    python benchmarks/tactics_bench.py [--frames 600] [--repeat 3] [--iterations 3000] [--scene NAME ...]
    python benchmarks/tactics_bench.py --before DIR [--rounds 3]    # DIR: e.g. `git archive 87faa24 | tar -x -C DIR`

Scenes (benchmarks/scenes.tactic): ``score_vs_keeper`` (1 v 1), ``full_3v3``, ``full_6v6`` (Division B, all 12
robots running tactics) and ``full_11v11`` (Division A, 22 robots); the opponents' tactics are mirrored.
``act``: the scene is rolled out for --frames frames (seed 0) and every recorded (world, tactic states) pair
is acted on again --repeat times; CPU time (``time.process_time``) per act call, best of the repeats.
``expansion``: a BK-BGT search with an unreachable goal and no horizon for --iterations expansions (seed 1),
CPU time per expansion, best of --repeat searches; the tactics are compiled (their first tick) before the
clock starts. The slope over the scenes is the cost of one more robot running a tactic.

``reference`` differs from ``compiled`` only in how guards and skill arguments are evaluated (both use the
same skills, actions and controller). ``--before DIR`` measures the whole of act and of an expansion with the
code in DIR and with this code, each in child processes of the same measurement, alternating for --rounds
rounds (best of each side), so that the load of the machine hits both alike.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from runtime.planner import BGTPlanner, Budget, Problem  # noqa: E402
from runtime.rollout import rollout  # noqa: E402
from runtime.scene import SceneRun, build_scene  # noqa: E402
from runtime.stp import tactics as tactics_module  # noqa: E402
from tactic_dsl import compile_condition, compile_paths  # noqa: E402

SCENES = ("score_vs_keeper", "full_3v3", "full_6v6", "full_11v11")
SCENE_FILE = ROOT / "benchmarks" / "scenes.tactic"
MODES = ("reference", "compiled")

# the measurement a child process runs with another checkout's code (only APIs that both have)
CHILD = r"""
import gc, json, sys, time
from pathlib import Path
import numpy as np
from runtime.planner import BGTPlanner, Budget, Problem
from runtime.rollout import rollout
from runtime.scene import build_scene
from tactic_dsl import compile_condition, compile_paths
file, name, frames, repeat, iterations = sys.argv[1], sys.argv[2], *map(int, sys.argv[3:6])
lib = compile_paths([Path(file)]).library
run = build_scene(lib.scenes[name], lib)
samples = []
rollout(run, 0, frames / 60.0, on_frame=lambda ws, st: samples.append((ws, st)))
act, rng = run.controller.act, np.random.default_rng(0)
best_act = best_exp = float("inf")
for _ in range(repeat):
    gc.collect()
    t0 = time.process_time()
    for ws, st in samples:
        act(ws, st, rng)
    best_act = min(best_act, (time.process_time() - t0) / len(samples))
for _ in range(repeat):
    run = build_scene(lib.scenes[name], lib)
    ws = run.world.state()
    run.controller.act(ws, run.controller.initial(ws, rng), rng)
    p = Problem.from_scene(run, compile_condition("false"), "false", horizon=None)
    gc.collect()
    t0 = time.process_time()
    res = BGTPlanner().solve(p, Budget(iterations=iterations), seed=1)
    best_exp = min(best_exp, (time.process_time() - t0) / res.stats.iterations)
robots = sum(1 for a in run.controller.agents if hasattr(a, "tactic"))
print(json.dumps({"act": best_act, "expansion": best_exp, "robots": robots}))
"""


def scene_run(lib: Any, name: str, mode: str) -> SceneRun:
    run = build_scene(lib.scenes[name], lib)
    tactics_module.reference_tactics(run.controller, mode == "reference")
    return run


def act_cost(run: SceneRun, frames: int, repeat: int) -> float:
    """CPU seconds per controller.act over the recorded frames of a rollout (best of ``repeat``)."""
    samples: list[tuple[Any, Any]] = []
    ro = rollout(run, 0, frames / 60.0, on_frame=lambda ws, st: samples.append((ws, st)))
    assert len(ro.frames) == len(samples) + 1
    act = run.controller.act
    rng = np.random.default_rng(0)
    best = float("inf")
    for _ in range(repeat):
        gc.collect()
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


def compile_cost(lib: Any, name: str) -> float:
    """CPU seconds to compile the tactics of a scene (their first tick)."""
    run = scene_run(lib, name, "compiled")
    ws = run.world.state()
    rng = np.random.default_rng(0)
    states = run.controller.initial(ws, rng)
    t0 = time.process_time()
    run.controller.act(ws, states, rng)
    first = time.process_time() - t0
    t0 = time.process_time()
    run.controller.act(ws, states, rng)
    return first - (time.process_time() - t0)


def slope(points: list[tuple[int, float]]) -> float:
    xs, ys = np.array([p[0] for p in points], float), np.array([p[1] for p in points], float)
    return float(np.polyfit(xs, ys, 1)[0])


def line(name: str, label: str, n: int, a: float, e: float) -> str:
    return (f"  {name:16s} {label:9s} robots with tactics {n:2d}   act {a * 1e6:7.1f} us ({a * 1e6 / n:5.2f} us per "
            f"robot)   expansion {e * 1e6:7.1f} us = {1 / e:7.0f} /CPU-s")


def in_process(args: argparse.Namespace, scenes: list[str]) -> None:
    lib = compile_paths([args.file]).library
    rows: dict[str, dict[str, tuple[float, float, int]]] = {}
    for name in scenes:
        for mode in MODES:
            run = scene_run(lib, name, mode)
            n = len(run.controller.tactic_agents())
            a = act_cost(run, args.frames, args.repeat)
            e = expansion_cost(lib, name, mode, args.iterations, args.repeat)
            rows.setdefault(name, {})[mode] = (a, e, n)
            print(line(name, mode, n, a, e))
        (ra, re_, _), (ca, ce, _) = rows[name]["reference"], rows[name]["compiled"]
        print(f"  {name:16s} compiled / reference: act {ca / ra:.2f}, expansion {ce / re_:.2f} "
              f"(expansions per CPU-second x{re_ / ce:.2f}); compiling its tactics: "
              f"{compile_cost(lib, name) * 1e3:.1f} ms once")
    if len({rows[s][MODES[0]][2] for s in scenes}) >= 2:
        for mode in MODES:
            print(f"  {mode:9s} cost per extra robot with a tactic (least-squares slope over the scenes): "
                  f"act {slope([(rows[s][mode][2], rows[s][mode][0] * 1e6) for s in scenes]):.1f} us, "
                  f"expansion {slope([(rows[s][mode][2], rows[s][mode][1] * 1e6) for s in scenes]):.1f} us")


def child(code_dir: Path, args: argparse.Namespace, name: str) -> dict[str, float]:
    env = dict(os.environ, PYTHONPATH=str(code_dir))
    out = subprocess.run([sys.executable, "-c", CHILD, str(args.file), name, str(args.frames), str(args.repeat),
                          str(args.iterations)], env=env, cwd=code_dir, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise SystemExit(f"measurement with the code in {code_dir} failed:\n{out.stderr}")
    return json.loads(out.stdout.strip().splitlines()[-1])  # type: ignore[no-any-return]


def before_after(args: argparse.Namespace, scenes: list[str]) -> None:
    before = Path(args.before).resolve()
    rows: dict[str, dict[str, dict[str, float]]] = {}
    for name in scenes:
        best: dict[str, dict[str, float]] = {}
        for _ in range(args.rounds):
            for label, code in (("before", before), ("after", ROOT)):
                got = child(code, args, name)
                cur = best.setdefault(label, got)
                for k in ("act", "expansion"):
                    cur[k] = min(cur[k], got[k])
        rows[name] = best
        for label in ("before", "after"):
            b = best[label]
            print(line(name, label, int(b["robots"]), b["act"], b["expansion"]))
        b, a = best["before"], best["after"]
        ra, re_ = a["act"] / b["act"], a["expansion"] / b["expansion"]
        print(f"  {name:16s} after / before: act {ra:.2f}, expansion {re_:.2f} (expansions per CPU-second "
              f"x{1 / re_:.2f})")
    if len(scenes) >= 2:
        for label in ("before", "after"):
            pts_a = [(int(rows[s][label]["robots"]), rows[s][label]["act"] * 1e6) for s in scenes]
            pts_e = [(int(rows[s][label]["robots"]), rows[s][label]["expansion"] * 1e6) for s in scenes]
            print(f"  {label:9s} cost per extra robot with a tactic (least-squares slope over the scenes): "
                  f"act {slope(pts_a):.1f} us, expansion {slope(pts_e):.1f} us")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=600)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--iterations", type=int, default=3000)
    ap.add_argument("--scene", action="append", help="scene(s) of the scene file (default: the four full-team ones)")
    ap.add_argument("--file", type=Path, default=SCENE_FILE, help="scene file (default: benchmarks/scenes.tactic)")
    ap.add_argument("--before", metavar="DIR", help="also measure the code in DIR (an earlier checkout)")
    ap.add_argument("--rounds", type=int, default=3, help="alternating rounds with --before")
    args = ap.parse_args()
    args.file = args.file.resolve()
    scenes = list(dict.fromkeys(args.scene or SCENES))
    print(f"tactics benchmark: CPU time, {args.frames} frames x {args.repeat} for act, {args.iterations} "
          f"BK-BGT expansions x {args.repeat} (python {platform.python_version()}, {args.file.name})")
    if args.before:
        before_after(args, scenes)
    else:
        in_process(args, scenes)


if __name__ == "__main__":
    main()
