//! The [`DriveCycle`] type: a sampled speed trace, its interpolation and its
//! summary statistics.

use std::borrow::Borrow;
use std::fmt;

use crate::error::CycleError;
use crate::units::mps_to_kmh;
use crate::MAX_SAMPLES;

/// Speed below which the vehicle counts as standing still for
/// [`DriveCycle::idle_fraction`], m/s.
pub const IDLE_SPEED_MPS: f64 = 0.01;

/// Largest speed and grade difference, in m/s and as a fraction, at which the
/// end sample of one cycle and the start sample of the next count as the same
/// sample in [`DriveCycle::concat`].
pub const ENDPOINT_TOLERANCE: f64 = 1e-9;

/// Relative distance past a cycle's end still read as its end (see
/// `DriveCycle::at_end`).
const END_ROUNDING: f64 = 1e-9;

/// Where the last look-up in a [`DriveCycle`] landed, to start the next
/// one there ([`DriveCycle::speed_at_cursor`],
/// [`DriveCycle::grade_at_cursor`]). Only a hint: any cursor gives the
/// right answer for any time and any cycle, the one of the previous nearby
/// look-up gives it fastest. Keep one per sequence of look-ups (a cursor
/// moved back and forth between distant times falls back to binary
/// searches).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CycleCursor {
    /// Number of samples at or before the last time looked up.
    after: usize,
}

/// A drive cycle: the target vehicle speed (and road grade) over time.
///
/// The samples are `(time_s[i], speed_mps[i], grade[i])`; between samples the
/// trace is linear in time (piecewise-linear, the usual reading of a 1 Hz
/// table). Invariants, checked by every constructor: at least two samples,
/// all values finite (the total duration too), time strictly increasing,
/// speed ≥ 0.
///
/// Units: time in s, speed in m/s, grade as rise over run (a fraction, 0.05
/// is 5 %). The first sample may sit at any time, though every standard
/// cycle and every [`slice`](Self::slice) starts at 0 s.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveCycle {
    name: String,
    time_s: Vec<f64>,
    speed_mps: Vec<f64>,
    grade: Vec<f64>,
}

impl DriveCycle {
    /// Build a cycle from its samples: time in s, speed in m/s, grade as a
    /// fraction. All three vectors must be equally long.
    ///
    /// # Errors
    /// [`CycleError`] if a vector length differs, there are fewer than two
    /// samples, a value (or the total duration) is not finite, a speed is
    /// negative or time does not increase strictly.
    pub fn new(
        name: impl Into<String>,
        time_s: Vec<f64>,
        speed_mps: Vec<f64>,
        grade: Vec<f64>,
    ) -> Result<Self, CycleError> {
        if time_s.len() != speed_mps.len() || time_s.len() != grade.len() {
            return Err(CycleError::LengthMismatch {
                time: time_s.len(),
                speed: speed_mps.len(),
                grade: grade.len(),
            });
        }
        if time_s.len() < 2 {
            return Err(CycleError::TooFewSamples {
                found: time_s.len(),
            });
        }
        for (index, ((&t, &v), &g)) in time_s.iter().zip(&speed_mps).zip(&grade).enumerate() {
            for (quantity, value) in [("time", t), ("speed", v), ("grade", g)] {
                if !value.is_finite() {
                    return Err(CycleError::NonFinite {
                        index,
                        quantity,
                        value,
                    });
                }
            }
            if v < 0.0 {
                return Err(CycleError::NegativeSpeed {
                    index,
                    speed_mps: v,
                });
            }
            if index > 0 && t <= time_s[index - 1] {
                return Err(CycleError::TimeNotIncreasing {
                    index,
                    time_s: t,
                    previous_s: time_s[index - 1],
                });
            }
        }
        let last = time_s.len() - 1;
        let duration = time_s[last] - time_s[0];
        if !duration.is_finite() {
            return Err(CycleError::NonFinite {
                index: last,
                quantity: "duration",
                value: duration,
            });
        }
        Ok(Self::from_validated(name.into(), time_s, speed_mps, grade))
    }

    /// Build a cycle on flat road (grade 0) from time (s) and speed (m/s).
    ///
    /// # Errors
    /// As [`new`](Self::new).
    pub fn flat(
        name: impl Into<String>,
        time_s: Vec<f64>,
        speed_mps: Vec<f64>,
    ) -> Result<Self, CycleError> {
        let grade = vec![0.0; time_s.len()];
        Self::new(name, time_s, speed_mps, grade)
    }

    /// Build a flat-road cycle sampled every `dt_s` seconds from t = 0 s, with
    /// speeds in m/s.
    ///
    /// # Errors
    /// [`CycleError::InvalidStep`] if `dt_s` is not positive and finite,
    /// otherwise as [`new`](Self::new).
    pub fn uniform(
        name: impl Into<String>,
        dt_s: f64,
        speed_mps: Vec<f64>,
    ) -> Result<Self, CycleError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(CycleError::InvalidStep { dt_s });
        }
        let time_s = (0..speed_mps.len()).map(|k| k as f64 * dt_s).collect();
        Self::flat(name, time_s, speed_mps)
    }

    /// Caller guarantees the invariants (used after a validating parser).
    pub(crate) fn from_validated(
        name: String,
        time_s: Vec<f64>,
        speed_mps: Vec<f64>,
        grade: Vec<f64>,
    ) -> Self {
        debug_assert!(time_s.len() >= 2);
        debug_assert!(time_s.len() == speed_mps.len() && time_s.len() == grade.len());
        Self {
            name,
            time_s,
            speed_mps,
            grade,
        }
    }

    /// The cycle's name, e.g. `"UDDS"`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The same cycle under another name.
    pub fn with_name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// Sample times, s, strictly increasing.
    pub fn time_s(&self) -> &[f64] {
        &self.time_s
    }

    /// Sample speeds, m/s, all ≥ 0.
    pub fn speed_mps(&self) -> &[f64] {
        &self.speed_mps
    }

    /// Sample road grades, rise over run as a fraction.
    pub fn grade(&self) -> &[f64] {
        &self.grade
    }

    /// Number of samples (at least 2).
    pub fn sample_count(&self) -> usize {
        self.time_s.len()
    }

    /// Time of the first sample, s.
    pub fn start_s(&self) -> f64 {
        self.time_s[0]
    }

    /// Time of the last sample, s.
    pub fn end_s(&self) -> f64 {
        self.time_s[self.time_s.len() - 1]
    }

    /// Duration from the first to the last sample, s.
    pub fn duration_s(&self) -> f64 {
        self.end_s() - self.start_s()
    }

    /// Index `i` of the segment `[t_i, t_{i+1})` that holds `t`, or `None`
    /// before the first and from the last sample on.
    fn segment(&self, t: f64) -> Option<usize> {
        // Number of samples at or before t.
        let after = self.time_s.partition_point(|&ti| ti <= t);
        self.segment_of(after)
    }

    /// The segment from the number of samples at or before the time.
    fn segment_of(&self, after: usize) -> Option<usize> {
        (after >= 1 && after < self.time_s.len()).then(|| after - 1)
    }

    /// [`segment`](Self::segment) from the cursor's position: a few steps
    /// either way, else a binary search; the cursor moves to `t`.
    fn segment_near(&self, t: f64, cursor: &mut CycleCursor) -> Option<usize> {
        /// Steps walked before falling back to the binary search.
        const WALK: usize = 4;
        let times = &self.time_s;
        let n = times.len();
        // The number of samples at or before t: `after` with
        // times[after - 1] <= t < times[after] (the ends open).
        let mut after = cursor.after.min(n);
        let mut walked = 0;
        loop {
            if after < n && times[after] <= t {
                after += 1;
            } else if after > 0 && times[after - 1] > t {
                after -= 1;
            } else {
                break;
            }
            walked += 1;
            if walked > WALK {
                after = times.partition_point(|&ti| ti <= t);
                break;
            }
        }
        cursor.after = after;
        self.segment_of(after)
    }

    fn interpolate(&self, values: &[f64], i: usize, t: f64) -> f64 {
        let (t0, t1) = (self.time_s[i], self.time_s[i + 1]);
        let (v0, v1) = (values[i], values[i + 1]);
        v0 + (v1 - v0) * (t - t0) / (t1 - t0)
    }

    /// Whether `t_s` is the last sample's time, to the rounding of a sum
    /// of sample periods (10⁻⁹ relative): a controller that looks one
    /// period ahead from its last sample computes `t + T`, which can land
    /// an ulp past the end of a cycle that ends at speed.
    fn at_end(&self, t_s: f64) -> bool {
        let end = self.end_s();
        t_s >= end && t_s - end <= END_ROUNDING * end.abs().max(1.0)
    }

    /// Target speed at time `t_s`, m/s, by linear interpolation between
    /// samples.
    ///
    /// Before the first sample the first speed holds (clamped); at the last
    /// sample (to 10⁻⁹ relative) it is the last speed, and after it 0 (the
    /// trace is over, the vehicle stands). A NaN time gives NaN.
    pub fn speed_at(&self, t_s: f64) -> f64 {
        if t_s.is_nan() {
            return f64::NAN;
        }
        self.speed_in(self.segment(t_s), t_s)
    }

    /// [`speed_at`](Self::speed_at), the same value bit for bit, searching
    /// from where `cursor` was left: amortised O(1) for times that advance
    /// by about a sample or less per call (a controller following the
    /// cycle), a binary search otherwise.
    ///
    /// ```
    /// use bondcell_cycles::{CycleCursor, StandardCycle};
    /// let udds = StandardCycle::Udds.load();
    /// let mut cursor = CycleCursor::default();
    /// for k in 0..13_690 {
    ///     let t = k as f64 * 0.1;
    ///     assert_eq!(udds.speed_at_cursor(t, &mut cursor), udds.speed_at(t));
    /// }
    /// ```
    pub fn speed_at_cursor(&self, t_s: f64, cursor: &mut CycleCursor) -> f64 {
        if t_s.is_nan() {
            return f64::NAN;
        }
        self.speed_in(self.segment_near(t_s, cursor), t_s)
    }

    fn speed_in(&self, segment: Option<usize>, t_s: f64) -> f64 {
        match segment {
            Some(i) => self.interpolate(&self.speed_mps, i, t_s),
            None if t_s < self.start_s() => self.speed_mps[0],
            None if self.at_end(t_s) => self.speed_mps[self.speed_mps.len() - 1],
            None => 0.0,
        }
    }

    /// Road grade at time `t_s` (fraction), by linear interpolation, held at
    /// the first and last samples outside the cycle. A NaN time gives NaN.
    pub fn grade_at(&self, t_s: f64) -> f64 {
        if t_s.is_nan() {
            return f64::NAN;
        }
        self.grade_in(self.segment(t_s), t_s)
    }

    /// [`grade_at`](Self::grade_at) searching from `cursor`, as
    /// [`speed_at_cursor`](Self::speed_at_cursor).
    pub fn grade_at_cursor(&self, t_s: f64, cursor: &mut CycleCursor) -> f64 {
        if t_s.is_nan() {
            return f64::NAN;
        }
        self.grade_in(self.segment_near(t_s, cursor), t_s)
    }

    fn grade_in(&self, segment: Option<usize>, t_s: f64) -> f64 {
        match segment {
            Some(i) => self.interpolate(&self.grade, i, t_s),
            None if t_s < self.start_s() => self.grade[0],
            None => self.grade[self.grade.len() - 1],
        }
    }

    /// Acceleration of the piecewise-linear trace at time `t_s`, m/s².
    ///
    /// Inside a segment it is the segment's slope; at a sample time the
    /// slope of the segment that starts there (right-continuous). Outside
    /// `[start_s, end_s)` it is 0. A NaN time gives NaN.
    pub fn acceleration_at(&self, t_s: f64) -> f64 {
        if t_s.is_nan() {
            return f64::NAN;
        }
        match self.segment(t_s) {
            Some(i) => {
                (self.speed_mps[i + 1] - self.speed_mps[i]) / (self.time_s[i + 1] - self.time_s[i])
            }
            None => 0.0,
        }
    }

    /// Trapezoidal integral of `f(sample index)` over time.
    fn integrate(&self, f: impl Fn(usize) -> f64) -> f64 {
        (0..self.time_s.len() - 1)
            .map(|i| 0.5 * (self.time_s[i + 1] - self.time_s[i]) * (f(i) + f(i + 1)))
            .sum()
    }

    /// Distance driven, m: the trapezoidal integral of the speed samples
    /// (exact for the piecewise-linear trace).
    pub fn distance_m(&self) -> f64 {
        self.integrate(|i| self.speed_mps[i])
    }

    /// Highest sample speed, m/s.
    pub fn max_speed_mps(&self) -> f64 {
        self.speed_mps.iter().copied().fold(0.0, f64::max)
    }

    /// Average speed over the whole duration (idle included), m/s:
    /// [`distance_m`](Self::distance_m) / [`duration_s`](Self::duration_s).
    pub fn avg_speed_mps(&self) -> f64 {
        self.distance_m() / self.duration_s()
    }

    /// Time spent standing, s: the trapezoidal integral over time of the
    /// indicator "sample speed < [`IDLE_SPEED_MPS`]".
    ///
    /// Each sample thus carries half of each interval beside it: an interval
    /// between two idle samples counts fully, an interval between an idle and
    /// a moving sample counts half. For a 1 Hz trace this is the number of
    /// idle samples minus ½ for an idle first and ½ for an idle last sample.
    /// The definition is additive under [`concat`](Self::concat), works for
    /// uneven sampling, and matches how [`distance_m`](Self::distance_m)
    /// weights the samples.
    pub fn idle_time_s(&self) -> f64 {
        let idle = |i: usize| f64::from(u8::from(self.speed_mps[i] < IDLE_SPEED_MPS));
        self.integrate(idle)
    }

    /// Share of the duration spent standing (0..=1):
    /// [`idle_time_s`](Self::idle_time_s) / [`duration_s`](Self::duration_s).
    pub fn idle_fraction(&self) -> f64 {
        self.idle_time_s() / self.duration_s()
    }

    /// Summary statistics in the units cycles are usually quoted in.
    pub fn stats(&self) -> CycleStats {
        CycleStats {
            name: self.name.clone(),
            duration_s: self.duration_s(),
            distance_km: self.distance_m() / 1000.0,
            max_speed_kmh: mps_to_kmh(self.max_speed_mps()),
            avg_speed_kmh: mps_to_kmh(self.avg_speed_mps()),
            idle_fraction: self.idle_fraction(),
        }
    }

    /// Join cycles end to end.
    ///
    /// The end sample of each part must equal the start sample of the next
    /// (speed and grade within [`ENDPOINT_TOLERANCE`]); that shared sample
    /// appears once in the result, and each part's time axis is shifted so
    /// it starts where the previous one ended. The result starts at the
    /// first part's start time and is named after the parts, joined by
    /// `" + "`; rename it with [`with_name`](Self::with_name).
    ///
    /// ```
    /// use bondcell_cycles::DriveCycle;
    /// let up = DriveCycle::uniform("up", 1.0, vec![0.0, 2.0])?;
    /// let down = DriveCycle::uniform("down", 1.0, vec![2.0, 0.0])?;
    /// let both = DriveCycle::concat(&[up, down])?;
    /// assert_eq!(both.time_s(), &[0.0, 1.0, 2.0]);
    /// assert_eq!(both.speed_mps(), &[0.0, 2.0, 0.0]);
    /// # Ok::<(), bondcell_cycles::CycleError>(())
    /// ```
    ///
    /// # Errors
    /// [`CycleError::NothingToConcat`] for an empty list,
    /// [`CycleError::EndpointMismatch`] where two parts do not meet.
    pub fn concat<C: Borrow<DriveCycle>>(parts: &[C]) -> Result<DriveCycle, CycleError> {
        let first = parts.first().ok_or(CycleError::NothingToConcat)?.borrow();
        let mut name = first.name.clone();
        let mut time_s = first.time_s.clone();
        let mut speed_mps = first.speed_mps.clone();
        let mut grade = first.grade.clone();
        for (part, next) in parts.iter().enumerate().skip(1) {
            let next = next.borrow();
            let (end_v, end_g) = (speed_mps[speed_mps.len() - 1], grade[grade.len() - 1]);
            let (start_v, start_g) = (next.speed_mps[0], next.grade[0]);
            if (end_v - start_v).abs() > ENDPOINT_TOLERANCE
                || (end_g - start_g).abs() > ENDPOINT_TOLERANCE
            {
                return Err(CycleError::EndpointMismatch {
                    part,
                    name: next.name.clone(),
                    end_speed_mps: end_v,
                    start_speed_mps: start_v,
                    end_grade: end_g,
                    start_grade: start_g,
                });
            }
            let shift = time_s[time_s.len() - 1] - next.start_s();
            time_s.extend(next.time_s[1..].iter().map(|t| t + shift));
            speed_mps.extend_from_slice(&next.speed_mps[1..]);
            grade.extend_from_slice(&next.grade[1..]);
            name.push_str(" + ");
            name.push_str(&next.name);
        }
        // Re-check: shifting by a float could in principle merge two times.
        DriveCycle::new(name, time_s, speed_mps, grade)
    }

    /// The part of the cycle between `start_s` and `end_s` (both inclusive),
    /// with its time axis moved to start at 0 s.
    ///
    /// Samples strictly inside the window are kept as they are; the two
    /// boundary samples are interpolated (and so are exact copies when the
    /// boundaries fall on sample times). The name stays the same.
    ///
    /// # Errors
    /// [`CycleError::InvalidWindow`] unless
    /// `start_s() <= start_s < end_s <= end_s()`.
    pub fn slice(&self, start_s: f64, end_s: f64) -> Result<DriveCycle, CycleError> {
        let valid = start_s.is_finite()
            && end_s.is_finite()
            && start_s < end_s
            && start_s >= self.start_s()
            && end_s <= self.end_s();
        if !valid {
            return Err(CycleError::InvalidWindow {
                start_s,
                end_s,
                first_s: self.start_s(),
                last_s: self.end_s(),
            });
        }
        let inside = self
            .time_s
            .iter()
            .enumerate()
            .filter(|&(_, &t)| t > start_s && t < end_s)
            .map(|(i, _)| i);
        let mut time_s = vec![0.0];
        let mut speed_mps = vec![self.speed_at(start_s)];
        let mut grade = vec![self.grade_at(start_s)];
        for i in inside {
            time_s.push(self.time_s[i] - start_s);
            speed_mps.push(self.speed_mps[i]);
            grade.push(self.grade[i]);
        }
        time_s.push(end_s - start_s);
        speed_mps.push(self.speed_at(end_s));
        grade.push(self.grade_at(end_s));
        DriveCycle::new(self.name.clone(), time_s, speed_mps, grade)
    }

    /// The cycle sampled every `dt_s` seconds from its first sample, by
    /// linear interpolation of speed and grade.
    ///
    /// The last sample is always the original end: when the duration is not
    /// a whole number of steps (within 10⁻⁹ of a step), a final, shorter
    /// interval is added, so duration and end speed are preserved. Distance
    /// is preserved exactly only when the new grid contains every original
    /// sample time (e.g. 1 Hz → 10 Hz).
    ///
    /// # Errors
    /// [`CycleError::InvalidStep`] unless `dt_s` is positive and finite;
    /// [`CycleError::TooManySamples`] beyond [`MAX_SAMPLES`].
    pub fn resample(&self, dt_s: f64) -> Result<DriveCycle, CycleError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(CycleError::InvalidStep { dt_s });
        }
        let (start, end) = (self.start_s(), self.end_s());
        let steps = self.duration_s() / dt_s;
        // Tolerate steps = 2.9999999999 from rounding as 3 whole steps.
        let whole = (steps + 1e-9).floor();
        // Not NaN: the step and the duration are finite and positive.
        if whole + 2.0 > MAX_SAMPLES as f64 {
            return Err(CycleError::TooManySamples {
                count: whole + 2.0,
                limit: MAX_SAMPLES,
            });
        }
        let whole = whole as usize;
        let mut time_s: Vec<f64> = (0..=whole).map(|k| start + k as f64 * dt_s).collect();
        let last = time_s.len() - 1;
        if (time_s[last] - end).abs() <= 1e-9 * dt_s || time_s[last] >= end {
            time_s[last] = end;
        } else {
            time_s.push(end);
        }
        let speed_mps = time_s.iter().map(|&t| self.speed_at(t)).collect();
        let grade = time_s.iter().map(|&t| self.grade_at(t)).collect();
        DriveCycle::new(self.name.clone(), time_s, speed_mps, grade)
    }
}

/// Summary of a cycle in the units cycles are quoted in
/// (from [`DriveCycle::stats`]).
#[derive(Debug, Clone, PartialEq)]
pub struct CycleStats {
    /// Cycle name.
    pub name: String,
    /// Duration, s.
    pub duration_s: f64,
    /// Distance (trapezoidal integral of the samples), km.
    pub distance_km: f64,
    /// Highest sample speed, km/h.
    pub max_speed_kmh: f64,
    /// Distance over duration, idle included, km/h.
    pub avg_speed_kmh: f64,
    /// Share of the duration standing (see
    /// [`DriveCycle::idle_time_s`] for the definition), 0..=1.
    pub idle_fraction: f64,
}

impl fmt::Display for CycleStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: {} s, {:.4} km, max {:.2} km/h, avg {:.2} km/h, idle {:.2} %",
            self.name,
            self.duration_s,
            self.distance_km,
            self.max_speed_kmh,
            self.avg_speed_kmh,
            100.0 * self.idle_fraction
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_look_ahead_an_ulp_past_the_end_reads_the_last_speed() {
        // A window that ends at 12 m/s (times as a file writes them),
        // looked at one 0.1 s period ahead from its last sample but one:
        // 0.2 + 0.1 rounds past 0.3.
        let time_s = vec![0.0, 0.1, 0.2, 0.3];
        let c = DriveCycle::new("window", time_s, vec![12.0; 4], vec![0.0; 4]).unwrap();
        let t = 0.2 + 0.1;
        assert!(t > c.end_s(), "the sum rounds past the end: {t}");
        assert_eq!(c.speed_at(t), 12.0);
        assert_eq!(c.speed_at_cursor(t, &mut CycleCursor::default()), 12.0);
        // A sample period past the end the trace is over.
        assert_eq!(c.speed_at(c.end_s() + 1e-3), 0.0);
    }

    #[test]
    fn cursor_look_ups_are_the_binary_searches_bit_for_bit() {
        // Uneven samples, looked up forwards, backwards, by jumps, at the
        // sample times themselves and outside the cycle.
        let time_s: Vec<f64> = (0..60)
            .map(|k| f64::from(k) * 0.7 + f64::from(k % 3) * 0.1)
            .collect();
        let speed_mps: Vec<f64> = (0..60).map(|k| f64::from((k * 7) % 11)).collect();
        let grade: Vec<f64> = (0..60).map(|k| f64::from(k % 5) * 0.01 - 0.02).collect();
        let c = DriveCycle::new("test", time_s.clone(), speed_mps, grade).unwrap();
        let mut times: Vec<f64> = (-20..500).map(|k| f64::from(k) * 0.093).collect();
        times.extend(times.clone().iter().rev());
        times.extend([41.0, 0.5, 1e9, -1e9, f64::INFINITY, f64::NEG_INFINITY, 3.0]);
        times.extend(&time_s);
        times.extend(time_s.iter().rev());
        let mut cursor = CycleCursor::default();
        let mut other = CycleCursor::default();
        for &t in &times {
            let (a, b) = (c.speed_at_cursor(t, &mut cursor), c.speed_at(t));
            assert_eq!(a.to_bits(), b.to_bits(), "speed at {t}");
            let (a, b) = (c.grade_at_cursor(t, &mut other), c.grade_at(t));
            assert_eq!(a.to_bits(), b.to_bits(), "grade at {t}");
        }
        assert!(c.speed_at_cursor(f64::NAN, &mut cursor).is_nan());
        assert!(c.grade_at_cursor(f64::NAN, &mut cursor).is_nan());
        // A cursor from a longer cycle still gives the right answer.
        let mut far = CycleCursor { after: 10_000 };
        assert_eq!(c.speed_at_cursor(2.0, &mut far), c.speed_at(2.0));
    }
}
