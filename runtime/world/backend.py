"""The physics backend interface the planner and the tactic runtime talk to (the design's e(x, a, dt))."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol

from .field import Field
from .types import Contact, RobotAction, RobotId, WorldState


class PhysicsWorld(Protocol):
    """A steppable, snapshot-able SSL world. The pymunk world is the real implementation."""

    field: Field

    @property
    def time(self) -> float: ...

    @property
    def robot_ids(self) -> tuple[RobotId, ...]: ...

    def step(self, actions: Mapping[RobotId, RobotAction], dt: float) -> list[Contact]:
        """Advance by ``dt`` seconds; robots without an action get a stop command.

        Returns the collision list L.
        """
        ...

    def state(self) -> WorldState:
        """A read-only picture of the current state (positions, velocities, possession)."""
        ...

    def snapshot(self) -> Any:
        """Save the whole mutable state: an opaque value, cheap to keep thousands of."""
        ...

    def restore(self, snap: Any) -> None:
        """Return exactly to a saved state.

        Stepping afterwards is bit-identical to stepping from the original.
        """
        ...
