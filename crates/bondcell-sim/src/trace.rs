//! Recorded results, and their CSV form.

use std::io::Write;
use std::path::Path;

use crate::error::SimError;

/// Results sampled in time: a `t` column and one column per variable.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Column names after `t`.
    pub names: Vec<String>,
    /// Sample times (s).
    pub time: Vec<f64>,
    /// `rows[k]` holds the values at `time[k]`, in `names` order.
    pub rows: Vec<Vec<f64>>,
}

impl Trace {
    /// An empty trace with these columns.
    pub fn new(names: Vec<String>) -> Trace {
        Trace {
            names,
            time: Vec::new(),
            rows: Vec::new(),
        }
    }

    pub(crate) fn push(&mut self, t: f64, x: &[f64], y: &[f64], u: &[f64]) {
        self.time.push(t);
        let mut row = Vec::with_capacity(x.len() + y.len() + u.len());
        row.extend_from_slice(x);
        row.extend_from_slice(y);
        row.extend_from_slice(u);
        self.rows.push(row);
    }

    /// The values of one column over time.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        self.column_index(name).map(|i| self.column_at(i))
    }

    /// Index of a named column in [`Trace::names`] (and in each row), for
    /// [`Trace::column_at`]: resolved once, not per sample.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The values of column `i` (an index into [`Trace::names`]) over
    /// time (up to the first row too short to hold it: none in a run's
    /// trace).
    pub fn column_at(&self, i: usize) -> Vec<f64> {
        self.rows.iter().map_while(|r| r.get(i).copied()).collect()
    }

    /// The trace as CSV: a header row `t,<names>`, SI units, one row per
    /// sample, numbers written to round-trip exactly; times on an output
    /// grid `k·Δt` written as the decimal they stand for (`0.3`, not
    /// `0.30000000000000004`; see [`clean_time`]).
    pub fn to_csv(&self) -> String {
        let mut s = String::with_capacity(self.rows.len() * (self.names.len() + 1) * 12);
        s.push('t');
        for n in &self.names {
            s.push(',');
            s.push_str(n);
        }
        s.push('\n');
        for (t, row) in self.time.iter().zip(&self.rows) {
            s.push_str(&format!("{}", clean_time(*t)));
            for v in row {
                s.push(',');
                s.push_str(&format!("{v}"));
            }
            s.push('\n');
        }
        s
    }

    /// Write the CSV to `path` through a temporary file renamed into place,
    /// so that a failed run never leaves half a file.
    pub fn write_csv(&self, path: &Path) -> Result<(), SimError> {
        write_atomically(path, self.to_csv().as_bytes())
    }
}

/// The shortest decimal of at most 12 significant digits within 8 units
/// in the last place of `t`, or `t` itself: `k·Δt` computed in binary
/// (`3 × 0.1 = 0.30000000000000004`) is printed as the time it stands for,
/// while an event time (`0.8877179702756951`) keeps every digit.
pub fn clean_time(t: f64) -> f64 {
    if !t.is_finite() || t == 0.0 {
        return t;
    }
    let rounded: f64 = match format!("{t:.11e}").parse() {
        Ok(r) => r,
        Err(_) => return t,
    };
    let ulp = f64::from_bits(t.abs().to_bits() + 1) - t.abs();
    if (rounded - t).abs() <= 8.0 * ulp {
        rounded
    } else {
        t
    }
}

/// Write `bytes` to `path` via a sibling temporary file and a rename.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), SimError> {
    let io = |e: std::io::Error| SimError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    };
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

#[cfg(test)]
mod tests {
    use super::clean_time;

    #[test]
    fn grid_times_print_as_the_decimals_they_stand_for() {
        assert_eq!(format!("{}", clean_time(3.0 * 0.1)), "0.3");
        for (k, dt, want) in [
            (9, 0.002, "0.018"),
            (283, 0.001, "0.283"),
            (7, 0.1, "0.7"),
            (35, 0.01, "0.35"),
            (1_000_001, 1e-3, "1000.001"),
        ] {
            let t = k as f64 * dt;
            assert_eq!(format!("{}", clean_time(t)), want, "{k} × {dt} = {t}");
        }
        // Not on a short decimal: every digit stays.
        for t in [
            0.8877179702756951,
            1.0 / 3.0,
            std::f64::consts::PI,
            1e-300,
            -2.5,
        ] {
            assert_eq!(clean_time(t), t);
        }
        assert_eq!(clean_time(0.0), 0.0);
    }
}
