//! Formation (runtime/stp/skills/formation.py): hold a place of the standard formation of the game state.

use super::common::*;
use super::{Pi, SkillEnv, SkillError, Value, Vars};
use crate::field::{py_max, py_min};
use crate::game::GameState;
use crate::picture::Action;
use crate::pymath::hypot;
use crate::rules::{self, Kind, Rule, Zone};

pub const FORMATION_CLEAR: f64 = 0.3;
const KICKOFF_SPOTS: [(f64, f64); 10] = [
    (-0.9, 1.2),
    (-0.9, -1.2),
    (-1.8, 0.0),
    (-1.8, 1.6),
    (-1.8, -1.6),
    (-2.7, 0.8),
    (-2.7, -0.8),
    (-0.9, 2.2),
    (-0.9, -2.2),
    (-2.7, 2.0),
];
const SPREAD: [f64; 10] = [0.0, 0.5, -0.5, 1.0, -1.0, 1.5, -1.5, 2.0, -2.0, 2.5];

/// Python's `int(x) % 10` for a finite float slot, exactly for every size (int() truncates toward zero, % takes
/// the divisor's sign; the float remainder of an integral float is exact).
fn slot_index(slot: f64) -> usize {
    let n = SPREAD.len() as f64;
    let mut m = slot.trunc() % n;
    if m < 0.0 {
        m += n;
    }
    m as usize
}

/// `formation_spot`: place `slot` of the standard formation before the rules make it legal.
pub fn formation_spot(env: &SkillEnv, slot: f64, distance: f64) -> (f64, f64) {
    use GameState::*;
    let st = env.game.state;
    let b = &env.pic.ball;
    let k = slot_index(slot);
    let hl = env.field.half_length();
    if matches!(st, PrepareKickoffUs | PrepareKickoffThem | KickoffUs | KickoffThem) {
        let (x, y) = KICKOFF_SPOTS[k];
        return (x * hl / 4.5, y);
    }
    if matches!(st, PreparePenaltyUs | PenaltyUs) {
        return (b.x - rules::PENALTY_BEHIND - 0.4, b.y + SPREAD[k]);
    }
    if matches!(st, PreparePenaltyThem | PenaltyThem) {
        return (b.x + rules::PENALTY_BEHIND + 0.4, b.y + SPREAD[k]);
    }
    let a = py_atan2(-b.y, -hl - b.x) + SPREAD[k];
    let (lx, ly) = (hl - 0.15, env.field.half_width() - 0.15);
    let (x, y) = (b.x + distance * a.cos(), b.y + distance * a.sin());
    (py_max(-lx, py_min(lx, x)), py_max(-ly, py_min(ly, y)))
}

/// Args: slot, distance, speed.
pub fn tick(env: &SkillEnv, args: &[Value], pi: Pi) -> Result<(Action, Vars, bool), SkillError> {
    let r = env.robot();
    let slot = args[0].num("slot")?;
    if !slot.is_finite() {
        return Err(SkillError(format!(
            "Formation: slot must be a finite number, got {slot}"
        )));
    }
    let (mut tx, mut ty) = formation_spot(env, slot, args[1].num("distance")?);
    if env.game.state != GameState::Running {
        (tx, ty) = rules::legal_point(
            env.game,
            env.pic,
            env.field,
            env.me,
            (tx, ty),
            None,
            None,
            env.spec.radius,
            rules::MARGIN,
        );
    }
    let b = &env.pic.ball;
    let heading = heading_to(tx, ty, b.x, b.y, r.theta);
    let sp = env.spec;
    let (mut vx, mut vy, wr, pi) = pose_core(env.pic.t, r, sp, tx, ty, heading, args[2].num("speed")?, TURN_RATE, pi);
    if hypot(r.x - b.x, r.y - b.y) < FORMATION_CLEAR + 1.0 {
        let z = Zone::new(
            Rule::Formation,
            Kind::Disk,
            b.x,
            b.y,
            FORMATION_CLEAR,
            0.0,
            0.0,
            b.vx,
            b.vy,
        );
        (vx, vy) = rules::keep_out(&z, r.x, r.y, vx, vy, sp.radius, 0.0);
    }
    Ok((field_action(vx, vy, wr, false), Vars::Pi(pi), true))
}

#[cfg(test)]
mod tests {
    use super::slot_index;

    #[test]
    fn slots_wrap_as_python_int_mod() {
        // Python: int(-1.5) % 10 == 9, int(12.9) % 10 == 2, int(-10.0) % 10 == 0
        assert_eq!(slot_index(-1.5), 9);
        assert_eq!(slot_index(12.9), 2);
        assert_eq!(slot_index(-10.0), 0);
        assert_eq!(slot_index(-0.5), 0);
        assert_eq!(slot_index(1e300), 0); // int(1e300) % 10 == 0
        assert_eq!(slot_index(-2f64.powi(60)), 4); // -(2**60) % 10 == 4
    }
}
