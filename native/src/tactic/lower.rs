//! Where the natively lowered parts of a tactic come in: n2's expression programs (native/src/expr/) and n3's
//! skills (native/src/skills/), each handed over from Python as the object its module makes. Until a part has
//! its native form, runtime/native/tactics.py describes it as a call back into Python instead.

use std::cell::RefCell;
use std::sync::Arc;

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;

use super::automaton::E;
use super::value::{Env, Expr, Outcome, Skill, TErr, Value};
use crate::expr::py::PyProgram;
use crate::expr::{self, Program, RobotRef};

/// One root of n2's program: the expression natively.
pub struct ProgExpr {
    pub prog: Arc<Program>,
    pub root: u32,
}

/// An automaton value as n2's (regions and Python objects have no form there: an error names them).
fn to_x(v: &Value) -> Result<expr::Value, TErr> {
    Ok(match v {
        Value::None => expr::Value::None,
        Value::Bool(b) => expr::Value::Bool(*b),
        Value::Num(x) => expr::Value::Num(*x),
        Value::Int(i) => expr::Value::Num(*i as f64),
        Value::Point(x, y) => expr::Value::Point(*x, *y),
        Value::Robot(t, i) => expr::Value::Robot(RobotRef { team: *t, id: *i }),
        other => return Err(TErr::Msg(format!("the memory value {} has no native form", other.repr()))),
    })
}

impl Expr for ProgExpr {
    fn eval(&self, env: &mut Env<'_, '_>) -> Result<Value, TErr> {
        let stale = match &env.xmem_of {
            Some(m) => !Arc::ptr_eq(m, &env.memory),
            None => true,
        };
        if stale {
            env.xmem.clear();
            for v in env.memory.iter() {
                let x = to_x(v)?;
                env.xmem.push(x);
            }
            env.xmem_of = Some(env.memory.clone());
        }
        let outcome = match env.outcome {
            Outcome::None => expr::Outcome::Running,
            Outcome::Success => expr::Outcome::Success,
            Outcome::Failure => expr::Outcome::Failure,
        };
        let x = expr::Env { picture: env.pic, game: env.game, me: RobotRef { team: env.me.0, id: env.me.1 },
                            entered_at: env.entered_at, busy: env.busy, memory: &env.xmem, outcome };
        let v = self.prog.eval(self.root, &x).map_err(|e| TErr::Py(expr::py::to_py_err(&e)))?;
        Ok(match v {
            expr::Value::Num(x) => Value::Num(x),
            expr::Value::Bool(b) => Value::Bool(b),
            expr::Value::Point(x, y) => Value::Point(x, y),
            expr::Value::Robot(r) => Value::Robot(r.team, r.id),
            expr::Value::None => Value::None,
            expr::Value::Region(i) => {
                let r = self.prog.region(i).map_err(|e| TErr::Py(expr::py::to_py_err(&e)))?;
                Value::Region(*r)
            }
        })
    }
}

thread_local! {
    /// The programs of the tactic being built, by their Python object (one shared copy per program).
    static PROGRAMS: RefCell<Vec<(Py<PyAny>, Arc<Program>)>> = const { RefCell::new(Vec::new()) };
}

/// Forget the programs of the last build (call before and after building a tactic).
pub fn clear_programs() {
    PROGRAMS.with(|p| p.borrow_mut().clear());
}

/// A native expression from its Python handle: (NativeProgram, root).
pub fn native_expr(o: &Bound<'_, PyAny>) -> PyResult<E> {
    let (prog, root): (Bound<'_, PyAny>, u32) = o.extract()?;
    let p = prog.downcast::<PyProgram>().map_err(|_| {
        PyTypeError::new_err("a native expression is (NativeProgram, root) as runtime/native/lower.py makes it")
    })?;
    let shared = PROGRAMS.with(|ps| {
        let mut ps = ps.borrow_mut();
        if let Some((_, a)) = ps.iter().find(|(o, _)| o.bind(prog.py()).is(&prog)) {
            return a.clone();
        }
        let a = Arc::new(p.get().program.clone());
        ps.push((prog.clone().unbind(), a.clone()));
        a
    });
    if root as usize >= shared.nodes.len() {
        return Err(PyTypeError::new_err(format!("root {root} outside the program's {} nodes", shared.nodes.len())));
    }
    Ok(Arc::new(ProgExpr { prog: shared, root }))
}

/// A native skill from its Python handle.
pub fn native_skill(o: &Bound<'_, PyAny>) -> PyResult<Arc<dyn Skill>> {
    Err(PyTypeError::new_err(format!("no native skill for {}: this build has no native skills yet",
                                     o.get_type().name()?)))
}
