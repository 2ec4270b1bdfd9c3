//! The energy management of a power-split or series hybrid: a rule a
//! reader can follow, sampled like an ECU.
//!
//! Each sample, from the driver's wheel-torque demand, the vehicle speed
//! and the state of charge:
//! 1. **Power asked of the engine**: the wheels' power (when driving) plus
//!    the accessories' plus a charging power proportional to the
//!    state-of-charge deficit (either sign).
//! 2. **On or off, with hysteresis**: the engine starts when that power
//!    rises above `engine_on_power` or the charge falls below `soc_low`; it
//!    stops when the power falls below `engine_off_power` with the charge
//!    above `soc_low`. The thermostat (series) runs it from `soc_low` up to
//!    `soc_high` at one power, whatever the demand.
//! 3. **Operating point**: running, the engine gives that power (at least
//!    `min_engine_power`, at most its rated) on its best-efficiency line,
//!    the speed that burns least for the power ([`OperatingLine`]), which
//!    the generator holds; on a power split the speed that burns least
//!    once the electric path's loss is counted as fuel, which keeps the
//!    sun from turning backwards (power circulation) at highway speeds.
//!    The target moves at most `max_engine_acceleration`, a margin below
//!    the engine's top speed.
//! 4. **The wheels**: the traction motor fills the wheel torque (on a power
//!    split through the ring, beside the engine's share); braking, it
//!    regenerates within its torque and power limits while the battery has
//!    room, and the friction brakes take the rest.
//!
//! A power split's engine keeps turning (unfired when not asked for power)
//! above `max_electric_speed`, and its speed is held where the generator
//! stays within its speed limit.

use bondcell_spec::{
    interpolate, Architecture, EnergyManagement, EngineOperation, FuelModel, Motor, VehicleSpec,
};

/// The engine speed (rad/s) that burns least for each power (W), from the
/// engine's fuel model and full-load curve.
#[derive(Clone, Debug, PartialEq)]
pub struct OperatingLine {
    /// Powers (W), increasing from 0 to the rated power.
    pub power: Vec<f64>,
    /// Speed (rad/s) at each.
    pub speed: Vec<f64>,
}

/// The engine-speed target's ceiling, as a share of the engine's highest
/// speed.
const GOVERNOR_MARGIN: f64 = 0.97;

/// Points of the line, and speeds tried per point.
const LINE_POINTS: usize = 60;
const SPEEDS_TRIED: usize = 200;

impl OperatingLine {
    /// The line of `v`'s engine. With a fuel map, each power's speed is the
    /// one of least fuel rate among those whose full-load torque gives the
    /// power; an efficiency by power alone (or no fuel model) does not
    /// depend on speed, so the line takes the lowest speed that gives it.
    pub fn of(v: &VehicleSpec) -> OperatingLine {
        let e = &v.engine;
        let speeds: Vec<f64> = (0..SPEEDS_TRIED)
            .map(|i| {
                e.idle_speed + (e.max_speed - e.idle_speed) * i as f64 / (SPEEDS_TRIED - 1) as f64
            })
            .collect();
        let rated = rated_power(v);
        let mut power = Vec::with_capacity(LINE_POINTS);
        let mut speed = Vec::with_capacity(LINE_POINTS);
        for k in 0..LINE_POINTS {
            let p = rated * k as f64 / (LINE_POINTS - 1) as f64;
            let feasible = speeds
                .iter()
                .copied()
                .filter(|&w| e.full_load.torque(w) * w >= p * (1.0 - 1e-9));
            let best = feasible.map(|w| (w, fuel_rate(v, w, p / w))).fold(
                None,
                |acc: Option<(f64, f64)>, (w, f)| match acc {
                    Some((_, fa)) if fa <= f => acc,
                    _ => Some((w, f)),
                },
            );
            let w = best.map_or(e.max_speed, |(w, _)| w);
            power.push(p);
            speed.push(w);
        }
        OperatingLine { power, speed }
    }

    /// The speed for power `p` (W).
    pub fn speed_at(&self, p: f64) -> f64 {
        interpolate(&self.power, &self.speed, p)
    }
}

/// The engine's best brake efficiency along `line` (0 without fuel data).
pub fn best_efficiency(v: &VehicleSpec, line: &OperatingLine) -> f64 {
    let Some(f) = &v.engine.fuel else {
        return 0.0;
    };
    line.power
        .iter()
        .zip(&line.speed)
        .filter(|(p, _)| **p > 0.0)
        .map(|(p, w)| p / (fuel_rate(v, *w, p / w) * f.heating_value))
        .filter(|e| e.is_finite())
        .fold(0.0, f64::max)
}

/// The engine's largest power on its full-load curve (W).
pub fn rated_power(v: &VehicleSpec) -> f64 {
    let e = &v.engine;
    (0..=400)
        .map(|i| e.idle_speed + (e.max_speed - e.idle_speed) * f64::from(i) / 400.0)
        .map(|w| e.full_load.torque(w) * w)
        .fold(0.0, f64::max)
}

/// Fuel rate (kg/s) at speed `w` and torque `t` by the engine's fuel model
/// (the plant's law, bilinear in the map); the fuel power `P/η` for an
/// efficiency by power; the brake power for an engine without fuel data
/// (so that the line takes the lowest speed).
pub fn fuel_rate(v: &VehicleSpec, w: f64, t: f64) -> f64 {
    let Some(f) = &v.engine.fuel else {
        return w * 1e-9;
    };
    match &f.model {
        FuelModel::Map(m) => {
            let at_torque: Vec<f64> = (0..m.torque.len())
                .map(|j| {
                    let column: Vec<f64> = m.rate.iter().map(|row| row[j]).collect();
                    interpolate(&m.speed, &column, w)
                })
                .collect();
            interpolate(&m.torque, &at_torque, t.max(0.0))
        }
        // Speed does not matter; the lowest speed wins ties by a hair.
        FuelModel::EfficiencyByPower { .. } => w * 1e-12,
    }
}

/// What the energy management commands for one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Commands {
    /// Whether the engine is fired.
    pub engine_on: bool,
    /// Engine torque (N·m).
    pub t_ice: f64,
    /// Engine speed the generator holds (rad/s).
    pub w_engine_target: f64,
    /// Power split: ring torque asked for (N·m); series: motor torque.
    pub t_drive: f64,
    /// Friction brake torque at the wheels (N·m).
    pub t_brake: f64,
    /// The engine's power asked for (W).
    pub engine_power: f64,
}

/// The energy manager's state: the engine's on/off flag.
#[derive(Clone, Debug, PartialEq)]
pub struct EnergyManager {
    rules: EnergyManagement,
    line: OperatingLine,
    rated: f64,
    /// The engine's best brake efficiency on its line (fuel per work).
    best_efficiency: f64,
    on: bool,
    /// The engine-speed target of the last sample (rad/s).
    w_target: f64,
    /// The controller's period (s).
    period: f64,
}

impl EnergyManager {
    /// The manager of `v` (None unless it is a power split or a series car
    /// with its `[controller.energy_management]`).
    pub fn of(v: &VehicleSpec) -> Option<EnergyManager> {
        if !matches!(
            v.architecture,
            Architecture::PowerSplit | Architecture::Series
        ) {
            return None;
        }
        let line = OperatingLine::of(v);
        let best_efficiency = best_efficiency(v, &line);
        Some(EnergyManager {
            rules: v.control.energy?,
            line,
            rated: rated_power(v),
            best_efficiency,
            on: false,
            w_target: 0.0,
            period: v.control.period,
        })
    }

    /// Whether the engine is on.
    pub fn engine_on(&self) -> bool {
        self.on
    }

    /// The engine's best-efficiency line.
    pub fn line(&self) -> &OperatingLine {
        &self.line
    }

    /// One sample: `wheel_torque` asked for (N·m), vehicle `speed` (m/s),
    /// state of charge `soc`.
    pub fn step(&mut self, v: &VehicleSpec, wheel_torque: f64, speed: f64, soc: f64) -> Commands {
        let r = self.rules;
        let w_wheel = speed / v.body.wheel_radius;
        let wheel_power = (wheel_torque * w_wheel).max(0.0);
        let charge = r.charge_gain * (r.soc_target - soc);
        let asked = wheel_power + v.accessory_power + charge;
        self.switch(asked, soc);
        let power = if !self.on {
            0.0
        } else if r.operation == EngineOperation::Thermostat {
            r.thermostat_power
        } else {
            asked.max(r.min_engine_power)
        }
        .clamp(0.0, self.rated);
        let w_wanted = self.operating_point(v, power, speed);
        // The target moves at most `max_engine_acceleration`; the torque
        // is the power at the speed it holds.
        let step = r.max_engine_acceleration * self.period;
        let w_target = self.w_target + (w_wanted - self.w_target).clamp(-step, step);
        self.w_target = w_target;
        let t_ice = if self.on && w_target > 0.0 {
            (power / w_target.max(v.engine.idle_speed)).min(v.engine.full_load.torque(w_target))
        } else {
            0.0
        };
        let (t_drive, t_brake) = drive_and_brakes(v, wheel_torque, w_wheel, soc);
        Commands {
            engine_on: self.on,
            t_ice,
            w_engine_target: w_target,
            t_drive,
            t_brake,
            engine_power: power,
        }
    }

    /// The on/off rule with its hysteresis.
    fn switch(&mut self, asked: f64, soc: f64) {
        let r = &self.rules;
        let (start, stop) = match r.operation {
            EngineOperation::Thermostat => (soc < r.soc_low, soc > r.soc_high),
            _ => (
                asked > r.engine_on_power || soc < r.soc_low,
                asked < r.engine_off_power && soc > r.soc_low,
            ),
        };
        if !self.on && start {
            self.on = true;
        } else if self.on && stop {
            self.on = false;
        }
    }

    /// The engine speed the generator is to hold for `power`: on the best-efficiency line, within the generator's speed
    /// limit on a power split (and turning above `max_electric_speed`).
    fn operating_point(&self, v: &VehicleSpec, power: f64, speed: f64) -> f64 {
        let e = &v.engine;
        let mut w = if self.on {
            self.line.speed_at(power)
        } else {
            0.0
        };
        if let (Some(set), Some(mg1)) = (&v.planetary, &v.generator) {
            let w_ring = speed / v.body.wheel_radius * v.overall_ratio(1);
            if speed > self.rules.max_electric_speed {
                w = w.max(e.idle_speed);
            }
            // |ω_sun| ≤ 95 % of MG1's limit: ω_c ≥ (ρ·ω_r − ω_max)/(1 + ρ).
            let rho = set.ratio();
            let w_sun_max = 0.95 * mg1.max_speed;
            let floor = (rho * w_ring - w_sun_max) / (1.0 + rho);
            let ceiling = (rho * w_ring + w_sun_max) / (1.0 + rho);
            let (lo, hi) = (floor.max(e.idle_speed), ceiling.min(e.max_speed));
            if self.on && lo < hi {
                w = self.least_loss_speed(v, power, w_ring, lo, hi);
            }
            w = w.max(floor).min(ceiling);
        }
        // The governor is proportional: its target stays a margin below
        // the engine's limit, so that its overshoot does not pass it.
        w.clamp(0.0, GOVERNOR_MARGIN * e.max_speed)
    }
}

impl EnergyManager {
    /// A power split's engine speed for `power` at ring speed `w_ring`,
    /// between `lo` and `hi`: the least fuel power plus the electric
    /// path's loss counted as fuel at the engine's best efficiency. The
    /// share of the engine's power that MG1 converts, `T_sun·ω_sun`, goes
    /// through both machines, losing `1 − η_MG1·η_MG2` of it; where the
    /// engine's own line would make the sun turn backwards, MG1 motors on
    /// power that MG2 generates (power circulation), and this moves the
    /// engine up its speed range instead.
    fn least_loss_speed(&self, v: &VehicleSpec, power: f64, w_ring: f64, lo: f64, hi: f64) -> f64 {
        let (Some(set), Some(fuel)) = (&v.planetary, &v.engine.fuel) else {
            return self.line.speed_at(power).clamp(lo, hi);
        };
        let rho = set.ratio();
        let path =
            1.0 - constant_efficiency(v.generator.as_ref()) * constant_efficiency(v.motor.as_ref());
        let eta_best = self.best_efficiency.max(1e-3);
        let cost = |w: f64| {
            let t = power / w;
            let sun = (t / (1.0 + rho)) * ((1.0 + rho) * w - rho * w_ring);
            fuel_rate(v, w, t) * fuel.heating_value + path * sun.abs() / eta_best
        };
        let mut best = (lo, f64::INFINITY);
        for i in 0..SPEEDS_TRIED {
            let w = lo + (hi - lo) * i as f64 / (SPEEDS_TRIED - 1) as f64;
            if v.engine.full_load.torque(w) * w < power {
                continue;
            }
            let c = cost(w);
            if c < best.1 {
                best = (w, c);
            }
        }
        best.0
    }
}

/// A machine's efficiency each way (a map's mean).
fn constant_efficiency(m: Option<&Motor>) -> f64 {
    match m.map(|m| &m.efficiency) {
        Some(bondcell_spec::MotorEfficiency::Constant(e)) => *e,
        Some(bondcell_spec::MotorEfficiency::Map { efficiency, .. }) => {
            let all: Vec<f64> = efficiency.iter().flatten().copied().collect();
            all.iter().sum::<f64>() / all.len().max(1) as f64
        }
        None => 1.0,
    }
}

/// The traction command and the friction brakes for `wheel_torque` at
/// wheel speed `w_wheel`: driving, all of it through the drive (ring or
/// motor); braking, the motor regenerates within its limits while the
/// battery has room, the brakes take the rest.
fn drive_and_brakes(v: &VehicleSpec, wheel_torque: f64, w_wheel: f64, soc: f64) -> (f64, f64) {
    let fd = v.overall_ratio(1);
    let Some(m) = &v.motor else {
        return (0.0, 0.0);
    };
    // Torque at the drive shaft (the ring, or the series motor's shaft
    // before its reduction: `reduction` is the plant's).
    let to_drive = |t_wheel: f64| match v.architecture {
        Architecture::PowerSplit => t_wheel / fd,
        _ => t_wheel / (fd * m.reduction),
    };
    if wheel_torque >= 0.0 {
        return (to_drive(wheel_torque), 0.0);
    }
    let room = v.battery.as_ref().is_some_and(|b| soc < b.max_soc);
    let w_motor = w_wheel * fd * m.reduction;
    // A motor's torque does not fade at standstill as a friction brake's
    // does: regeneration hands over to the brakes below twice their fade
    // speed, so that it cannot drive the car backwards.
    let fade = (w_wheel / (2.0 * v.brakes.fade_speed)).clamp(0.0, 1.0);
    let regen = if room {
        regen_limit(m, w_motor) * fade
    } else {
        0.0
    };
    // The motor's largest braking torque, at the wheels.
    let at_wheels = regen * m.reduction * fd;
    let electric = wheel_torque.max(-at_wheels);
    let brakes = (electric - wheel_torque).clamp(0.0, v.brakes.max_torque);
    (to_drive(electric), brakes)
}

/// The largest generating torque of `m` at speed `w` (N·m, a magnitude).
fn regen_limit(m: &Motor, w: f64) -> f64 {
    if m.max_power.is_finite() {
        m.max_generating.min(m.max_power / w.abs().max(1e-3))
    } else {
        m.max_generating
    }
}
