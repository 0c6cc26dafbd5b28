"""SSL field geometry (Division A and B, or explicit) and its named regions.

Frame: origin at the centre spot, +x toward the opponent goal, metres. The names in ``Field.regions``
are the names the tactic language uses (``opponent_goal``, ``own_defense_area``, ...).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np


class Region(Protocol):
    """A named place on the field: membership test, uniform sampling, and an anchor point."""

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool: ...
    def sample(self, rng: np.random.Generator) -> tuple[float, float]: ...
    @property
    def anchor(self) -> tuple[float, float]: ...


@dataclass(frozen=True, slots=True)
class Rect:
    """Axis-aligned rectangle; ``anchor`` is the point that stands for the region in distances."""

    x0: float
    y0: float
    x1: float
    y1: float
    anchor_point: tuple[float, float] | None = None

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        return self.x0 - margin <= x <= self.x1 + margin and self.y0 - margin <= y <= self.y1 + margin

    def sample(self, rng: np.random.Generator) -> tuple[float, float]:
        return (float(rng.uniform(self.x0, self.x1)), float(rng.uniform(self.y0, self.y1)))

    @property
    def anchor(self) -> tuple[float, float]:
        if self.anchor_point is not None:
            return self.anchor_point
        return ((self.x0 + self.x1) / 2, (self.y0 + self.y1) / 2)


@dataclass(frozen=True, slots=True)
class Circle:
    cx: float
    cy: float
    r: float

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        return math.hypot(x - self.cx, y - self.cy) <= self.r + margin

    def sample(self, rng: np.random.Generator) -> tuple[float, float]:
        rad = self.r * math.sqrt(float(rng.uniform(0.0, 1.0)))
        a = float(rng.uniform(-math.pi, math.pi))
        return (self.cx + rad * math.cos(a), self.cy + rad * math.sin(a))

    @property
    def anchor(self) -> tuple[float, float]:
        return (self.cx, self.cy)


@dataclass(frozen=True, slots=True)
class Segment:
    """A line segment (e.g. a goal mouth); sampling is uniform along it."""

    x0: float
    y0: float
    x1: float
    y1: float

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        dx, dy = self.x1 - self.x0, self.y1 - self.y0
        n2 = dx * dx + dy * dy
        u = 0.0 if n2 == 0 else max(0.0, min(1.0, ((x - self.x0) * dx + (y - self.y0) * dy) / n2))
        return math.hypot(x - (self.x0 + u * dx), y - (self.y0 + u * dy)) <= max(margin, 1e-9)

    def sample(self, rng: np.random.Generator) -> tuple[float, float]:
        u = float(rng.uniform(0.0, 1.0))
        return (self.x0 + u * (self.x1 - self.x0), self.y0 + u * (self.y1 - self.y0))

    @property
    def anchor(self) -> tuple[float, float]:
        return ((self.x0 + self.x1) / 2, (self.y0 + self.y1) / 2)


@dataclass(frozen=True, slots=True)
class Field:
    """Field dimensions in metres (the SSL rules' names); build with ``Field.division("A"|"B")``."""

    length: float = 9.0  # between goal-line centres
    width: float = 6.0  # between touch-line centres
    goal_width: float = 1.0  # inner width
    goal_depth: float = 0.18
    goal_wall: float = 0.02
    defense_depth: float = 1.0
    defense_width: float = 2.0
    margin_touch: float = 0.3  # field line to wall, along the touch lines
    margin_goal: float = 0.3  # field line to wall, behind the goal lines
    center_radius: float = 0.5

    @staticmethod
    def division(name: Literal["A", "B"]) -> Field:
        if name == "A":
            return Field(length=12.0, width=9.0, goal_width=1.8, defense_depth=1.8, defense_width=3.6,
                         margin_touch=0.3, margin_goal=0.6)
        if name == "B":
            return Field()
        raise ValueError(f"unknown division {name!r}: use 'A' or 'B'")

    def __post_init__(self) -> None:
        for k in ("length", "width", "goal_width", "goal_depth", "defense_depth", "defense_width"):
            v = getattr(self, k)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ValueError(f"field {k} must be a positive finite number of metres, got {v!r}")

    @property
    def half_length(self) -> float:
        return self.length / 2

    @property
    def half_width(self) -> float:
        return self.width / 2

    @property
    def wall_x(self) -> float:
        """x of the end walls (behind the goals)."""
        return self.half_length + self.margin_goal

    @property
    def wall_y(self) -> float:
        """y of the side walls."""
        return self.half_width + self.margin_touch

    @property
    def regions(self) -> dict[str, Region]:
        hl, hw, gw, gd = self.half_length, self.half_width, self.goal_width / 2, self.goal_depth
        dd, dw = self.defense_depth, self.defense_width / 2
        return {
            "field": Rect(-hl, -hw, hl, hw),
            "own_half": Rect(-hl, -hw, 0.0, hw),
            "opponent_half": Rect(0.0, -hw, hl, hw),
            "own_goal": Rect(-hl - gd, -gw, -hl, gw, anchor_point=(-hl, 0.0)),
            "opponent_goal": Rect(hl, -gw, hl + gd, gw, anchor_point=(hl, 0.0)),
            "own_goal_mouth": Segment(-hl, -gw, -hl, gw),
            "opponent_goal_mouth": Segment(hl, -gw, hl, gw),
            "own_defense_area": Rect(-hl, -dw, -hl + dd, dw, anchor_point=(-hl, 0.0)),
            "opponent_defense_area": Rect(hl - dd, -dw, hl, dw, anchor_point=(hl, 0.0)),
            "center_circle": Circle(0.0, 0.0, self.center_radius),
        }


REGION_NAMES = tuple(Field().regions)
