//! Runs as data, and sweeps of them.
//!
//! A [`Job`] is one run as the command line does it: a model file
//! integrated over time (`bondcell simulate`), a vehicle on the road over
//! a drive cycle (`bondcell vehicle`), or its powertrain on the test cell
//! (`bondcell cell`). [`run_job`] gives its [`Summary`], the very object
//! the command prints with `--json`; [`run_many`] runs many on threads
//! (rayon), results in order and bit for bit what each gives alone, with
//! a model read once for all its jobs and compiled once per parameter set.
//!
//! A sweep ([`SweepSpec`], TOML or JSON: see [`spec`]) varies a base run
//! over grids, lists, Latin-hypercube samples and cycles; [`expand()`] makes
//! its runs, each with an id that hashes its job; [`run_sweep`] runs
//! those its table lacks and writes the table ([`Table`]: a row per run,
//! the parameters beside the kept figures, a failed run with its error)
//! as CSV and Parquet, each file replaced whole. To run the jobs
//! elsewhere (another executor), run [`expand()`]'s jobs with [`run_many`]
//! in batches, make each result a row with [`result_row`] and the table
//! with [`assemble`]: the same table as [`run_sweep`]'s.
//!
//! ```
//! use bondcell_sweep::{run_job, run_many, Job, ModelJob, ModelSource};
//!
//! // A source of 1 V charging C through R.
//! let text = "param R_val = 2\nparam C_val = 0.5\nSe V = 1\n1 j\nR R = R_val\n\
//!             C C = C_val\nbond V -> j -> R, C\n";
//! let job = |r: f64| {
//!     let mut m = ModelJob::new(ModelSource::Text { name: "rc.bg".into(), text: text.into() }, 5.0);
//!     m.params = vec![("R_val".into(), r)];
//!     Job::Model(m)
//! };
//! let jobs = [job(1.0), job(2.0)];
//! let many = run_many(&jobs, Some(2));
//! let alone = run_job(&jobs[1]).unwrap();
//! assert_eq!(many[1].as_ref().unwrap(), &alone);
//! // The capacitor's charge after five time constants RC = 1 s (R = 2 Ω,
//! // C = 0.5 F): C·(1 − e⁻⁵).
//! let q = alone.figure("final.C.q").unwrap().as_f64().unwrap();
//! assert!((q - 0.5 * (1.0 - (-5.0f64).exp())).abs() < 1e-5);
//! ```

#![deny(missing_docs)]

mod cycle;
mod error;
pub mod expand;
mod job;
pub mod model_run;
pub mod path;
pub mod runs;
mod shared;
pub mod spec;
pub mod summary;
mod sweep;
pub mod table;

pub use cycle::CycleRef;
pub use error::{JobError, Located};
pub use expand::{expand, run_id, Run};
pub use job::{
    load_cell, load_vehicle, run_job, split_overrides, CellJob, Job, VehicleJob, DEFAULT_DT_OUT,
};
pub use model_run::{ModelJob, ModelSource, Solver};
pub use path::{Evaluation, Integrator, PathChoice, RunPath};
pub use runs::{
    cell_model_and_path, drive_cell, drive_road, road_model, road_path, CellDrive, Ran, RoadRun,
};
pub use shared::{run_many, run_many_with};
pub use spec::{ParamValue, SweepSpec};
pub use summary::Summary;
pub use sweep::{assemble, result_row, run_sweep, Progress, Row, SweepOptions, SweepReport};
pub use table::{Table, TableError};
