"""A match against a real simulator (``tactic match --vision URL --radio URL``), refereed by a game controller.

Three parts run in one process, each with the simulator's vision (one socket, every datagram handed to each):

* **two teams**, one thread per colour, each running the loop of ``tactic run`` (``runtime.radio.run_loop``:
  its own vision tracker that turns the field so that the team attacks +x, its game-state tracker reading the
  referee, its ``RefereeGuard``, its transport to the simulator's port for that colour); the team's tactics
  (its playbook, a play, or the lineup of :func:`runtime.match.match.TeamSetup`) act every frame;
* **the referee** in the main thread: our auto-referee (``runtime.match.autoref``) reads vision in SSL-Vision
  coordinates, its game events go to the game controller, and the controller's ``Referee`` message is handed
  to both teams (and, with ``--gc builtin``, published on UDP);
* **the game controller**: the league's ssl-game-controller started here (``--gc auto``: on loopback, its clock
  on the CI connection following the simulator's capture time, so a simulator slower than real time still
  plays whole halves; it also publishes its messages on the referee address), one already running
  (``--gc HOST:PORT``: its auto-referee port; its messages are read from ``--referee``; a human at its UI
  starts the game and the halves), or the project's built-in one (``--gc builtin``).

The report is the built-in match's (runtime.match.match.MatchResult) from the controller's commands, with the
teams' guard corrections and loop counters, and every ball-out and goal with its time and place (so that an
independent vision listener, benchmarks/match_vision_check.py, can be compared with it).
"""

from __future__ import annotations

import collections
import hashlib
import math
import socket
import struct
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from runtime.game.state import GameStateTracker
from runtime.radio.loop import LoopReport, run_loop
from runtime.radio.referee import RefereeGuard, RefereeState, decode_referee
from runtime.radio.udp import UdpAddress, drain, parse_udp_url, receiver_socket
from runtime.radio.vision import VISION_DEFAULT_GROUP, VISION_DEFAULT_PORT, VisionSource, VisionTracker
from runtime.stp.registry import default_registry
from runtime.stp.team import Controller
from runtime.world.field import Field
from runtime.world.types import RobotAction, RobotId, RobotState, Team, WorldState, world_state

from .autoref import AutoRefConfig, AutoReferee, Command
from .controller import BuiltinController, ControllerConfig, _team_of
from .events import GameEvent
from .league import LeagueController
from .match import MatchConfig, MatchError, MatchResult, TeamSetup, _agents, robot_to_take_off

TEAMS: tuple[Team, Team] = ("blue", "yellow")
REFEREE_GROUP, REFEREE_PORT = "224.5.23.1", 10003
# a team's frame may take this long before the loop sends stops instead (tactic run's 1/60 s is for its planner,
# which follows a plan; here two teams of reactive tactics share the interpreter with the referee)
TEAM_FRAME_BUDGET = 0.05


class RealMatchError(RuntimeError):
    """The simulator or a game controller cannot be reached or does not behave; says what to check."""


# -- vision: one socket, every datagram to each subscriber ---------------------------------------------------
class _Subscription:
    """A receiver for ``VisionSource``: what the fan-out received since the last :meth:`poll`."""

    def __init__(self, limit: int = 2000) -> None:
        self._q: collections.deque[bytes] = collections.deque(maxlen=limit)
        self._cv = threading.Condition()

    def put(self, data: list[bytes]) -> None:
        with self._cv:
            self._q.extend(data)
            self._cv.notify_all()

    def poll(self) -> list[bytes]:
        with self._cv:
            out = list(self._q)
            self._q.clear()
        return out

    def wait(self, timeout: float) -> None:
        with self._cv:
            if not self._q:
                self._cv.wait(max(0.0, timeout))

    def close(self) -> None:
        pass


class VisionFanout:
    """Receives the simulator's vision on one socket (multicast or unicast) in its own thread and hands every
    datagram to each subscriber (the two teams, the referee, the recorder): a unicast port has one reader."""

    def __init__(self, address: UdpAddress | str) -> None:
        self.address = address if isinstance(address, UdpAddress) else \
            parse_udp_url(address, VISION_DEFAULT_GROUP, VISION_DEFAULT_PORT)
        self._sock = receiver_socket(self.address)
        self._subs: list[_Subscription] = []
        self._taps: list[Callable[[list[bytes]], None]] = []
        self._stop = threading.Event()
        self.datagrams = 0
        self._thread = threading.Thread(target=self._run, name="vision-fanout", daemon=True)

    def subscribe(self) -> _Subscription:
        s = _Subscription()
        self._subs.append(s)
        return s

    def tap(self, fn: Callable[[list[bytes]], None]) -> None:
        """``fn(datagrams)`` in the receiving thread (the recorder)."""
        self._taps.append(fn)

    def start(self) -> VisionFanout:
        self._thread.start()
        return self

    def _run(self) -> None:
        import select

        while not self._stop.is_set():
            try:
                ready, _, _ = select.select([self._sock], [], [], 0.05)
            except (OSError, ValueError):
                return
            if not ready:
                continue
            data = drain(self._sock)
            if not data:
                continue
            self.datagrams += len(data)
            for s in self._subs:
                s.put(data)
            for fn in self._taps:
                fn(data)

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(1.0)
        self._sock.close()


# -- the referee message to the teams -------------------------------------------------------------------------
class RefereeHub:
    """The newest ``Referee`` datagram of the match's game controller, for each team's loop (``referee=``)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._data: bytes | None = None
        self._n = 0

    def publish(self, data: bytes) -> None:
        with self._lock:
            if data != self._data:
                self._data = data
                self._n += 1

    def latest(self) -> tuple[int, bytes | None]:
        with self._lock:
            return self._n, self._data

    def subscriber(self) -> HubReferee:
        return HubReferee(self)


class HubReferee:
    """A team's referee receiver: :meth:`poll` gives the state in force (as ``RefereeReceiver.poll``)."""

    def __init__(self, hub: RefereeHub) -> None:
        self.hub = hub
        self.heard = 0
        self.state: RefereeState | None = None
        self._seen = 0

    def poll(self) -> RefereeState | None:
        n, data = self.hub.latest()
        if n != self._seen and data is not None:
            self._seen = n
            self.state = decode_referee(data)
            self.heard += 1
        return self.state

    def status(self) -> str:
        return f"referee {self.heard} messages from the match's game controller"


# -- a team ---------------------------------------------------------------------------------------------------
class TeamController:
    """The loop's controller for one team: its tactics' actions in the team's own frame (it attacks +x).

    The agents are made on the first world (the team's robots vision shows then, at most the division's
    number); a robot vision lost for a while keeps its last state, so that its tactic goes on.

    Cards: the team keeps at most its ``max_allowed_bots`` (the referee's TeamInfo, in its game situation) on
    the field. A robot too many (chosen as the built-in match does: :func:`runtime.match.match.robot_to_take_off`)
    leaves its tactics and drives over the nearest touch line into the field margin within 1 m of the halfway
    line, where the rules let the robot handler take it out (the ball 0.5 m away or more): ``handler(rid,
    None)`` (the simulator turns it off); when the allowance rises again, at the next STOP the handler puts it in
    on the team's touch line near the halfway line (``handler(rid, (x, y, theta))``, team frame) and it rejoins
    the tactics. Without a handler (a radio that is no simulator) the robot waits in the margin, stopped. Every
    change is a record in :attr:`substitutions` (the built-in match's ``substitutions``)."""

    LEAVE_SPEED = 1.2  # m/s, within STOP's 1.5 m/s
    SUBSTITUTION_X = 1.0  # m: the substitution area reaches this far from the halfway line (the rules)

    def __init__(self, setup: TeamSetup, field_of: Callable[[], Field], seed: int, max_robots: int,
                 handler: Callable[[RobotId, tuple[float, float, float] | None], bool] | None = None,
                 clock: Callable[[], float | None] | None = None) -> None:
        self.setup = setup
        self.field_of = field_of
        self.rng = np.random.default_rng(seed)
        self.max_robots = max_robots
        self.reg = default_registry()
        self.ctl: Controller | None = None
        self.state: tuple[Any, ...] = ()
        self.ids: list[RobotId] = []
        self._last: dict[RobotId, Any] = {}
        self.frames = 0
        self.leaving: set[int] = set()  # shirt numbers driving off the field
        self.off: set[int] = set()  # shirt numbers parked beyond the touch line
        self.substitutions: list[dict[str, Any]] = []
        self.handler = handler
        self.clock = clock  # the report's time (the referee's vision seconds); None: the world's t

    def _playing(self) -> list[RobotId]:
        return [r for r in self.ids if r.id not in self.leaving and r.id not in self.off]

    def _view(self, world: WorldState) -> WorldState:
        """The world with the opponents and the robots playing for the team (a lost one at its last state)."""
        colour = self.setup.colour
        playing = self._playing()
        robots = {r: s for r, s in world.robots.items() if r.team != colour or r in playing}
        for rid in playing:
            if rid in robots:
                self._last[rid] = robots[rid]
            elif rid in self._last:
                robots[rid] = self._last[rid]
        return world_state(world.t, world.ball, robots, world.game)

    def _build(self, world: WorldState) -> None:
        """The team's agents for the robots playing now (the first world, a robot taken off or back)."""
        fld = self.field_of()
        view = self._view(world)
        self.ctl = Controller(fld, _agents(self.setup, view, self.reg, fld, {}), specs={})
        self.state = self.ctl.initial(view, self.rng)

    def _note(self, rid: RobotId, t: float, change: str) -> None:
        now = self.clock() if self.clock is not None else None
        t = t if now is None else now  # the team's world t is paused in HALT and counts from its own first frame
        self.substitutions.append({"team": self.setup.colour, "robot": rid.id, "t": round(t, 3), "change": change})

    def _substitute(self, world: WorldState) -> bool:
        """Follow ``max_allowed_bots``; True when the robots playing changed (the agents must be rebuilt)."""
        allowed = world.game.max_allowed_bots
        if allowed is None:
            return False
        fld = self.field_of()
        before = (frozenset(self.leaving), frozenset(self.off))
        staying = self._playing()
        positions = {r: world.robots.get(r, self._last.get(r)) for r in self.ids}
        seen = [r for r in staying if positions[r] is not None]
        while len(staying) > max(allowed, 1) and seen:
            keeper = world.game.our_goalkeeper if world.game.our_goalkeeper is not None else 0
            pick = robot_to_take_off(seen, positions, keeper, fld.half_width)  # type: ignore[arg-type]
            staying.remove(pick)
            seen.remove(pick)
            self.leaving.add(pick.id)
            self._note(pick, world.t, "leaving")
        while len(staying) < allowed and self.leaving:  # the allowance rose again before it was off
            rid = RobotId(self.setup.colour, min(self.leaving))
            self.leaving.discard(rid.id)
            staying.append(rid)
            self._note(rid, world.t, "stays")
        for i in sorted(self.leaving):  # in the substitution area: the robot handler takes it out
            rid = RobotId(self.setup.colour, i)
            r = world.robots.get(rid)
            if r is not None and abs(r.y) >= fld.half_width + 0.05 and abs(r.x) <= self.SUBSTITUTION_X \
                    and math.hypot(r.x - world.ball.x, r.y - world.ball.y) >= 0.5 \
                    and self.handler is not None and self.handler(rid, None):
                self.leaving.discard(i)
                self.off.add(i)
                self._note(rid, world.t, "off")
        if self.off and len(staying) < allowed and world.game.command == "STOP" and self.handler is not None:
            rid = RobotId(self.setup.colour, min(self.off))
            pose = self._entry(world)
            if self.handler(rid, pose):
                self.off.discard(rid.id)
                self._last[rid] = RobotState(*pose)  # until vision shows it
                self._note(rid, world.t, "back")
        return (frozenset(self.leaving), frozenset(self.off)) != before

    def _entry(self, world: WorldState) -> tuple[float, float, float]:
        """Where a robot comes back (team frame): on the -y touch line in the team's own half near the halfway
        line, clear of the ball (0.7 m) and of every robot (0.3 m), facing the field (as the built-in match)."""
        fld = self.field_of()
        y = -(fld.half_width - 0.1)
        x = -0.3
        for k in range(4):
            x = -(0.3 + 0.2 * k)
            if math.hypot(x - world.ball.x, y - world.ball.y) >= 0.7 and all(
                    math.hypot(x - r.x, y - r.y) >= 0.3 for r in world.robots.values()):
                break
        return (x, y, math.pi / 2)

    def _off_actions(self, world: WorldState) -> dict[RobotId, RobotAction]:
        """A robot being taken off drives for the nearest touch line within 0.5 m of the halfway line, into the
        middle of the field margin, and waits there stopped for the robot handler."""
        fld = self.field_of()
        out: dict[RobotId, RobotAction] = {}
        for i in sorted(self.off):  # turned off in the simulator; stopped should vision still show it
            rid = RobotId(self.setup.colour, i)
            if rid in world.robots:
                out[rid] = RobotAction(0.0, 0.0, 0.0)
        for i in sorted(self.leaving):
            rid = RobotId(self.setup.colour, i)
            r = world.robots.get(rid)
            if r is None:
                continue
            side = 1.0 if r.y >= 0 else -1.0
            tx = max(-0.5, min(0.5, r.x))
            ty = side * (fld.half_width + 0.5 * fld.margin_touch)
            dx, dy = tx - r.x, ty - r.y
            d = math.hypot(dx, dy)
            v = min(self.LEAVE_SPEED, 2.0 * d) / d if d > 1e-9 else 0.0
            out[rid] = RobotAction(vx=v * dx, vy=v * dy, w=0.0, frame="field")
        return out

    def __call__(self, world: WorldState) -> Mapping[RobotId, RobotAction]:
        colour = self.setup.colour
        if self.ctl is None:
            ours = sorted(r for r in world.robots if r.team == colour)
            if not ours:
                return {}
            self.ids = ours[:min(self.max_robots, self.setup.robots)]
            self._substitute(world)
            self._build(world)
        elif self._substitute(world):
            self._build(world)
        assert self.ctl is not None
        view = self._view(world)
        actions, self.state, _busy, _sw = self.ctl.act(view, self.state, self.rng)
        self.frames += 1
        out = {rid: a for rid, a in actions.items() if rid in world.robots}
        out.update(self._off_actions(world))
        return out


@dataclass
class TeamRun:
    """One colour's thread: its vision source, controller, transport and guard, and its loop's report."""

    colour: Team
    source: VisionSource
    controller: TeamController
    transport: Any
    referee: HubReferee
    guard: RefereeGuard
    game: GameStateTracker
    stop: threading.Event
    vision_timeout: float = 0.07
    report: LoopReport | None = None
    error: BaseException | None = None
    thread: threading.Thread | None = None

    def start(self) -> None:
        self.thread = threading.Thread(target=self._run, name=f"team-{self.colour}", daemon=True)
        self.thread.start()

    def _run(self) -> None:
        try:
            self.report = run_loop(self.source, self.controller, self.transport, team=self.colour,
                                   referee=self.referee, guard=self.guard, game=self.game,
                                   budget=TEAM_FRAME_BUDGET, install_signal_handlers=False, stop_event=self.stop,
                                   status=False, pace=self.source, vision_lost_after=None,
                                   max_consecutive_errors=None, vision_timeout=self.vision_timeout)
        except BaseException as e:  # the referee thread ends the match and says it
            self.error = e

    def join(self, timeout: float = 3.0) -> None:
        if self.thread is not None:
            self.thread.join(timeout)


# -- the game controllers -------------------------------------------------------------------------------------
def parse_host_port(text: str, default_port: int) -> tuple[str, int]:
    """``HOST:PORT`` or ``HOST`` -> (host, port); ValueError saying what is expected."""
    host, sep, port = text.rpartition(":")
    if not sep:
        host, port = text, str(default_port)
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"--gc `{text}`: give the game controller's auto-referee address as HOST:PORT "
                         f"(e.g. 127.0.0.1:{default_port}), or `auto` / `builtin`")
    return host, int(port)


def _ref_url_address(url: str | None) -> UdpAddress:
    return parse_udp_url(url or f"udp://{REFEREE_GROUP}:{REFEREE_PORT}", REFEREE_GROUP, REFEREE_PORT)


class ExternalController(BuiltinController):
    """A game controller already running (``--gc HOST:PORT``): our events go to its auto-referee port, its
    ``Referee`` messages come from the referee address; the bookkeeping (restarts, placements, time per state)
    follows its commands as :class:`runtime.match.league.LeagueController`'s does. Its human operator starts
    the game and the halves; the match ends when it reaches POST_GAME (or on Ctrl-C)."""

    def __init__(self, config: ControllerConfig, host: str, port: int, referee_url: str | None) -> None:
        from .rcon import AutoRefClient

        super().__init__(config)
        self._league = LeagueController.__new__(LeagueController)  # its _follow bookkeeping, on our state
        self.autoref_client = AutoRefClient(host, port, identifier="tactic-dsl")
        try:
            self.autoref_client.register()
            self._sock = receiver_socket(_ref_url_address(referee_url))
        except BaseException:
            self.autoref_client.close()
            raise
        from runtime.radio.referee import RefereeReceiver

        self._rx = RefereeReceiver(_ref_url_address(referee_url), sock=self._sock)
        self._bytes = b""
        self.ref = RefereeState("HALT")
        self.counter = -1  # none followed yet: the controller's first HALT (counter 0) is no new command
        self.history: list[tuple[float, str, str | None]] = []
        self._placed_at: int | None = None
        self._stage_started = 0.0
        self.rejected = self.autoref_client.rejected

    def referee(self, t: float) -> bytes:
        return self._bytes

    def step(self, ws: WorldState, events: Any = ()) -> None:
        dt = self._clock_to(ws.t)
        LeagueController._note_events(self, events)  # type: ignore[arg-type]
        if self.stage in ("NORMAL_FIRST_HALF", "NORMAL_SECOND_HALF") and self.command != "HALT":
            self.stage_elapsed += dt
        newest: bytes | None = None
        for d in drain(self._sock):
            if self._rx.feed(d) is not None:
                newest = d
        if newest is None:
            return
        self._bytes = newest
        LeagueController._follow(self, decode_referee(newest), ws, ws.t)  # type: ignore[arg-type]
        self._watch_restart(ws, ws.t)

    def _referee_placement(self, ws: WorldState, t: float) -> None:
        """The human at the controller places the ball."""

    def close(self) -> None:
        self.autoref_client.close()
        self._sock.close()


class SimLeagueController(LeagueController):
    """The league's controller against a simulator (``--gc auto`` with ``--vision``)."""

    def _referee_placement(self, ws: WorldState, t: float) -> None:
        """The referee's own placement only for a team that cannot place, or in a STOP whose next restart needs
        the ball elsewhere (a penalty, a placement that failed): after ``referee_placement_time`` the ball is
        teleported there (in the built-in world LeagueController places it after 2 s for any team)."""
        pos = self.designated
        if pos is None or self._placed_at is not None or self.place_ball is None:
            return
        if self.command.startswith("BALL_PLACEMENT"):
            team = _team_of(self.command)
            if team is not None and self.cfg.can_place_ball.get(team, False):
                return  # the team places it (the controller judges it, and gives up after its own time)
        elif not (self.command == "STOP" and self.next_command):
            return
        if t - self.command_t >= self.cfg.referee_placement_time:
            b = ws.ball
            if math.hypot(b.x - pos[0], b.y - pos[1]) > 0.1:
                self.place_ball(pos[0], pos[1])
            self._placed_at = self.counter


# -- the match ------------------------------------------------------------------------------------------------
@dataclass
class RealConfig:
    vision: str
    radio: str
    gc: str = "auto"  # auto | builtin | HOST:PORT
    referee: str | None = None  # where the controller publishes (auto, builtin) / where we read it (HOST:PORT)
    division: str | None = None  # None: from vision's field (12 m long or more: A)
    half_seconds: float = 300.0
    half_time_seconds: float = 5.0
    seed: int = 0
    wait_vision: float = 5.0
    referee_placement_time: float = 3.0
    halves: int = 2  # 1: the match ends at half time
    vision_timeout: float = 0.07  # a team's robots stop when its vision is older (tactic run's --vision-timeout)
    vision_lost: float = 10.0  # s without a new vision frame: the simulator died, the match ends (exit 3)


class RealMatch:
    """See the module docstring: :meth:`open` connects everything, :meth:`step` is one referee frame."""

    def __init__(self, cfg: RealConfig, blue: TeamSetup, yellow: TeamSetup,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.cfg = cfg
        self.teams_setup: dict[Team, TeamSetup] = {"blue": blue, "yellow": yellow}
        self.clock = clock
        self.fanout: VisionFanout | None = None
        self.proc: Any = None
        self.gc: BuiltinController | None = None
        self.runs: dict[Team, TeamRun] = {}
        self.hub = RefereeHub()
        self.stop = threading.Event()
        self.frames = 0
        self.late_frames = 0
        self.ref_bytes = b""
        self._last_t: float | None = None
        self._last_frame_at = math.inf  # the clock at the referee's last new vision frame (set by open)
        self._hash = hashlib.sha256()
        self._publisher: socket.socket | None = None
        self._pub_addr: tuple[str, int] | None = None
        self._place_sock: socket.socket | None = None
        self.ball_events: list[dict[str, Any]] = []
        self.fld: Field = Field.division("A")
        self.division = "A"
        self.recorder: Any = None
        self.world: WorldState | None = None
        self.transports: list[Any] = []

    # -- set-up -------------------------------------------------------------------------------------------
    def open(self, open_transport: Callable[[str, Team], Any]) -> None:
        """Listen to vision, wait for the field, start the game controller, then both teams."""
        cfg = self.cfg
        self.fanout = VisionFanout(cfg.vision).start()
        self.ref_source = VisionSource(VisionTracker("blue", attack_positive_x=True),
                                       receiver=self.fanout.subscribe())  # type: ignore[arg-type]
        t0 = self.clock()
        ws = None
        while self.clock() - t0 < cfg.wait_vision:
            self.ref_source.wait(0.05)
            ws = self.ref_source.poll(self.clock())
            if ws is not None and self.ref_source.tracker.geometry_received:
                break
        if ws is None:
            raise RealMatchError(f"no vision on {cfg.vision} within {cfg.wait_vision:g} s: is the simulator "
                                 "running and publishing there? (grSim: udp://224.5.23.2:10020)")
        tracker = self.ref_source.tracker
        self.fld = tracker.field if tracker.geometry_received else Field.division("B" if cfg.division == "B" else "A")
        div = cfg.division or ("A" if self.fld.length >= 10.0 else "B")
        if div not in ("A", "B"):
            raise MatchError(f"division must be A or B, not {div}")
        self.division = div
        limit = 11 if div == "A" else 6
        keepers: dict[Team, int] = {"blue": 0, "yellow": 0}
        gcfg = ControllerConfig(self.fld, div, half_seconds=cfg.half_seconds,  # type: ignore[arg-type]
                                half_time_seconds=cfg.half_time_seconds, keepers=keepers,
                                referee_placement_time=cfg.referee_placement_time,
                                can_place_ball={c: self.teams_setup[c].can_place_ball for c in TEAMS},
                                names={c: self.teams_setup[c].name or c for c in TEAMS})
        self._radio_kind, self._radio_host, self._radio_port = _radio_place_target(cfg.radio)
        self.gc = self._open_gc(gcfg)
        self.autoref = AutoReferee(AutoRefConfig(self.fld, div), keepers=keepers)  # type: ignore[arg-type]
        try:
            for c in TEAMS:
                tr = VisionTracker(c, attack_positive_x=None, field=self.fld)
                src = VisionSource(tracker=tr, receiver=self.fanout.subscribe())  # type: ignore[arg-type]
                transport = open_transport(cfg.radio, c)
                self.transports.append(transport)
                setup = self.teams_setup[c]
                ctl = TeamController(setup, _field_of(tr), cfg.seed * 2 + (c == "yellow"), limit,
                                     handler=self._robot_handler(tr), clock=self._vision_clock(tr))
                self.runs[c] = TeamRun(c, src, ctl, transport, self.hub.subscriber(), RefereeGuard(c),
                                       GameStateTracker(c, attack_positive_x=None, division=div,  # type: ignore[arg-type]
                                                        silence_stop=1.0), self.stop, cfg.vision_timeout)
        except BaseException:
            self.close()
            raise
        self.result = MatchResult(MatchConfig(division=div, half_seconds=cfg.half_seconds,  # type: ignore[arg-type]
                                              half_time_seconds=cfg.half_time_seconds, seed=cfg.seed,
                                              referee="league" if cfg.gc != "builtin" else "builtin"),
                                  self.gc, self.autoref, {c: r.guard for c, r in self.runs.items()},
                                  teams={c: self.teams_setup[c].name or c for c in TEAMS})
        for r in self.runs.values():
            r.start()
        self._last_frame_at = self.clock()

    def _open_gc(self, gcfg: ControllerConfig) -> BuiltinController:
        cfg = self.cfg
        if cfg.gc == "builtin":
            addr = _ref_url_address(cfg.referee)
            self._publisher = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            self._publisher.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
            self._pub_addr = (addr.host, addr.port)
            return BuiltinController(gcfg, place_ball=self._place_ball)
        if cfg.gc == "auto":
            from .gcproc import GameControllerProcess, find_game_controller
            from .league import write_gc_config

            binary = find_game_controller()
            if binary is None:
                raise RealMatchError("the league's ssl-game-controller is not installed (.ci/install-game-controller "
                                     "builds it; or set SSL_GAME_CONTROLLER to its path), or use --gc HOST:PORT for "
                                     "one already running, or --gc builtin")
            addr = _ref_url_address(cfg.referee)
            self.proc = GameControllerProcess(binary, ci=True, publish=f"{addr.host}:{addr.port}").start(
                setup=lambda d: write_gc_config(d, self.division, cfg.half_seconds))
            try:
                return SimLeagueController(gcfg, self.proc, place_ball=self._place_ball)
            except BaseException:
                self.proc.stop()
                self.proc = None
                raise
        host, port = parse_host_port(cfg.gc, 10007)
        return ExternalController(gcfg, host, port, cfg.referee)

    def _place_ball(self, x: float, y: float) -> None:
        """The referee puts the ball on (x, y) (SSL-Vision metres): a teleport in the simulator."""
        from runtime.radio.place import Placement, encode_grsim_replacement, encode_simulator_teleport

        if self._radio_kind is None:
            return
        if self._place_sock is None:
            self._place_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        p = Placement({}, (x, y), ())
        data = encode_grsim_replacement(p) if self._radio_kind == "grsim" else encode_simulator_teleport(p)
        for _ in range(3):  # UDP: said three times
            try:
                self._place_sock.sendto(data, (self._radio_host, self._radio_port))
            except OSError:
                pass

    def _vision_clock(self, tracker: VisionTracker) -> Callable[[], float | None]:
        """The newest capture ``tracker`` used, in the referee's vision seconds (the report's ``t``)."""
        ref = self.ref_source.tracker

        def now() -> float | None:
            last, t0 = getattr(tracker, "_t_last", None), getattr(ref, "_t0", None)
            return None if last is None or t0 is None else last - t0

        return now

    def _robot_handler(self, tracker: VisionTracker) -> Callable[[RobotId, tuple[float, float, float] | None], bool]:
        """The robot handler of a team (its frame: ``tracker``'s): takes a robot out of the simulator (grSim
        ``turnon: false`` / SSL simulation ``present: false``, parked far outside) or puts it in at a pose;
        False when the radio is no simulator (nobody can take it out)."""
        from runtime.radio.place import off_field_spot
        from runtime.radio.proto import grSim_Packet_pb2, ssl_gc_common_pb2, ssl_simulation_control_pb2

        def handle(rid: RobotId, pose: tuple[float, float, float] | None) -> bool:
            if self._radio_kind is None:
                return False
            if pose is None:
                (x, y), th, on = off_field_spot(rid), 0.0, False
            else:
                s = 1.0 if tracker.attack_positive_x else -1.0  # team frame -> SSL-Vision's
                x, y, th, on = s * pose[0], s * pose[1], pose[2] + (0.0 if s > 0 else math.pi), True
            if self._radio_kind == "grsim":
                pkt = grSim_Packet_pb2.grSim_Packet()
                pkt.replacement.robots.add(x=x, y=y, dir=math.degrees(th), id=rid.id,
                                           yellowteam=rid.team == "yellow", turnon=on)
                data = pkt.SerializeToString()
            else:
                cmd = ssl_simulation_control_pb2.SimulatorCommand()
                t = cmd.control.teleport_robot.add(x=x, y=y, orientation=th, v_x=0.0, v_y=0.0, v_angular=0.0,
                                                   present=on)
                t.id.id = rid.id
                t.id.team = ssl_gc_common_pb2.Team.Value("YELLOW" if rid.team == "yellow" else "BLUE")
                data = cmd.SerializeToString()
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
                for _ in range(3):  # UDP: said three times
                    try:
                        sock.sendto(data, (self._radio_host, self._radio_port))
                    except OSError:
                        pass
            return True

        return handle

    # -- running ------------------------------------------------------------------------------------------
    def team_error(self) -> str | None:
        for c, r in self.runs.items():
            if r.error is not None:
                return f"team {c}: {type(r.error).__name__}: {r.error}"
            if r.thread is not None and not r.thread.is_alive() and not self.stop.is_set():
                why = r.report.reason if r.report is not None else "?"
                return f"team {c}: its loop ended ({why}; last error: {r.report.last_error if r.report else None})"
        return None

    def step(self) -> bool:
        """Wait for the next vision frame and referee it; False once the match is over."""
        gc = self.gc
        assert gc is not None
        if gc.finished:
            return False
        err = self.team_error()
        if err is not None:
            raise RealMatchError(err)
        self.ref_source.wait(0.1)
        now = self.clock()
        ws = self.ref_source.poll(now)
        if ws is None or (self._last_t is not None and ws.t <= self._last_t):
            if now - self._last_frame_at > self.cfg.vision_lost:
                raise RealMatchError(f"vision stopped: no new frame on {self.cfg.vision} for "
                                     f"{self.cfg.vision_lost:g} s (did the simulator die?)")
            return True
        self._last_frame_at = now
        if self._last_t is not None and ws.t - self._last_t > 0.1:
            self.late_frames += 1  # the referee missed more than a few simulator frames
        self._last_t = ws.t
        self.world = ws
        ref = decode_referee(self.ref_bytes) if self.ref_bytes else Command("HALT")
        events: list[GameEvent] = []
        if ws.game.ball_seen:
            events = self.autoref.observe(ws, ref)  # type: ignore[arg-type]
        for ev in events:
            if ev.kind in ("POSSIBLE_GOAL", "BALL_LEFT_FIELD_TOUCH_LINE", "BALL_LEFT_FIELD_GOAL_LINE"):
                t0 = getattr(self.ref_source.tracker, "_t0", None)  # the capture time vision's t counts from
                self.ball_events.append({"t": round(ev.t, 3), "kind": ev.kind, "team": ev.team,
                                         "location": [round(v, 3) for v in ev.location] if ev.location else None,
                                         "capture": round(ws.t + t0, 3) if t0 is not None else None})
        gc.step(ws, events)
        if self.cfg.halves == 1 and gc.stage == "NORMAL_HALF_TIME":
            gc.finished = True  # one half asked for: it is played
        if gc.blue_on_positive_half != self.autoref.cfg.blue_on_positive_half:
            self.autoref.cfg.blue_on_positive_half = gc.blue_on_positive_half
        data = gc.referee(ws.t)
        if data:
            self.ref_bytes = data
            self.hub.publish(data)
            if self._publisher is not None and self._pub_addr is not None:
                try:
                    self._publisher.sendto(data, self._pub_addr)
                except OSError:
                    pass
            if self.recorder is not None:
                self.recorder.referee(data, gc.counter)
        self.frames += 1
        vals = [ws.t, ws.ball.x, ws.ball.y]
        for rid in sorted(ws.robots):
            r = ws.robots[rid]
            vals += [r.x, r.y, r.theta]
        self._hash.update(struct.pack(f"<{len(vals)}d", *vals))
        return not gc.finished

    def status_line(self) -> str:
        gc = self.gc
        assert gc is not None
        half = "1st" if gc.stage.startswith("NORMAL_FIRST") else "2nd" if "SECOND" in gc.stage else gc.stage.lower()
        left = max(0.0, gc.cfg.half_seconds - gc.stage_elapsed)
        fouls = {c: sum(gc.fouls[c].values()) for c in TEAMS}
        fps = {c: (r.report.frames if r.report else r.controller.frames) for c, r in self.runs.items()}
        t = self.world.t if self.world is not None else 0.0
        return (f"{half} {int(left // 60)}:{int(left % 60):02d} left  blue {gc.score['blue']} - "
                f"{gc.score['yellow']} yellow  {gc.command:<20} fouls {fouls['blue']}/{fouls['yellow']}  "
                f"vision {t:7.1f} s  team frames {fps['blue']}/{fps['yellow']}")

    def finish(self, interrupted: bool = False) -> MatchResult:
        """Stop the teams (their loops send stops), close everything; the result."""
        self.stop.set()
        for r in self.runs.values():
            r.join()
        res = self.result
        res.interrupted = interrupted
        res.frames = self.frames
        res.late_frames = self.late_frames
        res.simulated_seconds = self.world.t if self.world is not None else 0.0
        res.digest = self._hash.hexdigest()[:16]
        res.substitutions = sorted((s for r in self.runs.values() for s in r.controller.substitutions),
                                   key=lambda s: (s["t"], s["team"], s["robot"]))
        self.close()
        return res

    def report(self, res: MatchResult) -> dict[str, Any]:
        """The match report plus what only a real simulator has: per team its loop's counters, every ball-out
        and goal our auto-referee reported, the game controller's commands."""
        rep = res.report()
        rep["simulator"] = {"vision": self.cfg.vision, "radio": self.cfg.radio, "gc": self.cfg.gc,
                            "field": [round(self.fld.length, 3), round(self.fld.width, 3)]}
        rep["ball_events"] = list(self.ball_events)
        shots = [e for e in self.ball_events if e["kind"] == "POSSIBLE_GOAL"]
        for g in rep["goals"]:  # from the ball over the goal line, or awarded (a defender's foul in a penalty)
            g["cause"] = "ball" if any(0.0 <= g["t"] - e["t"] <= 3.0 for e in shots) else "awarded"
        loops: dict[str, Any] = {}
        for c, r in self.runs.items():
            lr = r.report
            if lr is None:
                continue
            loops[c] = {"frames": lr.frames, "late_frames": lr.late_frames, "stop_frames": lr.stop_frames,
                        "watchdog": dict(lr.watchdog), "controller_errors": lr.controller_errors,
                        "plan_time_mean_ms": round(lr.plan_time_mean * 1e3, 3),
                        "plan_time_max_ms": round(lr.plan_time_max * 1e3, 3), "last_error": lr.last_error,
                        "robots": sorted(lr.robots), "game_frames": dict(sorted(lr.game_frames.items())),
                        "committed": dict(sorted(lr.committed.items()))}
        rep["team_loops"] = loops
        rep["late_frames"] = self.late_frames + sum(v["late_frames"] for v in loops.values())
        hist = getattr(self.gc, "history", None)
        if hist is not None:
            rep["commands"] = [{"t": round(t, 3), "command": c, "next": n} for t, c, n in hist]
        rej = getattr(self.gc, "rejected", None)
        if rej is not None:
            rep["events_rejected"] = list(rej)
        return rep

    def close(self) -> None:
        self.stop.set()
        for r in self.runs.values():
            r.join()
        for r in self.runs.values():
            r.source.close()
        for t in self.transports:
            try:
                t.close()
            except OSError:
                pass
        self.transports = []
        gc = self.gc
        close = getattr(gc, "close", None)
        if close is not None:
            try:
                close()
            except OSError:
                pass
        if self.proc is not None:
            self.proc.stop()
            self.proc = None
        if self.fanout is not None:
            self.fanout.close()
            self.fanout = None
        for s in (self._publisher, self._place_sock):
            if s is not None:
                s.close()
        self._publisher = self._place_sock = None


def _field_of(tracker: VisionTracker) -> Callable[[], Field]:
    """The field vision reports to ``tracker`` (its geometry), asked when a team builds its tactics."""
    return lambda: tracker.field


def _radio_place_target(url: str) -> tuple[str | None, str, int]:
    """Where the referee's ball teleports go for a ``--radio`` URL: grSim's command port, or the SSL simulation
    control port (10300); (None, ...) for a radio that is no simulator."""
    from runtime.radio.url import parse_radio_url, resolve_host

    u = parse_radio_url(url)
    if u.kind == "grsim" and u.host is not None:
        return "grsim", resolve_host(url, u.host), int(u.port or 20011)
    if u.kind.startswith("sslsim") and u.host is not None:
        ctl = int(u.options["control"]) if "control" in u.options else 10300
        return "sslsim", resolve_host(url, u.host), ctl
    return None, "", 0


@dataclass
class SslLogRecorder:
    """``--record``: the simulator's vision datagrams as received and the controller's referee messages
    (10 Hz and at every new command) as an SSL log, stamped with the wall clock."""

    path: str
    _w: Any = None
    _last_counter: int = -1
    _last_ns: int = 0
    _lock: threading.Lock = field(default_factory=threading.Lock)

    def __post_init__(self) -> None:
        from runtime.radio.ssllog import SslLogWriter

        self._w = SslLogWriter(self.path)

    def vision(self, datagrams: list[bytes]) -> None:
        from runtime.radio.ssllog import MESSAGE_SSL_VISION_2014, LogRecord

        ns = time.time_ns()
        with self._lock:
            for d in datagrams:
                self._w.write(LogRecord(ns, MESSAGE_SSL_VISION_2014, d))

    def referee(self, data: bytes, counter: int) -> None:
        from runtime.radio.ssllog import MESSAGE_SSL_REFBOX_2013, LogRecord

        ns = time.time_ns()
        if counter != self._last_counter or ns - self._last_ns >= 100_000_000:
            with self._lock:
                self._w.write(LogRecord(ns, MESSAGE_SSL_REFBOX_2013, data))
            self._last_counter, self._last_ns = counter, ns

    def close(self) -> None:
        with self._lock:
            self._w.close()
