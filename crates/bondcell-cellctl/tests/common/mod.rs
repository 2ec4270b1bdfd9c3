//! The rig the closed-loop tests run: a cell shaft and, beside it, the car
//! on the road, both integrated by a fine RK4 under the same powertrain
//! torque; the controller sampled between, its torque held (ZOH). Written
//! here, independently of the crate's own formulas.
#![allow(dead_code)]

use bondcell_cellctl::paper::{
    TABLE_II_INERTIA, TABLE_II_VISCOUS_LOSS, TABLE_I_AIR_DENSITY, TABLE_I_DRAG_AREA,
    TABLE_I_GRAVITY, TABLE_I_MASS, TABLE_I_ROLLING, TABLE_I_STANDSTILL_SPEED, TABLE_I_WHEEL_RADIUS,
};
use bondcell_cellctl::{CellController, Command, Config, Measurement, SpeedSignal};

/// Table II's `J_cell` (kg·m²), as cells/paper_cell.toml states it.
#[allow(dead_code)]
pub const J_CELL: f64 = TABLE_II_INERTIA;
/// Table II's `R1cell` (N·m·s/rad), as cells/paper_cell.toml states it.
#[allow(dead_code)]
pub const R_CELL: f64 = TABLE_II_VISCOUS_LOSS;

/// Knuth's MMIX LCG; `next_f64` is uniform in [0, 1).
pub struct Lcg(pub u64);

impl Lcg {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        self.0
    }

    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// The physical car on its road, written out: `M·v̇ = e/r_w − F(v) −
/// M·g·sin(atan(grade))`, `F(v) = A·tanh(v/v0) + B·v + C·v·|v|`.
#[derive(Clone, Copy, Debug)]
pub struct Car {
    pub m: f64,
    pub rw: f64,
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub v0: f64,
    pub g: f64,
    pub grade: f64,
}

impl Car {
    pub fn table_i() -> Car {
        // vehicles/paper_hev.toml, read when the crate is built.
        Car {
            m: TABLE_I_MASS,
            rw: TABLE_I_WHEEL_RADIUS,
            a: TABLE_I_ROLLING * TABLE_I_MASS * TABLE_I_GRAVITY,
            b: 0.0,
            c: 0.5 * TABLE_I_AIR_DENSITY * TABLE_I_DRAG_AREA,
            v0: TABLE_I_STANDSTILL_SPEED,
            g: TABLE_I_GRAVITY,
            grade: 0.0,
        }
    }

    /// The car's inertia at the wheel shaft, `M·r_w²` (kg·m²).
    #[allow(dead_code)]
    pub fn shaft_inertia(&self) -> f64 {
        self.m * self.rw * self.rw
    }

    pub fn road_force(&self, v: f64) -> f64 {
        self.a * (v / self.v0).tanh() + self.b * v + self.c * v * v.abs()
    }

    pub fn accel(&self, v: f64, e: f64) -> f64 {
        (e / self.rw - self.road_force(v) - self.m * self.g * self.grade.atan().sin()) / self.m
    }

    /// The crate's view of the same car.
    pub fn target(&self) -> bondcell_cellctl::RoadTarget {
        bondcell_cellctl::RoadTarget {
            mass: self.m,
            wheel_radius: self.rw,
            a: self.a,
            b: self.b,
            c: self.c,
            v0: self.v0,
            gravity: self.g,
            grade: self.grade,
            standstill: bondcell_cellctl::Standstill::Fade,
        }
    }
}

/// Powertrain torque, piecewise linear with jumps, its breakpoints on the
/// fine grid so that no RK4 step straddles a jump.
pub struct Profile {
    /// (first fine index, value there, slope per second)
    segs: Vec<(usize, f64, f64)>,
    h: f64,
}

impl Profile {
    /// Segments `(start time, value at start, slope)`, times rounded to the
    /// fine step `h`; before the first, 0.
    pub fn new(h: f64, segments: &[(f64, f64, f64)]) -> Profile {
        let segs = segments
            .iter()
            .map(|&(t, v, s)| ((t / h).round() as usize, v, s))
            .collect();
        Profile { segs, h }
    }

    /// The same profile with every amplitude scaled.
    pub fn scaled(&self, k: f64) -> Profile {
        Profile {
            segs: self
                .segs
                .iter()
                .map(|&(i, v, s)| (i, k * v, k * s))
                .collect(),
            h: self.h,
        }
    }

    /// Value inside fine step `i` at fraction `c` in [0, 1] of it (the
    /// step `[i·h, (i+1)·h]` lies in one segment).
    pub fn at(&self, i: usize, c: f64) -> f64 {
        let mut out = 0.0;
        for &(start, v, s) in &self.segs {
            if start <= i {
                out = v + s * ((i - start) as f64 + c) * self.h;
            } else {
                break;
            }
        }
        out
    }

    /// The largest jump.
    pub fn largest_jump(&self) -> f64 {
        let mut worst: f64 = 0.0;
        for w in 1..self.segs.len() {
            let (i, v, _) = self.segs[w];
            let before = self.at(i - 1, 1.0);
            worst = worst.max((v - before).abs());
        }
        worst
    }
}

/// How the cell's torque is formed in a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Law {
    /// The crate's controller.
    Controller,
    /// Eq. 5 at the sample, literally: `cfg.cell_torque(e_k, ω_k)`.
    LiteralEq5,
}

/// The speed measurement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Speed {
    /// ω(t_k) exactly.
    Exact,
    /// An encoder of `counts` per revolution, speed by differencing the
    /// quantised angle over the sample, plus uniform noise of amplitude
    /// `noise` rad/s from an LCG.
    Encoder { counts: u64, noise: f64 },
}

pub struct Rig<'a> {
    pub cfg: Config,
    /// The physical cell (may differ from `cfg.cell` to model a mismatch).
    pub j: f64,
    pub r: f64,
    pub car: Car,
    pub profile: &'a Profile,
    pub substeps: usize,
    pub duration: f64,
    pub law: Law,
    pub speed: Speed,
    pub seed: u64,
    /// what the controller is told the speed is; `None`: the truth
    /// (`Instant` for exact speed, `SampleMean` for the encoder)
    pub signal: Option<SpeedSignal>,
}

/// RMS of the sample-to-sample change of the commanded torque over the
/// samples where the powertrain torque has not changed for 200 samples
/// (N·m): the torque ripple the measurement noise makes, transients
/// excluded.
pub fn ripple(o: &Outcome) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for k in 200..o.commands.len() {
        if o.e[k - 200..=k].iter().all(|&e| e == o.e[k]) {
            let d = o.commands[k].torque - o.commands[k - 1].torque;
            s += d * d;
            n += 1;
        }
    }
    (s / n.max(1) as f64).sqrt()
}

#[derive(Clone, Debug, Default)]
pub struct Outcome {
    /// max |r_w·ω − v| over every fine step (km/h)
    pub max_kmh: f64,
    /// RMS of the same over the run (km/h)
    pub rms_kmh: f64,
    /// at the end (km/h)
    pub final_kmh: f64,
    /// largest speed of the car (km/h)
    pub top_kmh: f64,
    /// share of the run with an error above 0.01 km/h
    pub above_001: f64,
    /// every command, one per sample
    pub commands: Vec<Command>,
    /// the powertrain torque at each sample instant
    pub e: Vec<f64>,
    /// the true cell speed at each sample instant (rad/s)
    pub omega: Vec<f64>,
    /// when the controller first tripped (s), if it did, and why
    pub tripped_at: Option<(f64, bondcell_cellctl::Fault)>,
}

pub fn rk4<const N: usize>(x: [f64; N], h: f64, f: impl Fn(f64, [f64; N]) -> [f64; N]) -> [f64; N] {
    let add = |a: [f64; N], b: [f64; N], s: f64| {
        let mut r = a;
        for (ri, bi) in r.iter_mut().zip(b.iter()) {
            *ri += s * bi;
        }
        r
    };
    let k1 = f(0.0, x);
    let k2 = f(0.5, add(x, k1, h / 2.0));
    let k3 = f(0.5, add(x, k2, h / 2.0));
    let k4 = f(1.0, add(x, k3, h));
    let mut out = x;
    for i in 0..N {
        out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    out
}

impl Rig<'_> {
    pub fn run(&self) -> Outcome {
        let dt = self.cfg.period;
        let n = self.substeps;
        let h = dt / n as f64;
        assert!(
            (self.profile.h - h).abs() < 1e-15,
            "profile grid is not the rig's"
        );
        let samples = (self.duration / dt).round() as usize;
        let signal = self.signal.unwrap_or(match self.speed {
            Speed::Exact => SpeedSignal::Instant,
            Speed::Encoder { .. } => SpeedSignal::SampleMean,
        });
        let mut ctl = CellController::new(self.cfg)
            .expect("valid config")
            .with_speed_signal(signal);
        let car = self.car;
        let (j, r) = (self.j, self.r);
        let mut cell = [0.0_f64; 2]; // ω, θ
        let mut road = [0.0_f64; 1]; // v
        let mut applied = 0.0;
        let mut lcg = Lcg(self.seed);
        let mut prev_count: Option<f64> = None;
        let mut out = Outcome::default();
        let mut sum_sq = 0.0;
        let mut above = 0usize;
        for k in 0..samples {
            let i0 = k * n;
            let e_k = self.profile.at(i0, 0.0);
            let speed = match self.speed {
                Speed::Exact => cell[0],
                Speed::Encoder { counts, noise } => {
                    let per = counts as f64 / std::f64::consts::TAU;
                    let count = (cell[1] * per).floor();
                    let w = match prev_count {
                        Some(p) => (count - p) / per / dt,
                        None => 0.0,
                    };
                    prev_count = Some(count);
                    w + noise * (2.0 * lcg.next_f64() - 1.0)
                }
            };
            let t_cell = match self.law {
                Law::Controller => {
                    let cmd = ctl.step(&Measurement {
                        speed,
                        shaft_torque: e_k,
                        applied_torque: applied,
                    });
                    out.commands.push(cmd);
                    cmd.torque
                }
                Law::LiteralEq5 => self.cfg.cell_torque(e_k, speed),
            };
            out.e.push(e_k);
            out.omega.push(cell[0]);
            for s in 0..n {
                let i = i0 + s;
                let p = self.profile;
                cell = rk4(cell, h, |c, x| {
                    let e = p.at(i, c);
                    [(e - r * x[0] - t_cell) / j, x[0]]
                });
                road = rk4(road, h, |c, x| [car.accel(x[0], p.at(i, c))]);
                let err = (car.rw * cell[0] - road[0]).abs() * 3.6;
                out.max_kmh = out.max_kmh.max(err);
                out.top_kmh = out.top_kmh.max(road[0].abs() * 3.6);
                sum_sq += err * err;
                above += usize::from(err > 0.01);
            }
            applied = t_cell;
        }
        let total = (samples * n) as f64;
        out.rms_kmh = (sum_sq / total).sqrt();
        out.final_kmh = (car.rw * cell[0] - road[0]).abs() * 3.6;
        out.above_001 = above as f64 / total;
        out
    }
}

/// A driver in the loop: a PI on the speed error of *its own* vehicle,
/// sampled every `every` cell samples (synchronised, updated before the
/// cell), output the powertrain torque held until its next update:
/// `e = r_w·[M·a_ref + F_road(v_ref) + kp·(v_ref − v) + ki·∫(v_ref − v)]`.
#[derive(Clone, Copy, Debug)]
pub struct Driver {
    /// N per m/s
    pub kp: f64,
    /// N per m
    pub ki: f64,
    pub every: usize,
    /// reference: 0 → top (m/s) in `ramp` s, hold `hold` s, back to 0 in `ramp` s
    pub top: f64,
    pub ramp: f64,
    pub hold: f64,
}

impl Driver {
    fn reference(&self, t: f64) -> (f64, f64) {
        let (r, h) = (self.ramp, self.hold);
        if t < 1.0 {
            (0.0, 0.0)
        } else if t < 1.0 + r {
            (self.top * (t - 1.0) / r, self.top / r)
        } else if t < 1.0 + r + h {
            (self.top, 0.0)
        } else if t < 1.0 + 2.0 * r + h {
            (self.top * (1.0 + 2.0 * r + h - t) / r, -self.top / r)
        } else {
            (0.0, 0.0)
        }
    }
}

/// Both vehicles, each under its own driver: the cell (with the
/// controller) and the car on the road. Returns the speed error as in
/// [`Rig::run`].
pub fn run_with_driver(cfg: Config, car: Car, speed: Speed, d: Driver, duration: f64) -> Outcome {
    let dt = cfg.period;
    let n = 20;
    let h = dt / n as f64;
    let samples = (duration / dt).round() as usize;
    let signal = match speed {
        Speed::Exact => SpeedSignal::Instant,
        Speed::Encoder { .. } => SpeedSignal::SampleMean,
    };
    let mut ctl = CellController::new(cfg)
        .expect("valid config")
        .with_speed_signal(signal);
    let (j, r) = (cfg.cell.inertia, R_CELL);
    let mut cell = [0.0_f64; 2];
    let mut road = [0.0_f64; 1];
    let (mut e_cell, mut e_road) = (0.0, 0.0);
    let (mut i_cell, mut i_road) = (0.0, 0.0);
    let mut applied = 0.0;
    let mut lcg = Lcg(3);
    let mut prev_count: Option<f64> = None;
    let mut out = Outcome::default();
    let mut sum_sq = 0.0;
    let mut above = 0usize;
    let ddt = dt * d.every as f64;
    for k in 0..samples {
        let t = k as f64 * dt;
        if k % d.every == 0 {
            let (v_ref, a_ref) = d.reference(t);
            let ff = car.m * a_ref + car.road_force(v_ref) + car.m * car.g * car.grade.atan().sin();
            let err_c = v_ref - car.rw * cell[0];
            let err_r = v_ref - road[0];
            e_cell = car.rw * (ff + d.kp * err_c + i_cell);
            e_road = car.rw * (ff + d.kp * err_r + i_road);
            i_cell += d.ki * err_c * ddt;
            i_road += d.ki * err_r * ddt;
        }
        let measured = match speed {
            Speed::Exact => cell[0],
            Speed::Encoder { counts, noise } => {
                let per = counts as f64 / std::f64::consts::TAU;
                let count = (cell[1] * per).floor();
                let w = match prev_count {
                    Some(p) => (count - p) / per / dt,
                    None => 0.0,
                };
                prev_count = Some(count);
                w + noise * (2.0 * lcg.next_f64() - 1.0)
            }
        };
        let cmd = ctl.step(&Measurement {
            speed: measured,
            shaft_torque: e_cell,
            applied_torque: applied,
        });
        out.commands.push(cmd);
        out.e.push(e_cell);
        out.omega.push(cell[0]);
        if cmd.fault.is_tripped() {
            out.tripped_at = Some((t, cmd.fault));
            out.max_kmh = f64::INFINITY;
            return out;
        }
        for _ in 0..n {
            let t_cell = cmd.torque;
            cell = rk4(cell, h, |_, x| [(e_cell - r * x[0] - t_cell) / j, x[0]]);
            road = rk4(road, h, |_, x| [car.accel(x[0], e_road)]);
            let err = (car.rw * cell[0] - road[0]).abs() * 3.6;
            if err.is_finite() {
                out.max_kmh = out.max_kmh.max(err);
            } else {
                out.max_kmh = f64::INFINITY;
            }
            out.top_kmh = out.top_kmh.max(road[0].abs() * 3.6);
            sum_sq += err * err;
            above += usize::from(err > 0.01);
        }
        applied = cmd.torque;
    }
    let total = (samples * n) as f64;
    out.rms_kmh = (sum_sq / total).sqrt();
    out.final_kmh = (car.rw * cell[0] - road[0]).abs() * 3.6;
    out.above_001 = above as f64 / total;
    out
}

/// Settling after each jump of the powertrain torque (40 CFR 1066.245:
/// within ±10 % in under 100 ms): the time after the jump from which on
/// the commanded torque stays within 10 % of the jump's effect on the law,
/// `|T_k − T_law(e_k, ω_k)| ≤ 0.1·|ΔT_law|`. The worst over all jumps (s).
pub fn worst_settling(o: &Outcome, cfg: &Config, window: usize) -> f64 {
    let dt = cfg.period;
    let law: Vec<f64> = (0..o.e.len())
        .map(|k| cfg.cell_torque(o.e[k], o.omega[k]))
        .collect();
    let mut worst: f64 = 0.0;
    for k in 1..o.e.len().saturating_sub(window) {
        let jump = law[k] - law[k - 1];
        if (o.e[k] - o.e[k - 1]).abs() > 50.0 && jump.abs() > 10.0 {
            let band = 0.1 * jump.abs();
            let last_out = (k..k + window)
                .rev()
                .find(|&i| (o.commands[i].torque - law[i]).abs() > band);
            let settle = match last_out {
                Some(i) => (i + 1 - k) as f64 * dt,
                None => 0.0,
            };
            worst = worst.max(settle);
        }
    }
    worst
}
