//! Where the sensorless cell leaves the road on UDDS (issue 19): the
//! largest speed errors on a fine output grid (and on the 0.1 s grid the
//! comparison uses), with the engine speed, the torques and the
//! controller's estimate at those instants; the ECU decisions that differ
//! from the road's; the cell's own noise before the idle crossings; the
//! road's engine speed at the ECU samples next to idle; and how often the
//! cell's engine speed crosses idle there (dither).
//!
//! `cargo run --release -p bondcell-cell --example sensorless_udds -- MODE TAU NOISE COUNTS CYCLE [T0]`
//! with MODE `two-mass` or `virtual`, TAU the eq. 6 time constant (s),
//! NOISE the encoder's noise (rad/s), COUNTS its counts per revolution (0:
//! the exact speed), CYCLE `udds` or `us06`, T0 a time whose neighbourhood
//! to print (SPAN s, default 0.5). Environment: KP, KI (virtual-vehicle
//! gains), DTOUT (output interval, default 0.01 s), COARSE (rank the 0.1 s
//! grid only).
//!
//! What it shows (1 kHz, Table II cell, 2^16 counts, noise 0.01 rad/s):
//! the two-mass mode's 4.35 km/h (4.54 with the encoder) is its torque
//! estimate, not the encoder: it is as large with the exact speed, and
//! 10 ms after a launch step of 638 N·m the estimate is 3 N·m (110 N·m
//! after 0.4 s: the loop-transfer recovery makes the filter put the
//! speed's innovation on the input, not on the torque); the PI carries
//! the whole step (12.8 km/h at 10 ms). The virtual vehicle with eq. 6 at
//! τ = 1 ms is 0.002 km/h with the exact speed, 0.10-0.29 km/h with the
//! encoder: the encoder's count (0.11 km/h per sample) differentiated
//! into the torque, and the ECU's engine-on decisions at 21.6, 647.1 and
//! 696.2 s, where the road passes the 10 Hz sample 0.49, 1.6 and 1.8 rpm
//! below idle (0.005-0.017 km/h at the wheels).
use bondcell_cell::{run_on_cell, CellOptions, SpeedSensor};
use bondcell_cycles::StandardCycle;
use bondcell_spec::{paper_cell, paper_hev, EmulationMode, TorqueReading};
use bondcell_vehicle::RunOptions;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map(String::as_str).unwrap_or("two-mass");
    let tau: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(0.001);
    let noise: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(0.01);
    let counts: u32 = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(65536);
    let cycle = match args.get(5).map(String::as_str) {
        Some("us06") => StandardCycle::Us06,
        _ => StandardCycle::Udds,
    };
    let mut cell = paper_cell();
    cell.torque = if std::env::var("SENSOR").is_ok() {
        TorqueReading::Sensor
    } else {
        TorqueReading::Observer(tau)
    };
    cell.speed = if counts == 0 {
        SpeedSensor::Ideal
    } else {
        SpeedSensor::Encoder { counts, noise }
    };
    if let (Ok(kp), Ok(ki)) = (std::env::var("KP"), std::env::var("KI")) {
        cell.mode = EmulationMode::VirtualVehicle {
            kp: kp.parse().unwrap(),
            ki: ki.parse().unwrap(),
        };
    }
    // SHAFT=K,D,J: a compliant shaft of stiffness K (N·m/rad), damping D
    // (N·m·s/rad) with J (kg·m²) on the powertrain's side; the two-mass
    // mode is told it.
    let shaft = std::env::var("SHAFT").ok().map(|s| {
        let v: Vec<f64> = s.split(',').map(|x| x.parse().unwrap()).collect();
        bondcell_spec::CellShaft {
            stiffness: v[0],
            damping: v[1],
            powertrain_inertia: v[2],
        }
    });
    cell.shaft = shaft;
    if mode == "two-mass" {
        cell.mode = match shaft {
            None => EmulationMode::TwoMass {
                powertrain_inertia: 0.0,
                stiffness: f64::INFINITY,
                damping: 0.0,
            },
            Some(s) => EmulationMode::TwoMass {
                powertrain_inertia: s.powertrain_inertia,
                stiffness: s.stiffness,
                damping: s.damping,
            },
        };
    }
    let options = CellOptions {
        vehicle: RunOptions {
            dt_out: std::env::var("DTOUT")
                .ok()
                .and_then(|s| s.parse().ok())
                .unwrap_or(0.01),
            ..RunOptions::default()
        },
    };
    let run = run_on_cell(&paper_hev(), &cell, &cycle.load(), &options).unwrap();
    let (names, rows) = run.columns();
    let i = |n: &str| names.iter().position(|x| x == n).unwrap();
    let (ie, it) = (i("speed_error_kmh"), i("t"));
    let coarse = rows
        .iter()
        .filter(|r| ((r[it] * 10.0).round() - r[it] * 10.0).abs() < 1e-6)
        .map(|r| r[ie].abs())
        .fold(0.0, f64::max);
    println!(
        "{mode} tau {tau} noise {noise} counts {counts}: max {:.4} km/h (at 0.01 s), {coarse:.4} (at 0.1 s), rms {:.4}",
        rows.iter().map(|r| r[ie].abs()).fold(0.0, f64::max),
        run.comparison.rms_speed_error_kmh
    );
    if let (Some(s), Some(p)) = (shaft, run.trace.column("Jpwt.p")) {
        let road_v = run.road.trace.column("v_vehicle").unwrap();
        let n = p.len().min(road_v.len());
        let (mut worst, mut coarse) = (0.0f64, 0.0f64);
        for k in 0..n {
            let e = (0.32 * p[k] / s.powertrain_inertia - road_v[k]).abs() * 3.6;
            worst = worst.max(e);
            let t = run.trace.time[k];
            if ((t * 10.0).round() - t * 10.0).abs() < 1e-6 {
                coarse = coarse.max(e);
            }
        }
        println!("  the powertrain's side of the shaft against the road: max {worst:.4} km/h (at the output grid), {coarse:.4} (0.1 s)");
    }
    // Away from the ECU samples where the road passes idle within 0.03
    // km/h (2 s after each), as tests/coupled.rs asserts.
    let idle = paper_hev().engine.idle_speed;
    let tr = &run.road.trace;
    let (we, vr) = (tr.column("ICE.f").unwrap(), tr.column("v_vehicle").unwrap());
    let near: Vec<f64> = tr
        .time
        .iter()
        .zip(we.iter().zip(&vr))
        .filter(|(_, (&we, &v))| v > 0.1 && (we - idle).abs() < we / v * 0.03 / 3.6)
        .map(|(&t, _)| t)
        .collect();
    let away = rows
        .iter()
        .filter(|r| ((r[it] * 10.0).round() - r[it] * 10.0).abs() < 1e-6)
        .filter(|r| !near.iter().any(|&f| r[it] > f - 1e-9 && r[it] <= f + 2.0))
        .map(|r| r[ie].abs())
        .fold(0.0, f64::max);
    println!(
        "  away from the {} near-idle ECU samples: max {away:.4} km/h (0.1 s grid)",
        near.len()
    );
    let coarse_only = std::env::var("COARSE").is_ok();
    let mut worst: Vec<&Vec<f64>> = rows
        .iter()
        .filter(|r| !coarse_only || ((r[it] * 10.0).round() - r[it] * 10.0).abs() < 1e-6)
        .collect();
    worst.sort_by(|a, b| b[ie].abs().total_cmp(&a[ie].abs()));
    let mut shown: Vec<f64> = Vec::new();
    println!("    t       v_road   err_kmh  T_road   T_cell_pwt  T_machine  rpm  gear  T_est");
    for r in worst {
        if shown.iter().any(|&s| (s - r[it]).abs() < 1.0) {
            continue;
        }
        shown.push(r[it]);
        let k = run
            .cell_commands
            .partition_point(|(t, _)| *t < r[it] - 1e-9)
            .min(run.cell_commands.len() - 1);
        let est = run.cell_commands[k].1.powertrain_torque;
        println!(
            "{:8.2} {:8.3} {:8.4} {:8.1} {:8.1} {:8.1} {:6.0} {:3} {:8.1}",
            r[it],
            r[i("v_road_kmh")],
            r[ie],
            r[i("T_pwt_road")],
            r[i("T_pwt_cell")],
            r[i("T_cell")],
            r[i("engine_rpm")],
            r[i("gear")],
            est
        );
        if shown.len() >= 8 {
            break;
        }
    }
    // ECU decisions that differ (engine on/off: t_ice > 0 on one side only).
    let flips: Vec<f64> = run
        .road
        .decisions
        .iter()
        .zip(&run.decisions)
        .filter(|(a, b)| (a.t_ice > 0.0) != (b.t_ice > 0.0) || a.gear != b.gear)
        .map(|(a, _)| a.t)
        .collect();
    println!(
        "ECU decisions that differ (engine on/off or gear): {} at {:?}",
        flips.len(),
        &flips[..flips.len().min(12)]
    );
    // The cell's own noise in smooth stretches before the idle crossings.
    for (a, b) in [(21.0, 21.6), (646.5, 647.1), (695.6, 696.2), (300.0, 320.0)] {
        let e: Vec<f64> = rows
            .iter()
            .filter(|r| r[it] >= a && r[it] < b)
            .map(|r| r[ie])
            .collect();
        let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
        let mx = e.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        println!("  [{a}, {b}) s: speed error rms {rms:.5}, max {mx:.5} km/h");
    }
    let road_rpm = run.road.trace.column("ICE.f").unwrap();
    for t0 in [21.6, 647.1, 696.2] {
        let w: Vec<f64> = rows
            .iter()
            .filter(|r| r[it] >= t0 - 0.2 && r[it] <= t0 + 0.5)
            .map(|r| r[i("engine_rpm")] - 800.0)
            .collect();
        let crossings = w
            .windows(2)
            .filter(|p| (p[0] >= 0.0) != (p[1] >= 0.0))
            .count();
        println!(
            "  idle crossings of the cell's engine speed in [{:.1}, {:.1}] s: {crossings}",
            t0 - 0.2,
            t0 + 0.5
        );
    }
    for &t0 in &[21.6, 647.1, 647.2, 696.2] {
        let k = run
            .road
            .trace
            .time
            .iter()
            .position(|&t| (t - t0).abs() < 1e-6)
            .unwrap();
        let kc = run
            .trace
            .time
            .iter()
            .position(|&t| (t - t0).abs() < 1e-6)
            .unwrap();
        println!(
            "t {t0}: road engine {:.4} rpm, cell engine {:.4} rpm",
            road_rpm[k] * 30.0 / std::f64::consts::PI,
            rows[kc][i("engine_rpm")]
        );
    }
    if let Some(t0) = args.get(6).and_then(|s| s.parse::<f64>().ok()) {
        let span: f64 = std::env::var("SPAN")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(0.5);
        for r in rows
            .iter()
            .filter(|r| r[it] >= t0 - 0.05 && r[it] <= t0 + span)
        {
            let k = run
                .cell_commands
                .partition_point(|(t, _)| *t < r[it] - 1e-9)
                .min(run.cell_commands.len() - 1);
            let c = run.cell_commands[k].1;
            println!(
                "  {:8.3} {:8.3} {:8.4} {:8.1} {:8.1} {:8.1} {:6.0} est {:8.1} vv {:8.4}",
                r[it],
                r[i("v_road_kmh")],
                r[ie],
                r[i("T_pwt_road")],
                r[i("T_pwt_cell")],
                r[i("T_cell")],
                r[i("engine_rpm")],
                c.powertrain_torque,
                c.virtual_speed * 0.32 * 3.6
            );
        }
    }
}
