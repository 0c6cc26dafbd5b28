"""Benchmark of `tactic eval`'s executors on this machine (a script, not a test).

Prints, all measured in this process on the same seed jobs (scene `attacker_with_teammate` of
tactics/test_attacker.scene, `--param p_goal=...`):
  * seeds/s serial   - the jobs in this process, one after the other (the baseline);
  * seeds/s local    - the process pool, one worker per core;
  * seeds/s ray      - Ray Core tasks on a local Ray instance with as many CPUs (start-up reported apart);
and the ratios to the serial baseline; checks that the three give the same outcomes in the same order.
With ``--interrupt`` it also starts `tactic eval` for each executor, sends SIGINT once seeds are running and
prints how long the process took to exit (and its exit code).

Usage: python benchmarks/eval_bench.py [--seeds N] [--points K] [--no-ray] [--interrupt]
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from runtime.scenetest.executor import ProcessExecutor, SerialExecutor, local_cores  # noqa: E402
from runtime.scenetest.monte_carlo import Evaluation, grid, parse_param, plan_jobs, run, targets_of  # noqa: E402
from runtime.scenetest.worker import load_library  # noqa: E402
from runtime.stp.registry import default_registry  # noqa: E402

SCENE_FILE = ROOT / "tactics" / "test_attacker.scene"
SCENE = "attacker_with_teammate"


def evaluation(seeds: int, points: int) -> Evaluation:
    lib = load_library(str(SCENE_FILE))
    sc = lib.scenes[SCENE]
    values = ",".join(f"{i / max(1, points - 1):g}" for i in range(points))
    sweeps = [parse_param(f"p_goal={values}", lib, sc, default_registry())]
    ev = Evaluation(str(SCENE_FILE), sc, sweeps, grid(sweeps), targets_of(sc, None),
                    list(range(sc.seed, sc.seed + seeds)))
    plan_jobs(ev, str(SCENE_FILE))
    return ev


def outcomes(ev: Evaluation) -> list[tuple[object, ...]]:
    return [tuple((o.held, o.time) for o in r.outcomes) for _, r in sorted(ev._outcomes.items())]


def by_job(ev: Evaluation) -> dict[object, tuple[object, ...]]:
    return {r.job.key: tuple((o.held, o.time) for o in r.outcomes) for r in ev._outcomes.values()}


def interrupt(executor: str, seeds: int) -> tuple[int, float, int]:
    """(exit code, seconds from SIGINT to exit, seed runs reported) of an interrupted `tactic eval`."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p))
    p = subprocess.Popen([sys.executable, "-m", "tactic_dsl", "eval", str(SCENE_FILE), "--scene", SCENE, "--seeds",
                          str(seeds), "--param", "p_goal=0,0.5,1", "--executor", executor, "--progress"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    assert p.stderr is not None
    seen = b""
    while not re.search(rb"\| *[1-9]\d*/", seen):
        chunk = p.stderr.read1(4096)  # type: ignore[attr-defined]
        if not chunk:
            break
        seen += chunk
    t0 = time.perf_counter()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate()
    dt = time.perf_counter() - t0
    m = re.search(rb"(\d+)/\d+ seed runs", out)
    return p.returncode, dt, int(m.group(1)) if m else -1


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=200, help="seeds per point (default 200)")
    ap.add_argument("--points", type=int, default=3, help="values of p_goal (default 3)")
    ap.add_argument("--no-ray", action="store_true", help="leave the Ray executor out")
    ap.add_argument("--interrupt", action="store_true", help="also measure Ctrl-C to exit")
    args = ap.parse_args()
    cores = local_cores()
    print(f"scene {SCENE}: {args.points} points x {args.seeds} seeds; {cores} local cores; "
          f"load average {os.getloadavg()[0]:.1f}")

    base = evaluation(max(1, args.seeds // 10), args.points)
    t = time.perf_counter()
    run(base, SerialExecutor())
    serial_rate = base.done / (time.perf_counter() - t)
    print(f"  serial (baseline, {base.done} runs): {serial_rate:8.1f} seeds/s")

    ev_local = evaluation(args.seeds, args.points)
    pool = ProcessExecutor(cores)
    run(ev_local, pool)
    pool.close()
    local_rate = ev_local.done / ev_local.seconds
    print(f"  local x{cores}  ({ev_local.done} runs): {local_rate:8.1f} seeds/s  "
          f"({local_rate / serial_rate:.2f}x serial)")
    serial, pooled = by_job(base), by_job(ev_local)
    if any(pooled[k] != v for k, v in serial.items()):
        print("  local outcomes differ from the serial ones")
        sys.exit(1)

    if not args.no_ray:
        from runtime.scenetest.executor import RayExecutor

        t = time.perf_counter()
        rex = RayExecutor(workers=cores)
        startup = time.perf_counter() - t
        warm = evaluation(4, 1)
        run(warm, rex)  # workers import the project once
        ev_ray = evaluation(args.seeds, args.points)
        run(ev_ray, rex)
        rex.close()
        ray_rate = ev_ray.done / ev_ray.seconds
        print(f"  ray x{rex.workers}    ({ev_ray.done} runs): {ray_rate:8.1f} seeds/s  ({ray_rate / serial_rate:.2f}x "
              f"serial, {ray_rate / local_rate:.2f}x local; Ray start-up {startup:.1f} s not counted)")
        same = outcomes(ev_ray) == outcomes(ev_local)
        print(f"  ray and local outcomes identical, same order: {same}")
        if not same:
            sys.exit(1)

    if args.interrupt:
        for ex in ("local",) + (() if args.no_ray else ("ray",)):
            code, dt, done = interrupt(ex, 5000)
            print(f"  Ctrl-C, executor {ex}: exit {code} {dt:.2f} s after SIGINT, {done} seed runs in the "
                  "partial report")


if __name__ == "__main__":
    main()
