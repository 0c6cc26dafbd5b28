"""The game-state model: every referee command -> the team-relative state, for both colours and both halves;
the ball in play after 0.05 m or the timeouts; team infos; silence; the world's default game."""

from __future__ import annotations

import pickle

import pytest

from runtime.game import (
    FREE_KICK_TIMEOUT,
    KICKOFF_TIMEOUT,
    GameSituation,
    GameState,
    GameStateTracker,
)
from runtime.radio.referee import COMMAND_NAMES, RefereeState, TeamInfo, decode_referee, encode_referee
from runtime.stp.team import mirror_world
from runtime.world.types import BallState, RobotId, RobotState, WorldState, world_state

S = GameState
COLOURED = {"PREPARE_KICKOFF": S.prepare_kickoff_us, "PREPARE_PENALTY": S.prepare_penalty_us,
            "DIRECT_FREE": S.direct_free_us, "INDIRECT_FREE": S.direct_free_us, "TIMEOUT": S.timeout_us,
            "BALL_PLACEMENT": S.ball_placement_us}


def ref(command: str, counter: int = 1, **kw) -> RefereeState:
    """A referee state as the receiver decodes it off the wire."""
    return decode_referee(encode_referee(command, command_counter=counter, **kw))


def expected(command: str, team: str) -> GameState:
    if command == "HALT":
        return S.halt
    if command in ("STOP", "GOAL_YELLOW", "GOAL_BLUE"):
        return S.stop
    if command in ("NORMAL_START", "FORCE_START"):
        return S.running
    head, _, colour = command.rpartition("_")
    ours = COLOURED[head]
    return ours if colour.lower() == team else ours.mirrored()


@pytest.mark.parametrize("team", ["blue", "yellow"])
@pytest.mark.parametrize("positive", [True, False])
@pytest.mark.parametrize("command", sorted(COMMAND_NAMES.values()))
def test_every_command_gives_its_state(command: str, team: str, positive: bool) -> None:
    tr = GameStateTracker(team, attack_positive_x=None)  # type: ignore[arg-type]
    blue_pos = positive == (team == "blue")  # our half positive: we attack -x
    tr.referee(ref(command, blue_team_on_positive_half=blue_pos, designated_position=(1.0, -2.0)), 0.0)
    sit = tr.update(0.0, (0.0, 0.0))
    assert sit.state is expected(command, team) and sit.command == command
    assert tr.attack_positive_x is (not positive)
    s = -1.0 if positive else 1.0
    assert sit.placement_target == pytest.approx((s * 1.0, s * -2.0))
    assert sit.ball_in_play is (sit.state is S.running)


@pytest.mark.parametrize("team", ["blue", "yellow"])
def test_kickoff_then_ball_moved_is_open_play(team: str) -> None:
    tr = GameStateTracker(team)  # type: ignore[arg-type]
    colour = team.upper()
    tr.referee(ref(f"PREPARE_KICKOFF_{colour}", 1), 0.0)
    assert tr.update(0.5, (0.0, 0.0)).state is S.prepare_kickoff_us
    tr.referee(ref("NORMAL_START", 2), 1.0)
    sit = tr.update(1.0, (0.0, 0.0))
    assert sit.state is S.kickoff_us and not sit.ball_in_play and sit.since == 1.0
    assert tr.update(1.1, (0.04, 0.0)).state is S.kickoff_us  # 0.04 m: not yet
    tr.referee(ref("NORMAL_START", 2), 1.15)  # repeated packet: nothing restarts
    sit = tr.update(1.2, (0.051, 0.0))
    assert sit.state is S.running and sit.ball_in_play and sit.since == 1.2
    other = "YELLOW" if team == "blue" else "BLUE"
    tr.referee(ref(f"PREPARE_KICKOFF_{other}", 3), 2.0)
    tr.referee(ref("NORMAL_START", 4), 3.0)
    assert tr.update(3.0, (0.0, 0.0)).state is S.kickoff_them


def test_kickoff_timeout_puts_the_ball_in_play() -> None:
    tr = GameStateTracker("blue")
    tr.referee(ref("PREPARE_KICKOFF_BLUE", 1), 0.0)
    tr.referee(ref("NORMAL_START", 2), 1.0)
    assert tr.update(1.0 + KICKOFF_TIMEOUT - 0.01, (0.0, 0.0)).state is S.kickoff_us
    sit = tr.update(1.0 + KICKOFF_TIMEOUT, (0.0, 0.0))
    assert sit.state is S.running and sit.ball_in_play


@pytest.mark.parametrize("division", ["A", "B"])
def test_free_kick_timeout_by_division(division: str) -> None:
    tr = GameStateTracker("yellow", division=division)  # type: ignore[arg-type]
    tr.referee(ref("DIRECT_FREE_BLUE", 1), 2.0)
    timeout = FREE_KICK_TIMEOUT[division]
    assert tr.update(2.0 + timeout - 0.01, (1.0, 1.0)).state is S.direct_free_them
    assert tr.update(2.0 + timeout, (1.0, 1.0)).state is S.running


def test_unseen_ball_does_not_count_as_moved() -> None:
    tr = GameStateTracker("blue")
    tr.referee(ref("DIRECT_FREE_BLUE", 1), 0.0)
    assert tr.update(0.1, None).ball_seen is False
    assert tr.update(0.2, (1.0, 1.0)).state is S.direct_free_us  # first sight is the reference
    assert tr.update(0.3, (1.0, 1.0), ball_seen=False).state is S.direct_free_us
    assert tr.update(0.4, (1.1, 1.0)).state is S.running


def test_penalty_stays_with_the_ball_in_play() -> None:
    tr = GameStateTracker("blue")
    tr.referee(ref("PREPARE_PENALTY_YELLOW", 1), 0.0)
    assert tr.update(0.0, (-2.0, 0.0)).state is S.prepare_penalty_them
    tr.referee(ref("NORMAL_START", 2), 1.0)
    assert tr.update(1.0, (-2.0, 0.0)).state is S.penalty_them
    sit = tr.update(1.5, (-2.5, 0.0))
    assert sit.state is S.penalty_them and sit.ball_in_play
    tr.referee(ref("STOP", 3), 2.0)
    sit = tr.update(2.0, (-2.5, 0.0))
    assert sit.state is S.stop and not sit.ball_in_play and sit.since == 2.0


def test_normal_start_without_prepare_is_open_play() -> None:
    tr = GameStateTracker("blue")
    tr.referee(ref("STOP", 1), 0.0)
    tr.referee(ref("NORMAL_START", 2), 1.0)
    assert tr.update(1.0, (0.0, 0.0)).state is S.running


def test_stages_break_and_post_game_but_halt_wins() -> None:
    tr = GameStateTracker("blue")
    tr.referee(ref("STOP", 1, stage="NORMAL_HALF_TIME"), 0.0)
    assert tr.update(0.0).state is S.break_ and S.break_.value == "break"
    tr.referee(ref("STOP", 1, stage="POST_GAME"), 1.0)
    assert tr.update(1.0).state is S.post_game
    tr.referee(ref("HALT", 2, stage="POST_GAME"), 2.0)
    assert tr.update(2.0).state is S.halt


@pytest.mark.parametrize("team", ["blue", "yellow"])
def test_team_infos_next_command_and_target_for_our_colour(team: str) -> None:
    ours = TeamInfo(goalkeeper=3, yellow_cards=2, red_cards=1, max_allowed_bots=9, can_place_ball=True)
    theirs = TeamInfo(goalkeeper=7, max_allowed_bots=11)
    kw = {"blue": ours, "yellow": theirs} if team == "blue" else {"blue": theirs, "yellow": ours}
    colour = team.upper()
    tr = GameStateTracker(team, attack_positive_x=False)  # type: ignore[arg-type]
    tr.referee(ref(f"BALL_PLACEMENT_{colour}", 5, designated_position=(2.0, 1.5),
                   next_command=f"DIRECT_FREE_{colour}", **kw), 0.0)
    sit = tr.update(0.0, (0.0, 0.0))
    assert sit.state is S.ball_placement_us and sit.placement_target == pytest.approx((-2.0, -1.5))
    assert sit.next_state is S.direct_free_us
    assert (sit.our_goalkeeper, sit.their_goalkeeper) == (3, 7)
    assert (sit.our_yellow_cards, sit.our_red_cards, sit.max_allowed_bots) == (2, 1, 9)


def test_decode_carries_the_team_infos() -> None:
    info = TeamInfo(name="x", goalkeeper=4, yellow_cards=1, yellow_card_times=(60_000_000,), can_place_ball=False,
                    max_allowed_bots=10)
    st = decode_referee(encode_referee("STOP", blue=info))
    assert st.blue == info and st.yellow == TeamInfo()


def test_silence_stops_then_halts_and_is_reported() -> None:
    tr = GameStateTracker("blue", silence_stop=1.0, silence_halt=10.0)
    tr.referee(ref("FORCE_START", 1), 0.0)
    assert tr.update(1.0, (0.0, 0.0)).state is S.running
    sit = tr.update(1.01, (0.0, 0.0))
    assert sit.referee_silent and sit.state is S.stop and sit.command == "FORCE_START"
    assert tr.update(10.5, (0.0, 0.0)).state is S.halt
    tr.referee(ref("FORCE_START", 1), 11.0)  # heard again: what it says is in force again
    sit = tr.update(11.0, (0.0, 0.0))
    assert sit.state is S.running and not sit.referee_silent


def test_never_heard_is_silent_too() -> None:
    tr = GameStateTracker("blue", silence_stop=1.0)
    assert tr.update(0.0).state is S.running
    sit = tr.update(1.5)
    assert sit.referee_silent and sit.state is S.stop
    assert not GameStateTracker("blue").update(100.0).referee_silent  # no timeout: never silent


def test_the_world_default_is_open_play_and_repr_unchanged() -> None:
    w = WorldState(0.0, BallState(0.0, 0.0))
    assert w.game is GameSituation.running() and w.game.state is S.running and w.game.ball_in_play
    assert repr(w) == "WorldState(t=0.0, ball=BallState(x=0.0, y=0.0, vx=0.0, vy=0.0, z=0.0), robots={})"
    assert world_state(0.0, BallState(0.0, 0.0), {}) == w
    assert repr(pickle.loads(pickle.dumps(w))) == repr(w)
    g = GameSituation(state=S.stop)
    assert "game=" in repr(world_state(0.0, BallState(0.0, 0.0), {}, g))


def test_mirrored_world_swaps_us_and_them() -> None:
    g = GameSituation(state=S.ball_placement_us, placement_target=(1.0, 2.0), our_goalkeeper=1,
                      their_goalkeeper=2, next_state=S.direct_free_us)
    w = WorldState(0.0, BallState(1.0, 0.0), {RobotId("blue", 0): RobotState(1.0, 0.0, 0.0)}, g)
    m = mirror_world(w).game
    assert m.state is S.ball_placement_them and m.placement_target == (-1.0, -2.0)
    assert (m.our_goalkeeper, m.their_goalkeeper, m.next_state) == (2, 1, S.direct_free_them)
    assert mirror_world(WorldState(0.0, BallState(0.0, 0.0))).game is GameSituation.running()


def test_bad_team_or_division_is_a_clear_error() -> None:
    with pytest.raises(ValueError, match="team must be"):
        GameStateTracker("red")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="division"):
        GameStateTracker("blue", division="C")  # type: ignore[arg-type]
