"""Benchmark of the physics world on a Division B 6 vs 6 scene (a script, not a test).

Prints, all measured in this process:
  * frames/s      - SimWorld.step(actions, 1/60) in sequence (a simulation run);
  * expansions/s  - one planner expansion: restore(node) + act + step + snapshot + contacts;
  * the ceiling   - bare ``space.step`` on the same bodies (the same substeps, no Python around it),
and the ratios to the ceiling, plus the cost of the pieces (restore, snapshot, state, canonical reset).

Two scenes: "open play" (nothing touches) and "scrum" (a dribbled ball squeezed between two robots, robots
pressed into a wall: 4-5 touching pairs every step).

Usage: python benchmarks/world_bench.py [--substeps N] [--seconds S] [--scene NAME]
"""

from __future__ import annotations

import argparse
import math
import platform
import random
import time
from collections.abc import Callable

import pymunk

from runtime.world import BallState, Field, RobotAction, RobotId, SimWorld


def open_play(substeps: int) -> SimWorld:
    """6 blue robots attacking toward +x, 6 yellow defending, spread out: nothing touches (typical of a
    planner's tree between duels); the ball rolls."""
    field = Field.division("B")
    robots: dict[RobotId, tuple[float, float, float]] = {}
    blue = [(-4.0, 0.0, 0.0), (-2.5, 1.5, 0.0), (-2.5, -1.5, 0.0), (-1.0, 0.5, 0.0), (-0.5, 2.0, 0.0),
            (-0.5, -2.0, 0.0)]
    yellow = [(4.0, 0.0, math.pi), (2.5, 1.0, math.pi), (2.5, -1.0, math.pi), (1.2, 0.0, math.pi),
              (1.5, 2.2, math.pi), (1.5, -2.2, math.pi)]
    for i, p in enumerate(blue):
        robots[RobotId("blue", i)] = p
    for i, p in enumerate(yellow):
        robots[RobotId("yellow", i)] = p
    return SimWorld(field, robots, BallState(0.0, 0.0, 1.0, 0.3), substeps=substeps)


def open_play_actions(world: SimWorld, rng: random.Random) -> list[RobotAction]:
    return [RobotAction(vx=rng.uniform(-0.8, 0.8), vy=rng.uniform(-0.8, 0.8), w=rng.uniform(-1, 1))
            for _ in world.robot_ids]


def scrum(substeps: int) -> SimWorld:
    """The same teams with bodies touching all the time: blue3 dribbles the ball into yellow3, which pushes
    back (ball squeezed between them); blue4 and yellow4 press into the top wall; the others drive around."""
    field = Field.division("B")
    wy = field.wall_y
    robots: dict[RobotId, tuple[float, float, float]] = {}
    blue = [(-3.5, 0.0, 0.0), (-1.5, 1.2, 0.0), (-1.5, -1.2, 0.0), (0.3, 0.0, 0.0), (0.8, wy - 0.1, 0.0),
            (0.8, -1.5, 0.5)]
    yellow = [(4.3, 0.0, math.pi), (2.0, 0.8, math.pi), (2.0, -0.8, math.pi), (0.3 + 2 * 0.0945, 0.0, math.pi),
              (1.2, wy - 0.1, math.pi), (3.0, -2.0, math.pi)]
    for i, p in enumerate(blue):
        robots[RobotId("blue", i)] = p
    for i, p in enumerate(yellow):
        robots[RobotId("yellow", i)] = p
    return SimWorld(field, robots, BallState(0.3945, 0.0), substeps=substeps)


def scrum_actions(world: SimWorld, rng: random.Random) -> list[RobotAction]:
    """One frame of actions, in robot_ids order (the fast form of step's argument)."""
    acts = []
    for rid in world.robot_ids:
        if rid == RobotId("blue", 3):
            acts.append(RobotAction(vx=0.8, w=rng.uniform(-0.3, 0.3), dribbler=True))
        elif rid == RobotId("yellow", 3):
            acts.append(RobotAction(vx=0.6, vy=rng.uniform(-0.2, 0.2)))
        elif rid.id == 4:
            acts.append(RobotAction(vx=rng.uniform(-0.3, 0.3), vy=1.0, frame="field"))
        else:
            acts.append(RobotAction(vx=rng.uniform(-1, 1), vy=rng.uniform(-1, 1), w=rng.uniform(-2, 2)))
    return acts


SCENES: dict[str, tuple[Callable[[int], SimWorld], Callable[[SimWorld, random.Random], list[RobotAction]]]] = {
    "open play": (open_play, open_play_actions),
    "scrum": (scrum, scrum_actions),
}


def rate(fn: Callable[[], object], seconds: float) -> float:
    """Calls per second of ``fn``: best of five runs of about seconds/5 each, in CPU time of this process
    (steadier than wall time when other processes share the cores)."""
    clock = time.process_time
    n = 1
    while True:  # calibrate
        t0 = clock()
        for _ in range(n):
            fn()
        el = clock() - t0
        if el > 0.05:
            break
        n *= 2
    per_run = max(1, int(n * (seconds / 5) / el))
    best = 0.0
    for _ in range(5):
        t0 = clock()
        for _ in range(per_run):
            fn()
        best = max(best, per_run / max(clock() - t0, 1e-9))
    return best


def measure(name: str, substeps: int, seconds: float) -> None:
    make, actions_for = SCENES[name]
    dt = 1 / 60
    rng = random.Random(7)
    world = make(substeps)
    acts = [actions_for(world, rng) for _ in range(64)]
    for a in acts[:30]:  # settle
        world.step(a, dt)
    contacts_now = len(world.step(acts[0], dt))
    root = world.snapshot()

    # tree-like node pool: expansions restore a random saved node and save the child
    nodes = [root]
    for i in range(32):
        world.restore(nodes[rng.randrange(len(nodes))])
        world.step(acts[i % 64], dt)
        nodes.append(world.snapshot())
    order = [rng.randrange(len(nodes)) for _ in range(4096)]
    counter = [0]
    ncontacts = [0, 0]

    def expansion() -> None:
        i = counter[0] = (counter[0] + 1) & 4095
        world.restore(nodes[order[i]])
        contacts = world.step(acts[i & 63], dt)
        world.snapshot()
        ncontacts[0] += len(contacts)
        ncontacts[1] += 1

    world.restore(root)
    fi = [0]

    def frame() -> None:
        fi[0] = (fi[0] + 1) & 63
        world.step(acts[fi[0]], dt)

    frames = rate(frame, seconds)
    expansions = rate(expansion, seconds)

    # ceiling: bare space.step over the same bodies (same substeps), no servo, no resets, no Python
    space: pymunk.Space = world.space
    h = dt / substeps

    def bare() -> None:
        for _ in range(substeps):
            space.step(h)

    world.restore(root)
    ceiling = rate(bare, seconds)

    world.restore(root)
    snap = world.snapshot()
    t_restore = 1e6 / rate(lambda: world.restore(snap), seconds / 2)
    t_snapshot = 1e6 / rate(world.snapshot, seconds / 2)

    def restore_and_state() -> None:
        world.restore(snap)
        world.state()

    t_state = 1e6 / rate(restore_and_state, seconds / 2) - t_restore
    t_reset = 1e6 / rate(world._canonical_reset, seconds / 2)

    print(f"{name}: touching pairs {contacts_now} at the root, "
          f"{ncontacts[0] / max(1, ncontacts[1]):.1f} per expansion on average")
    print(f"  ceiling, bare space.step x{substeps}:   {ceiling:10.0f} frames/s  ({1e6 / ceiling:6.1f} us)")
    print(f"  SimWorld.step (simulation):      {frames:10.0f} frames/s  ({1e6 / frames:6.1f} us)"
          f"  ratio to ceiling {frames / ceiling:.2f}")
    print(f"  expansion (restore+act+step+save+contacts): {expansions:8.0f} /s  ({1e6 / expansions:6.1f} us)"
          f"  ratio to ceiling {expansions / ceiling:.2f}")
    print(f"  pieces: restore {t_restore:.1f} us, snapshot {t_snapshot:.1f} us, "
          f"canonical reset {t_reset:.1f} us, state() {t_state:.1f} us (uncached)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--substeps", type=int, default=4)
    ap.add_argument("--seconds", type=float, default=3.0, help="time budget per measurement")
    ap.add_argument("--scene", choices=[*SCENES, "all"], default="all")
    args = ap.parse_args()
    print(f"world benchmark: Division B, 6 vs 6, dt = 1/60 s, {args.substeps} substeps, CPU time "
          f"(python {platform.python_version()}, pymunk {pymunk.version})")
    for name in SCENES if args.scene == "all" else [args.scene]:
        measure(name, args.substeps, args.seconds)


if __name__ == "__main__":
    main()
