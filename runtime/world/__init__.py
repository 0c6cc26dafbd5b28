"""The simulated SSL world: field geometry, bodies, and the pymunk physics backend."""

from .backend import PhysicsWorld
from .field import Field
from .types import BallState, Contact, RobotAction, RobotId, RobotState, WorldState

__all__ = ["Field", "PhysicsWorld", "RobotId", "RobotAction", "RobotState", "BallState", "WorldState", "Contact"]
