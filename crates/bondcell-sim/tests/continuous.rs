//! Signal blocks running continuously inside the ODE: `integ(rate, start)`
//! signals are states of the equation system, integrated with the bond
//! graph's own. Each block is checked against its analytic response.

use bondcell_equations::derive;
use bondcell_graph::{BondGraph, ElementKind as K, GraphBuilder, LawText as L, SignalText as S};
use bondcell_sim::{eigenvalues, linearize, Method, Plant, Simulation};

mod common;
use common::column;

const TIGHT: Method = Method::Dopri5 {
    rtol: 1e-11,
    atol: 1e-13,
    h_max: 0.05,
};

fn run(g: &BondGraph, u: &[f64], t_end: f64, dt: f64, outputs: &[&str]) -> bondcell_sim::Trace {
    common::run(g, TIGHT, u, t_end, dt, outputs)
}

/// A graph whose physical part is a source on a resistor (no state), so
/// that only the signal part integrates.
fn signals_only(b: &mut GraphBuilder) {
    b.parameter("R0", 1.0)
        .element(K::Se, "E", L::value("1"))
        .element(K::R, "Rl", L::value("R0"))
        .bond("E", "Rl");
}

#[test]
fn low_pass_from_its_start_follows_the_exponential() {
    // τ·ẏ = u − y, y(0) = y0: y = u + (y0 − u)·e^(−t/τ).
    let mut b = GraphBuilder::new();
    signals_only(&mut b);
    b.parameter("tau", 0.4).parameter("y0", 0.2);
    b.signal("u", S::Input)
        .signal("y", S::integral("(u - y)/tau", "y0"));
    let g = b.build().unwrap();
    let sys = derive(&g).unwrap();
    assert_eq!(sys.states.len(), 1);
    assert_eq!(sys.pool().symbol_name(sys.states[0].symbol), "y");
    let trace = run(&g, &[1.5], 3.0, 0.25, &[]);
    let (t, y) = (column(&trace, "t"), column(&trace, "y"));
    assert_eq!(y[0], 0.2, "starts where declared");
    for (t, y) in t.iter().zip(&y) {
        let exact = 1.5 + (0.2 - 1.5) * (-t / 0.4).exp();
        assert!((y - exact).abs() < 1e-9, "t = {t}: {y} vs {exact}");
    }
}

#[test]
fn filtered_derivative_of_a_ramp_and_of_a_sine() {
    // d = (u − x)/τ with τ·ẋ = u − x is s/(1 + τs)·u. For u = a·t:
    // d = a·(1 − e^(−t/τ)). For u = sin ωt (x(0) = 0):
    // x = (sin ωt − ωτ·cos ωt + ωτ·e^(−t/τ))/(1 + ω²τ²).
    let (a, w, tau) = (2.0, 3.0, 0.1);
    let mut b = GraphBuilder::new();
    signals_only(&mut b);
    b.parameter("a", a).parameter("w", w).parameter("tau", tau);
    b.signal("ramp", S::Expr("a*t".into()))
        .signal("xr", S::integral("(ramp - xr)/tau", "0"))
        .signal("d_ramp", S::Expr("(ramp - xr)/tau".into()))
        .signal("wave", S::Expr("sin(w*t)".into()))
        .signal("xs", S::integral("(wave - xs)/tau", "0"))
        .signal("d_wave", S::Expr("(wave - xs)/tau".into()));
    let g = b.build().unwrap();
    let trace = run(&g, &[], 2.0, 0.1, &["d_ramp", "d_wave"]);
    let t = column(&trace, "t");
    let (dr, xs, dw) = (
        column(&trace, "d_ramp"),
        column(&trace, "xs"),
        column(&trace, "d_wave"),
    );
    let wt = w * tau;
    for k in 0..t.len() {
        let tk = t[k];
        let e = (-tk / tau).exp();
        let exact_dr = a * (1.0 - e);
        let exact_xs = ((w * tk).sin() - wt * (w * tk).cos() + wt * e) / (1.0 + wt * wt);
        let exact_dw = ((w * tk).sin() - exact_xs) / tau;
        assert!(
            (dr[k] - exact_dr).abs() < 1e-8,
            "ramp at {tk}: {} vs {exact_dr}",
            dr[k]
        );
        assert!((xs[k] - exact_xs).abs() < 1e-10, "sine lag at {tk}");
        assert!((dw[k] - exact_dw).abs() < 1e-8, "sine derivative at {tk}");
    }
    // Once the transient is gone the derivative's gain is ω/√(1 + ω²τ²).
    let tail: f64 = dw[t.len() / 2..].iter().fold(0.0, |m, v| m.max(v.abs()));
    assert!(tail <= w / (1.0 + wt * wt).sqrt() + 1e-9);
}

/// A car under a continuous PI speed controller: m·v̇ = F − b·v,
/// F = sat(kp·e + ki·z, ±F_max), ż = e + kb·(F − kp·e − ki·z) (back
/// calculation: kb = 0 is a plain PI).
fn cruise(f_max: f64, kb: f64) -> BondGraph {
    let mut b = GraphBuilder::new();
    b.parameter("m", 1000.0)
        .parameter("b_d", 50.0)
        .parameter("kp", 800.0)
        .parameter("ki", 200.0)
        .parameter("F_max", f_max)
        .parameter("kb", kb);
    b.signal("r", S::Input)
        .signal("v", S::Flow("car".into()))
        .signal("e_v", S::Expr("r - v".into()))
        .signal("F_pi", S::Expr("kp*e_v + ki*z".into()))
        .signal("F", S::Expr("sat(F_pi, -F_max, F_max)".into()))
        .signal("z", S::integral("e_v + kb*(F - F_pi)", "0"));
    common::driven_car(&mut b);
    b.build().unwrap()
}

#[test]
fn pi_speed_loop_matches_the_closed_loop_solution_and_its_eigenvalues() {
    // Unsaturated: m·v̈ + (b + kp)·v̇ + ki·v = ki·r, v(0) = 0, v̇(0) = kp·r/m.
    let (m, b, kp, ki, r) = (1000.0f64, 50.0, 800.0, 200.0, 1.0);
    let g = cruise(1e9, 0.0);
    let sigma = -(b + kp) / (2.0 * m);
    let wd = (ki / m - sigma * sigma).sqrt();
    let mut p = Plant::new(&derive(&g).unwrap(), &[], &[]).unwrap();
    let lin = linearize(&mut p, 0.0, &[0.0, 0.0], &[r]).unwrap();
    let ev = eigenvalues(&lin.a, lin.n).unwrap();
    for e in &ev {
        assert!(
            (e.re - sigma).abs() < 1e-12 && (e.im.abs() - wd).abs() < 1e-12,
            "{ev:?}"
        );
    }
    let trace = run(&g, &[r], 30.0, 0.5, &["v", "F"]);
    let (t, v, z) = (
        column(&trace, "t"),
        column(&trace, "v"),
        column(&trace, "z"),
    );
    let (ca, cb) = (-r, (kp * r / m + sigma * r) / wd);
    for k in 0..t.len() {
        let exact = r + (sigma * t[k]).exp() * (ca * (wd * t[k]).cos() + cb * (wd * t[k]).sin());
        assert!(
            (v[k] - exact).abs() < 1e-9,
            "t = {}: v = {} vs {exact}",
            t[k],
            v[k]
        );
    }
    // Integral action: no steady error, the integral holds the drag b·r.
    assert!((z[t.len() - 1] - b * r / ki).abs() < 1e-4);
}

#[test]
fn anti_windup_holds_the_integral_where_a_plain_pi_winds_up() {
    // r = 3 m/s needs 150 N of drive against the drag; F_max = 100 N
    // cannot give it: the car settles at v_s = F_max/b = 2 m/s with the
    // error e_s = 1 m/s.
    let (b, kp, ki, f_max, kb, r) = (50.0, 800.0, 200.0, 100.0, 0.01, 3.0);
    let (v_s, e_s) = (f_max / b, r - f_max / b);
    let t_end = 400.0;
    let plain = run(&cruise(f_max, 0.0), &[r], t_end, 10.0, &["v", "F"]);
    let guarded = run(&cruise(f_max, kb), &[r], t_end, 10.0, &["v", "F"]);
    for trace in [&plain, &guarded] {
        let v = column(trace, "v");
        let f = column(trace, "F");
        assert!((v[v.len() - 1] - v_s).abs() < 1e-6, "settles at F_max/b");
        assert!(f.iter().all(|f| f.abs() <= f_max), "the limit holds");
    }
    // Plain PI: ż = e_s once settled, the integral grows without bound.
    let z = column(&plain, "z");
    let n = z.len();
    let slope = (z[n - 1] - z[n - 2]) / 10.0;
    assert!((slope - e_s).abs() < 1e-6, "winds up at {slope} per second");
    // Back calculation: ż = 0 at e_s + kb·(F_max − kp·e_s − ki·z) = 0.
    let z = column(&guarded, "z");
    let z_eq = (e_s / kb + f_max - kp * e_s) / ki;
    assert!(
        (z[z.len() - 1] - z_eq).abs() < 1e-6,
        "{} vs {z_eq}",
        z[z.len() - 1]
    );
}

#[test]
fn rk4_integrates_signal_states_with_the_plant_at_fourth_order() {
    // The PI loop at three step sizes: the error falls by 2⁴ per halving.
    let g = cruise(1e9, 0.0);
    let exact = {
        let trace = run(&g, &[1.0], 10.0, 10.0, &[]);
        column(&trace, "z")[1]
    };
    let errors: Vec<f64> = [0.2, 0.1, 0.05]
        .iter()
        .map(|&h| {
            let mut p = Plant::new(&derive(&g).unwrap(), &[], &[]).unwrap();
            p.set_inputs(&[1.0]).unwrap();
            let x0 = p.initial_state().to_vec();
            let mut sim = Simulation::new(p, Method::Rk4 { h }, 0.0, &x0).unwrap();
            let trace = sim.run(10.0, 10.0, &mut []).unwrap();
            (column(&trace, "z")[1] - exact).abs()
        })
        .collect();
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((order - 4.0).abs() < 0.2, "order {order} from {errors:?}");
    }
}

#[test]
fn native_code_integrates_signal_states_bit_for_bit_like_the_interpreter() {
    let g = cruise(100.0, 0.01);
    let sys = derive(&g).unwrap();
    let traces: Vec<_> = [
        bondcell_sim::Backend::Interpreter,
        bondcell_sim::Backend::Native(Default::default()),
    ]
    .into_iter()
    .map(|backend| {
        let mut p = Plant::builder(&sys)
            .outputs(&["F"])
            .backend(backend)
            .build()
            .unwrap();
        if let Some(e) = p.native_error() {
            eprintln!("native code unavailable ({e}); comparing the interpreter with itself");
        }
        p.set_inputs(&[3.0]).unwrap();
        let mut sim = Simulation::new(p, Method::Rk4 { h: 0.01 }, 0.0, &[0.0, 0.0]).unwrap();
        sim.run(50.0, 1.0, &mut []).unwrap()
    })
    .collect();
    assert_eq!(traces[0].rows, traces[1].rows);
}
