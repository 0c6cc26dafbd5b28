"""The control loop's watchdog (runtime.radio.loop): the reasons it stops every robot for, and its checks on each
frame's inputs - no world yet, vision silent or lost, the loop itself late - before the controller is asked.

Radio first: a check that fails stops the robots in that frame (the loop sends ``stop(reason)``'s commands); the
checks never wait for anything.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from .commands import RobotCommand, stop_all

if TYPE_CHECKING:
    from .loop import LoopReport

# watchdog reasons
CONTROLLER_ERROR = "controller-error"
OVERRUN = "overrun"
VISION_SILENT = "vision-silent"
NO_WORLD = "no-world"
LATE = "loop-late"  # the frame started too long after the previous one: its world is old, its timing unknown
NO_BALL = "no-ball"  # vision has never seen the ball: nothing may chase its placeholder


@dataclass(slots=True)
class Verdict:
    """A failed check: the reason to stop, whether the run ends with it (the report's reason set), and the loop's
    new state text (None: unchanged)."""

    reason: str
    done: bool = False
    state: str | None = None


class Watchdog:
    """The checks of one run: ``vision_timeout`` (silence that stops the robots), ``vision_lost_after`` (silence
    that ends the run; None: never), ``late_after`` (a frame this long after the previous one stops them; None:
    four periods, or never with an infinite ``budget``), ``first_world_timeout`` (no world this long ends the run),
    and lateness on the sender's clock when the loop follows one (``paced``)."""

    def __init__(self, *, period: float, budget: float, vision_timeout: float, vision_lost_after: float | None,
                 late_after: float | None, first_world_timeout: float | None, paced: bool) -> None:
        self.vision_timeout = vision_timeout
        self.vision_lost_after = vision_lost_after
        if late_after is None:  # no frame budget (lockstep, tests timing nothing): no lateness either
            late_after = 4.0 * period if math.isfinite(budget) else math.inf
        self.late_after = late_after
        self.first_world_timeout = first_world_timeout
        self.paced = paced
        self.last_cap_before: float | None = None  # the sender's capture time at the previous frame (pace)

    def stop(self, reason: str, report: LoopReport) -> list[RobotCommand]:
        """The stop commands for every known robot, counted for ``reason`` in the report."""
        report.stop_frames += 1
        report.watchdog[reason] = report.watchdog.get(reason, 0) + 1
        return stop_all(report.robots)

    def late_gap(self, cap0: float | None, gap: float) -> float:
        """How long the robots ran on the previous frame's commands: the wall-clock ``gap``, or, following a
        sender's clock (``pace``), how far its capture time advanced. A simulator slower than real time is
        waited for up to ``max(period, vision_timeout)`` (70 ms) per step, longer than four periods: on the wall
        clock each of its slow steps looked late and stopped the robots (grSim at load 15: 31-45 % of frames
        stopped, and grSim's robots, braked between commands, hardly moved)."""
        cap, prev = cap0, self.last_cap_before
        self.last_cap_before = cap
        if not self.paced or cap is None or prev is None:
            return gap
        return max(0.0, cap - prev)  # back in time: the sender restarted

    def check(self, now: float, start: float, has_world: bool, last: float | None, gap: float,
              report: LoopReport) -> Verdict | None:
        """The frame's inputs checked in order (no world, vision lost, vision silent, late); None: all well."""
        if not has_world or last is None:
            state = "waiting for the world (no vision yet)"
            if self.first_world_timeout is not None and now - start >= self.first_world_timeout:
                report.reason = "no-vision"
                return Verdict(NO_WORLD, True, state)
            return Verdict(NO_WORLD, False, state)
        if self.vision_lost_after is not None and now - last > self.vision_lost_after:
            report.reason, report.vision_lost_at = "vision-lost", now - start
            return Verdict(VISION_SILENT, True)
        if now - last > self.vision_timeout:
            return Verdict(VISION_SILENT, False, f"STOPPED: vision silent for {now - last:.2f} s")
        if gap > self.late_after:
            report.late_stops += 1
            return Verdict(LATE, False, f"STOPPED: the loop ran late ({gap * 1e3:.0f} ms since the previous frame)")
        return None
