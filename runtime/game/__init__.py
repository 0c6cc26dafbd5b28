"""The game as the referee runs it: team-relative game states (:mod:`runtime.game.state`)."""

from __future__ import annotations

from .state import (
    BALL_UNSEEN,
    FREE_KICK_TIMEOUT,
    KICKOFF_TIMEOUT,
    PENALTY_TIMEOUT,
    RUNNING,
    GameSituation,
    GameState,
    GameStateTracker,
    game_state_of,
)

__all__ = ["BALL_UNSEEN", "FREE_KICK_TIMEOUT", "KICKOFF_TIMEOUT", "PENALTY_TIMEOUT", "RUNNING", "GameSituation",
           "GameState", "GameStateTracker", "game_state_of"]
