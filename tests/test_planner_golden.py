"""The planner searches bit-identically to its recorded behaviour (tests/golden_plans.py): the same trees,
plans and statistics from the same seeds. Record again only for an intended change of the search."""

from __future__ import annotations

import json

import pytest
from golden_plans import CASES, GOLDEN, ROOT, digest

from tactic_dsl import compile_paths

RECORDED = json.loads(GOLDEN.read_text())
LIB = compile_paths([ROOT / "benchmarks" / "scenes.tactic"]).library


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}:{c[1]}:{c[2]}")
def test_search_matches_the_recorded_digest(case) -> None:  # type: ignore[no-untyped-def]
    key = f"{case[0]}:{case[1]}:{case[2]}"
    assert key in RECORDED, f"{key} has no recorded digest: python tests/golden_plans.py --write"
    assert digest(LIB, *case) == RECORDED[key], f"{key} searches differently"
