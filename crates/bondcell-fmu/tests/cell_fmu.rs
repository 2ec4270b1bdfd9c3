//! The cell controller as a Co-Simulation FMU: the Rust controller
//! (through its static library) inside, so the FMU's commands are the
//! controller's, bit for bit; FMPy validates it and runs it.

mod common;

use std::fmt::Write;

use bondcell_cellctl::paper::{TABLE_II_INERTIA, TABLE_II_VISCOUS_LOSS};
use bondcell_cellctl::{CellController, Config, Measurement, Mode};
use bondcell_fmu::cell;
use common::{scratch, take_log, Binary, ERROR, OK};

const CS: i32 = 1;

fn build(cfg: &Config) -> cell::CellFmu {
    cell::export(
        cfg,
        "cell_controller",
        &common::cellctl_static_library(),
        &bondcell_sim::NativeOptions::new(),
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// Value references (see `bondcell_fmu::cell`).
const GRADE: u32 = 7;
const PERIOD: u32 = 16;
const SPEED: u32 = 22;
const SHAFT_TORQUE: u32 = 23;
const TORQUE: u32 = 25;
const POWERTRAIN_TORQUE: u32 = 26;
const VIRTUAL_SPEED: u32 = 27;
const MODE: u32 = 30;
const FAULT: u32 = 31;

/// A powertrain torque of ramps and steps, and the cell shaft it drives
/// under the commands (Euler substeps), as the measurements at each
/// sample; with `ctl` stepping.
fn shaft(k: usize, dt: f64) -> f64 {
    let t = k as f64 * dt;
    if t < 0.5 {
        1200.0 * t
    } else if t < 1.0 {
        900.0
    } else {
        -400.0
    }
}

#[test]
fn the_fmu_gives_the_rust_commands_bit_for_bit() {
    let dir = scratch("cell-exact");
    for (name, cfg, mode) in [
        ("eq. 5", Config::table_ii(), 0),
        (
            "virtual vehicle",
            Config::table_ii().with_mode(Mode::virtual_vehicle(TABLE_II_INERTIA, 1e-3)),
            1,
        ),
        (
            "two-mass",
            Config::table_ii().with_mode(Mode::two_mass(
                TABLE_II_INERTIA,
                1e-3,
                0.0,
                f64::INFINITY,
                0.0,
            )),
            2,
        ),
    ] {
        // Built for eq. 5: the virtual-vehicle run sets `mode` = 1 at run
        // time (the default gains are `Mode::virtual_vehicle`'s).
        let fmu = build(&Config::table_ii());
        let bin = Binary::load_bytes(&fmu.binary, &fmu.model_identifier, &fmu.guid, &dir);
        let tag = format!("cell-{name}");
        let mut c = bin.instantiate(CS, &fmu.guid, &tag).unwrap();
        assert_eq!(c.set_integer(&[MODE], &[mode]), OK);
        // `mode.kp`, `mode.ki` are shared by the modes: the two-mass rule's
        if let Some((kp, ki)) = cfg.mode.speed_gains() {
            assert_eq!(c.set(&[9, 10], &[kp, ki]), OK);
        }
        c.init();
        let mut ctl = CellController::new(cfg).unwrap();
        let dt = cfg.period;
        let (mut omega, mut last) = (0.0f64, 0.0);
        for k in 0..1500 {
            let e = shaft(k, dt);
            if k == 700 {
                // A grade from here on, in both.
                ctl.set_grade(0.05).unwrap();
                assert_eq!(c.set(&[GRADE], &[0.05]), OK);
            }
            let cmd = ctl.step(&Measurement {
                speed: omega,
                shaft_torque: e,
                applied_torque: last,
            });
            // Gauss-Seidel: inputs at t_k, then the outputs at t_k.
            assert_eq!(c.set(&[SPEED, SHAFT_TORQUE], &[omega, e]), OK);
            let y = c.get(&[TORQUE, POWERTRAIN_TORQUE, VIRTUAL_SPEED]).unwrap();
            let f = c.get_integer(&[FAULT]).unwrap()[0];
            assert_eq!(
                (y[0].to_bits(), y[1].to_bits(), y[2].to_bits(), f),
                (
                    cmd.torque.to_bits(),
                    cmd.powertrain_torque.to_bits(),
                    cmd.virtual_speed.to_bits(),
                    i32::from(cmd.fault.bits())
                ),
                "{name}: step {k}"
            );
            // Two communication steps per sample: between samples the
            // command holds.
            assert_eq!(c.do_step(k as f64 * dt, 0.5 * dt), OK);
            assert_eq!(c.get(&[TORQUE]).unwrap()[0].to_bits(), cmd.torque.to_bits());
            assert_eq!(c.do_step((k as f64 + 0.5) * dt, 0.5 * dt), OK);
            for _ in 0..10 {
                omega +=
                    dt / 10.0 * (e - TABLE_II_VISCOUS_LOSS * omega - cmd.torque) / TABLE_II_INERTIA;
            }
            last = cmd.torque;
        }
        // A communication step of five samples holds the inputs over them.
        let t = 1500.0 * dt;
        assert_eq!(c.set(&[SPEED, SHAFT_TORQUE], &[omega, 300.0]), OK);
        for _ in 0..5 {
            let cmd = ctl.step(&Measurement {
                speed: omega,
                shaft_torque: 300.0,
                applied_torque: last,
            });
            last = cmd.torque;
        }
        assert_eq!(c.do_step(t, 5.0 * dt), OK);
        // At t + 5·dt the next sample is due: its command, from the held inputs.
        let next = ctl.step(&Measurement {
            speed: omega,
            shaft_torque: 300.0,
            applied_torque: last,
        });
        assert_eq!(
            c.get(&[VIRTUAL_SPEED]).unwrap()[0].to_bits(),
            next.virtual_speed.to_bits()
        );
        // The configuration is fixed once running, but for the grade.
        assert_eq!(c.set(&[PERIOD], &[2e-3]), ERROR);
        assert!(take_log(&tag)
            .iter()
            .any(|m| m.contains("period is fixed after initialization")));
    }
}

#[test]
fn a_refused_configuration_is_reported_and_states_are_saved() {
    let dir = scratch("cell-refused");
    let fmu = build(&Config::table_ii());
    let bin = Binary::load_bytes(&fmu.binary, &fmu.model_identifier, &fmu.guid, &dir);
    let mut c = bin.instantiate(CS, &fmu.guid, "cell-bad").unwrap();
    assert_eq!(c.set(&[PERIOD], &[-1.0]), OK);
    assert_eq!(c.setup(0.0), OK);
    assert_eq!(c.enter_init(), OK);
    assert_eq!(c.exit_init(), ERROR);
    let log = take_log("cell-bad");
    assert!(
        log.iter().any(|m| m.contains(
            "refuses its configuration: the controller period (`period`) must be above zero"
        )),
        "{log:?}"
    );
    assert!(bin.instantiate(0, &fmu.guid, "cell-me").is_none());
    assert!(take_log("cell-me")
        .iter()
        .any(|m| m.contains("Co-Simulation only")));

    let mut c = bin.instantiate(CS, &fmu.guid, "cell-state").unwrap();
    c.init();
    assert_eq!(c.set(&[SPEED, SHAFT_TORQUE], &[10.0, 500.0]), OK);
    for k in 0..20 {
        assert_eq!(c.do_step(k as f64 * 1e-3, 1e-3), OK);
    }
    let s = c.get_state();
    let bytes = c.serialize(s);
    for k in 20..40 {
        assert_eq!(c.do_step(k as f64 * 1e-3, 1e-3), OK);
    }
    let a = c.get(&[TORQUE, VIRTUAL_SPEED]).unwrap();
    let mut d = bin.instantiate(CS, &fmu.guid, "cell-state2").unwrap();
    let s2 = d.deserialize(&bytes).unwrap();
    assert_eq!(d.set_state(s2), OK);
    for k in 20..40 {
        assert_eq!(d.do_step(k as f64 * 1e-3, 1e-3), OK);
    }
    assert_eq!(d.get(&[TORQUE, VIRTUAL_SPEED]).unwrap(), a);
    c.free_state(s);
    d.free_state(s2);
}

#[test]
fn fmpy_validates_and_runs_the_controller_fmu() {
    let Some(fmpy) = bondcell_fmu::fmpy::require("fmpy_validates_and_runs_the_controller_fmu")
    else {
        return;
    };
    let dir = scratch("cell-fmpy");
    let cfg = Config::table_ii().with_mode(Mode::virtual_vehicle(TABLE_II_INERTIA, 1e-3));
    let fmu = build(&cfg);
    let file = dir.join("cell_controller.fmu");
    fmu.write(&file).unwrap();
    // Constant inputs: FMPy reads the outputs before it sets the inputs of
    // the next point, which makes no difference then.
    let out = dir.join("cell.csv");
    let mut jobs = String::new();
    let _ = writeln!(jobs, "validate\t{}", file.display());
    let _ = writeln!(
        jobs,
        "simulate\t{}\tCoSimulation\t2.0\t0.001\t1e-6\t{}\ttorque,virtual_speed,powertrain_torque\tspeed=20.0\tshaft_torque=600.0",
        file.display(),
        out.display()
    );
    let reports = fmpy.run_jobs(&dir, &jobs).unwrap();
    assert!(reports.iter().all(|r| r.status == "ok"), "{reports:#?}");
    let (names, rows) = bondcell_fmu::fmpy::read_csv(&out).unwrap();
    assert_eq!(names, ["t", "torque", "virtual_speed", "powertrain_torque"]);
    assert_eq!(rows.len(), 2001);
    let mut ctl = CellController::new(cfg).unwrap();
    let mut last = 0.0;
    for (k, r) in rows.iter().enumerate() {
        let cmd = ctl.step(&Measurement {
            speed: 20.0,
            shaft_torque: 600.0,
            applied_torque: last,
        });
        last = cmd.torque;
        assert_eq!(
            (r[1].to_bits(), r[2].to_bits(), r[3].to_bits()),
            (
                cmd.torque.to_bits(),
                cmd.virtual_speed.to_bits(),
                cmd.powertrain_torque.to_bits()
            ),
            "sample {k} at t = {}",
            r[0]
        );
    }
}
