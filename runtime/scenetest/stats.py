"""The statistical reading of an expectation over seeds: observed rate, 95% Wilson interval, verdict.

Pass/fail is decided on the *observed* success rate against the bound the scene file states
(``with probability >= 0.8 over 20 seeds`` passes when at least 16 of the 20 seeds succeed). The
confidence interval is reported next to it so a reader can tell a clear result from a lucky one:
when the interval straddles the bound, more seeds are needed to tell. See docs/testing.md.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass

Z95 = 1.959963984540054  # two-sided 95% normal quantile

_OPS = {">=": operator.ge, ">": operator.gt, "<=": operator.le, "<": operator.lt, "==": operator.eq,
        "!=": operator.ne}


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (well behaved at 0/n and n/n, unlike the
    normal approximation). ``n == 0`` gives the uninformative ``(0, 1)``."""
    if n <= 0:
        return (0.0, 1.0)
    if not 0 <= successes <= n:
        raise ValueError(f"successes must be in [0, {n}], got {successes}")
    p = successes / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / denom
    lo, hi = max(0.0, centre - half), min(1.0, centre + half)
    # exact ends: 0 successes -> the interval starts at 0; n successes -> it ends at 1
    if successes == 0:
        lo = 0.0
    if successes == n:
        hi = 1.0
    return (lo, hi)


@dataclass(frozen=True)
class Reading:
    """What the seeds say about ``P(expectation holds) OP bound``."""

    successes: int
    n: int
    comparison: str  # ">=", ">", ...
    bound: float
    interval: tuple[float, float]

    @property
    def rate(self) -> float:
        return self.successes / self.n if self.n else 0.0

    @property
    def passed(self) -> bool:
        """Judged on the observed rate (the documented rule)."""
        return bool(_OPS[self.comparison](self.rate, self.bound)) if self.n else False

    @property
    def confidence(self) -> str:
        """``"clear"`` when the whole 95% interval is on the side of the verdict, else ``"inconclusive"``."""
        lo, hi = self.interval
        op = self.comparison
        if op in (">=", ">"):
            clear_pass, clear_fail = lo >= self.bound if op == ">=" else lo > self.bound, hi < self.bound
        elif op in ("<=", "<"):
            clear_pass, clear_fail = hi <= self.bound if op == "<=" else hi < self.bound, lo > self.bound
        elif op == "==":
            clear_pass, clear_fail = False, not (lo <= self.bound <= hi)
        else:  # "!="
            clear_pass, clear_fail = not (lo <= self.bound <= hi), False
        if (self.passed and clear_pass) or (not self.passed and clear_fail):
            return "clear"
        return "inconclusive"

    def describe(self) -> str:
        lo, hi = self.interval
        head = (f"{self.successes}/{self.n} seeds held: observed rate {self.rate:.2f} "
                f"(95% Wilson interval [{lo:.2f}, {hi:.2f}]); required {self.comparison} {self.bound:g} "
                f"-> {'PASS' if self.passed else 'FAIL'} on the observed rate")
        if self.n and self.confidence == "inconclusive":
            head += (f"; the interval includes {self.bound:g}, so {self.n} seeds cannot tell this apart from "
                     "the other verdict (more seeds would)")
        elif self.n:
            head += "; the whole interval agrees with the verdict"
        return head


def read(successes: int, n: int, comparison: str = ">=", bound: float = 1.0) -> Reading:
    if comparison not in _OPS:
        raise ValueError(f"unknown comparison {comparison!r}")
    return Reading(successes, n, comparison, bound, wilson_interval(successes, n))
