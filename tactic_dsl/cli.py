"""The `tactic` command line: check, compile, render, sim, plan, run."""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .diagnostics import Diagnostics, render_all

EXIT_OK, EXIT_PROBLEMS, EXIT_USAGE = 0, 1, 2


class UsageError(Exception):
    """Wrong use of the command line (exit code 2)."""


class UserFileError(Exception):
    """A problem in the user's files found outside the compiler (exit code 1)."""


def _color(stream: object) -> bool:
    return bool(getattr(stream, "isatty", lambda: False)()) and "NO_COLOR" not in os.environ


def print_diagnostics(diags: Diagnostics, sources: dict[str, str], fmt: str, strict: bool = False) -> int:
    """Print diagnostics as text (stderr) or JSON (stdout); return the exit code they imply."""
    items = diags.sorted()
    errors = [d for d in items if d.severity == "error" or strict]
    if fmt == "json":
        out = {"diagnostics": [d.to_dict() | ({"severity": "error"} if strict else {}) for d in items],
               "errors": len(errors), "warnings": len(items) - len(errors)}
        print(json.dumps(out, indent=2))
    elif items:
        print(render_all(items, sources, color=_color(sys.stderr)), file=sys.stderr)
        n_w = len(items) - len([d for d in items if d.severity == "error"])
        n_e = len(items) - n_w
        note = " (--strict: warnings count as errors)" if strict and n_w else ""
        print(f"\n{n_e} error(s), {n_w} warning(s){note}", file=sys.stderr)
    return EXIT_PROBLEMS if errors else EXIT_OK


def write_atomic(path: Path, data: bytes | str) -> None:
    """Write a whole file or nothing: a temporary file beside it, then rename."""
    raw = data.encode("utf-8") if isinstance(data, str) else data
    path = Path(path)
    if path.parent and not path.parent.exists():
        raise UsageError(f"output folder `{path.parent}` does not exist")
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        tmp.write_bytes(raw)
        os.replace(tmp, path)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise UsageError(f"cannot write `{path}`: {e.strerror or e}") from None


class ProgressBar:
    """A progress bar on stderr (tqdm: rate and time left): only on a terminal, only for work longer than half
    a second; ``bar(done, total, extra)`` as the work goes, ``close()`` at the end (the line is cleared)."""

    def __init__(self, label: str, enabled: bool = True, unit: str = "") -> None:
        self.label, self.unit = label, unit.strip() or "it"
        self.enabled = enabled and bool(getattr(sys.stderr, "isatty", lambda: False)())
        self._bar: Any = None

    def __call__(self, done: float, total: float, extra: str = "") -> None:
        if not self.enabled:
            return
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc=f"  {self.label}", unit=self.unit, file=sys.stderr, delay=0.5,
                             leave=False, dynamic_ncols=True, bar_format="{desc} {bar} {n:.4g}/{total:.4g} "
                             "{unit} [{elapsed}<{remaining}, {rate_fmt}{postfix}]")
        bar = self._bar
        if total != bar.total:
            bar.total = total
        bar.n = min(done, total) if total > 0 else done
        if extra:
            bar.set_postfix_str(extra.strip(" ,;"), refresh=False)
        bar.update(0)  # redraws when tqdm's minimum interval has passed

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def _compile(paths: list[str]) -> tuple[object, Diagnostics, dict[str, str]]:
    from .compiler import compile_paths

    for p in paths:
        if not Path(p).exists():
            raise UsageError(f"`{p}` does not exist")
    res = compile_paths(paths)
    return res.library, res.diagnostics, res.sources


def cmd_check(args: argparse.Namespace) -> int:
    _, diags, sources = _compile(args.paths)
    if not sources and not diags.items:
        if args.format == "json":
            print_diagnostics(diags, sources, "json")
        print("tactic: error: no .tactic or .scene files found in " + ", ".join(args.paths), file=sys.stderr)
        return EXIT_USAGE
    code = print_diagnostics(diags, sources, args.format, args.strict)
    if code == EXIT_OK and args.format != "json" and args.verbose:
        print(f"checked {len(sources)} file(s): no problems", file=sys.stderr)
    return code


def cmd_compile(args: argparse.Namespace) -> int:
    library, diags, sources = _compile([args.file])
    code = print_diagnostics(diags, sources, "text", args.strict)
    if code != EXIT_OK:
        return code
    text = library.model_dump_json(indent=2)  # type: ignore[attr-defined]
    if args.output in (None, "-"):
        print(text)
    else:
        write_atomic(Path(args.output), text + "\n")
    return EXIT_OK


def build_parser(stubs: bool = False) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="tactic", description="Tactic language for RoboCup SSL: check, compile, "
                                "render, simulate and plan tactics.")
    p.add_argument("--plugin", action="append", default=[], metavar="MODULE",
                   help="import a Python module that registers extra skills or predicates (repeatable)")
    p.add_argument("--root", metavar="DIR", help=ROOT_HELP)
    p.add_argument("--core", choices=CORE_CHOICES, help=CORE_HELP)
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    c = sub.add_parser("check", help="check tactic files and folders",
                       description="Check .tactic/.scene files (folders are searched recursively). "
                       "Exit 0 when clean, 1 on errors, 2 on usage errors.")
    c.add_argument("paths", nargs="+", help="files or folders")
    c.add_argument("--strict", action="store_true", help="treat warnings as errors")
    c.add_argument("--format", choices=["text", "json"], default="text", help="diagnostics format")
    c.add_argument("-v", "--verbose", action="store_true", help="say so when everything is fine")
    c.set_defaults(func=cmd_check)

    k = sub.add_parser("compile", help="compile a file to JSON automata",
                       description="Compile a tactic file (and what it uses) to the JSON automaton model.")
    k.add_argument("file")
    k.add_argument("-o", "--output", help="output file (default: stdout)")
    k.add_argument("--strict", action="store_true", help="treat warnings as errors")
    k.set_defaults(func=cmd_compile)

    registered = set(sub.choices)
    for register in _EXTRA_COMMANDS:
        register(sub)
    if stubs:  # listed for `tactic --help`; running one imports its module (see main)
        for name, (_mod, help_text) in LAZY_COMMANDS.items():
            if name not in sub.choices and name not in registered:
                sub.add_parser(name, help=help_text, add_help=False)
    for name, cmd in sub.choices.items():  # every command reads tactic files: each takes --root too
        if name not in _NO_ROOT:
            cmd.add_argument("--root", default=argparse.SUPPRESS, metavar="DIR", help=ROOT_HELP)
            cmd.add_argument("--core", default=argparse.SUPPRESS, choices=CORE_CHOICES, help=CORE_HELP)
    return p


CORE_CHOICES = ("auto", "python", "native")
CORE_HELP = ("the core that runs worlds, tactics and the planner: native (the Rust extension), python (the "
             "reference) or auto (native when built; default, or $TACTIC_CORE); both give the same results")


ROOT_HELP = ("the project root: `use` reads only .tactic/.scene files inside it (default: the nearest folder above "
             "the files named that holds pyproject.toml or .git, else the current folder)")
_NO_ROOT = {"docs", "fmt", "lsp"}


# Other modules add their sub-commands here (render, sim, plan, run) without this file importing them eagerly.
_EXTRA_COMMANDS: list[Callable[[argparse._SubParsersAction], None]] = []  # type: ignore[type-arg]

# The commands other modules register, with their one-line help: `tactic --help` lists them from this table,
# and only the module of the command being run is imported (numpy, pymunk, protobuf, graphviz stay unloaded
# for `tactic check`). tests/test_compiler_cli.py checks the table against what the modules register.
LAZY_COMMANDS: dict[str, tuple[str, str]] = {
    "render": ("tactic_dsl.render", "draw tactics and plays as graphs (dot, svg, png)"),
    "docs": ("tactic_dsl.docs", "generate docs/skills.md and docs/diagnostics.md"),
    "fmt": ("tactic_dsl.fmt", "format tactic files in the one canonical layout"),
    "lsp": ("tactic_dsl.lsp", "language server for editors (LSP over stdio)"),
    "sim": ("runtime.cli", "run a scene forward (no planning): timeline, trajectory, picture"),
    "plan": ("runtime.planner.cli", "plan tactics to a goal with BK-BGT / BK-RRT"),
    "run": ("runtime.radio.cli", "run a scene's tactics on robots (vision -> BK-BGT replanning -> radio)"),
    "eval": ("runtime.scenetest.monte_carlo", "Monte-Carlo over seeds and parameters: success rates with intervals "
             "(local or Ray)"),
    "match": ("runtime.match.cli", "play a refereed match of two teams in the built-in world; report score, fouls, "
              "restarts"),
    "calibrate": ("runtime.calibrate.cli", "fit the built-in world to a simulator or robot from vision, write a spec "
                  "file"),
}


def _register_extras(only: str | None = None) -> None:
    """Import the modules of the lazily registered commands (only the one of ``only`` when it is one)."""
    import importlib

    names = [only] if only in LAZY_COMMANDS else ([] if only is not None else list(LAZY_COMMANDS))
    for name in names:
        mod = LAZY_COMMANDS[name][0]
        try:
            m = importlib.import_module(mod)
        except ModuleNotFoundError as e:
            if e.name != mod:
                raise
            continue
        reg = getattr(m, "register_commands", None)
        if reg is not None and reg not in _EXTRA_COMMANDS:
            _EXTRA_COMMANDS.append(reg)


def _command_of(argv: list[str]) -> str | None:
    """The sub-command named in ``argv`` (skipping the top-level options and their values), or None."""
    takes_value = {"--plugin", "--root", "--core"}
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in takes_value:
            i += 2
            continue
        if a.startswith("-"):
            i += 1
            continue
        return a
    return None


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    command = _command_of(argv)
    _register_extras(command if command is not None else "")
    parser = build_parser(stubs=command not in LAZY_COMMANDS)
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    root = getattr(args, "root", None)
    if root is not None and not Path(root).is_dir():
        print(f"tactic: error: --root `{root}` is not a folder", file=sys.stderr)
        return EXIT_USAGE
    from .settings import ROOT_OVERRIDE

    core = getattr(args, "core", None)
    if core is not None:  # every part that has two cores reads $TACTIC_CORE (runtime/core.py), workers too
        from runtime.core import CoreError, resolve

        try:
            os.environ["TACTIC_CORE"] = resolve(core)
        except CoreError as e:
            print(f"tactic: error: {e}", file=sys.stderr)
            return EXIT_USAGE
    token = ROOT_OVERRIDE.set(Path(root) if root is not None else None)
    try:
        for mod in args.plugin:
            from .registry import load_plugin

            try:
                load_plugin(mod)
            except ImportError as e:
                raise UsageError(f"cannot import plugin `{mod}`: {e}") from None
            except ValueError as e:
                raise UsageError(f"plugin `{mod}`: {e}") from None
        code: int = args.func(args)
        return code
    except UsageError as e:
        print(f"tactic: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except UserFileError as e:
        print(f"tactic: error: {e}", file=sys.stderr)
        return EXIT_PROBLEMS
    except KeyboardInterrupt:
        print("tactic: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return EXIT_OK
    except Exception as e:
        from .registry import plugin_error_lines

        lines = plugin_error_lines(e)
        if lines is None:  # the tool's own bug: its traceback is the report
            raise
        print("tactic: error: " + "\n".join(lines), file=sys.stderr)
        return EXIT_PROBLEMS
    finally:
        ROOT_OVERRIDE.reset(token)


if __name__ == "__main__":  # `python -m tactic_dsl.cli`: use the package's module, not this __main__ copy
    from tactic_dsl.cli import main as _main

    sys.exit(_main())
