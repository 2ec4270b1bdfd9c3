//! The powertrain on the cell against the powertrain on the road.

use bondcell_cell::{run_on_cell, CellOptions, SpeedSensor};
use bondcell_cycles::StandardCycle;
use bondcell_spec::{paper_cell, paper_hev, CellSpec, EmulationMode, TorqueReading};

/// The paper's cell with the given controller settings.
fn cell_with(f: impl FnOnce(&mut CellSpec)) -> CellSpec {
    let mut c = paper_cell();
    f(&mut c);
    c
}

#[test]
fn with_a_torque_sensor_at_1_khz_the_cell_is_the_road_to_a_hundredth_of_a_km_h() {
    for cycle in [
        StandardCycle::Eudc,
        StandardCycle::Udds,
        StandardCycle::Hwfet,
        StandardCycle::Us06,
    ] {
        let run = run_on_cell(
            &paper_hev(),
            &paper_cell(),
            &cycle.load(),
            &CellOptions::default(),
        )
        .unwrap();
        let k = &run.comparison;
        assert!(
            k.max_speed_error_kmh < 0.01,
            "{}: max speed error {} km/h",
            cycle.name(),
            k.max_speed_error_kmh
        );
        assert!(
            k.rms_torque_error_nm < 0.1,
            "{}: RMS torque error {} N·m",
            cycle.name(),
            k.rms_torque_error_nm
        );
        // The ECU sees the same car: no trace violations on the cell either.
        assert!(run.decisions.len() > 1000);
        // Table II's machine is sized for this car: never at a limit.
        let l = run.limits();
        assert_eq!((l.torque_limited_s, l.power_limited_s), (0.0, 0.0));
        assert!(!l.trips.is_tripped());
    }
}

#[test]
fn inverse_dynamics_alone_drifts_where_torque_depends_steeply_on_speed() {
    // The paper's eq. (5) alone: exact between samples of constant torque,
    // but the brakes' fade near standstill changes the torque within a
    // sample, acting on J_cell instead of the vehicle's inertia.
    let eq5 = cell_with(|c| c.mode = EmulationMode::InverseDynamics);
    let run = run_on_cell(
        &paper_hev(),
        &eq5,
        &StandardCycle::Eudc.load(),
        &CellOptions::default(),
    )
    .unwrap();
    let k = run.comparison;
    assert!(
        k.max_speed_error_kmh > 0.05,
        "expected a visible drift, got {}",
        k.max_speed_error_kmh
    );
    assert!(
        k.rms_speed_error_kmh < 0.1,
        "but small on average: {}",
        k.rms_speed_error_kmh
    );
}

/// Sensorless (eq. 6 with a filtered derivative of an encoder's speed):
/// inverse dynamics inside the driver's closed speed loop is fragile, as
/// Akpolat et al. warn; tracking a virtual vehicle's speed is robust.
fn sensorless(mode: EmulationMode) -> bondcell_cell::Comparison {
    let cell = cell_with(|c| {
        c.torque = TorqueReading::Observer(0.005);
        c.speed = SpeedSensor::Encoder {
            counts: 65536,
            noise: 0.0,
        };
        c.mode = mode;
    });
    run_on_cell(
        &paper_hev(),
        &cell,
        &StandardCycle::Eudc.load(),
        &CellOptions::default(),
    )
    .unwrap()
    .comparison
}

#[test]
fn sensorless_tracking_of_a_virtual_vehicle_is_robust() {
    let k = sensorless(paper_cell().mode);
    assert!(
        k.max_speed_error_kmh < 0.1,
        "max speed error {} km/h",
        k.max_speed_error_kmh
    );
}

/// The ECU's samples (every 0.1 s, on the output grid) at which the
/// road's engine speed lies within what a speed error of `dv` (m/s) at the
/// wheels moves it from the idle cut-off: there, an emulation error of
/// `dv` can flip the ECU's engine-on decision for a whole ECU period.
fn near_idle(run: &bondcell_cell::CellRun, dv: f64) -> Vec<f64> {
    let idle = paper_hev().engine.idle_speed;
    let tr = &run.road.trace;
    let (we, v) = (tr.column("ICE.f").unwrap(), tr.column("v_vehicle").unwrap());
    tr.time
        .iter()
        .zip(we.iter().zip(&v))
        .filter(|(_, (&we, &v))| v > 0.1 && (we - idle).abs() < we / v * dv)
        .map(|(&t, _)| t)
        .collect()
}

/// How long after a flipped ECU decision the road and the cell are two
/// drives that the driver's speed loop is still bringing together (s).
const DRIVER_RECOVERY: f64 = 2.0;

#[test]
fn sensorless_over_udds_a_fast_observer_rides_through_the_engines_idle_cutoff() {
    // The ICE gives no torque below its idle speed, and the 10 Hz ECU
    // decides engine-on from the engine speed at its sample. On UDDS the
    // road passes six ECU samples within 0.03 km/h of idle (21.6 s: 0.49
    // rpm below it, which is 0.0047 km/h at the wheels; 647.1 s: 1.6 rpm;
    // 696.2 s: 1.8 rpm). A 2^16-count encoder resolves 0.11 km/h per
    // sample at 1 kHz, and the cell's speed follows the road to a few
    // hundredths of a km/h only: whether it lands on the road's side of
    // the threshold at those samples is round-off's choice, and a flip
    // costs about 0.5 km/h for the ECU's period. So the road comparison
    // is asserted away from those samples (the 2 s after each, while the
    // driver's speed loop brings the two drives together again), and their
    // count is asserted to be the physical few.
    let cell = cell_with(|c| {
        c.torque = TorqueReading::Observer(0.001);
        c.speed = SpeedSensor::Encoder {
            counts: 65536,
            noise: 0.0,
        };
    });
    let run = run_on_cell(
        &paper_hev(),
        &cell,
        &StandardCycle::Udds.load(),
        &CellOptions::default(),
    )
    .unwrap();
    let k = run.comparison;
    assert!(
        k.rms_speed_error_kmh < 0.05,
        "rms {} km/h",
        k.rms_speed_error_kmh
    );
    let flips = near_idle(&run, 0.03 / 3.6);
    assert!(
        !flips.is_empty() && flips.len() <= 6,
        "ECU samples near idle: {flips:?}"
    );
    let (names, rows) = run.columns();
    let (it, ie) = (
        names.iter().position(|n| n == "t").unwrap(),
        names.iter().position(|n| n == "speed_error_kmh").unwrap(),
    );
    let (mut worst, mut at) = (0.0f64, 0.0);
    for r in &rows {
        let after_flip = flips
            .iter()
            .any(|&f| r[it] > f - 1e-9 && r[it] <= f + DRIVER_RECOVERY);
        if !after_flip && r[ie].abs() > worst {
            (worst, at) = (r[ie].abs(), r[it]);
        }
    }
    assert!(
        worst < 0.15,
        "max {worst} km/h at {at} s, away from {flips:?}"
    );
    // Across those samples, the error is the ECU's flip, bounded by the
    // torque the engine adds over one ECU period.
    assert!(
        k.max_speed_error_kmh < 0.7,
        "max {} km/h",
        k.max_speed_error_kmh
    );
}

#[test]
fn sensorless_inverse_dynamics_in_a_speed_loop_runs_away() {
    let k = sensorless(EmulationMode::InverseDynamics);
    assert!(
        k.max_speed_error_kmh > 10.0,
        "expected the emulation to run away, got {} km/h",
        k.max_speed_error_kmh
    );
}

#[test]
fn the_grid_sees_the_cell_machine_through_its_efficiencies() {
    let cell = paper_cell();
    let run = run_on_cell(
        &paper_hev(),
        &cell,
        &StandardCycle::Eudc.load(),
        &CellOptions::default(),
    )
    .unwrap();
    let e = run.energy;
    let eta = bondcell_cell::grid_efficiency(&cell.grid);
    assert!((e.returned_to_grid - e.absorbed_at_shaft * eta).abs() < 1e-6 * e.absorbed_at_shaft);
    assert!(
        (e.drawn_from_grid - e.delivered_at_shaft / eta).abs()
            < 1e-6 * e.delivered_at_shaft.max(1.0)
    );
    assert!(
        e.recovered_share > 0.0 && e.recovered_share < 1.0,
        "{}",
        e.recovered_share
    );
    // Over a cycle from rest to rest the cell absorbs what the road would
    // have dissipated plus the losses of its own machine, so it absorbs more
    // than it delivers.
    assert!(e.absorbed_at_shaft > e.delivered_at_shaft);
    let road = &run.road.summary.energies;
    let dissipated = road.rolling + road.aero + road.grade;
    let net = e.absorbed_at_shaft - e.delivered_at_shaft;
    // Net cell energy ≈ road losses − the cell's own friction (R1cell),
    // which the controller compensates.
    let loss = run
        .trace
        .column("E_cell_loss")
        .unwrap()
        .last()
        .copied()
        .unwrap();
    assert!(
        (net + loss - dissipated).abs() < 0.02 * dissipated,
        "net {net}, loss {loss}, road {dissipated}"
    );
}

/// A compliant coupling on the cell (`[cell.shaft]`, Fig. 9 with the
/// paper's fix): the shaft's twist is a state (integral causality, the
/// powertrain's side has its inertia), and on a stiff coupling (10⁵
/// N·m/rad, 0.5 kg·m² on the powertrain's side: a 71 Hz mode) the virtual
/// vehicle with the torque sensor still follows the road over UDDS, on
/// both sides of the shaft. (Softer couplings, 10³–10⁴ N·m/rad, make the
/// powertrain's side ring up to the engine's speed limit under the
/// ECU's torque steps: `examples/sensorless_udds.rs` with SHAFT.)
#[test]
fn a_stiff_coupling_on_the_cell_still_emulates_the_road() {
    let shaft = bondcell_spec::CellShaft {
        stiffness: 1e5,
        damping: 1.0,
        powertrain_inertia: 0.5,
    };
    let cell = cell_with(|c| c.shaft = Some(shaft));
    let model =
        bondcell_cell::CellModel::new(&paper_hev(), &cell, bondcell_sim::Backend::Interpreter)
            .unwrap();
    let states = model.plant().state_names();
    assert!(
        states.iter().any(|s| s == "Cshaft.q") && states.iter().any(|s| s == "Jpwt.p"),
        "{states:?}"
    );
    let run = run_on_cell(
        &paper_hev(),
        &cell,
        &StandardCycle::Udds.load(),
        &CellOptions::default(),
    )
    .unwrap();
    let k = run.comparison;
    assert!(
        k.max_speed_error_kmh < 0.05,
        "cell side: max {} km/h",
        k.max_speed_error_kmh
    );
    let p = run.trace.column("Jpwt.p").unwrap();
    let road = run.road.trace.column("v_vehicle").unwrap();
    let r_w = paper_hev().body.wheel_radius;
    let worst = p
        .iter()
        .zip(&road)
        .map(|(p, v)| (r_w * p / shaft.powertrain_inertia - v).abs() * 3.6)
        .fold(0.0, f64::max);
    assert!(worst < 0.05, "powertrain side: max {worst} km/h");
}
