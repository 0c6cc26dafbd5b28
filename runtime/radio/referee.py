"""Game-controller referee input (multicast 224.5.23.1:10003) and the :class:`RefereeGuard`.

The guard post-processes each frame's commands so that the referee's orders are obeyed whatever the
controller wants: HALT -> every robot stops; STOP (and the opponent's ball placement) -> speed capped
below 1.5 m/s, no kicks, and no motion toward the ball while closer than 0.5 m (robots inside are
pushed out); the opponent's free kick -> 0.5 m from the ball; no kicks where the rules allow none.
The skills obey the rules themselves (runtime.game.rules); the guard is the last line and counts what
it still had to change.
"""

from __future__ import annotations

import math
import socket
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

from google.protobuf.message import DecodeError

from runtime.game.rules import may_kick
from runtime.game.state import RUNNING, GameSituation, GameState, game_state_of
from runtime.world.types import RobotId, Team, WorldState

from .commands import RobotCommand, field_to_robot, robot_to_field, stop_command
from .proto import ssl_gc_referee_message_pb2
from .udp import UdpAddress, drain, parse_udp_url, receiver_socket

REFEREE_DEFAULT_GROUP = "224.5.23.1"
REFEREE_DEFAULT_PORT = 10003

_Referee = ssl_gc_referee_message_pb2.Referee
_ENUMS = _Referee.DESCRIPTOR.enum_types_by_name
COMMAND_NAMES: dict[int, str] = {v.number: v.name for v in _ENUMS["Command"].values}
STAGE_NAMES: dict[int, str] = {v.number: v.name for v in _ENUMS["Stage"].values}


@dataclass(frozen=True, slots=True)
class TeamInfo:
    """The part of a ``Referee.TeamInfo`` the runtime uses (one per colour)."""

    name: str = ""
    score: int = 0
    red_cards: int = 0
    yellow_cards: int = 0
    yellow_card_times: tuple[int, ...] = ()  # µs left of each active yellow card
    timeouts: int = 0
    timeout_time: int = 0  # µs of timeout left
    goalkeeper: int = 0
    can_place_ball: bool | None = None
    max_allowed_bots: int | None = None


def _team_info(info: ssl_gc_referee_message_pb2.Referee.TeamInfo) -> TeamInfo:
    return TeamInfo(
        name=info.name, score=info.score, red_cards=info.red_cards, yellow_cards=info.yellow_cards,
        yellow_card_times=tuple(info.yellow_card_times), timeouts=info.timeouts, timeout_time=info.timeout_time,
        goalkeeper=info.goalkeeper,
        can_place_ball=info.can_place_ball if info.HasField("can_place_ball") else None,
        max_allowed_bots=info.max_allowed_bots if info.HasField("max_allowed_bots") else None)


@dataclass(frozen=True, slots=True)
class RefereeState:
    """The part of a referee packet the runtime uses. Positions are metres in SSL-Vision coordinates."""

    command: str  # e.g. "HALT", "STOP", "NORMAL_START"; "UNKNOWN_<n>" for numbers this build does not know
    command_counter: int = 0
    stage: str = "NORMAL_FIRST_HALF_PRE"
    packet_timestamp: int = 0  # microseconds since the UNIX epoch
    command_timestamp: int = 0
    next_command: str | None = None
    designated_position: tuple[float, float] | None = None
    blue_team_on_positive_half: bool | None = None
    source: str | None = None  # source_identifier, when the game controller sends one
    yellow: TeamInfo | None = None
    blue: TeamInfo | None = None


def decode_referee(data: bytes) -> RefereeState:
    """Decode a ``Referee`` datagram strictly; ValueError if it is malformed, truncated or misses any field
    the protocol requires (a prefix of a valid packet can still parse: the required fields catch it)."""
    msg = _Referee()
    try:
        msg.ParseFromString(bytes(data))
    except DecodeError as e:
        raise ValueError(f"malformed Referee packet: {e}") from None
    if not msg.IsInitialized():
        missing = ", ".join(msg.FindInitializationErrors()[:4])
        raise ValueError(f"incomplete Referee packet (missing {missing})")
    sides = msg.blue_team_on_positive_half if msg.HasField("blue_team_on_positive_half") else None
    dp = None
    if msg.HasField("designated_position"):
        dp = (msg.designated_position.x / 1000.0, msg.designated_position.y / 1000.0)
    return RefereeState(
        command=COMMAND_NAMES.get(msg.command, f"UNKNOWN_{msg.command}"),
        command_counter=msg.command_counter,
        stage=STAGE_NAMES.get(msg.stage, f"UNKNOWN_{msg.stage}"),
        packet_timestamp=msg.packet_timestamp,
        command_timestamp=msg.command_timestamp,
        next_command=COMMAND_NAMES.get(msg.next_command) if msg.HasField("next_command") else None,
        designated_position=dp,
        blue_team_on_positive_half=sides,
        source=msg.source_identifier if msg.HasField("source_identifier") else None,
        yellow=_team_info(msg.yellow),
        blue=_team_info(msg.blue),
    )


def encode_referee(command: str, *, command_counter: int = 0, stage: str = "NORMAL_FIRST_HALF",
                   packet_timestamp: int = 0, command_timestamp: int = 0,
                   blue_team_on_positive_half: bool | None = None,
                   designated_position: tuple[float, float] | None = None, source: str | None = None,
                   next_command: str | None = None, yellow: TeamInfo | None = None,
                   blue: TeamInfo | None = None) -> bytes:
    """A complete ``Referee`` datagram (all required fields set; team infos empty unless given). For tests and
    tools (the referee sender of the tests speaks exactly the game controller's wire format)."""
    msg = _Referee()
    msg.packet_timestamp = packet_timestamp
    msg.stage = _Referee.Stage.Value(stage)
    msg.command = _Referee.Command.Value(command)
    msg.command_counter = command_counter
    msg.command_timestamp = command_timestamp
    for info, given in ((msg.yellow, yellow), (msg.blue, blue)):
        ti = given if given is not None else TeamInfo()
        info.name = ti.name
        for f in ("score", "red_cards", "yellow_cards", "timeouts", "timeout_time", "goalkeeper"):
            setattr(info, f, getattr(ti, f))
        info.yellow_card_times.extend(ti.yellow_card_times)
        if ti.can_place_ball is not None:
            info.can_place_ball = ti.can_place_ball
        if ti.max_allowed_bots is not None:
            info.max_allowed_bots = ti.max_allowed_bots
    if next_command is not None:
        msg.next_command = _Referee.Command.Value(next_command)
    if blue_team_on_positive_half is not None:
        msg.blue_team_on_positive_half = blue_team_on_positive_half
    if source is not None:
        msg.source_identifier = source
    if designated_position is not None:
        msg.designated_position.x = designated_position[0] * 1000.0
        msg.designated_position.y = designated_position[1] * 1000.0
    return msg.SerializeToString()


class RefereeReceiver:
    """Non-blocking receiver of referee datagrams; :meth:`poll` returns the decoded state in force.

    Robust to a restarted or second game controller (see :meth:`feed`): a HALT takes effect at once from any
    source; any other packet from a new source, or with a command counter below the one in force (a restart
    without a source id), is followed only once that source has proven itself with ``prove`` packets in a row
    whose ``packet_timestamp`` advances. ``heard`` counts the valid packets (the loop's silence clock).
    """

    def __init__(self, address: UdpAddress | str = f"udp://{REFEREE_DEFAULT_GROUP}:{REFEREE_DEFAULT_PORT}",
                 sock: socket.socket | None = None, *, prove: int = 3) -> None:
        self.address = address if isinstance(address, UdpAddress) else \
            parse_udp_url(address, REFEREE_DEFAULT_GROUP, REFEREE_DEFAULT_PORT)
        self._sock: socket.socket | None = sock if sock is not None else receiver_socket(self.address)
        self.prove = max(1, prove)
        self.packets = 0
        self.heard = 0  # packets that decoded (from any source)
        self.malformed = 0  # did not decode or were incomplete
        self.out_of_order = 0  # older command counter than the state in force, not (yet) a proven restart
        self.other_source = 0  # from another source than the one followed, not (yet) proven
        self.halts_at_once = 0  # HALTs obeyed at once from a new source or after a counter reset
        self.switches = 0  # times a new source (or a reset counter) proved itself and was followed
        self.state: RefereeState | None = None
        self._followed: RefereeState | None = None  # the newest packet of the source followed
        self._candidate: RefereeState | None = None  # the newest packet of a source proving itself
        self._candidate_run = 0
        self._overridden = False  # a HALT from an unproven source is in force over the followed one

    def feed(self, data: bytes) -> RefereeState | None:
        """Use one datagram; returns the new state in force, or None when it did not change it.

        - The first valid packet is followed. Later ones from the same source with a counter at least the
          followed one's are followed (a repeat refreshes the state).
        - A HALT from a new source, or with a reset counter, is in force at once (it stays in force until the
          followed source sends a newer command or the new one has proven itself).
        - Any other packet from a new source or with a reset counter is a candidate: after ``prove`` of them in
          a row with advancing ``packet_timestamp`` and non-decreasing counters, that source is followed.
        """
        self.packets += 1
        try:
            st = decode_referee(data)
        except ValueError:
            self.malformed += 1
            return None
        self.heard += 1
        fol = self._followed
        if fol is None or (st.source == fol.source and st.command_counter >= fol.command_counter):
            newer = fol is None or st.command_counter > fol.command_counter
            self._followed = st
            if newer:  # the followed controller is alive and commanding: forget a candidate
                self._candidate, self._candidate_run = None, 0
            if newer or not self._overridden:  # a repeat does not lift a foreign HALT
                self._overridden = False
                self.state = st
                return st
            return None
        if st.source == fol.source:
            self.out_of_order += 1
        else:
            self.other_source += 1
        cand = self._candidate
        if (cand is not None and st.source == cand.source and st.packet_timestamp > cand.packet_timestamp
                and st.command_counter >= cand.command_counter):
            self._candidate_run += 1
        else:
            self._candidate_run = 1
        self._candidate = st
        if self._candidate_run >= self.prove:  # proven: follow this source from now on
            self.switches += 1
            self._followed, self._candidate, self._candidate_run = st, None, 0
            self._overridden = False
            self.state = st
            return st
        if st.command == "HALT":  # safety first: a HALT from anyone on the referee address stops the robots
            if not self._overridden:
                self.halts_at_once += 1
            self._overridden = True
            self.state = st
            return st
        return None

    def status(self) -> str:
        """Counters for the run summary (only the non-zero ones)."""
        parts = [f"{n} {k}" for k, n in (("malformed", self.malformed), ("out of order", self.out_of_order),
                                          ("other source", self.other_source),
                                          ("HALTs at once", self.halts_at_once),
                                          ("source switches", self.switches)) if n]
        return f"referee {self.heard} packets" + (f" ({', '.join(parts)})" if parts else "")

    def poll(self) -> RefereeState | None:
        """Newest state after reading everything queued (the previous one if nothing new arrived)."""
        if self._sock is not None:
            for d in drain(self._sock):
                self.feed(d)
        return self.state

    def close(self) -> None:
        if self._sock is not None:
            self._sock.close()
        self._sock = None


def open_referee(url: str = f"udp://{REFEREE_DEFAULT_GROUP}:{REFEREE_DEFAULT_PORT}") -> RefereeReceiver:
    """A :class:`RefereeReceiver` on a ``udp://GROUP:PORT`` URL (default 224.5.23.1:10003)."""
    return RefereeReceiver(parse_udp_url(url, REFEREE_DEFAULT_GROUP, REFEREE_DEFAULT_PORT))


@dataclass(slots=True)
class GuardStats:
    """What the guard changed. ``corrections``: commands changed, by rule (``halt``, ``kick``, ``stop_speed``,
    ``ball_distance``); ``after_grace``: the same, counted only ``grace`` s after the game state began (when
    skills that obey the rules leave the guard nothing to do: it should stay near zero)."""

    halt_frames: int = 0
    stop_frames: int = 0
    commands_changed: int = 0
    kicks_blocked: int = 0
    pushed_out: int = 0
    corrections: dict[str, int] = field(default_factory=dict)
    after_grace: dict[str, int] = field(default_factory=dict)
    by_state: dict[str, dict[str, int]] = field(default_factory=dict)  # game state -> rule -> after the grace

    def count(self, rule: str, settled: bool, state: str = "") -> None:
        self.corrections[rule] = self.corrections.get(rule, 0) + 1
        if settled:
            self.after_grace[rule] = self.after_grace.get(rule, 0) + 1
            per = self.by_state.setdefault(state, {})
            per[rule] = per.get(rule, 0) + 1

    def summary(self, grace: float) -> str:
        n, late = sum(self.corrections.values()), sum(self.after_grace.values())
        if not n:
            return "guard corrections: none"
        by = ", ".join(f"{k} {v}" for k, v in sorted(self.corrections.items()))
        late_by = ", ".join(f"{k} {v}" for k, v in sorted(self.after_grace.items()))
        per = "; ".join(f"{st}: " + ", ".join(f"{k} {v}" for k, v in sorted(d.items()))
                        for st, d in sorted(self.by_state.items()))
        return (f"guard corrections: {n} ({by}), {late} after the {grace:g} s grace"
                + (f" ({late_by}; by state {per})" if late else ""))


# The states in which our robots keep 0.5 m from the ball (runtime.game.rules.zones' ball_distance zone) and
# those with the STOP speed cap (the league's is STOP only; the opponent's placement is capped as before).
_BALL_DISTANCE_STATES = frozenset({GameState.stop, GameState.direct_free_them, GameState.ball_placement_them})
_SPEED_CAP_STATES = frozenset({GameState.stop, GameState.ball_placement_them})


class RefereeGuard:
    """Makes commands obey the current game state, the last line after the skills (call :meth:`update`, then
    :meth:`apply`).

    HALT: every command becomes a stop (zero velocity, no kick, dribbler off). In every state where our
    robots may not kick (``runtime.game.rules.may_kick``), kicks are removed. STOP, the opponent's free kick
    and the opponent's ball placement: a robot whose centre is closer than ``stop_distance + robot_radius +
    margin`` to the ball loses any velocity component toward the ball, and inside ``stop_distance +
    robot_radius`` it is pushed away at ``push_speed``. STOP and the opponent's placement: the linear speed
    is capped at ``stop_speed`` (1.4 < 1.5 m/s). The ball position comes from the world state the commands
    were planned on (a ball vision never saw is no reason to move anyone); a robot missing from it only gets
    the speed cap. Without any referee state (open play) the guard lets everything through. Each changed
    command is counted by rule in :attr:`stats` (also after the ``grace`` s a state gives the robots).
    """

    def __init__(self, team: Team, *, stop_speed: float = 1.4, stop_distance: float = 0.5,
                 robot_radius: float = 0.09, margin: float = 0.05, push_speed: float = 0.5,
                 grace: float = 2.0) -> None:
        self.team: Team = team
        self.stop_speed = stop_speed
        self.stop_distance = stop_distance
        self.robot_radius = robot_radius
        self.margin = margin
        self.push_speed = min(push_speed, stop_speed)
        self.grace = grace
        self.game: GameSituation = RUNNING
        self._heard = False
        self.stats = GuardStats()

    @property
    def command(self) -> str | None:
        """The referee command in force (None before any)."""
        return self.game.command if self._heard else None

    @property
    def state(self) -> GameState:
        return self.game.state

    def update(self, state: RefereeState | GameSituation | None) -> None:
        """The game situation in force (from the loop's GameStateTracker), or a bare referee state (its
        command read for our team); None: nothing new."""
        if state is None:
            return
        if isinstance(state, GameSituation):
            self.game = state
            self._heard = self._heard or state.command != RUNNING.command or not state.is_default
        else:
            self.game = GameSituation(state=game_state_of(state.command, self.team, self.game.state),
                                      command=state.command, stage=state.stage, ball_in_play=False)
            self._heard = True

    @property
    def mode(self) -> str:
        """``halt``, ``stop`` (speed cap and ball distance) or ``free`` (at most kicks removed and distance
        kept at the opponent's free kick) for the current game state."""
        st = self.game.state
        if st is GameState.halt:
            return "halt"
        if st in _SPEED_CAP_STATES:
            return "stop"
        return "free"

    def apply(self, commands: Sequence[RobotCommand], world: WorldState | None) -> list[RobotCommand]:
        g = self.game
        st = g.state
        if st is GameState.running:
            return list(commands)
        t = world.t if world is not None else g.since
        settled = t - g.since >= self.grace
        if st is GameState.halt:
            self.stats.halt_frames += 1
            out = [stop_command(c.id) for c in commands]
            for a, b in zip(commands, out, strict=True):
                if a != b:
                    self.stats.commands_changed += 1
                    self.stats.count("halt", settled, "halt")
            return out
        if st in _SPEED_CAP_STATES:
            self.stats.stop_frames += 1
        kicks = may_kick(g)
        distance = st in _BALL_DISTANCE_STATES and world is not None and world.game.ball_seen
        cap = st in _SPEED_CAP_STATES
        return [self._rules(c, world, kicks, distance, cap, settled) for c in commands]

    def _rules(self, c: RobotCommand, world: WorldState | None, kicks: bool, distance: bool, cap: bool,
               settled: bool) -> RobotCommand:
        fwd, left, kick = c.forward, c.left, c.kick_speed
        if kick > 0 and not kicks:
            kick = 0.0
            self.stats.kicks_blocked += 1
            self.stats.count("kick", settled, self.game.state.value)
        st = world.robots.get(RobotId(self.team, c.id)) if world is not None else None
        if distance and st is not None and world is not None:
            vx, vy = robot_to_field(fwd, left, st.theta)
            dx, dy = st.x - world.ball.x, st.y - world.ball.y  # ball -> robot
            d = math.hypot(dx, dy)
            keep = self.stop_distance + self.robot_radius
            if d < keep + self.margin:
                ux, uy = (dx / d, dy / d) if d > 1e-6 else (-1.0, 0.0)
                radial = vx * ux + vy * uy  # > 0: moving away from the ball
                changed = False
                if radial < 0:
                    vx, vy = vx - radial * ux, vy - radial * uy
                    radial = 0.0
                    changed = True
                if d < keep and radial < self.push_speed:
                    vx, vy = vx + (self.push_speed - radial) * ux, vy + (self.push_speed - radial) * uy
                    self.stats.pushed_out += 1
                    changed = True
                if changed:
                    self.stats.count("ball_distance", settled, self.game.state.value)
                    fwd, left = field_to_robot(vx, vy, st.theta)
        if cap:
            sp = math.hypot(fwd, left)
            if sp > self.stop_speed:
                k = self.stop_speed / sp
                fwd, left = fwd * k, left * k
                self.stats.count("stop_speed", settled, self.game.state.value)
        out = replace(c, forward=fwd, left=left, kick_speed=kick)
        if out != c:
            self.stats.commands_changed += 1
        return out
