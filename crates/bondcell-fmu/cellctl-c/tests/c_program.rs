//! A C program, compiled with the machine's compiler against the header
//! and linked with the static library, replays measurements through
//! `bc_cell_init`/`bc_cell_step`/`bc_cell_reset` and reproduces the Rust
//! controller's commands bit for bit, trips and reset included.

mod common;

use std::process::Command;

use bondcell_cellctl::paper::TABLE_II_INERTIA;
use bondcell_cellctl::{CellController, Config, Loss, Measurement, Mode, Standstill, TorqueSource};
use bondcell_cellctl_c::{BcCellCommand, BcCellConfig, BcCellMeasurement};

fn bytes_of<T>(v: &[T]) -> Vec<u8> {
    // SAFETY: `T` is one of the `#[repr(C)]` structs of plain `f64`,
    // `i32` and `u32` fields here, read as bytes.
    unsafe {
        std::slice::from_raw_parts(v.as_ptr().cast::<u8>(), std::mem::size_of_val(v)).to_vec()
    }
}

fn commands_of(bytes: &[u8]) -> Vec<BcCellCommand> {
    let n = bytes.len() / std::mem::size_of::<BcCellCommand>();
    assert_eq!(bytes.len(), n * std::mem::size_of::<BcCellCommand>());
    (0..n)
        .map(|k| {
            // SAFETY: `n` whole records written by the C program, read
            // unaligned.
            unsafe {
                std::ptr::read_unaligned(
                    bytes
                        .as_ptr()
                        .add(k * std::mem::size_of::<BcCellCommand>())
                        .cast::<BcCellCommand>(),
                )
            }
        })
        .collect()
}

/// A closed loop in Rust (the cell shaft by small Euler steps under a
/// powertrain torque of steps and ramps), with a non-finite reading at
/// `trip` and a reset at `reset`: the measurements and the commands.
fn closed_loop(
    cfg: Config,
    n: usize,
    trip: usize,
    reset: usize,
) -> (Vec<BcCellMeasurement>, Vec<BcCellCommand>) {
    let mut ctl = CellController::new(cfg).unwrap();
    let (j, r) = (cfg.cell.inertia, table_ii_loss());
    let (mut omega, mut applied) = (0.0f64, 0.0);
    let mut ms = Vec::with_capacity(n);
    let mut cmds = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * cfg.period;
        let e = if t < 1.0 {
            600.0 * t
        } else if t < 2.0 {
            900.0
        } else {
            -300.0
        };
        let mut m = Measurement {
            speed: omega,
            shaft_torque: e,
            applied_torque: applied,
        };
        if k == trip {
            m.shaft_torque = f64::NAN;
            m.speed = f64::NAN;
        }
        if k == reset {
            ctl.reset();
        }
        let cmd = ctl.step(&m);
        ms.push(BcCellMeasurement {
            speed: m.speed,
            shaft_torque: m.shaft_torque,
            applied_torque: m.applied_torque,
        });
        cmds.push(BcCellCommand {
            torque: cmd.torque,
            powertrain_torque: cmd.powertrain_torque,
            virtual_speed: cmd.virtual_speed,
            fault: u32::from(cmd.fault.bits()),
            reserved: 0,
        });
        for _ in 0..10 {
            omega += cfg.period / 10.0 * (e - r * omega - cmd.torque) / j;
        }
        applied = cmd.torque;
    }
    (ms, cmds)
}

#[test]
fn a_c_program_reproduces_the_rust_steps_exactly() {
    let dir = common::scratch("replay");
    let exe = dir.join("replay");
    common::compile(&[common::crate_dir().join("tests/c/replay.c")], &exe, true);
    let mut observer = Config::table_ii().with_source(TorqueSource::Observer { tau: 5e-3 });
    observer.road.standstill = Standstill::TableII;
    observer.road.grade = 0.03;
    let configs = [
        ("eq. 5", Config::table_ii()),
        (
            "virtual vehicle",
            Config::table_ii().with_mode(Mode::virtual_vehicle(TABLE_II_INERTIA, 1e-3)),
        ),
        ("observer, Table II standstill, 3 % grade", observer),
    ];
    for (name, cfg) in configs {
        let n = 3000;
        let (trip, reset) = (2200, 2500);
        let (ms, expect) = closed_loop(cfg, n, trip, reset);
        assert!(
            expect[trip].fault != 0 && expect[trip + 1].torque == 0.0,
            "{name}: the trip latches"
        );
        assert_eq!(
            expect[reset].fault & 0b1111,
            0,
            "{name}: the reset clears it"
        );
        let c_cfg = BcCellConfig::from_config(&cfg);
        assert_eq!(c_cfg.to_config().unwrap(), cfg);
        let (fc, fm, fo) = (dir.join("cfg.bin"), dir.join("m.bin"), dir.join("out.bin"));
        std::fs::write(&fc, bytes_of(&[c_cfg])).unwrap();
        std::fs::write(&fm, bytes_of(&ms)).unwrap();
        let out = Command::new(&exe)
            .args([&fc, &fm, &fo])
            .arg(reset.to_string())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{name}: {:?} {}",
            out.status,
            String::from_utf8_lossy(&out.stdout)
        );
        assert_eq!(
            String::from_utf8_lossy(&out.stdout).trim(),
            format!("ok {n}")
        );
        let got = commands_of(&std::fs::read(&fo).unwrap());
        assert_eq!(got.len(), n);
        for (k, (g, e)) in got.iter().zip(&expect).enumerate() {
            let same = g.torque.to_bits() == e.torque.to_bits()
                && g.powertrain_torque.to_bits() == e.powertrain_torque.to_bits()
                && g.virtual_speed.to_bits() == e.virtual_speed.to_bits()
                && g.fault == e.fault;
            assert!(same, "{name}: step {k}: C {g:?}, Rust {e:?}");
        }
    }
}

#[test]
fn the_c_program_is_told_why_a_configuration_is_refused() {
    let dir = common::scratch("refused");
    let exe = dir.join("replay");
    common::compile(&[common::crate_dir().join("tests/c/replay.c")], &exe, true);
    let mut cfg = BcCellConfig::table_ii();
    cfg.period = 0.0;
    let mut bad_mode = BcCellConfig::table_ii();
    bad_mode.mode = 7;
    for (c, code, text) in [
        (
            cfg,
            2,
            "the controller period (`period`) must be above zero",
        ),
        (bad_mode, 6, "`mode`: unknown value"),
    ] {
        let fc = dir.join("cfg.bin");
        std::fs::write(&fc, bytes_of(&[c])).unwrap();
        std::fs::write(dir.join("m.bin"), b"").unwrap();
        let out = Command::new(&exe)
            .arg(&fc)
            .arg(dir.join("m.bin"))
            .arg(dir.join("o.bin"))
            .arg("-1")
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(3));
        assert_eq!(
            String::from_utf8_lossy(&out.stdout).trim(),
            format!("init {code} {text}")
        );
    }
}

/// The example of the crate docs, compiled and run, ends where the same
/// loop in Rust ends, to the bit.
#[test]
fn the_c_example_matches_the_rust_loop() {
    let dir = common::scratch("example");
    let exe = dir.join("cell_loop");
    common::compile(
        &[common::crate_dir().join("examples/cell_loop.c")],
        &exe,
        true,
    );
    let out = Command::new(&exe).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let cfg = Config::table_ii().with_mode(Mode::virtual_vehicle(TABLE_II_INERTIA, 1e-3));
    let mut ctl = CellController::new(cfg).unwrap();
    let (j, r, e, h) = (cfg.cell.inertia, table_ii_loss(), 500.0, 1e-5);
    let (mut omega, mut applied) = (0.0f64, 0.0);
    for _ in 0..1000 {
        let cmd = ctl.step(&Measurement {
            speed: omega,
            shaft_torque: e,
            applied_torque: applied,
        });
        for _ in 0..100 {
            omega += h * (e - r * omega - cmd.torque) / j;
        }
        applied = cmd.torque;
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    let printed: f64 = stdout.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert_eq!(printed.to_bits(), omega.to_bits(), "{stdout}");
    // The emulated car is the road's: the car itself after 1 s at 500 N·m,
    // by the same small steps, about 1.078 m/s.
    let road = cfg.road;
    let mut v_road = 0.0;
    for _ in 0..100_000 {
        v_road += h * (e / road.wheel_radius - road.force(v_road)) / road.mass;
    }
    assert!(
        (road.wheel_radius * omega - v_road).abs() < 1e-3,
        "{stdout}"
    );
}

/// Table II's R1cell, as the controller's default configuration reads it.
fn table_ii_loss() -> f64 {
    match Config::table_ii().cell.loss {
        Loss::Viscous(r) => r,
        other => panic!("Table II's loss is viscous, not {other:?}"),
    }
}
