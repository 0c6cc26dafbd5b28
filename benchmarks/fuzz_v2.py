"""Fuzz the compiler with v2 text (a script, not a test): no input may end in a traceback.

Every input is a file of the whole language as it is now - tactics with parameters, `let` memory, named
`condition`s, a `timeout`, states that run skills or sub-tactics, `stay`, `after N tries`, probabilistic
branches, `succeeded`/`failed`; configured skills; plays with roles, pinned robots, `role(NAME)` and states
(role assignments, clauses, `stay`); playbooks (entries with `priority` and `hold`); scenes with placements,
`runs`, `play`, `playbook`, `goal`, expectations, scripted `referee` commands and `goalkeeper` - drawn
from small pools of names so that references mostly resolve, then, for half of them, broken by deleting,
inserting, duplicating or swapping tokens (the grammar-mutation half). Each goes through ``compile_source``
(the checks of `tactic check`, `compile`, `render`, `sim` and the language server); a library that compiles is
also rendered (``render.library_graph`` with the plays expanded, the DOT text: no Graphviz needed) and
formatted (``fmt.format_text``). Anything but a ``CompileError`` is a traceback: counted, and the first ones
printed with the input that raised it.

A lean version runs in the tests (tests/test_compiler_fuzz.py, a few hundred inputs of the same generator).

Usage: nice python benchmarks/fuzz_v2.py [--n 100000] [--seed 0] [--show 3] [--shard K/N]
"""

from __future__ import annotations

import argparse
import sys
import time
import traceback
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tactic_dsl import compile_source  # noqa: E402
from tactic_dsl.builtins_table import FUNCTIONS, SKILLS  # noqa: E402
from tactic_dsl.diagnostics import CompileError, render_all  # noqa: E402

SKILL_NAMES = sorted(SKILLS) + ["Fast", "Nope"]
FUNCTION_NAMES = sorted(FUNCTIONS)
STATES = ["a", "b", "c", "get", "shoot", "won", "lost"]
TACTICS = ["t", "u", "fetch", "attacker"]
PARAMS = ["p", "spot", "who", "n"]
MEMORY = ["shots", "aim", "tries_left"]
CONDITIONS = ["open", "near", "ready"]
ROLES = ["r1", "r2", "keeper"]
TYPES = ["number", "length", "duration", "angle", "speed", "point", "region", "robot", "bool", "lenght"]
UNITS = ["m", "cm", "s", "ms", "deg", "rad", "m/s", "m/s^2", "rad/s"]
GAME_STATES = ["stopped", "halted", "running", "our_kickoff", "their_kickoff", "our_free_kick", "their_penalty",
               "ball_placement_us"]
REFEREE = ["halt", "stop", "normal_start", "force_start", "prepare_kickoff", "prepare_penalty", "direct_free",
           "timeout", "ball_placement", "goal", "bogus"]
ARGS = ["target", "speed", "tolerance", "receiver", "duration", "position", "region", "who", "spot", "bogus"]


class Gen:
    """Text of the language from one seeded generator (numpy: the house rule for random choices)."""

    def __init__(self, rng: np.random.Generator):
        self.rng = rng

    def pick(self, items: list[str]) -> str:
        return items[int(self.rng.integers(len(items)))]

    def chance(self, p: float) -> bool:
        return bool(self.rng.random() < p)

    def many(self, make: object, lo: int, hi: int) -> list[str]:
        return [make() for _ in range(int(self.rng.integers(lo, hi + 1)))]  # type: ignore[operator]

    def number(self) -> str:
        return self.pick(["0", "1", "0.5", "2", "3", "0.25", "1e3", "-1", "10"])

    def quantity(self) -> str:
        return f"{self.number()} {self.pick(UNITS)}"

    def atom(self) -> str:
        return self.pick([self.quantity(), self.number(), self.pick(FUNCTION_NAMES), self.pick(PARAMS),
                          self.pick(MEMORY), self.pick(CONDITIONS), "true", "false", "done", "succeeded", "failed",
                          "self", "ball", f"robot({int(self.rng.integers(0, 4))})", f"role({self.pick(ROLES)})"])

    def expr(self, depth: int = 0) -> str:
        if depth > 2 or self.chance(0.4):
            return self.atom()
        k = int(self.rng.integers(6))
        if k == 0:
            return f"{self.expr(depth + 1)} {self.pick(['+', '-', '*', '/'])} {self.expr(depth + 1)}"
        if k == 1:
            return f"{self.expr(depth + 1)} {self.pick(['<', '<=', '>', '==', '!='])} {self.expr(depth + 1)}"
        if k == 2:
            return f"{self.expr(depth + 1)} {self.pick(['and', 'or'])} not {self.expr(depth + 1)}"
        if k == 3:
            return f"({self.expr(depth + 1)}, {self.expr(depth + 1)})"
        args = ", ".join(self.many(lambda: self.expr(depth + 1), 0, 2))
        return f"{self.pick(FUNCTION_NAMES + ['nope'])}({args})"

    def dist(self) -> str:
        args = ", ".join(self.many(self.expr, 0, 3))
        return f"{self.pick(['uniform', 'normal', 'choice', 'gauss'])}({args})"

    def args(self) -> str:
        return ", ".join(self.many(lambda: f"{self.pick(ARGS)} = {self.expr()}" if self.chance(0.8)
                                   else f"{self.pick(ARGS)} ~ {self.dist()}", 0, 3))

    def outcome(self) -> str:
        if self.chance(0.7):
            return f"-> {self.pick(STATES)}"
        return ": " + ", ".join(f"{self.pick(['0.5', '0.3', '0.7', '1', 'p'])} -> {self.pick(STATES)}"
                                for _ in range(int(self.rng.integers(1, 4))))

    def clause(self) -> str:
        k = int(self.rng.integers(5))
        if k == 0:
            return f"when {self.expr()} {self.outcome()}"
        if k == 1:
            return f"after {self.pick([self.quantity(), '0 s', self.expr()])} {self.outcome()}"
        if k == 2:
            return f"after {self.pick(['3', '1', '0', '2.5', 'n'])} tries {self.outcome()}"
        if k == 3:
            return f"otherwise {self.outcome()}"
        return self.pick(["stay", f"let {self.pick(MEMORY)} = {self.expr()}",
                          f"let {self.pick(MEMORY)} ~ {self.dist()}"])

    def block(self) -> str:
        if self.chance(0.15):
            return ""
        return "{\n    " + "\n    ".join(self.many(self.clause, 0, 4)) + "\n  }"

    def tactic_item(self) -> str:
        k = int(self.rng.integers(8))
        if k <= 3:
            run = self.pick(SKILL_NAMES) if self.chance(0.7) else self.pick(TACTICS)
            return f"state {self.pick(STATES)} = {run}({self.args()}) {self.block()}"
        if k == 4:
            return f"{self.pick(['success', 'failure'])} state {self.pick(STATES)}"
        if k == 5:
            return f"let {self.pick(MEMORY)} = {self.expr()}" if self.chance(0.5) else \
                f"let {self.pick(MEMORY)} ~ {self.dist()}"
        if k == 6:
            return f"condition {self.pick(CONDITIONS)} = {self.expr()}"
        return f"timeout {self.pick([self.quantity(), '0 s', '-1 s', self.expr()])} -> {self.pick(STATES)}"

    def params(self) -> str:
        return ", ".join(self.many(lambda: f"{self.pick(PARAMS)}: {self.pick(TYPES)}"
                                   + (f" = {self.expr()}" if self.chance(0.6) else ""), 0, 2))

    def tactic(self) -> str:
        items = [f"start {self.pick(STATES)}"] * int(self.rng.integers(0, 3)) + self.many(self.tactic_item, 1, 6)
        self.rng.shuffle(items)  # type: ignore[arg-type]
        return f"tactic {self.pick(TACTICS)}({self.params()}) {{\n  " + "\n  ".join(items) + "\n}"

    def play(self) -> str:
        roles = self.many(lambda: f"role {self.pick(ROLES)} = {self.pick(TACTICS)}({self.args()})"
                          + (f" on robot {int(self.rng.integers(0, 4))}" if self.chance(0.3) else ""), 0, 3)
        states: list[str] = []
        if self.chance(0.7):
            states.append(f"start {self.pick(STATES)}")
            for _ in range(int(self.rng.integers(1, 4))):
                body = self.many(lambda: f"{self.pick(ROLES)} = {self.pick(TACTICS)}({self.args()})"
                                 if self.chance(0.4) else self.clause(), 0, 3)
                states.append(f"state {self.pick(STATES)} {{\n    " + "\n    ".join(body) + "\n  }")
        return f"play pl({self.params()}) {{\n  " + "\n  ".join(roles + states) + "\n}"

    def point(self) -> str:
        return f"({self.pick(['0 m', '1 m', '-2 m', '0.5 m', '9 m'])}, {self.pick(['0 m', '1 m', '-1 m', '4 m'])})"

    def scene_item(self) -> str:
        k = int(self.rng.integers(7))
        if k <= 1:
            runs = self.pick(["", f"runs {self.pick(TACTICS)}({self.args()})", f"runs {self.pick(TACTICS)}",
                              f"path {self.point()} -> {self.point()}", f"drives {self.point()}"])
            who = "robot" if self.chance(0.7) else "opponent"
            return f"{who} {int(self.rng.integers(0, 4))} at {self.point()} {runs}"
        if k == 2:
            return f"ball at {self.point()}"
        if k == 3:
            return self.pick(["play pl()", "play pl", "division A", "seed 3", "duration 5 s", "spec max_speed = 2 m/s"])
        if k == 4:
            return f"goal {self.pick(['', 'never ', 'not '])}{self.expr()}"
        if k == 5 and self.chance(0.5):
            return self.pick([self.referee_line(), "playbook book", f"goalkeeper {int(self.rng.integers(0, 4))}",
                              "expect placed within 0.15 m within 30 s"])
        return self.pick([f"expect eventually {self.expr()} within 3 s", f"expect never {self.expr()}",
                          f"expect always {self.expr()}", f"expect {self.expr()} at 2 s",
                          f"expect plan reaches {self.expr()} within 100 iterations"])

    def playbook(self) -> str:
        """`playbook NAME { when COND -> play(...) [priority N] [hold T] ... otherwise -> play() }`."""
        entries = self.many(lambda: self.pick([f"when {self.pick(GAME_STATES)}", f"when {self.expr()}", "otherwise"])
                            + f" -> {self.pick(['pl', 'q', 'nope'])}({self.args() if self.chance(0.2) else ''})"
                            + (f" priority {self.pick(['1', '2', '-1', 'x'])}" if self.chance(0.3) else "")
                            + (f" hold {self.pick(['1 s', '0 s', '2'])}" if self.chance(0.2) else ""), 0, 4)
        return "playbook book {\n  " + "\n  ".join(entries) + "\n}"

    def referee_line(self) -> str:
        team = self.pick(["", " us", " them"])
        target = f" {self.point()}" if self.chance(0.3) else ""
        return f"referee {self.pick(REFEREE)}{team}{target} at {self.pick(['1 s', '0 s', '2 s', '99 s', 'x'])}"

    def scene(self) -> str:
        return "scene s {\n  " + "\n  ".join(self.many(self.scene_item, 1, 6)) + "\n}"

    def tame_tactic(self, name: str) -> str:
        """A tactic that mostly compiles: declared states, conditions and memory used as their types."""
        clauses = ["when has_ball -> b", "after 1 s -> c", "after 3 tries -> lost", "when done -> won",
                   "when near -> b", "when open and has_ball -> c", "otherwise -> a", "stay",
                   "let shots = shots + 1", "when shots > 2 -> lost", "after 0 s -> a",
                   "when done: 0.5 -> b, 0.5 -> c"]
        skills = ["GetBall()", "Stop()", "Kick(target = opponent_goal)", "Block()", "Wait(duration = 1 s)",
                  self.pick(["t()", "u()"]), "GoTo(target = (1 m, 0 m))"]
        lines = ["let shots = 0", "condition near = distance(self, ball) < 0.5 m", "condition open = true",
                 "start a"]
        if self.chance(0.5):
            lines.append(self.pick(["timeout 5 s -> lost", "timeout 5 s -> lost", "timeout 5 s -> lost",
                                    "timeout 0 s -> lost"]))
        for s in ["a", "b", "c"]:
            body = "\n    ".join(self.pick(clauses) for _ in range(int(self.rng.integers(0, 3))))
            lines.append(f"state {s} = {self.pick(skills)} {{\n    {body}\n  }}")
        lines += ["success state won", "failure state lost"]
        return f"tactic {name}() {{\n  " + "\n  ".join(lines) + "\n}"

    def tame_play(self) -> str:
        body = ["role r1 = t()", "role r2 = u()", "start a"]
        clauses = ["after 2 s -> b", "when has_ball(role(r1)) -> c", "stay", "r1 = u()",
                   "r2 = t()", "otherwise -> a", "after 1 s: 0.5 -> a, 0.5 -> b"]
        for s in ["a", "b", "c"]:
            items = "\n    ".join(self.pick(clauses) for _ in range(int(self.rng.integers(0, 3))))
            body.append(f"state {s} {{\n    {items}\n  }}")
        return "play pl() {\n  " + "\n  ".join(body) + "\n}"

    def tame_file(self) -> str:
        parts = [self.tame_tactic("t"), self.tame_tactic("u")]
        if self.chance(0.1):  # the crash of issue 27, and the like
            head = "play q() {\n  role r = t()\n  start a\n  state a {\n    "
            parts.append(head + self.pick(["after 3 tries -> a", "stay"]) + "\n  }\n}")
        runs = ["robot 2 at (2 m, 0 m) runs t()"]
        if self.chance(0.6):
            parts.append(self.tame_play())
            runs.append("play pl()")
            if self.chance(0.5):
                parts.append("playbook book {\n  when stopped -> pl()\n  when running -> pl() priority 1\n"
                             "  otherwise -> pl()\n}")
                runs.append("playbook book")
        if self.chance(0.4):
            parts.append("scene s {\n  ball at (1 m, 1 m)\n  robot 0 at (0 m, 0 m)\n  robot 1 at (-1 m, 0 m)\n  "
                         + self.pick(runs)
                         + "\n  duration 2 s\n" + (f"  {self.referee_line()}\n" if self.chance(0.5) else "") + "}")
        return "\n\n".join(parts) + "\n"

    def file(self) -> str:
        if self.chance(0.5):
            return self.tame_file()
        parts = self.many(lambda: self.pick(["t", "t", "p", "sc", "sk", "pb"]), 1, 4)
        out = []
        for p in parts:
            if p == "t":
                out.append(self.tactic())
            elif p == "p":
                out.append(self.play())
            elif p == "pb":
                out.append(self.playbook())
            elif p == "sc":
                out.append(self.scene())
            else:
                out.append(f"skill Fast = {self.pick(SKILL_NAMES)}({self.args()})")
        return "\n\n".join(out) + "\n"


NOISE = ["{", "}", "(", ")", "->", ":", ",", "~", "=", "state", "tactic", "when", "after", "tries", "stay",
         "otherwise", "start", "success", "play", "role", "scene", "robot", "let", "condition", "timeout", "\n",
         "1", "2 s", "not", "-", ".", "#"]


def mutate(rng: np.random.Generator, text: str) -> str:
    """``text`` with 1-4 tokens deleted, inserted, duplicated or swapped."""
    import re

    parts = re.findall(r"\w+|[^\w\s]+|\s+", text) or [""]
    for _ in range(int(rng.integers(1, 5))):
        op = int(rng.integers(4))
        i = int(rng.integers(len(parts))) if parts else 0
        if op == 0 and parts:
            del parts[i]
        elif op == 1:
            parts.insert(i, NOISE[int(rng.integers(len(NOISE)))] + " ")
        elif op == 2 and parts:
            j = int(rng.integers(len(parts)))
            parts[i], parts[j] = parts[j], parts[i]
        elif parts:
            parts.insert(i, parts[i])
    return "".join(parts)


def inputs(n: int, seed: int) -> list[str]:
    """``n`` inputs of the generator seeded with ``seed``: the even ones as drawn, the odd ones mutated."""
    rng = np.random.default_rng(seed)
    g = Gen(rng)
    out = []
    for k in range(n):
        text = g.file()
        out.append(mutate(rng, text) if k % 2 else text)
    return out


def run_one(text: str) -> bool:
    """Compile (and, when that works, render and format) one input; True when it compiled."""
    from tactic_dsl.fmt import format_text
    from tactic_dsl.render import library_graph

    try:
        lib = compile_source(text, "fuzz.tactic")
    except CompileError as e:
        render_all(e.diagnostics.sorted(), e.sources)
        return False
    library_graph(lib, sorted(lib.tactics), sorted(lib.plays), expand=True).source  # noqa: B018
    format_text(text)
    return True


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=100_000, help="how many inputs (default 100000)")
    ap.add_argument("--seed", type=int, default=0, help="the generator's seed (default 0)")
    ap.add_argument("--show", type=int, default=3, help="tracebacks to print in full (default 3)")
    ap.add_argument("--shard", default="0/1", metavar="K/N",
                    help="run only the K-th of N interleaved parts (batches of 1000) of the same N inputs, to run "
                    "the parts in parallel processes (default 0/1: all)")
    args = ap.parse_args(argv)
    try:
        k, n_shards = (int(x) for x in args.shard.split("/"))
        if not 0 <= k < n_shards:
            raise ValueError
    except ValueError:
        ap.error(f"--shard wants K/N with 0 <= K < N, not {args.shard!r}")
    t0 = time.process_time()
    crashes: dict[str, int] = {}
    compiled = 0
    shown = 0
    batch = 1000
    done = 0
    for start in range(0, args.n, batch):
        if (start // batch) % n_shards != k:
            continue
        if done and done % 10_000 == 0:  # progress on stderr, for long runs on a shared machine
            print(f"  {done} inputs: {sum(crashes.values())} tracebacks so far", file=sys.stderr, flush=True)
        done += min(batch, args.n - start)
        for text in inputs(min(batch, args.n - start), args.seed * 1_000_003 + start):
            try:
                compiled += run_one(text)
            except Exception as e:  # noqa: BLE001 - what the fuzzer is looking for
                key = f"{type(e).__name__}: {str(e)[:80]}"
                crashes[key] = crashes.get(key, 0) + 1
                if shown < args.show:
                    shown += 1
                    print("---- input:\n" + text + "\n---- raised:\n" + traceback.format_exc(), file=sys.stderr)
    n_crash = sum(crashes.values())
    part = "" if n_shards == 1 else f", part {k}/{n_shards} of {args.n}"
    print(f"{done} inputs (seed {args.seed}{part}): {compiled} compiled, {done - compiled - n_crash} rejected with "
          f"diagnostics, {n_crash} tracebacks; {time.process_time() - t0:.0f} s CPU")
    for key, count in sorted(crashes.items(), key=lambda kv: -kv[1]):
        print(f"  {count:6d}  {key}")
    return 1 if n_crash else 0


if __name__ == "__main__":
    sys.exit(main())
