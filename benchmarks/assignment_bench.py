"""Benchmark of role assignment (runtime/stp/assignment.py; a script, not a test).

Prints the CPU time of one assignment of N robots to N roles (the goal: 11 to 11 well under 1 ms), for
* "distinct": every role with its own anchor, robots and anchors drawn uniformly on a Division B field;
* "ball": every role anchored at the ball (the roles share out the robots nearest first);
* "grid": robots and anchors on a 1 m grid (many exact ties, the tie rule's worst case);
and, for N <= 8, the permutation search it replaced (``assignment.brute_force``) and the ratio. The same
seeded draws every run (numpy Generator, seed 0). Then play selection (runtime/stp/playbook.py): the CPU time of
one controller frame of 11 robots under a playbook of 10 entries (the director's choice plus the robots' ticks)
against the same play run by a scene's `play`, and of a switch (the new play's roles assigned and bound).

Usage: python benchmarks/assignment_bench.py [--robots N ...] [--repeat R]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from runtime.stp.assignment import assign, brute_force


def costs(kind: str, n: int, rng: np.random.Generator) -> np.ndarray:
    robots = rng.uniform((-4.5, -3.0), (4.5, 3.0), (n, 2))
    if kind == "distinct":
        anchors = rng.uniform((-4.5, -3.0), (4.5, 3.0), (n, 2))
    elif kind == "ball":
        anchors = np.repeat(rng.uniform((-4.5, -3.0), (4.5, 3.0), (1, 2)), n, axis=0)
    else:
        robots = rng.integers(-4, 5, (n, 2)).astype(float)
        anchors = rng.integers(-4, 5, (n, 2)).astype(float)
    return np.array([[math.hypot(rx - ax, ry - ay) for rx, ry in robots] for ax, ay in anchors])


def cpu_per_call(f: object, matrices: list[np.ndarray], repeat: int) -> float:
    t0 = time.process_time()
    for _ in range(repeat):
        for c in matrices:
            f(c)  # type: ignore[operator]
    return (time.process_time() - t0) / (repeat * len(matrices))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", type=int, nargs="+", default=[6, 8, 11])
    ap.add_argument("--repeat", type=int, default=20, help="rounds over 20 drawn problems (default 20)")
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    assign(np.eye(2))  # load the compiled Hungarian once
    print(f"{'kind':>9} {'N':>3} {'assignment':>12} {'brute force':>12} {'ratio':>8}  same result")
    for n in args.robots:
        for kind in ("distinct", "ball", "grid"):
            matrices = [costs(kind, n, rng) for _ in range(20)]
            t = cpu_per_call(assign, matrices, args.repeat)
            line = f"{kind:>9} {n:>3} {t * 1e3:>9.3f} ms"
            if n <= 8:
                brute_rounds = max(1, args.repeat // 20) if n >= 8 else args.repeat
                tb = cpu_per_call(brute_force, matrices[:5] if n >= 8 else matrices, brute_rounds)
                same = all(assign(c) == brute_force(c) for c in (matrices[:5] if n >= 8 else matrices))
                line += f" {tb * 1e3:>9.3f} ms {tb / t:>7.0f}x  {'yes' if same else 'NO'}"
            else:
                line += f" {'-':>12} {'-':>8}  (brute force: {math.perm(n, n):,} permutations)"
            print(line)
            if n == 11:
                print(f"{'':>13} {t * 1e3:.3f} ms of CPU time is {t / 1e-3:.2f} of the 1 ms goal")
    selection_bench(args.repeat)


PLAYBOOK = """
tactic hold(spot: point = (0 m, 0 m)) {
  start go
  state go = GoTo(target = spot) { stay }
}
play eleven() {
ROLES
}
playbook book {
  when halted -> eleven() priority 100
  when stopped -> eleven() priority 10
  when our_kickoff -> eleven()
  when their_kickoff -> eleven()
  when our_free_kick -> eleven()
  when their_free_kick -> eleven()
  when our_penalty or their_penalty -> eleven()
  when our_ball_placement -> eleven()
  when running -> eleven() hold 0.5 s
  otherwise -> eleven()
}
scene with_play {
ROBOTS
  play eleven()
}
scene with_playbook {
ROBOTS
  playbook book
}
"""


def selection_bench(repeat: int) -> None:
    """A frame under a playbook against the same play bound once; a switch of plays."""
    from runtime.game.state import GameSituation, GameState
    from runtime.scene import build_scene
    from runtime.world.types import WorldState
    from tactic_dsl import compile_source

    roles = "\n".join(f"  role r{i} = hold(spot = ({i * 0.3 - 1.5:.1f} m, {(-1) ** i * 0.5:.1f} m))" for i in range(11))
    robots = "\n".join(f"  robot {i} at ({-4 + i * 0.5:.1f} m, {(-1) ** i * 1.5:.1f} m)" for i in range(11))
    lib = compile_source(PLAYBOOK.replace("ROLES", roles).replace("ROBOTS", robots))
    frames = 30 * repeat
    per_frame = {}
    for name in ("with_play", "with_playbook"):
        run = build_scene(lib.scenes[name], lib)
        ctl, rng, ws = run.controller, np.random.default_rng(0), run.world.state()
        states = ctl.initial(ws, rng)
        _, states, _, _ = ctl.act(ws, states, rng)
        t0 = time.process_time()
        for _ in range(frames):
            _, states, _, _ = ctl.act(ws, states, rng)
        per_frame[name] = (time.process_time() - t0) / frames
    print(f"\nplay selection, 11 robots, a playbook of 10 entries: {per_frame['with_playbook'] * 1e3:.3f} ms a frame "
          f"(the play alone: {per_frame['with_play'] * 1e3:.3f} ms; the playbook's share "
          f"{(per_frame['with_playbook'] - per_frame['with_play']) * 1e3:.3f} ms)")
    run = build_scene(lib.scenes["with_playbook"], lib)
    ctl, rng, ws = run.controller, np.random.default_rng(0), run.world.state()
    states = ctl.initial(ws, rng)
    _, states, _, _ = ctl.act(ws, states, rng)
    stop = WorldState(ws.t, ws.ball, ws.robots, GameSituation(state=GameState.stop))
    t0 = time.process_time()
    for k in range(repeat):
        _, states, _, _ = ctl.act(stop if k % 2 == 0 else ws, states, rng)  # a switch of plays every frame
    switch = (time.process_time() - t0) / repeat
    print(f"a switch of plays (11 roles assigned by the Hungarian method, tactics restarted): {switch * 1e3:.3f} ms")


if __name__ == "__main__":
    main()
