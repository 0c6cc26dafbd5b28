//! The tactic automaton natively (issue 25): Python's `BoundTactic` tick, enter, switch and draws, bit for bit,
//! over guards and skills that are native where they can be and calls back into Python where not.

pub mod automaton;
pub mod draw;
pub mod lower;
pub mod py;
pub mod value;

use pyo3::prelude::*;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<py::NativeTactic>()?;
    m.add_function(wrap_pyfunction!(py::gen_integers, m)?)?;
    m.add_function(wrap_pyfunction!(py::gen_uniform, m)?)?;
    Ok(())
}
