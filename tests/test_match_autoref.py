"""The auto-referee on scripted worlds: one test per game event, and the protobuf form of each event."""

from __future__ import annotations

import pytest

from runtime.match.autoref import AutoRefConfig, AutoReferee, Command
from runtime.match.events import GameEvent, from_proto, to_proto
from runtime.world.field import Field
from runtime.world.types import BallState, RobotId, RobotState, WorldState

B0, B1, Y0, Y1 = RobotId("blue", 0), RobotId("blue", 1), RobotId("yellow", 0), RobotId("yellow", 1)
FIELD = Field.division("B")  # 9 x 6 m, goal 1 m wide, defense area 1 x 2 m
RUN = Command("FORCE_START", 1)


def ref(**kw) -> AutoReferee:
    return AutoReferee(AutoRefConfig(FIELD, "B", **kw), keepers={"blue": 0, "yellow": 0})


def world(t: float, ball: tuple[float, ...], robots: dict[RobotId, tuple[float, ...]] | None = None) -> WorldState:
    return WorldState(t, BallState(*ball), {k: RobotState(*v) for k, v in (robots or {}).items()})


def feed(ar: AutoReferee, frames, command=RUN, touches=None) -> list[GameEvent]:
    out: list[GameEvent] = []
    for i, ws in enumerate(frames):
        out.extend(ar.observe(ws, command, touches=None if touches is None else touches[i]))
    return out


def kinds(events) -> list[str]:
    return [e.kind for e in events]


def test_goal_between_the_posts_by_the_team_attacking_that_goal():
    ar = ref()
    frames = [world(0.00, (4.3, 0.2, 3.0, 0.0), {B1: (3.3, 0.2, 0.0)}),
              world(0.05, (4.45, 0.2, 3.0, 0.0), {B1: (3.9, 0.2, 0.0)}),
              world(0.10, (4.6, 0.2, 3.0, 0.0), {B1: (3.9, 0.2, 0.0)})]
    ev = feed(ar, frames, touches=[[B1], [], []])
    assert kinds(ev) == ["POSSIBLE_GOAL"]
    g = ev[0]
    assert g.team == "blue" and g.bot == 1 and g.location == pytest.approx((4.5, 0.2), abs=0.01)
    assert g.details["kicking_team"] == "blue" and g.details["max_ball_height"] == 0.0
    # nothing more until the referee's next command
    assert feed(ar, [world(0.15, (4.62, 0.2))]) == []


def test_blue_defends_positive_x_after_sides_change():
    ar = ref(blue_on_positive_half=True)
    ev = feed(ar, [world(0.0, (4.4, 0.0, 3.0, 0.0)), world(0.05, (4.6, 0.0, 3.0, 0.0))])
    assert kinds(ev) == ["POSSIBLE_GOAL"] and ev[0].team == "yellow"


def test_a_chip_over_the_crossbar_is_ball_out_over_the_goal_line():
    ar = ref()
    frames = [world(0.0, (4.3, 0.0, 3.0, 0.0, 0.3), {Y1: (4.0, 1.0, 0.0)}),
              world(0.05, (4.6, 0.0, 3.0, 0.0, 0.25))]
    ar.last_touch = Y1
    ev = feed(ar, frames)
    assert kinds(ev) == ["BALL_LEFT_FIELD_GOAL_LINE"] and ev[0].team == "yellow"


def test_ball_out_over_the_touch_line_by_the_last_toucher_where_it_crossed():
    ar = ref()
    frames = [world(0.0, (1.0, 2.9, 0.0, 2.0), {Y0: (1.0, 2.8, 0.0)}),
              world(0.05, (1.0, 3.0, 0.0, 2.0), {Y0: (1.0, 2.6, 0.0)}),
              world(0.10, (1.05, 3.1, 1.0, 2.0), {Y0: (1.0, 2.6, 0.0)})]
    ev = feed(ar, frames, touches=[[Y0], [], []])
    assert kinds(ev) == ["BALL_LEFT_FIELD_TOUCH_LINE"]
    assert ev[0].team == "yellow" and ev[0].bot == 0
    assert ev[0].location == pytest.approx((1.0 + 0.05 * (3.0215 - 3.0) / 0.1, 3.0), abs=1e-6)


def test_ball_out_over_the_goal_line_beside_the_goal():
    ar = ref()
    ar.last_touch = B0
    ev = feed(ar, [world(0.0, (4.45, 1.5)), world(0.05, (4.55, 1.5))])
    assert kinds(ev) == ["BALL_LEFT_FIELD_GOAL_LINE"] and ev[0].team == "blue"


def test_no_ball_out_while_the_game_is_stopped():
    ar = ref()
    ev = feed(ar, [world(0.0, (1.0, 2.9)), world(0.05, (1.0, 3.1))], command=Command("STOP", 1))
    assert "BALL_LEFT_FIELD_TOUCH_LINE" not in kinds(ev)


def test_no_progress_after_ten_seconds_in_division_b():
    ar = ref()
    frames = [world(i * 0.5, (0.5 + 0.001 * i, 0.0)) for i in range(22)]
    ev = feed(ar, frames)
    assert kinds(ev) == ["NO_PROGRESS_IN_GAME"] and ev[0].t == pytest.approx(10.0)
    ar2 = ref()
    moving = [world(i * 0.5, (0.1 * i, 0.0)) for i in range(30)]
    assert feed(ar2, moving) == []


def test_stop_speed_only_after_the_grace_time_and_once_per_robot():
    ar = ref()
    stop = Command("STOP", 2)
    fast = {B1: (-2.0, 0.0, 0.0, 2.0, 0.0)}
    assert feed(ar, [world(t, (0.0, 0.0), fast) for t in (0.0, 1.0, 1.9)], command=stop) == []
    ev = feed(ar, [world(t, (0.0, 0.0), fast) for t in (2.0, 2.5)], command=stop)
    assert kinds(ev) == ["BOT_TOO_FAST_IN_STOP"] and ev[0].bot == 1 and ev[0].details["speed"] == 2.0
    slow = {B1: (-2.0, 0.0, 0.0, 1.5, 0.0)}  # at the limit: fine
    assert feed(ref(), [world(t, (0.0, 0.0), slow) for t in (0.0, 3.0)], command=stop) == []


def test_stop_distance_to_the_ball():
    ar = ref()
    stop = Command("STOP", 2)
    near = {Y1: (0.4, 0.0, 3.14)}  # hull 0.31 m from the ball
    ev = feed(ar, [world(t, (0.0, 0.0), near) for t in (0.0, 2.5, 3.0)], command=stop)
    assert kinds(ev) == ["DEFENDER_TOO_CLOSE_TO_KICK_POINT"] and ev[0].team == "yellow"
    assert ev[0].details["distance"] == pytest.approx(0.31)
    ok = {Y1: (0.6, 0.0, 3.14)}  # hull 0.51 m away
    assert feed(ref(), [world(t, (0.0, 0.0), ok) for t in (0.0, 3.0)], command=stop) == []


def test_defenders_keep_away_from_a_free_kick_until_the_ball_is_in_play():
    ar = ref()
    ar.observe(world(0.0, (1.0, 1.0)), Command("STOP", 1))
    free = Command("DIRECT_FREE_BLUE", 2)
    ev = feed(ar, [world(t, (1.0, 1.0), {Y0: (1.3, 1.0, 0.0), B1: (0.85, 1.0, 0.0)}) for t in (0.1, 2.2)],
              command=free)
    assert kinds(ev) == ["DEFENDER_TOO_CLOSE_TO_KICK_POINT"] and ev[0].team == "yellow"


def test_defender_touching_the_ball_in_its_own_defense_area():
    ar = ref()  # blue defends -x: its defense area is x in [-4.5, -3.5], |y| <= 1
    ev = feed(ar, [world(0.0, (-3.8, 0.3), {B1: (-3.9, 0.3, 0.0)})], touches=[[B1]])
    assert kinds(ev) == ["DEFENDER_IN_DEFENSE_AREA"] and ev[0].team == "blue" and ev[0].bot == 1
    keeper = ref()
    assert feed(keeper, [world(0.0, (-3.8, 0.3), {B0: (-3.9, 0.3, 0.0)})], touches=[[B0]]) == []


def test_attacker_touching_the_ball_in_the_opponents_defense_area():
    ar = ref()
    ev = feed(ar, [world(0.0, (3.8, 0.0), {B1: (3.7, 0.0, 0.0)})], touches=[[B1]])
    assert kinds(ev) == ["ATTACKER_TOUCHED_BALL_IN_DEFENSE_AREA"] and ev[0].team == "blue"


def test_attacker_too_close_to_the_defense_area_during_stop():
    ar = ref()
    stop = Command("STOP", 3)
    ev = feed(ar, [world(t, (0.0, 2.0), {B1: (3.3, 0.0, 0.0)}) for t in (0.0, 2.5)], command=stop)
    assert kinds(ev) == ["ATTACKER_TOO_CLOSE_TO_DEFENSE_AREA"]


def test_double_touch_after_a_free_kick():
    ar = ref()
    ar.observe(world(0.0, (0.0, 0.0)), Command("STOP", 1))
    free = Command("DIRECT_FREE_BLUE", 2)
    r = {B1: (-0.11, 0.0, 0.0)}
    frames = [world(0.1, (0.0, 0.0), r), world(0.2, (0.03, 0.0), r), world(0.3, (0.08, 0.0), r),
              world(0.4, (0.10, 0.0), r), world(0.5, (0.11, 0.0), {B1: (0.0, 0.0, 0.0)})]
    ev = feed(ar, frames, command=free, touches=[[B1], [B1], [], [], [B1]])
    assert kinds(ev) == ["ATTACKER_DOUBLE_TOUCHED_BALL"] and ev[0].bot == 1
    # another robot touched in between: no foul
    ar2 = ref()
    ar2.observe(world(0.0, (0.0, 0.0)), Command("STOP", 1))
    ev2 = feed(ar2, frames, command=free, touches=[[B1], [B1], [], [Y0], [B1]])
    assert ev2 == []


def test_crash_unique_and_drawn():
    ar = ref()
    frames = [world(0.0, (3.0, 2.0), {B1: (0.0, 0.0, 0.0, 2.5, 0.0), Y1: (0.3, 0.0, 3.14, 0.0, 0.0)}),
              world(0.05, (3.0, 2.0), {B1: (0.12, 0.0, 0.0, 2.5, 0.0), Y1: (0.3, 0.0, 3.14, 0.0, 0.0)})]
    ev = feed(ar, frames)
    assert kinds(ev) == ["BOT_CRASH_UNIQUE"] and ev[0].team == "blue" and ev[0].details["victim"] == 1
    ar2 = ref()
    frames2 = [world(0.0, (3.0, 2.0), {B1: (0.0, 0.0, 0.0, 1.0, 0.0), Y1: (0.3, 0.0, 3.14, -1.0, 0.0)}),
               world(0.05, (3.0, 2.0), {B1: (0.06, 0.0, 0.0, 1.0, 0.0), Y1: (0.24, 0.0, 3.14, -1.0, 0.0)})]
    ev2 = feed(ar2, frames2)
    assert kinds(ev2) == ["BOT_CRASH_DRAWN"] and ev2[0].details["crash_speed"] == pytest.approx(2.0)
    slow = ref()
    frames3 = [world(0.0, (3.0, 2.0), {B1: (0.0, 0.0, 0.0, 1.2, 0.0), Y1: (0.3, 0.0, 3.14, 0.0, 0.0)}),
               world(0.05, (3.0, 2.0), {B1: (0.12, 0.0, 0.0, 1.2, 0.0), Y1: (0.3, 0.0, 3.14, 0.0, 0.0)})]
    assert feed(slow, frames3) == []


def test_too_many_robots():
    ar = ref()
    seven = {RobotId("yellow", i): (0.5 * i - 2, 1.0, 0.0) for i in range(7)}
    ev = feed(ar, [world(0.0, (0.0, -2.0), seven), world(0.1, (0.0, -2.0), seven)])
    assert kinds(ev) == ["TOO_MANY_ROBOTS"] and ev[0].team == "yellow"
    assert ev[0].details["num_robots_on_field"] == 7 and ev[0].details["num_robots_allowed"] == 6


def test_placement_succeeded_once_the_placer_lets_go():
    ar = ref()
    place = Command("BALL_PLACEMENT_BLUE", 4, (2.0, 1.0))
    ev = feed(ar, [world(0.0, (1.0, 1.0), {B1: (0.9, 1.0, 0.0)}),
                   world(3.0, (1.95, 1.0), {B1: (1.84, 1.0, 0.0)}),   # still at the ball
                   world(3.5, (1.95, 1.0), {B1: (1.6, 1.0, 0.0)})], command=place)
    assert kinds(ev) == ["PLACEMENT_SUCCEEDED"] and ev[0].team == "blue"
    assert ev[0].details["time_taken"] == pytest.approx(3.5)
    assert ev[0].details["precision"] == pytest.approx(0.05)


def test_the_other_team_interfering_with_a_placement():
    ar = ref()
    place = Command("BALL_PLACEMENT_BLUE", 4, (2.0, 1.0))
    ev = feed(ar, [world(t, (0.0, 1.0), {Y1: (1.0, 1.2, 0.0)}) for t in (0.0, 2.5)], command=place)
    assert kinds(ev) == ["BOT_INTERFERED_PLACEMENT"] and ev[0].team == "yellow"


@pytest.mark.parametrize("ev", [
    GameEvent("BALL_LEFT_FIELD_TOUCH_LINE", 1.5, "yellow", 3, (1.0, 3.0)),
    GameEvent("POSSIBLE_GOAL", 2.0, "blue", 1, (4.5, 0.2),
              {"kicking_team": "blue", "max_ball_height": 0.05, "kick_location": (3.0, 0.0)}),
    GameEvent("NO_PROGRESS_IN_GAME", 3.0, None, None, (0.5, 0.0), {"time": 10.0}),
    GameEvent("BOT_CRASH_DRAWN", 4.0, None, None, (0.2, 0.0), {"bot_blue": 1, "bot_yellow": 2, "crash_speed": 2.0}),
    GameEvent("BOT_CRASH_UNIQUE", 4.0, "blue", 1, (0.2, 0.0), {"victim": 2, "crash_speed": 2.5}),
    GameEvent("TOO_MANY_ROBOTS", 5.0, "yellow", None, None, {"num_robots_allowed": 6, "num_robots_on_field": 7}),
    GameEvent("PLACEMENT_SUCCEEDED", 6.0, "blue", None, None, {"time_taken": 3.5, "precision": 0.05}),
])
def test_events_round_trip_through_the_game_controllers_protobuf(ev):
    msg = to_proto(ev)
    assert msg.IsInitialized()
    back = from_proto(type(msg).FromString(msg.SerializeToString()), t=ev.t)
    assert back.kind == ev.kind and back.team == ev.team and back.bot == ev.bot
    if ev.location is not None:
        assert back.location == pytest.approx(ev.location, abs=1e-6)
    for k, v in ev.details.items():
        assert back.details[k] == (pytest.approx(v, abs=1e-6) if not isinstance(v, str) else v), k


def test_an_unknown_kind_is_refused():
    with pytest.raises(ValueError, match="unknown game event kind"):
        GameEvent("BALL_WENT_AWAY", 0.0)
