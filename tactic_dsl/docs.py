"""Generate the reference docs: docs/skills.md from the registry (the primitive skills, world functions, types
and units) and docs/diagnostics.md from the diagnostic codes and their examples (compiled here, so the messages
shown are the compiler's own).

    python -m tactic_dsl.docs                 # (re)write docs/skills.md and docs/diagnostics.md
    python -m tactic_dsl.docs --check         # exit 1 when one of them is out of date
    python -m tactic_dsl.docs --graphs        # also draw docs/graphs/NAME.svg for every tactic, play, playbook
    tactic docs -o my_skills.md --all         # also document skills added by plugins (--plugin MODULE)

By default only the built-in entries (registered by ``runtime.*`` modules) are documented, so the
committed file does not depend on which plugins happen to be installed.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable
from pathlib import Path

from . import units
from .exprs import signature_text
from .registry import FunctionSig, Param, Registry, SkillSig
from .types import TYPE_NAMES

DEFAULT_OUTPUT = Path("docs/skills.md")
DEFAULT_DIAGNOSTICS = Path("docs/diagnostics.md")
BUILTINS_TABLE = Path(__file__).parent / "builtins_table.py"
DEFAULT_LIBRARY = Path("tactics")
DEFAULT_GRAPHS = Path("docs/graphs")
GENERATED_NOTE = ("<!-- Generated from the registry by `python -m tactic_dsl.docs`; do not edit by hand. "
                  "tests/test_docs.py fails when this file is out of date. -->")


def _builtin(impl: object) -> bool:
    return str(getattr(impl, "__module__", "")).split(".")[0] == "runtime"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _units_of(dim: units.Dim) -> str:
    names = [u for u, (_, d) in units.UNITS.items() if d == dim]
    return ", ".join(f"`{u}`" for u in names) if names else "no unit"


def _param_rows(params: Iterable[Param]) -> list[str]:
    rows = ["| parameter | type | default | range | sampled | description |", "| --- | --- | --- | --- | --- | --- |"]
    for p in params:
        if p.default is not None:
            default = f"`{p.default}`"
        elif p.optional:
            default = "optional (left out)"
        else:
            default = "**required**"
        sampled = "yes" if p.sampled else "no"
        lo, hi = (f"`{p.min}`" if p.min else ""), (f"`{p.max}`" if p.max else "")
        rng = f"{lo} to {hi}" if lo and hi else (f"at most {hi}" if hi else (f"at least {lo}" if lo else ""))
        rows.append(f"| `{p.name}` | {p.type} | {default} | {rng} | {sampled} | {_cell(p.doc)} |")
    return rows


def _signature(name: str, params: Iterable[Param], returns: str | None = None) -> str:
    return signature_text(name, params, returns)


def _skill_section(s: SkillSig) -> list[str]:
    out = [f"### {s.name}", "", _cell(s.doc) or "(no description)", "", "```", _signature(s.name, s.params), "```",
           ""]
    if not s.finishes:
        out += ["Never finishes: `done` never holds in its states (the checker warns, W104).", ""]
    if s.params:
        out += _param_rows(s.params)
    else:
        out.append("No parameters.")
    out.append("")
    return out


def _function_table(fs: list[FunctionSig], with_params: bool) -> list[str]:
    if with_params:
        rows = ["| call | returns | description |", "| --- | --- | --- |"]
        for f in fs:
            rows.append(f"| `{_signature(f.name, f.params)}` | {f.returns} | {_cell(f.doc)} |")
    else:
        rows = ["| name | type | description |", "| --- | --- | --- |"]
        for f in fs:
            rows.append(f"| `{f.name}` | {f.returns} | {_cell(f.doc)} |")
    return rows


def generate_builtins_table() -> str:
    """The text of tactic_dsl/builtins_table.py: the built-in signatures and the built-in world's geometry,
    read from the runtime here so that checking a file never imports it."""
    from runtime.stp.registry import default_registry
    from runtime.world.field import Field
    from runtime.world.spec import BallSpec, RobotSpec

    from .registry import signature_table

    walls = {d: (Field.division(d).wall_x, Field.division(d).wall_y) for d in ("A", "B")}  # type: ignore[arg-type]
    geometry = {"walls": walls, "robot_radius": RobotSpec().radius, "ball_radius": BallSpec().radius}
    return (signature_table(default_registry()) + "\n# The built-in world's field walls (x, y) per division and "
            "default body radii, m.\n" + f"GEOMETRY: dict[str, Any] = {geometry!r}\n")


def generate(registry: Registry | None = None, include_plugins: bool = False) -> str:
    """The text of docs/skills.md (the runtime's registry by default: the generator reads the built-ins there)."""
    if registry is None:
        from runtime.stp.registry import default_registry

        registry = default_registry()
    reg = registry
    keep = (lambda impl: True) if include_plugins else _builtin
    skills = [s for s in reg.skills.values() if keep(s.impl)]
    funcs = [f for f in reg.functions.values() if keep(f.impl)]
    entities = [f for f in funcs if f.returns in ("point", "robot") and not any(p.required for p in f.params)]
    robots = [f for f in funcs if f.returns == "robot" and any(p.required for p in f.params)]
    regions = [f for f in funcs if f.returns == "region"]
    predicates = [f for f in funcs if f.returns == "bool"]
    quantities = [f for f in funcs if f not in entities and f not in robots and f not in regions
                  and f not in predicates]

    out = [GENERATED_NOTE, "", "# Skills, predicates and quantities", "",
           "Every name a tactic file can use besides its own declarations. The compiler checks calls against "
           "these signatures, the runtime binds the same entries to their Python implementations, and this "
           "page is generated from them. See [language.md](language.md) for the syntax and "
           "[diagnostics.md](diagnostics.md) for the error codes.", "",
           "A parameter without a default must be given. A default is written in the language and compiled "
           "like an argument. \"Sampled: yes\" means the argument may be a distribution "
           "(`target ~ uniform(opponent_goal_mouth)`), drawn once when the state is entered.", "",
           "## Contents", "",
           "- [Types and units](#types-and-units)",
           "- [Primitive skills](#primitive-skills): " + ", ".join(f"[{s.name}](#{s.name.lower()})" for s in skills),
           "- [Entities](#entities), [robots](#robots), [regions](#regions), [predicates](#predicates), "
           "[quantities](#quantities)", "",
           "## Types and units", "",
           "| type | what | written as |", "| --- | --- | --- |"]
    for name, t in TYPE_NAMES.items():
        if t.kind == "scalar":
            written = _units_of(t.dim) if t.dim != units.NONE else "a plain number: `0.8`, `3`"
        else:
            written = {"bool": "a condition: `has_ball and ball_speed < 1 m/s`",
                       "point": "`(1 m, -0.5 m)`, `ball`, `ball + (0.2 m, 0 m)`; a region or a robot stands "
                                "for its anchor point",
                       "region": "a region name: `opponent_goal_mouth`",
                       "robot": "`self`, `nearest_teammate`, `robot(1)`"}[t.kind]
        out.append(f"| `{name}` | {t.describe()} | {written} |")
    out += ["", "Quantities are converted to SI (metres, seconds, radians) when compiled; angles are shown "
            "in degrees.", "", "## Primitive skills", "",
            "A state runs one skill: `state NAME = Skill(param = value, other ~ distribution(...))`. A skill "
            "reports `done` when its objective is reached.", ""]
    for s in skills:
        out += _skill_section(s)
    out += ["## Entities", "", "Points and robots of the world, used by name: `distance(ball, self)`.", ""]
    out += _function_table(entities, with_params=False)
    out += ["", "## Robots", "", "Robots picked by shirt number.", ""]
    out += _function_table(robots, with_params=True)
    out += ["", "## Regions", "", "Named places of the field (origin at the centre spot, +x toward the opponent "
            "goal). Sample a point in one with `~ uniform(REGION)`; where a point is expected, a region stands "
            "for its anchor point.", ""]
    out += _function_table(regions, with_params=False)
    out += ["", "## Predicates", "", "Conditions for `when` clauses: join them with `and`, `or`, `not`. "
            "Arguments with defaults may be left out: `has_ball` is `has_ball(self)`.", ""]
    out += _function_table(predicates, with_params=True)
    out += ["", "## Quantities", "", "Numbers with a unit, to compare: `distance(ball, self) < 0.5 m`, "
            "`elapsed > 2 s`.", ""]
    out += _function_table(quantities, with_params=True)
    out.append("")
    return "\n".join(out)


def write_graphs(library: Path = DEFAULT_LIBRARY, out_dir: Path = DEFAULT_GRAPHS) -> list[Path]:
    """Draw every tactic and play of the library folder as ``out_dir/NAME.svg``, every playbook as
    ``out_dir/playbook_NAME.svg`` (needs Graphviz's `dot`). Plays are drawn with the tactics they use in full."""
    from .cli import UserFileError, write_atomic
    from .compiler import compile_paths
    from .render import play_graph, playbook_graph, render_bytes, tactic_graph

    res = compile_paths([library])
    if not res.ok:
        raise UserFileError(f"{library} has errors: run `tactic check {library}`")
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    lib = res.library
    graphs = [(n, tactic_graph(t)) for n, t in lib.tactics.items()]
    graphs += [(n, play_graph(p, lib, expand=True)) for n, p in lib.plays.items()]
    graphs += [(f"playbook_{n}", playbook_graph(b, lib)) for n, b in lib.playbooks.items()]
    for name, g in graphs:
        path = out_dir / f"{name}.svg"
        write_atomic(path, render_bytes(g, "svg"))
        written.append(path)
    return written


def _slug(heading: str) -> str:
    """The anchor GitHub gives a Markdown heading."""
    import re

    return re.sub(r"[^\w\- ]", "", heading.lower()).replace(" ", "-")


def generate_diagnostics() -> str:
    """The text of docs/diagnostics.md: every code, what it means, an example and the diagnostic it gives."""
    import os
    import tempfile

    from .compiler import compile_paths
    from .diagnostic_examples import INTRO, examples
    from .diagnostics import CODES, render

    ex = examples()
    missing = set(CODES) - set(ex)
    if missing:
        raise ValueError(f"diagnostic_examples has no example for {sorted(missing)}")
    table = ["| code | meaning |", "| --- | --- |"]
    sections: list[str] = []
    here = os.getcwd()
    for code, title in CODES.items():
        text, files = ex[code]
        heading = f"{code} {title}"
        table.append(f"| [{code}](#{_slug(heading)}) | {title} |")
        with tempfile.TemporaryDirectory() as tmp:
            for name, body in files.items():
                Path(tmp, name).write_text(body, encoding="utf-8")
            os.chdir(tmp)
            try:
                res = compile_paths([next(iter(files))])
            finally:
                os.chdir(here)
        hits = [d for d in res.diagnostics.sorted() if d.code == code]
        if not hits:
            raise ValueError(f"the example of {code} gives {[d.code for d in res.diagnostics]}")
        sec = [f"## {heading}", "", text, ""]
        for i, (name, body) in enumerate(files.items()):
            if len(files) > 1:
                sec += [f"`{name}`:", ""]
            sec += ["```tactic" if i == 0 else f"```tactic {name}", body.rstrip("\n"), "```", ""]
        sec += ["gives", "", "```text", render(hits[0], res.sources.get(hits[0].span.file)), "```", ""]
        sections.append("\n".join(sec))
    return "\n".join([GENERATED_NOTE.replace("the registry", "the diagnostic codes and their examples"), "", INTRO, "",
                      *table, "", *sections]).rstrip("\n") + "\n"


def cmd_docs(args: argparse.Namespace) -> int:
    from .cli import EXIT_OK, EXIT_PROBLEMS, write_atomic

    pages = [(Path(args.output), generate(include_plugins=args.all))]
    if args.diagnostics:
        pages.append((Path(args.diagnostics), generate_diagnostics()))
    if not args.all:  # the built-ins' signature table the compiler reads (tactic_dsl/builtins_table.py)
        pages.append((BUILTINS_TABLE, generate_builtins_table()))
    if args.check:
        stale = [p for p, text in pages if (p.read_text(encoding="utf-8") if p.is_file() else None) != text]
        for p in stale:
            print(f"{p} is out of date: regenerate it with `python -m tactic_dsl.docs`", file=sys.stderr)
        return EXIT_PROBLEMS if stale else EXIT_OK
    for p, text in pages:
        write_atomic(p, text)
        print(f"wrote {p}", file=sys.stderr)
    if args.graphs:
        from .render import INSTALL_HINT, DotMissing

        try:
            paths = write_graphs(Path(args.library), Path(args.graphs_dir))
        except DotMissing:
            print("error: " + INSTALL_HINT.format(fmt="SVG", stem="graph"), file=sys.stderr)
            return EXIT_PROBLEMS
        print(f"wrote {len(paths)} graphs in {args.graphs_dir}", file=sys.stderr)
    return EXIT_OK


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("-o", "--output", default=str(DEFAULT_OUTPUT), help=f"where to write (default {DEFAULT_OUTPUT})")
    p.add_argument("--diagnostics", default=str(DEFAULT_DIAGNOSTICS), metavar="FILE",
                   help=f"where the diagnostics page goes (default {DEFAULT_DIAGNOSTICS}; '' to skip it)")
    p.add_argument("--check", action="store_true", help="do not write: exit 1 when a page is out of date")
    p.add_argument("--all", action="store_true", help="also document skills and predicates added by plugins")
    p.add_argument("--graphs", action="store_true", help="also draw an SVG graph of every tactic and play of the "
                   "library (needs Graphviz's dot)")
    p.add_argument("--library", default=str(DEFAULT_LIBRARY), help=f"library folder (default {DEFAULT_LIBRARY})")
    p.add_argument("--graphs-dir", default=str(DEFAULT_GRAPHS), help=f"where graphs go (default {DEFAULT_GRAPHS})")
    p.set_defaults(func=cmd_docs)


def register_commands(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    d = sub.add_parser("docs", help="generate docs/skills.md and docs/diagnostics.md",
                       description="Write the reference of skills, predicates, quantities, types and units "
                       "(from the registry) and of the diagnostic codes (with compiled examples) as Markdown.")
    _add_arguments(d)


def main(argv: list[str] | None = None) -> int:
    from .cli import UsageError

    p = argparse.ArgumentParser(prog="python -m tactic_dsl.docs",
                                description="Generate docs/skills.md and docs/diagnostics.md.")
    _add_arguments(p)
    args = p.parse_args(argv)
    from .cli import UserFileError

    try:
        code: int = args.func(args)
    except UsageError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except UserFileError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    return code


if __name__ == "__main__":
    sys.exit(main())
