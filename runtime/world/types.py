"""Plain values shared by the world, the skills, the planner and the radio.

Conventions: SI units (m, s, rad, kg); field frame with the origin at the centre, +x toward the
opponent goal of the team being planned ("our" team), angles counter-clockwise from +x.
"""

from __future__ import annotations

import copyreg
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Literal, NamedTuple

from runtime.game.state import RUNNING, GameSituation

Team = Literal["blue", "yellow"]


class RobotId(NamedTuple):
    """A robot on the field: team colour plus shirt number. A named tuple: hashing it is on every hot path."""

    team: Team
    id: int

    def __str__(self) -> str:
        return f"{self.team}{self.id}"

    def __repr__(self) -> str:
        return f"RobotId(team={self.team!r}, id={self.id})"


class RobotAction(NamedTuple):
    """One robot's command for one frame: desired velocity plus kicker and dribbler.

    ``frame="robot"``: vx is forward, vy is leftward (robot frame, like the radio).
    ``frame="field"``: vx, vy are in the field frame. ``w`` is always counter-clockwise rad/s.
    ``kick_speed`` > 0 fires the kicker this frame (m/s of the ball); ``chip`` makes it a chip kick.
    An immutable value (a named tuple): tactics share actions and planner nodes keep them by reference.
    """

    vx: float = 0.0
    vy: float = 0.0
    w: float = 0.0
    frame: Literal["robot", "field"] = "robot"
    kick_speed: float = 0.0
    chip: bool = False
    dribbler: bool = False


STOP_ACTION = RobotAction()


class RobotState(NamedTuple):
    """Observed state of one robot (field frame). An immutable value (a named tuple: built and read on every
    frame of the hot path)."""

    x: float
    y: float
    theta: float
    vx: float = 0.0
    vy: float = 0.0
    w: float = 0.0
    has_ball: bool = False


class BallState(NamedTuple):
    """Observed state of the ball; ``z`` > 0 while a chip is in the air. An immutable value (a named tuple)."""

    x: float
    y: float
    vx: float = 0.0
    vy: float = 0.0
    z: float = 0.0


@dataclass(frozen=True, slots=True)
class WorldState:
    """A read-only picture of the world at time ``t``: what skills and predicates look at.

    ``robots`` is read-only where the world makes the state (``SimWorld.state``: a ``MappingProxyType``, as
    the world's cache and the planner's nodes share it); built by hand it may be any mapping.
    """

    t: float
    ball: BallState
    robots: Mapping[RobotId, RobotState] = field(default_factory=dict)
    game: GameSituation = RUNNING  # the referee's game state (runtime.game.state); open play by default

    def __repr__(self) -> str:  # the same text whatever mapping holds the robots (and no game when it is open play)
        text = f"WorldState(t={self.t!r}, ball={self.ball!r}, robots={dict(self.robots)!r}"
        return text + ")" if self.game == RUNNING else text + f", game={self.game!r})"


_ws_new = object.__new__
_ws_t, _ws_ball, _ws_robots, _ws_game = (WorldState.__dict__[k].__set__ for k in ("t", "ball", "robots", "game"))


def world_state(t: float, ball: BallState, robots: Mapping[RobotId, RobotState],
                game: GameSituation = RUNNING) -> WorldState:
    """``WorldState(t, ball, robots, game)`` without the frozen dataclass's ``__init__`` (its slots set directly):
    the same value, for the hot path that builds one per frame."""
    ws = _ws_new(WorldState)
    _ws_t(ws, t)
    _ws_ball(ws, ball)
    _ws_robots(ws, robots)
    _ws_game(ws, game)
    return ws


copyreg.pickle(MappingProxyType, lambda mp: (MappingProxyType, (dict(mp),)))  # states pickle (worker processes)


class Contact(NamedTuple):
    """One touching pair during a step (a named tuple: the world builds several per step).

    Body names are like ``ball``, ``blue0``, ``yellow3``, ``wall``, ``goal``.
    """

    a: str
    b: str
    impulse: float
    relative_speed: float
