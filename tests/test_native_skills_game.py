"""The native core reads the referee's game situation (native/src/game.rs) as Python has it: every field, the
team-relative flags and the rules' questions (may we kick, the speed limit), for every state."""

from __future__ import annotations

from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from runtime import core
from runtime.game import rules
from runtime.game.state import GameSituation, GameState

native: Any = core.native_module()
needs_native = pytest.mark.skipif(native is None, reason="the native core is not built (scripts/build-native)")
opt_int = st.none() | st.integers(0, 15)
situations = st.builds(
    GameSituation, state=st.sampled_from(list(GameState)), command=st.sampled_from(["STOP", "HALT", "", "X"]),
    stage=st.sampled_from(["NORMAL_FIRST_HALF", "POST_GAME"]), since=st.floats(-1e3, 1e3),
    ball_in_play=st.booleans(), placement_target=st.none() | st.tuples(st.floats(-5, 5), st.floats(-4, 4)),
    next_state=st.none() | st.sampled_from(list(GameState)), our_goalkeeper=opt_int, their_goalkeeper=opt_int,
    our_yellow_cards=st.integers(0, 3), our_red_cards=st.integers(0, 3), max_allowed_bots=opt_int,
    referee_silent=st.booleans(), ball_seen=st.booleans())


@needs_native
@given(situations)
@settings(max_examples=300, deadline=None)
def test_situation_reads_as_python(sit: GameSituation) -> None:
    head, team, asks = native.game_situation_fields(sit)
    assert head == (sit.state.value, sit.command, sit.stage, sit.since, sit.ball_in_play, sit.placement_target,
                    sit.next_state.value if sit.next_state is not None else None)
    assert team == (sit.our_goalkeeper, sit.their_goalkeeper, sit.our_yellow_cards, sit.our_red_cards,
                    sit.max_allowed_bots, sit.referee_silent, sit.ball_seen)
    assert asks == (sit.state.ours, sit.state.theirs, rules.may_kick(sit), rules.speed_limit(sit), sit.is_default)


@needs_native
def test_default_is_running() -> None:
    assert native.game_situation_fields(GameSituation())[2] == (False, False, True, None, True)


@needs_native
def test_unknown_state_is_a_clear_error() -> None:
    class Fake:
        state = "sideways"

    bad = GameSituation()
    fake = Fake()
    for k in GameSituation.__slots__:
        if k != "state":
            setattr(fake, k, getattr(bad, k))
    with pytest.raises(ValueError, match='unknown game state "sideways"'):
        native.game_situation_fields(fake)
