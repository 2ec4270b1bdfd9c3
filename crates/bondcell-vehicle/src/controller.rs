//! The driver and the powertrain controller, sampled like an ECU.
//!
//! **Driver**: a PI on the speed error with feed-forward of the force the
//! cycle asks for (inertial mass times the cycle's acceleration over the
//! next sample, plus the road load at the cycle speed), anti-windup by
//! back-calculation, output limited to what the powertrain and brakes can
//! give.
//!
//! **Gears** ([`crate::shift`]): up and down on engine speed by throttle,
//! with a dwell.
//!
//! **Split** ([`crate::split`]): between engine, motor and brakes, by a
//! documented rule.

use bondcell_blocks::{AntiWindup, Pi, PiConfig};
use bondcell_cycles::{CycleCursor, DriveCycle};
use bondcell_sim::{Controller, Plant};
use bondcell_spec::{Architecture, Grade, VehicleSpec};

use crate::error::VehicleError;
use crate::manage::EnergyManager;
use crate::shift::GearSelector;
use crate::split::{split, Split};

/// Where the controller reads its measurements and writes its commands,
/// resolved once from the plant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Wiring {
    speed: usize,
    engine_speed: usize,
    soc: Option<usize>,
    t_ice: usize,
    t_em: Option<usize>,
    t_brake: usize,
    gear_ratio: Option<usize>,
    gear_efficiency: Option<usize>,
    grade: Option<usize>,
    engine_on: Option<usize>,
    w_engine_target: Option<usize>,
    t_ring: Option<usize>,
}

impl Wiring {
    fn of(plant: &Plant) -> Result<Wiring, VehicleError> {
        let out = |n: &str| plant.output_names().iter().position(|o| o == n);
        let need = |i: Option<usize>, what: &'static str| {
            i.ok_or(VehicleError::MissingSignal { name: what })
        };
        Ok(Wiring {
            speed: need(out("v_vehicle"), "v_vehicle")?,
            engine_speed: need(out("ICE.f"), "ICE.f")?,
            soc: out("soc"),
            t_ice: need(plant.input_index("T_ice_cmd"), "T_ice_cmd")?,
            t_em: plant.input_index("T_em_cmd"),
            t_brake: need(plant.input_index("T_brake_cmd"), "T_brake_cmd")?,
            gear_ratio: plant.input_index("gear_ratio"),
            gear_efficiency: plant.input_index("gear_efficiency"),
            grade: plant.input_index("grade"),
            engine_on: plant.input_index("engine_on"),
            w_engine_target: plant.input_index("w_engine_target"),
            t_ring: plant.input_index("T_ring_cmd"),
        })
    }
}

/// Plant outputs the controller reads: vehicle speed (m/s), engine speed
/// (rad/s), and for hybrids the state of charge.
pub fn measured(v: &VehicleSpec) -> Vec<&'static str> {
    let mut m = vec!["v_vehicle", "ICE.f"];
    if v.battery.is_some() {
        m.push("soc");
    }
    m
}

/// What the controller decided at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    /// Time (s).
    pub t: f64,
    /// Cycle speed (m/s).
    pub target_speed: f64,
    /// Measured speed (m/s).
    pub speed: f64,
    /// Gear (1…n).
    pub gear: usize,
    /// Wheel torque asked for (N·m).
    pub wheel_torque_demand: f64,
    /// Throttle: the engine command over the torque available (0…1).
    pub throttle: f64,
    /// Engine torque command (N·m).
    pub t_ice: f64,
    /// Motor torque command (N·m).
    pub t_em: f64,
    /// Brake torque command (N·m).
    pub t_brake: f64,
}

/// Driver + gearbox + split, one [`Controller`] at the vehicle's period.
#[derive(Debug)]
pub struct PowertrainController {
    vehicle: VehicleSpec,
    cycle: DriveCycle,
    period: f64,
    /// Inertial mass for the feed-forward: test mass plus the wheels'.
    inertial_mass: f64,
    driver: Pi,
    gears: GearSelector,
    wiring: Wiring,
    reads: Vec<usize>,
    /// Where the look-ups of the cycle at `t`, `t + T` and `t + T/2` were
    /// left: the next sample starts its search there.
    cursors: [CycleCursor; 3],
    throttle: f64,
    /// A power split's or series car's energy management.
    manager: Option<EnergyManager>,
    log: Vec<Decision>,
}

impl PowertrainController {
    /// A controller for `vehicle` following `cycle`, wired to `plant` by
    /// the names of its outputs ([`measured`]) and inputs.
    pub fn new(
        vehicle: &VehicleSpec,
        cycle: &DriveCycle,
        plant: &Plant,
    ) -> Result<Self, VehicleError> {
        let wiring = Wiring::of(plant)?;
        let period = vehicle.control.period;
        let inertial_mass = vehicle.body.test_mass + vehicle.body.wheel_mass();
        let d = &vehicle.control.driver;
        let kp = inertial_mass / d.tau;
        let ki = kp / d.integral_time;
        let f_max = max_wheel_torque(vehicle) / vehicle.body.wheel_radius;
        let f_min = -vehicle.brakes.max_torque / vehicle.body.wheel_radius;
        let cfg = PiConfig::new(kp, ki)
            .with_limits(f_min, f_max)
            .with_anti_windup(AntiWindup::BackCalculation { kt: 0.5 / period });
        let driver = Pi::new(cfg, period).map_err(|e| VehicleError::Tuning {
            what: "driver",
            why: e.to_string(),
        })?;
        let manager = EnergyManager::of(vehicle);
        if manager.is_none()
            && vehicle.architecture.engine_turns_freely()
            && vehicle.architecture.is_hybrid()
        {
            return Err(VehicleError::Tuning {
                what: "energy management",
                why: "a power-split or series car needs `[controller.energy_management]`".into(),
            });
        }
        let gears = GearSelector::new(
            &vehicle.control.shifting,
            vehicle.transmission.gears(),
            period,
        )?;
        let mut reads = vec![wiring.speed, wiring.engine_speed];
        reads.extend(wiring.soc);
        // One decision per sample over the cycle (and one at its end): the
        // log grows without reallocating during a run.
        let samples = (cycle.duration_s() / period).ceil() + 2.0;
        let capacity = if samples < 1e7 { samples as usize } else { 0 };
        Ok(PowertrainController {
            vehicle: vehicle.clone(),
            cycle: cycle.clone(),
            period,
            inertial_mass,
            driver,
            gears,
            wiring,
            reads,
            cursors: [CycleCursor::default(); 3],
            throttle: 0.0,
            manager,
            log: Vec::with_capacity(capacity),
        })
    }

    /// The decisions taken so far, one per sample.
    pub fn log(&self) -> &[Decision] {
        &self.log
    }

    /// The decisions taken so far, moved out (the log starts again empty).
    pub fn take_log(&mut self) -> Vec<Decision> {
        std::mem::take(&mut self.log)
    }

    /// The commands before the first sample: first gear, nothing applied.
    pub fn initial_inputs(&self, u: &mut [f64]) {
        let w = self.wiring;
        if let Some(i) = w.gear_ratio {
            u[i] = self.vehicle.transmission.gear_ratios[0];
        }
        if let Some(i) = w.gear_efficiency {
            u[i] = self.vehicle.transmission.efficiency[0];
        }
    }

    /// The grade the driver knows of: the cycle's or a constant one; a
    /// grade by distance is left to the PI's integral.
    fn grade(&mut self, t: f64) -> f64 {
        match &self.vehicle.grade {
            Grade::FromCycle => self
                .cycle
                .grade_at_cursor(t + 0.5 * self.period, &mut self.cursors[2]),
            Grade::Constant(x) => *x,
            Grade::Profile { .. } => 0.0,
        }
    }
}

impl Controller for PowertrainController {
    fn period(&self) -> f64 {
        self.period
    }

    fn reads(&self) -> Option<&[usize]> {
        Some(&self.reads)
    }

    fn update(&mut self, t: f64, y: &[f64], u: &mut [f64]) {
        let w = self.wiring;
        let (speed, w_e) = (y[w.speed], y[w.engine_speed]);
        let soc = w.soc.map_or(f64::NAN, |i| y[i]);
        let ts = self.period;
        let target = self.cycle.speed_at_cursor(t, &mut self.cursors[0]);
        let next = self.cycle.speed_at_cursor(t + ts, &mut self.cursors[1]);
        let grade = self.grade(t);
        let v = &self.vehicle;
        // Feed-forward: the force that would take the car from the cycle's
        // speed now to the cycle's speed at the next sample.
        let mid = 0.5 * (target + next);
        let road = crate::road::road_force(v, mid)
            + v.body.test_mass * v.body.gravity * grade.atan().sin();
        let ff = self.inertial_mass * (next - target) / ts + road;
        // Standing: the cycle at rest now and at the next sample (within
        // 1 mm/s, so that the round-off of the sample instant cannot move
        // the release by a sample).
        let holding = v.control.driver.hold_at_stop && target < 1e-3 && next < 1e-3;
        let force = if holding {
            // Foot on the brake: all of it, and no integral carried into
            // the next launch.
            self.driver.reset();
            -v.brakes.max_torque / v.body.wheel_radius
        } else {
            self.driver.step_ff(target - speed, ff)
        };
        if self.manager.is_some() {
            let wheel_torque = force * v.body.wheel_radius;
            self.update_managed(t, target, speed, wheel_torque, soc, grade, u);
            return;
        }
        let previous = self.gears.gear();
        let gear = self.gears.step(w_e, self.throttle);
        let ratio = v.overall_ratio(gear);
        // At the wheels; the engine speed the split uses is that of the
        // gear just chosen.
        let wheel_torque = force * v.body.wheel_radius;
        let w_e_new = w_e * ratio / v.overall_ratio(previous);
        let s: Split = split(v, wheel_torque, w_e_new, gear, soc);
        self.throttle = s.throttle;
        u[w.t_ice] = s.t_ice;
        if let Some(i) = w.t_em {
            u[i] = s.t_em;
        }
        u[w.t_brake] = s.t_brake;
        if let Some(i) = w.gear_ratio {
            u[i] = v.transmission.gear_ratios[gear - 1];
        }
        if let Some(i) = w.gear_efficiency {
            u[i] = v.transmission.efficiency[gear - 1];
        }
        if let Some(i) = w.grade {
            u[i] = grade;
        }
        self.log.push(Decision {
            t,
            target_speed: target,
            speed,
            gear,
            wheel_torque_demand: wheel_torque,
            throttle: s.throttle,
            t_ice: s.t_ice,
            t_em: s.t_em,
            t_brake: s.t_brake,
        });
    }
}

/// The largest torque the powertrain gives at the wheels (N·m): engine and
/// motor through first gear; on a power split MG2 and the engine's share
/// through the ring (`ρ/(1+ρ)` of its torque); on a series car the motor.
fn max_wheel_torque(v: &VehicleSpec) -> f64 {
    let motor = v
        .motor
        .as_ref()
        .map_or(0.0, |m| m.max_motoring * m.reduction);
    let engine = v.engine.full_load.peak();
    let ratio = v.overall_ratio(1);
    match (v.architecture, &v.planetary) {
        (Architecture::PowerSplit, Some(set)) => {
            (motor + engine * set.ratio() / (1.0 + set.ratio())) * ratio
        }
        (Architecture::Series, _) => motor * ratio,
        _ => (engine + v.motor.as_ref().map_or(0.0, |m| m.max_motoring)) * ratio,
    }
}

impl PowertrainController {
    /// A power split's or series car's sample: the energy manager sets
    /// the engine, the generator's speed target, the drive and the brakes.
    #[allow(clippy::too_many_arguments)]
    fn update_managed(
        &mut self,
        t: f64,
        target: f64,
        speed: f64,
        wheel_torque: f64,
        soc: f64,
        grade: f64,
        u: &mut [f64],
    ) {
        let Some(manager) = self.manager.as_mut() else {
            return;
        };
        let v = &self.vehicle;
        let w = self.wiring;
        let c = manager.step(v, wheel_torque, speed, soc);
        u[w.t_ice] = c.t_ice;
        if let Some(i) = w.engine_on {
            u[i] = if c.engine_on { 1.0 } else { 0.0 };
        }
        if let Some(i) = w.w_engine_target {
            u[i] = c.w_engine_target;
        }
        if let Some(i) = w.t_ring.or(w.t_em) {
            u[i] = c.t_drive;
        }
        u[w.t_brake] = c.t_brake;
        if let Some(i) = w.grade {
            u[i] = grade;
        }
        let available = v.engine.full_load.torque(c.w_engine_target);
        self.throttle = throttle_of(c.t_ice, available);
        self.log.push(Decision {
            t,
            target_speed: target,
            speed,
            gear: 1,
            wheel_torque_demand: wheel_torque,
            throttle: self.throttle,
            t_ice: c.t_ice,
            // The drive command: a power split's ring torque, a series
            // car's motor torque.
            t_em: c.t_drive,
            t_brake: c.t_brake,
        });
    }
}

fn throttle_of(t: f64, available: f64) -> f64 {
    if available > 0.0 {
        (t / available).clamp(0.0, 1.0)
    } else {
        0.0
    }
}
