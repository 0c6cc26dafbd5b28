"""The control loop's referee steps (runtime.radio.loop): the referee's packets into the game-state tracker, the
game situation in force written into each world, the guard kept on it, HALT's pause of the controller's clock, and
the referee's part of the status line and of the report.

A new referee packet is handed to the tracker in the frame after it is read (with that frame's world time); HALT
stops every robot at once and the controller's clock (``world.t``, ``world.game.since``) leaves the halted time
out, so no `after T` of a tactic fires because of a HALT.
"""

from __future__ import annotations

import logging
from dataclasses import replace
from typing import TYPE_CHECKING, Any

from runtime.game.state import GameState, GameStateTracker
from runtime.world.types import Team, WorldState, world_state

from .referee import RefereeGuard, RefereeState

if TYPE_CHECKING:
    from .loop import LoopReport

log = logging.getLogger("runtime.radio.loop")


class RefereeSteps:
    """The referee side of one run: ``referee`` (``poll()`` -> RefereeState or None; None: no referee), the
    ``game`` tracker (default: one for ``team``, silent after ``referee_silence`` s with a referee, ``goalkeeper``
    our keeper whatever the referee says), the ``guard`` (default a RefereeGuard for ``team``), and what the world
    source offers (its vision ``tracker``: which way we attack; ``on_referee``: the referee's side of the field)."""

    def __init__(self, team: Team, referee: Any, guard: RefereeGuard | None, game: GameStateTracker | None,
                 referee_silence: float | None, goalkeeper: int | None, source: Any, report: LoopReport) -> None:
        self.referee = referee
        self.game = game if game is not None else GameStateTracker(
            team, silence_stop=referee_silence if referee is not None else None, goalkeeper=goalkeeper)
        self.guard = guard if guard is not None else RefereeGuard(team)
        self.src_tracker = getattr(source, "tracker", None)  # a vision tracker: which way we attack
        self.on_referee = getattr(source, "on_referee", None)
        self.report = report
        self._heard: Any = None  # the referee's packet count (or state) last handed to the tracker
        self._new: RefereeState | None = None
        self._silent = False
        self.paused = 0.0  # s of HALT so far: the controller's clock is the world's less this
        self.halt_since: float | None = None
        self.last_t = 0.0  # the world time of the newest world

    def poll(self) -> None:
        """Read the referee (its failures counted); a new packet waits for the next world (``situate``)."""
        if self.referee is None:
            return
        report = self.report
        ref: RefereeState | None = None
        try:
            ref = self.referee.poll()
        except Exception as e:
            report.referee_failures += 1
            report.last_error = f"referee poll failed: {e!r}"
        heard = getattr(self.referee, "heard", ref)  # a receiver counts packets; else a new state object
        if ref is not None and heard is not self._heard and heard != self._heard:
            self._heard, self._new = heard, ref
        if ref is not None and self.on_referee is not None:
            self.on_referee(ref.blue_team_on_positive_half)

    def situate(self, world: WorldState) -> WorldState:
        """The world with the game situation in force (GameStateTracker: referee, ball); guard and report."""
        tr, report = self.game, self.report
        if self.src_tracker is not None:
            tr.attack_positive_x = bool(getattr(self.src_tracker, "attack_positive_x", True))
        t = self.last_t = world.t
        if self._new is not None:
            tr.referee(self._new, t)
            self._new = None
        g = tr.update(t, (world.ball.x, world.ball.y), ball_seen=world.game.ball_seen)
        self.guard.update(g)
        key = g.state.value
        report.game_frames[key] = report.game_frames.get(key, 0) + 1
        if g.referee_silent:
            report.referee_silent_max = max(report.referee_silent_max, tr.silent_for(t))
            if not self._silent:
                report.referee_silences += 1
                log.warning("referee silent for more than %.1f s: treated as STOP (HALT after %.0f s)",
                            tr.silence_stop or 0.0, tr.silence_halt or 0.0)
        self._silent = g.referee_silent
        if g is world.game:
            return world
        return world_state(world.t, world.ball, world.robots, g)

    def halted(self, world: WorldState) -> bool:
        """Whether ``world`` is under HALT (the pause starts); a HALT that ended adds its time to ``paused``."""
        if world.game.state is GameState.halt:  # every robot stops at once; the tactics wait (their clocks paused)
            if self.halt_since is None:
                self.halt_since = world.t
            return True
        if self.halt_since is not None:
            self.paused += world.t - self.halt_since
            self.report.halted_time = self.paused
            self.halt_since = None
        return False

    def controller_world(self, world: WorldState) -> WorldState:
        """The world as the controller sees it: its clock (and the game's) without the time spent halted, so
        that no `after T` or timeout fires because of a HALT."""
        p = self.paused
        if not p:
            return world
        g = world.game
        return world_state(world.t - p, world.ball, world.robots, replace(g, since=g.since - p))

    def status_text(self) -> str:
        """The status line's referee part: command and game state (``-`` without a referee), and any silence."""
        g = self.guard.game
        ref = f"{g.command or '-'} [{g.state.value}]" if self.referee is not None else "-"
        if g.referee_silent:
            ref += f" SILENT {self.game.silent_for(self.last_t):.1f} s"
        return ref

    def finish(self) -> None:
        """The report's referee part at the end of the run: the guard's corrections, the receiver's status, the
        time halted (a HALT still in force counts to the last world)."""
        report = self.report
        gs = self.guard.stats
        report.guard, report.guard_after_grace = dict(gs.corrections), dict(gs.after_grace)
        report.guard_by_state = {k: dict(v) for k, v in gs.by_state.items()}
        report.guard_text = gs.summary(self.guard.grace) if (gs.corrections or self.referee is not None) else ""
        rx = getattr(self.referee, "inner", self.referee)
        status = getattr(rx, "status", None)
        if callable(status):
            try:
                report.referee_text = str(status())
            except Exception as e:  # cosmetic
                report.referee_text = f"referee status failed: {e!r}"
        if self.halt_since is not None and self.last_t is not None:
            report.halted_time = self.paused + self.last_t - self.halt_since
