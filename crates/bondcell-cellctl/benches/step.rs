//! ns per `CellController::step` for each torque source and mode, best of
//! five runs of 10⁶ steps, at cruising speed (the rolling fade saturated,
//! `tanh` short-cut) and creeping at 0.5 km/h (full `tanh`). Target:
//! ≤ 50 ns. `cargo bench -p bondcell-cellctl`.

use std::hint::black_box;
use std::time::Instant;

use bondcell_cellctl::{CellController, Config, Measurement, Mode, TorqueSource};

const STEPS: usize = 1_000_000;

fn measurements(cfg: &Config, speed: f64) -> Vec<Measurement> {
    // A varied, repeating input so nothing can be hoisted out of the loop;
    // on average the torque that holds the target at `speed`, so that the
    // virtual vehicle stays there too.
    let r = &cfg.road;
    let hold = r.wheel_radius * r.force(r.wheel_radius * speed);
    (0..1024)
        .map(|k| {
            let phase = std::f64::consts::TAU * k as f64 / 1024.0;
            Measurement {
                speed: speed * (1.0 + 0.02 * phase.sin()),
                shaft_torque: hold + 20.0 * phase.sin(),
                applied_torque: hold + 19.0 * phase.sin(),
            }
        })
        .collect()
}

fn bench(cfg: Config, speed: f64) -> f64 {
    let input = measurements(&cfg, speed);
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let mut ctl = CellController::new(cfg).unwrap();
        // (the synthetic applied torque does not follow the commands: the
        // current-sensor check would trip; the checks cost a few flops)
        ctl.set_reading_checks(false);
        let mut sum = 0.0;
        let start = Instant::now();
        for k in 0..STEPS {
            let cmd = ctl.step(black_box(&input[k & 1023]));
            sum += cmd.torque;
        }
        let ns = start.elapsed().as_nanos() as f64 / STEPS as f64;
        black_box(sum);
        assert!(ctl.fault().is_ok());
        best = best.min(ns);
    }
    best
}

fn main() {
    let base = Config::table_ii();
    let vv = Mode::virtual_vehicle(bondcell_cellctl::paper::TABLE_II_INERTIA, 1e-3);
    let obs = TorqueSource::Observer { tau: 5e-3 };
    let cases = [
        ("Sensor,   InverseDynamics", base),
        ("Sensor,   VirtualVehicle ", base.with_mode(vv)),
        ("Observer, InverseDynamics", base.with_source(obs)),
        (
            "Observer, VirtualVehicle ",
            base.with_source(obs).with_mode(vv),
        ),
        (
            "Observer, TwoMass (4 st.)",
            base.with_source(obs).with_mode(Mode::two_mass(
                bondcell_cellctl::paper::TABLE_II_INERTIA,
                1e-3,
                0.5,
                1e4,
                1.0,
            )),
        ),
    ];
    println!("CellController::step, best of 5 × {STEPS} steps (ns/step)");
    println!("{:27} {:>10} {:>10}", "", "50 km/h", "0.5 km/h");
    for (name, cfg) in cases {
        // shaft speeds for v = 50 km/h and 0.5 km/h at r_w = 0.32 m
        let fast = bench(cfg, 50.0 / 3.6 / 0.32);
        let slow = bench(cfg, 0.5 / 3.6 / 0.32);
        println!("{name:27} {fast:10.1} {slow:10.1}");
    }
}
