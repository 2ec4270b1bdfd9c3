//! `bondcell sweep SPEC.toml`: the table's rows are the figures that
//! `bondcell simulate --json` prints for the same runs, to the bit; a
//! second call skips every run; a bad spec is refused at its place.

mod common;
use common::bondcell;

fn scratch(name: &str) -> std::path::PathBuf {
    let dir =
        std::env::temp_dir().join(format!("bondcell-sweep-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

#[test]
fn sweep_rows_are_the_figures_of_simulate_and_a_second_call_skips_them() {
    let dir = scratch("motor");
    let spec = dir.join("motor.toml");
    std::fs::write(
        &spec,
        "model = \"models/reference/dc_motor.bg\"\nt_end = 0.5\nkeep = [\"final.J.p\", \"steps\"]\n[grid]\nV0 = [1.0, 2.5]\nk = [0.1, 0.2]\n",
    )
    .expect("writes");
    let s = spec.display().to_string();
    let (code, out, err) = bondcell(&["sweep", &s, "--threads", "2", "--json"]);
    assert_eq!(code, 0, "{err}");
    let report: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(
        (report["runs"].as_u64(), report["ran"].as_u64()),
        (Some(4), Some(4))
    );
    let csv = std::fs::read_to_string(dir.join("motor.csv")).expect("the CSV beside the spec");
    assert!(dir.join("motor.parquet").exists());
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "run_id,V0,k,final.J.p,steps,error");
    assert_eq!(lines.len(), 5);
    // Row 3 is V0 = 2.5, k = 0.1: the same as simulate's.
    let cells: Vec<&str> = lines[3].split(',').collect();
    assert_eq!(&cells[1..3], ["2.5", "0.1"]);
    let (code, out, err) = bondcell(&[
        "simulate",
        "models/reference/dc_motor.bg",
        "--t-end",
        "0.5",
        "--set",
        "V0=2.5",
        "--set",
        "k=0.1",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let sim: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    let jp = sim["final"]["J.p"].as_f64().expect("J.p");
    assert_eq!(
        cells[3].parse::<f64>().expect("a number").to_bits(),
        jp.to_bits()
    );
    assert_eq!(cells[4], sim["steps"].to_string());

    let (code, out, err) = bondcell(&["sweep", &s, "--json"]);
    assert_eq!(code, 0, "{err}");
    let again: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(
        (again["ran"].as_u64(), again["skipped"].as_u64()),
        (Some(0), Some(4))
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("motor.csv")).expect("csv"),
        csv
    );
}

#[test]
fn a_bad_sweep_spec_is_refused_at_its_line_and_column() {
    let dir = scratch("bad");
    let spec = dir.join("bad.toml");
    std::fs::write(
        &spec,
        "model = \"models/reference/dc_motor.bg\"\nt_end = 0.5\n[grid]\nV0 = 3\n",
    )
    .expect("writes");
    let s = spec.display().to_string();
    let (code, _, err) = bondcell(&["sweep", &s]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(&format!("{s}:4:6: `grid.V0`: expected an array")),
        "{err}"
    );
    assert!(!dir.join("bad.csv").exists());
}

/// `bondcell vehicle --json` and `bondcell cell --json` print the
/// summaries a job gives, to the bit: one code makes both.
#[test]
fn vehicle_and_cell_jobs_give_the_summaries_the_commands_print() {
    use bondcell_sweep::{run_job, CellJob, CycleRef, Job, VehicleJob};
    let set = ["vehicle.test_mass=1400 kg", "cell.controller.kp=40"];
    let (code, out, err) = bondcell(&["vehicle", "--cycle", "ece15", "--set", set[0], "--json"]);
    assert_eq!(code, 0, "{err}");
    let mut v = VehicleJob::new(None, CycleRef::named("ece15"));
    v.set = vec![set[0].to_string()];
    let job = run_job(&Job::Vehicle(v)).expect("runs");
    // The same text: each number in its shortest round-trip form, so the
    // same bits.
    let text = |s: &bondcell_sweep::Summary| serde_json::to_string_pretty(s.json()).expect("JSON");
    assert_eq!(out.trim_end(), text(&job));

    let (code, out, err) = bondcell(&[
        "cell", "--cycle", "ece15", "--set", set[0], "--set", set[1], "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let mut c = CellJob::new(None, None, CycleRef::named("ece15"));
    c.set = set.iter().map(|s| s.to_string()).collect();
    let job = run_job(&Job::Cell(c)).expect("runs");
    assert_eq!(out.trim_end(), text(&job));
    // Not vacuous: the figures are there.
    assert!(job
        .figure("road.fuel.l_per_100km")
        .and_then(|v| v.as_f64())
        .is_some());
}
