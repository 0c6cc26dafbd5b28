"""Each built-in skill in a small scene of the simulated world (runtime/stp/skills/)."""

from __future__ import annotations

import math

import pytest

from runtime.rollout import Rollout, rollout
from runtime.scene import build_scene
from runtime.stp.tactics import Switch
from runtime.world.types import RobotId, WorldState
from tactic_dsl import compile_source

ME = RobotId("blue", 0)


def run(tactic: str, scene: str, seconds: float, seed: int = 1) -> Rollout:
    lib = compile_source(tactic + "\n" + scene)
    (sc,) = lib.scenes.values()
    return rollout(build_scene(sc, lib), seed, seconds)


def frame_at(ro: Rollout, t: float) -> WorldState:
    return min(ro.frames, key=lambda f: abs(f.t - t))


def first_switch(ro: Rollout, source: str, target: str | None = None) -> Switch:
    for s in ro.switches:
        if s.source == source and (target is None or s.target == target):
            return s
    raise AssertionError(f"no switch from {source} to {target}; switches: {ro.switches}")


def angle_diff(a: float, b: float) -> float:
    return abs((a - b + math.pi) % (2 * math.pi) - math.pi)


def test_every_skill_is_implemented() -> None:
    from runtime.stp.registry import default_registry

    reg = default_registry()
    for name in ("GoTo", "GetBall", "Dribble", "TurnWithBall", "Kick", "Chip", "Pass", "Receive", "Wait", "Block",
                 "Stop"):
        impl = reg.skills[name].impl
        inst = impl()
        assert callable(inst.enter) and callable(inst.tick), name
        assert not getattr(inst, "__dict__", {}), f"{name} must keep no state on the instance"


# ---- GoTo ---------------------------------------------------------------------------------------

GOTO_CASES = [
    # start (x, y, heading deg), target (x, y), orientation deg
    ((-1.0, -1.0, 0.0), (1.0, 0.5), 90.0),
    ((0.0, 0.0, 180.0), (0.3, -0.2), -45.0),
    ((2.0, 1.5, -90.0), (-2.5, -1.0), 170.0),
    ((0.0, 0.0, 0.0), (0.0, 0.0), 179.0),  # turn on the spot
]


@pytest.mark.parametrize(("start", "target", "orientation"), GOTO_CASES)
def test_goto_ends_within_2cm_and_2deg(start: tuple[float, float, float], target: tuple[float, float],
                                       orientation: float) -> None:
    t = f"""tactic t() {{ start go
      state go = GoTo(target = ({target[0]} m, {target[1]} m), orientation = {orientation} deg) {{ when done -> fin }}
      success state fin }}"""
    # the ball lies in a corner, away from every path (it is not what GoTo is about)
    s = f"scene s {{ ball at (-3 m, 2.5 m) robot 0 at ({start[0]} m, {start[1]} m) facing {start[2]} deg runs t() }}"
    ro = run(t, s, 6.0)
    sw = first_switch(ro, "go", "fin")
    for f in (frame_at(ro, sw.t), ro.frames[-1]):
        r = f.robots[ME]
        assert math.hypot(r.x - target[0], r.y - target[1]) <= 0.02
        assert angle_diff(r.theta, math.radians(orientation)) <= math.radians(2.0)
    # the speed limit (2 m/s by default) holds all the way
    assert max(math.hypot(f.robots[ME].vx, f.robots[ME].vy) for f in ro.frames) <= 2.0 + 1e-6


def test_goto_face_and_default_heading() -> None:
    t = """tactic t() { start a
      state a = GoTo(target = (1 m, 1 m), face = (1 m, 3 m), speed = 1 m/s) { when done -> b }
      state b = GoTo(target = (2 m, 1 m)) { when done -> fin }
      success state fin }"""
    ro = run(t, "scene s { ball at (-3 m, 2.5 m) robot 0 at (0 m, 0 m) runs t() }", 8.0)
    r = frame_at(ro, first_switch(ro, "a", "b").t).robots[ME]
    assert angle_diff(r.theta, math.pi / 2) <= math.radians(2)
    assert max(math.hypot(f.robots[ME].vx, f.robots[ME].vy) for f in ro.frames
               if f.t < first_switch(ro, "a").t) <= 1.0 + 1e-6
    r = frame_at(ro, first_switch(ro, "b", "fin").t).robots[ME]
    assert math.hypot(r.x - 2, r.y - 1) <= 0.02
    assert angle_diff(r.theta, 0.0) <= math.radians(2)  # facing the way it travelled


# ---- GetBall ------------------------------------------------------------------------------------

GETBALL = """tactic t() { start get
  state get = GetBall(face = (4.5 m, 0 m)) { when has_ball -> fin }
  success state fin }"""


@pytest.mark.parametrize(("robot", "ball_velocity"), [
    ((0.0, 0.0, 0.0), (0.0, 0.0)),  # behind the ball
    ((2.0, 0.0, 180.0), (0.0, 0.0)),  # in front: must go around
    ((1.0, 1.0, -90.0), (0.0, 0.0)),  # beside
    ((-1.0, 0.0, 0.0), (1.5, 0.0)),  # chasing a rolling ball
    ((2.0, -1.0, 0.0), (-1.0, 0.0)),  # ball rolling toward the robot's side
])
def test_getball_gains_possession(robot: tuple[float, float, float], ball_velocity: tuple[float, float]) -> None:
    s = (f"scene s {{ ball at (1 m, 0 m) moving ({ball_velocity[0]} m/s, {ball_velocity[1]} m/s) "
         f"robot 0 at ({robot[0]} m, {robot[1]} m) facing {robot[2]} deg runs t() }}")
    ro = run(GETBALL, s, 6.0)
    sw = first_switch(ro, "get", "fin")
    f = frame_at(ro, sw.t)
    r = f.robots[ME]
    assert r.has_ball
    # the ball is at the dribbler, and the robot faces `face` (+x here) roughly
    assert math.hypot(f.ball.x - r.x, f.ball.y - r.y) < 0.11
    assert angle_diff(r.theta, math.atan2(-f.ball.y, 4.5 - f.ball.x)) < math.radians(15)


@pytest.mark.parametrize("mate", [(0.0, 0.05), (0.0, -0.1), (0.3, 0.0), (-0.5, 0.02)])
def test_getball_goes_around_a_robot_in_the_way(mate: tuple[float, float]) -> None:
    """GetBall drove straight through a teammate standing between it and the ball (pushing it up to 0.94 m
    and, with it at (0.3 m, 0), never reaching the ball); in grSim the two bodies locked together for the
    rest of the run. It passes beside it, never touching, and gets the ball."""
    s = ("scene s { ball at (1 m, 0 m) robot 0 at (-1 m, 0 m) facing 0 deg runs t() "
         f"robot 1 at ({mate[0]} m, {mate[1]} m) facing 90 deg }}")
    ro = run(GETBALL, s, 6.0)
    assert frame_at(ro, first_switch(ro, "get", "fin").t).robots[ME].has_ball
    mate_id = RobotId("blue", 1)
    closest = min(math.hypot(f.robots[ME].x - f.robots[mate_id].x, f.robots[ME].y - f.robots[mate_id].y)
                  for f in ro.frames)
    assert closest > 0.2  # two 0.09 m bodies never touched
    assert all(f.robots[mate_id][:2] == ro.frames[0].robots[mate_id][:2] for f in ro.frames)


@pytest.mark.parametrize(("other", "facing"), [((0.8885, 0.0), 0), ((0.89, 0.03), 15), ((1.0, -0.112), 90),
                                               ((1.06, 0.1), -120), ((0.75, 0.1), 0)])
def test_getball_never_pushes_a_robot_at_the_ball(other: tuple[float, float], facing: float) -> None:
    """GetBall came from behind the ball whoever stood there: an opponent holding the ball on the side GetBall
    comes from was pushed 0.34 m, with the ball, and GetBall never got it. It now turns its approach just
    enough to keep clear of every robot at the ball (touching it, or near the point behind it) and gets the
    ball without moving them."""
    s = ("scene s { ball at (1 m, 0 m) robot 0 at (-1 m, 0 m) facing 0 deg runs t() "
         f"opponent 1 at ({other[0]} m, {other[1]} m) facing {facing} deg }}")
    ro = run(GETBALL, s, 6.0)
    assert frame_at(ro, first_switch(ro, "get", "fin").t).robots[ME].has_ball
    them = RobotId("yellow", 1)
    closest = min(math.hypot(f.robots[ME].x - f.robots[them].x, f.robots[ME].y - f.robots[them].y)
                  for f in ro.frames)
    assert closest > 0.185  # two 0.09 m bodies never touched
    assert max(math.hypot(f.robots[them].x - other[0], f.robots[them].y - other[1]) for f in ro.frames) < 1e-3


@pytest.mark.parametrize("ball", [(4.4, 3.25), (-4.75, 2.0), (-4.75, -3.25)])
def test_getball_takes_a_ball_lying_against_the_wall(ball: tuple[float, float]) -> None:
    s = f"scene s {{ ball at ({ball[0]} m, {ball[1]} m) robot 0 at (0 m, 0 m) runs t() }}"
    ro = run(GETBALL, s, 8.0)
    assert frame_at(ro, first_switch(ro, "get", "fin").t).robots[ME].has_ball


# ---- Dribble and TurnWithBall -------------------------------------------------------------------


@pytest.mark.parametrize("target", [(2.0, 1.0), (-1.0, -1.0), (0.0, 2.0)])
def test_dribble_keeps_the_ball_to_the_target(target: tuple[float, float]) -> None:
    t = f"""tactic t() {{ start get
      state get = GetBall() {{ when has_ball -> drib }}
      state drib = Dribble(target = ({target[0]} m, {target[1]} m)) {{ when not has_ball -> lost  when done -> fin }}
      success state fin
      failure state lost }}"""
    ro = run(t, "scene s { ball at (0 m, 0 m) robot 0 at (-0.5 m, 0 m) runs t() }", 10.0)
    sw = first_switch(ro, "drib")
    assert sw.target == "fin", f"lost the ball at {sw.t:.2f} s"
    f = frame_at(ro, sw.t)
    assert math.hypot(f.ball.x - target[0], f.ball.y - target[1]) <= 0.05 + 0.01
    start = first_switch(ro, "get").t
    assert all(fr.robots[ME].has_ball for fr in ro.frames if start <= fr.t <= sw.t)


@pytest.mark.parametrize("target", [(-3.0, 0.0), (1.0, -3.0), (1.0, 3.0)])
def test_turn_with_ball_keeps_it_and_aims(target: tuple[float, float]) -> None:
    t = f"""tactic t() {{ start get
      state get = GetBall() {{ when has_ball -> turn }}
      state turn = TurnWithBall(target = ({target[0]} m, {target[1]} m)) {{ when not has_ball -> lost
                                                                            when done -> fin }}
      success state fin
      failure state lost }}"""
    ro = run(t, "scene s { ball at (1 m, 0 m) robot 0 at (0 m, 0 m) runs t() }", 8.0)
    sw = first_switch(ro, "turn")
    assert sw.target == "fin", f"lost the ball at {sw.t:.2f} s"
    f = frame_at(ro, sw.t)
    r = f.robots[ME]
    assert r.has_ball
    assert angle_diff(r.theta, math.atan2(target[1] - r.y, target[0] - r.x)) <= math.radians(3)
    # it turned about the ball: the ball barely moved
    ball0 = frame_at(ro, first_switch(ro, "get").t).ball
    assert math.hypot(f.ball.x - ball0.x, f.ball.y - ball0.y) < 0.05
    # the angular speed limit (3 rad/s by default) held
    assert max(abs(fr.robots[ME].w) for fr in ro.frames if fr.t >= first_switch(ro, "get").t) <= 3.0 + 0.2


# ---- Kick, Chip, Pass, Receive ------------------------------------------------------------------


def _kick_velocity(ro: Rollout, state: str) -> tuple[WorldState, WorldState]:
    """The frame the kick was commanded in, and the next (the ball's velocity right after the kick)."""
    k = next(i for i, acts in enumerate(ro.actions) if acts.get(ME) is not None and acts[ME].kick_speed > 0)
    return ro.frames[k], ro.frames[k + 1]


@pytest.mark.parametrize(("speed", "target", "held"), [
    (4.0, (4.5, -1.0), True),
    (6.0, (4.5, 0.3), True),
    (2.0, (-2.0, 2.0), True),  # behind the robot: turn with the ball first
    (5.0, (4.5, 0.0), False),  # not holding the ball: get it (facing the target), then kick
])
def test_kick_speed_and_direction(speed: float, target: tuple[float, float], held: bool) -> None:
    first = "get" if held else "kick"
    t = f"""tactic t() {{ start {first}
      state get = GetBall(face = (4.5 m, 1.5 m)) {{ when has_ball -> kick }}
      state kick = Kick(target = ({target[0]} m, {target[1]} m), speed = {speed} m/s) {{ when done -> fin }}
      success state fin }}"""
    ro = run(t, "scene s { ball at (1 m, 0 m) robot 0 at (0 m, 0.5 m) runs t() }", 8.0)
    before, after = _kick_velocity(ro, "kick")
    b = after.ball
    got = math.hypot(b.vx, b.vy)
    assert abs(got - speed) <= 0.1 * speed
    want = math.atan2(target[1] - before.ball.y, target[0] - before.ball.x)
    assert angle_diff(math.atan2(b.vy, b.vx), want) <= math.radians(4)
    assert not after.robots[ME].has_ball
    assert first_switch(ro, "kick").target == "fin"


def test_chip_lifts_the_ball_toward_the_target() -> None:
    t = """tactic t() { start get
      state get = GetBall() { when has_ball -> chip }
      state chip = Chip(target = (3 m, 1 m), speed = 3 m/s) { when done -> fin }
      success state fin }"""
    ro = run(t, "scene s { ball at (1 m, 0 m) robot 0 at (0 m, 0 m) runs t() }", 6.0)
    before, after = _kick_velocity(ro, "chip")
    assert after.ball.z > 0.0
    b = after.ball
    want = math.atan2(1 - before.ball.y, 3 - before.ball.x)
    assert angle_diff(math.atan2(b.vy, b.vx), want) <= math.radians(4)
    # 3 m/s at 45 degrees: about 2.12 m/s along the ground
    assert abs(math.hypot(b.vx, b.vy) - 3 * math.cos(math.radians(45))) < 0.15
    assert max(f.ball.z for f in ro.frames) > 0.1


def test_pass_reaches_the_receiver() -> None:
    t = """tactic passer() { start get
      state get = GetBall() { when has_ball -> pass }
      state pass = Pass(receiver = robot(1), speed = 3 m/s) { when done -> fin }
      success state fin }
    tactic catcher() { start wait
      state wait = Receive() { when has_ball -> fin }
      success state fin }"""
    s = """scene s { ball at (-1 m, 0 m)
      robot 0 at (-1.5 m, -0.3 m) runs passer()
      robot 1 at (1 m, 1 m) facing 180 deg runs catcher() }"""
    ro = run(t, s, 6.0)
    assert first_switch(ro, "pass").target == "fin"
    caught = [s for s in ro.switches if s.robot == RobotId("blue", 1) and s.target == "fin"]
    assert caught, "the receiver never got the ball"
    r1 = frame_at(ro, caught[0].t).robots[RobotId("blue", 1)]
    assert r1.has_ball
    assert math.hypot(r1.x - 1, r1.y - 1) < 0.5  # it stayed near its spot


def test_receive_moves_onto_the_path_of_a_rolling_ball() -> None:
    t = """tactic t() { start wait
      state wait = Receive(position = (1 m, 0.4 m)) { when has_ball -> fin }
      success state fin }"""
    s = "scene s { ball at (-1.5 m, 0 m) moving (3 m/s, 0 m/s) robot 0 at (1 m, 0.4 m) facing 180 deg runs t() }"
    ro = run(t, s, 4.0)
    sw = first_switch(ro, "wait", "fin")
    f = frame_at(ro, sw.t)
    assert f.robots[ME].has_ball
    assert abs(f.robots[ME].y) < 0.05  # moved 40 cm sideways onto the ball's line


# ---- Wait, Block, Stop --------------------------------------------------------------------------


def test_wait_is_done_after_its_duration() -> None:
    t = """tactic t() { start w
      state w = Wait(duration = 0.5 s) { when done -> fin }
      success state fin }"""
    ro = run(t, "scene s { ball at (-3 m, 2.5 m) robot 0 at (0 m, 0 m) runs t() }", 2.0)
    sw = first_switch(ro, "w", "fin")
    assert 0.5 <= sw.t <= 0.5 + 2.5 / 60


def test_stop_brakes_to_a_standstill() -> None:
    t = """tactic t() { start s
      state s = Stop() { when done -> fin }
      success state fin }"""
    ro = run(t, "scene s { ball at (-3 m, 2.5 m) robot 0 at (0 m, 0 m) moving (2 m/s, 0 m/s) runs t() }", 2.0)
    sw = first_switch(ro, "s", "fin")
    r = frame_at(ro, sw.t).robots[ME]
    assert math.hypot(r.vx, r.vy) <= 0.05
    assert sw.t < 1.0  # 2 m/s at 5 m/s^2 braking is 0.4 s


def _distance_to_segment(px: float, py: float, a: tuple[float, float], b: tuple[float, float]) -> tuple[float, float]:
    dx, dy = b[0] - a[0], b[1] - a[1]
    n2 = dx * dx + dy * dy
    u = ((px - a[0]) * dx + (py - a[1]) * dy) / n2
    cu = max(0.0, min(1.0, u))
    return math.hypot(px - (a[0] + cu * dx), py - (a[1] + cu * dy)), u


def test_block_stays_between_ball_and_goal() -> None:
    t = """tactic t() { start b
      state b = Block(threat = ball, guard = own_goal, distance = 1 m) }"""
    # the ball rolls slowly across our half; the robot starts off the line
    s = """scene s { ball at (-2 m, -1.5 m) moving (0 m/s, 0.7 m/s)
      robot 0 at (-3 m, 1.5 m) runs t() }"""
    ro = run(t, s, 5.0)
    goal = (-4.5, 0.0)
    for f in ro.frames:
        if f.t < 1.5:
            continue
        r = f.robots[ME]
        ball = (f.ball.x, f.ball.y)
        d, u = _distance_to_segment(r.x, r.y, goal, ball)
        assert d < 0.09, f"off the line by {d:.3f} m at {f.t:.2f} s"  # the body covers the line
        assert 0.0 < u < 1.0  # between the goal and the ball
        assert abs(math.hypot(r.x - goal[0], r.y - goal[1]) - 1.0) < 0.1
    # with the ball at rest it settles on the block point, facing the ball
    r = ro.frames[-1].robots[ME]
    b = ro.frames[-1].ball
    assert angle_diff(r.theta, math.atan2(b.y - r.y, b.x - r.x)) < math.radians(5)


def test_block_is_never_done() -> None:
    t = """tactic t() { start b
      state b = Block(distance = 0.5 m) { when done -> fin }
      success state fin }"""
    ro = run(t, "scene s { ball at (0 m, 0 m) robot 0 at (-4 m, 0 m) runs t() }", 3.0)
    assert not ro.switches
