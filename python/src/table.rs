//! A run's recorded columns handed to Python: the names as in the CLI's
//! CSV and one buffer of float64, column after column, that numpy views
//! without copying (`numpy.frombuffer`).

use bondcell_sim::{clean_time, Trace};

/// Columns of a run: names, and the values column-major.
#[derive(Clone, Debug, Default)]
pub struct Columns {
    /// Names, `t` first.
    pub names: Vec<String>,
    /// Rows per column.
    pub rows: usize,
    /// `names.len() × rows` values, column after column, native-endian.
    pub bytes: Vec<u8>,
}

impl Columns {
    /// From a header and rows of equal length (as `columns()` of a vehicle
    /// or cell run gives them).
    pub fn from_rows(names: Vec<String>, rows: &[Vec<f64>]) -> Columns {
        let mut bytes = Vec::with_capacity(names.len() * rows.len() * 8);
        for j in 0..names.len() {
            for r in rows {
                let v = r.get(j).copied().unwrap_or(f64::NAN);
                bytes.extend_from_slice(&v.to_ne_bytes());
            }
        }
        Columns {
            names,
            rows: rows.len(),
            bytes,
        }
    }

    /// From a simulation trace: `t` as the CSV writes it (times on the
    /// output grid as the decimal they stand for), then every column.
    pub fn from_trace(trace: &Trace) -> Columns {
        let rows = trace.time.len();
        let mut names = Vec::with_capacity(trace.names.len() + 1);
        names.push("t".to_string());
        names.extend(trace.names.iter().cloned());
        let mut bytes = Vec::with_capacity(names.len() * rows * 8);
        for t in &trace.time {
            bytes.extend_from_slice(&clean_time(*t).to_ne_bytes());
        }
        for j in 0..trace.names.len() {
            for r in &trace.rows {
                bytes.extend_from_slice(&r[j].to_ne_bytes());
            }
        }
        Columns { names, rows, bytes }
    }
}
