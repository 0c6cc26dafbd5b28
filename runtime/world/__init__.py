"""The simulated SSL world: field geometry, bodies, and the pymunk physics backend."""

from .backend import PhysicsWorld
from .field import Field
from .physics import SimWorld, Snapshot
from .spec import BallSpec, RobotSpec, SpecError, format_validation_error
from .types import BallState, Contact, RobotAction, RobotId, RobotState, WorldState

__all__ = [
    "Field", "PhysicsWorld", "RobotId", "RobotAction", "RobotState", "BallState", "WorldState", "Contact",
    "SimWorld", "Snapshot", "RobotSpec", "BallSpec", "SpecError", "format_validation_error",
]
