"""Plugin skills, predicates and functions on the native core (issue 25): a tactic using them stays on the native
automaton, only the plugin parts called back into Python (runtime/native/tactics.py, native/src/controller.rs),
and the native propagator runs such problems too. Bit for bit the Python core: plans, trees, actions, tactic
states (docs/plugin-example's dance_floor, a predicate/function plugin with a mirrored opponent, a normal draw),
BK-BGT and BK-RRT, several seeds; a plugin's error comes out as the same exception on both cores."""

from __future__ import annotations

import importlib
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from test_native_tree import signature

from runtime import core
from runtime.planner import BGTPlanner, Budget, Problem, RRTPlanner
from runtime.scene import build_scene
from runtime.stp.closures import EvaluationError
from runtime.stp.registry import default_registry
from runtime.world.types import RobotAction
from tactic_dsl import Param, compile_condition, compile_paths
from tactic_dsl.registry import REGISTRY, Registry

native = core.native_module()
pytestmark = pytest.mark.skipif(native is None or not hasattr(native, "solve_propagate"),
                                reason="the native core is not built (scripts/build-native)")
ROOT = Path(__file__).resolve().parent.parent
PLUGIN_EXAMPLE = ROOT / "docs" / "plugin-example"

FETCH = """
tactic fetch() {
  start go
  state go = GoTo(target = beside_ball(by = 0.4 m), speed = 1.5 m/s) {
    when ball_near(within = 0.6 m) -> grab
  }
  state grab = GetBall() {
    when has_ball -> go
    when elapsed > 0.8 s -> go
  }
}

tactic wobble() {
  start run
  state run = Flaky(after = 0.3 s) { when done -> run }
}

tactic wary() {
  start go
  state go = GoTo(target = (1 m, 0 m)) { when elapsed > 0.2 s and shaky() -> go }
}

scene near_ball {
  ball at (1.5 m, 0.5 m)
  robot 0 at (0 m, 0 m) runs fetch()
  opponent 0 at (-2 m, 1 m) runs fetch()
  duration 4 s
}

tactic numeric() {
  start turn
  state turn = NpTurn() { when done -> go }
  state go = GoTo(target = np_spot(), speed = np_speed()) { when np_near(within = 0.3 m) -> turn }
}

scene numpy_floor {
  ball at (1.2 m, 0.4 m)
  robot 0 at (0 m, 0 m) runs numeric()
  opponent 0 at (-1.5 m, 0.5 m) runs numeric()
  duration 4 s
}

tactic sloppy(how: number = 1) {
  start run
  state run = Sloppy(how = how) { when done -> run }
}

scene short_tick {
  ball at (1 m, 0 m)
  robot 0 at (0 m, 0 m) runs sloppy(how = 1)
  duration 4 s
}

scene word_busy {
  ball at (1 m, 0 m)
  robot 0 at (0 m, 0 m) runs sloppy(how = 2)
  duration 4 s
}

tactic twirl() {
  start spin
  state spin = Spin(turns = 1) {
    when done and ball_near(within = 3 m) -> twirled
    after 2 s -> lost
  }
  success state twirled
  failure state lost
}

tactic nested() {
  let spot = beside_ball(by = 0.5 m)
  start dance
  state dance = twirl() {
    when succeeded -> walk
    when failed -> dance
  }
  state walk = GoTo(target = spot, speed = 1 m/s) {
    when done or elapsed > 0.4 s: p_back(near = ball_near(within = 1 m)) -> dance, 0.5 -> walk
  }
}

scene nested_floor {
  ball at (1.5 m, 0.6 m)
  robot 0 at (0 m, 0 m) runs nested()
  opponent 0 at (-1 m, -1 m) runs nested()
  duration 4 s
}

scene flaky {
  ball at (1 m, 0 m)
  robot 0 at (0 m, 0 m) runs wobble()
  duration 4 s
}

scene shaky {
  ball at (1 m, 0 m)
  robot 0 at (0 m, 0 m) runs wary()
  duration 4 s
}
"""


class PluginError(RuntimeError):
    """What the test's plugin skill raises."""


def _plugins(reg: Registry) -> None:
    """A predicate, a function of a point and a skill that fails, registered as a plugin would register them."""

    @reg.predicate("ball_near", params=[Param("within", "length", default="0.5 m")])
    def ball_near(ctx: Any, within: float) -> bool:
        b, r = ctx.world.ball, ctx.robot
        return math.hypot(b.x - r.x, b.y - r.y) < within

    @reg.function("beside_ball", returns="point", params=[Param("by", "length", default="0.3 m")])
    def beside_ball(ctx: Any, by: float) -> tuple[float, float]:
        b = ctx.world.ball
        return (b.x - by, b.y + 0.25 * ctx.world.t)

    # a plugin written with numpy: its numbers are numpy's float64 and bool_ (subclass / look-alike of Python's)
    @reg.function("np_spot", returns="point")
    def np_spot(ctx: Any) -> tuple[Any, Any]:
        b = ctx.world.ball
        return (np.float64(b.x) - 0.3, np.float64(b.y) * 0.5)

    @reg.function("np_speed", returns="speed")
    def np_speed(ctx: Any) -> Any:
        return np.float64(1.0) + np.hypot(ctx.robot.vx, ctx.robot.vy)

    @reg.predicate("np_near", params=[Param("within", "length", default="0.3 m")])
    def np_near(ctx: Any, within: float) -> Any:
        return np.hypot(ctx.world.ball.x - ctx.robot.x, ctx.world.ball.y - ctx.robot.y) < within

    @reg.skill("NpTurn", params=[])
    class NpTurn:
        """Turns for a while, in numpy's numbers."""

        def enter(self, ctx: Any, args: dict[str, Any]) -> float:
            return 0.0

        def tick(self, ctx: Any, args: dict[str, Any], turned: float) -> tuple[RobotAction, float, Any]:
            w = np.float64(3.0) * np.cos(turned)
            return RobotAction(w=w), float(turned + 0.05), np.bool_(turned < 1.0)

    @reg.skill("Sloppy", params=[Param("how", "number", default="1")])
    class Sloppy:
        """Gives a malformed result after a few ticks: two values (how = 1), or a word for busy (how = 2)."""

        def enter(self, ctx: Any, args: dict[str, Any]) -> int:
            return 0

        def tick(self, ctx: Any, args: dict[str, Any], n: int) -> Any:
            if n < 10:
                return RobotAction(vx=0.3), n + 1, True
            return (RobotAction(), n) if int(args["how"]) == 1 else (RobotAction(), n, "yes")

    @reg.function("p_back", returns="number", params=[Param("near", "bool")])
    def p_back(ctx: Any, near: bool) -> float:
        return 0.25 if near else 0.5

    @reg.predicate("shaky")
    def shaky(ctx: Any) -> bool:
        return 1 / int(ctx.world.ball.x - 1.0) > 0  # (a plugin's own bug: the ball is at x = 1 m)

    @reg.skill("Flaky", params=[Param("after", "duration", default="1 s")])
    class Flaky:
        """Drives forward, then raises (a plugin's own bug)."""

        def enter(self, ctx: Any, args: dict[str, Any]) -> int:
            return 0

        def tick(self, ctx: Any, args: dict[str, Any], n: int) -> tuple[RobotAction, int, bool]:
            if ctx.world.t > float(args["after"]):
                raise PluginError(f"Flaky gave up at tick {n}")
            return RobotAction(vx=0.5), n + 1, n < 5


@pytest.fixture(scope="module")
def registry() -> Any:
    """The built-ins with docs/plugin-example's plugin and this test's: a copy, the shared registry left as it
    was (the plugin module imported once, then forgotten)."""
    base = default_registry()
    skills, functions = dict(REGISTRY.skills), dict(REGISTRY.functions)
    sys.path.insert(0, str(PLUGIN_EXAMPLE))
    try:
        importlib.import_module("spin_plugin")
        reg = base.copy()
    finally:
        sys.path.remove(str(PLUGIN_EXAMPLE))
        sys.modules.pop("spin_plugin", None)
        REGISTRY.skills.clear()
        REGISTRY.skills.update(skills)
        REGISTRY.functions.clear()
        REGISTRY.functions.update(functions)
    _plugins(reg)
    return reg


@pytest.fixture(autouse=True)
def _native_worlds(monkeypatch: pytest.MonkeyPatch) -> None:
    """The scenes' worlds and controllers on the native core (the planners name their core), also in the suite's
    run with TACTIC_CORE=python."""
    monkeypatch.setenv(core.ENV, "native")


def _library(registry: Registry, text: str | None, tmp: Path) -> Any:
    if text is None:
        return compile_paths([PLUGIN_EXAMPLE / "spin.tactic"], registry=registry).library
    path = tmp / "fetch.tactic"
    path.write_text(text)
    res = compile_paths([path], registry=registry)
    assert not res.diagnostics.errors, res.diagnostics
    return res.library


def _problem(lib: Any, scene: str, registry: Registry, goal: str = "false") -> Problem:
    run = build_scene(lib.scenes[scene], lib, registry=registry)
    return Problem.from_scene(run, compile_condition(goal), goal, horizon=None)


def _on(core: str, p: Problem) -> Problem:
    """``p`` with its controller on ``core`` (the world stays native: the snapshots compare byte for byte)."""
    p.controller.core = core
    return p


def _both(make: Any, budget: Budget, seed: int, rrt: bool = False) -> tuple[Any, Any]:
    """The Python loop, tree and act (the written-out Python tactics) against the native loop, propagator and
    act with the plugin parts called back."""
    out = []
    for c in ("python", "native"):
        res = (RRTPlanner if rrt else BGTPlanner)(core=c).solve(_on(c, make()), budget, seed)
        ctrl = res.tree.problem.controller
        assert ctrl.native_reasons is None if c == "python" else ctrl.native_reasons == [None] * len(ctrl.agents)
        out.append(res)
    return out[0], out[1]


@pytest.mark.parametrize("planner", ["bgt", "rrt"])
def test_the_plugin_example_is_planned_natively_calling_back_its_skill_and_predicate(
        registry: Registry, planner: str, tmp_path: Path) -> None:
    lib = _library(registry, None, tmp_path)
    for seed in (0, 3, 8):
        a, b = _both(lambda: _problem(lib, "dance_floor", registry), Budget(iterations=400), seed, planner == "rrt")
        assert b.stats.propagator == ("native, calling back into Python: tactic `dance`, state `spin`: the clause "
                                      "`done and ball_far(beyond = 1 m)` runs in Python"), b.stats.propagator
        assert signature(a) == signature(b), seed
        # the plugin skill really ran: states of both `spin` and `chase` (after Spin's done) in the plan's tree
        states = {b.tree.ctrl[j][0].state for j in range(0, len(b.tree), 7) if b.tree.ctrl[j] is not None}
        assert states == {0, 1}, states


@pytest.mark.parametrize("planner", ["bgt", "rrt"])
def test_plugin_predicates_and_functions_with_a_mirrored_opponent(registry: Registry, planner: str,
                                                                  tmp_path: Path) -> None:
    lib = _library(registry, FETCH, tmp_path)
    for seed in (1, 5):
        a, b = _both(lambda: _problem(lib, "near_ball", registry, "has_ball(self)"), Budget(iterations=300), seed,
                     planner == "rrt")
        assert b.stats.propagator.startswith("native, calling back into Python: tactic `fetch`, state `go`"), \
            b.stats.propagator
        assert signature(a) == signature(b), seed


@pytest.mark.parametrize("planner", ["bgt", "rrt"])
def test_a_plugin_computing_with_numpy(registry: Registry, planner: str, tmp_path: Path) -> None:
    """numpy's float64 (a float subclass) as a skill argument and a point's coordinates, its bool_ from a
    predicate and as a skill's busy flag: taken as the numbers they are in Python."""
    lib = _library(registry, FETCH, tmp_path)
    for seed in (2, 6):
        a, b = _both(lambda: _problem(lib, "numpy_floor", registry), Budget(iterations=300), seed, planner == "rrt")
        assert b.stats.propagator.startswith("native, calling back into Python: tactic `numeric`"), \
            b.stats.propagator
        assert signature(a) == signature(b), seed
        assert {b.tree.ctrl[j][0].state for j in range(0, len(b.tree), 5)} == {0, 1}


@pytest.mark.parametrize("planner", ["bgt", "rrt"])
def test_plugins_in_a_sub_tactic_a_let_and_a_branch_probability(registry: Registry, planner: str,
                                                                 tmp_path: Path) -> None:
    """The plugin skill Spin in a sub-tactic (its clause's plugin predicate, its outcome), a plugin point kept in
    the tactic's memory by a `let`, a plugin number as a branch probability; a mirrored opponent."""
    lib = _library(registry, FETCH, tmp_path)
    for seed in (0, 4):
        a, b = _both(lambda: _problem(lib, "nested_floor", registry), Budget(iterations=400), seed, planner == "rrt")
        assert b.stats.propagator.startswith("native, calling back into Python: tactic `nested`"), \
            b.stats.propagator
        assert signature(a) == signature(b), seed
        assert {b.tree.ctrl[j][0].state for j in range(0, len(b.tree), 5)} == {0, 1}


def test_a_normal_draw_is_handed_to_numpy_and_back(tmp_path: Path) -> None:
    """sampled_attacker's mini kick draws its speed from numpy's normal: the native stream goes to the numpy
    Generator for that draw and comes back, the tree the Python core's."""
    lib = compile_paths([ROOT / "examples" / "sampled_attacker.scene"]).library
    sc = next(iter(lib.scenes.values()))
    for seed in (2, 4):
        a, b = _both(lambda: Problem.from_scene(build_scene(sc, lib), compile_condition("false"), "false",
                                                horizon=None), Budget(iterations=1500), seed)
        assert b.stats.propagator.startswith("native, calling back into Python: tactic `sampled_attacker`"), \
            b.stats.propagator
        assert "a sampled argument" in b.stats.propagator
        assert signature(a) == signature(b), seed
        assert any(b.tree.ctrl[j] is not None and b.tree.ctrl[j][0].state == 3 for j in range(len(b.tree))), \
            "no mini kick (its normal draw) in the tree"


@pytest.mark.parametrize("scene,error", [("flaky", PluginError), ("shaky", ZeroDivisionError),
                                         ("short_tick", ValueError)])
def test_a_plugins_error_is_the_same_exception_on_both_cores(registry: Registry, tmp_path: Path, scene: str,
                                                             error: type) -> None:
    """A plugin skill's tick and a plugin predicate that raise: the solve raises the plugin's own exception on
    both cores, the same message (no Rust panic, nothing wrapped)."""
    lib = _library(registry, FETCH, tmp_path)
    errors = []
    for c in ("python", "native"):
        with pytest.raises(error) as e:
            BGTPlanner(core=c).solve(_on(c, _problem(lib, scene, registry)), Budget(iterations=500), 0)
        assert type(e.value) is error
        errors.append(str(e.value))
    assert errors[0] == errors[1]
    want = {"flaky": "Flaky gave up at tick ", "shaky": "division by zero",
            "short_tick": "not enough values to unpack (expected 3, got 2)"}
    assert errors[0].startswith(want[scene]) and (scene == "flaky" or errors[0] == want[scene])


def test_a_busy_flag_that_is_no_truth_value_is_a_clear_error_natively(registry: Registry, tmp_path: Path) -> None:
    """The native tactic state keeps busy as a truth value: a plugin tick giving anything else is refused, named
    (the Python core keeps the object in its state)."""
    lib = _library(registry, FETCH, tmp_path)
    with pytest.raises(EvaluationError) as e:
        BGTPlanner(core="native").solve(_on("native", _problem(lib, "word_busy", registry)), Budget(iterations=300),
                                        0)
    assert str(e.value) == ("tactic `sloppy` on blue0, state `run`: Sloppy gave busy 'yes' (str), not True or False: "
                            "a skill's tick returns (RobotAction, V, busy) with busy a bool")


def test_the_controller_keeps_a_plugin_tactic_native(registry: Registry, tmp_path: Path) -> None:
    """``Controller.act`` on the native core (a run frame by frame): the agent is native, its plugin parts named
    in ``native_callbacks``; the same actions, states and generator as the Python core's."""
    lib = _library(registry, None, tmp_path)
    runs = [build_scene(lib.scenes["dance_floor"], lib, registry=registry) for _ in range(2)]
    runs[0].controller.core, runs[1].controller.core = "python", "native"
    gens = [np.random.default_rng(9), np.random.default_rng(9)]
    states = [r.controller.initial(r.world.state(), g) for r, g in zip(runs, gens, strict=True)]
    seen: set[int] = set()
    for _ in range(400):
        outs = []
        for k in (0, 1):
            ws = runs[k].world.state()
            actions, states[k], busy, switches = runs[k].controller.act(ws, states[k], gens[k])
            outs.append((sorted(actions.items()), repr(states[k]), busy, switches))
            runs[k].world.step(actions, 1 / 60)
        assert outs[0] == outs[1]
        assert gens[0].bit_generator.state == gens[1].bit_generator.state
        seen.add(states[1][0].state)
    assert runs[1].controller.native_reasons == [None]
    assert runs[1].controller.native_callbacks == [
        "tactic `dance`, state `spin`: the clause `done and ball_far(beyond = 1 m)` runs in Python"]
    assert seen == {0, 1}  # Spin finished, the robot chased the ball (and spun again)


@pytest.mark.parametrize("scene", ["dance_floor", "near_ball"])
def test_one_native_expansion_calls_the_plugins_back(registry: Registry, scene: str, tmp_path: Path) -> None:
    """``NativeController.expand`` (restore, act, step in one call) with plugin parts: against Python's restore,
    state, act and step on the same snapshots - the same world, states, switches and generator."""
    from runtime.native.controller import native_controller
    from runtime.planner.tree import DrawWatch

    lib = _library(registry, None if scene == "dance_floor" else FETCH, tmp_path)
    run_p, run_n = (build_scene(lib.scenes[scene], lib, registry=registry) for _ in range(2))
    run_p.controller.core = "python"
    nat = native_controller(run_n.controller)
    assert nat.expand_refusal() is None and any(nat.python_callbacks())
    wp, wn = run_p.world, run_n.world
    nw: Any = wn
    rng = np.random.default_rng(3)
    states = run_p.controller.initial(wp.state(), rng)
    frames = []
    for _ in range(240):
        frames.append((wp.snapshot(), states, rng.bit_generator.state))
        a, states = run_p.controller.act(wp.state(), states, rng)[:2]
        wp.step(a, 1 / 60)
    for snap, st, gs in frames[::4]:
        g_p, g_n = np.random.default_rng(), np.random.default_rng()
        g_p.bit_generator.state = g_n.bit_generator.state = gs
        wp.restore(snap)
        w_p, w_n = DrawWatch(g_p), DrawWatch(g_n)
        a, s_p, b_p, sw_p = run_p.controller.act(wp.state(), st, w_p)  # type: ignore[arg-type]
        wp.step(a, 1 / 60)
        s_n, b_n, sw_n, _ = nat.expand(nw._nw, snap, nat.states_in(st), wn.game, 1 / 60, w_n)
        nw._ws = None  # (the native world moved under the SimWorld)
        assert wn.snapshot() == wp.snapshot()
        assert repr(nat.states_out(s_n)) == repr(s_p) and b_n == b_p and sw_n == sw_p
        assert g_n.bit_generator.state == g_p.bit_generator.state and w_n.used == w_p.used
