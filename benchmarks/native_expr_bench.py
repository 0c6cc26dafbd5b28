"""Micro-benchmark of native tactic expressions (native/src/expr, runtime/native/lower.py; a script, not a test).

For every state of every tactic of tactics/, examples/ and benchmarks/scenes.tactic (bound to blue 0), on random
6 v 6 worlds: the CPU time of what a tick of the state evaluates at most - every guard, then the skill's arguments
over the world - by the Python codegen path (the expressions compiled by codegen's own Generator into one function of
``(ctx, ts)`` as a state's function is: the tactic state unpacked and the world's locals read once) against the
native program (many repetitions on one picture, the process's CPU time less the picture's conversion from
Python, which the native tactic automaton does not pay: it holds its picture natively). The same seeded worlds
every run (numpy Generator, seed 0).

Usage: python benchmarks/native_expr_bench.py [--worlds N] [--repeat R]
"""

from __future__ import annotations

import argparse
import ast
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from runtime.native.lower import LowerError, lower_tactic, opcodes
from runtime.stp import codegen
from runtime.stp.context import Context
from runtime.stp.registry import default_registry
from runtime.stp.tactics import BoundTactic, TacticState
from runtime.world.field import Field
from runtime.world.types import BallState, RobotId, RobotState, WorldState
from tactic_dsl import compile_paths
from tactic_dsl import model as m

ROOT = Path(__file__).resolve().parent.parent
REG = default_registry()
FIELD = Field.division("B")
ME = RobotId("blue", 0)


def state_fn(bt: BoundTactic, ctx: Context, exprs: list[tuple[Any, bool]]) -> Any:
    """One state's guards and skill arguments compiled as codegen compiles a state's function (the tactic state
    unpacked and the world's locals read once, then every expression), returning all their values."""
    gen = codegen.Generator(bt, ctx)
    gen.uses = set()
    values = []
    for e, is_point in exprs:
        x = gen.expr(e, bt.params)
        values.append(gen.node(gen.point(x) if is_point else x))
    names: list[ast.expr] = [ast.Name(f"_ts{i}", ast.Store()) for i in range(6)]
    head: list[ast.stmt] = [ast.Assign([ast.Tuple(names, ast.Store())], ast.Name("ts", ast.Load())),
                            ast.Assign([ast.Attribute(ast.Name("ctx", ast.Load()), "entered_at", ast.Store())],
                                       ast.Name("_ts1", ast.Load()))]
    body = head + codegen._prologue(gen.uses) + [ast.Return(ast.Tuple(values, ast.Load()))]
    tree = ast.Module([ast.FunctionDef("f", codegen._args(["ctx", "ts"]), body, [], None, None)], [])
    codegen._locate(tree)
    exec(compile(tree, "<state>", "exec"), gen.ns)  # an ast made by codegen's own Generator, no file text
    return gen.ns["f"]


def world(rng: np.random.Generator) -> WorldState:
    def u(a: float, b: float) -> float:
        return float(rng.uniform(a, b))

    robots = {RobotId(team, i): RobotState(u(-4.5, 4.5), u(-3, 3), u(-math.pi, math.pi), u(-2, 2), u(-2, 2),
                                           u(-3, 3), bool(rng.random() < 0.2))
              for team in ("blue", "yellow") for i in range(6)}
    return WorldState(u(2, 20), BallState(u(-4.5, 4.5), u(-3, 3), u(-3, 3), u(-3, 3)), robots)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=20000)
    args = ap.parse_args()
    lib = compile_paths([ROOT / "tactics", ROOT / "examples", ROOT / "benchmarks" / "scenes.tactic"],
                        registry=REG).library
    rng = np.random.default_rng(0)
    worlds = [world(rng) for _ in range(args.worlds)]
    total_py = total_nat = 0.0
    exprs_all = states_all = lowered = 0
    ops = opcodes()
    consts = {ops[k][0] for k in ("num", "bool", "point_const", "robot", "region", "none")}
    print(f"{'tactic':<18} {'states':>6} {'exprs':>6} {'nodes':>6} {'python ns/state':>16} {'native ns/state':>16} "
          f"{'ratio':>6}")
    for name, t in sorted(lib.tactics.items()):
        bt = BoundTactic(t, ME, {}, REG)
        ctx0 = Context(None, FIELD, FIELD.regions, ME)  # type: ignore[arg-type]
        try:
            lt = lower_tactic(bt, ctx0)
        except LowerError as e:
            print(f"{name:<18} not lowered: {e}")
            continue
        lowered += 1
        memory = tuple((0.5, 0.5) if s.type == "point" else 1.0 for s in t.memory)
        mem = [lt.program.tagged(v) for v in memory]
        run = lt.program.native.repeat_eval
        py = nat = 0.0
        n_states = n_exprs = 0
        for st, ms, ls in zip(bt.states, t.states, lt.states, strict=True):
            # what a tick of this state evaluates at most: every guard, then the skill's live arguments
            exprs: list[tuple[Any, bool]] = [(c.condition, False) for c in st.model_clauses]
            roots = list(ls.guards)
            if ms.call is not None:
                for q in REG.skills[ms.call.skill].params:
                    a = ms.call.args.get(q.name)
                    if isinstance(a, m.Value) and q.name in ls.args \
                            and lt.program.nodes[ls.args[q.name]][0] not in consts:  # constants: not evaluated
                        exprs.append((a.expr, q.type == "point"))
                        roots.append(ls.args[q.name])
            if not exprs:
                continue
            fn = state_fn(bt, ctx0, exprs)
            n_states += 1
            n_exprs += len(exprs)
            for ws in worlds:
                ctx = Context(ws, FIELD, FIELD.regions, ME, memory=memory)
                ts = TacticState(0, ws.t - 1.0, (), None, True, memory)
                reps = max(1, args.repeat // 20)
                t0 = time.process_time()
                for _ in range(reps):
                    fn(ctx, ts)
                py += (time.process_time() - t0) / reps
                t0 = time.process_time()
                run(roots, ws, (ME.team, ME.id), args.repeat, ws.t - 1.0, True, mem, None)
                t1 = time.process_time()
                run(roots, ws, (ME.team, ME.id), 0, ws.t - 1.0, True, mem, None)  # the picture's conversion alone
                t2 = time.process_time()
                nat += max(0.0, (t1 - t0) - (t2 - t1)) / args.repeat
        if not n_states:
            continue
        py_ns = py / len(worlds) / n_states * 1e9
        nat_ns = nat / len(worlds) / n_states * 1e9
        total_py += py / len(worlds)
        total_nat += nat / len(worlds)
        exprs_all += n_exprs
        states_all += n_states
        print(f"{name:<18} {n_states:>6} {n_exprs:>6} {len(lt.program.nodes):>6} {py_ns:>16.0f} {nat_ns:>16.1f} "
              f"{py_ns / nat_ns:>6.1f}")
    print(f"lowered {lowered} of {len(lib.tactics)} tactics; {states_all} states, {exprs_all} guards and arguments: "
          f"python {total_py / states_all * 1e9:.0f} ns, native {total_nat / states_all * 1e9:.0f} ns per state "
          f"({total_py / exprs_all * 1e9:.0f} / {total_nat / exprs_all * 1e9:.1f} ns per expression, "
          f"{total_py / total_nat:.1f}x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
