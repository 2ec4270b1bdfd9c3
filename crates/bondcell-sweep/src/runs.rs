//! A vehicle on the road and a powertrain on the cell, run on the path a
//! [`PathChoice`] resolves to: the one way `bondcell vehicle`,
//! `bondcell cell`, the jobs of a sweep and the Python package run them.

use bondcell_cell::{run_compiled_on_cell, CellModel, CellOptions, CellRun};
use bondcell_cycles::DriveCycle;
use bondcell_sim::Method;
use bondcell_spec::{CellSpec, VehicleSpec};
use bondcell_vehicle::{
    initial_state, run_charge_balanced, RunOptions, SocBalance, VehicleModel, VehicleRun,
};
use serde_json::{json, Value};

use crate::error::JobError;
use crate::path::{self, PathChoice, RunPath};
use crate::summary;

/// How one run was integrated, and its estimated error when asked for.
#[derive(Clone, Debug, PartialEq)]
pub struct Ran {
    /// The path.
    pub path: RunPath,
    /// What evaluated the equations: native C, the JIT or the interpreter.
    pub evaluator: bondcell_sim::Evaluator,
    /// Max speed error (km/h) estimated against the refined run.
    pub estimated_error_kmh: Option<f64>,
}

impl Ran {
    /// As JSON: see [`path::path_json`].
    pub fn json(&self) -> Value {
        path::path_json(&self.path, self.evaluator, self.estimated_error_kmh)
    }

    /// In words: the path and why, and the estimated error when measured.
    pub fn lines(&self) -> Vec<String> {
        let mut l = vec![format!(
            "{} ({})",
            path::path_text(&self.path.method, self.evaluator),
            self.path.why
        )];
        if let Some(e) = self.estimated_error_kmh {
            l.push(format!(
                "estimated error: max speed {e:.2e} km/h (against {})",
                path::reference_text(&self.path.method)
            ));
        }
        l
    }
}

/// A vehicle's road run with its start-charge balance and its path.
#[derive(Clone, Debug)]
pub struct RoadRun {
    /// The run.
    pub run: VehicleRun,
    /// How the start charge was found, when balanced.
    pub balance: Option<SocBalance>,
    /// How it ran.
    pub ran: Ran,
}

impl RoadRun {
    /// The summary `bondcell vehicle --json` prints.
    pub fn summary(&self) -> Value {
        let mut s = summary::with_balance(summary::vehicle_json(&self.run.summary), self.balance);
        if let Value::Object(m) = &mut s {
            m.insert("path".into(), self.ran.json());
        }
        s
    }
}

fn run_failed(e: impl std::fmt::Display) -> JobError {
    JobError::Run(e.to_string())
}

/// A positive record interval, or the setting refused.
pub fn positive_dt_out(dt_out: f64) -> Result<f64, JobError> {
    if dt_out.is_finite() && dt_out > 0.0 {
        Ok(dt_out)
    } else {
        Err(JobError::setting(format!(
            "--dt-out must be a positive number of seconds, not {dt_out}"
        )))
    }
}

/// `vehicle` compiled for the backend `choice` asks for.
pub fn road_model(vehicle: &VehicleSpec, choice: &PathChoice) -> Result<VehicleModel, JobError> {
    VehicleModel::with_backend(vehicle, choice.backend()).map_err(run_failed)
}

/// The path of `model` over `cycle`.
pub fn road_path(
    model: &VehicleModel,
    cycle: &DriveCycle,
    choice: &PathChoice,
) -> Result<RunPath, JobError> {
    let v = model.vehicle();
    let mut plant = model.plant().clone();
    let x0 = initial_state(v, &plant, cycle.speed_at(0.0)).map_err(run_failed)?;
    Ok(choice.resolve(&mut plant, &x0, v.control.period, cycle.duration_s()))
}

/// Drive `cycle` on the road: the path `choice` resolves to, the start
/// charge balanced when asked (`balance_soc`), and a second, refined run
/// for the estimated error when `choice.check_accuracy`.
pub fn drive_road(
    model: &VehicleModel,
    cycle: &DriveCycle,
    dt_out: f64,
    balance_soc: bool,
    choice: &PathChoice,
) -> Result<RoadRun, JobError> {
    choice.validate()?;
    let dt_out = positive_dt_out(dt_out)?;
    if balance_soc {
        let v = model.vehicle();
        if v.battery.is_none() || v.engine.fuel.is_none() {
            return Err(JobError::setting(
                "--balance-soc balances a hybrid's battery against its fuel; this vehicle has no battery or no fuel model",
            ));
        }
    }
    let period = model.vehicle().control.period;
    let attempt = |method| {
        let options = RunOptions { dt_out, method };
        if balance_soc {
            run_charge_balanced(model, cycle, &options)
                .map(|(run, b)| (run, Some(b)))
                .map_err(run_failed)
        } else {
            model
                .run(cycle, &options)
                .map(|run| (run, None))
                .map_err(run_failed)
        }
    };
    let (path, (run, balance)) =
        with_fallback(road_path(model, cycle, choice)?, choice, period, attempt)?;
    let options = RunOptions {
        dt_out,
        method: path.method,
    };
    let estimated_error_kmh = if choice.check_accuracy {
        let fine = RunOptions {
            method: path::refined(&options.method),
            ..options
        };
        // The refined run starts where the run did (its balanced charge).
        let start = match &balance {
            Some(b) => model.with_initial_soc(b.start_soc),
            None => model.clone(),
        };
        let reference = start.run(cycle, &fine).map_err(run_failed)?;
        let d = path::max_speed_difference(&run.trace, &reference.trace);
        Some(path::estimated_error(&options.method, d))
    } else {
        None
    };
    Ok(RoadRun {
        run,
        balance,
        ran: Ran {
            path,
            evaluator: model.plant().evaluator(),
            estimated_error_kmh,
        },
    })
}

/// Run on `path`, or, when that fails and [`RunPath::fallback`] gives
/// another, on that one: the path that ran and what it gave.
fn with_fallback<T>(
    path: RunPath,
    choice: &PathChoice,
    period: f64,
    run: impl Fn(Method) -> Result<T, JobError>,
) -> Result<(RunPath, T), JobError> {
    match run(path.method) {
        Ok(t) => Ok((path, t)),
        Err(e) => match path.fallback(choice, period, &e) {
            Some(other) => run(other.method).map(|t| (other, t)),
            None => Err(e),
        },
    }
}

/// A powertrain's cell run with the paths of its two runs.
#[derive(Clone, Debug)]
pub struct CellDrive {
    /// The run (with the road run it is compared with).
    pub run: CellRun,
    /// How the road run ran.
    pub road: Ran,
    /// How the cell run ran.
    pub cell: Ran,
}

impl CellDrive {
    /// The summary `bondcell cell --json` prints, with the cell's
    /// stability warning (see [`summary::unstable_region`]).
    pub fn summary(&self, cell: &CellSpec, stability_warning: Option<String>) -> Value {
        let mut s = summary::cell_json_warned(&self.run, cell, stability_warning);
        if let Value::Object(m) = &mut s {
            m.insert(
                "path".into(),
                json!({"road": self.road.json(), "cell": self.cell.json()}),
            );
        }
        s
    }
}

/// `vehicle`'s powertrain on `cell` compiled for the backend `choice`
/// asks for, and the path of its run over `cycle` (the cell controller's
/// period the fastest).
pub fn cell_model_and_path(
    vehicle: &VehicleSpec,
    cell: &CellSpec,
    cycle: &DriveCycle,
    choice: &PathChoice,
) -> Result<(CellModel, RunPath), JobError> {
    let model = CellModel::new(vehicle, cell, choice.backend()).map_err(run_failed)?;
    let mut plant = model.plant().clone();
    let x0 = model.initial_state().to_vec();
    let period = cell.period().min(vehicle.control.period);
    let path = choice.resolve(&mut plant, &x0, period, cycle.duration_s());
    Ok((model, path))
}

/// `vehicle`'s powertrain on `cell` over `cycle`, against the same
/// vehicle on the road, both on the paths `choice` resolves to (the cell
/// controller's period the fastest of the cell run).
pub fn drive_cell(
    vehicle: &VehicleSpec,
    cell: &CellSpec,
    cycle: &DriveCycle,
    dt_out: f64,
    choice: &PathChoice,
) -> Result<CellDrive, JobError> {
    choice.validate()?;
    let dt_out = positive_dt_out(dt_out)?;
    let road_model = road_model(vehicle, choice)?;
    let road_path = road_path(&road_model, cycle, choice)?;
    let (model, cell_path) = cell_model_and_path(vehicle, cell, cycle, choice)?;
    let road_run = |method| {
        road_model
            .run(cycle, &RunOptions { dt_out, method })
            .map_err(run_failed)
    };
    let cell_run = |method, road| {
        let options = CellOptions {
            vehicle: RunOptions { dt_out, method },
        };
        run_compiled_on_cell(&model, cycle, &options, road).map_err(run_failed)
    };
    let (road_path, road) = with_fallback(road_path, choice, vehicle.control.period, road_run)?;
    let (cell_path, run) = with_fallback(
        cell_path,
        choice,
        cell.period().min(vehicle.control.period),
        |method| cell_run(method, road.clone()),
    )?;
    let go = |road: Method, on_cell: Method| cell_run(on_cell, road_run(road)?);
    let errors = if choice.check_accuracy {
        let reference = go(
            path::refined(&road_path.method),
            path::refined(&cell_path.method),
        )?;
        let error = |p: &RunPath, a, b| {
            Some(path::estimated_error(
                &p.method,
                path::max_speed_difference(a, b),
            ))
        };
        (
            error(&road_path, &run.road.trace, &reference.road.trace),
            error(&cell_path, &run.trace, &reference.trace),
        )
    } else {
        (None, None)
    };
    Ok(CellDrive {
        run,
        road: Ran {
            path: road_path,
            evaluator: road_model.plant().evaluator(),
            estimated_error_kmh: errors.0,
        },
        cell: Ran {
            path: cell_path,
            evaluator: model.plant().evaluator(),
            estimated_error_kmh: errors.1,
        },
    })
}
