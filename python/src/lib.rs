//! `bondcell._bondcell`: the compiled half of the Python package
//! `bondcell`. Every run goes through the library the command line uses
//! (`bondcell::commands::*`, and `bondcell_sweep`'s run path and jobs for
//! vehicle, cell and sweep runs), so a run from Python equals the CLI's to
//! the bit; the GIL is released while it runs. Errors come back as the Python
//! exceptions of `bondcell._errors`, never as a crash.

use pyo3::prelude::*;

mod data;
mod errors;
mod jobs;
mod model;
mod table;

/// The module `bondcell._bondcell`.
#[pymodule]
fn _bondcell(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<model::Model>()?;
    m.add_class::<data::Vehicle>()?;
    m.add_class::<data::Cell>()?;
    m.add_function(wrap_pyfunction!(data::run_vehicle, m)?)?;
    m.add_function(wrap_pyfunction!(data::run_cell, m)?)?;
    m.add_function(wrap_pyfunction!(data::cycles, m)?)?;
    m.add_function(wrap_pyfunction!(data::_override, m)?)?;
    m.add_function(wrap_pyfunction!(data::_time_vehicle_run, m)?)?;
    m.add_function(wrap_pyfunction!(jobs::run_many, m)?)?;
    m.add_function(wrap_pyfunction!(jobs::sweep_local, m)?)?;
    m.add_function(wrap_pyfunction!(jobs::sweep_plan, m)?)?;
    m.add_function(wrap_pyfunction!(jobs::sweep_batch, m)?)?;
    m.add_function(wrap_pyfunction!(jobs::sweep_assemble, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
