//! A drive-cycle run of the vehicle on the road: plant, controller,
//! energy meters, and the summary a user checks first.

use bondcell_cycles::DriveCycle;
use bondcell_sim::{Method, Plant, Simulation, Trace};

use crate::controller::{Decision, DriverTuning, HevController, MEASURED};
use crate::error::VehicleError;
use crate::graph::{powertrain, INPUTS};
use crate::params::Vehicle;

/// Energy meters: integrals of the power through each element, carried as
/// states so that they are as accurate as the motion itself.
pub const METERS: [(&str, &str); 7] = [
    ("E_ice", "ICE.e*ICE.f"),
    ("E_em", "EM.e*EM.f"),
    ("E_brake", "brakes.e*brakes.f"),
    ("E_rolling", "rolling.e*rolling.f"),
    ("E_aero", "aero.e*aero.f"),
    ("E_grade", "slope.e*slope.f"),
    ("E_battery", "inverter.e*inverter.f"),
];

/// Plant outputs recorded besides the measured ones.
pub const LOGGED: [&str; 7] = [
    "ICE.e", "EM.e", "brakes.e", "axle.e", "shaft.e", "voc", "P_chg",
];

/// Settings of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOptions {
    /// Controller period (s); the paper's ECU-like default is 0.1 s.
    pub controller_period: f64,
    /// Output interval (s).
    pub dt_out: f64,
    /// Integrator.
    pub method: Method,
    /// Driver tuning.
    pub tuning: DriverTuning,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            controller_period: 0.1,
            dt_out: 0.1,
            method: Method::Dopri5 {
                rtol: 1e-9,
                atol: 1e-9,
                h_max: 0.1,
            },
            tuning: DriverTuning::default(),
        }
    }
}

/// Energies over the run (J), and how well they balance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Energies {
    /// Delivered by the ICE.
    pub ice: f64,
    /// Delivered by the EM at its shaft (negative: regenerated).
    pub em: f64,
    /// Absorbed by the friction brakes.
    pub brakes: f64,
    /// Rolling resistance.
    pub rolling: f64,
    /// Aerodynamic drag.
    pub aero: f64,
    /// Climbing.
    pub grade: f64,
    /// Change of kinetic energy.
    pub kinetic: f64,
    /// Into the battery terminals (negative: drawn).
    pub battery: f64,
    /// ICE + EM − brakes − road − ΔKE.
    pub residual: f64,
    /// The residual over the energy moved (the sum of the terms' magnitudes).
    pub relative_residual: f64,
}

/// What a run did, in numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// Cycle name.
    pub cycle: String,
    /// Duration (s).
    pub duration_s: f64,
    /// Distance driven (km).
    pub distance_km: f64,
    /// Energies.
    pub energies: Energies,
    /// State of charge at the start.
    pub soc_start: f64,
    /// State of charge at the end.
    pub soc_end: f64,
    /// Largest |driven − cycle speed| at the output samples (km/h).
    pub max_speed_error_kmh: f64,
    /// Number of gear shifts.
    pub gear_shifts: usize,
    /// ICE torque never above Table I's curve and speed never above its
    /// maximum (checked at every output sample).
    pub engine_within_limits: bool,
    /// SAE J2951 drive-quality metrics of the driven trace against the
    /// cycle (road load of the vehicle, test mass = its mass as ETW).
    pub drive_quality: Option<bondcell_cycles::DriveQuality>,
    /// EPA trace-tolerance check (±2 mph within ±1 s).
    pub tolerance: Option<bondcell_cycles::ToleranceReport>,
    /// Integrator steps.
    pub steps: u64,
    /// State events.
    pub events: u64,
}

/// A finished run.
#[derive(Clone, Debug)]
pub struct VehicleRun {
    /// States, outputs and inputs over time.
    pub trace: Trace,
    /// The controller's decisions, one per sample.
    pub decisions: Vec<Decision>,
    /// The summary.
    pub summary: Summary,
}

impl VehicleRun {
    /// The run as the columns a user plots: time, cycle and driven speed
    /// (km/h), gear, engine speed (rpm), ICE, EM, total, brake and wheel
    /// torques (N·m), state of charge, energies (J).
    pub fn columns(&self) -> (Vec<String>, Vec<Vec<f64>>) {
        const NAMES: [&str; 17] = [
            "t",
            "v_cycle_kmh",
            "v_kmh",
            "gear",
            "engine_rpm",
            "T_ice",
            "T_em",
            "T_total",
            "T_brake",
            "T_wheel",
            "soc",
            "E_ice",
            "E_em",
            "E_brake",
            "E_rolling",
            "E_aero",
            "E_grade",
        ];
        let n = self.trace.time.len();
        // A column the trace lacks reads as NaN rather than failing the export.
        let col = |name: &str| self.trace.column(name).unwrap_or_else(|| vec![f64::NAN; n]);
        let (v, we, tice, tem, tb, tw, soc) = (
            col("v_vehicle"),
            col("ICE.f"),
            col("ICE.e"),
            col("EM.e"),
            col("brakes.e"),
            col("shaft.e"),
            col("soc"),
        );
        let meters: Vec<Vec<f64>> = ["E_ice", "E_em", "E_brake", "E_rolling", "E_aero", "E_grade"]
            .iter()
            .map(|m| col(m))
            .collect();
        let mut rows = Vec::with_capacity(n);
        let mut d = 0;
        for (k, &t) in self.trace.time.iter().enumerate() {
            // The decision in force at t (decisions and samples both ascend).
            while d + 1 < self.decisions.len() && self.decisions[d + 1].t <= t + 1e-9 {
                d += 1;
            }
            let (gear, target) = self
                .decisions
                .get(d)
                .map_or((1, f64::NAN), |x| (x.gear, x.target_speed));
            let mut row = vec![
                t,
                target * 3.6,
                v[k] * 3.6,
                gear as f64,
                we[k] * 30.0 / std::f64::consts::PI,
                tice[k],
                tem[k],
                tice[k] + tem[k],
                tb[k],
                tw[k],
                soc[k],
            ];
            row.extend(meters.iter().map(|m| m[k]));
            rows.push(row);
        }
        (NAMES.iter().map(|s| s.to_string()).collect(), rows)
    }

    /// [`VehicleRun::columns`] as CSV text.
    pub fn to_csv(&self) -> String {
        let (names, rows) = self.columns();
        let mut s = names.join(",");
        s.push('\n');
        for r in rows {
            s.push_str(
                &r.iter()
                    .map(|v| format!("{v}"))
                    .collect::<Vec<_>>()
                    .join(","),
            );
            s.push('\n');
        }
        s
    }
}

/// The vehicle's equations compiled once, to drive many cycles.
#[derive(Clone, Debug)]
pub struct VehicleModel {
    vehicle: Vehicle,
    plant: Plant,
}

impl VehicleModel {
    /// Build the graph, derive and compile its equations (interpreted).
    pub fn new(vehicle: &Vehicle) -> Result<VehicleModel, VehicleError> {
        Self::with_backend(vehicle, bondcell_sim::Backend::Interpreter)
    }

    /// The same with a chosen evaluation backend (native code falls back to
    /// the interpreter, with the same results, when it cannot be built).
    pub fn with_backend(
        vehicle: &Vehicle,
        backend: bondcell_sim::Backend,
    ) -> Result<VehicleModel, VehicleError> {
        let graph = powertrain(vehicle)?;
        let sys = bondcell_equations::derive(&graph)?;
        let mut outputs: Vec<&str> = MEASURED.to_vec();
        outputs.extend(LOGGED);
        // The controller reads the measured outputs alone at its samples.
        let mut builder = Plant::builder(&sys)
            .outputs(&outputs)
            .sampled_outputs(&MEASURED)
            .backend(backend);
        for (state, power) in METERS {
            builder = builder.integrate(state, power);
        }
        let plant = builder.build()?;
        if plant.input_names() != INPUTS {
            return Err(VehicleError::Settings(format!(
                "unexpected plant inputs {:?}",
                plant.input_names()
            )));
        }
        Ok(VehicleModel {
            vehicle: vehicle.clone(),
            plant,
        })
    }

    /// The compiled plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// Drive `cycle`.
    pub fn run(
        &self,
        cycle: &DriveCycle,
        options: &RunOptions,
    ) -> Result<VehicleRun, VehicleError> {
        let vehicle = &self.vehicle;
        let mut plant = self.plant.clone();
        // Finite inputs before the controller's first sample.
        plant.set_inputs(&[0.0, 0.0, 0.0, vehicle.gears[0], 0.0])?;
        let mut x0 = vec![0.0; plant.state_count()];
        let index = |name: &str| plant.state_names().iter().position(|n| n == name);
        let (Some(ip), Some(iq)) = (index("car.p"), index("battery.q")) else {
            return Err(VehicleError::Settings(
                "the plant lacks car.p or battery.q".into(),
            ));
        };
        x0[ip] = vehicle.mass * cycle.speed_at(0.0);
        x0[iq] = vehicle.battery.initial_soc * vehicle.battery.capacity_c();
        let mut controller = HevController::new(
            vehicle,
            cycle,
            options.controller_period,
            options.tuning.clone(),
            &plant,
        )
        .map_err(VehicleError::Settings)?;
        let mut sim = Simulation::new(plant, options.method, 0.0, &x0)?;
        let trace = sim.run(cycle.duration_s(), options.dt_out, &mut [&mut controller])?;
        let decisions = controller.take_log();
        let summary = summarise(
            vehicle,
            cycle,
            &trace,
            &decisions,
            sim.stats().accepted,
            sim.events(),
        );
        Ok(VehicleRun {
            trace,
            decisions,
            summary,
        })
    }
}

/// Drive `cycle` with `vehicle` on its road.
pub fn run_cycle(
    vehicle: &Vehicle,
    cycle: &DriveCycle,
    options: &RunOptions,
) -> Result<VehicleRun, VehicleError> {
    VehicleModel::new(vehicle)?.run(cycle, options)
}

fn summarise(
    vehicle: &Vehicle,
    cycle: &DriveCycle,
    trace: &Trace,
    log: &[Decision],
    steps: u64,
    events: u64,
) -> Summary {
    let col = |n: &str| trace.column(n).unwrap_or_default();
    // One value of a column, without copying the column.
    let at = |n: &str, row: Option<&Vec<f64>>| {
        let i = trace.names.iter().position(|m| m == n);
        i.zip(row).map_or(0.0, |(i, r)| r[i])
    };
    let last = |n: &str| at(n, trace.rows.last());
    let first = |n: &str| at(n, trace.rows.first());
    let v = col("v_vehicle");
    let m = vehicle.mass;
    let kinetic = 0.5
        * m
        * (v.last().copied().unwrap_or(0.0).powi(2) - v.first().copied().unwrap_or(0.0).powi(2));
    let e = Energies {
        ice: last("E_ice"),
        em: last("E_em"),
        brakes: last("E_brake"),
        rolling: last("E_rolling"),
        aero: last("E_aero"),
        grade: last("E_grade"),
        kinetic,
        battery: last("E_battery"),
        residual: 0.0,
        relative_residual: 0.0,
    };
    let residual = e.ice + e.em - e.brakes - e.rolling - e.aero - e.grade - e.kinetic;
    let moved = e.ice.abs()
        + e.em.abs()
        + e.brakes.abs()
        + e.rolling.abs()
        + e.aero.abs()
        + e.grade.abs()
        + e.kinetic.abs();
    let energies = Energies {
        residual,
        relative_residual: if moved > 0.0 {
            residual.abs() / moved
        } else {
            0.0
        },
        ..e
    };
    // Distance by the trapezoid rule on the recorded speed.
    let t = &trace.time;
    let distance: f64 = t
        .windows(2)
        .zip(v.windows(2))
        .map(|(tt, vv)| 0.5 * (vv[0] + vv[1]) * (tt[1] - tt[0]))
        .sum();
    let mut cursor = bondcell_cycles::CycleCursor::default();
    let max_err = t
        .iter()
        .zip(&v)
        .map(|(&tk, &vk)| (vk - cycle.speed_at_cursor(tk, &mut cursor)).abs() * 3.6)
        .fold(0.0, f64::max);
    let (tice, we) = (col("ICE.e"), col("ICE.f"));
    let within = tice.iter().zip(&we).all(|(&tq, &w)| {
        tq <= vehicle.engine.available_torque(w) + 1e-9 && w <= vehicle.engine.max_speed + 1e-9
    });
    let shifts = log.windows(2).filter(|d| d[0].gear != d[1].gear).count();
    let (a, b, c) = vehicle.road.coefficients(vehicle.mass, vehicle.gravity);
    let road = bondcell_cycles::RoadLoadCoefficients::new(a, b, c);
    let drive_quality =
        bondcell_cycles::J2951::new(road, bondcell_cycles::TestMass::etw_kg(vehicle.mass))
            .compute(cycle, t, &v)
            .ok();
    let tolerance = bondcell_cycles::TraceTolerance::epa()
        .check(cycle, t, &v)
        .ok();
    let q = vehicle.battery.capacity_c();
    Summary {
        cycle: cycle.name().to_string(),
        duration_s: cycle.duration_s(),
        distance_km: distance / 1000.0,
        energies,
        soc_start: first("battery.q") / q,
        soc_end: last("battery.q") / q,
        max_speed_error_kmh: max_err,
        gear_shifts: shifts,
        engine_within_limits: within,
        drive_quality,
        tolerance,
        steps,
        events,
    }
}
