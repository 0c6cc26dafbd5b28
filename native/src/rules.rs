//! The SSL rules per game state natively (runtime/game/rules.py): the zones a robot of ours may not enter,
//! `obey` (a command made to keep them), `legal_point` and `keep_out`, with Python's float operations in
//! Python's order so that the results are bit-identical.

/// m/s: the league's limit under STOP.
pub const STOP_SPEED: f64 = 1.5;
/// m/s: what obey() caps at.
pub const OBEY_SPEED: f64 = 1.35;
/// m from the ball: STOP, the opponent's free kick and ball placement.
pub const BALL_DISTANCE: f64 = 0.5;
/// m from the opponent's defense area: STOP, ball placement, our free kick.
pub const DEFENSE_AREA_DISTANCE: f64 = 0.2;
/// m behind the ball for everyone but the penalty kicker.
pub const PENALTY_BEHIND: f64 = 1.0;
/// m from the line between ball and target at the other team's placement.
pub const PLACEMENT_CORRIDOR: f64 = 0.5;
/// m: a robot whose body is this near the ball touches it.
pub const TOUCH_MARGIN: f64 = 0.005;
pub const ROBOT_RADIUS: f64 = 0.09;
pub const BALL_RADIUS: f64 = 0.0215;
/// m: how far inside the legal side obey() keeps a robot's edge.
pub const MARGIN: f64 = 0.1;
/// m/s: how fast obey() moves a robot out of a zone it is in.
pub const PUSH_SPEED: f64 = 1.0;
/// 1/s: inward speed allowed per metre of clearance left.
pub const KP_ZONE: f64 = 3.0;
/// m/s^2: the braking obey() assumes toward a zone's edge.
pub const ZONE_DECEL: f64 = 1.5;
