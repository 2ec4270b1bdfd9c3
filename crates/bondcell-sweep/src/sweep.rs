//! Running a sweep: its runs on threads, each result a row, the table
//! written as the runs end (so that a sweep stopped half way keeps what
//! it did) and again at the end, CSV and Parquet, each file replaced
//! whole. A sweep whose CSV exists already runs only the runs it lacks.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::expand::{expand, Run};
use crate::spec::SweepSpec;
use crate::table::{self, Table, TableError, CYCLE, ERROR, RUN_ID};
use crate::{run_many_with, JobError, Summary};

/// A row as cells by column name.
pub type Row = HashMap<String, Option<String>>;

/// Where a sweep writes, and how it runs.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// Threads (one per core when `None`).
    pub threads: Option<usize>,
    /// The CSV table: read first to skip the runs it holds, written as
    /// runs end and at the end. No file, and no resuming, when `None`.
    pub csv: Option<PathBuf>,
    /// The Parquet table, written at the end.
    pub parquet: Option<PathBuf>,
    /// The least time between two writes of the CSV while the sweep runs.
    pub checkpoint: Duration,
    /// Run again the runs whose row in the CSV holds an error (after a
    /// model or data file was mended: a run is named by its files' paths,
    /// not their contents).
    pub retry_failed: bool,
}

impl Default for SweepOptions {
    fn default() -> SweepOptions {
        SweepOptions {
            threads: None,
            csv: None,
            parquet: None,
            checkpoint: Duration::from_secs(2),
            retry_failed: false,
        }
    }
}

/// How far a sweep is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Progress {
    /// Runs done in this call.
    pub done: usize,
    /// Runs this call has to do (those not in the table already).
    pub total: usize,
    /// Runs that failed, of those done.
    pub failed: usize,
}

/// A sweep done.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepReport {
    /// The table, a row per run (and any rows of the earlier table that
    /// the spec no longer makes, after them).
    pub table: Table,
    /// Runs of the spec (each distinct job once).
    pub runs: usize,
    /// Runs done by this call.
    pub ran: usize,
    /// Runs skipped: in the table already.
    pub skipped: usize,
    /// Runs of this call that failed.
    pub failed: usize,
    /// Figures of `keep` that no summary of the table has (misspelt?).
    pub missing_figures: Vec<String>,
}

/// The cells of a run's result: its kept figures (every one when `keep`
/// is `None`) or its error.
pub fn result_row(result: &Result<Summary, JobError>, keep: Option<&[String]>) -> Row {
    let mut row = Row::new();
    match result {
        Ok(summary) => {
            let figures = summary.figures();
            match keep {
                Some(keep) => {
                    for k in keep {
                        let v = figures.iter().find(|(p, _)| p == k);
                        row.insert(k.clone(), v.and_then(|(_, v)| table::json_text(v)));
                    }
                }
                None => {
                    for (p, v) in &figures {
                        row.insert(p.clone(), table::json_text(v));
                    }
                }
            }
            row.insert(ERROR.to_string(), None);
        }
        Err(e) => {
            row.insert(ERROR.to_string(), Some(e.to_string()));
        }
    }
    row
}

/// The parameter columns of a spec, in the order it names them.
fn param_columns(spec: &SweepSpec) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let names = spec
        .grid
        .iter()
        .map(|(k, _)| k)
        .chain(spec.list.iter().flat_map(|e| e.iter().map(|(k, _)| k)))
        .chain(
            spec.lhs
                .iter()
                .flat_map(|l| l.ranges.iter().map(|(k, _, _)| k)),
        );
    for n in names {
        if !out.contains(n) {
            out.push(n.clone());
        }
    }
    out
}

/// The table of `runs` with the results in `done` (by run id), then the
/// `foreign` rows (of an earlier table, runs this spec does not make).
/// Its columns: run id, the parameters, the cycle, the kept figures (in
/// the order of `keep`) or every figure (sorted by name), the error. The
/// same runs and results give the same table, whatever the order they
/// were done in.
pub fn assemble(
    spec: &SweepSpec,
    runs: &[Run],
    done: &HashMap<String, Row>,
    foreign: &[Row],
) -> Table {
    let params = param_columns(spec);
    let with_cycle = !spec.cycles.is_empty();
    let mut rows: Vec<Row> = Vec::new();
    for run in runs {
        let Some(result) = done.get(&run.id) else {
            continue;
        };
        let mut row = result.clone();
        row.insert(RUN_ID.to_string(), Some(run.id.clone()));
        for (k, v) in &run.params {
            row.insert(k.clone(), table::param_text(v));
        }
        if let Some(c) = &run.cycle {
            row.insert(CYCLE.to_string(), Some(c.clone()));
        }
        rows.push(row);
    }
    rows.extend(foreign.iter().cloned());
    let reserved: HashSet<&str> = params
        .iter()
        .map(String::as_str)
        .chain([RUN_ID, CYCLE, ERROR])
        .collect();
    let keep = spec.keep.clone().unwrap_or_default();
    let mut others: Vec<String> = rows
        .iter()
        .flat_map(|r| r.keys())
        .filter(|k| !reserved.contains(k.as_str()) && !keep.contains(k))
        .cloned()
        .collect::<HashSet<_>>()
        .into_iter()
        .collect();
    others.sort();
    let mut columns = vec![RUN_ID.to_string()];
    columns.extend(params);
    if with_cycle || rows.iter().any(|r| r.contains_key(CYCLE)) {
        columns.push(CYCLE.to_string());
    }
    columns.extend(keep);
    columns.extend(others);
    columns.push(ERROR.to_string());
    let rows = rows
        .iter()
        .map(|r| {
            columns
                .iter()
                .map(|c| r.get(c).cloned().flatten())
                .collect()
        })
        .collect();
    Table { columns, rows }
}

/// Read the CSV of an earlier run of the sweep, if there is one.
fn earlier(path: Option<&Path>) -> Result<Option<Table>, TableError> {
    let Some(path) = path else {
        return Ok(None);
    };
    match std::fs::read(path) {
        Ok(bytes) => Table::from_csv(&path.display().to_string(), &bytes).map(Some),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(TableError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        }),
    }
}

/// Replace `path` whole with `bytes` (a reader never sees half a file).
fn write(path: &Path, bytes: &[u8]) -> Result<(), TableError> {
    bondcell_sim::write_atomically(path, bytes).map_err(|e| TableError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })
}

/// What the threads share while the sweep runs.
struct State {
    done: HashMap<String, Row>,
    progress: Progress,
    last_write: Instant,
    write_error: Option<TableError>,
}

/// Run a sweep: the runs its table lacks, on threads, `progress` told as
/// each ends; the table written to the options' files.
pub fn run_sweep(
    spec: &SweepSpec,
    options: &SweepOptions,
    progress: &(dyn Fn(&Progress) + Sync),
) -> Result<SweepReport, TableError> {
    let mut runs = expand(spec);
    // The same job twice (a value repeated in a grid) is one run.
    let mut seen = HashSet::new();
    runs.retain(|r| seen.insert(r.id.clone()));
    let ids: HashSet<&str> = runs.iter().map(|r| r.id.as_str()).collect();

    let mut done: HashMap<String, Row> = HashMap::new();
    let mut foreign: Vec<Row> = Vec::new();
    if let Some(t) = earlier(options.csv.as_deref())? {
        for cells in &t.rows {
            let row: Row = t
                .columns
                .iter()
                .cloned()
                .zip(cells.iter().cloned())
                .collect();
            let failed = row.get(ERROR).is_some_and(Option::is_some);
            match row.get(RUN_ID).cloned().flatten() {
                Some(_) if failed && options.retry_failed => {}
                Some(id) if ids.contains(id.as_str()) => {
                    done.insert(id, row);
                }
                _ => foreign.push(row),
            }
        }
    }
    let todo: Vec<&Run> = runs.iter().filter(|r| !done.contains_key(&r.id)).collect();
    let jobs: Vec<crate::Job> = todo.iter().map(|r| r.job.clone()).collect();
    let skipped = runs.len() - todo.len();
    let keep = spec.keep.as_deref();
    let state = Mutex::new(State {
        done,
        progress: Progress {
            done: 0,
            total: todo.len(),
            failed: 0,
        },
        last_write: Instant::now(),
        write_error: None,
    });
    progress(&Progress {
        done: 0,
        total: todo.len(),
        failed: 0,
    });
    let on_done = |i: usize, result: &Result<Summary, JobError>| {
        let row = result_row(result, keep);
        let mut s = state.lock().unwrap_or_else(|p| p.into_inner());
        s.done.insert(todo[i].id.clone(), row);
        s.progress.done += 1;
        s.progress.failed += usize::from(result.is_err());
        if let Some(path) = &options.csv {
            if s.last_write.elapsed() >= options.checkpoint {
                let t = assemble(spec, &runs, &s.done, &foreign);
                if let Err(e) = write(path, &t.to_csv()) {
                    s.write_error.get_or_insert(e);
                }
                s.last_write = Instant::now();
            }
        }
        progress(&s.progress);
    };
    run_many_with(&jobs, options.threads, &on_done);
    let s = state.into_inner().unwrap_or_else(|p| p.into_inner());
    if let Some(e) = s.write_error {
        return Err(e);
    }
    let table = assemble(spec, &runs, &s.done, &foreign);
    if let Some(path) = &options.csv {
        write(path, &table.to_csv())?;
    }
    if let Some(path) = &options.parquet {
        let bytes = table.to_parquet().map_err(|reason| TableError::Io {
            path: path.display().to_string(),
            reason,
        })?;
        write(path, &bytes)?;
    }
    let missing_figures = missing(spec, &table);
    Ok(SweepReport {
        table,
        runs: runs.len(),
        ran: s.progress.done,
        skipped,
        failed: s.progress.failed,
        missing_figures,
    })
}

/// The kept figures empty in every row without an error.
fn missing(spec: &SweepSpec, table: &Table) -> Vec<String> {
    let Some(keep) = &spec.keep else {
        return Vec::new();
    };
    let Some(err) = table.column(ERROR) else {
        return Vec::new();
    };
    let ok: Vec<usize> = (0..table.rows.len())
        .filter(|&i| table.text(i, err).is_none())
        .collect();
    if ok.is_empty() {
        return Vec::new();
    }
    keep.iter()
        .filter(|k| {
            table
                .column(k)
                .map_or(true, |j| ok.iter().all(|&i| table.text(i, j).is_none()))
        })
        .cloned()
        .collect()
}
