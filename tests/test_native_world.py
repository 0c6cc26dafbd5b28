"""The native world step (issue 25) against the Python reference: over random worlds (0-22 robots of both teams,
varied specs, fast balls, chips in flight, kicks, dribbling, pushes, walls and goals, servo_every_substep, other
substeps and iterations) and random action sequences, both cores give the same snapshot bytes, contacts and
states after every step, bit for bit; restoring then stepping equals stepping straight on; snapshots move
between the cores; bad input gets the same clear errors."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from runtime.core import native_module
from runtime.world import BallState, Field, RobotAction, RobotId, SimWorld
from runtime.world.spec import BallSpec, RobotSpec

pytestmark = pytest.mark.skipif(
    native_module() is None or not hasattr(native_module(), "NativeWorld"),
    reason="the native core is not built (scripts/build-native)")

FIELD = Field.division("B")
DTS = (1 / 60, 1 / 30, 0.01, 0.05)
SPECS = (
    RobotSpec(),
    RobotSpec(max_speed=4.0, max_accel=6.0, max_decel=8.0, kick_gain=0.9, linear_damping=0.5, angular_damping=1.0),
    RobotSpec(mass=2.2, inertia=0.02, max_kick_speed=8.0, max_chip_speed=5.0, kick_recharge_time=0.0,
              dribbler_hold_distance=0.09, dribbler_max_accel=8.0, polygon_arc_vertices=10),
    RobotSpec(radius=0.085, center_to_dribbler=0.06, restitution=0.2, friction=0.6, chip_angle=0.5),
)


def random_world(rng: np.random.Generator, core: str, n_blue: int, n_yellow: int, **kw: Any) -> SimWorld:
    """A world of ``n_blue + n_yellow`` robots from ``rng``: some at the ball facing it (dribblers, kickers),
    some against each other or the walls, the ball maybe fast, in a goal mouth or in flight."""
    ids = [RobotId("blue", i) for i in range(n_blue)] + [RobotId("yellow", i) for i in range(n_yellow)]
    hx, hy = FIELD.wall_x, FIELD.wall_y
    kind = rng.integers(4)
    if kind == 0:  # near a goal, heading in
        ball = (float(rng.uniform(3.5, 4.6)) * (1 if rng.random() < 0.5 else -1), float(rng.uniform(-0.6, 0.6)))
    elif kind == 1:  # near a wall
        side = float(rng.choice([-1, 1]))
        ball = (float(rng.uniform(-hx + 0.05, hx - 0.05)), side * float(rng.uniform(hy - 0.3, hy - 0.03)))
    else:
        ball = (float(rng.uniform(-4, 4)), float(rng.uniform(-2.8, 2.8)))
    speed = float(rng.choice([0.0, 0.0, rng.uniform(0, 2), rng.uniform(2, 12)]))
    ang = float(rng.uniform(-math.pi, math.pi))
    bvx, bvy = speed * math.cos(ang), speed * math.sin(ang)
    z = float(rng.choice([0.0, 0.0, 0.0, rng.uniform(0.0, 0.5)]))
    specs = {rid: SPECS[int(rng.integers(len(SPECS)))] for rid in ids} if rng.random() < 0.5 else None
    init: dict[RobotId, Any] = {}
    for rid in ids:
        sp = (specs or {}).get(rid, SPECS[0])
        r = rng.random()
        if r < 0.3:  # at the ball, facing it (the ball in or near the dribbler box)
            th = float(rng.uniform(-math.pi, math.pi))
            d = sp.center_to_dribbler + 0.0215 + float(rng.uniform(-0.002, 0.01))
            x, y = ball[0] - d * math.cos(th), ball[1] - d * math.sin(th)
            th += float(rng.normal(0, 0.05))
        elif r < 0.5 and init:  # against another robot
            ox, oy = next(iter(init.values()))[:2]
            th = float(rng.uniform(-math.pi, math.pi))
            x, y = ox + 0.17 * math.cos(th), oy + 0.17 * math.sin(th)
        else:
            x, y, th = float(rng.uniform(-hx + 0.1, hx - 0.1)), float(rng.uniform(-hy + 0.1, hy - 0.1)), \
                float(rng.uniform(-4, 4))  # angles outside [-pi, pi] too
        if rng.random() < 0.4:
            init[rid] = (x, y, th, float(rng.normal(0, 1.5)), float(rng.normal(0, 1.5)), float(rng.normal(0, 4)))
        else:
            init[rid] = (x, y, th)
    return SimWorld(FIELD, init, BallState(ball[0], ball[1], bvx, bvy, z), robot_specs=specs, core=core,
                    robot_spec=SPECS[0], ball_spec=BallSpec(damping=float(rng.choice([0.0, 0.3]))), **kw)


def random_actions(rng: np.random.Generator, ids: tuple[RobotId, ...], as_map: bool) -> Any:
    """One step's actions: field- or robot-frame velocities, kicks and chips, dribbling, some robots without one."""
    acts: list[RobotAction | None] = []
    for _ in ids:
        r = rng.random()
        if r < 0.1:
            acts.append(None)
            continue
        kick = float(rng.choice([0.0, 0.0, 0.0, rng.uniform(0.5, 9.0)]))
        acts.append(RobotAction(float(rng.normal(0, 2)), float(rng.normal(0, 2)), float(rng.normal(0, 8)),
                                "field" if rng.random() < 0.5 else "robot", kick, bool(rng.random() < 0.3),
                                bool(rng.random() < 0.5)))
    if as_map:
        return {rid: a for rid, a in zip(ids, acts, strict=True) if a is not None}
    return acts


def assert_same(a: SimWorld, b: SimWorld, where: str) -> None:
    assert a.snapshot() == b.snapshot(), f"{where}: snapshots differ"
    assert a.state() == b.state(), f"{where}: states differ"
    assert a.last_contacts == b.last_contacts, f"{where}: contacts differ"
    assert a.state_of(b.snapshot()) == b.state(), f"{where}: state_of differs"


world_args = st.fixed_dictionaries({
    "seed": st.integers(0, 2**32 - 1),
    "n_blue": st.integers(0, 11),
    "n_yellow": st.integers(0, 11),
    "substeps": st.sampled_from([1, 2, 4, 4, 7]),
    "iterations": st.sampled_from([10, 10, 4, 17]),
    "servo_every_substep": st.booleans(),
    "max_ball_travel": st.sampled_from([0.02, 0.02, 0.05]),
})


@settings(max_examples=120)
@given(world_args)
def test_both_cores_step_alike(args: dict[str, Any]) -> None:
    """Stepping random worlds under random actions: identical snapshots, states and contacts after every step."""
    seed = args.pop("seed")
    n_blue, n_yellow = args.pop("n_blue"), args.pop("n_yellow")
    py = random_world(np.random.default_rng(seed), "python", n_blue, n_yellow, **args)
    nat = random_world(np.random.default_rng(seed), "native", n_blue, n_yellow, **args)
    assert (py.core, nat.core) == ("python", "native")
    assert_same(py, nat, "built")
    rng = np.random.default_rng(seed + 1)
    for k in range(12):
        acts = random_actions(rng, py.robot_ids, bool(rng.random() < 0.5))
        dt = float(DTS[int(rng.integers(len(DTS)))])
        if rng.random() < 0.5:
            py.state()  # a step from a read state takes the cached read buffer: the same result either way
            nat.state()
        assert py.step(acts, dt) == nat.step(acts, dt), f"step {k}: contacts differ"
        assert_same(py, nat, f"step {k}")
        for rid in py.robot_ids:
            assert py.holds_ball(rid) == nat.holds_ball(rid) and py.kicker_ready(rid) == nat.kicker_ready(rid)
            assert py.has_ball(rid) == nat.has_ball(rid)
            assert py.robot_state(rid) == nat.robot_state(rid)
        assert py.ball_state() == nat.ball_state() and py.time == nat.time


@settings(max_examples=60)
@given(world_args)
def test_restore_then_step_equals_straight_stepping(args: dict[str, Any]) -> None:
    """A snapshot restored (into its own world, or into a world of the other core) steps on exactly as the
    original did, whatever the world did in between; teleports and observations agree between the cores."""
    seed = args.pop("seed")
    n_blue, n_yellow = args.pop("n_blue"), args.pop("n_yellow")
    nat = random_world(np.random.default_rng(seed), "native", n_blue, n_yellow, **args)
    py = random_world(np.random.default_rng(seed), "python", n_blue, n_yellow, **args)
    rng = np.random.default_rng(seed + 7)
    plan = [(random_actions(rng, nat.robot_ids, False), float(DTS[int(rng.integers(len(DTS)))])) for _ in range(8)]
    for acts, dt in plan[:3]:
        nat.step(acts, dt)
    snap = nat.snapshot()
    straight = []
    for acts, dt in plan[3:]:
        straight.append((nat.step(acts, dt), nat.snapshot()))
    # elsewhere in between: other actions, a teleport
    nat.step(random_actions(rng, nat.robot_ids, False), 0.05)
    nat.set_ball((0.3, -0.2, 4.0, 1.0), vz=1.0)
    for world in (nat, py):
        world.restore(snap)
        assert world.snapshot() == snap
        for (acts, dt), (contacts, after) in zip(plan[3:], straight, strict=True):
            assert world.step(acts, dt) == contacts
            assert world.snapshot() == after
    # teleports, observations and game situations do the same on both cores
    ws = py.state()
    for world in (nat, py):
        if world.robot_ids:
            rid = world.robot_ids[-1]
            world.set_robot(rid, (0.5, 0.5, 4.0, 1.0, -1.0, 2.0))
        world.set_ball(BallState(-0.2, 0.1, 3.0, 0.0, 0.05))
        world.observe(ws)
    assert_same(py, nat, "after observe")
    acts = random_actions(rng, py.robot_ids, True)
    assert py.step(acts, 1 / 60) == nat.step(acts, 1 / 60)
    assert_same(py, nat, "stepped after observe")


def test_golden_scrum_matches_the_python_core() -> None:
    """The snapshot suite's scrum (bodies pressed together, a dribble into an opponent) for 200 frames."""
    import random

    from tests.test_world_snapshot import DT, actions, scrum

    py, nat = scrum(core="python"), scrum(core="native")
    r1, r2 = random.Random(3), random.Random(3)
    for f in range(200):
        assert py.step(actions(r1, f), DT) == nat.step(actions(r2, f), DT)
        assert py.snapshot() == nat.snapshot()
    assert py.state() == nat.state()
    assert any(c.a == "ball" or c.b == "ball" for c in py.last_contacts) or py.last_contacts


def test_bad_input_gets_the_same_clear_errors() -> None:
    ids = [RobotId("blue", 0), RobotId("yellow", 1)]
    worlds = [SimWorld(FIELD, {r: (k, 0.0, 0.0) for k, r in enumerate(ids)}, core=c) for c in ("python", "native")]
    bad: list[tuple[Any, float, str]] = [
        ([RobotAction()], 1 / 60, "expected 2 actions"),
        ([RobotAction(vx=math.nan), None], 1 / 60, "non-finite action for blue0"),
        ([None, RobotAction(frame="world")], 1 / 60,  # type: ignore[arg-type]
         "action frame must be 'robot' or 'field', got 'world' for yellow1"),
        ([None, None], 0.0, "dt must be a positive finite number"),
        ([None, None], math.inf, "dt must be a positive finite number"),
    ]
    for acts, dt, msg in bad:
        for w in worlds:
            with pytest.raises(ValueError, match=msg):
                w.step(acts, dt)
    for w in worlds:
        with pytest.raises(ValueError, match="snapshot of a different world"):
            w.restore(b"\0" * 10)
        with pytest.raises(ValueError, match="snapshot of a different world"):
            w.restore(bytearray(worlds[0].snapshot()))
    assert worlds[0].snapshot() == worlds[1].snapshot()  # no failed call changed either world


def test_native_core_asked_for_by_name_and_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    w = SimWorld(FIELD, {}, core="native")
    assert w.core == "native" and w.state().robots == {}
    monkeypatch.setenv("TACTIC_CORE", "python")
    assert SimWorld(FIELD, {}).core == "python"
    monkeypatch.setenv("TACTIC_CORE", "native")
    assert SimWorld(FIELD, {}).core == "native"
    assert SimWorld.from_state(FIELD, w.state(), core="python").core == "python"


@settings(max_examples=30)
@given(st.integers(0, 2**32 - 1), st.integers(1, 6))
def test_delayed_world_runs_on_either_core(seed: int, n: int) -> None:
    """DelayedWorld (command delay) only overrides the public methods: its native variant steps alike."""
    from runtime.world.delay import DelayedWorld

    spec = RobotSpec(command_delay=0.073)
    worlds = []
    for core in ("python", "native"):
        rng = np.random.default_rng(seed)
        init = {RobotId("blue", k): (float(rng.uniform(-2, 2)), float(rng.uniform(-2, 2)), 0.0) for k in range(n)}
        worlds.append(DelayedWorld(FIELD, init, BallState(0.0, 0.0, 1.0, 0.5), robot_spec=spec, core=core))
    py, nat = worlds
    assert isinstance(nat, DelayedWorld) and (py.core, nat.core) == ("python", "native")
    rng = np.random.default_rng(seed + 1)
    for _ in range(10):
        acts = random_actions(rng, py.robot_ids, False)
        assert py.step(acts, 1 / 60) == nat.step(acts, 1 / 60)
        assert py.snapshot() == nat.snapshot() and py.state() == nat.state()
    snap = nat.snapshot()
    py.restore(snap)
    assert py.snapshot() == snap


def test_bare_step_applies_the_force_buffer_alike() -> None:
    """``bare_step`` (the benchmarks' floor) applies the force buffer as it stands on both cores: the last step's
    forces, or the ones a benchmark writes into ``_forces``."""
    for seed in range(8):
        worlds = [random_world(np.random.default_rng(seed), c, 3, 4) for c in ("python", "native")]
        rng = np.random.default_rng(seed)
        acts = random_actions(rng, worlds[0].robot_ids, False)
        for w in worlds:
            w.step(acts, 1 / 60)
            w.bare_step(1 / 60)
        assert worlds[0].snapshot() == worlds[1].snapshot()
        for w in worlds:
            forces = w._forces
            for k in range(3, 3 * (len(w.robot_ids) + 1)):
                forces[k] = 0.5 if k % 3 != 2 else 0.01
            w.bare_step(1 / 60)
        assert worlds[0].snapshot() == worlds[1].snapshot()
        assert worlds[0].state().robots != {} and worlds[0].state() == worlds[1].state()
