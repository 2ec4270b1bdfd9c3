//! A model file integrated over time: the path of `bondcell simulate`,
//! from a loaded model to its trace and JSON summary.

use std::path::PathBuf;
use std::sync::Arc;

use bondcell_equations::EquationSystem;
use bondcell_graph::ElementKind;
use bondcell_lang::Model;
use bondcell_sim::{choose_method, CompiledPlant, Controller, Method, Plant, Simulation, Trace};
use serde_json::{json, Value};

use crate::error::{JobError, Located};

/// Where a model's text comes from.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum ModelSource {
    /// A `.bg` file.
    File(PathBuf),
    /// A text, with the name its diagnostics show.
    Text {
        /// The name diagnostics print before `:line:col`.
        name: String,
        /// The model text.
        text: String,
    },
}

impl ModelSource {
    /// The name diagnostics and summaries show: the path, or the name.
    pub fn name(&self) -> String {
        match self {
            ModelSource::File(p) => p.display().to_string(),
            ModelSource::Text { name, .. } => name.clone(),
        }
    }
}

/// The integrators, as `--solver` names them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Solver {
    /// Dormand-Prince unless the model is stiff at the start, then the
    /// stiff solver.
    #[default]
    Auto,
    /// Classical Runge-Kutta of order 4 with a fixed step.
    Rk4,
    /// Dormand-Prince 5(4), adaptive.
    Dopri5,
    /// The linearly implicit stiff solver, adaptive.
    Stiff,
}

impl std::str::FromStr for Solver {
    type Err = JobError;

    fn from_str(s: &str) -> Result<Solver, JobError> {
        match s {
            "auto" => Ok(Solver::Auto),
            "rk4" => Ok(Solver::Rk4),
            "dopri5" => Ok(Solver::Dopri5),
            "stiff" => Ok(Solver::Stiff),
            _ => Err(JobError::setting(format!(
                "solver `{s}`: not one of auto, rk4, dopri5, stiff"
            ))),
        }
    }
}

/// One run of a model file, as `bondcell simulate FILE --t-end T` with
/// its flags: every number in SI, as the model's parameters take them.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelJob {
    /// The model.
    pub model: ModelSource,
    /// End time (s).
    pub t_end: f64,
    /// Parameter values instead of the model's (`--set NAME=VALUE`), in
    /// order: a later one for the same name wins.
    pub params: Vec<(String, f64)>,
    /// Constant input values (`--input NAME=VALUE`); inputs are 0
    /// otherwise.
    pub inputs: Vec<(String, f64)>,
    /// Initial states (`--init NAME=VALUE`), after the model's `init`.
    pub init: Vec<(String, f64)>,
    /// Variables to record (default: every bond and signal).
    pub outputs: Option<Vec<String>>,
    /// The integrator.
    pub solver: Solver,
    /// Relative tolerance of the adaptive solvers (default 1e-6).
    pub rtol: Option<f64>,
    /// Absolute tolerance of the adaptive solvers (default 1e-9).
    pub atol: Option<f64>,
    /// Step of rk4 (s; default t_end/10000).
    pub step: Option<f64>,
    /// Output interval (s; default t_end/500).
    pub dt_out: Option<f64>,
}

impl ModelJob {
    /// A run of `model` to `t_end` with the model's own parameters.
    pub fn new(model: ModelSource, t_end: f64) -> ModelJob {
        ModelJob {
            model,
            t_end,
            params: Vec::new(),
            inputs: Vec::new(),
            init: Vec::new(),
            outputs: None,
            solver: Solver::Auto,
            rtol: None,
            atol: None,
            step: None,
            dt_out: None,
        }
    }
}

/// A model read and its state equations derived: what every run of the
/// model shares.
#[derive(Debug)]
pub struct LoadedModel {
    /// The model as read (graph, units, initial states, warnings).
    pub model: Model,
    /// Its state equations.
    pub system: EquationSystem,
}

/// Read a model and derive its equations. Diagnostics come back located
/// and rendered; a graph without state equations with its reason.
pub fn load_model(source: &ModelSource) -> Result<LoadedModel, JobError> {
    let (name, text) = match source {
        ModelSource::File(path) => {
            let bytes = std::fs::read(path).map_err(|e| JobError::Io {
                path: path.display().to_string(),
                reason: e.to_string(),
            })?;
            (path.display().to_string(), bytes)
        }
        ModelSource::Text { name, text } => (name.clone(), text.clone().into_bytes()),
    };
    let model = bondcell_lang::load_bytes(&name, &text).map_err(|diagnostics| {
        let file = bondcell_lang::SourceFile::from_bytes(name.clone(), &text);
        let problems = diagnostics
            .iter()
            .filter(|d| d.is_error())
            .map(|d| {
                let (line, column) = d
                    .span
                    .map(|s| {
                        let p = file.position(s.start);
                        (p.line, p.column)
                    })
                    .unwrap_or((0, 0));
                Located {
                    file: name.clone(),
                    line,
                    column,
                    message: d.message.clone(),
                }
            })
            .collect();
        JobError::Model {
            problems,
            rendered: bondcell_lang::render_all(&file, &diagnostics),
        }
    })?;
    let causality = bondcell_causality::assign(&model.graph);
    let system = bondcell_equations::derive_with(&model.graph, &causality).map_err(|e| {
        JobError::NoEquations {
            model: name.clone(),
            reason: e.to_string(),
        }
    })?;
    Ok(LoadedModel { model, system })
}

/// The integrator a job asks for, refusing settings that do not apply to
/// it; `None` for auto (chosen from the model at the start), with the
/// tolerances.
pub fn resolve_solver(job: &ModelJob) -> Result<(Option<Method>, f64, f64), JobError> {
    if !(job.t_end.is_finite() && job.t_end > 0.0) {
        return Err(JobError::setting(
            "--t-end must be a positive number of seconds",
        ));
    }
    let refuse = |flag: &str, why: &str| JobError::setting(format!("{flag} does not apply: {why}"));
    if job.solver != Solver::Rk4 && job.step.is_some() {
        return Err(refuse(
            "--step",
            "only --solver rk4 takes a fixed step (the other solvers choose theirs from --rtol and --atol)",
        ));
    }
    if job.solver == Solver::Rk4 {
        if let Some(flag) = [("--rtol", job.rtol), ("--atol", job.atol)]
            .iter()
            .find_map(|(f, v)| v.map(|_| *f))
        {
            return Err(refuse(
                flag,
                "--solver rk4 takes a fixed step (--step) and controls no error",
            ));
        }
    }
    let positive = |flag: &str, v: Option<f64>, default: f64| match v {
        None => Ok(default),
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        Some(x) => Err(JobError::setting(format!(
            "{flag} {x}: must be a positive number"
        ))),
    };
    let rtol = positive("--rtol", job.rtol, 1e-6)?;
    let atol = positive("--atol", job.atol, 1e-9)?;
    let method = match job.solver {
        Solver::Rk4 => Some(Method::Rk4 {
            h: positive("--step", job.step, job.t_end / 10_000.0)?,
        }),
        Solver::Dopri5 => Some(Method::dopri5(rtol, atol)),
        Solver::Stiff => Some(Method::stiff(rtol, atol)),
        Solver::Auto => None,
    };
    Ok((method, rtol, atol))
}

/// The variables a run records: every bond's effort and flow and every
/// signal, or the list given, each once, states left out (they are the
/// first columns in any case).
fn recorded(sys: &EquationSystem, outputs: Option<&[String]>) -> Vec<String> {
    let Some(list) = outputs else {
        let mut v = Vec::new();
        for name in &sys.bond_names {
            v.push(format!("{name}.e"));
            v.push(format!("{name}.f"));
        }
        v.extend(
            sys.signals
                .iter()
                .map(|(s, _)| s)
                .chain(sys.sampled.iter().map(|x| &x.symbol))
                .map(|s| sys.pool().symbol_name(*s).to_string()),
        );
        return v;
    };
    let mut out: Vec<String> = Vec::new();
    for name in list.iter().map(|s| s.trim()).filter(|s| !s.is_empty()) {
        if !out.iter().any(|n| n == name) && sys.state_index(name).is_none() {
            out.push(name.to_string());
        }
    }
    out
}

/// Compile a model with a job's parameters and outputs: what the runs of
/// one parameter set share. Parameter values the laws cannot take (a
/// negative mass) are refused with the element and the parameter.
pub fn compile(loaded: &LoadedModel, job: &ModelJob) -> Result<CompiledPlant, JobError> {
    let sys = &loaded.system;
    let given: Vec<(&str, f64)> = job.params.iter().map(|(n, v)| (n.as_str(), *v)).collect();
    if let Some((n, v)) = given.iter().find(|(_, v)| !v.is_finite()) {
        return Err(JobError::setting(format!(
            "parameter `{n}` = {v}: the value must be finite"
        )));
    }
    sys.check_parameters(&given)
        .map_err(|e| JobError::setting(format!("{}: {e}", job.model.name())))?;
    let mut builder = Plant::builder(sys);
    for (n, v) in &job.params {
        builder = builder.set(n, *v);
    }
    let outputs = recorded(sys, job.outputs.as_deref());
    let refs: Vec<&str> = outputs.iter().map(String::as_str).collect();
    builder
        .outputs(&refs)
        .compile()
        .map_err(|e| JobError::setting(e.to_string()))
}

/// A model run done: its trace and how the integrator went.
#[derive(Clone, Debug)]
pub struct ModelRun {
    /// Time, states, outputs, inputs.
    pub trace: Trace,
    /// The integrator used (auto resolved).
    pub method: Method,
    /// The output interval used (s).
    pub dt_out: f64,
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// State events located.
    pub events: u64,
    /// Evaluations of the rates.
    pub rate_evaluations: u64,
}

/// Run a job on a compilation of its model (from [`compile`] with the
/// same job's parameters and outputs), with `controllers` beside the
/// model's own sampled signals (the command line's input table).
pub fn simulate(
    loaded: &LoadedModel,
    compiled: Arc<CompiledPlant>,
    job: &ModelJob,
    controllers: &mut [&mut dyn Controller],
) -> Result<ModelRun, JobError> {
    let (chosen, rtol, atol) = resolve_solver(job)?;
    let mut plant = Plant::from_compiled(compiled);
    set_inputs(&mut plant, &job.inputs)?;
    let x0 = initial_state(&loaded.model, &plant, &job.init)?;
    let method = match chosen {
        Some(m) => m,
        None => {
            choose_method(&mut plant, 0.0, &x0, job.t_end, rtol, atol)
                .map_err(|e| JobError::Run(e.to_string()))?
                .0
        }
    };
    let dt_out = job.dt_out.unwrap_or(job.t_end / 500.0);
    // Refused before the run when it cannot finish (too short, too late,
    // too many rows or steps), with the reason.
    let columns =
        1 + plant.state_names().len() + plant.output_names().len() + plant.input_names().len();
    bondcell_sim::check_run(0.0, job.t_end, dt_out, columns, &method)
        .map_err(|e| JobError::setting(e.to_string()))?;
    let mut sim =
        Simulation::new(plant, method, 0.0, &x0).map_err(|e| JobError::setting(e.to_string()))?;
    let trace = sim
        .run(job.t_end, dt_out, controllers)
        .map_err(|e| JobError::Run(e.to_string()))?;
    let stats = sim.stats();
    Ok(ModelRun {
        trace,
        method,
        dt_out,
        steps: stats.accepted,
        rejected: stats.rejected,
        events: sim.events(),
        rate_evaluations: sim.plant().evaluations,
    })
}

/// Inputs: zero unless given.
fn set_inputs(plant: &mut Plant, given: &[(String, f64)]) -> Result<(), JobError> {
    let mut u = vec![0.0; plant.input_names().len()];
    for (n, v) in given {
        let i = plant.input_index(n).ok_or_else(|| {
            JobError::setting(format!(
                "the model has no input `{n}` (inputs: {})",
                plant.input_names().join(", ")
            ))
        })?;
        u[i] = *v;
    }
    plant
        .set_inputs(&u)
        .map_err(|e| JobError::setting(e.to_string()))
}

/// The initial states: the model's `init`, then the job's.
fn initial_state(
    model: &Model,
    plant: &Plant,
    init: &[(String, f64)],
) -> Result<Vec<f64>, JobError> {
    let mut x0 = plant.initial_state().to_vec();
    for s in &model.initial_states {
        let el = model.graph.element(s.element);
        let var = if el.kind == ElementKind::I { "p" } else { "q" };
        if let Some(i) = plant
            .state_names()
            .iter()
            .position(|n| *n == format!("{}.{var}", el.name))
        {
            x0[i] = s.value;
        }
    }
    for (n, v) in init {
        let i = plant
            .state_names()
            .iter()
            .position(|s| s == n)
            .ok_or_else(|| {
                JobError::setting(format!(
                    "no state `{n}` (states: {})",
                    plant.state_names().join(", ")
                ))
            })?;
        x0[i] = *v;
    }
    Ok(x0)
}

/// The summary of `bondcell simulate --json` (its `out` is null: a job
/// writes no file).
pub fn model_json(loaded: &LoadedModel, job: &ModelJob, run: &ModelRun) -> Value {
    let model = &loaded.model;
    let trace = &run.trace;
    let units = model.variable_units();
    let columns: Vec<_> = std::iter::once(json!({"name": "t", "unit": "s"}))
        .chain(trace.names.iter().map(|n| {
            // A variable's unit from the domains the model's units tell,
            // a signal's or input's as declared; null where the model
            // does not say.
            let unit = units.get(n.as_str()).copied().or_else(|| model.unit(n));
            json!({"name": n, "unit": unit})
        }))
        .collect();
    let last = trace.rows.last().cloned().unwrap_or_default();
    let final_values: serde_json::Map<String, Value> = trace
        .names
        .iter()
        .cloned()
        .zip(last.into_iter().map(|v| json!(v)))
        .collect();
    json!({
        "model": job.model.name(),
        "t_end": job.t_end,
        "dt_out": run.dt_out,
        "solver": run.method.name(),
        "steps": run.steps,
        "rejected": run.rejected,
        "events": run.events,
        "rate_evaluations": run.rate_evaluations,
        "samples": trace.time.len(),
        "columns": columns,
        "final": final_values,
        "out": Value::Null,
    })
}
