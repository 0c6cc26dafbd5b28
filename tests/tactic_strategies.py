"""Hypothesis strategies that write tactic-language text from the grammar (tactic_dsl/grammar.lark).

Each strategy follows one rule of the grammar and joins tokens with spaces, so what it draws is
mostly well-formed, with names drawn from the registry, from the declaration and from nowhere: the
checks then have real work to do. ``mutated`` breaks any text by deleting, inserting and swapping
tokens, for the syntax error paths.
"""

from __future__ import annotations

import re

from hypothesis import strategies as st

from runtime.stp.registry import default_registry

REG = default_registry()
FUNCTIONS = sorted(REG.functions)
SKILLS = sorted(REG.skills)
PARAMS = ["p", "speed_limit", "spot", "d", "n"]
STATES = ["a", "b", "c", "get_ball", "kick", "won", "lost"]
TYPES = ["number", "length", "duration", "angle", "speed", "point", "region", "robot", "bool", "lenght"]
UNITS = ["m", "cm", "mm", "s", "ms", "deg", "rad", "m/s", "m/s^2", "rad/s", "deg/s"]
ARG_NAMES = ["target", "speed", "tolerance", "orientation", "face", "receiver", "duration", "threat", "guard",
             "distance", "position", "angular_speed", "who", "region", "a", "b", "bogus"]

names = st.sampled_from(FUNCTIONS + PARAMS + STATES + ["x_unknown", "Kick"])
numbers = st.one_of(st.sampled_from(["0", "1", "0.5", "0.8", "0.2", "2", "1e3", "1e999", ".5", "3."]),
                    st.floats(0, 100, allow_nan=False).map(lambda v: f"{v:g}"))
quantities = st.builds(lambda n, u, sp: f"{n}{sp}{u}", numbers, st.sampled_from(UNITS), st.sampled_from([" ", ""]))


def _atoms() -> st.SearchStrategy[str]:
    return st.one_of(quantities, numbers, names, st.sampled_from(["true", "false", "done"]))


def _extend(e: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
    call_arg = st.one_of(e, st.builds(lambda n, v: f"{n} = {v}", st.sampled_from(ARG_NAMES), e))
    return st.one_of(
        st.builds(lambda a, op, b: f"{a} {op} {b}", e, st.sampled_from(["+", "-", "*", "/"]), e),
        st.builds(lambda a, op, b: f"{a} {op} {b}", e, st.sampled_from(["<", "<=", ">", ">=", "==", "!="]), e),
        st.builds(lambda a, op, b: f"{a} {op} {b}", e, st.sampled_from(["and", "or"]), e),
        e.map(lambda a: f"not {a}"),
        e.map(lambda a: f"-{a}"),
        e.map(lambda a: f"({a})"),
        st.builds(lambda x, y: f"({x}, {y})", e, e),
        st.builds(lambda f, args: f"{f}({', '.join(args)})", st.sampled_from(FUNCTIONS + ["nope"]),
                  st.lists(call_arg, max_size=3)),
    )


exprs = st.recursive(_atoms(), _extend, max_leaves=8)
dists = st.builds(lambda d, args: f"{d}({', '.join(args)})", st.sampled_from(["uniform", "normal", "choice", "gauss"]),
                  st.lists(exprs, max_size=3))
args = st.lists(st.one_of(st.builds(lambda n, v: f"{n} = {v}", st.sampled_from(ARG_NAMES), exprs),
                          st.builds(lambda n, v: f"{n} ~ {v}", st.sampled_from(ARG_NAMES), dists)), max_size=3
                ).map(", ".join)
targets = st.sampled_from(STATES)
outcomes = st.one_of(
    targets.map(lambda t: f"-> {t}"),
    st.lists(st.builds(lambda p, t: f"{p} -> {t}", st.one_of(numbers, exprs), targets), min_size=1, max_size=3)
    .map(lambda bs: ": " + ", ".join(bs)),
)
clauses = st.one_of(
    st.builds(lambda c, o: f"when {c} {o}", exprs, outcomes),
    st.builds(lambda d, o: f"after {d} {o}", st.one_of(quantities, exprs), outcomes),
    outcomes.map(lambda o: f"otherwise {o}"),
)
clause_blocks = st.one_of(st.just(""), st.lists(clauses, max_size=4).map(
    lambda cs: "{\n    " + "\n    ".join(cs) + "\n  }"))
states = st.builds(lambda n, s, a, c: f"state {n} = {s}({a}) {c}", st.sampled_from(STATES),
                   st.sampled_from(SKILLS + ["Fast", "has_ball", "Nope"]), args, clause_blocks)
terminals = st.builds(lambda k, n, c: f"{k} state {n} {c}", st.sampled_from(["success", "failure"]),
                      st.sampled_from(STATES), st.sampled_from(["", "{ when done -> a }"]))
params = st.lists(st.builds(lambda n, t, d: f"{n}: {t}" + (f" = {d}" if d else ""), st.sampled_from(PARAMS),
                            st.sampled_from(TYPES), st.one_of(st.none(), exprs)), max_size=3).map(", ".join)
tactics = st.builds(
    lambda n, p, starts, body: f"tactic {n}({p}) {{\n  " + "\n  ".join([*(f"start {s}" for s in starts), *body])
    + "\n}",
    st.sampled_from(["t", "u", "attacker"]), params, st.lists(targets, max_size=2),
    st.lists(st.one_of(states, terminals), max_size=5))
skill_defs = st.builds(lambda n, s, a: f"skill {n} = {s}({a})", st.sampled_from(["Fast", "GoTo", "Slow"]),
                       st.sampled_from(SKILLS + ["Nope"]), args)
roles = st.builds(lambda n, t, a, r: f"role {n} = {t}({a})" + (f" on robot {r}" if r is not None else ""),
                  st.sampled_from(["r1", "r2"]), st.sampled_from(["t", "u", "attacker", "zz"]),
                  st.lists(st.builds(lambda n, v: f"{n} = {v}", st.sampled_from(PARAMS), exprs), max_size=2)
                  .map(", ".join), st.one_of(st.none(), st.integers(0, 3)))
plays = st.builds(lambda n, p, rs: f"play {n}({p}) {{\n  " + "\n  ".join(rs) + "\n}", st.sampled_from(["pl", "t"]),
                  params, st.lists(roles, max_size=3))
points = st.builds(lambda x, y: f"({x}, {y})", st.one_of(quantities, numbers), st.one_of(quantities, numbers))
entries = st.builds(lambda c, p, a, opts: (f"when {c}" if c else "otherwise") + f" -> {p}({a})" + opts,
                    st.one_of(st.none(), exprs, st.sampled_from(["stopped", "halted or our_kickoff", "running"])),
                    st.sampled_from(["pl", "t", "zz"]),
                    st.one_of(st.just(""), st.builds(lambda v: f"spot = {v}", exprs)),
                    st.sampled_from(["", " priority 10", " hold 0.5 s", " priority -1 hold 2 s", " hold 1 m"]))
playbooks = st.builds(lambda n, es: f"playbook {n} {{\n  " + "\n  ".join(es) + "\n}", st.sampled_from(["pb", "t"]),
                      st.lists(entries, max_size=4))
behaviours = st.one_of(
    st.just(""),
    st.builds(lambda t, a: f"runs {t}({a})", st.sampled_from(["t", "u", "zz"]), st.just("")),
    st.builds(lambda ps, loop: "path " + " -> ".join(ps) + (" loop" if loop else ""), st.lists(points, min_size=2,
              max_size=3), st.booleans()),
    points.map(lambda v: f"drives {v}"),
)
scene_items = st.one_of(
    st.sampled_from(["division A", "division B", "division C", "seed 3", "duration 5 s", "duration -1 s",
                     "goal has_ball", "spec max_speed = 2 m/s", "spec bogus = 1", "play pl()", "play pl",
                     "playbook pb", "referee stop at 1 s", "referee direct_free us at 2 s", "referee bogus at 1 s",
                     "referee ball_placement them (1 m, 0 m) at 3 s", "referee normal_start us at 1 s",
                     "expect no rule violations", "expect placed within 0.15 m within 3 s",
                     "expect no rule violations with probability >= 0.9 over 5 seeds"]),
    points.map(lambda p: f"ball at {p}"),
    st.builds(lambda opp, i, p, f, b: f"{'opponent' if opp else 'robot'} {i} at {p}" + (f" facing {f}" if f else "")
              + f" {b}", st.booleans(), st.integers(0, 3), points, st.one_of(st.none(), quantities), behaviours),
    st.builds(lambda k, c: {"ev": f"expect eventually {c} within 3 s", "al": f"expect always {c}",
                            "ne": f"expect never {c}", "at": f"expect {c} at 2 s",
                            "pl": f"expect plan reaches {c} within 100 iterations",
                            "pr": f"expect eventually {c} within 2 s with probability >= 0.8 over 10 seeds"}[k],
              st.sampled_from(["ev", "al", "ne", "at", "pl", "pr"]), exprs),
)
scenes = st.builds(lambda n, items: f"scene {n} {{\n  " + "\n  ".join(items) + "\n}", st.sampled_from(["s", "s2"]),
                   st.lists(scene_items, max_size=6))
comments = st.sampled_from(["# a comment", "// another comment", ""])
files = st.lists(st.one_of(tactics, tactics, skill_defs, plays, playbooks, scenes, comments,
                           st.just('use "other.tactic"')), max_size=4).map("\n\n".join)

TOKEN = re.compile(r"\w+|[^\w\s]+|\s+")
NOISE = ["{", "}", "(", ")", "->", ":", ",", "~", "=", "==", "state", "tactic", "when", "after", "otherwise",
         "start", "success", "play", "role", "scene", "robot", "use", '"', "#", "//", "\n", "\t", "é", "\x00",
         "playbook", "priority", "hold", "referee", "us",
         "\ufeff", "1e99999", "5 m/s", "not", "and", "-", "."]


@st.composite
def mutated(draw: st.DrawFn, text: str) -> str:
    """``text`` with a few tokens deleted, inserted, duplicated or swapped."""
    parts = TOKEN.findall(text) or [""]
    for _ in range(draw(st.integers(1, 5))):
        op = draw(st.sampled_from(["delete", "insert", "swap", "duplicate"]))
        i = draw(st.integers(0, max(0, len(parts) - 1)))
        if op == "delete" and parts:
            del parts[i]
        elif op == "insert":
            parts.insert(i, draw(st.sampled_from(NOISE)) + draw(st.sampled_from([" ", ""])))
        elif op == "swap" and parts:
            j = draw(st.integers(0, len(parts) - 1))
            parts[i], parts[j] = parts[j], parts[i]
        elif parts:
            parts.insert(i, parts[i])
    return "".join(parts)
