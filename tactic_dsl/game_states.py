"""The game states a tactic, play or playbook may ask about, as the language knows them (no runtime import).

``GAME_STATES`` are the team-relative states of runtime/game/state.py (``GameState`` values, in its order); each
game-state predicate of the registry is true in exactly the states ``STATE_PREDICATES`` lists for it (the runtime
registers them from this table, runtime/stp/predicates.py). The checker evaluates a playbook's guards over these
states to tell which states no entry covers and which entries can never apply (tactic_dsl/checks/playbook.py).
"""

from __future__ import annotations

GAME_STATES: tuple[str, ...] = (
    "halt", "stop", "prepare_kickoff_us", "prepare_kickoff_them", "kickoff_us", "kickoff_them",
    "prepare_penalty_us", "prepare_penalty_them", "penalty_us", "penalty_them", "direct_free_us",
    "direct_free_them", "ball_placement_us", "ball_placement_them", "timeout_us", "timeout_them", "running",
    "break", "post_game",
)

# predicate -> (the states it holds in, its documentation line)
STATE_PREDICATES: dict[str, tuple[frozenset[str], str]] = {
    "halted": (frozenset({"halt"}), "The referee has halted the game (HALT): no robot may move."),
    "stopped": (frozenset({"stop"}), "The game is stopped (STOP): at most 1.5 m/s, 0.5 m from the ball, no kicks."),
    "running": (frozenset({"running"}), "Open play: the ball is in play after a restart, or FORCE_START."),
    "our_kickoff": (frozenset({"prepare_kickoff_us", "kickoff_us"}),
                    "Our kickoff: its preparation, then after NORMAL_START until the ball is in play."),
    "their_kickoff": (frozenset({"prepare_kickoff_them", "kickoff_them"}),
                      "Their kickoff: its preparation, then after NORMAL_START until the ball is in play."),
    "our_penalty": (frozenset({"prepare_penalty_us", "penalty_us"}), "Our penalty kick (prepared or taken)."),
    "their_penalty": (frozenset({"prepare_penalty_them", "penalty_them"}), "Their penalty kick (prepared or taken)."),
    "our_free_kick": (frozenset({"direct_free_us"}), "Our free kick (DIRECT_FREE), until the ball is in play."),
    "their_free_kick": (frozenset({"direct_free_them"}), "Their free kick (DIRECT_FREE), until the ball is in play."),
    "our_ball_placement": (frozenset({"ball_placement_us"}),
                           "We are to place the ball at `placement_target` (BALL_PLACEMENT)."),
    "their_ball_placement": (frozenset({"ball_placement_them"}),
                             "They place the ball: keep 0.5 m from the ball and from its way to the target."),
    "our_timeout": (frozenset({"timeout_us"}), "Our team's timeout."),
    "their_timeout": (frozenset({"timeout_them"}), "The other team's timeout."),
    "preparing": (frozenset({"prepare_kickoff_us", "prepare_kickoff_them", "prepare_penalty_us",
                             "prepare_penalty_them"}),
                  "A kickoff or penalty is being prepared: the ball may not be touched until NORMAL_START."),
    "game_break": (frozenset({"break", "post_game"}), "Between the halves, before the game, or after it."),
}

# game-state world functions whose value does not follow from the state alone (the checker takes them as unknown)
OTHER_GAME_FUNCTIONS: dict[str, tuple[str, str]] = {
    "ball_in_play": ("bool", "The ball is in play: it moved 0.05 m after the restart's kick, or the restart timed "
                             "out (in open play always)."),
    "placement_target": ("point", "Where the ball is to be placed (BALL_PLACEMENT's designated position, in our "
                                  "team's frame); the ball's position when the referee names none."),
    "game_state_time": ("duration", "Time since the game state began (since the referee's last command took "
                                    "effect, or the ball came into play)."),
}


def truth_in(func: str, state: str) -> bool | None:
    """Whether the game-state predicate ``func`` holds in ``state``; None for any other function."""
    entry = STATE_PREDICATES.get(func)
    return None if entry is None else state in entry[0]
