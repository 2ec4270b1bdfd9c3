//! `bondcell cell`: the HEV powertrain on the test cell, against the road;
//! `bondcell cell derive`: the control law from the bond graphs.

use std::path::{Path, PathBuf};

use bondcell_cell::{cell_for_law, derive_law, road_for_law, CellRun, LimitReport};
use bondcell_cellctl::Fault;
use bondcell_expr::Notation;
use bondcell_plot::{Figure, Panel};
use bondcell_spec::{CellSpec, EmulationMode, TorqueReading};
use bondcell_sweep::drive_cell;
use bondcell_sweep::summary::{mode_text, unstable_region};
use serde_json::json;

use crate::commands::data::{self, DataArgs};
use crate::commands::path::{self, PathArgs};
use crate::commands::{cycle, vehicle};
use crate::exit::{Failure, Outcome, Status};
use crate::output::OutputSet;

/// The emulation modes, as `--mode` takes them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ModeFlag {
    /// Eq. (5) as feed-forward plus a speed PI on a virtual vehicle.
    Virtual,
    /// Eq. (5) alone: inverse dynamics, as in the paper.
    Eq5,
    /// For a compliant shaft: an observer of the powertrain torque from
    /// the cell's speed and torque (two-mass model), eq. (5) for
    /// everything that turns, a virtual vehicle and a speed PI (gains of
    /// its rule; --gains do not apply).
    TwoMass,
}

/// Flags of `cell`.
#[derive(Clone, Debug, clap::Args)]
pub struct CellArgs {
    /// The vehicle and overrides.
    #[command(flatten)]
    pub data: DataArgs,
    /// Test cell data file (TOML; default: the paper's cell of Table II,
    /// cells/paper_cell.toml).
    #[arg(long, value_name = "FILE.toml")]
    pub cell: Option<PathBuf>,
    /// A standard cycle (see `cycle list`) or a CSV file.
    #[arg(long, default_value = "udds")]
    pub cycle: String,
    /// Speed unit of a CSV cycle (default km/h; not for standard cycles).
    #[arg(long, value_enum)]
    pub unit: Option<cycle::UnitFlag>,
    /// Cell controller period (s); the same as --set cell.rate=1/S.
    #[arg(long)]
    pub period: Option<f64>,
    /// Sensorless: observe the powertrain torque (eq. 6) with this filter
    /// time constant (s). 0.001 follows the engine's torque step at idle;
    /// 0.005 filters an encoder's quantisation more but may make the speed
    /// dither there.
    #[arg(long)]
    pub observer: Option<f64>,
    /// How the cell emulates the road (default: the cell file's).
    #[arg(long, value_enum)]
    pub mode: Option<ModeFlag>,
    /// Gains of the virtual-vehicle PI, KP,KI (N·m·s/rad, N·m/rad).
    #[arg(long, value_parser = parse_pair)]
    pub gains: Option<(f64, f64)>,
    /// Record interval (s).
    #[arg(long, default_value_t = 0.1)]
    pub dt_out: f64,
    /// Directory for the CSV, the JSON summary and the plot.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// JSON summary on standard output.
    #[arg(long)]
    pub json: bool,
    /// Solver and backend (of the road run and the cell run).
    #[command(flatten)]
    pub path: PathArgs,
}

/// `KP,KI`.
pub fn parse_pair(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s.split_once(',').ok_or("write KP,KI")?;
    let num = |x: &str| {
        x.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("`{x}` is not a finite number"))
    };
    Ok((num(a)?, num(b)?))
}

/// The convenience flags as overrides of the cell file.
fn flag_overrides(a: &CellArgs) -> Result<Vec<String>, Failure> {
    let mut set = Vec::new();
    set.extend(data::period_override(
        "--period",
        a.period,
        "cell.rate",
        true,
    )?);
    if let Some(tau) = a.observer {
        vehicle::positive_seconds("--observer", tau)?;
        set.push("cell.controller.torque_source=observer".into());
        set.push(format!("cell.controller.observer_time_constant={tau}"));
    }
    match a.mode {
        Some(ModeFlag::Eq5) => {
            if a.gains.is_some() {
                return Err(Failure::usage(
                    "bondcell cell: --gains are the virtual vehicle's; --mode eq5 has no speed loop to use them",
                ));
            }
            set.push("cell.controller.mode=inverse_dynamics".into());
        }
        Some(ModeFlag::Virtual) => set.push("cell.controller.mode=virtual_vehicle".into()),
        Some(ModeFlag::TwoMass) => {
            if a.gains.is_some() {
                return Err(Failure::usage(
                    "bondcell cell: --gains are the virtual vehicle's; --mode two-mass takes its gains from its design rule",
                ));
            }
            set.push("cell.controller.mode=two_mass".into());
        }
        None => {}
    }
    if let Some((kp, ki)) = a.gains {
        set.push(format!("cell.controller.kp={kp}"));
        set.push(format!("cell.controller.ki={ki}"));
    }
    Ok(set)
}

/// Run the powertrain on the cell.
pub fn run(a: &CellArgs) -> Outcome {
    let dt_out = vehicle::positive_seconds("--dt-out", a.dt_out)?;
    let mut set = a.data.set.clone();
    set.extend(flag_overrides(a)?);
    let (vset, cset) = data::split_overrides(&set);
    let vehicle = data::vehicle(a.data.vehicle.as_deref(), &vset)?.spec;
    let cell = data::cell(a.cell.as_deref(), &cset)?.spec;
    let c = cycle::resolve(&a.cycle, a.unit)?;
    let choice = a.path.choice("cell")?;
    // Computed once, for standard error and the summary: a stability map.
    let warning = unstable_region(&cell);
    if let Some(w) = &warning {
        eprintln!("bondcell cell: {w}");
    }
    let drive = drive_cell(&vehicle, &cell, &c, dt_out, &choice)
        .map_err(|e| Failure::model(format!("bondcell cell: {e}")))?;
    let summary = drive.summary(&cell, warning);
    let run = &drive.run;
    if let Some(dir) = &a.out {
        write_outputs(dir, run, &cell, c.name(), &summary)?;
    }
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&summary).unwrap_or_default()
        );
    } else {
        print_summary(run, &cell, c.name());
        path::print("road run", &drive.road);
        path::print("cell run", &drive.cell);
    }
    Ok(Status::Ok)
}

/// The CSV, the JSON summary and the plot of a cell run in `dir`.
fn write_outputs(
    dir: &Path,
    run: &CellRun,
    cell: &CellSpec,
    cycle: &str,
    summary: &serde_json::Value,
) -> Result<(), Failure> {
    std::fs::create_dir_all(dir).map_err(|e| {
        Failure::usage(format!(
            "bondcell cell: cannot create `{}`: {e}",
            dir.display()
        ))
    })?;
    let stem = cycle.to_lowercase().replace(['-', ' '], "_");
    // Rendered first, written as one set.
    let png = figure(run, cycle, cell)
        .to_png(1400, 1000)
        .map_err(|e| Failure::usage(format!("bondcell cell: {e}")))?;
    let mut set = OutputSet::new();
    set.add(dir.join(format!("cell_{stem}.csv")), run.to_csv());
    set.add(
        dir.join(format!("cell_{stem}.json")),
        serde_json::to_string_pretty(summary).unwrap_or_default(),
    );
    set.add(dir.join(format!("cell_{stem}.png")), png);
    let names = set.names();
    set.commit("bondcell cell")?;
    eprintln!("{cycle}: {names} written to {}", dir.display());
    Ok(())
}

fn print_summary(run: &CellRun, cell: &CellSpec, cycle: &str) {
    let k = &run.comparison;
    let e = &run.energy;
    println!(
        "{} on {} ({cycle}), {}, {}, against the road:",
        run.road.summary.vehicle,
        cell.name,
        mode_name(&cell.mode),
        match cell.torque {
            TorqueReading::Sensor => "torque sensor",
            TorqueReading::Observer(_) => "sensorless",
        }
    );
    println!(
        "  controller: {} at {:.0} Hz, {}",
        mode_text(&cell.mode, cell),
        cell.rate,
        source_text(&cell.torque, &cell.mode)
    );
    println!(
        "  speed error: max {:.5} km/h, RMS {:.5} km/h",
        k.max_speed_error_kmh, k.rms_speed_error_kmh
    );
    println!(
        "  powertrain torque error: RMS {:.4} N·m, max {:.4} N·m",
        k.rms_torque_error_nm, k.max_torque_error_nm
    );
    println!(
        "  energy: the powertrain put {:.1} kJ into the shaft; the cell machine absorbed {:.1} kJ and returned {:.1} kJ to the grid ({:.0} % of the powertrain's output), drew {:.1} kJ",
        e.powertrain_output / 1e3,
        e.absorbed_at_shaft / 1e3,
        e.returned_to_grid / 1e3,
        100.0 * e.recovered_share,
        e.drawn_from_grid / 1e3
    );
    println!("  {}", limits_text(&run.limits(), cell));
}

/// The machine's limits over the run, in words: the emulation is exact
/// only inside them.
fn limits_text(l: &LimitReport, cell: &CellSpec) -> String {
    let mut parts = Vec::new();
    if l.torque_limited_s > 0.0 {
        parts.push(format!(
            "at its torque limit ({:.0} N·m) for {:.3} s",
            cell.machine.torque_limit, l.torque_limited_s
        ));
    }
    if l.power_limited_s > 0.0 {
        parts.push(format!(
            "at its power limit ({:.0} kW) for {:.3} s",
            cell.machine.power_limit / 1e3,
            l.power_limited_s
        ));
    }
    let mut text = match (parts.is_empty(), l.first_limited_at) {
        (true, _) | (_, None) => {
            "cell machine: inside its torque and power limits throughout".to_string()
        }
        (false, Some(t)) => format!(
            "cell machine: {} (first at t = {t:.3} s): the emulation is not exact there",
            parts.join(", ")
        ),
    };
    if l.trips.is_tripped() {
        let why: Vec<&str> = [
            (Fault::NON_FINITE_INPUT, "a measurement was not a number"),
            (Fault::OVERSPEED, "overspeed"),
            (
                Fault::TORQUE_READING,
                "a torque reading beyond its sane bound",
            ),
            (Fault::NUMERIC, "a value in the controller overflowed"),
        ]
        .iter()
        .filter(|(f, _)| l.trips.contains(*f))
        .map(|(_, w)| *w)
        .collect();
        text.push_str(&format!(
            "; TRIPPED ({}): the cell torque was set to zero",
            why.join(", ")
        ));
    }
    text
}

/// Where the powertrain torque came from, in words.
fn source_text(t: &TorqueReading, mode: &EmulationMode) -> String {
    match (*t, mode) {
        (TorqueReading::Sensor, EmulationMode::TwoMass { .. }) => {
            "the shaft torque sensor starts its observer".to_string()
        }
        (TorqueReading::Observer(_), EmulationMode::TwoMass { .. }) => {
            "sensorless (its observer reads the cell's speed and torque)".to_string()
        }
        (TorqueReading::Sensor, _) => "torque from the shaft sensor".to_string(),
        (TorqueReading::Observer(tau), _) => {
            format!("sensorless (observer of eq. 6, τ = {} ms)", tau * 1e3)
        }
    }
}

/// The mode's short name.
fn mode_name(mode: &EmulationMode) -> &'static str {
    match mode {
        EmulationMode::InverseDynamics => "eq. (5)",
        EmulationMode::VirtualVehicle { .. } => "virtual vehicle",
        EmulationMode::TwoMass { .. } => "two-mass controller",
    }
}

/// Fig. 7-style picture of a cell run on `cell`.
pub fn figure(run: &CellRun, cycle: &str, cell: &CellSpec) -> Figure {
    let (names, rows) = run.columns();
    let col = |n: &str| {
        let i = names.iter().position(|x| x == n).unwrap_or(0);
        rows.iter().map(|r| r[i]).collect::<Vec<f64>>()
    };
    let t = col("t");
    Figure::new(format!("HEV powertrain on the test cell, {cycle}"))
        .panel(
            Panel::new("Speed [km/h]")
                .title("(a) vehicle speed: on the road and emulated by the cell")
                .series("cycle", &t, &col("v_cycle_kmh"))
                .series("road", &t, &col("v_road_kmh"))
                .series("cell", &t, &col("v_cell_kmh")),
        )
        .panel(
            Panel::new("Torque [N·m]")
                .title("(b) powertrain torque at the wheels")
                .series("road", &t, &col("T_pwt_road"))
                .series("cell", &t, &col("T_pwt_cell")),
        )
        .panel(
            Panel::new("Torque [N·m]")
                .title("(c) cell motor/generator torque")
                .series("cell machine", &t, &col("T_cell")),
        )
        .caption(format!(
            "Cell: {}, J_cell = {} kg·m², loss {}, controlled at {:.0} Hz by {}{}, {}; road: {}.",
            cell.name,
            cell.machine.inertia,
            cell.machine.loss.describe(),
            cell.rate,
            mode_text(&cell.mode, cell),
            match cell.mode {
                EmulationMode::InverseDynamics => "",
                EmulationMode::VirtualVehicle { .. } | EmulationMode::TwoMass { .. } => {
                    ", eq. (5) its feed-forward"
                }
            },
            source_text(&cell.torque, &cell.mode),
            run.road.summary.vehicle
        ))
}

/// What a reader comparing the derived law with the paper's eq. (5) and
/// Table II needs to know (issue 12, item 19).
pub const PAPER_NOTES: [&str; 2] = [
    "eq. (5) prints the drag term as 1/2·ρ·C_w·A·(ḟ1cell·r_w)², with the cell's angular acceleration ḟ1cell where its speed f1cell is meant: the drag force goes with the square of the vehicle speed f1cell·r_w, as Table II's function computes it, 0.48*(speed*0.32)^2; the law above uses the speed",
    "Table II's function writes the rolling force as 165 N; Table I's k·M·g = 0.013·1300·9.8 N = 165.62 N, which bondcell uses (vehicles/paper_hev.toml); the 0.62 N (0.4 %) moves the cell torque by J_cell/(M·r_w)·0.62 N = 3.8e-4 N·m",
];

/// `cell derive`: print the law derived from the road and cell graphs.
pub fn derive(road_file: Option<&Path>, cell_file: Option<&Path>, as_json: bool) -> Outcome {
    let road = match road_file {
        Some(p) => crate::model_file::load(p)?.graph,
        None => {
            road_for_law(&bondcell_spec::paper_hev()).map_err(|e| Failure::model(e.to_string()))?
        }
    };
    let cell = match cell_file {
        Some(p) => crate::model_file::load(p)?.graph,
        None => {
            let v = bondcell_spec::paper_hev();
            cell_for_law(&bondcell_spec::paper_cell(), v.body.wheel_radius)
                .map_err(|e| Failure::model(e.to_string()))?
        }
    };
    let (road_shaft, cell_shaft) = ("shaft", "PWT");
    let law = derive_law(&road, road_shaft, &cell, cell_shaft, "T_pwt", "T_cell")
        .map_err(|e| Failure::model(format!("bondcell cell derive: {e}")))?;
    let text = law.display(Notation::Text, "T_cell");
    let latex = law.display(Notation::Latex, "T_cell");
    let notes = PAPER_NOTES;
    if as_json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({"law": text, "latex": latex, "notes": notes}))
                .unwrap_or_default()
        );
    } else {
        println!("Matching the shaft accelerations of the road and the cell (eq. 4) gives the cell torque:\n\n  {text}\n\nLaTeX:\n  {latex}\n\nAgainst the paper's eq. (5) and Table II:");
        for n in notes {
            println!("  - {n}");
        }
    }
    Ok(Status::Ok)
}

/// Flags of `cell stability`.
#[derive(Clone, Debug, clap::Args)]
pub struct StabilityArgs {
    /// Powertrain inertia on the far side of the shaft (kg·m²).
    #[arg(long, default_value_t = 0.5)]
    pub powertrain_inertia: f64,
    /// The two-mass controller's model error, J%,K%: it assumes the
    /// powertrain inertia and the shaft stiffness off by these percentages
    /// (e.g. -50,50: half the inertia, 1.5 times the stiffness).
    #[arg(long, value_parser = parse_pair, allow_hyphen_values = true)]
    pub model_error: Option<(f64, f64)>,
    /// Directory for stability.csv and stability.png.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// One JSON object per (rate, stiffness, mode, torque source) on
    /// standard output instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// `cell stability`: the stability map of the extended cell (Fig. 9 with
/// the fix) against shaft stiffness and controller rate.
pub fn stability(a: &StabilityArgs) -> Outcome {
    let powertrain_inertia = a.powertrain_inertia;
    if !(powertrain_inertia.is_finite() && powertrain_inertia > 0.0) {
        return Err(Failure::usage(
            "bondcell cell stability: --powertrain-inertia must be a positive number of kg·m²",
        ));
    }
    let mut config = bondcell_cell::MapConfig::table_ii(powertrain_inertia);
    if let Some((j, k)) = a.model_error {
        if !(j > -100.0 && k > -100.0) {
            return Err(Failure::usage(
                "bondcell cell stability: --model-error J%,K% must each be above -100 (an assumed inertia and stiffness above zero)",
            ));
        }
        config.assumed = (1.0 + j / 100.0, 1.0 + k / 100.0);
    }
    let map = bondcell_cell::stability_map(&config)
        .map_err(|e| Failure::model(format!("bondcell cell stability: {e}")))?;
    if a.json {
        let rows: Vec<serde_json::Value> = map
            .records()
            .iter()
            .map(|r| {
                json!({
                    "mode": r.mode,
                    "torque_source": r.torque_source,
                    "rate_hz": r.rate_hz,
                    "stiffness": r.stiffness,
                    "damping": finite(r.damping),
                    "gain_margin_db": finite(r.gain_margin_db),
                    "phase_margin_deg": finite(r.phase_margin_deg),
                    "stable": r.stable,
                    "kp": r.kp,
                    "ki": r.ki,
                    "rate_over_resonance": r.rate_over_resonance,
                    "assumed_inertia_factor": config.assumed.0,
                    "assumed_stiffness_factor": config.assumed.1,
                })
            })
            .collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&rows).unwrap_or_default()
        );
    } else {
        println!("{}", map.table(4));
    }
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir).map_err(|e| {
            Failure::usage(format!(
                "bondcell cell stability: cannot create `{}`: {e}",
                dir.display()
            ))
        })?;
        let png = bondcell_cell::stability_figure(&map)
            .to_png(1400, 1400)
            .map_err(|e| Failure::usage(format!("bondcell cell stability: {e}")))?;
        let mut set = OutputSet::new();
        set.add(dir.join("stability.csv"), map.to_csv());
        set.add(dir.join("stability.png"), png);
        set.commit("bondcell cell stability")?;
        eprintln!(
            "stability.csv and stability.png written to {}",
            dir.display()
        );
    }
    Ok(Status::Ok)
}

/// JSON has no infinity or NaN: a margin that does not exist (the phase
/// never reaches ±180°, `|L|` never crosses 1) is `null`.
fn finite(x: f64) -> serde_json::Value {
    if x.is_finite() {
        json!(x)
    } else {
        serde_json::Value::Null
    }
}
