//! A, B, C from coastdown runs by the closed-form speed–time solution
//! (40 CFR 1066.305, SAE J2263; the EPA's method after Thompson): no
//! speed is differentiated.
//!
//! Every run's logged speed between the upper and the lower speed (115 and
//! 15 km/h by default) is fitted, all runs at once, by
//! [`coast_speed`](crate::coast_speed) with shared `A/M_e`, `B/M_e`,
//! `C/M_e` and one starting speed per run, by Levenberg–Marquardt
//! least squares on speed (the noise is in the speed; the clock is exact).
//! A run under a mean headwind `w` has the drag `C·(v + w)²`, i.e. the
//! coefficients `A + C·w²`, `B + 2C·w`, `C`: still the closed form. With a
//! logged headwind (`wind_ms`), `w` is the run's mean over its window.
//! Without one, each run's `w` is fitted too, with the sum over all runs
//! held at zero: runs in opposite directions under a steady wind, which is
//! why runs come in pairs. (A single shared curve for all runs cannot do:
//! 2 m/s of wind moves `B` by `±2C·w`, ±1.3 N·s/m for a Prius, and the
//! speed curves of the two directions apart by 1–2 km/h.)
//!
//! The uncertainty is the jackknife over direction pairs (each pair left
//! out in turn): it carries the gusts' effect, which the residuals of one
//! fit, correlated in time, would hide.

use crate::coastdown::log::{CoastdownLog, Run};
use crate::road_load::{coast_speed, RoadLoad};
use bondcell_sim::Lu;

/// The rolling-resistance temperature coefficient (1/°C): `A` measured at
/// `T` is `A·(1 + K·(T − 20 °C))` at 20 °C (SAE J1263 gives 0.00864/°C;
/// GTR 15 Annex 4 `K0` = 8.6·10⁻³/K).
pub const ROLLING_TEMPERATURE_COEFFICIENT: f64 = 0.00864;
/// Reference temperature (°C), 40 CFR 1066.305.
pub const REFERENCE_TEMPERATURE_C: f64 = 20.0;
/// Reference pressure (kPa), 40 CFR 1066.305.
pub const REFERENCE_PRESSURE_KPA: f64 = 98.21;
/// Rotating inertia as a share of the test mass when none is given (SAE
/// J2263: effective mass 1.03·M).
pub const DEFAULT_ROTATING_SHARE: f64 = 0.03;

/// Settings of a coastdown fit.
#[derive(Clone, Debug, PartialEq)]
pub struct FitOptions {
    /// Test mass `M` (kg).
    pub test_mass: f64,
    /// Rotating inertia as an equivalent mass (kg); `None`: 3 % of `M`.
    pub rotating_mass: Option<f64>,
    /// Upper end of the fitted speeds (m/s), 115 km/h by default.
    pub upper_speed: f64,
    /// Lower end (m/s), 15 km/h by default.
    pub lower_speed: f64,
    /// Fewest runs accepted (16: 40 CFR 1066.310(a), eight per direction).
    pub min_runs: usize,
}

impl FitOptions {
    /// Defaults for a test mass (kg).
    pub fn new(test_mass: f64) -> Self {
        FitOptions {
            test_mass,
            rotating_mass: None,
            upper_speed: 115.0 / 3.6,
            lower_speed: 15.0 / 3.6,
            min_runs: 16,
        }
    }

    /// `M_e = M + m_rot` (kg), `m_rot = 0.03·M` when not given.
    pub fn effective_mass(&self) -> f64 {
        self.test_mass
            + self
                .rotating_mass
                .unwrap_or(DEFAULT_ROTATING_SHARE * self.test_mass)
    }
}

/// Why a fit was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FitError {
    /// The test mass is not a positive number of kg.
    #[error("the test mass must be a positive number of kg, not {0}")]
    TestMass(f64),
    /// The rotating mass is negative or not a number.
    #[error("the rotating mass must be a number of kg ≥ 0, not {0}")]
    RotatingMass(f64),
    /// The fit's speed range is not a range of positive speeds.
    #[error(
        "the speed range {lower_kmh:.1}…{upper_kmh:.1} km/h is not a range of positive speeds"
    )]
    SpeedRange {
        /// Lower speed (km/h).
        lower_kmh: f64,
        /// Upper speed (km/h).
        upper_kmh: f64,
    },
    /// Fewer runs than asked for.
    #[error("{found} runs, at least {needed} needed (half in each direction)")]
    TooFewRuns {
        /// Runs in the log.
        found: usize,
        /// Runs needed.
        needed: usize,
    },
    /// An odd number of runs: the last has no partner in the other direction.
    #[error("{found} runs: runs come in pairs of opposite directions; run {run} (from line {line}) has no partner")]
    Unpaired {
        /// Runs in the log.
        found: usize,
        /// The last run.
        run: String,
        /// Its first line.
        line: usize,
    },
    /// A run that does not start fast enough.
    #[error("line {line}: run {run} starts at {highest_kmh:.1} km/h, below the upper speed {needed_kmh:.1} km/h")]
    StartsTooSlow {
        /// Run.
        run: String,
        /// Its first line.
        line: usize,
        /// Its highest speed (km/h).
        highest_kmh: f64,
        /// The upper speed (km/h).
        needed_kmh: f64,
    },
    /// A run that never gets down to the lower speed.
    #[error("line {line}: run {run} ends at {lowest_kmh:.1} km/h and never reaches the lower speed {needed_kmh:.1} km/h")]
    NeverReachesLower {
        /// Run.
        run: String,
        /// Its last line.
        line: usize,
        /// Its lowest speed (km/h).
        lowest_kmh: f64,
        /// The lower speed (km/h).
        needed_kmh: f64,
    },
    /// Too few samples between the speeds.
    #[error("line {line}: run {run} has only {found} samples between the speeds (at least 10)")]
    TooFewSamples {
        /// Run.
        run: String,
        /// Its first line.
        line: usize,
        /// Samples in the window.
        found: usize,
    },
    /// Headwind logged for some runs only, or the like.
    #[error("line {line}: {cause}")]
    Columns {
        /// A line of the run concerned.
        line: usize,
        /// What is inconsistent.
        cause: String,
    },
    /// The least squares did not settle on finite coefficients.
    #[error("the fit did not converge ({0}); are these coastdowns (speed falling under drag)?")]
    NoConvergence(String),
}

/// Mean ambient conditions of the runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ambient {
    /// Temperature (°C).
    pub temp_c: f64,
    /// Pressure (kPa).
    pub pressure_kpa: f64,
}

impl Ambient {
    /// The coefficients at 20 °C and 98.21 kPa: `A·(1 + K·(T − 20))`,
    /// `B` as measured (GTR 15 Annex 4 corrects the mechanical term only
    /// in `A`), `C·(T/293.15 K)·(98.21/P)` (air density).
    pub fn correct(&self, load: &RoadLoad) -> RoadLoad {
        let t_k = self.temp_c + 273.15;
        let t_ref = REFERENCE_TEMPERATURE_C + 273.15;
        RoadLoad::new(
            load.a
                * (1.0 + ROLLING_TEMPERATURE_COEFFICIENT * (self.temp_c - REFERENCE_TEMPERATURE_C)),
            load.b,
            load.c * (t_k / t_ref) * (REFERENCE_PRESSURE_KPA / self.pressure_kpa),
        )
    }
}

/// One run as fitted.
#[derive(Clone, Debug, PartialEq)]
pub struct RunFit {
    /// The run's label.
    pub id: String,
    /// First and last line of its fitted window.
    pub lines: (usize, usize),
    /// Mean headwind over the window (m/s): logged, or fitted when no
    /// wind was logged (see [`CoastdownFit::wind_fitted`]).
    pub wind: f64,
    /// Time (s, from the window's first sample).
    pub t: Vec<f64>,
    /// Logged speed (m/s).
    pub measured: Vec<f64>,
    /// The fitted closed form (m/s).
    pub fitted: Vec<f64>,
    /// RMS of logged − fitted (km/h).
    pub rms_kmh: f64,
}

/// The result of a coastdown fit.
#[derive(Clone, Debug, PartialEq)]
pub struct CoastdownFit {
    /// Effective mass used (kg).
    pub effective_mass: f64,
    /// The coefficients under the test's conditions.
    pub as_tested: RoadLoad,
    /// At 20 °C and 98.21 kPa (equal to `as_tested` without temperature
    /// and pressure columns).
    pub corrected: RoadLoad,
    /// The mean conditions, when logged.
    pub ambient: Option<Ambient>,
    /// Standard errors of `corrected`'s coefficients (jackknife over
    /// direction pairs).
    pub std_error: RoadLoad,
    /// The runs.
    pub runs: Vec<RunFit>,
    /// RMS residual over all runs (km/h).
    pub rms_residual_kmh: f64,
    /// The runs' headwinds were fitted (no `wind_ms` column), not logged.
    pub wind_fitted: bool,
    /// Levenberg–Marquardt iterations of the full fit.
    pub iterations: usize,
    /// The fitted speed range (m/s): upper, lower.
    pub speed_range: (f64, f64),
    /// Corrected coefficients with each pair left out.
    replicates: Vec<RoadLoad>,
}

impl CoastdownFit {
    /// Standard error (N) of the corrected road load at `v` (m/s): the
    /// jackknife over direction pairs, correlations of A, B, C included.
    pub fn force_std_error(&self, v: f64) -> f64 {
        let p = self.replicates.len() as f64;
        if p < 2.0 {
            return f64::NAN;
        }
        let forces: Vec<f64> = self.replicates.iter().map(|r| r.force(v)).collect();
        let mean = forces.iter().sum::<f64>() / p;
        let ss: f64 = forces.iter().map(|f| (f - mean).powi(2)).sum();
        ((p - 1.0) / p * ss).sqrt()
    }
}

/// One run's samples between the speeds, time from its first sample.
#[derive(Clone, Debug)]
struct Window {
    t: Vec<f64>,
    v: Vec<f64>,
    wind: f64,
}

/// Per unit mass: `[α, β, γ]`, then one starting speed per window.
type Params = Vec<f64>;

/// Fit `log` (module docs).
pub fn fit_coastdown(log: &CoastdownLog, options: &FitOptions) -> Result<CoastdownFit, FitError> {
    check_options(options)?;
    check_runs(log, options)?;
    let mut spans = Vec::with_capacity(log.runs.len());
    for run in &log.runs {
        spans.push(window(run, options)?);
    }
    let windows: Vec<Window> = log
        .runs
        .iter()
        .zip(&spans)
        .map(|(run, &(i0, i1))| Window {
            t: run.t[i0..=i1].iter().map(|t| t - run.t[i0]).collect(),
            v: run.v[i0..=i1].to_vec(),
            wind: run.wind.as_ref().map_or(0.0, |w| mean(&w[i0..=i1])),
        })
        .collect();
    let problem = Problem {
        windows: &windows,
        fit_wind: log.runs.iter().all(|r| r.wind.is_none()),
    };
    let mut start = initial_guess(&windows)?;
    if problem.fit_wind {
        start.extend(std::iter::repeat(0.0).take(windows.len()));
    }
    let (params, iterations) = problem.least_squares(start)?;
    let me = options.effective_mass();
    let ambient = ambient(log, &spans);
    let to_load = |p: &[f64]| {
        let raw = RoadLoad::new(p[0], p[1], p[2]).scaled(me);
        (raw, ambient.map_or(raw, |a| a.correct(&raw)))
    };
    let (as_tested, corrected) = to_load(&params);
    let replicates = problem
        .jackknife(&params)?
        .iter()
        .map(|p| to_load(p).1)
        .collect::<Vec<_>>();
    let runs = run_fits(log, &spans, &problem, &params);
    let n: usize = runs.iter().map(|r| r.t.len()).sum();
    let ss: f64 = runs
        .iter()
        .map(|r| r.rms_kmh.powi(2) * r.t.len() as f64)
        .sum();
    let mut fit = CoastdownFit {
        effective_mass: me,
        as_tested,
        corrected,
        ambient,
        std_error: RoadLoad::new(0.0, 0.0, 0.0),
        runs,
        rms_residual_kmh: (ss / n.max(1) as f64).sqrt(),
        wind_fitted: problem.fit_wind,
        iterations,
        speed_range: (options.upper_speed, options.lower_speed),
        replicates,
    };
    fit.std_error = jackknife_error(&fit.replicates);
    Ok(fit)
}

fn check_options(o: &FitOptions) -> Result<(), FitError> {
    let positive = |x: f64| x.is_finite() && x > 0.0;
    if !positive(o.test_mass) {
        return Err(FitError::TestMass(o.test_mass));
    }
    if let Some(m) = o.rotating_mass {
        if !(m.is_finite() && m >= 0.0) {
            return Err(FitError::RotatingMass(m));
        }
    }
    if !(positive(o.lower_speed) && o.upper_speed.is_finite() && o.upper_speed > o.lower_speed) {
        return Err(FitError::SpeedRange {
            lower_kmh: o.lower_speed * 3.6,
            upper_kmh: o.upper_speed * 3.6,
        });
    }
    Ok(())
}

fn check_runs(log: &CoastdownLog, o: &FitOptions) -> Result<(), FitError> {
    let n = log.runs.len();
    if n < o.min_runs.max(2) {
        return Err(FitError::TooFewRuns {
            found: n,
            needed: o.min_runs.max(2),
        });
    }
    if n % 2 == 1 {
        let last = &log.runs[n - 1];
        return Err(FitError::Unpaired {
            found: n,
            run: last.id.clone(),
            line: last.lines.first().copied().unwrap_or(0),
        });
    }
    Ok(())
}

/// The indices of the run's first sample at or below the upper speed and
/// its last sample at or above the lower speed.
fn window(run: &Run, o: &FitOptions) -> Result<(usize, usize), FitError> {
    let first_line = run.lines.first().copied().unwrap_or(0);
    let last_line = run.lines.last().copied().unwrap_or(0);
    let highest = run.v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let lowest = run.v.iter().copied().fold(f64::INFINITY, f64::min);
    if highest < o.upper_speed {
        return Err(FitError::StartsTooSlow {
            run: run.id.clone(),
            line: first_line,
            highest_kmh: highest * 3.6,
            needed_kmh: o.upper_speed * 3.6,
        });
    }
    if lowest > o.lower_speed {
        return Err(FitError::NeverReachesLower {
            run: run.id.clone(),
            line: last_line,
            lowest_kmh: lowest * 3.6,
            needed_kmh: o.lower_speed * 3.6,
        });
    }
    let i0 = run.v.iter().position(|&v| v <= o.upper_speed).unwrap_or(0);
    let i1 = run.v.iter().rposition(|&v| v >= o.lower_speed).unwrap_or(0);
    if i1 < i0 + 9 {
        return Err(FitError::TooFewSamples {
            run: run.id.clone(),
            line: first_line,
            found: (i1 + 1).saturating_sub(i0),
        });
    }
    Ok((i0, i1))
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len().max(1) as f64
}

/// Mean temperature and pressure over the fitted windows, when logged.
fn ambient(log: &CoastdownLog, spans: &[(usize, usize)]) -> Option<Ambient> {
    let collect = |f: fn(&Run) -> Option<&Vec<f64>>| -> Option<f64> {
        let mut all = Vec::new();
        for (run, &(i0, i1)) in log.runs.iter().zip(spans) {
            all.extend_from_slice(&f(run)?[i0..=i1]);
        }
        Some(mean(&all))
    };
    Some(Ambient {
        temp_c: collect(|r| r.temp_c.as_ref())?,
        pressure_kpa: collect(|r| r.pressure_kpa.as_ref())?,
    })
}

/// The starting point: each window cut into eight stretches, a straight
/// line fitted through each stretch's speeds (its slope is the mean
/// deceleration there, a regression, not a difference of two samples),
/// then `−slope = α + β·v̄ + γ·v̄²` by linear least squares.
fn initial_guess(windows: &[Window]) -> Result<Params, FitError> {
    let mut ata = [0.0; 9];
    let mut atb = [0.0; 3];
    for w in windows {
        let n = w.t.len();
        for s in 0..8 {
            let (a, b) = (s * n / 8, ((s + 1) * n / 8).min(n));
            if b < a + 3 {
                continue;
            }
            let (tm, vm) = (mean(&w.t[a..b]), mean(&w.v[a..b]));
            let (mut stv, mut stt) = (0.0, 0.0);
            for k in a..b {
                stv += (w.t[k] - tm) * (w.v[k] - vm);
                stt += (w.t[k] - tm).powi(2);
            }
            let decel = -stv / stt;
            let row = [1.0, vm, vm * vm];
            for i in 0..3 {
                atb[i] += row[i] * decel;
                for j in 0..3 {
                    ata[i * 3 + j] += row[i] * row[j];
                }
            }
        }
    }
    let lu = Lu::factor(ata.to_vec(), 3)
        .ok_or_else(|| FitError::NoConvergence("the starting regression is singular".into()))?;
    lu.solve_in_place(&mut atb);
    let mut p = atb.to_vec();
    p.extend(windows.iter().map(|w| w.v[0]));
    Ok(p)
}

/// The runs to fit and whether their headwinds are unknowns.
struct Problem<'a> {
    windows: &'a [Window],
    /// No wind logged: one mean headwind per run is fitted, their sum held
    /// at zero (as many runs each way under a steady wind).
    fit_wind: bool,
}

impl Problem<'_> {
    /// Index of run `i`'s starting speed in the parameters.
    fn v0(&self, i: usize) -> usize {
        3 + i
    }

    /// Index of run `i`'s headwind, when fitted.
    fn wind(&self, i: usize) -> Option<usize> {
        self.fit_wind.then(|| 3 + self.windows.len() + i)
    }

    fn headwind(&self, p: &[f64], i: usize) -> f64 {
        self.wind(i).map_or(self.windows[i].wind, |k| p[k])
    }

    fn len(&self) -> usize {
        3 + self.windows.len() * if self.fit_wind { 2 } else { 1 }
    }

    /// Sum of squared residuals (m²/s²); `∞` when the model leaves the
    /// physical branch.
    fn sse(&self, p: &[f64]) -> f64 {
        let mut s = 0.0;
        for (i, w) in self.windows.iter().enumerate() {
            let (v0, wind) = (p[self.v0(i)], self.headwind(p, i));
            for (t, v) in w.t.iter().zip(&w.v) {
                let r = v - model([p[0], p[1], p[2]], wind, v0, *t);
                s += r * r;
            }
        }
        if s.is_finite() {
            s
        } else {
            f64::INFINITY
        }
    }

    /// Normal equations `JᵀJ`, `Jᵀr` at `p` (central differences).
    fn normal_equations(&self, p: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let n = self.len();
        let mut jtj = vec![0.0; n * n];
        let mut jtr = vec![0.0; n];
        let h = steps(p);
        let base = [p[0], p[1], p[2]];
        for (i, w) in self.windows.iter().enumerate() {
            let (v0, wind) = (p[self.v0(i)], self.headwind(p, i));
            let (hv, hw) = (1e-6 * v0.abs().max(1.0), 1e-6);
            let mut idx = vec![0, 1, 2, self.v0(i)];
            idx.extend(self.wind(i));
            for (t, v) in w.t.iter().zip(&w.v) {
                let mut row = [0.0; 5];
                for j in 0..3 {
                    let (mut up, mut down) = (base, base);
                    up[j] += h[j];
                    down[j] -= h[j];
                    row[j] = (model(up, wind, v0, *t) - model(down, wind, v0, *t)) / (2.0 * h[j]);
                }
                row[3] =
                    (model(base, wind, v0 + hv, *t) - model(base, wind, v0 - hv, *t)) / (2.0 * hv);
                row[4] =
                    (model(base, wind + hw, v0, *t) - model(base, wind - hw, v0, *t)) / (2.0 * hw);
                let r = v - model(base, wind, v0, *t);
                for (a, &ia) in idx.iter().enumerate() {
                    jtr[ia] += row[a] * r;
                    for (b, &ib) in idx.iter().enumerate() {
                        jtj[ia * n + ib] += row[a] * row[b];
                    }
                }
            }
        }
        (jtj, jtr)
    }

    /// One damped Gauss–Newton step: `(JᵀJ + λ·diag)·δ = Jᵀr`, bordered
    /// by the constraint `Σ δw = 0` when the winds are fitted.
    fn step(&self, jtj: &[f64], jtr: &[f64], lambda: f64) -> Option<Vec<f64>> {
        let n = self.len();
        let m = n + usize::from(self.fit_wind);
        let mut a = vec![0.0; m * m];
        for i in 0..n {
            a[i * m..i * m + n].copy_from_slice(&jtj[i * n..(i + 1) * n]);
            a[i * m + i] *= 1.0 + lambda;
        }
        let mut rhs = jtr.to_vec();
        if self.fit_wind {
            for i in 0..self.windows.len() {
                let k = self.wind(i)?;
                a[k * m + n] = 1.0;
                a[n * m + k] = 1.0;
            }
            rhs.push(0.0);
        }
        let lu = Lu::factor(a, m)?;
        lu.solve_in_place(&mut rhs);
        rhs.truncate(n);
        Some(rhs)
    }

    /// Levenberg–Marquardt from `p`: the parameters and the iterations.
    fn least_squares(&self, mut p: Params) -> Result<(Params, usize), FitError> {
        let mut cost = self.sse(&p);
        if !cost.is_finite() {
            return Err(FitError::NoConvergence(
                "the starting coefficients do not describe a coastdown".into(),
            ));
        }
        let mut lambda = 1e-3;
        let mut iterations = 0;
        while iterations < 200 {
            iterations += 1;
            let (jtj, jtr) = self.normal_equations(&p);
            let mut improved = false;
            while lambda < 1e12 {
                let Some(delta) = self.step(&jtj, &jtr, lambda) else {
                    lambda *= 10.0;
                    continue;
                };
                let trial: Params = p.iter().zip(&delta).map(|(x, d)| x + d).collect();
                let c = self.sse(&trial);
                if c < cost {
                    improved = cost - c > 1e-13 * cost;
                    p = trial;
                    cost = c;
                    lambda = (lambda / 10.0).max(1e-12);
                    break;
                }
                lambda *= 10.0;
            }
            if !improved {
                break;
            }
        }
        if p.iter().all(|x| x.is_finite()) {
            Ok((p, iterations))
        } else {
            Err(FitError::NoConvergence("coefficients not finite".into()))
        }
    }

    /// The fit with each direction pair left out, warm-started from `full`.
    fn jackknife(&self, full: &[f64]) -> Result<Vec<Params>, FitError> {
        let pairs = self.windows.len() / 2;
        let mut out = Vec::with_capacity(pairs);
        for j in 0..pairs {
            let keep: Vec<usize> = (0..self.windows.len()).filter(|&i| i / 2 != j).collect();
            let sub: Vec<Window> = keep.iter().map(|&i| self.windows[i].clone()).collect();
            let problem = Problem {
                windows: &sub,
                fit_wind: self.fit_wind,
            };
            let mut start = full[..3].to_vec();
            start.extend(keep.iter().map(|&i| full[self.v0(i)]));
            if self.fit_wind {
                let winds: Vec<f64> = keep.iter().map(|&i| self.headwind(full, i)).collect();
                // Back onto the constraint: the pair left out took its winds.
                let shift = winds.iter().sum::<f64>() / winds.len() as f64;
                start.extend(winds.iter().map(|w| w - shift));
            }
            out.push(problem.least_squares(start)?.0);
        }
        Ok(out)
    }
}

/// The model speed `t` seconds into a window that started at `v0`, under
/// the shared `[α, β, γ]` and the run's headwind: coefficients
/// `(α + γw², β + 2γw, γ)`.
fn model([alpha, beta, gamma]: [f64; 3], wind: f64, v0: f64, t: f64) -> f64 {
    let load = RoadLoad::new(
        alpha + gamma * wind * wind,
        beta + 2.0 * gamma * wind,
        gamma,
    );
    coast_speed(&load, 1.0, v0, t)
}

/// Numerical-derivative steps of the three shared parameters.
fn steps(p: &[f64]) -> [f64; 3] {
    [
        1e-6 * p[0].abs().max(1e-3),
        1e-6 * p[1].abs().max(1e-5),
        1e-6 * p[2].abs().max(1e-6),
    ]
}

/// Jackknife standard errors of the coefficients.
fn jackknife_error(replicates: &[RoadLoad]) -> RoadLoad {
    let p = replicates.len() as f64;
    if p < 2.0 {
        return RoadLoad::new(f64::NAN, f64::NAN, f64::NAN);
    }
    let spread = |f: fn(&RoadLoad) -> f64| {
        let m = replicates.iter().map(f).sum::<f64>() / p;
        ((p - 1.0) / p * replicates.iter().map(|r| (f(r) - m).powi(2)).sum::<f64>()).sqrt()
    };
    RoadLoad::new(spread(|r| r.a), spread(|r| r.b), spread(|r| r.c))
}

fn run_fits(
    log: &CoastdownLog,
    spans: &[(usize, usize)],
    problem: &Problem,
    p: &[f64],
) -> Vec<RunFit> {
    log.runs
        .iter()
        .zip(spans)
        .zip(problem.windows)
        .enumerate()
        .map(|(i, ((run, &(i0, i1)), w))| {
            let (v0, wind) = (p[problem.v0(i)], problem.headwind(p, i));
            let fitted: Vec<f64> =
                w.t.iter()
                    .map(|t| model([p[0], p[1], p[2]], wind, v0, *t))
                    .collect();
            let ss: f64 = fitted
                .iter()
                .zip(&w.v)
                .map(|(f, v)| ((v - f) * 3.6).powi(2))
                .sum();
            RunFit {
                id: run.id.clone(),
                lines: (run.lines[i0], run.lines[i1]),
                wind,
                t: w.t.clone(),
                measured: w.v.clone(),
                rms_kmh: (ss / w.t.len() as f64).sqrt(),
                fitted,
            }
        })
        .collect()
}
