//! `bondcell figure NAME`: the paper's figures, recomputed.

use std::path::Path;

use bondcell_cycles::StandardCycle;
use bondcell_plot::{Figure, Legend, Panel};
use bondcell_vehicle::{run_cycle, RunOptions, VehicleRun};

use crate::commands::render::Format;
use crate::exit::{Failure, Outcome, Status};
use crate::output::OutputSet;

/// The figures this command can make.
pub const FIGURES: [&str; 7] = [
    "fig4",
    "fig6",
    "fig7",
    "fig11",
    "fig12",
    "power_split",
    "series_map",
];

/// `figure NAME|all`; fig11 and fig12 on the rig file `rig` (Table III's
/// when `None`) with its `set` overrides.
pub fn run(
    name: &str,
    out_dir: &Path,
    format: Option<Format>,
    rig_file: Option<&Path>,
    set: &[String],
) -> Outcome {
    let format = Format::resolve(format, None)?;
    let names: Vec<&str> = if name == "all" {
        FIGURES.to_vec()
    } else {
        vec![name]
    };
    let uses_rig = names.iter().any(|n| matches!(*n, "fig11" | "fig12"));
    if !uses_rig && (rig_file.is_some() || !set.is_empty()) {
        return Err(Failure::usage(format!(
            "bondcell figure: --rig and --set apply to fig11 and fig12 only, not {name}"
        )));
    }
    // Read (and refuse, with its place) the rig file before anything runs.
    let rig_spec = if uses_rig {
        Some(rig_spec(rig_file, set)?)
    } else {
        None
    };
    std::fs::create_dir_all(out_dir).map_err(|e| {
        Failure::usage(format!(
            "bondcell figure: cannot create `{}`: {e}",
            out_dir.display()
        ))
    })?;
    // Every figure rendered first, then written as one set.
    let mut set = OutputSet::new();
    for n in names {
        let figure = match n {
            "fig4" => fig4()?,
            "fig6" => fig6()?,
            "fig7" => fig7()?,
            "power_split" => power_split()?,
            "series_map" => series_map()?,
            "fig11" | "fig12" => {
                let run = rig(rig_spec.as_ref())?;
                if n == "fig11" {
                    bondcell_cell::fig11(&run)
                } else {
                    bondcell_cell::fig12(&run)
                }
            }
            other => {
                return Err(Failure::usage(format!(
                    "bondcell figure: no figure `{other}` (there are: {}, all)",
                    FIGURES.join(", ")
                )))
            }
        };
        let path = out_dir.join(format!("{n}.{}", format.extension()));
        set.add(path, render(&figure, format)?);
    }
    let names = set.names();
    set.commit("bondcell figure")?;
    eprintln!("{names} written to {}", out_dir.display());
    Ok(Status::Ok)
}

fn render(figure: &Figure, format: Format) -> Result<Vec<u8>, Failure> {
    match format {
        Format::Svg => figure.to_svg_string().map(String::into_bytes),
        Format::Png => figure.to_png(1400, 1000),
    }
    .map_err(|e| Failure::usage(format!("bondcell figure: {e}")))
}

fn vehicle_run(cycle: StandardCycle) -> Result<VehicleRun, Failure> {
    run_cycle(
        &bondcell_spec::paper_hev(),
        &cycle.load(),
        &RunOptions::default(),
    )
    .map_err(|e| Failure::model(format!("bondcell figure: {e}")))
}

/// The run's columns by name.
fn columns(run: &VehicleRun) -> impl Fn(&str) -> Vec<f64> + '_ {
    let (names, rows) = run.columns();
    move |name: &str| {
        let i = names.iter().position(|n| n == name).unwrap_or(0);
        rows.iter().map(|r| r[i]).collect()
    }
}

/// Fig. 4: the HEV on the road over EUDC.
fn fig4() -> Result<Figure, Failure> {
    let run = vehicle_run(StandardCycle::Eudc)?;
    let col = columns(&run);
    let t = col("t");
    Ok(Figure::new("Fig. 4 — HEV powertrain on the road model, EUDC")
        .panel(
            Panel::new("Engine speed [rpm]")
                .title("(a) engine speed")
                .series("engine", &t, &col("engine_rpm")),
        )
        .panel(
            Panel::new("Gear")
                .title("(a) gear engaged, 1-5")
                .series("gear", &t, &col("gear"))
                .y_range(0.0, 6.0)
                .legend(Legend::Hidden),
        )
        .panel(
            Panel::new("Speed [km/h]")
                .title("(a') powertrain (vehicle) speed")
                .series("cycle", &t, &col("v_cycle_kmh"))
                .series("vehicle", &t, &col("v_kmh")),
        )
        .panel(
            Panel::new("Torque [N·m]")
                .title("(b) torque at the engine shaft")
                .series("total", &t, &col("T_total"))
                .series("ICE", &t, &col("T_ice"))
                .series("EM", &t, &col("T_em")),
        )
        .caption(
            "Paper: (a) engine rpm and powertrain speed while following EUDC, five gears; (b) total, ICE and EM torque. \
             Here: the same quantities from `bondcell vehicle --cycle eudc`; the speeds get their own panel (no second axis); \
             below idle the car launches on the EM (the paper's ICE curve would give 96 N·m at standstill).",
        ))
}

fn cell_run(
    cycle: StandardCycle,
    cell: &bondcell_spec::CellSpec,
) -> Result<bondcell_cell::CellRun, Failure> {
    bondcell_cell::run_on_cell(
        &bondcell_spec::paper_hev(),
        cell,
        &cycle.load(),
        &bondcell_cell::CellOptions::default(),
    )
    .map_err(|e| Failure::model(format!("bondcell figure: {e}")))
}

fn cell_columns(run: &bondcell_cell::CellRun) -> impl Fn(&str) -> Vec<f64> + '_ {
    let (names, rows) = run.columns();
    move |name: &str| {
        let i = names.iter().position(|n| n == name).unwrap_or(0);
        rows.iter().map(|r| r[i]).collect()
    }
}

/// Fig. 6: the powertrain on the cell over EUDC, torques.
fn fig6() -> Result<Figure, Failure> {
    let run = cell_run(StandardCycle::Eudc, &bondcell_spec::paper_cell())?;
    let col = cell_columns(&run);
    let t = col("t");
    let k = run.comparison;
    Ok(Figure::new("Fig. 6 — HEV powertrain coupled to the test cell, EUDC")
        .panel(
            Panel::new("Torque [N·m]")
                .title("(a) powertrain torque at the wheels: on the cell and on the road (Fig. 4)")
                .series("on the road", &t, &col("T_pwt_road"))
                .series("on the cell", &t, &col("T_pwt_cell")),
        )
        .panel(Panel::new("Torque [N·m]").title("(b) torque exerted by the cell motor/generator").series("cell machine", &t, &col("T_cell")))
        .panel(Panel::new("Speed error [km/h]").title("(c) emulated minus road vehicle speed").series("error", &t, &col("speed_error_kmh")))
        .caption(format!(
            "Paper: powertrain torque and motor/generator torque on the cell over EUDC; the powertrain torque matches Fig. 4(b). \
             Here: torques at the wheel shaft (the paper's Fig. 4(b) is at the engine shaft), cell controller at 1 kHz with a torque \
             sensor, eq. (5) as feed-forward plus a virtual-vehicle speed loop; max speed error {:.4} km/h, RMS torque error {:.3} N·m.",
            k.max_speed_error_kmh, k.rms_torque_error_nm
        )))
}

/// Fig. 7: the powertrain on the cell over UDDS, with Table II's loss as
/// its function writes it (viscous, the default) and, for the caption, as
/// the text reads it (a constant 1.2 N·m).
fn fig7() -> Result<Figure, Failure> {
    let cell = bondcell_spec::paper_cell();
    let run = cell_run(StandardCycle::Udds, &cell)?;
    let mut constant = cell.clone();
    constant.machine.loss = bondcell_spec::CellLoss::Constant(1.2);
    let other = cell_run(StandardCycle::Udds, &constant)?;
    let (a, b) = (run.columns(), other.columns());
    let i = a.0.iter().position(|n| n == "T_cell").unwrap_or(0);
    let (mut sum, mut max) = (0.0f64, 0.0f64);
    for (ra, rb) in a.1.iter().zip(&b.1) {
        let d = ra[i] - rb[i];
        sum += d * d;
        max = max.max(d.abs());
    }
    let rms = (sum / a.1.len().max(1) as f64).sqrt();
    let k = run.comparison;
    Ok(crate::commands::cell::figure(&run, "UDDS", &cell).title("Fig. 7 — HEV powertrain test cell, UDDS").caption(format!(
        "Paper: (a) vehicle speed, (b) required powertrain torque, (c) resulting cell motor torque, almost identical to (b) since the \
         motor losses are negligible. Here: the same quantities at the wheel shaft, with Table II's loss as its function writes it, \
         1.2·speed (viscous, up to about 125 N·m at 120 km/h); (c) differs from (b) by the cell's own J·dω/dt and that loss. \
         Read as the text has it (a constant 1.2 N·m, cells/paper_cell_constant_loss.toml), the cell torque differs by {rms:.1} N·m RMS, \
         {max:.1} N·m at most, and (c) would be nearly (b). Max speed error against the road {:.4} km/h.",
        k.max_speed_error_kmh
    )))
}

/// The rig file of a run (Table III's, cells/rig_2kw.toml, when none is
/// given), with its overrides.
fn rig_spec(file: Option<&Path>, set: &[String]) -> Result<bondcell_spec::RigSpec, Failure> {
    let set: Vec<&str> = set.iter().map(String::as_str).collect();
    match file {
        Some(p) => bondcell_spec::load_rig(p, &set),
        None => bondcell_spec::load_rig_text("cells/rig_2kw.toml", bondcell_spec::RIG_2KW, &set),
    }
    .map(|r| r.spec)
    .map_err(|e| Failure::usage(format!("bondcell: {e}")))
}

/// The scaled-down rig over UDDS (the experiment of §VII).
fn rig(spec: Option<&bondcell_spec::RigSpec>) -> Result<bondcell_cell::RigRun, Failure> {
    let fail =
        |e: bondcell_cell::RigError| Failure::model(format!("bondcell figure: the rig: {e}"));
    let config = match spec {
        Some(s) => {
            bondcell_cell::RigConfig::from_spec(s, StandardCycle::Udds.load()).map_err(fail)?
        }
        None => bondcell_cell::RigConfig::default(),
    };
    bondcell_cell::run_rig(&config).map_err(fail)
}

fn shipped_run(name: &str, cycle: StandardCycle) -> Result<VehicleRun, Failure> {
    let car = bondcell_spec::shipped_vehicle(name)
        .ok_or_else(|| Failure::usage(format!("bondcell figure: no shipped vehicle `{name}`")))?;
    run_cycle(&car, &cycle.load(), &RunOptions::default())
        .map_err(|e| Failure::model(format!("bondcell figure: {e}")))
}

/// The 2004 Prius (power split) on UDDS: the three shafts, the machines'
/// torques, the state of charge and the engine's on/off.
fn power_split() -> Result<Figure, Failure> {
    let run = shipped_run("prius_2004", StandardCycle::Udds)?;
    let col = columns(&run);
    let t = col("t");
    let rpm = |c: &str| -> Vec<f64> {
        col(c)
            .iter()
            .map(|w| w * 30.0 / std::f64::consts::PI)
            .collect()
    };
    Ok(Figure::new("2004 Prius (power split) on UDDS")
        .panel(
            Panel::new("Speed [km/h]")
                .title("vehicle on the trace")
                .series("cycle", &t, &col("v_cycle_kmh"))
                .series("vehicle", &t, &col("v_kmh")),
        )
        .panel(
            Panel::new("Shaft speed [rpm]")
                .title("engine (carrier), MG1 (sun), ring = MG2: (1+ρ)·ω_c = ω_s + ρ·ω_r")
                .series("engine", &t, &rpm("w_engine"))
                .series("MG1", &t, &rpm("w_mg1"))
                .series("ring, MG2", &t, &rpm("w_ring")),
        )
        .panel(
            Panel::new("Torque [N·m]")
                .title("engine, MG1, MG2")
                .series("engine", &t, &col("T_engine"))
                .series("MG1", &t, &col("T_mg1"))
                .series("MG2", &t, &col("T_mg2")),
        )
        .panel(
            Panel::new("SOC, engine on")
                .title("state of charge and the engine's on/off flag (×0.1 + 0.4)")
                .series("SOC", &t, &col("soc"))
                .series(
                    "engine on",
                    &t,
                    &col("engine_on").iter().map(|x| 0.4 + 0.1 * x).collect::<Vec<_>>(),
                )
                .y_range(0.35, 0.75),
        )
        .caption(
            "`bondcell vehicle --vehicle vehicles/prius_2004.toml --cycle udds`: MG1 holds the engine on its \
             best-efficiency line (raised where MG1 would circulate power), MG2 fills the wheel torque and regenerates; \
             the engine starts and stops by power demand and state of charge, with hysteresis.",
        ))
}

/// The series car's engine operating points over UDDS (load following and
/// thermostat) on its fuel map: full-load curve, lines of equal brake
/// efficiency, the best-efficiency line.
fn series_map() -> Result<Figure, Failure> {
    let mut car = bondcell_spec::shipped_vehicle("series_hev")
        .ok_or_else(|| Failure::usage("bondcell figure: no shipped series_hev".to_string()))?;
    let rpm = 30.0 / std::f64::consts::PI;
    let e = car.engine.clone();
    let speeds: Vec<f64> = (0..=80)
        .map(|i| e.idle_speed + (e.max_speed - e.idle_speed) * f64::from(i) / 80.0)
        .collect();
    let x: Vec<f64> = speeds.iter().map(|w| w * rpm).collect();
    let full: Vec<f64> = speeds.iter().map(|&w| e.full_load.torque(w)).collect();
    let lhv = e.fuel.as_ref().map_or(1.0, |f| f.heating_value);
    let mut panel = Panel::new("Engine torque [N·m]").series("full load", &x, &full);
    for level in [0.30, 0.34, 0.36, 0.37] {
        // The least torque at each speed that reaches the efficiency.
        let iso: Vec<f64> = speeds
            .iter()
            .zip(&full)
            .map(|(&w, &tmax)| {
                (1..=200)
                    .map(|k| tmax * f64::from(k) / 200.0)
                    .find(|&t| t * w / (bondcell_vehicle::fuel_rate(&car, w, t) * lhv) >= level)
                    .unwrap_or(f64::NAN)
            })
            .collect();
        panel = panel.series(format!("η = {:.0} %", level * 100.0), &x, &iso);
    }
    let line = bondcell_vehicle::OperatingLine::of(&car);
    let (lx, ly): (Vec<f64>, Vec<f64>) = line
        .power
        .iter()
        .zip(&line.speed)
        .filter(|(p, _)| **p > 0.0)
        .map(|(p, w)| (w * rpm, p / w))
        .unzip();
    panel = panel.series("best-efficiency line", &lx, &ly);
    let mut mpg = Vec::new();
    for operation in [
        bondcell_spec::EngineOperation::LoadFollowing,
        bondcell_spec::EngineOperation::Thermostat,
    ] {
        if let Some(em) = car.control.energy.as_mut() {
            em.operation = operation;
        }
        let model = bondcell_vehicle::VehicleModel::new(&car)
            .map_err(|e| Failure::model(format!("bondcell figure: {e}")))?;
        let (run, _) = bondcell_vehicle::run_charge_balanced(
            &model,
            &StandardCycle::Udds.load(),
            &RunOptions::default(),
        )
        .map_err(|e| Failure::model(format!("bondcell figure: {e}")))?;
        mpg.push(run.summary.fuel.map_or(f64::NAN, |f| f.mpg_us));
        let (w, t) = (
            run.trace.column("ICE.f").unwrap_or_default(),
            run.trace.column("ICE.e").unwrap_or_default(),
        );
        // Each fired second as a small cross (NaN breaks the line).
        let (mut px, mut py) = (Vec::new(), Vec::new());
        for k in (0..w.len()).step_by(10) {
            if t[k] > 0.5 {
                let (a, b) = (w[k] * rpm, t[k]);
                px.extend([a - 30.0, a + 30.0, f64::NAN, a, a, f64::NAN]);
                py.extend([b, b, f64::NAN, b - 1.5, b + 1.5, f64::NAN]);
            }
        }
        let name = match operation {
            bondcell_spec::EngineOperation::Thermostat => "thermostat (1 s)",
            _ => "load following (1 s)",
        };
        panel = panel.series(name, &px, &py);
    }
    Ok(Figure::new("Series HEV: engine operating points on UDDS over the fuel map")
        .x_label("Engine speed [rpm]")
        .panel(panel.y_range(0.0, 120.0))
        .caption(format!(
            "vehicles/series_hev.toml on UDDS, charge-balanced: load following {:.1} mpg, thermostat {:.1} mpg. \
             Lines of equal brake efficiency from the engine's fuel map; the best-efficiency line is the least fuel for each power.",
            mpg[0], mpg[1]
        )))
}
