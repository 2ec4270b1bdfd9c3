//! Sampled signals of a model, `sample(value, period, start)`: a value
//! taken every period and held (zero-order hold), which may read its own
//! held value. Each case is checked against the exact discrete-time
//! recursion of the same system.

use bondcell_equations::derive;
use bondcell_graph::{BondGraph, ElementKind as K, GraphBuilder, LawText as L, SignalText as S};
use bondcell_sim::{Method, Plant, SimError, Simulation, Trace};

mod common;
use common::column;

fn run(g: &BondGraph, u: &[f64], t_end: f64, dt: f64, outputs: &[&str]) -> Trace {
    let method = Method::Dopri5 {
        rtol: 1e-12,
        atol: 1e-14,
        h_max: 0.01,
    };
    common::run(g, method, u, t_end, dt, outputs)
}

/// The car of `continuous.rs` under a PI sampled every `period`: the error
/// is sampled first, its held value integrated (exactly the discrete sum),
/// then the force is sampled from the error and the sum of the samples
/// before.
fn sampled_cruise(period: f64) -> BondGraph {
    let mut b = GraphBuilder::new();
    b.parameter("m", 1000.0)
        .parameter("b_d", 50.0)
        .parameter("kp", 800.0)
        .parameter("ki", 200.0)
        .parameter("T", period);
    b.signal("r", S::Input)
        .signal("v", S::Flow("car".into()))
        .signal("e_k", S::sampled("r - v", "T", "0"))
        .signal("z", S::integral("e_k", "0"))
        .signal("F", S::sampled("kp*(r - v) + ki*z", "T", "0"));
    common::driven_car(&mut b);
    b.build().unwrap()
}

#[test]
fn a_sampled_pi_loop_follows_its_exact_discrete_recursion() {
    let (m, b, kp, ki, r, period) = (1000.0f64, 50.0, 800.0, 200.0, 1.0, 0.25);
    let trace = run(&sampled_cruise(period), &[r], 20.0, period, &["v", "F"]);
    let (v, z, f) = (
        column(&trace, "v"),
        column(&trace, "z"),
        column(&trace, "F"),
    );
    // Between samples m·v̇ = F_k − b·v: v_{k+1} = a·v_k + (1 − a)·F_k/b.
    let a = (-b * period / m).exp();
    let (mut vk, mut zk) = (0.0f64, 0.0f64);
    for k in 0..trace.time.len() {
        assert!(
            (v[k] - vk).abs() < 1e-9,
            "v at sample {k}: {} vs {vk}",
            v[k]
        );
        assert!((z[k] - zk).abs() < 1e-9, "z at sample {k}");
        let fk = kp * (r - vk) + ki * zk;
        // Recorded after the sample at t_k: the force now held.
        if k + 1 < trace.time.len() {
            assert!(
                (f[k] - fk).abs() < 1e-6,
                "F at sample {k}: {} vs {fk}",
                f[k]
            );
        }
        (vk, zk) = (a * vk + (1.0 - a) * fk / b, zk + period * (r - vk));
    }
}

#[test]
fn a_sampled_relay_with_hysteresis_holds_its_state_between_thresholds() {
    // A heated mass: C·Ṫ = P·on − (T − T_amb)/R; the relay reads its own
    // held value: on below 19, off above 21, unchanged in between.
    let (c, r, p, amb, period) = (50.0f64, 0.5, 100.0, 0.0, 0.5);
    let mut b = GraphBuilder::new();
    b.parameter("C_th", c)
        .parameter("R_th", r)
        .parameter("P", p)
        .parameter("lo", 19.0)
        .parameter("hi", 21.0)
        .parameter("Ts", period);
    b.signal("temp", S::Effort("mass".into())).signal(
        "on",
        S::sampled("if(temp < lo, 1, if(temp > hi, 0, on))", "Ts", "1"),
    );
    b.element(K::MSf, "heater", L::value("P*on"))
        .element(K::Zero, "node", L::None)
        .element(K::C, "mass", L::value("C_th"))
        .element(K::R, "loss", L::value("R_th"));
    b.bond("heater", "node")
        .bond("node", "mass")
        .bond("node", "loss");
    let g = b.build().unwrap();
    let trace = run(&g, &[], 300.0, period, &["temp", "on"]);
    let (temp, on) = (column(&trace, "temp"), column(&trace, "on"));
    // Exact between samples: T → T_amb + P·R·on with time constant R·C.
    let decay = (-period / (r * c)).exp();
    let (mut tk, mut onk) = (0.0f64, 1.0f64);
    let mut switches = 0;
    for k in 0..trace.time.len() {
        // The sample at t_k reads T_k and the relay held before it.
        let next_on = if tk < 19.0 {
            1.0
        } else if tk > 21.0 {
            0.0
        } else {
            onk
        };
        switches += usize::from(next_on != onk);
        onk = next_on;
        assert!(
            (temp[k] - tk).abs() < 1e-8,
            "T at sample {k}: {} vs {tk}",
            temp[k]
        );
        assert_eq!(on[k], onk, "relay at sample {k}");
        let target = amb + p * r * onk;
        tk = target + (tk - target) * decay;
    }
    assert!(switches >= 6, "the relay cycles: {switches} switches");
    let settled = &temp[temp.len() / 2..];
    assert!(
        settled.iter().all(|&t| (18.0..=22.0).contains(&t)),
        "stays near the band"
    );
}

#[test]
fn a_small_state_machine_shifts_one_gear_per_sample() {
    // Gear logic on a speed ramp w = t: up when w > 2·gear, down when
    // w < 2·gear − 1.5, one step per 0.1 s sample, gears 1…3.
    let mut b = GraphBuilder::new();
    b.parameter("Ts", 0.1).parameter("R0", 1.0);
    b.signal("w", S::Expr("if(t < 5, t, 10 - t)".into())).signal(
        "gear",
        S::sampled(
            "if(w > 2*gear && gear < 3, gear + 1, if(w < 2*gear - 1.5 && gear > 1, gear - 1, gear))",
            "Ts",
            "1",
        ),
    );
    b.element(K::MSe, "E", L::value("gear"))
        .element(K::R, "Rl", L::value("R0"))
        .bond("E", "Rl");
    let g = b.build().unwrap();
    let trace = run(&g, &[], 10.0, 0.1, &["gear", "w"]);
    let gear = column(&trace, "gear");
    let mut held = 1.0f64;
    for (k, &t) in trace.time.iter().enumerate() {
        let w = if t < 5.0 { t } else { 10.0 - t };
        held = if w > 2.0 * held && held < 3.0 {
            held + 1.0
        } else if w < 2.0 * held - 1.5 && held > 1.0 {
            held - 1.0
        } else {
            held
        };
        assert_eq!(gear[k], held, "gear at t = {t}");
    }
    assert_eq!(gear.iter().cloned().fold(0.0, f64::max), 3.0);
    assert_eq!(gear[gear.len() - 1], 1.0);
}

#[test]
fn two_rates_sample_at_their_own_instants() {
    // Counters: each sample adds one. Periods 10 ms and 3 ms share only
    // the instants that are multiples of 30 ms.
    let mut b = GraphBuilder::new();
    b.parameter("R0", 1.0);
    b.signal("slow", S::sampled("slow + 1", "0.01", "0"))
        .signal("fast", S::sampled("fast + 1", "0.003", "0"));
    b.element(K::MSe, "E", L::value("slow + fast"))
        .element(K::R, "Rl", L::value("R0"))
        .bond("E", "Rl");
    let g = b.build().unwrap();
    let trace = run(&g, &[], 0.3, 0.05, &["slow", "fast"]);
    let (slow, fast) = (column(&trace, "slow"), column(&trace, "fast"));
    for (k, &t) in trace.time.iter().enumerate() {
        // Samples at 0, T, 2T, … up to and including t.
        let count = |period: f64| ((t / period) + 1e-9).floor() + 1.0;
        assert_eq!(slow[k], count(0.01), "slow at {t}");
        assert_eq!(fast[k], count(0.003), "fast at {t}");
    }
}

#[test]
fn a_sample_that_is_not_finite_stops_the_run_naming_the_signal() {
    let mut b = GraphBuilder::new();
    b.parameter("R0", 1.0);
    b.signal("bad", S::sampled("1/(t - 0.5)^2", "0.1", "0"));
    b.element(K::MSe, "E", L::value("bad"))
        .element(K::R, "Rl", L::value("R0"))
        .bond("E", "Rl");
    let g = b.build().unwrap();
    let sys = derive(&g).unwrap();
    let plant = Plant::new(&sys, &[], &[]).unwrap();
    let mut sim = Simulation::new(plant, Method::Rk4 { h: 0.01 }, 0.0, &[]).unwrap();
    let err = sim.run(1.0, 0.1, &mut []).unwrap_err();
    let SimError::NonFinite { t, what, .. } = &err else {
        panic!("{err}")
    };
    assert!((t - 0.5).abs() < 1e-9, "{err}");
    assert!(what.contains("bad"), "{err}");
    // A period that is no period is refused when the plant is built.
    let mut b = GraphBuilder::new();
    b.parameter("R0", 1.0).parameter("Ts", 0.0);
    b.signal("u", S::sampled("1", "Ts", "0"));
    b.element(K::MSe, "E", L::value("u"))
        .element(K::R, "Rl", L::value("R0"))
        .bond("E", "Rl");
    let sys = derive(&b.build().unwrap()).unwrap();
    let err = Plant::new(&sys, &[], &[]).unwrap_err();
    assert!(
        err.to_string().contains("`u` is sampled every 0 s"),
        "{err}"
    );
    assert!(
        matches!(&err, bondcell_sim::SimError::SamplePeriod { signal, period } if signal == "u" && *period == 0.0),
        "a typed error: {err:?}"
    );
    // A period that would never finish the run is refused before it starts.
    let plant = Plant::new(&sys, &[("Ts", 1e-12)], &[]).unwrap();
    let mut sim = Simulation::new(plant, Method::Rk4 { h: 0.01 }, 0.0, &[]).unwrap();
    let err = sim.run(10.0, 1.0, &mut []).unwrap_err();
    assert!(
        err.to_string().contains("would be taken 1.0e13 times"),
        "{err}"
    );
    assert!(
        matches!(&err, SimError::SignalTooFrequent { signal, period, span, .. } if signal == "u" && *period == 1e-12 && *span == 10.0),
        "a typed error: {err:?}"
    );
}

#[test]
fn stepping_by_hand_samples_like_run() {
    // The same model, driven by `step` to a stop time that is no sample
    // instant, ends where `run` does: the steps take the samples.
    let g = sampled_cruise(0.25);
    let sys = derive(&g).unwrap();
    let start = |sys: &bondcell_equations::EquationSystem| {
        let mut plant = Plant::new(sys, &[], &["F"]).unwrap();
        plant.set_inputs(&[1.0]).unwrap();
        let x0 = plant.initial_state().to_vec();
        Simulation::new(plant, Method::Rk4 { h: 0.01 }, 0.0, &x0).unwrap()
    };
    let mut by_run = start(&sys);
    let trace = by_run.run(7.37, 7.37, &mut []).unwrap();
    let mut by_step = start(&sys);
    by_step.set_stop_time(7.37).unwrap();
    while by_step.step().unwrap() != bondcell_sim::StepStatus::ReachedStop {}
    assert_eq!(by_step.time(), 7.37);
    assert_eq!(by_step.state(), &trace.rows[trace.rows.len() - 1][..2]);
    // The force held now is the one sampled at 7.25 s.
    assert_eq!(by_step.plant().held(1), trace.rows[trace.rows.len() - 1][2]);
}

#[test]
fn the_period_map_gives_the_sampled_loops_modes() {
    // The sampled PI on the car: the exact recursion's matrix, in closed
    // form, against the map computed from the simulation. The held values
    // add two modes at 0 (they are functions of the state at the sample).
    let (m, b, kp, ki) = (1000.0f64, 50.0, 800.0, 200.0);
    for ts in [0.25, 2.0, 4.5] {
        let sys = derive(&sampled_cruise(ts)).unwrap();
        let mut plant = Plant::new(&sys, &[], &[]).unwrap();
        plant.set_inputs(&[1.0]).unwrap();
        let map = bondcell_sim::period_map(&plant, &[0.0, 0.0], &[0.0, 0.0]).unwrap();
        assert_eq!(map.period, ts);
        assert_eq!(map.names, ["car.p", "z", "e_k", "F"]);
        let a = (-b * ts / m).exp();
        let g = (1.0 - a) / b;
        // In (v, z): v' = (a − g·kp)·v + g·ki·z + …, z' = z − ts·v + …
        let (p, q, r, s) = (a - g * kp, g * ki, -ts, 1.0);
        let (tr, det) = (p + s, p * s - q * r);
        let disc = tr * tr - 4.0 * det;
        let radius = if disc < 0.0 {
            det.sqrt()
        } else {
            (tr.abs() + disc.sqrt()) / 2.0
        };
        assert!(
            (map.spectral_radius() - radius).abs() < 1e-6,
            "Ts = {ts}: {} vs {radius}",
            map.spectral_radius()
        );
        let zeros = map
            .eigenvalues
            .iter()
            .filter(|e| e.re.hypot(e.im) < 1e-6)
            .count();
        assert_eq!(zeros, 2, "Ts = {ts}: {:?}", map.eigenvalues);
    }
}
