//! The path a vehicle or cell run takes (issue 15): the fast path by
//! default, stated in the summary, overridden by flags, and no further
//! from the accurate adaptive run than the accuracy budget.

mod common;

use common::bondcell;

fn json(args: &[&str]) -> serde_json::Value {
    let (code, out, err) = bondcell(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{args:?}: {e}\n{out}"))
}

fn num(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn vehicle_takes_rk4_at_the_control_samples_and_matches_the_adaptive_run() {
    let fast = json(&["vehicle", "--cycle", "eudc", "--json", "--check-accuracy"]);
    let path = &fast["path"];
    assert_eq!(path["solver"], "rk4", "{path}");
    // A whole division of the 10 Hz controller's period.
    let h = num(&path["step_s"]);
    let m = 0.1 / h;
    assert!((m - m.round()).abs() < 1e-9 && m >= 1.0, "{path}");
    let error = num(&path["estimated_error"]["max_speed_kmh"]);
    assert!(error > 0.0 && error < 1e-3, "{path}");
    // Against Dormand-Prince at 1e-9, interpreted: the same car.
    let slow = json(&[
        "vehicle",
        "--cycle",
        "eudc",
        "--json",
        "--solver",
        "dopri5",
        "--backend",
        "interpreter",
    ]);
    assert_eq!(slow["path"]["solver"], "dopri5");
    assert_eq!(slow["path"]["backend"], "interpreter");
    for key in ["distance_km", "rmsse_kmh"] {
        let (a, b) = (
            num(fast["drive_quality_j2951"].get(key).unwrap_or(&fast[key])),
            num(slow["drive_quality_j2951"].get(key).unwrap_or(&slow[key])),
        );
        assert!(
            (a - b).abs() <= 1e-3 * b.abs().max(1e-3),
            "{key}: {a} vs {b}"
        );
    }
    // Fuel: the engine's work integrated either way, to 0.1 %.
    let (a, b) = (num(&fast["fuel"]["grams"]), num(&slow["fuel"]["grams"]));
    assert!((a - b).abs() <= 1e-3 * b, "fuel {a} g vs {b} g");
}

#[test]
fn path_flags_override_and_a_step_without_rk4_is_refused() {
    let j = json(&[
        "vehicle",
        "--cycle",
        "eudc",
        "--json",
        "--solver",
        "rk4",
        "--step",
        "0.025",
        "--backend",
        "interpreter",
    ]);
    assert_eq!(j["path"]["solver"], "rk4");
    assert_eq!(num(&j["path"]["step_s"]), 0.025);
    assert_eq!(j["path"]["backend"], "interpreter");
    let (code, _, err) = bondcell(&["vehicle", "--cycle", "eudc", "--step", "0.01"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--solver rk4"), "{err}");
    let (code, _, err) = bondcell(&["vehicle", "--solver", "rk4", "--step", "-1"]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn cell_runs_at_the_cell_samples_within_the_budget_of_the_adaptive_run() {
    let fast = json(&["cell", "--cycle", "eudc", "--json", "--check-accuracy"]);
    let cell = &fast["path"]["cell"];
    assert_eq!(cell["solver"], "rk4", "{cell}");
    assert_eq!(num(&cell["step_s"]), 0.001, "{cell}");
    assert!(
        num(&cell["estimated_error"]["max_speed_kmh"]) < 1e-4,
        "{cell}"
    );
    let slow = json(&[
        "cell",
        "--cycle",
        "eudc",
        "--json",
        "--solver",
        "dopri5",
        "--backend",
        "interpreter",
    ]);
    // The cell against its road, both ways: the emulation's error, not
    // the integration's.
    let (a, b) = (
        num(&fast["max_speed_error_kmh"]),
        num(&slow["max_speed_error_kmh"]),
    );
    assert!((a - b).abs() <= 1e-4, "{a} vs {b} km/h");
}

#[test]
fn a_power_split_whose_modes_are_called_stiff_runs_adaptive_not_on_the_stiff_solver() {
    // The stiff solver's Newton matrix went singular at t = 23.8 s of UDDS
    // where the Prius's gear set locks: the automatic path must not take it.
    let j = json(&[
        "vehicle",
        "--vehicle",
        "vehicles/prius_2004.toml",
        "--cycle",
        "udds",
        "--json",
    ]);
    assert_eq!(j["path"]["solver"], "dopri5", "{}", j["path"]);
    assert_eq!(j["trace_tolerance"]["violations"], 0);
}

#[test]
fn an_automatic_rk4_run_that_diverges_is_run_again_on_adaptive_steps() {
    // The Fusion's held brake (6000 N·m fading over 2 rad/s) on the
    // paper's 0.252 kg·m² rotor is a mode of ~10⁴ 1/s that the choice at
    // the start does not see: RK4 at the 1 kHz samples diverges at 25.6 s
    // of UDDS. The run must finish, say why it changed path, and a path
    // asked for by name must fail rather than change.
    let dir = std::env::temp_dir().join(format!("bondcell-paths-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary directory");
    let cycle = dir.join("udds_30s.csv");
    let udds = bondcell_cycles::StandardCycle::Udds.load();
    let mut csv = String::from("time_s,speed_kmh\n");
    for k in 0..=30 {
        let t = f64::from(k);
        csv += &format!("{t},{}\n", udds.speed_at(t) * 3.6);
    }
    std::fs::write(&cycle, csv).expect("cycle written");
    let cycle = cycle.to_str().expect("utf-8 path");
    let args = [
        "cell",
        "--vehicle",
        "vehicles/ford_fusion_2012.toml",
        "--cell",
        "cells/paper_cell.toml",
        "--cycle",
        cycle,
        "--json",
    ];
    let j = json(&args);
    let cell = &j["path"]["cell"];
    assert_eq!(cell["solver"], "dopri5", "{cell}");
    let why = cell["why"].as_str().unwrap_or_default();
    assert!(why.contains("RK4 at h = 0.001 s failed"), "{why}");
    assert!(!why.contains("states:"), "no dump of the states: {why}");
    assert!(num(&j["max_speed_error_kmh"]).is_finite());
    let mut asked = args.to_vec();
    asked.extend(["--solver", "rk4"]);
    let (code, _, err) = bondcell(&asked);
    assert_ne!(code, 0, "RK4 asked for by name diverges: {err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn backend_jit_runs_the_jit_and_gives_the_interpreters_summary() {
    // `--backend jit`: Cranelift's code, no C compiler involved; the JSON
    // names what ran, and every figure but that name is the interpreter's
    // to the bit.
    let run = |backend: &str| {
        json(&[
            "vehicle",
            "--cycle",
            "eudc",
            "--json",
            "--solver",
            "rk4",
            "--backend",
            backend,
        ])
    };
    let (jit, interp) = (run("jit"), run("interpreter"));
    assert_eq!(jit["path"]["backend"], "jit", "{}", jit["path"]);
    assert_eq!(interp["path"]["backend"], "interpreter");
    let without_backend = |mut j: serde_json::Value| {
        j["path"]["backend"] = serde_json::Value::Null;
        j.to_string()
    };
    assert_eq!(without_backend(jit), without_backend(interp));
    // `native` says which compiled code ran: C when cc runs, else the JIT.
    let native = run("native");
    let b = native["path"]["backend"].as_str().unwrap_or_default();
    assert!(b == "native" || b == "jit", "{b}");
}
