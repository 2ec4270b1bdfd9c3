//! `bondcell linearize --bode`: the frequency response of one channel of
//! the linearised model, `H(jω) = c·(jωI − A)⁻¹·b + d`, as magnitude and
//! phase against frequency (`bondcell_sim::StateSpace`), drawn and
//! written as CSV.

use std::path::{Path, PathBuf};

use bondcell_plot::{Figure, Panel};
use bondcell_sim::{log_frequencies, Eigenvalue, Linearization, StateSpace};
use serde_json::json;

use crate::exit::{Failure, Outcome, Status};
use crate::output::OutputSet;

/// What `--bode` asks for.
#[derive(Clone, Debug)]
pub struct BodeRequest {
    /// The input `u` of the channel (an `input` of the model).
    pub input: String,
    /// The output `y` (a state, bond variable or signal).
    pub output: String,
    /// The PNG; the CSV goes beside it (same stem).
    pub out: Option<PathBuf>,
    /// Lowest and highest angular frequency (rad/s); from the model's
    /// eigenvalues when not given.
    pub range: (Option<f64>, Option<f64>),
    /// Number of frequencies, log-spaced.
    pub points: usize,
}

/// One frequency of the response.
struct Row {
    omega: f64,
    magnitude: f64,
    /// Unwrapped along the frequencies (degrees).
    phase_deg: f64,
}

/// The default span: two decades beyond the slowest and the fastest
/// mode (their natural frequencies), 0.1–1000 rad/s when every mode is
/// at the origin.
fn default_range(ev: &[Eigenvalue]) -> (f64, f64) {
    let w: Vec<f64> = ev
        .iter()
        .map(|e| e.natural_frequency())
        .filter(|w| w.is_finite() && *w > 0.0)
        .collect();
    let lo = w.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = w.iter().copied().fold(0.0, f64::max);
    if lo.is_finite() && hi > 0.0 {
        (lo / 100.0, hi * 100.0)
    } else {
        (0.1, 1000.0)
    }
}

/// Check the range and the points, as given.
fn range(req: &BodeRequest, ev: &[Eigenvalue]) -> Result<(f64, f64), Failure> {
    let (lo0, hi0) = default_range(ev);
    let lo = req.range.0.unwrap_or(lo0);
    let hi = req.range.1.unwrap_or(hi0.max(lo * 10.0));
    if !(lo.is_finite() && lo > 0.0 && hi.is_finite() && hi > lo) {
        return Err(Failure::usage(format!(
            "bondcell linearize --bode: the frequencies must satisfy 0 < --from < --to (rad/s), got {lo} and {hi}"
        )));
    }
    if !(2..=100_000).contains(&req.points) {
        return Err(Failure::usage(
            "bondcell linearize --bode: --points must be between 2 and 100000",
        ));
    }
    Ok((lo, hi))
}

/// The response of `ss` at `omegas`, the phase unwrapped (no jump of
/// more than 180° between neighbours).
fn response(ss: &StateSpace, omegas: &[f64]) -> Vec<Row> {
    let mut rows: Vec<Row> = Vec::with_capacity(omegas.len());
    for (&omega, h) in omegas.iter().zip(ss.responses(omegas)) {
        let mut phase = h.phase_deg();
        if let Some(prev) = rows.last().map(|r| r.phase_deg).filter(|p| p.is_finite()) {
            phase -= 360.0 * ((phase - prev) / 360.0).round();
        }
        rows.push(Row {
            omega,
            magnitude: h.abs(),
            phase_deg: phase,
        });
    }
    rows
}

fn csv(rows: &[Row]) -> String {
    let mut s = String::from("omega_rad_s,frequency_hz,magnitude,magnitude_db,phase_deg\n");
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{}\n",
            r.omega,
            r.omega / (2.0 * std::f64::consts::PI),
            r.magnitude,
            20.0 * r.magnitude.log10(),
            r.phase_deg
        ));
    }
    s
}

fn figure(rows: &[Row], model: &Path, req: &BodeRequest) -> Figure {
    let x: Vec<f64> = rows.iter().map(|r| r.omega.log10()).collect();
    let db: Vec<f64> = rows.iter().map(|r| 20.0 * r.magnitude.log10()).collect();
    let ph: Vec<f64> = rows.iter().map(|r| r.phase_deg).collect();
    Figure::new(format!(
        "Frequency response of {}: {} → {}",
        model.display(),
        req.input,
        req.output
    ))
    .panel(
        Panel::new("Magnitude [dB]")
            .title("(a) |H(jω)|")
            .series("magnitude", &x, &db),
    )
    .panel(
        Panel::new("Phase [°]")
            .title("(b) arg H(jω)")
            .series("phase", &x, &ph),
    )
    .x_label("log10 ω [rad/s]")
    .caption(
        "The linearisation at the operating point; sampled signals held (the sampled loop open).",
    )
}

/// The CSV beside `png`: the same stem with `.csv`.
pub fn csv_path(png: &Path) -> PathBuf {
    png.with_extension("csv")
}

/// Run: the channel's response, printed (or as JSON), and the figure
/// and CSV when `out` is given.
pub fn run(
    model: &Path,
    lin: &Linearization,
    channel: (usize, usize),
    ev: &[Eigenvalue],
    req: &BodeRequest,
    as_json: bool,
) -> Outcome {
    let (lo, hi) = range(req, ev)?;
    let ss = StateSpace::channel(lin, channel.0, channel.1)
        .map_err(|e| Failure::model(format!("bondcell linearize --bode: {e}")))?;
    let omegas = log_frequencies(lo, hi, req.points);
    let rows = response(&ss, &omegas);
    if let Some(png_path) = &req.out {
        let png = figure(&rows, model, req)
            .to_png(1400, 1000)
            .map_err(|e| Failure::usage(format!("bondcell linearize --bode: {e}")))?;
        let mut set = OutputSet::new();
        set.add(png_path.clone(), png);
        set.add(csv_path(png_path), csv(&rows));
        let names = set.names();
        set.commit("bondcell linearize --bode")?;
        eprintln!("{names} written");
    }
    if as_json {
        let out = json!({
            "model": model.display().to_string(),
            "input": req.input,
            "output": req.output,
            "omega_rad_s": rows.iter().map(|r| r.omega).collect::<Vec<_>>(),
            "magnitude": rows.iter().map(|r| r.magnitude).collect::<Vec<_>>(),
            "phase_deg": rows.iter().map(|r| r.phase_deg).collect::<Vec<_>>(),
        });
        println!("{}", serde_json::to_string_pretty(&out).unwrap_or_default());
    } else {
        println!(
            "Frequency response {} → {} of {}, {} frequencies from {lo:.4e} to {hi:.4e} rad/s:",
            req.input,
            req.output,
            model.display(),
            rows.len()
        );
        println!(
            "  {:>14} {:>14} {:>12}",
            "ω [rad/s]", "|H| [dB]", "phase [°]"
        );
        let step = (rows.len() / 10).max(1);
        for r in rows.iter().step_by(step) {
            println!(
                "  {:>14.6} {:>14.4} {:>12.3}",
                r.omega,
                20.0 * r.magnitude.log10(),
                r.phase_deg
            );
        }
    }
    Ok(Status::Ok)
}
