"""A loop clock for the radio loop's tests: time moves only when the loop sleeps, so a test's frames, silences
and timeouts happen at exact times whatever the machine is doing."""

from __future__ import annotations


class FakeClock:
    """``clock()`` reads the time, ``clock.sleep(dt)`` advances it; a negative sleep is a bug of the loop."""

    def __init__(self, t: float = 0.0) -> None:
        self.t = t

    def __call__(self) -> float:
        return self.t

    def sleep(self, dt: float) -> None:
        assert dt >= 0, f"the loop asked to sleep {dt} s"
        self.t += dt
