"""Limits of the reader: nesting depth (checked on the text before parsing), long flat sums, line breaks, codes."""

from __future__ import annotations

import pytest

from tactic_dsl import compile_paths, compile_source
from tactic_dsl import parser as parser_module
from tactic_dsl.diagnostics import CODES, CompileError, Diagnostics, Span
from tactic_dsl.exprs import fold
from tactic_dsl.model import Binary, Library
from tactic_dsl.parser import MAX_DEPTH, too_deep

WAIT = "tactic t() {{ start a state a = Wait(duration = {}) {{ when done -> a }} }}"
WHEN = "tactic t() {{ start a state a = Stop() {{ when {} -> a }} }}"


def duration_expr(lib: Library) -> object:
    call = lib.tactics["t"].states[0].call
    assert call is not None
    return call.args["duration"].expr  # type: ignore[union-attr]


def depth(e: object) -> int:
    return 1 + max(depth(e.left), depth(e.right)) if isinstance(e, Binary) else 0


def test_a_flat_sum_of_201_terms_is_not_nested() -> None:
    lib = compile_source(WAIT.format(" + ".join(["0.01 s"] * 201)))
    e = duration_expr(lib)
    assert depth(e) == 8  # ceil(log2(201)), not 200
    assert fold(e) == pytest.approx(2.01)  # type: ignore[arg-type]
    assert Library.model_validate_json(lib.model_dump_json()) == lib  # the documented round trip holds


def test_short_and_mixed_chains_stay_left_to_right() -> None:
    e = duration_expr(compile_source(WAIT.format(" + ".join(["1 s"] * 16))))
    assert depth(e) == 15 and isinstance(e, Binary) and not isinstance(e.right, Binary)
    e = duration_expr(compile_source(WAIT.format("3 s - 1 s - 1 s")))
    assert fold(e) == pytest.approx(1.0)  # type: ignore[arg-type]
    with pytest.raises(CompileError) as err:  # `/` is not regrouped (not exact): 200 levels
        compile_source(WAIT.format("1 s" + " / 1 * 1" * 100))
    assert "nested too deeply (200 levels)" in str(err.value)


def test_a_long_chain_of_plus_and_minus_is_grouped_and_keeps_every_sign() -> None:
    import random

    rnd = random.Random(4)
    terms = [1000] + [rnd.randint(1, 9) for _ in range(400)]
    ops = [rnd.choice("+-") for _ in terms[1:]]
    text = f"{terms[0]} s" + "".join(f" {o} {t} s" for o, t in zip(ops, terms[1:], strict=True))
    e = duration_expr(compile_source(WAIT.format(text)))
    assert depth(e) == 9  # ceil(log2(401)), not 400
    want = terms[0] + sum(t if o == "+" else -t for o, t in zip(ops, terms[1:], strict=True))
    assert fold(e) == want  # type: ignore[arg-type]  (whole numbers: exact in any grouping)


def test_a_file_over_the_piece_limit_is_refused_before_parsing(monkeypatch: pytest.MonkeyPatch, tmp_path) -> None:
    """A 1.2 MB flat chain took ~8 s to parse and check: over MAX_PIECES words and symbols it is refused from
    the text (E001 at 1:1); one at the limit is checked (benchmarks/check_limits.py times both)."""
    from tactic_dsl.parser import MAX_PIECES, pieces

    def no_parser() -> None:
        raise AssertionError("the parser was built for a file refused from its text")

    assert pieces("a + 1 m # x\n(b)") == 9  # 6 words: a + 1 m, the comment, (b); 3 symbols: + ( )
    f = tmp_path / "big.tactic"
    f.write_text(WAIT.format("1 s" + " + 1 s - 1 s" * 200_000))
    with monkeypatch.context() as mp:
        mp.setattr(parser_module, "_lark", no_parser)
        res = compile_paths([f])
    assert [(d.code, d.span.line, d.span.column) for d in res.diagnostics] == [("E001", 1, 1)]
    assert f"more than {MAX_PIECES}" in res.diagnostics.items[0].message
    n = (MAX_PIECES - pieces(WAIT.format("1 s"))) // pieces(" + 1 s")
    f.write_text(WAIT.format("1 s" + " + 1 s" * n))
    assert compile_paths([f]).ok


@pytest.mark.parametrize("expr", [
    "not " * MAX_DEPTH + "has_ball",
    "-" * MAX_DEPTH + "1 s",  # an even number of minus signs: 1 s
])
def test_the_limit_itself_compiles_and_round_trips(expr: str) -> None:
    text = WHEN.format(expr) if expr.startswith("not") else WAIT.format(expr)
    lib = compile_source(text)
    assert Library.model_validate_json(lib.model_dump_json()) == lib


def test_one_level_more_is_refused() -> None:
    for text in (WHEN.format("not " * (MAX_DEPTH + 1) + "has_ball"), WAIT.format("-" * (MAX_DEPTH + 1) + "1 s"),
                 WAIT.format("(" * (MAX_DEPTH + 1) + "1 s" + ")" * (MAX_DEPTH + 1))):
        with pytest.raises(CompileError) as err:
            compile_source(text)
        assert [d.code for d in err.value.diagnostics] == ["E001"]
        assert f"more than {MAX_DEPTH} levels" in str(err.value)


def test_a_deep_file_is_refused_before_any_parsing(monkeypatch: pytest.MonkeyPatch, tmp_path) -> None:
    """1.2 MB of nesting used to take 27.6 s and 1.1 GB: it must be refused from the text, not a tree."""
    def no_parser() -> None:
        raise AssertionError("the parser was built for a file refused from its text")

    monkeypatch.setattr(parser_module, "_lark", no_parser)
    n = 600_000
    files = {"parens": WAIT.format("(" * n + "1 s" + ")" * n), "nots": WHEN.format("not " * 300_000 + "has_ball"),
             "calls": WAIT.format("x(" * 400_000 + "ball" + ")" * 400_000),
             "unclosed": WAIT.format("(" * n)}
    for name, text in files.items():
        f = tmp_path / f"{name}.tactic"
        f.write_text(text)
        res = compile_paths([f])
        assert [(d.code, d.span.line) for d in res.diagnostics] == [("E001", 1)], name
    assert too_deep("# " + "(" * 1000 + "\n" + '"' + "(" * 500 + '"') is None  # comments and strings don't count
    assert too_deep("a -> b " * 1000) is None and too_deep("1e-3 " * 500) is None  # arrows, exponents
    assert too_deep("(" * 50 + ")" * 50 + "(" * 60 + ")" * 60) is None  # depth, not count


def test_line_breaks_cr_lf_and_lone_cr_count_alike() -> None:
    body = "tactic t() {\n  start a\n  state a = GetBall() { when has_bal -> a }\n}\n"
    for nl in ("\n", "\r\n", "\r"):
        with pytest.raises(CompileError) as err:
            compile_source(body.replace("\n", nl))
        d = err.value.diagnostics.items[0]
        assert (d.code, d.span.line, d.span.column) == ("E010", 3, 30), repr(nl)


@pytest.mark.parametrize("digit", ["\u0661", "\uff11", "\u0967", "\u00b2"])
def test_non_ascii_digits_are_a_syntax_error_not_a_traceback(digit: str) -> None:
    for text in (WAIT.format(f"{digit} s"), WAIT.format(f"1{digit} s"), f"scene s {{ robot {digit} at (1 m, 0 m) }}"):
        with pytest.raises(CompileError) as err:
            compile_source(text)
        assert {d.code for d in err.value.diagnostics} == {"E001"}


def test_codes_that_do_not_exist_are_refused() -> None:
    d = Diagnostics()
    span = Span.whole_file("x")
    with pytest.raises(ValueError):
        d.error("E999", "no such code", span)
    with pytest.raises(ValueError):
        d.error("W100", "a warning code given as an error", span)
    with pytest.raises(ValueError):
        d.warning("E010", "an error code given as a warning", span)
    assert all(code[0] in "EW" and code[1:].isdigit() for code in CODES)
