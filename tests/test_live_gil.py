"""Other Python threads run during a native solve (issue 25): the native propagator lets the GIL go once per
interpreter switch interval of wall time, so the live loop's sender and vision threads are not held for the
whole solve (every 32 expansions, as before, was several ms of wall time on a loaded machine)."""

from __future__ import annotations

import sys
import threading
import time
from pathlib import Path

import pytest

from runtime import core
from runtime.planner import BGTPlanner, Budget, Problem
from runtime.planner.cli import load_scene
from runtime.scene import build_scene

SCENES = str(Path(__file__).resolve().parent.parent / "benchmarks" / "scenes.tactic")

pytestmark = pytest.mark.skipif(core.resolve("auto") != "native", reason="native extension not built or stale")


def test_a_thread_runs_while_a_native_solve_does(monkeypatch):
    monkeypatch.setenv(core.ENV, "native")
    scene, lib = load_scene(SCENES, "full_6v6")
    p = Problem.from_scene(build_scene(scene, lib), scene.goal, "goal")
    planner = BGTPlanner()
    planner.solve(p, Budget(iterations=50), 0)  # compiled, native problem built
    beats: list[float] = []
    stop = threading.Event()

    def beat() -> None:
        while not stop.is_set():
            beats.append(time.perf_counter())
            time.sleep(0.0005)

    interval = sys.getswitchinterval()
    sys.setswitchinterval(0.001)
    t = threading.Thread(target=beat)
    windows: list[tuple[float, float]] = []
    try:
        t.start()
        while not beats:
            time.sleep(0.001)
        seed = 1
        while sum(b - a for a, b in windows) < 0.25:  # solves covering 1/4 s of wall time (the machine may be busy)
            t0 = time.perf_counter()
            res = planner.solve(p, Budget(iterations=2000), seed)
            windows.append((t0, time.perf_counter()))
            assert res.stats.propagator == "native" and res.stats.iterations == 2000
            seed += 1
    finally:
        stop.set()
        t.join()
        sys.setswitchinterval(interval)
    during = [b for b in beats if any(t0 < b < t1 for t0, t1 in windows)]
    assert len(during) >= 2, f"{len(during)} beats in {len(windows)} solves of {sum(b - a for a, b in windows):.3f} s"
