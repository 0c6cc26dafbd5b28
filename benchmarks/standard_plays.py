"""The standard plays' "Done when" figures over many seeds and varied set-ups (a script, not a test).

Each seed draws its own set-up from a seeded numpy Generator: the ball (where the restart allows it), our three
field robots and the opponent's field robot anywhere legal-ish on the field (no two within 0.3 m), the time of
NORMAL_START, the placement target. The scenes of tactics/test_standard_plays.scene give the plays, the keeper
and the referee's commands; the rollout and the verdicts are the scene tests' own (runtime/scenetest/judge.py):

* kickoff us: the ball moved (in play) before the 10 s timeout after NORMAL_START;
* free kick us: the ball moved within the free kick's 10 s (division B) after DIRECT_FREE;
* ball placement us: the ball at rest within 0.15 m of the target, our robots 0.05 m clear, within 30 s;
* every play: no rule violation by our robots (runtime.game.rules.RuleMonitor).

Prints each rate with its 95 % Wilson interval, the seeds that failed and the CPU time.

Usage: python benchmarks/standard_plays.py [--seeds 20] [--only NAME ...]
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from runtime.game.state import FREE_KICK_TIMEOUT, KICKOFF_TIMEOUT
from runtime.rollout import rollout
from runtime.scene import build_scene
from runtime.scenetest.judge import judge, rollout_seconds
from runtime.scenetest.stats import wilson_interval
from runtime.stp.registry import default_registry
from tactic_dsl import model as m
from tactic_dsl.compiler import compile_condition, compile_file

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "tactics" / "test_standard_plays.scene"
FIELD_X, FIELD_Y = 4.5, 3.0


def _free_spot(rng: np.random.Generator, taken: list[tuple[float, float]], box: tuple[float, float, float, float],
               keep: float = 0.3) -> tuple[float, float]:
    x0, y0, x1, y1 = box
    for _ in range(1000):
        x, y = float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))
        in_da = abs(x) > FIELD_X - 1.0 - 0.1 and abs(y) < 1.0 + 0.1  # keep clear of both defense areas
        if not in_da and all(math.hypot(x - a, y - b) >= keep for a, b in taken):
            taken.append((x, y))
            return (x, y)
    raise RuntimeError("no free spot")


def setup(name: str, scene: m.Scene, rng: np.random.Generator) -> tuple[m.Scene, list[m.Expectation], str]:
    """The scene with this seed's set-up and the expectations judged on it (and what the rate measures)."""
    reg = default_registry()
    refs = list(scene.referee)
    exps = [m.Expectation(kind="rules", condition=m.Num(value=1.0), text="no rule violations")]
    what = "no rule violation"
    if name.startswith("kickoff"):
        ball = (0.0, 0.0)
    elif name.startswith("penalty_us"):
        ball = (-1.5, 0.0)
    elif name.startswith("penalty_them"):
        ball = (1.5, 0.0)
    else:
        ball = (float(rng.uniform(-3.2, 3.2)), float(rng.uniform(-2.5, 2.5)))
        while abs(ball[0]) > 2.8 and abs(ball[1]) < 1.6:
            ball = (float(rng.uniform(-3.2, 3.2)), float(rng.uniform(-2.5, 2.5)))
    taken = [ball]
    robots = []
    for p in scene.robots:
        if p.opponent and p.id == 0 or (not p.opponent and p.id == 0):
            robots.append(p)  # the goalkeepers stay in their goals
            continue
        x, y = _free_spot(rng, taken, (-FIELD_X + 0.3, -FIELD_Y + 0.3, FIELD_X - 0.3, FIELD_Y - 0.3))
        robots.append(p.model_copy(update={"x": x, "y": y, "theta": float(rng.uniform(-math.pi, math.pi)),
                                           "vx": 0.0, "vy": 0.0}))
    duration = scene.duration
    if name in ("kickoff_us_is_taken", "penalty_us_is_taken", "kickoff_them_keeps_our_half", "penalty_them_positions"):
        start = float(rng.uniform(4.0, 6.0))  # NORMAL_START
        refs = [r if r.command != "normal_start" else r.model_copy(update={"time": start}) for r in refs]
        duration = start + 5.0
        if name == "kickoff_us_is_taken":
            exps.append(m.Expectation(kind="eventually", condition=compile_condition("ball_in_play", reg),
                                      text="ball_in_play", time=start + KICKOFF_TIMEOUT - 0.1))
            what = "kickoff taken (ball in play) before the 10 s timeout, and no rule violation"
            duration = start + KICKOFF_TIMEOUT
    if name == "free_kick_us_is_taken":
        exps.append(m.Expectation(kind="eventually", condition=compile_condition("ball_in_play", reg),
                                  text="ball_in_play", time=2.0 + FREE_KICK_TIMEOUT["B"] - 0.1))
        what = "free kick taken (ball in play) within the 10 s free-kick timeout, and no rule violation"
        duration = 2.0 + FREE_KICK_TIMEOUT["B"]
    if name.startswith("ball_placement"):
        target = (float(rng.uniform(-2.5, 2.5)), float(rng.uniform(-2.6, 2.6)))
        while abs(target[0]) > 2.5 - 0.7 and abs(target[1]) < 1.0 + 0.7:
            target = (float(rng.uniform(-2.5, 2.5)), float(rng.uniform(-2.6, 2.6)))
        refs = [r.model_copy(update={"target": target}) if r.command == "ball_placement" else r for r in refs]
        if name == "ball_placement_us_places":
            exps.append(m.Expectation(kind="placed", condition=m.Num(value=1.0), text="placed", time=30.0,
                                      tolerance=0.15))
            what = "ball placed within 0.15 m in 30 s, and no rule violation"
            duration = 30.0
    sc = scene.model_copy(update={"ball": ball, "robots": robots, "referee": refs, "duration": duration,
                                  "expects": exps})
    return sc, exps, what


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--only", nargs="*", default=None, help="scene names of tactics/test_standard_plays.scene")
    args = ap.parse_args()
    reg = default_registry()
    lib = compile_file(SCENES, reg)
    total = time.process_time()
    for name, scene in lib.scenes.items():
        if args.only and name not in args.only:
            continue
        ok = 0
        violations = 0
        failed: list[str] = []
        t0 = time.process_time()
        what = ""
        for seed in range(args.seeds):
            rng = np.random.default_rng(seed)
            sc, exps, what = setup(name, scene, rng)
            run = build_scene(sc, lib, reg)
            ro = rollout(run, seed, rollout_seconds(sc, exps))
            outs = judge(run, ro, exps)
            if not outs[0].held:
                violations += 1
            if all(o.held for o in outs):
                ok += 1
            else:
                failed.append(f"{seed} ({'; '.join(o.reason for o in outs if not o.held)})")
        lo, hi = wilson_interval(ok, args.seeds)
        cpu = time.process_time() - t0
        print(f"{name:46s} {ok:2d}/{args.seeds} {ok / args.seeds:.2f} [95% CI {lo:.2f}, {hi:.2f}]  "
              f"seeds with violations {violations}  cpu {cpu:.1f} s  - {what}")
        for f in failed[:5]:
            print(f"    failed seed {f}")
    print(f"total cpu {time.process_time() - total:.1f} s")


if __name__ == "__main__":
    main()
