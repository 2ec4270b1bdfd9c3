//! `bondcell bench`: the speed figures of issue 15 in one command, each a
//! ratio of two things measured in turns in the same run (so that a busy
//! moment of a shared machine slows both), with medians and ranges.
//!
//! - the HEV of Table I on UDDS (10 Hz controller) in this process, on the
//!   path `bondcell vehicle` takes, against FASTSim 3.1.0's Prius on UDDS
//!   (its `walk` alone, timed by Python), and against a hand-written loop
//!   of the same equations and controller at the same settings;
//! - the whole process, `bondcell vehicle --cycle udds`, against
//!   `python` importing FASTSim and running the Prius once;
//! - the powertrain on the test cell over UDDS at 1 kHz on the path
//!   `bondcell cell` takes: real-time factor, and the largest speed
//!   difference to a reference run of the same cell with RK4 at 10 kHz;
//! - the README's main command (`cell --cycle udds --out DIR`, outputs
//!   included) as a whole process, against `--baseline BIN` (another
//!   build, e.g. the previous commit's) when given;
//! - the same UDDS vehicle run and 1 kHz cell run on each evaluator: native
//!   C, the JIT (Cranelift) and the interpreter, as ratios to the JIT;
//! - a batch of 8 runs of one compiled model (the road of Fig. 3 under 8
//!   torques) in lockstep against the same 8 runs one by one;
//! - causality and equations of a generated chain of 10⁵ elements, read
//!   from model text.

mod batch;
mod hand;
mod stats;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

use bondcell_cell::{CellModel, CellOptions};
use bondcell_cycles::{DriveCycle, StandardCycle};
use bondcell_pyenv::Peer;
use bondcell_sim::Method;
use bondcell_spec::{CellSpec, VehicleSpec};
use bondcell_vehicle::{RunOptions, VehicleModel};
use serde_json::{json, Value};

use crate::exit::{Failure, Outcome, Status};
use bondcell_sweep::PathChoice;
use stats::{finite, Timings};

/// FASTSim, pinned as the vehicle crate's tests pin it.
const FASTSIM: Peer = Peer {
    package: "fastsim",
    module: "fastsim",
    version: "3.1.0",
    skip_env: "BONDCELL_SKIP_FASTSIM",
    venv_env: "BONDCELL_FASTSIM_VENV",
};

/// The Prius run FASTSim makes, as a script.
const PRIUS_SCRIPT: &str = include_str!("fastsim_prius.py");

/// Elements of the generated chain whose causality and equations are timed.
const CHAIN_ELEMENTS: usize = 100_000;

/// Flags of `bench`.
#[derive(Clone, Debug, clap::Args)]
pub struct BenchArgs {
    /// Rounds of each measurement (taken in turns; medians reported).
    #[arg(long, default_value_t = 5)]
    pub rounds: usize,
    /// Another `bondcell` binary (e.g. the previous commit's build) to time
    /// the README's main command against.
    #[arg(long, value_name = "BIN")]
    pub baseline: Option<PathBuf>,
    /// Leave FASTSim out (otherwise it is installed into a venv under the
    /// target directory on first use, and left out with a message when
    /// that fails).
    #[arg(long)]
    pub no_peer: bool,
    /// Also read and derive the language's largest model (a chain of
    /// MAX_DECLARATIONS declarations: about a minute and 2 GB here).
    #[arg(long)]
    pub largest_model: bool,
    /// The figures as JSON on standard output.
    #[arg(long)]
    pub json: bool,
}

/// Time one call (ms).
fn ms<T>(f: impl FnOnce() -> T) -> (f64, T) {
    let s = Instant::now();
    let out = f();
    (s.elapsed().as_secs_f64() * 1e3, out)
}

/// Why a bench step failed, as a model problem of the command.
fn failed(what: &str) -> impl Fn(String) -> Failure + '_ {
    move |e| Failure::model(format!("bondcell bench: {what}: {e}"))
}

/// A process run to its end, its standard output kept (ms, stdout).
fn time_process(cmd: &mut Command, what: &str) -> Result<(f64, String), Failure> {
    let (t, out) = ms(|| cmd.stderr(Stdio::null()).stdin(Stdio::null()).output());
    let out = out.map_err(|e| Failure::usage(format!("bondcell bench: cannot run {what}: {e}")))?;
    if !out.status.success() {
        return Err(Failure::model(format!(
            "bondcell bench: {what} failed ({})",
            out.status
        )));
    }
    Ok((t, String::from_utf8_lossy(&out.stdout).into_owned()))
}

/// The FASTSim venv's interpreter, or why there is none.
fn peer_python(a: &BenchArgs) -> Result<PathBuf, String> {
    if a.no_peer {
        return Err("left out (--no-peer)".into());
    }
    if std::env::var(FASTSIM.skip_env).is_ok_and(|v| v == "1") {
        return Err(format!("left out ({}=1)", FASTSIM.skip_env));
    }
    FASTSIM.ensure().map(|e| e.python)
}

/// One FASTSim process: its wall time (ms) and its run's time (ms).
fn fastsim_round(python: &Path, script: &Path) -> Result<(f64, f64), Failure> {
    let (wall, out) = time_process(Command::new(python).arg(script), "FASTSim's Prius on UDDS")?;
    let line = out.lines().last().unwrap_or_default();
    let mut f = line.split(',').map(|x| x.trim().parse::<f64>());
    match (f.next(), f.next()) {
        (Some(Ok(walk)), Some(Ok(dist))) if dist > 1e4 => Ok((wall, walk * 1e3)),
        _ => Err(Failure::model(format!(
            "bondcell bench: FASTSim's script printed `{line}`, not its run time and a UDDS distance"
        ))),
    }
}

/// What the rounds measured.
#[derive(Default)]
struct Rounds {
    vehicle: Timings,
    hand: Timings,
    fastsim_walk: Timings,
    fastsim_process: Timings,
    vehicle_process: Timings,
    cell: Timings,
    readme: Timings,
    readme_baseline: Timings,
    batch: Timings,
    singles: Timings,
    native_singles: Timings,
    /// The vehicle run and the cell run on each of [`EVALUATORS`].
    vehicle_by: [Timings; 3],
    cell_by: [Timings; 3],
}

/// The evaluators compared, in the order of [`Rounds::vehicle_by`].
const EVALUATORS: [&str; 3] = ["native C", "JIT", "interpreter"];

/// The vehicle and cell models compiled for each of [`EVALUATORS`].
struct ByEvaluator {
    vehicles: Vec<VehicleModel>,
    cells: Vec<CellModel>,
}

impl ByEvaluator {
    fn new(spec: &VehicleSpec, cell: &CellSpec) -> Result<ByEvaluator, Failure> {
        use bondcell_sim::Backend;
        let backends = [
            Backend::Native(Default::default()),
            Backend::Jit,
            Backend::Interpreter,
        ];
        let mut vehicles = Vec::new();
        let mut cells = Vec::new();
        for b in backends {
            vehicles.push(
                VehicleModel::with_backend(spec, b.clone())
                    .map_err(|e| failed("the vehicle model")(e.to_string()))?,
            );
            cells.push(
                CellModel::new(spec, cell, b)
                    .map_err(|e| failed("the cell model")(e.to_string()))?,
            );
        }
        Ok(ByEvaluator { vehicles, cells })
    }

    /// What each actually runs on ("native C" may be the JIT without a C
    /// compiler, the JIT the interpreter without the feature): the
    /// vehicle's evaluator, and the cell's when it differs.
    fn ran(&self) -> Vec<String> {
        self.vehicles
            .iter()
            .zip(&self.cells)
            .map(|(v, c)| {
                let (v, c) = (v.plant().evaluator_name(), c.plant().evaluator_name());
                if v == c {
                    v.to_string()
                } else {
                    format!("{v} (cell {c})")
                }
            })
            .collect()
    }
}

/// Everything the rounds run, prepared once.
struct Setup {
    spec: VehicleSpec,
    cell: CellSpec,
    cycle: DriveCycle,
    model: VehicleModel,
    road: RunOptions,
    car: hand::Car,
    cell_model: CellModel,
    cell_options: CellOptions,
    peer: Result<(PathBuf, PathBuf), String>,
    sweep: batch::Sweep,
    by: ByEvaluator,
    /// RK4 steps per control sample of the vehicle's path (the hand-written
    /// loop takes the same).
    substeps: u32,
    exe: PathBuf,
    out_dir: PathBuf,
}

fn setup(a: &BenchArgs, tmp: &Path) -> Result<Setup, Failure> {
    let spec = bondcell_spec::paper_hev();
    let cell_spec = bondcell_spec::paper_cell();
    let cycle = StandardCycle::Udds.load();
    // The paths the commands take by default, and their output interval.
    let auto = PathChoice::default();
    let dt_out = 0.1;
    let model = bondcell_sweep::road_model(&spec, &auto)
        .map_err(|e| failed("the vehicle model")(e.to_string()))?;
    let road_path = bondcell_sweep::road_path(&model, &cycle, &auto)
        .map_err(|e| failed("the vehicle model")(e.to_string()))?;
    let road = RunOptions {
        dt_out,
        method: road_path.method,
    };
    // The hand-written loop is RK4 at whole divisions of the period.
    let substeps = match road.method {
        Method::Rk4 { h } => {
            let m = (spec.control.period / h).round();
            if (m * h - spec.control.period).abs() > 1e-12 || !(1.0..=1e3).contains(&m) {
                return Err(Failure::model(format!(
                    "bondcell bench: the vehicle's path is RK4 at {h} s, not a whole division of its control period: no hand-written loop to compare"
                )));
            }
            m as u32
        }
        _ => {
            return Err(Failure::model(
                "bondcell bench: the vehicle's path is adaptive; the hand-written loop is RK4",
            ))
        }
    };
    let car = hand::Car::of(&spec).map_err(|e| failed("the hand-written loop")(e.into()))?;
    let (cell_model, cell_path) =
        bondcell_sweep::cell_model_and_path(&spec, &cell_spec, &cycle, &auto)
            .map_err(|e| failed("the cell model")(e.to_string()))?;
    let cell_options = CellOptions {
        vehicle: RunOptions {
            dt_out,
            method: cell_path.method,
        },
    };
    let peer = peer_python(a).and_then(|python| {
        let script = tmp.join("fastsim_prius.py");
        std::fs::write(&script, PRIUS_SCRIPT)
            .map(|()| (python, script))
            .map_err(|e| format!("cannot write its script: {e}"))
    });
    let sweep = batch::Sweep::new().map_err(failed("the batch"))?;
    let by = ByEvaluator::new(&spec, &cell_spec)?;
    let exe = std::env::current_exe()
        .map_err(|e| Failure::usage(format!("bondcell bench: where am I? {e}")))?;
    Ok(Setup {
        spec,
        cell: cell_spec,
        cycle,
        model,
        road,
        car,
        cell_model,
        cell_options,
        peer,
        sweep,
        by,
        substeps,
        exe,
        out_dir: tmp.join("out"),
    })
}

/// The hand-written loop and the model agree (same equations, same
/// controller, same settings), or the ratio would mean nothing.
fn check_hand_loop(s: &Setup) -> Result<(), Failure> {
    let rk4 = RunOptions {
        dt_out: 1.0,
        method: s.road.method,
    };
    let run = s
        .model
        .run(&s.cycle, &rk4)
        .map_err(|e| failed("the vehicle run")(e.to_string()))?;
    let x = hand::by_hand(&s.spec, &s.car, &s.model, &s.cycle, s.substeps)
        .map_err(|e| failed("the hand-written loop")(e.to_string()))?;
    let last = run.trace.rows.last().cloned().unwrap_or_default();
    for (name, b) in hand::STATE_NAMES.iter().zip(x) {
        let a = run
            .trace
            .names
            .iter()
            .position(|n| n == name)
            .and_then(|j| last.get(j).copied())
            .unwrap_or(f64::NAN);
        let close = (a - b).abs() <= 1e-6 * b.abs().max(1.0);
        if !close {
            return Err(Failure::model(format!(
                "bondcell bench: the hand-written loop and the model disagree on {name}: {b} vs {a}"
            )));
        }
    }
    Ok(())
}

/// One round of everything, in turns.
fn round(s: &Setup, a: &BenchArgs, r: &mut Rounds) -> Result<(), Failure> {
    let (t, run) = ms(|| s.model.run(&s.cycle, &s.road));
    run.map_err(|e| failed("the vehicle run")(e.to_string()))?;
    r.vehicle.0.push(t);
    let (t, x) = ms(|| hand::by_hand(&s.spec, &s.car, &s.model, &s.cycle, s.substeps));
    std::hint::black_box(x.map_err(|e| failed("the hand-written loop")(e.to_string()))?);
    r.hand.0.push(t);
    if let Ok((python, script)) = &s.peer {
        let (wall, walk) = fastsim_round(python, script)?;
        r.fastsim_process.0.push(wall);
        r.fastsim_walk.0.push(walk);
    }
    let (t, _) = time_process(
        Command::new(&s.exe).args(["vehicle", "--cycle", "udds"]),
        "bondcell vehicle --cycle udds",
    )?;
    r.vehicle_process.0.push(t);
    let (t, run) = ms(|| s.cell_model.run(&s.cycle, &s.cell_options));
    run.map_err(|e| failed("the cell run")(e.to_string()))?;
    r.cell.0.push(t);
    let readme = |bin: &Path| {
        time_process(
            Command::new(bin)
                .args(["cell", "--cycle", "udds", "--out"])
                .arg(&s.out_dir),
            "the README's main command",
        )
        .map(|(t, _)| t)
    };
    r.readme.0.push(readme(&s.exe)?);
    if let Some(b) = &a.baseline {
        r.readme_baseline.0.push(readme(b)?);
    }
    let (batch, singles, native) = s.sweep.round().map_err(failed("the batch"))?;
    r.batch.0.push(batch);
    r.singles.0.push(singles);
    r.native_singles.0.push(native);
    for k in 0..EVALUATORS.len() {
        let (t, run) = ms(|| s.by.vehicles[k].run(&s.cycle, &s.road));
        run.map_err(|e| failed("the vehicle run")(e.to_string()))?;
        r.vehicle_by[k].0.push(t);
        let (t, run) = ms(|| s.by.cells[k].run(&s.cycle, &s.cell_options));
        run.map_err(|e| failed("the cell run")(e.to_string()))?;
        r.cell_by[k].0.push(t);
    }
    Ok(())
}

/// The cell run's largest speed difference (km/h) to the same cell with
/// RK4 at 10 kHz (the controllers at their own rates).
fn cell_speed_error(s: &Setup) -> Result<f64, Failure> {
    let fine = CellOptions {
        vehicle: RunOptions {
            method: Method::Rk4 {
                h: s.cell.period() / 10.0,
            },
            ..s.cell_options.vehicle.clone()
        },
    };
    // The reference natively when it can be (the same bits as the
    // interpreter's, ten times sooner).
    let native = CellModel::new(
        &s.spec,
        &s.cell,
        bondcell_sim::Backend::Native(Default::default()),
    )
    .map_err(|e| failed("the cell model")(e.to_string()))?;
    let go = |m: &CellModel, o: &CellOptions| {
        m.run(&s.cycle, o)
            .map_err(|e| failed("the cell run")(e.to_string()))
    };
    let (run, reference) = (go(&s.cell_model, &s.cell_options)?, go(&native, &fine)?);
    Ok(bondcell_sweep::path::max_speed_difference(
        &run.trace,
        &reference.trace,
    ))
}

/// Model text of a chain of `cells` cells (as `bondcell-models`'
/// `chain`): a source, then cells of a mass and a damper on a 1-junction
/// joined through a spring's 0-junction to the next; `5·cells + 3`
/// elements in `7·cells + 7` declarations.
fn chain_text(cells: usize) -> String {
    use std::fmt::Write;
    let mut s = String::from("param m = 1\nparam c = 0.5\nparam d = 0.1\nSe F = 1\n");
    let mut prev = "F".to_string();
    for i in 0..cells {
        let _ = write!(
            s,
            "1 v{i}\nI M{i} = m\nR D{i} = d\n0 s{i}\nC K{i} = c\nbond {prev} -> v{i} -> M{i}, D{i}, s{i}\nbond s{i} -> K{i}\n"
        );
        prev = format!("s{i}");
    }
    let _ = write!(s, "1 end\nI Mend = m\nbond {prev} -> end -> Mend\n");
    s
}

/// Cells of a chain of about `n` elements.
fn cells_of_elements(n: usize) -> usize {
    (n.saturating_sub(3) / 5).max(1)
}

/// Cells of a chain of at most `n` declarations.
fn cells_of_declarations(n: usize) -> usize {
    (n.saturating_sub(7) / 7).max(1)
}

/// Seconds to read, assign causality to and derive the equations of a
/// chain of `cells` cells (each of `rounds`), or why it failed.
fn equations_seconds(cells: usize, rounds: usize) -> Result<Timings, String> {
    let text = chain_text(cells);
    let mut t = Timings::default();
    for _ in 0..rounds.max(1) {
        let (ms, sys) = ms(|| {
            let model = bondcell_lang::load("chain.bg", &text)
                .map_err(|d| d.first().map_or_else(String::new, |d| d.message.clone()))?;
            bondcell_equations::derive(&model.graph).map_err(|e| e.to_string())
        });
        std::hint::black_box(sys?);
        t.0.push(ms / 1e3);
    }
    Ok(t)
}

/// Run the bench.
pub fn run(a: &BenchArgs) -> Outcome {
    if a.rounds == 0 {
        return Err(Failure::usage(
            "bondcell bench: --rounds must be at least 1",
        ));
    }
    let tmp = std::env::temp_dir().join(format!("bondcell-bench-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).map_err(|e| {
        Failure::usage(format!(
            "bondcell bench: cannot create `{}`: {e}",
            tmp.display()
        ))
    })?;
    let result = bench(a, &tmp);
    let _ = std::fs::remove_dir_all(&tmp);
    let report = result?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).unwrap_or_default()
        );
    }
    Ok(Status::Ok)
}

fn bench(a: &BenchArgs, tmp: &Path) -> Result<Value, Failure> {
    let s = setup(a, tmp)?;
    check_hand_loop(&s)?;
    if let Err(why) = &s.peer {
        eprintln!(
            "bondcell bench: FASTSim {} not compared: {why}",
            FASTSIM.version
        );
    }
    let speed_error = cell_speed_error(&s)?;
    let mut r = Rounds::default();
    for k in 0..a.rounds {
        if !a.json {
            eprintln!("round {}/{}", k + 1, a.rounds);
        }
        round(&s, a, &mut r)?;
    }
    let equations = equations_seconds(cells_of_elements(CHAIN_ELEMENTS), 3.min(a.rounds));
    let language = if a.largest_model {
        equations_seconds(cells_of_declarations(bondcell_lang::MAX_DECLARATIONS), 1)
    } else {
        Err("not run (--largest-model runs it)".into())
    };
    let report = report(&s, a, &r, speed_error, [&equations, &language]);
    if !a.json {
        print_report(&s, &r, speed_error, [&equations, &language]);
    }
    Ok(report)
}

/// `x×` of a paired ratio, or a dash when not measured.
fn times(t: &Timings) -> String {
    if t.0.is_empty() {
        "—".into()
    } else {
        format!("{}×", t.text(2))
    }
}

fn print_report(s: &Setup, r: &Rounds, speed_error: f64, eq: [&Result<Timings, String>; 2]) {
    let sim_s = s.cycle.duration_s();
    let rt = |t: &Timings| Timings(t.0.iter().map(|ms| sim_s / ms * 1e3).collect());
    println!(
        "bondcell bench: medians (min–max) of {} rounds taken in turns",
        r.vehicle.0.len()
    );
    println!(
        "UDDS, HEV of Table I, 10 Hz controller ({}):",
        bondcell_sweep::path::path_text(&s.road.method, s.model.plant().evaluator())
    );
    println!("  in-process run:               {} ms", r.vehicle.text(2));
    println!("  hand-written loop:            {} ms", r.hand.text(2));
    println!(
        "  model / hand-written:         {}",
        times(&r.vehicle.ratio_to(&r.hand))
    );
    println!(
        "  FASTSim Prius walk:           {} ms",
        r.fastsim_walk.text(1)
    );
    println!(
        "  FASTSim / model, in process:  {}",
        times(&r.fastsim_walk.ratio_to(&r.vehicle))
    );
    println!(
        "  whole process, bondcell:      {} ms",
        r.vehicle_process.text(1)
    );
    println!(
        "  whole process, python+FASTSim:{} ms",
        r.fastsim_process.text(1)
    );
    println!(
        "  FASTSim / bondcell, process:  {}",
        times(&r.fastsim_process.ratio_to(&r.vehicle_process))
    );
    println!(
        "Test cell on UDDS, cell controller at 1 kHz ({}):",
        bondcell_sweep::path::path_text(
            &s.cell_options.vehicle.method,
            s.cell_model.plant().evaluator()
        )
    );
    println!("  cell run:                     {} ms", r.cell.text(1));
    println!("  real-time factor:             {}×", rt(&r.cell).text(0));
    println!("  max speed error vs RK4 10 kHz: {speed_error:.2e} km/h");
    println!("  README command (process):     {} ms", r.readme.text(0));
    if !r.readme_baseline.0.is_empty() {
        println!(
            "  README command, baseline:     {} ms",
            r.readme_baseline.text(0)
        );
        println!(
            "  baseline / this build:        {}",
            times(&r.readme_baseline.ratio_to(&r.readme))
        );
    }
    println!("Batch: {}", s.sweep.what());
    println!("  8 in lockstep:                {} ms", r.batch.text(2));
    println!("  8 one by one (interpreter):   {} ms", r.singles.text(2));
    println!(
        "  8 one by one (native):        {} ms",
        r.native_singles.text(2)
    );
    println!(
        "  throughput, batch / singles:  {}",
        times(&r.singles.ratio_to(&r.batch))
    );
    println!(
        "  batch / native singles:       {}",
        times(&r.native_singles.ratio_to(&r.batch))
    );
    let ran = s.by.ran();
    for (title, by) in [
        ("UDDS vehicle run", &r.vehicle_by),
        ("Cell run on UDDS at 1 kHz", &r.cell_by),
    ] {
        println!("{title}, by evaluator (same path):");
        for k in 0..EVALUATORS.len() {
            let name = if ran[k] == EVALUATORS[k] {
                format!("{}:", EVALUATORS[k])
            } else {
                format!("{} (ran {}):", EVALUATORS[k], ran[k])
            };
            println!("  {name:<30}{} ms", by[k].text(1));
        }
        println!(
            "  interpreter / JIT:            {}",
            times(&by[2].ratio_to(&by[1]))
        );
        println!(
            "  JIT / native C:               {}",
            times(&by[1].ratio_to(&by[0]))
        );
    }
    let decls = 7 * cells_of_declarations(bondcell_lang::MAX_DECLARATIONS) + 7;
    let what = [
        format!("Causality + equations, chain of {CHAIN_ELEMENTS} elements from model text"),
        format!("The language's largest model: a chain of {decls} declarations, read and derived"),
    ];
    for (what, eq) in what.iter().zip(eq) {
        match eq {
            Ok(t) => println!("{what}: {} s", t.text(2)),
            Err(e) => println!("{what}: failed: {e}"),
        }
    }
}

fn report(
    s: &Setup,
    a: &BenchArgs,
    r: &Rounds,
    speed_error: f64,
    eq: [&Result<Timings, String>; 2],
) -> Value {
    let sim_s = s.cycle.duration_s();
    let rt = Timings(r.cell.0.iter().map(|ms| sim_s / ms * 1e3).collect());
    let ran = s.by.ran();
    let by_evaluator = |by: &[Timings; 3]| {
        json!({
            "native_c_ms": by[0].json(),
            "jit_ms": by[1].json(),
            "interpreter_ms": by[2].json(),
            "ran": { "native_c": ran[0], "jit": ran[1], "interpreter": ran[2] },
            "interpreter_over_jit": by[2].ratio_to(&by[1]).json(),
            "jit_over_native_c": by[1].ratio_to(&by[0]).json(),
        })
    };
    json!({
        "rounds": a.rounds,
        "vehicle_udds": {
            "path": bondcell_sweep::path::path_text(&s.road.method, s.model.plant().evaluator()),
            "run_ms": r.vehicle.json(),
            "hand_written_ms": r.hand.json(),
            "model_over_hand_written": r.vehicle.ratio_to(&r.hand).json(),
            "fastsim": match &s.peer {
                Ok(_) => json!({
                    "version": FASTSIM.version,
                    "walk_ms": r.fastsim_walk.json(),
                    "process_ms": r.fastsim_process.json(),
                    "in_process_speedup": r.fastsim_walk.ratio_to(&r.vehicle).json(),
                    "process_speedup": r.fastsim_process.ratio_to(&r.vehicle_process).json(),
                }),
                Err(why) => json!({ "skipped": why }),
            },
            "process_ms": r.vehicle_process.json(),
        },
        "cell_udds": {
            "path": bondcell_sweep::path::path_text(&s.cell_options.vehicle.method, s.cell_model.plant().evaluator()),
            "run_ms": r.cell.json(),
            "real_time_factor": rt.json(),
            "max_speed_error_vs_rk4_10khz_kmh": finite(speed_error),
            "readme_command_ms": r.readme.json(),
            "baseline": a.baseline.as_ref().map(|b| json!({
                "binary": b.display().to_string(),
                "readme_command_ms": r.readme_baseline.json(),
                "speedup": r.readme_baseline.ratio_to(&r.readme).json(),
            })),
        },
        "batch": {
            "what": s.sweep.what(),
            "lanes": bondcell_sim::batch::LANES,
            "batch_ms": r.batch.json(),
            "singles_ms": r.singles.json(),
            "native_singles_ms": r.native_singles.json(),
            "throughput_over_singles": r.singles.ratio_to(&r.batch).json(),
            "throughput_over_native_singles": r.native_singles.ratio_to(&r.batch).json(),
        },
        "evaluators": {
            "vehicle_udds": by_evaluator(&r.vehicle_by),
            "cell_udds": by_evaluator(&r.cell_by),
        },
        "equations": match eq[0] {
            Ok(t) => json!({ "elements": CHAIN_ELEMENTS, "seconds": t.json() }),
            Err(e) => json!({ "elements": CHAIN_ELEMENTS, "failed": e }),
        },
        "language_largest_model": {
            "declarations": 7 * cells_of_declarations(bondcell_lang::MAX_DECLARATIONS) + 7,
            "seconds": match eq[1] { Ok(t) => t.json(), Err(e) => json!({ "failed": e }) },
        },
    })
}
