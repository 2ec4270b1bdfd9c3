//! Test 2: the cell, driven by the controller at 1 kHz, reproduces the
//! speed of the car on the road under the same powertrain torque.
//!
//! The rig (tests/common) integrates the cell shaft `J_cell·ω̇ = e − R·ω −
//! T_cell` (T_cell held over each sample) and, independently, the car
//! `M·v̇ = e/r_w − F_road(v) − M·g·sin α`, both by RK4 at 20 steps per
//! sample; the error is `|r_w·ω − v|` at every fine step. Run with
//! `--nocapture` for the tables.

mod common;

use bondcell_cellctl::paper::TABLE_I_MASS;
use bondcell_cellctl::{CellMachine, Config, Mode, TorqueSource};
use common::{worst_settling, Car, Law, Outcome, Profile, Rig, Speed, J_CELL, R_CELL};

const DT: f64 = 1e-3;
const N: usize = 20;
const KMH: f64 = 3.6;

/// Steps only, on the sample grid — a powertrain controller on the cell's
/// clock that updates first, as the lead's simulation runs them — both
/// signs.
fn staircase(dt: f64, n: usize) -> Profile {
    Profile::new(
        dt / n as f64,
        &[
            (0.0, 0.0, 0.0),
            (0.5, 700.0, 0.0),
            (2.5, 300.0, 0.0),
            (3.5, -300.0, 0.0),
            (5.0, 400.0, 0.0),
            (7.0, 900.0, 0.0),
            (9.5, -500.0, 0.0),
            (11.0, -200.0, 0.0),
            (13.5, 0.0, 0.0),
        ],
    )
}

/// Steps and ramps, both signs, the steps `offset` seconds into a sample
/// (so the cell misses each for the rest of that sample).
fn mixed(dt: f64, n: usize, offset: f64) -> Profile {
    let o = offset;
    Profile::new(
        dt / n as f64,
        &[
            (0.0, 0.0, 0.0),
            (0.5 + o, 700.0, 0.0),
            (2.5 + o, 700.0, -500.0),
            (4.5 + o, -300.0, 0.0),
            (6.0 + o, 400.0, 0.0),
            (6.5 + o, 400.0, 100.0),
            (9.5 + o, -500.0, 0.0),
            (11.0 + o, -500.0, 200.0),
            (13.5 + o, 0.0, 0.0),
        ],
    )
}

/// Continuous torque: ramps only, up to 2400 N·m/s.
fn ramps(dt: f64, n: usize) -> Profile {
    Profile::new(
        dt / n as f64,
        &[
            (0.0, 0.0, 0.0),
            (0.5, 0.0, 1400.0),
            (1.0, 700.0, 0.0),
            (2.5, 700.0, -500.0),
            (4.5, -300.0, 0.0),
            (6.0, -300.0, 1400.0),
            (6.5, 400.0, 100.0),
            (9.5, 700.0, -2400.0),
            (10.0, -500.0, 0.0),
            (11.0, -500.0, 200.0),
            (13.5, 0.0, 0.0),
        ],
    )
}

struct Case {
    name: &'static str,
    car: Car,
    /// the profile's torques scale with the mass, for like accelerations
    scale: f64,
}

fn cases() -> Vec<Case> {
    let t1 = Car::table_i();
    let toy = |m: f64| Car {
        m,
        a: 0.013 * m * 9.8,
        c: 0.003,
        ..t1
    };
    vec![
        Case {
            name: "Table I",
            car: t1,
            scale: 1.0,
        },
        Case {
            name: "10x heavier",
            car: Car {
                m: 13000.0,
                a: 0.013 * 13000.0 * 9.8,
                ..t1
            },
            scale: 10.0,
        },
        Case {
            name: "2 kg, J_veh < J_cell",
            car: toy(2.0),
            scale: 2.0 / TABLE_I_MASS,
        },
        Case {
            name: "0.25 kg, rho = 9.8",
            car: toy(0.25),
            scale: 0.25 / TABLE_I_MASS,
        },
        Case {
            name: "negative drag",
            car: Car {
                b: -20.0,
                c: -0.48,
                ..t1
            },
            scale: 1.0,
        },
        Case {
            name: "grade +6 %",
            car: Car { grade: 0.06, ..t1 },
            scale: 1.0,
        },
        Case {
            name: "grade -4 %",
            car: Car { grade: -0.04, ..t1 },
            scale: 1.0,
        },
    ]
}

/// The Table II cell with limits out of the way (limits are test 4's).
fn config(car: &Car, mode: Mode, dt: f64) -> Config {
    Config {
        road: car.target(),
        cell: CellMachine {
            max_torque: 1e5,
            max_power: 1e8,
            ..CellMachine::table_ii()
        },
        source: TorqueSource::Sensor,
        mode,
        period: dt,
    }
}

fn rig<'a>(car: &Car, p: &'a Profile, law: Law, mode: Mode, dt: f64, j_true: f64) -> Rig<'a> {
    Rig {
        cfg: config(car, mode, dt),
        j: j_true,
        r: R_CELL,
        car: *car,
        profile: p,
        substeps: N,
        duration: 16.0,
        law,
        speed: Speed::Exact,
        seed: 1,
        signal: None,
    }
}

fn run(car: &Car, p: &Profile, law: Law, mode: Mode, dt: f64) -> Outcome {
    rig(car, p, law, mode, dt, J_CELL).run()
}

fn rho(car: &Car) -> f64 {
    J_CELL / (car.m * car.rw * car.rw)
}

/// The speed kick (km/h) of the largest jump missed for `unseen` seconds:
/// `|1 − ρ|·|Δe|·(1 − f)·dt/J_cell`, as a vehicle speed.
fn kick_kmh(car: &Car, p: &Profile, unseen: f64) -> f64 {
    (1.0 - rho(car)).abs() * p.largest_jump() * unseen / J_CELL * car.rw * KMH
}

#[test]
fn synchronised_steps_are_emulated_to_better_than_0_01_kmh() {
    eprintln!("staircase (steps on the sample grid), 1 kHz, sensor; max | final error km/h");
    eprintln!(
        "{:22} {:>6} {:>8} | {:>17} | {:>17} | {:>17}",
        "case", "rho", "top km/h", "eq. 5 at t_k", "InverseDynamics", "VirtualVehicle"
    );
    let vv = Mode::virtual_vehicle(J_CELL, DT);
    for case in cases() {
        let p = staircase(DT, N).scaled(case.scale);
        let lit = run(&case.car, &p, Law::LiteralEq5, Mode::InverseDynamics, DT);
        let id = run(&case.car, &p, Law::Controller, Mode::InverseDynamics, DT);
        let v = run(&case.car, &p, Law::Controller, vv, DT);
        eprintln!(
            "{:22} {:6.4} {:8.1} | {:8.5} {:8.5} | {:8.5} {:8.5} | {:8.5} {:8.5}",
            case.name,
            rho(&case.car),
            lit.top_kmh,
            lit.max_kmh,
            lit.final_kmh,
            id.max_kmh,
            id.final_kmh,
            v.max_kmh,
            v.final_kmh
        );
        assert!(id.max_kmh < 1e-3, "{}: ID {}", case.name, id.max_kmh);
        assert!(v.max_kmh < 1e-3, "{}: VV {}", case.name, v.max_kmh);
        assert!(lit.max_kmh > 10.0 * id.max_kmh, "{}", case.name);
        for c in &id.commands {
            assert!(c.fault.is_ok());
        }
    }
    // Eq. 5 at t_k leaves R·(ω(t) − ω_k) out: the cell acts R·dt/(2·J_cell)
    // heavier (0.24 %), which shows as that share of the speed reached.
    let t1 = Car::table_i();
    let p = staircase(DT, N);
    let lit = run(&t1, &p, Law::LiteralEq5, Mode::InverseDynamics, DT);
    let share = R_CELL * DT / (2.0 * J_CELL);
    assert!(
        lit.max_kmh > 0.6 * share * lit.top_kmh && lit.max_kmh < 1.2 * share * lit.top_kmh,
        "literal eq. 5: {} km/h vs {share} of {} km/h",
        lit.max_kmh,
        lit.top_kmh
    );
}

#[test]
fn a_step_between_samples_kicks_and_only_the_virtual_vehicle_pulls_back() {
    let unseen = 0.65 * DT; // the steps come 0.35 ms into the 1 ms sample
    eprintln!("steps 0.35 ms into the sample + ramps, 1 kHz, sensor; km/h");
    eprintln!(
        "{:22} {:>7} | {:>26} | {:>35}",
        "case", "kick", "InverseDynamics max fin rms", "VirtualVehicle max fin rms >0.01"
    );
    let vv = Mode::virtual_vehicle(J_CELL, DT);
    for case in cases() {
        let p = mixed(DT, N, 0.35e-3).scaled(case.scale);
        let kick = kick_kmh(&case.car, &p, unseen);
        let id = run(&case.car, &p, Law::Controller, Mode::InverseDynamics, DT);
        let v = run(&case.car, &p, Law::Controller, vv, DT);
        eprintln!(
            "{:22} {:7.4} | {:8.4} {:8.5} {:8.5} | {:8.4} {:8.5} {:8.5} {:6.2} %",
            case.name,
            kick,
            id.max_kmh,
            id.final_kmh,
            id.rms_kmh,
            v.max_kmh,
            v.final_kmh,
            v.rms_kmh,
            100.0 * v.above_001
        );
        // The virtual vehicle ends where the road does...
        assert!(
            v.final_kmh < 0.01,
            "{}: VV final {}",
            case.name,
            v.final_kmh
        );
        // ...its worst error is the kick no sampled law can avoid...
        assert!(
            v.max_kmh <= 1.02 * kick + 0.01,
            "{}: VV {} vs kick {kick}",
            case.name,
            v.max_kmh
        );
        if kick > 0.1 {
            assert!(v.max_kmh > 0.9 * kick, "{}", case.name);
            // ...while inverse dynamics keeps what it misses
            assert!(id.rms_kmh > 10.0 * v.rms_kmh, "{}", case.name);
            assert!(id.final_kmh > 0.01, "{}", case.name);
        } else {
            // the toys' torques are tiny: both within target
            assert!(id.max_kmh < 0.01 && v.max_kmh < 0.01, "{}", case.name);
        }
    }
}

#[test]
fn the_kick_scales_with_the_period_and_ramps_need_the_speed_loop() {
    let car = Car::table_i();
    eprintln!("Table I, sensor: max | final km/h against the sample period");
    let mut kick_vv = Vec::new();
    for dt in [1e-3, 5e-4, 2e-4, 1e-4] {
        let vv = Mode::virtual_vehicle(J_CELL, dt);
        let m = mixed(dt, N, 0.35 * dt);
        let r = ramps(dt, N);
        let id_m = run(&car, &m, Law::Controller, Mode::InverseDynamics, dt);
        let vv_m = run(&car, &m, Law::Controller, vv, dt);
        let id_r = run(&car, &r, Law::Controller, Mode::InverseDynamics, dt);
        let vv_r = run(&car, &r, Law::Controller, vv, dt);
        eprintln!(
            "{:5.0} Hz  steps+ramps: ID {:7.4} {:7.4}  VV {:7.4} {:7.5} | ramps only: ID {:7.4} {:7.4}  VV {:7.5} {:7.5}",
            1.0 / dt,
            id_m.max_kmh,
            id_m.final_kmh,
            vv_m.max_kmh,
            vv_m.final_kmh,
            id_r.max_kmh,
            id_r.final_kmh,
            vv_r.max_kmh,
            vv_r.final_kmh
        );
        kick_vv.push(vv_m.max_kmh);
        // ramps: eq. 5 holds e_k while e moves, (1 − ρ)·ė·dt/2 missed per
        // sample, kept; the speed loop leaves (1 − ρ)·ė·dt/(2·kp), plus the
        // virtual vehicle's own hold, e·dt/(2·J_veh) while e ≠ e(0).
        let Mode::VirtualVehicle { kp, .. } = vv else {
            unreachable!()
        };
        let transient = (1.0 - rho(&car)) * 2400.0 * dt / (2.0 * kp) * car.rw * KMH;
        let hold = 700.0 * dt / (2.0 * car.shaft_inertia()) * car.rw * KMH;
        assert!(
            vv_r.max_kmh < 1.2 * (transient + hold),
            "{} vs {transient} + {hold}",
            vv_r.max_kmh
        );
        let missed = (1.0 - rho(&car)) * 1200.0 * dt / (2.0 * J_CELL) * car.rw * KMH;
        assert!(id_r.max_kmh > 0.5 * missed, "{} vs {missed}", id_r.max_kmh);
    }
    // the kick is proportional to the period
    assert!((kick_vv[3] / kick_vv[0] - 0.1).abs() < 0.01, "{kick_vv:?}");
}

#[test]
fn a_cell_inertia_two_percent_off_spoils_inverse_dynamics_not_the_virtual_vehicle() {
    // The law divides by J_cell: with the real rotor 2 % heavier or
    // lighter, inverse dynamics emulates a car 2 % off in mass. The speed
    // loop does not care. (Also the check that these tests can fail.)
    let car = Car::table_i();
    let p = staircase(DT, N);
    let vv = Mode::virtual_vehicle(J_CELL, DT);
    for j_true in [J_CELL * 0.98, J_CELL * 1.02] {
        let id = rig(&car, &p, Law::Controller, Mode::InverseDynamics, DT, j_true).run();
        let v = rig(&car, &p, Law::Controller, vv, DT, j_true).run();
        eprintln!(
            "J_cell {:.4} (model {J_CELL}): ID max {:.4} km/h, VV max {:.5} km/h",
            j_true, id.max_kmh, v.max_kmh
        );
        assert!(id.max_kmh > 0.3, "{}", id.max_kmh);
        assert!(v.max_kmh < 2e-3, "{}", v.max_kmh);
    }
}

#[test]
fn torque_settles_within_100_ms_after_a_step_40_cfr_1066_245() {
    let car = Car::table_i();
    let p = mixed(DT, N, 0.35e-3);
    let vv = Mode::virtual_vehicle(J_CELL, DT);
    let window = 300;
    let mut report = Vec::new();
    for (name, source, mode) in [
        ("sensor, ID", TorqueSource::Sensor, Mode::InverseDynamics),
        ("sensor, VV", TorqueSource::Sensor, vv),
        (
            "observer 5 ms, ID",
            TorqueSource::Observer { tau: 5e-3 },
            Mode::InverseDynamics,
        ),
        (
            "observer 5 ms, VV",
            TorqueSource::Observer { tau: 5e-3 },
            vv,
        ),
        (
            "observer 20 ms, ID",
            TorqueSource::Observer { tau: 20e-3 },
            Mode::InverseDynamics,
        ),
        (
            "observer 50 ms, ID",
            TorqueSource::Observer { tau: 50e-3 },
            Mode::InverseDynamics,
        ),
    ] {
        let mut r = rig(&car, &p, Law::Controller, mode, DT, J_CELL);
        r.cfg.source = source;
        let o = r.run();
        let settle = worst_settling(&o, &r.cfg, window);
        eprintln!("{name:20}: worst settling to ±10 % {:5.1} ms", settle * 1e3);
        report.push((name, settle));
    }
    for &(name, settle) in &report[..5] {
        assert!(settle < 0.1, "{name}: {settle} s");
    }
    // a first-order lag needs 2.3·τ: τ = 50 ms is too slow for 1066.245
    assert!(report[5].1 > 0.1, "{:?}", report[5]);
    // with the sensor, the next sample
    assert!(report[0].1 <= 2.0 * DT, "{:?}", report[0]);
}
