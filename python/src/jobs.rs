//! `bondcell.run_many` and `bondcell.sweep`: the job API of
//! `bondcell-sweep` (runs on rayon, compilations shared, results in order
//! and bit for bit those of each run alone) with the GIL released, and a
//! sweep cut into batches that any executor can run, assembled into the
//! very table `bondcell sweep` writes.

use std::collections::{HashMap, HashSet};
use std::path::PathBuf;

use bondcell_cycles::SpeedUnit;
use bondcell_sweep::table::{Cell as TableCell, Table};
use bondcell_sweep::{
    assemble, expand, result_row, run_many as run_jobs, run_sweep, CellJob, CycleRef, Job,
    JobError, ModelSource, PathChoice, Row, Run, SweepOptions, SweepSpec, VehicleJob,
};
use pyo3::prelude::*;
use pyo3::types::{PyList, PyString};

use crate::errors;
use crate::model::SimulateArgs;

/// One job as the Python wrapper passes it (a dict with every key).
#[derive(Clone, Debug, FromPyObject)]
#[pyo3(from_item_all)]
pub struct JobArgs {
    /// `model`, `vehicle` or `cell`.
    kind: String,
    /// A model job's file.
    model: Option<PathBuf>,
    /// A model job's text (instead of a file), with its name.
    text: Option<(String, String)>,
    /// A model job's settings.
    sim: Option<SimulateArgs>,
    /// The vehicle file (`None`: the paper's HEV).
    vehicle: Option<PathBuf>,
    /// The cell file (`None`: the paper's cell).
    cell: Option<PathBuf>,
    /// Overrides, `PATH=VALUE` (`cell.…` to the cell).
    set: Vec<String>,
    /// The cycle: a standard name or a CSV file.
    cycle: String,
    /// A CSV cycle's speed unit.
    unit: Option<String>,
    /// Record interval (s).
    dt_out: f64,
    /// Balance a hybrid's start charge.
    balance_soc: bool,
    /// A vehicle or cell job's integrator: `auto`, `rk4`, `dopri5`,
    /// `stiff` (`--solver`).
    solver: String,
    /// RK4's step (s), with `solver = "rk4"` only (`--step`).
    step: Option<f64>,
    /// `auto`, `native` or `interpreter` (`--backend`).
    backend: String,
    /// Run again refined and report the estimated error
    /// (`--check-accuracy`).
    check_accuracy: bool,
}

/// A cycle file's unit, as `--unit` takes it.
fn speed_unit(unit: Option<&str>) -> Result<Option<SpeedUnit>, JobError> {
    match unit {
        None => Ok(None),
        Some("m/s" | "mps") => Ok(Some(SpeedUnit::Mps)),
        Some("km/h" | "kmh") => Ok(Some(SpeedUnit::Kmh)),
        Some("mph") => Ok(Some(SpeedUnit::Mph)),
        Some(u) => Err(JobError::Setting(format!(
            "unit `{u}` of a cycle file: one of m/s, km/h, mph"
        ))),
    }
}

impl JobArgs {
    /// A vehicle or cell job's path, as `run_vehicle` takes its keywords.
    fn path(&self) -> Result<PathChoice, JobError> {
        crate::data::path_choice(&self.solver, self.step, &self.backend, self.check_accuracy)
            .map_err(JobError::Setting)
    }

    /// The job of the job API.
    fn job(&self) -> Result<Job, JobError> {
        let cycle = CycleRef {
            name: self.cycle.clone(),
            unit: speed_unit(self.unit.as_deref())?,
        };
        match self.kind.as_str() {
            "model" => {
                let source = match (&self.model, &self.text) {
                    (Some(path), _) => ModelSource::File(path.clone()),
                    (None, Some((name, text))) => ModelSource::Text {
                        name: name.clone(),
                        text: text.clone(),
                    },
                    (None, None) => {
                        return Err(JobError::Setting("a model job names its `model`".into()))
                    }
                };
                let sim = self
                    .sim
                    .as_ref()
                    .ok_or_else(|| JobError::Setting("a model job needs its `t_end`".into()))?;
                if sim.inputs_t.is_some() {
                    return Err(JobError::Setting(
                        "inputs over time are for Model.simulate; a job takes constant inputs"
                            .into(),
                    ));
                }
                Ok(Job::Model(sim.job(source)?))
            }
            "vehicle" => {
                let mut job = VehicleJob::new(self.vehicle.clone(), cycle);
                job.path = self.path()?;
                job.set = self.set.clone();
                job.dt_out = self.dt_out;
                job.balance_soc = self.balance_soc;
                Ok(Job::Vehicle(job))
            }
            "cell" => {
                let mut job = CellJob::new(self.vehicle.clone(), self.cell.clone(), cycle);
                job.path = self.path()?;
                job.set = self.set.clone();
                job.dt_out = self.dt_out;
                Ok(Job::Cell(job))
            }
            other => Err(JobError::Setting(format!(
                "job kind `{other}`: one of model, vehicle, cell"
            ))),
        }
    }
}

/// Run `jobs` on `threads` threads: for each, in order, its summary as
/// JSON text or its exception (an instance, not raised).
#[pyfunction]
#[pyo3(signature = (jobs, threads = None))]
pub fn run_many(
    py: Python<'_>,
    jobs: Vec<JobArgs>,
    threads: Option<usize>,
) -> PyResult<Vec<Py<PyAny>>> {
    if threads == Some(0) {
        return Err(errors::usage(py, "bondcell: threads must be at least 1"));
    }
    let results = py.detach(move || {
        let made: Vec<Result<Job, JobError>> = jobs.iter().map(JobArgs::job).collect();
        let good: Vec<Job> = made
            .iter()
            .filter_map(|j| j.as_ref().ok().cloned())
            .collect();
        let mut ran = run_jobs(&good, threads).into_iter();
        made.into_iter()
            .map(|j| match j {
                Ok(_) => ran
                    .next()
                    .unwrap_or_else(|| Err(JobError::Run("lost".into())))
                    .map(|s| s.json().to_string()),
                Err(e) => Err(e),
            })
            .collect::<Vec<_>>()
    });
    Ok(results
        .into_iter()
        .map(|r| match r {
            Ok(json) => PyString::new(py, &json).into_any().unbind(),
            Err(e) => errors::job_error(py, &e).into_value(py).into_any(),
        })
        .collect())
}

/// A sweep spec as the Python wrapper passes it: (name, text, JSON or
/// TOML).
type SpecArg = (String, String, bool);

/// The spec, or `SpecError` with its places.
fn parse_spec(py: Python<'_>, spec: &SpecArg) -> PyResult<SweepSpec> {
    let (name, text, is_json) = spec;
    let parsed = if *is_json {
        let value: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| errors::usage(py, &format!("bondcell sweep: {name}: {e}")))?;
        SweepSpec::from_json(name, &value)
    } else {
        SweepSpec::parse(name, text)
    };
    parsed.map_err(|e| errors::spec_error(py, &e))
}

/// The runs of a spec, each distinct job once, as `bondcell sweep` runs
/// them.
fn distinct_runs(spec: &SweepSpec) -> Vec<Run> {
    let mut runs = expand(spec);
    let mut seen = HashSet::new();
    runs.retain(|r| seen.insert(r.id.clone()));
    runs
}

/// A table for Python: (column names, cells by column, typed).
type TableColumns = (Vec<String>, Vec<Py<PyList>>);

fn table_columns(py: Python<'_>, table: &Table) -> PyResult<TableColumns> {
    let mut out = Vec::with_capacity(table.columns.len());
    for j in 0..table.columns.len() {
        let list = PyList::empty(py);
        for i in 0..table.rows.len() {
            match table.cell(i, j) {
                TableCell::Null => list.append(py.None())?,
                TableCell::Bool(b) => list.append(b)?,
                TableCell::Int(k) => list.append(k)?,
                TableCell::Float(x) => list.append(x)?,
                TableCell::Text(s) => list.append(s)?,
            }
        }
        out.push(list.unbind());
    }
    Ok((table.columns.clone(), out))
}

/// `bondcell sweep` on this machine: every run on `threads` threads, the
/// table written to `csv` and `parquet` when given (a `csv` that exists
/// already holds runs that are skipped).
#[pyfunction]
#[pyo3(signature = (spec, threads = None, csv = None, parquet = None))]
pub fn sweep_local(
    py: Python<'_>,
    spec: SpecArg,
    threads: Option<usize>,
    csv: Option<PathBuf>,
    parquet: Option<PathBuf>,
) -> PyResult<TableColumns> {
    let spec = parse_spec(py, &spec)?;
    let options = SweepOptions {
        threads,
        csv,
        parquet,
        ..SweepOptions::default()
    };
    let report = py
        .detach(move || run_sweep(&spec, &options, &|_| {}))
        .map_err(|e| errors::usage(py, &format!("bondcell sweep: {e}")))?;
    table_columns(py, &report.table)
}

/// The run ids of a spec, in the order of the table.
#[pyfunction]
pub fn sweep_plan(py: Python<'_>, spec: SpecArg) -> PyResult<Vec<String>> {
    let spec = parse_spec(py, &spec)?;
    Ok(distinct_runs(&spec).into_iter().map(|r| r.id).collect())
}

/// The cells of one result row, by column.
type RowCells = Vec<(String, Option<String>)>;

/// Run the runs at `indices` (of [`sweep_plan`]'s order) on `threads`
/// threads: each its run id and the cells of its row (kept figures or
/// its error).
#[pyfunction]
#[pyo3(signature = (spec, indices, threads = None))]
pub fn sweep_batch(
    py: Python<'_>,
    spec: SpecArg,
    indices: Vec<usize>,
    threads: Option<usize>,
) -> PyResult<Vec<(String, RowCells)>> {
    let spec = parse_spec(py, &spec)?;
    let runs = distinct_runs(&spec);
    if let Some(i) = indices.iter().find(|&&i| i >= runs.len()) {
        return Err(errors::usage(
            py,
            &format!("bondcell sweep: run {i} of a sweep of {} runs", runs.len()),
        ));
    }
    Ok(py.detach(move || {
        let jobs: Vec<Job> = indices.iter().map(|&i| runs[i].job.clone()).collect();
        let keep = spec.keep.as_deref();
        run_jobs(&jobs, threads)
            .iter()
            .zip(&indices)
            .map(|(result, &i)| {
                let mut cells: RowCells = result_row(result, keep).into_iter().collect();
                cells.sort();
                (runs[i].id.clone(), cells)
            })
            .collect()
    }))
}

/// The table of a sweep from the rows of its batches, as `bondcell sweep`
/// assembles it: the same runs and results give the same table, in
/// whatever order and wherever they ran.
#[pyfunction]
pub fn sweep_assemble(
    py: Python<'_>,
    spec: SpecArg,
    rows: Vec<(String, RowCells)>,
) -> PyResult<TableColumns> {
    let spec = parse_spec(py, &spec)?;
    let runs = distinct_runs(&spec);
    let done: HashMap<String, Row> = rows
        .into_iter()
        .map(|(id, cells)| (id, cells.into_iter().collect::<Row>()))
        .collect();
    let table = assemble(&spec, &runs, &done, &[]);
    table_columns(py, &table)
}
