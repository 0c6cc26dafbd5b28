"""The built-in game controller: a whole match in the built-in world without anything outside the project.

It decides as the league's ssl-game-controller does, from the same game events (the auto-referee's):

* stages: first half, half time, second half (teams change sides), post game; the stage clock runs except in
  HALT. The first kickoff is ``first_kickoff``'s, the second half's the other team's.
* a goal: the scorer's score, STOP, the referee takes the ball out of the net to the centre spot (no robot
  fetches it from inside the goal), PREPARE_KICKOFF for the other team, NORMAL_START
  when the kickoff is ready (robots in their halves) or after the prepare time;
* ball out, double touch, invalid goal: STOP, DIRECT_FREE for the other team at the rules' placement position
  (0.2 m inside the touch line where it crossed; a goal kick 1 m in front of the goal line, a corner kick at the
  corner, 0.2 m in, both kept 1 m from a defense area); a defender's touch in its defense area: a penalty; no
  progress or too many robots: FORCE_START at the ball;
* ball placement: when the ball lies farther than 0.15 m from the position, BALL_PLACEMENT for the team of the
  next command (the other team when it cannot place, the referee itself when neither can: the ball is put
  there, as a human referee would); 30 s, then PLACEMENT_FAILED and the referee puts it there; success is the
  auto-referee's PLACEMENT_SUCCEEDED;
* cards as the league's controller gives them: every third foul of a team that counts toward cards
  (``events.FOUL_COUNTER``) is MULTIPLE_FOULS, a yellow card of ``yellow_card_seconds`` (120 s; its clock runs
  only while the game runs); a yellow card while the team already has ``multiple_card_step`` (3) running is
  MULTIPLE_CARDS, a red card instead, for the rest of the match. ``max_allowed_bots`` in the team's TeamInfo is
  the division's robots less its running yellow cards and its red cards: the team takes robots off (the match
  does it for the team, runtime/match/match.py), the auto-referee reports TOO_MANY_ROBOTS otherwise.

Each frame :meth:`BuiltinController.step` takes the frame's events and the world, and :meth:`referee` gives
the ``Referee`` protobuf datagram in force (``encode_referee``), which each team's ``GameStateTracker`` reads
exactly as it reads a real controller's. It also records what the match report needs: restarts (taken within
their time or not), placements, fouls per team and kind, and the seconds spent in each game state.
"""

from __future__ import annotations

import math
import uuid
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from dataclasses import field as dc_field
from typing import Any, Literal

from runtime.radio.referee import RefereeState, TeamInfo, decode_referee, encode_referee
from runtime.world.field import Field
from runtime.world.types import Team, WorldState

from .events import FOUL_COUNTER, FOULS, NON_STOPPING, GameEvent, other

Division = Literal["A", "B"]
EPOCH_US = 1_767_225_600_000_000  # the virtual clock's zero: 2026-01-01T00:00:00Z, in microseconds


@dataclass
class ControllerConfig:
    """The game controller's settings (the league's defaults, ssl-protocols §7)."""

    field: Field
    division: Division = "B"
    half_seconds: float = 300.0
    half_time_seconds: float = 5.0  # the break (the league's is 5 min; nothing happens in it here)
    first_kickoff: Team = "blue"
    blue_on_positive_half: bool = False  # in the first half
    switch_sides: bool = True
    prepare_time: float = 2.0  # least STOP before the next command (the league's "preparation before resume")
    prepare_timeout: float = 10.0  # PREPARE_KICKOFF/PENALTY -> NORMAL_START at the latest after this
    stop_timeout: float = 10.0  # STOP -> next command at the latest (robots not yet clear of the ball)
    kickoff_timeout: float = 10.0
    free_kick_timeout: float | None = None  # 5 s (A) / 10 s (B)
    penalty_timeout: float = 10.0
    placement_time: float = 30.0
    placement_tolerance: float = 0.15
    referee_placement_time: float = 2.0  # the "human referee" puts the ball there after this much STOP
    stop_distance: float = 0.5
    robot_radius: float = 0.09
    can_place_ball: dict[Team, bool] = dc_field(default_factory=lambda: {"blue": True, "yellow": True})
    keepers: dict[Team, int] = dc_field(default_factory=lambda: {"blue": 0, "yellow": 0})
    names: dict[Team, str] = dc_field(default_factory=lambda: {"blue": "blue", "yellow": "yellow"})
    max_robots: int | None = None
    goal_max_ball_height: float = 0.15  # a goal after the ball flew higher since the last touch is invalid
    penalty_distance: float | None = None  # mark to goal: 8 m (A) / 6 m (B)
    yellow_card_seconds: float = 120.0  # a yellow card's time (running game time only)
    multiple_foul_step: int = 3  # every this many fouls (FOUL_COUNTER) a yellow card
    multiple_card_step: int = 3  # a yellow card with this many running gives a red card instead

    def __post_init__(self) -> None:
        if self.division not in ("A", "B"):
            raise ValueError(f"division must be 'A' or 'B', got {self.division!r}")
        if self.free_kick_timeout is None:
            self.free_kick_timeout = 5.0 if self.division == "A" else 10.0
        if self.max_robots is None:
            self.max_robots = 11 if self.division == "A" else 6
        if self.penalty_distance is None:
            self.penalty_distance = 8.0 if self.division == "A" else 6.0
        if not (math.isfinite(self.half_seconds) and self.half_seconds > 0):
            raise ValueError(f"half_seconds must be a positive number of seconds, got {self.half_seconds!r}")


@dataclass
class Restart:
    """One restart the controller ordered: ``taken`` when the ball was in play within its time."""

    command: str
    team: Team | None
    t: float
    taken: bool = False
    seconds: float | None = None  # from the command to the ball in play (or to the timeout)

    def as_dict(self) -> dict[str, Any]:
        return {"command": self.command, "team": self.team, "taken": self.taken,
                "seconds": round(self.seconds, 3) if self.seconds is not None else None, "t": round(self.t, 3)}


@dataclass
class Placement:
    team: Team | None  # None: the referee put the ball there
    t: float
    target: tuple[float, float]
    ok: bool = False
    seconds: float | None = None

    def as_dict(self) -> dict[str, Any]:
        return {"team": self.team, "ok": self.ok, "seconds": round(self.seconds, 3) if self.seconds is not None
                else None, "t": round(self.t, 3), "target": [round(v, 3) for v in self.target]}


_HALVES = ("NORMAL_FIRST_HALF", "NORMAL_SECOND_HALF")
_RUNNING_COMMANDS = ("NORMAL_START", "FORCE_START", "DIRECT_FREE_BLUE", "DIRECT_FREE_YELLOW")


def _team_of(command: str) -> Team | None:
    if command.endswith("_BLUE"):
        return "blue"
    if command.endswith("_YELLOW"):
        return "yellow"
    return None


class BuiltinController:
    """See the module docstring. ``place_ball(x, y)``: put the ball there (the referee's own placement)."""

    def __init__(self, config: ControllerConfig, place_ball: Callable[[float, float], None] | None = None,
                 source: str | None = None) -> None:
        self.cfg = config
        self.place_ball = place_ball
        self.source = source or str(uuid.UUID(int=0x7AC71C))  # fixed: the same match gives the same bytes
        self.stage = "NORMAL_FIRST_HALF_PRE"
        self.command = "HALT"
        self.counter = 0
        self.command_t = 0.0
        self.next_command: str | None = None
        self.designated: tuple[float, float] | None = None
        self.blue_on_positive_half = config.blue_on_positive_half
        self.score: dict[Team, int] = {"blue": 0, "yellow": 0}
        self.fouls: dict[Team, dict[str, int]] = {"blue": {}, "yellow": {}}
        self.yellow_cards: dict[Team, int] = {"blue": 0, "yellow": 0}  # given in the match
        self.red_cards: dict[Team, int] = {"blue": 0, "yellow": 0}
        self.card_times: dict[Team, list[float]] = {"blue": [], "yellow": []}  # seconds left of running yellows
        self.foul_counter: dict[Team, int] = {"blue": 0, "yellow": 0}
        self.cards: list[dict[str, Any]] = []  # each card: team, colour, t, cause
        self.placement_failures: dict[Team, int] = {"blue": 0, "yellow": 0}
        self.events: list[GameEvent] = []
        self.restarts: list[Restart] = []
        self.placements: list[Placement] = []
        self.state_seconds: dict[str, float] = {}
        self.goals: list[dict[str, Any]] = []
        self.stage_elapsed = 0.0
        self.stage_t = 0.0
        self._restart: Restart | None = None
        self._restart_ball: tuple[float, float] | None = None
        self._placement: Placement | None = None
        self._placers_tried: set[Team] = set()
        self._last_t: float | None = None
        self._started = False
        self._ball_in_play = False
        self.finished = False

    # -- the referee message ----------------------------------------------------------------------------------
    def _set(self, command: str, t: float) -> None:
        self.command = command
        self.counter += 1
        self.command_t = t
        self._ball_in_play = command == "FORCE_START"

    def max_allowed_bots(self, team: Team) -> int:
        """The robots ``team`` may have on the field: the division's less its running yellow cards and red cards."""
        assert self.cfg.max_robots is not None
        return max(0, self.cfg.max_robots - len(self.card_times[team]) - self.red_cards[team])

    def team_info(self, team: Team) -> TeamInfo:
        return TeamInfo(name=self.cfg.names[team], score=self.score[team], yellow_cards=self.yellow_cards[team],
                        red_cards=self.red_cards[team],
                        yellow_card_times=tuple(int(round(s * 1e6)) for s in self.card_times[team]),
                        goalkeeper=self.cfg.keepers.get(team, 0), can_place_ball=self.cfg.can_place_ball[team],
                        max_allowed_bots=self.max_allowed_bots(team), timeouts=4, timeout_time=300_000_000)

    # -- cards --------------------------------------------------------------------------------------------------
    def _foul(self, team: Team, ev: GameEvent, t: float) -> None:
        """Count a foul of ``team``; every ``multiple_foul_step``-th that counts toward cards is a yellow card."""
        d = self.fouls[team]
        d[ev.kind] = d.get(ev.kind, 0) + 1
        if ev.kind not in FOUL_COUNTER:
            return
        self.foul_counter[team] += 1
        if self.foul_counter[team] % self.cfg.multiple_foul_step == 0:
            self.events.append(GameEvent("MULTIPLE_FOULS", t, team, None, None,
                                         {"fouls": self.foul_counter[team]}))
            self._yellow_card(team, t, "MULTIPLE_FOULS")

    def _yellow_card(self, team: Team, t: float, cause: str) -> None:
        """A yellow card (MULTIPLE_CARDS, a red card, when the team already has enough running)."""
        if len(self.card_times[team]) >= self.cfg.multiple_card_step:
            self.events.append(GameEvent("MULTIPLE_CARDS", t, team, None, None, {}))
            self.red_cards[team] += 1
            self.cards.append({"team": team, "card": "red", "t": round(t, 3), "cause": "MULTIPLE_CARDS"})
            return
        self.yellow_cards[team] += 1
        self.card_times[team].append(self.cfg.yellow_card_seconds)
        self.cards.append({"team": team, "card": "yellow", "t": round(t, 3), "cause": cause})

    def _card_clocks(self, dt: float) -> None:
        """The yellow cards' clocks run while the game runs (the league's controller counts them so too)."""
        if dt <= 0 or not self._running() or self.stage not in _HALVES:
            return
        for team in ("blue", "yellow"):
            left = [s - dt for s in self.card_times[team]]
            self.card_times[team] = [s for s in left if s > 1e-9]

    def referee(self, t: float) -> bytes:
        """The ``Referee`` datagram at world time ``t`` (what the league's controller would multicast)."""
        return encode_referee(
            self.command, command_counter=self.counter, stage=self.stage,
            packet_timestamp=EPOCH_US + int(round(t * 1e6)),
            command_timestamp=EPOCH_US + int(round(self.command_t * 1e6)),
            blue_team_on_positive_half=self.blue_on_positive_half, source=self.source,
            designated_position=self.designated if self.command.startswith("BALL_PLACEMENT") else None,
            next_command=self.next_command, yellow=self.team_info("yellow"), blue=self.team_info("blue"))

    def referee_state(self, t: float) -> RefereeState:
        return decode_referee(self.referee(t))

    # -- geometry ---------------------------------------------------------------------------------------------
    def _defends_positive(self, team: Team) -> bool:
        return (team == "blue") == self.blue_on_positive_half

    def _valid(self, x: float, y: float) -> tuple[float, float]:
        """A placement position inside the field (0.2 m from the lines) and 1 m away from a defense area."""
        f = self.cfg.field
        mx, my = f.half_length - 0.2, f.half_width - 0.2
        x, y = max(-mx, min(mx, x)), max(-my, min(my, y))
        dx = f.half_length - f.defense_depth - 1.0
        dy = f.defense_width / 2 + 1.0
        if abs(x) > dx and abs(y) < dy:
            if abs(abs(x) - dx) < abs(dy - abs(y)):
                x = math.copysign(dx, x)
            else:
                y = math.copysign(dy, y)
        return (max(-mx, min(mx, x)), max(-my, min(my, y)))

    def _goal_line_position(self, loc: tuple[float, float], favoured: Team, goal_kick: bool | None = None
                            ) -> tuple[float, float]:
        f = self.cfg.field
        if goal_kick is None:  # a goal kick when the ball left over the favoured team's own goal line
            goal_kick = (loc[0] > 0) == self._defends_positive(favoured)
        x = f.half_length - (1.0 if goal_kick else 0.2)
        return self._valid(math.copysign(x, loc[0]), math.copysign(f.half_width - 0.2, loc[1] or 1.0))

    def _penalty_mark(self, favoured: Team) -> tuple[float, float]:
        d = self.cfg.penalty_distance
        assert d is not None
        x = self.cfg.field.half_length - d
        return (-x, 0.0) if self._defends_positive(favoured) else (x, 0.0)

    # -- events -------------------------------------------------------------------------------------------------
    def _stop_for(self, t: float, next_command: str, position: tuple[float, float] | None) -> None:
        decided = self.next_command is not None and self.next_command.startswith(("PREPARE_KICKOFF", "PREPARE_PENALTY"))
        if (decided and self.command in ("STOP", "HALT")) or self.command.startswith("BALL_PLACEMENT"):
            return  # a kickoff or penalty already decided (or a placement going on) stays
        self.next_command = next_command
        self.designated = position
        self._close_restart(t, in_play=self._ball_in_play)
        self._placers_tried = set()
        if self.command != "STOP":
            self._set("STOP", t)

    def _running(self) -> bool:
        return self.command in _RUNNING_COMMANDS

    def handle(self, ev: GameEvent, t: float) -> None:
        """Decide on one game event (the auto-referee's)."""
        self.events.append(ev)
        if ev.kind in FOULS:
            teams: Iterable[Team] = ("blue", "yellow") if ev.kind == "BOT_CRASH_DRAWN" else \
                ((ev.team,) if ev.team is not None else ())
            for team in teams:
                self._foul(team, ev, t)
        if ev.kind in NON_STOPPING or self.stage not in _HALVES:
            return
        k = ev.kind
        if k == "PLACEMENT_SUCCEEDED":
            p = self._placement
            if p is not None and self.command.startswith("BALL_PLACEMENT") and p.team == ev.team:
                p.ok, p.seconds = True, t - p.t
                self._placement = None
                self._set("STOP", t)
            return
        if k == "ATTACKER_TOO_CLOSE_TO_DEFENSE_AREA":
            if ev.team is not None and self.command == "STOP":
                loc = ev.details.get("ball_location") or ev.location or (0.0, 0.0)
                self._stop_for(t, f"DIRECT_FREE_{other(ev.team).upper()}", self._valid(*loc))
            return
        if not self._running():
            return
        if k == "POSSIBLE_GOAL" and ev.team is not None:
            height = float(ev.details.get("max_ball_height", 0.0))
            if height <= self.cfg.goal_max_ball_height:
                self.score[ev.team] += 1
                self.goals.append({"team": ev.team, "t": round(t, 3), "bot": ev.bot,
                                   "kicking_team": ev.details.get("kicking_team")})
                self.events.append(GameEvent("GOAL", t, ev.team, ev.bot, ev.location, dict(ev.details)))
                self._stop_for(t, f"PREPARE_KICKOFF_{other(ev.team).upper()}", (0.0, 0.0))
                self._placers_tried = {"blue", "yellow"}  # the ball is in the net: the referee takes it out
            else:
                self.events.append(GameEvent("INVALID_GOAL", t, ev.team, ev.bot, ev.location, dict(ev.details)))
                favoured = other(ev.team)
                self._stop_for(t, f"DIRECT_FREE_{favoured.upper()}",
                               self._goal_line_position(ev.location or (0.0, 0.0), favoured, goal_kick=True))
        elif k in ("BALL_LEFT_FIELD_TOUCH_LINE", "BALL_LEFT_FIELD_GOAL_LINE") and ev.team is not None:
            favoured = other(ev.team)
            loc = ev.location or (0.0, 0.0)
            if k == "BALL_LEFT_FIELD_TOUCH_LINE":
                pos = self._valid(loc[0], math.copysign(self.cfg.field.half_width - 0.2, loc[1]))
            else:
                pos = self._goal_line_position(loc, favoured)
            self._stop_for(t, f"DIRECT_FREE_{favoured.upper()}", pos)
        elif k in ("ATTACKER_DOUBLE_TOUCHED_BALL", "PENALTY_KICK_FAILED") and ev.team is not None:
            self._stop_for(t, f"DIRECT_FREE_{other(ev.team).upper()}", self._valid(*(ev.location or (0.0, 0.0))))
        elif k == "DEFENDER_IN_DEFENSE_AREA" and ev.team is not None:
            favoured = other(ev.team)
            self._stop_for(t, f"PREPARE_PENALTY_{favoured.upper()}", self._penalty_mark(favoured))
        elif k in ("NO_PROGRESS_IN_GAME", "TOO_MANY_ROBOTS"):
            loc = ev.location or ev.details.get("ball_location") or (0.0, 0.0)
            self._stop_for(t, "FORCE_START", self._valid(*loc))

    # -- the clock ----------------------------------------------------------------------------------------------
    def _clock_to(self, t: float) -> float:
        """Move the clock to ``t``: the seconds since the last frame (0 on the first), counted to the state in force."""
        dt = 0.0 if self._last_t is None else max(0.0, t - self._last_t)
        self._last_t = t
        name = self.state_name()
        self.state_seconds[name] = self.state_seconds.get(name, 0.0) + dt
        return dt

    def step(self, ws: WorldState, events: Iterable[GameEvent] = ()) -> None:
        """Advance to the frame ``ws`` (its time ``ws.t``) after deciding on ``events``."""
        t = ws.t
        dt = self._clock_to(t)
        if self.finished:
            return
        for ev in events:
            self.handle(ev, t)
        if self.stage in _HALVES and self.command != "HALT":
            self.stage_elapsed += dt
        self._card_clocks(dt)
        if not self._started:
            self._started = True
            self._begin_half(t, "NORMAL_FIRST_HALF", self.cfg.first_kickoff)
            return
        if self.stage in _HALVES and self.stage_elapsed >= self.cfg.half_seconds:
            self._end_half(t)
            return
        if self.stage == "NORMAL_HALF_TIME":
            if t - self.stage_t >= self.cfg.half_time_seconds:
                if self.cfg.switch_sides:
                    self.blue_on_positive_half = not self.blue_on_positive_half
                self._begin_half(t, "NORMAL_SECOND_HALF", other(self.cfg.first_kickoff))
            return
        self._advance(ws, t)

    def _begin_half(self, t: float, stage: str, kickoff: Team) -> None:
        self.stage = stage
        self.stage_t = t
        self.stage_elapsed = 0.0
        self.next_command = f"PREPARE_KICKOFF_{kickoff.upper()}"
        self.designated = (0.0, 0.0)
        self._placers_tried = set()
        self._set("STOP", t)

    def _end_half(self, t: float) -> None:
        self._close_restart(t, in_play=self._ball_in_play)
        if self._placement is not None:
            self._placement.seconds = t - self._placement.t
            self._placement = None
        self.next_command = None
        self.designated = None
        if self.stage == "NORMAL_FIRST_HALF":
            self.stage = "NORMAL_HALF_TIME"
        else:
            self.stage = "POST_GAME"
            self.finished = True
        self.stage_t = t
        self._set("HALT", t)

    def _ball_at(self, ws: WorldState, pos: tuple[float, float]) -> bool:
        b = ws.ball
        return math.hypot(b.x - pos[0], b.y - pos[1]) <= self.cfg.placement_tolerance and math.hypot(b.vx, b.vy) < 0.5

    def _clear_of_ball(self, ws: WorldState, teams: Iterable[Team]) -> bool:
        """Every robot of ``teams`` at least the STOP distance from the ball (hull to ball)."""
        b = ws.ball
        keep = self.cfg.stop_distance + self.cfg.robot_radius - 0.05
        ts = set(teams)
        return all(math.hypot(r.x - b.x, r.y - b.y) >= keep for rid, r in ws.robots.items() if rid.team in ts)

    def _kickoff_ready(self, ws: WorldState) -> bool:
        for rid, r in ws.robots.items():
            own_positive = self._defends_positive(rid.team)
            if (r.x > 0.05) != own_positive and abs(r.x) > 0.05:
                return False
        return True

    def _advance(self, ws: WorldState, t: float) -> None:
        cmd = self.command
        since = t - self.command_t
        if cmd == "STOP" and self.next_command is not None:
            pos = self.designated
            if pos is not None and not self._ball_at(ws, pos):
                if since >= 0.5:
                    self._start_placement(ws, t, pos)
                return
            if since >= self.cfg.prepare_time and (
                    self._clear_of_ball(ws, ("blue", "yellow")) or since >= self.cfg.stop_timeout):
                nxt = self.next_command
                self.next_command = None
                self._set(nxt, t)
                self._open_restart(nxt, ws, t)
        elif cmd.startswith("BALL_PLACEMENT"):
            p = self._placement
            if p is not None and since >= self.cfg.placement_time:
                p.ok, p.seconds = False, since
                self._placement = None
                team = _team_of(cmd)
                if team is not None:
                    self.placement_failures[team] += 1
                    self.events.append(GameEvent("PLACEMENT_FAILED", t, team, None, None,
                                                 {"remaining_distance": float(math.hypot(
                                                     ws.ball.x - p.target[0], ws.ball.y - p.target[1]))}))
                    if self.cfg.division == "A" and self.next_command is not None and \
                            self.next_command.startswith("DIRECT_FREE") and team is not None:
                        self.next_command = f"DIRECT_FREE_{other(team).upper()}"
                self._set("STOP", t)
                self._referee_places(t, p.target)
        elif cmd.startswith("PREPARE_"):
            if since >= self.cfg.prepare_time and (cmd.startswith("PREPARE_PENALTY") or self._kickoff_ready(ws)) \
                    or since >= self.cfg.prepare_timeout:
                self._set("NORMAL_START", t)
                self._open_restart("NORMAL_START", ws, t, team=_team_of(cmd), kind=cmd.removeprefix("PREPARE_"))
        self._watch_restart(ws, t)

    def _start_placement(self, ws: WorldState, t: float, pos: tuple[float, float]) -> None:
        favoured = _team_of(self.next_command or "")
        order: list[Team] = []
        if favoured is not None:
            order = [favoured, other(favoured)]
        else:  # a neutral restart: the team with a robot nearest the ball first
            b = ws.ball
            near = min(ws.robots.items(), key=lambda kv: (math.hypot(kv[1].x - b.x, kv[1].y - b.y), kv[0]),
                       default=None)
            first: Team = near[0].team if near is not None else "blue"
            order = [first, other(first)]
        for team in order:
            if self.cfg.can_place_ball.get(team, False) and team not in self._placers_tried:
                self._placers_tried.add(team)
                self._placement = Placement(team, t, pos)
                self.placements.append(self._placement)
                self._set(f"BALL_PLACEMENT_{team.upper()}", t)
                return
        if t - self.command_t >= self.cfg.referee_placement_time and self.place_ball is not None:
            self._referee_places(t, pos)

    def _referee_places(self, t: float, pos: tuple[float, float]) -> None:
        """The referee puts the ball on the position (what a human does when no team could)."""
        self.placements.append(Placement(None, t, pos, ok=True, seconds=0.0))
        if self.place_ball is not None:
            self.place_ball(pos[0], pos[1])
        self._set("STOP", t)  # a new STOP: the robots get their grace time to clear the ball where it now lies

    def _open_restart(self, command: str, ws: WorldState, t: float, team: Team | None = None,
                      kind: str | None = None) -> None:
        if command == "FORCE_START":
            self.restarts.append(Restart("FORCE_START", None, t, taken=True, seconds=0.0))
            self._ball_in_play = True
            return
        if command.startswith("DIRECT_FREE") or command == "NORMAL_START":
            label = command if kind is None else kind
            self._restart = Restart(label, team if team is not None else _team_of(command), t)
            self.restarts.append(self._restart)
            self._restart_ball = (ws.ball.x, ws.ball.y)
            self._ball_in_play = False

    def _close_restart(self, t: float, in_play: bool) -> None:
        r = self._restart
        if r is not None and r.seconds is None:
            r.taken, r.seconds = in_play, t - r.t
        self._restart = None

    def _watch_restart(self, ws: WorldState, t: float) -> None:
        r = self._restart
        if r is None or self._restart_ball is None:
            return
        moved = math.hypot(ws.ball.x - self._restart_ball[0], ws.ball.y - self._restart_ball[1])
        if moved >= 0.05:
            r.taken, r.seconds = True, t - r.t
            self._restart = None
            self._ball_in_play = True
            return
        if r.command.startswith("KICKOFF"):
            limit = self.cfg.kickoff_timeout
        elif r.command.startswith("PENALTY"):
            limit = self.cfg.penalty_timeout
        else:
            assert self.cfg.free_kick_timeout is not None
            limit = self.cfg.free_kick_timeout
        if t - r.t >= limit:
            r.taken, r.seconds = False, t - r.t
            self._restart = None
            self._ball_in_play = True  # the game goes on (the tracker's timeout does the same)
            if r.command.startswith("PENALTY") and r.team is not None:
                self.handle(GameEvent("PENALTY_KICK_FAILED", t, r.team, None, (ws.ball.x, ws.ball.y)), t)

    # -- report -------------------------------------------------------------------------------------------------
    def state_name(self) -> str:
        """The game state in neutral words (the report's ``state_seconds`` keys)."""
        if self.stage == "POST_GAME":
            return "post_game"
        if self.stage not in _HALVES and not self.stage.endswith("_PRE"):
            return "break"
        c = self.command
        if c in ("HALT", "STOP"):
            return c.lower()
        if c.startswith("PREPARE_KICKOFF"):
            return "prepare_kickoff"
        if c.startswith("PREPARE_PENALTY"):
            return "prepare_penalty"
        if c.startswith("BALL_PLACEMENT"):
            return "ball_placement"
        if c == "FORCE_START" or self._ball_in_play:
            return "running"
        if c.startswith("DIRECT_FREE"):
            return "free_kick"
        r = self.restarts[-1].command if self.restarts else ""
        return "penalty" if r.startswith("PENALTY") else "kickoff"
