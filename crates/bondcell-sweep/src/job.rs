//! A job: one run of a model, a vehicle on the road or a vehicle on the
//! test cell, as the command line's `simulate`, `vehicle` and `cell` do it.

use std::path::PathBuf;
use std::sync::Arc;

use bondcell_spec::{CellSpec, VehicleSpec};
use bondcell_vehicle::VehicleModel;

use crate::cycle::CycleRef;
use crate::error::JobError;
use crate::model_run::{self, ModelJob};
use crate::path::PathChoice;
use crate::runs;
use crate::shared::Shared;
use crate::summary::Summary;

/// The record interval of vehicle and cell runs unless given (s), as the
/// command line's `--dt-out`.
pub const DEFAULT_DT_OUT: f64 = 0.1;

/// A vehicle on the road over a cycle, as `bondcell vehicle`.
#[derive(Clone, Debug, PartialEq)]
pub struct VehicleJob {
    /// The vehicle file (`None`: the paper's HEV, vehicles/paper_hev.toml).
    pub vehicle: Option<PathBuf>,
    /// Overrides, `PATH=VALUE` with a unit where the value has one
    /// (`road_load.a=24.153 lbf`), in order, as `--set`.
    pub set: Vec<String>,
    /// The cycle.
    pub cycle: CycleRef,
    /// Record interval (s).
    pub dt_out: f64,
    /// Iterate a hybrid's start charge until the run ends where it began
    /// (`--balance-soc`).
    pub balance_soc: bool,
    /// Solver and backend (`--solver`, `--step`, `--backend`,
    /// `--check-accuracy`).
    pub path: PathChoice,
}

impl VehicleJob {
    /// The vehicle of `file` (the paper's HEV when `None`) over `cycle`.
    pub fn new(vehicle: Option<PathBuf>, cycle: CycleRef) -> VehicleJob {
        VehicleJob {
            vehicle,
            set: Vec::new(),
            cycle,
            dt_out: DEFAULT_DT_OUT,
            balance_soc: false,
            path: PathChoice::default(),
        }
    }
}

/// A vehicle's powertrain on the test cell, against the same vehicle on
/// the road, as `bondcell cell`.
#[derive(Clone, Debug, PartialEq)]
pub struct CellJob {
    /// The vehicle file (`None`: the paper's HEV).
    pub vehicle: Option<PathBuf>,
    /// The cell file (`None`: the paper's cell, cells/paper_cell.toml).
    pub cell: Option<PathBuf>,
    /// Overrides as `--set`: a path under `cell.` goes to the cell file,
    /// any other to the vehicle file.
    pub set: Vec<String>,
    /// The cycle.
    pub cycle: CycleRef,
    /// Record interval (s).
    pub dt_out: f64,
    /// Solver and backend of the road and the cell run.
    pub path: PathChoice,
}

impl CellJob {
    /// The vehicle and cell of these files (the paper's when `None`) over
    /// `cycle`.
    pub fn new(vehicle: Option<PathBuf>, cell: Option<PathBuf>, cycle: CycleRef) -> CellJob {
        CellJob {
            vehicle,
            cell,
            set: Vec::new(),
            cycle,
            dt_out: DEFAULT_DT_OUT,
            path: PathChoice::default(),
        }
    }
}

/// One run.
#[derive(Clone, Debug, PartialEq)]
pub enum Job {
    /// A model file integrated over time.
    Model(ModelJob),
    /// A vehicle on the road.
    Vehicle(VehicleJob),
    /// A powertrain on the test cell.
    Cell(CellJob),
}

/// Run one job: its summary, the figures `--json` prints for the same
/// run on the command line, bit for bit.
pub fn run_job(job: &Job) -> Result<Summary, JobError> {
    Shared::default().run(job)
}

/// Split overrides between the vehicle and the cell file: `cell.` paths
/// go to the cell.
pub fn split_overrides(set: &[String]) -> (Vec<&str>, Vec<&str>) {
    set.iter()
        .map(String::as_str)
        .partition(|s| !s.trim_start().starts_with("cell."))
}

/// The vehicle of a job's file with its overrides.
pub fn load_vehicle(file: Option<&std::path::Path>, set: &[&str]) -> Result<VehicleSpec, JobError> {
    match file {
        Some(p) => bondcell_spec::load_vehicle(p, set),
        None => bondcell_spec::load_vehicle_text(
            "vehicles/paper_hev.toml",
            bondcell_spec::PAPER_HEV,
            set,
        ),
    }
    .map(|l| l.spec)
    .map_err(JobError::Spec)
}

/// The cell of a job's file with its overrides.
pub fn load_cell(file: Option<&std::path::Path>, set: &[&str]) -> Result<CellSpec, JobError> {
    match file {
        Some(p) => bondcell_spec::load_cell(p, set),
        None => {
            bondcell_spec::load_cell_text("cells/paper_cell.toml", bondcell_spec::PAPER_CELL, set)
        }
    }
    .map(|l| l.spec)
    .map_err(JobError::Spec)
}

/// The vehicle of a road job, checked: no cell parameter among its
/// overrides, and `balance_soc` only for a hybrid with a fuel model.
pub(crate) fn road_vehicle(job: &VehicleJob) -> Result<VehicleSpec, JobError> {
    let (vset, cset) = split_overrides(&job.set);
    if let Some(c) = cset.first() {
        return Err(JobError::setting(format!(
            "`{c}` is a test cell's parameter; a vehicle job runs on the road (make it a cell job)"
        )));
    }
    let vehicle = load_vehicle(job.vehicle.as_deref(), &vset)?;
    if job.balance_soc && (vehicle.battery.is_none() || vehicle.engine.fuel.is_none()) {
        return Err(JobError::setting(
            "--balance-soc balances a hybrid's battery against its fuel; this vehicle has no battery or no fuel model",
        ));
    }
    Ok(vehicle)
}

/// Run a road job on a compiled vehicle model (of [`road_vehicle`]).
pub(crate) fn run_vehicle(job: &VehicleJob, model: &VehicleModel) -> Result<Summary, JobError> {
    let cycle = job.cycle.load()?;
    let run = runs::drive_road(model, &cycle, job.dt_out, job.balance_soc, &job.path)?;
    Ok(Summary::new(run.summary()))
}

/// Run a cell job, its stability warning from `shared`.
pub(crate) fn run_cell(job: &CellJob, shared: &Shared) -> Result<Summary, JobError> {
    let (vset, cset) = split_overrides(&job.set);
    let vehicle = load_vehicle(job.vehicle.as_deref(), &vset)?;
    let cell = load_cell(job.cell.as_deref(), &cset)?;
    let cycle = job.cycle.load()?;
    let drive = runs::drive_cell(&vehicle, &cell, &cycle, job.dt_out, &job.path)?;
    let warning = shared.stability_warning(&cell);
    Ok(Summary::new(drive.summary(&cell, warning)))
}

/// Run a model job on shared compilations.
pub(crate) fn run_model(job: &ModelJob, shared: &Shared) -> Result<Summary, JobError> {
    // The settings first: a job with a bad tolerance is refused before
    // its model is read, as on the command line.
    model_run::resolve_solver(job)?;
    let loaded = shared.model(&job.model)?;
    let compiled = shared.plant(&loaded, job)?;
    let run = model_run::simulate(&loaded, Arc::clone(&compiled), job, &mut [])?;
    Ok(Summary::new(model_run::model_json(&loaded, job, &run)))
}
