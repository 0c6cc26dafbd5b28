"""Skills specialized for one robot and constant arguments (``specialized_run``, used by the compiled tactics) give
the same values, bit for bit, as their general ``run`` - over random robots, targets, integrator states and specs,
including the edge cases the controllers branch on (on the target, threat on the guarded point, zero speed)."""

from __future__ import annotations

import math

import numpy as np

from runtime.stp.context import Context
from runtime.stp.skills import (
    PI,
    PI0,
    TURN_RATE,
    Block,
    _dt,
    _heading_to,
    block_point,
    orientation_control,
    pose_control,
    pose_core,
    pose_law,
    pose_limits,
    position_control,
)
from runtime.world.field import Field
from runtime.world.spec import RobotSpec
from runtime.world.types import BallState, RobotAction, RobotId, RobotState, WorldState

ME = RobotId("blue", 3)
FIELD = Field.division("B")
SPECS = [RobotSpec(), RobotSpec(max_speed=1.2, max_decel=2.0, max_angular_speed=4.0, radius=0.085)]


def _world(rng: np.random.Generator, t: float) -> WorldState:
    r = RobotState(float(rng.uniform(-4, 4)), float(rng.uniform(-3, 3)), float(rng.uniform(-math.pi, math.pi)),
                   float(rng.normal()), float(rng.normal()), float(rng.normal(0, 3)))
    return WorldState(t, BallState(0.0, 0.0), {ME: r})


def _pi(rng: np.random.Generator, t: float) -> PI:
    if rng.random() < 0.2:
        return PI0
    return PI(t - float(rng.choice([1 / 60, 0.0, 0.3, 0.01])), float(rng.normal(0, 0.03)),
              float(rng.normal(0, 0.03)), float(rng.normal(0, 0.1)))


def _near(rng: np.random.Generator, x: float, y: float) -> tuple[float, float]:
    """A point near (x, y), at a distance that crosses the controllers' zones (or exactly on it)."""
    if rng.random() < 0.1:
        return (x, y)
    d = float(rng.choice([1e-10, 1e-7, 0.01, 0.1, 0.2, 1.0, 5.0]))
    a = float(rng.uniform(-math.pi, math.pi))
    return (x + d * math.cos(a), y + d * math.sin(a))


def test_block_specialized_matches_run() -> None:
    rng = np.random.default_rng(7)
    block = Block()
    for case in range(3000):
        sp = SPECS[case % len(SPECS)]
        t = float(rng.uniform(0, 10))
        world = _world(rng, t)
        r = world.robots[ME]
        ctx = Context(world, FIELD, FIELD.regions, ME, spec=sp)
        guard = _near(rng, -4.5, 0.0) if rng.random() < 0.5 else _near(rng, r.x, r.y)
        threat = _near(rng, *guard) if rng.random() < 0.3 else _near(rng, r.x, r.y)
        distance = float(rng.choice([0.0, 0.15, 0.5, 1.6, 3.0]))
        speed = float(rng.choice([0.0, 1.0, 3.0, 10.0]))
        v = _pi(rng, t)
        want = block.run(ctx, v, threat, guard, distance, speed)
        assert repr(want) == repr(_block_reference(ctx, v, threat, guard, distance, speed)), case
        got = block.specialized_run(sp, {"distance": distance, "speed": speed, "guard": guard})
        assert got is not None and got[1] == ("threat", "guard")
        assert repr(got[0](ctx, v, threat, guard)) == repr(want), case


def _block_reference(ctx: Context, v: PI, threat: tuple[float, float], guard: tuple[float, float], distance: float,
                     speed: float) -> tuple[RobotAction, PI, bool]:
    """Block as its parts say it: ``block_point``, facing the threat, ``pose_control`` (held to Algorithm 2's
    controllers below)."""
    r = ctx.robot
    sp = ctx.spec
    assert isinstance(sp, RobotSpec)
    tx, ty = block_point(threat, guard, distance, sp.radius)
    heading = _heading_to(r.x, r.y, threat[0], threat[1], r.theta)
    vx, vy, w, pi = pose_control(ctx, tx, ty, heading, speed, TURN_RATE, v)
    return RobotAction(vx, vy, w, "field"), pi, True


def test_block_is_not_specialized_without_constant_distance_and_speed() -> None:
    assert Block().specialized_run(RobotSpec(), {"speed": 3.0}) is None
    assert Block().specialized_run(RobotSpec(), {"distance": 0.5}) is None


def test_pose_core_matches_the_position_and_orientation_controllers() -> None:
    """pose_core is Algorithm 2's two PI controllers (position_control, orientation_control) at once."""
    rng = np.random.default_rng(11)
    for case in range(3000):
        sp = SPECS[case % len(SPECS)]
        t = float(rng.uniform(0, 10))
        world = _world(rng, t)
        r = world.robots[ME]
        ctx = Context(world, FIELD, FIELD.regions, ME, spec=sp)
        tx, ty = _near(rng, r.x, r.y)
        heading = float(rng.uniform(-4, 4)) if rng.random() < 0.9 else r.theta
        vmax, wmax = float(rng.choice([0.0, 0.5, 2.0, 9.0])), float(rng.choice([3.0, 8.0, 20.0]))
        pi = _pi(rng, t)
        dt = _dt(t, pi.t)
        vx, vy, ix, iy = position_control(ctx, tx, ty, vmax, pi, dt)
        w, ia = orientation_control(ctx, heading, wmax, pi, dt)
        got = pose_core(t, r, sp, tx, ty, heading, vmax, wmax, pi)
        assert repr(got) == repr((vx, vy, w, PI(t, ix, iy, ia))), case


def test_pose_core_is_pose_law_with_its_limits() -> None:
    """The pose controller has one definition (``pose_law``): ``pose_core`` is it and ``pose_limits`` written in
    (runtime.stp.skills.inline), the same values, bit for bit, as calling the two."""
    rng = np.random.default_rng(5)
    for case in range(2000):
        sp = SPECS[case % len(SPECS)]
        t = float(rng.uniform(0, 10))
        r = _world(rng, t).robots[ME]
        tx, ty = _near(rng, r.x, r.y)
        heading = float(rng.uniform(-4, 4))
        vmax, wmax = float(rng.choice([0.0, 0.5, 2.0, 9.0])), float(rng.choice([3.0, 8.0, 20.0]))
        pi = _pi(rng, t)
        want = pose_law(t, r.x, r.y, r.theta, tx, ty, heading, *pose_limits(sp, vmax, wmax), pi)
        assert repr(pose_core(t, r, sp, tx, ty, heading, vmax, wmax, pi)) == repr(want), case
    text = getattr(pose_core, "__tactic_source__")  # noqa: B009
    assert "def pose_core(" in text and "pose_law(" not in text


def test_the_approach_to_the_ball_is_its_definition_with_its_helpers_written_in() -> None:
    """``approach_ball`` (GetBall, Kick, Receive, PlaceBall) and ``predict_ball`` have the ball's roll, the wrap
    and the segment distance written in from their definitions: the same values, bit for bit, as the definitions
    calling them - over balls against walls, rolling or still, robots at and around the ball, all stages."""
    from runtime.stp.skills import approach_ball, predict_ball

    approach_def, predict_def = getattr(approach_ball, "__wrapped__"), getattr(predict_ball, "__wrapped__")  # noqa: B009
    rng = np.random.default_rng(3)
    for case in range(3000):
        fld = Field.division("B" if case % 2 else "A")
        bx, by = float(rng.uniform(-fld.wall_x, fld.wall_x)), float(rng.uniform(-fld.wall_y, fld.wall_y))
        if rng.random() < 0.1:
            bx = math.copysign(fld.wall_x - 0.03, bx)
        speed, a = float(rng.choice([0.0, 1e-7, 0.3, 2.0, 6.0])), float(rng.uniform(-math.pi, math.pi))
        d, b = float(rng.choice([0.0, 0.05, 0.1, 0.13, 0.2, 0.5, 2.0])), float(rng.uniform(-math.pi, math.pi))
        robots = {ME: RobotState(bx + d * math.cos(b), by + d * math.sin(b), float(rng.uniform(-4, 4)),
                                 float(rng.normal()), float(rng.normal()), float(rng.normal()))}
        for k in range(int(rng.integers(0, 6))):
            dd, c = float(rng.choice([0.1, 0.2, 0.3, 1.0])), float(rng.uniform(-math.pi, math.pi))
            robots[RobotId("yellow" if k % 2 else "blue", k)] = RobotState(bx + dd * math.cos(c),
                                                                           by + dd * math.sin(c), 0.0)
        world = WorldState(float(rng.uniform(0, 5)), BallState(bx, by, speed * math.cos(a), speed * math.sin(a)),
                           robots)
        ctx = Context(world, fld, fld.regions, ME, spec=SPECS[case % len(SPECS)])
        face = None if rng.random() < 0.2 else (float(rng.uniform(-6, 6)), float(rng.uniform(-4, 4)))
        args = (ctx, face, float(rng.choice([0.0, 0.5, 1.5, 3.0])), int(rng.integers(0, 3)), _pi(rng, world.t))
        assert repr(approach_ball(*args)) == repr(approach_def(*args)), case
        horizon = float(rng.choice([0.0, -1.0, 0.3, 1.0, 10.0]))
        assert repr(predict_ball(ctx, horizon)) == repr(predict_def(ctx, horizon)), case


def _loops(x):  # type: ignore[no-untyped-def]
    for _ in (1,):
        x += 1
    return x


def _returns_early(x):  # type: ignore[no-untyped-def]
    if x:
        return 1
    return 2


def _assigns_its_parameter(x):  # type: ignore[no-untyped-def]
    x = x + 1
    return x


def _twice(x):  # type: ignore[no-untyped-def]
    y = x + x
    return y


def _calls_twice_with_an_expression(a):  # type: ignore[no-untyped-def]
    b = _twice(a + 1)
    return b


def _calls_twice(a, k):  # type: ignore[no-untyped-def]
    y = 3.0
    b = _twice(a)
    return b * k + y


def test_only_simple_helpers_are_written_in() -> None:
    """A helper is written into its callers only in the form whose operations stay the same (one straight body
    ending in its return, parameters never assigned, called with names or constants); anything else is refused
    when the module is imported, naming the function."""
    import pytest

    from runtime.stp.skills.inline import InlineError, inlinable, specialized, written_out

    for bad in (_loops, _returns_early, _assigns_its_parameter):
        with pytest.raises(InlineError, match=bad.__name__):
            inlinable(bad)
    inlinable(_twice)
    with pytest.raises(InlineError, match="one name or constant per parameter"):
        written_out(_calls_twice_with_an_expression)
    fn = written_out(_calls_twice)
    assert "= _twice(" not in getattr(fn, "__tactic_source__") and fn(1.5, 2.0) == _calls_twice(1.5, 2.0)  # noqa: B009
    k2 = specialized(_calls_twice, {"k": -0.0}, "run")
    assert "-0.0" in k2.__tactic_source__ and repr(k2(1.5)) == repr(_calls_twice(1.5, -0.0))
    with pytest.raises(InlineError, match="finite"):
        specialized(_calls_twice, {"k": math.inf}, "run")


def _detour_as_written(robots, me, rx, ry, tx, ty, bx, by, radius):  # type: ignore[no-untyped-def]
    """GetBall's detour as it was first written (01f9390): the specification ``_detour`` is held to."""
    dx, dy = tx - rx, ty - ry
    n2 = dx * dx + dy * dy
    if n2 < 1e-6:
        return tx, ty
    clear = 2.0 * radius + 0.06
    keep = clear + 0.1
    best = 1.0
    wx = wy = 0.0
    for rid, o in robots.items():
        if rid == me:
            continue
        ox, oy = o[0] - rx, o[1] - ry
        u = (ox * dx + oy * dy) / n2
        if not 0.0 < u < best:
            continue
        px, py = u * dx - ox, u * dy - oy
        dist = math.hypot(px, py)
        if dist >= clear or math.hypot(o[0] - tx, o[1] - ty) < keep or math.hypot(o[0] - bx, o[1] - by) < keep:
            continue
        if dist < 1e-6:
            px, py, dist = -dy, dx, math.sqrt(n2)
        k, f = (clear + 0.05) / dist, 0.1 / math.sqrt(n2)
        best, wx, wy = u, o[0] + px * k + dx * f, o[1] + py * k + dy * f
    return (wx, wy) if best < 1.0 else (tx, ty)


def test_detour_matches_it_as_written() -> None:
    """Robots on, beside and behind the path (dead ahead, at the target, at the ball, on the robot itself)."""
    from runtime.stp.skills import _detour

    rng = np.random.default_rng(13)
    hits = 0
    for case in range(4000):
        rx, ry = float(rng.uniform(-4, 4)), float(rng.uniform(-3, 3))
        tx, ty = _near(rng, rx, ry)
        bx, by = _near(rng, tx, ty)
        robots = {}
        for k in range(int(rng.integers(0, 12))):
            u = float(rng.choice([-0.2, 0.0, 0.3, 0.5, 1.0, 1.2, float(rng.uniform(0, 1))]))
            off = float(rng.choice([0.0, 1e-7, 0.05, 0.1, 0.2, 0.3, 1.0])) * float(rng.choice([-1.0, 1.0]))
            n = math.hypot(tx - rx, ty - ry) or 1.0
            ox = rx + u * (tx - rx) - off * (ty - ry) / n
            oy = ry + u * (ty - ry) + off * (tx - rx) / n
            if rng.random() < 0.05:
                ox, oy = rx, ry  # on top of the robot
            robots[RobotId("yellow" if k % 2 else "blue", k)] = RobotState(ox, oy, 0.0)
        me = RobotId("blue", 99)
        robots[me] = RobotState(rx, ry, 0.0)
        robots = dict(sorted(robots.items(), key=lambda kv: float(rng.random())))  # me anywhere in the order
        radius = float(rng.choice([0.09, 0.085]))
        want = _detour_as_written(robots, me, rx, ry, tx, ty, bx, by, radius)
        got = _detour(robots, me, rx, ry, tx, ty, bx, by, radius)
        assert repr(got) == repr(want), case
        hits += want != (tx, ty)
    assert hits > 200  # the cases reach the detour itself, not only the straight path


def test_a_specialized_text_is_written_into_the_state_only_in_its_simple_form() -> None:
    """The compiled tactics write a specialized skill's text (``__tactic_source__``) into the state's function when
    it is one straight body ending in its return; anything else (a loop, a nested function, an assigned
    parameter, a second return) is called as the function it is."""
    import ast

    from runtime.stp import skills
    from runtime.stp.codegen import _inline

    class Gen:
        ns: dict[str, object] = {}
        n = 0

        def temp(self) -> int:
            self.n += 1
            return self.n

        def const(self, v: object) -> ast.expr:
            name = f"_k{len(self.ns)}"
            self.ns[name] = v
            return ast.Name(name, ast.Load())

    inputs = [ast.Name("ctx", ast.Load()), ast.Name("v", ast.Load()), ast.Name("a0", ast.Load()),
              ast.Name("a1", ast.Load())]
    fn, names = Block().specialized_run(RobotSpec(), {"distance": 0.5, "speed": 3.0})  # type: ignore[misc]
    got = _inline(Gen(), fn, inputs)  # type: ignore[arg-type]
    assert got is not None and len(got[0]) > 20 and isinstance(got[1], ast.Tuple)
    for body in ("for _ in (1,):\n        pass", "def g():\n        pass", "threat = 1", "if v:\n        return 1"):
        text = f"def run(ctx, v, threat, guard):\n    {body}\n    return 1, v, True\n"
        assert _inline(Gen(), skills.source_function(text, "run"), inputs) is None, body  # type: ignore[arg-type]
    assert _inline(Gen(), Block().run, inputs) is None  # type: ignore[arg-type]  # no text: called


def test_an_inlined_block_with_a_non_finite_command_is_the_error_naming_tactic_and_state() -> None:
    """A non-finite integrator in the skill's variables (V) makes the inlined Block's command non-finite: the
    compiled state raises the error the called skill raised, naming the tactic, the state and the skill."""
    import pytest

    from runtime.stp.closures import EvaluationError
    from runtime.stp.registry import default_registry
    from runtime.stp.tactics import BoundTactic
    from tactic_dsl import compile_source

    lib = compile_source("tactic guard_it() {\n  start hold\n  state hold = Block(distance = 0.5 m)\n}\n")
    bt = BoundTactic(lib.tactics["guard_it"], ME, {}, default_registry())
    robots = {ME: RobotState(-4.0, 0.05, 0.0)}  # near its point on the line: the integral runs
    ctx = Context(WorldState(1.0, BallState(0.0, 0.0), robots), FIELD, FIELD.regions, ME, spec=RobotSpec())
    ts = bt.initial(ctx, np.random.default_rng(0))
    ts = ts._replace(vars=PI(0.99, math.nan, 0.0, 0.0))
    with pytest.raises(EvaluationError, match=r"tactic `guard_it` on blue3, state `hold`: Block gave a non-finite "
                                              r"command \(vx nan"):
        bt.tick(ctx, ts, np.random.default_rng(0))
    assert any(k.startswith("_i") for k in bt._run[0].__code__.co_varnames)  # the Block was written in


def test_tactics_compile_in_several_threads_at_once() -> None:
    """A threaded live planner compiles its tactics while the main thread compiles its own: Python 3.11's ast
    conversions are not safe to run at once (without the compiler's lock, 2 of 3 runs of this test failed with
    "SystemError: AST constructor recursion depth mismatch")."""
    import threading
    from pathlib import Path

    from runtime.scene import build_scene
    from tactic_dsl import compile_paths

    lib = compile_paths([Path(__file__).resolve().parent.parent / "benchmarks" / "scenes.tactic"]).library
    errors: list[BaseException] = []

    def work() -> None:
        try:
            for _ in range(6):
                run = build_scene(lib.scenes["full_6v6"], lib)
                ws = run.world.state()
                rng = np.random.default_rng(0)
                run.controller.act(ws, run.controller.initial(ws, rng), rng)
        except BaseException as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=work) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
