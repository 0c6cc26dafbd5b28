"""The project's auto-referee: game events from what vision (or the built-in world) shows, frame by frame.

Like the league's auto-referees (TIGERs', ER-Force's) it only *reports*: the game controller decides the
game state from the events (the built-in :mod:`runtime.match.controller`, or the league's ssl-game-controller
through :mod:`runtime.match.rcon`). It sees SSL-Vision coordinates: metres, the team named in
``blue_on_positive_half`` defends the +x goal.

Detected (each once per occurrence, named as the league's ``GameEvent.Type``):

* ``POSSIBLE_GOAL``: the ball crossed a goal line between the posts, lower than the crossbar (a chip over
  it is ball out); with the kicking team, the kick's place and the ball's highest point since the last touch.
* ``BALL_LEFT_FIELD_TOUCH_LINE`` / ``_GOAL_LINE``: the whole ball crossed the line, by the last toucher; the
  location is where it crossed (the controller derives the restart and the placement position from it).
* ``NO_PROGRESS_IN_GAME``: the ball in play stayed within 0.05 m for the no-progress time (5 s A, 10 s B).
* ``BOT_TOO_FAST_IN_STOP``: faster than 1.5 m/s during STOP, after the grace time (2 s).
* ``DEFENDER_TOO_CLOSE_TO_KICK_POINT``: closer than 0.5 m (robot hull to ball) during STOP after the grace
  time, or as the defending team of a free kick or kickoff before the ball is in play.
* ``BOT_INTERFERED_PLACEMENT``: the other team within 0.5 m of the ball or its path to the target.
* ``DEFENDER_IN_DEFENSE_AREA``: a robot other than the goalkeeper touched the ball with its centre inside its
  own defense area; ``ATTACKER_TOUCHED_BALL_IN_DEFENSE_AREA``: inside the opponent's;
  ``ATTACKER_TOO_CLOSE_TO_DEFENSE_AREA``: within 0.2 m of the opponent's during STOP (after the grace time).
* ``ATTACKER_DOUBLE_TOUCHED_BALL``: a restart's kicker touched the ball again before anyone else, after it
  had moved 0.05 m and the kicker had let go.
* ``BOT_CRASH_UNIQUE`` / ``BOT_CRASH_DRAWN``: robots of both teams met at more than 1.5 m/s along the line of
  their centres; unique when one was at least 0.3 m/s faster (it is the violator), else drawn.
* ``TOO_MANY_ROBOTS``: more robots of a team on the field than it may have (the referee's ``max_allowed_bots``,
  its cards counted), 10 s after a card lowered it.
* ``PLACEMENT_SUCCEEDED``: the ball lies within 0.15 m of the target, slower than 0.1 m/s, the placing
  team's robots at least 0.05 m from it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Literal, Protocol

from runtime.world.field import Field
from runtime.world.types import RobotId, RobotState, Team, WorldState

from .events import GameEvent, other

Division = Literal["A", "B"]


class RefereeView(Protocol):
    """What the auto-referee reads of the referee message in force (``RefereeState`` has it)."""

    @property
    def command(self) -> str: ...
    @property
    def command_counter(self) -> int: ...
    @property
    def designated_position(self) -> tuple[float, float] | None: ...


@dataclass(frozen=True)
class Command:
    """A referee command on its own (for tests and the built-in world): ``RefereeView`` without a socket."""

    command: str
    command_counter: int = 0
    designated_position: tuple[float, float] | None = None


@dataclass
class AutoRefConfig:
    """The rules' numbers (ssl-protocols §5, §7) and the tolerances this referee allows."""

    field: Field
    division: Division = "B"
    blue_on_positive_half: bool = False
    robot_radius: float = 0.09
    ball_radius: float = 0.0215
    goal_height: float = 0.16  # the crossbar: a ball higher than this over the goal line is out
    stop_speed: float = 1.5
    stop_speed_tolerance: float = 0.05  # measured speed above stop_speed + this is a foul
    stop_distance: float = 0.5
    stop_distance_tolerance: float = 0.05
    grace: float = 2.0  # s after STOP (or a placement, a free kick) before its rules are judged
    defense_area_margin: float = 0.2  # attackers' distance to the opponent's defense area during STOP
    crash_speed: float = 1.5
    crash_drawn_diff: float = 0.3
    touch_margin: float = 0.015  # hull to ball distance that counts as a touch without contact data
    in_play_distance: float = 0.05
    no_progress_time: float | None = None  # default 5 s (A) / 10 s (B)
    kickoff_timeout: float = 10.0
    free_kick_timeout: float | None = None  # default 5 s (A) / 10 s (B)
    placement_tolerance: float = 0.15
    placement_clearance: float = 0.05
    max_robots: int | None = None  # default 11 (A) / 6 (B); the referee's max_allowed_bots when it gives one
    robot_removal_time: float = 10.0  # s a team has to take a robot off after a card (the league's controller's)

    def __post_init__(self) -> None:
        if self.division not in ("A", "B"):
            raise ValueError(f"division must be 'A' or 'B', got {self.division!r}")
        if self.no_progress_time is None:
            self.no_progress_time = 5.0 if self.division == "A" else 10.0
        if self.free_kick_timeout is None:
            self.free_kick_timeout = 5.0 if self.division == "A" else 10.0
        if self.max_robots is None:
            self.max_robots = 11 if self.division == "A" else 6


_RUNNING = frozenset({"FORCE_START"})
_RESTART = ("DIRECT_FREE_", "INDIRECT_FREE_")


@dataclass
class _Phase:
    """What the referee has ordered since its last new command."""

    command: str = "HALT"
    key: tuple[str, int] = ("HALT", -1)
    since: float = 0.0
    kicking: Team | None = None  # the team of the restart being taken (kickoff, penalty, free kick)
    in_play: bool = False
    ball_at: tuple[float, float] | None = None  # where the ball lay when the restart began
    kicker: RobotId | None = None
    kicker_released: bool = False
    stopped: bool = False  # a stopping event was reported: nothing more until the next command
    reported: set[tuple[str, RobotId]] = field(default_factory=set)  # (kind, robot) reported in this phase
    placement_done: bool = False


class AutoReferee:
    """Call :meth:`observe` with every frame; it returns the events that frame shows (usually none).

    ``keepers``: each team's goalkeeper shirt number (from the referee's team infos in a real game).
    ``touches`` (per frame, optional): the robots touching the ball, when the world knows (contacts, dribbler);
    without it a robot touches when its hull is within ``touch_margin`` of the ball.
    """

    def __init__(self, config: AutoRefConfig, keepers: Mapping[Team, int | None] | None = None) -> None:
        self.cfg = config
        self.keepers: dict[Team, int | None] = {"blue": None, "yellow": None}
        self.keepers.update(keepers or {})
        self.events: list[GameEvent] = []
        self._phase = _Phase()
        self._prev: WorldState | None = None
        self._touching: frozenset[RobotId] = frozenset()
        self.last_touch: RobotId | None = None
        self._last_touch_at: tuple[float, float] | None = None
        self._last_touch_t = 0.0
        self._max_height = 0.0
        self._progress_at: tuple[float, float] | None = None
        self._progress_t = 0.0
        self._contacts: set[tuple[RobotId, RobotId]] = set()
        self._too_many: set[Team] = set()
        self._allowed: dict[Team, tuple[int, float]] = {}  # per team: robots allowed, since when (a card lowers it)
        self.frames = 0

    # -- geometry ---------------------------------------------------------------------------------------------
    def defends_positive(self, team: Team) -> bool:
        return (team == "blue") == self.cfg.blue_on_positive_half

    def _in_defense_area(self, team: Team, x: float, y: float, margin: float = 0.0) -> bool:
        """Whether (x, y) is inside ``team``'s own defense area (grown by ``margin``)."""
        f = self.cfg.field
        sx = x if self.defends_positive(team) else -x
        return (sx >= f.half_length - f.defense_depth - margin and sx <= f.half_length + margin
                and abs(y) <= f.defense_width / 2 + margin)

    def _scorer_of_goal(self, x: float) -> Team:
        """The team that scores in the goal at the sign of ``x``: the one not defending it."""
        return "blue" if (x > 0) == (not self.cfg.blue_on_positive_half) else "yellow"

    # -- the frame ---------------------------------------------------------------------------------------------
    def observe(self, ws: WorldState, referee: RefereeView, touches: Iterable[RobotId] | None = None
                ) -> list[GameEvent]:
        """The events of this frame (also appended to :attr:`events`)."""
        self.frames += 1
        t = ws.t
        ph = self._phase
        key = (referee.command, referee.command_counter)
        if key != ph.key:
            ph = self._new_phase(referee.command, key, t, ws)
        out: list[GameEvent] = []
        touching = frozenset(touches) if touches is not None else self._touching_by_distance(ws)
        started = touching - self._touching
        self._update_ball_in_play(ph, ws, t)
        self._track_touches(ws, touching, started, out)
        if not ph.stopped:
            self._double_touch(ph, ws, touching, started, out)
        if ph.in_play and not ph.stopped:
            self._defense_area_touches(ph, ws, started, out)
            if not ph.stopped:
                self._ball_out(ph, ws, out)
            if not ph.stopped:
                self._no_progress(ph, ws, out)
        cmd = ph.command
        if cmd != "HALT":
            self._crashes(ws, out)
            self._robot_count(ws, out, referee)
        if cmd == "STOP" and t - ph.since >= self.cfg.grace:
            self._stop_rules(ph, ws, out)
        elif not ph.in_play and ph.kicking is not None and t - ph.since >= self.cfg.grace:
            self._kick_point_distance(ph, ws, other(ph.kicking), out)
        if cmd.startswith("BALL_PLACEMENT_"):
            self._placement(ph, ws, referee.designated_position, out)
        self._touching = touching
        self._prev = ws
        self.events.extend(out)
        return out

    def _new_phase(self, command: str, key: tuple[str, int], t: float, ws: WorldState) -> _Phase:
        prev = self._phase.command
        kicking: Team | None = None
        if command.startswith(_RESTART):
            kicking = "yellow" if command.endswith("YELLOW") else "blue"
        elif command == "NORMAL_START" and prev.startswith(("PREPARE_KICKOFF_", "PREPARE_PENALTY_")):
            kicking = "yellow" if prev.endswith("YELLOW") else "blue"
        ph = _Phase(command=command, key=key, since=t, kicking=kicking,
                    in_play=command in _RUNNING or (command == "NORMAL_START" and kicking is None),
                    ball_at=(ws.ball.x, ws.ball.y))
        if command == "NORMAL_START" and prev == "NORMAL_START" and self._phase.in_play:
            ph.in_play, ph.kicking = True, None  # the same start heard again
        self._phase = ph
        self._progress_at, self._progress_t = (ws.ball.x, ws.ball.y), t
        self._max_height = ws.ball.z
        return ph

    def _update_ball_in_play(self, ph: _Phase, ws: WorldState, t: float) -> None:
        if ph.in_play or ph.kicking is None or ph.ball_at is None:
            return
        moved = math.hypot(ws.ball.x - ph.ball_at[0], ws.ball.y - ph.ball_at[1])
        timeout = self.cfg.kickoff_timeout if ph.command == "NORMAL_START" else self.cfg.free_kick_timeout
        assert timeout is not None
        if moved >= self.cfg.in_play_distance or t - ph.since >= timeout:
            ph.in_play = True
            self._progress_at, self._progress_t = (ws.ball.x, ws.ball.y), t

    def _touching_by_distance(self, ws: WorldState) -> frozenset[RobotId]:
        bx, by = ws.ball.x, ws.ball.y
        reach = self.cfg.robot_radius + self.cfg.ball_radius + self.cfg.touch_margin
        if ws.ball.z > 0.15:
            return frozenset()
        return frozenset(rid for rid, r in ws.robots.items() if math.hypot(r.x - bx, r.y - by) <= reach)

    def _track_touches(self, ws: WorldState, touching: frozenset[RobotId], started: frozenset[RobotId],
                       out: list[GameEvent]) -> None:
        if touching:
            bx, by = ws.ball.x, ws.ball.y
            rid = min(touching, key=lambda r: (math.hypot(ws.robots[r].x - bx, ws.robots[r].y - by), r)
                      if r in ws.robots else (math.inf, r))
            self.last_touch = rid
            self._last_touch_at = (bx, by)
            self._last_touch_t = ws.t
            self._max_height = ws.ball.z
        else:
            self._max_height = max(self._max_height, ws.ball.z)

    # -- detectors --------------------------------------------------------------------------------------------
    def _emit(self, out: list[GameEvent], ev: GameEvent, *, stops: bool = False) -> None:
        out.append(ev)
        if stops:
            self._phase.stopped = True

    def _once(self, kind: str, rid: RobotId) -> bool:
        k = (kind, rid)
        if k in self._phase.reported:
            return False
        self._phase.reported.add(k)
        return True

    def _ball_out(self, ph: _Phase, ws: WorldState, out: list[GameEvent]) -> None:
        prev = self._prev
        if prev is None:
            return
        f, br = self.cfg.field, self.cfg.ball_radius
        xl, yl = f.half_length + br, f.half_width + br
        b0, b1 = prev.ball, ws.ball
        if abs(b1.x) <= xl and abs(b1.y) <= yl:
            return
        if abs(b0.x) > xl or abs(b0.y) > yl:
            return  # was already out (placed there, or we missed nothing: reported once)
        # which line it crossed first, and where
        ux = (math.copysign(xl, b1.x) - b0.x) / (b1.x - b0.x) if abs(b1.x) > xl else math.inf
        uy = (math.copysign(yl, b1.y) - b0.y) / (b1.y - b0.y) if abs(b1.y) > yl else math.inf
        u = min(ux, uy)
        cx, cy = b0.x + u * (b1.x - b0.x), b0.y + u * (b1.y - b0.y)
        cz = b0.z + u * (b1.z - b0.z)
        last = self.last_touch
        by_team: Team | None = last.team if last is not None else None
        if ux <= uy:
            cx = math.copysign(f.half_length, cx)
            if abs(cy) < f.goal_width / 2 and cz <= self.cfg.goal_height:
                scorer = self._scorer_of_goal(cx)
                n = sum(1 for r in ws.robots if r.team == scorer)
                details: dict[str, object] = {"max_ball_height": float(max(self._max_height, cz)),
                                              "num_robots_by_team": n,
                                              "last_touch_by_team": int(round(self._last_touch_t * 1e6))}
                if last is not None:
                    details["kicking_team"] = last.team
                if self._last_touch_at is not None:
                    details["kick_location"] = self._last_touch_at
                self._emit(out, GameEvent("POSSIBLE_GOAL", ws.t, scorer, last.id if last is not None else None,
                                          (cx, cy), details), stops=True)
                return
            kind = "BALL_LEFT_FIELD_GOAL_LINE"
        else:
            cy = math.copysign(f.half_width, cy)
            kind = "BALL_LEFT_FIELD_TOUCH_LINE"
        if by_team is None:  # nobody touched it since the referee started: the kicking team's
            by_team = ph.kicking or "blue"
        self._emit(out, GameEvent(kind, ws.t, by_team, last.id if last is not None else None, (cx, cy)),
                   stops=True)

    def _no_progress(self, ph: _Phase, ws: WorldState, out: list[GameEvent]) -> None:
        at = self._progress_at
        b = ws.ball
        if at is None or math.hypot(b.x - at[0], b.y - at[1]) > self.cfg.in_play_distance:
            self._progress_at, self._progress_t = (b.x, b.y), ws.t
            return
        limit = self.cfg.no_progress_time
        assert limit is not None
        if ws.t - self._progress_t >= limit:
            self._emit(out, GameEvent("NO_PROGRESS_IN_GAME", ws.t, None, None, (b.x, b.y),
                                      {"time": float(ws.t - self._progress_t)}), stops=True)

    def _double_touch(self, ph: _Phase, ws: WorldState, touching: frozenset[RobotId],
                      started: frozenset[RobotId], out: list[GameEvent]) -> None:
        if ph.kicking is None:
            return
        if ph.kicker is None:
            first = [r for r in touching if r.team == ph.kicking]
            if first and not any(r.team != ph.kicking for r in touching):
                ph.kicker = min(first)
            elif touching:
                ph.kicking = None  # the other team touched first: nothing to judge
            return
        if not ph.in_play:
            return
        others = [r for r in touching if r != ph.kicker]
        if others:
            ph.kicking = None  # someone else touched it: the kicker may play it again
            return
        if ph.kicker not in touching:
            ph.kicker_released = True
        elif ph.kicker_released and ph.kicker in started:
            k = ph.kicker
            self._emit(out, GameEvent("ATTACKER_DOUBLE_TOUCHED_BALL", ws.t, k.team, k.id,
                                      (ws.ball.x, ws.ball.y)), stops=True)

    def _defense_area_touches(self, ph: _Phase, ws: WorldState, started: frozenset[RobotId],
                              out: list[GameEvent]) -> None:
        for rid in sorted(started):
            r = ws.robots.get(rid)
            if r is None:
                continue
            if self._in_defense_area(rid.team, r.x, r.y) and self.keepers.get(rid.team) != rid.id:
                self._emit(out, GameEvent("DEFENDER_IN_DEFENSE_AREA", ws.t, rid.team, rid.id, (r.x, r.y),
                                          {"distance": self._depth_inside(rid.team, r)}), stops=True)
                return
            if self._in_defense_area(other(rid.team), r.x, r.y):
                self._emit(out, GameEvent("ATTACKER_TOUCHED_BALL_IN_DEFENSE_AREA", ws.t, rid.team, rid.id,
                                          (r.x, r.y), {"distance": self._depth_inside(other(rid.team), r)}))

    def _depth_inside(self, team: Team, r: RobotState) -> float:
        """How far ``r``'s centre is inside ``team``'s defense area (to its nearest edge), metres."""
        f = self.cfg.field
        sx = r.x if self.defends_positive(team) else -r.x
        return float(min(sx - (f.half_length - f.defense_depth), f.defense_width / 2 - abs(r.y)))

    def _stop_rules(self, ph: _Phase, ws: WorldState, out: list[GameEvent]) -> None:
        cfg = self.cfg
        bx, by = ws.ball.x, ws.ball.y
        for rid in sorted(ws.robots):
            r = ws.robots[rid]
            speed = math.hypot(r.vx, r.vy)
            if speed > cfg.stop_speed + cfg.stop_speed_tolerance and self._once("BOT_TOO_FAST_IN_STOP", rid):
                self._emit(out, GameEvent("BOT_TOO_FAST_IN_STOP", ws.t, rid.team, rid.id, (r.x, r.y),
                                          {"speed": float(speed)}))
            d = math.hypot(r.x - bx, r.y - by) - cfg.robot_radius
            if d < cfg.stop_distance - cfg.stop_distance_tolerance and \
                    self._once("DEFENDER_TOO_CLOSE_TO_KICK_POINT", rid):
                self._emit(out, GameEvent("DEFENDER_TOO_CLOSE_TO_KICK_POINT", ws.t, rid.team, rid.id, (r.x, r.y),
                                          {"distance": float(max(d, 0.0))}))
            opp = other(rid.team)
            if self._in_defense_area(opp, r.x, r.y, cfg.defense_area_margin + cfg.robot_radius) and \
                    self._once("ATTACKER_TOO_CLOSE_TO_DEFENSE_AREA", rid):
                self._emit(out, GameEvent("ATTACKER_TOO_CLOSE_TO_DEFENSE_AREA", ws.t, rid.team, rid.id, (r.x, r.y),
                                          {"ball_location": (bx, by)}))

    def _kick_point_distance(self, ph: _Phase, ws: WorldState, defending: Team, out: list[GameEvent]) -> None:
        cfg = self.cfg
        bx, by = ws.ball.x, ws.ball.y
        for rid in sorted(ws.robots):
            if rid.team != defending:
                continue
            r = ws.robots[rid]
            d = math.hypot(r.x - bx, r.y - by) - cfg.robot_radius
            if d < cfg.stop_distance - cfg.stop_distance_tolerance and \
                    self._once("DEFENDER_TOO_CLOSE_TO_KICK_POINT", rid):
                self._emit(out, GameEvent("DEFENDER_TOO_CLOSE_TO_KICK_POINT", ws.t, rid.team, rid.id, (r.x, r.y),
                                          {"distance": float(max(d, 0.0))}))

    def _placement(self, ph: _Phase, ws: WorldState, target: tuple[float, float] | None,
                   out: list[GameEvent]) -> None:
        if target is None:
            return
        cfg = self.cfg
        placing: Team = "yellow" if ph.command.endswith("YELLOW") else "blue"
        b = ws.ball
        if ws.t - ph.since >= cfg.grace:
            for rid in sorted(ws.robots):
                if rid.team == placing:
                    continue
                r = ws.robots[rid]
                if _segment_distance(r.x, r.y, b.x, b.y, target[0], target[1]) - cfg.robot_radius < \
                        cfg.stop_distance - cfg.stop_distance_tolerance and self._once("BOT_INTERFERED_PLACEMENT", rid):
                    self._emit(out, GameEvent("BOT_INTERFERED_PLACEMENT", ws.t, rid.team, rid.id, (r.x, r.y)))
        if ph.placement_done:
            return
        off = math.hypot(b.x - target[0], b.y - target[1])
        if off > cfg.placement_tolerance or math.hypot(b.vx, b.vy) > 0.1 or b.z > 0.0:
            return
        near = min((math.hypot(r.x - b.x, r.y - b.y) - cfg.robot_radius - cfg.ball_radius
                    for rid, r in ws.robots.items() if rid.team == placing), default=math.inf)
        if near < cfg.placement_clearance:
            return
        ph.placement_done = True
        start = ph.ball_at or (b.x, b.y)
        self._emit(out, GameEvent("PLACEMENT_SUCCEEDED", ws.t, placing, None, None,
                                  {"time_taken": float(ws.t - ph.since), "precision": float(off),
                                   "distance": float(math.hypot(target[0] - start[0], target[1] - start[1]))}))

    def _crashes(self, ws: WorldState, out: list[GameEvent]) -> None:
        prev = self._prev
        reach = 2 * self.cfg.robot_radius + 0.01
        blues = [(rid, r) for rid, r in ws.robots.items() if rid.team == "blue"]
        yellows = [(rid, r) for rid, r in ws.robots.items() if rid.team == "yellow"]
        now: set[tuple[RobotId, RobotId]] = set()
        for bid, b in blues:
            for yid, y in yellows:
                dx, dy = y.x - b.x, y.y - b.y
                d = math.hypot(dx, dy)
                if d > reach:
                    continue
                pair = (bid, yid)
                now.add(pair)
                if pair in self._contacts or prev is None:
                    continue
                pb, py = prev.robots.get(bid, b), prev.robots.get(yid, y)
                ux, uy = (dx / d, dy / d) if d > 1e-9 else (1.0, 0.0)
                vb = pb.vx * ux + pb.vy * uy  # blue's speed toward yellow
                vy_ = -(py.vx * ux + py.vy * uy)  # yellow's speed toward blue
                crash = vb + vy_
                if crash <= self.cfg.crash_speed:
                    continue
                diff = math.hypot(pb.vx, pb.vy) - math.hypot(py.vx, py.vy)
                loc = ((b.x + y.x) / 2, (b.y + y.y) / 2)
                if abs(diff) < self.cfg.crash_drawn_diff:
                    self._emit(out, GameEvent("BOT_CRASH_DRAWN", ws.t, None, None, loc,
                                              {"bot_blue": bid.id, "bot_yellow": yid.id,
                                               "crash_speed": float(crash), "speed_diff": float(diff)}))
                else:
                    v, w = (bid, yid) if diff > 0 else (yid, bid)
                    self._emit(out, GameEvent("BOT_CRASH_UNIQUE", ws.t, v.team, v.id, loc,
                                              {"victim": w.id, "crash_speed": float(crash),
                                               "speed_diff": float(abs(diff))}))
        self._contacts = now

    def _robot_count(self, ws: WorldState, out: list[GameEvent], referee: RefereeView | None = None) -> None:
        """More robots of a team inside the walls than it may have: the referee's ``max_allowed_bots`` (its cards
        counted) when it says, else the division's; a lowered allowance is judged ``robot_removal_time`` later."""
        f = self.cfg.field
        for team in ("blue", "yellow"):
            n = sum(1 for rid, r in ws.robots.items() if rid.team == team
                    and abs(r.x) <= f.half_length + f.margin_goal and abs(r.y) <= f.half_width + f.margin_touch)
            allowed = self.cfg.max_robots
            assert allowed is not None
            info = getattr(referee, team, None)
            given = getattr(info, "max_allowed_bots", None)
            if given is not None:
                allowed = int(given)
            prev = self._allowed.get(team)
            if prev is None or allowed != prev[0]:
                # a card lowered the allowance: the team has its removal time (a raise counts at once)
                since = ws.t if prev is not None and allowed < prev[0] else -math.inf
                prev = self._allowed[team] = (allowed, since)
            if ws.t - prev[1] < self.cfg.robot_removal_time:
                continue  # still taking a robot off
            if n > allowed:
                if team not in self._too_many:
                    self._too_many.add(team)
                    self._emit(out, GameEvent("TOO_MANY_ROBOTS", ws.t, team, None, None,
                                              {"num_robots_allowed": allowed, "num_robots_on_field": n,
                                               "ball_location": (ws.ball.x, ws.ball.y)}))
            else:
                self._too_many.discard(team)


def _segment_distance(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    dx, dy = bx - ax, by - ay
    n2 = dx * dx + dy * dy
    u = 0.0 if n2 == 0 else max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / n2))
    return math.hypot(px - (ax + u * dx), py - (ay + u * dy))
