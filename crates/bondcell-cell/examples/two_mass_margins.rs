//! Issue 19's robustness figures for the two-mass controller
//! (`bondcell_cellctl::Mode::TwoMass`): on the Table II cell with a
//! 0.5 kg·m² powertrain beyond a shaft of 10²–10⁶ N·m/rad (33 stiffnesses),
//! at each controller rate, the loop broken at the drive's torque input
//! (ZOH-exact plant, sampled current loop, the controller in linear form),
//! with the controller told the powertrain inertia and the shaft
//! stiffness right and ±50 % off (9 combinations): how many points are
//! unstable, and the least gain and phase margins over the stable ones.
//!
//! `cargo run --release -p bondcell-cell --example two_mass_margins [RATE_HZ…]`
//! (default: the map's rates, 100 Hz – 20 kHz). About 2 s per rate.
//! `VERBOSE=1` lists every point's margins.

use bondcell_cell::extended::{point_loop, MapConfig, Variant, MAP_RATES};

fn main() {
    let rates: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let rates = if rates.is_empty() {
        MAP_RATES.to_vec()
    } else {
        rates
    };
    let errors = [0.5, 1.0, 1.5];
    println!(
        "two-mass controller, sensorless; assumed J_p and K each 0.5, 1 or 1.5 times the true"
    );
    println!(
        "{:>8} {:>9} {:>12} {:>12}",
        "rate", "unstable", "least GM dB", "least PM deg"
    );
    for rate in rates {
        let (mut unstable, mut points) = (0, 0);
        let (mut gm, mut pm) = (f64::INFINITY, f64::INFINITY);
        for &ej in &errors {
            for &ek in &errors {
                let cfg = MapConfig {
                    rates: vec![rate],
                    assumed: (ej, ek),
                    ..MapConfig::table_ii(0.5)
                };
                for &k in &cfg.stiffness {
                    points += 1;
                    match point_loop(&cfg, k, rate, Variant::TwoMassObserver) {
                        Ok(pl) if pl.modes.stable() => {
                            let m = pl.closed.margins();
                            if std::env::var("VERBOSE").is_ok() {
                                println!(
                                    "  K {k:9.3e} J×{ej} K×{ek}: GM {:6.1} dB PM {:6.1}°",
                                    m.gain_margin_db(),
                                    m.phase_margin_deg()
                                );
                            }
                            gm = gm.min(m.gain_margin_db());
                            pm = pm.min(m.phase_margin_deg());
                        }
                        Ok(_) => {
                            if std::env::var("VERBOSE").is_ok() {
                                println!("  K {k:9.3e} J×{ej} K×{ek}: UNSTABLE");
                            }
                            unstable += 1
                        }
                        Err(e) => {
                            println!("  {rate} Hz, K {k:.2e}, assumed ({ej}, {ek}): {e}");
                            unstable += 1;
                        }
                    }
                }
            }
        }
        println!(
            "{:>6}Hz {:>4}/{:<4} {:>12.1} {:>12.1}",
            rate, unstable, points, gm, pm
        );
    }
}
