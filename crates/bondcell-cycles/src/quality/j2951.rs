//! SAE J2951 drive-quality metrics: [`J2951`] computes a [`DriveQuality`].

use std::fmt;

use super::error::QualityError;
use super::road::{RoadLoadCoefficients, TestMass};
use super::trace::{uniform_grid, validate, Driven, Interpolator, COVER_SLACK_S};
use crate::cycle::DriveCycle;
use crate::units::{KMH_PER_MPS, MPS_PER_MPH};

/// Step of the grid both traces are resampled to, s (10 Hz).
pub const J2951_SAMPLE_PERIOD_S: f64 = 0.1;

/// Width of the centred moving average, samples.
pub const J2951_SMOOTHING_WINDOW: usize = 5;

/// Number of moving-average passes.
pub const J2951_SMOOTHING_PASSES: usize = 2;

/// EPA's standstill threshold, m/s: smoothed speeds at or below it count as
/// 0 (EPA's `REVS_SAEJ2951.m` truncates at 0.03 m/s ≈ 0.1 km/h).
pub const EPA_STANDSTILL_MPS: f64 = 0.03;

/// Fewest samples the driven trace and the 10 Hz grid must have: one
/// window of the moving average.
pub const J2951_MIN_SAMPLES: usize = J2951_SMOOTHING_WINDOW;

/// What the moving average does in the first and last two samples, where
/// the 5-point window does not fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SmoothingEdges {
    /// Set them to 0 in each pass, as EPA's implementation does. Exact for
    /// every standard cycle (they start and end with at least 2 s of
    /// idle), but a trace that starts or ends moving gets a spurious stop
    /// at each end, which adds the same inertial work to driven and target.
    #[default]
    Zero,
    /// Shrink the window symmetrically: the average over samples
    /// i−r..=i+r with r = min(i, n−1−i) (the first and last samples stay
    /// as they are). Use it for spans that start or end moving.
    Shrink,
}

/// The SAE J2951 calculation, configured: vehicle road load and mass, and
/// the two choices the standard's summary leaves open
/// ([`edges`](Self::edges), [`standstill_mps`](Self::standstill_mps)).
///
/// ```
/// use bondcell_cycles::{J2951, RoadLoadCoefficients, StandardCycle, TestMass};
///
/// let udds = StandardCycle::Udds.load();
/// let prius = J2951::new(
///     RoadLoadCoefficients::from_lbf_mph(24.153, 0.33502, 0.014096),
///     TestMass::etw_lb(3375.0),
/// );
/// // A driver who is 2 % fast everywhere.
/// let fast: Vec<f64> = udds.speed_mps().iter().map(|v| 1.02 * v).collect();
/// let q = prius.compute(&udds, udds.time_s(), &fast)?;
/// assert!((q.dr - 0.02).abs() < 1e-6);
/// assert!((q.ascr - 0.02).abs() < 1e-3);
/// assert!(q.er > 0.02);
/// # Ok::<(), bondcell_cycles::QualityError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct J2951 {
    road: RoadLoadCoefficients,
    mass: TestMass,
    edges: SmoothingEdges,
    standstill_mps: f64,
}

impl J2951 {
    /// EPA's calculation for a vehicle: [`SmoothingEdges::Zero`] and a
    /// standstill threshold of [`EPA_STANDSTILL_MPS`].
    pub fn new(road: RoadLoadCoefficients, mass: TestMass) -> Self {
        Self {
            road,
            mass,
            edges: SmoothingEdges::Zero,
            standstill_mps: EPA_STANDSTILL_MPS,
        }
    }

    /// How the moving average treats the ends (default
    /// [`SmoothingEdges::Zero`]).
    pub fn edges(mut self, edges: SmoothingEdges) -> Self {
        self.edges = edges;
        self
    }

    /// Smoothed speeds at or below this are set to 0 m/s (default
    /// [`EPA_STANDSTILL_MPS`]); 0 only clips negative speeds. Must be
    /// finite and ≥ 0.
    pub fn standstill_mps(mut self, threshold_mps: f64) -> Self {
        self.standstill_mps = threshold_mps;
        self
    }

    /// The road-load coefficients.
    pub fn road(&self) -> &RoadLoadCoefficients {
        &self.road
    }

    /// The test mass.
    pub fn mass(&self) -> TestMass {
        self.mass
    }

    /// Rate the driven trace against the whole target.
    ///
    /// `driven_time_s` is on the target's clock (s) and must span it;
    /// `driven_speed_mps` is the measured speed (m/s), at any sample rate
    /// (linear between samples).
    ///
    /// # Errors
    /// [`QualityError`] for a bad driven trace (lengths differ, fewer than
    /// [`J2951_MIN_SAMPLES`] samples, a value not finite, time not strictly
    /// increasing, not covering the target), a target shorter than 0.4 s,
    /// a non-finite road load, a mass that is not positive, or a bad
    /// standstill threshold.
    pub fn compute(
        &self,
        target: &DriveCycle,
        driven_time_s: &[f64],
        driven_speed_mps: &[f64],
    ) -> Result<DriveQuality, QualityError> {
        let (driven, me) = self.prepare(driven_time_s, driven_speed_mps)?;
        driven.require_cover(target.start_s(), target.end_s())?;
        self.rate(target, driven, me, target.start_s(), target.end_s())
    }

    /// Rate each phase separately, as EPA rates each bag: the phase from
    /// `bounds_s[k]` to `bounds_s[k + 1]` (s, on the target's clock) gets
    /// its own 10 Hz grid, smoothing and sums.
    ///
    /// ```
    /// use bondcell_cycles::{J2951, RoadLoadCoefficients, StandardCycle, TestMass,
    ///                       FTP75_COLD_START_END_S};
    /// let udds = StandardCycle::Udds.load();
    /// let j = J2951::new(RoadLoadCoefficients::new(100.0, 1.0, 0.4), TestMass::etw_kg(1500.0));
    /// let bags = j.compute_phases(&udds, udds.time_s(), udds.speed_mps(),
    ///                             &[0.0, FTP75_COLD_START_END_S, 1369.0])?;
    /// assert_eq!(bags.len(), 2);
    /// assert!(bags.iter().all(|q| q.er == 0.0 && q.rmsse_kmh == 0.0));
    /// # Ok::<(), bondcell_cycles::QualityError>(())
    /// ```
    ///
    /// # Errors
    /// As [`compute`](Self::compute), the span to cover being the phases';
    /// [`QualityError::InvalidPhaseBounds`] unless there are at least two
    /// bounds, finite, strictly increasing and within the target.
    pub fn compute_phases(
        &self,
        target: &DriveCycle,
        driven_time_s: &[f64],
        driven_speed_mps: &[f64],
        bounds_s: &[f64],
    ) -> Result<Vec<DriveQuality>, QualityError> {
        check_bounds(target, bounds_s)?;
        let (driven, me) = self.prepare(driven_time_s, driven_speed_mps)?;
        let (first, last) = (bounds_s[0], bounds_s[bounds_s.len() - 1]);
        driven.require_cover(first, last)?;
        bounds_s
            .windows(2)
            .map(|w| self.rate(target, driven, me, w[0], w[1]))
            .collect()
    }

    fn prepare<'a>(
        &self,
        driven_time_s: &'a [f64],
        driven_speed_mps: &'a [f64],
    ) -> Result<(Driven<'a>, f64), QualityError> {
        if !(self.standstill_mps.is_finite() && self.standstill_mps >= 0.0) {
            return Err(QualityError::InvalidSetting {
                name: "standstill_mps",
                value: self.standstill_mps,
                expected: "finite and >= 0",
            });
        }
        self.road.validate()?;
        let me = self.mass.validate()?;
        let driven = validate(driven_time_s, driven_speed_mps, J2951_MIN_SAMPLES)?;
        Ok((driven, me))
    }

    /// The metrics over `[start_s, end_s]` of the target.
    fn rate(
        &self,
        target: &DriveCycle,
        driven: Driven<'_>,
        me: f64,
        start_s: f64,
        end_s: f64,
    ) -> Result<DriveQuality, QualityError> {
        let dt = J2951_SAMPLE_PERIOD_S;
        let grid = uniform_grid(start_s, end_s, dt)?;
        if grid.len() < J2951_MIN_SAMPLES {
            return Err(QualityError::TooFewSamples {
                what: "10 Hz grid",
                found: grid.len(),
                needed: J2951_MIN_SAMPLES,
            });
        }
        let mut at_target = Interpolator::new(target.time_s(), target.speed_mps());
        let mut at_driven = Interpolator::new(driven.time_s, driven.speed_mps);
        let vt = self.smooth(grid.iter().map(|&t| at_target.at(t)).collect());
        let vd = self.smooth(grid.iter().map(|&t| at_driven.at(t)).collect());
        let target_sums = TraceEnergy::of(&vt, &self.road, me, dt);
        let driven_sums = TraceEnergy::of(&vd, &self.road, me, dt);
        let squares: f64 = vd.iter().zip(&vt).map(|(d, t)| (d - t) * (d - t)).sum();
        let rmsse_kmh = KMH_PER_MPS * (squares / grid.len() as f64).sqrt();
        let er = rating(driven_sums.cycle_energy_j, target_sums.cycle_energy_j);
        let dr = rating(driven_sums.distance_m, target_sums.distance_m);
        Ok(DriveQuality {
            rmsse_kmh,
            iwr: rating(driven_sums.inertial_work_j, target_sums.inertial_work_j),
            ascr: rating(
                driven_sums.abs_speed_change_mps,
                target_sums.abs_speed_change_mps,
            ),
            er,
            dr,
            eer: 1.0 - (1.0 + dr) / (1.0 + er),
            target: target_sums,
            driven: driven_sums,
            samples: grid.len(),
            start_s: grid[0],
            end_s: grid[grid.len() - 1],
        })
    }

    /// Two passes of the 5-point centred moving average, then the
    /// standstill threshold.
    fn smooth(&self, mut v: Vec<f64>) -> Vec<f64> {
        let mut pass = vec![0.0; v.len()];
        for _ in 0..J2951_SMOOTHING_PASSES {
            moving_average(&v, self.edges, &mut pass);
            std::mem::swap(&mut v, &mut pass);
        }
        for x in &mut v {
            if *x <= self.standstill_mps {
                *x = 0.0;
            }
        }
        v
    }
}

fn check_bounds(target: &DriveCycle, bounds_s: &[f64]) -> Result<(), QualityError> {
    if bounds_s.len() < 2 {
        return Err(QualityError::InvalidPhaseBounds {
            index: bounds_s.len(),
            value_s: f64::NAN,
            reason: "at least two bounds are needed",
        });
    }
    for (index, &b) in bounds_s.iter().enumerate() {
        let reason = if !b.is_finite() {
            Some("not finite")
        } else if b < target.start_s() - COVER_SLACK_S || b > target.end_s() + COVER_SLACK_S {
            Some("outside the target")
        } else if index > 0 && b <= bounds_s[index - 1] {
            Some("not after the previous bound")
        } else {
            None
        };
        if let Some(reason) = reason {
            return Err(QualityError::InvalidPhaseBounds {
                index,
                value_s: b,
                reason,
            });
        }
    }
    Ok(())
}

/// (driven − target) / target. NaN (0/0) or ±∞ when the target's value is 0.
fn rating(driven: f64, target: f64) -> f64 {
    (driven - target) / target
}

/// One pass of the centred moving average of [`J2951_SMOOTHING_WINDOW`]
/// samples, into `out` (as long as `x`). Each window is summed left to
/// right and divided by its length.
fn moving_average(x: &[f64], edges: SmoothingEdges, out: &mut [f64]) {
    const W: usize = J2951_SMOOTHING_WINDOW;
    // The sum of a full window below is written out for five samples.
    const _: () = assert!(W == 5);
    let half = W / 2;
    let n = x.len();
    debug_assert_eq!(out.len(), n);
    // The full windows: a loop without bounds checks or branches, which the
    // compiler vectorises (lanes are samples; each still adds in order).
    if n >= W {
        for (o, w) in out[half..n - half].iter_mut().zip(x.windows(W)) {
            *o = (w[0] + w[1] + w[2] + w[3] + w[4]) / W as f64;
        }
    }
    // The ends, where the window does not fit.
    for i in (0..half.min(n)).chain(n.saturating_sub(half).max(half.min(n))..n) {
        let r = half.min(i).min(n - 1 - i);
        out[i] = if r < half && edges == SmoothingEdges::Zero {
            0.0
        } else {
            let window = &x[i - r..=i + r];
            let sum = window[1..].iter().fold(window[0], |a, b| a + b);
            sum / window.len() as f64
        };
    }
}

/// The sums J2951 forms over one smoothed 10 Hz trace.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct TraceEnergy {
    /// Cycle energy CE = Σ F_eng,i · v_i · Δt, J, with
    /// F_eng,i = max(A + B·v_i + C·v_i² + M_e·a_i, 0).
    pub cycle_energy_j: f64,
    /// Distance Σ v_i · Δt, m.
    pub distance_m: f64,
    /// Absolute speed change ASC = Σ |a_i| · Δt, m/s.
    pub abs_speed_change_mps: f64,
    /// Inertial work IW = Σ M_e · a_i · v_i · Δt over the samples with
    /// M_e · a_i ≥ 0, J.
    pub inertial_work_j: f64,
}

impl TraceEnergy {
    /// The sums over smoothed speeds `v` (m/s) on a grid of step `dt` (s).
    ///
    /// a_i = (v_{i+1} − v_{i−1}) / (2·Δt) inside, 0 at the first and last
    /// sample. The distance increment of sample i is v_i·Δt for i ≥ 1 and 0
    /// for the first sample (a right-end-point rule, as EPA writes it).
    fn of(v: &[f64], road: &RoadLoadCoefficients, me: f64, dt: f64) -> Self {
        let n = v.len();
        let mut sums = TraceEnergy {
            cycle_energy_j: 0.0,
            distance_m: 0.0,
            abs_speed_change_mps: 0.0,
            inertial_work_j: 0.0,
        };
        for i in 0..n {
            let a = if i > 0 && i + 1 < n {
                (v[i + 1] - v[i - 1]) / (2.0 * dt)
            } else {
                0.0
            };
            let d = if i > 0 { v[i] * dt } else { 0.0 };
            let inertial = me * a;
            let engine = (road.force_n(v[i]) + inertial).max(0.0);
            sums.cycle_energy_j += engine * d;
            sums.distance_m += d;
            sums.abs_speed_change_mps += a.abs() * dt;
            if inertial >= 0.0 {
                sums.inertial_work_j += inertial * d;
            }
        }
        sums
    }
}

/// SAE J2951 drive-quality metrics of a driven trace against its target.
///
/// Every rating is a fraction, driven relative to target: `er = 0.012`
/// means the driver put 1.2 % more energy into the wheels than the target
/// asks. A rating whose target value is 0 (an idle target has no cycle
/// energy, a constant-speed one no inertial work) is NaN or infinite.
///
/// All quantities come from both speed traces resampled to 10 Hz on the
/// target's clock, smoothed by two passes of a 5-point centred moving
/// average and clipped to 0 at standstill; see [`J2951`] and the
/// [module docs](crate::quality) for the exact formulas.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct DriveQuality {
    /// Root mean squared speed error sqrt(mean((v_D − v_T)²)) over all grid
    /// samples, km/h.
    pub rmsse_kmh: f64,
    /// Inertial work rating (IW_D − IW_T) / IW_T, fraction.
    pub iwr: f64,
    /// Absolute speed change rating (ASC_D − ASC_T) / ASC_T, fraction.
    pub ascr: f64,
    /// Energy rating (CE_D − CE_T) / CE_T, fraction.
    pub er: f64,
    /// Distance rating (dist_D − dist_T) / dist_T, fraction.
    pub dr: f64,
    /// Energy economy rating 1 − (1 + DR) / (1 + ER), fraction: positive
    /// when the driver used more energy per distance than the target.
    pub eer: f64,
    /// The sums over the target trace.
    pub target: TraceEnergy,
    /// The sums over the driven trace.
    pub driven: TraceEnergy,
    /// Number of 10 Hz grid samples.
    pub samples: usize,
    /// Time of the first grid sample, s.
    pub start_s: f64,
    /// Time of the last grid sample, s (the target's end, or less by the
    /// remainder of a 0.1 s step).
    pub end_s: f64,
}

impl DriveQuality {
    /// EPA's calculation ([`J2951::new`]) over the whole target.
    ///
    /// # Errors
    /// As [`J2951::compute`].
    pub fn compute(
        target: &DriveCycle,
        driven_time_s: &[f64],
        driven_speed_mps: &[f64],
        road: &RoadLoadCoefficients,
        mass: TestMass,
    ) -> Result<DriveQuality, QualityError> {
        J2951::new(*road, mass).compute(target, driven_time_s, driven_speed_mps)
    }

    /// RMSSE in mph, the unit J2951 and EPA report it in.
    pub fn rmsse_mph(&self) -> f64 {
        self.rmsse_kmh / KMH_PER_MPS / MPS_PER_MPH
    }
}

impl fmt::Display for DriveQuality {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "RMSSE {:.3} km/h, IWR {:+.2} %, ASCR {:+.2} %, ER {:+.2} %, DR {:+.2} %, EER {:+.2} %",
            self.rmsse_kmh,
            100.0 * self.iwr,
            100.0 * self.ascr,
            100.0 * self.er,
            100.0 * self.dr,
            100.0 * self.eer
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The moving average as first written: each window summed by
    /// `Iterator::sum` and divided by its length.
    fn reference(x: &[f64], edges: SmoothingEdges) -> Vec<f64> {
        let half = J2951_SMOOTHING_WINDOW / 2;
        let n = x.len();
        (0..n)
            .map(|i| {
                let r = half.min(i).min(n - 1 - i);
                if r < half && edges == SmoothingEdges::Zero {
                    return 0.0;
                }
                let window = &x[i - r..=i + r];
                window.iter().fold(-0.0, |a, b| a + b) / window.len() as f64
            })
            .collect()
    }

    #[test]
    fn moving_average_gives_the_bits_of_the_reference() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 30.0 - 1.0
        };
        for n in 0..40 {
            let x: Vec<f64> = (0..n).map(|_| next()).collect();
            for edges in [SmoothingEdges::Zero, SmoothingEdges::Shrink] {
                let mut out = vec![f64::NAN; n];
                moving_average(&x, edges, &mut out);
                let want = reference(&x, edges);
                for (a, b) in out.iter().zip(&want) {
                    assert_eq!(a.to_bits(), b.to_bits(), "n = {n}, {edges:?}");
                }
            }
        }
    }
}
