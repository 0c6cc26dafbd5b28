"""The tactic compiler (runtime.stp.codegen), the built-in world functions (runtime.stp.predicates) and the tactic
runtime (runtime.stp.tactics) import without a circle: a plugin or a tool may import any of them alone, first."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STP = ROOT / "runtime" / "stp"
START = ("runtime.stp.codegen", "runtime.stp.predicates", "runtime.stp.tactics")


def _module_path(name: str) -> Path:
    p = ROOT.joinpath(*name.split("."))
    return p / "__init__.py" if p.is_dir() else p.with_suffix(".py")


def _imports(name: str) -> set[str]:
    """The runtime.stp modules ``name`` imports when it runs: at module level and inside functions, not the
    ``if TYPE_CHECKING:`` blocks (annotations only)."""
    path = _module_path(name)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    tree = ast.parse(path.read_text(encoding="utf-8"))
    typing_only = {id(n) for node in ast.walk(tree) if isinstance(node, ast.If)
                   and isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING"
                   for n in ast.walk(node)}
    out = set()
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.ImportFrom):
            base = package.split(".")[:len(package.split(".")) - node.level + 1] if node.level else []
            mod = ".".join([*base, *([node.module] if node.module else [])])
            targets = [mod] if node.module else [f"{mod}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        else:
            continue
        for t in targets:
            while t.startswith("runtime.stp.") and not _module_path(t).exists():
                t = t.rsplit(".", 1)[0]  # a name imported from a module, not a submodule
            if t.startswith("runtime.stp.") and t != name:
                out.add(t)
    return out


def test_no_import_circle_among_the_compiler_the_built_ins_and_the_tactics() -> None:
    graph: dict[str, set[str]] = {}
    todo = list(START)
    while todo:
        m = todo.pop()
        if m not in graph:
            graph[m] = _imports(m)
            todo.extend(graph[m])
    done: set[str] = set()

    def visit(m: str, path: tuple[str, ...]) -> None:
        assert m not in path, "import circle: " + " -> ".join((*path[path.index(m):], m))
        if m in done:
            return
        for d in sorted(graph[m]):
            visit(d, (*path, m))
        done.add(m)

    for m in START:
        visit(m, ())


def test_each_imports_alone_and_the_built_ins_do_not_load_the_compiler() -> None:
    probe = ("import sys\nimport {0}\nprint(sorted(m for m in {1} if m in sys.modules))")
    for first in START:
        out = subprocess.run([sys.executable, "-c", probe.format(first, START)], capture_output=True, text=True,
                             cwd=ROOT, check=True).stdout
        loaded = ast.literal_eval(out)
        if first == "runtime.stp.predicates":
            assert loaded == ["runtime.stp.predicates"]
        else:
            assert first in loaded
