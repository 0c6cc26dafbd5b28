"""The editor features behind `tactic lsp` (tactic_dsl.lsp_analysis) never fail on what is typed: broken library text
and grammar-generated programs, asked at every kind of position."""

from __future__ import annotations

from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tactic_strategies import files, mutated

from tactic_dsl import lsp_analysis as ed

ROOT = Path(__file__).resolve().parent.parent
LIBRARY = "\n\n".join(p.read_text(encoding="utf-8") for p in sorted((ROOT / "tactics").glob("*.tactic"))[:3])
FAST = settings(deadline=None, max_examples=60, suppress_health_check=[HealthCheck.too_slow,
                                                                       HealthCheck.data_too_large])


def ask_everything(tmp: Path, text: str, data: st.DataObject) -> None:
    path = (tmp / "doc.tactic").resolve()
    a = ed.analyze(path, {str(path): text})
    assert all(d.code for d in a.diagnostics)
    lines = text.split("\n")
    for _ in range(5):
        line = data.draw(st.integers(0, len(lines)))
        col = data.draw(st.integers(0, len(lines[line]) + 1 if line < len(lines) else 3))
        ed.hover(a, path, (line, col))
        ed.definition(a, path, (line, col))
        ed.references(a, path, (line, col))
        ed.completions(text, (line, col), a.registry, a, ed.used_declarations(text, path, {}))
        ed.prepare_rename(a, path, (line, col))
        ed.signature_help(text, (line, col), a.registry, a)
        try:
            ed.rename(a, path, (line, col), "renamed")
        except ed.RenameError:
            pass
    ed.fixes(a, path)
    ed.document_symbols(a.module, text)
    ed.folding_ranges(a.module, text)


@FAST
@given(mutated(LIBRARY), st.data())
def test_broken_library_text(tmp_path_factory, text: str, data: st.DataObject) -> None:  # type: ignore[no-untyped-def]
    ask_everything(tmp_path_factory.getbasetemp(), text, data)


@FAST
@given(files, st.data())
def test_generated_programs(tmp_path_factory, text: str, data: st.DataObject) -> None:  # type: ignore[no-untyped-def]
    ask_everything(tmp_path_factory.getbasetemp(), text, data)


def test_fixes_apply_to_the_text(tmp_path: Path) -> None:
    text = "tactic t() {\n  start a\n  state a = GetBal() {\n    when has_bal -> a\n  }\n}\n"
    path = (tmp_path / "t.tactic").resolve()
    a = ed.analyze(path, {str(path): text})
    titles = sorted(f.title for f in ed.fixes(a, path))
    assert titles == ["replace `GetBal` with `GetBall`", "replace `has_bal` with `has_ball`"]
    lines = text.split("\n")
    for f in ed.fixes(a, path):
        ((sl, sc), (el, ec)), new = f.edits[0]
        assert sl == el
        lines[sl] = lines[sl][:sc] + new + lines[sl][ec:]
    fixed = "\n".join(lines)
    b = ed.analyze(path, {str(path): fixed})
    assert b.diagnostics == []


def test_memory_conditions_and_sub_tactics_are_names_too() -> None:
    path = (ROOT / "tests" / "corpus" / "clean_structure.tactic").resolve()
    a = ed.analyze(path, {})
    assert a.diagnostics == []
    lines = a.text.split("\n")

    def at(needle: str, word: str) -> tuple[int, int]:
        i = next(k for k, x in enumerate(lines) if needle in x)
        return i, lines[i].index(word, lines[i].index(needle)) + 1

    h = ed.hover(a, path, at("TurnWithBall(target = aim)", "aim"))
    assert h is not None and "let aim ~ uniform(opponent_goal_mouth)" in h[0]
    (d,) = ed.definition(a, path, at("when lost -> get", "lost"))
    assert lines[d.range[0][0]].strip() == "condition lost = not has_ball"
    h = ed.hover(a, path, at("state attack = shoot_once(", "shoot_once"))
    assert h is not None and h[0].startswith("```tactic\ntactic shoot_once(kick_speed: speed = 5 m/s)")


def test_play_states_are_states_of_their_play() -> None:
    path = (ROOT / "tests" / "corpus" / "play_state_unreachable.tactic").resolve()
    a = ed.analyze(path, {})
    lines = a.text.split("\n")
    first = next(i for i, x in enumerate(lines) if "after 2 s -> first" in x)
    (d,) = ed.definition(a, path, (first, lines[first].index("first") + 1))
    assert lines[d.range[0][0]].strip() == "state first {"
    assert len(ed.references(a, path, (first, lines[first].index("first") + 1))) == 3  # start, state, target
    lonely = next(i for i, x in enumerate(lines) if x.strip() == "one = go()")
    h = ed.hover(a, path, (lonely, lines[lonely].index("go") + 1))
    assert h is not None and h[0].startswith("```tactic\ntactic go(who: robot = self)")
    h = ed.hover(a, path, (lonely - 1, lines[lonely - 1].index("lonely") + 1))
    assert h is not None and "state of play `p`" in h[0] and "`one = go()`" in h[0]
    (fix,) = ed.fixes(a, path)  # W100: the unreachable play state goes, lines and all
    assert fix.title == "remove the unreachable state `lonely`" and fix.code == "W100"
    ((start, end), new), = fix.edits
    assert (start, end, new) == ((lonely - 1, 0), (lonely + 2, 0), "")
    fixed = "\n".join(lines[:lonely - 1] + lines[lonely + 2:])
    assert "lonely" not in fixed and "state first {" in fixed
    b = ed.analyze(path, {str(path): fixed})
    assert [d.code for d in b.diagnostics] == []
    (play,) = [s for s in ed.document_symbols(a.module, a.text) if s.kind == "play"]
    assert {c.name for c in play.children} == {"one", "first", "lonely"}


def test_removing_a_state_keeps_other_code_on_its_line(tmp_path: Path) -> None:
    text = "tactic t() {\n  start a\n  state a = Wait() { when done -> won }\n" \
           "  state lone = Stop()  # never used\n  state gone = Stop() success state won\n}\n"
    path = (tmp_path / "t.tactic").resolve()
    a = ed.analyze(path, {str(path): text})
    edits = {f.title: f.edits for f in ed.fixes(a, path) if f.code == "W100"}
    lines = text.split("\n")
    assert edits["remove the unreachable state `lone`"] == [(((3, 0), (4, 0)), "")]  # its comment goes too
    ((start, end), new), = edits["remove the unreachable state `gone`"]
    assert start[0] == end[0] == 4 and lines[4][:start[1]] + new + lines[4][end[1]:] == "  success state won"


_CACHE = ed.ParseCache()  # one for the whole run, as the server keeps one: pieces seen before are reused


def _parsed_both_ways(text: str) -> tuple[tuple[str, list[object]], tuple[str, list[object]]]:
    from tactic_dsl.diagnostics import Diagnostics
    from tactic_dsl.parser import parse

    whole, pieces = Diagnostics(), Diagnostics()
    a, b = parse(text, "f.tactic", whole), _CACHE.parse(text, "f.tactic", pieces)
    return (repr(a), [d.to_dict() for d in whole.items]), (repr(b), [d.to_dict() for d in pieces.items])


@FAST
@given(mutated(LIBRARY))
def test_the_parse_cache_gives_what_the_parser_gives_on_broken_library_text(text: str) -> None:
    """Declaration by declaration with reuse, or whole: the same syntax tree (spans and offsets included) and
    the same diagnostics, for text that parses and text that does not."""
    whole, pieces = _parsed_both_ways(text)
    assert pieces == whole


@FAST
@given(files)
def test_the_parse_cache_gives_what_the_parser_gives_on_generated_programs(text: str) -> None:
    whole, pieces = _parsed_both_ways(text)
    assert pieces == whole


def test_the_parse_cache_cuts_before_top_level_declarations_only() -> None:
    text = ('use "a.tactic"\n# tactic not_here\ntactic t() {\n  start a\n  state a = GoTo(target = (0 m,\n'
            'tactic_x)) { when done -> a }\n}\nscene s {\n  duration 1 s\n}\n')
    cuts = [(piece.split("\n")[0], line, pos) for piece, line, pos in ed.split_declarations(text)]
    assert cuts == [('use "a.tactic"', 0, 0), ("tactic t() {", 2, text.index("tactic t")),
                    ("scene s {", 7, text.index("scene s"))]


def test_the_parse_cache_gives_what_the_parser_gives_on_every_library_and_example_file() -> None:
    """Every kind of declaration the library has (tactics, plays, scenes, playbooks, ...), none dropped."""
    for f in sorted([*(ROOT / "tactics").iterdir(), *(ROOT / "examples").rglob("*")]):
        if f.suffix in (".tactic", ".scene"):
            whole, pieces = _parsed_both_ways(f.read_text(encoding="utf-8"))
            assert pieces == whole, f
