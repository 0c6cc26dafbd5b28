"""Snapshots: restore is exact. Stepping from a restored snapshot is bit-identical to stepping from the original,
whatever the world did in between, with bodies in contact, a held ball, a chip in the air, a recharging kicker."""

from __future__ import annotations

import math
import random

import pytest

from runtime.world import BallState, Contact, Field, PhysicsWorld, RobotAction, RobotId, SimWorld, Snapshot, WorldState

DT = 1 / 60
FIELD = Field.division("B")
IDS = [RobotId("blue", i) for i in range(6)] + [RobotId("yellow", i) for i in range(6)]


def scrum(**kw: object) -> SimWorld:
    """6 vs 6 with bodies in contact: a row of robots pressed against the top wall and each other, two robots
    pushing head-on, one dribbling the ball into an opponent."""
    init: dict[RobotId, tuple[float, float, float]] = {}
    for k in range(5):
        init[IDS[k]] = (-1.0 + 0.181 * k, FIELD.wall_y - 0.092, 0.1 * k)
    init[IDS[5]] = (1.0, 0.0, 0.0)
    init[IDS[6]] = (1.3, 0.0, math.pi)
    init[IDS[7]] = (-2.0, -1.0, 0.0)
    init[IDS[8]] = (-1.7, -1.0, math.pi)
    for k in range(9, 12):
        init[IDS[k]] = (3.0, -2.0 + 0.5 * (k - 9), math.pi)
    return SimWorld(FIELD, init, BallState(-1.0 + 0.0945 + 0.2, -2.4), **kw)  # type: ignore[arg-type]


def actions(rng: random.Random, frame: int) -> dict[RobotId, RobotAction]:
    acts = {}
    for k, rid in enumerate(IDS):
        if k < 5:  # press into the wall and sideways into each other
            acts[rid] = RobotAction(vx=rng.uniform(-0.5, 0.5), vy=2.0, w=rng.uniform(-1, 1), frame="field")
        elif k in (5, 6):  # head-on push
            acts[rid] = RobotAction(vx=1.0, w=rng.uniform(-0.5, 0.5))
        elif k in (7, 8):
            acts[rid] = RobotAction(vx=1.5, dribbler=True, kick_speed=3.0 if frame % 40 == 39 else 0.0,
                                    chip=frame % 80 == 79)
        else:
            acts[rid] = RobotAction(vx=rng.uniform(-2, 2), vy=rng.uniform(-2, 2), w=rng.uniform(-5, 5),
                                    dribbler=True)
    return acts


def trace(w: SimWorld, acts: list[dict[RobotId, RobotAction]]) -> list[tuple[Snapshot, list[Contact], WorldState]]:
    out = []
    for a in acts:
        contacts = w.step(a, DT)
        out.append((w.snapshot(), contacts, w.state()))
    return out


def test_restore_is_bit_identical_after_unrelated_steps_with_bodies_in_contact() -> None:
    rng = random.Random(3)
    plan = [actions(rng, i) for i in range(200)]
    w = scrum()
    for a in plan[:40]:
        w.step(a, DT)
    assert len(w.last_contacts) >= 5, "the scene should have bodies in contact at the snapshot"
    snap = w.snapshot()
    reference = trace(w, plan[40:160])
    assert any(c for _, c, _ in reference)
    for junk_seed in (11, 12):
        junk = random.Random(junk_seed)
        for i in range(50):  # unrelated history: different actions, other contacts, kicks
            w.step(actions(junk, i), DT)
        w.restore(snap)
        again = trace(w, plan[40:160])
        for i, (x, y) in enumerate(zip(reference, again, strict=True)):
            assert x[0] == y[0], f"snapshots differ {i} steps after the restore"
            assert x[1] == y[1], f"contacts differ {i} steps after the restore"  # floats compared exactly
            assert x[2] == y[2]


@pytest.mark.parametrize("options", [{}, {"substeps": 1}, {"servo_every_substep": True}])
def test_restore_into_a_second_world_built_the_same_way_is_bit_identical(options: dict[str, object]) -> None:
    rng = random.Random(5)
    plan = [actions(rng, i) for i in range(120)]
    a = scrum(**options)
    for p in plan[:30]:
        a.step(p, DT)
    snap = a.snapshot()
    reference = trace(a, plan[30:])
    b = scrum(**options)
    b.step(actions(random.Random(9), 0), DT)
    b.restore(snap)
    assert trace(b, plan[30:]) == reference


def test_snapshot_holds_time_dribbler_kicker_and_flight_state() -> None:
    b0 = RobotId("blue", 0)
    w = SimWorld(FIELD, {b0: (-1.0, 0.0, 0.0)}, BallState(-0.7, 0.0))
    for _ in range(60):
        w.step({b0: RobotAction(vx=0.5, dribbler=True)}, DT)
    assert w.holds_ball(b0)
    held = w.snapshot()
    t_held = w.time
    w.step({b0: RobotAction(kick_speed=4.0, chip=True)}, DT)
    for _ in range(5):
        w.step({}, DT)
    assert w.ball_state().z > 0 and not w.kicker_ready(b0) and not w.holds_ball(b0)
    flying = w.snapshot()
    after_flight = trace(w, [{}] * 60)
    w.restore(held)
    assert w.time == t_held and w.holds_ball(b0) and w.kicker_ready(b0) and w.ball_state().z == 0.0
    w.restore(flying)
    assert w.ball_state().z > 0 and not w.kicker_ready(b0)
    assert trace(w, [{}] * 60) == after_flight


def test_world_satisfies_the_backend_protocol() -> None:
    w: PhysicsWorld = scrum()  # checked by mypy
    assert w.field is FIELD and w.robot_ids == tuple(sorted(IDS)) and w.time == 0.0
    s = w.snapshot()
    w.step({}, DT)
    assert w.time == DT and w.state().t == DT
    w.restore(s)
    assert w.time == 0.0 and w.state().t == 0.0


def test_snapshots_are_cheap_immutable_values() -> None:
    w = scrum()
    s1 = w.snapshot()
    w.step({}, DT)
    s2 = w.snapshot()
    assert s1 != s2 and w.snapshot() == s2
    hash(s1)  # hashable, immutable: safe to keep thousands in a tree
    w.restore(s1)
    assert w.snapshot() == s1
    other = SimWorld(FIELD, {IDS[0]: (0.0, 0.0, 0.0)})
    with pytest.raises(ValueError, match="different world"):
        other.restore(s1)


def test_restore_is_exact_when_the_snapshot_is_taken_mid_impact() -> None:
    """Snapshot on the frame a fast ball hits a robot, while two robots pushing each other still overlap by
    1 cm (the contact solver's pending position correction is then large); the unrelated history also ends in
    impacts and overlaps."""
    b0, y0, y1 = RobotId("blue", 0), RobotId("yellow", 0), RobotId("yellow", 1)

    def world() -> SimWorld:
        return SimWorld(FIELD, {b0: (0.0, 0.0, 0.0), y0: (0.136, 0.0, math.pi), y1: (0.0, 1.0, 0.0)},
                        BallState(-1.0, 1.0, 7.0, 0.0))

    push = {b0: RobotAction(vx=3.0), y0: RobotAction(vx=3.0)}
    w = world()
    hist = []
    while not any(c.a == "ball" for c in w.last_contacts):
        hist.append(w.step(push, DT))
        assert len(hist) < 30
    assert ("blue0", "yellow0") in {(c.a, c.b) for c in w.last_contacts}
    snap = w.snapshot()
    reference = trace(w, [push] * 40)
    # unrelated history ending in other impacts: the ball slams into the wall, the robots twist their scrum
    for _ in range(20):
        w.step({b0: RobotAction(vx=3.0, w=2.0), y0: RobotAction(vx=3.0, w=-2.0)}, DT)
    w.set_ball(BallState(0.5, FIELD.wall_y - 0.1, 0.0, 8.0))
    w.set_robot(y1, (w.robot_state(b0).x, w.robot_state(b0).y + 0.17, 0.0))  # overlapping blue0
    w.step({b0: RobotAction(vx=3.0, w=2.0), y0: RobotAction(vx=3.0, w=-2.0)}, DT)
    assert {"ball", "blue0"} <= {c.a for c in w.last_contacts}
    w.restore(snap)
    assert trace(w, [push] * 40) == reference
