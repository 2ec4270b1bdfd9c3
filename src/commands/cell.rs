//! `bondcell cell`: the HEV powertrain on the test cell, against the road;
//! `bondcell cell derive`: the control law from the bond graphs.

use std::path::Path;

use bondcell_cell::{
    cell_for_law, derive_law, road_for_law, run_on_cell, CellOptions, CellRun, CellSpec,
};
use bondcell_cellctl::{Mode, TorqueSource};
use bondcell_expr::Notation;
use bondcell_plot::{Figure, Panel};
use bondcell_sim::write_atomically;
use bondcell_vehicle::Vehicle;
use serde_json::json;

use crate::commands::{cycle, vehicle};
use crate::exit::{Failure, Outcome, Status};

/// Settings of `cell`.
#[derive(Clone, Debug)]
pub struct Options {
    /// Cycle name or file.
    pub cycle: String,
    /// Speed unit of a file.
    pub unit: String,
    /// Cell controller period (s).
    pub period: f64,
    /// Observer time constant: sensorless when given.
    pub observer: Option<f64>,
    /// `virtual` (robust, the default) or `eq5` (inverse dynamics only).
    pub mode: String,
    /// Virtual-vehicle gains (kp, ki).
    pub gains: Option<(f64, f64)>,
    /// Output directory.
    pub out: Option<std::path::PathBuf>,
    /// JSON summary on standard output.
    pub json: bool,
}

/// Run the powertrain on the cell.
pub fn run(o: &Options) -> Outcome {
    if !(o.period.is_finite() && o.period > 0.0) {
        return Err(Failure::usage(
            "bondcell cell: --period must be a positive number of seconds",
        ));
    }
    let c = cycle::resolve(&o.cycle, cycle::unit(&o.unit)?)?;
    let options = CellOptions {
        cell_period: o.period,
        source: match o.observer {
            Some(tau) => TorqueSource::Observer { tau },
            None => TorqueSource::Sensor,
        },
        mode: match (o.mode.as_str(), o.gains) {
            ("eq5", _) => Mode::InverseDynamics,
            ("virtual", Some((kp, ki))) => Mode::VirtualVehicle { kp, ki },
            ("virtual", None) => bondcell_cell::ROBUST,
            (other, _) => {
                return Err(Failure::usage(format!(
                    "bondcell cell: unknown mode `{other}` (virtual or eq5)"
                )))
            }
        },
        ..CellOptions::default()
    };
    let run = run_on_cell(&Vehicle::default(), &c, &options)
        .map_err(|e| Failure::model(format!("bondcell cell: {e}")))?;
    let summary = summary_json(&run, &options);
    if let Some(dir) = &o.out {
        std::fs::create_dir_all(dir).map_err(|e| {
            Failure::usage(format!(
                "bondcell cell: cannot create `{}`: {e}",
                dir.display()
            ))
        })?;
        let stem = c.name().to_lowercase().replace(['-', ' '], "_");
        let write = |name: &str, bytes: &[u8]| {
            write_atomically(&dir.join(name), bytes)
                .map_err(|e| Failure::usage(format!("bondcell cell: {e}")))
        };
        write(&format!("cell_{stem}.csv"), run.to_csv().as_bytes())?;
        write(
            &format!("cell_{stem}.json"),
            serde_json::to_string_pretty(&summary)
                .unwrap_or_default()
                .as_bytes(),
        )?;
        let png = dir.join(format!("cell_{stem}.png"));
        figure(&run, c.name(), &options.mode)
            .write_png(&png, 1400, 1000)
            .map_err(|e| Failure::usage(format!("bondcell cell: {e}")))?;
        eprintln!(
            "{}: cell_{stem}.csv, cell_{stem}.json and cell_{stem}.png written to {}",
            c.name(),
            dir.display()
        );
    }
    if o.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&summary).unwrap_or_default()
        );
    } else {
        let k = &run.comparison;
        let e = &run.energy;
        println!(
            "{} on the test cell (controller at {:.0} Hz), against the road:",
            c.name(),
            1.0 / o.period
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
            "  energy: powertrain put out {:.1} kJ; the cell absorbed {:.1} kJ and returned {:.1} kJ to the grid ({:.0} %), drew {:.1} kJ",
            e.powertrain_output / 1e3,
            e.absorbed_at_shaft / 1e3,
            e.returned_to_grid / 1e3,
            100.0 * e.recovered_share,
            e.drawn_from_grid / 1e3
        );
    }
    Ok(Status::Ok)
}

/// How the cell controller emulates the road, in words.
fn mode_text(mode: &Mode) -> String {
    match *mode {
        Mode::InverseDynamics => "inverse dynamics (eq. 5)".to_string(),
        Mode::VirtualVehicle { kp, ki } => format!("virtual vehicle (kp = {kp}, ki = {ki})"),
    }
}

/// Fig. 7-style picture of a cell run under the controller `mode`.
pub fn figure(run: &CellRun, cycle: &str, mode: &Mode) -> Figure {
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
        .panel(Panel::new("Torque [N·m]").title("(c) cell motor/generator torque").series("cell machine", &t, &col("T_cell")))
        .caption(format!(
            "Cell: J_cell = 0.252 kg·m², R1cell = 1.2 N·m·s/rad (Table II), controlled at the cell controller's rate by {}{}; road: Fig. 3 with Table I.",
            mode_text(mode),
            match mode {
                Mode::InverseDynamics => "",
                Mode::VirtualVehicle { .. } => ", eq. (5) its feed-forward",
            }
        ))
}

fn summary_json(run: &CellRun, o: &CellOptions) -> serde_json::Value {
    let k = &run.comparison;
    let e = &run.energy;
    json!({
        "cycle": run.road.summary.cycle,
        "cell_controller_hz": 1.0 / o.cell_period,
        "torque_source": match o.source { TorqueSource::Sensor => "sensor".to_string(), TorqueSource::Observer { tau } => format!("observer (tau = {tau} s)") },
        "mode": mode_text(&o.mode),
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
        "recovered_share": e.recovered_share,
        "road": vehicle::summary_json(&run.road.summary),
    })
}

/// `cell derive`: print the law derived from the road and cell graphs.
pub fn derive(road_file: Option<&Path>, cell_file: Option<&Path>, as_json: bool) -> Outcome {
    let road = match road_file {
        Some(p) => crate::model_file::load(p)?.graph,
        None => road_for_law(&Vehicle::default()).map_err(|e| Failure::model(e.to_string()))?,
    };
    let cell = match cell_file {
        Some(p) => crate::model_file::load(p)?.graph,
        None => cell_for_law(&CellSpec::default()).map_err(|e| Failure::model(e.to_string()))?,
    };
    let (road_shaft, cell_shaft) = ("shaft", "PWT");
    let law = derive_law(&road, road_shaft, &cell, cell_shaft, "T_pwt", "T_cell")
        .map_err(|e| Failure::model(format!("bondcell cell derive: {e}")))?;
    let text = law.display(Notation::Text, "T_cell");
    let latex = law.display(Notation::Latex, "T_cell");
    if as_json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({"law": text, "latex": latex})).unwrap_or_default()
        );
    } else {
        println!("Matching the shaft accelerations of the road and the cell (eq. 4) gives the cell torque:\n\n  {text}\n\nLaTeX:\n  {latex}");
    }
    Ok(Status::Ok)
}

/// `cell stability`: the stability map of the extended cell (Fig. 9 with
/// the fix) against shaft stiffness and controller rate.
pub fn stability(powertrain_inertia: f64, out: Option<&Path>) -> Outcome {
    if !(powertrain_inertia.is_finite() && powertrain_inertia > 0.0) {
        return Err(Failure::usage(
            "bondcell cell stability: --powertrain-inertia must be a positive number of kg·m²",
        ));
    }
    let config = bondcell_cell::MapConfig::table_ii(powertrain_inertia);
    let map = bondcell_cell::stability_map(&config)
        .map_err(|e| Failure::model(format!("bondcell cell stability: {e}")))?;
    println!("{}", map.table(1));
    if let Some(dir) = out {
        std::fs::create_dir_all(dir).map_err(|e| {
            Failure::usage(format!(
                "bondcell cell stability: cannot create `{}`: {e}",
                dir.display()
            ))
        })?;
        write_atomically(&dir.join("stability.csv"), map.to_csv().as_bytes())
            .map_err(|e| Failure::usage(e.to_string()))?;
        bondcell_cell::stability_figure(&map)
            .write_png(dir.join("stability.png"), 1400, 1000)
            .map_err(|e| Failure::usage(format!("bondcell cell stability: {e}")))?;
        eprintln!(
            "stability.csv and stability.png written to {}",
            dir.display()
        );
    }
    Ok(Status::Ok)
}
