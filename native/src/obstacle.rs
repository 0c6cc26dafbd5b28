//! The live planner's obstacle agent natively (runtime/planner/live_problem.py's `ObstacleAgent`): a robot the
//! scene does not drive keeps its observed velocity for a few frames (a short constant-velocity prediction), then
//! brakes. Without it every live problem with such a robot (a simulator's robots the scene lacks) expanded through
//! the tree's Python expand instead of the native propagator. Bit-identical to the Python agent.

use crate::picture::{Action, Robot};
use crate::tactic::value::TErr;

/// The native form of the Python state None (an agent whose robot was absent when its states were made).
pub const NO_STATE: i64 = i64::MIN;

const FIELD_STOP: Action =
    Action { vx: 0.0, vy: 0.0, w: 0.0, robot_frame: false, kick_speed: 0.0, chip: false, dribbler: false };

/// `ObstacleAgent.tick` for its robot `r` from `state` (the frames left) -> (action, state, busy): the robot's own
/// velocity in the field frame while frames are left, then a field-frame stop; never busy.
pub fn tick(r: &Robot, state: i64) -> Result<(Action, i64, bool), TErr> {
    if state == NO_STATE {
        return Err(TErr::Py(pyo3::exceptions::PyTypeError::new_err(
            "'<=' not supported between instances of 'NoneType' and 'int'")));
    }
    if state <= 0 {
        return Ok((FIELD_STOP, 0, false));
    }
    Ok((Action { vx: r.vx, vy: r.vy, w: r.w, ..FIELD_STOP }, state - 1, false))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot() -> Robot {
        Robot { team: 1, id: 3, x: 1.0, y: -2.0, theta: 0.5, vx: 0.25, vy: -1.5, w: 2.0, has_ball: false }
    }

    #[test]
    fn keeps_its_velocity_then_brakes() {
        let (a, s, busy) = tick(&robot(), 2).unwrap();
        assert_eq!((a.vx, a.vy, a.w, a.robot_frame, s, busy), (0.25, -1.5, 2.0, false, 1, false));
        let (a, s, _) = tick(&robot(), 0).unwrap();
        assert_eq!((a.vx, a.vy, a.w, a.robot_frame, s), (0.0, 0.0, 0.0, false, 0));
        let (_, s, _) = tick(&robot(), -4).unwrap();
        assert_eq!(s, 0);
        assert!(tick(&robot(), NO_STATE).is_err());
    }
}
