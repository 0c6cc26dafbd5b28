"""The game state as our team sees it: the referee's command, stage and team infos plus the ball, team-relative.

The game controller speaks in colours (``DIRECT_FREE_YELLOW``) and SSL-Vision coordinates; tactics speak of
"us" and "them" in the team frame (+x toward the opponent goal). :class:`GameStateTracker` turns referee
messages and ball positions into a :class:`GameSituation` every frame. It is pure (no sockets, no clock of its
own: every call is given the time), so the live loop, the scenes' scripted referee and the built-in game
controller all run the same logic.

"Ball in play" (ssl-protocols §7): after a kickoff's or penalty's NORMAL_START, or a DIRECT_FREE, once the ball
has moved 0.05 m from where it lay when the restart began, or when the restart's timeout has passed (kickoff
and penalty 10 s; free kick 5 s in division A, 10 s in division B). A kickoff or free kick then becomes
``running``; a penalty stays ``penalty_*`` (its other rules last until the referee's next command) with
``ball_in_play`` set.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, replace
from typing import Literal, Protocol

Team = Literal["blue", "yellow"]  # as runtime.world.types.Team (not imported: that module imports this one)
Division = Literal["A", "B"]

BALL_IN_PLAY_DISTANCE = 0.05  # m the ball moves after the kick
KICKOFF_TIMEOUT = 10.0  # s after NORMAL_START
PENALTY_TIMEOUT = 10.0
FREE_KICK_TIMEOUT: dict[str, float] = {"A": 5.0, "B": 10.0}
SILENCE_STOP = 1.0  # s of referee silence before the tracker treats the game as stopped
SILENCE_HALT = 10.0  # s before it treats it as halted


class GameState(enum.StrEnum):
    """The team-relative game states; the value is the lower-case name ("break" for ``break_``)."""

    halt = "halt"
    stop = "stop"
    prepare_kickoff_us = "prepare_kickoff_us"
    prepare_kickoff_them = "prepare_kickoff_them"
    kickoff_us = "kickoff_us"
    kickoff_them = "kickoff_them"
    prepare_penalty_us = "prepare_penalty_us"
    prepare_penalty_them = "prepare_penalty_them"
    penalty_us = "penalty_us"
    penalty_them = "penalty_them"
    direct_free_us = "direct_free_us"
    direct_free_them = "direct_free_them"
    ball_placement_us = "ball_placement_us"
    ball_placement_them = "ball_placement_them"
    timeout_us = "timeout_us"
    timeout_them = "timeout_them"
    running = "running"
    break_ = "break"
    post_game = "post_game"

    @property
    def ours(self) -> bool:
        """A state of our team's restart, placement or timeout."""
        return self.value.endswith("_us")

    @property
    def theirs(self) -> bool:
        return self.value.endswith("_them")

    def mirrored(self) -> GameState:
        """The same state seen by the other team (us <-> them)."""
        v = self.value
        if v.endswith("_us"):
            return GameState(v[:-3] + "_them")
        if v.endswith("_them"):
            return GameState(v[:-5] + "_us")
        return self


@dataclass(frozen=True, slots=True)
class GameSituation:
    """Everything about the game a tactic may look at, in the team frame.

    ``since``: world time the state began. ``placement_target``: metres, team frame (+x toward the opponent
    goal), during ball placement (and whenever the referee names a designated position). ``next_state``: the
    referee's ``next_command`` as a state. ``referee_silent``: no referee packet for more than the silence
    timeout (the state is then the safe one the tracker chose, ``command`` the last one heard).
    ``ball_seen``: False while vision has never seen the ball (its position in the world is a placeholder).
    """

    state: GameState = GameState.running
    command: str = "FORCE_START"
    stage: str = "NORMAL_FIRST_HALF"
    since: float = 0.0
    ball_in_play: bool = True
    placement_target: tuple[float, float] | None = None
    next_state: GameState | None = None
    our_goalkeeper: int | None = None
    their_goalkeeper: int | None = None
    our_yellow_cards: int = 0
    our_red_cards: int = 0
    max_allowed_bots: int | None = None
    referee_silent: bool = False
    ball_seen: bool = True

    @staticmethod
    def running() -> GameSituation:
        """Open play with no referee: the default of every world."""
        return RUNNING

    @property
    def is_default(self) -> bool:
        return self == RUNNING

    def mirrored(self) -> GameSituation:
        """The situation as the other team sees it: us <-> them, the target rotated about the centre spot, the
        goalkeepers swapped (cards and robot count are ours only: unknown for them, so kept as they are)."""
        if self.is_default:
            return self
        tgt = self.placement_target
        return replace(self, state=self.state.mirrored(),
                       next_state=self.next_state.mirrored() if self.next_state is not None else None,
                       placement_target=(-tgt[0], -tgt[1]) if tgt is not None else None,
                       our_goalkeeper=self.their_goalkeeper, their_goalkeeper=self.our_goalkeeper)


RUNNING = GameSituation()
KEEPER_ROLES = ("goalkeeper", "keeper")  # a play's role of these names is our goalkeeper's (our_goalkeeper)
BALL_UNSEEN = GameSituation(ball_seen=False)  # open play, but vision has never seen the ball (a placeholder)


class TeamInfoLike(Protocol):
    @property
    def goalkeeper(self) -> int: ...

    @property
    def yellow_cards(self) -> int: ...

    @property
    def red_cards(self) -> int: ...

    @property
    def max_allowed_bots(self) -> int | None: ...


class RefereeLike(Protocol):
    """What the tracker reads of a referee message (``runtime.radio.referee.RefereeState`` has it all)."""

    @property
    def command(self) -> str: ...

    @property
    def command_counter(self) -> int: ...

    @property
    def stage(self) -> str: ...

    @property
    def next_command(self) -> str | None: ...

    @property
    def designated_position(self) -> tuple[float, float] | None: ...

    @property
    def blue_team_on_positive_half(self) -> bool | None: ...

    @property
    def source(self) -> str | None: ...

    @property
    def yellow(self) -> TeamInfoLike | None: ...

    @property
    def blue(self) -> TeamInfoLike | None: ...


_BREAK_STAGES = frozenset({"NORMAL_HALF_TIME", "EXTRA_TIME_BREAK", "EXTRA_HALF_TIME", "PENALTY_SHOOTOUT_BREAK"})
_COLOURED = {"PREPARE_KICKOFF": "prepare_kickoff", "PREPARE_PENALTY": "prepare_penalty",
             "DIRECT_FREE": "direct_free", "INDIRECT_FREE": "direct_free", "TIMEOUT": "timeout",
             "BALL_PLACEMENT": "ball_placement", "GOAL": "stop"}


def game_state_of(command: str, team: Team, previous: GameState | None = None) -> GameState:
    """The state a referee command starts for ``team``, before the ball decides anything.

    NORMAL_START turns a prepared kickoff or penalty into the kickoff or penalty itself and is open play
    otherwise; FORCE_START is open play; the deprecated GOAL_* is a STOP and INDIRECT_FREE_* a direct free
    kick (the game controller no longer sends either). An unknown command is a STOP (the safe reading).
    """
    if command == "HALT":
        return GameState.halt
    if command == "STOP":
        return GameState.stop
    if command == "FORCE_START":
        return GameState.running
    if command == "NORMAL_START":
        if previous in (GameState.prepare_kickoff_us, GameState.prepare_kickoff_them):
            return GameState.kickoff_us if previous is GameState.prepare_kickoff_us else GameState.kickoff_them
        if previous in (GameState.prepare_penalty_us, GameState.prepare_penalty_them):
            return GameState.penalty_us if previous is GameState.prepare_penalty_us else GameState.penalty_them
        if previous in (GameState.kickoff_us, GameState.kickoff_them, GameState.penalty_us,
                        GameState.penalty_them):
            return previous  # the same NORMAL_START heard again
        return GameState.running
    head, _, colour = command.rpartition("_")
    kind = _COLOURED.get(head)
    if kind is None or colour not in ("YELLOW", "BLUE"):
        return GameState.stop
    if kind == "stop":
        return GameState.stop
    return GameState(f"{kind}_{'us' if colour.lower() == team else 'them'}")


_RESTARTS = frozenset({GameState.kickoff_us, GameState.kickoff_them, GameState.penalty_us,
                       GameState.penalty_them, GameState.direct_free_us, GameState.direct_free_them})


class GameStateTracker:
    """Referee messages and ball positions in, a :class:`GameSituation` out (see the module docstring).

    ``team``: our colour. ``attack_positive_x``: True if we attack toward SSL-Vision's +x; None follows the
    referee's ``blue_team_on_positive_half`` (positive until it says). ``division``: the free kick's timeout.
    ``silence_stop`` / ``silence_halt``: seconds without a referee message (after the first call, or after
    the last message) before the situation is marked silent and treated as STOP, then HALT; None never (a
    scripted referee or none at all). ``goalkeeper``: our goalkeeper's shirt number whatever the referee's
    ``TeamInfo`` says (``tactic run --goalkeeper N``). Call :meth:`referee` with each new message and
    :meth:`update` every frame; times are world seconds on one clock.
    """

    def __init__(self, team: Team = "blue", *, attack_positive_x: bool | None = True, division: Division = "A",
                 silence_stop: float | None = None, silence_halt: float | None = SILENCE_HALT,
                 goalkeeper: int | None = None) -> None:
        if team not in ("blue", "yellow"):
            raise ValueError(f"team must be 'blue' or 'yellow', got {team!r}")
        if division not in ("A", "B"):
            raise ValueError(f"division must be 'A' or 'B', got {division!r}")
        self.team: Team = team
        self._attack_setting = attack_positive_x
        self.attack_positive_x = True if attack_positive_x is None else attack_positive_x
        self.division: Division = division
        self.silence_stop = silence_stop
        self.silence_halt = silence_halt
        self.goalkeeper = goalkeeper
        self._ref: RefereeLike | None = None
        self._key: tuple[str | None, int, str] | None = None
        self._heard: float | None = None  # time of the last referee message
        self._t0: float | None = None  # first time seen at all
        self._state: GameState = GameState.running
        self._since = 0.0
        self._in_play = True
        self._ball_at: tuple[float, float] | None = None  # where the ball lay when the restart began
        self._pending = False  # a new command arrived, its start time is the next update's
        self.situation: GameSituation = RUNNING

    # -- input -------------------------------------------------------------------------------------------------
    def referee(self, ref: RefereeLike | None, t: float) -> None:
        """A referee message heard at ``t`` (None: nothing new). A repeated message only refreshes the silence
        clock; a new command (counter, source or command changed) starts its state at ``t``."""
        if ref is None:
            return
        self._heard = t
        if self._t0 is None:
            self._t0 = t
        if self._attack_setting is None and ref.blue_team_on_positive_half is not None:
            ours_on_positive = ref.blue_team_on_positive_half == (self.team == "blue")
            self.attack_positive_x = not ours_on_positive
        self._ref = ref
        key = (ref.source, ref.command_counter, ref.command)
        if key == self._key:
            return
        self._key = key
        new = game_state_of(ref.command, self.team, self._state)
        if new is self._state and ref.command == "NORMAL_START":
            return  # a repeat of the start (e.g. a new source resending it): the restart goes on
        self._enter(new, t)

    def _enter(self, state: GameState, t: float) -> None:
        self._state = state
        self._since = t
        self._ball_at = None
        self._in_play = state is GameState.running

    # -- output ------------------------------------------------------------------------------------------------
    def update(self, t: float, ball: tuple[float, float] | None = None, *, ball_seen: bool = True
               ) -> GameSituation:
        """The situation at ``t`` given the ball's position (team frame; None or ``ball_seen=False``: not seen)."""
        if self._t0 is None:
            self._t0 = t
        seen = ball is not None and ball_seen
        st = self._state
        if st in _RESTARTS and not self._in_play:
            if seen and ball is not None:
                if self._ball_at is None:
                    self._ball_at = (ball[0], ball[1])
                elif math.hypot(ball[0] - self._ball_at[0], ball[1] - self._ball_at[1]) >= BALL_IN_PLAY_DISTANCE:
                    self._in_play = True
            if not self._in_play and t - self._since >= self._timeout(st):
                self._in_play = True
            if self._in_play and st not in (GameState.penalty_us, GameState.penalty_them):
                self._state = st = GameState.running
                self._since = t
        ref = self._ref
        silent = False
        if self.silence_stop is not None:
            last = self._heard if self._heard is not None else self._t0
            silent = t - last > self.silence_stop
        shown, since, in_play = st, self._since, self._in_play
        if ref is not None and st is not GameState.halt:
            if ref.stage == "POST_GAME":
                shown = GameState.post_game
            elif ref.stage in _BREAK_STAGES:
                shown = GameState.break_
        if silent and shown is not GameState.halt:
            last = self._heard if self._heard is not None else self._t0
            over = t - last
            if self.silence_halt is not None and over > self.silence_halt:
                shown = GameState.halt
            else:
                shown = GameState.stop
            since, in_play = last + (self.silence_stop or 0.0), False
        if shown is not GameState.running:
            in_play = in_play and shown in _RESTARTS
        sit = self._situation(ref, shown, since, in_play, silent, seen)
        if sit != self.situation:
            self.situation = sit
        return self.situation

    def silent_for(self, t: float) -> float:
        """Seconds at ``t`` since the last referee message (since the first call when none came yet)."""
        last = self._heard if self._heard is not None else self._t0
        return 0.0 if last is None else max(0.0, t - last)

    def _timeout(self, st: GameState) -> float:
        if st in (GameState.kickoff_us, GameState.kickoff_them):
            return KICKOFF_TIMEOUT
        if st in (GameState.penalty_us, GameState.penalty_them):
            return PENALTY_TIMEOUT
        return FREE_KICK_TIMEOUT[self.division]

    def _situation(self, ref: RefereeLike | None, state: GameState, since: float, in_play: bool, silent: bool,
                   seen: bool) -> GameSituation:
        if ref is None:
            if state is GameState.running and not silent and self.goalkeeper is None:
                return RUNNING if seen else BALL_UNSEEN
            return GameSituation(state=state, command="" if state is not GameState.running else RUNNING.command,
                                 since=since, ball_in_play=in_play, our_goalkeeper=self.goalkeeper,
                                 referee_silent=silent, ball_seen=seen)
        s = 1.0 if self.attack_positive_x else -1.0
        dp = ref.designated_position
        target = (s * dp[0], s * dp[1]) if dp is not None else None
        nxt = game_state_of(ref.next_command, self.team, state) if ref.next_command else None
        ours, theirs = (ref.blue, ref.yellow) if self.team == "blue" else (ref.yellow, ref.blue)
        return GameSituation(
            state=state, command=ref.command, stage=ref.stage, since=since, ball_in_play=in_play,
            placement_target=target, next_state=nxt,
            our_goalkeeper=self.goalkeeper if self.goalkeeper is not None else
            ours.goalkeeper if ours is not None else None,
            their_goalkeeper=theirs.goalkeeper if theirs is not None else None,
            our_yellow_cards=ours.yellow_cards if ours is not None else 0,
            our_red_cards=ours.red_cards if ours is not None else 0,
            max_allowed_bots=ours.max_allowed_bots if ours is not None else None,
            referee_silent=silent, ball_seen=seen)
