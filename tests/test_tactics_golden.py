"""The tactic runtime runs bit-identically to its recorded behaviour (tests/golden_runs.py): every library,
example and benchmark scene, as written and perturbed, gives the recorded digest of actions, tactic states,
switches and world frames. Record again only for an intended change of behaviour."""

from __future__ import annotations

import json

import pytest
from golden_runs import FILES, GOLDEN, ROOT, SEEDS, digest

from tactic_dsl import compile_paths

RECORDED = json.loads(GOLDEN.read_text())


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_runs_match_the_recorded_digests(path) -> None:  # type: ignore[no-untyped-def]
    lib = compile_paths([path]).library
    assert lib.scenes, path
    for name in sorted(lib.scenes):
        for seed in range(SEEDS):
            key = f"{path.relative_to(ROOT)}:{name}:{seed}"
            assert key in RECORDED, f"{key} has no recorded digest: python tests/golden_runs.py --write"
            assert digest(lib.scenes[name], lib, seed) == RECORDED[key], f"{key} runs differently"
