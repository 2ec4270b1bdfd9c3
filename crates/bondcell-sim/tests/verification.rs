//! The simulator against analytic solutions and exact discrete-time
//! recursions (issue: simulation engine, verification list).

use bondcell_equations::derive;
use bondcell_graph::{ElementKind as K, GraphBuilder, LawText as L, SignalText};
use bondcell_models as models;
use bondcell_sim::{eigenvalues, linearize, Controller, Method, Plant, SimError, Simulation};

fn plant(g: &bondcell_graph::BondGraph, outputs: &[&str]) -> Plant {
    Plant::new(&derive(g).unwrap(), &[], outputs).unwrap()
}

/// Mass-spring-damper from rest under F = 1: the exact solution of
/// m·ẍ + b·ẋ + k·x = F (underdamped), returned as (p, q).
fn msd_exact(t: f64) -> (f64, f64) {
    let (m, c, b, f) = (2.0f64, 0.5f64, 0.3f64, 1.0f64);
    let k = 1.0 / c;
    let zeta_wn = b / (2.0 * m);
    let wd = (k / m - zeta_wn * zeta_wn).sqrt();
    let xs = f / k;
    let e = (-zeta_wn * t).exp();
    let x = xs - xs * e * ((wd * t).cos() + zeta_wn / wd * (wd * t).sin());
    let v = xs * e * (zeta_wn * zeta_wn / wd + wd) * (wd * t).sin();
    (m * v, x)
}

#[test]
fn rk4_converges_at_fourth_order() {
    let errors: Vec<f64> = [0.1, 0.05, 0.025]
        .iter()
        .map(|&h| {
            let mut sim = Simulation::new(
                plant(&models::mass_spring_damper(), &[]),
                Method::Rk4 { h },
                0.0,
                &[0.0, 0.0],
            )
            .unwrap();
            sim.set_stop_time(10.0).unwrap();
            while sim.step().unwrap() != bondcell_sim::StepStatus::ReachedStop {}
            let (p, q) = msd_exact(10.0);
            ((sim.state()[0] - p).powi(2) + (sim.state()[1] - q).powi(2)).sqrt()
        })
        .collect();
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(
            (order - 4.0).abs() < 0.2,
            "observed order {order} ({errors:?})"
        );
    }
}

#[test]
fn dopri5_error_follows_the_tolerance() {
    let mut last = f64::INFINITY;
    for tol in [1e-4, 1e-6, 1e-8, 1e-10] {
        let mut sim = Simulation::new(
            plant(&models::mass_spring_damper(), &[]),
            Method::dopri5(tol, tol),
            0.0,
            &[0.0, 0.0],
        )
        .unwrap();
        let trace = sim.run(10.0, 10.0, &mut []).unwrap();
        let (p, q) = msd_exact(10.0);
        let row = trace.rows.last().unwrap();
        let err = ((row[0] - p).powi(2) + (row[1] - q).powi(2)).sqrt();
        assert!(err < 50.0 * tol, "tol {tol}: error {err}");
        assert!(err < last, "error must fall with the tolerance");
        last = err;
    }
}

#[test]
fn dense_output_is_accurate_between_steps() {
    let mut sim = Simulation::new(
        plant(&models::mass_spring_damper(), &[]),
        Method::dopri5(1e-9, 1e-11),
        0.0,
        &[0.0, 0.0],
    )
    .unwrap();
    // Few outputs per step: most samples come from interpolation.
    let trace = sim.run(20.0, 0.01, &mut []).unwrap();
    let stats = sim.stats();
    assert!(stats.accepted < 1000, "{stats:?}");
    for (t, row) in trace.time.iter().zip(&trace.rows) {
        let (p, q) = msd_exact(*t);
        assert!(
            (row[0] - p).abs() < 1e-6 && (row[1] - q).abs() < 1e-6,
            "t = {t}"
        );
    }
}

#[test]
fn lossless_oscillator_keeps_its_energy_over_ten_thousand_periods() {
    let mut b = GraphBuilder::new();
    b.element(K::One, "v", L::None)
        .element(K::I, "M", L::value("1"))
        .element(K::C, "K", L::value("1"));
    b.bond("v", "M").bond("v", "K");
    let g = b.build().unwrap();
    let period = 2.0 * std::f64::consts::PI;
    let mut sim = Simulation::new(
        plant(&g, &[]),
        Method::dopri5(1e-12, 1e-14),
        0.0,
        &[1.0, 0.0],
    )
    .unwrap();
    let trace = sim.run(1e4 * period, 1e3 * period, &mut []).unwrap();
    for row in &trace.rows {
        let energy = 0.5 * row[0] * row[0] + 0.5 * row[1] * row[1];
        assert!(
            (energy - 0.5).abs() / 0.5 < 1e-6,
            "relative energy drift {}",
            (energy - 0.5).abs() / 0.5
        );
    }
}

fn dc_motor(la: f64) -> Plant {
    let sys = derive(&models::dc_motor()).unwrap();
    Plant::new(&sys, &[("La", la)], &["J.f"]).unwrap()
}

#[test]
fn stiff_dc_motor_takes_few_steps() {
    // La = 1e-4 H: electrical pole near −1e4 /s, mechanical near −1 /s.
    let mut stiff =
        Simulation::new(dc_motor(1e-4), Method::stiff(1e-5, 1e-8), 0.0, &[0.0, 0.0]).unwrap();
    let ts = stiff.run(10.0, 10.0, &mut []).unwrap();
    let mut explicit =
        Simulation::new(dc_motor(1e-4), Method::dopri5(1e-5, 1e-8), 0.0, &[0.0, 0.0]).unwrap();
    let te = explicit.run(10.0, 10.0, &mut []).unwrap();
    // Steady state: ω = k·V/(Ra·b + k²), with La irrelevant.
    let w_ss = 0.1 * 1.0 / (1.0 * 0.001 + 0.01);
    let w = |t: &bondcell_sim::Trace| *t.column("J.f").unwrap().last().unwrap();
    assert!(
        (w(&ts) - w(&te)).abs() < 1e-4 * w_ss,
        "stiff {} vs explicit {}",
        w(&ts),
        w(&te)
    );
    let (s, e) = (stiff.stats().accepted, explicit.stats().accepted);
    // The solver is of order 2: its step count is set by accuracy on the
    // slow mode, the explicit one's by stability on the fast one.
    assert!(s < 800, "stiff solver took {s} steps");
    assert!(
        e > 10 * s,
        "the explicit solver is limited by stability: {e} vs {s} steps"
    );
    eprintln!("DC motor, La = 1e-4 H, 10 s: stiff {s} steps, Dormand-Prince {e} steps");
}

#[test]
fn dc_motor_linearised_eigenvalues() {
    let mut p = plant(&models::dc_motor(), &["J.f"]);
    let lin = linearize(&mut p, 0.0, &[0.0, 0.0], &[]).unwrap();
    let ev = eigenvalues(&lin.a, lin.n).unwrap();
    assert_eq!(ev.len(), 2);
    for e in &ev {
        assert!(
            (e.re + 1.05).abs() < 1e-9 && (e.im.abs() - 1.04762).abs() < 1e-5,
            "{ev:?}"
        );
    }
}

/// PI speed control of J·ω̇ = T − b·ω, sampled with zero-order hold.
struct Pi {
    kp: f64,
    ki: f64,
    period: f64,
    integral: f64,
    target: f64,
}

impl Controller for Pi {
    fn period(&self) -> f64 {
        self.period
    }
    fn update(&mut self, _t: f64, y: &[f64], u: &mut [f64]) {
        let e = self.target - y[0];
        self.integral += e * self.period;
        u[0] = self.kp * e + self.ki * self.integral;
    }
}

#[test]
fn sampled_pi_loop_matches_its_exact_discrete_solution() {
    let (j, b_, period) = (0.5, 0.2, 0.05);
    let mut gb = GraphBuilder::new();
    gb.parameter("J", j).parameter("b", b_);
    gb.signal("T", SignalText::Input);
    gb.element(K::MSe, "drive", L::value("T"))
        .element(K::One, "w", L::None)
        .element(K::I, "rotor", L::value("J"))
        .element(K::R, "loss", L::value("b"));
    gb.bond("drive", "w").bond("w", "rotor").bond("w", "loss");
    let g = gb.build().unwrap();
    let p = plant(&g, &["rotor.f"]);
    let mut sim = Simulation::new(p, Method::dopri5(1e-11, 1e-13), 0.0, &[0.0]).unwrap();
    let mut pi = Pi {
        kp: 2.0,
        ki: 1.5,
        period,
        integral: 0.0,
        target: 1.0,
    };
    let trace = sim.run(5.0, period, &mut [&mut pi]).unwrap();
    // Exact: ω[k+1] = a·ω[k] + (1 − a)·T[k]/b with a = e^(−b·Ts/J).
    let a = (-b_ * period / j).exp();
    let (mut w, mut integral) = (0.0f64, 0.0f64);
    let omega = trace.column("rotor.f").unwrap();
    for (k, &got) in omega.iter().enumerate() {
        assert!((got - w).abs() < 1e-9, "sample {k}: {got} vs {w}");
        let e = 1.0 - w;
        integral += e * period;
        let torque = 2.0 * e + 1.5 * integral;
        w = a * w + (1.0 - a) * torque / b_;
    }
    assert_eq!(omega.len(), 101);
}

#[test]
fn non_finite_values_name_the_element() {
    let mut b = GraphBuilder::new();
    b.element(K::Se, "F", L::value("1"))
        .element(K::One, "v", L::None)
        .element(K::I, "M", L::value("1"))
        .element(K::R, "bad", L::effort("1/(1 - f)"));
    b.bond("F", "v").bond("v", "M").bond("v", "bad");
    let g = b.build().unwrap();
    let mut sim = Simulation::new(plant(&g, &[]), Method::Rk4 { h: 0.5 }, 0.0, &[1.0]).unwrap();
    let err = sim.run(5.0, 0.5, &mut []).unwrap_err();
    match &err {
        SimError::NonFinite { origin, .. } => assert!(origin.contains("R:bad"), "{err}"),
        other => panic!("expected a non-finite report, got {other}"),
    }
}

#[test]
fn bad_settings_are_errors_not_panics() {
    assert!(Simulation::new(
        plant(&models::dc_motor(), &[]),
        Method::Rk4 { h: -1.0 },
        0.0,
        &[0.0, 0.0]
    )
    .is_err());
    assert!(Simulation::new(
        plant(&models::dc_motor(), &[]),
        Method::Rk4 { h: 0.1 },
        0.0,
        &[0.0]
    )
    .is_err());
    assert!(Simulation::new(
        plant(&models::dc_motor(), &[]),
        Method::Rk4 { h: 0.1 },
        0.0,
        &[f64::NAN, 0.0]
    )
    .is_err());
    let sys = derive(&models::dc_motor()).unwrap();
    assert!(matches!(
        Plant::new(&sys, &[("nope", 1.0)], &[]),
        Err(SimError::UnknownName { .. })
    ));
    assert!(matches!(
        Plant::new(&sys, &[], &["nope.f"]),
        Err(SimError::UnknownName { .. })
    ));
}

#[test]
fn compiled_tape_agrees_with_the_reference_evaluator() {
    let sys = derive(&models::fig3_road()).unwrap();
    let mut p = Plant::new(&sys, &[], &[]).unwrap();
    let inputs = [80.0, -20.0, 30.0, 1.78];
    p.set_inputs(&inputs).unwrap();
    for v in [0.0, 3.0, 17.0, 33.0] {
        let x = [models::table_i().mass * v];
        let mut dx = [0.0];
        p.rates(0.0, &x, &mut dx).unwrap();
        let reference = sys.evaluate(&sys.point(&x, &inputs, 0.0)).unwrap().rates[0];
        assert!(
            (dx[0] - reference).abs() <= 1e-12 * reference.abs().max(1.0),
            "{} vs {reference}",
            dx[0]
        );
    }
}

#[test]
fn the_stiff_solver_is_chosen_for_the_stiff_motor_only() {
    let mut stiff = dc_motor(1e-4);
    let (m, fast, slow) =
        bondcell_sim::choose_method(&mut stiff, 0.0, &[0.0, 0.0], 10.0, 1e-6, 1e-9).unwrap();
    assert_eq!(m.name(), "stiff", "fast {fast}, slow {slow}");
    let mut gentle = dc_motor(0.5);
    let (m, _, _) =
        bondcell_sim::choose_method(&mut gentle, 0.0, &[0.0, 0.0], 10.0, 1e-6, 1e-9).unwrap();
    assert_eq!(m.name(), "dopri5");
}

#[test]
fn energy_integrals_close_the_balance() {
    // Mass-spring-damper under F: ∫F·v = ∫b·v² + ½p²/m + ½q²/c.
    let sys = derive(&models::mass_spring_damper()).unwrap();
    let plant = Plant::builder(&sys)
        .integrate("E_in", "F.e*F.f")
        .integrate("E_loss", "D.e*D.f")
        .build()
        .unwrap();
    assert_eq!(plant.state_names(), ["M.p", "K.q", "E_in", "E_loss"]);
    let mut sim = Simulation::new(
        plant,
        Method::dopri5(1e-10, 1e-12),
        0.0,
        &[0.0, 0.0, 0.0, 0.0],
    )
    .unwrap();
    let trace = sim.run(30.0, 1.0, &mut []).unwrap();
    for row in &trace.rows {
        let stored = 0.5 * row[0] * row[0] / 2.0 + 0.5 * row[1] * row[1] / 0.5;
        let residual = row[2] - row[3] - stored;
        assert!(
            residual.abs() <= 1e-8 * row[2].abs().max(1e-3),
            "residual {residual:e} of {}",
            row[2]
        );
    }
}

#[test]
fn a_sum_of_two_negations_compiles() {
    // Regression: `-a + -b` with both negations used once panicked in the
    // tape compiler (both were skipped, one folded); fig1 and rigid_gear
    // could not be compiled.
    for g in [models::fig1(), models::rigid_gear()] {
        let sys = derive(&g).unwrap();
        let mut p = Plant::new(&sys, &[], &[]).unwrap();
        let x = vec![0.3; p.state_count()];
        let mut dx = vec![0.0; p.state_count()];
        p.rates(0.0, &x, &mut dx).unwrap();
        let reference = sys.evaluate(&sys.point(&x, &[], 0.0)).unwrap().rates;
        assert_eq!(dx, reference);
    }
}
