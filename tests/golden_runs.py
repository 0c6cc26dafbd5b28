"""Digests of tactic runs, pinned to the behaviour of the tactic runtime as it was before it was compiled for
speed (issue 11): every scene of the library, examples and benchmarks, from its own start and from seeded
perturbations of it (robots, ball and ball velocity moved), rolled out for a few seconds. A digest covers every
frame's actions, every agent's tactic state (state, entry time, samples, skill variables, busy flag), the
switches and the world.

    python tests/golden_runs.py --write     # record tests/golden/tactic_runs.json from the code as it is

Only rewrite the file for an intended change of behaviour, and say so in the commit.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from runtime.rollout import rollout  # noqa: E402
from runtime.scene import SceneError, build_scene  # noqa: E402
from tactic_dsl import compile_paths  # noqa: E402
from tactic_dsl import model as m  # noqa: E402

GOLDEN = Path(__file__).parent / "golden" / "tactic_runs.json"
FILES = [*sorted((ROOT / "tactics").glob("*.scene")), *sorted((ROOT / "examples").glob("*.scene")),
         ROOT / "benchmarks" / "scenes.tactic", ROOT / "benchmarks" / "teams.tactic"]
SEEDS = 3  # seed 0: the scene as written; 1, 2: perturbed
SECONDS = 3.0


def perturbed(scene: m.Scene, seed: int) -> m.Scene:
    """The scene with its robots and ball moved by seeded noise (seed 0: unchanged)."""
    if seed == 0:
        return scene
    rng = np.random.default_rng(1000 + seed)
    lim_x, lim_y = (5.6, 4.1) if scene.division == "A" else (4.2, 2.7)

    def clamp(v: float, lim: float) -> float:
        return max(-lim, min(lim, v))

    robots = [p.model_copy(update={"x": clamp(p.x + 0.4 * rng.standard_normal(), lim_x),
                                   "y": clamp(p.y + 0.4 * rng.standard_normal(), lim_y),
                                   "theta": p.theta + rng.standard_normal()}) for p in scene.robots]
    ball = (clamp(scene.ball[0] + 0.5 * rng.standard_normal(), lim_x),
            clamp(scene.ball[1] + 0.5 * rng.standard_normal(), lim_y))
    vel = (float(rng.standard_normal()), float(rng.standard_normal()))
    return scene.model_copy(update={"robots": robots, "ball": ball, "ball_velocity": vel})


def _r(v: Any) -> str:
    return repr(v)


def digest(scene: m.Scene, lib: m.Library, seed: int) -> str:
    """sha256 over a rollout of the (perturbed) scene: actions, tactic states, switches and world per frame."""
    h = hashlib.sha256()
    sc = perturbed(scene, seed)
    try:
        run = build_scene(sc, lib)
    except SceneError as e:  # a perturbation that cannot be set up is recorded as such
        return "scene error: " + str(e).split(":")[-1].strip()

    def on_frame(ws: Any, states: tuple[Any, ...]) -> None:
        h.update(_r(states).encode())

    ro = rollout(run, seed, min(SECONDS, sc.duration), on_frame=on_frame)
    for ws, acts in zip(ro.frames[1:], ro.actions, strict=True):
        h.update(_r(ws).encode())
        h.update(_r(sorted(acts.items())).encode())
    h.update(_r(ro.switches).encode())
    return h.hexdigest()


def compute() -> dict[str, str]:
    out: dict[str, str] = {}
    for f in FILES:
        lib = compile_paths([f]).library
        for name in sorted(lib.scenes):
            for seed in range(SEEDS):
                out[f"{f.relative_to(ROOT)}:{name}:{seed}"] = digest(lib.scenes[name], lib, seed)
    return out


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
        print(f"{len(d) - len(bad)} of {len(d)} runs as recorded" + (": differ " + ", ".join(bad) if bad else ""))


if __name__ == "__main__":
    main()
