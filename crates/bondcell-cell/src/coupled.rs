//! The powertrain on the test cell (Fig. 5 with the powertrain of Fig. 3):
//! the ECU drives the cycle at its rate, the cell controller loads the
//! shaft at its own (default 1 kHz, zero-order hold), and the result is
//! compared with the same powertrain on the road (Fig. 6, Fig. 7).

use bondcell_cellctl::{
    CellController, CellMachine, Command, Config, Fault, Loss, Measurement, Mode, RoadTarget,
    SpeedSignal, Standstill, TorqueSource,
};
use bondcell_cycles::DriveCycle;
use bondcell_sim::{Controller, Plant, Simulation, Trace};
use bondcell_spec::{
    CellLoss, CellSpec, EmulationMode, SpeedReading, StandstillRule, TorqueReading, VehicleSpec,
};
use bondcell_vehicle::{
    initial_state, logged, measured, run_cycle, Decision, PowertrainController, RunOptions,
    VehicleRun,
};

use crate::models::{powertrain_on_cell, LOSS_FADE_SPEED};

/// Energy meters of the cell run (J).
pub fn cell_meters(vehicle: &VehicleSpec) -> Vec<(&'static str, &'static str)> {
    let mut m = vec![("E_ice", "ICE.e*ICE.f")];
    if vehicle.motor.is_some() {
        m.push(("E_em", "EM.e*EM.f"));
    }
    m.extend([
        ("E_brake", "brakes.e*brakes.f"),
        ("E_cell", "machine.e*machine.f"),
        ("E_cell_loss", "Rcell.e*Rcell.f"),
    ]);
    if vehicle.engine.fuel.is_some() {
        m.push(("m_fuel", "fuel_rate"));
    }
    m
}

/// Plant outputs the cell controller reads: shaft speed, encoder angle,
/// shaft torque.
const CELL_MEASURED: [&str; 3] = ["shaft.f", "angle.q", "shaft.e"];

/// The plant's signals a cell run drives and reads, resolved from their
/// names once, when the model is built ([`CellModel::new`]): the run and
/// its cell controller index with these.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CellHandles {
    /// Input: the cell machine's torque command `T_cell_cmd`.
    pub command: usize,
    /// Output: the shaft speed `shaft.f` (rad/s).
    pub shaft_speed: usize,
    /// Output: the shaft torque `shaft.e` (N·m).
    pub shaft_torque: usize,
    /// Output: the encoder's angle `angle.q` (rad).
    pub angle: usize,
    /// Output: the cell machine's torque `machine.e` (N·m).
    pub machine_torque: usize,
    /// State: the cell rotor's angular momentum `Jcell.p`.
    pub rotor_momentum: usize,
}

impl CellHandles {
    /// The handles of `plant` (a powertrain-on-cell plant); an error
    /// names the first signal it lacks.
    pub fn resolve(plant: &Plant) -> Result<CellHandles, CellError> {
        let missing = |name: &'static str| CellError::MissingSignal { name };
        let out = |name: &'static str| plant.output_index(name).ok_or(missing(name));
        Ok(CellHandles {
            command: plant
                .input_index("T_cell_cmd")
                .ok_or(missing("T_cell_cmd"))?,
            shaft_speed: out("shaft.f")?,
            shaft_torque: out("shaft.e")?,
            angle: out("angle.q")?,
            machine_torque: out("machine.e")?,
            rotor_momentum: plant.state_index("Jcell.p").ok_or(missing("Jcell.p"))?,
        })
    }
}

/// Why a cell run failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CellError {
    /// The graph.
    #[error("the cell's bond graph is invalid: {0}")]
    Graph(#[from] bondcell_graph::GraphErrors),
    /// The equations.
    #[error("the cell's equations: {0}")]
    Equations(#[from] bondcell_equations::EquationError),
    /// The simulation.
    #[error("the cell simulation failed: {0}")]
    Simulation(#[from] bondcell_sim::SimError),
    /// The road run it is compared with, or the powertrain's controller.
    #[error("{0}")]
    Vehicle(#[from] bondcell_vehicle::VehicleError),
    /// The cell controller refuses its configuration.
    #[error("the cell controller refuses its settings: {0}")]
    Controller(bondcell_cellctl::ConfigError),
    /// The compiled plant lacks a signal the cell loop needs (a defect of
    /// the graph builder, reported rather than panicking).
    #[error("the cell's plant has no signal `{name}`")]
    MissingSignal {
        /// The signal.
        name: &'static str,
    },
}

/// The speed sensor the cell controller reads.
pub type SpeedSensor = SpeedReading;

/// Settings of a cell run that are not the cell's or the vehicle's: how
/// it is integrated and recorded.
#[derive(Clone, Debug, Default)]
pub struct CellOptions {
    /// Output interval and integrator, as for the road run.
    pub vehicle: RunOptions,
}

/// Efficiencies between the cell machine's shaft and the grid (Fig. 2: the
/// machine, the bidirectional converter, the grid synchroniser).
pub type GridPath = bondcell_spec::GridPathSpec;

/// End-to-end efficiency of a grid path, each way.
pub fn grid_efficiency(g: &GridPath) -> f64 {
    g.machine * g.converter * g.synchroniser
}

/// Energy of a cell run (J).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellEnergy {
    /// Absorbed by the cell machine from the powertrain (at its shaft, net).
    pub absorbed_at_shaft: f64,
    /// Delivered by the cell machine to the powertrain (at its shaft).
    pub delivered_at_shaft: f64,
    /// Returned to the grid.
    pub returned_to_grid: f64,
    /// Drawn from the grid.
    pub drawn_from_grid: f64,
    /// Energy the powertrain delivered into the shaft while driving it.
    pub powertrain_output: f64,
    /// Share of the powertrain's output that went back to the grid.
    pub recovered_share: f64,
}

/// How closely the cell reproduced the road.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Comparison {
    /// Largest |v_cell − v_road| (km/h).
    pub max_speed_error_kmh: f64,
    /// RMS speed error (km/h).
    pub rms_speed_error_kmh: f64,
    /// RMS error of the powertrain torque at the wheels (N·m).
    pub rms_torque_error_nm: f64,
    /// Largest torque error (N·m).
    pub max_torque_error_nm: f64,
}

/// A finished cell run with its road reference.
#[derive(Clone, Debug)]
pub struct CellRun {
    /// The cell run: states, outputs, inputs.
    pub trace: Trace,
    /// The ECU's decisions on the cell.
    pub decisions: Vec<Decision>,
    /// The cell controller's commands, one per sample: (t, command).
    pub cell_commands: Vec<(f64, Command)>,
    /// The same vehicle on the road.
    pub road: VehicleRun,
    /// Cell against road.
    pub comparison: Comparison,
    /// Energy through the cell and to the grid.
    pub energy: CellEnergy,
}

/// How long the cell machine ran at its limits, and whether it tripped:
/// the emulation is exact only while the machine is inside its limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LimitReport {
    /// Time the torque asked for exceeded the machine's torque limit (s).
    pub torque_limited_s: f64,
    /// Time it exceeded `max_power/|ω|`, below the torque limit (s).
    pub power_limited_s: f64,
    /// The first sample at a limit (s), if any.
    pub first_limited_at: Option<f64>,
    /// The trips latched during the run (none: `Fault::NONE`).
    pub trips: Fault,
}

impl CellRun {
    /// The machine's limits over the run, from the controller's commands
    /// (each held for one sample period).
    pub fn limits(&self) -> LimitReport {
        let mut r = LimitReport {
            torque_limited_s: 0.0,
            power_limited_s: 0.0,
            first_limited_at: None,
            trips: Fault::NONE,
        };
        for w in self.cell_commands.windows(2) {
            let ((t, c), (t_next, _)) = (w[0], w[1]);
            let held = t_next - t;
            if c.fault.contains(Fault::TORQUE_LIMIT) {
                r.torque_limited_s += held;
            }
            if c.fault.contains(Fault::POWER_LIMIT) {
                r.power_limited_s += held;
            }
            if c.fault.is_limited() && r.first_limited_at.is_none() {
                r.first_limited_at = Some(t);
            }
            r.trips |= c.fault.intersection(Fault::TRIPS);
        }
        r
    }
}

/// The cell controller's target for `vehicle`: its road load with the same
/// standstill fade as the road model, and the inertia the cell stands in
/// for: the car's test mass and its wheels' inertia (`M + J_w/r_w²`; the
/// engine's is on the powertrain side). The wheels' share also enters the
/// grade force, which is then high by that share (1–3 %); the standard
/// cycles are flat.
pub fn road_target(vehicle: &VehicleSpec, rule: StandstillRule) -> RoadTarget {
    let (a, b, c) = vehicle.road_coefficients();
    RoadTarget {
        mass: vehicle.body.test_mass + vehicle.body.wheel_mass(),
        wheel_radius: vehicle.body.wheel_radius,
        a,
        b,
        c,
        v0: vehicle.standstill_speed,
        gravity: vehicle.body.gravity,
        grade: 0.0,
        standstill: match rule {
            StandstillRule::Fade => Standstill::Fade,
            StandstillRule::TableII => Standstill::TableII,
        },
    }
}

/// The cell controller's configuration for `vehicle` on `cell` (the road
/// load the cell file's set coefficients when it has them).
pub fn controller_config(vehicle: &VehicleSpec, cell: &CellSpec) -> Config {
    let m = &cell.machine;
    let loss = match m.loss {
        CellLoss::Viscous(r) => Loss::Viscous(r),
        ref other => {
            let (a, b, c) = other.shaft_coefficients(vehicle.body.wheel_radius);
            Loss::Polynomial {
                a,
                b,
                c,
                w0: LOSS_FADE_SPEED,
            }
        }
    };
    let mut road = road_target(vehicle, cell.standstill);
    // The dynamometer's set coefficients and inertia, when the cell file
    // has them (`bondcell dyno set-load`), in place of the vehicle's.
    if let Some(set) = cell.road_load_set {
        (road.a, road.b, road.c) = (set.a, set.b, set.c);
        road.mass = set.mass.unwrap_or(road.mass);
    }
    Config {
        road,
        cell: CellMachine {
            inertia: m.inertia,
            loss,
            max_torque: m.torque_limit,
            max_power: m.power_limit,
            max_speed: m.max_speed,
        },
        source: match cell.torque {
            TorqueReading::Sensor => TorqueSource::Sensor,
            TorqueReading::Observer(tau) => TorqueSource::Observer { tau },
        },
        mode: match cell.mode {
            EmulationMode::InverseDynamics => Mode::InverseDynamics,
            EmulationMode::VirtualVehicle { kp, ki } => Mode::VirtualVehicle { kp, ki },
            EmulationMode::TwoMass {
                powertrain_inertia,
                stiffness,
                damping,
            } => Mode::two_mass(
                m.inertia,
                cell.period(),
                powertrain_inertia,
                stiffness,
                damping,
            ),
        },
        period: cell.period(),
    }
}

/// The cell controller as a sampled controller of the plant.
struct CellLoop {
    ctl: CellController,
    period: f64,
    speed: usize,
    angle: usize,
    torque: usize,
    command: usize,
    /// The outputs read: speed, angle, torque.
    reads: [usize; 3],
    sensor: SpeedSensor,
    last_count: Option<i64>,
    noise: u64,
    log: Vec<(f64, Command)>,
}

impl CellLoop {
    /// The speed the sensor reports.
    fn measured_speed(&mut self, y: &[f64]) -> f64 {
        match self.sensor {
            SpeedSensor::Ideal => y[self.speed],
            SpeedSensor::Encoder { counts, noise } => {
                let step = 2.0 * std::f64::consts::PI / f64::from(counts.max(1));
                let count = (y[self.angle] / step).floor() as i64;
                let speed = match self.last_count.replace(count) {
                    Some(prev) => (count - prev) as f64 * step / self.period,
                    None => y[self.speed],
                };
                // A small LCG: reproducible noise, no dependency.
                self.noise = self
                    .noise
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let unit = (self.noise >> 11) as f64 / (1u64 << 53) as f64;
                speed + noise * (2.0 * unit - 1.0)
            }
        }
    }
}

impl Controller for CellLoop {
    fn period(&self) -> f64 {
        self.period
    }

    fn reads(&self) -> Option<&[usize]> {
        Some(&self.reads)
    }

    fn update(&mut self, t: f64, y: &[f64], u: &mut [f64]) {
        let m = Measurement {
            speed: self.measured_speed(y),
            shaft_torque: y[self.torque],
            applied_torque: u[self.command],
        };
        let cmd = self.ctl.step(&m);
        u[self.command] = cmd.torque;
        self.log.push((t, cmd));
    }
}

/// The powertrain-on-cell equations compiled once, to drive many cycles.
#[derive(Clone, Debug)]
pub struct CellModel {
    vehicle: VehicleSpec,
    cell: CellSpec,
    plant: Plant,
    handles: CellHandles,
    /// The powertrain's start ([`initial_state_on_cell`]), the rotor at rest.
    start: Vec<f64>,
}

/// The cell run alone (without the road reference).
#[derive(Clone, Debug)]
pub struct CellOnly {
    /// States, outputs, inputs.
    pub trace: Trace,
    /// The ECU's decisions.
    pub decisions: Vec<Decision>,
    /// The cell controller's commands.
    pub cell_commands: Vec<(f64, Command)>,
}

impl CellModel {
    /// Build the graph of `vehicle`'s powertrain on `cell`, derive and
    /// compile its equations with `backend`.
    pub fn new(
        vehicle: &VehicleSpec,
        cell: &CellSpec,
        backend: bondcell_sim::Backend,
    ) -> Result<CellModel, CellError> {
        let graph = powertrain_on_cell(vehicle, cell)?;
        let sys = bondcell_equations::derive(&graph)?;
        let read = measured(vehicle);
        let mut outputs: Vec<&str> = read.clone();
        outputs.extend(["shaft.f", "machine.e", "angle.q"]);
        outputs.extend(logged(vehicle));
        // What the ECU and the cell controller read at their samples.
        let mut builder = Plant::builder(&sys)
            .outputs(&outputs)
            .sampled_outputs(&read)
            .sampled_outputs(&CELL_MEASURED)
            .backend(backend);
        for (state, power) in cell_meters(vehicle) {
            builder = builder.integrate(state, power);
        }
        let plant = builder.build()?;
        let handles = CellHandles::resolve(&plant)?;
        let start = initial_state_on_cell(vehicle, &plant)?;
        Ok(CellModel {
            vehicle: vehicle.clone(),
            cell: cell.clone(),
            plant,
            handles,
            start,
        })
    }

    /// The compiled plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The plant's signals the run drives and reads, resolved once.
    pub fn handles(&self) -> CellHandles {
        self.handles
    }

    /// The states a run starts from before the cell rotor is set to the
    /// cycle's first speed ([`initial_state_on_cell`]).
    pub fn initial_state(&self) -> &[f64] {
        &self.start
    }

    /// Drive `cycle` on the cell.
    pub fn run(&self, cycle: &DriveCycle, options: &CellOptions) -> Result<CellOnly, CellError> {
        let (vehicle, cell) = (&self.vehicle, &self.cell);
        let mut plant = self.plant.clone();
        let h = self.handles;
        let (speed, torque, angle, command) = (h.shaft_speed, h.shaft_torque, h.angle, h.command);
        let ctl =
            CellController::new(controller_config(vehicle, cell)).map_err(CellError::Controller)?;
        // An encoder's differenced counts are the mean speed over the last
        // sample, not the speed at the instant: tell the controller.
        let ctl = match cell.speed {
            SpeedSensor::Ideal => ctl,
            SpeedSensor::Encoder { .. } => ctl.with_speed_signal(SpeedSignal::SampleMean),
        };
        let period = cell.period();
        let mut cell_loop = CellLoop {
            ctl,
            period,
            speed,
            angle,
            torque,
            command,
            reads: [speed, angle, torque],
            sensor: cell.speed,
            last_count: None,
            noise: 0x2545_f491_4f6c_dd1d,
            // One command per sample: reserved, the log never reallocates.
            log: Vec::with_capacity({
                let n = (cycle.duration_s() / period).ceil() + 2.0;
                if n < 1e8 {
                    n as usize
                } else {
                    0
                }
            }),
        };
        let mut ecu = PowertrainController::new(vehicle, cycle, &plant)?;
        let mut u0 = vec![0.0; plant.input_names().len()];
        ecu.initial_inputs(&mut u0);
        plant.set_inputs(&u0)?;
        // The powertrain's own states as on the road; the cell's rotor
        // at the cycle's first speed in place of the car.
        let mut x0 = self.start.clone();
        x0[h.rotor_momentum] =
            cell.machine.inertia * cycle.speed_at(0.0) / vehicle.body.wheel_radius;
        let mut sim = Simulation::new(plant, options.vehicle.method, 0.0, &x0)?;
        // The ECU first: the cell's torque sensor then reads what it commanded.
        let trace = sim.run(
            cycle.duration_s(),
            options.vehicle.dt_out,
            &mut [&mut ecu, &mut cell_loop],
        )?;
        Ok(CellOnly {
            trace,
            decisions: ecu.take_log(),
            cell_commands: cell_loop.log,
        })
    }
}

/// The powertrain's states at the start on the cell: the battery and the
/// engine as on the road (no car: its state is the cell rotor's, at rest).
pub fn initial_state_on_cell(vehicle: &VehicleSpec, plant: &Plant) -> Result<Vec<f64>, CellError> {
    match initial_state(vehicle, plant, 0.0) {
        Ok(x) => Ok(x),
        // No `car.p` on the cell: set the others by hand.
        Err(_) => {
            let mut x0 = vec![0.0; plant.state_count()];
            if let (Some(b), Some(i)) = (&vehicle.battery, plant.state_index("battery.q")) {
                x0[i] = b.initial_soc * b.capacity;
            }
            if let Some(i) = plant.state_index("flywheel.p") {
                x0[i] = vehicle.engine.inertia * vehicle.engine.idle_speed;
            }
            Ok(x0)
        }
    }
}

/// Drive `cycle` with `vehicle`'s powertrain on `cell`, and on the road
/// for comparison.
pub fn run_on_cell(
    vehicle: &VehicleSpec,
    cell: &CellSpec,
    cycle: &DriveCycle,
    options: &CellOptions,
) -> Result<CellRun, CellError> {
    let model = CellModel::new(vehicle, cell, bondcell_sim::Backend::Interpreter)?;
    let road = run_cycle(vehicle, cycle, &options.vehicle)?;
    finish_on_cell(&model, cell, cycle, options, road)
}

/// [`run_on_cell`] on a compiled `model` (of its backend), against a road
/// run made by the caller (its own backend and settings).
pub fn run_compiled_on_cell(
    model: &CellModel,
    cycle: &DriveCycle,
    options: &CellOptions,
    road: VehicleRun,
) -> Result<CellRun, CellError> {
    finish_on_cell(model, &model.cell, cycle, options, road)
}

fn finish_on_cell(
    model: &CellModel,
    cell: &CellSpec,
    cycle: &DriveCycle,
    options: &CellOptions,
    road: VehicleRun,
) -> Result<CellRun, CellError> {
    let CellOnly {
        trace,
        decisions,
        cell_commands,
    } = model.run(cycle, options)?;
    let comparison = compare(&road.trace, &trace);
    // The cell trace's columns from the handles: states, then outputs.
    let (h, n) = (model.handles, model.plant.state_count());
    let energy = energy_of(
        &trace.time,
        &trace.column_at(n + h.machine_torque),
        &trace.column_at(n + h.shaft_speed),
        &trace.column_at(n + h.shaft_torque),
        &cell.grid,
    );
    Ok(CellRun {
        trace,
        decisions,
        cell_commands,
        road,
        comparison,
        energy,
    })
}

/// Split the cell machine's shaft power by sign and carry each part through
/// the grid path: absorbing, the machine returns P·η to the grid; driving,
/// it draws P/η.
pub fn cell_energy(trace: &Trace, grid: &GridPath) -> CellEnergy {
    let col = |name: &str| trace.column(name).unwrap_or_default();
    energy_of(
        &trace.time,
        &col("machine.e"),
        &col("shaft.f"),
        &col("shaft.e"),
        grid,
    )
}

/// [`cell_energy`] of the columns: time `t`, the machine's torque `e`, the
/// shaft's speed `f` and torque `te`.
fn energy_of(t: &[f64], e: &[f64], f: &[f64], te: &[f64], grid: &GridPath) -> CellEnergy {
    let eta = grid_efficiency(grid);
    let (mut absorbed, mut delivered) = (0.0, 0.0);
    for k in 1..t.len().min(e.len()).min(f.len()) {
        // Trapezoids of the positive and negative parts of the power.
        let p0 = e[k - 1] * f[k - 1];
        let p1 = e[k] * f[k];
        let dt = t[k] - t[k - 1];
        absorbed += 0.5 * (p0.max(0.0) + p1.max(0.0)) * dt;
        delivered += 0.5 * ((-p0).max(0.0) + (-p1).max(0.0)) * dt;
    }
    // What the powertrain delivered into the shaft, counting only the
    // intervals it drove the cell (kinetic energy handed back by the
    // emulated vehicle is not the powertrain's output).
    let mut output = 0.0;
    for k in 1..t.len().min(te.len()).min(f.len()) {
        let (p0, p1) = (te[k - 1] * f[k - 1], te[k] * f[k]);
        output += 0.5 * (p0.max(0.0) + p1.max(0.0)) * (t[k] - t[k - 1]);
    }
    let returned = absorbed * eta;
    CellEnergy {
        absorbed_at_shaft: absorbed,
        delivered_at_shaft: delivered,
        returned_to_grid: returned,
        drawn_from_grid: delivered / eta,
        powertrain_output: output,
        recovered_share: if output > 0.0 { returned / output } else { 0.0 },
    }
}

/// Speed and wheel-torque errors of the cell run against the road run, at
/// their common output times.
pub fn compare(road: &Trace, cell: &Trace) -> Comparison {
    let (vr, vc) = (
        road.column("v_vehicle").unwrap_or_default(),
        cell.column("v_vehicle").unwrap_or_default(),
    );
    let (tr, tc) = (
        road.column("shaft.e").unwrap_or_default(),
        cell.column("shaft.e").unwrap_or_default(),
    );
    let n = vr.len().min(vc.len()).min(tr.len()).min(tc.len());
    let (mut max_v, mut sum_v, mut max_t, mut sum_t) = (0.0f64, 0.0, 0.0f64, 0.0);
    for k in 0..n {
        let dv = (vc[k] - vr[k]) * 3.6;
        let dt = tc[k] - tr[k];
        max_v = max_v.max(dv.abs());
        max_t = max_t.max(dt.abs());
        sum_v += dv * dv;
        sum_t += dt * dt;
    }
    let n = n.max(1) as f64;
    Comparison {
        max_speed_error_kmh: max_v,
        rms_speed_error_kmh: (sum_v / n).sqrt(),
        rms_torque_error_nm: (sum_t / n).sqrt(),
        max_torque_error_nm: max_t,
    }
}

impl CellRun {
    /// The run as columns: time, cycle speed, vehicle speed on the road and
    /// on the cell (km/h), their difference, powertrain torque at the wheels
    /// on the road and on the cell (N·m), cell machine torque (N·m), engine
    /// speed (rpm), gear, state of charge.
    pub fn columns(&self) -> (Vec<String>, Vec<Vec<f64>>) {
        const NAMES: [&str; 11] = [
            "t",
            "v_cycle_kmh",
            "v_road_kmh",
            "v_cell_kmh",
            "speed_error_kmh",
            "T_pwt_road",
            "T_pwt_cell",
            "T_cell",
            "engine_rpm",
            "gear",
            "soc",
        ];
        let n = self.trace.time.len();
        let nan = || vec![f64::NAN; n];
        let col = |t: &Trace, name: &str| t.column(name).unwrap_or_else(nan);
        let (vr, vc) = (
            col(&self.road.trace, "v_vehicle"),
            col(&self.trace, "v_vehicle"),
        );
        let (tr, tc, tm) = (
            col(&self.road.trace, "shaft.e"),
            col(&self.trace, "shaft.e"),
            col(&self.trace, "machine.e"),
        );
        let (we, soc) = (col(&self.trace, "ICE.f"), col(&self.trace, "soc"));
        let mut rows = Vec::with_capacity(n);
        let mut d = 0;
        for (k, &t) in self.trace.time.iter().enumerate() {
            while d + 1 < self.decisions.len() && self.decisions[d + 1].t <= t + 1e-9 {
                d += 1;
            }
            let (gear, target) = self
                .decisions
                .get(d)
                .map_or((1, f64::NAN), |x| (x.gear, x.target_speed));
            let (r, c) = (vr.get(k).copied().unwrap_or(f64::NAN), vc[k]);
            rows.push(vec![
                t,
                target * 3.6,
                r * 3.6,
                c * 3.6,
                (c - r) * 3.6,
                tr.get(k).copied().unwrap_or(f64::NAN),
                tc[k],
                tm[k],
                we[k] * 30.0 / std::f64::consts::PI,
                gear as f64,
                soc[k],
            ]);
        }
        (NAMES.iter().map(|s| s.to_string()).collect(), rows)
    }

    /// [`CellRun::columns`] as CSV text.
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
