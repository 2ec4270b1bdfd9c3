//! The figures of a run, as the command line's JSON summaries give them
//! (`bondcell simulate --json`, `vehicle --json`, `cell --json`): the
//! command line prints these very values, so a job's summary and the
//! command's agree to the bit.

use bondcell_cell::CellRun;
use bondcell_spec::{CellSpec, EmulationMode, TorqueReading};
use bondcell_vehicle::{SocBalance, Summary as RoadSummary, BALANCE_TOLERANCE};
use serde_json::{json, Value};

/// A number for JSON: NaN and infinities (a car without a battery has no
/// state of charge) become null.
fn num(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

/// The summary with how its start charge was found.
pub fn with_balance(mut summary: Value, balance: Option<SocBalance>) -> Value {
    let b = match balance {
        Some(b) => json!({
            "method": "start_soc_iterated",
            "runs": b.runs,
            "start_soc": b.start_soc,
            "end_soc": b.end_soc,
            "balanced": b.balanced,
            "tolerance_of_fuel_energy": BALANCE_TOLERANCE,
        }),
        None => json!({"method": "none"}),
    };
    if let Value::Object(m) = &mut summary {
        m.insert("soc_balance".into(), b);
    }
    summary
}

/// The fuel object of the summary.
fn fuel_json(s: &RoadSummary) -> Value {
    let Some(f) = &s.fuel else {
        return Value::Null;
    };
    let charge = f.charge.as_ref().map(|c| {
        json!({
            "net_battery_energy_j": c.net_energy_j,
            "relative_to_fuel_energy": c.relative_to_fuel,
            "charge_sustaining_j1711": c.charge_sustaining,
            "corrected_grams": c.corrected_grams,
            "corrected_l_per_100km": num(c.corrected_l_per_100km),
            "corrected_mpg_us": num(c.corrected_mpg_us),
        })
    });
    json!({
        "grams": f.grams,
        "litres": f.litres,
        "l_per_100km": num(f.l_per_100km),
        "mpg_us": num(f.mpg_us),
        "co2_g_per_km": num(f.co2_g_per_km),
        "fuel_energy_j": f.fuel_energy_j,
        "mean_engine_efficiency": num(f.engine_efficiency),
        "charge_correction": charge,
    })
}

/// A road run's summary as `bondcell vehicle --json` prints it (and as
/// the `road` object of a cell run's).
pub fn vehicle_json(s: &RoadSummary) -> Value {
    let e = &s.energies;
    let quality = s.drive_quality.as_ref().map(|q| {
        json!({"rmsse_kmh": q.rmsse_kmh, "iwr": q.iwr, "ascr": q.ascr, "er": q.er, "dr": q.dr, "eer": q.eer})
    });
    let tolerance = s.tolerance.as_ref().map(|t| {
        json!({
            "violations": t.violation_count(),
            "time_out_of_band_s": t.time_out_of_band_s,
            "passes": t.passes(),
        })
    });
    json!({
        "vehicle": s.vehicle,
        "cycle": s.cycle,
        "duration_s": s.duration_s,
        "distance_km": s.distance_km,
        "max_speed_error_kmh": s.max_speed_error_kmh,
        "trace_tolerance": tolerance,
        "drive_quality_j2951": quality,
        "fuel": fuel_json(s),
        "energy_j": {
            "ice": e.ice, "em": e.em, "generator": e.generator, "brakes": e.brakes, "rolling": e.rolling, "aero": e.aero,
            "grade": e.grade, "launch_device": e.launch_device, "gearbox": e.gearbox, "accessories": e.accessories,
            "kinetic_change": e.kinetic, "battery_terminals": e.battery,
        },
        "energy_balance_residual_j": e.residual,
        "energy_balance_relative": e.relative_residual,
        "soc_start": num(s.soc_start),
        "soc_end": num(s.soc_end),
        "gear_shifts": s.gear_shifts,
        "engine_within_limits": s.engine_within_limits,
        "steps": s.steps,
        "events": s.events,
    })
}

/// How the cell controller emulates the road, in words.
pub fn mode_text(mode: &EmulationMode, cell: &CellSpec) -> String {
    match *mode {
        EmulationMode::InverseDynamics => "inverse dynamics (eq. 5)".to_string(),
        EmulationMode::VirtualVehicle { kp, ki } => {
            format!("virtual vehicle (kp = {kp} N·m·s/rad, ki = {ki} N·m/rad)")
        }
        EmulationMode::TwoMass {
            powertrain_inertia,
            stiffness,
            damping,
        } => {
            let rig = if stiffness.is_finite() {
                format!("shaft {stiffness} N·m/rad, {damping} N·m·s/rad, powertrain {powertrain_inertia} kg·m²")
            } else {
                format!("rigid shaft, powertrain {powertrain_inertia} kg·m²")
            };
            match bondcell_cellctl::Mode::two_mass(
                cell.machine.inertia,
                cell.period(),
                powertrain_inertia,
                stiffness,
                damping,
            ) {
                bondcell_cellctl::Mode::TwoMass(t) => format!(
                    "two-mass controller ({rig}; observer {} rad/s, kp = {} N·m·s/rad, ki = {} N·m/rad)",
                    t.bandwidth, t.kp, t.ki
                ),
                _ => format!("two-mass controller ({rig})"),
            }
        }
    }
}

/// Where the map of `cell stability` (Table II cell, 0.5 kg·m² beyond a
/// shaft of 10²–10⁶ N·m/rad) calls this cell's controller unstable, in
/// words; `None` where it is stable over the whole map, or where the map
/// does not apply (another rate than its current loop divides, a loss it
/// does not model).
///
/// It reads only `cell.rate`, `cell.mode` and `cell.torque`
/// ([`stability_key`]).
pub fn unstable_region(cell: &CellSpec) -> Option<String> {
    use bondcell_cell::extended::{log_space, point_loop, MapConfig, Variant, VirtualGains};
    let mut config = MapConfig::table_ii(0.5);
    config.stiffness = log_space(1e2, 1e6, 17);
    config.rates = vec![cell.rate];
    let sensor = matches!(cell.torque, TorqueReading::Sensor);
    let (mode, variant) = match cell.mode {
        EmulationMode::InverseDynamics => (
            "eq. (5)",
            Variant::of(&bondcell_cellctl::Mode::InverseDynamics, sensor),
        ),
        EmulationMode::VirtualVehicle { kp, ki } => {
            config.virtual_gains = VirtualGains::Fixed(kp, ki);
            (
                "the virtual vehicle",
                Variant::of(&bondcell_cellctl::Mode::VirtualVehicle { kp, ki }, sensor),
            )
        }
        EmulationMode::TwoMass { .. } => (
            "the two-mass controller",
            if sensor {
                Variant::TwoMassSensor
            } else {
                Variant::TwoMassObserver
            },
        ),
    };
    if let TorqueReading::Observer(tau) = cell.torque {
        config.tau = bondcell_cell::extended::ObserverTau::Fixed(tau);
    }
    // The modes of this variant alone: stability is the eigenvalues'
    // (the margins and the other variants the map has cost a frequency
    // sweep each and are not reported here).
    let mut bad = Vec::new();
    for &k in &config.stiffness {
        if !point_loop(&config, k, cell.rate, variant)
            .ok()?
            .modes
            .stable()
        {
            bad.push(k);
        }
    }
    let (lo, hi) = (bad.first()?, bad.last()?);
    Some(format!(
        "warning: at {:.0} Hz {mode} ({}) is unstable on a compliant shaft of {lo:.2e}–{hi:.2e} N·m/rad to a 0.5 kg·m² powertrain ({} of {} stiffnesses of the map, `bondcell cell stability`); this run's shaft is rigid",
        cell.rate,
        if sensor { "torque sensor" } else { "sensorless" },
        bad.len(),
        config.stiffness.len()
    ))
}

/// What [`unstable_region`] reads of a cell, as a key: two cells with the
/// same key have the same warning.
pub fn stability_key(cell: &CellSpec) -> String {
    format!("{:?}|{:?}|{:?}", cell.rate, cell.mode, cell.torque)
}

/// A cell run's summary as `bondcell cell --json` prints it.
pub fn cell_json(run: &CellRun, cell: &CellSpec) -> Value {
    cell_json_warned(run, cell, unstable_region(cell))
}

/// The same with the cell's [`unstable_region`] given: it depends only
/// on the cell's rate, mode and torque reading, and costs more than a
/// short run (a stability map of 17 shafts), so the runs of a sweep on
/// one controller compute it once.
pub fn cell_json_warned(
    run: &CellRun,
    cell: &CellSpec,
    stability_warning: Option<String>,
) -> Value {
    // One pass over the run's commands (1.4 M on UDDS at 1 kHz).
    let limits = run.limits();
    let k = &run.comparison;
    let e = &run.energy;
    json!({
        "cycle": run.road.summary.cycle,
        "vehicle": run.road.summary.vehicle,
        "cell": cell.name,
        "cell_controller_hz": cell.rate,
        "torque_source": match cell.torque { TorqueReading::Sensor => "sensor".to_string(), TorqueReading::Observer(tau) => format!("observer (tau = {tau} s)") },
        "mode": mode_text(&cell.mode, cell),
        "stability_warning": stability_warning,
        "max_speed_error_kmh": k.max_speed_error_kmh,
        "rms_speed_error_kmh": k.rms_speed_error_kmh,
        "rms_torque_error_nm": k.rms_torque_error_nm,
        "max_torque_error_nm": k.max_torque_error_nm,
        "energy_j": {
            "powertrain_output": e.powertrain_output,
            "absorbed_by_cell": e.absorbed_at_shaft,
            "delivered_by_cell": e.delivered_at_shaft,
            "returned_to_grid": e.returned_to_grid,
            "drawn_from_grid": e.drawn_from_grid,
        },
        "recovered_share_of_powertrain_output": e.recovered_share,
        "cell_limits": {
            "torque_limited_s": limits.torque_limited_s,
            "power_limited_s": limits.power_limited_s,
            "first_limited_at_s": limits.first_limited_at,
            "tripped": limits.trips.is_tripped(),
        },
        "road": vehicle_json(&run.road.summary),
    })
}

/// What one job gives: its JSON summary, the same object the command line
/// prints with `--json`. A figure is named by its path in that object,
/// the keys joined by dots: `fuel.l_per_100km`, `road.energy_j.ice`,
/// `final.C1.q` (a name with dots of its own stays whole after its
/// object's key).
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    json: Value,
}

impl Summary {
    /// A summary of this JSON object.
    pub fn new(json: Value) -> Summary {
        Summary { json }
    }

    /// The JSON object.
    pub fn json(&self) -> &Value {
        &self.json
    }

    /// The JSON object, taken.
    pub fn into_json(self) -> Value {
        self.json
    }

    /// Every figure that is a number, a boolean, a string or null (lists,
    /// such as a model's `columns`, are left out), by dotted path, in the
    /// order of the object.
    pub fn figures(&self) -> Vec<(String, Value)> {
        let mut out = Vec::new();
        flatten("", &self.json, &mut out);
        out
    }

    /// The figure at a dotted path.
    pub fn figure(&self, path: &str) -> Option<Value> {
        self.figures()
            .into_iter()
            .find(|(p, _)| p == path)
            .map(|(_, v)| v)
    }
}

/// The leaves of `v` under `prefix`, objects walked in their order
/// (a stack of iterators: no recursion on user data's depth).
fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, Value)>) {
    let mut stack: Vec<(String, serde_json::map::Iter<'_>)> = Vec::new();
    match v {
        Value::Object(m) => stack.push((prefix.to_string(), m.iter())),
        Value::Array(_) => {}
        leaf => out.push((prefix.to_string(), leaf.clone())),
    }
    while let Some((path, iter)) = stack.last_mut() {
        let Some((key, value)) = iter.next() else {
            stack.pop();
            continue;
        };
        let here = if path.is_empty() {
            key.clone()
        } else {
            format!("{path}.{key}")
        };
        match value {
            Value::Object(m) => stack.push((here, m.iter())),
            Value::Array(_) => {}
            leaf => out.push((here, leaf.clone())),
        }
    }
}
