//! A conventional car with a torque converter (the 2012 Ford Fusion) on a
//! cell sized for it (cells/passenger_car_cell.toml), against the same car
//! on the road. What makes this car hard to emulate, and why that cell runs
//! its road-load loop at 5 kHz: its powertrain torque depends steeply on the
//! shaft's speed. The held brake fades over 2 rad/s (6000 N·m, so 3000
//! N·m·s/rad at rest) and the converter's turbine torque changes with the
//! speed ratio; against the cell's 1.2 kg·m² their time constants are well
//! under a millisecond, so the torque read at one sample is stale by the
//! next unless the samples come faster than that.

use bondcell_cell::{run_on_cell, CellOptions};
use bondcell_cycles::{DriveCycle, StandardCycle};
use bondcell_spec::{load_cell_text, shipped, shipped_vehicle, CellSpec, SHIPPED_CELLS};

fn passenger_car_cell() -> CellSpec {
    let s = shipped(SHIPPED_CELLS, "passenger_car_cell").unwrap();
    load_cell_text(s.path, s.text, &[]).unwrap().spec
}

/// Max speed error (km/h) of the Fusion on the passenger-car cell against
/// the road over `cycle`, after checking what every run must show.
fn fusion_on_cell(cycle: &DriveCycle) -> f64 {
    let fusion = shipped_vehicle("ford_fusion_2012").unwrap();
    let run = run_on_cell(
        &fusion,
        &passenger_car_cell(),
        cycle,
        &CellOptions::default(),
    )
    .unwrap();
    // The cell is sized for the car: the converter's shift shock (about
    // 7200 N·m at the 1-2 upshift in US06) stays inside the 8000 N·m.
    let l = run.limits();
    assert_eq!(
        (l.torque_limited_s, l.power_limited_s),
        (0.0, 0.0),
        "{}",
        cycle.name()
    );
    assert!(!l.trips.is_tripped());
    run.comparison.max_speed_error_kmh
}

#[test]
fn fusion_on_its_cell_follows_the_road_through_brake_holds_launches_and_shifts() {
    // UDDS's first hill: a launch from idle behind the converter, the 1-2
    // and 2-3 upshifts, and the stop where the brake takes hold at 0.6 km/h
    // (at 1 kHz on Table II's 0.252 kg·m² that stop alone is off by 0.24
    // km/h, with limits raised to fit the car).
    let udds = StandardCycle::Udds.load().slice(0.0, 150.0).unwrap();
    let e = fusion_on_cell(&udds);
    assert!(e < 0.01, "UDDS 0-150 s: max speed error {e} km/h");
    // US06's hard launch: the 1-2 upshift at 4400 rpm, where the unlocked
    // converter dumps the engine's speed into the wheels.
    let us06 = StandardCycle::Us06.load().slice(0.0, 145.0).unwrap();
    let e = fusion_on_cell(&us06);
    assert!(e < 0.01, "US06 0-145 s: max speed error {e} km/h");
}

/// The acceptance runs: whole cycles (about two minutes of CPU in all).
#[test]
#[ignore = "three whole cycles at 5 kHz; run with --ignored"]
fn fusion_on_its_cell_follows_the_road_over_udds_hwfet_and_us06() {
    for cycle in [
        StandardCycle::Udds,
        StandardCycle::Hwfet,
        StandardCycle::Us06,
    ] {
        let e = fusion_on_cell(&cycle.load());
        assert!(e < 0.01, "{}: max speed error {e} km/h", cycle.name());
    }
}
