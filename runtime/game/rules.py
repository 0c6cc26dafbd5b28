"""The SSL rules per game state (ssl-protocols.md section 7), as plain functions of (situation, world, our team).

Three users: :func:`obey` shapes each of our robots' commands where motion is made (the controller calls it for
every robot of ours outside open play, and the skills ask :func:`legal_point` for targets), the planner's validity
refuses states that break a rule (:func:`violations`), and scene tests and the referee guard count what broke
(:class:`RuleMonitor` adds the rules over time: double touch, touching the ball when it is not ours to touch).

The world is in the team frame (+x toward the opponent goal) and ``team`` is our colour. Distances to the ball,
the placement corridor and the defense areas are measured from the robot's edge (centre distance less its
radius); the half-field rules (own half at a kickoff, 1 m behind the ball at a penalty) ask the whole robot to be
on the right side. Positional rules and the STOP speed count only ``GRACE`` seconds after the state began (the
robots need time to get there; at a kickoff or penalty they count from NORMAL_START, the preparation being the
time to get there); the default situation (open play) has no rules here, so running play is unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from ..world.field import Field
from ..world.types import RobotAction, RobotId, Team, WorldState
from .state import GameSituation, GameState

STOP_SPEED = 1.5  # m/s: the league's limit under STOP
OBEY_SPEED = 1.35  # m/s: what obey() caps at (below the guard's 1.4, so the guard has nothing to cut)
BALL_DISTANCE = 0.5  # m from the ball: STOP, the opponent's free kick and ball placement
DEFENSE_AREA_DISTANCE = 0.2  # m from the opponent's defense area: STOP, ball placement, our free kick
PENALTY_BEHIND = 1.0  # m behind the ball for everyone but the penalty kicker
PLACEMENT_TOLERANCE = 0.15  # m: the ball counts as placed this near the target
PLACEMENT_TIME = 30.0  # s the placing team has
PLACEMENT_CORRIDOR = 0.5  # m from the line between ball and target at the other team's placement
GRACE = 2.0  # s after a state began before its positional rules and speed limit count
TOUCH_MARGIN = 0.005  # m: a robot whose body is this near the ball touches it
TOLERANCE = 0.01  # m: how far over a fixed line counts as a violation (measurement noise)
BALL_TOLERANCE = 0.05  # m: the same for the ball's distances (a rolling ball; runtime/match/autoref.py's leeway)
SPEED_TOLERANCE = 0.05  # m/s over the STOP speed (as the auto-referee's)
ROBOT_RADIUS = 0.09
BALL_RADIUS = 0.0215
MARGIN = 0.1  # m: how far inside the legal side obey() keeps a robot's edge (the guard acts at 0.05: room for latency)
PUSH_SPEED = 1.0  # m/s: how fast obey() moves a robot out of a zone it is in
KP_ZONE = 3.0  # 1/s: inward speed allowed per metre of clearance left
ZONE_DECEL = 1.5  # m/s^2: the braking obey() assumes toward a zone's edge

NO_KICK_STATES = frozenset({GameState.halt, GameState.stop, GameState.prepare_kickoff_us,
                            GameState.prepare_kickoff_them, GameState.kickoff_them, GameState.prepare_penalty_us,
                            GameState.prepare_penalty_them, GameState.penalty_them, GameState.direct_free_them,
                            GameState.ball_placement_them, GameState.timeout_us, GameState.timeout_them,
                            GameState.break_, GameState.post_game})
"""States in which no robot of ours may kick (our own restarts start with NORMAL_START or DIRECT_FREE)."""

NO_TOUCH_STATES = frozenset({GameState.stop, GameState.prepare_kickoff_us, GameState.prepare_kickoff_them,
                             GameState.kickoff_them, GameState.prepare_penalty_us, GameState.prepare_penalty_them,
                             GameState.penalty_them, GameState.direct_free_them, GameState.ball_placement_them})
"""States in which a robot of ours touching the ball breaks a rule."""

KICKER_STATES = frozenset({GameState.kickoff_us, GameState.direct_free_us, GameState.penalty_us,
                           GameState.prepare_kickoff_us, GameState.prepare_penalty_us})
"""Our restarts: one robot of ours (the kicker) is exempt from the rules that keep the others back."""

PREPARE_STATES = frozenset({GameState.prepare_kickoff_us, GameState.prepare_kickoff_them,
                            GameState.prepare_penalty_us, GameState.prepare_penalty_them})
"""While the referee prepares a kickoff or penalty, robots take their places: the positional rules count from
NORMAL_START (touching the ball counts at once)."""

SET_PIECE_STATES = frozenset({GameState.kickoff_us, GameState.kickoff_them, GameState.penalty_us,
                              GameState.penalty_them})
"""After NORMAL_START of a kickoff or penalty the positions count at once, with no grace."""

RULE_NAMES = ("halt", "stop_speed", "ball_distance", "opponent_defense_area", "defense_area", "own_half",
              "centre_circle", "penalty_behind", "keeper_goal_line", "placement_corridor", "ball_touched",
              "double_touch", "robot_count")


class Zone(NamedTuple):
    """Where a robot may not be: ``kind`` disk (a, b: centre; c: radius), capsule (a, b -> c, d; e: radius),
    box (a, b, c, d: x0, y0, x1, y1), x_max / x_min (a: the limit of the robot's centre). ``rule``: its name."""

    rule: str
    kind: str
    a: float
    b: float = 0.0
    c: float = 0.0
    d: float = 0.0
    e: float = 0.0
    vx: float = 0.0  # how fast the zone moves (the ball's zones move with the ball), m/s
    vy: float = 0.0

    def exits(self, x: float, y: float, radius: float) -> list[tuple[float, float, float]]:
        """A box's ways out for a robot inside it, nearest first: (clearance, direction) per side; otherwise
        the one way of :meth:`clearance`."""
        if self.kind == "box" and self.a <= x <= self.c and self.b <= y <= self.d:
            sides = sorted(((x - self.a, -1.0, 0.0), (self.c - x, 1.0, 0.0), (y - self.b, 0.0, -1.0),
                            (self.d - y, 0.0, 1.0)))
            return [(-depth - radius, nx, ny) for depth, nx, ny in sides]
        return [self.clearance(x, y, radius)]

    def clearance(self, x: float, y: float, radius: float) -> tuple[float, float, float]:
        """(how far the robot's edge is on the legal side, negative inside; the unit direction to move out)."""
        k = self.kind
        if k == "disk":
            dx, dy = x - self.a, y - self.b
            n = math.hypot(dx, dy)
            if n < 1e-9:
                return -self.c - radius, -1.0, 0.0
            return n - self.c - radius, dx / n, dy / n
        if k == "capsule":
            sx, sy = self.c - self.a, self.d - self.b
            n2 = sx * sx + sy * sy
            u = 0.0 if n2 < 1e-12 else max(0.0, min(1.0, ((x - self.a) * sx + (y - self.b) * sy) / n2))
            dx, dy = x - (self.a + u * sx), y - (self.b + u * sy)
            n = math.hypot(dx, dy)
            if n < 1e-9:  # on the line: out to the left of it
                m = math.sqrt(n2) or 1.0
                return -self.e - radius, -sy / m, sx / m
            return n - self.e - radius, dx / n, dy / n
        if k == "box":
            x0, y0, x1, y1 = self.a, self.b, self.c, self.d
            if x0 <= x <= x1 and y0 <= y <= y1:  # inside: out through the nearest side
                sides = ((x - x0, -1.0, 0.0), (x1 - x, 1.0, 0.0), (y - y0, 0.0, -1.0), (y1 - y, 0.0, 1.0))
                depth, nx, ny = min(sides)
                return -depth - radius, nx, ny
            dx, dy = x - max(x0, min(x1, x)), y - max(y0, min(y1, y))  # from the nearest point of the box
            n = math.hypot(dx, dy)
            return n - radius, dx / n, dy / n
        if k == "x_max":
            return self.a - x, -1.0, 0.0
        if k == "x_min":
            return x - self.a, 1.0, 0.0
        raise ValueError(f"unknown zone kind {k!r}")


@dataclass(frozen=True, slots=True)
class Violation:
    """One rule broken by one robot of ours (``robot`` None: the team) at world time ``t``."""

    t: float
    rule: str
    robot: RobotId | None
    detail: str

    def __str__(self) -> str:
        who = f"{self.robot}" if self.robot is not None else "the team"
        return f"{self.t:.2f} s: {who} broke `{self.rule}` ({self.detail})"


# ---- what the state asks -------------------------------------------------------------------------------------


def speed_limit(sit: GameSituation) -> float | None:
    """The league's speed limit for our robots, m/s (0 under HALT), or None."""
    if sit.state is GameState.halt:
        return 0.0
    if sit.state is GameState.stop:
        return STOP_SPEED
    return None


def may_kick(sit: GameSituation) -> bool:
    """Whether our robots may kick at all in this state (our kicker at our restarts; anyone in open play)."""
    return sit.state not in NO_KICK_STATES


def max_bots(sit: GameSituation, division: str = "B") -> int:
    """How many robots we may have on the field: the referee's ``max_allowed_bots`` (cards already counted),
    else the division's 11 (A) or 6 (B) less one per red card."""
    if sit.max_allowed_bots is not None:
        return sit.max_allowed_bots
    return (11 if division == "A" else 6) - sit.our_red_cards


def keeper_id(sit: GameSituation, keeper: int | None = None) -> int | None:
    """Our goalkeeper's shirt number: the one given (a scene's or ``--goalkeeper``), else the referee's."""
    return keeper if keeper is not None else sit.our_goalkeeper


def kicker_of(sit: GameSituation, world: WorldState, team: Team, keeper: int | None = None) -> RobotId | None:
    """Our kicker at our restart (our placer at our ball placement): the robot of ours nearest to the ball (ties:
    lower shirt number) other than our goalkeeper (``keeper``, default the referee's), else None."""
    keep = keeper_id(sit, keeper)
    if sit.state not in KICKER_STATES and sit.state is not GameState.ball_placement_us:
        return None
    b = world.ball
    best: tuple[float, int] | None = None
    who = None
    for rid, r in world.robots.items():
        if rid.team != team or rid.id == keep:
            continue
        key = (math.hypot(r.x - b.x, r.y - b.y), rid.id)
        if best is None or key < best:
            best, who = key, rid
    return who


def zones(sit: GameSituation, world: WorldState, field: Field, me: RobotId, *, keeper: int | None = None,
          kicker: RobotId | None = None, radius: float = ROBOT_RADIUS) -> list[Zone]:
    """The places robot ``me`` (ours) may not be in this situation; empty in open play.

    ``keeper``: our goalkeeper's number (default the referee's); ``kicker``: our kicker at our restart
    (default :func:`kicker_of`)."""
    st = sit.state
    if st is GameState.running or st is GameState.halt:
        return []
    out: list[Zone] = []
    b = world.ball
    hl = field.half_length
    keep = keeper_id(sit, keeper)
    is_keeper = keep is not None and me.id == keep
    if (st in KICKER_STATES or st is GameState.ball_placement_us) and kicker is None:
        kicker = kicker_of(sit, world, me.team, keep)
    is_kicker = kicker == me
    placer = is_kicker and st is GameState.ball_placement_us  # fetches the ball wherever it lies
    in_play = sit.ball_in_play
    own = field.regions["own_defense_area"]
    opp = field.regions["opponent_defense_area"]
    if not is_keeper and not placer and st not in (GameState.timeout_us, GameState.timeout_them, GameState.break_,
                                                   GameState.post_game):
        out.append(_box_zone("defense_area", own, 0.0))
    if not placer and st in (GameState.stop, GameState.ball_placement_us, GameState.ball_placement_them,
                             GameState.direct_free_us):
        out.append(_box_zone("opponent_defense_area", opp, DEFENSE_AREA_DISTANCE))
    if st in (GameState.stop, GameState.direct_free_them, GameState.ball_placement_them):
        out.append(Zone("ball_distance", "disk", b.x, b.y, BALL_DISTANCE, vx=b.vx, vy=b.vy))
    if st is GameState.ball_placement_them and sit.placement_target is not None:
        tx, ty = sit.placement_target
        out.append(Zone("placement_corridor", "capsule", b.x, b.y, tx, ty, PLACEMENT_CORRIDOR, vx=b.vx, vy=b.vy))
    if st in (GameState.prepare_kickoff_us, GameState.prepare_kickoff_them, GameState.kickoff_them) or (
            st is GameState.kickoff_us and not is_kicker and not in_play):
        out.append(Zone("own_half", "x_max", -radius))
    if st in (GameState.prepare_kickoff_them, GameState.kickoff_them) and not in_play:
        out.append(Zone("centre_circle", "disk", 0.0, 0.0, field.center_radius))
    if st in (GameState.prepare_kickoff_us, GameState.prepare_penalty_us, GameState.prepare_penalty_them) or (
            st is GameState.penalty_them and not in_play):  # the ball is not ours to touch (yet)
        out.append(Zone("ball_touched", "disk", b.x, b.y, BALL_RADIUS + TOUCH_MARGIN, vx=b.vx, vy=b.vy))
    if st in (GameState.prepare_penalty_us, GameState.penalty_us) and not is_kicker and not in_play:
        out.append(Zone("penalty_behind", "x_max", b.x - PENALTY_BEHIND - radius))
    if st in (GameState.prepare_penalty_them, GameState.penalty_them) and not in_play:
        if is_keeper:
            out.append(Zone("keeper_goal_line", "x_max", -hl + radius - 0.01))
        else:
            out.append(Zone("penalty_behind", "x_min", b.x + PENALTY_BEHIND + radius))
    return out


def _box_zone(rule: str, region: object, margin: float) -> Zone:
    x0, y0, x1, y1 = (getattr(region, k) for k in ("x0", "y0", "x1", "y1"))
    return Zone(rule, "box", x0 - margin, y0 - margin, x1 + margin, y1 + margin)


# ---- making motion obey --------------------------------------------------------------------------------------


_HALT_ACTION = RobotAction(0.0, 0.0, 0.0, "field")


def obey(sit: GameSituation, world: WorldState, field: Field, me: RobotId, action: RobotAction, *,
         keeper: int | None = None, kicker: RobotId | None = None, radius: float = ROBOT_RADIUS,
         margin: float = MARGIN) -> RobotAction:
    """``action`` for robot ``me`` (ours) made to keep the situation's rules: HALT stops; kicks only where
    allowed; no velocity into a zone the robot may not enter (it brakes toward the zone's edge, ``margin``
    inside the legal side), a robot inside one moves out; the speed capped under STOP. The same object when
    nothing changes (always in open play)."""
    st = sit.state
    if st is GameState.running:
        return action
    if st is GameState.halt:
        return _HALT_ACTION
    r = world.robots.get(me)
    if r is None:
        return action
    vx, vy, w, frame, kick, chip, drib = action
    if frame == "robot":
        c, s = math.cos(r.theta), math.sin(r.theta)
        vx, vy = c * vx - s * vy, s * vx + c * vy
    fx, fy = vx, vy
    # each zone bounds the velocity along its normal from below: at least `out` away from a zone the robot is
    # in, at most `allowed` toward one it nears; the bounds are enforced in turn, a few passes (one zone's
    # correction can undo another's: a robot in the opponent's defense area beside the placement corridor)
    bounds: list[tuple[float, float, float]] = []
    # (index in bounds, the box's ways out) for each box the robot is in
    boxed: list[tuple[int, list[tuple[float, float, float]]]] = []
    for z in zones(sit, world, field, me, keeper=keeper, kicker=kicker, radius=radius):
        ways = z.exits(r.x, r.y, radius)
        clear, nx, ny = ways[0]
        clear -= margin
        if clear < 0.0:
            least = min(PUSH_SPEED, 0.2 + KP_ZONE * -clear)
            if len(ways) > 1:
                boxed.append((len(bounds), ways))
        else:
            least = -min(KP_ZONE * clear, math.sqrt(2.0 * ZONE_DECEL * clear))
            if least < -4.0:
                continue  # far away: no bound worth checking
        # a moving zone (a rolling ball): the bound holds for the velocity relative to it
        least += z.vx * nx + z.vy * ny
        bounds.append((least, nx, ny))
    for i, ways in boxed:  # out of a box by the nearest side that does not lead into another zone near the robot
        least = bounds[i][0]
        for _clear, nx, ny in ways:
            if all(j == i or b[0] < -0.3 or nx * b[1] + ny * b[2] > -0.3 for j, b in enumerate(bounds)):
                bounds[i] = (least, nx, ny)
                break
    for _ in range(4 if len(bounds) > 1 else 1):
        moved = False
        for least, nx, ny in bounds:
            vn = fx * nx + fy * ny  # > 0: away from the zone
            if vn < least - 1e-9:
                fx, fy = fx + (least - vn) * nx, fy + (least - vn) * ny
                moved = True
        if not moved:
            break
    if st is GameState.stop or st is GameState.ball_placement_them:
        sp = math.hypot(fx, fy)
        if sp > OBEY_SPEED:
            fx, fy = fx * OBEY_SPEED / sp, fy * OBEY_SPEED / sp
    if kick > 0.0 and not may_kick(sit):
        kick, chip = 0.0, False
    if fx == vx and fy == vy and kick == action.kick_speed:
        return action
    if frame == "robot":
        c, s = math.cos(r.theta), math.sin(r.theta)
        fx, fy = c * fx + s * fy, -s * fx + c * fy
    return RobotAction(fx, fy, w, frame, kick, chip, drib)


def keep_out(zone: Zone, x: float, y: float, vx: float, vy: float, radius: float = ROBOT_RADIUS,
             margin: float = 0.0) -> tuple[float, float]:
    """The field-frame velocity (vx, vy) of a robot at (x, y) bounded as obey() bounds it for one zone: braking
    toward the zone's edge, out of it when inside. For skills that keep clear of a place no rule names."""
    clear, nx, ny = zone.clearance(x, y, radius)
    clear -= margin
    if clear < 0.0:
        least = min(PUSH_SPEED, 0.2 + KP_ZONE * -clear)
    else:
        least = -min(KP_ZONE * clear, math.sqrt(2.0 * ZONE_DECEL * clear))
    least += zone.vx * nx + zone.vy * ny
    vn = vx * nx + vy * ny
    if vn < least:
        vx, vy = vx + (least - vn) * nx, vy + (least - vn) * ny
    return vx, vy


def legal_point(sit: GameSituation, world: WorldState, field: Field, me: RobotId, point: tuple[float, float], *,
                keeper: int | None = None, kicker: RobotId | None = None, radius: float = ROBOT_RADIUS,
                margin: float = MARGIN) -> tuple[float, float]:
    """The point nearest to ``point`` (a few projections) where robot ``me`` keeps the rules with ``margin`` to
    spare, inside the field; ``point`` itself in open play or when it is legal."""
    if sit.state is GameState.running or sit.state is GameState.halt:
        return point
    zs = zones(sit, world, field, me, keeper=keeper, kicker=kicker, radius=radius)
    if not zs:
        return point
    x, y = point
    lx = field.half_length + field.margin_goal - radius - 0.02
    ly = field.half_width + field.margin_touch - radius - 0.02
    for _ in range(6):
        moved = False
        for z in zs:
            clear, nx, ny = z.clearance(x, y, radius)
            if clear < margin - 1e-9:
                step = margin - clear + 1e-3
                x, y = x + nx * step, y + ny * step
                moved = True
        x, y = max(-lx, min(lx, x)), max(-ly, min(ly, y))
        if not moved:
            break
    return (x, y)


# ---- judging ---------------------------------------------------------------------------------------------------


_BALL_RULES = frozenset({"ball_distance", "placement_corridor"})


def touching(world: WorldState, rid: RobotId, radius: float = ROBOT_RADIUS) -> bool:
    """Whether robot ``rid`` touches the ball (its dribbler holds it, or its body is within a few mm)."""
    r = world.robots.get(rid)
    if r is None:
        return False
    b = world.ball
    return r.has_ball or math.hypot(r.x - b.x, r.y - b.y) <= radius + BALL_RADIUS + TOUCH_MARGIN


def violations(sit: GameSituation, world: WorldState, field: Field, team: Team, *, keeper: int | None = None,
               kicker: RobotId | None = None, radius: float = ROBOT_RADIUS, grace: float = GRACE,
               division: str = "B") -> list[Violation]:
    """The rules our robots break in this one frame (the rules over time: :class:`RuleMonitor`)."""
    st = sit.state
    if st is GameState.running:
        return []
    t = world.t
    settled = t - sit.since >= grace
    if st in PREPARE_STATES:
        settled = False  # the robots are taking their places: they must be there at NORMAL_START
    elif st in SET_PIECE_STATES:
        settled = True  # after NORMAL_START: in place already (the preparation was the time to get there)
    out: list[Violation] = []
    ours = [(rid, r) for rid, r in world.robots.items() if rid.team == team]
    if len(ours) > max_bots(sit, division):
        out.append(Violation(t, "robot_count", None, f"{len(ours)} robots on the field, {max_bots(sit, division)} "
                                                     "allowed"))
    if not settled:
        return out
    if (st in KICKER_STATES or st is GameState.ball_placement_us) and kicker is None:
        kicker = kicker_of(sit, world, team, keeper)
    for rid, r in ours:
        speed = math.hypot(r.vx, r.vy)
        if st is GameState.halt and speed > 0.1:
            out.append(Violation(t, "halt", rid, f"moving at {speed:.2f} m/s under HALT"))
        if st is GameState.stop and speed > STOP_SPEED + SPEED_TOLERANCE:
            out.append(Violation(t, "stop_speed", rid, f"{speed:.2f} m/s under STOP (at most {STOP_SPEED:g})"))
        for z in zones(sit, world, field, rid, keeper=keeper, kicker=kicker, radius=radius):
            if z.rule == "ball_touched":
                continue  # touching is judged over time (RuleMonitor)
            clear, _, _ = z.clearance(r.x, r.y, radius)
            if clear < -(BALL_TOLERANCE if z.rule in _BALL_RULES else TOLERANCE):
                out.append(Violation(t, z.rule, rid, f"{-clear:.2f} m over the line"))
    return out


class RuleMonitor:
    """The rules of a whole run, frame by frame: :func:`violations` plus touching the ball when it is not ours
    to touch and our kicker's double touch (after our kickoff or free kick the kicker may not touch the ball
    again before another robot has). Feed every frame's world (with its ``game``); read ``found``."""

    def __init__(self, field: Field, team: Team, *, keeper: int | None = None, radius: float = ROBOT_RADIUS,
                 grace: float = GRACE, division: str = "B") -> None:
        self.field, self.team, self.keeper, self.radius = field, team, keeper, radius
        self.grace, self.division = grace, division
        self.found: list[Violation] = []
        self._kicker: RobotId | None = None
        self._kicked_at: tuple[float, float] | None = None
        self._released = False
        self._restart: tuple[GameState, float] | None = None
        self._open: set[tuple[str, RobotId | None]] = set()  # (rule, robot) broken in the last frame

    def feed(self, world: WorldState) -> list[Violation]:
        """The violations that begin in this frame (a rule broken over many frames is reported once per
        stretch), also appended to ``found``."""
        sit = world.game
        now = violations(sit, world, self.field, self.team, keeper=self.keeper, radius=self.radius,
                         grace=self.grace, division=self.division)
        st = sit.state
        t = world.t
        touch = [rid for rid in world.robots if touching(world, rid, self.radius)]
        ours_touch = [rid for rid in touch if rid.team == self.team]
        if st in NO_TOUCH_STATES and (t - sit.since >= self.grace or st in PREPARE_STATES):
            now.extend(Violation(t, "ball_touched", rid, f"touched the ball under {st.value}") for rid in ours_touch)
        if st in (GameState.kickoff_us, GameState.direct_free_us) and (st, sit.since) != self._restart:
            self._restart = (st, sit.since)
            self._kicker, self._kicked_at, self._released = None, None, False
        if self._restart is not None:
            b = world.ball
            if self._kicker is None:
                if st in (GameState.kickoff_us, GameState.direct_free_us) and ours_touch:
                    self._kicker, self._kicked_at = ours_touch[0], (b.x, b.y)
                elif st not in (GameState.kickoff_us, GameState.direct_free_us, GameState.running):
                    self._restart = None
            elif any(rid != self._kicker for rid in touch):
                self._restart = self._kicker = None  # someone else touched it: the kicker may again
            elif self._kicker not in touch:
                kx, ky = self._kicked_at or (b.x, b.y)
                if math.hypot(b.x - kx, b.y - ky) >= 0.05:
                    self._released = True
            elif self._released:
                now.append(Violation(t, "double_touch", self._kicker, "the kicker touched the ball twice"))
                self._restart = self._kicker = None
        fresh = [v for v in now if (v.rule, v.robot) not in self._open]
        self._open = {(v.rule, v.robot) for v in now}
        self.found.extend(fresh)
        return fresh

    def summary(self) -> dict[str, int]:
        """How many violations of each rule were found (rules with none left out)."""
        out: dict[str, int] = {}
        for v in self.found:
            out[v.rule] = out.get(v.rule, 0) + 1
        return out
