import math

from runtime.stp.registry import default_registry
from runtime.world.types import RobotAction
from tactic_dsl.registry import Param

REG = default_registry().copy()

@REG.skill("Drive", params=[Param("target", "point"), Param("speed", "speed", default="1.5 m/s")])
class Drive:
    """Drive straight at a target (field frame); done within 5 cm."""
    def enter(self, ctx, args):
        return None
    def tick(self, ctx, args, v):
        r = ctx.robot
        tx, ty = args["target"]
        dx, dy = tx - r.x, ty - r.y
        d = math.hypot(dx, dy)
        if d < 0.05:
            return RobotAction(frame="field"), None, False
        s = min(args["speed"], 2 * d)
        return RobotAction(vx=s * dx / d, vy=s * dy / d, frame="field"), None, True
