"""A whole match in the built-in world: two teams, the auto-referee, the built-in game controller, a report.

Every frame (1/60 s of simulated time, on a virtual clock):

1. the auto-referee looks at the world (and the robots touching the ball, from the world's contacts) under
   the referee message in force and reports game events;
2. the built-in game controller decides on them and advances its clocks; its ``Referee`` datagram is decoded
   and fed to each team's ``GameStateTracker`` (h1's), exactly as a real controller's would be;
3. both teams act on the world with their game situation (the team attacking -x sees the field mirrored, as
   every opponent in a scene does), each team's commands pass its ``RefereeGuard`` (as in ``tactic run``), and
   the world steps.

Nothing reads the wall clock and every random choice comes from one ``numpy`` generator seeded with ``seed``,
so the same seed gives the same match bit for bit; the teams are the reactive STP tactics (no search), which is
what makes a match run many times faster than real time.
"""

from __future__ import annotations

import hashlib
import math
import struct
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from runtime.game.state import GameStateTracker
from runtime.radio.commands import CommandLimits, build_commands
from runtime.radio.referee import RefereeGuard, decode_referee
from runtime.stp.registry import default_registry
from runtime.stp.tactics import BoundTactic
from runtime.stp.team import Agent, Controller, TacticAgent
from runtime.world.field import Field
from runtime.world.physics import SimWorld
from runtime.world.types import BallState, RobotAction, RobotId, RobotState, Team, WorldState, world_state
from tactic_dsl import model as m
from tactic_dsl.registry import Registry

from .autoref import AutoRefConfig, AutoReferee
from .controller import BuiltinController, ControllerConfig
from .events import STOP_RULES, GameEvent

Division = Literal["A", "B"]
DT = 1.0 / 60.0
TEAMS: tuple[Team, Team] = ("blue", "yellow")
REPORT_FORMAT = "tactic-match-report"
REPORT_VERSION = 1
DEFAULT_PLAYBOOK = "standard"


class MatchError(ValueError):
    """A team that cannot be put on the field (unknown tactic, too few robots for a play); says why."""


@dataclass
class TeamSetup:
    """One team: its colour and what its robots run.

    ``library``: the compiled tactic files. ``play``: a play of the library put on all robots (its roles first,
    the lineup fills the rest); None: the lineup alone: robot 0 the ``goalkeeper`` tactic, robot 1 the
    ``attacker``, every other robot a ``defender`` at its own distance (1.2 m, 1.8 m, ...) from our goal.
    """

    colour: Team
    library: m.Library
    play: str | None = None
    playbook: str | None = None  # a playbook of the library chooses the play every frame (before ``play``)
    name: str = ""
    robots: int = 6
    can_place_ball: bool = False  # no placement tactic in the library yet: the referee places the ball


@dataclass
class MatchConfig:
    division: Division = "B"
    half_seconds: float = 300.0
    half_time_seconds: float = 5.0
    seed: int = 0
    dt: float = DT
    first_kickoff: Team = "blue"
    referee: Literal["builtin", "league"] = "builtin"  # league: the league's ssl-game-controller (installed)
    plan: int = 0  # BK-BGT expansions per team per frame (0: the reactive tactics alone, no search)
    plan_teams: tuple[Team, ...] = ("blue", "yellow")  # the teams that plan (the others play reactively)


@dataclass
class Frame:
    """What the match keeps of one frame (for the animation and the log)."""

    t: float
    ball: tuple[float, float, float]
    robots: dict[str, tuple[float, float, float]]
    command: str
    stage: str
    score: tuple[int, int]


@dataclass
class MatchResult:
    config: MatchConfig
    controller: BuiltinController
    autoref: AutoReferee
    guards: dict[Team, RefereeGuard]
    frames: int = 0
    late_frames: int = 0
    interrupted: bool = False
    simulated_seconds: float = 0.0
    digest: str = ""
    teams: dict[Team, str] = field(default_factory=dict)
    frames_kept: list[Frame] = field(default_factory=list)
    possession_frames: dict[Team, int] = field(default_factory=lambda: {"blue": 0, "yellow": 0})
    substitutions: list[dict[str, Any]] = field(default_factory=list)  # robots taken off for cards and back
    planner: dict[str, Any] = field(default_factory=lambda: {"expansions": 0})  # --plan: budget, per-team counts

    def possession_share(self) -> dict[str, float]:
        """Each team's share of the halves' frames in which it had touched the ball last (the auto-referee's
        last touch; frames before the first touch of the match count for neither)."""
        n = sum(self.possession_frames.values())
        return {t: round(v / n, 4) if n else 0.0 for t, v in self.possession_frames.items()}

    def report(self) -> dict[str, Any]:
        c = self.controller
        restarts = [r.as_dict() for r in c.restarts]
        judged = [r for r in c.restarts if r.command != "FORCE_START"]
        ours = [p for p in c.placements if p.team is not None]
        stop_fouls = {team: sum(n for k, n in c.fouls[team].items() if k in STOP_RULES) for team in ("blue", "yellow")}
        return {
            "format": REPORT_FORMAT, "version": REPORT_VERSION,
            "seed": self.config.seed, "division": self.config.division,
            "half_seconds": self.config.half_seconds,
            "teams": self.teams,
            "score": dict(c.score),
            "goals": c.goals,
            "fouls": {team: dict(sorted(c.fouls[team].items())) for team in ("blue", "yellow")},
            "stop_rule_fouls": stop_fouls,
            "yellow_cards": dict(c.yellow_cards),
            "red_cards": dict(c.red_cards),
            "cards": list(c.cards),
            "substitutions": list(self.substitutions),
            "restarts": restarts,
            "restarts_taken": {"taken": sum(1 for r in judged if r.taken), "of": len(judged)},
            "placements": [p.as_dict() for p in c.placements],
            "team_placements": {"ok": sum(1 for p in ours if p.ok), "of": len(ours)},
            "possession": self.possession_share(),
            "guard_corrections": {team: _guard_dict(g) for team, g in self.guards.items()},
            "state_seconds": {k: round(v, 3) for k, v in sorted(c.state_seconds.items())},
            "events": len(c.events),
            "foul_events": [e.as_dict() for e in c.events if e.is_foul],
            "frames": self.frames, "late_frames": self.late_frames,
            "simulated_seconds": round(self.simulated_seconds, 3),
            "stage": c.stage, "completed": c.finished, "interrupted": self.interrupted,
            "digest": self.digest,
            "planner": self.planner,
        }


def _guard_dict(g: RefereeGuard) -> dict[str, Any]:
    """The team's guard corrections: frame counters, and per rule the total and those after each command's grace
    time (the ones a rule-abiding team should not need; the names of `tactic run --format json`'s ``guard`` and
    ``guard_after_grace``)."""
    s = g.stats
    return {"halt": s.halt_frames, "stop_frames": s.stop_frames, "commands_changed": s.commands_changed,
            "kicks_blocked": s.kicks_blocked, "pushed_out": s.pushed_out, "grace_seconds": g.grace,
            "by_rule": dict(sorted(s.corrections.items())),
            "after_grace": {rule: s.after_grace.get(rule, 0) for rule in sorted(s.corrections)},
            "after_grace_by_state": {st: dict(sorted(d.items())) for st, d in sorted(s.by_state.items())}}


# -- the teams ------------------------------------------------------------------------------------------------
def formation(team: Team, n: int, field_: Field, positive: bool, rng: np.random.Generator
              ) -> dict[RobotId, RobotState]:
    """Kickoff positions in the team's own half: the keeper on the goal line, the rest in a spread of rows."""
    s = 1.0 if positive else -1.0
    hl, hw = field_.half_length, field_.half_width
    out: dict[RobotId, RobotState] = {}
    face = math.pi if positive else 0.0
    out[RobotId(team, 0)] = RobotState(s * (hl - 0.15), 0.0, face)
    rows = max(1, math.ceil((n - 1) / 3))
    k = 1
    for row in range(rows):
        x = s * (hl * (0.25 + 0.55 * (row + 1) / (rows + 1)))
        cols = min(3, n - k)
        for c in range(cols):
            y = (c - (cols - 1) / 2) * (hw * 0.6)
            jx, jy = (float(v) for v in rng.uniform(-0.05, 0.05, 2))
            out[RobotId(team, k)] = RobotState(x + jx, y + jy, face)
            k += 1
    return out


def robot_to_take_off(staying: list[RobotId], robots: Mapping[RobotId, RobotState], keeper: int | None,
                      half_width: float) -> RobotId:
    """The robot a team takes off when a card lowers its ``max_allowed_bots``: the field player nearest a touch
    line (the shortest way off; the goalkeeper stays unless it is the only one), the lower number on a tie. The
    built-in match and the real-simulator match (runtime/match/real.py) both choose with this."""
    field_players = [r for r in staying if r.id != keeper] or staying
    return min(field_players, key=lambda r: (half_width - abs(robots[r].y), r.id))


def _agents(setup: TeamSetup, view: WorldState, reg: Registry, fld: Field,
            specs: dict[RobotId, Any]) -> list[Agent]:
    """The team's agents; ``view`` is the world in the team's own frame (it attacks +x there)."""
    from runtime.stp.plays import assign_play

    lib = setup.library
    ids = sorted(r for r in view.robots if r.team == setup.colour)
    if setup.playbook is not None:
        from runtime.stp.playbook import playbook_agents

        pb = lib.playbooks.get(setup.playbook)
        if pb is None:
            raise MatchError(f"team {setup.colour}: no playbook `{setup.playbook}` in its files (playbooks: "
                             f"{', '.join(sorted(lib.playbooks)) or 'none'})")
        try:
            return list(playbook_agents(pb, lib, ids, reg, fld, specs))
        except ValueError as e:
            raise MatchError(f"team {setup.colour}: {e}") from None
    agents: list[Agent] = []
    free = list(ids)
    if setup.play is not None:
        play = lib.plays.get(setup.play)
        if play is None:
            raise MatchError(f"team {setup.colour}: no play `{setup.play}` in its files (plays: "
                             f"{', '.join(sorted(lib.plays)) or 'none'})")
        try:
            got = assign_play(play, {}, lib, [r for r in ids if r.id != 0], view, reg, fld)
        except ValueError as e:
            raise MatchError(f"team {setup.colour}: {e}") from None
        for a in got:
            agents.append(a)
            free.remove(a.robot)
    need = ["goalkeeper", "attacker", "defender"]
    missing = [n for n in need if n not in lib.tactics]
    if missing:
        raise MatchError(f"team {setup.colour}: its files lack the lineup's tactic(s) {', '.join(missing)} "
                         "(give tactics/ or a play)")
    distance = 1.2
    for rid in free:
        args: dict[str, m.Expr] = {}
        if rid.id == 0:
            name = "goalkeeper"
        elif rid.id == 1 and setup.play is None:
            name = "attacker"
        else:
            name, args = "defender", {"distance": m.Num(value=distance, dim=(1, 0, 0))}
            distance += 0.6
        tactic = lib.tactics[name]
        agents.append(TacticAgent(BoundTactic(tactic, rid, args, reg), ours=True))
    return agents


def _mirror(ws: WorldState) -> WorldState:
    from runtime.stp.team import mirror_world

    return mirror_world(ws)


# -- the match ------------------------------------------------------------------------------------------------
class Match:
    """Set up with :meth:`__init__`, run with :meth:`run` (or :meth:`step` frame by frame)."""

    def __init__(self, config: MatchConfig, blue: TeamSetup, yellow: TeamSetup,
                 registry: Registry | None = None) -> None:
        if blue.colour != "blue" or yellow.colour != "yellow":
            raise MatchError("the teams are blue and yellow")
        self.cfg = config
        self.fld = Field.division(config.division)
        self.reg = registry or default_registry()
        self.teams: dict[Team, TeamSetup] = {"blue": blue, "yellow": yellow}
        self.rng = np.random.default_rng(config.seed)
        if not (isinstance(config.plan, int) and config.plan >= 0):
            raise MatchError(f"a planner budget of {config.plan!r} expansions per frame: give a whole number >= 0 "
                             "(0: the tactics without search)")
        if not set(config.plan_teams) <= set(TEAMS):
            raise MatchError(f"plan_teams {config.plan_teams!r}: the teams are blue and yellow")
        limit = 11 if config.division == "A" else 6
        for t in (blue, yellow):
            if not 1 <= t.robots <= limit:
                raise MatchError(f"team {t.colour}: {t.robots} robots; division {config.division} allows 1 to {limit}")
        robots = formation("blue", blue.robots, self.fld, False, self.rng) | \
            formation("yellow", yellow.robots, self.fld, True, self.rng)
        self.world = SimWorld(self.fld, robots, BallState(0.0, 0.0))
        keepers: dict[Team, int] = {"blue": 0, "yellow": 0}
        gcfg = ControllerConfig(
            self.fld, config.division, half_seconds=config.half_seconds, half_time_seconds=config.half_time_seconds,
            first_kickoff=config.first_kickoff, keepers=keepers,
            can_place_ball={"blue": blue.can_place_ball, "yellow": yellow.can_place_ball},
            names={"blue": blue.name or "blue", "yellow": yellow.name or "yellow"})
        self.proc: Any = None
        if config.referee == "league":
            from .gcproc import GameControllerProcess, find_game_controller
            from .league import LeagueController, write_gc_config

            binary = find_game_controller()
            if binary is None:
                raise MatchError("the league's ssl-game-controller is not installed (.ci/install-game-controller "
                                 "builds it; or set SSL_GAME_CONTROLLER to its path)")
            self.proc = GameControllerProcess(binary, ci=True).start(
                setup=lambda d: write_gc_config(d, config.division, config.half_seconds))
            try:
                self.gc: BuiltinController = LeagueController(gcfg, self.proc, place_ball=self._place_ball)
            except Exception:
                self.proc.stop()
                raise
        else:
            self.gc = BuiltinController(gcfg, place_ball=self._place_ball)
        self.autoref = AutoReferee(AutoRefConfig(self.fld, config.division), keepers=keepers)
        self.trackers: dict[Team, GameStateTracker] = {
            c: GameStateTracker(c, attack_positive_x=None, division=config.division, silence_stop=None,
                                silence_halt=None) for c in TEAMS}
        self.guards: dict[Team, RefereeGuard] = {"blue": RefereeGuard("blue"), "yellow": RefereeGuard("yellow")}
        self.limits = CommandLimits()
        self._sides: bool | None = None
        self.controllers: dict[Team, Controller] = {}
        self.planners: dict[Team, Any] = {}  # LivePlanner per team with --plan N (runtime/match/planning.py)
        self._retired: list[Any] = []  # planners replaced when their team's robots changed (their counts add up)
        self.states: dict[Team, tuple[Any, ...]] = {}
        self.touching: list[RobotId] = []
        self.possession: dict[Team, int] = {"blue": 0, "yellow": 0}  # frames of the halves each team touched last
        # cards: robots a team is taking off (driving to the touch line) and robots off the field (parked
        # beside it, outside the walls, seen by nobody), by shirt number; every change as a record for the report
        self.leaving: dict[Team, set[int]] = {"blue": set(), "yellow": set()}
        self.off: dict[Team, set[int]] = {"blue": set(), "yellow": set()}
        self.substitutions: list[dict[str, Any]] = []
        self.frames = 0
        self.late_frames = 0  # frames behind the wall clock (--realtime only; the virtual clock is never late)
        self._hash = hashlib.sha256()
        self.result = MatchResult(config, self.gc, self.autoref, self.guards,
                                  teams={"blue": blue.name or (blue.play or "lineup"),
                                         "yellow": yellow.name or (yellow.play or "lineup")})
        self.keep_frames = False
        self.ref_bytes = b""

    def _place_ball(self, x: float, y: float) -> None:
        self.world.set_ball(BallState(x, y))

    def _setup_sides(self, blue_positive: bool) -> None:
        """The teams' agents for the current sides: the team attacking -x is mirrored. At a change of sides
        (half time) the robots are put in the kickoff formation of their new half, as teams do in the break."""
        if self._sides is not None:
            robots = formation("blue", self.teams["blue"].robots, self.fld, blue_positive, self.rng) | \
                formation("yellow", self.teams["yellow"].robots, self.fld, not blue_positive, self.rng)
            for rid, rs in robots.items():
                self.world.set_robot(rid, rs)
            self.world.set_ball(BallState(0.0, 0.0))
            for c in TEAMS:  # in the break a robot still being taken off is carried off; those off stay off
                for i in sorted(self.leaving[c]):
                    self.substitutions.append({"team": c, "robot": i, "t": round(self.world.state().t, 3),
                                               "change": "off"})
                self.off[c] |= self.leaving[c]
                self.leaving[c] = set()
                for i in self.off[c]:
                    self._park(RobotId(c, i))
        self._sides = blue_positive
        self.autoref.cfg.blue_on_positive_half = blue_positive
        ws = self._on_field(self.world.state())
        for c in TEAMS:
            self._build_team(c, ws, planner=c not in self.planners)

    def _build_team(self, c: Team, ws: WorldState, planner: bool = True) -> None:
        """Team ``c``'s agents for the robots it has on the field now (new sides, a robot taken off or back), and
        with ``--plan`` its planner (``planner``; a new one when its robots change: the old tree's tactic states
        belong to other robots' agents)."""
        specs = dict(self.world.robot_specs)
        view = self._view(ws, c)
        self.controllers[c] = Controller(self.fld, _agents(self.teams[c], view, self.reg, self.fld, specs),
                                         specs=specs)
        self.states[c] = self.controllers[c].initial(view, self.rng)
        if planner and self.cfg.plan > 0 and c in self.cfg.plan_teams:
            from .planning import seed_for, team_planner

            old = self.planners.get(c)
            self.planners[c] = team_planner(self.teams[c], self.fld, self.reg, specs, self.cfg.plan,
                                            seed_for(self.cfg.seed, c) + len(self.substitutions), _agents)
            if old is not None:
                self._retired.append(old)

    # -- cards: robots off the field and back --------------------------------------------------------------------
    def _park(self, rid: RobotId) -> None:
        """Put a robot taken off beside the field, beyond the walls (blue's side -y, yellow's +y), at rest."""
        f = self.fld
        side = -1.0 if rid.team == "blue" else 1.0
        self.world.set_robot(rid, RobotState(-f.half_length + 0.4 * (rid.id + 1), side * (f.wall_y + 3.0), 0.0))

    def _on_field(self, ws: WorldState) -> WorldState:
        """The world without the robots off the field (what the referees, the guards and the teams see)."""
        if not (self.off["blue"] or self.off["yellow"]):
            return ws
        robots = {rid: r for rid, r in ws.robots.items() if rid.id not in self.off[rid.team]}
        return world_state(ws.t, ws.ball, robots, ws.game)

    def _entry(self, c: Team, ws: WorldState) -> RobotState:
        """Where a robot of ``c`` comes back: on its touch line in its own half near the halfway line, clear of
        the ball (0.7 m) and of every robot (0.3 m)."""
        f = self.fld
        own = 1.0 if self.gc._defends_positive(c) else -1.0
        side = -1.0 if c == "blue" else 1.0
        y = side * (f.half_width - 0.1)
        x = own * 0.3
        for k in range(20):
            x = own * (0.3 + 0.3 * k)
            if math.hypot(x - ws.ball.x, y - ws.ball.y) >= 0.7 and all(
                    math.hypot(x - r.x, y - r.y) >= 0.3 for r in ws.robots.values()):
                break
        return RobotState(x, y, -side * math.pi / 2)

    def _substitute(self, ws: WorldState) -> None:
        """Follow each team's ``max_allowed_bots`` (its tracker's, from the referee's TeamInfo): a robot too many
        starts for the nearest touch line (the field player nearest to one; the goalkeeper stays) and is carried
        off once its centre crosses it; when the allowance is back up, a robot off comes back on at the next
        STOP, on the touch line near the halfway line (as a team's robot handler does)."""
        t = ws.t
        for c in TEAMS:
            allowed = self.trackers[c].situation.max_allowed_bots
            if allowed is None:
                continue
            keeper = self.gc.cfg.keepers.get(c, 0)
            before = (frozenset(self.leaving[c]), frozenset(self.off[c]))
            staying = [rid for rid in sorted(ws.robots) if rid.team == c and rid.id not in self.leaving[c]]
            while len(staying) > max(allowed, 1):
                pick = robot_to_take_off(staying, ws.robots, keeper, self.fld.half_width)
                staying.remove(pick)
                self.leaving[c].add(pick.id)
                self.substitutions.append({"team": c, "robot": pick.id, "t": round(t, 3), "change": "leaving"})
            while len(staying) < allowed and self.leaving[c]:  # the allowance rose again before it was off
                i = min(self.leaving[c])
                self.leaving[c].discard(i)
                staying.append(RobotId(c, i))
                self.substitutions.append({"team": c, "robot": i, "t": round(t, 3), "change": "stays"})
            for i in sorted(self.leaving[c]):
                if abs(ws.robots[RobotId(c, i)].y) >= self.fld.half_width:
                    self.leaving[c].discard(i)
                    self.off[c].add(i)
                    self._park(RobotId(c, i))
                    self.substitutions.append({"team": c, "robot": i, "t": round(t, 3), "change": "off"})
            if self.off[c] and len(staying) < allowed and self.gc.command == "STOP":
                i = min(self.off[c])
                self.off[c].discard(i)
                self.world.set_robot(RobotId(c, i), self._entry(c, ws))
                self.substitutions.append({"team": c, "robot": i, "t": round(t, 3), "change": "back"})
            if (frozenset(self.leaving[c]), frozenset(self.off[c])) != before:
                self._build_team(c, self._on_field(self.world.state()))

    def _leave_actions(self, c: Team, ws: WorldState) -> dict[RobotId, RobotAction]:
        """The robots of ``c`` being taken off drive straight for their nearest touch line at 1.2 m/s."""
        out = {}
        for i in sorted(self.leaving[c]):
            rid = RobotId(c, i)
            r = ws.robots[rid]
            out[rid] = RobotAction(vx=0.0, vy=1.2 if r.y >= 0 else -1.2, w=0.0, frame="field")
        return out

    def _mirrored(self, team: Team) -> bool:
        """Whether ``team`` attacks -x now (it sees the field rotated by 180 degrees)."""
        return (team == "blue") == bool(self._sides)

    def _view(self, ws: WorldState, team: Team) -> WorldState:
        """The world in ``team``'s frame with ``team``'s own game situation (from its tracker)."""
        sit = self.trackers[team].situation
        if self.leaving[team]:  # a robot being taken off is no longer the team's to play with
            gone = self.leaving[team]
            ws = world_state(ws.t, ws.ball, {rid: r for rid, r in ws.robots.items()
                                             if rid.team != team or rid.id not in gone}, ws.game)
        if self._mirrored(team):
            w = _mirror(ws)
            return world_state(w.t, w.ball, w.robots, sit)
        return world_state(ws.t, ws.ball, ws.robots, sit)

    def step(self) -> bool:
        """One frame; False once the match is over."""
        gc = self.gc
        if gc.finished:
            return False
        ws = self._on_field(self.world.state())
        t = ws.t
        ref = decode_referee(self.ref_bytes) if self.ref_bytes else gc.referee_state(t)
        events = self.autoref.observe(ws, ref, touches=self.touching)
        last = self.autoref.last_touch
        if last is not None and gc.stage in ("NORMAL_FIRST_HALF", "NORMAL_SECOND_HALF"):
            self.possession[last.team] += 1
        gc.step(ws, events)
        if gc.blue_on_positive_half != self._sides:
            self._setup_sides(gc.blue_on_positive_half)
        self.ref_bytes = gc.referee(t)
        ref = decode_referee(self.ref_bytes)
        # each team's tracker reads the referee message; the team attacking +x's situation is the world's
        front: Team = "yellow" if gc.blue_on_positive_half else "blue"
        ball = self.world.ball_state()
        for c, tr in self.trackers.items():
            tr.referee(ref, t)  # type: ignore[arg-type]
            s = 1.0 if tr.attack_positive_x else -1.0
            sit = tr.update(t, (s * ball.x, s * ball.y))
            if c == front:
                self.world.set_game(sit)
            self.guards[c].update(sit)  # the team's own situation: its restarts, ball in play, the grace clock
        self._substitute(self._on_field(self.world.state()))
        ws = self._on_field(self.world.state())
        guarded: dict[RobotId, RobotAction] = {}
        for c in TEAMS:
            view = self._view(ws, c)
            planner = self.planners.get(c)
            if planner is not None:  # the plan's step when the world is where it expects, else the tactics
                actions = planner(view)
            else:
                actions, self.states[c], _busy, _sw = self.controllers[c].act(view, self.states[c], self.rng)
            if self._mirrored(c):
                actions = {rid: (a._replace(vx=-a.vx, vy=-a.vy) if a.frame == "field" else a)
                           for rid, a in actions.items()}
            if self.leaving[c]:
                actions = {**actions, **self._leave_actions(c, ws)}
            planned = build_commands(actions, ws, c, self.limits)
            cmds = self.guards[c].apply(planned, ws)
            for cmd in cmds:
                guarded[RobotId(c, cmd.id)] = cmd.to_action()
            if planner is not None:  # what went out: the search goes on from the step really sent
                changed = {RobotId(c, g.id): g.to_action() for g, p in zip(cmds, planned, strict=True)
                           if g != p and g.id not in self.leaving[c]}
                if changed:
                    planner.commit(False, actions=changed)
                else:
                    planner.commit(True)
        contacts = self.world.step(guarded, self.cfg.dt)
        touching = {c.b if c.a == "ball" else c.a for c in contacts if "ball" in (c.a, c.b)}
        after = self._on_field(self.world.state())
        self.touching = sorted({rid for rid in after.robots if str(rid) in touching or after.robots[rid].has_ball})
        self.frames += 1
        self._digest(after)
        if self.keep_frames:
            self.result.frames_kept.append(Frame(
                after.t, (after.ball.x, after.ball.y, after.ball.z),
                {str(r): (s.x, s.y, s.theta) for r, s in after.robots.items()}, self._label(), gc.stage,
                (gc.score["blue"], gc.score["yellow"])))
        return not gc.finished

    def _label(self) -> str:
        """The game state in words for the animation: ``free_kick blue``, ``running``, ``stop``, ..."""
        gc = self.gc
        name = gc.state_name()
        team = "blue" if gc.command.endswith("_BLUE") else "yellow" if gc.command.endswith("_YELLOW") else None
        if team is None and name in ("kickoff", "penalty") and gc.restarts and gc.restarts[-1].team:
            team = gc.restarts[-1].team
        return f"{name} {team}" if team and name != "running" else name

    def _digest(self, ws: WorldState) -> None:
        vals = [ws.t, ws.ball.x, ws.ball.y, ws.ball.z]
        for rid in sorted(ws.robots):
            r = ws.robots[rid]
            vals += [r.x, r.y, r.theta]
        self._hash.update(struct.pack(f"<{len(vals)}d", *vals))

    def run(self, progress: Callable[[Match], None] | None = None, every: int = 60) -> MatchResult:
        """Play to the end (or until KeyboardInterrupt: the result so far, marked interrupted)."""
        try:
            while self.step():
                if progress is not None and self.frames % every == 0:
                    progress(self)
        except KeyboardInterrupt:
            self.result.interrupted = True
        return self.finish()

    def close(self) -> None:
        """Stop the league's controller when one was started (the built-in one needs nothing)."""
        if self.proc is not None:
            close = getattr(self.gc, "close", None)
            if close is not None:
                close()
            self.proc.stop()
            self.proc = None

    def finish(self) -> MatchResult:
        self.close()
        r = self.result
        r.frames = self.frames
        r.late_frames = self.late_frames
        r.possession_frames = dict(self.possession)
        r.substitutions = self.substitutions
        r.simulated_seconds = self.world.state().t
        r.digest = self._hash.hexdigest()[:16]
        if self.cfg.plan > 0:
            from .planning import planner_stats

            r.planner = {"expansions": self.cfg.plan, "goal": "ball_in(opponent_goal)",
                         "teams": sorted(self.planners),
                         **{c: planner_stats([p, *(q for q in self._retired if q.swap == p.swap)])
                            for c, p in sorted(self.planners.items())}}
        return r

    def status_line(self) -> str:
        gc = self.gc
        t = self.world.state().t
        half = "1st" if gc.stage.startswith("NORMAL_FIRST") else "2nd" if "SECOND" in gc.stage else gc.stage.lower()
        left = max(0.0, gc.cfg.half_seconds - gc.stage_elapsed)
        fouls = {c: sum(gc.fouls[c].values()) for c in ("blue", "yellow")}
        return (f"{half} {int(left // 60)}:{int(left % 60):02d} left  blue {gc.score['blue']} - "
                f"{gc.score['yellow']} yellow  {gc.command:<20} fouls {fouls['blue']}/{fouls['yellow']}  "
                f"sim {t:7.1f} s")


def load_team(colour: Team, paths: list[str], play: str | None, robots: int, name: str = "",
              playbook: str | None = None) -> TeamSetup:
    """A team from tactic files or folders (compile errors raise ``CompileError``). Without a play or playbook
    named, the files' playbook ``standard`` when they have one, else the lineup."""
    from tactic_dsl.compiler import CompileError, compile_paths

    res = compile_paths([Path(p) for p in paths])
    if res.diagnostics.errors:
        raise CompileError(res.diagnostics, res.sources)
    lib = res.library
    if playbook is None and play is None and DEFAULT_PLAYBOOK in lib.playbooks:
        playbook = DEFAULT_PLAYBOOK
    label = name or (f"playbook {playbook}" if playbook else f"play {play}" if play else "lineup")
    return TeamSetup(colour, lib, play=play, playbook=playbook, robots=robots, name=label,
                     can_place_ball=playbook is not None and _places_ball(lib, playbook))


def _places_ball(lib: m.Library, playbook: str) -> bool:
    """Whether the playbook has an entry for our own ball placement (then the team says it can place the ball):
    an entry whose condition names ``our_ball_placement`` or the state ``ball_placement_us``."""
    pb = lib.playbooks[playbook]
    return any(not e.otherwise and ("our_ball_placement" in e.text or "ball_placement_us" in e.text)
               for e in pb.entries)


def event_summary(events: list[GameEvent]) -> dict[str, int]:
    out: dict[str, int] = {}
    for e in events:
        out[e.kind] = out.get(e.kind, 0) + 1
    return dict(sorted(out.items()))
