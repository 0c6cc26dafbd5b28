"""Micro-benchmark of native tactic expressions (native/src/expr, runtime/native/lower.py; a script, not a test).

For every tactic of tactics/ (bound to blue 0), on random 6 v 6 worlds: the CPU time of one guard's evaluation
by the Python codegen path (each guard compiled by codegen's own Generator into a function of ``(ctx, ts)``, the
state function's prologue included, as in a compiled state) against the native program (many repetitions on one
picture, the process's CPU time less the picture's conversion from Python, which the native tactic automaton does
not pay: it holds its picture natively). The same seeded worlds every run (numpy Generator, seed 0).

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

from runtime.native.lower import LowerError, lower_tactic
from runtime.stp import codegen
from runtime.stp.context import Context
from runtime.stp.registry import default_registry
from runtime.stp.tactics import BoundTactic, TacticState
from runtime.world.field import Field
from runtime.world.types import BallState, RobotId, RobotState, WorldState
from tactic_dsl import compile_paths

ROOT = Path(__file__).resolve().parent.parent
REG = default_registry()
FIELD = Field.division("B")
ME = RobotId("blue", 0)


def guard_fn(bt: BoundTactic, ctx: Context, e: Any) -> Any:
    """One guard compiled as a state's function compiles it (tactic state unpacked, world locals, the test)."""
    gen = codegen.Generator(bt, ctx)
    gen.uses = set()
    node = codegen._truth(gen.node(gen.expr(e, bt.params)))
    names: list[ast.expr] = [ast.Name(f"_ts{i}", ast.Store()) for i in range(6)]
    head: list[ast.stmt] = [ast.Assign([ast.Tuple(names, ast.Store())], ast.Name("ts", ast.Load())),
                            ast.Assign([ast.Attribute(ast.Name("ctx", ast.Load()), "entered_at", ast.Store())],
                                       ast.Name("_ts1", ast.Load()))]
    body = head + codegen._prologue(gen.uses) + [ast.Return(node)]
    tree = ast.Module([ast.FunctionDef("f", codegen._args(["ctx", "ts"]), body, [], None, None)], [])
    codegen._locate(tree)
    exec(compile(tree, "<guard>", "exec"), gen.ns)  # an ast made by codegen's own Generator, no file text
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
    guards_all = 0
    lowered = 0
    print(f"{'tactic':<18} {'guards':>6} {'nodes':>6} {'python ns/guard':>16} {'native ns/guard':>16} {'ratio':>6}")
    for name, t in sorted(lib.tactics.items()):
        bt = BoundTactic(t, ME, {}, REG)
        ctx0 = Context(None, FIELD, FIELD.regions, ME)  # type: ignore[arg-type]
        try:
            lt = lower_tactic(bt, ctx0)
        except LowerError as e:
            print(f"{name:<18} not lowered: {e}")
            continue
        lowered += 1
        exprs = [(c.condition, root) for st, ls in zip(bt.states, lt.states, strict=True)
                 for c, root in zip(st.model_clauses, ls.guards, strict=True)]
        if not exprs:
            continue
        fns = [guard_fn(bt, ctx0, e) for e, _ in exprs]
        roots = [r for _, r in exprs]
        memory = tuple((0.5, 0.5) if s.type == "point" else 1.0 for s in t.memory)
        py = nat = 0.0
        for ws in worlds:
            ctx = Context(ws, FIELD, FIELD.regions, ME, memory=memory)
            ts = TacticState(0, ws.t - 1.0, (), None, True, memory)
            reps = max(1, args.repeat // 10)
            t0 = time.process_time()
            for _ in range(reps):
                for f in fns:
                    f(ctx, ts)
            py += (time.process_time() - t0) / reps
            mem = [lt.program.tagged(v) for v in memory]
            run = lt.program.native.repeat_eval
            t0 = time.process_time()
            run(roots, ws, (ME.team, ME.id), args.repeat, ws.t - 1.0, True, mem, None)
            t1 = time.process_time()
            run(roots, ws, (ME.team, ME.id), 0, ws.t - 1.0, True, mem, None)  # the picture's conversion alone
            t2 = time.process_time()
            nat += max(0.0, (t1 - t0) - (t2 - t1)) / args.repeat
        py_ns = py / len(worlds) / len(exprs) * 1e9
        nat_ns = nat / len(worlds) / len(exprs) * 1e9
        total_py += py / len(worlds)
        total_nat += nat / len(worlds)
        guards_all += len(exprs)
        print(f"{name:<18} {len(exprs):>6} {len(lt.program.nodes):>6} {py_ns:>16.0f} {nat_ns:>16.1f} "
              f"{py_ns / nat_ns:>6.0f}")
    print(f"lowered {lowered} of {len(lib.tactics)} tactics; over all {guards_all} guards: python "
          f"{total_py / guards_all * 1e9:.0f} ns, native {total_nat / guards_all * 1e9:.1f} ns per guard "
          f"({total_py / total_nat:.0f}x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
