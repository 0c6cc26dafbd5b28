"""Digests of planner searches, pinned to the planner as it was before its tree was stored as flat arrays
(issue 11): for benchmark scenes, planners and seeds, a sha256 over the whole tree (every node's parent and
world state), the plan (actions, tactic states, poses) and the search statistics.

    python tests/golden_plans.py --write     # record tests/golden/plans.json from the code as it is

Only rewrite the file for an intended change of the search, and say so in the commit.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from runtime.planner import BGTPlanner, Budget, Problem, RRTPlanner, extract  # noqa: E402
from runtime.scene import build_scene  # noqa: E402
from tactic_dsl import compile_paths  # noqa: E402

GOLDEN = Path(__file__).parent / "golden" / "plans.json"
CASES = [(scene, planner, seed) for scene in ("navigate", "score_vs_keeper", "pass_vs_defenders", "full_6v6")
         for planner, seed in (("bgt", 0), ("bgt", 1), ("rrt", 0))]
ITERATIONS = 800


def digest(lib: Any, scene: str, planner: str, seed: int) -> str:
    p = Problem.from_scene(build_scene(lib.scenes[scene], lib))
    pl = BGTPlanner() if planner == "bgt" else RRTPlanner()
    res = pl.solve(p, Budget(iterations=ITERATIONS), seed)
    tree = res.tree
    h = hashlib.sha256()
    for j in range(len(tree)):
        h.update(repr((tree.parent[j], tree.ws[j])).encode())
    plan = extract(p, res).model_dump(exclude={"stats": {"elapsed", "expansions_per_second"}})
    h.update(json.dumps(plan, sort_keys=True).encode())
    for j in res.path:
        h.update(repr(tree.ctrl[j]).encode())
    h.update(repr((res.solved, res.best_node, res.best_score, res.stats.iterations, res.stats.rejected)).encode())
    return h.hexdigest()


def compute() -> dict[str, str]:
    lib = compile_paths([ROOT / "benchmarks" / "scenes.tactic"]).library
    return {f"{s}:{pl}:{seed}": digest(lib, s, pl, seed) for s, pl, seed in CASES}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="record the digests of the code as it is")
    args = ap.parse_args()
    d = compute()
    if args.write:
        tmp = GOLDEN.with_suffix(".tmp")
        tmp.write_text(json.dumps(d, indent=1, sort_keys=True) + "\n")
        tmp.replace(GOLDEN)
        print(f"wrote {len(d)} digests to {GOLDEN}")
    else:
        old = json.loads(GOLDEN.read_text())
        bad = [k for k in d if old.get(k) != d[k]]
        print(f"{len(d) - len(bad)} of {len(d)} searches as recorded" + (": differ " + ", ".join(bad) if bad else ""))


if __name__ == "__main__":
    main()
