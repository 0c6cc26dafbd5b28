//! The values a tactic computes with (numbers, truth values, points, robots; anything else stays a Python
//! object), the tactic state (Python's `TacticState`: sigma, entry time, samples, skill variables V, busy b,
//! memory) and the context a guard, a draw or a skill sees (`Env`, Python's `Context`).

use std::sync::Arc;

use pyo3::prelude::*;

use super::draw::GenState;
use crate::game::GameSituation;
use crate::picture::{Action, Picture};

/// A Python object held by the native core (a region, a plugin skill's variables): shared, never looked into.
#[derive(Debug)]
pub struct PyObj(pub Py<PyAny>);

/// One value of the tactic language at run time. `Int` keeps a Python int an int (its repr is in digests).
#[derive(Clone, Debug)]
pub enum Value {
    None,
    Bool(bool),
    Num(f64),
    Int(i64),
    Point(f64, f64),
    /// (team: 0 blue, 1 yellow; shirt number)
    Robot(u8, i64),
    /// a region natively (n2's `field::Region`)
    Region(crate::field::Region),
    Obj(Arc<PyObj>),
}

impl Value {
    /// Python's truth value (`if x:`); a Python object's truth is asked of Python (its error passed on).
    pub fn truthy(&self) -> Result<bool, TErr> {
        Ok(match self {
            Value::None => false,
            Value::Bool(b) => *b,
            Value::Num(x) => *x != 0.0,
            Value::Int(i) => *i != 0,
            Value::Point(..) | Value::Robot(..) | Value::Region(_) => true,
            Value::Obj(o) => Python::with_gil(|py| o.0.bind(py).is_truthy())?,
        })
    }

    /// `float(v)` of a number or truth value (a probability).
    pub fn as_f64(&self) -> Result<f64, TErr> {
        match self {
            Value::Num(x) => Ok(*x),
            Value::Int(i) => Ok(*i as f64),
            Value::Bool(b) => Ok(if *b { 1.0 } else { 0.0 }),
            other => Err(TErr::Msg(format!("expected a number, got {}", other.repr()))),
        }
    }

    pub fn is_number(&self) -> bool {
        matches!(self, Value::Num(_) | Value::Int(_) | Value::Bool(_))
    }

    /// `codegen.finite`: no infinite or NaN number in it.
    pub fn finite(&self) -> bool {
        match self {
            Value::Num(x) => x.is_finite(),
            Value::Point(x, y) => x.is_finite() && y.is_finite(),
            _ => true,
        }
    }

    /// Close to Python's repr, for messages.
    pub fn repr(&self) -> String {
        match self {
            Value::None => "None".into(),
            Value::Bool(b) => (if *b { "True" } else { "False" }).into(),
            Value::Num(x) => py_float_repr(*x),
            Value::Int(i) => i.to_string(),
            Value::Point(x, y) => format!("({}, {})", py_float_repr(*x), py_float_repr(*y)),
            Value::Robot(t, i) => format!("RobotId(team={}, id={i})", if *t == 0 { "'blue'" } else { "'yellow'" }),
            Value::Region(r) => format!("{r:?}"),
            Value::Obj(o) => Python::with_gil(|py| {
                o.0.bind(py).repr().map(|s| s.to_string()).unwrap_or_else(|_| "<object>".into())
            }),
        }
    }
}

pub fn py_float_repr(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        (if x > 0.0 { "inf" } else { "-inf" }).into()
    } else {
        format!("{x:?}")
    }
}

/// A sub-tactic's end, as `BoundTactic.finished` says it (None while it runs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    None,
    Success,
    Failure,
}

/// The V of a tactic state: nothing (terminal and skill-less states), a native skill's variables (n3's), a
/// sub-tactic's whole state, or a Python skill's object.
#[derive(Clone, Debug)]
pub enum Vars {
    None,
    Native(crate::skills::Vars),
    Child(Box<TState>),
    Obj(Arc<PyObj>),
}

/// Python's `TacticState` natively: (state, entered_at, samples, vars, busy, memory).
#[derive(Clone, Debug)]
pub struct TState {
    pub state: u32,
    pub entered_at: f64,
    pub samples: Arc<Vec<Value>>,
    pub vars: Vars,
    pub busy: bool,
    pub memory: Arc<Vec<Value>>,
}

/// An error of a tick: a message for `EvaluationError` (what, where, why), or a Python exception raised by a
/// call back into Python.
#[derive(Debug)]
pub enum TErr {
    Msg(String),
    Py(PyErr),
}

impl From<PyErr> for TErr {
    fn from(e: PyErr) -> Self {
        TErr::Py(e)
    }
}

/// The run's generator as a tick draws from it: natively once loaded (`state`), from Python's generator `src`
/// (a numpy Generator, or anything that forwards to one) only when something draws - a planner watches whether
/// an expansion touched its generator at all. Natively only (no `src`): always loaded.
pub struct Rng<'py> {
    pub state: Option<GenState>,
    pub src: Option<Bound<'py, PyAny>>,
}

impl<'py> Rng<'py> {
    pub fn native(g: GenState) -> Self {
        Rng { state: Some(g), src: None }
    }

    pub fn of(src: &Bound<'py, PyAny>) -> Self {
        Rng { state: None, src: Some(src.clone()) }
    }

    /// The state to draw from, read from Python's generator on the first draw.
    pub fn get(&mut self) -> Result<&mut GenState, TErr> {
        if self.state.is_none() {
            let src = self.src.as_ref().ok_or_else(|| TErr::Msg("no generator to draw from".into()))?;
            self.state = Some(super::py::gen_from_py(src)?);
        }
        Ok(self.state.as_mut().expect("loaded"))
    }

    /// Python's generator, brought up to date (for a draw made by numpy or a call back into Python).
    pub fn python(&mut self) -> Result<&Bound<'py, PyAny>, TErr> {
        let src = self.src.as_ref().ok_or_else(|| TErr::Msg(
            "this part of the tactic draws through numpy, and the native run has no Python generator".into()))?;
        if let Some(g) = self.state.take() {
            super::py::gen_to_py(src, &g)?;
        }
        Ok(src)
    }

    /// Write what was drawn natively back into Python's generator.
    pub fn finish(&mut self) -> PyResult<()> {
        if let (Some(g), Some(src)) = (self.state.take(), self.src.as_ref()) {
            super::py::gen_to_py(src, &g)?;
        }
        Ok(())
    }
}

/// What Python's side of a call back needs: the agent's `Context` - and, when its world is not set yet, the
/// frame that sets it before the first call back (`frame`, mirrored or not; `synced` once set).
pub struct PyEnv<'py> {
    pub ctx: Bound<'py, PyAny>,
    pub frame: Option<(std::rc::Rc<super::py::PyFrame<'py>>, bool)>,
    pub synced: std::cell::Cell<bool>,
}

impl<'py> PyEnv<'py> {
    /// A context whose world is already set (the Python-facing calls).
    pub fn of(ctx: Bound<'py, PyAny>) -> Self {
        PyEnv { ctx, frame: None, synced: std::cell::Cell::new(true) }
    }
}

/// What a guard, a draw or a skill sees: Python's `Context` fields the automaton sets (entry time, busy,
/// memory, outcome) over a picture, and the run's generator (native while the tick runs).
pub struct Env<'a, 'py> {
    pub pic: &'a Picture,
    pub game: &'a GameSituation,
    /// the robot the tactic runs on (team, shirt number) and its index in the picture
    pub me: (u8, i64),
    pub me_index: Option<usize>,
    pub entered_at: f64,
    pub busy: bool,
    pub memory: Arc<Vec<Value>>,
    pub outcome: Outcome,
    pub rng: Rng<'py>,
    pub py: Option<PyEnv<'py>>,
    /// the memory as n2's expression values, made from `memory` when it changes (`xmem_of` keeps that alive)
    pub xmem: Vec<crate::expr::Value>,
    pub xmem_of: Option<Arc<Vec<Value>>>,
}

impl Env<'_, '_> {
    /// `to_point`: a point, a robot's centre, a region's anchor.
    pub fn to_point(&self, v: &Value) -> Result<(f64, f64), TErr> {
        match v {
            Value::Point(x, y) => Ok((*x, *y)),
            Value::Robot(t, i) => {
                let k = self.pic.find(*t, *i as u8).filter(|_| (0..256).contains(i));
                match k {
                    Some(k) => Ok((self.pic.robots[k].x, self.pic.robots[k].y)),
                    None => Err(TErr::Msg(format!("robot {}{} is not on the field",
                                                  if *t == 0 { "blue" } else { "yellow" }, i))),
                }
            }
            Value::Region(r) => Ok(r.anchor()),
            Value::Obj(o) => Python::with_gil(|py| {
                let v = o.0.bind(py);
                // `to_point` keeps a tuple as it is: a pair of float subclasses (numpy's float64 from a plugin
                // function) is the point it is in Python
                if let Ok(t) = v.downcast_exact::<pyo3::types::PyTuple>() {
                    if let Ok((x, y)) = t.extract::<(Bound<'_, pyo3::types::PyFloat>, Bound<'_, pyo3::types::PyFloat>)>() {
                        return Ok((x.value(), y.value()));
                    }
                }
                let a = v.getattr("anchor")?;
                Ok(a.extract::<(f64, f64)>()?)
            }),
            other => Err(TErr::Msg(format!("{} is not a point", other.repr()))),
        }
    }
}

/// An expression of the tactic (a guard, a probability, an argument): n2's native programs, constants, or a call
/// back into Python's closure.
pub trait Expr: Send + Sync {
    fn eval(&self, env: &mut Env<'_, '_>) -> Result<Value, TErr>;
    /// Whether it calls back into Python (then the agent cannot run without Python's objects).
    fn needs_python(&self) -> bool {
        false
    }
}

/// A skill's operator f natively (n3's skills): `enter` makes V, `tick` gives (action, V', busy). Arguments come
/// in the skill's signature order, points already points, left-out optionals `Value::None`.
pub trait Skill: Send + Sync {
    fn enter(&self, env: &mut Env<'_, '_>, args: &[Value]) -> Result<Vars, TErr>;
    fn tick(&self, env: &mut Env<'_, '_>, args: &[Value], vars: &Vars) -> Result<(Action, Vars, bool), TErr>;
    /// V as Python's skill has it (its named tuple).
    fn vars_to_py(&self, py: Python<'_>, vars: &Vars) -> PyResult<PyObject>;
    /// V from Python's named tuple.
    fn vars_from_py(&self, obj: &Bound<'_, PyAny>) -> PyResult<Vars>;
}

/// A constant value.
pub struct Const(pub Value);

impl Expr for Const {
    fn eval(&self, _env: &mut Env<'_, '_>) -> Result<Value, TErr> {
        Ok(self.0.clone())
    }
}
