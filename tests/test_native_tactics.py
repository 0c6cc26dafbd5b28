"""The native tactic automaton (native/src/tactic/, runtime/native/tactics.py) against the Python path: numpy's
draws natively (``integers``, ``uniform``, the buffered half-word), tactic states through the native form and
back, and ticks of every library tactic from random states on random worlds, and multi-frame runs: the same
actions, tactic states, switches and generator states, bit for bit. Parts not yet native are called back in
Python; the automaton around them - clause order, branch draws, entering, lets, samples, sub-tactics - is native."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from runtime import core
from runtime.stp.closures import EvaluationError
from runtime.stp.context import Context
from runtime.stp.registry import default_registry
from runtime.stp.tactics import BoundTactic, TacticState
from runtime.stp.team import mirror_world
from runtime.world.field import Field
from runtime.world.spec import RobotSpec
from runtime.world.types import BallState, RobotId, RobotState, WorldState
from tactic_dsl import compile_paths, compile_source

native: Any = core.native_module()
pytestmark = pytest.mark.skipif(native is None, reason="the native core is not built (pip install -e .)")

ROOT = Path(__file__).resolve().parent.parent
REG = default_registry()
FIELD = Field.division("B")
ME = RobotId("blue", 0)
IDS = [ME, RobotId("blue", 1), RobotId("blue", 2), RobotId("yellow", 0), RobotId("yellow", 1)]
LIBRARY = compile_paths([ROOT / "tactics", ROOT / "benchmarks" / "scenes.tactic"]).library


def _native(bt: BoundTactic, lowered: bool = True) -> Any:
    """The native automaton of ``bt``: its expressions natively (n2's lowering) or, ``lowered=False``, called
    back into the closures."""
    from runtime.native.tactics import native_tactic

    return native_tactic(bt, Context(None, FIELD, FIELD.regions, bt.robot, spec=RobotSpec()) if lowered  # type: ignore[arg-type]
                         else None)


# ---- numpy's draws natively


@given(st.integers(0, 2**63), st.integers(1, 2**32), st.integers(0, 40), st.booleans())
@settings(max_examples=300, deadline=None)
def test_integers_are_numpys(seed: int, n: int, count: int, odd: bool) -> None:
    a, b = np.random.default_rng(seed), np.random.default_rng(seed)
    if odd:  # a 32-bit draw before: the generator holds the other half-word
        a.integers(5, dtype=np.int64), b.integers(5, dtype=np.int64)
    want = [int(a.integers(n)) for _ in range(count)]
    assert native.gen_integers(b, n, count) == want
    assert b.bit_generator.state == a.bit_generator.state
    assert float(b.random()) == float(a.random())  # and numpy goes on from the state handed back


@given(st.integers(0, 2**63), st.floats(-10, 10), st.floats(-10, 10), st.integers(0, 20))
@settings(max_examples=300, deadline=None)
def test_uniform_is_numpys(seed: int, low: float, high: float, count: int) -> None:
    low, high = min(low, high), max(low, high)  # numpy refuses high < low
    a, b = np.random.default_rng(seed), np.random.default_rng(seed)
    want = [float(a.uniform(low, high)) for _ in range(count)]
    got = native.gen_uniform(b, low, high, count)
    assert [x.hex() for x in got] == [x.hex() for x in want]
    assert b.bit_generator.state == a.bit_generator.state


def test_a_generator_other_than_pcg64_is_refused_clearly() -> None:
    g = np.random.Generator(np.random.MT19937(1))
    with pytest.raises(ValueError, match="PCG64, not MT19937"):
        native.gen_integers(g, 3, 1)


# ---- random worlds and states (as tests/test_tactics_compiled.py makes them)


def random_world(rng: np.random.Generator, ids: list[RobotId], t: float | None = None) -> WorldState:
    def u(a: float, b: float) -> float:
        return float(rng.uniform(a, b))

    bx, by = u(-4.6, 4.6), u(-3.1, 3.1)
    robots = {}
    for rid in ids:
        if rng.random() < 0.25:
            x, y = bx + u(-0.15, 0.15), by + u(-0.15, 0.15)
        else:
            x, y = u(-4.6, 4.6), u(-3.1, 3.1)
        robots[rid] = RobotState(x, y, u(-math.pi, math.pi), u(-2, 2) * (rng.random() < 0.8),
                                 u(-2, 2) * (rng.random() < 0.8), u(-5, 5) * (rng.random() < 0.7),
                                 bool(rng.random() < 0.3))
    still = rng.random() < 0.3
    ball = BallState(bx, by, 0.0 if still else u(-5, 5), 0.0 if still else u(-5, 5), 0.0)
    return WorldState(u(0, 20) if t is None else t, ball, robots)


def _value_of(type_name: str, rng: np.random.Generator) -> Any:
    if type_name == "point":
        return (float(rng.uniform(-4.5, 4.5)), float(rng.uniform(-3, 3)))
    if type_name == "bool":
        return bool(rng.random() < 0.5)
    return float(rng.uniform(0, 5))


def _outcome(f: Any, *args: Any) -> Any:
    try:
        return f(*args)
    except (EvaluationError, ZeroDivisionError) as e:
        return e


def _same(out_p: Any, out_n: Any, g_p: np.random.Generator, g_n: np.random.Generator, what: Any) -> None:
    if isinstance(out_p, Exception):
        assert type(out_n) is type(out_p) and str(out_n) == str(out_p), (what, out_p, out_n)
        return
    assert not isinstance(out_n, Exception), (what, out_n)
    a_p, ts_p, sw_p = out_p
    a_n, ts_n, sw_n = out_n
    assert tuple(a_n) == tuple(a_p) and [type(x) for x in a_n] == [type(x) for x in a_p], (what, a_p, a_n)
    assert repr(ts_n) == repr(ts_p), what
    assert sw_n == sw_p, what
    assert g_n.bit_generator.state == g_p.bit_generator.state, what


def compare_ticks(tactic: Any, rng: np.random.Generator, worlds: int, mirrored: bool = False,
                  lowered: bool = True) -> int:
    """Tick the Python (compiled) and the native automaton from the same random states; -> cases compared."""
    py_t = BoundTactic(tactic, ME, {}, REG)
    nat_b = BoundTactic(tactic, ME, {}, REG)
    nat = _native(nat_b, lowered)
    spec = RobotSpec()
    n = 0
    for _ in range(worlds):
        ws = random_world(rng, IDS)
        if mirrored:
            ws = mirror_world(ws)  # type: ignore[assignment]
        k = int(rng.integers(len(py_t.states)))
        seed = int(rng.integers(2**31))
        ctx = Context(ws, FIELD, FIELD.regions, ME, spec=spec)
        try:
            g = np.random.default_rng(seed)
            memory = py_t.initial(ctx, g).memory
            memory = tuple(_value_of(slot.type, rng) if v is None else v
                           for v, slot in zip(memory, tactic.memory, strict=True))
            ts0 = py_t._enter(k, ctx, g, memory)
        except (EvaluationError, ZeroDivisionError):
            continue
        ts = TacticState(ts0.state, ws.t - float(rng.uniform(0, 5)), ts0.samples, ts0.vars,
                         bool(rng.random() < 0.7), ts0.memory)
        assert repr(nat.roundtrip(ts)) == repr(ts)
        g_p, g_n = np.random.default_rng(seed + 1), np.random.default_rng(seed + 1)
        clauses = bool(rng.random() < 0.9)
        ctx_p = Context(ws, FIELD, FIELD.regions, ME, spec=spec)
        ctx_n = Context(ws, FIELD, FIELD.regions, ME, spec=spec)
        out_p = _outcome(py_t.tick, ctx_p, ts, g_p, clauses)
        out_n = _outcome(nat.tick, ctx_n, ts, g_n, clauses)
        _same(out_p, out_n, g_p, g_n, (tactic.name, py_t.states[k].name))
        n += 1
    return n


@pytest.mark.parametrize("name", sorted(LIBRARY.tactics))
def test_library_tactics_tick_natively_as_in_python(name: str) -> None:
    rng = np.random.default_rng(sum(map(ord, name)) + 25)
    t = LIBRARY.tactics[name]
    assert compare_ticks(t, rng, 300) > 150
    assert compare_ticks(t, rng, 100, mirrored=True) > 50


@pytest.mark.parametrize("name", ["attacker", "passer", "sampled_attacker"])
def test_called_back_expressions_tick_as_in_python(name: str) -> None:
    rng = np.random.default_rng(sum(map(ord, name)) + 26)
    assert compare_ticks(LIBRARY.tactics[name], rng, 200, lowered=False) > 100


def run_frames(tactic: Any, seed: int, frames: int) -> tuple[int, int]:
    """Both automata from their start over a run of random pictures (time going on by 1/60 s, the world jumping
    now and then so that clauses fire): every frame the same; -> (frames compared, switches seen)."""
    rng = np.random.default_rng(seed)
    py_t = BoundTactic(tactic, ME, {}, REG)
    nat = _native(BoundTactic(tactic, ME, {}, REG))
    spec = RobotSpec()
    t = float(rng.uniform(0, 5))
    ws = random_world(rng, IDS, t)
    ctx_p = Context(ws, FIELD, FIELD.regions, ME, spec=spec)
    ctx_n = Context(ws, FIELD, FIELD.regions, ME, spec=spec)
    g_p, g_n = np.random.default_rng(seed), np.random.default_rng(seed)
    s_p = _outcome(py_t.initial, ctx_p, g_p)
    s_n = _outcome(nat.initial, ctx_n, g_n)
    if isinstance(s_p, Exception):
        assert str(s_n) == str(s_p)
        return 0, 0
    assert repr(s_n) == repr(s_p)
    switches = done = 0
    for _ in range(frames):
        t += 1 / 60
        if rng.random() < 0.2:
            ws = random_world(rng, IDS, t)
        else:
            ws = WorldState(t, ws.ball, ws.robots)
        ctx_p.world = ctx_n.world = ws  # type: ignore[assignment]
        out_p = _outcome(py_t.tick, ctx_p, s_p, g_p)
        out_n = _outcome(nat.tick, ctx_n, s_p, g_n)
        _same(out_p, out_n, g_p, g_n, (tactic.name, seed))
        if isinstance(out_p, Exception):
            break
        s_p = out_p[1]
        switches += out_p[2] is not None
        done += 1
    return done, switches


@pytest.mark.parametrize("name", sorted(LIBRARY.tactics))
def test_library_tactics_run_natively_as_in_python(name: str) -> None:
    frames = sum(run_frames(LIBRARY.tactics[name], seed, 120)[0] for seed in range(8))
    assert frames > 400, name  # most runs went to the end (an error ends one, in both cores alike)


SAMPLED = """
tactic sampling(spot: point = (1 m, 0 m)) {
  let mark ~ uniform(0.5 m, 2 m)
  let pick ~ choice(1, 2, 3)
  start go
  state go = GoTo(target ~ uniform(spot, (-1 m, 2 m)), speed ~ choice(0.5 m/s, 1 m/s, 1.5 m/s)) {
    let here ~ normal(spot, 0.2 m)
    after 3 tries -> finished
    when elapsed > 0.05 s: 0.3 -> go, 0.7 -> wait
  }
  state wait = Wait(duration ~ normal(0.1 s, 0.05 s)) {
    when done -> go
  }
  success state finished
}
"""


@pytest.mark.parametrize("seed", range(6))
def test_sampled_arguments_lets_and_tries_run_natively_as_in_python(seed: int) -> None:
    lib = compile_source(SAMPLED, "<sampled>", REG)
    t = lib.tactics["sampling"]
    frames, switches = run_frames(t, seed, 200)
    assert frames == 200 and switches >= 2


def test_a_state_from_the_wrong_tactic_is_refused_clearly() -> None:
    nat = _native(BoundTactic(LIBRARY.tactics["attacker"], ME, {}, REG))
    with pytest.raises(ValueError, match="has no state 99"):
        nat.roundtrip(TacticState(99, 0.0, (), None, True, ()))
