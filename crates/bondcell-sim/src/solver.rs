//! Integrators: fixed-step RK4 (real-time use), adaptive Dormand-Prince
//! 5(4) with its continuous extension, and a stiff solver (linearly implicit
//! Euler with one Richardson extrapolation: order 2, L-stable, using the
//! symbolic Jacobian). Each takes one step and leaves what is needed to
//! interpolate inside it.
// Numerical kernels index several arrays in step; index loops read as the
// formulas they implement.
#![allow(clippy::needless_range_loop)]

use crate::error::SimError;
use crate::plant::Plant;
use bondcell_math::dense::Lu;

/// Which integrator, with its settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Classic Runge-Kutta 4 with a fixed step `h` (s).
    Rk4 {
        /// Step size in seconds.
        h: f64,
    },
    /// Dormand-Prince 5(4) with error control.
    Dopri5 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
        /// Largest step (s).
        h_max: f64,
    },
    /// Linearly implicit Euler, extrapolated (order 2, L-stable).
    Stiff {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
        /// Largest step (s).
        h_max: f64,
    },
}

impl Method {
    /// Dormand-Prince with the given tolerances and no step limit.
    pub fn dopri5(rtol: f64, atol: f64) -> Method {
        Method::Dopri5 {
            rtol,
            atol,
            h_max: f64::INFINITY,
        }
    }

    /// The stiff solver with the given tolerances.
    pub fn stiff(rtol: f64, atol: f64) -> Method {
        Method::Stiff {
            rtol,
            atol,
            h_max: f64::INFINITY,
        }
    }

    /// Its name, for reports.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Rk4 { .. } => "rk4",
            Method::Dopri5 { .. } => "dopri5",
            Method::Stiff { .. } => "stiff",
        }
    }

    pub(crate) fn check(&self) -> Result<(), SimError> {
        let method = self.name();
        match *self {
            Method::Rk4 { h } if !(h > 0.0 && h.is_finite()) => {
                Err(SimError::StepNotPositive { method, h })
            }
            Method::Dopri5 { rtol, atol, h_max } | Method::Stiff { rtol, atol, h_max } => {
                if rtol.is_nan()
                    || atol.is_nan()
                    || rtol <= 0.0
                    || atol <= 0.0
                    || !rtol.is_finite()
                    || !atol.is_finite()
                {
                    Err(SimError::ToleranceNotPositive { method, rtol, atol })
                } else if h_max.is_nan() || h_max <= 0.0 {
                    Err(SimError::LargestStepNotPositive { method, h_max })
                } else {
                    Ok(())
                }
            }
            _ => Ok(()),
        }
    }
}

/// What a step leaves behind for interpolation.
#[derive(Clone, Debug, Default)]
pub(crate) struct Dense {
    pub t0: f64,
    pub h: f64,
    /// Hermite data: x0, x1, f0, f1; or Dormand-Prince's five vectors.
    pub data: Vec<Vec<f64>>,
    pub dopri: bool,
}

impl Dense {
    /// Hermite data for a step from `t0` of `n` states, to be written in
    /// place: `data` is x0, x1, f0, f1 (buffers reused). The step's length
    /// is set once the data is complete (until then `h = 0`: a failed step
    /// leaves no interpolant that mixes two steps).
    pub(crate) fn prepare_hermite(&mut self, t0: f64, n: usize) {
        self.t0 = t0;
        self.h = 0.0;
        self.dopri = false;
        if self.data.len() != 4 || self.data.iter().any(|d| d.len() != n) {
            self.data = vec![vec![0.0; n]; 4];
        }
    }

    pub(crate) fn interpolate(&self, t: f64, out: &mut [f64]) {
        if self.h == 0.0 || self.data.is_empty() {
            if let Some(x) = self.data.first() {
                out.copy_from_slice(x);
            }
            return;
        }
        let th = ((t - self.t0) / self.h).clamp(0.0, 1.0);
        if self.dopri {
            let th1 = 1.0 - th;
            let r = &self.data;
            for i in 0..out.len() {
                out[i] =
                    r[0][i] + th * (r[1][i] + th1 * (r[2][i] + th * (r[3][i] + th1 * r[4][i])));
            }
        } else {
            // Cubic Hermite on the end values and slopes.
            let (x0, x1, f0, f1) = (&self.data[0], &self.data[1], &self.data[2], &self.data[3]);
            let h = self.h;
            let (h00, h10, h01, h11) = (
                (1.0 + 2.0 * th) * (1.0 - th) * (1.0 - th),
                th * (1.0 - th) * (1.0 - th),
                th * th * (3.0 - 2.0 * th),
                th * th * (th - 1.0),
            );
            for i in 0..out.len() {
                out[i] = h00 * x0[i] + h10 * h * f0[i] + h01 * x1[i] + h11 * h * f1[i];
            }
        }
    }
}

/// Counters for reports and regression checks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Jacobian evaluations.
    pub jacobians: u64,
    /// LU factorisations.
    pub factorisations: u64,
}

/// The integrator's working state between steps.
#[derive(Clone, Debug)]
pub(crate) struct Integrator {
    pub method: Method,
    pub h: f64,
    k: Vec<Vec<f64>>,
    /// First-same-as-last: `k[0]` holds f(t, x) when valid.
    fsal: bool,
    pub stats: Stats,
}

// Dormand-Prince 5(4) tableau.
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// 5th-order weights minus 4th-order weights.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
/// Continuous extension (Hairer, Nørsett and Wanner).
const D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

fn error_norm(e: &[f64], x0: &[f64], x1: &[f64], rtol: f64, atol: f64) -> f64 {
    let n = e.len().max(1) as f64;
    let s: f64 = e
        .iter()
        .zip(x0.iter().zip(x1))
        .map(|(ei, (a, b))| {
            let sc = atol + rtol * a.abs().max(b.abs());
            (ei / sc) * (ei / sc)
        })
        .sum();
    (s / n).sqrt()
}

impl Integrator {
    pub(crate) fn new(method: Method, n: usize) -> Integrator {
        let h = match method {
            Method::Rk4 { h } => h,
            _ => 0.0,
        };
        Integrator {
            method,
            h,
            k: vec![vec![0.0; n]; 7],
            fsal: false,
            stats: Stats::default(),
        }
    }

    /// Forget derived data after the inputs jump.
    pub(crate) fn restart(&mut self) {
        self.fsal = false;
    }

    /// Become a restarted copy of `other` (what `other.clone()` then
    /// [`restart`](Self::restart) gives), keeping this one's buffers: the
    /// stages are recomputed after a restart, so only the method and the
    /// step size carry over.
    pub(crate) fn restart_as(&mut self, other: &Integrator) {
        self.method = other.method;
        self.h = other.h;
        self.stats = other.stats;
        if self.k.len() != other.k.len()
            || self.k.iter().zip(&other.k).any(|(a, b)| a.len() != b.len())
        {
            self.k.clone_from(&other.k);
        }
        self.fsal = false;
    }

    /// One step from `(t, x)`, not beyond `t_limit`. Updates `x` and returns
    /// the new time, leaving interpolation data in `dense`.
    pub(crate) fn step(
        &mut self,
        plant: &mut Plant,
        t: f64,
        x: &mut [f64],
        t_limit: f64,
        dense: &mut Dense,
    ) -> Result<f64, SimError> {
        match self.method {
            Method::Rk4 { h } => self.rk4(plant, t, x, h.min(t_limit - t), dense),
            Method::Dopri5 { rtol, atol, h_max } => {
                self.dopri5(plant, t, x, t_limit, rtol, atol, h_max, dense)
            }
            Method::Stiff { rtol, atol, h_max } => {
                self.stiff(plant, t, x, t_limit, rtol, atol, h_max, dense)
            }
        }
    }

    fn rk4(
        &mut self,
        plant: &mut Plant,
        t: f64,
        x: &mut [f64],
        h: f64,
        dense: &mut Dense,
    ) -> Result<f64, SimError> {
        let n = x.len();
        // The first and last stages and the start and end states are the
        // Hermite data: they are computed in `dense`'s own buffers, nothing
        // is copied there afterwards. k[1], k[2] are the middle stages, k[4]
        // the stage point: no allocation per step.
        dense.prepare_hermite(t, n);
        let [x0, x1, k1, k4] = &mut dense.data[..] else {
            unreachable!("prepare_hermite leaves four dense vectors");
        };
        let [_, k2, k3, _, tmp, ..] = &mut self.k[..] else {
            unreachable!("an integrator holds seven work vectors");
        };
        // `x + c·k` element by element (zipped: no bounds checks, and the
        // compiler may use vector instructions; every element still sees
        // the same two roundings).
        fn stage(point: &mut [f64], x: &[f64], c: f64, k: &[f64]) {
            for ((p, xi), ki) in point.iter_mut().zip(x).zip(k) {
                *p = xi + c * ki;
            }
        }
        x0.copy_from_slice(x);
        let half = 0.5 * h;
        plant.rates(t, x, k1)?;
        stage(tmp, x, half, k1);
        plant.rates(t + 0.5 * h, tmp, k2)?;
        stage(tmp, x, half, k2);
        plant.rates(t + 0.5 * h, tmp, k3)?;
        stage(tmp, x, h, k3);
        plant.rates(t + h, tmp, k4)?;
        // Hermite interpolation with k4 = f(t+h, x + h·k3) as the end slope:
        // third order, and no fifth evaluation per step (events are located
        // by re-integration, not on this interpolant).
        let sixth = h / 6.0;
        let stages = k1.iter().zip(k2.iter()).zip(k3.iter()).zip(k4.iter());
        for ((xi, e), (((a, b), c), d)) in x.iter_mut().zip(x1.iter_mut()).zip(stages) {
            *xi += sixth * (a + 2.0 * b + 2.0 * c + d);
            *e = *xi;
        }
        dense.h = h;
        self.stats.accepted += 1;
        Ok(t + h)
    }

    #[allow(clippy::too_many_arguments)]
    fn initial_step(
        &self,
        plant: &mut Plant,
        t: f64,
        x: &[f64],
        f0: &[f64],
        rtol: f64,
        atol: f64,
        order: f64,
    ) -> Result<f64, SimError> {
        // Hairer's starting-step heuristic.
        let sc: Vec<f64> = x.iter().map(|v| atol + rtol * v.abs()).collect();
        let d0 = (x.iter().zip(&sc).map(|(v, s)| (v / s).powi(2)).sum::<f64>()
            / x.len().max(1) as f64)
            .sqrt();
        let d1 = (f0
            .iter()
            .zip(&sc)
            .map(|(v, s)| (v / s).powi(2))
            .sum::<f64>()
            / x.len().max(1) as f64)
            .sqrt();
        let h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        let x1: Vec<f64> = x.iter().zip(f0).map(|(a, b)| a + h0 * b).collect();
        let mut f1 = vec![0.0; x.len()];
        plant.rates(t + h0, &x1, &mut f1)?;
        let d2 = (f1
            .iter()
            .zip(f0)
            .zip(&sc)
            .map(|((a, b), s)| ((a - b) / s).powi(2))
            .sum::<f64>()
            / x.len().max(1) as f64)
            .sqrt()
            / h0;
        let h1 = if d1.max(d2) <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / d1.max(d2)).powf(1.0 / (order + 1.0))
        };
        Ok((100.0 * h0).min(h1))
    }

    #[allow(clippy::too_many_arguments)]
    fn dopri5(
        &mut self,
        plant: &mut Plant,
        t: f64,
        x: &mut [f64],
        t_limit: f64,
        rtol: f64,
        atol: f64,
        h_max: f64,
        dense: &mut Dense,
    ) -> Result<f64, SimError> {
        let n = x.len();
        if !self.fsal {
            let (k0, _) = self.k.split_at_mut(1);
            plant.rates(t, x, &mut k0[0])?;
            self.fsal = true;
        }
        if self.h <= 0.0 {
            let f0 = self.k[0].clone();
            self.h = self.initial_step(plant, t, x, &f0, rtol, atol, 4.0)?;
        }
        let mut tmp = vec![0.0; n];
        let mut x1 = vec![0.0; n];
        let mut err = vec![0.0; n];
        loop {
            let h = self.h.min(h_max).min(t_limit - t);
            if h < 1e-14 * t.abs().max(1.0) {
                return Err(SimError::StepSizeCollapse { t, h });
            }
            for s in 1..7 {
                for i in 0..n {
                    let mut acc = 0.0;
                    for j in 0..s {
                        acc += A[s][j] * self.k[j][i];
                    }
                    tmp[i] = x[i] + h * acc;
                }
                let (head, tail) = self.k.split_at_mut(s);
                let _ = head;
                plant.rates(t + C[s] * h, &tmp, &mut tail[0])?;
                if s == 6 {
                    x1.copy_from_slice(&tmp);
                }
            }
            for i in 0..n {
                err[i] = h * (0..7).map(|j| E[j] * self.k[j][i]).sum::<f64>();
            }
            let en = error_norm(&err, x, &x1, rtol, atol);
            let factor = if en == 0.0 {
                5.0
            } else {
                (0.9 * en.powf(-0.2)).clamp(0.2, 5.0)
            };
            if en <= 1.0 {
                let mut r = vec![vec![0.0; n]; 5];
                for i in 0..n {
                    let dy = x1[i] - x[i];
                    let bspl = h * self.k[0][i] - dy;
                    r[0][i] = x[i];
                    r[1][i] = dy;
                    r[2][i] = bspl;
                    r[3][i] = dy - h * self.k[6][i] - bspl;
                    r[4][i] = h * (0..7).map(|j| D[j] * self.k[j][i]).sum::<f64>();
                }
                *dense = Dense {
                    t0: t,
                    h,
                    data: r,
                    dopri: true,
                };
                x.copy_from_slice(&x1);
                let last = self.k[6].clone();
                self.k[0].copy_from_slice(&last);
                self.h = h * factor;
                self.stats.accepted += 1;
                return Ok(t + h);
            }
            self.stats.rejected += 1;
            self.h = h * factor.min(1.0);
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn stiff(
        &mut self,
        plant: &mut Plant,
        t: f64,
        x: &mut [f64],
        t_limit: f64,
        rtol: f64,
        atol: f64,
        h_max: f64,
        dense: &mut Dense,
    ) -> Result<f64, SimError> {
        let n = x.len();
        let mut jac = vec![0.0; n * n];
        let mut f0 = vec![0.0; n];
        plant.rates(t, x, &mut f0)?;
        plant.jacobian(t, x, &mut jac)?;
        self.stats.jacobians += 1;
        if self.h <= 0.0 {
            self.h = self.initial_step(plant, t, x, &f0, rtol, atol, 1.0)?;
        }
        // One linearly implicit Euler step of size h from (t, y) with
        // Jacobian J: (I − hJ)·k = f(t, y) (+ h·∂f/∂t neglected), y + h·k.
        let euler = |plant: &mut Plant,
                     lu: &Lu,
                     t: f64,
                     y: &[f64],
                     f: Option<&[f64]>,
                     h: f64|
         -> Result<Vec<f64>, SimError> {
            let mut k = match f {
                Some(f) => f.to_vec(),
                None => {
                    let mut k = vec![0.0; y.len()];
                    plant.rates(t, y, &mut k)?;
                    k
                }
            };
            lu.solve_in_place(&mut k);
            Ok(y.iter().zip(&k).map(|(a, b)| a + h * b).collect())
        };
        let matrix = |h: f64| -> Vec<f64> {
            let mut m = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    m[i * n + j] = if i == j { 1.0 } else { 0.0 } - h * jac[i * n + j];
                }
            }
            m
        };
        loop {
            let h = self.h.min(h_max).min(t_limit - t);
            if h < 1e-14 * t.abs().max(1.0) {
                return Err(SimError::StepSizeCollapse { t, h });
            }
            let lu_full = Lu::factor(matrix(h), n).ok_or(SimError::Singular { t })?;
            let lu_half = Lu::factor(matrix(0.5 * h), n).ok_or(SimError::Singular { t })?;
            self.stats.factorisations += 2;
            let y_full = euler(plant, &lu_full, t, x, Some(&f0), h)?;
            let y_mid = euler(plant, &lu_half, t, x, Some(&f0), 0.5 * h)?;
            let y_two = euler(plant, &lu_half, t + 0.5 * h, &y_mid, None, 0.5 * h)?;
            // Richardson: 2·y(h/2,h/2) − y(h) is second order; their
            // difference estimates the error.
            let y: Vec<f64> = y_two
                .iter()
                .zip(&y_full)
                .map(|(a, b)| 2.0 * a - b)
                .collect();
            let err: Vec<f64> = y_two.iter().zip(&y_full).map(|(a, b)| a - b).collect();
            let en = error_norm(&err, x, &y, rtol, atol);
            let factor = if en == 0.0 {
                4.0
            } else {
                (0.9 / en.sqrt()).clamp(0.2, 4.0)
            };
            if en <= 1.0 && y.iter().all(|v| v.is_finite()) {
                let mut f1 = vec![0.0; n];
                plant.rates(t + h, &y, &mut f1)?;
                *dense = Dense {
                    t0: t,
                    h,
                    data: vec![x.to_vec(), y.clone(), f0.clone(), f1],
                    dopri: false,
                };
                x.copy_from_slice(&y);
                self.h = h * factor;
                self.stats.accepted += 1;
                return Ok(t + h);
            }
            self.stats.rejected += 1;
            self.h = h * factor.min(0.9);
        }
    }
}

/// Pick Dormand-Prince or the stiff solver for a run of length `span` (s)
/// from the eigenvalues of `∂f/∂x` at the start: stiff when the fastest
/// stable mode would force an explicit method to take more than ten
/// thousand steps for stability alone and is a hundred times faster than
/// the slowest. Returns the method and the fastest and slowest rates (1/s).
pub fn choose_method(
    plant: &mut Plant,
    t0: f64,
    x0: &[f64],
    span: f64,
    rtol: f64,
    atol: f64,
) -> Result<(Method, f64, f64), SimError> {
    let n = plant.state_count();
    if n == 0 {
        return Ok((Method::dopri5(rtol, atol), 0.0, 0.0));
    }
    let mut jac = vec![0.0; n * n];
    let mut dx = vec![0.0; n];
    // Rates first: nonlinear loops are solved there.
    plant.rates(t0, x0, &mut dx)?;
    plant.jacobian(t0, x0, &mut jac)?;
    let Some(ev) = bondcell_math::dense::eigenvalues(&jac, n) else {
        return Ok((Method::dopri5(rtol, atol), 0.0, 0.0));
    };
    let rates: Vec<f64> = ev
        .iter()
        .map(|e| e.re.hypot(e.im))
        .filter(|r| *r > 0.0)
        .collect();
    let fast = rates.iter().copied().fold(0.0, f64::max);
    let slow = rates.iter().copied().fold(f64::INFINITY, f64::min);
    let stiff = fast * span > 1e4 && fast > 100.0 * slow;
    let method = if stiff {
        Method::stiff(rtol, atol)
    } else {
        Method::dopri5(rtol, atol)
    };
    Ok((method, fast, if slow.is_finite() { slow } else { 0.0 }))
}
