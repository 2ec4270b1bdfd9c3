//! The coastdown fit against the documented synthetic generator (known
//! A/B/C, effective mass, wind gusts, 0.1 km/h speed noise, 10 Hz, 16
//! runs), and its refusals of bad logs with the line named.

use bondcell_dyno::{
    fit_coastdown, CoastdownLog, FitError, FitOptions, LogError, RoadLoad, SyntheticCoastdown,
};

/// The largest error of the fitted force over 15–115 km/h against
/// max(1 %, 9.8 N), as a fraction of the allowance (≤ 1 passes).
fn worst_error(fit: &RoadLoad, truth: &RoadLoad) -> (f64, f64) {
    let mut worst: (f64, f64) = (0.0, 0.0);
    for i in 0..=100 {
        let v = (15.0 + i as f64) / 3.6;
        let allowance = (0.01 * truth.force(v)).max(9.8);
        let share = (fit.force(v) - truth.force(v)).abs() / allowance;
        if share > worst.0 {
            worst = (share, v * 3.6);
        }
    }
    worst
}

fn prius() -> (RoadLoad, FitOptions) {
    // The 2016 Prius target (EPA test car list), ETW 3375 lb.
    (
        RoadLoad::from_imperial(24.153, 0.33502, 0.014096),
        FitOptions::new(3375.0 * 0.453_592_37),
    )
}

#[test]
fn sixteen_gusty_noisy_runs_give_the_road_load_within_one_percent_or_9_8_n() {
    let (truth, options) = prius();
    let log = SyntheticCoastdown::new(truth, options.effective_mass()).generate();
    // Through the CSV, as a user's file would come.
    let log = CoastdownLog::parse(&log.to_csv()).unwrap();
    let fit = fit_coastdown(&log, &options).unwrap();
    let (share, at) = worst_error(&fit.corrected, &truth);
    eprintln!(
        "fit {:?} truth {truth:?}: worst {:.1} % of the allowance at {at:.0} km/h, rms {:.3} km/h, σ {:?}",
        fit.corrected,
        100.0 * share,
        fit.rms_residual_kmh,
        fit.std_error
    );
    assert!(share <= 1.0, "{:.2} of the allowance at {at} km/h", share);
    // The residual is the logged noise (0.1 km/h) plus what the gusts leave.
    assert!(fit.rms_residual_kmh > 0.09 && fit.rms_residual_kmh < 0.3);
    // The jackknife band covers the truth at 80 km/h (3σ).
    let v = 80.0 / 3.6;
    let gap = (fit.corrected.force(v) - truth.force(v)).abs();
    assert!(
        gap < 3.0 * fit.force_std_error(v) + 2.0,
        "{gap} N vs σ {}",
        fit.force_std_error(v)
    );
}

#[test]
fn the_paper_car_and_a_logged_headwind_are_recovered_too() {
    // Table I (vehicles/paper_hev.toml): A = 0.013·1300·9.8, B = 0,
    // C = ½·1.2·0.4·2; M_e = 1.03·1300.
    let car = bondcell_spec::paper_hev();
    let (a, b, c) = car.road_coefficients();
    let truth = RoadLoad::new(a, b, c);
    let options = FitOptions::new(car.body.test_mass);
    let mut gen = SyntheticCoastdown::new(truth, options.effective_mass());
    gen.log_wind = true;
    gen.mean_wind_ms = 4.0;
    gen.seed = 11;
    let fit = fit_coastdown(&gen.generate(), &options).unwrap();
    let (share, at) = worst_error(&fit.corrected, &truth);
    assert!(share <= 1.0, "{share} at {at} km/h: {:?}", fit.corrected);
    assert!(fit.runs[0].wind > 3.0 && fit.runs[1].wind < -3.0 && !fit.wind_fitted);
}

#[test]
fn the_fit_without_noise_or_wind_is_exact() {
    let truth = RoadLoad::new(120.0, 2.5, 0.42);
    let options = FitOptions::new(1500.0);
    let mut gen = SyntheticCoastdown::new(truth, options.effective_mass());
    gen.noise_kmh = 0.0;
    gen.mean_wind_ms = 0.0;
    gen.gust_ms = 0.0;
    let fit = fit_coastdown(&gen.generate(), &options).unwrap();
    let c = fit.corrected;
    assert!((c.a - truth.a).abs() < 1e-4 * truth.a, "{c:?}");
    assert!((c.b - truth.b).abs() < 1e-3, "{c:?}");
    assert!((c.c - truth.c).abs() < 1e-5, "{c:?}");
}

#[test]
fn hot_thin_air_is_corrected_to_20_c_and_98_21_kpa() {
    // Air at 35 °C and 95 kPa: density 0.9204 of the reference's, so the
    // drag measured is that share of C at reference conditions; rolling
    // is 1/(1 + 0.00864·15) of A.
    let reference = RoadLoad::new(150.0, 1.0, 0.45);
    let density = (293.15 / 308.15) * (95.0 / 98.21);
    let tested = RoadLoad::new(150.0 / (1.0 + 0.00864 * 15.0), 1.0, 0.45 * density);
    let options = FitOptions::new(1400.0);
    let mut gen = SyntheticCoastdown::new(tested, options.effective_mass());
    gen.noise_kmh = 0.0;
    gen.mean_wind_ms = 0.0;
    gen.gust_ms = 0.0;
    gen.ambient = Some((35.0, 95.0));
    let log = CoastdownLog::parse(&gen.generate().to_csv()).unwrap();
    let fit = fit_coastdown(&log, &options).unwrap();
    let c = fit.corrected;
    assert!(
        (c.a - reference.a).abs() < 0.01 && (c.c - reference.c).abs() < 1e-5,
        "{c:?}"
    );
    assert!((fit.as_tested.c - tested.c).abs() < 1e-5);
}

/// A synthetic log's CSV with one line replaced.
fn with_line(line: usize, text: &str) -> String {
    let (truth, options) = prius();
    let csv = SyntheticCoastdown::new(truth, options.effective_mass())
        .generate()
        .to_csv();
    csv.lines()
        .enumerate()
        .map(|(i, l)| {
            if i + 1 == line {
                text.to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn a_nan_speed_is_refused_with_its_line() {
    let e = CoastdownLog::parse(&with_line(40, "1,3.80,NaN")).unwrap_err();
    assert_eq!(
        e.to_string(),
        "line 40: `v_kmh` is NaN, not a finite number"
    );
}

#[test]
fn time_running_backwards_is_refused_with_its_line() {
    let e = CoastdownLog::parse(&with_line(40, "1,1.00,100.0")).unwrap_err();
    assert!(
        matches!(e, LogError::TimeNotIncreasing { line: 40, .. }),
        "{e}"
    );
    assert!(
        e.to_string().starts_with("line 40: time 1 s in run 1"),
        "{e}"
    );
}

#[test]
fn a_run_that_never_reaches_the_lower_speed_is_refused_with_its_last_line() {
    let (truth, options) = prius();
    let csv = SyntheticCoastdown::new(truth, options.effective_mass())
        .generate()
        .to_csv();
    // Cut run 3 off at 30 km/h.
    let mut kept = Vec::new();
    let mut last_of_3 = 0;
    for line in csv.lines() {
        let f: Vec<&str> = line.split(',').collect();
        let cut = f[0] == "3" && f[2].parse::<f64>().is_ok_and(|v| v < 30.0);
        if !cut {
            kept.push(line);
            if f[0] == "3" {
                last_of_3 = kept.len();
            }
        }
    }
    let log = CoastdownLog::parse(&kept.join("\n")).unwrap();
    let e = fit_coastdown(&log, &options).unwrap_err();
    assert!(
        matches!(e, FitError::NeverReachesLower { line, .. } if line == last_of_3),
        "{e}"
    );
    assert!(
        e.to_string()
            .contains("never reaches the lower speed 15.0 km/h"),
        "{e}"
    );
}

#[test]
fn too_few_runs_and_an_unpaired_run_are_refused() {
    let (truth, options) = prius();
    let mut gen = SyntheticCoastdown::new(truth, options.effective_mass());
    gen.runs = 8;
    let e = fit_coastdown(&gen.generate(), &options).unwrap_err();
    assert_eq!(
        e,
        FitError::TooFewRuns {
            found: 8,
            needed: 16
        }
    );
    gen.runs = 17;
    let e = fit_coastdown(&gen.generate(), &options).unwrap_err();
    assert!(matches!(e, FitError::Unpaired { found: 17, .. }), "{e}");
    let e = fit_coastdown(
        &SyntheticCoastdown::new(truth, 1.0).generate(),
        &FitOptions::new(-5.0),
    )
    .unwrap_err();
    assert!(matches!(e, FitError::TestMass(m) if m == -5.0), "{e}");
    assert!(e.to_string().contains("positive number of kg"), "{e}");
}
