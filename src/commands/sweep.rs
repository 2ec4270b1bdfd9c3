//! `bondcell sweep SPEC.toml`: the runs of a sweep, a row each, written
//! as CSV and Parquet; runs already in the CSV are skipped.

use std::path::{Path, PathBuf};

use bondcell_sweep::{run_sweep, Progress, SweepOptions, SweepSpec};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;

use crate::exit::{Failure, Outcome, Status};

/// Flags of `sweep`.
#[derive(Clone, Debug, clap::Args)]
pub struct Options {
    /// The sweep (TOML): a base model, vehicle or cell, the parameters it
    /// varies (grid, list, lhs), the cycles, the figures to keep.
    pub spec: PathBuf,
    /// The CSV table (default: SPEC with .csv). Runs it holds are skipped.
    #[arg(long, value_name = "FILE.csv")]
    pub csv: Option<PathBuf>,
    /// The Parquet table (default: SPEC with .parquet).
    #[arg(long, value_name = "FILE.parquet")]
    pub parquet: Option<PathBuf>,
    /// Threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Run again the runs whose row holds an error (after mending a file:
    /// a run is named by its files' paths, not their contents).
    #[arg(long)]
    pub retry_failed: bool,
    /// A JSON report on standard output (runs, ran, skipped, failed, files).
    #[arg(long)]
    pub json: bool,
}

/// The spec's path with another extension.
fn beside(spec: &Path, ext: &str) -> PathBuf {
    spec.with_extension(ext)
}

/// A bar on standard error (drawn only on a terminal), told as runs end.
fn bar() -> ProgressBar {
    let bar = ProgressBar::new(0);
    if let Ok(style) =
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {msg} [{elapsed} / ~{eta}]")
    {
        bar.set_style(style);
    }
    bar
}

/// Run `sweep`.
pub fn run(o: &Options) -> Outcome {
    if o.threads == Some(0) {
        return Err(Failure::usage(
            "bondcell sweep: --threads must be at least 1",
        ));
    }
    let spec = SweepSpec::load(&o.spec).map_err(|e| Failure::usage(format!("bondcell: {e}")))?;
    let csv = o.csv.clone().unwrap_or_else(|| beside(&o.spec, "csv"));
    let parquet = o
        .parquet
        .clone()
        .unwrap_or_else(|| beside(&o.spec, "parquet"));
    if csv == parquet {
        return Err(Failure::usage(
            "bondcell sweep: --csv and --parquet name the same file",
        ));
    }
    let options = SweepOptions {
        threads: o.threads,
        csv: Some(csv.clone()),
        parquet: Some(parquet.clone()),
        retry_failed: o.retry_failed,
        ..SweepOptions::default()
    };
    let bar = bar();
    let tell = |p: &Progress| {
        bar.set_length(p.total as u64);
        bar.set_position(p.done as u64);
        bar.set_message(format!("{} failed", p.failed));
    };
    let report = run_sweep(&spec, &options, &tell)
        .map_err(|e| Failure::usage(format!("bondcell sweep: {e}")))?;
    bar.finish_and_clear();
    for k in &report.missing_figures {
        eprintln!(
            "bondcell sweep: warning: no run's summary has the figure `{k}` (its column is empty; `bondcell vehicle --json` and the others show the names, dotted: fuel.l_per_100km)"
        );
    }
    if o.json {
        let j = json!({
            "runs": report.runs,
            "ran": report.ran,
            "skipped": report.skipped,
            "failed": report.failed,
            "csv": csv.display().to_string(),
            "parquet": parquet.display().to_string(),
            "missing_figures": report.missing_figures,
        });
        println!("{}", serde_json::to_string_pretty(&j).unwrap_or_default());
    } else {
        eprintln!(
            "{}: {} runs ({} run now, {} already in the table, {} failed) in {} and {}",
            o.spec.display(),
            report.runs,
            report.ran,
            report.skipped,
            report.failed,
            csv.display(),
            parquet.display()
        );
    }
    Ok(Status::Ok)
}
