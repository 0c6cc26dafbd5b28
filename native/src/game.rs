//! The game situation natively: `runtime.game.state.GameSituation` (the referee's state, team-relative) as the
//! native skills, rules and predicates read it, built once per world picture from the Python object.
//! `GameState`'s variants are in the Python enum's declaration order; the sets of states the rules name
//! (runtime/game/rules.py: NO_KICK_STATES, KICKER_STATES, ...) are methods here so every native user agrees.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// `runtime.game.state.GameState`, in declaration order (`as u8` is the index in `GameState.__members__`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
#[repr(u8)]
pub enum GameState {
    Halt,
    Stop,
    PrepareKickoffUs,
    PrepareKickoffThem,
    KickoffUs,
    KickoffThem,
    PreparePenaltyUs,
    PreparePenaltyThem,
    PenaltyUs,
    PenaltyThem,
    DirectFreeUs,
    DirectFreeThem,
    BallPlacementUs,
    BallPlacementThem,
    TimeoutUs,
    TimeoutThem,
    #[default]
    Running,
    Break,
    PostGame,
}

use GameState::*;

/// Every state with its Python value, in declaration order.
pub const STATES: [(GameState, &str); 19] = [
    (Halt, "halt"),
    (Stop, "stop"),
    (PrepareKickoffUs, "prepare_kickoff_us"),
    (PrepareKickoffThem, "prepare_kickoff_them"),
    (KickoffUs, "kickoff_us"),
    (KickoffThem, "kickoff_them"),
    (PreparePenaltyUs, "prepare_penalty_us"),
    (PreparePenaltyThem, "prepare_penalty_them"),
    (PenaltyUs, "penalty_us"),
    (PenaltyThem, "penalty_them"),
    (DirectFreeUs, "direct_free_us"),
    (DirectFreeThem, "direct_free_them"),
    (BallPlacementUs, "ball_placement_us"),
    (BallPlacementThem, "ball_placement_them"),
    (TimeoutUs, "timeout_us"),
    (TimeoutThem, "timeout_them"),
    (Running, "running"),
    (Break, "break"),
    (PostGame, "post_game"),
];

impl GameState {
    /// The state of a `GameState` value ("stop", "break", ...), None for an unknown one.
    pub fn from_value(v: &str) -> Option<GameState> {
        STATES.iter().find(|(_, s)| *s == v).map(|(g, _)| *g)
    }

    /// The Python enum's value.
    pub fn value(self) -> &'static str {
        STATES[self as usize].1
    }

    /// `GameState.ours`: a state of our team's restart, placement or timeout.
    pub fn ours(self) -> bool {
        self.value().ends_with("_us")
    }

    /// `GameState.theirs`.
    pub fn theirs(self) -> bool {
        self.value().ends_with("_them")
    }

    /// `rules.NO_KICK_STATES`: no robot of ours may kick.
    pub fn no_kick(self) -> bool {
        matches!(
            self,
            Halt | Stop
                | PrepareKickoffUs
                | PrepareKickoffThem
                | KickoffThem
                | PreparePenaltyUs
                | PreparePenaltyThem
                | PenaltyThem
                | DirectFreeThem
                | BallPlacementThem
                | TimeoutUs
                | TimeoutThem
                | Break
                | PostGame
        )
    }

    /// `rules.NO_TOUCH_STATES`: a robot of ours touching the ball breaks a rule.
    pub fn no_touch(self) -> bool {
        matches!(
            self,
            Stop | PrepareKickoffUs
                | PrepareKickoffThem
                | KickoffThem
                | PreparePenaltyUs
                | PreparePenaltyThem
                | PenaltyThem
                | DirectFreeThem
                | BallPlacementThem
        )
    }

    /// `rules.KICKER_STATES`: our restarts, one robot of ours (the kicker) exempt.
    pub fn kicker(self) -> bool {
        matches!(
            self,
            KickoffUs | DirectFreeUs | PenaltyUs | PrepareKickoffUs | PreparePenaltyUs
        )
    }

    /// `rules.PREPARE_STATES`.
    pub fn prepare(self) -> bool {
        matches!(
            self,
            PrepareKickoffUs | PrepareKickoffThem | PreparePenaltyUs | PreparePenaltyThem
        )
    }

    /// `rules.SET_PIECE_STATES`.
    pub fn set_piece(self) -> bool {
        matches!(self, KickoffUs | KickoffThem | PenaltyUs | PenaltyThem)
    }
}

/// `GameSituation`, field for field (team frame; `None` where Python has None).
#[derive(Clone, Debug, PartialEq)]
pub struct GameSituation {
    pub state: GameState,
    pub command: String,
    pub stage: String,
    pub since: f64,
    pub ball_in_play: bool,
    pub placement_target: Option<(f64, f64)>,
    pub next_state: Option<GameState>,
    pub our_goalkeeper: Option<i64>,
    pub their_goalkeeper: Option<i64>,
    pub our_yellow_cards: i64,
    pub our_red_cards: i64,
    pub max_allowed_bots: Option<i64>,
    pub referee_silent: bool,
    pub ball_seen: bool,
}

impl Default for GameSituation {
    /// `RUNNING`: open play with no referee, the default of every world.
    fn default() -> Self {
        GameSituation {
            state: Running,
            command: "FORCE_START".to_string(),
            stage: "NORMAL_FIRST_HALF".to_string(),
            since: 0.0,
            ball_in_play: true,
            placement_target: None,
            next_state: None,
            our_goalkeeper: None,
            their_goalkeeper: None,
            our_yellow_cards: 0,
            our_red_cards: 0,
            max_allowed_bots: None,
            referee_silent: false,
            ball_seen: true,
        }
    }
}

fn state_of(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<GameState> {
    let v: String = obj.extract()?;
    GameState::from_value(&v).ok_or_else(|| {
        PyValueError::new_err(format!(
            "GameSituation.{what}: unknown game state {v:?} (use a runtime.game.state.GameState)"
        ))
    })
}

impl GameSituation {
    /// Read a `runtime.game.state.GameSituation` (or anything with its attributes).
    pub fn from_py(obj: &Bound<'_, PyAny>) -> PyResult<GameSituation> {
        let target = obj.getattr("placement_target")?;
        let next = obj.getattr("next_state")?;
        Ok(GameSituation {
            state: state_of(&obj.getattr("state")?, "state")?,
            command: obj.getattr("command")?.extract()?,
            stage: obj.getattr("stage")?.extract()?,
            since: obj.getattr("since")?.extract()?,
            ball_in_play: obj.getattr("ball_in_play")?.extract()?,
            placement_target: if target.is_none() {
                None
            } else {
                Some(target.extract()?)
            },
            next_state: if next.is_none() {
                None
            } else {
                Some(state_of(&next, "next_state")?)
            },
            our_goalkeeper: obj.getattr("our_goalkeeper")?.extract()?,
            their_goalkeeper: obj.getattr("their_goalkeeper")?.extract()?,
            our_yellow_cards: obj.getattr("our_yellow_cards")?.extract()?,
            our_red_cards: obj.getattr("our_red_cards")?.extract()?,
            max_allowed_bots: obj.getattr("max_allowed_bots")?.extract()?,
            referee_silent: obj.getattr("referee_silent")?.extract()?,
            ball_seen: obj.getattr("ball_seen")?.extract()?,
        })
    }

    /// `GameSituation.is_default`.
    pub fn is_default(&self) -> bool {
        *self == GameSituation::default()
    }

    /// `rules.speed_limit`: the league's speed limit for our robots (0 under HALT), or None.
    pub fn speed_limit(&self) -> Option<f64> {
        match self.state {
            Halt => Some(0.0),
            Stop => Some(crate::rules::STOP_SPEED),
            _ => None,
        }
    }

    /// `rules.may_kick`.
    pub fn may_kick(&self) -> bool {
        !self.state.no_kick()
    }

    /// `rules.keeper_id`: the goalkeeper given, else the referee's.
    pub fn keeper_id(&self, keeper: Option<i64>) -> Option<i64> {
        keeper.or(self.our_goalkeeper)
    }
}

/// The situation as the native core reads it, as a tuple of plain values (for the tests): (state, command,
/// stage, since, ball_in_play, placement_target, next_state, our_goalkeeper, their_goalkeeper, our_yellow_cards,
/// our_red_cards, max_allowed_bots, referee_silent, ball_seen, ours, theirs, may_kick, speed_limit).
#[pyfunction]
#[allow(clippy::type_complexity)]
fn game_situation_fields(
    sit: &Bound<'_, PyAny>,
) -> PyResult<(
    (
        &'static str,
        String,
        String,
        f64,
        bool,
        Option<(f64, f64)>,
        Option<&'static str>,
    ),
    (Option<i64>, Option<i64>, i64, i64, Option<i64>, bool, bool),
    (bool, bool, bool, Option<f64>, bool),
)> {
    let g = GameSituation::from_py(sit)?;
    Ok((
        (
            g.state.value(),
            g.command.clone(),
            g.stage.clone(),
            g.since,
            g.ball_in_play,
            g.placement_target,
            g.next_state.map(|s| s.value()),
        ),
        (
            g.our_goalkeeper,
            g.their_goalkeeper,
            g.our_yellow_cards,
            g.our_red_cards,
            g.max_allowed_bots,
            g.referee_silent,
            g.ball_seen,
        ),
        (
            g.state.ours(),
            g.state.theirs(),
            g.may_kick(),
            g.speed_limit(),
            g.is_default(),
        ),
    ))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(game_situation_fields, m)?)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_round_trip_in_order() {
        for (i, (g, v)) in STATES.iter().enumerate() {
            assert_eq!(*g as usize, i);
            assert_eq!(GameState::from_value(v), Some(*g));
            assert_eq!(g.value(), *v);
        }
        assert_eq!(GameState::from_value("nonsense"), None);
    }

    #[test]
    fn sets_as_rules_py() {
        assert!(Stop.no_kick() && Stop.no_touch() && !Stop.kicker());
        assert!(!KickoffUs.no_kick() && KickoffUs.kicker() && KickoffUs.set_piece());
        assert!(BallPlacementUs.ours() && !BallPlacementUs.kicker() && !BallPlacementUs.no_kick());
        assert!(Running.is_default_state());
    }

    impl GameState {
        fn is_default_state(self) -> bool {
            self == GameState::default()
        }
    }
}
