//! `bondcell`: bond graph models of HEV powertrains and their test cells,
//! from the command line. Parse the flags, resolve them, act (in that
//! order); each subcommand lives in `commands/`.

use bondcell::{commands, output};

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser, Debug)]
#[command(
    name = "bondcell",
    version,
    about = "Bond graph models of HEV powertrains and their dynamometer test cells",
    after_help = "Rule ids (CAU-008) and terms (SCAP, MTF/MGY, IWR, ER, DR, EER) in the reports: bondcell explain NAME."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// The speed figures of issue 15, each a ratio measured in turns in
    /// this run: the HEV on UDDS in process and as a whole process against
    /// FASTSim 3.1.0's Prius and a hand-written loop; the test cell on UDDS
    /// (real-time factor, speed error against RK4 at 10 kHz); the README's
    /// main command (against --baseline BIN); causality and equations of
    /// 10⁵ elements. Run the release build.
    ///
    /// Example: bondcell bench --baseline /tmp/bondcell-old --json
    Bench(commands::bench::BenchArgs),
    /// Causality report of a model file: strokes per bond, states,
    /// derivative causality with the merged storage, algebraic loops,
    /// conflicts. Exit 0 when sound, 1 for a model problem, 2 for usage.
    ///
    /// Example: bondcell check models/fig9_extended_cell.bg
    #[command(
        after_help = "The rule ids in the report (CAU-003, CAU-008, ...): bondcell explain CAU-008."
    )]
    Check {
        /// The model file (.bg) or a vehicle file (.toml).
        file: PathBuf,
        /// Machine-readable report.
        #[arg(long)]
        json: bool,
    },
    /// State equations of a model file.
    ///
    /// Example: bondcell equations models/fig3_road.bg --latex
    Equations {
        /// The model file (.bg).
        file: PathBuf,
        /// LaTeX instead of text.
        #[arg(long)]
        latex: bool,
        /// Every bond's effort and flow as well.
        #[arg(long)]
        bonds: bool,
    },
    /// Integrate a model file; CSV with a `t` column and one column per
    /// variable (SI units), written atomically.
    ///
    /// Example: bondcell simulate models/reference/dc_motor.bg --t-end 10 --out dc.csv --json
    Simulate(commands::simulate::Options),
    /// Linearise at an operating point: A, B, C, D and the eigenvalues.
    ///
    /// Example: bondcell linearize models/reference/dc_motor.bg --json
    Linearize {
        /// The model file (.bg).
        file: PathBuf,
        /// Time of the operating point (s).
        #[arg(long, default_value_t = 0.0)]
        at: f64,
        /// State value, NAME=VALUE (repeatable; 0 otherwise).
        #[arg(long)]
        state: Vec<String>,
        /// Input value, NAME=VALUE (repeatable; 0 otherwise).
        #[arg(long)]
        input: Vec<String>,
        #[command(flatten)]
        parameters: commands::ParameterArgs,
        /// The sampled loop instead: the map over one sampling period of the
        /// states and the sampled signals, its eigenvalues in the z-plane
        /// (stable inside the unit circle).
        #[arg(long)]
        sampled: bool,
        /// The frequency response of one channel instead: magnitude and
        /// phase of `--input U` (named without a value) to `--output Y`
        /// against frequency; with --out, a PNG and the CSV beside it.
        ///
        /// Example: bondcell linearize models/fig5_cell.bg --bode --input T_pwt --output w --out bode.png
        #[arg(long)]
        bode: bool,
        /// With --bode: the channel's output (a state, bond variable or signal).
        #[arg(long, requires = "bode")]
        output: Option<String>,
        /// With --bode: the figure (PNG); the CSV is written beside it.
        #[arg(long, value_name = "FILE.png", requires = "bode")]
        out: Option<PathBuf>,
        /// With --bode: lowest angular frequency (rad/s; default two
        /// decades below the slowest mode).
        #[arg(long, requires = "bode")]
        from: Option<f64>,
        /// With --bode: highest angular frequency (rad/s; default two
        /// decades above the fastest mode).
        #[arg(long, requires = "bode")]
        to: Option<f64>,
        /// With --bode: number of log-spaced frequencies.
        #[arg(long, default_value_t = 400, requires = "bode")]
        points: usize,
        /// Machine-readable output.
        #[arg(long)]
        json: bool,
    },
    /// Drive cycles: `list` the built-in ones, `info` on one or on a CSV file.
    Cycle {
        #[command(subcommand)]
        action: CycleAction,
    },
    /// A vehicle on the road over a drive cycle (the HEV of Table I unless
    /// --vehicle names a data file): CSV of speeds, gear, engine speed,
    /// torques, fuel rate, energies; summary with fuel and CO₂, the SAE
    /// J2951 metrics, EPA trace violations and the energy balance.
    /// `vehicle show` lists every parameter as resolved.
    ///
    /// Example: bondcell vehicle --vehicle vehicles/ford_fusion_2012.toml --cycle hwfet --json
    #[command(
        args_conflicts_with_subcommands = true,
        after_help = "The drive quality ratings in the summary (IWR, ASCR, ER, DR, EER, RMSSE): bondcell explain EER."
    )]
    Vehicle {
        #[command(subcommand)]
        action: Option<VehicleAction>,
        #[command(flatten)]
        args: commands::vehicle::VehicleArgs,
    },
    /// The powertrain on the test cell (Fig. 5), driven over a cycle by its
    /// ECU while the cell controller (eq. 5) emulates the road; compared
    /// with the same powertrain on the road. The paper's car and cell
    /// unless --vehicle and --cell name data files. `cell derive` prints
    /// the law, `cell stability` the stability map.
    ///
    /// Example: bondcell cell --cycle udds --out out
    #[command(
        args_conflicts_with_subcommands = true,
        after_help = "Terms in the reports (SCAP, CAU-008, MGY, IWR, EER, ...): bondcell explain NAME."
    )]
    Cell {
        #[command(subcommand)]
        action: Option<CellAction>,
        #[command(flatten)]
        args: commands::cell::CellArgs,
    },
    /// Many runs of a model, vehicle or cell over parameter grids, lists
    /// or Latin-hypercube samples and cycles, from a TOML spec: a table
    /// with a row per run (parameters beside the kept summary figures, a
    /// failed run with its error), CSV and Parquet; runs already in the
    /// CSV are skipped, so a stopped sweep resumes.
    ///
    /// Example: bondcell sweep examples/sweeps/motor.toml --threads 2
    Sweep(commands::sweep::Options),
    /// Draw a model's bond graph (or a vehicle file's, `.toml`) as in the
    /// paper: labels, half-arrows, causal strokes, signals; derivative
    /// causality and algebraic loops in colour.
    ///
    /// Example: bondcell draw models/fig9_extended_cell.bg --out fig9.svg
    Draw {
        /// The model file (.bg).
        file: PathBuf,
        /// Output file (.svg or .png; default: the model's name in svg).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Picture format (default: from --out, else svg).
        #[arg(long, value_enum)]
        format: Option<commands::render::Format>,
    },
    /// Plot columns of a result CSV against another.
    ///
    /// Example: bondcell plot run.csv --x t --y v_cycle_kmh,v_kmh --out speed.png
    Plot {
        /// A CSV file with a header row and a `t` column.
        file: PathBuf,
        /// Column for the horizontal axis.
        #[arg(long, default_value = "t")]
        x: String,
        /// Columns to plot, comma separated.
        #[arg(long)]
        y: String,
        /// Output file (.svg or .png).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Picture format (default: from --out, else svg).
        #[arg(long, value_enum)]
        format: Option<commands::render::Format>,
    },
    /// Recompute one of the paper's figures: fig4, fig6, fig7, fig11, fig12
    /// (the last two run the scaled-down rig, about 20 s), or the hybrids'
    /// power_split (the 2004 Prius on UDDS) and series_map (the series
    /// car's engine on its fuel map), or all.
    ///
    /// Example: bondcell figure fig4 --out figures --format png
    Figure {
        /// fig4, fig6, fig7, fig11, fig12, power_split, series_map or all.
        name: String,
        /// Output directory.
        #[arg(long, default_value = "figures")]
        out: PathBuf,
        /// Picture format (default: from --out, else svg).
        #[arg(long, value_enum)]
        format: Option<commands::render::Format>,
        /// Rig data file for fig11 and fig12 (TOML; default: Table III's
        /// rig, cells/rig_2kw.toml).
        #[arg(long, value_name = "FILE.toml")]
        rig: Option<PathBuf>,
        /// Override a rig parameter, PATH=VALUE (repeatable):
        /// 'rig.shaft.inertia=0.08 kg m^2'.
        #[arg(long, value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
    /// Export a model for other tools: `export fmu` writes an FMI 2.0 FMU.
    ///
    /// Example: bondcell export fmu models/road.bg --out road.fmu --kind cs
    Export {
        #[command(subcommand)]
        target: commands::export::Target,
    },
    /// What a rule id or a term of the reports means: the causality rules
    /// CAU-001..CAU-010, SCAP, TF/MTF, GY/MGY, and the SAE J2951 drive
    /// quality ratings IWR, ASCR, ER, DR, EER, RMSSE. Without a name, the list.
    ///
    /// Example: bondcell explain CAU-008
    Explain {
        /// A rule id (CAU-008) or a term (SCAP, MGY, EER, ...).
        name: Option<String>,
    },
    /// Dynamometer verification and road-load setting, as a certification
    /// lab does them (40 CFR 1066, SAE J2263/J2264, GTR 15 Annex 4), on the
    /// simulated cell.
    ///
    /// Example: bondcell dyno coastdown --synthetic --out out
    Dyno {
        #[command(subcommand)]
        action: commands::dyno::Action,
    },
    /// Causality and equations of the paper's graphs: the files
    /// models/fig*.bg, built in (the equations are those of
    /// `bondcell equations models/NAME.bg`).
    ///
    /// Example: bondcell paper fig8b_dc_machine
    Paper {
        /// One graph (default: all).
        #[arg(value_parser = clap::builder::PossibleValuesParser::new(commands::paper::NAMES))]
        name: Option<String>,
        /// LaTeX equations.
        #[arg(long)]
        latex: bool,
        /// Every bond's effort and flow as well.
        #[arg(long)]
        bonds: bool,
    },
}

#[derive(Subcommand, Debug)]
enum VehicleAction {
    /// Every parameter of a vehicle file as resolved: key path, value in
    /// SI with its unit, and where it came from (file:line:col, --set, or
    /// default).
    ///
    /// Example: bondcell vehicle show vehicles/paper_hev.toml --set 'road_load.a=24.153 lbf'
    Show(commands::vehicle::ShowArgs),
}

#[derive(Subcommand, Debug)]
enum CellAction {
    /// Derive the cell control law from the road and cell bond graphs.
    ///
    /// Example: bondcell cell derive
    Derive {
        /// Road model file (default: Fig. 3 with Table I, driven by `T_pwt` at its bond `shaft`).
        #[arg(long)]
        road: Option<PathBuf>,
        /// Cell model file (default: Fig. 5 with Table II: inputs `T_pwt`, `T_cell`, shaft bond `PWT`).
        #[arg(long)]
        cell: Option<PathBuf>,
        /// Machine-readable output.
        #[arg(long)]
        json: bool,
    },
    /// Stability map of the extended cell (DC machine with its current loop,
    /// shaft compliance) against shaft stiffness and controller rate, for
    /// eq. (5), the virtual vehicle and the two-mass controller, with a
    /// torque sensor or sensorless: damping and gain and phase margins.
    ///
    /// Example: bondcell cell stability --out out
    Stability(commands::cell::StabilityArgs),
}

#[derive(Subcommand, Debug)]
enum CycleAction {
    /// The built-in cycles with their duration, distance and top speed.
    List,
    /// Duration, distance, speeds and idle share of one cycle.
    ///
    /// Example: bondcell cycle info udds --json
    Info {
        /// A standard cycle or a CSV file (time in s, then speed).
        name: String,
        /// Speed unit of a CSV file (default km/h; not for standard cycles).
        #[arg(long, value_enum)]
        unit: Option<commands::cycle::UnitFlag>,
        /// Machine-readable output.
        #[arg(long)]
        json: bool,
    },
}

/// Let a closed pipe (`bondcell cycle list | head`) end the program quietly,
/// as other Unix tools do, instead of a panic from `println!`.
#[cfg(unix)]
fn default_sigpipe() {
    extern "C" {
        fn signal(signum: i32, handler: usize) -> usize;
    }
    const SIGPIPE: i32 = 13;
    const SIG_DFL: usize = 0;
    // SAFETY: restoring the default disposition of SIGPIPE at start-up,
    // before any thread exists; `signal` has no other effect.
    unsafe {
        signal(SIGPIPE, SIG_DFL);
    }
}

#[cfg(not(unix))]
fn default_sigpipe() {}

fn main() -> ExitCode {
    default_sigpipe();
    output::install_signal_cleanup();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let outcome = match cli.command {
        Command::Bench(a) => commands::bench::run(&a),
        Command::Check { file, json } => commands::check::run(&file, json),
        Command::Equations { file, latex, bonds } => commands::equations::run(&file, latex, bonds),
        Command::Simulate(o) => commands::simulate::run(&o),
        Command::Sweep(o) => commands::sweep::run(&o),
        Command::Linearize {
            file,
            at,
            state,
            input,
            parameters,
            sampled,
            bode,
            output,
            out,
            from,
            to,
            points,
            json,
        } => commands::linearize::run(
            &file,
            at,
            &state,
            &input,
            &parameters.set,
            commands::linearize::View {
                sampled,
                json,
                bode: bode.then_some(commands::linearize::BodeFlags {
                    output,
                    out,
                    range: (from, to),
                    points,
                }),
            },
        ),
        Command::Cycle {
            action: CycleAction::List,
        } => commands::cycle::list(),
        Command::Cycle {
            action: CycleAction::Info { name, unit, json },
        } => commands::cycle::info(&name, unit, json),
        Command::Vehicle {
            action: Some(VehicleAction::Show(a)),
            ..
        } => commands::vehicle::show(&a),
        Command::Vehicle { action: None, args } => commands::vehicle::run(&args),
        Command::Cell {
            action: Some(CellAction::Derive { road, cell, json }),
            ..
        } => commands::cell::derive(road.as_deref(), cell.as_deref(), json),
        Command::Cell {
            action: Some(CellAction::Stability(a)),
            ..
        } => commands::cell::stability(&a),
        Command::Cell { action: None, args } => commands::cell::run(&args),
        Command::Draw { file, out, format } => {
            commands::render::draw_model(&file, out.as_ref(), format)
        }
        Command::Plot {
            file,
            x,
            y,
            out,
            format,
        } => commands::render::plot(&file, &x, &y, out.as_ref(), format),
        Command::Figure {
            name,
            out,
            format,
            rig,
            set,
        } => commands::figure::run(&name, &out, format, rig.as_deref(), &set),
        Command::Export { target } => commands::export::run(&target),
        Command::Explain { name } => commands::explain::run(name.as_deref()),
        Command::Dyno { action } => commands::dyno::run(&action),
        Command::Paper { name, latex, bonds } => {
            commands::paper::run(name.as_deref(), latex, bonds)
        }
    };
    match outcome {
        Ok(status) => status.into(),
        Err(failure) => {
            eprintln!("{}", failure.message.trim_end());
            failure.status.into()
        }
    }
}
