//! The command line on every model file, against the known answers.

use std::path::Path;

mod common;
use common::bondcell;

fn json(args: &[&str]) -> serde_json::Value {
    let (code, out, err) = bondcell(args);
    assert!(code == 0 || code == 1, "{args:?}: exit {code}\n{err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}):\n{out}"))
}

fn model_files() -> Vec<String> {
    let mut files = Vec::new();
    for dir in ["models", "models/reference"] {
        for entry in std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join(dir))
            .expect("models/ exists")
        {
            let p = entry.expect("entry").path();
            if p.extension().is_some_and(|e| e == "bg") {
                files.push(format!(
                    "{dir}/{}",
                    p.file_name().unwrap_or_default().to_string_lossy()
                ));
            }
        }
    }
    files.sort();
    files
}

#[test]
fn every_model_file_checks_with_the_expected_verdict() {
    let files = model_files();
    assert!(files.len() >= 15, "{files:?}");
    for f in &files {
        let (code, out, err) = bondcell(&["check", f]);
        // Fig. 9 as drawn is the paper's example of a model that cannot be
        // simulated; every other file is sound.
        let expect = if f.ends_with("fig9_extended_cell.bg") {
            1
        } else {
            0
        };
        assert_eq!(code, expect, "{f}\n{out}\n{err}");
        let (code, _, err) = bondcell(&["equations", f]);
        assert_eq!(code, expect, "equations {f}: {err}");
    }
}

#[test]
fn check_reports_states_merges_loops_and_conflicts() {
    let j = json(&["check", "models/reference/two_inertias.bg", "--json"]);
    assert_eq!(j["states"], serde_json::json!(["J1.p"]));
    assert_eq!(j["merged"][0]["element"], "J2");
    assert!((j["merged"][0]["into"][0]["value"].as_f64().unwrap() - 3.0).abs() < 1e-12);
    let j = json(&["check", "models/reference/rigid_gear.bg", "--json"]);
    assert!(
        (j["merged"][0]["into"][0]["value"].as_f64().unwrap() - 1.75).abs() < 1e-12,
        "Jm + Jw/r² = 1.75"
    );
    let j = json(&["check", "models/reference/resistive_loop.bg", "--json"]);
    assert_eq!(j["algebraic_loops"].as_array().unwrap().len(), 1);
    assert_eq!(
        j["algebraic_loops"][0]["resistors"]
            .as_array()
            .unwrap()
            .len(),
        3
    );
    let j = json(&["check", "models/fig9_extended_cell.bg", "--json"]);
    assert_eq!(j["sound"], false);
    let derivative: Vec<&str> = j["derivative_causality"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["element"].as_str().unwrap())
        .collect();
    assert!(derivative.contains(&"C_cell"), "{derivative:?}");
    let j = json(&["check", "models/fig9_fixed.bg", "--json"]);
    assert_eq!(j["sound"], true);
    assert!(j["states"]
        .as_array()
        .unwrap()
        .iter()
        .any(|s| s == "C_cell.q"));
}

#[test]
fn a_conflict_points_at_the_junction_line() {
    let dir = std::env::temp_dir().join(format!("bondcell-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("conflict.bg");
    std::fs::write(&f, "# two effort sources on one 0-junction\nSe S1 = 1\nSe S2 = 2\n0  node\nR  R1 = 1\nbond S1, S2 -> node\nbond node -> R1\n").unwrap();
    let (code, out, err) = bondcell(&["check", f.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(
        err.contains("conflict.bg:4:1"),
        "the 0-junction is declared on line 4:\n{err}"
    );
    assert!(err.contains("S1") && err.contains("S2"), "{err}");
}

#[test]
fn dc_motor_linearised_eigenvalues() {
    let j = json(&["linearize", "models/reference/dc_motor.bg", "--json"]);
    let ev = j["eigenvalues"].as_array().unwrap();
    assert_eq!(ev.len(), 2);
    for e in ev {
        assert!((e["re"].as_f64().unwrap() + 1.05).abs() < 1e-9);
        assert!((e["im"].as_f64().unwrap().abs() - 1.04762).abs() < 1e-5);
    }
    let (_, text, _) = bondcell(&["linearize", "models/reference/mass_spring_damper.bg"]);
    assert!(
        text.contains("-0.075000") && text.contains("0.997184j"),
        "{text}"
    );
}

#[test]
fn continuous_signal_blocks_simulate_and_linearise_from_model_files() {
    // A PI whose integral is a signal state: the closed loop's poles.
    let j = json(&["linearize", "models/reference/pi_cruise.bg", "--json"]);
    let ev = j["eigenvalues"].as_array().unwrap();
    assert_eq!(ev.len(), 2);
    let wd = (0.2f64 - 0.425 * 0.425).sqrt();
    for e in ev {
        assert!((e["re"].as_f64().unwrap() + 0.425).abs() < 1e-12, "{e}");
        assert!((e["im"].as_f64().unwrap().abs() - wd).abs() < 1e-12, "{e}");
    }
    // A low-pass from its declared start, against its closed form.
    let dir = std::env::temp_dir().join(format!("bondcell-blocks-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("sensor.csv");
    let j = json(&[
        "simulate",
        "models/reference/filtered_sensor.bg",
        "--t-end",
        "3",
        "--rtol",
        "1e-11",
        "--atol",
        "1e-13",
        "--out",
        csv.to_str().unwrap(),
        "--json",
    ]);
    let tau = 0.05f64;
    let k = 1.0 + tau * tau;
    let t = 3.0f64;
    let exact = 0.1 * (t.cos() + tau * t.sin()) / k + 0.1 * tau * tau / k * (-t / tau).exp();
    let xf = j["final"]["x_f"].as_f64().unwrap();
    assert!((xf - exact).abs() < 1e-9, "x_f(3) = {xf} vs {exact}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let first = text.lines().nth(1).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "x_f").unwrap();
    assert_eq!(first.split(',').nth(col), Some("0.1"), "starts at xf0");
}

#[test]
fn a_sampled_controller_in_a_model_file_is_stable_only_below_its_critical_period() {
    // sampled_cruise.bg: the spectral radius of the exact recursion
    // crosses 1 at Ts = 4.25 s (computed in closed form below).
    let (m, b, kp, ki) = (1000.0f64, 50.0, 800.0, 200.0);
    let radius = |ts: f64| {
        let a = (-b * ts / m).exp();
        let g = (1.0 - a) / b;
        let (p, q, r, s) = (a - g * kp, g * ki, -ts, 1.0);
        let (tr, det) = (p + s, p * s - q * r);
        let disc = tr * tr - 4.0 * det;
        if disc < 0.0 {
            det.sqrt()
        } else {
            ((tr.abs() + disc.sqrt()) / 2.0).abs()
        }
    };
    assert!(radius(4.0) < 1.0 && radius(4.5) > 1.0);
    let final_error = |ts: &str| {
        let j = json(&[
            "simulate",
            "models/reference/sampled_cruise.bg",
            "--t-end",
            "400",
            "--input",
            "r=1",
            "--set",
            &format!("Ts={ts}"),
            "--json",
        ]);
        (j["final"]["v"].as_f64().unwrap() - 1.0).abs()
    };
    // The period map of the sampled loop gives the same radius.
    for (ts, stable) in [("0.25", true), ("4.5", false)] {
        let j = json(&[
            "linearize",
            "models/reference/sampled_cruise.bg",
            "--sampled",
            "--set",
            &format!("Ts={ts}"),
            "--json",
        ]);
        let r = j["spectral_radius"].as_f64().unwrap();
        let want = radius(ts.parse().unwrap());
        assert!((r - want).abs() < 1e-6, "Ts = {ts}: {r} vs {want}");
        assert_eq!(j["stable"].as_bool(), Some(stable));
        assert_eq!(j["eigenvalues"].as_array().unwrap().len(), 4);
    }
    let (code, out, _) = bondcell(&["check", "models/reference/sampled_cruise.bg"]);
    assert_eq!(code, 0);
    assert!(out.contains("Signal states (1, integ): z"), "{out}");
    assert!(
        out.contains("Sampled and held (2): e_k (every Ts s), F (every Ts s)"),
        "{out}"
    );
    assert!(final_error("4") < 1e-3, "Ts = 4 s settles");
    assert!(final_error("4.5") > 1.0, "Ts = 4.5 s diverges");
}

#[test]
fn an_engine_map_settles_where_it_meets_the_friction_line() {
    // Between 400 and 600 rad/s at throttle 0.75 the map gives
    // T = 70 − 50·s with s = (ω − 400)/200, the friction 0.15·ω = 60 + 30·s:
    // s = 1/8, ω = 425 rad/s, p = J·ω = 85 N·m·s.
    let j = json(&[
        "simulate",
        "models/engine_map.bg",
        "--t-end",
        "30",
        "--input",
        "throttle=0.75",
        "--rtol",
        "1e-10",
        "--atol",
        "1e-12",
        "--json",
    ]);
    let p = j["final"]["flywheel.p"].as_f64().unwrap();
    assert!((p - 85.0).abs() < 1e-6, "p = {p}");
    let (_, text, _) = bondcell(&["equations", "models/engine_map.bg"]);
    assert!(text.contains("T_map(flywheel.p/J_fw, throttle)"), "{text}");
}

#[test]
fn inputs_over_time_come_from_a_csv_file_held_row_to_row() {
    let dir = std::env::temp_dir().join(format!("bondcell-inputs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    // A step of the set speed at 5 s: pi_cruise's closed-loop step
    // response (m·s² + (b + kp)·s + ki = 0), 5 s late.
    let step = file("step.csv", "t,r\n0,0\n2.5,0\n5,1\n7.5,1\n");
    let j = json(&[
        "simulate",
        "models/reference/pi_cruise.bg",
        "--t-end",
        "12",
        "--rtol",
        "1e-11",
        "--atol",
        "1e-13",
        "--inputs",
        &step,
        "--json",
    ]);
    let (sigma, wd) = (-0.425f64, (0.2f64 - 0.425 * 0.425).sqrt());
    let tau = 12.0 - 5.0;
    let exact =
        1.0 + (sigma * tau).exp() * (-(wd * tau).cos() + (0.8 + sigma) / wd * (wd * tau).sin());
    let v = j["final"]["v"].as_f64().unwrap();
    assert!((v - exact).abs() < 1e-8, "v(12) = {v} vs {exact}");
    // Bad files are refused with the line and the reason, and nothing runs.
    for (name, text, says) in [
        (
            "nan.csv",
            "t,r\n0,0\n1,NaN\n",
            "line 3, column `r`: not a finite number",
        ),
        (
            "name.csv",
            "t,speed\n0,0\n1,1\n",
            "column `speed` is not an input of the model (inputs: r)",
        ),
        (
            "uneven.csv",
            "t,r\n0,0\n1,0\n2.5,1\n",
            "line 4: t = 2.5 s breaks the even spacing of 1 s",
        ),
        ("late.csv", "t,r\n1,0\n2,1\n", "the first row is at t = 1 s"),
    ] {
        let out = dir.join(format!("{name}.out.csv"));
        let (code, _, err) = bondcell(&[
            "simulate",
            "models/reference/pi_cruise.bg",
            "--t-end",
            "3",
            "--inputs",
            &file(name, text),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 2, "{name}: {err}");
        assert!(err.contains(says), "{name}: {err}");
        assert!(!out.exists(), "{name}: no output file");
    }
}

#[test]
fn simulate_writes_csv_and_json_with_the_analytic_answer() {
    let dir = std::env::temp_dir().join(format!("bondcell-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("rc.csv");
    let j = json(&[
        "simulate",
        "models/reference/parallel_rc_source.bg",
        "--t-end",
        "5",
        "--dt-out",
        "0.5",
        "--rtol",
        "1e-10",
        "--atol",
        "1e-12",
        "--out",
        csv.to_str().unwrap(),
        "--json",
    ]);
    let q5 = j["final"]["C1.q"].as_f64().unwrap();
    assert!((q5 - 2.98652).abs() < 1e-5, "q(5) = {q5}");
    assert_eq!(j["columns"][0]["name"], "t");
    let text = std::fs::read_to_string(&csv).unwrap();
    let header = text.lines().next().unwrap();
    assert!(header.starts_with("t,C1.q,"), "{header}");
    assert_eq!(text.lines().count(), 1 + 11);
    // A failed run leaves no file behind.
    let bad = dir.join("bad.csv");
    let (code, _, err) = bondcell(&[
        "simulate",
        "models/reference/dc_motor.bg",
        "--t-end",
        "1",
        "--set",
        "nope=1",
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(!bad.exists());
}

#[test]
fn usage_errors_exit_2_with_a_message() {
    let (code, _, err) = bondcell(&["check", "no/such/file.bg"]);
    assert_eq!(code, 2);
    assert!(err.contains("cannot read"), "{err}");
    let (code, _, _) = bondcell(&["simulate", "models/reference/dc_motor.bg", "--t-end", "-1"]);
    assert_eq!(code, 2);
    let (code, _, _) = bondcell(&["frobnicate"]);
    assert_eq!(code, 2);
    let (code, out, _) = bondcell(&["check", "--help"]);
    assert_eq!(code, 0);
    assert!(out.contains("Example"), "{out}");
}

#[test]
fn cycle_info_gives_the_published_figures() {
    let j = json(&["cycle", "info", "udds", "--json"]);
    assert_eq!(j["duration_s"], 1369.0);
    assert!((j["distance_km"].as_f64().unwrap() - 11.99).abs() < 0.01);
    assert!((j["max_speed_kmh"].as_f64().unwrap() - 91.25).abs() < 0.05);
    for key in ["name", "avg_speed_kmh", "idle_fraction"] {
        assert!(!j[key].is_null(), "{key}");
    }
    let (code, _, err) = bondcell(&["cycle", "info", "no-such-cycle"]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn cycle_files_refuse_implausible_speeds_a_unit_clash_and_a_start_before_zero() {
    // Issue 12, item 5.
    let dir = std::env::temp_dir().join(format!("bondcell-cyc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let huge = file("huge.csv", "t,v\n0,0\n1,1e300\n2,0\n");
    let (code, _, err) = bondcell(&["cycle", "info", &huge]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("line 3: speed 1e300 km/h is above 500 km/h"),
        "{err}"
    );
    // speed_mph is read in mph: 0 → 60 mph → 0 peaks at 96.56 km/h.
    let mph = file("mph.csv", "time,speed_mph\n0,0\n10,60\n20,0\n");
    let j = json(&["cycle", "info", &mph, "--json"]);
    assert!(
        (j["max_speed_kmh"].as_f64().unwrap() - 96.56064).abs() < 1e-9,
        "{j}"
    );
    let (code, _, err) = bondcell(&["cycle", "info", &mph, "--unit", "km/h"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("line 1: the speed column \"speed_mph\" is in mph"),
        "{err}"
    );
    let early = file("early.csv", "t,v\n-1,0\n1,10\n");
    let (code, _, err) = bondcell(&["cycle", "info", &early]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("line 2: the cycle starts at -1 s, before 0 s"),
        "{err}"
    );
    // The same checks where a run takes a cycle.
    let (code, _, err) = bondcell(&["vehicle", "--cycle", &huge]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("line 3:"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn vehicle_follows_eudc_with_energy_in_balance() {
    let dir = std::env::temp_dir().join(format!("bondcell-veh-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("eudc.csv");
    let j = json(&[
        "vehicle",
        "--cycle",
        "eudc",
        "--out",
        csv.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(j["trace_tolerance"]["violations"], 0);
    assert!(j["energy_balance_relative"].as_f64().unwrap() < 1e-6);
    assert!((j["distance_km"].as_f64().unwrap() - 6.955).abs() < 0.01);
    for key in ["rmsse_kmh", "iwr", "ascr", "er", "dr", "eer"] {
        assert!(j["drive_quality_j2951"][key].is_number(), "{key}");
    }
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(
        text.starts_with("t,v_cycle_kmh,v_kmh,gear,engine_rpm,T_ice,T_em,T_total,T_brake"),
        "{}",
        &text[..80]
    );
    assert_eq!(text.lines().count(), 1 + 4001);
}

fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let w = u32::from_be_bytes([bytes[16], bytes[17], bytes[18], bytes[19]]);
    let h = u32::from_be_bytes([bytes[20], bytes[21], bytes[22], bytes[23]]);
    (w, h)
}

#[test]
fn figures_drawings_and_plots_are_pictures_with_their_content() {
    let dir = std::env::temp_dir().join(format!("bondcell-fig-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let d = dir.to_str().unwrap();
    let (code, _, err) = bondcell(&["figure", "fig4", "--out", d]);
    assert_eq!(code, 0, "{err}");
    let svg = std::fs::read_to_string(dir.join("fig4.svg")).unwrap();
    assert!(
        svg.starts_with("<?xml") || svg.starts_with("<svg"),
        "{}",
        &svg[..60]
    );
    for series in ["engine", "cycle", "vehicle", "total", "ICE", "EM", "Fig. 4"] {
        assert!(svg.contains(series), "fig4 lacks {series}");
    }
    let png = dir.join("fig9.png");
    let (code, _, err) = bondcell(&[
        "draw",
        "models/fig9_extended_cell.bg",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(png_size(&std::fs::read(&png).unwrap()), (1600, 900));
    let svg = dir.join("fig9.svg");
    bondcell(&[
        "draw",
        "models/fig9_extended_cell.bg",
        "--out",
        svg.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.contains("C:C_cell")
            && text.contains("MSe:PWT")
            && text.contains("derivative causality"),
        "drawing lacks labels"
    );
    let csv = dir.join("rc.csv");
    bondcell(&[
        "simulate",
        "models/reference/parallel_rc_source.bg",
        "--t-end",
        "5",
        "--out",
        csv.to_str().unwrap(),
    ]);
    let plot = dir.join("rc.png");
    let (code, _, err) = bondcell(&[
        "plot",
        csv.to_str().unwrap(),
        "--y",
        "C1.q",
        "--out",
        plot.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(png_size(&std::fs::read(&plot).unwrap()), (1200, 800));
    let (code, _, err) = bondcell(&["plot", csv.to_str().unwrap(), "--y", "nope"]);
    assert_ne!(code, 0);
    assert!(err.contains("nope"), "{err}");
}

#[test]
fn the_main_job_writes_csv_summary_and_plot() {
    let dir = std::env::temp_dir().join(format!("bondcell-cell-{}", std::process::id()));
    let (code, _, err) = bondcell(&["cell", "--cycle", "udds", "--out", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("cell_udds.json")).unwrap())
            .unwrap();
    assert!(
        summary["max_speed_error_kmh"].as_f64().unwrap() < 0.01,
        "{summary}"
    );
    assert_eq!(summary["road"]["trace_tolerance"]["violations"], 0);
    let csv = std::fs::read_to_string(dir.join("cell_udds.csv")).unwrap();
    assert!(csv.starts_with(
        "t,v_cycle_kmh,v_road_kmh,v_cell_kmh,speed_error_kmh,T_pwt_road,T_pwt_cell,T_cell"
    ));
    assert_eq!(
        png_size(&std::fs::read(dir.join("cell_udds.png")).unwrap()),
        (1400, 1000)
    );
}

#[test]
fn cell_derive_prints_eq_5() {
    let j = json(&["cell", "derive", "--json"]);
    let law = j["law"].as_str().unwrap();
    assert!(
        law.starts_with("T_cell = ")
            && law.contains("T_pwt")
            && law.contains("J_cell")
            && law.contains("R_cell"),
        "{law}"
    );
    assert!(j["latex"].as_str().unwrap().contains("\\frac"));
    // issue 12, item 19: the paper's ḟ1cell in the drag term, and 165 N
    // against 165.62 N, said where eq. (5) is printed
    let notes: Vec<&str> = j["notes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    assert!(
        notes
            .iter()
            .any(|n| n.contains("ḟ1cell") && n.contains("speed")),
        "{notes:?}"
    );
    assert!(
        notes
            .iter()
            .any(|n| n.contains("165 N") && n.contains("165.62 N")),
        "{notes:?}"
    );
    let (code, out, _) = bondcell(&["cell", "derive"]);
    assert_eq!(code, 0);
    assert!(out.contains("165.62 N") && out.contains("ḟ1cell"), "{out}");
}

#[test]
fn fig6_shows_torques_on_the_cell_and_on_the_road() {
    let dir = std::env::temp_dir().join(format!("bondcell-fig6-{}", std::process::id()));
    let (code, _, err) = bondcell(&["figure", "fig6", "--out", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let svg = std::fs::read_to_string(dir.join("fig6.svg")).unwrap();
    for s in ["on the road", "on the cell", "cell machine", "Fig. 6"] {
        assert!(svg.contains(s), "fig6 lacks {s}");
    }
}

#[test]
fn the_controller_fmu_says_how_to_build_its_library() {
    let dir = std::env::temp_dir().join(format!("bondcell-cellfmu-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("cell.fmu");
    let (code, _, err) = bondcell(&[
        "export",
        "cell-fmu",
        "--out",
        out.to_str().unwrap(),
        "--lib",
        dir.join("missing.a").to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("cargo build --release -p bondcell-cellctl-c"),
        "{err}"
    );
    assert!(!out.exists(), "no FMU is left behind");
    let (code, _, err) = bondcell(&[
        "export",
        "cell-fmu",
        "--out",
        out.to_str().unwrap(),
        "--mode",
        "nope",
    ]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn a_model_file_that_is_not_utf8_is_refused_at_its_first_bad_byte() {
    let dir = std::env::temp_dir().join(format!("bondcell-utf8-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("latin1.bg");
    // `é` written in Latin-1 in a comment of line 2.
    std::fs::write(&path, b"Se F = 1\nR d = 1 # r\xE9sistance\nbond F -> d\n").expect("written");
    let (code, _, err) = bondcell(&["check", path.to_str().expect("path")]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(
            "latin1.bg:2:12: error: the file is not UTF-8: byte 0xE9 at line 2, byte offset 20"
        ),
        "{err}"
    );
    assert!(err.contains("  2 | R d = 1 # r\u{FFFD}sistance"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn simulate_refuses_flags_its_solver_does_not_take() {
    let m = "models/reference/dc_motor.bg";
    let (code, _, err) = bondcell(&["simulate", m, "--t-end", "1", "--step", "0.1"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--step does not apply: only --solver rk4"),
        "{err}"
    );
    for flag in ["--rtol", "--atol"] {
        let (code, _, err) = bondcell(&[
            "simulate", m, "--t-end", "1", "--solver", "rk4", flag, "1e-3",
        ]);
        assert_eq!(code, 2, "{err}");
        assert!(
            err.contains(&format!("{flag} does not apply: --solver rk4")),
            "{err}"
        );
    }
    let (code, _, err) = bondcell(&["simulate", m, "--t-end", "1", "--solver", "nonsense"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("possible values: auto, rk4, dopri5, stiff"),
        "{err}"
    );
    let (code, _, err) = bondcell(&["simulate", m, "--t-end", "1", "--rtol", "-1"]);
    assert_eq!(code, 2, "{err}");
    // The parent's flags go with the parent only.
    let (code, _, err) = bondcell(&["cell", "--cycle", "nonsense", "--period=-1", "derive"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("cannot be used with"), "{err}");
    let (code, _, err) = bondcell(&["draw", m, "--out", "/tmp/x.png", "--format", "svg"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--format svg does not apply to `/tmp/x.png`, a .png file"),
        "{err}"
    );
}

#[test]
fn simulate_columns_once_each_with_grid_times_printed_clean() {
    let (code, out, err) = bondcell(&[
        "simulate",
        "models/reference/dc_motor.bg",
        "--t-end",
        "0.03",
        "--dt-out",
        "0.002",
        "--outputs",
        "La.p,V.f,La.p,V.f",
    ]);
    assert_eq!(code, 0, "{err}");
    let mut lines = out.lines();
    assert_eq!(lines.next(), Some("t,La.p,J.p,V.f"));
    let times: Vec<&str> = lines.map(|l| l.split(',').next().unwrap_or("")).collect();
    // k·Δt as the decimals they stand for (9 × 0.002 is 0.018000000000000002 in binary).
    assert_eq!(times[9], "0.018");
    assert!(times.iter().all(|t| t.len() <= 5), "{times:?}");
    assert_eq!(times.len(), 16);
}

#[test]
fn file_inputs_that_are_missing_or_directories_exit_2() {
    for args in [
        vec!["plot", "no/such.csv", "--y", "a"],
        vec!["plot", "models", "--y", "a"],
        vec!["cycle", "info", "models"],
        vec!["vehicle", "--cycle", "models"],
        vec!["simulate", "no/such.bg", "--t-end", "1"],
    ] {
        let (code, _, err) = bondcell(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(!err.contains("Os {"), "{args:?}: {err}");
    }
}

#[test]
fn simulate_and_linearize_report_a_conflict_at_its_line() {
    let dir = std::env::temp_dir().join(format!("bondcell-conflict-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("two_sources.bg");
    std::fs::write(&path, "Se F = 1\nSe G = 2\n0 n\nbond F -> n\nbond G -> n\n").expect("written");
    let p = path.to_str().expect("path");
    for args in [
        vec!["simulate", p, "--t-end", "1"],
        vec!["linearize", p],
        vec!["equations", p],
    ] {
        let (code, _, err) = bondcell(&args);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(
            err.contains("two_sources.bg:3:1: error: causal conflict at `n`")
                && err.contains("(CAU-003)"),
            "{args:?}: {err}"
        );
        assert!(err.contains("  3 | 0 n"), "{err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_fatal_compliance_of_fig9_is_an_error_at_its_line() {
    let (code, _, err) = bondcell(&["check", "models/fig9_extended_cell.bg"]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains(
            "models/fig9_extended_cell.bg:39:1: error: C `C_cell` is in derivative causality"
        ),
        "{err}"
    );
    assert!(!err.contains("warning: C:C_cell"), "{err}");
    assert!(
        !err.contains("models/fig9_extended_cell.bg: error:"),
        "{err}"
    );
}

#[test]
fn explain_tells_what_rule_ids_and_terms_mean() {
    let (code, out, err) = bondcell(&["explain", "CAU-008"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.starts_with(
            "CAU-008: a storage element forced the other way is in derivative causality."
        ),
        "{out}"
    );
    assert!(out.lines().all(|l| l.chars().count() <= 78), "{out}");
    // Case does not matter; every term of the issue is known.
    for term in [
        "scap", "MTF", "MGY", "IWR", "ER", "DR", "EER", "cau-003", "_val", "Rs_val",
    ] {
        let (code, out, err) = bondcell(&["explain", term]);
        assert_eq!(code, 0, "{term}: {err}");
        assert!(out.len() > 60, "{term}: {out}");
    }
    let (_, out, _) = bondcell(&["explain", "EER"]);
    assert!(out.contains("1 - (1 + DR) / (1 + ER)"), "{out}");
    let (code, out, _) = bondcell(&["explain"]);
    assert_eq!(code, 0);
    assert_eq!(out.lines().filter(|l| l.starts_with("CAU-0")).count(), 10);
    let (code, _, err) = bondcell(&["explain", "CAU-099"]);
    assert_eq!(code, 2);
    assert!(err.contains("nothing is called `CAU-099`"), "{err}");
    // The helps say where to look.
    for cmd in [
        vec!["--help"],
        vec!["check", "--help"],
        vec!["cell", "--help"],
        vec!["vehicle", "--help"],
    ] {
        let (_, out, _) = bondcell(&cmd);
        assert!(out.contains("bondcell explain"), "{cmd:?}: {out}");
    }
}

#[test]
fn paper_and_equations_print_the_same_equations_for_every_paper_graph() {
    for name in [
        "fig1",
        "fig3_road",
        "fig5_cell",
        "fig8b_dc_machine",
        "fig9_fixed",
    ] {
        let (code, paper, err) = bondcell(&["paper", name]);
        assert_eq!(code, 0, "{name}: {err}");
        let file = format!("models/{name}.bg");
        let (code, eqs, err) = bondcell(&["equations", &file]);
        assert_eq!(code, 0, "{name}: {err}");
        assert!(
            eqs.lines().count() >= 1 && eqs.contains("d("),
            "{name}: {eqs}"
        );
        assert!(
            paper.contains(&eqs),
            "{name}: paper\n{paper}\nequations\n{eqs}"
        );
        for flag in ["--latex", "--bonds"] {
            let (_, p, _) = bondcell(&["paper", name, flag]);
            let (_, e, _) = bondcell(&["equations", &file, flag]);
            assert!(p.contains(&e), "{name} {flag}");
        }
    }
    // Fig. 8(b): the power of Se1 goes through GY1 to the shaft, so the
    // back-EMF K_T·ω opposes the supply voltage and the torque K_T·i
    // drives the shaft (the paper's text on Fig. 8b).
    let (_, eqs, _) = bondcell(&["equations", "models/fig8b_dc_machine.bg"]);
    // (Terms print in the expression pool's order; J1, merged, divides
    // the shaft's equation by 1 + J1/J_cell.)
    assert!(
        eqs.contains("d(Ls.p)/dt = V_s - Rs_val*Ls.p/Ls_val - K_T*I1cell.p/J_cell"),
        "{eqs}"
    );
    assert!(eqs.contains("d(I1cell.p)/dt = K_T*Ls.p/Ls_val - "), "{eqs}");
    // Fig. 9 as drawn has no equations, from either.
    let (code, paper, _) = bondcell(&["paper", "fig9_extended_cell"]);
    assert_eq!(code, 1);
    assert!(paper.contains("No state equations"), "{paper}");
    let (code, _, _) = bondcell(&["equations", "models/fig9_extended_cell.bg"]);
    assert_eq!(code, 1);
    let (code, _, err) = bondcell(&["paper", "fig2"]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn simulate_json_gives_each_variable_its_unit() {
    let j = json(&[
        "simulate",
        "models/reference/dc_motor.bg",
        "--t-end",
        "1",
        "--json",
    ]);
    let cols = j["columns"].as_array().expect("columns");
    let unit = |name: &str| {
        cols.iter()
            .find(|c| c["name"] == name)
            .map(|c| c["unit"].clone())
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    // Electrical on the armature, rotational past the gyrator K [N*m/A].
    assert_eq!(unit("t"), "s");
    assert_eq!(unit("La.p"), "V*s");
    assert_eq!(unit("V.e"), "V");
    assert_eq!(unit("Ra.f"), "A");
    assert_eq!(unit("J.p"), "N*m*s");
    assert_eq!(unit("b.f"), "rad/s");
    assert!(cols.iter().all(|c| c["unit"] != "SI"), "{cols:?}");
}

#[test]
fn unit_applies_to_csv_cycles_only() {
    for args in [
        vec!["cycle", "info", "udds", "--unit", "mph"],
        vec!["vehicle", "--cycle", "hwfet", "--unit", "m/s"],
        vec!["cell", "--cycle", "udds", "--unit", "km/h"],
    ] {
        let (code, _, err) = bondcell(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains("--unit does not apply to"), "{args:?}: {err}");
    }
    let (code, _, err) = bondcell(&["cycle", "info", "x.csv", "--unit", "furlong"]);
    assert_eq!(code, 2);
    assert!(err.contains("possible values: m/s, km/h, mph"), "{err}");
    // A CSV file in mph reads as mph.
    let dir = std::env::temp_dir().join(format!("bondcell-mph-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("ramp.csv");
    std::fs::write(&path, "t,speed\n0,0\n10,10\n20,10\n").expect("written");
    let j = json(&[
        "cycle",
        "info",
        path.to_str().expect("path"),
        "--unit",
        "mph",
        "--json",
    ]);
    let max = j["max_speed_kmh"].as_f64().expect("max");
    assert!((max - 16.09344).abs() < 1e-9, "{max}");
    std::fs::remove_dir_all(&dir).ok();
}

// ---- bondcell dyno (issue 17) ----

#[test]
fn dyno_coastdown_recovers_the_synthetic_prius_and_writes_its_plots() {
    let dir = std::env::temp_dir().join(format!("bondcell-dyno-cd-{}", std::process::id()));
    let j = json(&[
        "dyno",
        "coastdown",
        "--synthetic",
        "--out",
        dir.to_str().unwrap(),
        "--json",
    ]);
    // 24.153 lbf / 0.33502 lbf/mph / 0.014096 lbf/mph²: the force within
    // max(1 %, 9.8 N) at every tabulated speed.
    let truth = &j["truth"];
    for row in j["force_n"].as_array().unwrap() {
        let v = row["v_kmh"].as_f64().unwrap() / 3.6;
        let t = truth["a_n"].as_f64().unwrap()
            + truth["b_n_per_mps"].as_f64().unwrap() * v
            + truth["c_n_per_mps2"].as_f64().unwrap() * v * v;
        let f = row["force_n"].as_f64().unwrap();
        assert!(
            (f - t).abs() <= (0.01 * t).max(9.8),
            "{f} vs {t} N at {} m/s",
            v
        );
    }
    assert!(j["uncertainty"]["a_n"].as_f64().unwrap() > 0.0);
    assert!((j["a_lbf"].as_f64().unwrap() - 24.15).abs() < 1.0);
    // The written log fits to the same numbers from the file.
    let csv = dir.join("coastdown_synthetic.csv");
    let k = json(&[
        "dyno",
        "coastdown",
        csv.to_str().unwrap(),
        "--mass",
        "1530.9",
        "--json",
    ]);
    assert!((k["a_n"].as_f64().unwrap() - j["a_n"].as_f64().unwrap()).abs() < 0.1);
    for png in ["coastdown_runs.png", "coastdown_force.png"] {
        assert_eq!(
            png_size(&std::fs::read(dir.join(png)).unwrap()),
            (1400, 1000)
        );
    }
}

#[test]
fn dyno_coastdown_of_a_vehicle_file_recovers_its_road_load() {
    // vehicles/paper_hev.toml: k·M·g = 0.013·1300·9.8 = 165.62 N, B = 0,
    // ½ρ·Cw·A = 0.48 N·s²/m²; its test mass is the default --mass.
    let j = json(&[
        "dyno",
        "coastdown",
        "--synthetic",
        "--vehicle",
        "vehicles/paper_hev.toml",
        "--json",
    ]);
    assert_eq!(j["test_mass_kg"].as_f64().unwrap(), 1300.0);
    for row in j["force_n"].as_array().unwrap() {
        let v = row["v_kmh"].as_f64().unwrap() / 3.6;
        let t = 0.013 * 1300.0 * 9.8 + 0.48 * v * v;
        let f = row["force_n"].as_f64().unwrap();
        assert!(
            (f - t).abs() <= (0.01 * t).max(9.8),
            "{f} vs {t} N at {v} m/s"
        );
    }
    let (code, _, err) = bondcell(&[
        "dyno",
        "coastdown",
        "--synthetic",
        "--set",
        "cell.inertia=1 kg m^2",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("has no cell"), "{err}");
}

#[test]
fn dyno_coastdown_names_the_bad_line() {
    let dir = std::env::temp_dir().join(format!("bondcell-dyno-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.csv");
    std::fs::write(&file, "run,t,v_kmh\n1,0,120\n1,0.1,NaN\n").unwrap();
    let (code, _, err) = bondcell(&[
        "dyno",
        "coastdown",
        file.to_str().unwrap(),
        "--mass",
        "1300",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("line 3: `v_kmh` is NaN"), "{err}");
    let (code, _, err) = bondcell(&["dyno", "coastdown", file.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("NaN") || err.contains("--mass"), "{err}");
}

#[test]
fn dyno_identify_recovers_the_table_ii_machine_from_a_noisy_udds_log() {
    let j = json(&[
        "dyno",
        "identify",
        "--synthetic",
        "--constant",
        "2",
        "--json",
    ]);
    let jc = j["inertia_kg_m2"]["value"].as_f64().unwrap();
    assert!((jc / 0.252 - 1.0).abs() < 0.01, "{jc}");
    let ci = j["inertia_kg_m2"]["ci95"].as_array().unwrap();
    assert!(ci[0].as_f64().unwrap() < jc && jc < ci[1].as_f64().unwrap());
    for p in j["loss_curve"].as_array().unwrap().iter().skip(1) {
        let (l, t) = (
            p["loss_nm"].as_f64().unwrap(),
            p["truth_nm"].as_f64().unwrap(),
        );
        assert!((l / t - 1.0).abs() < 0.05, "{l} vs {t}");
    }
}

#[test]
fn dyno_verify_passes_every_check_on_the_paper_cell_with_its_torque_sensor() {
    let j = json(&["dyno", "verify", "--json"]);
    assert_eq!(j["passed"], true, "{j}");
    let checks = j["checks"].as_array().unwrap();
    let sections: Vec<&str> = checks
        .iter()
        .map(|c| c["section"].as_str().unwrap())
        .collect();
    for s in [
        "1066.250", "1066.255", "1066.260", "1066.245", "1066.270", "1066.275",
    ] {
        assert!(sections.contains(&s), "{s} missing: {sections:?}");
    }
    for c in checks {
        let (m, l) = (
            c["measured"].as_f64().unwrap(),
            c["limit"].as_f64().unwrap(),
        );
        assert!(m.abs() <= l && c["passed"] == true, "{c}");
    }
    let (code, _, err) = bondcell(&["dyno", "verify", "--mode", "nope"]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown mode `nope`"), "{err}");
}

#[test]
fn dyno_set_load_takes_the_coastdown_report_and_the_vehicle_drag_out_in_two_coastdowns() {
    let dir = std::env::temp_dir().join(format!("bondcell-dyno-set-{}", std::process::id()));
    let d = dir.to_str().unwrap();
    let (code, _, err) = bondcell(&["dyno", "coastdown", "--synthetic", "--out", d]);
    assert_eq!(code, 0, "{err}");
    let report = dir.join("coastdown.json");
    let j = json(&[
        "dyno",
        "set-load",
        "--coastdown",
        report.to_str().unwrap(),
        "--drag",
        "3,0.05,0.0002",
        "--out",
        d,
        "--json",
    ]);
    assert_eq!(j["converged"], true, "{j}");
    let its = j["iterations"].as_array().unwrap();
    assert!(its.len() <= 5 && its.len() == 2, "{}", its.len());
    assert!(its[0]["worst_error_n"].as_f64().unwrap() > 10.0);
    assert!(its[1]["worst_error_n"].as_f64().unwrap() < 10.0);
    // Reference speeds inside the fitted 15…115 km/h: 20…110 km/h.
    assert_eq!(j["reference_kmh"].as_array().unwrap().len(), 10);
    // 3 N·m of drag at r_w = 0.32 m comes off A: 9.4 N.
    let set_a = j["set"]["a_n"].as_f64().unwrap();
    let target_a = j["target"]["a_n"].as_f64().unwrap();
    assert!(
        (target_a - set_a - 3.0 / 0.32).abs() < 0.3,
        "{target_a} − {set_a}"
    );
    // The cell file written is the shipped one with [cell.road_load_set];
    // `dyno verify` on it programs those coefficients.
    let cell = dir.join("set_cell.toml");
    let text = std::fs::read_to_string(&cell).unwrap();
    assert!(text.starts_with("# The test cell of Table II"), "{text}");
    assert!(text.contains("[cell.road_load_set]"), "{text}");
    let v = json(&["dyno", "verify", "--cell", cell.to_str().unwrap(), "--json"]);
    let programmed = v["cell"]["target"]["a_n"].as_f64().unwrap();
    assert_eq!(v["cell"]["target"]["mass_kg"], j["mass_kg"]);
    assert!(
        (programmed - set_a).abs() < 1e-9 * set_a.abs(),
        "{programmed} vs {set_a}"
    );
    // Setting it again replaces the table rather than adding a second one.
    let (code, _, err) = bondcell(&[
        "dyno",
        "set-load",
        "--cell",
        cell.to_str().unwrap(),
        "--out",
        d,
    ]);
    assert_eq!(code, 0, "{err}");
    let again = std::fs::read_to_string(&cell).unwrap();
    assert_eq!(again.matches("[cell.road_load_set]").count(), 1, "{again}");
    let (code, _, err) = bondcell(&["dyno", "set-load", "--target", "1,2"]);
    assert_eq!(code, 2);
    assert!(err.contains("three numbers"), "{err}");
    let (code, _, err) = bondcell(&["dyno", "set-load", "--drag=-1,0,0"]);
    assert_eq!(code, 2);
    assert!(err.contains("not negative"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_writes_its_outputs_as_one_set_or_none() {
    // Issue 12, item 7: the last file of `dyno coastdown`'s set cannot be
    // put in place (a directory holds its name): none of the others is
    // left, nor any temporary.
    let dir = std::env::temp_dir().join(format!("bondcell-set-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("coastdown_force.png")).unwrap();
    let d = dir.to_str().unwrap();
    let (code, _, err) = bondcell(&["dyno", "coastdown", "--synthetic", "--out", d]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("coastdown_force.png") && err.contains("none of"),
        "{err}"
    );
    let mut left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["coastdown_force.png"], "{err}");
    // With the way clear, the whole set.
    std::fs::remove_dir(dir.join("coastdown_force.png")).unwrap();
    let (code, _, err) = bondcell(&["dyno", "coastdown", "--synthetic", "--out", d]);
    assert_eq!(code, 0, "{err}");
    let mut all: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    all.sort();
    assert_eq!(
        all,
        [
            "coastdown.json",
            "coastdown_force.png",
            "coastdown_runs.png",
            "coastdown_synthetic.csv"
        ]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn figure_reads_the_rig_file_and_refuses_a_bad_one_before_running() {
    // A bad override of Table III's rig: refused with its key path, exit 2,
    // before the rig runs.
    let (code, _, err) = bondcell(&[
        "figure",
        "fig11",
        "--set",
        "rig.shaft.inertia=-1 kg m^2",
        "--out",
        std::env::temp_dir().to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("`rig.shaft.inertia`") && err.contains("greater than zero"),
        "{err}"
    );
    // The rig flags do not apply to the other figures.
    let (code, _, err) = bondcell(&["figure", "fig4", "--rig", "cells/rig_2kw.toml"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("fig11 and fig12 only"), "{err}");
}

#[test]
fn the_power_split_draws_its_planetary_set_and_writes_its_shafts() {
    let dir = std::env::temp_dir().join(format!("bondcell-split-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let svg = dir.join("prius.svg");
    let (code, _, err) = bondcell(&[
        "draw",
        "vehicles/prius_2004.toml",
        "--out",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&svg).unwrap();
    for label in [
        "TF:carrier_tf",
        "TF:sun_tf",
        "TF:ring_tf",
        "MSe:MG1",
        "MSe:EM",
    ] {
        assert!(text.contains(label), "the drawing lacks {label}");
    }
    let csv = dir.join("prius.csv");
    let (code, out, err) = bondcell(&[
        "vehicle",
        "--vehicle",
        "vehicles/prius_2004.toml",
        "--cycle",
        "eudc",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("generator"), "{out}");
    let header = std::fs::read_to_string(&csv).unwrap();
    let header = header.lines().next().unwrap().to_string();
    for column in [
        "w_engine",
        "w_mg1",
        "w_mg2",
        "w_ring",
        "T_engine",
        "T_mg1",
        "T_mg2",
        "engine_on",
    ] {
        assert!(
            header.split(',').any(|c| c == column),
            "no {column} in {header}"
        );
    }
}

/// `linearize --bode` against the closed forms of the two channels: the
/// cell of Fig. 5, `T_pwt → w`, `H = 1/(J·s + R)`; the PI cruise control,
/// `r → v`, `H = (kp·s + ki)/(m·s² + (b + kp)·s + ki)`.
#[test]
fn bode_of_a_model_matches_its_transfer_function() {
    let dir = std::env::temp_dir().join(format!("bondcell-bode-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    type Closed = fn(f64) -> (f64, f64);
    let cases: [(&str, &str, &str, Closed); 2] = [
        ("models/fig5_cell.bg", "T_pwt", "w", |w| {
            let (j, r) = (0.252, 1.2);
            (
                1.0 / (r * r + j * j * w * w).sqrt(),
                -(j * w / r).atan().to_degrees(),
            )
        }),
        ("models/reference/pi_cruise.bg", "r", "v", |w| {
            let (m, b, kp, ki) = (1000.0, 50.0, 800.0, 200.0);
            // numerator ki + j·kp·w, denominator ki − m·w² + j·(b + kp)·w
            let (nr, ni, dr, di) = (ki, kp * w, ki - m * w * w, (b + kp) * w);
            let mag = (nr * nr + ni * ni).sqrt() / (dr * dr + di * di).sqrt();
            (mag, (ni.atan2(nr) - di.atan2(dr)).to_degrees())
        }),
    ];
    for (model, u, y, closed) in cases {
        let png = dir.join(format!("{u}.png"));
        let (code, out, err) = bondcell(&[
            "linearize",
            model,
            "--bode",
            "--input",
            u,
            "--output",
            y,
            "--out",
            png.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{out}{err}");
        assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
        let csv = std::fs::read_to_string(png.with_extension("csv")).unwrap();
        let mut rows = 0;
        for line in csv.lines().skip(1) {
            let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            let (mag, phase) = closed(v[0]);
            assert!(
                (v[2] / mag - 1.0).abs() < 1e-9,
                "{model} at {} rad/s: |H| {} vs {mag}",
                v[0],
                v[2]
            );
            assert!(
                (v[4] - phase).abs() < 1e-7,
                "{model} at {} rad/s: phase {} vs {phase}",
                v[0],
                v[4]
            );
            rows += 1;
        }
        assert_eq!(rows, 400);
    }
    // Flags that only mean something with --bode, and a channel not named.
    let (code, _, _) = bondcell(&["linearize", "models/fig5_cell.bg", "--output", "w"]);
    assert_eq!(code, 2);
    let (code, _, err) = bondcell(&[
        "linearize",
        "models/fig5_cell.bg",
        "--bode",
        "--output",
        "w",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--input U"), "{err}");
    let (code, _, err) = bondcell(&[
        "linearize",
        "models/fig5_cell.bg",
        "--bode",
        "--input",
        "nope",
        "--output",
        "w",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no input `nope`"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `cell` warns where the stability map calls its controller unstable on
/// a compliant shaft (issue 19): the default virtual-vehicle gains (kp 50,
/// ki 2500) sensorless at 1 kHz between 5.6·10² and 3.2·10³ N·m/rad; the
/// two-mass controller and the torque sensor nowhere on the map.
#[test]
fn cell_warns_when_its_controller_is_unstable_on_a_compliant_shaft() {
    let dir = std::env::temp_dir().join(format!("bondcell-warn-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("creep.csv");
    std::fs::write(&path, "t,speed\n0,0\n1,2\n2,2\n").unwrap();
    let cycle = path.to_str().unwrap();
    let warning = |extra: &[&str]| {
        let mut args = vec!["cell", "--cycle", cycle, "--json"];
        args.extend_from_slice(extra);
        let (code, out, err) = bondcell(&args);
        assert_eq!(code, 0, "{args:?}: {err}");
        let j: serde_json::Value = serde_json::from_str(&out).unwrap();
        (j["stability_warning"].clone(), err)
    };
    let (w, err) = warning(&["--observer", "0.005"]);
    let text = w.as_str().unwrap_or_default();
    assert!(
        text.contains("sensorless") && text.contains("5.62e2–3.16e3 N·m/rad"),
        "{w}"
    );
    assert!(
        err.contains("warning: at 1000 Hz the virtual vehicle"),
        "{err}"
    );
    assert!(warning(&["--observer", "0.005", "--mode", "two-mass"])
        .0
        .is_null());
    assert!(warning(&[]).0.is_null());
    let _ = std::fs::remove_dir_all(&dir);
}
