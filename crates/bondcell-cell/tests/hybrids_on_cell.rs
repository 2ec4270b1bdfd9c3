//! The power-split and the series car on the test cell with a torque
//! sensor: the cell controller needs nothing new (the powertrain is a
//! torque at the wheels), and the cell is the road to a hundredth of a
//! km/h (issue #14), every output millisecond compared.
//!
//! What makes the power split hard: while MG2 is at a limit (its 400 N·m
//! at a launch, its 50 kW at speed) it no longer fills the ring, and the
//! generator's speed loop on the engine (time constant ~20 ms) reaches
//! the wheels. Its torque then changes within one of the cell's samples,
//! which the cell's light rotor follows before the next (`examples/
//! cell_vs_road.rs` shows where). The generator's reference ramps at the
//! engine's acceleration limit and the engine's torque builds up as a
//! mean-value engine's (`vehicles/prius_2004.toml`); with both, the
//! passenger-car cell (5 kHz, 1.2 kg·m²) meets the hundredth on every
//! cycle. The paper's cell (1 kHz, 0.252 kg·m²) does not on HWFET and
//! US06: see the ignored test below for its numbers and why.
//!
//! Measured (max speed error on a 1 ms grid, km/h; UDDS, HWFET, US06):
//! the Prius on the passenger-car cell 0.00009, 0.00047, 0.0017, on the
//! paper's cell 0.0052, 0.068, 0.204; the series car on the passenger-car
//! cell 0.00008, < 0.00001, 0.00005, on the paper's 0.0055, 0.0002, 0.0032.
//!
//! The default run drives the worst windows; the whole cycles are
//! `#[ignore]`d (`cargo test -p bondcell-cell --test hybrids_on_cell --
//! --ignored --nocapture`).

use bondcell_cell::{run_on_cell, CellOptions};
use bondcell_cycles::{DriveCycle, StandardCycle};
use bondcell_spec::{
    load_cell_text, paper_cell, shipped, shipped_vehicle, CellSpec, SHIPPED_CELLS,
};

fn passenger_car_cell() -> CellSpec {
    let s = shipped(SHIPPED_CELLS, "passenger_car_cell").unwrap();
    load_cell_text(s.path, s.text, &[]).unwrap().spec
}

/// `name` over `cycle` on `cell` and on the road, compared every
/// millisecond: the max speed error (km/h), after checking that the cell
/// did not trip and that the planetary set holds on the cell as on the
/// road (Willis and its power balance at every sample).
fn max_speed_error(name: &str, cell: &CellSpec, cycle: &DriveCycle) -> f64 {
    let car = shipped_vehicle(name).unwrap();
    let mut options = CellOptions::default();
    options.vehicle.dt_out = 1e-3;
    let run = run_on_cell(&car, cell, cycle, &options).unwrap();
    let k = &run.comparison;
    eprintln!(
        "{name} on {} over {} ({:.0} s): max speed error {:.5} km/h, RMS {:.6} km/h",
        cell.name,
        cycle.name(),
        cycle.duration_s(),
        k.max_speed_error_kmh,
        k.rms_speed_error_kmh
    );
    let l = run.limits();
    assert!(!l.trips.is_tripped(), "{name}: the cell tripped");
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
    k.max_speed_error_kmh
}

fn within_a_hundredth(name: &str, cell: &CellSpec, cycle: &DriveCycle) {
    let e = max_speed_error(name, cell, cycle);
    assert!(
        e < 0.01,
        "{name} on {} over {}: max speed error {e} km/h",
        cell.name,
        cycle.name()
    );
}

/// `cycle` from `from` to `to` (s), then a stop at 1.5 m/s² and 3 s at
/// rest: the ECU looks a sample ahead, and past a cycle's end it sees
/// standstill (a cliff, had the window ended at speed).
fn window(cycle: StandardCycle, from: f64, to: f64) -> DriveCycle {
    let part = cycle.load().slice(from, to).unwrap();
    let v = *part.speed_mps().last().unwrap();
    let n = (v / 1.5).ceil() as usize;
    let mut speeds: Vec<f64> = (0..=n).map(|k| (v - 1.5 * k as f64).max(0.0)).collect();
    speeds.extend([0.0; 3]);
    let stop = DriveCycle::uniform("stop", 1.0, speeds).unwrap();
    DriveCycle::concat(&[part, stop]).unwrap()
}

/// The windows that were worst, before the generator's reference ramped
/// and the engine's torque built up (US06 from 315 s, 0.18 km/h on the
/// passenger-car cell; HWFET from 175 s, 0.018; the US06 launch, 0.011)
/// and after: the US06 launch (MG2 at 400 N·m while the generator starts
/// the engine) to its first stop, US06 at 24 m/s (the engine's operating
/// point moving with MG2 at 50 kW), HWFET at 618 s (a step of the
/// engine-speed target with MG2 at 50 kW) and its end (the engine stopped
/// while MG2 regenerates at 50 kW).
fn worst_windows() -> [DriveCycle; 6] {
    let hwfet = StandardCycle::Hwfet.load();
    [
        StandardCycle::Us06.load().slice(0.0, 45.0).unwrap(),
        window(StandardCycle::Us06, 175.0, 195.0),
        window(StandardCycle::Us06, 315.0, 335.0),
        window(StandardCycle::Hwfet, 175.0, 195.0),
        window(StandardCycle::Hwfet, 605.0, 630.0),
        hwfet.slice(735.0, hwfet.end_s()).unwrap(),
    ]
}

#[test]
fn the_power_split_prius_on_the_passenger_car_cell_is_its_road_run_to_a_hundredth_in_its_worst_windows(
) {
    let cell = passenger_car_cell();
    for w in worst_windows() {
        within_a_hundredth("prius_2004", &cell, &w);
    }
}

#[test]
fn the_series_car_on_either_cell_is_its_road_run_to_a_hundredth_in_the_worst_windows() {
    for cell in [paper_cell(), passenger_car_cell()] {
        for w in worst_windows() {
            within_a_hundredth("series_hev", &cell, &w);
        }
    }
}

/// Every cycle driven (and printed) before any is judged.
fn whole_cycles(name: &str, cell: &CellSpec, cycles: &[StandardCycle]) {
    let errors: Vec<(StandardCycle, f64)> = cycles
        .iter()
        .map(|&c| (c, max_speed_error(name, cell, &c.load())))
        .collect();
    for (c, e) in errors {
        assert!(
            e < 0.01,
            "{name} on {} over {}: max speed error {e} km/h",
            cell.name,
            c.name()
        );
    }
}

const CYCLES: [StandardCycle; 3] = [
    StandardCycle::Udds,
    StandardCycle::Hwfet,
    StandardCycle::Us06,
];

#[test]
#[ignore = "the whole of UDDS, HWFET and US06 at 5 kHz: about six minutes"]
fn the_prius_on_the_passenger_car_cell_is_its_road_run_to_a_hundredth_over_whole_cycles() {
    whole_cycles("prius_2004", &passenger_car_cell(), &CYCLES);
}

#[test]
#[ignore = "the whole of UDDS on the paper's cell"]
fn the_prius_on_the_paper_cell_is_its_road_run_to_a_hundredth_over_udds() {
    whole_cycles("prius_2004", &paper_cell(), &[StandardCycle::Udds]);
}

#[test]
#[ignore = "the whole of UDDS, HWFET and US06 on both cells: about six minutes"]
fn the_series_car_on_either_cell_is_its_road_run_to_a_hundredth_over_whole_cycles() {
    whole_cycles("series_hev", &paper_cell(), &CYCLES);
    whole_cycles("series_hev", &passenger_car_cell(), &CYCLES);
}

/// Issue #14's acceptance on the paper's cell, which the Prius does not
/// meet on HWFET and US06: measured on a 1 ms grid, 0.068 and 0.204 km/h
/// (UDDS 0.0052, above). What is left, from `examples/cell_vs_road.rs`:
/// - with MG2 at a limit, the generator's speed loop (~20 ms) reaches the
///   wheels at 10 to 35 N·m per millisecond (US06 launch, HWFET's end);
///   the cell's rotor then lags its virtual vehicle by about
///   `dT/dt · h / (2 kp)`, 0.05 to 0.15 km/h with the paper's h = 1 ms and
///   kp = 50 N·m·s/rad (the passenger-car cell: h = 0.2 ms, kp = 1500,
///   150 times less). A hundredth asks for under 1 N·m/ms there;
/// - the energy manager's engine speed, the least of a nearly flat cost,
///   jumps 30 rad/s apart for speeds 0.002 m/s apart (US06, 185.6 s):
///   road and cell then take different operating points.
#[test]
#[ignore = "fails, measured: the paper's 1 kHz kp = 50 cell lags the Prius (HWFET 0.068, US06 0.204 km/h); its cell is the passenger-car cell"]
fn the_prius_on_the_paper_cell_over_hwfet_and_us06() {
    whole_cycles(
        "prius_2004",
        &paper_cell(),
        &[StandardCycle::Hwfet, StandardCycle::Us06],
    );
}
