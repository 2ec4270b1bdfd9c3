//! The sampled closed loop in linear form: the continuous plant (the bond
//! graph, linearised by `bondcell_sim::linearize`) discretised exactly with
//! a zero-order hold, the current loop at its own rate lifted to the cell
//! controller's period, and the cell controller (eq. 5, with eq. 6 or the
//! torque sensor) written as the linear difference equations its code
//! computes.

use bondcell_cellctl::{
    CellController, Config, Loss, Mode, ObserverMatrices, RoadTarget, Standstill, TorqueSource,
};
use bondcell_sim::{eigenvalues, linearize, margins, Eigenvalue, Margins, Plant, StateSpace};

use super::model::{extended_cell, CellDrive, ExtendedSpec, Layout};
use super::ExtendedError;
use bondcell_math::dense::{zoh, Mat};

/// How the current loop enters the analysis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CurrentModel {
    /// The dc machine with its PI at [`CurrentLoop::rate`](super::CurrentLoop::rate),
    /// lifted exactly to the cell controller's period (the cell rate must
    /// divide the current rate, or equal it).
    Sampled,
    /// The current loop folded in: an ideal torque source held over the
    /// cell controller's sample.
    Ideal,
}

/// What the observer of eq. 6 is told the cell applied over the last sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AppliedTorque {
    /// The last command (the drive taken as ideal).
    Command,
    /// The armature current measured at the sample instant, `−K_T·i(t_k)`
    /// (the paper's rig: "the motor speed and armature current are used by
    /// the torque observer").
    Current,
}

/// The operating point the loop is linearised at: a steady cruise at
/// `speed`, the powertrain giving exactly the road load there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OperatingPoint {
    /// Shaft speed ω0 (rad/s).
    pub speed: f64,
    /// Powertrain torque e0 = road load at ω0 (N·m at the wheel shaft).
    pub torque: f64,
    /// Slope of the road load ∂L/∂ω at ω0 (N·m·s/rad).
    pub road_slope: f64,
    /// The cell torque there, `e0 − R·ω0` (N·m, loading the powertrain).
    pub cell_torque: f64,
}

impl OperatingPoint {
    /// Cruise at `speed` (rad/s) with the road of `cfg`.
    pub fn cruise(cfg: &Config, speed: f64) -> OperatingPoint {
        let r = &cfg.road;
        let (torque, road_slope) = road_load(r, speed);
        OperatingPoint {
            speed,
            torque,
            road_slope,
            cell_torque: torque - cfg.cell.loss.torque(speed),
        }
    }
}

/// The road load at the shaft `L(ω) = r_w·(F_road(r_w·ω) + M·g·sin α)` and
/// its slope (the controller's own formulas: `A·tanh(v/v0) + B·v + C·v·|v|`
/// with `Standstill::Fade`, the gate of Table II open otherwise).
pub fn road_load(r: &RoadTarget, omega: f64) -> (f64, f64) {
    let rw = r.wheel_radius;
    let v = rw * omega;
    let f = r.resistance(v, f64::INFINITY) + r.grade_force();
    let rolling_slope = match r.standstill {
        Standstill::Fade => {
            let t = (v / r.v0).tanh();
            r.a / r.v0 * (1.0 - t * t)
        }
        Standstill::TableII => 0.0,
    };
    (
        rw * f,
        rw * rw * (rolling_slope + r.b + 2.0 * r.c * v.abs()),
    )
}

/// The plant and current loop over one cell period: `w[k+1] = F·w[k] +
/// G·T_cmd[k] + H·ΔT_pwt`, with the rows that read the speed, the shaft
/// torque and the torque the machine actually applies (cell sign) at the
/// sample instants. Deviations from the operating point.
#[derive(Clone, Debug)]
pub struct InnerLoop {
    /// State transition over one cell period.
    pub f: Mat,
    /// Input column of the cell torque command (N·m, loading).
    pub g: Mat,
    /// Input column of the powertrain torque.
    pub h: Mat,
    /// Row: cell shaft speed ω (rad/s).
    pub speed: Mat,
    /// Row: shaft torque (N·m), what a torque sensor reads.
    pub shaft_torque: Mat,
    /// Row: torque the machine applies, `−K_T·i` (N·m, cell sign); `None`
    /// for the ideal torque source.
    pub applied: Option<Mat>,
    /// Names of the states: the plant's, then the current PI's integral.
    pub states: Vec<String>,
    /// Cell controller period (s).
    pub period: f64,
    /// Current-loop samples per cell sample (1 without current loop).
    pub substeps: u32,
    /// The continuous plant's eigenvalues (1/s).
    pub continuous_modes: Vec<Eigenvalue>,
}

/// The continuous plant of `spec` (layout [`Layout::FIXED`], or its torque-
/// source variant), linearised: `(A, B, C, state names, input names,
/// output names)` with outputs `I1cell.f`, `sh.e`, `J_pwt.f` and, for the
/// dc machine, `Ls.f`.
pub fn continuous_plant(
    spec: &ExtendedSpec,
    drive: CellDrive,
) -> Result<ContinuousPlant, ExtendedError> {
    let graph = extended_cell(
        spec,
        Layout {
            drive,
            ..Layout::FIXED
        },
    )?;
    let sys = bondcell_equations::derive(&graph)?;
    let mut outputs = vec!["I1cell.f", "sh.e", "J_pwt.f"];
    if drive == CellDrive::DcMachine {
        outputs.push("Ls.f");
    }
    let mut plant = Plant::builder(&sys).outputs(&outputs).build()?;
    let n = plant.state_count();
    let m = plant.input_names().len();
    let lin = linearize(&mut plant, 0.0, &vec![0.0; n], &vec![0.0; m])?;
    Ok(ContinuousPlant {
        a: Mat::from_rows(n, n, &lin.a),
        b: Mat::from_rows(n, m, &lin.b),
        c: Mat::from_rows(lin.p, n, &lin.c),
        states: plant.state_names().to_vec(),
        inputs: plant.input_names().to_vec(),
        outputs: plant.output_names().to_vec(),
        plant,
    })
}

/// A linearised continuous plant with the compiled plant it came from.
#[derive(Clone, Debug)]
pub struct ContinuousPlant {
    /// n×n.
    pub a: Mat,
    /// n×m.
    pub b: Mat,
    /// p×n.
    pub c: Mat,
    /// State names.
    pub states: Vec<String>,
    /// Input names.
    pub inputs: Vec<String>,
    /// Output names.
    pub outputs: Vec<String>,
    /// The compiled plant.
    pub plant: Plant,
}

impl ContinuousPlant {
    fn input(&self, name: &str) -> Result<usize, ExtendedError> {
        self.inputs
            .iter()
            .position(|s| s == name)
            .ok_or_else(|| ExtendedError::NoSignal {
                kind: "input",
                name: name.to_string(),
            })
    }

    fn output(&self, name: &str) -> Result<Mat, ExtendedError> {
        let i =
            self.outputs
                .iter()
                .position(|s| s == name)
                .ok_or_else(|| ExtendedError::NoSignal {
                    kind: "output",
                    name: name.to_string(),
                })?;
        Ok(self.c.row(i))
    }
}

/// The plant of `spec` and its current loop over one cell period `period`.
pub fn inner_loop(
    spec: &ExtendedSpec,
    current: CurrentModel,
    period: f64,
) -> Result<InnerLoop, ExtendedError> {
    if !(period > 0.0 && period.is_finite()) {
        return Err(ExtendedError::PeriodNotPositive(period));
    }
    match current {
        CurrentModel::Ideal => {
            let p = continuous_plant(spec, CellDrive::TorqueSource)?;
            let (iu, ip) = (p.input("T_cell")?, p.input("T_pwt")?);
            let (phi, gam) = zoh(&p.a, &p.b, period);
            let modes = eigenvalues(p.a.data(), p.a.rows()).unwrap_or_default();
            Ok(InnerLoop {
                f: phi,
                g: gam.col(iu),
                h: gam.col(ip),
                speed: p.output("I1cell.f")?,
                shaft_torque: p.output("sh.e")?,
                applied: None,
                states: p.states.clone(),
                period,
                substeps: 1,
                continuous_modes: modes,
            })
        }
        CurrentModel::Sampled => {
            let p = continuous_plant(spec, CellDrive::DcMachine)?;
            let (iv, ip) = (p.input("V_arm")?, p.input("T_pwt")?);
            let cl = &spec.current;
            let ratio = cl.rate * period;
            let substeps = ratio.round().max(1.0) as u32;
            if ratio < 1.0 - 1e-9 || (ratio - f64::from(substeps)).abs() > 1e-6 * ratio {
                return Err(ExtendedError::CurrentRate {
                    current_rate: cl.rate,
                    cell_rate: 1.0 / period,
                });
            }
            let h = period / f64::from(substeps);
            let (phi, gam) = zoh(&p.a, &p.b, h);
            let n = p.a.rows();
            let (c_w, c_i) = (p.output("I1cell.f")?, p.output("Ls.f")?);
            let gv = gam.col(iv);
            // One current sample: w = [x; I], V = kp·(i* − i) + I + ke·ω,
            // I⁺ = I + ki·h·(i* − i), i* = −T/K_T.
            let mut m = Mat::zeros(n + 1, n + 1);
            let fb = &c_i.scale(-cl.kp) + &c_w.scale(cl.ke);
            m.set_block(0, 0, &(&phi + &(&gv * &fb)));
            m.set_block(0, n, &gv);
            m.set_block(n, 0, &c_i.scale(-cl.ki * h));
            m[(n, n)] = 1.0;
            let mut g1 = Mat::zeros(n + 1, 1);
            g1.set_block(0, 0, &gv.scale(cl.kp));
            g1[(n, 0)] = cl.ki * h;
            let g1 = g1.scale(-1.0 / spec.machine.torque_constant);
            let mut h1 = Mat::zeros(n + 1, 1);
            h1.set_block(0, 0, &gam.col(ip));
            // Lift: F = M^N, G = Σ M^j·G1.
            let (mut g, mut hh, mut mj) = (
                Mat::zeros(n + 1, 1),
                Mat::zeros(n + 1, 1),
                Mat::identity(n + 1),
            );
            for _ in 0..substeps {
                g = &g + &(&mj * &g1);
                hh = &hh + &(&mj * &h1);
                mj = &mj * &m;
            }
            let pad = |r: &Mat| {
                let mut out = Mat::zeros(1, n + 1);
                out.set_block(0, 0, r);
                out
            };
            let mut states = p.states.clone();
            states.push("current_pi.integral".into());
            let modes = eigenvalues(p.a.data(), n).unwrap_or_default();
            Ok(InnerLoop {
                f: mj,
                g,
                h: hh,
                speed: pad(&c_w),
                shaft_torque: pad(&p.output("sh.e")?),
                applied: Some(pad(&c_i.scale(-spec.machine.torque_constant))),
                states,
                period,
                substeps,
                continuous_modes: modes,
            })
        }
    }
}

/// The cell controller's step in linear form around an operating point,
/// exactly what `CellController::step` computes (viscous loss, instant
/// speed reading, no limit active), in deviations:
///
/// - the powertrain torque now, `e_k`: the shaft-torque reading (sensor),
///   or the observer of eq. 6, the bilinear filtered derivative
///   (`FilteredDerivative`) of the angular impulse:
///   `ΔΦ_k = J·(ω_k − ω_{k−1}) + dt·(R·(ω_{k−1} + ω_k)/2 + T_applied,k)`,
///   `ê_k = c·ΔΦ_k + p·ê_{k−1}`, `c = 2/(2τ + dt)`, `p = (2τ − dt)/(2τ + dt)`;
/// - eq. 5 at the speed predicted for mid-sample from a base speed `ω_b`:
///   `T_ff = g_ω·ω_b + g_e·e_k`, `g_e = (1 − ρ) − (R − ρλ)·dt/(2J_veh)`,
///   `g_ω = −(R − ρλ)·(1 − λ·dt/(2J_veh))` (ρ = J/J_veh, λ the road's
///   slope);
/// - inverse dynamics: `ω_b = ω_k`, `T_k = T_ff`;
/// - virtual vehicle: the vehicle integrated over the last sample from the
///   held torque `ē` (the sensor's last reading, or the observer's exact
///   mean `ΔΦ_k/dt`): `ω_v ← ω_v + dt·(1 − λ·dt/(2J_veh))·(ē − λ·ω_v)/J_veh`;
///   `ω_b = ω_v`, `T_k = kp·(ω_k − ω_v) + I + T_ff`, `I ← I + ki·dt·(ω_k − ω_v)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearController {
    /// `∂T_ff/∂ω_b` (N·m·s/rad).
    pub gain_speed: f64,
    /// `∂T_ff/∂e` (1).
    pub gain_torque: f64,
    /// The observer, if sensorless.
    pub observer: Option<ObserverCoefficients>,
    /// The virtual vehicle's PI `(kp, ki)`, if that mode.
    pub virtual_vehicle: Option<(f64, f64)>,
    /// The two-mass observer's matrices, in `Mode::TwoMass` (taken from
    /// the controller itself: the very numbers it runs with).
    pub two_mass: Option<ObserverMatrices>,
    /// The cell's viscous loss the controller assumes (N·m·s/rad).
    pub cell_loss: f64,
    /// The virtual vehicle's per-sample gain on `ē − λ·ω_v`:
    /// `dt·(1 − λ·dt/(2J_veh))/J_veh` (rad/s per N·m).
    pub vehicle_gain: f64,
    /// The road's slope λ (N·m·s/rad).
    pub road_slope: f64,
    /// What the observer takes as applied torque.
    pub applied: AppliedTorque,
    /// Period (s).
    pub period: f64,
}

/// The observer's coefficients (see [`LinearController`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObserverCoefficients {
    /// `c = 2/(2τ + dt)` (1/s).
    pub c: f64,
    /// `p = (2τ − dt)/(2τ + dt)`.
    pub p: f64,
    /// Cell inertia the controller assumes (kg·m²).
    pub inertia: f64,
    /// Cell viscous loss the controller assumes (N·m·s/rad).
    pub loss: f64,
}

impl LinearController {
    /// The linear form of `CellController::new(cfg)` (a viscous loss, an
    /// instant speed reading) at `op`.
    pub fn new(
        cfg: &Config,
        op: &OperatingPoint,
        applied: AppliedTorque,
    ) -> Result<LinearController, ExtendedError> {
        let r = match cfg.cell.loss {
            Loss::Viscous(r) => r,
            other => return Err(ExtendedError::LossNotViscous(other)),
        };
        let dt = cfg.period;
        let j = cfg.cell.inertia;
        let jv = cfg.road.inertia();
        // eq. 5's feed-forward accelerates J_cell, or everything that
        // turns in the two-mass mode.
        let j_ff = match cfg.mode {
            Mode::TwoMass(t) => j + t.powertrain_inertia,
            _ => j,
        };
        let rho = j_ff / jv;
        let lam = op.road_slope;
        let h2 = 0.5 * dt;
        // T = e(1 − ρ) − (R − ρλ)·mid, mid = ω(1 − h2·λ/Jv) + h2·e/Jv
        let k = r - rho * lam;
        let gain_torque = (1.0 - rho) - k * h2 / jv;
        let gain_speed = -k * (1.0 - h2 * lam / jv);
        let observer = match cfg.source {
            TorqueSource::Sensor => None,
            TorqueSource::Observer { tau } => {
                let den = 2.0 * tau + dt;
                Some(ObserverCoefficients {
                    c: 2.0 / den,
                    p: (2.0 * tau - dt) / den,
                    inertia: j,
                    loss: r,
                })
            }
        };
        let virtual_vehicle = cfg.mode.speed_gains();
        let two_mass = match cfg.mode {
            Mode::TwoMass(_) => Some(
                CellController::new(*cfg)
                    .map_err(|source| ExtendedError::Controller {
                        rate: 1.0 / cfg.period,
                        source,
                    })?
                    .observer()
                    .ok_or(ExtendedError::NoTwoMassObserver)?
                    .matrices(),
            ),
            _ => None,
        };
        // The two-mass mode's own observer replaces eq. 6's.
        let observer = if two_mass.is_some() { None } else { observer };
        Ok(LinearController {
            two_mass,
            cell_loss: r,
            gain_speed,
            gain_torque,
            observer,
            virtual_vehicle,
            vehicle_gain: dt * (1.0 - h2 * lam / jv) / jv,
            road_slope: lam,
            applied,
            period: dt,
        })
    }
}

/// The sampled closed loop `z[k+1] = A·z[k] + b·ΔT_pwt`: `z` = the inner
/// loop's states, then the controller's (as needed: `ω_{k−1}`, `ê_{k−1}`,
/// `T_{k−1}` for the observer; the last shaft-torque reading for the
/// virtual vehicle with the sensor; `ω_v` and the PI's integral for the
/// virtual vehicle).
#[derive(Clone, Debug)]
pub struct ClosedLoop {
    /// Transition matrix.
    pub a: Mat,
    /// Column of a held powertrain torque step.
    pub b: Mat,
    /// Row: cell speed deviation at the sample.
    pub speed: Mat,
    /// Row: shaft torque deviation at the sample.
    pub shaft_torque: Mat,
    /// Row: the command computed at the sample.
    pub command: Mat,
    /// Column: where the held command enters the plant (the plant's rows
    /// of the inner loop's `G`, zero on the controller's).
    pub plant_input: Mat,
    /// State names.
    pub states: Vec<String>,
    /// Period (s).
    pub period: f64,
}

/// Close the loop of `inner` with `ctl`.
pub fn close_loop(inner: &InnerLoop, ctl: &LinearController) -> ClosedLoop {
    if let Some(om) = ctl.two_mass {
        return close_two_mass(inner, ctl, &om);
    }
    let mut states = inner.states.clone();
    let mut add = |name: &str| {
        states.push(name.to_string());
        states.len() - 1
    };
    let obs = ctl.observer.map(|o| {
        (
            o,
            add("ctl.speed_prev"),
            add("ctl.e_hat_prev"),
            add("ctl.command_prev"),
        )
    });
    // A PI without integral gain has no integral state (it would be an
    // eigenvalue of exactly 1, neither controllable nor observable).
    let vv = ctl.virtual_vehicle.map(|g| {
        let sv = add("ctl.virtual_speed");
        let si = (g.1 != 0.0).then(|| add("ctl.pi_integral"));
        (g, sv, si)
    });
    let e_prev = if vv.is_some() && obs.is_none() {
        Some(add("ctl.shaft_torque_prev"))
    } else {
        None
    };
    let n = states.len();
    let dt = ctl.period;
    let unit = |i: usize| {
        let mut r = Mat::zeros(1, n);
        r[(0, i)] = 1.0;
        r
    };
    let pad = |r: &Mat| {
        let mut out = Mat::zeros(1, n);
        out.set_block(0, 0, r);
        out
    };
    let omega = pad(&inner.speed);
    let shaft = pad(&inner.shaft_torque);
    // The powertrain torque now and held over the last sample.
    let (e_now, e_held, e_hat) = match obs {
        None => (shaft.clone(), e_prev.map(unit), None),
        Some((o, sw, se, st)) => {
            let applied = match (ctl.applied, &inner.applied) {
                (AppliedTorque::Current, Some(row)) => pad(row),
                _ => unit(st),
            };
            let dphi = &(&omega.scale(o.inertia + 0.5 * dt * o.loss)
                + &unit(sw).scale(-o.inertia + 0.5 * dt * o.loss))
                + &applied.scale(dt);
            let e_hat = &dphi.scale(o.c) + &unit(se).scale(o.p);
            (e_hat.clone(), Some(dphi.scale(1.0 / dt)), Some(e_hat))
        }
    };
    let (command, wv_new, int_new) = match vv {
        None => (
            &omega.scale(ctl.gain_speed) + &e_now.scale(ctl.gain_torque),
            None,
            None,
        ),
        Some(((kp, ki), sv, si)) => {
            let held = e_held.clone().unwrap_or_else(|| Mat::zeros(1, n));
            let wv = &unit(sv) + &(&held - &unit(sv).scale(ctl.road_slope)).scale(ctl.vehicle_gain);
            let err = &omega - &wv;
            let integral = si.map_or_else(|| Mat::zeros(1, n), unit);
            let t = &(&(&err.scale(kp) + &integral) + &wv.scale(ctl.gain_speed))
                + &e_now.scale(ctl.gain_torque);
            let int = &integral + &err.scale(ki * dt);
            (t, Some(wv), Some(int))
        }
    };
    let mut a = Mat::zeros(n, n);
    a.set_block(0, 0, &inner.f);
    let mut g = Mat::zeros(n, 1);
    g.set_block(0, 0, &inner.g);
    a = &a + &(&g * &command);
    if let (Some((_, sw, se, st)), Some(e_hat)) = (obs, &e_hat) {
        a.set_block(sw, 0, &omega);
        a.set_block(se, 0, e_hat);
        a.set_block(st, 0, &command);
    }
    if let (Some((_, sv, si)), Some(wv), Some(int)) = (vv, &wv_new, &int_new) {
        a.set_block(sv, 0, wv);
        if let Some(si) = si {
            a.set_block(si, 0, int);
        }
    }
    if let Some(sp) = e_prev {
        a.set_block(sp, 0, &shaft);
    }
    let mut b = Mat::zeros(n, 1);
    b.set_block(0, 0, &inner.h);
    ClosedLoop {
        a,
        b,
        speed: omega,
        shaft_torque: shaft,
        command,
        plant_input: g,
        states,
        period: inner.period,
    }
}

/// [`close_loop`] for `Mode::TwoMass`: the controller's step (see
/// `bondcell_cellctl::TwoMassObserver`) in linear form. States added: the
/// observer's estimate `x̂`, the last speed read (for the loss over the
/// sample), the last command, the virtual vehicle's speed, the PI's
/// integral. At sample `k`, with `u = T_{k−1} + R·(ω_{k−1} + ω_k)/2`:
/// `x̂⁺ = Φ·(x̂ + M·(y − C·x̂ − D·u)) + Γ·u`, `ē = (p(x̂⁺) − p(x̂))/dt + u`
/// (the momentum's change and the known torques: the impulse over the
/// sample), `ω_v⁺ = ω_v + g_v·(ē − λ·ω_v)`, `T = kp·(ω − ω_v⁺) + I +
/// g_ω·ω_v⁺ + g_e·T̂_pwt(x̂⁺)`, `I⁺ = I + ki·dt·(ω − ω_v⁺)`.
#[allow(clippy::needless_range_loop)]
fn close_two_mass(inner: &InnerLoop, ctl: &LinearController, om: &ObserverMatrices) -> ClosedLoop {
    let mut states = inner.states.clone();
    let base = states.len();
    for i in 0..om.n {
        states.push(format!("ctl.observer_{i}"));
    }
    let mut add = |name: &str| {
        states.push(name.to_string());
        states.len() - 1
    };
    let (kp, ki) = ctl.virtual_vehicle.unwrap_or((0.0, 0.0));
    let (sw, st, sv) = (
        add("ctl.speed_prev"),
        add("ctl.command_prev"),
        add("ctl.virtual_speed"),
    );
    let si = (ki != 0.0).then(|| add("ctl.pi_integral"));
    let n = states.len();
    let dt = ctl.period;
    let unit = |i: usize| {
        let mut r = Mat::zeros(1, n);
        r[(0, i)] = 1.0;
        r
    };
    let pad = |r: &Mat| {
        let mut out = Mat::zeros(1, n);
        out.set_block(0, 0, r);
        out
    };
    let zero = Mat::zeros(1, n);
    let omega = pad(&inner.speed);
    let shaft = pad(&inner.shaft_torque);
    let loss = ctl.cell_loss;
    let applied = match (ctl.applied, &inner.applied) {
        (AppliedTorque::Current, Some(row)) => pad(row),
        _ => unit(st),
    };
    let u = &applied + &(&unit(sw) + &omega).scale(0.5 * loss);
    let ys = [omega.clone(), shaft.clone()];
    let mut innov = Vec::with_capacity(om.rows);
    for r in 0..om.rows {
        let mut pred = u.scale(om.d[r]);
        for j in 0..om.n {
            pred = &pred + &unit(base + j).scale(om.c[r][j]);
        }
        innov.push(&ys[r] - &pred);
    }
    let post: Vec<Mat> = (0..om.n)
        .map(|i| {
            innov
                .iter()
                .enumerate()
                .fold(unit(base + i), |acc, (r, e)| &acc + &e.scale(om.gain[i][r]))
        })
        .collect();
    let next: Vec<Mat> = (0..om.n)
        .map(|i| {
            post.iter()
                .enumerate()
                .fold(u.scale(om.gamma[i]), |acc, (j, p)| {
                    &acc + &p.scale(om.phi[i][j])
                })
        })
        .collect();
    let momentum = |rows: &dyn Fn(usize) -> Mat| {
        (0..om.n).fold(zero.clone(), |acc, j| &acc + &rows(j).scale(om.momentum[j]))
    };
    let p_new = momentum(&|j| next[j].clone());
    let p_old = momentum(&|j| unit(base + j));
    let held = &(&p_new - &p_old).scale(1.0 / dt) + &u;
    let wv = &unit(sv) + &(&held - &unit(sv).scale(ctl.road_slope)).scale(ctl.vehicle_gain);
    let err = &omega - &wv;
    let integral = si.map_or_else(|| zero.clone(), unit);
    let command = &(&(&err.scale(kp) + &integral) + &wv.scale(ctl.gain_speed))
        + &next[om.torque].scale(ctl.gain_torque);
    let int = &integral + &err.scale(ki * dt);
    let mut a = Mat::zeros(n, n);
    a.set_block(0, 0, &inner.f);
    let mut g = Mat::zeros(n, 1);
    g.set_block(0, 0, &inner.g);
    a = &a + &(&g * &command);
    for (i, row) in next.iter().enumerate() {
        a.set_block(base + i, 0, row);
    }
    a.set_block(sw, 0, &omega);
    a.set_block(st, 0, &command);
    a.set_block(sv, 0, &wv);
    if let Some(si) = si {
        a.set_block(si, 0, &int);
    }
    let mut b = Mat::zeros(n, 1);
    b.set_block(0, 0, &inner.h);
    ClosedLoop {
        a,
        b,
        speed: omega,
        shaft_torque: shaft,
        command,
        plant_input: g,
        states,
        period: inner.period,
    }
}

/// The modes of a closed loop, split into the emulated vehicle's own slow
/// mode and the rest.
#[derive(Clone, Debug)]
pub struct Modes {
    /// All eigenvalues of the transition matrix.
    pub all: Vec<Eigenvalue>,
    /// The emulated vehicle's mode (the real eigenvalue nearest
    /// `exp(−dt·λ/(J_veh + J_pt))`, a car of the target's and the
    /// powertrain's inertia on the road's slope λ).
    pub vehicle: Eigenvalue,
    /// Its prediction.
    pub vehicle_predicted: f64,
    /// The largest magnitude among the other modes: < 1 is stable.
    pub radius: f64,
    /// That mode.
    pub dominant: Eigenvalue,
    /// The least-damped *ringing* mode (complex, or real and negative: the
    /// oscillatory modes, the shaft's among them), if any: the real
    /// positive modes besides the vehicle's are the filters' and the
    /// current PI's (its zero on the armature pole, `e^(−Rs/Ls·dt)`).
    pub ringing: Option<Eigenvalue>,
    /// Period (s).
    pub period: f64,
}

impl Modes {
    /// Spectral radius of the whole loop.
    pub fn spectral_radius(&self) -> f64 {
        self.all
            .iter()
            .map(|z| z.re.hypot(z.im))
            .fold(0.0, f64::max)
    }

    /// The dominant mode's growth rate as a continuous-time real part,
    /// `ln|z|/dt` (1/s; > 0 grows).
    pub fn growth_rate(&self) -> f64 {
        self.radius.ln() / self.period
    }

    /// The dominant mode's frequency as sampled, `|arg z|/(2π·dt)` (Hz;
    /// aliased into 0 … rate/2).
    pub fn frequency(&self) -> f64 {
        self.dominant.im.atan2(self.dominant.re).abs() / (2.0 * std::f64::consts::PI * self.period)
    }

    /// Equivalent continuous damping ratio of `z` at this period,
    /// `−ln|z|/√(ln²|z| + arg²z)`.
    pub fn damping_of(&self, z: Eigenvalue) -> f64 {
        let (l, a) = (z.re.hypot(z.im).ln(), z.im.atan2(z.re));
        let w = l.hypot(a);
        if w == 0.0 {
            1.0
        } else {
            -l / w
        }
    }

    /// Frequency of `z` as sampled (Hz, 0 … rate/2).
    pub fn frequency_of(&self, z: Eigenvalue) -> f64 {
        z.im.atan2(z.re).abs() / (2.0 * std::f64::consts::PI * self.period)
    }

    /// Stable: every mode but the (slow, stable) vehicle mode inside the
    /// unit circle, and that one too.
    pub fn stable(&self) -> bool {
        self.radius < 1.0 && self.vehicle.re.hypot(self.vehicle.im) < 1.0
    }
}

/// The modes of `cl`; `vehicle_rate` is `λ/(J_veh + J_pt)` (1/s).
pub fn modes(cl: &ClosedLoop, vehicle_rate: f64) -> Result<Modes, ExtendedError> {
    let all = eigenvalues(cl.a.data(), cl.a.rows()).ok_or(ExtendedError::Eigenvalues)?;
    let predicted = (-vehicle_rate * cl.period).exp();
    let (iv, _) = all
        .iter()
        .enumerate()
        .map(|(i, z)| (i, (z.re - predicted).hypot(z.im)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .ok_or(ExtendedError::NoModes)?;
    let vehicle = all[iv];
    let (dominant, radius) = all
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != iv)
        .map(|(_, z)| (*z, z.re.hypot(z.im)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((vehicle, 0.0));
    let mut m = Modes {
        all,
        vehicle,
        vehicle_predicted: predicted,
        radius,
        dominant,
        ringing: None,
        period: cl.period,
    };
    m.ringing = m
        .all
        .iter()
        .enumerate()
        .filter(|(i, z)| *i != iv && (z.im != 0.0 || z.re < 0.0))
        .map(|(_, z)| *z)
        .min_by(|a, b| m.damping_of(*a).total_cmp(&m.damping_of(*b)));
    Ok(m)
}

impl ClosedLoop {
    /// The loop broken at the plant's input (the held torque command the
    /// drive receives), negative-feedback convention: `L(z) = −T(z)/u(z)`,
    /// `u` a torque injected in place of the command, `T` the command the
    /// controller computes in response (its own memory of past commands,
    /// the observer's "applied torque", stays closed inside it). The
    /// closed loop is `1 + L = 0`: the same eigenvalues as [`Self::a`].
    pub fn loop_gain(&self) -> StateSpace {
        let open = &self.a - &(&self.plant_input * &self.command);
        StateSpace {
            n: open.rows(),
            a: open.data().to_vec(),
            b: self.plant_input.data().to_vec(),
            c: self.command.scale(-1.0).data().to_vec(),
            d: 0.0,
            period: Some(self.period),
        }
    }

    /// The gain and phase margins of [`Self::loop_gain`] from 10⁻² rad/s
    /// to just below Nyquist (3000 log-spaced points, crossings refined).
    pub fn margins(&self) -> Margins {
        let l = self.loop_gain();
        let top = 0.9999 * l.nyquist();
        margins(|w| l.response(w), 1e-2, top, 3000)
    }

    /// The response to a held powertrain torque step `dt_pwt` from the
    /// operating point: per sample `(ω, shaft torque, command)` deviations,
    /// `steps` samples from `k = 0`.
    pub fn step_response(&self, dt_pwt: f64, steps: usize) -> Vec<(f64, f64, f64)> {
        let n = self.a.rows();
        let mut z = Mat::zeros(n, 1);
        let b = self.b.scale(dt_pwt);
        let mut out = Vec::with_capacity(steps);
        for _ in 0..steps {
            let y = |r: &Mat| (r * &z)[(0, 0)];
            out.push((y(&self.speed), y(&self.shaft_torque), y(&self.command)));
            z = &(&self.a * &z) + &b;
        }
        out
    }
}
