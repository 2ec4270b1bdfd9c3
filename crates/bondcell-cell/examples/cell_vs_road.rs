//! Where a shipped vehicle on a shipped cell departs from its road run.
//!
//! ```text
//! cargo run --profile test -p bondcell-cell --example cell_vs_road -- \
//!     prius_2004 paper_cell us06[:from:to] [dt_out=0.001] [t0 t1]
//! ```
//!
//! Prints the comparison, the ECU periods over which the speed error grew
//! most, the engine's torque steps on the road and on the cell (with their
//! phase inside the cell controller's sample period: a step between the
//! cell's samples is read only at the next one), the first ECU decision
//! that differs between road and cell, and, between `t0` and `t1`, road
//! and cell side by side at every output sample.

use bondcell_cell::{run_on_cell, CellOptions};
use bondcell_cycles::StandardCycle;
use bondcell_spec::{load_cell_text, shipped, shipped_vehicle, SHIPPED_CELLS};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 4 {
        eprintln!("usage: cell_vs_road VEHICLE CELL CYCLE [DT_OUT] [T0 T1]");
        std::process::exit(2);
    }
    let car = shipped_vehicle(&args[1]).expect("a shipped vehicle");
    let s = shipped(SHIPPED_CELLS, &args[2]).expect("a shipped cell");
    let cell = load_cell_text(s.path, s.text, &[]).unwrap().spec;
    // `us06` or a window of it, `us06:180:200` (s).
    let mut parts = args[3].split(':');
    let cycle: StandardCycle = parts.next().unwrap().parse().expect("a standard cycle");
    let mut drive = cycle.load();
    if let (Some(a), Some(b)) = (parts.next(), parts.next()) {
        drive = drive.slice(a.parse().unwrap(), b.parse().unwrap()).unwrap();
    }
    let dt: f64 = args.get(4).map_or(0.001, |a| a.parse().unwrap());
    let window: Option<(f64, f64)> = match (args.get(5), args.get(6)) {
        (Some(a), Some(b)) => Some((a.parse().unwrap(), b.parse().unwrap())),
        _ => None,
    };
    let mut opt = CellOptions::default();
    opt.vehicle.dt_out = dt;
    let run = run_on_cell(&car, &cell, &drive, &opt).unwrap();
    let k = &run.comparison;
    let (r, c) = (&run.road.trace, &run.trace);
    let col = |t: &bondcell_sim::Trace, n: &str| t.column(n).unwrap_or_default();
    let (vr, vc) = (col(r, "v_vehicle"), col(c, "v_vehicle"));
    let n = vr.len().min(vc.len());
    let err: Vec<f64> = (0..n).map(|i| (vc[i] - vr[i]) * 3.6).collect();
    let worst = (0..n)
        .max_by(|&a, &b| err[a].abs().total_cmp(&err[b].abs()))
        .unwrap_or(0);
    println!(
        "{} on {} over {}: max speed error {:.5} km/h at t = {:.3} s, RMS {:.6} km/h, max torque error {:.2} N m",
        args[1],
        args[2],
        cycle.id(),
        k.max_speed_error_kmh,
        c.time[worst],
        k.rms_speed_error_kmh,
        k.max_torque_error_nm
    );
    // Growth of the error over each ECU period.
    let period = car.control.period;
    let per = (period / dt).round().max(1.0) as usize;
    let mut growth: Vec<(f64, f64, f64)> = (per..n)
        .step_by(per)
        .map(|i| (c.time[i - per], err[i - per], err[i]))
        .collect();
    growth.sort_by(|a, b| (b.2 - b.1).abs().total_cmp(&(a.2 - a.1).abs()));
    println!("largest growths of the speed error over one ECU period (km/h):");
    for (t, a, b) in growth.iter().take(8) {
        println!("  {t:9.3} s: {a:+.6} -> {b:+.6} ({:+.6})", b - a);
    }
    // The engine's torque steps (over one output interval).
    let h = cell.period();
    for (name, t) in [("road", r), ("cell", c)] {
        let te = col(t, "ICE.e");
        let steps: Vec<String> = (1..te.len())
            .filter(|&i| (te[i] - te[i - 1]).abs() > 5.0)
            .map(|i| {
                let ts = t.time[i - 1];
                format!(
                    "{ts:.4} ({:+.1} N m, phase {:.2})",
                    te[i] - te[i - 1],
                    (ts / h).fract()
                )
            })
            .collect();
        println!(
            "engine torque steps > 5 N m per {dt} s on the {name}: {}",
            steps.len()
        );
        if let Some((t0, t1)) = window {
            for s in &steps {
                let ts: f64 = s.split(' ').next().unwrap().parse().unwrap();
                if ts >= t0 && ts <= t1 {
                    println!("  {s}");
                }
            }
        }
    }
    // The first ECU decision that differs.
    let first = run
        .road
        .decisions
        .iter()
        .zip(&run.decisions)
        .find(|(a, b)| {
            let d = |x: f64, y: f64| (x - y).abs() > 1e-6 * x.abs().max(y.abs()).max(1.0);
            d(a.t_ice, b.t_ice) || d(a.t_em, b.t_em) || d(a.t_brake, b.t_brake)
        });
    match first {
        Some((a, b)) => println!(
            "first differing ECU decision at t = {:.1} s: road t_ice {:.4} t_drive {:.3} v {:.6} | cell t_ice {:.4} t_drive {:.3} v {:.6}",
            a.t, a.t_ice, a.t_em, a.speed, b.t_ice, b.t_em, b.speed
        ),
        None => println!("the ECU decided the same on road and cell (1e-6)"),
    }
    let Some((t0, t1)) = window else {
        return;
    };
    let names = [
        "v_vehicle",
        "shaft.e",
        "ICE.f",
        "ICE.e",
        "MG1.e",
        "EM.e",
        "EM.f",
        "engine_on",
    ];
    let cols: Vec<(Vec<f64>, Vec<f64>)> = names.iter().map(|m| (col(r, m), col(c, m))).collect();
    println!("t | dv km/h | road cell: {}", names.join(" | "));
    for i in 0..n {
        let t = c.time[i];
        if t < t0 || t > t1 {
            continue;
        }
        let mut s = format!("{t:.4} | {:+.6}", err[i]);
        for (a, b) in &cols {
            s += &format!(" | {:.4} {:.4}", a[i], b[i]);
        }
        println!("{s}");
    }
    for (a, b) in run.road.decisions.iter().zip(&run.decisions) {
        if a.t >= t0 - 0.5 && a.t <= t1 {
            println!(
                "ECU t={:.1}: road v {:.6} wheel {:.3} t_ice {:.3} drive {:.3} | cell v {:.6} wheel {:.3} t_ice {:.3} drive {:.3}",
                a.t,
                a.speed,
                a.wheel_torque_demand,
                a.t_ice,
                a.t_em,
                b.speed,
                b.wheel_torque_demand,
                b.t_ice,
                b.t_em
            );
        }
    }
}
