//! The power-split and the series car on the test cell with a torque
//! sensor: the cell controller needs nothing new (the powertrain is a
//! torque at the wheels), and the cell is the road to a hundredth of a
//! km/h over UDDS.

use bondcell_cell::{run_on_cell, CellOptions};
use bondcell_cycles::StandardCycle;
use bondcell_spec::{paper_cell, shipped_vehicle};

fn on_the_cell_as_on_the_road(name: &str) {
    let car = shipped_vehicle(name).unwrap();
    let cell = paper_cell();
    let run = run_on_cell(
        &car,
        &cell,
        &StandardCycle::Udds.load(),
        &CellOptions::default(),
    )
    .unwrap();
    let k = &run.comparison;
    assert!(
        k.max_speed_error_kmh < 0.01,
        "{name}: max speed error {} km/h (RMS torque error {} N·m)",
        k.max_speed_error_kmh,
        k.rms_torque_error_nm
    );
    let l = run.limits();
    assert!(!l.trips.is_tripped(), "{name}: the cell tripped");
}

#[test]
fn the_power_split_prius_on_the_cell_is_its_road_run_to_a_hundredth_of_a_km_h() {
    on_the_cell_as_on_the_road("prius_2004");
}

#[test]
fn the_series_car_on_the_cell_is_its_road_run_to_a_hundredth_of_a_km_h() {
    on_the_cell_as_on_the_road("series_hev");
}
