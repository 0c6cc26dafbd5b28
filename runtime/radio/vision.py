"""SSL-Vision input: ``SSL_WrapperPacket`` datagrams -> tracked :class:`~runtime.world.types.WorldState`.

:class:`VisionTracker` is pure (bytes in, world out; no sockets, no clock): it merges the cameras,
converts millimetres to metres, estimates velocities with an alpha-beta filter per object, takes the
field from geometry packets, and can turn the picture so that +x always points at the opponent goal.
:class:`VisionReceiver` is the non-blocking multicast socket; :class:`VisionSource` glues the two for
the control loop. Malformed, truncated or nonsensical packets are dropped and counted, never raised.
"""

from __future__ import annotations

import math
import select
import socket
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from google.protobuf.message import DecodeError

from runtime.game.state import BALL_UNSEEN, RUNNING
from runtime.world.field import Field
from runtime.world.types import BallState, RobotId, RobotState, Team, WorldState

from .proto import ssl_vision_detection_pb2, ssl_vision_geometry_pb2, ssl_vision_wrapper_pb2
from .transport import Feedback
from .udp import UdpAddress, drain, parse_udp_url, receiver_socket

VISION_DEFAULT_GROUP = "224.5.23.2"
VISION_DEFAULT_PORT = 10006  # SSL-Vision
GRSIM_VISION_PORT = 10020

# possession estimate from vision alone: ball centre within this box in front of the robot centre. The far
# edge is where a real kicker still touches the ball: the dribbler face (RobotSpec.center_to_dribbler) plus
# the ball radius plus RobotSpec.possession_depth (0.073 + 0.0215 + 0.012 m; grSim's kicker reaches about
# 0.109 m). `hold_reach(spec)` computes it for another robot.
_HOLD_FORWARD_MAX = 0.073 + 0.0215 + 0.012
_HOLD_FORWARD_MIN = 0.05
_HOLD_LATERAL = 0.04
_HOLD_MAX_Z = 0.05

# bounded work per packet and per frame (a flood of detections or datagrams must not hold the loop):
MAX_ROBOT_ID = 15  # SSL robot ids are 0..15; a higher id is not a robot of a match (rejected)
MAX_ROBOTS_PER_TEAM = 16  # detections of one team in one camera frame beyond these are dropped
MAX_BALLS = 16  # ball detections in one camera frame beyond these are dropped
MAX_PACKETS_PER_POLL = 32  # datagrams used per loop frame (4 cameras at 60-75 Hz send ~5): the newest are kept


def hold_reach(spec: Any = None, ball_radius: float = 0.0215) -> float:
    """Farthest ball-centre distance ahead of the robot centre that still counts as ``has_ball``:
    dribbler face + ball radius + possession depth of a :class:`runtime.world.spec.RobotSpec`."""
    if spec is None:
        return _HOLD_FORWARD_MAX
    return float(spec.center_to_dribbler) + ball_radius + float(spec.possession_depth)


def wrap_angle(a: float) -> float:
    """Angle in [-pi, pi)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


def field_from_geometry(geom: ssl_vision_geometry_pb2.SSL_GeometryFieldSize) -> Field:
    """A :class:`Field` (metres) from an ``SSL_GeometryFieldSize`` (millimetres); ValueError if unusable."""
    mm = 1000.0
    default = Field()
    kw: dict[str, float] = {
        "length": geom.field_length / mm,
        "width": geom.field_width / mm,
        "goal_width": geom.goal_width / mm,
        "goal_depth": geom.goal_depth / mm,
        "margin_touch": geom.boundary_width / mm,
        "margin_goal": (geom.boundary_width_goal_line if geom.HasField("boundary_width_goal_line")
                        else geom.boundary_width) / mm,
    }
    # the defense area: penalty_area_* when sent; else the field lines (grSim and the ER-Force simulator send
    # only those); else the division the field's size says (Division A from 10.5 m on)
    depth, width = _defense_from_lines(geom)
    division = Field.division("A") if kw["length"] >= 10.5 else default
    if geom.HasField("penalty_area_depth"):
        depth = geom.penalty_area_depth / mm
    if geom.HasField("penalty_area_width"):
        width = geom.penalty_area_width / mm
    kw["defense_depth"] = depth if depth is not None and depth > 0 else division.defense_depth
    kw["defense_width"] = width if width is not None and width > 0 else division.defense_width
    if geom.HasField("center_circle_radius") and geom.center_circle_radius > 0:
        kw["center_radius"] = geom.center_circle_radius / mm
    else:
        arcs = [a.radius / mm for a in geom.field_arcs if a.name == "CenterCircle" and a.radius > 0]
        if arcs and math.isfinite(arcs[0]):
            kw["center_radius"] = arcs[0]
    if kw["margin_touch"] < 0 or kw["margin_goal"] < 0:
        raise ValueError("negative boundary width")
    return Field(**kw)


_PENALTY_SIDE_LINES = ("LeftFieldLeftPenaltyStretch", "LeftFieldRightPenaltyStretch",
                       "RightFieldLeftPenaltyStretch", "RightFieldRightPenaltyStretch")


def _defense_from_lines(geom: ssl_vision_geometry_pb2.SSL_GeometryFieldSize) -> tuple[float | None, float | None]:
    """Depth and width (m) of the defense area from a geometry packet's named field lines (None if it has
    none): the side lines run from the goal line ``depth`` into the field at y = +-width/2 (grSim and the
    ER-Force simulator both draw them exactly; grSim's front line, ``*PenaltyStretch``, is half a line width
    inside)."""
    mm = 1000.0
    sides = [ln for ln in geom.field_lines if ln.name in _PENALTY_SIDE_LINES]
    depths = [abs(ln.p2.x - ln.p1.x) / mm for ln in sides]
    widths = [abs(ln.p1.y) / mm * 2 for ln in sides] + [abs(ln.p2.y) / mm * 2 for ln in sides]
    depth = max(depths) if depths and all(math.isfinite(d) for d in depths) else None
    width = max(widths) if widths and all(math.isfinite(w) for w in widths) else None
    return depth, width


@dataclass(slots=True)
class VisionStats:
    """Counters of the vision tracker (cumulative)."""

    packets: int = 0  # datagrams fed
    detections: int = 0  # detection frames used
    geometry: int = 0  # geometry packets used
    malformed: int = 0  # datagrams that did not decode, were truncated or missed required fields
    empty: int = 0  # decoded packets with neither detection nor geometry
    bad_geometry: int = 0  # geometry packets with unusable dimensions
    stale: int = 0  # detection frames older than the camera's previous frame
    rejected: int = 0  # single detections dropped (non-finite, low confidence, no robot id)
    clock_outliers: int = 0  # detection frames whose capture time jumped away from the camera's clock
    clock_resyncs: int = 0  # camera clocks re-learned after a confirmed jump (sender restart)
    dropped_packets: int = 0  # datagrams over MAX_PACKETS_PER_POLL in one loop frame (the oldest; not decoded)
    dropped_detections: int = 0  # robot or ball detections over the per-frame caps (not looked at)

    def text(self) -> str:
        flood = (f", flood: {self.dropped_packets} pkts and {self.dropped_detections} detections dropped"
                 if self.dropped_packets or self.dropped_detections else "")
        return (f"vision {self.packets} pkts: {self.detections} det, {self.geometry} geo, {self.malformed} malformed, "
                f"{self.stale} stale, {self.clock_outliers} clock outliers, {self.rejected} rejected{flood}")


@dataclass(slots=True)
class _Track:
    """Alpha-beta filter on (x, y) and optionally the heading; field frame of SSL-Vision, metres.

    Measurements of one capture instant (overlapping cameras) are averaged and filtered once: a later
    camera's measurement of the same instant redoes the update from the state before it with the mean.
    """

    x: float
    y: float
    t: float  # capture time of the last update
    theta: float = 0.0
    vx: float = 0.0
    vy: float = 0.0
    w: float = 0.0
    z: float = 0.0
    updates: int = 1
    n: int = field(default=1, init=False)  # measurements averaged at capture time t
    mean: tuple[float, float, float | None] = field(default=(0.0, 0.0, None), init=False)
    before: tuple[float, float, float, float, float, float, float] | None = field(default=None, init=False)
    seen: dict[int, tuple[float, float]] = field(default_factory=dict, init=False)  # camera -> (x, y) at t

    def __post_init__(self) -> None:
        self.mean = (self.x, self.y, self.theta)

    def predict(self, t: float) -> tuple[float, float]:
        dt = max(0.0, t - self.t)
        return (self.x + self.vx * dt, self.y + self.vy * dt)

    def update(self, t: float, x: float, y: float, theta: float | None, alpha: float, beta: float,
               reset_after: float) -> bool:
        dt = t - self.t
        if dt < -1e-4:
            return False  # older than what we have (another camera's late frame)
        if dt > reset_after:
            self.x, self.y, self.vx, self.vy, self.w, self.t = x, y, 0.0, 0.0, 0.0, t
            if theta is not None:
                self.theta = theta
            self.updates, self.n, self.mean, self.before = 1, 1, (x, y, self.theta), None
            return True
        if dt <= 1e-4:
            # the same capture instant seen by an overlapping camera: the frame's measurements are averaged
            # and filtered once (filtering the first alone and averaging the second into the position gave
            # a still object in the overlap of two cameras that disagree by 4 cm a velocity of 1.3 m/s)
            self.n += 1
            mx, my, mth = self.mean
            k = 1.0 / self.n
            mx, my = mx + k * (x - mx), my + k * (y - my)
            if theta is not None:
                mth = theta if mth is None else wrap_angle(mth + k * wrap_angle(theta - mth))
            self.mean = (mx, my, mth)
            if self.before is None:  # the track started at this instant: it is the mean
                self.x, self.y = mx, my
                if mth is not None:
                    self.theta = mth
            else:
                self.x, self.y, self.theta, self.vx, self.vy, self.w, t0 = self.before
                self._step(t - t0, mx, my, mth, alpha, beta)
            return True
        self.before = (self.x, self.y, self.theta, self.vx, self.vy, self.w, self.t)
        self.n, self.mean = 1, (x, y, theta)
        self._step(dt, x, y, theta, alpha, beta)
        self.t = t
        self.updates += 1
        return True

    def _step(self, dt: float, x: float, y: float, theta: float | None, alpha: float, beta: float) -> None:
        px, py = self.x + self.vx * dt, self.y + self.vy * dt
        rx, ry = x - px, y - py
        self.x, self.y = px + alpha * rx, py + alpha * ry
        self.vx += beta / dt * rx
        self.vy += beta / dt * ry
        if theta is not None:
            pt = self.theta + self.w * dt
            rt = wrap_angle(theta - pt)
            self.theta = wrap_angle(pt + alpha * rt)
            self.w += beta / dt * rt


def _finite(*vals: float) -> bool:
    return all(math.isfinite(v) for v in vals)


class VisionTracker:
    """Turns SSL-Vision wrapper packets into a tracked world state (pure: no sockets, no clock).

    ``team``: our colour. ``attack_positive_x``: True if we attack toward SSL-Vision's +x; if False the
    picture is turned by 180 degrees (x, y -> -x, -y; heading + pi) so that +x is always toward the
    opponent goal; None: follow the referee's ``blue_team_on_positive_half`` (see :meth:`set_sides`),
    assuming +x until it is known. ``alpha``/``beta``: filter gains (position / velocity). Objects not
    seen for ``lost_after`` seconds of capture time leave the world (the ball stays at its last position,
    with zero velocity).
    """

    def __init__(self, team: Team = "blue", *, attack_positive_x: bool | None = True,
                 field: Field | None = None, alpha: float = 0.6, beta: float = 0.2, lost_after: float = 0.5,
                 min_confidence: float = 0.1, ball_gate: float = 0.5, hold_forward: float = _HOLD_FORWARD_MAX,
                 clock_tolerance: float = 0.25, resync_after: int = 3, bias_rate: float = 0.02) -> None:
        if team not in ("blue", "yellow"):
            raise ValueError(f"team must be 'blue' or 'yellow', got {team!r}")
        self.team: Team = team
        self._attack_setting = attack_positive_x
        self.attack_positive_x = True if attack_positive_x is None else attack_positive_x
        self.field = field if field is not None else Field()
        self.alpha, self.beta = alpha, beta
        self.lost_after = lost_after
        self.min_confidence = min_confidence
        self.ball_gate = ball_gate
        self.stats = VisionStats()
        self._robots: dict[tuple[Team, int], _Track] = {}
        self._ball: _Track | None = None
        self._cam_t: dict[int, float] = {}
        self._t0: float | None = None
        self._t_last: float | None = None
        self.geometry_received = False
        self.hold_forward = hold_forward
        self.clock_tolerance = clock_tolerance
        self.resync_after = resync_after
        self._cam_off: dict[int, float] = {}  # camera -> capture time minus arrival time (learned)
        self._cam_odd: dict[int, list[float]] = {}  # camera -> offsets of consecutive outliers
        self._arrival: float | None = None
        self._bias: dict[tuple[str, int], tuple[float, float]] = {}  # (robot|ball, camera) -> learned offset, m
        self.bias_rate, self.bias_gate, self.bias_max = bias_rate, 0.15, 0.1

    # ---- input -------------------------------------------------------------------------------------

    def feed(self, data: bytes, arrival: float | None = None) -> bool:
        """Decode and use one datagram; returns False (and counts it) if it was dropped.

        ``arrival``: the receiver's clock when it arrived. With it, each camera's offset between capture
        and arrival time is learned; a frame dated more than ``clock_tolerance`` ahead of it is an
        outlier and dropped (the stream after it is not), unless ``resync_after`` frames in a row agree
        on the new offset (the sender restarted or its clock was set). Late frames are used: they waited
        in the socket, or the sender's clock runs slower than ours (grSim under load)."""
        self.stats.packets += 1
        self._arrival = arrival
        pkt = ssl_vision_wrapper_pb2.SSL_WrapperPacket()
        try:
            pkt.ParseFromString(bytes(data))
        except (DecodeError, TypeError, ValueError):
            self.stats.malformed += 1
            return False
        if not pkt.IsInitialized():
            self.stats.malformed += 1
            return False
        return self.feed_packet(pkt)

    def feed_packet(self, pkt: ssl_vision_wrapper_pb2.SSL_WrapperPacket) -> bool:
        """Use a decoded wrapper packet; returns False if nothing in it was usable."""
        used = False
        if pkt.HasField("geometry"):
            try:
                self.field = field_from_geometry(pkt.geometry.field)
                self.geometry_received = True
                self.stats.geometry += 1
                used = True
            except (ValueError, ZeroDivisionError):
                self.stats.bad_geometry += 1
        if pkt.HasField("detection"):
            used = self._detection(pkt.detection) or used
        elif not pkt.HasField("geometry"):
            self.stats.empty += 1
        return used

    def set_sides(self, blue_team_on_positive_half: bool | None) -> None:
        """Referee info: which half the blue goal is on (used only if ``attack_positive_x`` is None)."""
        if self._attack_setting is None and blue_team_on_positive_half is not None:
            ours_on_positive = blue_team_on_positive_half == (self.team == "blue")
            self.attack_positive_x = not ours_on_positive

    def _detection(self, det: ssl_vision_detection_pb2.SSL_DetectionFrame) -> bool:
        t = det.t_capture
        if not math.isfinite(t):
            self.stats.malformed += 1
            return False
        cam = det.camera_id
        if not self._clock_ok(cam, t):
            return False
        prev = self._cam_t.get(cam)
        if prev is not None and t <= prev and prev - t < 1.0:
            self.stats.stale += 1
            return False
        if prev is not None and prev - t >= 1.0 or (self._t_last is not None and self._t_last - t > 1.0):
            self._reset_time()  # the sender restarted (simulator reset, log replay): start over
        self._cam_t[cam] = t
        if self._t0 is None:
            self._t0 = t
        if self._t_last is None or t > self._t_last + 1e-4:  # a new instant: the last one is complete
            self._learn_biases()
        self._t_last = t if self._t_last is None else max(self._t_last, t)
        self.stats.detections += 1
        sides: tuple[tuple[Team, Sequence[ssl_vision_detection_pb2.SSL_DetectionRobot]], ...] = (
            ("yellow", det.robots_yellow), ("blue", det.robots_blue))
        for team, robots in sides:
            if len(robots) > MAX_ROBOTS_PER_TEAM:
                self.stats.dropped_detections += len(robots) - MAX_ROBOTS_PER_TEAM
                robots = robots[:MAX_ROBOTS_PER_TEAM]
            for r in robots:
                if not r.HasField("robot_id") or r.robot_id > MAX_ROBOT_ID or r.confidence < self.min_confidence \
                        or not _finite(r.x, r.y, r.orientation if r.HasField("orientation") else 0.0):
                    self.stats.rejected += 1
                    continue
                key = (team, int(r.robot_id))
                x, y = r.x / 1000.0, r.y / 1000.0
                th = wrap_angle(r.orientation) if r.HasField("orientation") else None
                self._robots[key] = self._measure(self._robots.get(key), "robot", cam, t, x, y, th)
        self._ball_detections(t, det.balls, cam)
        return True

    def _measure(self, tr: _Track | None, kind: str, cam: int, t: float, x: float, y: float,
                 th: float | None) -> _Track:
        """One camera's measurement of an object, corrected by that camera's learned offset, into its track.

        Cameras that see the same object at the same instant disagree by a steady offset (the ER-Force
        simulator: 2 cm toward each camera); each pair's difference teaches the two cameras' offsets (their
        sum kept), applied once the instant is complete. Without it an object seen by one camera only in a
        frame (2 % of robot, 5 % of ball detections) jumped 2 cm: a still ball read up to 0.4 m/s."""
        bx, by = self._bias.get((kind, cam), (0.0, 0.0))
        x, y = x - bx, y - by
        if tr is None:
            tr = _Track(x=x, y=y, t=t, theta=th if th is not None else 0.0)
        else:
            same = abs(t - tr.t) <= 1e-4
            if not tr.update(t, x, y, th, self.alpha, self.beta, self.lost_after):
                return tr  # older than the track
            if not same:
                tr.seen.clear()
        tr.seen.setdefault(cam, (x, y))
        return tr

    def _learn_biases(self) -> None:
        """At a new instant: every track's last instant teaches the offsets of the cameras that saw it (all
        of one instant's measurements are corrected with the same offsets)."""
        tracks = [("robot", tr) for tr in self._robots.values()]
        if self._ball is not None:
            tracks.append(("ball", self._ball))
        for kind, tr in tracks:
            if len(tr.seen) > 1:
                self._learn_bias(kind, tr.seen)
            tr.seen.clear()

    def _learn_bias(self, kind: str, seen: dict[int, tuple[float, float]]) -> None:
        """Move the offsets of every pair of cameras that saw one object at one instant toward their
        (corrected) difference; a difference beyond ``bias_gate`` is not the same object's."""
        cams = sorted(seen)
        for i, a in enumerate(cams):
            for b in cams[i + 1:]:
                ex, ey = seen[a][0] - seen[b][0], seen[a][1] - seen[b][1]
                if math.hypot(ex, ey) > self.bias_gate:
                    continue
                k = 0.5 * self.bias_rate
                for cam, sign in ((a, 1.0), (b, -1.0)):
                    ox, oy = self._bias.get((kind, cam), (0.0, 0.0))
                    ox, oy = ox + sign * k * ex, oy + sign * k * ey
                    n = math.hypot(ox, oy)
                    if n > self.bias_max:
                        ox, oy = ox * self.bias_max / n, oy * self.bias_max / n
                    self._bias[(kind, cam)] = (ox, oy)

    def _clock_ok(self, cam: int, t: float) -> bool:
        """Per-camera clock check (see :meth:`feed`); False: drop this frame as a clock outlier."""
        arrival = self._arrival
        if arrival is None:  # no receiver clock (pure decoding): nothing to compare with
            return True
        off = t - arrival
        ref = self._cam_off.get(cam)
        if ref is None:
            self._cam_off[cam] = off
            return True
        if off - ref <= self.clock_tolerance:
            # within the tolerance, or late: a frame that waited in the socket (the loop was busy) or a
            # simulator clock slower than the wall (grSim under load: 0.75-0.9) is real data, and only a
            # frame dated ahead makes the frames after it look stale; the offset follows both slowly
            self._cam_off[cam] = ref + 0.05 * (off - ref)
            self._cam_odd.pop(cam, None)
            return True
        odd = self._cam_odd.setdefault(cam, [])
        if odd and abs(off - odd[-1]) > self.clock_tolerance:
            odd.clear()
        odd.append(off)
        if len(odd) >= self.resync_after:  # a real jump: learn the new clock
            self._cam_odd.pop(cam, None)
            self.stats.clock_resyncs += 1
            self._cam_off[cam] = off
            self._cam_t.pop(cam, None)
            return True
        self.stats.clock_outliers += 1
        return False

    def _ball_detections(self, t: float, balls: Sequence[ssl_vision_detection_pb2.SSL_DetectionBall],
                         cam: int = 0) -> None:
        cands = []
        bx, by = self._bias.get(("ball", cam), (0.0, 0.0))
        if len(balls) > MAX_BALLS:
            self.stats.dropped_detections += len(balls) - MAX_BALLS
            balls = balls[:MAX_BALLS]
        for b in balls:
            conf, x, y = b.confidence, b.x, b.y
            z = b.z if b.HasField("z") else 0.0
            if conf < self.min_confidence or not _finite(x, y, z):
                self.stats.rejected += 1
                continue
            cands.append((conf, x / 1000.0 - bx, y / 1000.0 - by, max(0.0, z / 1000.0)))
        if not cands:
            return
        bt = self._ball
        if bt is not None and t - bt.t <= self.lost_after:
            px, py = bt.predict(t)
            gate = self.ball_gate + math.hypot(bt.vx, bt.vy) * max(0.0, t - bt.t)
            near = [(math.hypot(c[1] - px, c[2] - py), c) for c in cands]
            near = [nc for nc in near if nc[0] <= gate]
            if not near:
                return  # no detection consistent with the tracked ball: likely a false positive
            _, best = min(near, key=lambda nc: nc[0])
            self._measure(bt, "ball", cam, t, best[1] + bx, best[2] + by, None)
            bt.z = best[3]
        else:
            best = max(cands, key=lambda c: c[0])
            self._ball = self._measure(None, "ball", cam, t, best[1] + bx, best[2] + by, None)
            self._ball.z = best[3]

    def _reset_time(self) -> None:
        self._cam_off.clear()  # the sender's clock restarted: learn its offsets again
        self._cam_odd.clear()
        self._bias.clear()
        self._robots.clear()
        self._ball = None
        self._cam_t.clear()
        self._t0 = None
        self._t_last = None

    # ---- output ------------------------------------------------------------------------------------

    @property
    def has_world(self) -> bool:
        return self._t_last is not None

    @property
    def last_capture(self) -> float | None:
        """The newest capture time of a detection frame used (the sender's clock), None before any."""
        return self._t_last

    def world_state(self) -> WorldState | None:
        """The tracked world at the latest capture time (None before the first detection frame).

        Every object is predicted to that one instant (from its own last capture, with its filtered velocity):
        cameras capture at different instants, and a 5 m/s ball last seen by a camera 8 ms earlier is 4 cm
        behind otherwise. ``t`` is seconds since the first detection frame the tracker used. Robots keep their colours
        (``RobotId("blue", 3)``); ``has_ball`` is estimated from the ball's position in front of a robot.
        Before vision has seen the ball it sits at the centre spot and ``game.ball_seen`` is False.
        """
        if self._t_last is None or self._t0 is None:
            return None
        now = self._t_last
        s = 1.0 if self.attack_positive_x else -1.0
        turn = 0.0 if self.attack_positive_x else math.pi
        bt = self._ball
        game = RUNNING
        if bt is None:  # never seen: a placeholder at the centre spot, flagged so that nothing chases it
            ball, game = BallState(0.0, 0.0), BALL_UNSEEN
        elif now - bt.t > self.lost_after:
            ball = BallState(s * bt.x, s * bt.y, 0.0, 0.0, 0.0)
        else:
            bx, by = bt.predict(now)
            ball = BallState(s * bx, s * by, s * bt.vx, s * bt.vy, bt.z)
        robots: dict[RobotId, RobotState] = {}
        for (team, rid), tr in sorted(self._robots.items()):
            dt = now - tr.t
            if dt > self.lost_after:
                continue
            px, py = tr.predict(now)
            x, y, th = s * px, s * py, wrap_angle(tr.theta + tr.w * max(0.0, dt) + turn)
            robots[RobotId(team, rid)] = RobotState(x=x, y=y, theta=th, vx=s * tr.vx, vy=s * tr.vy, w=tr.w,
                                                    has_ball=bt is not None and self._holds(x, y, th, ball))
        return WorldState(t=now - self._t0, ball=ball, robots=robots, game=game)

    def _holds(self, x: float, y: float, th: float, ball: BallState) -> bool:
        dx, dy = ball.x - x, ball.y - y
        fwd = dx * math.cos(th) + dy * math.sin(th)
        lat = -dx * math.sin(th) + dy * math.cos(th)
        return (_HOLD_FORWARD_MIN <= fwd <= self.hold_forward and abs(lat) <= _HOLD_LATERAL
                and ball.z <= _HOLD_MAX_Z)


class VisionReceiver:
    """Non-blocking receiver of vision datagrams (multicast group or unicast address)."""

    def __init__(self, address: UdpAddress | str = f"udp://{VISION_DEFAULT_GROUP}:{VISION_DEFAULT_PORT}",
                 sock: socket.socket | None = None) -> None:
        self.address = address if isinstance(address, UdpAddress) else \
            parse_udp_url(address, VISION_DEFAULT_GROUP, VISION_DEFAULT_PORT)
        self._sock: socket.socket | None = sock if sock is not None else receiver_socket(self.address)

    @property
    def local_port(self) -> int:
        assert self._sock is not None
        return int(self._sock.getsockname()[1])

    def poll(self) -> list[bytes]:
        """All datagrams received since the last call (never blocks)."""
        return drain(self._sock) if self._sock is not None else []

    def wait(self, timeout: float) -> None:
        """Block until a datagram is ready or ``timeout`` s passed."""
        if self._sock is None:
            time.sleep(max(0.0, timeout))
            return
        try:
            select.select([self._sock], [], [], max(0.0, timeout))
        except (OSError, ValueError):  # closed meanwhile
            pass

    def close(self) -> None:
        if self._sock is not None:
            self._sock.close()
        self._sock = None


@dataclass(slots=True)
class VisionSource:
    """World source for the control loop: drains a receiver into a tracker every frame.

    ``poll(now)`` returns the latest tracked world (None before any detection); ``last_update()`` is the
    clock time at which the last usable detection packet arrived, which the loop's watchdog watches.
    """

    tracker: VisionTracker
    receiver: VisionReceiver | None = None
    contact_fresh: float = 0.25  # s a per-frame ball-contact report (SSL simulation) stays valid
    _last: float | None = field(default=None, init=False)
    _contact: dict[int, tuple[bool, float, bool]] = field(default_factory=dict, init=False)  # id -> (v, t, state)
    feedback_used: int = field(default=0, init=False)  # robot-frames whose has_ball feedback changed
    feedback_reports: int = field(default=0, init=False)  # ball-contact reports of our robots received

    def feed(self, datagrams: Iterable[bytes], now: float) -> None:
        """Use what arrived; over ``MAX_PACKETS_PER_POLL`` datagrams only the newest are decoded (the rest are
        counted in ``stats.dropped_packets``): a flood costs the loop a bounded time per frame."""
        datagrams = list(datagrams)
        if len(datagrams) > MAX_PACKETS_PER_POLL:
            self.tracker.stats.dropped_packets += len(datagrams) - MAX_PACKETS_PER_POLL
            self.tracker.stats.packets += len(datagrams) - MAX_PACKETS_PER_POLL
            datagrams = datagrams[-MAX_PACKETS_PER_POLL:]
        for d in datagrams:
            before = self.tracker.stats.detections
            self.tracker.feed(d, arrival=now)
            if self.tracker.stats.detections != before:
                self._last = now

    def on_feedback(self, fb: Feedback, now: float) -> None:
        """Robot feedback feeds ``has_ball``: SSL-simulation ``dribbler_ball_contact`` (sent with every
        answer, valid ``contact_fresh`` s) and grSim's ``infrared`` (sent on change, valid until the next)."""
        for r in fb.robots:
            if r.team is not None and r.team != self.tracker.team:
                continue
            if r.ball_contact is not None:
                self._contact[r.id] = (r.ball_contact, now, False)
            elif r.infrared is not None:
                self._contact[r.id] = (r.infrared, now, True)
            else:
                continue
            self.feedback_reports += 1

    def poll(self, now: float) -> WorldState | None:
        if self.receiver is not None:
            self.feed(self.receiver.poll(), now)
        ws = self.tracker.world_state()
        if ws is None or not self._contact:
            return ws
        team = self.tracker.team
        robots = dict(ws.robots)
        changed = False
        for rid, (v, t, is_state) in self._contact.items():
            key = RobotId(team, rid)
            st = robots.get(key)
            if st is None or (not is_state and now - t > self.contact_fresh) or st.has_ball == v:
                continue
            robots[key] = RobotState(st.x, st.y, st.theta, st.vx, st.vy, st.w, v)
            self.feedback_used += 1
            changed = True
        return WorldState(ws.t, ws.ball, robots, ws.game) if changed else ws

    def status(self) -> str:
        """The vision counters, and with robot feedback how many ball-contact reports came and how many
        robot-frames they changed ``has_ball`` in (nothing there: the simulator sends no feedback here)."""
        text = self.tracker.stats.text()
        if self.feedback_reports:
            text += f"; feedback {self.feedback_reports} reports, has_ball changed {self.feedback_used}"
        return text

    def last_update(self) -> float | None:
        return self._last

    def capture_time(self, now: float) -> float | None:
        """Drain the receiver; the newest capture time used (s, the sender's clock), None before any.

        The loop's frames follow it (``run_loop(pace=...)``): one frame per simulator step, even when the
        simulator runs slower than real time."""
        if self.receiver is not None:
            self.feed(self.receiver.poll(), now)
        return self.tracker.last_capture

    def wait(self, timeout: float) -> None:
        """Block until vision input may have arrived, at most ``timeout`` s."""
        if self.receiver is not None and hasattr(self.receiver, "wait"):
            self.receiver.wait(timeout)
        else:
            time.sleep(max(0.0, timeout))

    def on_referee(self, blue_team_on_positive_half: bool | None) -> None:
        self.tracker.set_sides(blue_team_on_positive_half)

    def close(self) -> None:
        if self.receiver is not None:
            self.receiver.close()


def open_vision_source(url: str, team: Team, *, attack_positive_x: bool | None = True,
                       **tracker_options: float) -> VisionSource:
    """A :class:`VisionSource` listening on a ``udp://GROUP:PORT[?iface=ADDR]`` URL (``--vision``).

    Defaults: group 224.5.23.2, port 10006 (SSL-Vision); grSim publishes on 10020.
    """
    receiver = VisionReceiver(parse_udp_url(url, VISION_DEFAULT_GROUP, VISION_DEFAULT_PORT))
    tracker = VisionTracker(team, attack_positive_x=attack_positive_x, **tracker_options)  # type: ignore[arg-type]
    return VisionSource(tracker=tracker, receiver=receiver)


def encode_detection(t_capture: float, *, camera_id: int = 0, frame_number: int = 0,
                     robots: Iterable[tuple[RobotId, float, float, float]] = (),
                     balls: Iterable[tuple[float, float]] = (), confidence: float = 1.0) -> bytes:
    """An ``SSL_WrapperPacket`` with one detection frame, from metres/radians (for tests and fake senders).

    ``robots``: (RobotId, x, y, orientation); ``balls``: (x, y). Coordinates are SSL-Vision's (not flipped).
    """
    p = ssl_vision_wrapper_pb2.SSL_WrapperPacket()
    d = p.detection
    d.frame_number, d.t_capture, d.t_sent, d.camera_id = frame_number, t_capture, t_capture, camera_id
    for rid, x, y, o in robots:
        side = d.robots_blue if rid.team == "blue" else d.robots_yellow
        side.add(confidence=confidence, robot_id=rid.id, x=x * 1000.0, y=y * 1000.0, orientation=o,
                 pixel_x=0, pixel_y=0)
    for x, y in balls:
        d.balls.add(confidence=confidence, x=x * 1000.0, y=y * 1000.0, pixel_x=0, pixel_y=0)
    return p.SerializeToString()


def encode_geometry(f: Field) -> bytes:
    """An ``SSL_WrapperPacket`` with the geometry of ``f`` (millimetres)."""
    p = ssl_vision_wrapper_pb2.SSL_WrapperPacket()
    g = p.geometry.field
    g.field_length, g.field_width = round(f.length * 1000), round(f.width * 1000)
    g.goal_width, g.goal_depth = round(f.goal_width * 1000), round(f.goal_depth * 1000)
    g.boundary_width, g.boundary_width_goal_line = round(f.margin_touch * 1000), round(f.margin_goal * 1000)
    g.penalty_area_depth, g.penalty_area_width = round(f.defense_depth * 1000), round(f.defense_width * 1000)
    g.center_circle_radius = round(f.center_radius * 1000)
    return p.SerializeToString()
