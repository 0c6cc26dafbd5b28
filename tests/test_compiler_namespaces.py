"""Per-file namespaces (checks.Symbols): unrelated files may declare the same names; `use` brings names in;
a name two used files declare is ambiguous (E052) and written `STEM.NAME`; the library keys such names so."""

from __future__ import annotations

from pathlib import Path

from runtime.rollout import rollout
from runtime.scene import build_scene
from tactic_dsl import compile_paths

CORPUS = Path(__file__).parent / "corpus"

ALONE = """tactic t() {{
  start a
  state a = GoTo(target = ({x} m, 0 m)) {{ when done -> there }}
  success state there
}}
scene s {{
  ball at (3 m, 2 m)
  robot 0 at (0 m, 0 m) runs t()
  duration 3 s
}}
"""


def test_unrelated_files_with_the_same_names_check_clean(tmp_path: Path) -> None:
    (tmp_path / "a.tactic").write_text(ALONE.format(x=1))
    (tmp_path / "b.tactic").write_text(ALONE.format(x=-1))
    res = compile_paths([tmp_path])
    assert res.ok and not res.diagnostics.items
    lib = res.library
    assert set(lib.tactics) == {"a.t", "b.t"} and set(lib.scenes) == {"a.s", "b.s"}
    # each scene runs its own file's `t`
    assert lib.scenes["a.s"].robots[0].behaviour.tactic == "a.t"  # type: ignore[union-attr]
    assert lib.scenes["b.s"].robots[0].behaviour.tactic == "b.t"  # type: ignore[union-attr]
    for name, x in (("a.s", 1.0), ("b.s", -1.0)):
        ro = rollout(build_scene(lib.scenes[name], lib), 0, 3.0)
        assert abs(ro.frames[-1].robots[next(iter(ro.frames[-1].robots))].x - x) < 0.05


def test_a_name_two_used_files_declare_is_written_qualified(tmp_path: Path) -> None:
    (tmp_path / "a.tactic").write_text(ALONE.format(x=1).split("scene")[0])
    (tmp_path / "b.tactic").write_text(ALONE.format(x=-1).split("scene")[0])
    main = tmp_path / "main.scene"
    main.write_text('use "a.tactic"\nuse "b.tactic"\n\nscene s {\n  ball at (3 m, 2 m)\n'
                    '  robot 0 at (0 m, 0 m) runs t()\n}\n')
    res = compile_paths([main], root=tmp_path)
    assert [(d.code, d.span.line, d.span.column) for d in res.diagnostics] == [("E052", 6, 30)]
    assert "`a.t` or `b.t`" in (res.diagnostics.items[0].help or "")
    main.write_text(main.read_text().replace("runs t()", "runs b.t()"))
    res = compile_paths([main], root=tmp_path)
    assert res.ok and res.library.scenes["s"].robots[0].behaviour.tactic == "b.t"  # type: ignore[union-attr]


def test_the_corpus_folder_has_only_its_own_duplicates() -> None:
    """The corpus is a folder of unrelated files, most declaring `t`: checked together, the only E011 are
    the ones its files announce (names declared twice in one file)."""
    files = sorted(CORPUS.glob("*.tactic"))
    res = compile_paths(files)
    announced = sum(p.read_bytes().decode("latin-1").count("# expect: E011") for p in files)
    assert sum(1 for d in res.diagnostics if d.code == "E011") == announced
