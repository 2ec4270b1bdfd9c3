//! The cell under test: the machine as it is (the plant the verifications
//! measure) and the controller as it is configured (its target, its idea
//! of the machine, its torque source and mode), run together in
//! bondcell-sim.
//!
//! The plant is Fig. 5: `J·ω̇ = T_pwt − T_loss(ω) − T_cell`, built by
//! [`plant_graph`] with the element names of `bondcell_cell::cell_for_law`
//! and any loss curve (constant, viscous, quadratic). The cell and the car
//! it emulates come from data files (`cells/*.toml`, `vehicles/*.toml`,
//! [`CellUnderTest::new`]); the controller's configuration is
//! `bondcell_cell::controller_config`'s, as `bondcell cell` runs it. The
//! controller is `bondcell_cellctl::CellController`, sampled
//! with zero-order hold, reading the shaft speed (ideal, or an encoder's
//! differenced counts) and the shaft torque sensor `e(PWT)`; the
//! powertrain side is a torque program ([`Powertrain`]) updated at 10 kHz,
//! before the cell controller when both are due.

use bondcell_cellctl::{
    CellController, Command, Config, Measurement, Mode, SpeedSignal, TorqueSource,
};
use bondcell_graph::{BondGraph, ElementKind as K, GraphBuilder, LawText as L, SignalText as S};
use bondcell_sim::{Controller, Method, Plant, Simulation};
use bondcell_spec::{CellSpec, SpeedReading, VehicleSpec};

use crate::noise::Noise;

/// Speed (rad/s) over which the constant part of a loss curve fades in,
/// `c0·tanh(ω/ω0)`: a friction, zero at rest.
pub const LOSS_FADE_SPEED: f64 = 0.1;
/// Rate of the powertrain's torque program (Hz).
pub const POWERTRAIN_RATE: f64 = 10_000.0;
/// RK4 steps per cell-controller sample.
const STEPS_PER_SAMPLE: f64 = 4.0;

/// Why a run of the cell failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CellError {
    /// The cell's bond graph.
    #[error("the cell's bond graph is invalid: {0}")]
    Graph(#[from] bondcell_graph::GraphErrors),
    /// Its equations.
    #[error("the cell's equations: {0}")]
    Equations(#[from] bondcell_equations::EquationError),
    /// The simulation.
    #[error("the cell simulation failed: {0}")]
    Simulation(#[from] bondcell_sim::SimError),
    /// The controller refused its configuration.
    #[error("the cell controller refused its configuration: {0}")]
    Controller(bondcell_cellctl::ConfigError),
    /// The cell's plant lacks a variable this crate's own graph declares
    /// (a defect here, not a user's mistake).
    #[error("the cell plant has no {kind} `{name}`")]
    MissingVariable {
        /// Output, input or state.
        kind: &'static str,
        /// Its name in the graph.
        name: &'static str,
    },
    /// Load setting: the mass to program is not a positive number of kg.
    #[error("the mass to program must be a positive number of kg, not {0}")]
    Mass(f64),
    /// Load setting: fewer than three reference speeds.
    #[error("load setting needs at least three reference speeds, not {0}")]
    TooFewReferenceSpeeds(usize),
    /// Load setting: a non-positive interval half-width or tolerance.
    #[error(
        "the interval half-width ({half_width_kmh} km/h) and the tolerance ({tolerance} N) must be positive"
    )]
    Interval {
        /// Half-width (km/h).
        half_width_kmh: f64,
        /// Tolerance (N).
        tolerance: f64,
    },
    /// Load setting: a reference speed within the half-width of standstill.
    #[error("every reference speed must exceed the interval half-width of {0} km/h")]
    ReferenceSpeedTooLow(f64),
    /// The coastdown on the cell missed reference speeds, so no correction
    /// can be fitted.
    #[error("the coastdown on the cell missed reference speeds: no correction can be fitted")]
    NoCorrection,
    /// A target road load that does not slow the vehicle between the
    /// speeds of a coastdown.
    #[error(
        "the target road load ({a:.1} N, {b:.3} N·s/m, {c:.4} N·s²/m²) does not slow the vehicle between {low_kmh:.1} and {high_kmh:.1} km/h"
    )]
    TargetDoesNotSlow {
        /// A (N).
        a: f64,
        /// B (N·s/m).
        b: f64,
        /// C (N·s²/m²).
        c: f64,
        /// Lower speed (km/h).
        low_kmh: f64,
        /// Upper speed (km/h).
        high_kmh: f64,
    },
    /// A drive log asked for at a non-positive rate or wheel radius.
    #[error(
        "the logging rate ({rate_hz} Hz) and the wheel radius ({wheel_radius} m) must be positive"
    )]
    LogSettings {
        /// Logging rate (Hz).
        rate_hz: f64,
        /// Wheel radius (m).
        wheel_radius: f64,
    },
}

/// A loss torque `T_loss(ω) = c0·tanh(ω/ω0) + c1·ω + c2·ω·|ω|` (N·m):
/// constant (Coulomb, faded in over [`LOSS_FADE_SPEED`]), viscous and
/// quadratic (windage) parts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LossCurve {
    /// Constant part `c0` (N·m).
    pub constant: f64,
    /// Viscous part `c1` (N·m·s/rad).
    pub viscous: f64,
    /// Quadratic part `c2` (N·m·s²/rad²).
    pub quadratic: f64,
}

impl LossCurve {
    /// A viscous loss only.
    pub const fn viscous(r: f64) -> Self {
        LossCurve {
            constant: 0.0,
            viscous: r,
            quadratic: 0.0,
        }
    }

    /// `T_loss(ω)` (N·m).
    pub fn torque(&self, omega: f64) -> f64 {
        self.constant * (omega / LOSS_FADE_SPEED).tanh()
            + self.viscous * omega
            + self.quadratic * omega * omega.abs()
    }
}

/// The cell machine as it is: what the verifications measure.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellPlant {
    /// Rotor inertia (kg·m²).
    pub inertia: f64,
    /// Loss torque.
    pub loss: LossCurve,
}

impl CellPlant {
    /// The machine of a cell file, its loss curve at the shaft of a car
    /// whose wheel radius is `wheel_radius` (m; a loss stated at the roller
    /// is a force at the emulated wheel).
    pub fn of_spec(spec: &CellSpec, wheel_radius: f64) -> Self {
        let (constant, viscous, quadratic) = spec.machine.loss.shaft_coefficients(wheel_radius);
        CellPlant {
            inertia: spec.machine.inertia,
            loss: LossCurve {
                constant,
                viscous,
                quadratic,
            },
        }
    }
}

/// The speed the controller reads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpeedSensor {
    /// The shaft speed at the sample instant.
    Ideal,
    /// An incremental encoder of `lines` counts per revolution, its counts
    /// differenced over each sample (the controller is told: the mean speed
    /// over the last sample, `SpeedSignal::SampleMean`).
    Encoder {
        /// Counts per revolution.
        lines: u32,
        /// Amplitude of a uniform noise added to the differenced speed
        /// (rad/s), as a cell file's `speed_sensor.noise`.
        noise: f64,
    },
}

impl From<SpeedReading> for SpeedSensor {
    fn from(s: SpeedReading) -> Self {
        match s {
            SpeedReading::Ideal => SpeedSensor::Ideal,
            SpeedReading::Encoder { counts, noise } => SpeedSensor::Encoder {
                lines: counts,
                noise,
            },
        }
    }
}

/// The cell and its controller, as one value: what every verification,
/// the identification and the load setting take.
#[derive(Clone, Debug, PartialEq)]
pub struct CellUnderTest {
    /// The machine as it is.
    pub plant: CellPlant,
    /// The controller as configured: target vehicle, its model of the
    /// machine (`cell`), torque source, mode, period.
    pub controller: Config,
    /// The speed sensor the controller reads.
    pub sensor: SpeedSensor,
    /// Rated power of the cell (W), for the scaling of the verification
    /// limits ([`crate::Limits::for_rated_power`]).
    pub rated_power: f64,
}

impl CellUnderTest {
    /// The cell of a cell file emulating the car of a vehicle file: the
    /// machine as the file states it, the controller as `bondcell cell`
    /// configures it (`bondcell_cell::controller_config`: it knows the
    /// machine exactly, its mode, torque source and rate from the file), the
    /// file's speed sensor, rated power its power limit.
    pub fn new(vehicle: &VehicleSpec, cell: &CellSpec) -> Self {
        let controller = bondcell_cell::controller_config(vehicle, cell);
        CellUnderTest {
            plant: CellPlant::of_spec(cell, vehicle.body.wheel_radius),
            rated_power: cell.machine.power_limit,
            controller,
            sensor: cell.speed.into(),
        }
    }

    /// The paper's cell (`cells/paper_cell.toml`, Table II) emulating the
    /// paper's car (`vehicles/paper_hev.toml`, Table I).
    pub fn paper() -> Self {
        CellUnderTest::new(&bondcell_spec::paper_hev(), &bondcell_spec::paper_cell())
    }

    /// With another torque source.
    pub fn with_source(mut self, source: TorqueSource) -> Self {
        self.controller.source = source;
        self
    }

    /// With another mode.
    pub fn with_mode(mut self, mode: Mode) -> Self {
        self.controller.mode = mode;
        self
    }

    /// With another speed sensor.
    pub fn with_sensor(mut self, sensor: SpeedSensor) -> Self {
        self.sensor = sensor;
        self
    }

    /// The target's wheel radius (m): shaft speed to vehicle speed.
    pub fn wheel_radius(&self) -> f64 {
        self.controller.road.wheel_radius
    }

    /// The inertia the controller believes the machine has (kg·m²).
    pub fn stated_inertia(&self) -> f64 {
        self.controller.cell.inertia
    }

    /// The loss torque the controller compensates (N·m) at `omega`.
    pub fn stated_loss(&self, omega: f64) -> f64 {
        self.controller.cell.loss.torque(omega)
    }

    /// The plant's bond graph.
    pub fn graph(&self) -> Result<BondGraph, CellError> {
        plant_graph(&self.plant)
    }
}

/// The cell of Fig. 5 with a general loss curve, element names as in
/// `bondcell_cell::cell_for_law` (whose loss law it is for a curve; a
/// viscous loss gives the same numbers: `0·tanh(x)` and `0·f·|f|` are 0).
pub fn plant_graph(plant: &CellPlant) -> Result<BondGraph, CellError> {
    let l = plant.loss;
    let mut g = GraphBuilder::new();
    g.parameter("J_cell", plant.inertia)
        .parameter("c0", l.constant)
        .parameter("c1", l.viscous)
        .parameter("c2", l.quadratic)
        .parameter("w0", LOSS_FADE_SPEED);
    g.signal("T_pwt", S::Input).signal("T_cell", S::Input);
    g.element(K::MSe, "PWT", L::value("T_pwt"))
        .element(K::One, "cell", L::None)
        .element(K::I, "I1cell", L::value("J_cell"))
        .element(
            K::R,
            "R1cell",
            L::effort("c0*tanh(f/w0) + c1*f + c2*f*abs(f)"),
        )
        .element(K::MSe, "MSe5", L::value("T_cell"));
    g.bond("PWT", "cell")
        .bond("cell", "I1cell")
        .bond("cell", "R1cell")
        .bond("cell", "MSe5");
    Ok(g.build()?)
}

/// The compiled plant: state `I1cell.p`, inputs `T_pwt`, `T_cell`,
/// outputs speed and shaft torque, each resolved to its index once, here.
#[derive(Clone, Debug)]
pub(crate) struct CompiledCell {
    pub plant: Plant,
    /// State: the rotor's momentum `I1cell.p`.
    pub momentum: usize,
    pub speed: usize,
    pub torque: usize,
    pub t_pwt: usize,
    pub t_cell: usize,
}

pub(crate) fn compile(plant: &CellPlant) -> Result<CompiledCell, CellError> {
    let graph = plant_graph(plant)?;
    let sys = bondcell_equations::derive(&graph)?;
    let compiled = Plant::builder(&sys)
        .outputs(&["I1cell.f", "PWT.e"])
        .sampled_outputs(&["I1cell.f", "PWT.e"])
        .build()?;
    let out = |name: &'static str| {
        compiled
            .output_index(name)
            .ok_or(CellError::MissingVariable {
                kind: "output",
                name,
            })
    };
    let input = |name: &'static str| {
        compiled
            .input_index(name)
            .ok_or(CellError::MissingVariable {
                kind: "input",
                name,
            })
    };
    let momentum = compiled
        .state_index("I1cell.p")
        .ok_or(CellError::MissingVariable {
            kind: "state",
            name: "I1cell.p",
        })?;
    Ok(CompiledCell {
        momentum,
        speed: out("I1cell.f")?,
        torque: out("PWT.e")?,
        t_pwt: input("T_pwt")?,
        t_cell: input("T_cell")?,
        plant: compiled,
    })
}

/// What the powertrain does to the shaft during a test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Powertrain {
    /// Nothing: disconnected, or in neutral with its drag in the plant.
    Free,
    /// A constant torque (N·m).
    Constant(f64),
    /// A powertrain in neutral on the shaft: its own drag, `−loss(ω)`
    /// (N·m), felt by the torque sensor like any powertrain torque (the
    /// vehicle's losses on the dynamometer that load setting, SAE J2264 and
    /// GTR 15 Annex 4, takes out of the set coefficients).
    Drag(LossCurve),
    /// `before` (N·m) until `at` (s), `after` from then on.
    Step {
        /// Torque before the step (N·m).
        before: f64,
        /// Torque after it (N·m).
        after: f64,
        /// Time of the step (s).
        at: f64,
    },
}

impl Powertrain {
    /// The torque (N·m) at `t` (s) and shaft speed `omega` (rad/s).
    pub fn torque(&self, t: f64, omega: f64) -> f64 {
        match *self {
            Powertrain::Free => 0.0,
            Powertrain::Constant(x) => x,
            Powertrain::Drag(loss) => -loss.torque(omega),
            Powertrain::Step { before, after, at } => {
                if t < at {
                    before
                } else {
                    after
                }
            }
        }
    }
}

/// One test run of the cell.
#[derive(Clone, Debug, PartialEq)]
pub struct TestRun {
    /// The controller for this test (a verification programs its own
    /// target: inertia, road load); `None`: the machine applies no torque
    /// (the record is still taken at the cell controller's period).
    pub controller: Option<Config>,
    /// Initial shaft speed (rad/s).
    pub initial_speed: f64,
    /// Duration (s).
    pub duration: f64,
    /// The powertrain's torque.
    pub powertrain: Powertrain,
}

/// The record of a run, one row per cell-controller sample.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CellRecord {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// True shaft speed (rad/s).
    pub speed: Vec<f64>,
    /// Shaft torque `e(PWT)` (N·m).
    pub shaft_torque: Vec<f64>,
    /// The controller's commands.
    pub command: Vec<Command>,
}

impl CellRecord {
    /// The first time (s, linear between samples) the speed falls to `w`
    /// (rad/s) going down (`falling`) or rises to it going up.
    pub fn crossing(&self, w: f64, falling: bool) -> Option<f64> {
        (1..self.t.len()).find_map(|k| {
            let (a, b) = (self.speed[k - 1], self.speed[k]);
            let crossed = if falling {
                a > w && b <= w
            } else {
                a < w && b >= w
            };
            crossed.then(|| self.t[k - 1] + (self.t[k] - self.t[k - 1]) * (a - w) / (a - b))
        })
    }

    /// The time-weighted mean of `column` over `[t0, t1]` (trapezoids on
    /// the samples inside).
    pub fn mean_over(&self, column: &[f64], t0: f64, t1: f64) -> f64 {
        let (mut sum, mut span) = (0.0, 0.0);
        for k in 1..self.t.len() {
            let (a, b) = (self.t[k - 1].max(t0), self.t[k].min(t1));
            if b > a {
                sum += 0.5 * (column[k - 1] + column[k]) * (b - a);
                span += b - a;
            }
        }
        if span > 0.0 {
            sum / span
        } else {
            f64::NAN
        }
    }
}

/// The powertrain's torque program as a sampled controller.
struct PowertrainLoop {
    program: Powertrain,
    input: usize,
    reads: [usize; 1],
}

impl Controller for PowertrainLoop {
    fn period(&self) -> f64 {
        1.0 / POWERTRAIN_RATE
    }

    fn reads(&self) -> Option<&[usize]> {
        Some(&self.reads)
    }

    fn update(&mut self, t: f64, y: &[f64], u: &mut [f64]) {
        u[self.input] = self.program.torque(t, y[self.reads[0]]);
    }
}

/// The cell controller as a sampled controller, with its speed sensor.
struct CellLoop {
    ctl: Option<CellController>,
    period: f64,
    sensor: SpeedSensor,
    reads: [usize; 2],
    command: usize,
    /// The shaft angle (rad): the trapezoidal integral of the speed at the
    /// samples, within 10⁻⁹ rad of the exact one here, far below a count.
    angle: f64,
    last_count: Option<i64>,
    noise: Noise,
    record: CellRecord,
}

impl CellLoop {
    fn measured_speed(&mut self, y: &[f64]) -> f64 {
        let [speed, _] = self.reads;
        if let Some(&last) = self.record.speed.last() {
            self.angle += 0.5 * (last + y[speed]) * self.period;
        }
        match self.sensor {
            SpeedSensor::Ideal => y[speed],
            SpeedSensor::Encoder { lines, noise } => {
                let step = 2.0 * std::f64::consts::PI / f64::from(lines.max(1));
                let count = (self.angle / step).floor() as i64;
                let w = match self.last_count.replace(count) {
                    Some(prev) => (count - prev) as f64 * step / self.period,
                    None => y[speed],
                };
                if noise > 0.0 {
                    w + noise * (2.0 * self.noise.uniform() - 1.0)
                } else {
                    w
                }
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
        let [speed, torque] = self.reads;
        let m = Measurement {
            speed: self.measured_speed(y),
            shaft_torque: y[torque],
            applied_torque: u[self.command],
        };
        let cmd = match self.ctl.as_mut() {
            Some(ctl) => ctl.step(&m),
            None => Command::default(),
        };
        u[self.command] = cmd.torque;
        self.record.t.push(t);
        self.record.speed.push(y[speed]);
        self.record.shaft_torque.push(y[torque]);
        self.record.command.push(cmd);
    }
}

impl CellUnderTest {
    /// Run `test` on this cell's plant and sensor.
    pub fn run(&self, test: &TestRun) -> Result<CellRecord, CellError> {
        let compiled = compile(&self.plant)?;
        self.run_compiled(compiled, test)
    }

    pub(crate) fn run_compiled(
        &self,
        compiled: CompiledCell,
        test: &TestRun,
    ) -> Result<CellRecord, CellError> {
        let ctl = match test.controller {
            Some(config) => {
                let ctl = CellController::new(config).map_err(CellError::Controller)?;
                Some(match self.sensor {
                    SpeedSensor::Ideal => ctl,
                    SpeedSensor::Encoder { .. } => ctl.with_speed_signal(SpeedSignal::SampleMean),
                })
            }
            None => None,
        };
        let period = test.controller.map_or(self.controller.period, |c| c.period);
        let samples = (test.duration / period).ceil() as usize + 2;
        let mut cell = CellLoop {
            ctl,
            period,
            sensor: self.sensor,
            reads: [compiled.speed, compiled.torque],
            command: compiled.t_cell,
            angle: 0.0,
            last_count: None,
            noise: Noise::new(0x5EED),
            record: CellRecord {
                t: Vec::with_capacity(samples),
                speed: Vec::with_capacity(samples),
                shaft_torque: Vec::with_capacity(samples),
                command: Vec::with_capacity(samples),
            },
        };
        let mut powertrain = PowertrainLoop {
            program: test.powertrain,
            input: compiled.t_pwt,
            reads: [compiled.speed],
        };
        let mut x0 = vec![0.0; compiled.plant.state_count()];
        x0[compiled.momentum] = self.plant.inertia * test.initial_speed;
        let method = Method::Rk4 {
            h: period / STEPS_PER_SAMPLE,
        };
        let mut sim = Simulation::new(compiled.plant, method, 0.0, &x0)?;
        // The powertrain first: the torque sensor then reads what it applies.
        sim.run(
            test.duration,
            test.duration,
            &mut [&mut powertrain, &mut cell],
        )?;
        Ok(cell.record)
    }
}
