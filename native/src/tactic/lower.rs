//! Where the natively lowered parts of a tactic come in: n2's expression programs (native/src/expr/) and n3's
//! skills (native/src/skills/), each handed over from Python as the object its module makes. Until a part has
//! its native form, runtime/native/tactics.py describes it as a call back into Python instead.

use std::cell::RefCell;
use std::sync::Arc;

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;

use super::automaton::E;
use super::value::{Env, Expr, Outcome, Skill, TErr, Value, Vars};
use crate::field::Field;
use crate::picture::Action;
use crate::skills::{self, SkillEnv, SkillKind, Spec};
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

/// A built-in skill natively (n3's native/src/skills/) for one robot: its spec, the field, the opponent goal's
/// anchor (what its `SkillEnv` reads besides the picture).
pub struct BuiltinSkill {
    pub kind: SkillKind,
    pub spec: Spec,
    pub field: Field,
    pub opp_goal: (f64, f64),
}

fn skill_value(v: &Value) -> Result<skills::Value, TErr> {
    Ok(match v {
        Value::None => skills::Value::None,
        Value::Num(x) => skills::Value::Num(*x),
        Value::Int(i) => skills::Value::Num(*i as f64),
        Value::Bool(b) => skills::Value::Num(if *b { 1.0 } else { 0.0 }),
        Value::Point(x, y) => skills::Value::Point(*x, *y),
        Value::Robot(t, i) if (0..256).contains(i) => skills::Value::Robot(*t, *i as u8),
        // a float subclass (numpy's float64, from a plugin function) computes as the float it is in Python
        Value::Obj(o) => match Python::with_gil(|py| float_like(o.0.bind(py))) {
            Some(v) => v,
            None => return Err(TErr::Msg(format!("a skill argument {} has no native form", v.repr()))),
        },
        other => return Err(TErr::Msg(format!("a skill argument {} has no native form", other.repr()))),
    })
}

/// A Python float of a float subclass as a number, a pair of them as a point (None: neither).
fn float_like(o: &Bound<'_, PyAny>) -> Option<skills::Value> {
    let num = |x: &Bound<'_, PyAny>| x.downcast::<pyo3::types::PyFloat>().ok().map(|f| f.value());
    if let Some(x) = num(o) {
        return Some(skills::Value::Num(x));
    }
    let t = o.downcast_exact::<pyo3::types::PyTuple>().ok().filter(|t| t.len() == 2)?;
    Some(skills::Value::Point(num(&t.get_item(0).ok()?)?, num(&t.get_item(1).ok()?)?))
}

impl BuiltinSkill {
    fn call<T>(&self, env: &Env<'_, '_>, args: &[Value],
               f: impl FnOnce(&SkillEnv, &[skills::Value]) -> Result<T, skills::SkillError>) -> Result<T, TErr> {
        let Some(me) = env.me_index else {
            return Err(TErr::Msg(format!("robot {}{} is not on the field", if env.me.0 == 0 { "blue" } else { "yellow" },
                                         env.me.1)));
        };
        let mut a = [skills::Value::None; 8];
        let n = args.len();
        if n > a.len() {
            return Err(TErr::Msg(format!("{}: {n} arguments", self.kind.name())));
        }
        for (slot, v) in a.iter_mut().zip(args) {
            *slot = skill_value(v)?;
        }
        let senv = SkillEnv { pic: env.pic, game: env.game, field: &self.field, me, spec: &self.spec,
                              entered_at: env.entered_at, opp_goal: self.opp_goal };
        f(&senv, &a[..n]).map_err(|e| TErr::Msg(e.0))
    }
}

impl Skill for BuiltinSkill {
    fn enter(&self, env: &mut Env<'_, '_>, args: &[Value]) -> Result<Vars, TErr> {
        self.call(env, args, |e, a| skills::enter(self.kind, e, a)).map(Vars::Native)
    }

    fn tick(&self, env: &mut Env<'_, '_>, args: &[Value], vars: &Vars) -> Result<(Action, Vars, bool), TErr> {
        let Vars::Native(v) = vars else {
            return Err(TErr::Msg(format!("{}: the tactic state holds no variables of this skill", self.kind.name())));
        };
        self.call(env, args, |e, a| skills::tick(self.kind, e, a, v)).map(|(a, v, b)| (a, Vars::Native(v), b))
    }

    fn vars_to_py(&self, py: Python<'_>, vars: &Vars) -> PyResult<PyObject> {
        match vars {
            Vars::Native(v) => Ok(skills::py::vars_to_py(py, v)?.unbind()),
            Vars::Obj(o) => Ok(o.0.clone_ref(py)),
            _ => Ok(py.None()),
        }
    }

    fn vars_from_py(&self, obj: &Bound<'_, PyAny>) -> PyResult<Vars> {
        if obj.is_none() {
            return Ok(Vars::None);
        }
        Ok(Vars::Native(skills::py::vars_from_py(self.kind, obj)?))
    }
}

/// A built-in skill from its description: (name, spec or None, field, opponent goal's anchor).
pub fn native_skill(o: &Bound<'_, PyAny>) -> PyResult<Arc<dyn Skill>> {
    let (name, spec, field, opp_goal): (String, Bound<'_, PyAny>, Bound<'_, PyAny>, (f64, f64)) = o.extract()?;
    let kind = SkillKind::from_name(&name)
        .ok_or_else(|| PyTypeError::new_err(format!("no native skill {name:?}: a skill written in Python")))?;
    Ok(Arc::new(BuiltinSkill { kind, spec: Spec::from_py(&spec)?, field: Field::from_py(&field)?, opp_goal }))
}
