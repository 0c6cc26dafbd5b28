"""What a plugin skill costs the planner (issue 25: "a plugin skill is called back from the native core, slower and
documented"): microseconds of CPU per BK-BGT expansion on docs/plugin-example's ``dance_floor`` (one robot running
``dance``: the plugin skill ``Spin`` and the plugin predicate ``ball_far``) and on ``full_6v6`` with robot 0
running ``dance`` instead of its attacker, three ways: the Python core; the native core, the plugin parts called
back into Python one by one (the native propagator runs the solve); and the native core with the whole tactic of
that robot on the Python path (``native_controller(callbacks=False)``, what ran before the call backs: the tree's
Python expand per node); and, for reference, full_6v6 as it is (robot 0's attacker native too). The figure is
the best of ``--repeat`` solves of ``--iterations`` expansions (goal
``false``, no horizon: every solve expands the whole budget), after one warm-up solve (compiling, the one-time
native build).

    PYTHONPATH=$PWD python benchmarks/plugin_skill.py [--iterations 3000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import functools
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "docs" / "plugin-example"


def _libraries(registry: Any) -> dict[str, Any]:
    """dance_floor's library, and a 6 v 6 one: benchmarks/scenes.tactic's full_6v6 with robot 0 dancing."""
    from tactic_dsl import compile_paths

    out = {"dance_floor": compile_paths([EXAMPLE / "spin.tactic"], registry=registry).library}
    six = (ROOT / "benchmarks" / "scenes.tactic").read_text()
    six = six.replace("robot 0 at (-0.5 m, 0.3 m) facing 0 deg runs attacker(kick_speed = 6.5 m/s)",
                      "robot 0 at (-0.5 m, 0.3 m) facing 0 deg runs dance()")
    assert "runs dance()" in six
    dance = (EXAMPLE / "spin.tactic").read_text().split("scene dance_floor")[0]
    with tempfile.TemporaryDirectory(dir=ROOT / "benchmarks") as tmp:  # (`use` reads below the repository)
        path = Path(tmp) / "dance_6v6.tactic"
        path.write_text(six.replace('use "../tactics/', 'use "../../tactics/') + dance)
        res = compile_paths([path], registry=registry)
        if res.diagnostics.errors:
            raise SystemExit(f"the 6 v 6 dance scene does not compile: {res.diagnostics}")
        out["full_6v6"] = res.library
    return out


def measure(lib: Any, scene: str, core: str, callbacks: bool, iterations: int, repeat: int, registry: Any
            ) -> tuple[float, str]:
    """(best microseconds of CPU per expansion, Stats.propagator) of ``repeat`` solves."""
    import runtime.native.controller as nc
    from runtime.planner import BGTPlanner, Budget, Problem
    from runtime.scene import build_scene
    from tactic_dsl import compile_condition

    original = nc.native_controller
    nc.native_controller = original if callbacks else functools.partial(original, callbacks=False)  # type: ignore
    try:
        run = build_scene(lib.scenes[scene], lib, registry=registry)
        p = Problem.from_scene(run, compile_condition("false"), "false", horizon=None)
        BGTPlanner(core=core).solve(p, Budget(iterations=20), 0)  # warm-up: compiles, the one-time native build
        best, why = float("inf"), ""
        for seed in range(repeat):
            t = time.process_time()
            r = BGTPlanner(core=core).solve(p, Budget(iterations=iterations), seed)
            best = min(best, (time.process_time() - t) / r.tree.expansions * 1e6)
            why = r.stats.propagator
        return best, why
    finally:
        nc.native_controller = original  # type: ignore[assignment]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--iterations", type=int, default=3000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    from runtime import core

    if core.native_module() is None:
        raise SystemExit("the native core is not built (scripts/build-native)")
    os.environ[core.ENV] = "native"  # the scenes' worlds on the native core (the planner names its core)
    from runtime.stp.registry import default_registry
    from tactic_dsl import compile_paths

    registry = default_registry()
    sys.path.insert(0, str(EXAMPLE))
    import spin_plugin  # noqa: F401  (registers Spin and ball_far, as `tactic --plugin spin_plugin` does)

    print(f"load {os.getloadavg()[0]:.1f}; {args.iterations} BK-BGT expansions per solve, best of {args.repeat}")
    for scene, lib in _libraries(registry).items():
        for label, c, cb in (("python core", "python", True), ("native, call backs", "native", True),
                             ("native, whole tactic in Python", "native", False)):
            us, why = measure(lib, scene, c, cb, args.iterations, args.repeat, registry)
            print(f"{scene:12s} {label:32s} {us:7.1f} us/expansion   {why or '(Python loop)'}")
    bench = compile_paths([ROOT / "benchmarks" / "scenes.tactic"], registry=registry).library
    us, why = measure(bench, "full_6v6", "native", True, args.iterations, args.repeat, registry)
    print(f"{'full_6v6':12s} {'native, attacker (no plugin)':32s} {us:7.1f} us/expansion   {why}")


if __name__ == "__main__":
    main()
