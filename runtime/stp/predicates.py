"""Built-in world functions of the language: entities, regions, predicates and quantities.

Each is registered with its signature in the one registry (tactic_dsl.registry) and called by the
runtime as ``impl(ctx, **args)``: points are (x, y) tuples in metres, robots are RobotId, regions
are runtime.world.field regions.

``depends(...)`` tells the tactic compiler (runtime.stp.codegen) what a built-in reads besides its arguments:
``pure`` nothing, ``me`` the robot it runs on, ``field`` the field and its regions (these three are folded to
constants when their arguments are), ``world`` the world picture only (computed once per frame for all robots
when its arguments are constant), ``live`` the world and the robot (called every time). A tag also lets the
compiler trust the declared return type; untagged functions (plugins) are called every time, their results
converted as the reference evaluator does.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar

from tactic_dsl.game_states import OTHER_GAME_FUNCTIONS, STATE_PREDICATES
from tactic_dsl.registry import Param, function, predicate

from ..world.field import REGION_NAMES, Circle, Rect, Region, Segment
from ..world.types import RobotId
from .closures import EvaluationError
from .context import Context
from .tags import depends, specializes, written_out

Point = tuple[float, float]
F = TypeVar("F", bound=Callable[..., Any])


# ---- entities ------------------------------------------------------------------------------


@function("ball", returns="point", doc="The ball's position.")
@depends("live")
@written_out("ball")
def ball(ctx: Context) -> Point:
    return (ctx.world.ball.x, ctx.world.ball.y)


@function("self", returns="robot", doc="The robot this tactic runs on.")
@depends("me")
def self_(ctx: Context) -> RobotId:
    return ctx.me


@function("nearest_teammate", returns="robot",
          doc="The teammate nearest to this robot (this robot itself when it has no teammate).")
@depends("live")
def nearest_teammate(ctx: Context) -> RobotId:
    me = ctx.robot
    return ctx.nearest(ctx.teammates(), me.x, me.y) or ctx.me


@function("nearest_opponent", returns="robot",
          doc="The opponent nearest to this robot (this robot itself when there is no opponent).")
@depends("live")
def nearest_opponent(ctx: Context) -> RobotId:
    me = ctx.robot
    return ctx.nearest(ctx.opponents(), me.x, me.y) or ctx.me


@function("opponent_nearest_ball", returns="robot", doc="The opponent nearest to the ball.")
@depends("live")
def opponent_nearest_ball(ctx: Context) -> RobotId:
    b = ctx.world.ball
    return ctx.nearest(ctx.opponents(), b.x, b.y) or ctx.me


@function("robot", returns="robot", params=[Param("id", "number", doc="shirt number of our robot", whole=True)],
          doc="Our robot with the given shirt number.")
@depends("me")
def robot(ctx: Context, id: float) -> RobotId:
    return RobotId(ctx.me.team, _shirt(id))


@function("opponent", returns="robot", params=[Param("id", "number", doc="shirt number of the opponent",
                                                     whole=True)],
          doc="The opponent robot with the given shirt number.")
@depends("me")
def opponent(ctx: Context, id: float) -> RobotId:
    return RobotId("yellow" if ctx.me.team == "blue" else "blue", _shirt(id))


def _shirt(id: float) -> int:
    """The shirt number ``int(id)``; one beyond 64 bits names no robot (and the native core's ids are 64-bit)."""
    n = int(id)
    if not -2**63 <= n < 2**63:
        raise EvaluationError("a robot's shirt number must be smaller than 2**63 in size")
    return n


def _region_function(name: str) -> None:
    @depends("field")
    def impl(ctx: Context) -> Region:
        return ctx.regions[name]

    impl.__name__ = name
    doc = name.replace("_", " ")
    function(name, returns="region", doc=f"The {doc} (as a point: {_ANCHORS.get(name, 'its centre')}).")(impl)


_ANCHORS = {
    "own_goal": "the centre of our goal line", "opponent_goal": "the centre of their goal line",
    "own_defense_area": "the centre of our goal line", "opponent_defense_area": "the centre of their goal line",
}
for _name in REGION_NAMES:
    _region_function(_name)

# ---- predicates -----------------------------------------------------------------------------


@predicate("has_ball", params=[Param("who", "robot", default="self")],
           doc="The robot holds the ball at its dribbler (break-beam).")
@depends("live")
@written_out("has_ball")
def has_ball(ctx: Context, who: RobotId) -> bool:
    r = ctx.world.robots.get(who)
    return bool(r and r.has_ball)


@predicate("ball_in", params=[Param("region", "region")], doc="The ball is inside the region.")
@depends("world")
def ball_in(ctx: Context, region: Region) -> bool:
    b = ctx.world.ball
    return region.contains(b.x, b.y)


@specializes(ball_in)
def _ball_in_for(region: Region) -> Callable[[Context], bool] | None:
    """``ball_in`` for one rectangle or circle: ``contains`` with its bounds (margin 0: ``x0 - 0.0`` is ``x0``)
    read once."""
    if type(region) is Rect:
        x0, x1, y0, y1 = region.x0 - 0.0, region.x1 + 0.0, region.y0 - 0.0, region.y1 + 0.0

        def in_rect(ctx: Context) -> bool:
            b = ctx.world.ball
            return x0 <= b[0] <= x1 and y0 <= b[1] <= y1

        return in_rect
    if type(region) is Circle:
        cx, cy, r = region.cx, region.cy, region.r + 0.0
        hypot = math.hypot

        def in_circle(ctx: Context) -> bool:
            b = ctx.world.ball
            return hypot(b[0] - cx, b[1] - cy) <= r

        return in_circle
    return None


@predicate("inside", params=[Param("what", "point"), Param("region", "region")],
           doc="A point (or robot) is inside the region.")
@depends("pure")
def inside(ctx: Context, what: Point, region: Region) -> bool:
    return region.contains(what[0], what[1])


@predicate("aimed_at", params=[Param("target", "point"), Param("tolerance", "angle", default="5 deg"),
                               Param("who", "robot", default="self")],
           doc="The robot's heading points at the target within the tolerance.")
@depends("live")
def aimed_at(ctx: Context, target: Point, tolerance: float, who: RobotId) -> bool:
    return abs(_heading_error(ctx, who, target)) <= tolerance


@predicate("clear_path", params=[Param("start", "point"), Param("end", "point"),
                                 Param("margin", "length", default="0.12 m")],
           doc="No robot other than one at the start or end lies within the margin of the segment.")
@depends("live")
def clear_path(ctx: Context, start: Point, end: Point, margin: float) -> bool:
    (x0, y0), (x1, y1) = start, end
    dx, dy = x1 - x0, y1 - y0
    n2 = dx * dx + dy * dy
    for r in ctx.world.robots.values():
        if math.hypot(r.x - x0, r.y - y0) < 0.1 or math.hypot(r.x - x1, r.y - y1) < 0.1:
            continue
        u = 0.0 if n2 == 0 else max(0.0, min(1.0, ((r.x - x0) * dx + (r.y - y0) * dy) / n2))
        if math.hypot(r.x - (x0 + u * dx), r.y - (y0 + u * dy)) < margin + 0.09:
            return False
    return True


@predicate("ball_toward", params=[Param("region", "region"), Param("margin", "length", default="0.1 m"),
                                  Param("min_speed", "speed", default="0.3 m/s")],
           doc="The ball moves (faster than min_speed) on a straight line that enters the region grown by margin.")
@depends("world")
def ball_toward(ctx: Context, region: Region, margin: float, min_speed: float) -> bool:
    b = ctx.world.ball
    speed = math.hypot(b.vx, b.vy)
    if speed < min_speed:
        return False
    if isinstance(region, Rect | Segment):
        x0, x1 = sorted((region.x0, region.x1))
        y0, y1 = sorted((region.y0, region.y1))
        return _ray_hits_box(b.x, b.y, b.vx, b.vy, x0 - margin, y0 - margin, x1 + margin, y1 + margin)
    ax, ay = region.anchor
    t = ((ax - b.x) * b.vx + (ay - b.y) * b.vy) / (speed * speed)
    return t > 0 and math.hypot(b.x + t * b.vx - ax, b.y + t * b.vy - ay) <= margin + getattr(region, "r", 0.0)


@specializes(ball_toward)
def _ball_toward_for(region: Region, margin: float, min_speed: float) -> Callable[[Context], bool] | None:
    """``ball_toward`` for one rectangle or segment: the box grown by the margin computed once and
    ``_ray_hits_box`` written out (``max``/``min`` as the comparisons they make), the same operations."""
    if not (type(region) is Rect or type(region) is Segment) or type(margin) not in (float, int) \
            or type(min_speed) not in (float, int):
        return None
    box: Rect | Segment = region  # type: ignore[assignment]
    x0, x1 = sorted((box.x0, box.x1))
    y0, y1 = sorted((box.y0, box.y1))
    bx0, by0, bx1, by1 = x0 - margin, y0 - margin, x1 + margin, y1 + margin
    hypot, inf = math.hypot, math.inf

    def toward(ctx: Context) -> bool:
        px, py, dx, dy, _ = ctx.world.ball
        speed = hypot(dx, dy)
        if speed < min_speed:
            return False
        lo, hi = 0.0, inf
        if abs(dx) < 1e-12:
            if px < bx0 or px > bx1:
                return False
        else:
            t0, t1 = (bx0 - px) / dx, (bx1 - px) / dx
            if t0 > t1:
                t0, t1 = t1, t0
            if t0 > lo:  # lo, hi = max(lo, t0), min(hi, t1)
                lo = t0
            if t1 < hi:
                hi = t1
            if lo > hi:
                return False
        if abs(dy) < 1e-12:
            if py < by0 or py > by1:
                return False
        else:
            t0, t1 = (by0 - py) / dy, (by1 - py) / dy
            if t0 > t1:
                t0, t1 = t1, t0
            if t0 > lo:
                lo = t0
            if t1 < hi:
                hi = t1
            if lo > hi:
                return False
        return True

    return toward


@function("ball_crossing", returns="point", params=[Param("line", "region", doc="a segment, e.g. own_goal_mouth")],
          doc="Where the ball's straight path crosses the line of a segment (clamped to the segment); the "
              "segment's centre when the ball is still or moving away.")
@depends("world")
def ball_crossing(ctx: Context, line: Region) -> Point:
    b = ctx.world.ball
    if not isinstance(line, Segment | Rect):
        return line.anchor
    ex, ey = line.x1 - line.x0, line.y1 - line.y0
    den = b.vx * ey - b.vy * ex
    if abs(den) < 1e-9:
        return line.anchor
    # ball + t v = p0 + u e
    t = ((line.x0 - b.x) * ey - (line.y0 - b.y) * ex) / den
    u = ((line.x0 - b.x) * b.vy - (line.y0 - b.y) * b.vx) / den
    if t <= 0:
        return line.anchor
    u = max(0.0, min(1.0, u))
    return (line.x0 + u * ex, line.y0 + u * ey)


def _ray_hits_box(px: float, py: float, dx: float, dy: float, x0: float, y0: float, x1: float, y1: float) -> bool:
    """Slab test: does the ray p + t d (t >= 0) meet the box?"""
    lo, hi = 0.0, math.inf
    for p, d, a, b in ((px, dx, x0, x1), (py, dy, y0, y1)):
        if abs(d) < 1e-12:
            if p < a or p > b:
                return False
            continue
        t0, t1 = (a - p) / d, (b - p) / d
        if t0 > t1:
            t0, t1 = t1, t0
        lo, hi = max(lo, t0), min(hi, t1)
        if lo > hi:
            return False
    return True


# ---- quantities ------------------------------------------------------------------------------


@function("distance", returns="length", params=[Param("a", "point"), Param("b", "point")],
          doc="Distance between two points (robots count as their centre).")
@depends("pure")
@written_out("distance")
def distance(ctx: Context, a: Point, b: Point) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


@function("ball_speed", returns="speed", doc="The ball's speed.")
@depends("live")
@written_out("ball_speed")
def ball_speed(ctx: Context) -> float:
    b = ctx.world.ball
    return math.hypot(b.vx, b.vy)


@function("speed", returns="speed", params=[Param("who", "robot", default="self")], doc="A robot's speed.")
@depends("live")
def speed(ctx: Context, who: RobotId) -> float:
    r = _robot(ctx, who)
    return math.hypot(r.vx, r.vy)


@function("orientation", returns="angle", params=[Param("who", "robot", default="self")],
          doc="A robot's heading, counter-clockwise from +x (toward the opponent goal).")
@depends("live")
def orientation(ctx: Context, who: RobotId) -> float:
    return _robot(ctx, who).theta


@function("heading_error", returns="angle", params=[Param("target", "point"), Param("who", "robot", default="self")],
          doc="Signed angle from the robot's heading to the direction of the target.")
@depends("live")
def heading_error(ctx: Context, target: Point, who: RobotId) -> float:
    return _heading_error(ctx, who, target)


@function("elapsed", returns="duration", doc="Time spent in the active state.")
@depends("live")
@written_out("elapsed")
def elapsed(ctx: Context) -> float:
    return ctx.elapsed


@function("time", returns="duration", doc="World time since the start of the run.")
@depends("live")
def time(ctx: Context) -> float:
    return ctx.world.t


@function("x", returns="length", params=[Param("p", "point")], doc="x coordinate (toward the opponent goal).")
@depends("pure")
def x(ctx: Context, p: Point) -> float:
    return p[0]


@function("y", returns="length", params=[Param("p", "point")], doc="y coordinate (to the left).")
@depends("pure")
def y(ctx: Context, p: Point) -> float:
    return p[1]


def _robot(ctx: Context, who: RobotId) -> Any:
    r = ctx.world.robots.get(who)
    if r is None:
        raise EvaluationError(f"robot {who} is not on the field")
    return r


def _heading_error(ctx: Context, who: RobotId, target: Point) -> float:
    r = _robot(ctx, who)
    want = math.atan2(target[1] - r.y, target[0] - r.x)
    return (want - r.theta + math.pi) % (2 * math.pi) - math.pi


# ---- the game state (the referee's, runtime/game/state.py; tactic_dsl/game_states.py names them) -----------------


def _state_predicate(name: str, states: frozenset[str], doc: str) -> None:
    @depends("world")
    def impl(ctx: Context) -> bool:
        return ctx.world.game.state.value in states

    impl.__name__ = name
    predicate(name, doc=doc)(impl)


for _name, (_states, _doc) in STATE_PREDICATES.items():
    _state_predicate(_name, _states, _doc)


@predicate("ball_in_play", doc=OTHER_GAME_FUNCTIONS["ball_in_play"][1])
@depends("world")
def ball_in_play(ctx: Context) -> bool:
    return bool(ctx.world.game.ball_in_play)


@function("placement_target", returns="point", doc=OTHER_GAME_FUNCTIONS["placement_target"][1])
@depends("world")
def placement_target(ctx: Context) -> Point:
    target = ctx.world.game.placement_target
    if target is None:
        return (ctx.world.ball.x, ctx.world.ball.y)
    return (float(target[0]), float(target[1]))


@function("game_state_time", returns="duration", doc=OTHER_GAME_FUNCTIONS["game_state_time"][1])
@depends("world")
def game_state_time(ctx: Context) -> float:
    return ctx.world.t - ctx.world.game.since
