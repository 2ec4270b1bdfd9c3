//! Jobs one by one and many on threads: the same summaries to the bit, in
//! the order given; the physics of a run checked against its closed form;
//! bad jobs refused with their place.

use std::path::PathBuf;

use bondcell_sweep::{
    run_job, run_many, CellJob, CycleRef, Job, JobError, ModelJob, ModelSource, Solver, VehicleJob,
};

/// A source of 1 V charging C through R: q(t) = C·(1 − e^(−t/RC)).
const RC: &str = "param R_val = 2 [ohm]\nparam C_val = 0.5 [F]\nSe V = 1\n1 j\nR R = R_val\nC C = C_val\nbond V -> j -> R, C\n";

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
}

fn rc(r: f64, t_end: f64) -> Job {
    let mut m = ModelJob::new(
        ModelSource::Text {
            name: "rc.bg".into(),
            text: RC.into(),
        },
        t_end,
    );
    m.params = vec![("R_val".into(), r)];
    m.rtol = Some(1e-9);
    m.atol = Some(1e-12);
    m.solver = Solver::Dopri5;
    Job::Model(m)
}

fn vehicle(cycle: &str, mass: &str) -> Job {
    let mut v = VehicleJob::new(
        Some(repo("vehicles/paper_hev.toml")),
        CycleRef::named(cycle),
    );
    v.set = vec![format!("vehicle.test_mass={mass}")];
    Job::Vehicle(v)
}

/// The text of a summary: serde_json writes each f64 in its shortest
/// round-trip form, so equal texts are equal bits.
fn bits(r: &Result<bondcell_sweep::Summary, JobError>) -> String {
    match r {
        Ok(s) => serde_json::to_string(s.json()).expect("serialises"),
        Err(e) => format!("error: {e}"),
    }
}

#[test]
fn the_charge_of_an_rc_circuit_follows_its_closed_form() {
    for (r, t) in [(1.0, 2.0), (2.0, 3.0), (4.0, 1.5)] {
        let s = run_job(&rc(r, t)).expect("runs");
        let q = s.figure("final.C.q").and_then(|v| v.as_f64()).expect("q");
        let exact = 0.5 * (1.0 - (-t / (r * 0.5)).exp());
        assert!((q - exact).abs() < 1e-8, "R = {r}: q = {q}, exact {exact}");
        assert_eq!(s.figure("t_end").and_then(|v| v.as_f64()), Some(t));
    }
}

#[test]
fn run_many_gives_each_job_its_own_result_in_order_bit_for_bit() {
    // Models sharing one text (read once), parameter sets shared by two
    // jobs each (compiled once), vehicles sharing a compilation over two
    // cycles, and a failing job among them.
    let mut jobs = Vec::new();
    for r in [1.0, 2.0, 1.0, 3.0, 2.0] {
        jobs.push(rc(r, 2.0));
        jobs.push(rc(r, 1.0));
    }
    jobs.push(vehicle("ece15", "1300 kg"));
    jobs.push(vehicle("wltc3a-extrahigh", "1300 kg"));
    jobs.push(vehicle("ece15", "1500 kg"));
    jobs.push(vehicle("ece15", "-1 kg"));
    // A 30 s cycle of its own (a launch to 30 km/h, a cruise, a stop): a
    // cell run at 1 kHz is long on a standard cycle.
    let dir = std::env::temp_dir().join(format!("bondcell-sweep-jobs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    let short = dir.join("short.csv");
    let rows: String = (0..=30)
        .map(|t| {
            format!(
                "{t},{}\n",
                3.0 * f64::from(t.min(10)).min(f64::from(30 - t).max(0.0))
            )
        })
        .collect();
    std::fs::write(&short, format!("t,v_kmh\n{rows}")).expect("writes");
    let mut cell = CellJob::new(None, None, CycleRef::named(short.display().to_string()));
    cell.set = vec!["cell.inertia=0.3 kg m^2".into()];
    jobs.push(Job::Cell(cell));
    let alone: Vec<String> = jobs.iter().map(|j| bits(&run_job(j))).collect();
    for threads in [Some(1), Some(2), None] {
        let many: Vec<String> = run_many(&jobs, threads).iter().map(bits).collect();
        assert_eq!(many, alone, "{threads:?} threads");
    }
    // The results are the jobs' own: different parameters, different
    // answers, and the failed one failed.
    assert_ne!(alone[0], alone[2]);
    assert_eq!(alone[0], alone[4], "the same job twice");
    assert!(
        alone[10].contains("ECE-15") || alone[10].contains("ece"),
        "{}",
        alone[10]
    );
    assert!(alone[13].starts_with("error:"), "{}", alone[13]);
    assert!(alone[13].contains("vehicle.test_mass"), "{}", alone[13]);
    assert!(alone[14].contains("rms_torque_error_nm"), "{}", alone[14]);
}

#[test]
fn a_model_that_does_not_load_is_refused_at_its_line_and_column() {
    let job = Job::Model(ModelJob::new(
        ModelSource::Text {
            name: "broken.bg".into(),
            text: "Se V = 1\n1 j\nbond V -> j -> Nowhere\n".into(),
        },
        1.0,
    ));
    let e = run_job(&job).expect_err("refused");
    let p = e.problems();
    assert!(!p.is_empty(), "{e}");
    assert_eq!((p[0].file.as_str(), p[0].line), ("broken.bg", 3), "{p:?}");
    assert!(p[0].column > 1, "{p:?}");
    assert!(e.to_string().contains("broken.bg:3:"), "{e}");
}

#[test]
fn settings_that_do_not_fit_are_refused_with_the_name() {
    let mut m = match rc(1.0, 1.0) {
        Job::Model(m) => m,
        _ => unreachable!(),
    };
    m.params.push(("L_val".into(), 1.0));
    let e = run_job(&Job::Model(m.clone())).expect_err("no such parameter");
    assert!(e.to_string().contains("L_val"), "{e}");
    m.params.pop();
    m.inputs.push(("u".into(), 1.0));
    let e = run_job(&Job::Model(m.clone())).expect_err("no such input");
    assert!(e.to_string().contains("no input `u`"), "{e}");
    m.inputs.clear();
    m.t_end = f64::NAN;
    assert!(matches!(run_job(&Job::Model(m)), Err(JobError::Setting(_))));
    let e = run_job(&Job::Model(ModelJob::new(
        ModelSource::File(PathBuf::from("no/such/model.bg")),
        1.0,
    )))
    .expect_err("no file");
    assert!(matches!(e, JobError::Io { .. }), "{e}");
    // A cell parameter on a road job, an unknown cycle, a unit that does
    // not fit.
    let mut v = VehicleJob::new(None, CycleRef::named("ece15"));
    v.set = vec!["cell.inertia=0.3 kg m^2".into()];
    let e = run_job(&Job::Vehicle(v)).expect_err("a cell parameter");
    assert!(e.to_string().contains("test cell"), "{e}");
    let e = run_job(&Job::Vehicle(VehicleJob::new(
        None,
        CycleRef::named("nocycle"),
    )))
    .expect_err("no cycle");
    assert!(e.to_string().contains("neither a standard cycle"), "{e}");
    let mut c = CellJob::new(None, None, CycleRef::named("ece15"));
    c.set = vec!["cell.inertia=0.3 kg".into()];
    let e = run_job(&Job::Cell(c)).expect_err("a mass for an inertia");
    assert!(matches!(e, JobError::Spec(_)), "{e}");
}

/// The figure at `path` of a summary, as a number.
fn figure(s: &bondcell_sweep::Summary, path: &str) -> f64 {
    s.figure(path)
        .and_then(|v| v.as_f64())
        .unwrap_or_else(|| panic!("{path} in {}", s.json()))
}

#[test]
fn a_job_runs_the_path_it_asks_for_and_native_code_gives_the_interpreters_bits() {
    use bondcell_sweep::{Evaluation, Integrator, PathChoice};
    let job = |integrator, evaluation| {
        let mut v = VehicleJob::new(None, CycleRef::named("ece15"));
        v.path = PathChoice {
            integrator,
            evaluation,
            check_accuracy: false,
        };
        Job::Vehicle(v)
    };
    // The default is RK4 at the controller's samples, as on the command
    // line (tests/run_paths.rs holds the command line to the same).
    let auto = run_job(&job(Integrator::Auto, Evaluation::Auto)).expect("runs");
    assert_eq!(auto.figure("path.solver"), Some("rk4".into()));
    // Native code and the interpreter: the same summary to the bit (the
    // backend named apart).
    let rk4 = Integrator::Rk4 { step: None };
    let native = run_job(&job(rk4, Evaluation::Native)).expect("runs");
    let interpreted = run_job(&job(rk4, Evaluation::Interpreter)).expect("runs");
    let without_backend = |s: &bondcell_sweep::Summary| {
        let mut j = s.json().clone();
        j["path"]["backend"] = serde_json::Value::Null;
        serde_json::to_string(&j).expect("serialises")
    };
    assert_eq!(without_backend(&native), without_backend(&interpreted));
    assert_eq!(
        interpreted.figure("path.backend"),
        Some("interpreter".into())
    );
    // RK4 at the samples against Dormand-Prince at 1e-9: the same fuel
    // to well under the figures' printed digits.
    let dopri = run_job(&job(Integrator::Dopri5, Evaluation::Auto)).expect("runs");
    let (a, b) = (
        figure(&auto, "fuel.l_per_100km"),
        figure(&dopri, "fuel.l_per_100km"),
    );
    assert!((a - b).abs() < 1e-4 * b, "rk4 {a} vs dopri5 {b} L/100 km");
    // A step that is no step is refused before anything runs.
    let e = run_job(&job(
        Integrator::Rk4 { step: Some(-0.01) },
        Evaluation::Auto,
    ))
    .expect_err("a negative step");
    assert!(e.to_string().contains("--step must be a positive"), "{e}");
}
