//! Frequency response of a linear model and the stability margins of a
//! loop read from it.
//!
//! A single-input single-output channel of `δẋ = A δx + B δu`,
//! `δy = C δx + D δu` (a [`Linearization`]) has the transfer function
//! `H(s) = C·(sI − A)⁻¹·B + D`; evaluated at `s = jω` it is the steady
//! response to a sine of angular frequency `ω`. A sampled system
//! `x[k+1] = A x[k] + B u[k]` has `H(z) = C·(zI − A)⁻¹·B + D` at
//! `z = e^{jω·T}` (`T` the period), `0 < ω ≤ π/T`. Both are a complex
//! linear solve per frequency (Gaussian elimination with partial
//! pivoting), exact up to round-off.
//!
//! [`margins`] reads the classical margins of a loop gain `L(jω)` (the
//! loop broken at one point, negative feedback, `1 + L = 0` the closed
//! loop's characteristic equation): the gain margin at every crossing of
//! the negative real axis (the phase crossovers, `arg L = ±180°`) and the
//! phase margin at every crossing of the unit circle (the gain
//! crossovers, `|L| = 1`), each crossing located by bisection to 1e-9 in
//! log ω. For a loop that is stable, every one of those crossings is a
//! way to lose stability (moving it through `−1` changes the count of
//! encirclements), so the margin is the least over all of them, up or
//! down in gain.

use bondcell_math::dense::solve_complex_in_place;
pub use bondcell_math::dense::Complex;

use crate::error::SimError;
use crate::linearize::Linearization;

/// One SISO channel of a linear model in state-space form, continuous
/// (`ẋ = A x + b u`) or sampled (`x[k+1] = A x[k] + b u[k]`), `y = c·x + d·u`.
#[derive(Clone, Debug, PartialEq)]
pub struct StateSpace {
    /// States.
    pub n: usize,
    /// n×n, row-major.
    pub a: Vec<f64>,
    /// The input's column (n).
    pub b: Vec<f64>,
    /// The output's row (n).
    pub c: Vec<f64>,
    /// Feedthrough.
    pub d: f64,
    /// `None`: continuous time; `Some(T)`: sampled with period `T` (s).
    pub period: Option<f64>,
}

impl StateSpace {
    /// Channel `input` → `output` of a continuous linearisation.
    pub fn channel(
        lin: &Linearization,
        input: usize,
        output: usize,
    ) -> Result<StateSpace, SimError> {
        if input >= lin.m || output >= lin.p {
            return Err(SimError::NoChannel {
                input,
                inputs: lin.m,
                output,
                outputs: lin.p,
            });
        }
        Ok(StateSpace {
            n: lin.n,
            a: lin.a.clone(),
            b: (0..lin.n).map(|i| lin.b[i * lin.m + input]).collect(),
            c: lin.c[output * lin.n..(output + 1) * lin.n].to_vec(),
            d: lin.d[output * lin.m + input],
            period: None,
        })
    }

    /// `H` at angular frequency `omega` (rad/s): `s = jω`, or `z = e^{jωT}`.
    /// NaN when `ω` is a pole (the matrix `sI − A` singular).
    pub fn response(&self, omega: f64) -> Complex {
        let s = match self.period {
            None => Complex::new(0.0, omega),
            Some(t) => Complex::new((omega * t).cos(), (omega * t).sin()),
        };
        let n = self.n;
        // (sI − A)·v = b, then H = c·v + d.
        let mut m: Vec<Complex> = (0..n * n)
            .map(|k| {
                let (i, j) = (k / n, k % n);
                let a = Complex::new(-self.a[k], 0.0);
                if i == j {
                    a + s
                } else {
                    a
                }
            })
            .collect();
        let mut v: Vec<Complex> = self.b.iter().map(|&x| Complex::new(x, 0.0)).collect();
        if !solve_complex_in_place(&mut m, &mut v, n) {
            return Complex::new(f64::NAN, f64::NAN);
        }
        v.iter()
            .zip(&self.c)
            .fold(Complex::new(self.d, 0.0), |acc, (vi, &ci)| {
                acc + *vi * Complex::new(ci, 0.0)
            })
    }

    /// The response at every frequency of `omegas` (rad/s).
    pub fn responses(&self, omegas: &[f64]) -> Vec<Complex> {
        omegas.iter().map(|&w| self.response(w)).collect()
    }

    /// The highest frequency with a meaning: Nyquist `π/T` sampled,
    /// infinity continuous.
    pub fn nyquist(&self) -> f64 {
        self.period
            .map_or(f64::INFINITY, |t| std::f64::consts::PI / t)
    }
}

/// `n` log-spaced angular frequencies from `lo` to `hi` (rad/s), both
/// included.
pub fn log_frequencies(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if n < 2 || !(lo > 0.0 && hi > lo) {
        return vec![lo];
    }
    let (a, b) = (lo.ln(), hi.ln());
    (0..n)
        .map(|i| (a + (b - a) * i as f64 / (n - 1) as f64).exp())
        .collect()
}

/// A crossing of a loop gain's frequency response.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// Where (rad/s).
    pub omega: f64,
    /// The margin there: dB for a phase crossover (`−20·log10|L|`,
    /// positive when `|L| < 1`), degrees for a gain crossover (`180° −
    /// |arg L|`, the angle to the negative real axis).
    pub margin: f64,
}

/// The margins of a loop gain over a frequency band.
#[derive(Clone, Debug, PartialEq)]
pub struct Margins {
    /// Every phase crossover (`L` real and negative), in frequency order.
    pub phase_crossovers: Vec<Crossing>,
    /// Every gain crossover (`|L| = 1`), in frequency order.
    pub gain_crossovers: Vec<Crossing>,
}

impl Margins {
    /// The gain margin (dB): the least factor, up or down, that moves a
    /// phase crossover onto `−1`, `min |20·log10|L||` over the phase
    /// crossovers; infinity if the phase never crosses ±180°.
    pub fn gain_margin_db(&self) -> f64 {
        self.phase_crossovers
            .iter()
            .map(|c| c.margin.abs())
            .fold(f64::INFINITY, f64::min)
    }

    /// The phase crossover that sets [`Self::gain_margin_db`].
    pub fn gain_margin_at(&self) -> Option<Crossing> {
        self.phase_crossovers
            .iter()
            .copied()
            .min_by(|a, b| a.margin.abs().total_cmp(&b.margin.abs()))
    }

    /// The phase margin (degrees): the least `180° − |arg L|` over the gain
    /// crossovers; infinity if `|L|` never crosses 1.
    pub fn phase_margin_deg(&self) -> f64 {
        self.gain_crossovers
            .iter()
            .map(|c| c.margin)
            .fold(f64::INFINITY, f64::min)
    }

    /// The gain crossover that sets [`Self::phase_margin_deg`].
    pub fn phase_margin_at(&self) -> Option<Crossing> {
        self.gain_crossovers
            .iter()
            .copied()
            .min_by(|a, b| a.margin.total_cmp(&b.margin))
    }
}

/// The margins of the loop gain `loop_gain(ω)` between `lo` and `hi`
/// (rad/s), searched on `points` log-spaced frequencies and each crossing
/// refined by bisection. Frequencies where the response is not finite (a
/// pole on the axis) are skipped.
pub fn margins(loop_gain: impl Fn(f64) -> Complex, lo: f64, hi: f64, points: usize) -> Margins {
    let grid = log_frequencies(lo, hi, points.max(2));
    let values: Vec<Complex> = grid.iter().map(|&w| loop_gain(w)).collect();
    let mut out = Margins {
        phase_crossovers: Vec::new(),
        gain_crossovers: Vec::new(),
    };
    let finite = |z: &Complex| z.re.is_finite() && z.im.is_finite();
    // On the negative real axis: Im changes sign where Re < 0.
    let im = |z: Complex| z.im;
    let lg = |z: Complex| z.abs().ln();
    for k in 1..grid.len() {
        let (z0, z1) = (values[k - 1], values[k]);
        if !(finite(&z0) && finite(&z1)) {
            continue;
        }
        if im(z0).signum() != im(z1).signum() && (z0.re < 0.0 || z1.re < 0.0) {
            let w = bisect(&loop_gain, grid[k - 1], grid[k], im);
            let z = loop_gain(w);
            if z.re < 0.0 {
                out.phase_crossovers.push(Crossing {
                    omega: w,
                    margin: -z.db(),
                });
            }
        }
        if lg(z0).signum() != lg(z1).signum() {
            let w = bisect(&loop_gain, grid[k - 1], grid[k], lg);
            let z = loop_gain(w);
            out.gain_crossovers.push(Crossing {
                omega: w,
                margin: 180.0 - z.phase_deg().abs(),
            });
        }
    }
    out
}

/// The root of `f(loop_gain(ω))` between `a` and `b` (a sign change), by
/// bisection on log ω.
fn bisect(loop_gain: &impl Fn(f64) -> Complex, a: f64, b: f64, f: impl Fn(Complex) -> f64) -> f64 {
    let (mut lo, mut hi) = (a.ln(), b.ln());
    let s_lo = f(loop_gain(a)).signum();
    for _ in 0..100 {
        if hi - lo < 1e-9 {
            break;
        }
        let mid = 0.5 * (lo + hi);
        let v = f(loop_gain(mid.exp()));
        if v.signum() == s_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (0.5 * (lo + hi)).exp()
}
