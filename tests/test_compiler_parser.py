"""The parser's short cuts through lark (tactic_dsl/parser.py) build what lark itself builds."""

from __future__ import annotations

import operator
from pathlib import Path
from unittest import mock

import pytest
from lark import Transformer, Tree

from tactic_dsl import parser as P
from tactic_dsl.diagnostics import Diagnostics

ROOT = Path(__file__).resolve().parent.parent
FILES = sorted(p for d in ("tactics", "examples", "benchmarks", "tests/corpus") for p in (ROOT / d).rglob("*")
               if p.suffix in (".tactic", ".scene"))


@pytest.fixture(scope="module")
def plain_lark() -> object:
    """A parser of the same grammar with lark's own callbacks for every rule."""
    P._lark.cache_clear()
    try:
        with mock.patch.object(P, "_skip_unit_reductions", lambda parser: None):
            return P._lark()
    finally:
        P._lark.cache_clear()


def _metas(t: object) -> list[tuple[object, ...]]:
    out: list[tuple[object, ...]] = []
    stack = [t]
    while stack:
        node = stack.pop()
        if isinstance(node, Tree):
            m = node.meta
            out.append((node.data, *(getattr(m, k, None) for k in ("empty", "line", "column", "end_line",
                                                                   "end_column", "start_pos", "end_pos"))))
            stack.extend(node.children)
        else:
            out.append((repr(node),))
    return out


def test_the_unit_rules_are_short_cut() -> None:
    callbacks = P._lark().parser.parser.parser.callbacks
    short = sorted(r.origin.name for r, f in callbacks.items() if isinstance(f, operator.itemgetter))
    assert short == sorted(["expr", "or_expr", "and_expr", "not_expr", "comparison", "sum", "product", "unary"])


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_trees_and_positions_are_lark_s_own(path: Path, plain_lark: object) -> None:
    text = P.normalize_newlines(path.read_text(encoding="utf-8", errors="replace"))
    fast = P._lark()
    try:
        ours = fast.parse(text, start="start")
    except Exception as e:  # a file with a syntax error fails alike
        with pytest.raises(type(e)):
            plain_lark.parse(text, start="start")  # type: ignore[attr-defined]
        return
    theirs = plain_lark.parse(text, start="start")  # type: ignore[attr-defined]
    assert ours == theirs and _metas(ours) == _metas(theirs)
    built = P._Builder(str(path), Diagnostics()).transform(ours)
    assert repr(built) == repr(Transformer.transform(P._Builder(str(path), Diagnostics()), theirs))
