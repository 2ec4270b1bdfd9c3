//! Acceptance on the paper's cycles: the trace is followed, energy
//! balances, the engine stays inside its curve and speed range, the battery
//! inside its window.

use bondcell_cycles::StandardCycle;
use bondcell_spec::{paper_hev, Grade};
use bondcell_vehicle::{run_cycle, RunOptions};

fn check(cycle: StandardCycle) {
    let c = cycle.load();
    let v = paper_hev();
    let b = v.battery.clone().unwrap();
    let run = run_cycle(&v, &c, &RunOptions::default()).unwrap();
    let s = &run.summary;
    // ±2 mph (3.2 km/h) is the EPA tolerance; the driver does far better.
    assert!(
        s.max_speed_error_kmh < 1.0,
        "{}: max speed error {} km/h",
        s.cycle,
        s.max_speed_error_kmh
    );
    assert!(
        (s.distance_km - c.distance_m() / 1000.0).abs() < 0.01,
        "{}: {} km",
        s.cycle,
        s.distance_km
    );
    assert!(
        s.energies.relative_residual < 1e-6,
        "{}: energy residual {:e}",
        s.cycle,
        s.energies.relative_residual
    );
    assert!(s.engine_within_limits);
    assert!(s.soc_end > b.min_soc && s.soc_end < b.max_soc);
    let soc = run.trace.column("soc").unwrap();
    assert!(soc
        .iter()
        .all(|x| *x > b.min_soc - 0.01 && *x < b.max_soc + 0.01));
    // The brakes and the road only take energy.
    assert!(s.energies.brakes >= 0.0 && s.energies.rolling > 0.0 && s.energies.aero > 0.0);
    assert!(s.gear_shifts > 0);
    let tol = s.tolerance.as_ref().expect("the tolerance check runs");
    assert_eq!(
        tol.violation_count(),
        0,
        "{}: EPA trace violations",
        s.cycle
    );
    let q = s.drive_quality.as_ref().expect("J2951 metrics");
    // WLTP's proposed acceptance: RMSSE < 0.8 km/h, IWR within −2 … +4 %.
    assert!(q.rmsse_kmh < 0.8, "{}: RMSSE {}", s.cycle, q.rmsse_kmh);
    assert!(q.iwr > -0.02 && q.iwr < 0.04, "{}: IWR {}", s.cycle, q.iwr);
}

#[test]
fn eudc_is_followed_with_energy_in_balance() {
    check(StandardCycle::Eudc);
}

#[test]
fn udds_is_followed_with_energy_in_balance() {
    check(StandardCycle::Udds);
}

#[test]
fn the_launch_is_electric() {
    let run = run_cycle(
        &paper_hev(),
        &StandardCycle::Udds.load(),
        &RunOptions::default(),
    )
    .unwrap();
    let idle = paper_hev().engine.idle_speed;
    let (tice, we, tem) = (
        run.trace.column("ICE.e").unwrap(),
        run.trace.column("ICE.f").unwrap(),
        run.trace.column("EM.e").unwrap(),
    );
    let mut launches = 0;
    for k in 0..tice.len() {
        if we[k] > 1.0 && we[k] < 0.95 * idle {
            assert_eq!(tice[k], 0.0, "the ICE gives no torque below idle");
            if tem[k] > 0.0 {
                launches += 1;
            }
        }
    }
    assert!(
        launches > 10,
        "the EM moved the car below idle speed {launches} times"
    );
}

#[test]
fn a_hill_by_distance_costs_m_g_h() {
    // Flat, then 5 % for a kilometre from 1 km on, then flat again.
    let profile = Grade::Profile {
        distance_m: vec![0.0, 1000.0, 1000.001, 2000.0, 2000.001, 1e6],
        grade: vec![0.0, 0.0, 0.05, 0.05, 0.0, 0.0],
    };
    let mut v = paper_hev();
    v.grade = profile;
    let run = run_cycle(&v, &StandardCycle::Udds.load(), &RunOptions::default()).unwrap();
    let s = &run.summary;
    // The climb: ∫ M·g·sin(atan(grade)) dx over the hill.
    let rise = 1000.0 * (0.05f64).atan().sin();
    let expect = v.body.test_mass * v.body.gravity * rise;
    assert!(
        (s.energies.grade - expect).abs() < 1e-3 * expect,
        "climb {} J, expected {expect} J",
        s.energies.grade
    );
    assert!(s.energies.relative_residual < 1e-6);
    assert_eq!(
        s.tolerance.as_ref().unwrap().violation_count(),
        0,
        "the PI copes with an unannounced hill"
    );
}

#[test]
fn a_constant_grade_is_felt_and_fed_forward() {
    let mut v = paper_hev();
    v.grade = Grade::Constant(0.02);
    let run = run_cycle(&v, &StandardCycle::Eudc.load(), &RunOptions::default()).unwrap();
    let s = &run.summary;
    let expect =
        v.body.test_mass * v.body.gravity * (0.02f64).atan().sin() * s.distance_km * 1000.0;
    assert!(
        (s.energies.grade - expect).abs() < 1e-6 * expect,
        "{} vs {expect}",
        s.energies.grade
    );
    assert_eq!(s.tolerance.as_ref().unwrap().violation_count(), 0);
}

/// NEDC ends with a long regenerative stop from 120 km/h, so the hybrid
/// ends it 2.5 % of its fuel energy up. Iterating the start charge (as
/// FASTSim does) balances it; SAE J1711's correction of the unbalanced
/// run, an independent estimate through the mean engine and motor
/// efficiencies, must land near the balanced run's figure.
#[test]
fn nedc_start_charge_balances_and_agrees_with_the_j1711_correction() {
    use bondcell_vehicle::{run_charge_balanced, VehicleModel, BALANCE_TOLERANCE};
    let c = StandardCycle::Nedc.load();
    let model = VehicleModel::new(&paper_hev()).unwrap();
    let plain = model.run(&c, &RunOptions::default()).unwrap();
    let charge = plain.summary.fuel.unwrap().charge.unwrap();
    assert!(
        !charge.charge_sustaining,
        "the plain run was expected out of balance: {}",
        charge.relative_to_fuel
    );
    let (run, b) = run_charge_balanced(&model, &c, &RunOptions::default()).unwrap();
    let balanced = run.summary.fuel.unwrap();
    assert!(b.balanced && b.runs <= 4, "{b:?}");
    assert!(balanced.charge.unwrap().relative_to_fuel <= BALANCE_TOLERANCE);
    assert!((run.summary.soc_start - b.start_soc).abs() < 1e-12);
    assert!((b.end_soc - b.start_soc).abs() < 0.005, "{b:?}");
    let gap = charge.corrected_l_per_100km / balanced.l_per_100km - 1.0;
    assert!(
        gap.abs() < 0.03,
        "J1711-corrected {} L/100 km against balanced {} L/100 km",
        charge.corrected_l_per_100km,
        balanced.l_per_100km
    );
}
