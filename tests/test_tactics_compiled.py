"""Compiled tactics (runtime.stp.codegen) against the reference closures (runtime.stp.closures): the same actions,
tactic states, switches and random draws on many random worlds and tactic states, for the library's tactics and for
random well-typed tactics; and a non-finite argument is an error naming the tactic, state and argument."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from runtime.scene import build_scene
from runtime.stp.closures import EvaluationError
from runtime.stp.context import Context
from runtime.stp.registry import default_registry
from runtime.stp.tactics import BoundTactic, TacticState
from runtime.stp.team import mirror_world
from runtime.world.field import Field
from runtime.world.spec import RobotSpec
from runtime.world.types import BallState, RobotId, RobotState, WorldState
from tactic_dsl import compile_paths, compile_source
from tactic_dsl.diagnostics import CompileError

ROOT = Path(__file__).resolve().parent.parent
REG = default_registry()
FIELD = Field.division("B")
ME = RobotId("blue", 0)


def random_world(rng: np.random.Generator, ids: list[RobotId]) -> WorldState:
    """Robots anywhere on the field (some holding the ball, some touching it), the ball rolling or still."""
    def u(a: float, b: float) -> float:
        return float(rng.uniform(a, b))

    bx, by = u(-4.6, 4.6), u(-3.1, 3.1)
    robots = {}
    for rid in ids:
        if rng.random() < 0.25:  # near the ball, facing it more or less
            x, y = bx + u(-0.15, 0.15), by + u(-0.15, 0.15)
        else:
            x, y = u(-4.6, 4.6), u(-3.1, 3.1)
        robots[rid] = RobotState(x, y, u(-math.pi, math.pi), u(-2, 2) * (rng.random() < 0.8),
                                 u(-2, 2) * (rng.random() < 0.8), u(-5, 5) * (rng.random() < 0.7),
                                 bool(rng.random() < 0.3))
    still = rng.random() < 0.3
    ball = BallState(bx, by, 0.0 if still else u(-5, 5), 0.0 if still else u(-5, 5), 0.0)
    return WorldState(u(0, 20), ball, robots)


def _value_of(type_name: str, rng: np.random.Generator) -> Any:
    """A memory value of this type, as a `let` of a state on the way would have set it."""
    if type_name == "point":
        return (float(rng.uniform(-4.5, 4.5)), float(rng.uniform(-3, 3)))
    if type_name == "bool":
        return bool(rng.random() < 0.5)
    return float(rng.uniform(0, 5))


def compare(tactic: Any, args: dict[str, Any], rng: np.random.Generator, worlds: int, mirrored: bool = False,
            ids: list[RobotId] | None = None) -> int:
    """Tick a compiled and a reference BoundTactic from the same random states; -> cases compared."""
    ids = ids or [ME, RobotId("blue", 1), RobotId("blue", 2), RobotId("yellow", 0), RobotId("yellow", 1)]
    me = ids[0]
    fast = BoundTactic(tactic, me, args, REG)
    ref = BoundTactic(tactic, me, args, REG)
    ref.set_reference()
    spec = RobotSpec()
    n = 0
    for _ in range(worlds):
        ws = random_world(rng, ids)
        if mirrored:
            ws = mirror_world(ws)  # type: ignore[assignment]
        k = int(rng.integers(len(fast.states)))
        seed = int(rng.integers(2**31))
        # a state as the runtime makes it: entered (samples drawn, skill variables made) some time ago
        ctx_f = Context(ws, FIELD, FIELD.regions, me, spec=spec)
        ctx_r = Context(ws, FIELD, FIELD.regions, me, spec=spec)
        try:
            g = np.random.default_rng(seed)
            memory = ref.initial(ctx_r, g).memory  # the tactic's memory as its start makes it, and values
            memory = tuple(_value_of(slot.type, rng) if v is None else v  # that states on the way set
                           for v, slot in zip(memory, tactic.memory, strict=True))
            ts_r = ref._enter(k, ctx_r, g, memory)
        except (EvaluationError, ZeroDivisionError):
            continue
        ts = TacticState(ts_r.state, ws.t - float(rng.uniform(0, 5)), ts_r.samples, ts_r.vars,
                         bool(rng.random() < 0.7), ts_r.memory)
        if rng.random() < 0.5:  # skill variables after some ticks elsewhere
            ws2 = random_world(rng, ids)
            ctx_r.world = ws2  # type: ignore[assignment]
            try:
                _, ts2, _ = ref.tick_reference(ctx_r, TacticState(k, ws2.t, ts.samples, ts.vars, True, ts.memory),
                                               np.random.default_rng(seed))
            except (EvaluationError, ZeroDivisionError):
                continue
            if ts2.state == k:
                ts = TacticState(k, ts.entered_at, ts.samples, ts2.vars, ts2.busy, ts.memory)
            ctx_r.world = ws
        g_f, g_r = np.random.default_rng(seed + 1), np.random.default_rng(seed + 1)
        out_r: Any
        try:
            out_r = ref.tick(ctx_r, ts, g_r)
        except (EvaluationError, ZeroDivisionError) as e:
            out_r = e
        try:
            out_f: Any = fast.tick(ctx_f, ts, g_f)
        except (EvaluationError, ZeroDivisionError) as e:
            out_f = e
        if isinstance(out_f, EvaluationError) and "finite" in str(out_f):
            # the compiled path refuses a non-finite argument or command; the reference passed it on
            assert not isinstance(out_r, Exception), (out_f, out_r)
            assert "not finite" in str(out_f) or not all(map(math.isfinite, out_r[0][:3])), (out_f, out_r)
            continue
        if isinstance(out_r, Exception):
            assert type(out_f) is type(out_r) and str(out_f) == str(out_r), (out_f, out_r)
            continue
        assert not isinstance(out_f, Exception), (out_f, tactic.name, fast.states[k].name)
        assert out_f[0] == out_r[0] and tuple(out_f[0]) == tuple(out_r[0]), (tactic.name, fast.states[k].name)
        assert repr(out_f[1]) == repr(out_r[1]), (tactic.name, fast.states[k].name)
        assert out_f[2] == out_r[2]
        assert g_f.bit_generator.state == g_r.bit_generator.state  # the same draws
        assert (ctx_f.entered_at, ctx_f.busy, repr(ctx_f.memory)) == (ctx_r.entered_at, ctx_r.busy,
                                                                       repr(ctx_r.memory))
        n += 1
    return n


LIBRARY = compile_paths([ROOT / "tactics", ROOT / "benchmarks" / "scenes.tactic"]).library


@pytest.mark.parametrize("name", sorted(LIBRARY.tactics))
def test_library_tactics_compiled_match_the_reference(name: str) -> None:
    rng = np.random.default_rng(sum(map(ord, name)))
    t = LIBRARY.tactics[name]
    assert compare(t, {}, rng, 400) > 200
    assert compare(t, {}, rng, 150, mirrored=True) > 60  # an opponent's picture (named tuples)


STRUCTURED = compile_source("""
tactic shooter(kick_speed: speed = 5 m/s, spot: point = (1 m, 0 m)) {
  let aim ~ uniform(opponent_goal_mouth)
  let turns = 0
  condition open_shot = has_ball and clear_path(self, aim)
  timeout 3 s -> gave_up
  start get
  state get = GetBall() {
    after 2 tries -> gave_up
    when has_ball and turns < 2 -> turn
    when open_shot -> kick
  }
  state turn = TurnWithBall(target = aim) {
    let turns = turns + 1
    let aim ~ normal(aim, 0.1 m)
    when not has_ball -> get
    when done -> kick
  }
  state kick = Kick(target = aim, speed = kick_speed) {
    when ball_in(opponent_goal) -> scored
    when done or not has_ball -> get
  }
  success state scored
  failure state gave_up
}
tactic boss(spot: point = (2 m, 1 m)) {
  let n = 0
  start attack
  state attack = shooter(kick_speed = 6 m/s, spot = spot) {
    let n = n + 1
    when succeeded -> park
    when failed and n < 3 -> attack
    when failed: 0.5 -> park, 0.5 -> attack
  }
  state park = GoTo(target = spot) { when done -> attack }
}
tactic big_boss() {
  start run
  state run = boss(spot = ball) { when done -> run }
}
""").tactics


@pytest.mark.parametrize("name", sorted(STRUCTURED))
def test_memory_sub_tactics_timeouts_and_tries_compiled_match_the_reference(name: str) -> None:
    rng = np.random.default_rng(sum(map(ord, name)) + 1)
    assert compare(STRUCTURED[name], {}, rng, 300) > 150


def test_tactics_with_world_parameters_and_other_arguments(tmp_path: Path) -> None:
    rng = np.random.default_rng(5)
    t = LIBRARY.tactics["defender"]
    src = {"distance": "0.8 m", "challenge": "distance(ball, own_goal) / 3", "keep_out": "x(ball) + 5 m"}
    f = tmp_path / "s.scene"
    f.write_text(f"""use "{ROOT / 'tactics' / 'defender.tactic'}"
      scene s {{ ball at (1 m, 1 m)
        robot 0 at (0 m, 0 m) runs defender({', '.join(f'{k} = {v}' for k, v in src.items())}) }}""")
    lib = compile_paths([f]).library
    args = lib.scenes["s"].robots[0].behaviour.args  # type: ignore[union-attr]
    assert set(args) == set(src)
    assert compare(t, args, rng, 300) > 150


# ---- random well-typed tactics -------------------------------------------------------------------------

ROBOTS = ["self", "robot(1)", "robot(2)", "robot(7)", "opponent(0)", "nearest_teammate", "nearest_opponent",
          "opponent_nearest_ball"]
REGIONS = ["own_goal", "opponent_goal", "own_half", "opponent_half", "own_defense_area", "field", "center_circle",
           "own_goal_mouth", "opponent_goal_mouth"]


class Gen:
    """Random expressions of the language by type and unit (length L, plain number N, point P, condition B);
    depth 0 gives atoms only."""

    def __init__(self, rng: np.random.Generator):
        self.rng = rng

    def pick(self, xs: list[Any]) -> str:
        x = xs[int(self.rng.integers(len(xs)))]
        return x() if callable(x) else x  # type: ignore[no-any-return]

    def num(self, lo: float, hi: float) -> str:
        v = float(self.rng.uniform(lo, hi))
        return "0" if self.rng.random() < 0.05 else f"{v:.3g}"

    def L(self, d: int) -> str:
        atoms = [lambda: f"{self.num(-3, 3)} m", "p"]
        if d <= 0 or self.rng.random() < 0.25:
            return self.pick(atoms)
        e = d - 1
        return self.pick([lambda: f"({self.L(e)}) + ({self.L(e)})", lambda: f"({self.L(e)}) - ({self.L(e)})",
                          lambda: f"({self.N(e)}) * ({self.L(e)})", lambda: f"({self.L(e)}) / ({self.N(e)})",
                          lambda: f"-({self.L(e)})", lambda: f"distance({self.P(e)}, {self.P(e)})",
                          lambda: f"x({self.P(e)})", lambda: f"y({self.P(e)})"])

    def N(self, d: int) -> str:
        if d <= 0 or self.rng.random() < 0.4:
            return self.pick([lambda: self.num(-3, 3), "n"])
        e = d - 1
        return self.pick([lambda: f"({self.N(e)}) * ({self.N(e)})", lambda: f"({self.N(e)}) - ({self.N(e)})",
                          lambda: f"({self.L(e)}) / ({self.L(e)})"])

    def P(self, d: int) -> str:
        atoms = ["ball", "q", lambda: self.pick(ROBOTS), lambda: self.pick(REGIONS),
                 "ball_crossing(own_goal_mouth)", lambda: f"({self.num(-3, 3)} m, {self.num(-3, 3)} m)"]
        if d <= 0 or self.rng.random() < 0.3:
            return self.pick(atoms)
        e = d - 1
        return self.pick([lambda: f"({self.P(e)}) + ({self.P(e)})", lambda: f"({self.P(e)}) - ({self.P(e)})",
                          lambda: f"({self.N(e)}) * ({self.P(e)})", lambda: f"({self.P(e)}) / ({self.N(e)})",
                          lambda: f"({self.L(e)}, {self.L(e)})", lambda: f"(ball) - ({self.P(e)})"])

    def B(self, d: int) -> str:
        cmp = self.pick(["<", "<=", ">", ">=", "==", "!="])
        atoms = ["has_ball", lambda: f"has_ball({self.pick(ROBOTS)})", lambda: f"ball_in({self.pick(REGIONS)})",
                 "done", "true", "false", lambda: f"ball_toward({self.pick(REGIONS)}, min_speed = 0.5 m/s)",
                 lambda: f"elapsed > {self.num(0, 3)} s", lambda: f"ball_speed < {self.num(0, 3)} m/s"]
        if d <= 0 or self.rng.random() < 0.3:
            return self.pick(atoms)
        e = d - 1
        return self.pick([lambda: f"({self.L(e)}) {cmp} ({self.L(e)})", lambda: f"({self.B(e)}) and ({self.B(e)})",
                          lambda: f"({self.B(e)}) or ({self.B(e)}) or ({self.B(e)})", lambda: f"not ({self.B(e)})",
                          lambda: f"clear_path({self.P(e)}, {self.P(e)})",
                          lambda: f"inside({self.P(e)}, {self.pick(REGIONS)})", lambda: f"aimed_at({self.P(e)})",
                          lambda: f"heading_error({self.P(e)}) {cmp} {self.num(-2, 2)} rad",
                          lambda: f"speed({self.pick(ROBOTS)}) {cmp} {self.num(0, 2)} m/s",
                          lambda: f"orientation {cmp} {self.num(-3, 3)} rad",
                          lambda: f"time > {self.num(0, 20)} s"])

    def tactic(self) -> str:
        d = 3
        a, b, c, e = self.B(d), self.B(d), self.B(d), self.B(d)
        return f"""
tactic t(p: length = {self.num(-2, 2)} m, n: number = {self.num(-2, 2)}, q: point = ({self.num(-3, 3)} m, 1 m)) {{
  start a
  state a = GoTo(target = {self.P(d)}, speed = 2 m/s, face = {self.P(1)}) {{
    when {a} -> b
    when {b}: 0.3 -> c, 0.7 -> b
  }}
  state b = Block(threat = {self.P(d)}, guard = {self.P(d)}, distance = {self.L(d)}) {{
    when {c} -> a
    after 1 s -> d
  }}
  state c = Kick(target = {self.P(d)}, speed = 3 m/s) {{
    when {e} -> a
  }}
  state d = GoTo(target ~ uniform({self.P(1)}, {self.P(1)}), orientation = {self.num(-3, 3)} rad) {{
    when done -> a
  }}
}}
"""


def test_random_tactics_compiled_match_the_reference() -> None:
    rng = np.random.default_rng(2024)
    ids = [ME, RobotId("blue", 1), RobotId("blue", 2), RobotId("yellow", 0), RobotId("yellow", 1)]
    tried = compared = 0
    for _ in range(120):
        try:
            lib = compile_source(Gen(rng).tactic(), "<random>")
        except CompileError:
            continue
        tried += 1
        compared += compare(lib.tactics["t"], {}, rng, 40, ids=ids)
    assert tried >= 100 and compared >= 2500, (tried, compared)


# ---- a non-finite argument ---------------------------------------------------------------------------

NAN_SCENE = """
tactic runner() {
  start go
  state go = GoTo(target = (1 m, 0 m)) { when elapsed > 0.2 s -> far }
  state far = GoTo(target = (x(ball) / ((y(ball) - y(ball)) / 1 m), 0 m), speed = 2 m/s)
}
scene s {
  ball at (1 m, 0.5 m)
  robot 0 at (0 m, 0 m) runs runner()
}
"""


def test_a_non_finite_argument_is_an_error_naming_tactic_state_and_argument() -> None:
    lib = compile_source(NAN_SCENE, "<nan>")
    run = build_scene(lib.scenes["s"], lib)
    from runtime.rollout import rollout

    with pytest.raises(EvaluationError, match=r"tactic `runner` on blue0, state `far`: the argument `target` of "
                                              r"GoTo is not finite \(\(inf, 0\.0\)\)"):
        rollout(run, 0, 1.0)


def test_tactic_sim_reports_a_non_finite_argument_without_a_traceback(tmp_path: Path) -> None:
    f = tmp_path / "nan.tactic"
    f.write_text(NAN_SCENE)
    for cmd in (["sim", str(f), "--seconds", "1"], ["plan", str(f), "--scene", "s", "--goal", "ball_in(own_goal)",
                                                   "--iterations", "300"]):
        p = subprocess.run([sys.executable, "-m", "tactic_dsl", *cmd], capture_output=True, text=True, cwd=ROOT,
                           timeout=120)
        assert p.returncode == 1, (cmd, p.stdout, p.stderr)
        assert "Traceback" not in p.stderr and "argument `target` of GoTo is not finite" in p.stderr, p.stderr
