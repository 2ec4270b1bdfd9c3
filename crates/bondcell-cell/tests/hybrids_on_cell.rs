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
    eprintln!(
        "{name}: max speed error {:.5} km/h, RMS {:.6} km/h",
        k.max_speed_error_kmh, k.rms_speed_error_kmh
    );
    assert!(
        k.max_speed_error_kmh < 0.01,
        "{name}: max speed error {} km/h (RMS torque error {} N·m)",
        k.max_speed_error_kmh,
        k.rms_torque_error_nm
    );
    let l = run.limits();
    assert!(!l.trips.is_tripped(), "{name}: the cell tripped");
    // The planetary set holds on the cell as on the road: Willis and its
    // power balance at every sample.
    if let Some(set) = car.planetary {
        let rho = set.ratio();
        let col = |n: &str| run.trace.column(n).unwrap();
        let (wc, ws, wr) = (col("carrier_in.f"), col("sun_out.f"), col("ring_out.f"));
        let (tc, ts, tr) = (col("carrier_in.e"), col("sun_out.e"), col("ring_out.e"));
        for k in 0..wc.len() {
            let w = wc[k].abs().max(ws[k].abs()).max(wr[k].abs()).max(1e-300);
            assert!(((1.0 + rho) * wc[k] - ws[k] - rho * wr[k]).abs() / w < 1e-9);
            let (pc, ps, pr) = (tc[k] * wc[k], ts[k] * ws[k], tr[k] * wr[k]);
            let p = pc.abs().max(ps.abs()).max(pr.abs()).max(1e-300);
            assert!((pc - ps - pr).abs() / p < 1e-9, "t = {}", run.trace.time[k]);
        }
    }
}

#[test]
fn the_power_split_prius_on_the_cell_is_its_road_run_to_a_hundredth_of_a_km_h() {
    on_the_cell_as_on_the_road("prius_2004");
}

#[test]
fn the_series_car_on_the_cell_is_its_road_run_to_a_hundredth_of_a_km_h() {
    on_the_cell_as_on_the_road("series_hev");
}
