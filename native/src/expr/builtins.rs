//! The registry's built-in world functions (runtime/stp/predicates.py) natively: the same float operations
//! in the same order as the Python implementations (`math.hypot` as CPython's, float `%` as Python's).

use super::{op, EvalError, Env, Node, Program, RobotRef, Value};
use crate::field::{py_max, py_min, Region};
use crate::picture::{Picture, Robot};
use crate::pymath::{hypot, py_mod};

const PI: f64 = std::f64::consts::PI;

/// `Context.nearest`: the first candidate at the smallest distance (strictly less than the best so far).
#[inline]
fn nearest<'a>(candidates: impl Iterator<Item = &'a Robot>, x: f64, y: f64) -> Option<&'a Robot> {
    let mut best: Option<&Robot> = None;
    let mut best_d = f64::INFINITY;
    for r in candidates {
        let d = hypot(r.x - x, r.y - y);
        if d < best_d {
            best = Some(r);
            best_d = d;
        }
    }
    best
}

fn robot_ref(r: &Robot) -> RobotRef {
    RobotRef { team: r.team, id: r.id as i64 }
}

/// The robot a value names, or None when it names none on the field (`robots.get(who)`).
#[inline]
fn lookup<'a>(p: &'a Picture, who: &Value) -> Option<&'a Robot> {
    match *who {
        Value::Robot(r) => r.find(p).map(|i| &p.robots[i]),
        _ => None,
    }
}

/// `predicates._robot`: the robot, or Python's EvaluationError.
#[inline]
fn robot<'a>(p: &'a Picture, who: &Value) -> Result<&'a Robot, EvalError> {
    match *who {
        Value::Robot(r) => r.find(p).map(|i| &p.robots[i]).ok_or(EvalError::RobotMissing(r)),
        _ => Err(EvalError::Type(format!("a robot was expected: got a {}", who.kind()))),
    }
}

/// `predicates._heading_error`.
#[inline]
fn heading_error(r: &Robot, tx: f64, ty: f64) -> f64 {
    let want = (ty - r.y).atan2(tx - r.x);
    py_mod(want - r.theta + PI, 2.0 * PI) - PI
}

fn num(v: &Value) -> Result<f64, EvalError> {
    v.number().ok_or_else(|| EvalError::Type(format!("a number was expected: got a {}", v.kind())))
}

fn point(v: &Value) -> Result<(f64, f64), EvalError> {
    match *v {
        Value::Point(x, y) => Ok((x, y)),
        _ => Err(EvalError::Type(format!("a point was expected: got a {}", v.kind()))),
    }
}

fn region<'a>(prog: &'a Program, v: &Value) -> Result<&'a Region, EvalError> {
    match *v {
        Value::Region(i) => prog.region(i),
        _ => Err(EvalError::Type(format!("a region was expected: got a {}", v.kind()))),
    }
}

/// Python's `int(x)` of a float: toward zero; NaN and infinities have none.
fn whole(x: f64) -> Result<i64, EvalError> {
    if !x.is_finite() {
        return Err(EvalError::NotWhole(x));
    }
    Ok(x.trunc() as i64)
}

/// `predicates._shirt`: `whole`, and no robot's number beyond 64 bits (2**63 is exact as a float).
fn shirt(x: f64) -> Result<i64, EvalError> {
    let n = whole(x)?;
    if x.trunc() >= 9_223_372_036_854_775_808.0 || x.trunc() < -9_223_372_036_854_775_808.0 {
        return Err(EvalError::NoShirt);
    }
    Ok(n)
}

/// `predicates._ray_hits_box`: does the ray p + t d (t >= 0) meet the box?
#[allow(clippy::too_many_arguments)]
fn ray_hits_box(px: f64, py: f64, dx: f64, dy: f64, x0: f64, y0: f64, x1: f64, y1: f64) -> bool {
    let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
    for (p, d, a, b) in [(px, dx, x0, x1), (py, dy, y0, y1)] {
        if d.abs() < 1e-12 {
            if p < a || p > b {
                return false;
            }
            continue;
        }
        let (mut t0, mut t1) = ((a - p) / d, (b - p) / d);
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        lo = py_max(lo, t0);
        hi = py_min(hi, t1);
        if lo > hi {
            return false;
        }
    }
    true
}

/// Python's `sorted((a, b))` of two floats.
#[inline]
fn sorted2(a: f64, b: f64) -> (f64, f64) {
    if b < a {
        (b, a)
    } else {
        (a, b)
    }
}

/// `clear_path(start, end, margin)`.
fn clear_path(p: &Picture, (x0, y0): (f64, f64), (x1, y1): (f64, f64), margin: f64) -> bool {
    let (dx, dy) = (x1 - x0, y1 - y0);
    let n2 = dx * dx + dy * dy;
    for r in &p.robots {
        if hypot(r.x - x0, r.y - y0) < 0.1 || hypot(r.x - x1, r.y - y1) < 0.1 {
            continue;
        }
        let u = if n2 == 0.0 { 0.0 } else { py_max(0.0, py_min(1.0, ((r.x - x0) * dx + (r.y - y0) * dy) / n2)) };
        if hypot(r.x - (x0 + u * dx), r.y - (y0 + u * dy)) < margin + 0.09 {
            return false;
        }
    }
    true
}

/// `ball_toward(region, margin, min_speed)`.
fn ball_toward(p: &Picture, region: &Region, margin: f64, min_speed: f64) -> Result<bool, EvalError> {
    let b = &p.ball;
    let speed = hypot(b.vx, b.vy);
    if speed < min_speed {
        return Ok(false);
    }
    match *region {
        Region::Rect { x0, y0, x1, y1, .. } | Region::Segment { x0, y0, x1, y1 } => {
            let (x0, x1) = sorted2(x0, x1);
            let (y0, y1) = sorted2(y0, y1);
            Ok(ray_hits_box(b.x, b.y, b.vx, b.vy, x0 - margin, y0 - margin, x1 + margin, y1 + margin))
        }
        Region::Circle { r, .. } => {
            let (ax, ay) = region.anchor();
            let den = speed * speed;
            if den == 0.0 {
                return Err(EvalError::ZeroDivision); // a still ball and min_speed <= 0: Python divides by zero
            }
            let t = ((ax - b.x) * b.vx + (ay - b.y) * b.vy) / den;
            Ok(t > 0.0 && hypot(b.x + t * b.vx - ax, b.y + t * b.vy - ay) <= margin + r)
        }
    }
}

/// `ball_crossing(line)`.
fn ball_crossing(p: &Picture, line: &Region) -> (f64, f64) {
    let b = &p.ball;
    let (x0, y0, x1, y1) = match *line {
        Region::Rect { x0, y0, x1, y1, .. } | Region::Segment { x0, y0, x1, y1 } => (x0, y0, x1, y1),
        Region::Circle { .. } => return line.anchor(),
    };
    let (ex, ey) = (x1 - x0, y1 - y0);
    let den = b.vx * ey - b.vy * ex;
    if den.abs() < 1e-9 {
        return line.anchor();
    }
    let t = ((x0 - b.x) * ey - (y0 - b.y) * ex) / den;
    let u = ((x0 - b.x) * b.vy - (y0 - b.y) * b.vx) / den;
    if t <= 0.0 {
        return line.anchor();
    }
    let u = py_max(0.0, py_min(1.0, u));
    (x0 + u * ex, y0 + u * ey)
}

/// The value of a built-in function's node (its arguments evaluated in the signature's order first).
pub fn call(prog: &Program, n: &Node, env: &Env, p: &Picture) -> Result<Value, EvalError> {
    let arity = op::arity(n.op).ok_or_else(|| EvalError::Program(format!("unknown opcode {}", n.op)))?;
    let mut args = [Value::None; 3];
    for (i, k) in [n.a, n.b, n.c].iter().take(arity as usize).enumerate() {
        args[i] = prog.eval(*k, env)?;
    }
    let me = env.me;
    let me_robot = || -> Result<&Robot, EvalError> {
        me.find(p).map(|i| &p.robots[i]).ok_or(EvalError::MeMissing(me))
    };
    Ok(match n.op {
        op::BALL => Value::Point(p.ball.x, p.ball.y),
        op::NEAREST_TEAMMATE => {
            let r = me_robot()?;
            let mates = p.robots.iter().filter(|k| k.team == me.team && k.id as i64 != me.id);
            Value::Robot(nearest(mates, r.x, r.y).map(robot_ref).unwrap_or(me))
        }
        op::NEAREST_OPPONENT => {
            let r = me_robot()?;
            let opp = p.robots.iter().filter(|k| k.team != me.team);
            Value::Robot(nearest(opp, r.x, r.y).map(robot_ref).unwrap_or(me))
        }
        op::OPPONENT_NEAREST_BALL => {
            let opp = p.robots.iter().filter(|k| k.team != me.team);
            Value::Robot(nearest(opp, p.ball.x, p.ball.y).map(robot_ref).unwrap_or(me))
        }
        op::ROBOT_OF => Value::Robot(RobotRef { team: me.team, id: shirt(num(&args[0])?)? }),
        op::OPPONENT_OF => Value::Robot(RobotRef { team: 1 - me.team.min(1), id: shirt(num(&args[0])?)? }),
        op::SELF => Value::Robot(me),
        op::HAS_BALL => Value::Bool(lookup(p, &args[0]).is_some_and(|r| r.has_ball)),
        op::BALL_IN => Value::Bool(region(prog, &args[0])?.contains(p.ball.x, p.ball.y, 0.0)),
        op::INSIDE => {
            let (x, y) = point(&args[0])?;
            Value::Bool(region(prog, &args[1])?.contains(x, y, 0.0))
        }
        op::AIMED_AT => {
            let (tx, ty) = point(&args[0])?;
            let tol = num(&args[1])?;
            Value::Bool(heading_error(robot(p, &args[2])?, tx, ty).abs() <= tol)
        }
        op::CLEAR_PATH => Value::Bool(clear_path(p, point(&args[0])?, point(&args[1])?, num(&args[2])?)),
        op::BALL_TOWARD => Value::Bool(ball_toward(p, region(prog, &args[0])?, num(&args[1])?, num(&args[2])?)?),
        op::BALL_CROSSING => {
            let (x, y) = ball_crossing(p, region(prog, &args[0])?);
            Value::Point(x, y)
        }
        op::DISTANCE => {
            let (ax, ay) = point(&args[0])?;
            let (bx, by) = point(&args[1])?;
            Value::Num(hypot(ax - bx, ay - by))
        }
        op::BALL_SPEED => Value::Num(hypot(p.ball.vx, p.ball.vy)),
        op::SPEED => {
            let r = robot(p, &args[0])?;
            Value::Num(hypot(r.vx, r.vy))
        }
        op::ORIENTATION => Value::Num(robot(p, &args[0])?.theta),
        op::HEADING_ERROR => {
            let (tx, ty) = point(&args[0])?;
            Value::Num(heading_error(robot(p, &args[1])?, tx, ty))
        }
        op::ELAPSED => Value::Num(p.t - env.entered_at),
        op::TIME => Value::Num(p.t),
        op::X => Value::Num(point(&args[0])?.0),
        op::Y => Value::Num(point(&args[0])?.1),
        op::BALL_IN_PLAY => Value::Bool(env.game.ball_in_play),
        op::PLACEMENT_TARGET => match env.game.placement_target {
            Some((x, y)) => Value::Point(x, y),
            None => Value::Point(p.ball.x, p.ball.y),
        },
        op::GAME_STATE_TIME => Value::Num(p.t - env.game.since),
        other => return Err(EvalError::Program(format!("opcode {other} is not a function"))),
    })
}
