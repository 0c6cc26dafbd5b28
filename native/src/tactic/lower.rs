//! Where the natively lowered parts of a tactic come in: n2's expression programs (native/src/expr/) and n3's
//! skills (native/src/skills/), each handed over from Python as the object its module makes. Until a part has
//! its native form, runtime/native/tactics.py describes it as a call back into Python instead.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;

use super::automaton::E;
use super::value::Skill;
use std::sync::Arc;

/// A native expression from its Python handle.
pub fn native_expr(o: &Bound<'_, PyAny>) -> PyResult<E> {
    Err(PyTypeError::new_err(format!("no native expression for {}: this build has no native expressions yet",
                                     o.get_type().name()?)))
}

/// A native skill from its Python handle.
pub fn native_skill(o: &Bound<'_, PyAny>) -> PyResult<Arc<dyn Skill>> {
    Err(PyTypeError::new_err(format!("no native skill for {}: this build has no native skills yet",
                                     o.get_type().name()?)))
}
