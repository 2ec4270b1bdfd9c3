//! `bondcell.Vehicle` and `bondcell.Cell`: data files with `--set`
//! overrides, checked as each override is added; `run_vehicle` and
//! `run_cell` run them as `bondcell vehicle` and `bondcell cell` do,
//! through the library's run path (`bondcell_sweep::drive_road`,
//! `drive_cell`): the same path, the same bits, the same summary.

use std::path::PathBuf;
use std::sync::Arc;

use bondcell::commands::{cycle, vehicle};
use bondcell::exit::Failure;
use bondcell_cycles::{DriveCycle, StandardCycle};
use bondcell_spec::{CellSpec, Loaded, Parameter, Problem, SpecErrors, VehicleSpec};
use bondcell_sweep::summary::unstable_region;
use bondcell_sweep::{
    drive_cell, drive_road, road_model, Evaluation, Integrator, JobError, PathChoice,
};
use pyo3::prelude::*;
use pyo3::types::{PyFloat, PyInt, PyString};

use crate::errors;
use crate::model::{to_tuple, ColumnsTuple};
use crate::table::Columns;

/// Which file, with which overrides: what a data file object stands for.
#[derive(Clone, Debug)]
pub struct Source {
    /// The file (`None`: the shipped default).
    pub file: Option<PathBuf>,
    /// `PATH=VALUE` overrides, in the order given.
    pub overrides: Vec<String>,
}

impl Source {
    fn refs(&self) -> Vec<&str> {
        self.overrides.iter().map(String::as_str).collect()
    }

    /// The vehicle this stands for, as `bondcell vehicle --vehicle FILE
    /// --set …` loads it.
    pub fn vehicle(&self) -> Result<Loaded<VehicleSpec>, SpecErrors> {
        match &self.file {
            Some(p) => bondcell_spec::load_vehicle(p, &self.refs()),
            None => bondcell_spec::load_vehicle_text(
                "vehicles/paper_hev.toml",
                bondcell_spec::PAPER_HEV,
                &self.refs(),
            ),
        }
    }

    /// The cell this stands for, as `bondcell cell --cell FILE --set
    /// cell.…` loads it.
    pub fn cell(&self) -> Result<Loaded<CellSpec>, SpecErrors> {
        match &self.file {
            Some(p) => bondcell_spec::load_cell(p, &self.refs()),
            None => bondcell_spec::load_cell_text(
                "cells/paper_cell.toml",
                bondcell_spec::PAPER_CELL,
                &self.refs(),
            ),
        }
    }
}

/// An override's value as text: a string as written (`"24.153 lbf"`), a
/// number in the shortest form that reads back to the same float.
fn value_text(value: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(s) = value.cast::<PyString>() {
        return Ok(s.to_str()?.to_string());
    }
    if value.is_instance_of::<pyo3::types::PyBool>() {
        return Ok(if value.is_truthy()? { "true" } else { "false" }.to_string());
    }
    if value.is_instance_of::<PyInt>() {
        return Ok(value.extract::<i64>()?.to_string());
    }
    if value.is_instance_of::<PyFloat>() || value.hasattr("__float__")? {
        return Ok(format!("{}", value.extract::<f64>()?));
    }
    Err(pyo3::exceptions::PyTypeError::new_err(format!(
        "a parameter value is a number or a string with its unit, not {}",
        value.get_type().name()?
    )))
}

/// A file as loaded with its overrides. Problems that only more
/// overrides can mend (a group switched to another form whose other keys
/// are not set yet: `road_load.a` before `.b` and `.c`) are kept for
/// later; any other is raised now.
fn pending<T>(
    py: Python<'_>,
    loaded: Result<Loaded<T>, SpecErrors>,
) -> PyResult<Result<Arc<Loaded<T>>, SpecErrors>> {
    match loaded {
        Ok(l) => Ok(Ok(Arc::new(l))),
        Err(e)
            if !e.0.is_empty() && e.0.iter().all(|p| matches!(p.problem, Problem::Missing(_))) =>
        {
            Ok(Err(e))
        }
        Err(e) => Err(errors::spec_error(py, &e)),
    }
}

/// The file as loaded, or `SpecError` with what is still missing.
fn ready<'a, T>(
    py: Python<'_>,
    loaded: &'a Result<Arc<Loaded<T>>, SpecErrors>,
) -> PyResult<&'a Arc<Loaded<T>>> {
    loaded.as_ref().map_err(|e| errors::spec_error(py, e))
}

/// The parameters as `vehicle show --json` lists them.
fn parameter_list(parameters: &[Parameter]) -> Vec<(String, String, String, String)> {
    parameters
        .iter()
        .map(|p| {
            (
                p.path.clone(),
                p.value.clone(),
                p.unit.to_string(),
                p.from.clone(),
            )
        })
        .collect()
}

/// A vehicle data file with overrides (the compiled half of
/// `bondcell.Vehicle`).
#[pyclass(module = "bondcell._bondcell", frozen)]
pub struct Vehicle {
    /// What it was loaded from.
    pub source: Source,
    /// As loaded, or what is still missing (an override that switches a
    /// group to another form before the rest of the group is set).
    pub loaded: Result<Arc<Loaded<VehicleSpec>>, SpecErrors>,
}

#[pymethods]
impl Vehicle {
    /// The vehicle file `path` (`None`: the paper's HEV of Table I) with
    /// the overrides `overrides` (`PATH=VALUE`).
    #[new]
    #[pyo3(signature = (path = None, overrides = Vec::new()))]
    fn new(py: Python<'_>, path: Option<PathBuf>, overrides: Vec<String>) -> PyResult<Vehicle> {
        let source = Source {
            file: path,
            overrides,
        };
        let loaded = pending(py, source.vehicle())?;
        Ok(Vehicle { source, loaded })
    }

    /// The same vehicle with `path` set to `value` (a number in SI or a
    /// string with its unit), checked now.
    fn with_value(
        &self,
        py: Python<'_>,
        path: &str,
        value: &Bound<'_, PyAny>,
    ) -> PyResult<Vehicle> {
        let mut source = self.source.clone();
        source
            .overrides
            .push(format!("{}={}", path.trim(), value_text(value)?));
        let loaded = pending(py, source.vehicle())?;
        Ok(Vehicle { source, loaded })
    }

    /// The file, or None for the shipped default.
    #[getter]
    fn path(&self) -> Option<PathBuf> {
        self.source.file.clone()
    }

    /// The overrides, `PATH=VALUE`, in order.
    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.source.overrides.clone()
    }

    /// Its name.
    #[getter]
    fn name(&self, py: Python<'_>) -> PyResult<String> {
        Ok(ready(py, &self.loaded)?.spec.name.clone())
    }

    /// Every parameter as resolved: (path, SI value as text, unit, from).
    fn parameters(&self, py: Python<'_>) -> PyResult<Vec<(String, String, String, String)>> {
        Ok(parameter_list(&ready(py, &self.loaded)?.parameters))
    }

    /// Whether every group is complete (the file loads with its
    /// overrides).
    #[getter]
    fn complete(&self) -> bool {
        self.loaded.is_ok()
    }
}

/// A test cell data file with overrides (the compiled half of
/// `bondcell.Cell`).
#[pyclass(module = "bondcell._bondcell", frozen)]
pub struct Cell {
    /// What it was loaded from.
    pub source: Source,
    /// As loaded, or what is still missing (an override that switches a
    /// group to another form before the rest of the group is set).
    pub loaded: Result<Arc<Loaded<CellSpec>>, SpecErrors>,
}

#[pymethods]
impl Cell {
    /// The cell file `path` (`None`: the paper's cell of Table II) with the
    /// overrides `overrides` (`cell.PATH=VALUE`).
    #[new]
    #[pyo3(signature = (path = None, overrides = Vec::new()))]
    fn new(py: Python<'_>, path: Option<PathBuf>, overrides: Vec<String>) -> PyResult<Cell> {
        let source = Source {
            file: path,
            overrides,
        };
        let loaded = pending(py, source.cell())?;
        Ok(Cell { source, loaded })
    }

    /// The same cell with `path` (`cell.…`) set to `value`, checked now.
    fn with_value(&self, py: Python<'_>, path: &str, value: &Bound<'_, PyAny>) -> PyResult<Cell> {
        let mut source = self.source.clone();
        source
            .overrides
            .push(format!("{}={}", path.trim(), value_text(value)?));
        let loaded = pending(py, source.cell())?;
        Ok(Cell { source, loaded })
    }

    /// The file, or None for the shipped default.
    #[getter]
    fn path(&self) -> Option<PathBuf> {
        self.source.file.clone()
    }

    /// The overrides, `cell.PATH=VALUE`, in order.
    #[getter]
    fn overrides(&self) -> Vec<String> {
        self.source.overrides.clone()
    }

    /// Its name.
    #[getter]
    fn name(&self, py: Python<'_>) -> PyResult<String> {
        Ok(ready(py, &self.loaded)?.spec.name.clone())
    }

    /// Every parameter as resolved: (path, SI value as text, unit, from).
    fn parameters(&self, py: Python<'_>) -> PyResult<Vec<(String, String, String, String)>> {
        Ok(parameter_list(&ready(py, &self.loaded)?.parameters))
    }

    /// Whether every group is complete (the file loads with its
    /// overrides).
    #[getter]
    fn complete(&self) -> bool {
        self.loaded.is_ok()
    }
}

/// `--unit` of a CSV cycle.
fn unit_flag(unit: Option<&str>) -> Result<Option<cycle::UnitFlag>, Failure> {
    match unit {
        None => Ok(None),
        Some("m/s" | "mps") => Ok(Some(cycle::UnitFlag::Mps)),
        Some("km/h" | "kmh") => Ok(Some(cycle::UnitFlag::Kmh)),
        Some("mph") => Ok(Some(cycle::UnitFlag::Mph)),
        Some(u) => Err(Failure::usage(format!(
            "bondcell: unit `{u}` of a cycle file: one of m/s, km/h, mph"
        ))),
    }
}

/// A standard cycle by name or a CSV file, as `--cycle` and `--unit`
/// take them.
pub fn drive_cycle(name: &str, unit: Option<&str>) -> Result<DriveCycle, Failure> {
    cycle::resolve(name, unit_flag(unit)?)
}

/// The path of a run from the keywords `solver`, `step`, `backend` and
/// `check_accuracy`, as `--solver`, `--step`, `--backend` and
/// `--check-accuracy` make it on the command line
/// (`src/commands/path.rs`); a bad value refused with the keyword named.
pub fn path_choice(
    solver: &str,
    step: Option<f64>,
    backend: &str,
    check_accuracy: bool,
) -> Result<PathChoice, String> {
    let integrator = match (solver, step) {
        ("rk4", Some(h)) if h.is_finite() && h > 0.0 => Integrator::Rk4 { step: Some(h) },
        ("rk4", Some(h)) => {
            return Err(format!(
                "step = {h}: RK4's step is a positive number of seconds"
            ))
        }
        ("auto" | "dopri5" | "stiff", Some(_)) => {
            return Err(format!(
                "step is RK4's; add solver=\"rk4\" (solver=\"{solver}\" chooses its own steps)"
            ))
        }
        ("rk4", None) => Integrator::Rk4 { step: None },
        ("auto", None) => Integrator::Auto,
        ("dopri5", None) => Integrator::Dopri5,
        ("stiff", None) => Integrator::Stiff,
        (other, _) => {
            return Err(format!(
                "solver = {other:?}: one of \"auto\", \"rk4\", \"dopri5\", \"stiff\""
            ))
        }
    };
    let evaluation = Evaluation::from_name(backend).ok_or_else(|| {
        format!(
            "backend = {backend:?}: one of {}",
            Evaluation::NAMES.map(|n| format!("{n:?}")).join(", ")
        )
    })?;
    Ok(PathChoice {
        integrator,
        evaluation,
        check_accuracy,
    })
}

/// [`path_choice`] for `run_vehicle` and `run_cell`: a bad keyword is
/// `bondcell.UsageError`.
fn choice_of(
    solver: &str,
    step: Option<f64>,
    backend: &str,
    check_accuracy: bool,
) -> Result<PathChoice, Failure> {
    path_choice(solver, step, backend, check_accuracy)
        .map_err(|m| Failure::usage(format!("bondcell: {m}")))
}

/// A refusal of the library's run path as the command line reports it:
/// a setting is a usage error, anything else a failed run.
fn run_failure(command: &str, e: JobError) -> Failure {
    match e {
        JobError::Setting(m) => Failure::usage(format!("bondcell {command}: {m}")),
        e => Failure::model(format!("bondcell {command}: {e}")),
    }
}

/// Run `v` on the road over `c` on the path `choice`, as `bondcell
/// vehicle` does (the library's [`drive_road`], the same summary with its
/// `path`): the columns of its CSV and its JSON summary.
pub fn vehicle_run(
    v: &VehicleSpec,
    c: &DriveCycle,
    dt_out: f64,
    balance_soc: bool,
    choice: &PathChoice,
) -> Result<(Columns, String), Failure> {
    let dt_out = vehicle::positive_seconds("dt_out", dt_out)?;
    if balance_soc && (v.battery.is_none() || v.engine.fuel.is_none()) {
        return Err(Failure::usage(
            "bondcell vehicle: balance_soc balances a hybrid's battery against its fuel; this vehicle has no battery or no fuel model",
        ));
    }
    let failed = |e| run_failure("vehicle", e);
    let model = road_model(v, choice).map_err(failed)?;
    let road = drive_road(&model, c, dt_out, balance_soc, choice).map_err(failed)?;
    let (names, rows) = road.run.columns();
    Ok((Columns::from_rows(names, &rows), road.summary().to_string()))
}

/// Run `v` on the cell `k` over `c` on the path `choice`, as `bondcell
/// cell` does (the library's [`drive_cell`], the cell's stability
/// warning in the summary): the columns of its CSV and its JSON summary.
pub fn cell_run(
    v: &VehicleSpec,
    k: &CellSpec,
    c: &DriveCycle,
    dt_out: f64,
    choice: &PathChoice,
) -> Result<(Columns, String), Failure> {
    let dt_out = vehicle::positive_seconds("dt_out", dt_out)?;
    let warning = unstable_region(k);
    let drive = drive_cell(v, k, c, dt_out, choice).map_err(|e| run_failure("cell", e))?;
    let (names, rows) = drive.run.columns();
    Ok((
        Columns::from_rows(names, &rows),
        drive.summary(k, warning).to_string(),
    ))
}

/// `bondcell vehicle`: (column names, values column-major, rows, JSON
/// summary).
#[pyfunction]
#[pyo3(signature = (
    vehicle, cycle = "udds", dt_out = 0.1, unit = None, balance_soc = false,
    solver = "auto", step = None, backend = "auto", check_accuracy = false
))]
#[allow(clippy::too_many_arguments)]
pub fn run_vehicle<'py>(
    py: Python<'py>,
    vehicle: &Vehicle,
    cycle: &str,
    dt_out: f64,
    unit: Option<&str>,
    balance_soc: bool,
    solver: &str,
    step: Option<f64>,
    backend: &str,
    check_accuracy: bool,
) -> PyResult<ColumnsTuple<'py>> {
    let choice =
        choice_of(solver, step, backend, check_accuracy).map_err(|f| errors::failure(py, &f))?;
    let spec = Arc::clone(ready(py, &vehicle.loaded)?);
    let cycle = cycle.to_string();
    let unit = unit.map(str::to_string);
    let (columns, summary) = py
        .detach(move || {
            let c = drive_cycle(&cycle, unit.as_deref())?;
            vehicle_run(&spec.spec, &c, dt_out, balance_soc, &choice)
        })
        .map_err(|f| errors::failure(py, &f))?;
    Ok(to_tuple(py, columns, summary))
}

/// `bondcell cell`: (column names, values column-major, rows, JSON
/// summary).
#[pyfunction]
#[pyo3(signature = (
    vehicle, cell, cycle = "udds", dt_out = 0.1, unit = None,
    solver = "auto", step = None, backend = "auto", check_accuracy = false
))]
#[allow(clippy::too_many_arguments)]
pub fn run_cell<'py>(
    py: Python<'py>,
    vehicle: &Vehicle,
    cell: &Cell,
    cycle: &str,
    dt_out: f64,
    unit: Option<&str>,
    solver: &str,
    step: Option<f64>,
    backend: &str,
    check_accuracy: bool,
) -> PyResult<ColumnsTuple<'py>> {
    let choice =
        choice_of(solver, step, backend, check_accuracy).map_err(|f| errors::failure(py, &f))?;
    let v = Arc::clone(ready(py, &vehicle.loaded)?);
    let k = Arc::clone(ready(py, &cell.loaded)?);
    let cycle = cycle.to_string();
    let unit = unit.map(str::to_string);
    let (columns, summary) = py
        .detach(move || {
            let c = drive_cycle(&cycle, unit.as_deref())?;
            cell_run(&v.spec, &k.spec, &c, dt_out, &choice)
        })
        .map_err(|f| errors::failure(py, &f))?;
    Ok(to_tuple(py, columns, summary))
}

/// The Rust side of `run_vehicle` alone (default path, `dt_out` 0.1 s),
/// timed `n` times: the seconds of each run inside Rust (cycle, model,
/// run, columns, summary: all that `run_vehicle` does with the GIL
/// released), for the benchmark of the Python overhead
/// (`python/tests/test_bench.py`).
#[pyfunction]
#[pyo3(signature = (vehicle, cycle = "udds", n = 1))]
pub fn _time_vehicle_run(
    py: Python<'_>,
    vehicle: &Vehicle,
    cycle: &str,
    n: usize,
) -> PyResult<Vec<f64>> {
    let spec = Arc::clone(ready(py, &vehicle.loaded)?);
    let cycle = cycle.to_string();
    py.detach(move || {
        (0..n)
            .map(|_| {
                let start = std::time::Instant::now();
                let c = drive_cycle(&cycle, None)?;
                vehicle_run(&spec.spec, &c, 0.1, false, &PathChoice::default())?;
                Ok(start.elapsed().as_secs_f64())
            })
            .collect::<Result<Vec<f64>, Failure>>()
    })
    .map_err(|f| errors::failure(py, &f))
}

/// `PATH=VALUE` as `Vehicle.set` writes an override (for the jobs of
/// `run_many`, whose `set` may be a dict).
#[pyfunction]
pub fn _override(path: &str, value: &Bound<'_, PyAny>) -> PyResult<String> {
    Ok(format!("{}={}", path.trim(), value_text(value)?))
}

/// The standard cycles: (id, name).
#[pyfunction]
pub fn cycles() -> Vec<(String, String)> {
    StandardCycle::all()
        .iter()
        .map(|c| (c.id().to_string(), c.name().to_string()))
        .collect()
}
