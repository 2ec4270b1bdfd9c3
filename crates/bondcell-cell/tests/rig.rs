//! The scaled-down rig (§VII, Table III) against physics: the induction
//! machine's steady state against the equivalent-circuit formula, the
//! armature-current loop's step response, the power limit, cycle
//! following, the energy balance, and the Fig. 11/12 outputs.
//!
//! Short slices of UDDS (scaled as the whole of UDDS) keep this to
//! seconds; `run_rig(&RigConfig::default())` runs the whole cycle.

use std::f64::consts::PI;
use std::sync::OnceLock;

use bondcell_cell::{
    fig11, fig12, rig_plant, road_torque_along, run_rig, run_road, CurrentLoop, RigConfig,
    RigHandles, RigRun, Scaling,
};
use bondcell_cycles::StandardCycle;
use bondcell_sim::{Controller, Method, Simulation};

/// UDDS 0–130 s: idle, the first launch, cruising at 40-50 km/h, the
/// hardest stop of the cycle (−1.48 m/s² from 52 km/h at 115 s).
fn run_a() -> &'static RigRun {
    static RUN: OnceLock<RigRun> = OnceLock::new();
    RUN.get_or_init(|| {
        let mut cfg =
            RigConfig::default().with_cycle(StandardCycle::Udds.load().slice(0.0, 130.0).unwrap());
        cfg.dt_out = 0.005;
        run_rig(&cfg).unwrap()
    })
}

/// UDDS 160–210 s, every millisecond: a launch and the cycle's peak road
/// power (30.2 kW full size, 2 kW scaled, at 194 s).
fn run_b() -> &'static RigRun {
    static RUN: OnceLock<RigRun> = OnceLock::new();
    RUN.get_or_init(|| {
        let mut cfg = RigConfig::default()
            .with_cycle(StandardCycle::Udds.load().slice(160.0, 210.0).unwrap());
        cfg.dt_out = 0.001;
        run_rig(&cfg).unwrap()
    })
}

/// The T-equivalent circuit's torque (N·m), written out here from the
/// textbook formula independently of the crate: per phase, Y, `V_ph =
/// V_ll/√3`, `Z = R_s + jX_ls + jX_m ∥ (R_r'/s + jX_lr')`, `T = 3·|I_r'|²·R_r'/s
/// / (ω_e/p)`.
fn t_circuit_torque(v_ll: f64, f: f64, rpm: f64) -> f64 {
    // The circuit as cells/rig_2kw.toml gives it (the single source).
    let im = bondcell_spec::rig_2kw().induction_machine;
    let (rs, lls, llr, lm, rr, p) = (
        im.stator_resistance,
        im.stator_leakage,
        im.rotor_leakage,
        im.magnetizing,
        im.rotor_resistance,
        f64::from(im.pole_pairs),
    );
    let we = 2.0 * PI * f;
    let s = (we - p * rpm * PI / 30.0) / we;
    // Complex numbers as (re, im).
    let mul = |a: (f64, f64), b: (f64, f64)| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
    let div = |a: (f64, f64), b: (f64, f64)| {
        let d = b.0 * b.0 + b.1 * b.1;
        ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
    };
    let add = |a: (f64, f64), b: (f64, f64)| (a.0 + b.0, a.1 + b.1);
    let zm = (0.0, we * lm);
    let zr = (rr / s, we * llr);
    let par = div(mul(zm, zr), add(zm, zr));
    let z = add((rs, we * lls), par);
    let i_s = div((v_ll / 3f64.sqrt(), 0.0), z);
    let i_r = div(mul(i_s, zm), add(zm, zr));
    let i2 = i_r.0 * i_r.0 + i_r.1 * i_r.1;
    3.0 * i2 * rr / s / (we / p)
}

/// Steady-state air-gap torque of the bond-graph machine at 208 V, 60 Hz,
/// with the shaft held at `rpm` (a huge inertia), after the electrical
/// transient has died out.
fn simulated_torque(rpm: f64) -> f64 {
    let mut cfg = RigConfig::default();
    cfg.mechanics.inertia = 1e6;
    let mut plant = rig_plant(&cfg).unwrap();
    let w = rpm * PI / 30.0;
    let mut u = vec![0.0; plant.input_names().len()];
    u[plant.input_index("v_s").unwrap()] = 208.0;
    u[plant.input_index("w_e").unwrap()] = 2.0 * PI * 60.0;
    // The DC machine's armature voltage equals its EMF: no current.
    u[plant.input_index("v_a").unwrap()] = cfg.dc.machine_constant * w;
    plant.set_inputs(&u).unwrap();
    let mut x = vec![0.0; plant.state_count()];
    x[plant
        .state_names()
        .iter()
        .position(|s| s == "Jrig.p")
        .unwrap()] = 1e6 * w;
    let mut sim = Simulation::new(plant, Method::Rk4 { h: 1e-4 }, 0.0, &x).unwrap();
    let trace = sim.run(1.0, 0.5, &mut []).unwrap();
    let (d, q) = (
        trace.column("ted.e").unwrap(),
        trace.column("teq.e").unwrap(),
    );
    d.last().unwrap() + q.last().unwrap()
}

#[test]
fn induction_machine_torque_speed_curve_matches_the_equivalent_circuit() {
    // The rated point: ~11 N·m and ~2 kW at 1750 rpm, the formula and the
    // simulated bond graph alike.
    let rated = t_circuit_torque(208.0, 60.0, 1750.0);
    assert!((rated - 11.0).abs() < 0.1, "rated torque {rated} N·m");
    assert!(
        (rated * 1750.0 * PI / 30.0 - 2000.0).abs() < 30.0,
        "rated power {} W",
        rated * 1750.0 * PI / 30.0
    );
    for rpm in [1795.0, 1750.0, 1700.0, 1600.0, 1200.0, 600.0] {
        let (sim, formula) = (simulated_torque(rpm), t_circuit_torque(208.0, 60.0, rpm));
        assert!(
            (sim - formula).abs() < 2e-3 * formula.abs().max(1.0),
            "{rpm} rpm: simulated {sim} N·m, T-circuit {formula} N·m"
        );
    }
    // Breakdown: the formula's maximum on a fine grid, the simulation's by
    // a parabola through three points around it.
    let (mut best, mut best_rpm) = (0.0, 0.0);
    for k in 0..=4000 {
        let rpm = 1300.0 + 0.1 * f64::from(k);
        let t = t_circuit_torque(208.0, 60.0, rpm);
        if t > best {
            (best, best_rpm) = (t, rpm);
        }
    }
    assert!(
        (best - 31.5).abs() < 0.5 && (best_rpm - 1459.0).abs() < 5.0,
        "breakdown {best} N·m at {best_rpm} rpm"
    );
    let h = 20.0;
    let (a, b, c) = (
        simulated_torque(best_rpm - h),
        simulated_torque(best_rpm),
        simulated_torque(best_rpm + h),
    );
    let shift = 0.5 * h * (a - c) / (a - 2.0 * b + c);
    let peak = b - 0.25 * (a - c) * shift / h;
    let slip = |rpm: f64| (1800.0 - rpm) / 1800.0;
    assert!(
        (peak - best).abs() < 5e-3 * best,
        "simulated breakdown {peak} N·m, T-circuit {best} N·m"
    );
    assert!(
        (slip(best_rpm + shift) - slip(best_rpm)).abs() < 2e-3,
        "breakdown slip {} against {}",
        slip(best_rpm + shift),
        slip(best_rpm)
    );
    // Motoring below, generating above synchronous speed.
    assert!(simulated_torque(1850.0) < 0.0);
}

/// Holds the induction machine unexcited while the current loop runs.
struct Quiet;

impl Controller for Quiet {
    fn period(&self) -> f64 {
        1.0
    }
    fn update(&mut self, _t: f64, _y: &[f64], _u: &mut [f64]) {}
}

#[test]
fn armature_current_loop_settles_within_its_bandwidth() {
    for speed in [0.0, 150.0] {
        let mut cfg = RigConfig::default();
        cfg.mechanics.inertia = 1e6;
        let plant = rig_plant(&cfg).unwrap();
        let mut x = vec![0.0; plant.state_count()];
        x[plant
            .state_names()
            .iter()
            .position(|s| s == "Jrig.p")
            .unwrap()] = 1e6 * speed;
        let handles = RigHandles::resolve(&plant).unwrap();
        let mut current = CurrentLoop::new(&cfg, &handles).unwrap();
        let w_c = current.bandwidth();
        assert!((w_c - 2.0 * PI * 300.0).abs() < 1e-9);
        let (kp, ki) = current.gains();
        assert!((kp - 0.01 * w_c).abs() < 1e-12 && (ki - 0.5 * w_c).abs() < 1e-9);
        // A step small enough not to saturate the 125 V converter (kp·2 A
        // = 38 V on top of the back-EMF of 84 V at 150 rad/s): the small-
        // signal response the gains were designed for.
        let step = 2.0;
        current.set_reference(step);
        current.set_speed_estimate(speed);
        let mut sim = Simulation::new(plant, Method::Rk4 { h: 1e-4 }, 0.0, &x).unwrap();
        let trace = sim
            .run(0.02, 1e-4, &mut [&mut Quiet, &mut current])
            .unwrap();
        let i = trace.column("La.f").unwrap();
        let at = |t: f64| i[(t / 1e-4).round() as usize];
        let tau = 1.0 / w_c;
        // First order with time constant 1/ω_c (plus the sampling): 63 %
        // after one time constant, within 2 % after five, no overshoot.
        assert!(
            (0.55..0.72).contains(&(at(tau) / step)),
            "{speed} rad/s: i(τ) = {} A",
            at(tau)
        );
        for (k, &v) in i.iter().enumerate() {
            assert!(
                v < step * 1.02,
                "{speed} rad/s: overshoot to {v} A at {} ms",
                k as f64 * 0.1
            );
            if k as f64 * 1e-4 >= 5.0 * tau {
                assert!(
                    (v - step).abs() < 0.02 * step,
                    "{speed} rad/s: {v} A at {} ms",
                    k as f64 * 0.1
                );
            }
        }
    }
}

#[test]
fn power_stays_within_the_limit() {
    // The default: 2 kW, at the scaled cycle's peak.
    let s = run_b().summary;
    assert!(
        s.max_im_power_w <= 2000.0 * 1.01,
        "induction machine {} W",
        s.max_im_power_w
    );
    assert!(
        s.max_dc_power_w <= 2000.0 * 1.01,
        "DC machine {} W",
        s.max_dc_power_w
    );
    assert!(
        s.max_im_power_w > 1900.0,
        "the peak was not reached: {} W",
        s.max_im_power_w
    );
    // A limit below the cycle's needs: it must cut, on both machines.
    let mut cfg =
        RigConfig::default().with_cycle(StandardCycle::Udds.load().slice(160.0, 210.0).unwrap());
    cfg.dt_out = 0.001;
    cfg.power_limit = 1500.0;
    let run = run_rig(&cfg).unwrap();
    let (p_im, p_dc) = (
        run.column("P_im_shaft").unwrap(),
        run.column("P_dc_shaft").unwrap(),
    );
    for (k, (a, b)) in p_im.iter().zip(&p_dc).enumerate() {
        assert!(
            a.abs() <= 1500.0 * 1.02 && b.abs() <= 1500.0 * 1.02,
            "t = {} s: {a} W, {b} W",
            run.rows[k][0]
        );
    }
    assert!(
        run.summary.drive_limited_share > 0.01,
        "the drive's limit never acted"
    );
    assert!(run.summary.max_im_power_w > 1450.0);
}

#[test]
fn rig_follows_the_scaled_cycle() {
    for run in [run_a(), run_b()] {
        let s = run.summary;
        // Well inside the EPA trace tolerance (±3.2 km/h): 1.5 km/h of the
        // emulated vehicle is 29 rpm of the shaft.
        assert!(
            s.max_speed_error_kmh < 1.5,
            "max speed error {} km/h",
            s.max_speed_error_kmh
        );
        assert!(
            s.rms_speed_error_kmh < 0.2,
            "RMS speed error {} km/h",
            s.rms_speed_error_kmh
        );
        assert!(s.max_speed_error_rpm < 29.0);
    }
    // And it did drive: 52 km/h at 113 s.
    let a = run_a();
    let v = a.column("v_rig_kmh").unwrap();
    assert!((v[(113.0 / 0.005) as usize] - 52.1).abs() < 1.5);
}

#[test]
fn rig_conserves_energy() {
    let e = run_a().summary.energy;
    // Electrical in − copper and friction losses = Δ(kinetic + magnetic).
    let throughput = e.im_electrical.abs()
        + e.dc_electrical.abs()
        + e.stator_copper
        + e.rotor_copper
        + e.armature_copper
        + e.friction;
    assert!(throughput > 5e4, "{throughput} J");
    assert!(
        e.residual.abs() < 1e-7 * throughput,
        "residual {} J of {throughput} J",
        e.residual
    );
    // At the shaft: the two machines' work less friction is Δ kinetic.
    let shaft = e.im_shaft + e.dc_shaft - e.friction - e.kinetic;
    assert!(
        shaft.abs() < 1e-7 * throughput,
        "shaft balance off by {shaft} J"
    );
    // The induction machine's own balance: in = shaft work + copper.
    let im = e.im_electrical - e.im_shaft - e.stator_copper - e.rotor_copper;
    assert!(
        im.abs() < 0.01 * e.im_electrical,
        "{im} J besides the magnetic energy"
    );
    assert!(
        e.im_shaft > 0.0 && e.dc_shaft < 0.0,
        "the powertrain drives, the DC machine loads"
    );
}

#[test]
fn scaling_maps_udds_onto_the_rig() {
    let cfg = RigConfig::default();
    let s = cfg.scaling;
    let udds = StandardCycle::Udds.load();
    // Top speed 91.25 km/h at 1750 rpm; 30.2 kW of peak road power to 2 kW.
    assert!((udds.max_speed_mps() / s.wheel_radius - 1750.0 * PI / 30.0).abs() < 1e-9);
    assert!((s.wheel_radius - 0.1383).abs() < 1e-4, "{}", s.wheel_radius);
    assert!((s.force_factor - 0.0662).abs() < 1e-4, "{}", s.force_factor);
    assert!((cfg.vehicle_inertia() - 1.647).abs() < 2e-3);
    let scaled = s.vehicle(&cfg.vehicle);
    assert!((bondcell_cell::peak_road_power(&scaled, &udds) - 2000.0).abs() < 1e-6);
    assert!(
        (Scaling::for_cycle(&cfg.vehicle, &udds, 100.0, 1000.0).force_factor
            - 0.5 * s.force_factor)
            .abs()
            < 1e-12
    );
}

#[test]
fn simple_model_is_the_road_of_fig_3() {
    // The simple model's torque at the wheel is what the scaled road of
    // Fig. 3 needs along the simple model's own speed.
    let cfg = RigConfig::default().with_cycle(StandardCycle::Udds.load().slice(0.0, 40.0).unwrap());
    let trace = run_road(&cfg).unwrap();
    let (w, torque) = (
        trace.column("shaft.f").unwrap(),
        trace.column("shaft.e").unwrap(),
    );
    let inverse = road_torque_along(&cfg, &trace.time, &w).unwrap();
    let n = w.len();
    let rms = (torque
        .iter()
        .zip(&inverse)
        .skip(1)
        .take(n - 2)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / (n - 2) as f64)
        .sqrt();
    assert!(rms < 0.1, "RMS {rms} N·m");
    assert!(
        torque.iter().cloned().fold(0.0, f64::max) > 15.0,
        "the launch needs torque"
    );
}

#[test]
fn fig_11_and_12_and_the_csv() {
    let run = run_a();
    let s = run.summary;
    // The simple model against the rig: close overall, apart at the
    // transients (the paper's observation).
    assert!(
        s.rms_torque_difference_nm < 0.25 * s.rms_simple_torque_nm,
        "{s:?}"
    );
    assert!(
        s.rms_difference_transient_nm > 1.5 * s.rms_difference_steady_nm,
        "{s:?}"
    );
    assert!(s.transient_share > 0.05 && s.transient_share < 0.5);
    for fig in [fig11(run), fig12(run)] {
        let svg = fig.to_svg_string().unwrap();
        assert!(svg.contains("<svg") && svg.len() > 10_000);
    }
    let dir = std::env::temp_dir().join(format!("bondcell-rig-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("rig.csv");
    run.write_csv(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), RigRun::COLUMNS.join(","));
    assert_eq!(lines.count(), run.rows.len());
    assert_eq!(run.rows.len(), 130 * 200 + 1);
    std::fs::remove_dir_all(&dir).ok();
}

/// The rig is read from `cells/rig_2kw.toml`: the default is that file on
/// UDDS, and an override of the file reaches the run's settings.
#[test]
fn the_rig_is_read_from_its_file() {
    use bondcell_spec::{load_rig_text, rig_2kw, RIG_2KW};
    let udds = StandardCycle::Udds.load();
    let spec = rig_2kw();
    let from_file = RigConfig::from_spec(&spec, udds.clone()).unwrap();
    let default = RigConfig::default();
    assert_eq!(from_file.induction, default.induction);
    assert_eq!(from_file.dc, default.dc);
    assert_eq!(from_file.mechanics, default.mechanics);
    assert_eq!(from_file.scaling, default.scaling);
    // Table III's shaft and machines as the run sees them.
    assert_eq!(default.mechanics.inertia, spec.shaft.inertia);
    assert_eq!(
        default.dc.machine_constant,
        spec.dc_machine.machine_constant
    );
    assert_eq!(default.power_limit, spec.power_limit);
    assert!((default.cell_period - 1.0 / spec.cell_controller.rate).abs() < 1e-18);
    // The controller's estimate apart from the shaft (the paper's
    // "inaccuracy of the experiment model"), by override.
    let off = load_rig_text(
        "cells/rig_2kw.toml",
        RIG_2KW,
        &["rig.cell_controller.inertia_estimate=0.07 kg m^2"],
    )
    .unwrap()
    .spec;
    let cfg = RigConfig::from_spec(&off, udds.clone()).unwrap();
    assert_eq!((cfg.estimates.inertia, cfg.mechanics.inertia), (0.07, 0.06));
    // A spec built by hand that names no shipped vehicle is refused.
    let mut bad = spec;
    bad.vehicle = "no_such_car".into();
    let e = RigConfig::from_spec(&bad, udds).unwrap_err();
    assert!(e.to_string().contains("no_such_car"), "{e}");
}

#[test]
fn settings_that_cannot_run_are_refused_with_the_reason() {
    use bondcell_cell::{RigError, RigSensor};
    let d = RigConfig::default();
    let cfg = RigConfig {
        step: 0.0,
        ..d.clone()
    };
    let e = run_rig(&cfg).unwrap_err();
    assert!(
        matches!(e, RigError::NotPositive { name: "step", value } if value == 0.0),
        "{e}"
    );
    let cfg = RigConfig {
        step: 2.0 * d.current_period,
        ..d.clone()
    };
    assert!(matches!(run_rig(&cfg).unwrap_err(), RigError::StepTooLong));
    let cfg = RigConfig {
        cell_period: 1.5 * d.current_period,
        ..d.clone()
    };
    assert!(matches!(
        run_rig(&cfg).unwrap_err(),
        RigError::PeriodsDoNotNest
    ));
    let cfg = RigConfig {
        sensor: RigSensor::Encoder { counts: 0 },
        ..d
    };
    let e = run_rig(&cfg).unwrap_err();
    assert!(matches!(e, RigError::EncoderCounts), "{e}");
    assert!(e.to_string().contains("at least one count"), "{e}");
}
