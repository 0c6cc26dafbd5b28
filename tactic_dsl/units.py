"""Physical dimensions and units of the language: suffixes convert to SI on parsing.

A dimension is (length, time, angle) exponents. Angle is kept as its own dimension so that a
length passed where an angle is expected is caught, as an engineer would want.
"""

from __future__ import annotations

import math
from typing import NamedTuple


class Dim(NamedTuple):
    length: int = 0
    time: int = 0
    angle: int = 0

    def __mul__(self, other: object) -> Dim:  # type: ignore[override]
        assert isinstance(other, Dim)
        return Dim(self.length + other.length, self.time + other.time, self.angle + other.angle)

    def __truediv__(self, other: Dim) -> Dim:
        return Dim(self.length - other.length, self.time - other.time, self.angle - other.angle)

    def describe(self) -> str:
        return DIM_NAMES.get(self, _formula(self))


NONE = Dim()
LENGTH = Dim(1, 0, 0)
TIME = Dim(0, 1, 0)
ANGLE = Dim(0, 0, 1)
SPEED = Dim(1, -1, 0)
ACCEL = Dim(1, -2, 0)
ANGULAR_SPEED = Dim(0, -1, 1)
ANGULAR_ACCEL = Dim(0, -2, 1)

DIM_NAMES: dict[Dim, str] = {
    NONE: "a plain number",
    LENGTH: "a length",
    TIME: "a duration",
    ANGLE: "an angle",
    SPEED: "a speed",
    ACCEL: "an acceleration",
    ANGULAR_SPEED: "an angular speed",
    ANGULAR_ACCEL: "an angular acceleration",
}

# Suffix -> (factor to SI, dimension).
UNITS: dict[str, tuple[float, Dim]] = {
    "m": (1.0, LENGTH),
    "cm": (0.01, LENGTH),
    "mm": (0.001, LENGTH),
    "s": (1.0, TIME),
    "ms": (0.001, TIME),
    "rad": (1.0, ANGLE),
    "deg": (math.pi / 180.0, ANGLE),
    "m/s": (1.0, SPEED),
    "cm/s": (0.01, SPEED),
    "mm/s": (0.001, SPEED),
    "m/s^2": (1.0, ACCEL),
    "rad/s": (1.0, ANGULAR_SPEED),
    "deg/s": (math.pi / 180.0, ANGULAR_SPEED),
    "rad/s^2": (1.0, ANGULAR_ACCEL),
    "deg/s^2": (math.pi / 180.0, ANGULAR_ACCEL),
}

# Preferred unit to print a quantity of each dimension in.
DISPLAY_UNIT: dict[Dim, tuple[str, float]] = {
    LENGTH: ("m", 1.0),
    TIME: ("s", 1.0),
    ANGLE: ("deg", 180.0 / math.pi),
    SPEED: ("m/s", 1.0),
    ACCEL: ("m/s^2", 1.0),
    ANGULAR_SPEED: ("rad/s", 1.0),
    ANGULAR_ACCEL: ("rad/s^2", 1.0),
}


def _formula(d: Dim) -> str:
    parts = []
    for name, e in (("m", d.length), ("s", d.time), ("rad", d.angle)):
        if e == 1:
            parts.append(name)
        elif e:
            parts.append(f"{name}^{e}")
    return "a quantity in " + ("*".join(parts) or "no unit")


def format_quantity(value: float, dim: Dim) -> str:
    """Print an SI value in the unit an engineer expects (angles in degrees)."""
    if dim == NONE:
        return f"{value:g}"
    unit, factor = DISPLAY_UNIT.get(dim, ("", 1.0))
    if not unit:
        return f"{value:g} ({dim.describe()})"
    return f"{value * factor:.6g} {unit}"
