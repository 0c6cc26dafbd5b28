//! Native expressions of a tactic tick (issue 25): guards of clauses, skill arguments and `let`s, lowered by
//! runtime/native/lower.py from the checked and bound expression trees (parameters bound, constants folded by the
//! Python reference evaluator) into a flat `Program` of nodes, evaluated over an `Env` (the world picture, the
//! robot it runs on, the tactic's state, the game situation).
//!
//! Every operation is the Python codegen path's (runtime/stp/codegen.py, closures.py, predicates.py): the same
//! float operations in the same order, so values are bit-identical. Where Python raises (a robot not on the
//! field, a value of the wrong kind) evaluation returns an `EvalError` whose `message()` is Python's text.
//!
//! The API for the native tactic automaton: `Program::new(nodes, nums, regions)` (or `Program::from_py`),
//! `Program::eval(&self, root, &Env) -> Result<Value, EvalError>`, `Program::truth(root, &Env)` for guards.

pub mod builtins;
pub mod py;

use crate::field::Region;
use crate::game::GameSituation;
use crate::picture::Picture;

/// A robot as a value (`RobotId`): team 0 blue, 1 yellow, and its shirt number.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RobotRef {
    pub team: u8,
    pub id: i64,
}

impl RobotRef {
    /// `str(RobotId)`: "blue3".
    pub fn name(&self) -> String {
        format!("{}{}", if self.team == 0 { "blue" } else { "yellow" }, self.id)
    }

    /// The index of this robot in the picture, if it is on the field.
    #[inline]
    pub fn find(&self, p: &Picture) -> Option<usize> {
        p.robots.iter().position(|r| r.team == self.team && r.id as i64 == self.id)
    }
}

/// A value of an expression: a number (SI), a truth value, a point (m), a robot, or a region (an index into
/// the program's `regions`; a memory value of a region belongs to the program that made it). `None` is an
/// unset memory slot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Num(f64),
    Bool(bool),
    Point(f64, f64),
    Robot(RobotRef),
    Region(u32),
    None,
}

impl Value {
    /// Python's truth of the value (`bool(v)`): a number is true unless it is zero (NaN is true); points,
    /// robots and regions are true; None is false.
    #[inline]
    pub fn truth(&self) -> bool {
        match *self {
            Value::Num(x) => x != 0.0,
            Value::Bool(b) => b,
            Value::None => false,
            _ => true,
        }
    }

    /// Whether the value has no infinite or NaN number in it (`codegen.finite`).
    #[inline]
    pub fn finite(&self) -> bool {
        match *self {
            Value::Num(x) => x.is_finite(),
            Value::Point(x, y) => x.is_finite() && y.is_finite(),
            _ => true,
        }
    }

    /// The number of a number (a truth value counts 0 or 1, as Python's `bool` is an `int`).
    #[inline]
    fn number(&self) -> Option<f64> {
        match *self {
            Value::Num(x) => Some(x),
            Value::Bool(b) => Some(if b { 1.0 } else { 0.0 }),
            _ => None,
        }
    }

    fn kind(&self) -> &'static str {
        match self {
            Value::Num(_) => "number",
            Value::Bool(_) => "bool",
            Value::Point(..) => "point",
            Value::Robot(_) => "robot",
            Value::Region(_) => "region",
            Value::None => "None",
        }
    }
}

/// `predicates._shirt`'s message: a robot's number must fit 64 bits (Python's ints would not stop, ours do).
pub const SHIRT_MESSAGE: &str = "a robot's shirt number must be smaller than 2**63 in size";

/// Why an expression has no value in this world (Python raises there).
#[derive(Clone, Debug, PartialEq)]
pub enum EvalError {
    /// `EvaluationError("robot blue3 is not on the field")`.
    RobotMissing(RobotRef),
    /// The robot the tactic runs on is not in the picture (Python: `KeyError` from `ctx.robot`).
    MeMissing(RobotRef),
    /// A value of the wrong kind for an operation (Python: `TypeError` / `AttributeError`).
    Type(String),
    /// `int()` of a NaN (Python: `ValueError`) or an infinite number (`OverflowError`).
    NotWhole(f64),
    /// `robot(id)` / `opponent(id)` of a number beyond a 64-bit shirt number (Python: `EvaluationError`).
    NoShirt,
    /// A float division by zero in a built-in (Python: `ZeroDivisionError`).
    ZeroDivision,
    /// A malformed program (a node that refers to a later node, an unknown opcode...): a bug of the lowering.
    Program(String),
}

impl EvalError {
    /// The message Python gives for it.
    pub fn message(&self) -> String {
        match self {
            EvalError::RobotMissing(r) => format!("robot {} is not on the field", r.name()),
            EvalError::MeMissing(r) => format!("RobotId(team='{}', id={})",
                                                if r.team == 0 { "blue" } else { "yellow" }, r.id),
            EvalError::Type(s) => s.clone(),
            EvalError::NotWhole(x) => {
                format!("cannot convert float {} to integer", if x.is_nan() { "NaN" } else { "infinity" })
            }
            EvalError::NoShirt => SHIRT_MESSAGE.to_string(),
            EvalError::ZeroDivision => "float division by zero".to_string(),
            EvalError::Program(s) => format!("malformed native expression program: {s}"),
        }
    }
}

/// A sub-tactic's end as `ctx.outcome` has it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Outcome {
    #[default]
    Running,
    Success,
    Failure,
}

/// What an expression reads besides its constants: the world picture, the robot it runs on, the tactic's
/// state (entered_at, busy, memory, the sub-tactic's outcome) and the game situation.
#[derive(Clone, Copy, Debug)]
pub struct Env<'a> {
    pub picture: &'a Picture,
    pub game: &'a GameSituation,
    pub me: RobotRef,
    pub entered_at: f64,
    pub busy: bool,
    pub memory: &'a [Value],
    pub outcome: Outcome,
}

/// Opcodes of the nodes (runtime/native/lower.py reads them from `runtime._native.expr_opcodes()`).
pub mod op {
    // constants and the tactic state
    pub const NUM: u8 = 0; // a: index into nums
    pub const BOOL: u8 = 1; // a: 0 / 1
    pub const POINT_CONST: u8 = 2; // a, b: indices into nums
    pub const ROBOT: u8 = 3; // a: team, b: index into nums (the shirt number)
    pub const REGION: u8 = 4; // a: index into regions
    pub const NONE: u8 = 5;
    pub const DONE: u8 = 6; // not busy
    pub const MEM: u8 = 7; // a: memory slot
    pub const OUTCOME: u8 = 8; // a: 1 success, 2 failure
    // structure and operators (a, b: child nodes)
    pub const POINT: u8 = 10;
    pub const NOT: u8 = 11;
    pub const NEG: u8 = 12;
    pub const ADD: u8 = 13;
    pub const SUB: u8 = 14;
    pub const MUL: u8 = 15;
    pub const DIV: u8 = 16;
    pub const LT: u8 = 17;
    pub const LE: u8 = 18;
    pub const GT: u8 = 19;
    pub const GE: u8 = 20;
    pub const EQ: u8 = 21;
    pub const NE: u8 = 22;
    pub const AND: u8 = 23;
    pub const OR: u8 = 24;
    pub const TO_POINT: u8 = 25;
    // built-in world functions (runtime/stp/predicates.py), arguments a, b, c in the signature's order
    pub const BALL: u8 = 40;
    pub const NEAREST_TEAMMATE: u8 = 41;
    pub const NEAREST_OPPONENT: u8 = 42;
    pub const OPPONENT_NEAREST_BALL: u8 = 43;
    pub const ROBOT_OF: u8 = 44; // robot(id)
    pub const OPPONENT_OF: u8 = 45; // opponent(id)
    pub const SELF: u8 = 46;
    pub const HAS_BALL: u8 = 47;
    pub const BALL_IN: u8 = 48;
    pub const INSIDE: u8 = 49;
    pub const AIMED_AT: u8 = 50;
    pub const CLEAR_PATH: u8 = 51;
    pub const BALL_TOWARD: u8 = 52;
    pub const BALL_CROSSING: u8 = 53;
    pub const DISTANCE: u8 = 54;
    pub const BALL_SPEED: u8 = 55;
    pub const SPEED: u8 = 56;
    pub const ORIENTATION: u8 = 57;
    pub const HEADING_ERROR: u8 = 58;
    pub const ELAPSED: u8 = 59;
    pub const TIME: u8 = 60;
    pub const X: u8 = 61;
    pub const Y: u8 = 62;
    pub const STATE_IN: u8 = 63; // a: bit mask of GameState indices
    pub const BALL_IN_PLAY: u8 = 64;
    pub const PLACEMENT_TARGET: u8 = 65;
    pub const GAME_STATE_TIME: u8 = 66;

    /// (name, opcode, number of child nodes) of every opcode.
    pub const TABLE: &[(&str, u8, u8)] = &[
        ("num", NUM, 0),
        ("bool", BOOL, 0),
        ("point_const", POINT_CONST, 0),
        ("robot", ROBOT, 0),
        ("region", REGION, 0),
        ("none", NONE, 0),
        ("done", DONE, 0),
        ("mem", MEM, 0),
        ("outcome", OUTCOME, 0),
        ("point", POINT, 2),
        ("not", NOT, 1),
        ("neg", NEG, 1),
        ("+", ADD, 2),
        ("-", SUB, 2),
        ("*", MUL, 2),
        ("/", DIV, 2),
        ("<", LT, 2),
        ("<=", LE, 2),
        (">", GT, 2),
        (">=", GE, 2),
        ("==", EQ, 2),
        ("!=", NE, 2),
        ("and", AND, 2),
        ("or", OR, 2),
        ("to_point", TO_POINT, 1),
        ("ball", BALL, 0),
        ("nearest_teammate", NEAREST_TEAMMATE, 0),
        ("nearest_opponent", NEAREST_OPPONENT, 0),
        ("opponent_nearest_ball", OPPONENT_NEAREST_BALL, 0),
        ("robot_of", ROBOT_OF, 1),
        ("opponent_of", OPPONENT_OF, 1),
        ("self", SELF, 0),
        ("has_ball", HAS_BALL, 1),
        ("ball_in", BALL_IN, 1),
        ("inside", INSIDE, 2),
        ("aimed_at", AIMED_AT, 3),
        ("clear_path", CLEAR_PATH, 3),
        ("ball_toward", BALL_TOWARD, 3),
        ("ball_crossing", BALL_CROSSING, 1),
        ("distance", DISTANCE, 2),
        ("ball_speed", BALL_SPEED, 0),
        ("speed", SPEED, 1),
        ("orientation", ORIENTATION, 1),
        ("heading_error", HEADING_ERROR, 2),
        ("elapsed", ELAPSED, 0),
        ("time", TIME, 0),
        ("x", X, 1),
        ("y", Y, 1),
        ("state_in", STATE_IN, 0),
        ("ball_in_play", BALL_IN_PLAY, 0),
        ("placement_target", PLACEMENT_TARGET, 0),
        ("game_state_time", GAME_STATE_TIME, 0),
    ];

    /// Child nodes by opcode (255: no such opcode), made from `TABLE` at compile time.
    const ARITY: [u8; 256] = {
        let mut a = [255u8; 256];
        let mut i = 0;
        while i < TABLE.len() {
            a[TABLE[i].1 as usize] = TABLE[i].2;
            i += 1;
        }
        a
    };

    /// The number of child nodes of an opcode, None for an unknown one.
    #[inline]
    pub fn arity(code: u8) -> Option<u8> {
        let n = ARITY[code as usize];
        if n == 255 {
            None
        } else {
            Some(n)
        }
    }
}

/// One node: an opcode and up to three operands (child node indices, or constant indices by the opcode).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Node {
    pub op: u8,
    pub a: u32,
    pub b: u32,
    pub c: u32,
}

/// A lowered set of expressions: nodes in an order where every child comes before its parent, the numbers
/// and regions they refer to. A root is any node index (the lowering names which is which).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Program {
    pub nodes: Vec<Node>,
    pub nums: Vec<f64>,
    pub regions: Vec<Region>,
}

fn type_error(what: &str, v: &Value) -> EvalError {
    EvalError::Type(format!("{what}: got a {}", v.kind()))
}

/// `closures.divide`: `a / b` of numbers; by zero +-inf (0 / 0 is 0).
#[inline]
pub fn divide(a: f64, b: f64) -> f64 {
    if b != 0.0 {
        a / b
    } else if a != 0.0 {
        f64::INFINITY.copysign(a)
    } else {
        0.0
    }
}

impl Program {
    /// A program from its parts, checked: known opcodes, children before parents, constants in range.
    pub fn new(nodes: Vec<Node>, nums: Vec<f64>, regions: Vec<Region>) -> Result<Program, String> {
        for (i, n) in nodes.iter().enumerate() {
            let arity = op::arity(n.op).ok_or_else(|| format!("node {i}: unknown opcode {}", n.op))?;
            let kids = [n.a, n.b, n.c];
            for k in kids.iter().take(arity as usize) {
                if *k as usize >= i {
                    return Err(format!("node {i}: child {k} does not come before it"));
                }
            }
            let num_ok = |k: u32| (k as usize) < nums.len();
            let ok = match n.op {
                op::NUM => num_ok(n.a),
                op::POINT_CONST => num_ok(n.a) && num_ok(n.b),
                op::ROBOT => n.a <= 1 && num_ok(n.b),
                op::REGION => (n.a as usize) < regions.len(),
                op::OUTCOME => n.a == 1 || n.a == 2,
                op::BOOL => n.a <= 1,
                _ => true,
            };
            if !ok {
                return Err(format!("node {i}: operand out of range ({n:?})"));
            }
        }
        Ok(Program { nodes, nums, regions })
    }

    /// The truth of the value at `root` (a guard).
    #[inline]
    pub fn truth(&self, root: u32, env: &Env) -> Result<bool, EvalError> {
        Ok(self.eval(root, env)?.truth())
    }

    /// The index of the first of `guards` (roots, in clause order) that holds, None when none does: a state's
    /// clauses as the tactic tries them (an error stops the search, as in Python).
    pub fn first_true(&self, guards: &[u32], env: &Env) -> Result<Option<usize>, EvalError> {
        for (i, g) in guards.iter().enumerate() {
            if self.truth(*g, env)? {
                return Ok(Some(i));
            }
        }
        Ok(None)
    }

    /// The value of node `root` in the environment.
    pub fn eval(&self, root: u32, env: &Env) -> Result<Value, EvalError> {
        let n = match self.nodes.get(root as usize) {
            Some(n) => *n,
            None => return Err(EvalError::Program(format!("no node {root}"))),
        };
        let p = env.picture;
        Ok(match n.op {
            op::NUM => Value::Num(self.nums[n.a as usize]),
            op::BOOL => Value::Bool(n.a != 0),
            op::POINT_CONST => Value::Point(self.nums[n.a as usize], self.nums[n.b as usize]),
            op::ROBOT => Value::Robot(RobotRef { team: n.a as u8, id: self.nums[n.b as usize] as i64 }),
            op::REGION => Value::Region(n.a),
            op::NONE => Value::None,
            op::DONE => Value::Bool(!env.busy),
            op::MEM => match env.memory.get(n.a as usize) {
                Some(v) => *v,
                None => return Err(EvalError::Program(format!("memory slot {} of {}", n.a, env.memory.len()))),
            },
            op::OUTCOME => Value::Bool(match env.outcome {
                Outcome::Success => n.a == 1,
                Outcome::Failure => n.a == 2,
                Outcome::Running => false,
            }),
            op::POINT => {
                let x = self.eval(n.a, env)?;
                let y = self.eval(n.b, env)?;
                match (x.number(), y.number()) {
                    (Some(x), Some(y)) => Value::Point(x, y),
                    _ => return Err(EvalError::Type("a point of values that are not numbers".into())),
                }
            }
            op::NOT => Value::Bool(!self.eval(n.a, env)?.truth()),
            op::NEG => {
                let v = self.eval(n.a, env)?;
                match v.number() {
                    Some(x) => Value::Num(-x),
                    None => {
                        let (x, y) = self.to_point(&v, env)?;
                        Value::Point(-x, -y)
                    }
                }
            }
            op::ADD | op::SUB | op::MUL | op::DIV => {
                let a = self.eval(n.a, env)?;
                let b = self.eval(n.b, env)?;
                self.binary(n.op, &a, &b, env)?
            }
            op::LT | op::LE | op::GT | op::GE | op::EQ | op::NE => {
                let a = self.eval(n.a, env)?;
                let b = self.eval(n.b, env)?;
                Value::Bool(self.compare(n.op, &a, &b)?)
            }
            op::AND => {
                let a = self.eval(n.a, env)?.truth();
                Value::Bool(a && self.eval(n.b, env)?.truth())
            }
            op::OR => {
                let a = self.eval(n.a, env)?.truth();
                Value::Bool(a || self.eval(n.b, env)?.truth())
            }
            op::TO_POINT => {
                let v = self.eval(n.a, env)?;
                let (x, y) = self.to_point(&v, env)?;
                Value::Point(x, y)
            }
            op::STATE_IN => Value::Bool(n.a & (1u32 << (env.game.state as u32)) != 0),
            _ => builtins::call(self, &n, env, p)?,
        })
    }

    /// `closures.to_point`: a point, a robot's centre (an error when it is not on the field), a region's anchor.
    #[inline]
    pub fn to_point(&self, v: &Value, env: &Env) -> Result<(f64, f64), EvalError> {
        match *v {
            Value::Point(x, y) => Ok((x, y)),
            Value::Robot(r) => match r.find(env.picture) {
                Some(i) => {
                    let rb = &env.picture.robots[i];
                    Ok((rb.x, rb.y))
                }
                None => Err(EvalError::RobotMissing(r)),
            },
            Value::Region(i) => Ok(self.region(i)?.anchor()),
            _ => Err(type_error("a point was expected", v)),
        }
    }

    /// The region of a region value's index.
    #[inline]
    pub fn region(&self, i: u32) -> Result<&Region, EvalError> {
        self.regions.get(i as usize).ok_or_else(|| EvalError::Program(format!("no region {i}")))
    }

    /// `closures.binary`: numbers, and points (a robot or region standing for its point) as Python combines them.
    fn binary(&self, code: u8, a: &Value, b: &Value, env: &Env) -> Result<Value, EvalError> {
        let (na, nb) = (a.number(), b.number());
        if let (Some(x), Some(y)) = (na, nb) {
            return Ok(Value::Num(match code {
                op::ADD => x + y,
                op::SUB => x - y,
                op::MUL => x * y,
                _ => divide(x, y),
            }));
        }
        if let Some(s) = na {
            let (px, py) = self.to_point(b, env)?;
            return Ok(Value::Point(s * px, s * py));
        }
        let (ax, ay) = self.to_point(a, env)?;
        if let Some(s) = nb {
            return Ok(if code == op::MUL {
                Value::Point(ax * s, ay * s)
            } else {
                Value::Point(divide(ax, s), divide(ay, s))
            });
        }
        let (bx, by) = self.to_point(b, env)?;
        Ok(if code == op::ADD { Value::Point(ax + bx, ay + by) } else { Value::Point(ax - bx, ay - by) })
    }

    /// Python's comparison of two values (numbers as floats, points as tuples; `==` of any two).
    fn compare(&self, code: u8, a: &Value, b: &Value) -> Result<bool, EvalError> {
        fn order(code: u8, x: f64, y: f64) -> bool {
            match code {
                op::LT => x < y,
                op::LE => x <= y,
                op::GT => x > y,
                op::GE => x >= y,
                op::EQ => x == y,
                _ => x != y,
            }
        }
        if let (Some(x), Some(y)) = (a.number(), b.number()) {
            return Ok(order(code, x, y));
        }
        if let (Value::Point(ax, ay), Value::Point(bx, by)) = (*a, *b) {
            // tuple comparison: the first pair of items that differ decides, else the lengths (equal)
            if ax != bx {
                return Ok(if code == op::EQ { false } else if code == op::NE { true } else { order(code, ax, bx) });
            }
            if ay != by {
                return Ok(if code == op::EQ { false } else if code == op::NE { true } else { order(code, ay, by) });
            }
            return Ok(matches!(code, op::LE | op::GE | op::EQ));
        }
        let eq = match (*a, *b) {
            (Value::Robot(x), Value::Robot(y)) => x == y,
            (Value::Region(x), Value::Region(y)) => x == y || self.region(x)? == self.region(y)?,
            (Value::None, Value::None) => true,
            _ => false,
        };
        match code {
            op::EQ => Ok(eq),
            op::NE => Ok(!eq),
            _ => Err(EvalError::Type(format!("'{}' not supported between a {} and a {}",
                                             ["<", "<=", ">", ">="][(code - op::LT) as usize], a.kind(),
                                             b.kind()))),
        }
    }
}

pub fn register(m: &pyo3::Bound<'_, pyo3::types::PyModule>) -> pyo3::PyResult<()> {
    py::register(m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::picture::{Ball, Robot};

    fn n(op: u8, a: u32, b: u32) -> Node {
        Node { op, a, b, c: 0 }
    }

    fn picture() -> Picture {
        let r = |team, id, x, y| Robot { team, id, x, y, ..Robot::default() };
        Picture {
            t: 5.0,
            ball: Ball { x: 1.0, y: 0.5, vx: -2.0, vy: 0.0, z: 0.0 },
            robots: vec![r(0, 0, 0.0, 0.0), r(0, 1, 3.0, 4.0), r(1, 0, 1.0, 0.0)],
        }
    }

    fn env<'a>(p: &'a Picture, g: &'a GameSituation, mem: &'a [Value]) -> Env<'a> {
        Env { picture: p, game: g, me: RobotRef { team: 0, id: 0 }, entered_at: 4.0, busy: true, memory: mem,
              outcome: Outcome::Running }
    }

    #[test]
    fn divide_is_closures_divide() {
        assert_eq!(divide(1.0, 0.0), f64::INFINITY);
        assert_eq!(divide(-1.0, 0.0), f64::NEG_INFINITY);
        assert_eq!(divide(-0.0, 0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(divide(3.0, -0.0), f64::INFINITY); // by -0.0 as by 0 (in Python -0.0 != 0 is False)
        assert_eq!(divide(1.0, 4.0), 0.25);
    }

    #[test]
    fn operators_points_and_truth() {
        // nums: 0 -> 2.0, 1 -> 0.5 s; (ball - self) * 2, elapsed > 0.5, distance(ball, nearest_teammate)
        let nodes = vec![
            n(op::BALL, 0, 0),             // 0
            n(op::SELF, 0, 0),             // 1
            n(op::SUB, 0, 1),              // 2: ball - self (self stands for its point)
            n(op::NUM, 0, 0),              // 3: 2
            n(op::MUL, 2, 3),              // 4
            n(op::ELAPSED, 0, 0),          // 5
            n(op::NUM, 1, 0),              // 6: 0.5
            n(op::GT, 5, 6),               // 7
            n(op::NEAREST_TEAMMATE, 0, 0), // 8
            n(op::TO_POINT, 8, 0),         // 9
            n(op::DISTANCE, 0, 9),         // 10
            n(op::DONE, 0, 0),             // 11
            n(op::OR, 11, 7),              // 12
            n(op::ROBOT, 0, 0),            // 13: blue 2 (its number is nums[0]), not on the field
            n(op::TO_POINT, 13, 0),        // 14
        ];
        let nums = vec![2.0, 0.5];
        let prog = Program::new(nodes, nums, vec![]).unwrap();
        let (p, g) = (picture(), GameSituation::default());
        let e = env(&p, &g, &[]);
        assert_eq!(prog.eval(4, &e), Ok(Value::Point(2.0, 1.0)));
        assert_eq!(prog.eval(7, &e), Ok(Value::Bool(true)));
        assert_eq!(prog.eval(10, &e), Ok(Value::Num(crate::pymath::hypot(1.0 - 3.0, 0.5 - 4.0))));
        assert!(prog.truth(12, &e).unwrap());
        assert_eq!(prog.first_true(&[11, 7, 12], &e), Ok(Some(1))); // done is false (busy), elapsed > 0.5 holds
        assert_eq!(prog.first_true(&[11], &e), Ok(None));
        assert!(prog.first_true(&[11, 14, 7], &e).is_err()); // robot blue2 is not there: an error, as in Python
        // robot(2.0 -> id 2) is not on the field: Python's message
        let err = prog.eval(14, &e).unwrap_err();
        assert_eq!(err.message(), "robot blue2 is not on the field");
    }

    #[test]
    fn malformed_programs_are_refused() {
        assert!(Program::new(vec![n(op::NOT, 0, 0)], vec![], vec![]).is_err());
        assert!(Program::new(vec![n(op::NUM, 1, 0)], vec![1.0], vec![]).is_err());
        assert!(Program::new(vec![n(99, 0, 0)], vec![], vec![]).is_err());
        assert_eq!(op::arity(op::CLEAR_PATH), Some(3));
        assert_eq!(op::arity(9), None);
    }
}
