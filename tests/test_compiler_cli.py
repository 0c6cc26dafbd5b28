"""Start-up of the `tactic` command: only the invoked command's modules are imported; the registry is whole."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import pytest

from tactic_dsl import registry as registry_module
from tactic_dsl.cli import LAZY_COMMANDS, _command_of, build_parser

ROOT = Path(__file__).resolve().parent.parent
HEAVY = ("numpy", "pymunk", "google.protobuf", "graphviz", "runtime")


def modules_after(code: str) -> set[str]:
    """The top-level modules loaded by running ``code`` in a fresh interpreter (its own HOME, so the parser's
    table cache goes to a temporary folder, never into the repository)."""
    prog = code + "\nimport sys\nprint(' '.join(sorted(sys.modules)))"
    with tempfile.TemporaryDirectory() as home:
        out = subprocess.run([sys.executable, "-c", prog], capture_output=True, text=True, cwd=ROOT,
                             env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin", "HOME": home}, check=False)
    return set(out.stdout.split())


def test_help_and_check_import_no_heavy_module() -> None:
    for code in ("from tactic_dsl.cli import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n    pass",
                 "from tactic_dsl.cli import main\nmain(['check', 'tactics', 'examples'])"):
        loaded = modules_after(code)
        assert "tactic_dsl.cli" in loaded
        # `tactic check` builds the compiled records without pydantic (model.py), imports lark without the
        # `regex` package (parser.py) and finds no plugin without importlib.metadata (registry.py)
        heavy = sorted(m for m in loaded if any(m == h or m.startswith(h + ".")
                                                for h in (*HEAVY, "pydantic", "regex", "importlib.metadata")))
        assert not heavy, heavy
    assert "pydantic" not in modules_after("import tactic_dsl.cli")


def test_the_lazy_command_table_matches_what_the_modules_register() -> None:
    import importlib

    sub = argparse.ArgumentParser().add_subparsers()
    for name, (mod, _help) in LAZY_COMMANDS.items():
        importlib.import_module(mod).register_commands(sub)
        assert name in sub.choices
    helps = {a.dest: a.help for a in sub._choices_actions}
    for name, (_mod, help_text) in LAZY_COMMANDS.items():
        assert helps[name] == help_text, name
    stub = build_parser(stubs=True)
    text = stub.format_help()
    for name in LAZY_COMMANDS:
        assert name in text


def test_the_command_is_found_behind_top_level_options() -> None:
    assert _command_of(["--plugin", "m", "--root", "d", "sim", "x"]) == "sim"
    assert _command_of(["--help"]) is None and _command_of([]) is None
    assert _command_of(["check", "sim"]) == "check"


def test_a_failing_plugin_leaves_the_registry_as_it_was(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "half_plugin.py").write_text(textwrap.dedent("""
        from tactic_dsl import Param, skill

        @skill("HalfSpin", params=[Param("speed", "angular_speed", default="1 rad/s")])
        class HalfSpin:
            pass

        raise RuntimeError("the plugin breaks after registering one skill")
    """))
    monkeypatch.syspath_prepend(str(tmp_path))
    before = set(registry_module.REGISTRY.skills)
    with pytest.raises(RuntimeError):
        registry_module.load_plugin("half_plugin")
    assert set(registry_module.REGISTRY.skills) == before
    assert "HalfSpin" not in registry_module.compiler_registry().skills


def test_the_compiler_registry_does_not_import_the_runtime() -> None:
    loaded = modules_after("from tactic_dsl.registry import compiler_registry\ncompiler_registry()")
    assert not any(m == "runtime" or m.startswith("runtime.") for m in loaded)
    assert "tactic_dsl.registry" in loaded


def test_the_readme_table_lists_every_command() -> None:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    for name in ["check", "compile", *LAZY_COMMANDS]:
        assert f"| `tactic {name}" in text, name


class _EntryPoint:
    """An installed plugin's entry point, as importlib.metadata gives it."""

    def __init__(self, name: str, module: str) -> None:
        self.name, self.value, self.module = name, module, module

    def load(self) -> object:
        import importlib

        return importlib.import_module(self.module)


def test_a_failing_plugin_leaves_default_registry_unloaded_and_whole(tmp_path: Path,
                                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """default_registry() is marked loaded only once the built-ins and every plugin loaded: a plugin that fails
    takes its partial registrations with it, the error reaches the caller each time, and once it is fixed the
    next call loads it."""
    import runtime.stp.predicates  # noqa: F401 - the built-ins, registered before any plugin
    import runtime.stp.registry as runtime_registry
    import runtime.stp.skills  # noqa: F401

    (tmp_path / "broken_ep_plugin.py").write_text(textwrap.dedent("""
        from tactic_dsl import Param, skill

        @skill("BrokenSpin", params=[Param("speed", "angular_speed", default="1 rad/s")])
        class BrokenSpin:
            pass

        raise RuntimeError("broken after registering one skill")
    """))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(runtime_registry, "_loaded", False)
    monkeypatch.setattr(registry_module, "_plugins_done", set())
    monkeypatch.setattr(registry_module, "_plugin_entry_points", lambda: [_EntryPoint("broken", "broken_ep_plugin")])
    before = dict(registry_module.REGISTRY.skills)
    for _ in range(2):  # not marked loaded: the second call tries (and fails) again
        with pytest.raises(RuntimeError, match="broken after registering"):
            runtime_registry.default_registry()
        assert registry_module.REGISTRY.skills == before
        assert runtime_registry._loaded is False
    assert "GoTo" in registry_module.REGISTRY.skills  # the built-ins stay registered
    (tmp_path / "fixed_ep_plugin.py").write_text(textwrap.dedent("""
        from tactic_dsl import Param, skill

        @skill("FixedSpin", params=[Param("speed", "angular_speed", default="1 rad/s")])
        class FixedSpin:
            pass
    """))
    monkeypatch.setattr(registry_module, "_plugin_entry_points", lambda: [_EntryPoint("fixed", "fixed_ep_plugin")])
    try:
        reg = runtime_registry.default_registry()
        assert "FixedSpin" in reg.skills and runtime_registry._loaded is True
    finally:
        registry_module.REGISTRY.skills.pop("FixedSpin", None)


def test_an_installed_plugin_is_found_without_a_scan_when_none_is(tmp_path: Path) -> None:
    """Entry-point plugins: a distribution on sys.path whose entry_points.txt declares one is loaded by the
    compiler's registry; with none declared anywhere, importlib.metadata (~80 ms) is not even imported."""
    site = tmp_path / "site"
    dist = site / "spin_plugin-1.0.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: spin-plugin\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[console_scripts]\nspin = spin_ep:main\n\n"
                                           "[tactic_dsl.plugins]\nspin = spin_ep\n")
    (site / "spin_ep.py").write_text(textwrap.dedent("""
        from tactic_dsl import Param, skill

        @skill("EntrySpin", params=[Param("speed", "angular_speed", default="1 rad/s")])
        class EntrySpin:
            pass
    """))
    probe = ("import sys\nfrom tactic_dsl.registry import compiler_registry\n"
             "print('EntrySpin' in compiler_registry().skills, 'importlib.metadata' in sys.modules)")
    env = {"PYTHONPATH": f"{ROOT}", "PATH": "/usr/bin:/bin", "HOME": str(tmp_path)}

    def run(*extra: str) -> str:
        return subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=ROOT, check=True,
                              env=env | {"PYTHONPATH": os.pathsep.join([*extra, str(ROOT)])}).stdout.split()

    assert run(str(site)) == ["True", "True"]
    assert run() == ["False", "False"]
    (dist / "entry_points.txt").write_text("[console_scripts]\nspin = spin_ep:main\n")
    assert run(str(site)) == ["False", "False"]
    assert registry_module._may_declare("console_scripts")  # the look finds what is declared


def test_the_language_does_not_import_the_runtime() -> None:
    """The one import circle is gone: no module of tactic_dsl imports runtime at import time, and the runtime's
    skills and predicates import on their own (they register into the language's registry, not the reverse).
    Only the generator of docs and tables (tactic_dsl.docs) reaches into the runtime, inside functions."""
    import ast as pyast

    for path in sorted((ROOT / "tactic_dsl").rglob("*.py")):
        tree = pyast.parse(path.read_text(encoding="utf-8"))
        for node in tree.body:  # module level only
            names = [a.name for a in node.names] if isinstance(node, pyast.Import) else (
                [node.module or ""] if isinstance(node, pyast.ImportFrom) else [])
            assert not any(n == "runtime" or n.startswith("runtime.") for n in names), path.name
    loaded = modules_after("import runtime.stp.skills\nimport runtime.stp.predicates")
    assert "runtime.stp.skills" in loaded and "runtime.stp.registry" not in loaded


def test_the_deprecated_default_registry_is_gone() -> None:
    """The language knows only signatures: the runtime's registry lives in runtime.stp.registry alone."""
    import tactic_dsl

    assert not hasattr(registry_module, "default_registry")
    with pytest.raises(AttributeError):
        tactic_dsl.default_registry  # noqa: B018
