//! Identification of the cell machine: `J_cell` and the loss curve
//! `c0·tanh(ω/ω0) + c1·ω + c2·ω·|ω|` from a logged run (the torque
//! driving the rotor, the speed; both noisy), by linear least squares on
//! the integrated equation of motion, with 95 % confidence intervals.
//!
//! Over a window `[t_a, t_b]` the rotor obeys, exactly,
//!
//! ```text
//! J·(ω_b − ω_a) + c0·∫tanh(ω/ω0) dt + c1·∫ω dt + c2·∫ω|ω| dt = ∫T dt
//! ```
//!
//! so each window is one linear equation in `(J, c0, c1, c2)` with no
//! derivative of the noisy speed. The torque is taken as held over each
//! logging interval (a drive's command), the speed integrals by
//! trapezoids; windows do not overlap, so their errors are independent and
//! the ordinary least-squares covariance `s²·(XᵀX)⁻¹` holds. The noise on
//! `ω_b − ω_a` biases `J` down by about `2σ_ω²/Var(Δω)` (errors in
//! variables), 10⁻⁴ for the UDDS log of the tests.
//!
//! [`SyntheticDrive`] makes such a log: the plant of [`crate::CellPlant`]
//! driven by its own machine along a cycle (feed-forward plus a speed PI
//! at the logging rate), speed and torque logged with Gaussian noise.

use bondcell_cycles::DriveCycle;
use bondcell_sim::{Controller, Lu, Method, Simulation};

use crate::cell::{compile, CellError, CellPlant, LossCurve, LOSS_FADE_SPEED};
use crate::noise::Noise;

/// Two-sided 95 % quantile of the normal distribution.
const Z95: f64 = 1.959_964;

/// A logged run: time (s), torque driving the rotor (N·m: the powertrain's
/// shaft torque minus the cell's torque), shaft speed (rad/s).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DriveLog {
    /// Time (s), strictly increasing.
    pub t: Vec<f64>,
    /// Torque on the rotor (N·m), held from each sample to the next.
    pub torque: Vec<f64>,
    /// Shaft speed (rad/s).
    pub speed: Vec<f64>,
}

/// Why a drive log or its identification was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IdentifyError {
    /// A bad header, field or time, with its line (1-based).
    #[error("line {line}: {cause}")]
    Line {
        /// Line.
        line: usize,
        /// What is wrong.
        cause: String,
    },
    /// Not enough data or excitation.
    #[error("{0}")]
    Data(String),
}

impl DriveLog {
    /// Read CSV with the columns `t`, `torque_nm`, `speed_rad_s` (any
    /// order, a header row; blank and `#` lines skipped).
    pub fn parse(text: &str) -> Result<DriveLog, IdentifyError> {
        let mut rows = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let (hl, header) = rows
            .next()
            .ok_or_else(|| IdentifyError::Data("the file is empty".into()))?;
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        let col = |n: &str| {
            names
                .iter()
                .position(|x| *x == n)
                .ok_or(IdentifyError::Line {
                    line: hl,
                    cause: format!("no `{n}` column (need t,torque_nm,speed_rad_s)"),
                })
        };
        let (it, iq, iw) = (col("t")?, col("torque_nm")?, col("speed_rad_s")?);
        let mut log = DriveLog::default();
        for (line, row) in rows {
            let f: Vec<&str> = row.split(',').collect();
            if f.len() != names.len() {
                return Err(IdentifyError::Line {
                    line,
                    cause: format!("{} fields where the header has {}", f.len(), names.len()),
                });
            }
            let num = |i: usize| -> Result<f64, IdentifyError> {
                let text = f[i].trim();
                match text.parse::<f64>() {
                    Ok(x) if x.is_finite() => Ok(x),
                    _ => Err(IdentifyError::Line {
                        line,
                        cause: format!("`{}` is `{text}`, not a finite number", names[i]),
                    }),
                }
            };
            let t = num(it)?;
            if log.t.last().is_some_and(|&p| t <= p) {
                return Err(IdentifyError::Line {
                    line,
                    cause: format!("time {t} s does not come after the line before"),
                });
            }
            log.t.push(t);
            log.torque.push(num(iq)?);
            log.speed.push(num(iw)?);
        }
        Ok(log)
    }

    /// The log as CSV.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("t,torque_nm,speed_rad_s\n");
        for k in 0..self.t.len() {
            s.push_str(&format!(
                "{:.4},{:.5},{:.5}\n",
                self.t[k], self.torque[k], self.speed[k]
            ));
        }
        s
    }
}

/// A value with its 95 % confidence half-width.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// The least-squares value.
    pub value: f64,
    /// Half-width of the 95 % confidence interval.
    pub half_width: f64,
}

/// The identified machine.
#[derive(Clone, Debug, PartialEq)]
pub struct Identification {
    /// Rotor inertia (kg·m²).
    pub inertia: Estimate,
    /// Constant loss `c0` (N·m).
    pub constant: Estimate,
    /// Viscous loss `c1` (N·m·s/rad).
    pub viscous: Estimate,
    /// Quadratic loss `c2` (N·m·s²/rad²).
    pub quadratic: Estimate,
    /// Windows (equations) used.
    pub windows: usize,
    /// RMS residual of the windows' impulse equations (N·m·s).
    pub rms_residual: f64,
    /// Speeds covered (rad/s): lowest, highest.
    pub speed_range: (f64, f64),
    covariance: [f64; 16],
}

impl Identification {
    /// The identified plant.
    pub fn plant(&self) -> CellPlant {
        CellPlant {
            inertia: self.inertia.value,
            loss: LossCurve {
                constant: self.constant.value,
                viscous: self.viscous.value,
                quadratic: self.quadratic.value,
            },
        }
    }

    /// The identified loss (N·m) at `omega` and its 95 % half-width.
    pub fn loss_at(&self, omega: f64) -> Estimate {
        let g = [
            0.0,
            (omega / LOSS_FADE_SPEED).tanh(),
            omega,
            omega * omega.abs(),
        ];
        let mut var = 0.0;
        for i in 0..4 {
            for j in 0..4 {
                var += g[i] * self.covariance[i * 4 + j] * g[j];
            }
        }
        Estimate {
            value: self.plant().loss.torque(omega),
            half_width: Z95 * var.max(0.0).sqrt(),
        }
    }
}

/// Identify from `log` with windows of `window_s` seconds (module docs).
pub fn identify(log: &DriveLog, window_s: f64) -> Result<Identification, IdentifyError> {
    if !(window_s.is_finite() && window_s > 0.0) {
        return Err(IdentifyError::Data(
            "the window must be a positive number of seconds".into(),
        ));
    }
    let rows = window_equations(log, window_s);
    if rows.len() < 12 {
        return Err(IdentifyError::Data(format!(
            "{} windows of {window_s} s: too short a log (at least 12 windows)",
            rows.len()
        )));
    }
    let mut xtx = [0.0; 16];
    let mut xty = [0.0; 4];
    for (x, y) in &rows {
        for i in 0..4 {
            xty[i] += x[i] * y;
            for j in 0..4 {
                xtx[i * 4 + j] += x[i] * x[j];
            }
        }
    }
    let lu = Lu::factor(xtx.to_vec(), 4).ok_or_else(|| {
        IdentifyError::Data(
            "the log does not excite the machine enough to separate inertia and losses (speed changes and several speeds are needed)"
                .into(),
        )
    })?;
    let mut beta = xty;
    lu.solve_in_place(&mut beta);
    let rss: f64 = rows
        .iter()
        .map(|(x, y)| (y - (0..4).map(|i| x[i] * beta[i]).sum::<f64>()).powi(2))
        .sum();
    let s2 = rss / (rows.len() - 4) as f64;
    let mut covariance = [0.0; 16];
    for j in 0..4 {
        let mut e = [0.0; 4];
        e[j] = 1.0;
        lu.solve_in_place(&mut e);
        for i in 0..4 {
            covariance[i * 4 + j] = s2 * e[i];
        }
    }
    let est = |i: usize| Estimate {
        value: beta[i],
        half_width: Z95 * covariance[i * 4 + i].max(0.0).sqrt(),
    };
    let (lo, hi) = log
        .speed
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &w| {
            (l.min(w), h.max(w))
        });
    Ok(Identification {
        inertia: est(0),
        constant: est(1),
        viscous: est(2),
        quadratic: est(3),
        windows: rows.len(),
        rms_residual: (rss / rows.len() as f64).sqrt(),
        speed_range: (lo, hi),
        covariance,
    })
}

/// One equation per window: regressors `[Δω, ∫tanh(ω/ω0), ∫ω, ∫ω|ω|]`
/// and the impulse `∫T dt`.
fn window_equations(log: &DriveLog, window_s: f64) -> Vec<([f64; 4], f64)> {
    let n = log.t.len();
    let mut rows = Vec::new();
    let mut a = 0;
    while a + 2 < n {
        let mut b = a;
        while b + 1 < n && log.t[b + 1] - log.t[a] <= window_s + 1e-9 {
            b += 1;
        }
        if log.t[b] - log.t[a] < 0.5 * window_s {
            break;
        }
        let mut x = [log.speed[b] - log.speed[a], 0.0, 0.0, 0.0];
        let mut y = 0.0;
        for k in a..b {
            let dt = log.t[k + 1] - log.t[k];
            y += log.torque[k] * dt;
            let basis = |w: f64| [(w / LOSS_FADE_SPEED).tanh(), w, w * w.abs()];
            let (p, q) = (basis(log.speed[k]), basis(log.speed[k + 1]));
            for i in 0..3 {
                x[i + 1] += 0.5 * (p[i] + q[i]) * dt;
            }
        }
        rows.push((x, y));
        a = b + 1;
    }
    rows
}

/// A synthetic log (module docs).
#[derive(Clone, Debug)]
pub struct SyntheticDrive {
    /// The machine logged.
    pub plant: CellPlant,
    /// The cycle its speed follows (vehicle speed; shaft speed `v/r_w`).
    pub cycle: DriveCycle,
    /// Wheel radius (m) mapping the cycle onto the shaft.
    pub wheel_radius: f64,
    /// Logging and drive-control rate (Hz).
    pub rate_hz: f64,
    /// Speed noise, standard deviation (rad/s).
    pub speed_noise: f64,
    /// Torque noise, standard deviation (N·m).
    pub torque_noise: f64,
    /// Seed.
    pub seed: u64,
}

impl SyntheticDrive {
    /// `plant` following `cycle` at `r_w` = 0.32 m, logged at 100 Hz with
    /// 0.05 rad/s and 0.5 N·m noise, seed 17.
    pub fn new(plant: CellPlant, cycle: DriveCycle) -> Self {
        SyntheticDrive {
            plant,
            cycle,
            wheel_radius: 0.32,
            rate_hz: 100.0,
            speed_noise: 0.05,
            torque_noise: 0.5,
            seed: 17,
        }
    }

    /// Run the plant and log it.
    pub fn generate(&self) -> Result<DriveLog, CellError> {
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0 && self.wheel_radius > 0.0) {
            return Err(CellError::LogSettings {
                rate_hz: self.rate_hz,
                wheel_radius: self.wheel_radius,
            });
        }
        let compiled = compile(&self.plant)?;
        let period = 1.0 / self.rate_hz;
        let mut drive = SpeedDrive {
            setup: self,
            period,
            speed: compiled.speed,
            command: compiled.t_cell,
            integral: 0.0,
            noise: Noise::new(self.seed),
            log: DriveLog::default(),
        };
        let mut x0 = vec![0.0; compiled.plant.state_count()];
        x0[compiled.momentum] = self.plant.inertia * self.cycle.speed_at(0.0) / self.wheel_radius;
        let mut sim = Simulation::new(compiled.plant, Method::Rk4 { h: period / 20.0 }, 0.0, &x0)?;
        let end = self.cycle.duration_s();
        sim.run(end, end, &mut [&mut drive])?;
        Ok(drive.log)
    }
}

/// The machine driving itself along the cycle: feed-forward of the
/// inertia and loss, a PI on the speed (bandwidth about 20 rad/s).
struct SpeedDrive<'a> {
    setup: &'a SyntheticDrive,
    period: f64,
    speed: usize,
    command: usize,
    integral: f64,
    noise: Noise,
    log: DriveLog,
}

impl Controller for SpeedDrive<'_> {
    fn period(&self) -> f64 {
        self.period
    }

    fn update(&mut self, t: f64, y: &[f64], u: &mut [f64]) {
        let s = self.setup;
        let w = y[self.speed];
        let target = s.cycle.speed_at(t + 0.5 * self.period) / s.wheel_radius;
        let accel = s.cycle.acceleration_at(t) / s.wheel_radius;
        let j = s.plant.inertia;
        let (kp, ki) = (20.0 * j, 100.0 * j);
        let error = target - w;
        self.integral += error * self.period;
        let drive = j * accel + s.plant.loss.torque(target) + kp * error + ki * self.integral;
        // The cell's torque acts against the rotor: T_cell = −drive.
        u[self.command] = -drive;
        self.log.t.push(t);
        self.log.speed.push(w + s.speed_noise * self.noise.normal());
        self.log
            .torque
            .push(drive + s.torque_noise * self.noise.normal());
    }
}
