//! The world picture as the native tactics, skills and predicates read it: the same numbers as Python's
//! `WorldState` (runtime/world/types.py), flat and without objects. Team 0 is blue, 1 yellow.

/// One robot as `RobotState` has it (SI units, field frame).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Robot {
    pub team: u8,
    pub id: u8,
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    pub vx: f64,
    pub vy: f64,
    pub w: f64,
    pub has_ball: bool,
}

/// The ball as `BallState` has it (`z` above the ground while a chip flies).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ball {
    pub x: f64,
    pub y: f64,
    pub vx: f64,
    pub vy: f64,
    pub z: f64,
}

/// A robot command as `RobotAction` has it; `robot_frame` is `frame == "robot"`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Action {
    pub vx: f64,
    pub vy: f64,
    pub w: f64,
    pub robot_frame: bool,
    pub kick_speed: f64,
    pub chip: bool,
    pub dribbler: bool,
}

impl Action {
    /// `STOP_ACTION`: zero velocity in the robot frame, no kick, no dribbler.
    pub const STOP: Action =
        Action { vx: 0.0, vy: 0.0, w: 0.0, robot_frame: true, kick_speed: 0.0, chip: false, dribbler: false };
}

/// A world picture at time `t`: robots in the order of `WorldState.robots` (the world builds them sorted by
/// team, then id).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Picture {
    pub t: f64,
    pub ball: Ball,
    pub robots: Vec<Robot>,
}

impl Picture {
    /// The index of robot (team, id), if it is in the picture.
    pub fn find(&self, team: u8, id: u8) -> Option<usize> {
        self.robots.iter().position(|r| r.team == team && r.id == id)
    }
}
