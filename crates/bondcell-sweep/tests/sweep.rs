//! Sweeps run into tables: a failed run is a row with its error; a sweep
//! stopped half way resumes with only the runs it lacks and ends with the
//! same table; the CSV and the Parquet file read back to the rows.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use bondcell_sweep::table::{Cell, Kind, ERROR, RUN_ID};
use bondcell_sweep::{run_job, run_sweep, Job, SweepOptions, SweepSpec, Table};

fn repo(path: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
        .display()
        .to_string()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bondcell-sweep-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// A dc motor over supply voltage and torque constant, plus a list entry
/// with a negative armature resistance, which the model refuses: twelve
/// runs, two of them failing.
fn motor_spec() -> SweepSpec {
    let text = format!(
        r#"
model = "{}"
t_end = 0.5
dt_out = 0.05
keep = ["final.J.p", "final.La.p", "steps", "solver"]
[grid]
V0 = [1.0, 2.0, 3.0]
k = [0.1, 0.2]
[[list]]
Ra_val = 1.0
[[list]]
Ra_val = -1.0
"#,
        repo("models/reference/dc_motor.bg")
    );
    SweepSpec::parse("motor.toml", &text).unwrap_or_else(|e| panic!("{e}"))
}

fn options(dir: &Path) -> SweepOptions {
    SweepOptions {
        threads: Some(2),
        csv: Some(dir.join("t.csv")),
        parquet: Some(dir.join("t.parquet")),
        ..SweepOptions::default()
    }
}

#[test]
fn a_failed_run_is_a_row_with_its_error_and_the_others_their_figures() {
    let dir = scratch("errors");
    let spec = motor_spec();
    let report = run_sweep(&spec, &options(&dir), &|_| {}).expect("sweeps");
    let t = &report.table;
    assert_eq!((report.runs, report.ran, report.failed), (12, 12, 6));
    assert_eq!(t.rows.len(), 12);
    assert_eq!(
        t.columns,
        [
            "run_id",
            "V0",
            "k",
            "Ra_val",
            "final.J.p",
            "final.La.p",
            "steps",
            "solver",
            "error"
        ]
    );
    let (ra, err, jp) = (
        t.column("Ra_val").unwrap(),
        t.column(ERROR).unwrap(),
        t.column("final.J.p").unwrap(),
    );
    for i in 0..12 {
        if t.text(i, ra) == Some("-1.0") {
            let e = t.text(i, err).expect("an error");
            assert!(e.contains("Ra"), "{e}");
            assert_eq!(t.text(i, jp), None);
        } else {
            assert_eq!(t.text(i, err), None);
            assert!(t.text(i, jp).is_some());
        }
    }
    // The motor's speed is linear in the voltage (the model is linear):
    // J.p at 3 V is three times J.p at 1 V, to the integrator's tolerance.
    let jp_at = |v: &str, k: &str| {
        (0..12)
            .find(|&i| {
                t.text(i, 1) == Some(v) && t.text(i, 2) == Some(k) && t.text(i, ra) == Some("1.0")
            })
            .and_then(|i| t.text(i, jp))
            .and_then(|s| s.parse::<f64>().ok())
            .expect("a row")
    };
    let (one, three) = (jp_at("1.0", "0.1"), jp_at("3.0", "0.1"));
    assert!((three / one - 3.0).abs() < 1e-4, "{one} {three}");
    // Each row is the job's own summary, as run alone.
    let runs = bondcell_sweep::expand(&spec);
    let alone = run_job(&runs[0].job).expect("runs");
    let row = t
        .rows
        .iter()
        .position(|r| r[0].as_deref() == Some(&runs[0].id))
        .unwrap();
    assert_eq!(
        t.text(row, jp),
        bondcell_sweep::table::json_text(&alone.figure("final.J.p").unwrap()).as_deref()
    );
}

#[test]
fn a_stopped_sweep_runs_only_what_its_table_lacks_and_ends_with_the_same_table() {
    let dir = scratch("resume");
    let spec = motor_spec();
    let full = run_sweep(&spec, &options(&dir), &|_| {}).expect("sweeps");
    let csv = std::fs::read(dir.join("t.csv")).expect("csv");

    // A table cut short, as a sweep killed after some checkpoints leaves
    // it: rows 0, 3, 4 and 9 only, in another order.
    let mut partial = full.table.clone();
    partial.rows = [9, 3, 0, 4]
        .iter()
        .map(|&i| full.table.rows[i].clone())
        .collect();
    let part = scratch("resume-part");
    std::fs::write(part.join("t.csv"), partial.to_csv()).expect("writes");
    let runs = AtomicUsize::new(0);
    let resumed = run_sweep(&spec, &options(&part), &|p| {
        runs.store(p.total, Ordering::SeqCst);
    })
    .expect("resumes");
    assert_eq!((resumed.ran, resumed.skipped), (8, 4));
    assert_eq!(runs.load(Ordering::SeqCst), 8, "only the missing runs");
    assert_eq!(resumed.table, full.table);
    assert_eq!(std::fs::read(part.join("t.csv")).expect("csv"), csv);
    assert_eq!(
        std::fs::read(part.join("t.parquet")).expect("parquet"),
        std::fs::read(dir.join("t.parquet")).expect("parquet")
    );

    // Done: a third run runs nothing and leaves the table as it is.
    let again = run_sweep(&spec, &options(&part), &|_| {}).expect("resumes");
    assert_eq!((again.ran, again.skipped), (0, 12));
    assert_eq!(std::fs::read(part.join("t.csv")).expect("csv"), csv);
    // No temporary left beside the tables.
    let names: Vec<String> = std::fs::read_dir(&part)
        .expect("dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");

    // Asked to, the failed runs run again (and fail again), the rest not.
    let mut o = options(&part);
    o.retry_failed = true;
    let retried = run_sweep(&spec, &o, &|_| {}).expect("resumes");
    assert_eq!((retried.ran, retried.failed, retried.skipped), (6, 6, 6));
    assert_eq!(std::fs::read(part.join("t.csv")).expect("csv"), csv);
}

#[test]
fn the_table_on_disk_holds_every_run_done_so_far_while_the_sweep_runs() {
    // Written at every run's end (no pause between writes): a sweep
    // killed at any moment leaves a table of every run it finished.
    let dir = scratch("checkpoint");
    let mut o = options(&dir);
    o.checkpoint = std::time::Duration::ZERO;
    let seen = std::sync::Mutex::new(Vec::new());
    let path = dir.join("t.csv");
    run_sweep(&motor_spec(), &o, &|p| {
        if p.done > 0 {
            let t = Table::from_csv("t.csv", &std::fs::read(&path).expect("csv")).expect("a table");
            seen.lock().unwrap().push((p.done, t.rows.len()));
        }
    })
    .expect("sweeps");
    let seen = seen.into_inner().unwrap();
    assert_eq!(seen.len(), 12);
    assert!(seen.iter().all(|(done, rows)| done == rows), "{seen:?}");
}

#[test]
fn a_csv_that_is_not_a_sweep_table_is_refused_not_overwritten() {
    let dir = scratch("foreign");
    std::fs::write(dir.join("t.csv"), "t,x\n0,1\n").expect("writes");
    let e = run_sweep(&motor_spec(), &options(&dir), &|_| {}).expect_err("refused");
    assert!(e.to_string().contains("no `run_id` column"), "{e}");
    assert_eq!(
        std::fs::read_to_string(dir.join("t.csv")).unwrap(),
        "t,x\n0,1\n"
    );
}

#[test]
fn the_csv_and_the_parquet_file_read_back_to_the_rows() {
    let dir = scratch("readback");
    let spec = motor_spec();
    let report = run_sweep(&spec, &options(&dir), &|_| {}).expect("sweeps");
    let t = &report.table;
    // CSV: the same texts (an error of several lines, quoted, included).
    let csv = std::fs::read(dir.join("t.csv")).expect("csv");
    assert_eq!(&Table::from_csv("t.csv", &csv).expect("reads"), t);
    // Column types from the texts.
    let kind = |c: &str| t.kind(t.column(c).unwrap());
    assert_eq!(kind("final.J.p"), Kind::Float);
    assert_eq!(kind("steps"), Kind::Int);
    assert_eq!(
        (kind("solver"), kind(RUN_ID), kind(ERROR)),
        (Kind::Text, Kind::Text, Kind::Text)
    );

    // Parquet, read by the parquet crate's own reader.
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    let file = std::fs::File::open(dir.join("t.parquet")).expect("parquet");
    let reader = SerializedFileReader::new(file).expect("a parquet file");
    let names: Vec<String> = reader
        .metadata()
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    assert_eq!(names, t.columns);
    let rows: Vec<_> = reader
        .get_row_iter(None)
        .expect("rows")
        .map(|r| r.expect("a row"))
        .collect();
    assert_eq!(rows.len(), t.rows.len());
    for (i, row) in rows.iter().enumerate() {
        for (j, (_, field)) in row.get_column_iter().enumerate() {
            let got = match field {
                Field::Null => Cell::Null,
                Field::Bool(b) => Cell::Bool(*b),
                Field::Long(x) => Cell::Int(*x),
                Field::Double(x) => Cell::Float(*x),
                Field::Str(s) => Cell::Text(s.clone()),
                other => panic!("row {i}, column {j}: {other:?}"),
            };
            let want = t.cell(i, j);
            // Bit for bit for the numbers.
            match (&got, &want) {
                (Cell::Float(a), Cell::Float(b)) => assert_eq!(a.to_bits(), b.to_bits()),
                _ => assert_eq!(got, want, "row {i}, column {}", t.columns[j]),
            }
        }
    }
}

#[test]
fn a_vehicle_sweep_over_two_short_cycles_keeps_the_road_figures() {
    let text = format!(
        "vehicle = \"{}\"\ncycles = [\"ece15\", \"wltc3a-extrahigh\"]\nkeep = [\"fuel.l_per_100km\", \"distance_km\", \"energy_balance_relative\"]\n[grid]\n\"vehicle.test_mass\" = [\"1300 kg\", \"1600 kg\"]\n",
        repo("vehicles/paper_hev.toml")
    );
    let spec = SweepSpec::parse("v.toml", &text).unwrap_or_else(|e| panic!("{e}"));
    let report = run_sweep(&spec, &SweepOptions::default(), &|_| {}).expect("sweeps");
    let t = &report.table;
    assert_eq!(t.rows.len(), 4);
    assert_eq!(report.failed, 0);
    let fuel = t.column("fuel.l_per_100km").unwrap();
    let l = |i: usize| {
        t.text(i, fuel)
            .and_then(|s| s.parse::<f64>().ok())
            .expect("fuel")
    };
    // A heavier car burns more on the same cycle.
    assert!(
        l(1) > l(0) && l(3) > l(2),
        "{} {} {} {}",
        l(0),
        l(1),
        l(2),
        l(3)
    );
    // The energy balance closes in every run.
    let bal = t.column("energy_balance_relative").unwrap();
    for i in 0..4 {
        let r: f64 = t
            .text(i, bal)
            .and_then(|s| s.parse().ok())
            .expect("balance");
        assert!(r.abs() < 1e-6, "run {i}: {r}");
    }
    // The rows are those the command line's runs give.
    let runs = bondcell_sweep::expand(&spec);
    let Job::Vehicle(v) = &runs[3].job else {
        panic!("a vehicle job")
    };
    assert_eq!(v.cycle.name, "wltc3a-extrahigh");
    let alone = run_job(&runs[3].job).expect("runs");
    assert_eq!(
        t.text(3, fuel),
        bondcell_sweep::table::json_text(&alone.figure("fuel.l_per_100km").unwrap()).as_deref()
    );
}
