//! The two-mass observer of [`Mode::TwoMass`](crate::Mode::TwoMass): the
//! powertrain inertia, the compliant shaft and the cell (Fig. 9 with the
//! paper's fix) as a sampled linear model, and a steady-state Kalman
//! filter on it that estimates the powertrain's own torque.
//!
//! # Why the powertrain torque, not the shaft torque
//!
//! Eq. 5 fed by the shaft torque closes a loop through the shaft: the
//! cell's torque twists the shaft, the twist changes the shaft torque, the
//! feed-forward passes `(1 − ρ)` of that change back into the cell's
//! torque. On a rigid shaft with a powertrain inertia `J_p` the loop gain
//! is `(1 − ρ)·J_p/(J_p + J_cell)` (0.66 for 0.5 kg·m² on the Table II
//! cell) and on a compliant one it peaks at the two-mass resonance: the
//! shaft torque is the one signal of the rig that rings. The powertrain's
//! own torque `T_pwt` is an *input* of the rig: nothing the cell does
//! moves it. Estimated through a model of the shaft and the powertrain
//! inertia, and fed forward into eq. 5 written for everything that turns
//! (`ρ' = (J_p + J_cell)/J_veh`), it leaves the loop to the speed PI alone
//! while the model is right, and to the model's error where it is not.
//!
//! # The model
//!
//! States `x = [ω_p, θ, ω_c, T_pwt]` (powertrain speed, shaft twist, cell
//! speed, powertrain torque) for a shaft of stiffness `K` and damping `d`:
//!
//! ```text
//! J_p·ω̇_p = T_pwt − K·θ − d·(ω_p − ω_c)
//!       θ̇ = ω_p − ω_c
//! J_c·ω̇_c = K·θ + d·(ω_p − ω_c) − u,        u = T_cell + T_loss(ω_c)
//!   Ṫ_pwt = 0   (a random walk in the filter)
//! ```
//!
//! the bond graph of Fig. 9 with `J_pwt` (its state equations, `C_cell`
//! integral). A rigid shaft (`K = ∞`) is `x = [ω, T_pwt]`, `(J_p + J_c)·ω̇
//! = T_pwt − u`. The cell's torque and losses are a known input `u`, held
//! over each sample (the loss at the mean of the two sample speeds).
//! Discretised exactly (zero-order hold, the matrix exponential by scaling
//! and squaring), with the speed read either at the sample instant or as
//! the mean over the last sample (an encoder's differenced angle: the
//! model's own mean, `∫ω_c/dt`, no half-sample guess).
//!
//! # The filter
//!
//! Measurement `y_k = C·x_{k−1} + D·u_{k−1}` (the speed); update
//! `x̂_{k−1|k} = x̂ + M·(y_k − C·x̂ − D·u)`, predict `x̂_k = Φ·x̂_{k−1|k} +
//! Γ·u`. `M` is the steady-state Kalman gain (the discrete Riccati
//! equation solved by doubling) for a speed noise `r = 1` and two process
//! noises:
//!
//! - a random walk of `T_pwt`, intensity `q = r·J²·ω_o⁴·dt²` per sample
//!   (`J = J_p + J_cell`; the continuous filter of `J·ω̇ = T` has its two
//!   poles at `ω_o`, Butterworth): the estimator's bandwidth;
//! - noise on the cell's own torque input, `(recovery·J·ω_o)²` through `Γ`:
//!   **loop-transfer recovery** at the plant input. An observer-based
//!   controller has no guaranteed margins at the plant input (Doyle
//!   1978): without it the loop broken at the drive's torque has, on the
//!   Table II cell sensorless at 1 kHz, a gain margin of 0.2 dB and a
//!   phase margin of 1.5° somewhere between 10² and 10⁶ N·m/rad with
//!   ±50 % model error, and 40 of 153 such points unstable. As the input
//!   noise grows the loop gain at the input tends to that of the speed PI
//!   with the states known (Doyle & Stein 1979): with recovery 300, every
//!   point stable, ≥ 66 dB and ≥ 62° at 1 kHz (see
//!   `bondcell cell stability`).
//!
//! The price is accuracy: with recovery 300 the filter puts the speed's
//! innovation on the input, not on the torque, and the estimate hardly
//! moves (10 ms after a 638 N·m launch step it reads 3 N·m, after 0.4 s
//! 110 N·m); the speed PI carries the step, and UDDS on the rigid Table II
//! cell leaves the road by 4.35 km/h (0.1 s grid) with the exact speed.
//! Faster filters are accurate and fragile (1 kHz, ±50 % error in `J_p`
//! and `K`, 297 points; UDDS with a 2¹⁶-count encoder, 0.1 s grid):
//! ω_o = 400 rad/s with recovery 3: 13 unstable, GM 1.2 dB, 0.08–0.52
//! km/h; recovery 1: 32 unstable, 0.05–0.25 km/h; ω_o = 800, recovery 0:
//! 55 unstable, PM 24° even with the model right; ω_o = 150 with recovery
//! 30 or 10: all stable but PM 33° or 19°. No single linear gain meets
//! both (`examples/two_mass_margins.rs`, `examples/sensorless_udds.rs`).
//!
//! The filter reads the speed alone even when a torque sensor is fitted:
//! fed the shaft torque it would close again the loop through the shaft
//! that the powertrain-torque estimate opens (and with both measurements
//! and the recovery noise the Riccati equation has no stabilising
//! solution in double precision). The sensor starts the filter.

// Small dense matrices: index loops read as the formulas do.
#![allow(clippy::needless_range_loop)]

use crate::math::abs;

/// Largest number of model states.
pub const MAX_STATES: usize = 4;
const AUG: usize = 2 * (MAX_STATES + 1);

/// The rig the two-mass mode assumes, and its gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoMass {
    /// Powertrain inertia on the far side of the shaft, `J_p` (kg·m²),
    /// `>= 0` (`> 0` with a finite stiffness).
    pub powertrain_inertia: f64,
    /// Shaft stiffness `K` (N·m/rad), `> 0`; `f64::INFINITY`: rigid.
    pub stiffness: f64,
    /// Shaft damping `d` (N·m·s/rad), `>= 0`.
    pub damping: f64,
    /// The observer's bandwidth `ω_o` (rad/s), `> 0`, `ω_o·period < 1`.
    pub bandwidth: f64,
    /// The speed PI on `ω − ω_v`: proportional gain (N·m·s/rad).
    pub kp: f64,
    /// Integral gain (N·m/rad).
    pub ki: f64,
    /// Loop-transfer recovery at the cell's torque input, `>= 0`: process
    /// noise of `(recovery·J·ω_o)²` on the torque the cell applies (see
    /// the module docs); 0 leaves the filter a pure torque estimator.
    pub recovery: f64,
}

/// Why the observer could not be built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ObserverError {
    /// The Riccati iteration did not settle.
    NoGain,
}

/// The sampled two-mass model and its steady-state Kalman filter. Built
/// once; [`TwoMassObserver::step`] is a few dozen multiplications.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoMassObserver {
    n: usize,
    rows: usize,
    phi: [[f64; MAX_STATES]; MAX_STATES],
    gamma: [f64; MAX_STATES],
    c: [[f64; MAX_STATES]; 2],
    d: [f64; 2],
    gain: [[f64; 2]; MAX_STATES],
    x: [f64; MAX_STATES],
    j_p: f64,
    j_c: f64,
}

/// The filter's matrices, for an analysis that wants them (the linear
/// closed loop): `x̂_{k−1|k} = x̂ + M·(y − C·x̂ − D·u)`, `x̂_k =
/// Φ·x̂_{k−1|k} + Γ·u`, with `n` states and `rows` measurements (speed,
/// then shaft torque).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserverMatrices {
    /// States (4: `ω_p, θ, ω_c, T_pwt`; 2 rigid: `ω, T_pwt`).
    pub n: usize,
    /// Measurements (1: speed; 2: speed and shaft torque).
    pub rows: usize,
    /// Transition over one sample.
    pub phi: [[f64; MAX_STATES]; MAX_STATES],
    /// Input column of `u` (N·m, loading the cell).
    pub gamma: [f64; MAX_STATES],
    /// Measurement rows on `x_{k−1}`.
    pub c: [[f64; MAX_STATES]; 2],
    /// Measurement feedthrough of `u_{k−1}`.
    pub d: [f64; 2],
    /// Update gain `M`.
    pub gain: [[f64; 2]; MAX_STATES],
    /// Index of `T_pwt`.
    pub torque: usize,
    /// Momentum row: `p = Σ J_i·ω_i` over the states.
    pub momentum: [f64; MAX_STATES],
    /// Index of the cell speed.
    pub cell_speed: usize,
}

impl TwoMassObserver {
    /// The filter for a cell of inertia `j_cell` sampled every `dt`, the
    /// speed read at the instant or as the sample's mean, with or without a
    /// shaft-torque sensor. Settings are checked by the caller.
    pub(crate) fn new(
        design: &TwoMass,
        j_cell: f64,
        dt: f64,
        mean_speed: bool,
        sensor: bool,
    ) -> Result<TwoMassObserver, ObserverError> {
        let rigid = design.stiffness.is_infinite();
        let n = if rigid { 2 } else { 4 };
        let jp = design.powertrain_inertia;
        let jt = jp + j_cell;
        let mut a = [[0.0; MAX_STATES]; MAX_STATES];
        let mut b = [0.0; MAX_STATES];
        if rigid {
            a[0][1] = 1.0 / jt;
            b[0] = -1.0 / jt;
        } else {
            let (k, dd, jc) = (design.stiffness, design.damping, j_cell);
            a[0] = [-dd / jp, -k / jp, dd / jp, 1.0 / jp];
            a[1] = [1.0, 0.0, -1.0, 0.0];
            a[2] = [dd / jc, k / jc, -dd / jc, 0.0];
            b[2] = -1.0 / jc;
        }
        let (phi, gamma, mean_phi, mean_gamma) = discretise(&a, &b, n, dt);
        let speed = if rigid { 0 } else { 2 };
        let mut c = [[0.0; MAX_STATES]; 2];
        let mut d = [0.0; 2];
        let (rw, rs);
        let wo = design.bandwidth;
        if mean_speed {
            c[0] = mean_phi[speed];
            d[0] = mean_gamma[speed];
        } else {
            c[0] = phi[speed];
            d[0] = gamma[speed];
        }
        // The filter reads the speed alone, with or without a torque
        // sensor: fed the shaft torque, it would close again the loop
        // through the shaft that the powertrain torque estimate opens (the
        // sensor is used to start it and to check the current sensor).
        let _ = sensor;
        let rows = 1;
        let q = jt * jt * wo * wo * wo * wo * dt * dt;
        rw = 1.0;
        rs = 1.0;
        let qu = {
            let s = design.recovery * jt * wo;
            s * s
        };
        let gain =
            kalman_gain(&phi, &gamma, &c, n, rows, q, qu, [rw, rs]).ok_or(ObserverError::NoGain)?;
        Ok(TwoMassObserver {
            n,
            rows,
            phi,
            gamma,
            c,
            d,
            gain,
            x: [0.0; MAX_STATES],
            j_p: jp,
            j_c: j_cell,
        })
    }

    /// The matrices.
    pub fn matrices(&self) -> ObserverMatrices {
        let rigid = self.n == 2;
        let mut momentum = [0.0; MAX_STATES];
        if rigid {
            momentum[0] = self.j_p + self.j_c;
        } else {
            momentum[0] = self.j_p;
            momentum[2] = self.j_c;
        }
        ObserverMatrices {
            n: self.n,
            rows: self.rows,
            phi: self.phi,
            gamma: self.gamma,
            c: self.c,
            d: self.d,
            gain: self.gain,
            torque: self.n - 1,
            momentum,
            cell_speed: if rigid { 0 } else { 2 },
        }
    }

    /// Start from rest at the cell speed `omega` with the powertrain
    /// torque `torque` (N·m) held by the shaft's twist.
    pub(crate) fn start(&mut self, omega: f64, torque: f64, stiffness: f64) {
        self.x = [0.0; MAX_STATES];
        if self.n == 2 {
            self.x[0] = omega;
            self.x[1] = torque;
        } else {
            self.x[0] = omega;
            self.x[1] = torque / stiffness;
            self.x[2] = omega;
            self.x[3] = torque;
        }
    }

    /// One sample: the speed (and shaft torque) read at `t_k`, the known
    /// torque `u` held over the last sample; returns the estimate at `t_k`.
    #[inline]
    pub(crate) fn step(&mut self, speed: f64, shaft_torque: f64, u: f64) -> &[f64; MAX_STATES] {
        let n = self.n;
        let y = [speed, shaft_torque];
        let mut innov = [0.0; 2];
        for r in 0..self.rows {
            let mut pred = self.d[r] * u;
            for j in 0..n {
                pred += self.c[r][j] * self.x[j];
            }
            innov[r] = y[r] - pred;
        }
        let mut post = [0.0; MAX_STATES];
        for i in 0..n {
            post[i] = self.x[i] + self.gain[i][0] * innov[0] + self.gain[i][1] * innov[1];
        }
        for i in 0..n {
            let mut s = self.gamma[i] * u;
            for j in 0..n {
                s += self.phi[i][j] * post[j];
            }
            self.x[i] = s;
        }
        &self.x
    }

    /// The estimate at the last step.
    pub fn state(&self) -> &[f64; MAX_STATES] {
        &self.x
    }

    /// The powertrain torque estimate (N·m).
    pub fn powertrain_torque(&self) -> f64 {
        self.x[self.n - 1]
    }

    /// The estimated momentum of everything that turns (N·m·s).
    pub fn momentum(&self) -> f64 {
        if self.n == 2 {
            (self.j_p + self.j_c) * self.x[0]
        } else {
            self.j_p * self.x[0] + self.j_c * self.x[2]
        }
    }

    /// The estimated cell speed (rad/s).
    pub fn cell_speed(&self) -> f64 {
        if self.n == 2 {
            self.x[0]
        } else {
            self.x[2]
        }
    }
}

type Square = [[f64; AUG]; AUG];

/// `Φ = e^{A·dt}`, `Γ = ∫e^{As}ds·b`, and the sample means `(1/dt)∫Φ(s)ds`,
/// `(1/dt)∫Γ(s)ds`, from one exponential of the block matrix
/// `[[M·dt, I·dt], [0, 0]]`, `M = [[A, b], [0, 0]]`.
#[allow(clippy::type_complexity)]
fn discretise(
    a: &[[f64; MAX_STATES]; MAX_STATES],
    b: &[f64; MAX_STATES],
    n: usize,
    dt: f64,
) -> (
    [[f64; MAX_STATES]; MAX_STATES],
    [f64; MAX_STATES],
    [[f64; MAX_STATES]; MAX_STATES],
    [f64; MAX_STATES],
) {
    let m = n + 1;
    let size = 2 * m;
    let mut big: Square = [[0.0; AUG]; AUG];
    for i in 0..n {
        for j in 0..n {
            big[i][j] = a[i][j] * dt;
        }
        big[i][n] = b[i] * dt;
    }
    for i in 0..m {
        big[i][m + i] = dt;
    }
    let e = expm(&big, size);
    let mut phi = [[0.0; MAX_STATES]; MAX_STATES];
    let mut gamma = [0.0; MAX_STATES];
    let mut mphi = [[0.0; MAX_STATES]; MAX_STATES];
    let mut mgamma = [0.0; MAX_STATES];
    for i in 0..n {
        for j in 0..n {
            phi[i][j] = e[i][j];
            mphi[i][j] = e[i][m + j] / dt;
        }
        gamma[i] = e[i][n];
        mgamma[i] = e[i][m + n] / dt;
    }
    (phi, gamma, mphi, mgamma)
}

fn matmul(x: &Square, y: &Square, size: usize) -> Square {
    let mut out: Square = [[0.0; AUG]; AUG];
    for i in 0..size {
        for k in 0..size {
            let v = x[i][k];
            if v == 0.0 {
                continue;
            }
            for j in 0..size {
                out[i][j] += v * y[k][j];
            }
        }
    }
    out
}

/// `e^X` by scaling and squaring with an 18-term Taylor series.
fn expm(x: &Square, size: usize) -> Square {
    let norm = (0..size)
        .map(|i| (0..size).map(|j| abs(x[i][j])).sum::<f64>())
        .fold(0.0, f64::max);
    let mut squarings = 0;
    let mut scale = 1.0;
    while norm * scale > 0.25 && squarings < 60 {
        scale *= 0.5;
        squarings += 1;
    }
    let mut xs: Square = [[0.0; AUG]; AUG];
    for i in 0..size {
        for j in 0..size {
            xs[i][j] = x[i][j] * scale;
        }
    }
    // Horner: I + X(I + X/2(I + X/3(…)))
    let mut sum: Square = [[0.0; AUG]; AUG];
    for (i, row) in sum.iter_mut().enumerate().take(size) {
        row[i] = 1.0;
    }
    for k in (1..=18).rev() {
        let mut t = matmul(&xs, &sum, size);
        for (i, row) in t.iter_mut().enumerate().take(size) {
            for v in row.iter_mut().take(size) {
                *v /= k as f64;
            }
            row[i] += 1.0;
        }
        sum = t;
    }
    for _ in 0..squarings {
        sum = matmul(&sum, &sum, size);
    }
    sum
}

type M4 = [[f64; MAX_STATES]; MAX_STATES];

fn mul4(x: &M4, y: &M4, n: usize) -> M4 {
    let mut out = [[0.0; MAX_STATES]; MAX_STATES];
    for i in 0..n {
        for k in 0..n {
            for j in 0..n {
                out[i][j] += x[i][k] * y[k][j];
            }
        }
    }
    out
}

fn transpose4(x: &M4, n: usize) -> M4 {
    let mut out = [[0.0; MAX_STATES]; MAX_STATES];
    for i in 0..n {
        for j in 0..n {
            out[j][i] = x[i][j];
        }
    }
    out
}

/// `x⁻¹` by Gauss-Jordan elimination with partial pivoting; `None` if
/// singular.
fn inverse4(x: &M4, n: usize) -> Option<M4> {
    let mut a = *x;
    let mut inv = [[0.0; MAX_STATES]; MAX_STATES];
    for (i, row) in inv.iter_mut().enumerate().take(n) {
        row[i] = 1.0;
    }
    for col in 0..n {
        let mut piv = col;
        for r in col + 1..n {
            if abs(a[r][col]) > abs(a[piv][col]) {
                piv = r;
            }
        }
        if a[piv][col] == 0.0 || !a[piv][col].is_finite() {
            return None;
        }
        a.swap(col, piv);
        inv.swap(col, piv);
        let d = a[col][col];
        for j in 0..n {
            a[col][j] /= d;
            inv[col][j] /= d;
        }
        for r in 0..n {
            if r != col {
                let f = a[r][col];
                if f != 0.0 {
                    for j in 0..n {
                        a[r][j] -= f * a[col][j];
                        inv[r][j] -= f * inv[col][j];
                    }
                }
            }
        }
    }
    Some(inv)
}

/// The steady-state update gain `M = P·Cᵀ·(C·P·Cᵀ + R)⁻¹` of the filter
/// with process noise `q` on the last state and `qu` on the input (through
/// `Γ`), `P` the prior covariance: the stabilising solution of `P =
/// Φ·P·Φᵀ − Φ·P·Cᵀ·(C·P·Cᵀ + R)⁻¹·C·P·Φᵀ + Q`, by the structure-preserving
/// doubling algorithm (`A₀ = Φᵀ`, `G₀ = Cᵀ·R⁻¹·C`, `H₀ = Q`; `W =
/// (I + G·H)⁻¹`, `A ← A·W·A`, `G ← G + A·W·G·Aᵀ`, `H ← H + Aᵀ·H·W·A`;
/// `H → P`), quadratically convergent where the plain iteration crawls
/// (lightly damped shaft modes at a high rate).
#[allow(clippy::too_many_arguments)]
fn kalman_gain(
    phi: &[[f64; MAX_STATES]; MAX_STATES],
    gamma: &[f64; MAX_STATES],
    c: &[[f64; MAX_STATES]; 2],
    n: usize,
    rows: usize,
    q: f64,
    qu: f64,
    r: [f64; 2],
) -> Option<[[f64; 2]; MAX_STATES]> {
    let mut h: M4 = [[0.0; MAX_STATES]; MAX_STATES];
    for i in 0..n {
        for j in 0..n {
            h[i][j] = qu * gamma[i] * gamma[j];
        }
    }
    h[n - 1][n - 1] += q;
    let mut g: M4 = [[0.0; MAX_STATES]; MAX_STATES];
    for i in 0..n {
        for j in 0..n {
            g[i][j] = (0..rows).map(|k| c[k][i] * c[k][j] / r[k]).sum();
        }
    }
    let mut a = transpose4(phi, n);
    let mut settled = false;
    for _ in 0..200 {
        let mut igh = mul4(&g, &h, n);
        for (i, row) in igh.iter_mut().enumerate().take(n) {
            row[i] += 1.0;
        }
        let w = inverse4(&igh, n)?;
        let aw = mul4(&a, &w, n);
        let at = transpose4(&a, n);
        let a_next = mul4(&aw, &a, n);
        let g_next = {
            let t = mul4(&mul4(&aw, &g, n), &at, n);
            let mut out = g;
            for i in 0..n {
                for j in 0..n {
                    out[i][j] += 0.5 * (t[i][j] + t[j][i]);
                }
            }
            out
        };
        let h_next = {
            let t = mul4(&mul4(&mul4(&at, &h, n), &w, n), &a, n);
            let mut out = h;
            for i in 0..n {
                for j in 0..n {
                    out[i][j] += 0.5 * (t[i][j] + t[j][i]);
                }
            }
            out
        };
        let mut change = 0.0_f64;
        let mut size = 0.0_f64;
        for i in 0..n {
            for j in 0..n {
                change = change.max(abs(h_next[i][j] - h[i][j]));
                size = size.max(abs(h_next[i][j]));
            }
        }
        if !size.is_finite() {
            return None;
        }
        a = a_next;
        g = g_next;
        h = h_next;
        if change <= 1e-14 * size {
            settled = true;
            break;
        }
    }
    if !settled {
        return None;
    }
    // M = P·Cᵀ·(C·P·Cᵀ + R)⁻¹
    let p = h;
    let mut pc = [[0.0; 2]; MAX_STATES];
    for i in 0..n {
        for k in 0..rows {
            pc[i][k] = (0..n).map(|j| p[i][j] * c[k][j]).sum();
        }
    }
    let mut s = [[0.0; 2]; 2];
    for a_ in 0..rows {
        for b in 0..rows {
            s[a_][b] = (0..n).map(|j| c[a_][j] * pc[j][b]).sum::<f64>();
        }
        s[a_][a_] += r[a_];
    }
    let inv = if rows == 1 {
        [[1.0 / s[0][0], 0.0], [0.0, 0.0]]
    } else {
        let det = s[0][0] * s[1][1] - s[0][1] * s[1][0];
        [
            [s[1][1] / det, -s[0][1] / det],
            [-s[1][0] / det, s[0][0] / det],
        ]
    };
    let mut gain = [[0.0; 2]; MAX_STATES];
    for i in 0..n {
        for b in 0..rows {
            gain[i][b] = (0..rows).map(|k| pc[i][k] * inv[k][b]).sum();
        }
    }
    gain.iter()
        .all(|g| g[0].is_finite() && g[1].is_finite())
        .then_some(gain)
}
