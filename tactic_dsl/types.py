"""Value types of the language: what an expression, a parameter or an argument can be."""

from __future__ import annotations

from typing import Literal

from . import units
from .lean_dataclass import record
from .units import Dim

Kind = Literal["scalar", "bool", "point", "region", "robot"]


@record(frozen=True, slots=True)
class VType:
    kind: Kind
    dim: Dim = units.NONE

    def describe(self) -> str:
        if self.kind == "scalar":
            return self.dim.describe()
        return {"bool": "a condition (true/false)", "point": "a point (x, y)",
                "region": "a region of the field", "robot": "a robot"}[self.kind]

    def accepts(self, other: VType) -> bool:
        """Can a value of type ``other`` be passed where ``self`` is expected?"""
        if self == other:
            return True
        # A region stands for its anchor point, a robot for its position.
        return self.kind == "point" and other.kind in ("region", "robot")


NUMBER = VType("scalar")
BOOL = VType("bool")
POINT = VType("point")
REGION = VType("region")
ROBOT = VType("robot")

# Type names written in tactic parameter declarations and in the registry.
TYPE_NAMES: dict[str, VType] = {
    "number": NUMBER,
    "length": VType("scalar", units.LENGTH),
    "duration": VType("scalar", units.TIME),
    "time": VType("scalar", units.TIME),
    "angle": VType("scalar", units.ANGLE),
    "speed": VType("scalar", units.SPEED),
    "acceleration": VType("scalar", units.ACCEL),
    "angular_speed": VType("scalar", units.ANGULAR_SPEED),
    "angular_acceleration": VType("scalar", units.ANGULAR_ACCEL),
    "bool": BOOL,
    "point": POINT,
    "region": REGION,
    "robot": ROBOT,
}


def type_name(t: VType) -> str:
    for name, v in TYPE_NAMES.items():
        if v == t:
            return name
    return t.describe()
