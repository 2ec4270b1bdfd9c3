//! A sweep spec read and expanded: the number of runs of grids, lists,
//! samples and cycles; the Latin hypercube's one sample per stratum; run
//! ids that name the job; specs refused at their place.

use std::collections::HashSet;

use bondcell_sweep::spec::Lhs;
use bondcell_sweep::{expand, expand::latin_hypercube, Job, ParamValue, SweepSpec};

fn spec(text: &str) -> SweepSpec {
    SweepSpec::parse("sweep.toml", text).unwrap_or_else(|e| panic!("{e}"))
}

fn refusal(text: &str) -> String {
    match SweepSpec::parse("sweep.toml", text) {
        Ok(s) => panic!("accepted: {s:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn runs_are_every_combination_of_cycles_grid_list_and_samples() {
    let s = spec(
        r#"
vehicle = "vehicles/paper_hev.toml"
cycles = ["udds", "hwfet"]
[grid]
"vehicle.test_mass" = ["1300 kg", "1400 kg", "1500 kg"]
"driver.kp" = [1, 2]
[[list]]
"road_load.a" = "24 lbf"
[[list]]
"road_load.a" = "30 lbf"
"road_load.b" = "0.3 lbf/mph"
[lhs]
samples = 5
seed = 3
ranges = { "battery.initial_soc" = [0.5, 0.7] }
"#,
    );
    let runs = expand(&s);
    assert_eq!(runs.len(), 2 * 3 * 2 * 2 * 5);
    // Distinct jobs, distinct ids.
    let ids: HashSet<&str> = runs.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(ids.len(), runs.len());
    // The last grid parameter fastest, the cycle slowest.
    assert_eq!(runs[0].cycle.as_deref(), Some("udds"));
    assert_eq!(runs[runs.len() - 1].cycle.as_deref(), Some("hwfet"));
    let kp = |i: usize| runs[i].params[1].1.clone();
    assert_eq!(kp(0), ParamValue::Number(1.0));
    assert_eq!(kp(2 * 5), ParamValue::Number(2.0));
    // Each run's overrides are its parameters, as --set takes them.
    let Job::Vehicle(v) = &runs[0].job else {
        panic!("a vehicle job")
    };
    assert_eq!(v.set[0], "vehicle.test_mass=1300 kg");
    assert_eq!(v.set[1], "driver.kp=1");
    assert_eq!(v.set[2], "road_load.a=24 lbf");
    assert!(v.set[3].starts_with("battery.initial_soc=0."));
}

#[test]
fn a_spec_without_variations_is_one_run_per_cycle_and_ids_are_stable() {
    let s = spec("model = \"m.bg\"\nt_end = 2\n[set]\nR_val = 3\n");
    let runs = expand(&s);
    assert_eq!(runs.len(), 1);
    assert!(runs[0].params.is_empty());
    // The id is a hash of what runs: the same spec read again gives it,
    // a different value another. (Its value is fixed, not a function of
    // the Rust version: a table must stay resumable.)
    assert_eq!(
        expand(&spec("model = \"m.bg\"\nt_end = 2\nset = { R_val = 3 }\n"))[0].id,
        runs[0].id
    );
    assert_ne!(
        expand(&spec("model = \"m.bg\"\nt_end = 2\nset = { R_val = 4 }\n"))[0].id,
        runs[0].id
    );
    assert_eq!(runs[0].id.len(), 16);
    let v = spec("vehicle = \"v.toml\"\n");
    assert_eq!(expand(&v).len(), 1);
    assert_eq!(expand(&v)[0].cycle.as_deref(), Some("udds"));
}

/// A vehicle or cell sweep's `solver`, `step`, `backend` and
/// `check_accuracy` are its jobs' path; the default path leaves the run
/// ids as they were before jobs had one (tables stay resumable).
#[test]
fn vehicle_and_cell_sweeps_carry_the_run_path() {
    use bondcell_sweep::{Evaluation, Integrator, PathChoice};
    let path_of = |text: &str| match &expand(&spec(text))[0].job {
        Job::Vehicle(v) => v.path,
        Job::Cell(c) => c.path,
        Job::Model(_) => panic!("a model job"),
    };
    assert_eq!(
        path_of("vehicle = \"v.toml\"\nsolver = \"rk4\"\nstep = 0.005\ncheck_accuracy = true\n"),
        PathChoice {
            integrator: Integrator::Rk4 { step: Some(0.005) },
            evaluation: Evaluation::Auto,
            check_accuracy: true,
        }
    );
    assert_eq!(
        path_of("cell = \"c.toml\"\nsolver = \"dopri5\"\nbackend = \"interpreter\"\n"),
        PathChoice {
            integrator: Integrator::Dopri5,
            evaluation: Evaluation::Interpreter,
            check_accuracy: false,
        }
    );
    let id = |text: &str| expand(&spec(text))[0].id.clone();
    let plain = id("vehicle = \"v.toml\"\n");
    assert_eq!(
        id("vehicle = \"v.toml\"\nsolver = \"auto\"\nbackend = \"auto\"\n"),
        plain
    );
    assert_ne!(id("vehicle = \"v.toml\"\nsolver = \"dopri5\"\n"), plain);
    // The id of the default path, as tables written before paths hold it.
    assert_eq!(plain, "17bcbbc5a70d18d4");
}

/// Each range cut into n strata holds exactly one sample in each, for
/// every range, and the same seed gives the same samples.
#[test]
fn latin_hypercube_samples_each_stratum_of_each_range_once() {
    for (n, seed) in [(1, 0), (2, 5), (7, 1), (64, 42), (500, 9)] {
        let lhs = Lhs {
            samples: n,
            seed,
            ranges: vec![
                (
                    "a".into(),
                    ParamValue::Number(-1.0),
                    ParamValue::Number(3.0),
                ),
                (
                    "b".into(),
                    ParamValue::Text("1200 kg".into()),
                    ParamValue::Text("1600 kg".into()),
                ),
            ],
        };
        let samples = latin_hypercube(&lhs);
        assert_eq!(samples.len(), n);
        assert_eq!(samples, latin_hypercube(&lhs), "seeded");
        for (d, (lo, hi, unit)) in [(0, (-1.0, 3.0, "")), (1, (1200.0, 1600.0, " kg"))] {
            let mut hit = vec![0; n];
            for s in &samples {
                let x = match &s[d].1 {
                    ParamValue::Number(x) => *x,
                    ParamValue::Text(t) => t
                        .strip_suffix(unit)
                        .and_then(|x| x.parse().ok())
                        .unwrap_or_else(|| panic!("`{t}`")),
                };
                assert!((lo..hi).contains(&x), "{x} outside [{lo}, {hi})");
                let k = ((x - lo) / (hi - lo) * n as f64).floor() as usize;
                hit[k] += 1;
            }
            assert!(
                hit.iter().all(|&h| h == 1),
                "n = {n}, dimension {d}: {hit:?}"
            );
        }
    }
    // Another seed, other samples; the dimensions are not in lockstep.
    let l = |seed| Lhs {
        samples: 16,
        seed,
        ranges: vec![
            ("a".into(), ParamValue::Number(0.0), ParamValue::Number(1.0)),
            ("b".into(), ParamValue::Number(0.0), ParamValue::Number(1.0)),
        ],
    };
    assert_ne!(latin_hypercube(&l(1)), latin_hypercube(&l(2)));
    let s = latin_hypercube(&l(1));
    assert!(s.iter().any(|p| {
        let (ParamValue::Number(a), ParamValue::Number(b)) = (&p[0].1, &p[1].1) else {
            return false;
        };
        (a * 16.0).floor() != (b * 16.0).floor()
    }));
}

#[test]
fn bad_specs_are_refused_at_their_line_and_column_with_the_reason() {
    let cases = [
        // An unknown key, with the nearest one.
        (
            "model = \"m.bg\"\nt_end = 1\ngrdi = { R = [1] }\n",
            "sweep.toml:3:8: `grdi`: unknown key (did you mean `grid`?)",
        ),
        // No base run.
        ("t_end = 1\n", "the base run"),
        // A model sweep needs its end time.
        ("model = \"m.bg\"\n", "missing: t_end"),
        // A model's parameters are numbers.
        (
            "model = \"m.bg\"\nt_end = 1\n[grid]\nR = [1, \"2 ohm\"]\n",
            "sweep.toml:4:9: `grid.R`: expected a number",
        ),
        // A grid of nothing.
        (
            "vehicle = \"v.toml\"\n[grid]\nm = []\n",
            "sweep.toml:3:5: `grid.m`: no value",
        ),
        // A parameter varied twice.
        (
            "vehicle = \"v.toml\"\n[grid]\nm = [1]\n[lhs]\nsamples = 2\nranges = { m = [1, 2] }\n",
            "`m` is already given by `grid`",
        ),
        // A range upside down, and ends in two units.
        (
            "vehicle = \"v.toml\"\n[lhs]\nsamples = 2\nranges = { m = [2, 1] }\n",
            "sweep.toml:4:16: `lhs.ranges.m`: the low end 2 is not below the high end 1",
        ),
        (
            "vehicle = \"v.toml\"\n[lhs]\nsamples = 2\nranges = { m = [\"1 kg\", \"2 lb\"] }\n",
            "different units",
        ),
        // Samples that are not a count.
        (
            "vehicle = \"v.toml\"\n[lhs]\nsamples = 2.5\nranges = { m = [1, 2] }\n",
            "sweep.toml:3:11: `lhs.samples`: must be a whole number",
        ),
        // A key of model runs on a vehicle sweep.
        (
            "vehicle = \"v.toml\"\nt_end = 3\n",
            "sweep.toml:2:9: `t_end`: does not apply",
        ),
        // A solver that does not exist.
        (
            "model = \"m.bg\"\nt_end = 1\nsolver = \"euler\"\n",
            "`euler` is not one of auto, rk4, dopri5, stiff",
        ),
        // A run path that does not exist, or a step without RK4.
        (
            "vehicle = \"v.toml\"\nsolver = \"euler\"\n",
            "`euler` is not one of auto, rk4, dopri5, stiff",
        ),
        (
            "cell = \"c.toml\"\nbackend = \"gpu\"\n",
            "`gpu` is not one of auto, native, jit, interpreter",
        ),
        (
            "vehicle = \"v.toml\"\nstep = 0.01\n",
            "sweep.toml:2:8: `step`: is RK4's",
        ),
        (
            "vehicle = \"v.toml\"\nsolver = \"rk4\"\nstep = -1\n",
            "`step`",
        ),
        // A parameter named as a column of the table.
        (
            "vehicle = \"v.toml\"\n[grid]\ncycle = [1]\n",
            "sweep.toml:2:1: `grid`: `cycle` names a column of the table itself",
        ),
        // Not TOML.
        ("model = \n", "sweep.toml:1:"),
    ];
    for (text, want) in cases {
        let got = refusal(text);
        assert!(
            got.contains(want),
            "{text:?}\n  got:  {got}\n  want: {want}"
        );
    }
}

#[test]
fn a_spec_from_json_reads_as_the_same_toml() {
    let json = serde_json::json!({
        "model": "models/reference/dc_motor.bg",
        "t_end": 1.5,
        "grid": {"V0": [1.0, 2.0], "k": [0.1, 0.2, 0.3]},
        "lhs": {"samples": 4, "seed": 2, "ranges": {"Ra_val": [0.5, 2.0]}},
        "keep": ["final.J.p"],
    });
    let from_json = SweepSpec::from_json("<dict>", &json).expect("reads");
    let from_toml = spec(
        "model = \"models/reference/dc_motor.bg\"\nt_end = 1.5\nkeep = [\"final.J.p\"]\n[grid]\nV0 = [1.0, 2.0]\nk = [0.1, 0.2, 0.3]\n[lhs]\nsamples = 4\nseed = 2\nranges = { Ra_val = [0.5, 2.0] }\n",
    );
    assert_eq!(from_json, from_toml);
    assert_eq!(expand(&from_json).len(), 2 * 3 * 4);
    let bad = serde_json::json!({"model": "m.bg", "t_end": 1, "grid": {"R": "1"}});
    let e = SweepSpec::from_json("<dict>", &bad)
        .expect_err("refused")
        .to_string();
    assert!(
        e.contains("<dict>:") && e.contains("`grid.R`: expected an array"),
        "{e}"
    );
}
