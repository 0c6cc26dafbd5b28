"""The per-robot, per-frame radio command and its limits.

A :class:`RobotCommand` is what every transport sends: robot-frame velocities (forward, left, angular),
kicker and dribbler. :func:`build_command` makes one from a :class:`~runtime.world.types.RobotAction`
(converting field-frame velocities with the robot's heading) and :func:`clamp_command` keeps every value
finite and inside :class:`CommandLimits`, counting what it had to change in :class:`ClampStats`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field, replace
from typing import Any

from runtime.world.types import RobotAction, RobotId, WorldState


@dataclass(frozen=True, slots=True)
class CommandLimits:
    """Physical limits a command is clamped to (SSL-typical defaults; SI units)."""

    max_speed: float = 3.0  # m/s, norm of (forward, left)
    max_angular: float = 20.0  # rad/s
    max_kick: float = 6.5  # m/s, straight kick ball speed
    max_chip: float = 4.0  # m/s, chip ball speed

    @staticmethod
    def from_spec(spec: Any) -> CommandLimits:
        """Take limits from a robot-spec-like object; missing attributes keep the defaults.

        Accepted attribute names: ``max_speed``/``max_linear_speed``, ``max_angular``/``max_angular_speed``,
        ``max_kick``/``max_kick_speed``, ``max_chip``/``max_chip_speed``.
        """
        d = CommandLimits()

        def pick(*names: str, default: float) -> float:
            for n in names:
                v = getattr(spec, n, None)
                if isinstance(v, int | float) and math.isfinite(v) and v > 0:
                    return float(v)
            return default

        return CommandLimits(
            max_speed=pick("max_speed", "max_linear_speed", "max_velocity", default=d.max_speed),
            max_angular=pick("max_angular", "max_angular_speed", "max_omega", default=d.max_angular),
            max_kick=pick("max_kick", "max_kick_speed", default=d.max_kick),
            max_chip=pick("max_chip", "max_chip_speed", default=d.max_chip),
        )


@dataclass(frozen=True, slots=True)
class RobotCommand:
    """One robot's radio command for one frame (robot frame, SI units).

    ``forward`` is along the robot's heading (toward the dribbler), ``left`` is 90 degrees
    counter-clockwise of it, ``angular`` is counter-clockwise. ``kick_speed`` > 0 fires the kicker this
    frame with that ball speed; ``chip`` makes it a chip kick.
    """

    id: int
    forward: float = 0.0
    left: float = 0.0
    angular: float = 0.0
    kick_speed: float = 0.0
    chip: bool = False
    dribbler: bool = False

    @property
    def is_stop(self) -> bool:
        return (self.forward == 0.0 and self.left == 0.0 and self.angular == 0.0 and self.kick_speed == 0.0
                and not self.dribbler)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> RobotCommand:
        return RobotCommand(id=int(d["id"]), forward=float(d.get("forward", 0.0)),
                            left=float(d.get("left", 0.0)),
                            angular=float(d.get("angular", 0.0)), kick_speed=float(d.get("kick_speed", 0.0)),
                            chip=bool(d.get("chip", False)), dribbler=bool(d.get("dribbler", False)))

    def to_action(self) -> RobotAction:
        """The equivalent robot-frame :class:`RobotAction` (what a simulated world is stepped with)."""
        return RobotAction(vx=self.forward, vy=self.left, w=self.angular, frame="robot",
                           kick_speed=self.kick_speed, chip=self.chip, dribbler=self.dribbler)


def stop_command(robot_id: int) -> RobotCommand:
    """Zero velocity, no kick, dribbler off."""
    return RobotCommand(id=robot_id)


@dataclass(slots=True)
class ClampStats:
    """How often values had to be changed to make commands safe (cumulative)."""

    commands: int = 0  # commands built or clamped
    speed: int = 0  # linear speed above max_speed (scaled down, direction kept)
    angular: int = 0  # |angular| above max_angular
    kick: int = 0  # kick speed above the straight/chip maximum, or negative
    nonfinite: int = 0  # commands that carried NaN or +-inf (the offending values were zeroed)
    no_heading: int = 0  # field-frame action for a robot whose heading is unknown (sent as a stop)
    by_robot: dict[int, int] = field(default_factory=dict)  # clamp events per robot id

    @property
    def total(self) -> int:
        return self.speed + self.angular + self.kick + self.nonfinite + self.no_heading

    def _hit(self, robot: int) -> None:
        self.by_robot[robot] = self.by_robot.get(robot, 0) + 1

    def summary(self) -> str:
        return (f"{self.total} clamp(s) in {self.commands} command(s): speed {self.speed},"
                f" angular {self.angular}, kick {self.kick}, non-finite {self.nonfinite},"
                f" no heading {self.no_heading}")


def _finite(v: float) -> bool:
    return isinstance(v, int | float) and math.isfinite(v)


_SLACK = 1.0 + 1e-9
"""A value within a relative 1e-9 of its limit is at the limit: a controller's speed computed as exactly the limit
often comes out 1 ulp above it (3.0000000000000004 m/s), which is rounding, not a command to clamp and count."""


def clamp_command(cmd: RobotCommand, limits: CommandLimits, stats: ClampStats | None = None) -> RobotCommand:
    """Return ``cmd`` with every value finite and within ``limits``; count changes in ``stats``."""
    st = stats if stats is not None else ClampStats()
    st.commands += 1
    fwd, left, ang, kick = cmd.forward, cmd.left, cmd.angular, cmd.kick_speed
    bad = False
    if not (_finite(fwd) and _finite(left)):
        # an unusable direction: drop the whole linear velocity rather than drive sideways at full speed
        fwd, left, bad = 0.0, 0.0, True
    if not _finite(ang):
        ang, bad = 0.0, True
    if not _finite(kick):
        kick, bad = 0.0, True
    if bad:
        st.nonfinite += 1
        st._hit(cmd.id)
    speed = math.hypot(fwd, left)
    if speed > limits.max_speed * _SLACK:
        k = limits.max_speed / speed
        fwd, left = fwd * k, left * k
        st.speed += 1
        st._hit(cmd.id)
    if abs(ang) > limits.max_angular * _SLACK:
        ang = math.copysign(limits.max_angular, ang)
        st.angular += 1
        st._hit(cmd.id)
    kmax = limits.max_chip if cmd.chip else limits.max_kick
    if kick < 0.0 or kick > kmax * _SLACK:
        kick = min(max(kick, 0.0), kmax)
        st.kick += 1
        st._hit(cmd.id)
    if (fwd, left, ang, kick) == (cmd.forward, cmd.left, cmd.angular, cmd.kick_speed):
        return cmd
    return replace(cmd, forward=float(fwd), left=float(left), angular=float(ang), kick_speed=float(kick))


def field_to_robot(vx: float, vy: float, heading: float) -> tuple[float, float]:
    """Rotate a field-frame velocity into the robot frame of a robot facing ``heading`` (rad)."""
    c, s = math.cos(heading), math.sin(heading)
    return (vx * c + vy * s, -vx * s + vy * c)


def robot_to_field(forward: float, left: float, heading: float) -> tuple[float, float]:
    """Inverse of :func:`field_to_robot`."""
    c, s = math.cos(heading), math.sin(heading)
    return (forward * c - left * s, forward * s + left * c)


def build_command(robot_id: int, action: RobotAction, heading: float | None, limits: CommandLimits,
                  stats: ClampStats | None = None) -> RobotCommand:
    """Turn a :class:`RobotAction` into a clamped :class:`RobotCommand`.

    ``heading`` is the robot's current orientation (field frame, rad); it is needed only for
    ``frame="field"`` actions. A field-frame action with an unknown or non-finite heading becomes a stop
    (counted as ``no_heading``): a wrong rotation would drive the robot in an arbitrary direction.
    """
    st = stats if stats is not None else ClampStats()
    kick = float(action.kick_speed) if action.kick_speed else 0.0
    if action.frame == "field":
        if heading is None or not _finite(heading):
            st.no_heading += 1
            st.commands += 1
            st._hit(robot_id)
            return stop_command(robot_id)
        fwd, left = field_to_robot(action.vx, action.vy, heading)
    else:
        fwd, left = action.vx, action.vy
    cmd = RobotCommand(id=robot_id, forward=fwd, left=left, angular=action.w, kick_speed=kick,
                       chip=bool(action.chip), dribbler=bool(action.dribbler))
    return clamp_command(cmd, limits, st)


def build_commands(actions: Mapping[RobotId, RobotAction], world: WorldState | None, team: str,
                   limits: CommandLimits, stats: ClampStats | None = None) -> list[RobotCommand]:
    """Build commands for the robots of ``team`` in ``actions`` (others are ignored), sorted by id."""
    out: list[RobotCommand] = []
    robots = world.robots if world is not None else {}
    for rid in sorted(actions):
        if rid.team != team:
            continue
        st = robots.get(rid)
        out.append(build_command(rid.id, actions[rid], st.theta if st is not None else None, limits, stats))
    return out


def stop_all(ids: Iterable[int]) -> list[RobotCommand]:
    """Stop commands for every id given (sorted, deduplicated)."""
    return [stop_command(i) for i in sorted(set(ids))]
