"""Worst cases of the checker at its limits (a script, not a test): how long `tactic check` works on a file.

The goal (issue 12): any file under the size limits (8 MiB, ``parser.MAX_PIECES`` words and symbols) is checked
in at most 1 s of work. Each case is a file written to a temporary folder and checked with ``compile_paths``;
the figure is the process CPU time (``time.process_time``, the work, not the wall clock of a shared machine),
best of ``--repeat`` runs, and its ratio to checking the whole library (tactics/ and examples/) in the same
process.

Cases:
  * flat_mixed_sum   - one argument `1 m + 1 m - 1 m + ...` filling the file up to MAX_PIECES (was ~8 s at 1.2 MB)
  * flat_plus_sum    - the same with `+` only
  * many_tactics     - small tactics filling the file up to MAX_PIECES
  * comment_lines    - MAX_PIECES - 1 comment lines (a comment is one piece)
  * over_the_limit   - 1.2 MB of a flat +/- chain: refused before parsing (E001, too large to check)
  * deep_parens      - 1.2 MB of nested parentheses: refused before parsing (E001, nested too deeply)

Usage: python benchmarks/check_limits.py [--repeat N]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tactic_dsl.compiler import compile_paths  # noqa: E402
from tactic_dsl.parser import MAX_PIECES, pieces  # noqa: E402

HEAD = "tactic t() {\n  start a\n  state a = GoTo(target = (0 m, "
TAIL = ")) { when done -> a }\n}\n"


def chain(ops: str, budget: int) -> str:
    """The tactic with one coordinate a flat chain of `1 m` terms, as long as the budget of pieces allows."""
    fixed = pieces(HEAD + "1 m" + TAIL)
    n = (budget - fixed) // pieces(" + 1 m")  # `+` is a word and a symbol, `1` and `m` words: 4 pieces
    body = "1 m" + "".join(f" {ops[i % len(ops)]} 1 m" for i in range(n))
    return HEAD + body + TAIL


def many_tactics(budget: int) -> str:
    one = "tactic t{i}() {{\n  start a\n  state a = GoTo(target = (1 m, 2 m)) {{ when done -> a }}\n}}\n"
    size = pieces(one.format(i=0))
    return "".join(one.format(i=i) for i in range(budget // size))


def cases() -> dict[str, Callable[[], str]]:
    return {
        "flat_mixed_sum": lambda: chain("+-", MAX_PIECES),
        "flat_plus_sum": lambda: chain("+", MAX_PIECES),
        "many_tactics": lambda: many_tactics(MAX_PIECES),
        "comment_lines": lambda: "# a comment line\n" * (MAX_PIECES - 1),
        "over_the_limit": lambda: "1 m" + "".join(" + 1 m" if i % 2 else " - 1 m" for i in range(200_000)),
        "deep_parens": lambda: HEAD + "(" * 600_000 + "1 m" + ")" * 600_000 + TAIL,
    }


def work(paths: list[Path], repeat: int) -> tuple[float, list[str]]:
    best, codes = float("inf"), []
    for _ in range(repeat):
        t0 = time.process_time()
        res = compile_paths(paths)
        best = min(best, time.process_time() - t0)
        codes = sorted({d.code for d in res.diagnostics})
    return best, codes


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3, help="runs per case; the best is shown (default 3)")
    args = ap.parse_args()
    base, _ = work([ROOT / "tactics", ROOT / "examples"], args.repeat)  # also warms the parser up
    print(f"MAX_PIECES {MAX_PIECES}; baseline: checking tactics/ and examples/ takes {base * 1000:.1f} ms CPU")
    print(f"{'case':<16} {'bytes':>9} {'pieces':>8} {'CPU s':>7} {'x base':>8}  diagnostics")
    worst = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        for name, make in cases().items():
            text = make()
            f = Path(tmp) / f"{name}.tactic"
            f.write_text(text, encoding="utf-8")
            t, codes = work([f], args.repeat)
            worst = max(worst, t)
            print(f"{name:<16} {len(text):>9} {pieces(text):>8} {t:>7.3f} {t / base:>8.1f}  "
                  f"{', '.join(codes) or 'none'}")
    print(f"worst case {worst:.3f} s CPU: {'within' if worst <= 1.0 else 'OVER'} the 1 s goal")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
