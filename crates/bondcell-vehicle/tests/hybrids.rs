//! The power-split Prius and the series car on the road: the trace, the
//! charge balance, fuel against Argonne's dynamometer results, Willis and
//! the set's power balance along every run, the energy balance.
//!
//! Argonne's 2004 Prius on its dynamometer (mpg): UDDS 71, HWFET 67,
//! US06 42. This model, charge-balanced (`run_charge_balanced`): UDDS 75,
//! HWFET 64, US06 43 (`--nocapture` prints them beside Argonne's).

use bondcell_cycles::StandardCycle;
use bondcell_spec::{shipped_vehicle, EngineOperation, VehicleSpec};
use bondcell_vehicle::{run_charge_balanced, RunOptions, VehicleModel, VehicleRun};

fn balanced(car: &VehicleSpec, cycle: StandardCycle) -> VehicleRun {
    let model = VehicleModel::new(car).unwrap();
    let (run, balance) =
        run_charge_balanced(&model, &cycle.load(), &RunOptions::default()).unwrap();
    assert!(balance.balanced, "{}: {balance:?}", cycle.name());
    run
}

/// Willis' relation and the set's power balance at every output sample,
/// relative to the largest speed and power of the three shafts.
fn planetary_holds(car: &VehicleSpec, run: &VehicleRun) {
    let rho = car.planetary.unwrap().ratio();
    let col = |n: &str| run.trace.column(n).unwrap();
    let (wc, ws, wr) = (col("carrier_in.f"), col("sun_out.f"), col("ring_out.f"));
    let (tc, ts, tr) = (col("carrier_in.e"), col("sun_out.e"), col("ring_out.e"));
    let mut worst = (0.0_f64, 0.0_f64);
    for k in 0..wc.len() {
        let w = wc[k].abs().max(ws[k].abs()).max(wr[k].abs());
        if w > 0.0 {
            let willis = ((1.0 + rho) * wc[k] - ws[k] - rho * wr[k]).abs() / w;
            worst.0 = worst.0.max(willis);
        }
        let (pc, ps, pr) = (tc[k] * wc[k], ts[k] * ws[k], tr[k] * wr[k]);
        let p = pc.abs().max(ps.abs()).max(pr.abs());
        if p > 0.0 {
            worst.1 = worst.1.max((pc - ps - pr).abs() / p);
        }
    }
    assert!(worst.0 < 1e-9, "Willis off by {:e}", worst.0);
    assert!(worst.1 < 1e-9, "set's power off by {:e}", worst.1);
    // And the shafts the CSV reports are the set's.
    let (names, rows) = run.columns();
    let at = |n: &str| names.iter().position(|m| m == n).unwrap();
    let last = rows.last().unwrap();
    assert_eq!(last[at("w_ring")], *wr.last().unwrap());
    for c in ["w_engine", "w_mg1", "w_mg2", "T_engine", "T_mg1", "T_mg2"] {
        assert!(last[at(c)].is_finite(), "{c}");
    }
}

fn drives_the_cycle_charge_sustaining(run: &VehicleRun) -> f64 {
    let s = &run.summary;
    let tolerance = s.tolerance.as_ref().unwrap();
    assert!(
        tolerance.excursions.is_empty() && tolerance.passes(),
        "{tolerance:?}"
    );
    assert!(
        s.energies.relative_residual < 1e-6,
        "{:e}",
        s.energies.relative_residual
    );
    let fuel = s.fuel.unwrap();
    let charge = fuel.charge.unwrap();
    assert!(charge.relative_to_fuel < 0.01, "{charge:?}");
    fuel.mpg_us
}

fn prius_against_argonne(cycle: StandardCycle, argonne_mpg: f64) {
    let car = shipped_vehicle("prius_2004").unwrap();
    let run = balanced(&car, cycle);
    planetary_holds(&car, &run);
    let mpg = drives_the_cycle_charge_sustaining(&run);
    eprintln!(
        "{}: {mpg:.1} mpg, Argonne {argonne_mpg} ({:+.1} %)",
        cycle.name(),
        100.0 * (mpg / argonne_mpg - 1.0)
    );
    assert!(
        run.summary.engine_within_limits,
        "the engine left its curve"
    );
    assert!(
        (mpg / argonne_mpg - 1.0).abs() < 0.10,
        "{}: {mpg:.1} mpg against Argonne's {argonne_mpg}",
        cycle.name()
    );
    // MG1 within its 10,000 rpm, the engine within 5000 rpm.
    let mg1 = car.generator.as_ref().unwrap();
    let w_mg1 = run.trace.column("MG1.f").unwrap();
    assert!(
        w_mg1.iter().all(|w| w.abs() <= mg1.max_speed),
        "MG1 overspeeds"
    );
    // The plant's fuel rate is the map's, read one row per speed as the
    // file writes it (bilinear, computed here independently).
    let (w_e, t_e, rate) = (
        run.trace.column("ICE.f").unwrap(),
        run.trace.column("ICE.e").unwrap(),
        run.trace.column("fuel_rate").unwrap(),
    );
    let mut checked = 0;
    for k in 0..w_e.len() {
        if rate[k] > 0.0 {
            let expected = bondcell_vehicle::fuel_rate(&car, w_e[k], t_e[k]);
            assert!(
                (rate[k] - expected).abs() < 1e-9 * expected,
                "{} vs {expected}",
                rate[k]
            );
            checked += 1;
        }
    }
    assert!(checked > 100, "{checked} fired samples");
    // The engine really stops and starts.
    let on = run.trace.column("engine_on").unwrap();
    let starts = on.windows(2).filter(|w| w[0] < 0.5 && w[1] > 0.5).count();
    assert!(starts >= 1, "the engine never started");
}

#[test]
fn the_prius_on_udds_meets_the_trace_and_argonne_s_71_mpg_within_10_percent() {
    prius_against_argonne(StandardCycle::Udds, 71.0);
}

#[test]
fn the_prius_on_hwfet_meets_the_trace_and_argonne_s_67_mpg_within_10_percent() {
    prius_against_argonne(StandardCycle::Hwfet, 67.0);
}

#[test]
fn the_prius_on_us06_is_within_10_percent_of_argonne_s_42_mpg() {
    prius_against_argonne(StandardCycle::Us06, 42.0);
}

#[test]
fn the_series_car_closes_its_energy_balance_under_both_strategies() {
    let mut car = shipped_vehicle("series_hev").unwrap();
    let following = balanced(&car, StandardCycle::Udds);
    let mpg_following = drives_the_cycle_charge_sustaining(&following);
    if let Some(e) = car.control.energy.as_mut() {
        e.operation = EngineOperation::Thermostat;
    }
    let thermostat = balanced(&car, StandardCycle::Udds);
    let mpg_thermostat = drives_the_cycle_charge_sustaining(&thermostat);
    // The thermostat's engine, when fired, runs at its one power.
    let e = car.control.energy.unwrap();
    let w = thermostat.trace.column("ICE.f").unwrap();
    let t = thermostat.trace.column("ICE.e").unwrap();
    let steady: Vec<f64> = w
        .iter()
        .zip(&t)
        .map(|(w, t)| w * t)
        .filter(|&p| p > 0.5 * e.thermostat_power)
        .collect();
    assert!(!steady.is_empty());
    let mean = steady.iter().sum::<f64>() / steady.len() as f64;
    assert!((mean / e.thermostat_power - 1.0).abs() < 0.05, "{mean} W");
    // Both in a plausible range for a compact series hybrid on UDDS.
    for mpg in [mpg_following, mpg_thermostat] {
        assert!((40.0..120.0).contains(&mpg), "{mpg} mpg");
    }
}
