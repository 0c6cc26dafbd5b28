//! The built-in skills natively (runtime/stp/skills/): what a robot's active skill does each tick, bit-identical
//! to Python (the same float operations in the same order). One module per skill over `common` (the pose
//! controller, braking, the with-ball command) and `ball` (the approach to the ball).
//!
//! The API the native tactic automaton calls: `SkillKind::from_name`, `enter(kind, &env, &args) -> Vars` when a
//! state is entered and `tick(kind, &env, &args, &vars) -> (Action, Vars, busy)` every tick. `args` are the
//! skill's arguments positionally in its signature's order (the order codegen passes them to `run`), each a
//! `Value`; `Vars` is the skill's NamedTuple of variables (`py::vars_from_py` / `py::vars_to_py` convert exactly).
//! Skills written in Python (plugins, entry points) have no `SkillKind`: the controller calls them back in Python.

// deliberate: `!(a < b)` keeps Python's NaN order; the controllers' helpers take Python's argument lists
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::too_many_arguments, clippy::manual_clamp)]

pub mod ball;
pub mod block;
pub mod common;
pub mod dribble;
pub mod formation;
pub mod get_ball;
pub mod goto;
pub mod kick;
pub mod place_ball;
pub mod py;
pub mod receive;
pub mod stop;
pub mod turn_with_ball;
pub mod wait;

use crate::field::Field;
use crate::game::GameSituation;
use crate::picture::{Action, Picture, Robot};

/// The built-in skills, in the order the package registers them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SkillKind {
    GoTo,
    GetBall,
    Dribble,
    TurnWithBall,
    Kick,
    Chip,
    Pass,
    Receive,
    Wait,
    Block,
    Stop,
    Formation,
    PlaceBall,
}

/// Every built-in skill with its name and its parameters' names in signature order.
pub const KINDS: [(SkillKind, &str, &[&str]); 13] = [
    (
        SkillKind::GoTo,
        "GoTo",
        &["target", "orientation", "speed", "tolerance", "angle_tolerance", "face"],
    ),
    (SkillKind::GetBall, "GetBall", &["speed", "face"]),
    (SkillKind::Dribble, "Dribble", &["target", "speed", "tolerance"]),
    (
        SkillKind::TurnWithBall,
        "TurnWithBall",
        &["target", "tolerance", "angular_speed"],
    ),
    (SkillKind::Kick, "Kick", &["target", "speed", "tolerance"]),
    (SkillKind::Chip, "Chip", &["target", "speed", "tolerance"]),
    (SkillKind::Pass, "Pass", &["receiver", "speed", "tolerance"]),
    (SkillKind::Receive, "Receive", &["position", "speed"]),
    (SkillKind::Wait, "Wait", &["duration"]),
    (SkillKind::Block, "Block", &["threat", "guard", "distance", "speed"]),
    (SkillKind::Stop, "Stop", &[]),
    (SkillKind::Formation, "Formation", &["slot", "distance", "speed"]),
    (
        SkillKind::PlaceBall,
        "PlaceBall",
        &["target", "tolerance", "speed", "back_off"],
    ),
];

impl SkillKind {
    /// The built-in skill of that name (None: not a built-in, e.g. a plugin skill written in Python).
    pub fn from_name(name: &str) -> Option<SkillKind> {
        KINDS.iter().find(|(_, n, _)| *n == name).map(|(k, _, _)| *k)
    }

    pub fn name(self) -> &'static str {
        KINDS[self as usize].1
    }

    /// The parameters' names in signature order (`args` come in this order).
    pub fn params(self) -> &'static [&'static str] {
        KINDS[self as usize].2
    }
}

/// A skill argument's value: a number, a point (m, team frame), a robot (team 0 blue / 1 yellow, shirt number) or
/// None (an optional argument left out).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    None,
    Num(f64),
    Point(f64, f64),
    Robot(u8, u8),
}

/// A wrong argument or variables for a skill: the message says which and what was expected.
#[derive(Clone, Debug, PartialEq)]
pub struct SkillError(pub String);

/// The message of a `SkillError` where Python raises `ZeroDivisionError` (the same input, the same error).
pub const ZERO_DIVISION: &str = "float division by zero";

impl Value {
    pub fn is_none(&self) -> bool {
        matches!(self, Value::None)
    }

    pub fn num(&self, what: &str) -> Result<f64, SkillError> {
        match *self {
            Value::Num(x) => Ok(x),
            other => Err(SkillError(format!("argument {what}: expected a number, got {other:?}"))),
        }
    }

    pub fn point(&self, what: &str) -> Result<(f64, f64), SkillError> {
        match *self {
            Value::Point(x, y) => Ok((x, y)),
            other => Err(SkillError(format!(
                "argument {what}: expected a point (x, y), got {other:?}"
            ))),
        }
    }
}

/// The pose controller's integrator state (`PI`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pi {
    pub t: f64,
    pub ix: f64,
    pub iy: f64,
    pub ia: f64,
}

/// `PI0`: no tick yet.
pub const PI0: Pi = Pi {
    t: -1.0,
    ix: 0.0,
    iy: 0.0,
    ia: 0.0,
};

/// A skill's variables V, one variant per NamedTuple (GoToVars, GetBallVars, NoVars, KickVars, ReceiveVars,
/// HoldVars, PI for Block and Formation, PlaceVars).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Vars {
    GoTo {
        heading: Option<f64>,
        pi: Pi,
    },
    GetBall {
        stage: i64,
        pi: Pi,
    },
    No {
        t: f64,
    },
    Kick {
        fired: bool,
        stage: i64,
        pi: Pi,
    },
    Receive {
        home: (f64, f64),
        pi: Pi,
    },
    Hold {
        home: (f64, f64),
        pi: Pi,
    },
    Pi(Pi),
    Place {
        stage: i64,
        approach: i64,
        since: f64,
        pi: Pi,
    },
}

/// The robot limits the skills read (`RobotSpec`'s fields of those names).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spec {
    pub radius: f64,
    pub center_to_dribbler: f64,
    pub max_speed: f64,
    pub max_decel: f64,
    pub max_angular_speed: f64,
    pub max_angular_accel: f64,
    pub max_kick_speed: f64,
    pub max_chip_speed: f64,
}

impl Default for Spec {
    /// `RobotSpec()`'s defaults.
    fn default() -> Self {
        Spec {
            radius: 0.09,
            center_to_dribbler: 0.073,
            max_speed: 3.0,
            max_decel: 5.0,
            max_angular_speed: 20.0,
            max_angular_accel: 50.0,
            max_kick_speed: 6.5,
            max_chip_speed: 4.0,
        }
    }
}

/// What a skill sees (Python's `Context`): the world picture (team frame), the game situation, the field, its
/// robot (an index into `pic.robots`), its spec, when its state was entered, and the opponent goal's anchor
/// (`ctx.regions["opponent_goal"].anchor`, Pass's fallback target).
#[derive(Clone, Copy, Debug)]
pub struct SkillEnv<'a> {
    pub pic: &'a Picture,
    pub game: &'a GameSituation,
    pub field: &'a Field,
    pub me: usize,
    pub spec: &'a Spec,
    pub entered_at: f64,
    pub opp_goal: (f64, f64),
}

impl SkillEnv<'_> {
    #[inline]
    pub fn robot(&self) -> &Robot {
        &self.pic.robots[self.me]
    }
}

fn check_args(kind: SkillKind, args: &[Value]) -> Result<(), SkillError> {
    let want = kind.params().len();
    if args.len() != want {
        return Err(SkillError(format!(
            "{}: expected {want} arguments ({}), got {}",
            kind.name(),
            kind.params().join(", "),
            args.len()
        )));
    }
    Ok(())
}

/// `Skill.enter(ctx, args)`: the variables when the state is entered.
pub fn enter(kind: SkillKind, env: &SkillEnv, args: &[Value]) -> Result<Vars, SkillError> {
    check_args(kind, args)?;
    use SkillKind::*;
    Ok(match kind {
        GoTo => goto::enter(env, args)?,
        GetBall => Vars::GetBall {
            stage: ball::BEHIND,
            pi: PI0,
        },
        Dribble | TurnWithBall | Stop => Vars::No { t: -1.0 },
        Kick | Chip | Pass => Vars::Kick {
            fired: false,
            stage: ball::BEHIND,
            pi: PI0,
        },
        Receive => receive::enter(env, args)?,
        Wait => wait::enter(env),
        Block | Formation => Vars::Pi(PI0),
        PlaceBall => place_ball::enter(env),
    })
}

/// `Skill.run(ctx, V, *args)`: -> (action, V', busy).
pub fn tick(kind: SkillKind, env: &SkillEnv, args: &[Value], vars: &Vars) -> Result<(Action, Vars, bool), SkillError> {
    check_args(kind, args)?;
    use SkillKind::*;
    match (kind, *vars) {
        (GoTo, Vars::GoTo { heading, pi }) => goto::tick(env, args, heading, pi),
        (GetBall, Vars::GetBall { stage, pi }) => get_ball::tick(env, args, stage, pi),
        (Dribble, v @ Vars::No { .. }) => dribble::tick(env, args).map(|(a, b)| (a, v, b)),
        (TurnWithBall, v @ Vars::No { .. }) => turn_with_ball::tick(env, args).map(|(a, b)| (a, v, b)),
        (Stop, v @ Vars::No { .. }) => {
            let (a, b) = stop::tick(env);
            Ok((a, v, b))
        }
        (Kick, Vars::Kick { fired, stage, pi }) => kick::tick(env, args, false, fired, stage, pi),
        (Chip, Vars::Kick { fired, stage, pi }) => kick::tick(env, args, true, fired, stage, pi),
        (Pass, Vars::Kick { fired, stage, pi }) => kick::tick_pass(env, args, fired, stage, pi),
        (Receive, Vars::Receive { home, pi }) => receive::tick(env, args, home, pi),
        (Wait, Vars::Hold { home, pi }) => wait::tick(env, args, home, pi),
        (Block, Vars::Pi(pi)) => block::tick(env, args, pi),
        (Formation, Vars::Pi(pi)) => formation::tick(env, args, pi),
        (
            PlaceBall,
            Vars::Place {
                stage,
                approach,
                since,
                pi,
            },
        ) => place_ball::tick(env, args, stage, approach, since, pi),
        (k, v) => Err(SkillError(format!(
            "{}: variables {v:?} are not this skill's",
            k.name()
        ))),
    }
}
