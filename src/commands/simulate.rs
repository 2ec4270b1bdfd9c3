//! `bondcell simulate`: integrate a model file and write its results.

use std::path::{Path, PathBuf};

use std::sync::Arc;

use bondcell_sim::Plant;
use bondcell_sweep::model_run::{self, LoadedModel};
use bondcell_sweep::{JobError, ModelJob, ModelSource, Solver};
use serde_json::json;

use crate::exit::{Failure, Outcome, Status};
use crate::model_file;
use crate::output::OutputSet;

/// The integrators, as `--solver` takes them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SolverFlag {
    /// dopri5 unless the model is stiff, then stiff (decided from the
    /// Jacobian's eigenvalues at the start).
    Auto,
    /// Classical Runge-Kutta of order 4 with a fixed step (--step).
    Rk4,
    /// Dormand-Prince 5(4), adaptive, error-controlled (--rtol, --atol).
    Dopri5,
    /// An implicit method for stiff models, adaptive (--rtol, --atol).
    Stiff,
}

/// Flags of `simulate`.
#[derive(Clone, Debug, clap::Args)]
pub struct Options {
    /// The model file (.bg).
    pub file: PathBuf,
    /// End time in seconds.
    #[arg(long)]
    pub t_end: f64,
    /// Output interval in seconds (default t_end/500).
    #[arg(long)]
    pub dt_out: Option<f64>,
    /// Parameter values.
    #[command(flatten)]
    pub parameters: crate::commands::ParameterArgs,
    /// Constant input value, NAME=VALUE (repeatable; inputs are 0 otherwise).
    #[arg(long)]
    pub input: Vec<String>,
    /// Inputs over time from a CSV file: a `t` column (s, from 0, evenly
    /// spaced) and one column per input, each value held until the next
    /// row (zero-order hold) and the last one to the end.
    #[arg(long, value_name = "FILE.csv")]
    pub inputs: Option<PathBuf>,
    /// Initial state, NAME=VALUE (e.g. K1.q=0.1; repeatable).
    #[arg(long)]
    pub init: Vec<String>,
    /// The integrator.
    #[arg(long, value_enum, default_value_t = SolverFlag::Auto)]
    pub solver: SolverFlag,
    /// Relative tolerance of the adaptive solvers (default 1e-6).
    #[arg(long)]
    pub rtol: Option<f64>,
    /// Absolute tolerance of the adaptive solvers (default 1e-9).
    #[arg(long)]
    pub atol: Option<f64>,
    /// Step of --solver rk4 in seconds (default t_end/10000).
    #[arg(long)]
    pub step: Option<f64>,
    /// Variables to record, comma separated, each once (default: every
    /// bond and signal).
    #[arg(long)]
    pub outputs: Option<String>,
    /// CSV file to write.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// JSON summary on standard output.
    #[arg(long)]
    pub json: bool,
}

impl From<SolverFlag> for Solver {
    fn from(s: SolverFlag) -> Solver {
        match s {
            SolverFlag::Auto => Solver::Auto,
            SolverFlag::Rk4 => Solver::Rk4,
            SolverFlag::Dopri5 => Solver::Dopri5,
            SolverFlag::Stiff => Solver::Stiff,
        }
    }
}

/// `--outputs a,b,a`: the names, empty ones dropped (the run keeps each
/// once).
fn output_list(list: &str) -> Vec<String> {
    list.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(String::from)
        .collect()
}

/// A job's refusal as the command's: a setting that does not fit is a
/// usage error (exit 2), a run that fails a model problem (exit 1).
fn failure(e: JobError) -> Failure {
    match e {
        JobError::Run(why) => Failure::model(format!("bondcell simulate: the run failed: {why}")),
        e => Failure::usage(format!("bondcell simulate: {e}")),
    }
}

/// The flags as a job (the settings parsed, the model not yet read).
fn job(o: &Options) -> Result<ModelJob, Failure> {
    let mut job = ModelJob::new(ModelSource::File(o.file.clone()), o.t_end);
    job.solver = o.solver.into();
    job.rtol = o.rtol;
    job.atol = o.atol;
    job.step = o.step;
    job.dt_out = o.dt_out;
    // Refused before the model is read.
    model_run::resolve_solver(&job).map_err(failure)?;
    job.params = model_file::settings(&o.parameters.set, "set")?;
    job.inputs = model_file::settings(&o.input, "input")?;
    job.init = model_file::settings(&o.init, "init")?;
    job.outputs = o.outputs.as_deref().map(output_list);
    Ok(job)
}

/// Run `simulate`: the path of a model job (`bondcell_sweep`), with the
/// command line's diagnostics, input table and outputs.
pub fn run(o: &Options) -> Outcome {
    let job = job(o)?;
    let model = model_file::load(&o.file)?;
    let system = model_file::derive(&model)?;
    let loaded = LoadedModel { model, system };
    let compiled = Arc::new(model_run::compile(&loaded, &job).map_err(failure)?);
    let mut table = match &o.inputs {
        Some(path) => Some(InputTable::load(
            path,
            Plant::from_compiled(Arc::clone(&compiled)).input_names(),
        )?),
        None => None,
    };
    let run = match table.as_mut() {
        Some(t) => model_run::simulate(&loaded, compiled, &job, &mut [t]),
        None => model_run::simulate(&loaded, compiled, &job, &mut []),
    }
    .map_err(failure)?;
    let trace = &run.trace;
    if let Some(path) = &o.out {
        let mut set = OutputSet::new();
        set.add(path, trace.to_csv());
        set.commit("bondcell simulate")?;
    }
    if o.json {
        let mut summary = model_run::model_json(&loaded, &job, &run);
        if let Some(out) = &o.out {
            summary["out"] = json!(out.display().to_string());
        }
        println!(
            "{}",
            serde_json::to_string_pretty(&summary).unwrap_or_default()
        );
    } else if o.out.is_none() {
        print!("{}", trace.to_csv());
    } else {
        eprintln!(
            "{}: {} samples to {} ({} solver, {} steps)",
            o.file.display(),
            trace.time.len(),
            o.out
                .as_deref()
                .map(Path::display)
                .map(|d| d.to_string())
                .unwrap_or_default(),
            run.method.name(),
            run.steps
        );
    }
    Ok(Status::Ok)
}

/// Inputs over time read from a CSV file (or given as columns), held from
/// each row to the next: a sampled controller at the file's spacing.
pub struct InputTable {
    period: f64,
    /// (input index, values by row).
    columns: Vec<(usize, Vec<f64>)>,
}

impl InputTable {
    /// Read `path`: a `t` column from 0, evenly spaced, and columns named
    /// after inputs of the model; every value finite.
    pub fn load(path: &Path, inputs: &[String]) -> Result<InputTable, Failure> {
        let place = path.display().to_string();
        let table = bondcell_plot::read_csv_file(path)
            .map_err(|e| Failure::usage(format!("bondcell simulate: {place}: {e}")))?;
        let t = table.column("t").unwrap_or_default().to_vec();
        let columns: Vec<(String, Vec<f64>)> = table
            .names()
            .iter()
            .skip(1)
            .map(|n| (n.to_string(), table.column(n).unwrap_or_default().to_vec()))
            .collect();
        InputTable::from_columns(&place, &t, &columns, inputs)
    }

    /// The same from columns (the Python package's `inputs`): `t` from 0,
    /// evenly spaced, and columns named after inputs of the model, every
    /// value finite; `place` names them in messages, whose line numbers
    /// are those of a CSV file with a header row.
    pub fn from_columns(
        place: &str,
        t: &[f64],
        given: &[(String, Vec<f64>)],
        inputs: &[String],
    ) -> Result<InputTable, Failure> {
        let bad = |m: String| Failure::usage(format!("bondcell simulate: {place}: {m}"));
        if t.len() < 2 {
            return Err(bad("needs at least two rows of inputs".into()));
        }
        if t[0] != 0.0 {
            return Err(bad(format!(
                "the first row is at t = {} s: inputs start at t = 0",
                t[0]
            )));
        }
        let period = t[1] - t[0];
        for (k, w) in t.windows(2).enumerate() {
            let dt = w[1] - w[0];
            if !(dt > 0.0 && (dt - period).abs() <= 1e-9 * period.max(w[1].abs())) {
                return Err(bad(format!(
                    "line {}: t = {} s breaks the even spacing of {period} s (resample the file)",
                    k + 3,
                    w[1]
                )));
            }
        }
        let mut columns = Vec::new();
        for (name, values) in given {
            let Some(index) = inputs.iter().position(|n| n == name) else {
                return Err(bad(format!(
                    "column `{name}` is not an input of the model (inputs: {})",
                    if inputs.is_empty() {
                        "none".to_string()
                    } else {
                        inputs.join(", ")
                    }
                )));
            };
            if values.len() != t.len() {
                return Err(bad(format!(
                    "column `{name}` has {} values for {} times",
                    values.len(),
                    t.len()
                )));
            }
            if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                return Err(bad(format!(
                    "line {}, column `{name}`: not a finite number",
                    k + 2
                )));
            }
            columns.push((index, values.clone()));
        }
        if columns.is_empty() {
            return Err(bad("no input column besides `t`".into()));
        }
        Ok(InputTable { period, columns })
    }
}

impl bondcell_sim::Controller for InputTable {
    fn period(&self) -> f64 {
        self.period
    }

    fn update(&mut self, t: f64, _y: &[f64], u: &mut [f64]) {
        for (index, values) in &self.columns {
            let k = ((t / self.period).round() as usize).min(values.len() - 1);
            u[*index] = values[k];
        }
    }
}
