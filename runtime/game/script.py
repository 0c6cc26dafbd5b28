"""A scene's scripted referee: referee commands at given times, fed to the same :class:`GameStateTracker` the live
loop uses, so a scene run's ``world.game`` follows the script (ball in play after 0.05 m or the timeouts).

Commands are the game controller's names (``STOP``, ``DIRECT_FREE_BLUE``) or the team-relative words of a scene's
``referee`` lines (``stop``, ``direct_free us``, ``ball_placement them``, ``normal_start``): ``us`` is our colour.
A placement's target is in the team frame (in scenes ours attack +x, so it is also the field frame).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from ..world.types import Team, WorldState
from .state import GameSituation, GameStateTracker

_PLAIN = ("HALT", "STOP", "NORMAL_START", "FORCE_START")
_COLOURED = ("PREPARE_KICKOFF", "PREPARE_PENALTY", "DIRECT_FREE", "TIMEOUT", "BALL_PLACEMENT")


@dataclass(slots=True)
class _TeamInfo:
    """What the tracker reads of a team's info (runtime.radio.referee.TeamInfo has more)."""

    goalkeeper: int = 0
    yellow_cards: int = 0
    red_cards: int = 0
    max_allowed_bots: int | None = None


@dataclass(slots=True)
class _Message:
    """A scripted referee message: what the tracker reads of one (runtime.radio.referee.RefereeState has more)."""

    command: str
    command_counter: int
    stage: str
    next_command: str | None
    designated_position: tuple[float, float] | None
    blue_team_on_positive_half: bool | None
    source: str | None
    yellow: _TeamInfo | None
    blue: _TeamInfo | None


class ScriptError(ValueError):
    """A scripted referee command that is not one (message says which and what would be)."""


@dataclass(frozen=True, slots=True)
class RefereeCall:
    """One scripted referee command: ``command`` at world time ``t`` (s); ``target``: the placement target."""

    t: float
    command: str
    target: tuple[float, float] | None = None
    line: int = 0


def command_name(command: str, team: Team) -> str:
    """The game controller's name of a scripted command (``direct_free us`` -> ``DIRECT_FREE_BLUE`` for blue);
    ScriptError for anything else."""
    words = command.replace("-", "_").split()
    if not words:
        raise ScriptError("an empty referee command")
    head = words[0].upper()
    if len(words) == 1:
        if head in _PLAIN:
            return head
        for c in _COLOURED:
            if head in (f"{c}_BLUE", f"{c}_YELLOW"):
                return head
    elif len(words) == 2 and head in _COLOURED and words[1].lower() in ("us", "them"):
        other: Team = "yellow" if team == "blue" else "blue"
        return f"{head}_{(team if words[1].lower() == 'us' else other).upper()}"
    known = ", ".join(w.lower() for w in _PLAIN) + ", " + ", ".join(f"{c.lower()} us|them" for c in _COLOURED)
    raise ScriptError(f"unknown referee command `{command}`: use one of {known}")


class ScriptedReferee:
    """The tracker fed with a script: :meth:`situation` every frame gives the game at that frame.

    ``keeper``: our goalkeeper's shirt number (the scene's), sent as our ``TeamInfo.goalkeeper``."""

    def __init__(self, calls: Sequence[RefereeCall], *, team: Team = "blue", division: str = "B",
                 keeper: int | None = None, their_keeper: int | None = None) -> None:
        self.calls = sorted(calls, key=lambda c: c.t)
        self.team: Team = team
        for c in self.calls:
            command_name(c.command, team)  # raises on a bad command
            if not math.isfinite(c.t) or c.t < 0:
                raise ScriptError(f"referee `{c.command}` at {c.t!r} s: the time must be a finite number >= 0")
        self.division = division
        self.keeper, self.their_keeper = keeper, their_keeper
        self.reset()

    def reset(self) -> None:
        """Back to the start of the script (a new rollout)."""
        self.tracker = GameStateTracker(self.team, attack_positive_x=True, division=self.division,  # type: ignore[arg-type]
                                        silence_stop=None, silence_halt=None)
        self._next = 0
        self._counter = 0
        self._target: tuple[float, float] | None = None

    def _message(self, c: RefereeCall) -> _Message:
        name = command_name(c.command, self.team)
        if c.target is not None:
            self._target = c.target
        ours = _TeamInfo(goalkeeper=self.keeper if self.keeper is not None else 0)
        theirs = _TeamInfo(goalkeeper=self.their_keeper if self.their_keeper is not None else 0)
        blue, yellow = (ours, theirs) if self.team == "blue" else (theirs, ours)
        self._counter += 1
        return _Message(command=name, command_counter=self._counter, stage="NORMAL_FIRST_HALF", next_command=None,
                        designated_position=self._target if name.startswith("BALL_PLACEMENT") else None,
                        blue_team_on_positive_half=self.team != "blue", source="scene", blue=blue, yellow=yellow)

    def situation(self, t: float, ball: tuple[float, float]) -> GameSituation:
        """The game at world time ``t`` with the ball at ``ball`` (team frame): every call due by ``t`` heard."""
        while self._next < len(self.calls) and self.calls[self._next].t <= t + 1e-9:
            self.tracker.referee(self._message(self.calls[self._next]), t)
            self._next += 1
        return self.tracker.update(t, ball)

    def of(self, ws: WorldState) -> GameSituation:
        return self.situation(ws.t, (ws.ball.x, ws.ball.y))


def calls_of(lines: Iterable[tuple[float, str, tuple[float, float] | None]]) -> list[RefereeCall]:
    """Calls from (time, command, target) triples."""
    return [RefereeCall(float(t), c, tgt) for t, c, tgt in lines]


def scene_calls(scene: Any) -> list[RefereeCall]:
    """A compiled scene's `referee COMMAND [us|them] [(x, y)] at T` lines as calls (none: an empty list)."""
    out = []
    for e in getattr(scene, "referee", None) or ():
        cmd = e.command if e.team is None else f"{e.command} {e.team}"
        out.append(RefereeCall(float(e.time), cmd, tuple(e.target) if e.target is not None else None, e.line))
    return out
