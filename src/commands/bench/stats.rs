//! Medians and spreads of timings taken in turns.

use serde_json::{json, Value};

/// Times of one thing over the rounds (ms).
#[derive(Clone, Debug, Default)]
pub struct Timings(pub Vec<f64>);

impl Timings {
    fn sorted(&self) -> Vec<f64> {
        let mut t = self.0.clone();
        t.sort_by(f64::total_cmp);
        t
    }

    /// The median (NaN when empty).
    pub fn median(&self) -> f64 {
        let t = self.sorted();
        match t.len() {
            0 => f64::NAN,
            n if n % 2 == 1 => t[n / 2],
            n => 0.5 * (t[n / 2 - 1] + t[n / 2]),
        }
    }

    /// Smallest and largest.
    pub fn range(&self) -> (f64, f64) {
        let t = self.sorted();
        (
            t.first().copied().unwrap_or(f64::NAN),
            t.last().copied().unwrap_or(f64::NAN),
        )
    }

    /// Per-round ratios `self / other` (the rounds pair up: both were
    /// measured in the same turn, so a loaded moment affects both).
    pub fn ratio_to(&self, other: &Timings) -> Timings {
        Timings(self.0.iter().zip(&other.0).map(|(a, b)| a / b).collect())
    }

    /// "median (min–max)" with `digits` decimals.
    pub fn text(&self, digits: usize) -> String {
        let (lo, hi) = self.range();
        format!("{:.d$} ({:.d$}–{:.d$})", self.median(), lo, hi, d = digits)
    }

    /// `{median, min, max, rounds}`.
    pub fn json(&self) -> Value {
        let (lo, hi) = self.range();
        json!({
            "median": finite(self.median()),
            "min": finite(lo),
            "max": finite(hi),
            "rounds": self.0.len(),
        })
    }
}

/// JSON has no NaN: null instead.
pub fn finite(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

#[cfg(test)]
mod tests {
    use super::Timings;

    #[test]
    fn median_of_odd_and_even_counts_and_paired_ratios() {
        let a = Timings(vec![3.0, 1.0, 2.0]);
        assert_eq!(a.median(), 2.0);
        assert_eq!(Timings(vec![4.0, 1.0, 2.0, 3.0]).median(), 2.5);
        assert_eq!(a.range(), (1.0, 3.0));
        let r = a.ratio_to(&Timings(vec![1.5, 2.0, 1.0]));
        assert_eq!(r.0, vec![2.0, 0.5, 2.0]);
        assert!(Timings::default().median().is_nan());
    }
}
