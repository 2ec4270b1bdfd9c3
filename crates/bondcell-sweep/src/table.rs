//! A sweep's table: a row per run, the parameters beside the results, a
//! failed run a row with its error. Written as CSV and as Parquet.
//!
//! Every cell is kept as its CSV text (a number in its shortest form that
//! reads back to the same bits, `1e-7`, `1300.0`); a column's type is read
//! from its texts (all booleans, all integers, all numbers, else text).
//! So a table read back from its CSV is the table written, cell for cell
//! and type for type, which is what lets a sweep resume from its CSV.

use std::sync::Arc;

use crate::spec::ParamValue;

/// The column of run ids.
pub const RUN_ID: &str = "run_id";
/// The column of cycles (vehicle and cell sweeps).
pub const CYCLE: &str = "cycle";
/// The column of errors: empty where the run gave its summary.
pub const ERROR: &str = "error";

/// Why a table cannot be read or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TableError {
    /// The file cannot be read or written.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
    /// The CSV is not a sweep's table.
    #[error("{path}: not a sweep table: {reason}")]
    NotATable {
        /// The file.
        path: String,
        /// What is wrong.
        reason: String,
    },
}

/// A cell, typed: what the Parquet file and a data frame hold.
#[derive(Clone, Debug, PartialEq)]
pub enum Cell {
    /// No value.
    Null,
    /// A boolean.
    Bool(bool),
    /// A whole number.
    Int(i64),
    /// A number.
    Float(f64),
    /// A text.
    Text(String),
}

/// The type of a column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Booleans.
    Bool,
    /// Whole numbers (64 bits).
    Int,
    /// Numbers (f64).
    Float,
    /// Texts.
    Text,
}

/// A table: named columns, rows of cells as CSV text (`None`: empty).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows, each a cell per column.
    pub rows: Vec<Vec<Option<String>>>,
}

/// The CSV text of a JSON figure: integers as written, other numbers in
/// the shortest form that reads back to the same bits.
pub fn json_text(v: &serde_json::Value) -> Option<String> {
    use serde_json::Value as J;
    match v {
        J::Null => None,
        J::Bool(b) => Some(b.to_string()),
        J::Number(n) if n.is_i64() || n.is_u64() => Some(n.to_string()),
        J::Number(n) => n.as_f64().map(float_text),
        J::String(s) => (!s.is_empty()).then(|| s.clone()),
        J::Array(_) | J::Object(_) => Some(v.to_string()),
    }
}

/// The CSV text of a parameter value.
pub fn param_text(v: &ParamValue) -> Option<String> {
    match v {
        ParamValue::Number(x) => Some(float_text(*x)),
        ParamValue::Text(s) => Some(s.clone()),
    }
}

/// `Debug` of an `f64`: shortest round trip, an exponent for the very
/// large and small (Display would write 1e300 as 301 digits).
fn float_text(x: f64) -> String {
    format!("{x:?}")
}

/// A cell's text read as `kind` (of its column: it reads).
fn typed(text: Option<&str>, kind: Kind) -> Cell {
    let Some(text) = text else {
        return Cell::Null;
    };
    match kind {
        Kind::Bool => Cell::Bool(text == "true"),
        Kind::Int => text.parse().map_or(Cell::Null, Cell::Int),
        Kind::Float => text.parse().map_or(Cell::Null, Cell::Float),
        Kind::Text => Cell::Text(text.to_string()),
    }
}

fn is_bool(s: &str) -> bool {
    s == "true" || s == "false"
}

fn is_int(s: &str) -> bool {
    s.parse::<i64>().is_ok()
}

fn is_float(s: &str) -> bool {
    // Words that Rust reads as numbers ("inf", "NaN") stay texts: the
    // summaries write non-finite figures as null.
    s.parse::<f64>().is_ok_and(f64::is_finite)
}

impl Table {
    /// The index of a column.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The type of column `j`, from its texts: the narrowest of boolean,
    /// integer, number, text that holds every non-empty cell (text when
    /// all are empty).
    pub fn kind(&self, j: usize) -> Kind {
        let texts: Vec<&str> = self
            .rows
            .iter()
            .filter_map(|r| r.get(j).and_then(|c| c.as_deref()))
            .collect();
        let every = |f: fn(&str) -> bool| texts.iter().all(|s| f(s));
        if texts.is_empty() {
            Kind::Text
        } else if every(is_bool) {
            Kind::Bool
        } else if every(is_int) {
            Kind::Int
        } else if every(is_float) {
            Kind::Float
        } else {
            Kind::Text
        }
    }

    /// The cell at row `i`, column `j`, in its column's type.
    pub fn cell(&self, i: usize, j: usize) -> Cell {
        typed(self.text(i, j), self.kind(j))
    }

    /// The text of the cell at row `i`, column `j`.
    pub fn text(&self, i: usize, j: usize) -> Option<&str> {
        self.rows
            .get(i)
            .and_then(|r| r.get(j))
            .and_then(|c| c.as_deref())
    }

    /// The table as CSV: a header, then a row per run; a cell holding a
    /// comma, a quote or a line break is quoted.
    pub fn to_csv(&self) -> Vec<u8> {
        let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
        // Writing to memory fails only on out of memory: nothing to say.
        let _ = w.write_record(&self.columns);
        for row in &self.rows {
            let _ = w.write_record(row.iter().map(|c| c.as_deref().unwrap_or("")));
        }
        w.into_inner().unwrap_or_default()
    }

    /// Read a table's CSV (named `path` in messages).
    pub fn from_csv(path: &str, bytes: &[u8]) -> Result<Table, TableError> {
        let bad = |reason: String| TableError::NotATable {
            path: path.to_string(),
            reason,
        };
        let mut r = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_reader(bytes);
        let columns: Vec<String> = r
            .headers()
            .map_err(|e| bad(e.to_string()))?
            .iter()
            .map(String::from)
            .collect();
        for needed in [RUN_ID, ERROR] {
            if !columns.iter().any(|c| c == needed) {
                return Err(bad(format!("no `{needed}` column")));
            }
        }
        let mut rows = Vec::new();
        for record in r.records() {
            let record = record.map_err(|e| bad(e.to_string()))?;
            rows.push(
                record
                    .iter()
                    .map(|c| (!c.is_empty()).then(|| c.to_string()))
                    .collect(),
            );
        }
        Ok(Table { columns, rows })
    }

    /// The table as a Parquet file: one row group, each column optional
    /// and of its [`kind`](Self::kind), uncompressed.
    pub fn to_parquet(&self) -> Result<Vec<u8>, String> {
        parquet_file(self).map_err(|e| e.to_string())
    }
}

/// Write `table` as Parquet into memory.
fn parquet_file(table: &Table) -> parquet::errors::Result<Vec<u8>> {
    use parquet::basic::{LogicalType, Repetition, Type as Physical};
    use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
    use parquet::file::properties::WriterProperties;
    use parquet::file::writer::SerializedFileWriter;
    use parquet::schema::types::Type;

    let kinds: Vec<Kind> = (0..table.columns.len()).map(|j| table.kind(j)).collect();
    let mut fields = Vec::with_capacity(kinds.len());
    for (name, kind) in table.columns.iter().zip(&kinds) {
        let (physical, logical) = match kind {
            Kind::Bool => (Physical::BOOLEAN, None),
            Kind::Int => (Physical::INT64, None),
            Kind::Float => (Physical::DOUBLE, None),
            Kind::Text => (Physical::BYTE_ARRAY, Some(LogicalType::String)),
        };
        fields.push(Arc::new(
            Type::primitive_type_builder(name, physical)
                .with_repetition(Repetition::OPTIONAL)
                .with_logical_type(logical)
                .build()?,
        ));
    }
    let schema = Arc::new(
        Type::group_type_builder("sweep")
            .with_fields(fields)
            .build()?,
    );
    let props = Arc::new(WriterProperties::builder().build());
    let mut writer = SerializedFileWriter::new(Vec::new(), schema, props)?;
    let mut group = writer.next_row_group()?;
    let mut j = 0;
    while let Some(mut column) = group.next_column()? {
        let cells: Vec<Cell> = (0..table.rows.len())
            .map(|i| typed(table.text(i, j), kinds[j]))
            .collect();
        // Definition level 1 where there is a value, 0 where null.
        let levels: Vec<i16> = cells.iter().map(|c| i16::from(*c != Cell::Null)).collect();
        match kinds[j] {
            Kind::Bool => {
                let v: Vec<bool> = cells
                    .iter()
                    .filter_map(|c| match c {
                        Cell::Bool(b) => Some(*b),
                        _ => None,
                    })
                    .collect();
                column
                    .typed::<BoolType>()
                    .write_batch(&v, Some(&levels), None)?;
            }
            Kind::Int => {
                let v: Vec<i64> = cells
                    .iter()
                    .filter_map(|c| match c {
                        Cell::Int(x) => Some(*x),
                        _ => None,
                    })
                    .collect();
                column
                    .typed::<Int64Type>()
                    .write_batch(&v, Some(&levels), None)?;
            }
            Kind::Float => {
                let v: Vec<f64> = cells
                    .iter()
                    .filter_map(|c| match c {
                        Cell::Float(x) => Some(*x),
                        _ => None,
                    })
                    .collect();
                column
                    .typed::<DoubleType>()
                    .write_batch(&v, Some(&levels), None)?;
            }
            Kind::Text => {
                let v: Vec<ByteArray> = cells
                    .iter()
                    .filter_map(|c| match c {
                        Cell::Text(s) => Some(ByteArray::from(s.as_str())),
                        _ => None,
                    })
                    .collect();
                column
                    .typed::<ByteArrayType>()
                    .write_batch(&v, Some(&levels), None)?;
            }
        }
        column.close()?;
        j += 1;
    }
    group.close()?;
    writer.into_inner()
}
