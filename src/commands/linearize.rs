//! `bondcell linearize`: A, B, C, D and the modes at an operating point.

use std::path::Path;

use bondcell_sim::{eigenvalues, linearize, Plant};
use serde_json::json;

use crate::exit::{Failure, Outcome, Status};
use crate::model_file;

/// What to show.
#[derive(Clone, Debug)]
pub struct View {
    /// The sampled loop's period map instead of the continuous modes.
    pub sampled: bool,
    /// JSON instead of text.
    pub json: bool,
    /// The frequency response of one channel instead of the matrices.
    pub bode: Option<BodeFlags>,
}

/// The flags of `--bode` as given.
#[derive(Clone, Debug)]
pub struct BodeFlags {
    /// `--output Y`.
    pub output: Option<String>,
    /// `--out FILE.png`.
    pub out: Option<std::path::PathBuf>,
    /// `--from`, `--to` (rad/s).
    pub range: (Option<f64>, Option<f64>),
    /// `--points`.
    pub points: usize,
}

/// With `--bode`, the one `--input` written without `=VALUE` names the
/// channel's input; the others are operating-point values.
fn split_inputs(inputs: &[String], bode: bool) -> Result<(Vec<String>, Option<String>), Failure> {
    let (named, values): (Vec<&String>, Vec<&String>) =
        inputs.iter().partition(|s| !s.contains('='));
    if !bode {
        return Ok((inputs.to_vec(), None));
    }
    match named.as_slice() {
        [one] => Ok((values.into_iter().cloned().collect(), Some(one.to_string()))),
        [] => Err(Failure::usage(
            "bondcell linearize --bode: name the channel's input with --input U (an `input` of the model)",
        )),
        _ => Err(Failure::usage(format!(
            "bondcell linearize --bode: one channel at a time; --input names {} inputs without a value",
            named.len()
        ))),
    }
}

/// The request of `--bode`, its output checked against the model.
fn bode_request(
    flags: &BodeFlags,
    input: String,
    plant: &Plant,
) -> Result<(crate::commands::bode::BodeRequest, usize), Failure> {
    let output = flags.output.clone().ok_or_else(|| {
        Failure::usage("bondcell linearize --bode: name the channel's output with --output Y")
    })?;
    let u = plant.input_index(&input).ok_or_else(|| {
        Failure::usage(format!(
            "bondcell linearize --bode: no input `{input}` (inputs: {})",
            plant.input_names().join(", ")
        ))
    })?;
    Ok((
        crate::commands::bode::BodeRequest {
            input,
            output,
            out: flags.out.clone(),
            range: flags.range,
            points: flags.points,
        },
        u,
    ))
}

/// The plant of a linearisation: the model with its parameter values,
/// recording `outputs` (those of the model when empty).
pub fn plant(
    sys: &bondcell_equations::EquationSystem,
    set: &[(String, f64)],
    outputs: &[&str],
) -> Result<Plant, Failure> {
    let mut builder = Plant::builder(sys);
    if !outputs.is_empty() {
        builder = builder.outputs(outputs);
    }
    for (n, v) in set {
        builder = builder.set(n, *v);
    }
    builder
        .build()
        .map_err(|e| Failure::usage(format!("bondcell linearize: {e}")))
}

/// The operating point: states and inputs as given, the others at their
/// initial value and zero.
pub fn operating_point(
    plant: &Plant,
    states: &[(String, f64)],
    inputs: &[(String, f64)],
) -> Result<(Vec<f64>, Vec<f64>), Failure> {
    let mut x = plant.initial_state().to_vec();
    for (n, v) in states {
        let i = plant
            .state_names()
            .iter()
            .position(|s| s == n)
            .ok_or_else(|| {
                Failure::usage(format!(
                    "bondcell linearize: no state `{n}` (states: {})",
                    plant.state_names().join(", ")
                ))
            })?;
        x[i] = *v;
    }
    let mut u = vec![0.0; plant.input_names().len()];
    for (n, v) in inputs {
        let i = plant.input_index(n).ok_or_else(|| {
            Failure::usage(format!(
                "bondcell linearize: no input `{n}` (inputs: {})",
                plant.input_names().join(", ")
            ))
        })?;
        u[i] = *v;
    }
    Ok((x, u))
}

/// A, B, C, D at (`t`, `x`, `u`) and the eigenvalues of A.
pub fn continuous(
    plant: &mut Plant,
    t: f64,
    x: &[f64],
    u: &[f64],
) -> Result<(bondcell_sim::Linearization, Vec<bondcell_sim::Eigenvalue>), Failure> {
    let lin = linearize(plant, t, x, u).map_err(|e| Failure::model(e.to_string()))?;
    let ev = eigenvalues(&lin.a, lin.n)
        .ok_or_else(|| Failure::model("the eigenvalue iteration did not converge"))?;
    Ok((lin, ev))
}

/// Run `linearize` at time `t` with the given states and inputs (zero
/// unless set).
pub fn run(
    path: &Path,
    t: f64,
    states: &[String],
    inputs: &[String],
    set: &[String],
    view: View,
) -> Outcome {
    let as_json = view.json;
    if view.bode.is_some() && view.sampled {
        return Err(Failure::usage(
            "bondcell linearize: --bode is the continuous linearisation's response; it does not combine with --sampled",
        ));
    }
    let (inputs, channel_input) = split_inputs(inputs, view.bode.is_some())?;
    let model = model_file::load(path)?;
    let sys = model_file::derive(&model)?;
    let outputs: Vec<&str> = view
        .bode
        .as_ref()
        .and_then(|b| b.output.as_deref())
        .into_iter()
        .collect();
    let mut plant = plant(&sys, &model_file::settings(set, "set")?, &outputs)?;
    let (x, u) = operating_point(
        &plant,
        &model_file::settings(states, "state")?,
        &model_file::settings(&inputs, "input")?,
    )?;
    if view.sampled {
        return sampled(&plant, &x, &u, as_json);
    }
    let (lin, ev) = continuous(&mut plant, t, &x, &u)?;
    if let (Some(flags), Some(input)) = (&view.bode, channel_input) {
        let (req, u) = bode_request(flags, input, &plant)?;
        // The builder was given the one output: it is the last.
        let y = lin
            .p
            .checked_sub(1)
            .ok_or_else(|| Failure::model("bondcell linearize --bode: the model has no outputs"))?;
        return crate::commands::bode::run(path, &lin, (u, y), &ev, &req, as_json);
    }
    let rows = |m: &[f64], r: usize, c: usize| -> Vec<Vec<f64>> {
        (0..r).map(|i| m[i * c..(i + 1) * c].to_vec()).collect()
    };
    // Sampled signals are held between samples: the linearisation is the
    // continuous part with the sampled loop open.
    let held: Vec<String> = (0..plant.sampled_count())
        .map(|k| plant.sampled_signal(k).0.to_string())
        .collect();
    let note = (!held.is_empty()).then(|| {
        format!(
            "the sampled signals ({}) are held at their present values: these are the continuous part's modes with the sampled loop open, not the sampled closed loop's",
            held.join(", ")
        )
    });
    if as_json {
        let out = json!({
            "note": note,
            "model": path.display().to_string(),
            "t": t,
            "states": plant.state_names(),
            "inputs": plant.input_names(),
            "a": rows(&lin.a, lin.n, lin.n),
            "b": rows(&lin.b, lin.n, lin.m),
            "c": rows(&lin.c, lin.p, lin.n),
            "d": rows(&lin.d, lin.p, lin.m),
            "eigenvalues": ev.iter().map(|e| json!({
                "re": e.re, "im": e.im,
                "natural_frequency_rad_s": e.natural_frequency(),
                "damping": e.damping(),
            })).collect::<Vec<_>>(),
        });
        println!("{}", serde_json::to_string_pretty(&out).unwrap_or_default());
    } else {
        if let Some(n) = &note {
            println!("Note: {n}.");
        }
        println!("States: {}", plant.state_names().join(", "));
        println!("A =");
        for r in rows(&lin.a, lin.n, lin.n) {
            println!(
                "  {}",
                r.iter()
                    .map(|v| format!("{v:12.6}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            );
        }
        println!("Eigenvalues (natural frequency, damping):");
        for e in &ev {
            let sign = if e.im < 0.0 { '-' } else { '+' };
            println!(
                "  {:.6} {sign} {:.6}j   ({:.6} rad/s, ζ = {:.4})",
                e.re,
                e.im.abs(),
                e.natural_frequency(),
                e.damping()
            );
        }
    }
    Ok(Status::Ok)
}

/// The sampled loop's period map at `x`, the sampled signals held at their
/// present values, inputs `u`.
fn sampled(plant: &Plant, x: &[f64], u: &[f64], as_json: bool) -> Outcome {
    let mut plant = plant.clone();
    plant
        .set_inputs(u)
        .map_err(|e| Failure::usage(format!("bondcell linearize: {e}")))?;
    let held: Vec<f64> = (0..plant.sampled_count()).map(|k| plant.held(k)).collect();
    let map = bondcell_sim::period_map(&plant, x, &held)
        .map_err(|e| Failure::model(format!("bondcell linearize --sampled: {e}")))?;
    let radius = map.spectral_radius();
    if as_json {
        let out = json!({
            "period": map.period,
            "variables": map.names,
            "phi": (0..map.names.len())
                .map(|i| map.phi[i * map.names.len()..(i + 1) * map.names.len()].to_vec())
                .collect::<Vec<_>>(),
            "eigenvalues": map.eigenvalues.iter().map(|e| json!({
                "re": e.re, "im": e.im, "magnitude": e.re.hypot(e.im),
            })).collect::<Vec<_>>(),
            "spectral_radius": radius,
            "stable": radius < 1.0,
        });
        println!("{}", serde_json::to_string_pretty(&out).unwrap_or_default());
    } else {
        println!(
            "Period map over {} s of {}:",
            map.period,
            map.names.join(", ")
        );
        println!("Eigenvalues (z-plane; |z| < 1 is stable):");
        for e in &map.eigenvalues {
            let sign = if e.im < 0.0 { '-' } else { '+' };
            println!(
                "  {:.6} {sign} {:.6}j   (|z| = {:.6})",
                e.re,
                e.im.abs(),
                e.re.hypot(e.im)
            );
        }
        println!(
            "Spectral radius {radius:.6}: {}",
            if radius < 1.0 { "stable" } else { "unstable" }
        );
    }
    Ok(Status::Ok)
}
