"""``tactic run --place``: put a scene's start state into the simulator and wait until vision shows it.

grSim: a ``grSim_Packet{replacement}`` on its command port (robots x, y in m, ``dir`` in degrees, the ball
x, y, vx, vy; ``turnon: false`` takes a robot off the field). SSL simulation protocol (ER-Force simulator,
grSim): ``SimulatorCommand{control{teleport_robot, teleport_ball}}`` on the simulator control port 10300
(``present: false`` takes a robot off the field). Positions are SSL-Vision's (the tracker's frame turned
back when we attack toward -x).
"""

from __future__ import annotations

import math
import socket
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass

from google.protobuf.message import DecodeError

from runtime.world.types import RobotId, Team, WorldState

from .proto import grSim_Packet_pb2, ssl_gc_common_pb2, ssl_simulation_control_pb2
from .sslsim import SSLSIM_CONTROL_PORT, error_message
from .udp import drain

Pose = tuple[float, float, float]  # x, y (m), heading (rad), SSL-Vision frame


@dataclass(frozen=True, slots=True)
class Placement:
    """Where everything goes (SSL-Vision frame), and which robots leave the field."""

    robots: dict[RobotId, Pose]
    ball: tuple[float, float]
    off: tuple[RobotId, ...]


def placement_from_scene(start: WorldState, *, team: Team, attack_positive_x: bool,
                         seen: Iterable[RobotId] = (), ids_per_team: int = 16) -> Placement:
    """The scene's start (``start``: our robots blue, attacking +x, as scenes are written) for our ``team``
    colour and side; every other robot that vision showed or that a simulator may have (ids below
    ``ids_per_team``) goes off the field."""
    other: Team = "yellow" if team == "blue" else "blue"
    s = 1.0 if attack_positive_x else -1.0
    robots: dict[RobotId, Pose] = {}
    for rid, st in start.robots.items():
        colour = team if rid.team == "blue" else other
        th = st.theta if attack_positive_x else st.theta + math.pi
        robots[RobotId(colour, rid.id)] = (s * st.x, s * st.y, math.atan2(math.sin(th), math.cos(th)))
    pool = set(seen) | {RobotId(c, i) for c in ("blue", "yellow") for i in range(ids_per_team)}
    off = tuple(sorted(r for r in pool if r not in robots))
    return Placement(robots, (s * start.ball.x, s * start.ball.y), off)


def off_field_spot(rid: RobotId) -> tuple[float, float]:
    """Where a robot taken off the field is parked (grSim: ``turnon: false`` leaves an invisible obstacle at
    the replacement's x, y, which at (0, 0) stopped a rolling ball): one spot per robot, 20 m out."""
    return (20.0 + rid.id, 20.0 if rid.team == "blue" else 25.0)


def encode_grsim_replacement(p: Placement) -> bytes:
    """A ``grSim_Packet`` with a replacement: the robots at their poses (turned on), the others turned off,
    the ball at rest."""
    pkt = grSim_Packet_pb2.grSim_Packet()
    rep = pkt.replacement
    for rid, (x, y, th) in sorted(p.robots.items()):
        rep.robots.add(x=x, y=y, dir=math.degrees(th), id=rid.id, yellowteam=rid.team == "yellow", turnon=True)
    for rid in p.off:
        # grSim keeps a turned-off robot as an invisible body where it is placed: far outside the walls
        x, y = off_field_spot(rid)
        rep.robots.add(x=x, y=y, dir=0.0, id=rid.id, yellowteam=rid.team == "yellow", turnon=False)
    rep.ball.x, rep.ball.y, rep.ball.vx, rep.ball.vy = p.ball[0], p.ball[1], 0.0, 0.0
    return pkt.SerializeToString()


def encode_simulator_teleport(p: Placement) -> bytes:
    """A ``SimulatorCommand`` teleporting the robots (``present``) and the ball, the others not present."""
    cmd = ssl_simulation_control_pb2.SimulatorCommand()
    ctl = cmd.control
    blue, yellow = ssl_gc_common_pb2.Team.Value("BLUE"), ssl_gc_common_pb2.Team.Value("YELLOW")
    for rid, (x, y, th) in sorted(p.robots.items()):
        t = ctl.teleport_robot.add(x=x, y=y, orientation=th, v_x=0.0, v_y=0.0, v_angular=0.0, present=True)
        t.id.id, t.id.team = rid.id, yellow if rid.team == "yellow" else blue
    for rid in p.off:
        x, y = off_field_spot(rid)
        t = ctl.teleport_robot.add(x=x, y=y, orientation=0.0, present=False)
        t.id.id, t.id.team = rid.id, yellow if rid.team == "yellow" else blue
    b = ctl.teleport_ball
    b.x, b.y, b.z, b.vx, b.vy, b.vz = p.ball[0], p.ball[1], 0.0, 0.0, 0.0, 0.0
    return cmd.SerializeToString()


def placement_sender(radio_kind: str, host: str, port: int | None) -> Callable[[Placement], None]:
    """How to place for a ``--radio`` kind: grSim replacement to its command port ``port`` (20011), or
    for ``sslsim`` the simulator control port ``port`` (10300)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setblocking(False)
    if radio_kind == "grsim":
        addr, encode = (host, port or 20011), encode_grsim_replacement
    elif radio_kind == "sslsim":
        addr, encode = (host, port or SSLSIM_CONTROL_PORT), encode_simulator_teleport
    else:
        sock.close()
        raise ValueError(f"--place needs a simulator radio (grsim:// or sslsim://), not {radio_kind}")

    def send(p: Placement) -> None:
        try:
            sock.sendto(encode(p), addr)
        except OSError:
            pass  # retried until vision confirms or the wait times out

    def answers() -> list[str]:
        """What the simulator answered since the last call (the ER-Force simulator answers a
        ``SimulatorCommand`` only with errors, e.g. ``CREATE_UNSPEC_ROBOT`` for an id it has no robot for)."""
        return [text for data in drain(sock) if (text := simulator_response_text(data))]

    send.close = sock.close  # type: ignore[attr-defined]
    send.answers = answers  # type: ignore[attr-defined]
    return send


def simulator_response_text(data: bytes) -> str:
    """The errors of a ``SimulatorResponse`` as one line (``CODE: message; ...``), "" if it has none or does
    not decode (grSim's command port sends nothing back)."""
    msg = ssl_simulation_control_pb2.SimulatorResponse()
    try:
        msg.ParseFromString(data)
    except DecodeError:
        return ""
    texts = ((e.code, error_message(e)) for e in msg.errors)
    return "; ".join(f"{code}: {text}" if text else code for code, text in texts if code or text)


def placement_error(p: Placement, ws: WorldState | None, pos_tol: float = 0.05,
                    angle_tol: float = 0.15) -> str | None:
    """None when vision (``ws`` in SSL-Vision coordinates) shows the placement; else what is still wrong."""
    if ws is None:
        return "no vision frame yet"
    for rid, (x, y, th) in sorted(p.robots.items()):
        st = ws.robots.get(rid)
        if st is None:
            return f"{rid} not seen"
        d = math.hypot(st.x - x, st.y - y)
        da = abs(math.atan2(math.sin(st.theta - th), math.cos(st.theta - th)))
        if d > pos_tol or da > angle_tol:
            return f"{rid} at ({st.x:.2f}, {st.y:.2f}) m, {math.degrees(st.theta):.0f} deg, not at " \
                   f"({x:.2f}, {y:.2f}) m, {math.degrees(th):.0f} deg"
    bd = math.hypot(ws.ball.x - p.ball[0], ws.ball.y - p.ball[1])
    if bd > pos_tol:
        return f"ball at ({ws.ball.x:.2f}, {ws.ball.y:.2f}) m, not at ({p.ball[0]:.2f}, {p.ball[1]:.2f}) m"
    extra = sorted(r for r in ws.robots if r not in p.robots)
    if extra:
        return f"{len(extra)} other robots still on the field ({', '.join(map(str, extra[:4]))}...)"
    return None


def unflip(ws: WorldState, attack_positive_x: bool) -> WorldState:
    """A tracker world (turned so that we attack +x) back in SSL-Vision coordinates."""
    if attack_positive_x:
        return ws
    from runtime.stp.team import mirror_world

    return mirror_world(ws)


def robots_of(ws: WorldState | None) -> Mapping[RobotId, object]:
    return ws.robots if ws is not None else {}
