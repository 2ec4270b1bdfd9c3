//! Test 3: sensorless operation (eq. 6) with an encoder, against the
//! torque sensor; the fragility DESIGN §3 warns of (Akpolat et al.), and
//! what the virtual-vehicle mode does about it. Run with `--nocapture` for
//! the tables.
//!
//! Encoder: `counts` per revolution, the angle quantised, the speed
//! differenced over the 1 ms sample (so it is the mean over the last
//! sample, `SpeedSignal::SampleMean`), plus optional uniform noise from an
//! LCG. Profile: the staircase of test 2 (steps up to 1400 N·m on the
//! sample grid), Table I car, Table II cell.

mod common;

use bondcell_cellctl::{CellMachine, Config, Mode, SpeedSignal, TorqueSource};
use common::{
    ripple, run_with_driver, Car, Driver, Law, Outcome, Profile, Rig, Speed, J_CELL, R_CELL,
};

const DT: f64 = 1e-3;
const N: usize = 20;
const TAUS: [f64; 6] = [0.5e-3, 1e-3, 2e-3, 5e-3, 10e-3, 20e-3];

fn staircase() -> Profile {
    Profile::new(
        DT / N as f64,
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

fn config(source: TorqueSource, mode: Mode) -> Config {
    Config {
        road: Car::table_i().target(),
        cell: CellMachine {
            max_torque: 1e5,
            max_power: 1e8,
            ..CellMachine::table_ii()
        },
        source,
        mode,
        period: DT,
    }
}

fn run(
    p: &Profile,
    source: TorqueSource,
    mode: Mode,
    speed: Speed,
    signal: Option<SpeedSignal>,
) -> Outcome {
    Rig {
        cfg: config(source, mode),
        j: J_CELL,
        r: R_CELL,
        car: Car::table_i(),
        profile: p,
        substeps: N,
        duration: 16.0,
        law: Law::Controller,
        speed,
        seed: 7,
        signal,
    }
    .run()
}

fn vv() -> Mode {
    Mode::virtual_vehicle(J_CELL, DT)
}

#[test]
fn the_observer_lag_stays_in_inverse_dynamics_and_is_pulled_back_by_the_virtual_vehicle() {
    // Exact speed: only the observer's lag. In inverse dynamics the cell
    // misses (1 − ρ)·(e − ê) for good, and ∫(e − ê) ≈ (τ + dt)·e: the
    // error is proportional to the torque of the moment, ≈ (τ + dt)·e/J_cell.
    let p = staircase();
    let s = run(
        &p,
        TorqueSource::Sensor,
        Mode::InverseDynamics,
        Speed::Exact,
        None,
    );
    eprintln!("exact speed; km/h         ID max      rms |    VV max     rms   final");
    eprintln!(
        "sensor             {:10.4} {:8.4} | {:8.4}",
        s.max_kmh,
        s.rms_kmh,
        run(&p, TorqueSource::Sensor, vv(), Speed::Exact, None).max_kmh
    );
    let mut last_id = 0.0;
    for tau in TAUS {
        let src = TorqueSource::Observer { tau };
        let id = run(&p, src, Mode::InverseDynamics, Speed::Exact, None);
        let v = run(&p, src, vv(), Speed::Exact, None);
        eprintln!(
            "observer {:5.1} ms  {:10.4} {:8.4} | {:8.4} {:7.4} {:7.5}",
            tau * 1e3,
            id.max_kmh,
            id.rms_kmh,
            v.max_kmh,
            v.rms_kmh,
            v.final_kmh
        );
        let car = Car::table_i();
        let lag = (1.0 - J_CELL / car.shaft_inertia()) * 900.0 * tau / J_CELL * car.rw * 3.6;
        assert!(id.max_kmh > 0.8 * lag, "τ {tau}: {} vs {lag}", id.max_kmh);
        assert!(id.max_kmh > last_id, "grows with τ");
        last_id = id.max_kmh;
        assert!(v.rms_kmh < id.rms_kmh / 5.0, "τ {tau}");
        assert!(v.final_kmh < 0.01, "τ {tau}: {}", v.final_kmh);
    }
}

#[test]
fn encoder_noise_through_the_derivative_grows_as_tau_shrinks() {
    let p = staircase();
    eprintln!(
        "encoder; max/rms km/h and torque ripple (rms of T_k − T_(k−1) at steady torque, N·m)"
    );
    for speed in [
        Speed::Encoder {
            counts: 1 << 12,
            noise: 0.0,
        },
        Speed::Encoder {
            counts: 1 << 16,
            noise: 0.0,
        },
        Speed::Encoder {
            counts: 1 << 20,
            noise: 0.0,
        },
        Speed::Encoder {
            counts: 1 << 16,
            noise: 0.01,
        },
        Speed::Encoder {
            counts: 1 << 16,
            noise: 0.1,
        },
    ] {
        let Speed::Encoder { counts, noise } = speed else {
            unreachable!()
        };
        let s_id = run(&p, TorqueSource::Sensor, Mode::InverseDynamics, speed, None);
        let s_vv = run(&p, TorqueSource::Sensor, vv(), speed, None);
        eprintln!(
            "2^{:2} counts, noise {noise:4} rad/s | sensor: ID {:7.4} {:7.4} rip {:6.2} | VV {:7.4} {:7.4} rip {:6.2}",
            counts.trailing_zeros(),
            s_id.max_kmh,
            s_id.rms_kmh,
            ripple(&s_id),
            s_vv.max_kmh,
            s_vv.rms_kmh,
            ripple(&s_vv)
        );
        let mut last = f64::INFINITY;
        for tau in TAUS {
            let src = TorqueSource::Observer { tau };
            let id = run(&p, src, Mode::InverseDynamics, speed, None);
            let v = run(&p, src, vv(), speed, None);
            let (rip_id, rip_vv) = (ripple(&id), ripple(&v));
            eprintln!(
                "    observer {:5.1} ms: ID {:7.3} {:7.3} rip {:7.2} | VV {:7.3} {:7.3} rip {:7.2}",
                tau * 1e3,
                id.max_kmh,
                id.rms_kmh,
                rip_id,
                v.max_kmh,
                v.rms_kmh,
                rip_vv
            );
            assert!(rip_id < last, "ripple falls as τ grows");
            last = rip_id;
            assert!(v.rms_kmh < id.rms_kmh / 5.0);
        }
        // the noise goes through J_cell·d/dt; with the sensor only R·ω
        // sees it: less than a fifth of the smoothest observer's
        assert!(ripple(&s_id) < last / 5.0, "{} vs {last}", ripple(&s_id));
    }
    // coarse encoder, short τ: hundreds of N·m of chatter (J·Δω_q/τ)
    let coarse = run(
        &p,
        TorqueSource::Observer { tau: 0.5e-3 },
        Mode::InverseDynamics,
        Speed::Encoder {
            counts: 1 << 12,
            noise: 0.0,
        },
        None,
    );
    assert!(ripple(&coarse) > 100.0, "{}", ripple(&coarse));
    // more noise, more ripple
    let rip = |noise| {
        ripple(&run(
            &p,
            TorqueSource::Observer { tau: 1e-3 },
            Mode::InverseDynamics,
            Speed::Encoder {
                counts: 1 << 16,
                noise,
            },
            None,
        ))
    };
    let (r0, r1, r2) = (rip(0.0), rip(0.01), rip(0.1));
    assert!(r0 < r1 && r1 < r2, "{r0} {r1} {r2}");
}

#[test]
fn a_differenced_encoder_speed_is_half_a_sample_old() {
    // Told the truth (SampleMean), inverse dynamics with the sensor stays
    // within 0.01 km/h on a 2^16-count encoder; taking the mean speed for
    // ω(t_k) brings back the R·ω̇·dt/2 error of eq. 5 at t_k.
    let p = staircase();
    let enc = Speed::Encoder {
        counts: 1 << 16,
        noise: 0.0,
    };
    let right = run(
        &p,
        TorqueSource::Sensor,
        Mode::InverseDynamics,
        enc,
        Some(SpeedSignal::SampleMean),
    );
    let wrong = run(
        &p,
        TorqueSource::Sensor,
        Mode::InverseDynamics,
        enc,
        Some(SpeedSignal::Instant),
    );
    eprintln!(
        "2^16 encoder, sensor, ID: SampleMean {:.5} km/h, taken as Instant {:.5} km/h",
        right.max_kmh, wrong.max_kmh
    );
    assert!(right.max_kmh < 0.01, "{}", right.max_kmh);
    assert!(wrong.max_kmh > 5.0 * right.max_kmh);
}

#[test]
fn inside_a_drivers_speed_loop_the_observer_destabilises_inverse_dynamics() {
    // Akpolat et al.: the driver (a PI on its own vehicle's speed, every
    // 10 ms) closes a loop through the emulation. The cell shows the
    // driver J_veh only as far as it sees e_PWT in time; sensorless it is
    // blind for a sample plus τ, during which the driver's torque step
    // accelerates the bare J_cell: a loop gain of about
    // kp·r_w²·(τ + dt)/J_cell, unstable above ~1.
    let car = Car::table_i();
    let enc = Speed::Encoder {
        counts: 1 << 16,
        noise: 0.0,
    };
    let fast_vv = |alpha: f64| {
        let kp = alpha * J_CELL / DT;
        Mode::VirtualVehicle {
            kp,
            ki: kp * kp / (4.0 * J_CELL),
        }
    };
    let gentle = Driver {
        kp: 1300.0,
        ki: 260.0,
        every: 10,
        top: 50.0 / 3.6,
        ramp: 5.0,
        hold: 3.0,
    };
    let firm = Driver {
        kp: 6500.0,
        ki: 6500.0,
        ..gentle
    };
    let run = |source, mode, d: Driver| run_with_driver(config(source, mode), car, enc, d, 16.0);
    let gain = |d: &Driver, tau: f64| d.kp * car.rw * car.rw * (tau + DT) / J_CELL;
    eprintln!("driver in the loop, 2^16 encoder; max km/h or the trip");
    let show = |name: &str, o: &Outcome| match o.tripped_at {
        Some((t, f)) => eprintln!("  {name:34} tripped {f} at {t:.3} s"),
        None => eprintln!("  {name:34} max {:8.4} rms {:7.4}", o.max_kmh, o.rms_kmh),
    };
    for (dname, d) in [("gentle", gentle), ("firm", firm)] {
        let s_id = run(TorqueSource::Sensor, Mode::InverseDynamics, d);
        let s_vv = run(TorqueSource::Sensor, vv(), d);
        show(&format!("{dname}: sensor, ID"), &s_id);
        show(&format!("{dname}: sensor, VV"), &s_vv);
        assert!(
            s_id.tripped_at.is_none() && s_id.max_kmh < 0.01,
            "{}",
            s_id.max_kmh
        );
        assert!(
            s_vv.tripped_at.is_none() && s_vv.max_kmh < 0.05,
            "{}",
            s_vv.max_kmh
        );
        for tau in [0.5e-3, 2e-3, 10e-3] {
            let src = TorqueSource::Observer { tau };
            let id = run(src, Mode::InverseDynamics, d);
            let v = run(src, vv(), d);
            let v8 = run(src, fast_vv(0.8), d);
            let g = gain(&d, tau);
            show(
                &format!("{dname}: obs {:4.1} ms, ID (gain {g:4.2})", tau * 1e3),
                &id,
            );
            show(&format!("{dname}: obs {:4.1} ms, VV", tau * 1e3), &v);
            show(
                &format!("{dname}: obs {:4.1} ms, VV kp·dt/J 0.8", tau * 1e3),
                &v8,
            );
            // inverse dynamics: stable exactly when the loop gain is below 1
            assert_eq!(
                id.tripped_at.is_none(),
                g < 1.0,
                "{dname} τ {tau}: gain {g}"
            );
            // the virtual vehicle with a fast loop holds every case here
            assert!(v8.tripped_at.is_none(), "{dname} τ {tau}");
            assert!(v8.rms_kmh < 0.5);
        }
    }
}
