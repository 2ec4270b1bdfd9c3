//! A drive-cycle run of the vehicle on the road: plant, controller,
//! energy meters, fuel, and the summary a user checks first.

use bondcell_cycles::DriveCycle;
use bondcell_sim::{Method, Plant, Simulation, Trace};
use bondcell_spec::VehicleSpec;

use crate::controller::{measured, Decision, PowertrainController};
use crate::energy::{energy_balance, meters, Energies};
use crate::error::VehicleError;
use crate::fuel::{fuel_summary, FuelSummary};
use crate::graph::powertrain;

/// Plant outputs recorded besides the measured ones: engine, motor and
/// brake torques, the powertrain torque at the wheels before (`axle`) and
/// after (`shaft`) the brakes, the battery's voltage and charging power,
/// the fuel rate and the clutch slip, where the vehicle has them.
pub fn logged(v: &VehicleSpec) -> Vec<&'static str> {
    let mut out = vec!["ICE.e"];
    if v.motor.is_some() {
        out.push("EM.e");
    }
    out.extend(["brakes.e", "axle.e", "shaft.e"]);
    if v.battery.is_some() {
        out.extend(["voc", "P_chg"]);
    }
    if v.engine.fuel.is_some() {
        out.push("fuel_rate");
    }
    if v.launch == bondcell_spec::LaunchDevice::Clutch {
        out.push("slip.f");
    }
    if v.generator.is_some() {
        out.extend(["MG1.e", "MG1.f", "EM.f"]);
    }
    if v.planetary.is_some() {
        out.extend(PLANETARY_PORTS);
    }
    out
}

/// The planetary set's torques and speeds at its three shafts.
pub const PLANETARY_PORTS: [&str; 6] = [
    "carrier_in.e",
    "carrier_in.f",
    "sun_out.e",
    "sun_out.f",
    "ring_out.e",
    "ring_out.f",
];

/// The columns a power-split or series run adds to the CSV: the shaft
/// speeds (rad/s), the machines' torques (N·m), the engine's on/off flag,
/// and the trace's name of each.
const HYBRID_COLUMNS: [(&str, &str); 8] = [
    ("w_engine", "ICE.f"),
    ("w_mg1", "MG1.f"),
    ("w_mg2", "EM.f"),
    ("w_ring", "ring_out.f"),
    ("T_engine", "ICE.e"),
    ("T_mg1", "MG1.e"),
    ("T_mg2", "EM.e"),
    ("engine_on", "engine_on"),
];

/// Settings of a run that are not the vehicle's: how it is integrated and
/// recorded.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOptions {
    /// Output interval (s).
    pub dt_out: f64,
    /// Integrator.
    pub method: Method,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            dt_out: 0.1,
            method: Method::Dopri5 {
                rtol: 1e-9,
                atol: 1e-9,
                h_max: 0.1,
            },
        }
    }
}

/// What a run did, in numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// Vehicle name.
    pub vehicle: String,
    /// Cycle name.
    pub cycle: String,
    /// Duration (s).
    pub duration_s: f64,
    /// Distance driven (km).
    pub distance_km: f64,
    /// Energies.
    pub energies: Energies,
    /// State of charge at the start (NaN without a battery).
    pub soc_start: f64,
    /// State of charge at the end.
    pub soc_end: f64,
    /// Fuel, when the engine has a fuel map.
    pub fuel: Option<FuelSummary>,
    /// Largest |driven − cycle speed| at the output samples (km/h).
    pub max_speed_error_kmh: f64,
    /// Number of gear shifts.
    pub gear_shifts: usize,
    /// Engine torque never above its full-load curve and speed never above
    /// its maximum (checked at every output sample).
    pub engine_within_limits: bool,
    /// SAE J2951 drive-quality metrics of the driven trace against the
    /// cycle (road load of the vehicle, test mass as ETW).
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
    /// (km/h), gear, engine speed (rpm), engine, motor, total, brake and
    /// wheel torques (N·m), state of charge, fuel rate (g/s), energies (J).
    pub fn columns(&self) -> (Vec<String>, Vec<Vec<f64>>) {
        let mut names: Vec<String> = [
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
            "fuel_rate_g_s",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let n = self.trace.time.len();
        // A column the trace lacks reads as NaN (or zero for a machine the
        // car does not have) rather than failing the export.
        let col = |name: &str| self.trace.column(name).unwrap_or_else(|| vec![f64::NAN; n]);
        let zero = |name: &str| self.trace.column(name).unwrap_or_else(|| vec![0.0; n]);
        let (v, we, tice, tem, tb, tw, soc, fuel) = (
            col("v_vehicle"),
            col("ICE.f"),
            col("ICE.e"),
            zero("EM.e"),
            col("brakes.e"),
            col("shaft.e"),
            col("soc"),
            col("fuel_rate"),
        );
        let meter_names: Vec<&str> = self
            .trace
            .names
            .iter()
            .filter(|n| n.starts_with("E_"))
            .map(String::as_str)
            .collect();
        let mut meters: Vec<Vec<f64>> = meter_names.iter().map(|m| col(m)).collect();
        names.extend(meter_names.iter().map(|s| s.to_string()));
        // A power split's or series car's shafts (a series car has no ring).
        for (column, trace_name) in HYBRID_COLUMNS {
            if let Some(c) = self.trace.column(trace_name) {
                names.push(column.to_string());
                meters.push(c);
            }
        }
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
                fuel[k] * 1e3,
            ];
            row.extend(meters.iter().map(|m| m[k]));
            rows.push(row);
        }
        (names, rows)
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
    vehicle: VehicleSpec,
    plant: Plant,
}

impl VehicleModel {
    /// Build the graph, derive and compile its equations (interpreted).
    pub fn new(vehicle: &VehicleSpec) -> Result<VehicleModel, VehicleError> {
        Self::with_backend(vehicle, bondcell_sim::Backend::Interpreter)
    }

    /// The same with a chosen evaluation backend (native code falls back to
    /// the interpreter, with the same results, when it cannot be built).
    pub fn with_backend(
        vehicle: &VehicleSpec,
        backend: bondcell_sim::Backend,
    ) -> Result<VehicleModel, VehicleError> {
        let graph = powertrain(vehicle)?;
        let sys = bondcell_equations::derive(&graph)?;
        let read = measured(vehicle);
        let mut outputs: Vec<&str> = read.clone();
        outputs.extend(logged(vehicle));
        // The controller reads the measured outputs alone at its samples.
        let mut builder = Plant::builder(&sys)
            .outputs(&outputs)
            .sampled_outputs(&read)
            .backend(backend);
        for (state, power) in meters(vehicle) {
            builder = builder.integrate(state, power);
        }
        Ok(VehicleModel {
            vehicle: vehicle.clone(),
            plant: builder.build()?,
        })
    }

    /// The same compiled model with the battery starting at `soc` (the
    /// start charge enters only the initial state, not the equations).
    /// A vehicle without a battery is returned as it is.
    pub fn with_initial_soc(&self, soc: f64) -> VehicleModel {
        let mut m = self.clone();
        if let Some(b) = &mut m.vehicle.battery {
            b.initial_soc = soc;
        }
        m
    }

    /// The compiled plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The vehicle.
    pub fn vehicle(&self) -> &VehicleSpec {
        &self.vehicle
    }

    /// Drive `cycle`.
    pub fn run(
        &self,
        cycle: &DriveCycle,
        options: &RunOptions,
    ) -> Result<VehicleRun, VehicleError> {
        let vehicle = &self.vehicle;
        let mut plant = self.plant.clone();
        let mut controller = PowertrainController::new(vehicle, cycle, &plant)?;
        // Finite inputs before the controller's first sample.
        let mut u0 = vec![0.0; plant.input_names().len()];
        controller.initial_inputs(&mut u0);
        plant.set_inputs(&u0)?;
        let x0 = initial_state(vehicle, &plant, cycle.speed_at(0.0))?;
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

/// The state at the start: the car at the cycle's first speed, the engine
/// (behind a launch device) at idle, the battery at its initial charge.
pub fn initial_state(
    vehicle: &VehicleSpec,
    plant: &Plant,
    speed: f64,
) -> Result<Vec<f64>, VehicleError> {
    let mut x0 = vec![0.0; plant.state_count()];
    let index = |name: &'static str| {
        plant
            .state_index(name)
            .ok_or(VehicleError::MissingSignal { name })
    };
    // On the test cell there is no car: its state is the cell rotor's,
    // which the cell run sets (a road plant always has `car.p`).
    if let Ok(i) = index("car.p") {
        x0[i] = vehicle.body.test_mass * speed;
    }
    if let Some(b) = &vehicle.battery {
        x0[index("battery.q")?] = b.initial_soc * b.capacity;
    }
    if let Ok(i) = index("flywheel.p") {
        let w = if crate::graph::has_launch_device(vehicle) {
            vehicle.engine.idle_speed
        } else {
            0.0
        };
        x0[i] = vehicle.engine.inertia * w;
    }
    Ok(x0)
}

/// Drive `cycle` with `vehicle` on its road.
pub fn run_cycle(
    vehicle: &VehicleSpec,
    cycle: &DriveCycle,
    options: &RunOptions,
) -> Result<VehicleRun, VehicleError> {
    VehicleModel::new(vehicle)?.run(cycle, options)
}

fn summarise(
    vehicle: &VehicleSpec,
    cycle: &DriveCycle,
    trace: &Trace,
    log: &[Decision],
    steps: u64,
    events: u64,
) -> Summary {
    let col = |n: &str| trace.column(n).unwrap_or_default();
    let v = col("v_vehicle");
    let energies = energy_balance(vehicle, trace);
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
        tq <= vehicle.engine.full_load.torque(w) + 1e-9 && w <= vehicle.engine.max_speed + 1e-9
    });
    let shifts = log.windows(2).filter(|d| d[0].gear != d[1].gear).count();
    let (a, b, c) = vehicle.road_coefficients();
    let road = bondcell_cycles::RoadLoadCoefficients::new(a, b, c);
    let drive_quality = bondcell_cycles::J2951::new(
        road,
        bondcell_cycles::TestMass::etw_kg(vehicle.body.test_mass),
    )
    .compute(cycle, t, &v)
    .ok();
    let tolerance = bondcell_cycles::TraceTolerance::epa()
        .check(cycle, t, &v)
        .ok();
    let (soc_start, soc_end) = match &vehicle.battery {
        Some(b) => {
            let q = col("battery.q");
            (
                q.first().map_or(f64::NAN, |x| x / b.capacity),
                q.last().map_or(f64::NAN, |x| x / b.capacity),
            )
        }
        None => (f64::NAN, f64::NAN),
    };
    let fuel = fuel_summary(vehicle, trace, distance / 1000.0, &energies);
    Summary {
        vehicle: vehicle.name.clone(),
        cycle: cycle.name().to_string(),
        duration_s: cycle.duration_s(),
        distance_km: distance / 1000.0,
        energies,
        soc_start,
        soc_end,
        fuel,
        max_speed_error_kmh: max_err,
        gear_shifts: shifts,
        engine_within_limits: within,
        drive_quality,
        tolerance,
        steps,
        events,
    }
}
