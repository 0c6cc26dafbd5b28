"""The docs stay true: generated pages are up to date, examples compile, every tactic has its graph."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tactic_dsl import compile_paths
from tactic_dsl.diagnostics import CODES
from tactic_dsl.docs import BUILTINS_TABLE, _slug, generate, generate_builtins_table, generate_diagnostics

ROOT = Path(__file__).parent.parent
DOCS = ROOT / "docs"
REGENERATE = "regenerate it with `python -m tactic_dsl.docs`"


def test_skills_md_is_up_to_date() -> None:
    assert (DOCS / "skills.md").read_text(encoding="utf-8") == generate(), f"docs/skills.md is stale: {REGENERATE}"


def test_diagnostics_md_is_up_to_date() -> None:
    assert (DOCS / "diagnostics.md").read_text(encoding="utf-8") == generate_diagnostics(), (
        f"docs/diagnostics.md is stale: {REGENERATE}")


def test_builtins_table_is_up_to_date() -> None:
    """The signatures the compiler checks against without the runtime are the runtime's own."""
    assert BUILTINS_TABLE.read_text(encoding="utf-8") == generate_builtins_table(), (
        f"tactic_dsl/builtins_table.py is stale: {REGENERATE}")


def test_the_compiler_registry_agrees_with_the_runtime() -> None:
    from runtime.stp.registry import default_registry
    from tactic_dsl.registry import compiler_registry

    full, sigs = default_registry(), compiler_registry()
    assert set(full.skills) == set(sigs.skills) and set(full.functions) == set(sigs.functions)
    for name, s in full.skills.items():
        assert (s.params, s.finishes) == (sigs.skills[name].params, sigs.skills[name].finishes), name
    for name, f in full.functions.items():
        assert (f.params, f.returns) == (sigs.functions[name].params, sigs.functions[name].returns), name


def test_skills_md_lists_every_builtin() -> None:
    from runtime.stp.registry import default_registry

    text = (DOCS / "skills.md").read_text(encoding="utf-8")
    reg = default_registry()
    for name in reg.skills:
        assert f"### {name}" in text
    for name in reg.functions:
        assert f"`{name}" in text


def test_diagnostics_md_covers_every_code() -> None:
    text = (DOCS / "diagnostics.md").read_text(encoding="utf-8")
    for code, title in CODES.items():
        assert f"## {code} {title}" in text
        assert re.search(rf"^\S+:\d+:\d+: (error|warning)\[{code}\]", text, re.M), code


def _blocks(path: Path) -> list[str]:
    return re.findall(r"^```tactic\n(.*?)^```", path.read_text(encoding="utf-8"), re.S | re.M)


@pytest.mark.parametrize("i", range(len(_blocks(DOCS / "language.md"))))
def test_language_md_examples_compile_cleanly(i: int, tmp_path: Path) -> None:
    text = _blocks(DOCS / "language.md")[i]
    f = tmp_path / "example.tactic"
    f.write_text(text, encoding="utf-8")
    res = compile_paths([f])
    assert not res.diagnostics.items, [f"{d.code} {d.span.line}:{d.span.column} {d.message}" for d in res.diagnostics]


def test_language_md_covers_the_constructs() -> None:
    text = (DOCS / "language.md").read_text(encoding="utf-8")
    for word in ("uniform(", "normal(", "choice(", "uniform(opponent_goal_mouth)", "when ", "after ", "otherwise",
                 "done", "success state", "failure state", "start ", "skill ", "use \"", "play ", "role ",
                 "scene ", "expect eventually", "expect always", "expect never", "with probability", "# ", "// ",
                 " m/s", " deg", " ms", "and", "or", "not ", "let ", " ~ uniform(", "{ stay }", "condition ",
                 "timeout ", " tries -> ", "when succeeded", "when failed"):
        assert word in text, word


def test_doc_links_point_at_existing_anchors_and_files() -> None:
    for page in ("language.md", "diagnostics.md", "skills.md"):
        text = (DOCS / page).read_text(encoding="utf-8")
        for target, anchor in re.findall(r"\]\(([\w./-]*\.md|)(?:#([\w-]+))?\)", text):
            doc = DOCS / target if target else DOCS / page
            assert doc.exists(), (page, target)
            if anchor:
                headings = {_slug(h) for h in re.findall(r"^#+ (.+)$", doc.read_text(encoding="utf-8"), re.M)}
                assert anchor in headings, (page, target, anchor)


def test_every_library_tactic_and_play_has_its_graph() -> None:
    lib = compile_paths([ROOT / "tactics"]).library
    for name in [*lib.tactics, *lib.plays, *(f"playbook_{b}" for b in lib.playbooks)]:
        svg = DOCS / "graphs" / f"{name}.svg"
        assert svg.exists(), f"missing {svg}: draw it with `python -m tactic_dsl.docs --graphs`"
        assert "<svg" in svg.read_text(encoding="utf-8")

