//! How the powertrain controller splits the wheel torque the driver asks
//! for between engine, motor and brakes: a documented rule, not an
//! optimiser.
//!
//! **Parallel hybrid** (Table I):
//! - *traction, engine below idle speed*: electric launch, the motor alone
//!   (60 N·m through first gear is about 2.4 kN at the wheels);
//! - *traction above idle*: the engine gives the demand plus a
//!   charge-sustaining torque (proportional to the state-of-charge error,
//!   either sign), within its curve; the motor takes the difference,
//!   assisting when the engine falls short and the battery is above its
//!   window's floor, generating the surplus;
//! - *braking*: the motor regenerates as much as it can (engine above idle
//!   speed, battery below its ceiling), the friction brakes take the rest.
//!
//! **Conventional**: the engine gives the traction demand (its idle
//! governor holds idle below that); braking is the brakes', and the
//! engine is motored with the throttle closed (fuel cut where the car
//! cuts it).

use bondcell_spec::{Architecture, VehicleSpec};

/// The commands of one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Split {
    /// Engine torque (N·m).
    pub t_ice: f64,
    /// Motor torque (N·m).
    pub t_em: f64,
    /// Brake torque (N·m).
    pub t_brake: f64,
    /// The engine command over the torque available at its speed (0…1).
    pub throttle: f64,
}

/// Split a wheel-torque demand at engine speed `w_e` in `gear` with the
/// battery at `soc` (NaN without a battery).
pub fn split(v: &VehicleSpec, wheel_torque: f64, w_e: f64, gear: usize, soc: f64) -> Split {
    let ratio = v.overall_ratio(gear);
    let eta = v.transmission.efficiency[gear.clamp(1, v.transmission.gears()) - 1];
    match v.architecture {
        Architecture::Parallel => parallel(v, wheel_torque, w_e, ratio, eta, soc),
        // A power split and a series car set their machines by their own
        // energy management (`crate::manage`), not by a split at one shaft.
        Architecture::Conventional | Architecture::PowerSplit | Architecture::Series => {
            conventional(v, wheel_torque, w_e, ratio, eta)
        }
    }
}

/// The torque at the engine shaft that gives `wheel_torque` through a
/// gearbox of `ratio` and efficiency `eta`: more when driving, less when
/// the wheels drive the shaft.
fn at_shaft(wheel_torque: f64, ratio: f64, eta: f64) -> f64 {
    if wheel_torque >= 0.0 {
        wheel_torque / (ratio * eta)
    } else {
        wheel_torque * eta / ratio
    }
}

fn throttle(t: f64, available: f64) -> f64 {
    if available > 0.0 {
        (t / available).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

fn parallel(v: &VehicleSpec, wheel_torque: f64, w_e: f64, ratio: f64, eta: f64, soc: f64) -> Split {
    let (Some(m), Some(b)) = (&v.motor, &v.battery) else {
        return conventional(v, wheel_torque, w_e, ratio, eta);
    };
    let strategy = &v.control.strategy;
    let engine_running = w_e >= v.engine.idle_speed;
    let demand = at_shaft(wheel_torque, ratio, eta);
    if wheel_torque >= 0.0 {
        if !engine_running {
            let t_em = if soc > b.min_soc {
                demand.min(m.max_motoring)
            } else {
                0.0
            };
            return Split {
                t_ice: 0.0,
                t_em,
                t_brake: 0.0,
                throttle: 0.0,
            };
        }
        let available = v.engine.available_torque(w_e);
        // Positive: the engine works harder and the motor charges;
        // negative: the engine eases off and the motor draws on the surplus.
        let charge = (strategy.soc_gain * (strategy.soc_target - soc))
            .clamp(-m.max_motoring, m.max_generating);
        let t_ice = (demand + charge).clamp(0.0, available);
        let assist_ceiling = if soc > b.min_soc { m.max_motoring } else { 0.0 };
        let regen_floor = if soc < b.max_soc {
            -m.max_generating
        } else {
            0.0
        };
        let t_em = (demand - t_ice).clamp(regen_floor, assist_ceiling);
        Split {
            t_ice,
            t_em,
            t_brake: 0.0,
            throttle: throttle(t_ice, available),
        }
    } else {
        let can_regen = engine_running && soc < b.max_soc;
        let t_em = if can_regen {
            demand.max(-m.max_generating)
        } else {
            0.0
        };
        // What the motor takes at the wheels, through the gearbox.
        let regen_at_wheels = if t_em < 0.0 {
            t_em * ratio / eta
        } else {
            t_em * ratio
        };
        let t_brake = (-(wheel_torque - regen_at_wheels)).clamp(0.0, v.brakes.max_torque);
        Split {
            t_ice: 0.0,
            t_em,
            t_brake,
            throttle: 0.0,
        }
    }
}

fn conventional(v: &VehicleSpec, wheel_torque: f64, w_e: f64, ratio: f64, eta: f64) -> Split {
    let available = v.engine.full_load.torque(w_e.max(v.engine.idle_speed));
    if wheel_torque >= 0.0 {
        let t_ice = at_shaft(wheel_torque, ratio, eta).min(available);
        Split {
            t_ice,
            t_em: 0.0,
            t_brake: 0.0,
            throttle: throttle(t_ice, available),
        }
    } else {
        // Throttle closed: the engine is motored (its friction is the
        // plant's), the brakes take the demand.
        Split {
            t_ice: -v.engine.motoring_torque,
            t_em: 0.0,
            t_brake: (-wheel_torque).clamp(0.0, v.brakes.max_torque),
            throttle: 0.0,
        }
    }
}
