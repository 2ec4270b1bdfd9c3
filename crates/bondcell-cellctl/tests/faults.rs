//! Test 4: trips (zero torque in the same step, latched until reset),
//! limits (torque, power; not latched), configuration checks, and no
//! panic or non-finite output on any input.

mod common;

use bondcell_cellctl::{
    CellController, CellMachine, Command, Config, ConfigError, Fault, Loss, Measurement, Mode,
    RoadTarget, TorqueSource, TORQUE_READING_FACTOR,
};
use common::{Lcg, J_CELL, R_CELL};

const BAD: [f64; 3] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];

fn all_configs() -> Vec<Config> {
    let base = Config::table_ii();
    let vv = Mode::virtual_vehicle(J_CELL, 1e-3);
    let obs = TorqueSource::Observer { tau: 5e-3 };
    vec![
        base,
        base.with_mode(vv),
        base.with_source(obs),
        base.with_source(obs).with_mode(vv),
    ]
}

fn good(k: usize) -> Measurement {
    Measurement {
        speed: 30.0 + 0.001 * k as f64,
        shaft_torque: 400.0,
        applied_torque: 390.0,
    }
}

/// 50 steps of `good` with the drive applying what was commanded (as a
/// drive does: the current-sensor check compares the two).
fn warm(ctl: &mut CellController) -> Command {
    let mut last = Command::default();
    for k in 0..50 {
        let m = Measurement {
            applied_torque: if k == 0 { 390.0 } else { last.torque },
            ..good(k)
        };
        last = ctl.step(&m);
        assert!(last.fault.is_ok(), "{}", last.fault);
    }
    last
}

#[test]
fn a_non_finite_measurement_trips_in_the_same_step_and_latches_until_reset() {
    for cfg in all_configs() {
        let observer = matches!(cfg.source, TorqueSource::Observer { .. });
        for field in 0..3 {
            for bad in BAD {
                let mut ctl = CellController::new(cfg).unwrap();
                let before = warm(&mut ctl);
                assert!(before.torque.abs() > 1.0);
                let mut m = good(50);
                match field {
                    0 => m.speed = bad,
                    1 => m.shaft_torque = bad,
                    _ => m.applied_torque = bad,
                }
                let cmd = ctl.step(&m);
                if field == 1 && observer {
                    // documented: the sensor reading is not read at all
                    assert!(cmd.fault.is_ok(), "{cfg:?}");
                    continue;
                }
                assert_eq!(cmd.torque, 0.0, "field {field} = {bad}, {cfg:?}");
                assert!(cmd.fault.contains(Fault::NON_FINITE_INPUT));
                assert!(cmd.fault.is_tripped());
                assert!(cmd.powertrain_torque.is_finite() && cmd.virtual_speed.is_finite());
                assert_eq!(ctl.fault(), Fault::NON_FINITE_INPUT);
                // latched: good measurements do not bring the torque back
                for k in 0..100 {
                    let c = ctl.step(&good(51 + k));
                    assert_eq!(c.torque, 0.0);
                    assert!(c.fault.contains(Fault::NON_FINITE_INPUT));
                }
                ctl.reset();
                assert!(ctl.fault().is_ok());
                let after = warm(&mut ctl);
                assert!(after.torque.abs() > 1.0);
            }
        }
    }
}

#[test]
fn overspeed_trips_either_way_round() {
    for cfg in all_configs() {
        let max = cfg.cell.max_speed;
        for speed in [max * 1.0001, -max * 1.0001, 1e300] {
            let mut ctl = CellController::new(cfg).unwrap();
            warm(&mut ctl);
            let cmd = ctl.step(&Measurement { speed, ..good(50) });
            assert_eq!(cmd.torque, 0.0);
            // (a jump from 30 rad/s is an implausible reading too)
            assert!(cmd.fault.contains(Fault::OVERSPEED), "{speed}");
            assert!(!cmd.fault.is_limited(), "{speed}");
            assert_eq!(ctl.step(&good(51)).torque, 0.0);
        }
        // at the limit itself: fine
        let mut ctl = CellController::new(cfg).unwrap();
        assert!(!ctl
            .step(&Measurement {
                speed: max,
                ..good(0)
            })
            .fault
            .is_tripped());
    }
}

#[test]
fn torque_readings_beyond_the_sane_bound_trip() {
    for cfg in all_configs() {
        let observer = matches!(cfg.source, TorqueSource::Observer { .. });
        let mut ctl = CellController::new(cfg).unwrap();
        // (readings no drive produces: the applied torque jumps off the command)
        ctl.set_reading_checks(false);
        let bound = ctl.torque_reading_limit();
        assert_eq!(bound, TORQUE_READING_FACTOR * cfg.cell.max_torque);
        warm(&mut ctl);
        // beyond the cell's own limit but within the bound: a limit, no trip
        let cmd = ctl.step(&Measurement {
            shaft_torque: 0.9 * bound,
            applied_torque: 0.9 * bound,
            ..good(50)
        });
        assert!(!cmd.fault.is_tripped(), "{}", cmd.fault);
        let cmd = ctl.step(&Measurement {
            shaft_torque: -1.01 * bound,
            ..good(51)
        });
        assert_eq!(cmd.fault.is_tripped(), !observer);
        let cmd = ctl.step(&Measurement {
            applied_torque: 1.01 * bound,
            ..good(52)
        });
        assert_eq!(cmd.torque, 0.0);
        assert!(cmd.fault.contains(Fault::TORQUE_READING));
    }
    let mut ctl = CellController::new(Config::table_ii()).unwrap();
    assert!(ctl.set_torque_reading_limit(f64::NAN).is_err());
    assert!(ctl.set_torque_reading_limit(-1.0).is_err());
    ctl.set_torque_reading_limit(f64::INFINITY).unwrap();
    let cmd = ctl.step(&Measurement {
        shaft_torque: 1e6,
        ..good(0)
    });
    assert!(cmd.fault.contains(Fault::TORQUE_LIMIT) && !cmd.fault.is_tripped());
}

#[test]
fn torque_and_power_limits_cut_without_latching() {
    for cfg in all_configs() {
        let (t_max, p_max) = (cfg.cell.max_torque, cfg.cell.max_power);
        let mut ctl = CellController::new(cfg).unwrap();
        // (the applied torque here is 1.5 times the command: no drive's)
        ctl.set_reading_checks(false);
        // slow, a huge drive torque: the torque limit
        let mut saw_torque_limit = false;
        for k in 0..200 {
            let cmd = ctl.step(&Measurement {
                speed: 10.0,
                shaft_torque: 5000.0,
                // (what the observer infers the powertrain torque from)
                applied_torque: if k == 0 { 0.0 } else { 1.5 * t_max },
            });
            assert!(!cmd.fault.is_tripped());
            assert!(cmd.torque.abs() <= t_max);
            if cmd.fault.contains(Fault::TORQUE_LIMIT) {
                saw_torque_limit = true;
                assert_eq!(cmd.torque, t_max, "loads (opposes ω > 0)");
            }
        }
        assert!(saw_torque_limit, "{cfg:?}");
        // back within: the flag goes
        ctl.reset();
        let cmd = warm(&mut ctl);
        assert!(cmd.fault.is_ok());

        // fast: the power limit, |T·ω| <= P_max, either sign of ω
        for w in [150.0, -150.0] {
            let mut ctl = CellController::new(cfg).unwrap();
            ctl.set_reading_checks(false);
            let mut saw = false;
            for k in 0..200 {
                let cmd = ctl.step(&Measurement {
                    speed: w,
                    shaft_torque: 2000.0 * w.signum(),
                    applied_torque: if k == 0 {
                        0.0
                    } else {
                        1.5 * p_max / 150.0 * w.signum()
                    },
                });
                assert!(!cmd.fault.is_tripped());
                assert!((cmd.torque * w).abs() <= p_max * (1.0 + 1e-12));
                if cmd.fault.contains(Fault::POWER_LIMIT) {
                    saw = true;
                    assert!(!cmd.fault.contains(Fault::TORQUE_LIMIT));
                    assert!(cmd.torque * w > 0.0, "absorbs power");
                }
            }
            assert!(saw, "{cfg:?} ω {w}");
            // limits are not latched: the next reasonable request is clean
            ctl.reset();
            assert!(ctl.step(&good(0)).fault.is_ok());
        }
    }
}

#[test]
fn an_overflowing_target_trips_numerically_instead_of_commanding_infinity() {
    // a 1e-300 kg car: J_cell/J_veh ~ 1e305, eq. 5 overflows
    let cfg = Config {
        road: RoadTarget {
            mass: 1e-300,
            wheel_radius: 1e-3,
            a: 0.0,
            b: 0.0,
            c: 0.0,
            ..RoadTarget::table_i()
        },
        ..Config::table_ii()
    };
    cfg.validate().unwrap();
    let mut ctl = CellController::new(cfg).unwrap();
    let cmd = ctl.step(&Measurement {
        speed: 1.0,
        shaft_torque: 1000.0,
        applied_torque: 0.0,
    });
    assert_eq!(cmd.torque, 0.0);
    assert!(cmd.fault.contains(Fault::NUMERIC), "{}", cmd.fault);
    assert!(cmd.powertrain_torque.is_finite() && cmd.virtual_speed.is_finite());
}

#[test]
fn invalid_configurations_are_refused_by_name() {
    let base = Config::table_ii();
    let road = |f: fn(&mut RoadTarget)| {
        let mut c = base;
        f(&mut c.road);
        CellController::new(c).err()
    };
    let cell = |f: fn(&mut CellMachine)| {
        let mut c = base;
        f(&mut c.cell);
        CellController::new(c).err()
    };
    use ConfigError::*;
    assert_eq!(
        road(|r| r.mass = 0.0),
        Some(NotPositive { name: "road.mass" })
    );
    assert_eq!(
        road(|r| r.mass = f64::NAN),
        Some(NotFinite { name: "road.mass" })
    );
    assert_eq!(
        road(|r| r.wheel_radius = -0.3),
        Some(NotPositive {
            name: "road.wheel_radius"
        })
    );
    assert_eq!(
        road(|r| r.c = f64::INFINITY),
        Some(NotFinite { name: "road.c" })
    );
    assert_eq!(road(|r| r.v0 = 0.0), Some(NotPositive { name: "road.v0" }));
    assert_eq!(
        road(|r| r.gravity = -9.8),
        Some(Negative {
            name: "road.gravity"
        })
    );
    assert_eq!(
        road(|r| r.grade = f64::NAN),
        Some(NotFinite { name: "road.grade" })
    );
    // a fade so sharp that the 1 kHz sampling cannot follow it
    assert_eq!(road(|r| r.v0 = 1e-6), Some(Unstable { name: "road" }));
    assert_eq!(
        cell(|c| c.inertia = 0.0),
        Some(NotPositive {
            name: "cell.inertia"
        })
    );
    assert_eq!(
        cell(|c| c.loss = Loss::Viscous(-1.0)),
        Some(Negative { name: "cell.loss" })
    );
    assert_eq!(
        cell(|c| c.max_torque = 0.0),
        Some(NotPositive {
            name: "cell.max_torque"
        })
    );
    assert_eq!(
        cell(|c| c.max_power = f64::NAN),
        Some(NotFinite {
            name: "cell.max_power"
        })
    );
    assert_eq!(
        cell(|c| c.max_speed = f64::INFINITY),
        Some(NotFinite {
            name: "cell.max_speed"
        })
    );
    assert!(
        cell(|c| c.max_power = f64::INFINITY).is_none(),
        "no power limit is fine"
    );
    let with = |source, mode, period| {
        CellController::new(Config {
            source,
            mode,
            period,
            ..base
        })
        .err()
    };
    let s = TorqueSource::Sensor;
    let id = Mode::InverseDynamics;
    assert_eq!(with(s, id, 0.0), Some(NotPositive { name: "period" }));
    assert_eq!(
        with(TorqueSource::Observer { tau: 0.4e-3 }, id, 1e-3),
        Some(OutOfRange { name: "source.tau" })
    );
    let vv = |kp, ki| Mode::VirtualVehicle { kp, ki };
    // kp·dt/J_cell = 1 (deadbeat and beyond) and ki·dt²/J >= kp·dt/J
    assert_eq!(
        with(s, vv(252.0, 0.0), 1e-3),
        Some(Unstable { name: "mode.kp" })
    );
    assert_eq!(
        with(s, vv(50.0, 2e5), 1e-3),
        Some(Unstable { name: "mode.ki" })
    );
    assert_eq!(
        with(s, vv(0.0, 10.0), 1e-3),
        Some(Unstable { name: "mode.ki" })
    );
    assert_eq!(
        with(s, vv(-1.0, 0.0), 1e-3),
        Some(Negative { name: "mode.kp" })
    );
    assert!(with(s, Mode::virtual_vehicle(J_CELL, 1e-3), 1e-3).is_none());
    // the error prints its path
    let msg = format!("{}", NotPositive { name: "road.mass" });
    assert!(msg.contains("road.mass"), "{msg}");
}

#[test]
fn fault_flags_read_and_print() {
    let f = Fault::OVERSPEED | Fault::POWER_LIMIT;
    assert!(f.contains(Fault::OVERSPEED) && f.contains(Fault::POWER_LIMIT));
    assert!(!f.contains(Fault::OVERSPEED | Fault::NUMERIC));
    assert!(f.intersects(Fault::TRIPS) && f.is_tripped() && f.is_limited() && !f.is_ok());
    assert_eq!(format!("{f}"), "OVERSPEED|POWER_LIMIT");
    assert_eq!(format!("{}", Fault::NONE), "NONE");
    assert!(Fault::NONE.is_ok() && Fault::default().is_ok());
    assert!(!Fault::TORQUE_LIMIT.is_tripped());
    assert_eq!(Fault::TRIPS.union(Fault::LIMITS).bits(), 0xff);
}

#[test]
fn no_input_panics_or_yields_a_non_finite_or_out_of_envelope_command() {
    let mut rng = Lcg(99);
    let specials = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::MAX,
        f64::MIN,
        f64::MIN_POSITIVE,
        5e-324,
        -0.0,
        0.0,
        1e300,
        -1e300,
    ];
    let pick = |rng: &mut Lcg, scale: f64| {
        let u = rng.next_f64();
        if u < 0.1 {
            specials[(rng.next_u64() % specials.len() as u64) as usize]
        } else {
            rng.range(-scale, scale)
        }
    };
    let mut steps = 0usize;
    for c in 0..200 {
        let mut cfg = all_configs()[c % 4];
        cfg.road.mass = 10f64.powf(rng.range(-1.0, 5.0));
        cfg.road.grade = rng.range(-1.0, 1.0);
        cfg.road.c = rng.range(-2.0, 2.0);
        cfg.road.b = rng.range(-50.0, 50.0);
        let Ok(mut ctl) = CellController::new(cfg) else {
            continue;
        };
        let glitchy = c % 2 == 0;
        for _ in 0..500 {
            let m = if glitchy {
                Measurement {
                    speed: pick(&mut rng, 250.0),
                    shaft_torque: pick(&mut rng, 12000.0),
                    applied_torque: pick(&mut rng, 3000.0),
                }
            } else {
                Measurement {
                    speed: rng.range(-210.0, 210.0),
                    shaft_torque: rng.range(-11000.0, 11000.0),
                    applied_torque: rng.range(-3000.0, 3000.0),
                }
            };
            let cmd = ctl.step(&m);
            steps += 1;
            assert!(cmd.torque.is_finite() && cmd.powertrain_torque.is_finite());
            assert!(cmd.virtual_speed.is_finite());
            assert!(cmd.torque.abs() <= cfg.cell.max_torque);
            if m.speed.is_finite() {
                assert!((cmd.torque * m.speed).abs() <= cfg.cell.max_power * (1.0 + 1e-12));
            }
            if cmd.fault.is_tripped() {
                assert_eq!(cmd.torque, 0.0);
                if rng.next_f64() < 0.05 {
                    ctl.reset();
                }
            }
        }
    }
    assert!(steps > 50_000, "{steps}");
}

/// A rig at steady cruise: the drive applies what was commanded, the
/// speed moves as the torques on the cell say; `k` samples.
fn cruise(ctl: &mut CellController, k: usize, sensor_torque: f64) -> Command {
    let mut last = Command::default();
    for _ in 0..k {
        last = ctl.step(&Measurement {
            speed: 30.0,
            shaft_torque: sensor_torque,
            applied_torque: last.torque,
        });
        assert!(!last.fault.is_tripped(), "{}", last.fault);
    }
    last
}

fn modes_and_sources() -> Vec<Config> {
    let base = Config::table_ii();
    let tm = Mode::two_mass(J_CELL, 1e-3, 0.5, 1e4, 1.0);
    let mut v = all_configs();
    v.push(base.with_mode(tm));
    v.push(
        base.with_mode(tm)
            .with_source(TorqueSource::Observer { tau: 5e-3 }),
    );
    v
}

#[test]
fn an_encoder_dropout_trips_in_the_same_step() {
    for cfg in modes_and_sources() {
        let mut ctl = CellController::new(cfg).unwrap();
        let before = cruise(&mut ctl, 200, 200.0);
        assert!(before.torque.abs() > 1.0, "{before:?}");
        // the encoder stops counting: the differenced speed reads 0 at
        // 30 rad/s (a drop no torque within the bounds can cause in 1 ms)
        let cmd = ctl.step(&Measurement {
            speed: 0.0,
            shaft_torque: 200.0,
            applied_torque: before.torque,
        });
        assert_eq!(cmd.torque, 0.0, "{cfg:?}");
        assert!(cmd.fault.contains(Fault::SPEED_READING), "{}", cmd.fault);
        // latched: the reading comes back, the torque stays zero
        let again = ctl.step(&Measurement {
            speed: 30.0,
            shaft_torque: 200.0,
            applied_torque: 0.0,
        });
        assert_eq!(again.torque, 0.0);
        ctl.reset();
        assert!(!cruise(&mut ctl, 5, 200.0).fault.is_tripped());
    }
}

#[test]
fn a_speed_change_the_torques_explain_is_no_dropout() {
    // With the sensor: the cell accelerates by exactly what the shaft,
    // applied and loss torques say, by 20 % of max_torque/J·dt off at most.
    let cfg = Config::table_ii();
    let mut ctl = CellController::new(cfg).unwrap();
    let before = cruise(&mut ctl, 100, 200.0);
    let dt = cfg.period;
    let j = cfg.cell.inertia;
    let loss = R_CELL * 30.0;
    let explained = dt * (200.0 - before.torque - loss) / j;
    let slack = dt * 0.2 * cfg.cell.max_torque / j;
    let ok = ctl.step(&Measurement {
        speed: 30.0 + explained + 0.95 * slack,
        shaft_torque: 200.0,
        applied_torque: before.torque,
    });
    assert!(!ok.fault.is_tripped(), "{}", ok.fault);
    let mut ctl = CellController::new(cfg).unwrap();
    let before = cruise(&mut ctl, 100, 200.0);
    let bad = ctl.step(&Measurement {
        speed: 30.0 + explained + 1.05 * slack,
        shaft_torque: 200.0,
        applied_torque: before.torque,
    });
    assert!(bad.fault.contains(Fault::SPEED_READING), "{}", bad.fault);
    assert_eq!(bad.torque, 0.0);
}

#[test]
fn a_current_sensor_offset_trips_and_zeroes_the_torque_at_once() {
    // The drive's current sensor reads 100 N·m (4 % of max_torque) off:
    // the filtered mismatch crosses 2 % after ln(2)·20 ms ≈ 14 samples
    // (exactly: the first k with 100·(1 − (1 − α)^k) > 50, α = 1/21).
    let alpha: f64 = 1e-3 / (1e-3 + 0.02);
    let expect = (1..)
        .find(|&k| 100.0 * (1.0 - (1.0 - alpha).powi(k)) > 50.0)
        .unwrap() as usize;
    assert_eq!(expect, 15);
    for cfg in modes_and_sources() {
        let mut ctl = CellController::new(cfg).unwrap();
        let mut last = cruise(&mut ctl, 200, 200.0);
        let mut tripped_at = None;
        for k in 1..=40 {
            let cmd = ctl.step(&Measurement {
                speed: 30.0 + dt_change(&cfg, 200.0, last.torque + 100.0),
                shaft_torque: 200.0,
                applied_torque: last.torque + 100.0,
            });
            if cmd.fault.contains(Fault::CURRENT_READING) {
                assert_eq!(cmd.torque, 0.0);
                tripped_at = Some(k);
                break;
            }
            last = cmd;
        }
        assert_eq!(tripped_at, Some(expect), "{cfg:?}");
    }
    // A drive that follows with a lag of a fraction of a sample does not
    // trip: the mismatch averages out.
    let mut ctl = CellController::new(Config::table_ii()).unwrap();
    let mut applied = 0.0;
    for k in 0..2000 {
        let shaft = 300.0 + 200.0 * (k as f64 * 0.01).sin();
        let last = ctl.step(&Measurement {
            speed: 30.0,
            shaft_torque: shaft,
            applied_torque: applied,
        });
        assert!(!last.fault.is_tripped(), "{k}: {}", last.fault);
        applied += 0.8 * (last.torque - applied);
    }
}

/// (Zero: the speed is held; the cell is sized so that the small changes
/// this ignores stay within the speed check's slack.)
fn dt_change(_cfg: &Config, _shaft: f64, _applied: f64) -> f64 {
    0.0
}
