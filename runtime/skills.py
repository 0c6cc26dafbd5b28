"""Built-in primitive skills: the operator f of a skill (C, D, f), registered with their signatures.

Signatures (parameters, types, units, defaults, docs) live in the decorators: the compiler checks
tactic files against them and docs/skills.md is generated from them.
"""

from __future__ import annotations

from tactic_dsl.registry import Param, skill

_SPEED = Param("speed", "speed", default="2 m/s", doc="top speed while driving")


@skill("GoTo", params=[
    Param("target", "point", doc="where to drive"),
    Param("orientation", "angle", optional=True, doc="final heading; left out: face the direction of travel's end"),
    _SPEED,
    Param("tolerance", "length", default="2 cm", doc="position reached within this distance"),
    Param("angle_tolerance", "angle", default="2 deg", doc="heading reached within this angle"),
    Param("face", "point", optional=True, doc="instead of an orientation, end facing this point"),
])
class GoTo:
    """Drive to a pose with PI position and orientation control; done when positioned and oriented."""


@skill("GetBall", params=[
    Param("speed", "speed", default="1.5 m/s", doc="approach speed"),
    Param("face", "point", default="opponent_goal", doc="approach the ball from the side opposite this point"),
])
class GetBall:
    """Approach the ball and capture it with the dribbler; done when the robot has the ball."""


@skill("Dribble", params=[
    Param("target", "point", doc="where to take the ball"),
    Param("speed", "speed", default="0.8 m/s", doc="top speed with the ball"),
    Param("tolerance", "length", default="5 cm", doc="target reached within this distance"),
])
class Dribble:
    """Move with the ball held by the dribbler to a point; done at the point (busy while the ball is held)."""


@skill("TurnWithBall", params=[
    Param("target", "point", doc="point to face"),
    Param("tolerance", "angle", default="3 deg", doc="aimed within this angle"),
    Param("angular_speed", "angular_speed", default="3 rad/s", doc="turning speed (fast turns lose the ball)"),
])
class TurnWithBall:
    """Turn around the ball keeping it at the dribbler until facing the target; done when aimed."""


@skill("Kick", params=[
    Param("target", "point", default="opponent_goal", doc="where to kick"),
    Param("speed", "speed", default="5 m/s", doc="ball speed (at most 6.5 m/s)"),
    Param("tolerance", "angle", default="3 deg", doc="kick only when aimed within this angle"),
])
class Kick:
    """Aim at the target, then kick the ball along the heading; done when the ball has left."""


@skill("Chip", params=[
    Param("target", "point", doc="where the ball should land"),
    Param("speed", "speed", default="3 m/s", doc="chip speed"),
    Param("tolerance", "angle", default="3 deg", doc="chip only when aimed within this angle"),
])
class Chip:
    """Aim at the target, then chip the ball over robots; done when the ball has left."""


@skill("Pass", params=[
    Param("receiver", "robot", default="nearest_teammate", doc="who receives"),
    Param("speed", "speed", default="3 m/s", doc="pass speed"),
    Param("tolerance", "angle", default="3 deg", doc="pass only when aimed within this angle"),
])
class Pass:
    """Aim at a teammate and kick the ball to it; done when the ball has left."""


@skill("Receive", params=[
    Param("position", "point", optional=True, doc="where to wait; left out: where the robot stands"),
    Param("speed", "speed", default="2 m/s", doc="top speed when moving to intercept"),
])
class Receive:
    """Wait at a point facing the ball, move onto the ball's path and catch it; done when it has the ball."""


@skill("Wait", params=[Param("duration", "duration", default="1 s", doc="how long")])
class Wait:
    """Stand still (facing the ball) for a duration; done afterwards."""


@skill("Block", params=[
    Param("threat", "point", default="ball", doc="what to block"),
    Param("guard", "point", default="own_goal", doc="what to protect"),
    Param("distance", "length", default="0.5 m", doc="distance from the guarded point along the line"),
    Param("speed", "speed", default="3 m/s", doc="top speed"),
])
class Block:
    """Stay on the line between the threat and the guarded point; never done."""


@skill("Stop", params=[])
class Stop:
    """Brake to a standstill, dribbler off; done when stopped."""
