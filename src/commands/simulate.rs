//! `bondcell simulate`: integrate a model file and write its results.

use std::path::{Path, PathBuf};

use bondcell_graph::ElementKind;
use bondcell_sim::{choose_method, Method, Plant, Simulation};
use serde_json::json;

use crate::exit::{Failure, Outcome, Status};
use crate::model_file;

/// Settings of a `simulate` run.
#[derive(Clone, Debug)]
pub struct Options {
    /// The model file.
    pub file: PathBuf,
    /// End time (s).
    pub t_end: f64,
    /// Output interval (s).
    pub dt_out: Option<f64>,
    /// Parameter values.
    pub set: Vec<String>,
    /// Constant input values.
    pub input: Vec<String>,
    /// Initial states.
    pub init: Vec<String>,
    /// auto, rk4, dopri5 or stiff.
    pub solver: String,
    /// Tolerances.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// RK4 step.
    pub step: Option<f64>,
    /// Variables to record (default: every bond and signal).
    pub outputs: Option<String>,
    /// CSV file.
    pub out: Option<PathBuf>,
    /// JSON summary on standard output.
    pub json: bool,
}

/// Run `simulate`.
pub fn run(o: &Options) -> Outcome {
    if !(o.t_end.is_finite() && o.t_end > 0.0) {
        return Err(Failure::usage(
            "bondcell simulate: --t-end must be a positive number of seconds",
        ));
    }
    let model = model_file::load(&o.file)?;
    let sys = bondcell_equations::derive(&model.graph)
        .map_err(|e| Failure::model(format!("{}: no state equations: {e}", o.file.display())))?;
    let overrides = model_file::settings(&o.set, "set")?;
    let inputs = model_file::settings(&o.input, "input")?;
    let inits = model_file::settings(&o.init, "init")?;

    let default_outputs: Vec<String> = {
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
        v
    };
    let outputs: Vec<String> = match &o.outputs {
        Some(list) => list
            .split(',')
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect(),
        None => default_outputs,
    };
    let mut builder = Plant::builder(&sys);
    for (n, v) in &overrides {
        builder = builder.set(n, *v);
    }
    let refs: Vec<&str> = outputs.iter().map(String::as_str).collect();
    let mut plant = builder
        .outputs(&refs)
        .build()
        .map_err(|e| Failure::usage(format!("bondcell simulate: {e}")))?;

    // Inputs: zero unless given.
    let mut u = vec![0.0; plant.input_names().len()];
    for (n, v) in &inputs {
        let i = plant.input_index(n).ok_or_else(|| {
            Failure::usage(format!(
                "bondcell simulate: the model has no input `{n}` (inputs: {})",
                plant.input_names().join(", ")
            ))
        })?;
        u[i] = *v;
    }
    plant
        .set_inputs(&u)
        .map_err(|e| Failure::usage(e.to_string()))?;

    // Initial states: the model's `init`, then `--init`.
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
    for (n, v) in &inits {
        let i = plant
            .state_names()
            .iter()
            .position(|s| s == n)
            .ok_or_else(|| {
                Failure::usage(format!(
                    "bondcell simulate: no state `{n}` (states: {})",
                    plant.state_names().join(", ")
                ))
            })?;
        x0[i] = *v;
    }

    let method = match o.solver.as_str() {
        "rk4" => Method::Rk4 {
            h: o.step.unwrap_or(o.t_end / 10_000.0),
        },
        "dopri5" => Method::dopri5(o.rtol, o.atol),
        "stiff" => Method::stiff(o.rtol, o.atol),
        "auto" => {
            choose_method(&mut plant, 0.0, &x0, o.t_end, o.rtol, o.atol)
                .map_err(|e| Failure::model(e.to_string()))?
                .0
        }
        other => {
            return Err(Failure::usage(format!(
                "bondcell simulate: unknown solver `{other}` (auto, rk4, dopri5, stiff)"
            )))
        }
    };
    let dt_out = o.dt_out.unwrap_or(o.t_end / 500.0);
    let mut sim = Simulation::new(plant, method, 0.0, &x0)
        .map_err(|e| Failure::usage(format!("bondcell simulate: {e}")))?;
    let trace = sim
        .run(o.t_end, dt_out, &mut [])
        .map_err(|e| Failure::model(format!("bondcell simulate: the run failed: {e}")))?;
    if let Some(path) = &o.out {
        trace
            .write_csv(path)
            .map_err(|e| Failure::usage(format!("bondcell simulate: {e}")))?;
    }
    let stats = sim.stats();
    if o.json {
        let columns: Vec<_> = std::iter::once(json!({"name": "t", "unit": "s"}))
            .chain(
                trace
                    .names
                    .iter()
                    .map(|n| json!({"name": n, "unit": model.unit(n).unwrap_or("SI")})),
            )
            .collect();
        let last = trace.rows.last().cloned().unwrap_or_default();
        let final_values: serde_json::Map<String, serde_json::Value> = trace
            .names
            .iter()
            .cloned()
            .zip(last.into_iter().map(|v| json!(v)))
            .collect();
        let summary = json!({
            "model": o.file.display().to_string(),
            "t_end": o.t_end,
            "dt_out": dt_out,
            "solver": method.name(),
            "steps": stats.accepted,
            "rejected": stats.rejected,
            "events": sim.events(),
            "rate_evaluations": sim.plant().evaluations,
            "samples": trace.time.len(),
            "columns": columns,
            "final": final_values,
            "out": o.out.as_ref().map(|p| p.display().to_string()),
        });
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
            method.name(),
            stats.accepted
        );
    }
    Ok(Status::Ok)
}
