"""Frame jitter of the 60 Hz loop around a tree rebuild (issue 10): a script, not a test.

    python benchmarks/loop_jitter.py [--seconds 12] [--max-nodes 12000] [--format json]

`tactic run --sim` on examples/attacker.scene with an unreachable goal, so the search never ends and its tree
fills up to ``--max-nodes``; then the planner starts a new tree and drops the old one. Dropping a big tree at
once holds the interpreter (131 ms for 40,000 nodes in the issue): the loop thread sends nothing meanwhile.
The planner frees dropped trees in chunks of ``free_chunk`` nodes. Both modes run here, one after the other in
this process, on wall time: the gaps between loop frames (the time from one frame's start to the next),
overall and in the 0.5 s after each rebuild, and how many frames came later than 1.5 periods. Wall times move
with the machine's load; the modes are compared moments apart.
"""

from __future__ import annotations

import argparse
import gc
import json
import statistics
import sys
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
from runtime.world.field import Field  # noqa: E402
from tactic_dsl import compile_condition  # noqa: E402

PERIOD = 1 / 60


def run(seconds: float, max_nodes: int, free_chunk: int) -> dict[str, Any]:
    scene, lib = load_scene(str(ROOT / "examples" / "attacker.scene"), None)
    goal = compile_condition("false", where="benchmark")
    start = build_scene(scene, lib)
    planner = LivePlanner(scene_problem_factory(scene, lib, goal, "none"), BGTPlanner(),
                          Budget(iterations=10**9, seconds=PERIOD), seed=7, field=Field.division(scene.division),
                          threaded=True, scene_ids=start.world.robot_ids, max_nodes=max_nodes,
                          free_chunk=free_chunk)
    src = _SceneSimSource(Problem.from_scene(build_scene(scene, lib), goal, "none"), "blue", "blue", 7)
    starts: list[float] = []
    trees: list[int] = []

    def on_frame(rec: Any) -> None:
        starts.append(rec.t)
        trees.append(planner._tree_serial)

    gc.collect()
    try:
        with live_interpreter():  # as tactic run
            rep = run_loop(src, planner, MockTransport(), duration=seconds, robot_ids=[0], budget=float("inf"),
                           on_frame=on_frame)
    finally:
        planner.close()
    gaps = [b - a for a, b in zip(starts, starts[1:], strict=False)]
    rebuild_frames = [i for i in range(1, len(trees)) if trees[i] != trees[i - 1] and trees[i - 1] > 0]
    near = [gaps[j] for i in rebuild_frames for j in range(i - 1, min(len(gaps), i + 30))]
    late = sum(g > 1.5 * PERIOD for g in gaps)
    return {"free_chunk": free_chunk, "frames": rep.frames, "trees": planner.replans,
            "rebuilds_seen": len(rebuild_frames), "freed_chunks": planner.freed_chunks,
            "gap_max_ms": max(gaps) * 1e3 if gaps else 0.0,
            "gap_p99_ms": statistics.quantiles(gaps, n=100)[98] * 1e3 if len(gaps) >= 100 else 0.0,
            "gap_max_near_rebuild_ms": max(near) * 1e3 if near else 0.0,
            "late_frames": late, "stop_frames": rep.stop_frames}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=12.0)
    ap.add_argument("--max-nodes", type=int, default=12000)
    ap.add_argument("--format", choices=["text", "json"], default="text")
    args = ap.parse_args(argv)
    rows = [run(args.seconds, args.max_nodes, 1000), run(args.seconds, args.max_nodes, 10**9)]
    if args.format == "json":
        print(json.dumps(rows, indent=2))
        return 0
    print(f"loop frame gaps, {args.seconds:g} s per mode, trees of {args.max_nodes} nodes dropped on rebuild "
          f"(period {PERIOD * 1e3:.1f} ms)")
    print(f"{'mode':<22}{'frames':>7}{'trees':>6}{'max gap':>10}{'p99 gap':>10}{'max near rebuild':>18}"
          f"{'late':>6}")
    for r, name in zip(rows, ("chunks of 1000", "all at once"), strict=True):
        print(f"{name:<22}{r['frames']:>7}{r['trees']:>6}{r['gap_max_ms']:>8.1f}ms{r['gap_p99_ms']:>8.1f}ms"
              f"{r['gap_max_near_rebuild_ms']:>16.1f}ms{r['late_frames']:>6}")
    a, b = rows
    if a["gap_max_near_rebuild_ms"] > 0:
        print(f"ratio of the max gap near a rebuild, all at once / chunked: "
              f"{b['gap_max_near_rebuild_ms'] / a['gap_max_near_rebuild_ms']:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
