//! The hand-written loop `bondcell bench` measures the compiled model
//! against: Table I's powertrain and road (car momentum, battery charge,
//! seven energy meters) written out by hand in fixed-size arrays, RK4 with
//! one step per control sample, and the same controller code
//! ([`PowertrainController`]) at the same rate. It uses the same `tanh` as
//! the compiled model and skips a friction fade's tanh when its factor is
//! zero, as the model's fused `a·tanh(x)` does, so that neither side is
//! flattered. (The vehicle crate's `udds` bench holds the same loop.)

use bondcell_cycles::DriveCycle;
use bondcell_sim::math::tanh;
use bondcell_sim::Controller;
use bondcell_spec::{MotorEfficiency, TorqueCurve, VehicleSpec};
use bondcell_vehicle::{PowertrainController, VehicleModel};

/// Table I's car as the loop's plain numbers, read from its data file.
pub struct Car {
    mass: f64,
    wheel_radius: f64,
    final_drive: f64,
    gravity: f64,
    road: (f64, f64, f64),
    standstill: f64,
    peak_torque: f64,
    curve: f64,
    peak_speed: f64,
    idle_speed: f64,
    max_speed: f64,
    max_motoring: f64,
    max_generating: f64,
    efficiency: f64,
    max_brake_torque: f64,
    fade_speed: f64,
    first_gear: f64,
    capacity: f64,
    initial_soc: f64,
    resistance: f64,
    soc: Vec<f64>,
    ocv: Vec<f64>,
}

impl Car {
    /// The loop's numbers of `v`, or why the loop cannot run it (it is
    /// written for Table I's kind of car).
    pub fn of(v: &VehicleSpec) -> Result<Car, &'static str> {
        let TorqueCurve::Parabola {
            peak_torque,
            peak_speed,
            curvature,
        } = v.engine.full_load
        else {
            return Err("the hand-written loop is Table I's parabola");
        };
        let m = v
            .motor
            .as_ref()
            .ok_or("the hand-written loop is a hybrid's")?;
        let MotorEfficiency::Constant(efficiency) = m.efficiency else {
            return Err("the hand-written loop has one motor efficiency");
        };
        let b = v
            .battery
            .as_ref()
            .ok_or("the hand-written loop has a battery")?;
        let first_gear = *v.transmission.gear_ratios.first().ok_or("no gears")?;
        Ok(Car {
            mass: v.body.test_mass,
            wheel_radius: v.body.wheel_radius,
            final_drive: v.transmission.final_drive,
            gravity: v.body.gravity,
            road: v.road_coefficients(),
            standstill: v.standstill_speed,
            peak_torque,
            curve: curvature,
            peak_speed,
            idle_speed: v.engine.idle_speed,
            max_speed: v.engine.max_speed,
            max_motoring: m.max_motoring,
            max_generating: m.max_generating,
            efficiency,
            max_brake_torque: v.brakes.max_torque,
            fade_speed: v.brakes.fade_speed,
            first_gear,
            capacity: b.capacity,
            initial_soc: b.initial_soc,
            resistance: b.resistance,
            soc: b.soc.clone(),
            ocv: b.ocv.clone(),
        })
    }
}

pub const N_STATES: usize = 9;

/// The powertrain-and-road equations of `bondcell_vehicle::powertrain`,
/// written by hand: car momentum, battery charge, seven energy meters.
fn rates(v: &Car, x: &[f64; N_STATES], u: &[f64; 5], dx: &mut [f64; N_STATES]) {
    let speed = x[0] / v.mass;
    let f = forces(v, speed, u);
    let (t_ice, t_em, t_brake, w_w, w_e) = (f.t_ice, f.t_em, f.t_brake, f.w_w, f.w_e);
    let (f_roll, f_aero, f_slope) = (f.roll, f.aero, f.slope);
    dx[0] = f.tyre - f_roll - f_aero - f_slope;
    let soc = x[1] / v.capacity;
    let voc = interp(&v.soc, &v.ocv, soc);
    let p_em = t_em * w_e;
    let p_chg = -(if p_em > 0.0 {
        p_em / v.efficiency
    } else {
        p_em * v.efficiency
    });
    let r = v.resistance;
    let i = ((voc * voc + 4.0 * r * p_chg).max(0.0).sqrt() - voc) / (2.0 * r);
    dx[1] = i;
    dx[2] = t_ice * w_e;
    dx[3] = p_em;
    dx[4] = t_brake * w_w;
    dx[5] = f_roll * speed;
    dx[6] = f_aero * speed;
    dx[7] = f_slope * speed;
    dx[8] = (voc + r * i) * i;
}

/// The torques and forces of Fig. 3 with Table I at car speed `speed`.
struct Forces {
    t_ice: f64,
    t_em: f64,
    t_brake: f64,
    w_w: f64,
    w_e: f64,
    tyre: f64,
    roll: f64,
    aero: f64,
    slope: f64,
}

#[inline(always)]
fn forces(v: &Car, speed: f64, u: &[f64; 5]) -> Forces {
    let (a, b, c) = v.road;
    let w_w = speed / v.wheel_radius;
    let ratio = u[3] * v.final_drive;
    let w_e = w_w * ratio;
    let t_ice = if w_e >= v.idle_speed && w_e <= v.max_speed {
        u[0].max(0.0)
            .min((v.peak_torque * (1.0 - v.curve * (w_e - v.peak_speed).powi(2))).max(0.0))
    } else {
        0.0
    };
    let t_em = u[1].max(-v.max_generating).min(v.max_motoring);
    let t_brake = scaled_tanh(u[2].max(0.0).min(v.max_brake_torque), w_w / v.fade_speed);
    Forces {
        t_ice,
        t_em,
        t_brake,
        w_w,
        w_e,
        tyre: ((t_ice + t_em) * ratio - t_brake) / v.wheel_radius,
        roll: scaled_tanh(a, speed / v.standstill) + b * speed,
        aero: c * speed * speed.abs(),
        slope: v.mass * v.gravity * u[4].atan().sin(),
    }
}

/// `a·tanh(x)` as the compiled model computes it: the tanh skipped when
/// the factor is zero (the brakes are off most of a cycle), the same bits.
#[inline(always)]
fn scaled_tanh(a: f64, x: f64) -> f64 {
    if a == 0.0 && x.is_finite() {
        a * x
    } else {
        a * tanh(x)
    }
}

fn interp(x: &[f64], y: &[f64], v: f64) -> f64 {
    if v <= x[0] {
        return y[0];
    }
    for k in 1..x.len() {
        if v <= x[k] {
            return y[k - 1] + (v - x[k - 1]) / (x[k] - x[k - 1]) * (y[k] - y[k - 1]);
        }
    }
    y[y.len() - 1]
}

/// One classic RK4 step with the inputs held.
#[inline(always)]
fn rk4_step(v: &Car, x: &mut [f64; N_STATES], u: &[f64; 5], h: f64) {
    let (mut k1, mut k2, mut k3, mut k4) = (
        [0.0; N_STATES],
        [0.0; N_STATES],
        [0.0; N_STATES],
        [0.0; N_STATES],
    );
    rates(v, x, u, &mut k1);
    let mut tmp = [0.0; N_STATES];
    for i in 0..N_STATES {
        tmp[i] = x[i] + 0.5 * h * k1[i];
    }
    rates(v, &tmp, u, &mut k2);
    for i in 0..N_STATES {
        tmp[i] = x[i] + 0.5 * h * k2[i];
    }
    rates(v, &tmp, u, &mut k3);
    for i in 0..N_STATES {
        tmp[i] = x[i] + h * k3[i];
    }
    rates(v, &tmp, u, &mut k4);
    for i in 0..N_STATES {
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/// The hand-written run, RK4 with `substeps` steps per control sample:
/// the final state (car momentum, battery charge,
/// the energy meters `E_ice`, `E_em`, `E_brake`, `E_rolling`, `E_aero`,
/// `E_grade`, `E_battery`).
pub fn by_hand(
    spec: &VehicleSpec,
    v: &Car,
    model: &VehicleModel,
    cycle: &DriveCycle,
    substeps: u32,
) -> Result<[f64; N_STATES], bondcell_vehicle::VehicleError> {
    let h = spec.control.period;
    let substeps = substeps.max(1);
    let step = h / f64::from(substeps);
    let mut ctl = PowertrainController::new(spec, cycle, model.plant())?;
    let mut x = [0.0; N_STATES];
    x[1] = v.initial_soc * v.capacity;
    let mut u = [0.0, 0.0, 0.0, v.first_gear, 0.0];
    let mut y = vec![0.0; model.plant().output_names().len()];
    let steps = (cycle.duration_s() / h).round() as usize;
    for k in 0..steps {
        let t = k as f64 * h;
        let speed = x[0] / v.mass;
        y[0] = speed;
        y[1] = speed / v.wheel_radius * u[3] * v.final_drive;
        y[2] = x[1] / v.capacity;
        ctl.update(t, &y, &mut u);
        for _ in 0..substeps {
            rk4_step(v, &mut x, &u, step);
        }
    }
    Ok(x)
}

/// The states [`by_hand`] returns, by their names in the model.
pub const STATE_NAMES: [&str; N_STATES] = [
    "car.p",
    "battery.q",
    "E_ice",
    "E_em",
    "E_brake",
    "E_rolling",
    "E_aero",
    "E_grade",
    "E_battery",
];
