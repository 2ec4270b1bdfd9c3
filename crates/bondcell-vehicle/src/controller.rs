//! The driver and the powertrain controller, sampled like an ECU.
//!
//! **Driver**: a PI on the speed error with feed-forward of the force the
//! cycle asks for (mass times the cycle's acceleration over the next sample,
//! plus the road load at the cycle speed), anti-windup by back-calculation,
//! output limited to what the powertrain and brakes can give.
//!
//! **Gears**: the schedule of `bondcell-blocks` on engine speed (up above
//! 3000 rpm, down below 1500 rpm, 1 s dwell).
//!
//! **Split** (a documented rule, not an optimiser), from the wheel torque
//! the driver asks for:
//! - *traction, engine below idle speed*: electric launch, the EM alone
//!   (60 N·m through first gear is about 2.4 kN at the wheels);
//! - *traction above idle*: the ICE gives the demand plus a
//!   charge-sustaining torque (proportional to the state-of-charge error,
//!   either sign),
//!   within its curve; the EM takes the difference, assisting (≤ 60 N·m)
//!   when the ICE falls short and the battery is above its window's floor,
//!   generating (≤ 110 N·m) the surplus;
//! - *braking*: the EM regenerates as much as it can (≤ 110 N·m, engine
//!   above idle speed, battery below its ceiling), the friction brakes take
//!   the rest.

use bondcell_blocks::{AntiWindup, GearConfig, GearSchedule, Pi, PiConfig};
use bondcell_cycles::{CycleCursor, DriveCycle};
use bondcell_sim::Controller;

use crate::params::Vehicle;

/// Plant outputs the controller reads: vehicle speed (m/s), engine speed
/// (rad/s), state of charge.
pub const MEASURED: [&str; 3] = ["v_vehicle", "ICE.f", "soc"];

/// Where the controller finds its measurements among the plant's outputs
/// and its commands among the plant's inputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Wiring {
    speed: usize,
    engine_speed: usize,
    soc: usize,
    t_ice: usize,
    t_em: usize,
    t_brake: usize,
    gear_ratio: usize,
    grade: Option<usize>,
}

impl Wiring {
    fn of(plant: &bondcell_sim::Plant) -> Result<Wiring, String> {
        let out = |n: &str| {
            plant
                .output_names()
                .iter()
                .position(|o| o == n)
                .ok_or_else(|| format!("the plant does not output `{n}`"))
        };
        let inp = |n: &str| {
            plant
                .input_index(n)
                .ok_or_else(|| format!("the plant has no input `{n}`"))
        };
        Ok(Wiring {
            speed: out(MEASURED[0])?,
            engine_speed: out(MEASURED[1])?,
            soc: out(MEASURED[2])?,
            t_ice: inp("T_ice_cmd")?,
            t_em: inp("T_em_cmd")?,
            t_brake: inp("T_brake_cmd")?,
            gear_ratio: inp("gear_ratio")?,
            grade: plant.input_index("grade"),
        })
    }
}

/// Tuning of the driver and the state-of-charge loop.
#[derive(Clone, Debug, PartialEq)]
pub struct DriverTuning {
    /// Time constant of the speed loop (s): Kp = M/τ.
    pub tau: f64,
    /// Integral time (s): Ki = Kp/Ti.
    pub integral_time: f64,
    /// State of charge the controller steers to.
    pub soc_target: f64,
    /// Engine torque per unit of state-of-charge deficit (N·m).
    pub soc_gain: f64,
}

impl Default for DriverTuning {
    fn default() -> Self {
        DriverTuning {
            tau: 1.0,
            integral_time: 5.0,
            soc_target: 0.6,
            soc_gain: 2000.0,
        }
    }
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
    /// Gear (1…5).
    pub gear: usize,
    /// Wheel torque asked for (N·m).
    pub wheel_torque_demand: f64,
    /// Commands (N·m).
    pub t_ice: f64,
    /// EM torque command (N·m).
    pub t_em: f64,
    /// Brake torque command (N·m).
    pub t_brake: f64,
}

/// Driver + gearbox + split, one [`Controller`] at a fixed period.
#[derive(Debug)]
pub struct HevController {
    vehicle: Vehicle,
    cycle: DriveCycle,
    period: f64,
    tuning: DriverTuning,
    driver: Pi,
    gears: GearSchedule<5>,
    wiring: Wiring,
    /// The outputs read: speed, engine speed, state of charge.
    reads: [usize; 3],
    /// Where the look-ups of the cycle at `t`, `t + T` and `t + T/2` were
    /// left: the next sample starts its search there.
    cursors: [CycleCursor; 3],
    log: Vec<Decision>,
}

impl HevController {
    /// A controller for `vehicle` following `cycle`, sampled every `period`
    /// seconds, wired to `plant` by the names of its outputs ([`MEASURED`])
    /// and inputs.
    pub fn new(
        vehicle: &Vehicle,
        cycle: &DriveCycle,
        period: f64,
        tuning: DriverTuning,
        plant: &bondcell_sim::Plant,
    ) -> Result<Self, String> {
        let wiring = Wiring::of(plant)?;
        let m = vehicle.mass;
        let kp = m / tuning.tau;
        let ki = kp / tuning.integral_time;
        let f_max = (vehicle.engine.max_torque + vehicle.motor.max_motoring)
            * vehicle.overall_ratio(1)
            / vehicle.wheel_radius;
        let f_min = -vehicle.max_brake_torque / vehicle.wheel_radius;
        let cfg = PiConfig::new(kp, ki)
            .with_limits(f_min, f_max)
            .with_anti_windup(AntiWindup::BackCalculation { kt: 0.5 / period });
        let driver = Pi::new(cfg, period).map_err(|e| format!("driver: {e}"))?;
        let gear_cfg = GearConfig::<5> {
            ratios: vehicle.gears,
            ..GearConfig::paper()
        };
        let gears = GearSchedule::new(gear_cfg, period).map_err(|e| format!("gears: {e}"))?;
        // One decision per sample over the cycle (and one at its end): the
        // log grows without reallocating during a run.
        let samples = (cycle.duration_s() / period).ceil() + 2.0;
        let capacity = if samples < 1e7 { samples as usize } else { 0 };
        Ok(HevController {
            vehicle: vehicle.clone(),
            cycle: cycle.clone(),
            period,
            tuning,
            driver,
            gears,
            wiring,
            reads: [wiring.speed, wiring.engine_speed, wiring.soc],
            cursors: [CycleCursor::default(); 3],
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

    /// Split a wheel-torque demand among ICE, EM and brakes at engine speed
    /// `w_e` in overall ratio `ratio`: (T_ice, T_em, T_brake).
    pub fn split(&self, wheel_torque: f64, w_e: f64, ratio: f64, soc: f64) -> (f64, f64, f64) {
        let v = &self.vehicle;
        let b = &v.battery;
        let engine_running = w_e >= v.engine.idle_speed;
        let demand = wheel_torque / ratio; // at the engine shaft
        if wheel_torque >= 0.0 {
            if !engine_running {
                let t_em = if soc > b.min_soc {
                    demand.min(v.motor.max_motoring)
                } else {
                    0.0
                };
                return (0.0, t_em, 0.0);
            }
            let available = v.engine.available_torque(w_e);
            // Positive: the ICE works harder and the EM charges; negative:
            // the ICE eases off and the EM draws on the surplus.
            let charge = (self.tuning.soc_gain * (self.tuning.soc_target - soc))
                .clamp(-v.motor.max_motoring, v.motor.max_generating);
            let t_ice = (demand + charge).clamp(0.0, available);
            let assist_ceiling = if soc > b.min_soc {
                v.motor.max_motoring
            } else {
                0.0
            };
            let regen_floor = if soc < b.max_soc {
                -v.motor.max_generating
            } else {
                0.0
            };
            let t_em = (demand - t_ice).clamp(regen_floor, assist_ceiling);
            (t_ice, t_em, 0.0)
        } else {
            let can_regen = engine_running && soc < b.max_soc;
            let t_em = if can_regen {
                demand.max(-v.motor.max_generating)
            } else {
                0.0
            };
            let t_brake = (-(wheel_torque - t_em * ratio)).clamp(0.0, v.max_brake_torque);
            (0.0, t_em, t_brake)
        }
    }
}

impl Controller for HevController {
    fn period(&self) -> f64 {
        self.period
    }

    fn reads(&self) -> Option<&[usize]> {
        Some(&self.reads)
    }

    fn update(&mut self, t: f64, y: &[f64], u: &mut [f64]) {
        let w = self.wiring;
        let (speed, w_e, soc) = (y[w.speed], y[w.engine_speed], y[w.soc]);
        let v = &self.vehicle;
        let ts = self.period;
        let [now, ahead, halfway] = &mut self.cursors;
        let target = self.cycle.speed_at_cursor(t, now);
        let next = self.cycle.speed_at_cursor(t + ts, ahead);
        // The grade the driver knows of: the cycle's or a constant one; a
        // grade by distance is left to the PI's integral.
        let grade = match &v.grade {
            crate::params::Grade::FromCycle => self.cycle.grade_at_cursor(t + 0.5 * ts, halfway),
            crate::params::Grade::Constant(x) => *x,
            crate::params::Grade::Profile { .. } => 0.0,
        };
        // Feed-forward: the force that would take the car from the cycle's
        // speed now to the cycle's speed at the next sample.
        let mid = 0.5 * (target + next);
        let road = v.road.force(v.mass, v.gravity, mid) + v.mass * v.gravity * grade.atan().sin();
        let ff = v.mass * (next - target) / ts + road;
        let force = self.driver.step_ff(target - speed, ff);
        let gear = self.gears.step(w_e);
        let ratio = v.overall_ratio(gear);
        // At the wheels; the engine speed the split uses is that of the gear
        // just chosen.
        let wheel_torque = force * v.wheel_radius;
        let w_e_new = w_e * ratio / v.overall_ratio(self.log.last().map_or(gear, |d| d.gear));
        let (t_ice, t_em, t_brake) = self.split(wheel_torque, w_e_new, ratio, soc);
        u[w.t_ice] = t_ice;
        u[w.t_em] = t_em;
        u[w.t_brake] = t_brake;
        u[w.gear_ratio] = v.gears[gear - 1];
        if let Some(i) = w.grade {
            u[i] = grade;
        }
        self.log.push(Decision {
            t,
            target_speed: target,
            speed,
            gear,
            wheel_torque_demand: wheel_torque,
            t_ice,
            t_em,
            t_brake,
        });
    }
}
