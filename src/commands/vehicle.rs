//! `bondcell vehicle`: a vehicle on the road over a drive cycle;
//! `bondcell vehicle show`: its parameters as resolved.

use std::path::PathBuf;

use bondcell_sweep::{drive_road, road_model, JobError};
use bondcell_vehicle::{SocBalance, Summary, BALANCE_TOLERANCE};

use crate::commands::cycle;
use crate::commands::data::{self, DataArgs};
use crate::commands::path::{self, PathArgs};
use crate::exit::{Failure, Outcome, Status};
use crate::output::OutputSet;

/// Flags of `vehicle`.
#[derive(Clone, Debug, clap::Args)]
pub struct VehicleArgs {
    /// The vehicle and overrides.
    #[command(flatten)]
    pub data: DataArgs,
    /// A standard cycle (see `cycle list`) or a CSV file.
    #[arg(long, default_value = "udds")]
    pub cycle: String,
    /// Speed unit of a CSV cycle (default km/h; not for standard cycles).
    #[arg(long, value_enum)]
    pub unit: Option<cycle::UnitFlag>,
    /// Period of the driver and powertrain controller (s); the same as
    /// --set controller.period=S.
    #[arg(long)]
    pub period: Option<f64>,
    /// Record interval of the CSV (s).
    #[arg(long, default_value_t = 0.1)]
    pub dt_out: f64,
    /// CSV file to write.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// JSON summary on standard output.
    #[arg(long)]
    pub json: bool,
    /// For a hybrid: iterate the start state of charge until the run ends
    /// where it began (net battery energy within 0.5 % of the fuel energy,
    /// as FASTSim does), so that the fuel figure needs no correction.
    #[arg(long)]
    pub balance_soc: bool,
    /// Solver and backend.
    #[command(flatten)]
    pub path: PathArgs,
}

/// Flags of `vehicle show`.
#[derive(Clone, Debug, clap::Args)]
pub struct ShowArgs {
    /// The vehicle data file (default: the paper's HEV).
    pub file: Option<PathBuf>,
    /// Override a parameter, PATH=VALUE (repeatable).
    #[arg(long, value_name = "PATH=VALUE")]
    pub set: Vec<String>,
    /// Machine-readable list.
    #[arg(long)]
    pub json: bool,
}

/// `vehicle show`.
pub fn show(a: &ShowArgs) -> Outcome {
    let set: Vec<&str> = a.set.iter().map(String::as_str).collect();
    let v = data::vehicle(a.file.as_deref(), &set)?;
    data::show(&v.parameters, a.json);
    Ok(Status::Ok)
}

/// A positive number of seconds, or a usage error naming the flag.
pub fn positive_seconds(flag: &str, x: f64) -> Result<f64, Failure> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(Failure::usage(format!(
            "bondcell: {flag} must be a positive number of seconds, not {x}"
        )))
    }
}

/// Run `vehicle`.
pub fn run(a: &VehicleArgs) -> Outcome {
    let dt_out = positive_seconds("--dt-out", a.dt_out)?;
    let mut set: Vec<String> = a.data.set.clone();
    set.extend(data::period_override(
        "--period",
        a.period,
        "controller.period",
        false,
    )?);
    let (vset, cset) = data::split_overrides(&set);
    if let Some(c) = cset.first() {
        return Err(Failure::usage(format!(
            "bondcell vehicle: `--set {c}` is a test cell's parameter; `vehicle` runs on the road (use `bondcell cell`)"
        )));
    }
    let vehicle = data::vehicle(a.data.vehicle.as_deref(), &vset)?.spec;
    let c = cycle::resolve(&a.cycle, a.unit)?;
    let choice = a.path.choice("vehicle")?;
    if a.balance_soc && (vehicle.battery.is_none() || vehicle.engine.fuel.is_none()) {
        return Err(Failure::usage(
            "bondcell vehicle: --balance-soc balances a hybrid's battery against its fuel; this vehicle has no battery or no fuel model".to_string(),
        ));
    }
    let failed = |e: JobError| Failure::model(format!("bondcell vehicle: {e}"));
    let model = road_model(&vehicle, &choice).map_err(failed)?;
    let road = drive_road(&model, &c, dt_out, a.balance_soc, &choice).map_err(failed)?;
    let run = &road.run;
    if let Some(path) = &a.out {
        let mut set = OutputSet::new();
        set.add(path, run.to_csv());
        set.commit("bondcell vehicle")?;
    }
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&road.summary()).unwrap_or_default()
        );
    } else {
        print_summary(&run.summary);
        path::print("path", &road.ran);
        if let Some(b) = &road.balance {
            print_balance(b);
        }
    }
    Ok(Status::Ok)
}

fn print_balance(b: &SocBalance) {
    if b.balanced {
        println!(
            "  start charge {:.4} (found in {} run{}) ends at {:.4}: net battery energy within {} % of the fuel energy, as FASTSim balances",
            b.start_soc,
            b.runs,
            if b.runs == 1 { "" } else { "s" },
            b.end_soc,
            100.0 * BALANCE_TOLERANCE
        );
    } else {
        println!(
            "  start charge: not balanced after {} runs (start {:.4}, end {:.4}); use the corrected figure above",
            b.runs, b.start_soc, b.end_soc
        );
    }
}

fn print_summary(s: &Summary) {
    let e = &s.energies;
    println!(
        "{} on {}: {:.3} km in {:.0} s",
        s.vehicle, s.cycle, s.distance_km, s.duration_s
    );
    if let Some(t) = &s.tolerance {
        println!(
            "  trace: max speed error {:.3} km/h, {} EPA violations (±2 mph, ±1 s)",
            s.max_speed_error_kmh,
            t.violation_count()
        );
    }
    if let Some(q) = &s.drive_quality {
        println!(
            "  drive quality (SAE J2951): RMS speed error {:.3} km/h, inertial work {:+.2} %, energy {:+.2} %, distance {:+.2} %, energy economy {:+.2} %",
            q.rmsse_kmh,
            100.0 * q.iwr,
            100.0 * q.er,
            100.0 * q.dr,
            100.0 * q.eer
        );
    }
    if let Some(f) = &s.fuel {
        println!(
            "  fuel: {:.1} g, {:.3} L, {:.2} L/100 km, {:.1} mpg (US), {:.0} g CO₂/km; engine mean efficiency {:.1} %",
            f.grams,
            f.litres,
            f.l_per_100km,
            f.mpg_us,
            f.co2_g_per_km,
            100.0 * f.engine_efficiency
        );
        if let Some(c) = &f.charge {
            println!(
                "  battery: net energy {:+.1} kJ = {:.2} % of the fuel energy ({}); corrected to a balanced battery: {:.2} L/100 km, {:.1} mpg",
                c.net_energy_j / 1e3,
                100.0 * c.relative_to_fuel,
                if c.charge_sustaining { "charge-sustaining by SAE J1711's 1 %" } else { "not charge-sustaining by SAE J1711's 1 %; --balance-soc iterates the start charge" },
                c.corrected_l_per_100km,
                c.corrected_mpg_us
            );
        }
    }
    let losses = [
        ("brakes", e.brakes),
        ("rolling", e.rolling),
        ("aero", e.aero),
        ("grade", e.grade),
        ("launch device", e.launch_device),
        ("gearbox", e.gearbox),
        ("accessories", e.accessories),
    ];
    let listed: Vec<String> = losses
        .iter()
        .filter(|(_, x)| *x != 0.0)
        .map(|(n, x)| format!("{n} {:.1}", x / 1e3))
        .collect();
    println!(
        "  energy (kJ): engine {:.1}, motor {:.1}{}; {}; kinetic change {:.1}; balance residual {:.2e} of the energy moved",
        e.ice / 1e3,
        e.em / 1e3,
        if e.generator != 0.0 {
            format!(", generator {:.1}", e.generator / 1e3)
        } else {
            String::new()
        },
        listed.join(", "),
        e.kinetic / 1e3,
        e.relative_residual
    );
    if s.soc_start.is_finite() {
        println!(
            "  battery: state of charge {:.3} → {:.3}",
            s.soc_start, s.soc_end
        );
    }
    println!(
        "  {} gear shifts; engine inside its full-load curve: {}",
        s.gear_shifts,
        if s.engine_within_limits { "yes" } else { "no" }
    );
}
