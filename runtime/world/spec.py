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

__all__ = ["RobotSpec", "BallSpec", "LoopSpec", "WorldSpec", "format_validation_error", "SpecError", "SpecFileError",
           "parse_spec_text", "load_spec_file", "dump_spec_text"]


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
    kick_gain: float = Field(default=1.0, gt=0, le=2, allow_inf_nan=False,
                             description="ball speed the kicker gives per commanded m/s (calibrated; applied "
                             "after the max_kick_speed clamp)")
    dribbler_width: float = _pos(0.07, "width of the break-beam / possession box across the front, m")
    possession_depth: float = _pos(0.012, "how far beyond touching the face the ball still counts as held, m")
    dribbler_max_accel: float = _pos(
        8.0,
        "strongest acceleration the dribbler can impose on a held ball, m/s^2. A held ball follows the "
        "dribbler point (robot acceleration, centripetal w^2 r, turning v*w); when following needs more, the "
        "ball slips and is lost. Default: about w = 9 rad/s on the spot, or 2 m/s while turning at 4 rad/s.")
    dribbler_release_margin: float = _pos(0.02, "extra distance before a held ball counts as lost, m")
    dribbler_hold_distance: float | None = Field(
        default=None, gt=0, allow_inf_nan=False,
        description="robot centre to the centre of a held ball, m (calibrated); None: the ball touches the "
        "flat face. Must lie inside the possession box (face to face + ball radius + possession_depth)")
    command_delay: float = Field(default=0.0, ge=0, le=1.0, allow_inf_nan=False,
                                 description="s from a command to its effect on the robot (radio + firmware; "
                                 "calibrated); 0: commands act at once")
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


# ---------------------------------------------------------------------------------------------------------------
# Spec files (docs/calibration.md): what `tactic calibrate` writes and scenes / `tactic run --spec` load.

SPEC_FORMAT = 1
_SECTIONS = ("robot", "ball", "loop")


class LoopSpec(_Spec):
    """Timing of the control loop around the world (not a body property)."""

    vision_delay: float = Field(default=0.0, ge=0, le=1.0, allow_inf_nan=False,
                                description="s from a camera capture to the frame reaching the planner; "
                                "`tactic run` predicts the world forward by this plus the command delay")


class WorldSpec(_Spec):
    """Everything a spec file sets: the robot and ball specs and the loop timing, plus free-form notes."""

    robot: RobotSpec = RobotSpec()
    ball: BallSpec = BallSpec()
    loop: LoopSpec = LoopSpec()

    @model_validator(mode="after")
    def _held_ball_inside_box(self) -> WorldSpec:
        r = self.robot
        hold = r.dribbler_hold_distance
        if hold is not None:
            lo = r.center_to_dribbler
            hi = r.center_to_dribbler + self.ball.radius + r.possession_depth
            if not lo < hold <= hi:
                raise ValueError(
                    f"robot.dribbler_hold_distance ({hold}) must lie in the possession box, between "
                    f"robot.center_to_dribbler ({lo}) and that plus ball.radius plus robot.possession_depth "
                    f"({hi:.4f}); raise robot.possession_depth")
        return self

    @property
    def total_delay(self) -> float:
        """Vision plus command delay: how far `tactic run` predicts the observed world forward, s."""
        return self.loop.vision_delay + self.robot.command_delay


class SpecFileError(ValueError):
    """A spec file that cannot be used: every problem as ``FILE:LINE:COL: error: message`` plus a hint."""

    def __init__(self, path: str, problems: list[tuple[int, int, str, str | None]]) -> None:
        self.path = path
        self.problems = sorted(problems, key=lambda p: (p[0], p[1]))
        lines = []
        for line, col, msg, hint in self.problems:
            lines.append(f"{path}:{line}:{col}: error: {msg}")
            if hint:
                lines.append(f"  help: {hint}")
        super().__init__("\n".join(lines))


_NUMBER = r"[-+]?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?"


def _field_names(section: str) -> dict[str, Any]:
    models: dict[str, type[_Spec]] = {"robot": RobotSpec, "ball": BallSpec, "loop": LoopSpec}
    return dict(models[section].model_fields)


def parse_spec_text(text: str, path: str = "<spec>") -> WorldSpec:
    """Parse and validate a spec file's text; raise :class:`SpecFileError` listing every problem with file:line.

    Format (a subset of TOML): ``# comments``, section headers ``[robot]``, ``[ball]``, ``[loop]``, and lines
    ``name = number`` (SI units) in a section. Unknown sections or names, repeats, non-numbers and values the
    spec models reject are errors. A ``format = 1`` line may come before the first section.
    """
    import difflib
    import re

    problems: list[tuple[int, int, str, str | None]] = []
    values: dict[str, dict[str, float]] = {s: {} for s in _SECTIONS}
    where: dict[tuple[str, str], tuple[int, int]] = {}
    header_line: dict[str, int] = {}
    section: str | None = None
    num_re = re.compile(_NUMBER + r"$")
    for ln, raw in enumerate(text.splitlines(), start=1):
        body = raw.split("#", 1)[0].rstrip()
        if not body.strip():
            continue
        col = len(body) - len(body.lstrip()) + 1
        stripped = body.strip()
        if stripped.startswith("["):
            name = stripped[1:-1].strip() if stripped.endswith("]") else None
            if name not in _SECTIONS:
                close = difflib.get_close_matches(name or stripped, _SECTIONS, n=1)
                problems.append((ln, col, f"unknown section `{stripped}`",
                                 f"did you mean `[{close[0]}]`?" if close else
                                 "sections: " + ", ".join(f"[{s}]" for s in _SECTIONS)))
                section = None
                header_line.setdefault("?", ln)
                continue
            if name in header_line:
                problems.append((ln, col, f"section `[{name}]` given twice (first at line {header_line[name]})",
                                 "merge the two sections"))
            header_line.setdefault(name, ln)
            section = name
            continue
        key, eq, val = body.partition("=")
        key = key.strip()
        val = val.strip()
        rest = body.partition("=")[2]
        vcol = body.index("=") + 2 + len(rest) - len(rest.lstrip()) if eq else col
        if not eq or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", key):
            problems.append((ln, col, f"expected `name = number`, found `{stripped}`",
                             "one setting per line, e.g. `sliding_decel = 11.8`"))
            continue
        if section is None:
            if key == "format" and "?" not in header_line and not header_line:
                if val != str(SPEC_FORMAT):
                    problems.append((ln, vcol, f"unsupported spec format `{val}`",
                                     f"this version reads format {SPEC_FORMAT}"))
                continue
            if "?" in header_line:
                continue  # inside an unknown section: already reported
            problems.append((ln, col, f"`{key}` outside a section",
                             "put it under `[robot]`, `[ball]` or `[loop]`"))
            continue
        fields = _field_names(section)
        if key not in fields:
            close = difflib.get_close_matches(key, list(fields), n=1)
            problems.append((ln, col, f"unknown {section} setting `{key}`",
                             f"did you mean `{close[0]}`?" if close else
                             f"[{section}] settings: " + ", ".join(fields)))
            continue
        if (section, key) in where:
            problems.append((ln, col, f"`{section}.{key}` given twice (first at line {where[section, key][0]})",
                             "keep one"))
            continue
        if not num_re.fullmatch(val):
            problems.append((ln, vcol, f"`{section}.{key}` must be a number in SI units, found `{val}`",
                             "write e.g. `0.073` (seconds), not `73 ms`"))
            continue
        values[section][key] = float(val)
        where[section, key] = (ln, vcol)
    models: dict[str, Any] = {}
    classes: tuple[tuple[str, type[_Spec]], ...] = (("robot", RobotSpec), ("ball", BallSpec), ("loop", LoopSpec))
    for sec, cls in classes:
        try:
            models[sec] = cls(**values[sec])
        except ValidationError as err:
            for e in err.errors():
                loc = [str(x) for x in e.get("loc", ())]
                name = loc[0] if loc else None
                ln, c = where.get((sec, name), (header_line.get(sec, 1), 1)) if name else \
                    (header_line.get(sec, 1), 1)
                one = ValidationError.from_exception_data(err.title, [e])  # type: ignore[list-item]
                msg = format_validation_error(one).split(": ", 1)[1]
                problems.append((ln, c, f"[{sec}] {msg}", "see docs/calibration.md for the allowed values"))
    if problems:
        raise SpecFileError(path, problems)
    try:
        return WorldSpec(**models)
    except ValidationError as err:
        for e in err.errors():
            msg = str(e.get("msg", "invalid")).removeprefix("Value error, ")
            hit = [k for k in where if f"{k[0]}.{k[1]} " in msg]
            ln, c = where[hit[0]] if hit else (1, 1)
            problems.append((ln, c, msg, None))
        raise SpecFileError(path, problems) from None


def load_spec_file(path: str | Any) -> WorldSpec:
    """Read a spec file; :class:`SpecFileError` (file:line diagnostics) if it is missing or invalid."""
    from pathlib import Path

    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        reason = getattr(e, "strerror", None) or str(e)
        raise SpecFileError(str(path), [(1, 1, f"cannot read the spec file: {reason}",
                                         "check the path (relative paths are from the file naming it)")]) from None
    return parse_spec_text(text, str(path))


def dump_spec_text(spec: WorldSpec, notes: dict[str, str] | None = None, header: str = "") -> str:
    """The spec as spec-file text: every value that differs from the default, one per line, with ``notes``
    (``"section.name" -> comment``, e.g. a fit's residual) as trailing comments. Round-trips exactly."""
    notes = notes or {}
    out = [f"# {line}" if line else "#" for line in header.splitlines()] if header else []
    out.append(f"format = {SPEC_FORMAT}")
    for sec in _SECTIONS:
        model = getattr(spec, sec)
        default = type(model)()
        lines = []
        for name in type(model).model_fields:
            v = getattr(model, name)
            if v is None or (v == getattr(default, name) and f"{sec}.{name}" not in notes):
                continue
            if isinstance(v, bool) or not isinstance(v, int | float):
                continue
            text = repr(float(v)) if isinstance(v, float) else str(v)
            note = notes.get(f"{sec}.{name}")
            lines.append(f"{name} = {text}" + (f"  # {note}" if note else ""))
        if lines:
            out.append("")
            out.append(f"[{sec}]")
            out.extend(lines)
    return "\n".join(out) + "\n"
