//! The rig's three sampled controllers, as a DSP runs them:
//! - [`DriveLoop`] (1 kHz): the induction machine's PI speed loop on the
//!   scaled cycle and the V/Hz law: it commands the inverter's frequency
//!   and voltage;
//! - [`CellLoop`] (1 kHz): the real `bondcell_cellctl::CellController` in
//!   observer mode (eq. 6 from the encoder speed and the known armature
//!   current, eq. 5 to the road of Fig. 3): it commands the DC machine's
//!   armature current;
//! - [`CurrentLoop`] (10 kHz): the DC machine's armature-current PI: it
//!   commands the armature voltage.
//!
//! The cell loop hands the current reference to the current loop, and the
//! current loop hands the armature current it sampled back (its mean over
//! the last cell period is the "known" cell torque of eq. 6), through a
//! shared [`Bus`]; the simulator runs them in that order at common
//! instants.

use std::cell::RefCell;
use std::f64::consts::PI;
use std::rc::Rc;

use bondcell_blocks::{AntiWindup, LowPass, Pi, PiConfig, RateLimiter, TorqueEnvelope};
use bondcell_cellctl::{CellController, Command, Measurement};
use bondcell_cycles::DriveCycle;
use bondcell_sim::{Controller, Plant};

use super::config::{RigConfig, RigSensor, VoltsPerHertz};
use super::machine::InductionMachine;
use super::RigError;

/// Index of a plant output by name.
pub(crate) fn output(plant: &Plant, name: &str) -> Result<usize, RigError> {
    plant
        .output_index(name)
        .ok_or_else(|| RigError::MissingVariable {
            place: "rig plant",
            kind: "output",
            name: name.to_string(),
        })
}

/// Index of a plant input by name.
pub(crate) fn input(plant: &Plant, name: &str) -> Result<usize, RigError> {
    plant
        .input_index(name)
        .ok_or_else(|| RigError::MissingVariable {
            place: "rig plant",
            kind: "input",
            name: name.to_string(),
        })
}

/// The signals of a plant that the induction machine's drive reads and
/// drives, resolved from their names once, when the plant is built: the
/// drive's loop indexes with these.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DriveHandles {
    /// Output: the shaft speed (rad/s).
    pub speed: usize,
    /// Output: the shaft angle (rad).
    pub angle: usize,
    /// Input: the stator voltage `v_s` (V).
    pub stator_voltage: usize,
    /// Input: the inverter's electrical frequency `w_e` (rad/s).
    pub frequency: usize,
}

impl DriveHandles {
    /// The drive's signals on the rig's plant ([`rig_graph`](super::rig_graph)):
    /// speed `Jrig.f`, angle `angle.q`.
    pub fn rig(plant: &Plant) -> Result<DriveHandles, RigError> {
        DriveHandles::named(plant, "Jrig.f", "angle.q")
    }

    /// The drive's signals on the simple model ([`road_graph`](super::road_graph)):
    /// speed `shaft.f`, angle `angle.q`.
    pub fn road(plant: &Plant) -> Result<DriveHandles, RigError> {
        DriveHandles::named(plant, "shaft.f", "angle.q")
    }

    /// The drive's signals on any plant with the induction machine's
    /// inputs `v_s`, `w_e`, the speed and angle the named outputs.
    pub fn named(plant: &Plant, speed: &str, angle: &str) -> Result<DriveHandles, RigError> {
        Ok(DriveHandles {
            speed: output(plant, speed)?,
            angle: output(plant, angle)?,
            stator_voltage: input(plant, "v_s")?,
            frequency: input(plant, "w_e")?,
        })
    }
}

/// The rig plant's signals its loops read and drive, resolved from their
/// names once, when the plant is built ([`RigHandles::resolve`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RigHandles {
    /// The induction machine's drive.
    pub drive: DriveHandles,
    /// Output: the DC machine's armature current `La.f` (A).
    pub armature_current: usize,
    /// Input: the DC machine's armature voltage `v_a` (V).
    pub armature_voltage: usize,
}

impl RigHandles {
    /// The handles of the rig's plant ([`rig_plant`](super::rig_plant));
    /// an error names the first signal it lacks.
    pub fn resolve(plant: &Plant) -> Result<RigHandles, RigError> {
        Ok(RigHandles {
            drive: DriveHandles::rig(plant)?,
            armature_current: output(plant, "La.f")?,
            armature_voltage: input(plant, "v_a")?,
        })
    }
}

/// A speed measurement as a controller takes it at its samples.
#[derive(Clone, Debug)]
pub(crate) struct SpeedMeter {
    sensor: RigSensor,
    period: f64,
    last: Option<i64>,
}

impl SpeedMeter {
    pub fn new(sensor: RigSensor, period: f64) -> SpeedMeter {
        SpeedMeter {
            sensor,
            period,
            last: None,
        }
    }

    /// The speed (rad/s) from the shaft `angle` (rad) and its exact speed.
    pub fn measure(&mut self, angle: f64, speed: f64) -> f64 {
        match self.sensor {
            RigSensor::Ideal => speed,
            RigSensor::Encoder { counts } => {
                let q = 2.0 * PI / f64::from(counts.max(1));
                let count = (angle / q).floor() as i64;
                match self.last.replace(count) {
                    Some(prev) => (count - prev) as f64 * q / self.period,
                    None => speed,
                }
            }
        }
    }
}

/// What the cell loop and the current loop share.
#[derive(Clone, Debug, Default)]
pub(crate) struct Bus {
    /// Armature current reference (A).
    pub i_ref: f64,
    /// Last measured shaft speed (rad/s), for the back-EMF feed-forward.
    pub speed: f64,
    /// Armature current samples since the last cell sample.
    sum: f64,
    first: f64,
    n: u32,
}

impl Bus {
    fn record(&mut self, i: f64) {
        if self.n == 0 {
            self.first = i;
        }
        self.sum += i;
        self.n += 1;
    }

    /// Mean armature current since the last call (trapezoids of the
    /// current loop's samples, closed with `i_now`), and start again.
    fn take_mean(&mut self, i_now: f64) -> f64 {
        let mean = if self.n == 0 {
            i_now
        } else {
            (self.sum - 0.5 * self.first + 0.5 * i_now) / f64::from(self.n)
        };
        self.sum = 0.0;
        self.n = 0;
        mean
    }
}

/// One logged sample of the drive (at the output interval).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveRecord {
    /// Time (s).
    pub t: f64,
    /// Speed reference, the scaled cycle (rad/s).
    pub speed_ref: f64,
    /// Filtered measured speed (rad/s).
    pub speed: f64,
    /// Torque command of the speed PI after the limits (N·m).
    pub torque: f64,
    /// Slip frequency commanded (electrical rad/s).
    pub slip: f64,
    /// Inverter frequency (electrical rad/s).
    pub frequency: f64,
    /// Stator voltage (V, line-to-line rms).
    pub voltage: f64,
    /// The torque or power limit cut the command.
    pub limited: bool,
}

/// The induction machine's drive: PI speed loop on the scaled cycle, V/Hz.
///
/// Each sample: the encoder speed through a first-order filter; the PI on
/// `ω_ref − ω` gives a torque command, limited to `±torque_limit` and to
/// `|T·ω| ≤ power_limit` (the `TorqueEnvelope` block at the larger of the
/// raw and filtered speeds, clamping anti-windup); the torque becomes a
/// slip frequency through the machine's constant-flux torque-per-slip
/// `p·ψ²/R_R` (1.05 N·m per rad/s: rated torque at 10.4 rad/s of slip),
/// optionally rate-limited ([`RigConfig::slip_rate_limit`]); the inverter
/// frequency is `ω_e = p·ω + ω_slip` (slip regulation), its voltage the
/// V/Hz law at `ω_e` (the IR compensation from the slip filtered over
/// [`RigConfig::boost_filter`]). The PI thereby commands the frequency; its
/// gains are set on the emulated vehicle's inertia `J_veh` (what the drive
/// feels): `kp = J_veh·ω_c`, `ki = kp·ω_c/4`.
#[derive(Debug)]
pub struct DriveLoop {
    period: f64,
    cycle: DriveCycle,
    radius: f64,
    meter: SpeedMeter,
    filter: LowPass,
    pi: Pi,
    envelope: TorqueEnvelope,
    ramp: Option<RateLimiter>,
    boost: Option<LowPass>,
    machine: InductionMachine,
    psi: f64,
    k_slip: f64,
    law: VoltsPerHertz,
    v_max: f64,
    speed: usize,
    angle: usize,
    in_v: usize,
    in_w: usize,
    decimation: u64,
    count: u64,
    log: Vec<DriveRecord>,
}

impl DriveLoop {
    /// The drive of `config` on the rig's plant, its signals `handles`
    /// ([`RigHandles::resolve`]), through the configured sensor.
    pub fn new(config: &RigConfig, handles: &RigHandles) -> Result<DriveLoop, RigError> {
        DriveLoop::with_sensor(config, &handles.drive, config.sensor)
    }

    /// The drive of `config` on any plant with the induction machine's
    /// inputs, its signals `handles`, reading the shaft speed and angle
    /// through `sensor` (the simple model of Fig. 12 runs the same drive on
    /// the road).
    pub fn with_sensor(
        config: &RigConfig,
        handles: &DriveHandles,
        sensor: RigSensor,
    ) -> Result<DriveLoop, RigError> {
        let j = config.vehicle_inertia();
        let kp = j * config.speed_bandwidth;
        let ki = kp * config.speed_bandwidth / 4.0;
        let block = |source| RigError::Loop {
            part: "drive",
            source,
        };
        let pi = Pi::new(
            PiConfig::new(kp, ki)
                .with_limits(-config.torque_limit, config.torque_limit)
                .with_anti_windup(AntiWindup::Clamp),
            config.speed_period,
        )
        .map_err(block)?;
        let envelope =
            TorqueEnvelope::new(config.torque_limit, config.torque_limit, config.power_limit)
                .map_err(block)?;
        let filter = LowPass::new(config.speed_period, config.speed_filter).map_err(block)?;
        let boost = if config.boost_filter > 0.0 {
            Some(LowPass::new(config.speed_period, config.boost_filter).map_err(block)?)
        } else {
            None
        };
        let ramp = if config.slip_rate_limit.is_finite() {
            Some(
                RateLimiter::new(
                    config.speed_period,
                    config.slip_rate_limit,
                    config.slip_rate_limit,
                )
                .map_err(block)?,
            )
        } else {
            None
        };
        let machine = config.induction.clone();
        let psi = machine.rated_flux();
        Ok(DriveLoop {
            period: config.speed_period,
            cycle: config.cycle.clone(),
            radius: config.scaling.wheel_radius,
            meter: SpeedMeter::new(sensor, config.speed_period),
            filter,
            pi,
            envelope,
            ramp,
            boost,
            k_slip: machine.torque_per_slip(psi),
            psi,
            machine,
            law: config.volts_per_hertz,
            v_max: config.max_stator_voltage,
            speed: handles.speed,
            angle: handles.angle,
            in_v: handles.stator_voltage,
            in_w: handles.frequency,
            decimation: decimation(config.dt_out, config.speed_period),
            count: 0,
            log: Vec::new(),
        })
    }

    /// The speed PI's gains `(kp, ki)` (N·m per rad/s, N·m per rad).
    pub fn gains(&self) -> (f64, f64) {
        (self.pi.config().kp, self.pi.config().ki)
    }

    /// The stator voltage of the V/Hz law at inverter frequency `w_e` and
    /// slip `slip` (electrical rad/s), before the inverter's clamp.
    pub fn voltage(&self, w_e: f64, slip: f64) -> f64 {
        match self.law {
            VoltsPerHertz::IrCompensated => self.machine.flux_voltage(self.psi, w_e, slip),
            VoltsPerHertz::Linear { boost } => {
                let w_n = self.machine.rated_angular_frequency();
                boost + (self.machine.rated_voltage - boost) * w_e.abs() / w_n
            }
        }
    }

    /// The samples logged at the output interval.
    pub fn log(&self) -> &[DriveRecord] {
        &self.log
    }
}

impl Controller for DriveLoop {
    fn period(&self) -> f64 {
        self.period
    }

    fn update(&mut self, t: f64, y: &[f64], u: &mut [f64]) {
        let raw = self.meter.measure(y[self.angle], y[self.speed]);
        self.filter.step(raw);
        let w = self.filter.state();
        let w_ref = self.cycle.speed_at(t) / self.radius;
        // The limits at the larger of the filtered and the raw speed: the
        // filter lags when accelerating.
        let w_lim = if raw.abs() > w.abs() { raw } else { w };
        let (lo, hi) = self.envelope.limits(w_lim);
        let _ = self.pi.set_limits(lo, hi);
        let torque = self.pi.step(w_ref - w);
        let slip = match &mut self.ramp {
            Some(r) => r.step(torque / self.k_slip),
            None => torque / self.k_slip,
        };
        let w_e = self.machine.np() * w + slip;
        let slip_v = match &mut self.boost {
            Some(f) => {
                f.step(slip);
                f.state()
            }
            None => slip,
        };
        let v = self.voltage(w_e, slip_v).clamp(0.0, self.v_max);
        u[self.in_w] = w_e;
        u[self.in_v] = v;
        if self.count % self.decimation == 0 {
            self.log.push(DriveRecord {
                t,
                speed_ref: w_ref,
                speed: w,
                torque,
                slip,
                frequency: w_e,
                voltage: v,
                limited: torque <= lo || torque >= hi,
            });
        }
        self.count += 1;
    }
}

/// One logged sample of the cell controller (at the output interval).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellRecord {
    /// Time (s).
    pub t: f64,
    /// Speed the controller measured (rad/s).
    pub speed: f64,
    /// The torque it was told the DC machine applied over the last sample
    /// (N·m, loading positive): `−K·mean(i_a)`.
    pub applied: f64,
    /// Its command.
    pub command: Command,
}

/// The cell controller on the DC machine: `bondcell_cellctl` unchanged,
/// fed with the encoder speed and the armature current, commanding the
/// armature current `i* = −T_cell/K`.
#[derive(Debug)]
pub struct CellLoop {
    ctl: CellController,
    period: f64,
    meter: SpeedMeter,
    bus: Rc<RefCell<Bus>>,
    k: f64,
    i_max: f64,
    speed: usize,
    angle: usize,
    current: usize,
    decimation: u64,
    count: u64,
    log: Vec<CellRecord>,
}

impl CellLoop {
    pub(crate) fn new(
        ctl: CellController,
        config: &RigConfig,
        handles: &RigHandles,
        bus: Rc<RefCell<Bus>>,
    ) -> Result<CellLoop, RigError> {
        Ok(CellLoop {
            ctl,
            period: config.cell_period,
            meter: SpeedMeter::new(config.sensor, config.cell_period),
            bus,
            k: config.dc.machine_constant,
            i_max: config.dc.max_current(),
            speed: handles.drive.speed,
            angle: handles.drive.angle,
            current: handles.armature_current,
            decimation: decimation(config.dt_out, config.cell_period),
            count: 0,
            log: Vec::new(),
        })
    }

    /// The samples logged at the output interval.
    pub fn log(&self) -> &[CellRecord] {
        &self.log
    }

    /// The controller.
    pub fn controller(&self) -> &CellController {
        &self.ctl
    }
}

impl Controller for CellLoop {
    fn period(&self) -> f64 {
        self.period
    }

    fn update(&mut self, t: f64, y: &[f64], _u: &mut [f64]) {
        let w = self.meter.measure(y[self.angle], y[self.speed]);
        let mut bus = self.bus.borrow_mut();
        let applied = -self.k * bus.take_mean(y[self.current]);
        let command = self.ctl.step(&Measurement {
            speed: w,
            shaft_torque: f64::NAN,
            applied_torque: applied,
        });
        bus.i_ref = (-command.torque / self.k).clamp(-self.i_max, self.i_max);
        bus.speed = w;
        if self.count % self.decimation == 0 {
            self.log.push(CellRecord {
                t,
                speed: w,
                applied,
                command,
            });
        }
        self.count += 1;
    }
}

/// The DC machine's armature-current PI, sampled (default 10 kHz):
/// `v_a = sat(kp·e + ∫ki·e + K·ω̂, ±V_max)`, clamping anti-windup, with the
/// back-EMF feed-forward from the last measured speed. Designed by
/// pole-zero cancellation for a bandwidth `ω_c`: `kp = L_a·ω_c`, `ki =
/// R_a·ω_c`, so the closed loop is first order, `i/i* = 1/(1 + s/ω_c)`
/// (300 Hz: time constant 0.53 ms, 2 % in 2.1 ms), as long as the voltage
/// does not saturate.
#[derive(Debug)]
pub struct CurrentLoop {
    period: f64,
    pi: Pi,
    bus: Rc<RefCell<Bus>>,
    k: f64,
    current: usize,
    in_v: usize,
    bandwidth: f64,
}

impl CurrentLoop {
    /// The current loop of `config` on the rig's plant, its signals
    /// `handles` ([`RigHandles::resolve`]).
    pub fn new(config: &RigConfig, handles: &RigHandles) -> Result<CurrentLoop, RigError> {
        let dc = &config.dc;
        let w_c = 2.0 * PI * config.current_bandwidth_hz;
        let pi = Pi::new(
            PiConfig::new(dc.armature_inductance * w_c, dc.armature_resistance * w_c)
                .with_limits(-dc.max_voltage, dc.max_voltage)
                .with_anti_windup(AntiWindup::Clamp),
            config.current_period,
        )
        .map_err(|source| RigError::Loop {
            part: "current loop",
            source,
        })?;
        Ok(CurrentLoop {
            period: config.current_period,
            pi,
            bus: Rc::new(RefCell::new(Bus::default())),
            k: dc.machine_constant,
            current: handles.armature_current,
            in_v: handles.armature_voltage,
            bandwidth: w_c,
        })
    }

    /// Set the armature current reference (A) (for running the loop alone;
    /// in a rig run the cell loop sets it every cell sample).
    pub fn set_reference(&mut self, amps: f64) {
        self.bus.borrow_mut().i_ref = amps;
    }

    /// Set the speed (rad/s) the back-EMF feed-forward uses (for running
    /// the loop alone; in a rig run the cell loop sets it every cell
    /// sample from the encoder).
    pub fn set_speed_estimate(&mut self, speed: f64) {
        self.bus.borrow_mut().speed = speed;
    }

    /// The PI's gains `(kp, ki)` (V/A, V/(A·s)).
    pub fn gains(&self) -> (f64, f64) {
        (self.pi.config().kp, self.pi.config().ki)
    }

    /// The designed closed-loop bandwidth (rad/s).
    pub fn bandwidth(&self) -> f64 {
        self.bandwidth
    }

    pub(crate) fn bus(&self) -> Rc<RefCell<Bus>> {
        Rc::clone(&self.bus)
    }
}

impl Controller for CurrentLoop {
    fn period(&self) -> f64 {
        self.period
    }

    fn update(&mut self, _t: f64, y: &[f64], u: &mut [f64]) {
        let i = y[self.current];
        let mut bus = self.bus.borrow_mut();
        bus.record(i);
        let feed_forward = self.k * bus.speed;
        u[self.in_v] = self.pi.step_ff(bus.i_ref - i, feed_forward);
    }
}

/// Samples of `period` per output interval `dt_out` (at least 1).
fn decimation(dt_out: f64, period: f64) -> u64 {
    ((dt_out / period).round() as u64).max(1)
}
