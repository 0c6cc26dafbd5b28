"""Immutable body parameters of the simulated world: validated robot and ball specs with documented defaults.

Units are SI (m, s, kg, rad). Every number must be finite; masses, radii and limits must be positive.
Invalid specs raise ``pydantic.ValidationError``; :func:`format_validation_error` turns one into a single
human-readable line that names the offending field(s), e.g.
``invalid RobotSpec: mass: must be > 0 (got -1.0)``.

Contact coefficients combine the way Chipmunk combines them: the restitution (and friction) of a pair of
bodies is the *product* of the two bodies' values. Walls and goals have restitution 1 and friction 1, so
a ball-wall bounce uses ``BallSpec.restitution`` and a robot-wall contact ``RobotSpec.restitution``, while a
ball-robot contact uses their product.
"""

from __future__ import annotations

import math
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

__all__ = ["RobotSpec", "BallSpec", "format_validation_error", "SpecError"]


class SpecError(ValueError):
    """A spec could not be built; the message is one human-readable line."""


def _pos(default: float, doc: str) -> Any:
    return Field(default, gt=0, allow_inf_nan=False, description=doc)


def _nonneg(default: float, doc: str) -> Any:
    return Field(default, ge=0, allow_inf_nan=False, description=doc)


class _Spec(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False, validate_default=True)

    @classmethod
    def build(cls, **values: Any) -> Any:
        """Like the constructor, but raise :class:`SpecError` with a one-line message instead."""
        try:
            return cls(**values)
        except ValidationError as e:
            raise SpecError(format_validation_error(e)) from None


class RobotSpec(_Spec):
    """An SSL robot: a 0.09 m cylinder with a flat front (the dribbler and kicker), plus its firmware limits.

    The body is a polygon approximating the circle of ``radius``, cut by a chord at ``center_to_dribbler``
    in front of the centre. Motion limits are enforced by the velocity servo inside the world
    (desired velocity -> force and torque), as the robot firmware does.
    """

    radius: float = _pos(0.09, "body radius, m (SSL: fits a 0.18 m wide cylinder)")
    center_to_dribbler: float = _pos(0.073, "centre to the flat front face, m")
    mass: float = _pos(2.5, "kg")
    inertia: float | None = Field(
        default=None, gt=0, allow_inf_nan=False,
        description="moment of inertia, kg m^2; None: that of the uniform body shape (about 0.5 m r^2)")
    polygon_arc_vertices: int = Field(default=16, ge=6, le=64,
                                      description="vertices approximating the round back")
    max_speed: float = _pos(3.0, "top linear speed the servo will command, m/s")
    max_accel: float = _pos(4.0, "linear acceleration limit when speeding up, m/s^2 (teams use 3-6)")
    max_decel: float = _pos(5.0, "linear deceleration limit when braking, m/s^2")
    max_angular_speed: float = _pos(20.0, "rad/s")
    max_angular_accel: float = _pos(50.0, "rad/s^2")
    max_kick_speed: float = _pos(6.5, "straight kick speed clamp, m/s (SSL ball speed limit 6.5 m/s)")
    max_chip_speed: float = _pos(4.0, "chip kick launch speed clamp (3D), m/s")
    chip_angle: float = Field(default=math.radians(45.0), gt=0, lt=math.pi / 2, allow_inf_nan=False,
                              description="chip launch angle above the ground, rad")
    kick_recharge_time: float = _nonneg(0.1, "s after a kick before the kicker can fire again")
    dribbler_width: float = _pos(0.07, "width of the break-beam / possession box across the front, m")
    possession_depth: float = _pos(0.012, "how far beyond touching the face the ball still counts as held, m")
    dribbler_max_accel: float = _pos(
        8.0,
        "strongest acceleration the dribbler can impose on a held ball, m/s^2. A held ball follows the "
        "dribbler point (robot acceleration, centripetal w^2 r, turning v*w); when following needs more, the "
        "ball slips and is lost. Default: about w = 9 rad/s on the spot, or 2 m/s while turning at 4 rad/s.")
    dribbler_release_margin: float = _pos(0.02, "extra distance before a held ball counts as lost, m")
    friction: float = _nonneg(0.3, "Coulomb friction coefficient of the body surface (product rule)")
    restitution: float = Field(default=0.5, ge=0, le=1, allow_inf_nan=False,
                               description="bounciness (product rule)")
    linear_damping: float = _nonneg(0.0, "extra viscous damping of linear velocity, 1/s")
    angular_damping: float = _nonneg(0.0, "extra viscous damping of angular velocity, 1/s")

    @model_validator(mode="after")
    def _geometry(self) -> RobotSpec:
        if self.center_to_dribbler >= self.radius:
            raise ValueError(
                f"center_to_dribbler ({self.center_to_dribbler}) must be smaller than radius ({self.radius})")
        half_chord = math.sqrt(self.radius**2 - self.center_to_dribbler**2)
        if self.dribbler_width / 2 > half_chord + 1e-12:
            raise ValueError(
                f"dribbler_width ({self.dribbler_width}) is wider than the flat front "
                f"({2 * half_chord:.4f} m)")
        return self

    @property
    def front_half_width(self) -> float:
        """Half the length of the flat front face, m."""
        return math.sqrt(self.radius**2 - self.center_to_dribbler**2)


class BallSpec(_Spec):
    """The ball: an orange golf ball with a two-phase rolling model.

    After a kick (or any push that speeds it up) the ball first *slides* with ``sliding_decel``; once its
    speed has dropped to ``switch_ratio`` times the speed it started sliding at, it *rolls* with
    ``rolling_decel``. A chipped ball flies ballistically (``gravity``), does not touch robots while in the
    air, and bounces on landing with ``bounce_restitution`` until the vertical speed is below
    ``min_bounce_speed``.
    """

    radius: float = _pos(0.0215, "m (0.043 m diameter)")
    mass: float = _pos(0.046, "kg")
    sliding_decel: float = _pos(3.0, "deceleration while sliding, m/s^2")
    rolling_decel: float = _pos(0.5, "deceleration while rolling, m/s^2 (SSL models use 0.35-0.7)")
    switch_ratio: float = Field(default=0.7, gt=0, lt=1, allow_inf_nan=False,
                                description="sliding -> rolling when speed <= switch_ratio * start speed")
    restitution: float = Field(default=0.6, ge=0, le=1, allow_inf_nan=False,
                               description="bounciness (product rule)")
    friction: float = _nonneg(0.2, "Coulomb friction coefficient of the surface (product rule)")
    damping: float = _nonneg(0.0, "extra viscous (air) damping, 1/s")
    gravity: float = _pos(9.81, "m/s^2, for chip flights")
    bounce_restitution: float = Field(default=0.5, ge=0, lt=1, allow_inf_nan=False,
                                      description="vertical speed kept when a chipped ball lands")
    min_bounce_speed: float = _pos(0.5, "below this vertical speed a landing ball stays on the ground, m/s")

    @property
    def moment(self) -> float:
        """Moment of inertia of a solid sphere, kg m^2."""
        return 0.4 * self.mass * self.radius**2


def format_validation_error(err: ValidationError) -> str:
    """One line naming the model and every offending field.

    Example: ``invalid RobotSpec: mass: must be > 0.0 (got -1)``.
    """
    parts = []
    for e in err.errors():
        loc = ".".join(str(x) for x in e.get("loc", ())) or "(spec)"
        msg = str(e.get("msg", "invalid"))
        ctx = e.get("ctx") or {}
        etype = e.get("type", "")
        if etype == "greater_than":
            msg = f"must be > {ctx.get('gt')}"
        elif etype == "greater_than_equal":
            msg = f"must be >= {ctx.get('ge')}"
        elif etype == "less_than":
            msg = f"must be < {ctx.get('lt')}"
        elif etype == "less_than_equal":
            msg = f"must be <= {ctx.get('le')}"
        elif etype == "finite_number":
            msg = "must be a finite number (no NaN or infinity)"
        elif etype == "extra_forbidden":
            msg = "unknown field"
        elif msg.startswith("Value error, "):
            msg = msg[len("Value error, "):]
        if "input" in e and etype != "value_error" and loc != "(spec)":
            msg += f" (got {e['input']!r})"
        parts.append(f"{loc}: {msg}" if loc != "(spec)" else msg)
    return f"invalid {err.title}: " + "; ".join(parts)
