//! The Python side of native expressions: `NativeProgram` (built once from runtime/native/lower.py's flat arrays,
//! evaluated on a Python `WorldState`, for tests and benchmarks), the opcode table, and the conversions of a
//! world picture, a game situation and values between Python and Rust.

use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use super::{op, EvalError, Env, Node, Outcome, Program, RobotRef, Value};
use crate::field::Region;
use crate::game::GameSituation;
use crate::picture::{Ball, Picture, Robot};

pyo3::import_exception!(runtime.stp.closures, EvaluationError);

/// The Python exception for an evaluation error: `EvaluationError` with Python's message (`KeyError` where
/// Python's `ctx.robot` raises one, `TypeError` for a value of the wrong kind).
pub fn to_py_err(e: &EvalError) -> PyErr {
    match e {
        EvalError::MeMissing(_) => PyKeyError::new_err(e.message()),
        EvalError::Type(_) => pyo3::exceptions::PyTypeError::new_err(e.message()),
        EvalError::NotWhole(x) if x.is_nan() => PyValueError::new_err(e.message()),
        EvalError::NotWhole(_) => pyo3::exceptions::PyOverflowError::new_err(e.message()),
        EvalError::ZeroDivision => pyo3::exceptions::PyZeroDivisionError::new_err(e.message()),
        _ => EvaluationError::new_err(e.message()),
    }
}

fn team_of(s: &str) -> PyResult<u8> {
    match s {
        "blue" => Ok(0),
        "yellow" => Ok(1),
        _ => Err(PyValueError::new_err(format!("unknown team {s:?}: use 'blue' or 'yellow'"))),
    }
}

/// A world picture from a Python `WorldState` (robots in the mapping's order).
pub fn picture_from_world(ws: &Bound<'_, PyAny>) -> PyResult<Picture> {
    let t: f64 = ws.getattr("t")?.extract()?;
    let b = ws.getattr("ball")?;
    let (bx, by, bvx, bvy, bz): (f64, f64, f64, f64, f64) = b.extract()?;
    let robots = ws.getattr("robots")?;
    let items = robots.call_method0("items")?;
    let mut out = Vec::new();
    for item in items.try_iter()? {
        let item = item?;
        let (k, r): (Bound<'_, PyAny>, Bound<'_, PyAny>) = item.extract()?;
        let (team, id): (String, i64) = k.extract()?;
        let id = u8::try_from(id).map_err(|_| PyValueError::new_err(format!("robot number {id} is not 0..255")))?;
        let (x, y, theta, vx, vy, w, has_ball): (f64, f64, f64, f64, f64, f64, bool) = r.extract()?;
        out.push(Robot { team: team_of(&team)?, id, x, y, theta, vx, vy, w, has_ball });
    }
    Ok(Picture { t, ball: Ball { x: bx, y: by, vx: bvx, vy: bvy, z: bz }, robots: out })
}

/// A value from its tagged Python form: ("num", x), ("bool", b), ("point", x, y), ("robot", team, id),
/// ("region", index), ("none",).
pub fn value_from_py(v: &Bound<'_, PyAny>) -> PyResult<Value> {
    let t = v.downcast::<PyTuple>()?;
    let tag: String = t.get_item(0)?.extract()?;
    Ok(match tag.as_str() {
        "num" => Value::Num(t.get_item(1)?.extract()?),
        "bool" => Value::Bool(t.get_item(1)?.extract()?),
        "point" => Value::Point(t.get_item(1)?.extract()?, t.get_item(2)?.extract()?),
        "robot" => Value::Robot(RobotRef { team: team_of(&t.get_item(1)?.extract::<String>()?)?,
                                           id: t.get_item(2)?.extract()? }),
        "region" => Value::Region(t.get_item(1)?.extract()?),
        "none" => Value::None,
        _ => return Err(PyValueError::new_err(format!("unknown value tag {tag:?}"))),
    })
}

/// A value in its tagged Python form (see `value_from_py`).
pub fn value_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyTuple>> {
    Ok(match *v {
        Value::Num(x) => PyTuple::new(py, [("num").into_pyobject(py)?.into_any(), x.into_pyobject(py)?.into_any()])?,
        Value::Bool(b) => {
            PyTuple::new(py, [("bool").into_pyobject(py)?.into_any(), b.into_pyobject(py)?.to_owned().into_any()])?
        }
        Value::Point(x, y) => PyTuple::new(py, [
            ("point").into_pyobject(py)?.into_any(),
            x.into_pyobject(py)?.into_any(),
            y.into_pyobject(py)?.into_any(),
        ])?,
        Value::Robot(r) => PyTuple::new(py, [
            ("robot").into_pyobject(py)?.into_any(),
            (if r.team == 0 { "blue" } else { "yellow" }).into_pyobject(py)?.into_any(),
            r.id.into_pyobject(py)?.into_any(),
        ])?,
        Value::Region(i) => {
            PyTuple::new(py, [("region").into_pyobject(py)?.into_any(), i.into_pyobject(py)?.into_any()])?
        }
        Value::None => PyTuple::new(py, [("none").into_pyobject(py)?.into_any()])?,
    })
}

fn outcome_of(o: Option<&str>) -> PyResult<Outcome> {
    match o {
        None => Ok(Outcome::Running),
        Some("success") => Ok(Outcome::Success),
        Some("failure") => Ok(Outcome::Failure),
        Some(s) => Err(PyValueError::new_err(format!("unknown outcome {s:?}: use None, 'success' or 'failure'"))),
    }
}

impl Program {
    /// A program from lower.py's arrays: nodes as (op, a, b, c), numbers, regions as Python Region objects.
    pub fn from_py(nodes: Vec<(u8, u32, u32, u32)>, nums: Vec<f64>, regions: &Bound<'_, PyAny>) -> PyResult<Program> {
        let mut rs = Vec::new();
        for r in regions.try_iter()? {
            rs.push(Region::from_py(&r?)?);
        }
        let nodes = nodes.into_iter().map(|(op, a, b, c)| Node { op, a, b, c }).collect();
        Program::new(nodes, nums, rs).map_err(PyValueError::new_err)
    }
}

/// A lowered program as Python sees it (for tests and the micro-benchmark).
#[pyclass(name = "NativeProgram", module = "runtime._native", frozen)]
pub struct PyProgram {
    pub program: Program,
}

/// The picture, situation and robot of one evaluation call.
struct Call {
    picture: Picture,
    game: GameSituation,
    me: RobotRef,
    memory: Vec<Value>,
    outcome: Outcome,
}

fn call_of(world: &Bound<'_, PyAny>, me: (String, i64), memory: &Bound<'_, PyAny>, outcome: Option<&str>)
           -> PyResult<Call> {
    let picture = picture_from_world(world)?;
    let game = GameSituation::from_py(&world.getattr("game")?)?;
    let me = RobotRef { team: team_of(&me.0)?, id: me.1 };
    let mut mem = Vec::new();
    for v in memory.try_iter()? {
        mem.push(value_from_py(&v?)?);
    }
    Ok(Call { picture, game, me, memory: mem, outcome: outcome_of(outcome)? })
}

impl Call {
    fn env(&self, entered_at: f64, busy: bool) -> Env<'_> {
        Env { picture: &self.picture, game: &self.game, me: self.me, entered_at, busy, memory: &self.memory,
              outcome: self.outcome }
    }
}

#[pymethods]
impl PyProgram {
    /// `NativeProgram(nodes, nums, regions)`: nodes as (opcode, a, b, c), children before parents.
    #[new]
    fn py_new(nodes: Vec<(u8, u32, u32, u32)>, nums: Vec<f64>, regions: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(PyProgram { program: Program::from_py(nodes, nums, regions)? })
    }

    /// The values of `roots` in the world `world` for robot `me` = (team, id), the tactic's state given:
    /// each a tagged tuple (("num", x), ("point", x, y), ...), or the error Python raises.
    #[pyo3(signature = (roots, world, me, entered_at = 0.0, busy = true, memory = None, outcome = None))]
    #[allow(clippy::too_many_arguments)]
    fn eval<'py>(&self, py: Python<'py>, roots: Vec<u32>, world: &Bound<'py, PyAny>, me: (String, i64),
                 entered_at: f64, busy: bool, memory: Option<&Bound<'py, PyAny>>, outcome: Option<&str>)
                 -> PyResult<Vec<Bound<'py, PyTuple>>> {
        let empty = PyTuple::empty(py).into_any();
        let c = call_of(world, me, memory.unwrap_or(&empty), outcome)?;
        let env = c.env(entered_at, busy);
        let mut out = Vec::with_capacity(roots.len());
        for r in roots {
            match self.program.eval(r, &env) {
                Ok(v) => out.push(value_to_py(py, &v)?),
                Err(e) => return Err(to_py_err(&e)),
            }
        }
        Ok(out)
    }

    /// Like `eval`, one root at a time, an error as ("error", kind, message) instead of raised.
    #[pyo3(signature = (roots, world, me, entered_at = 0.0, busy = true, memory = None, outcome = None))]
    #[allow(clippy::too_many_arguments)]
    fn eval_each<'py>(&self, py: Python<'py>, roots: Vec<u32>, world: &Bound<'py, PyAny>, me: (String, i64),
                      entered_at: f64, busy: bool, memory: Option<&Bound<'py, PyAny>>, outcome: Option<&str>)
                      -> PyResult<Vec<Bound<'py, PyTuple>>> {
        let empty = PyTuple::empty(py).into_any();
        let c = call_of(world, me, memory.unwrap_or(&empty), outcome)?;
        let env = c.env(entered_at, busy);
        let mut out = Vec::with_capacity(roots.len());
        for r in roots {
            match self.program.eval(r, &env) {
                Ok(v) => out.push(value_to_py(py, &v)?),
                Err(e) => {
                    let err = to_py_err(&e);
                    let kind = err.get_type(py).name()?.to_string();
                    out.push(PyTuple::new(py, [
                        "error".into_pyobject(py)?.into_any(),
                        kind.into_pyobject(py)?.into_any(),
                        e.message().into_pyobject(py)?.into_any(),
                    ])?);
                }
            }
        }
        Ok(out)
    }

    /// Evaluate all of `roots` `reps` times on one world picture (converted once) and return how many values
    /// were true: the micro-benchmark times this call with the process's CPU clock, less a call with reps 0.
    #[pyo3(signature = (roots, world, me, reps, entered_at = 0.0, busy = true, memory = None, outcome = None))]
    #[allow(clippy::too_many_arguments)]
    fn repeat_eval<'py>(&self, py: Python<'py>, roots: Vec<u32>, world: &Bound<'py, PyAny>, me: (String, i64),
                        reps: usize, entered_at: f64, busy: bool, memory: Option<&Bound<'py, PyAny>>,
                        outcome: Option<&str>) -> PyResult<usize> {
        let empty = PyTuple::empty(py).into_any();
        let c = call_of(world, me, memory.unwrap_or(&empty), outcome)?;
        let env = c.env(entered_at, busy);
        let mut hits = 0usize;
        for _ in 0..reps {
            for r in &roots {
                if let Ok(v) = self.program.eval(std::hint::black_box(*r), &env) {
                    hits += std::hint::black_box(v).truth() as usize;
                }
            }
        }
        Ok(hits)
    }

    #[getter]
    fn size(&self) -> usize {
        self.program.nodes.len()
    }
}

/// The opcodes by name with their number of child nodes: {name: (opcode, arity)}.
#[pyfunction]
fn expr_opcodes(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    for (name, code, arity) in op::TABLE {
        d.set_item(*name, (*code, *arity))?;
    }
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyProgram>()?;
    m.add_function(wrap_pyfunction!(expr_opcodes, m)?)?;
    Ok(())
}
