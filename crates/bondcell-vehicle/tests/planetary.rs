//! The planetary gear set as a bond graph: Willis' kinematics against
//! Liu & Peng's case, and the set's power balance, with the causality and
//! the equations the engine derives for any graph.

use bondcell_graph::{ElementKind as K, GraphBuilder, LawText as L};
use bondcell_sim::{Method, Plant, Simulation};
use bondcell_spec::PlanetaryGear;
use bondcell_vehicle::add_planetary;

const RPM: f64 = std::f64::consts::PI / 30.0;
/// The Toyota hybrid transaxle's set.
const THS: PlanetaryGear = PlanetaryGear {
    sun_teeth: 30.0,
    ring_teeth: 78.0,
};

/// Power into the set at the carrier less the power out at sun and ring,
/// over the largest of the three.
fn imbalance(y: &[f64]) -> f64 {
    let (pc, ps, pr) = (y[0] * y[1], y[2] * y[3], y[4] * y[5]);
    (pc - ps - pr).abs() / pc.abs().max(ps.abs()).max(pr.abs())
}

const OUT: [&str; 6] = [
    "carrier_in.e",
    "carrier_in.f",
    "sun_out.e",
    "sun_out.f",
    "ring_out.e",
    "ring_out.f",
];

#[test]
fn engine_at_2333_rpm_and_mg1_at_6500_rpm_turn_the_ring_at_730_rpm() {
    // Liu & Peng (IEEE TCST 16(6), 2008): engine and MG1 speeds imposed,
    // the ring loaded by a damper; the ring's speed is the set's.
    let mut g = GraphBuilder::new();
    add_planetary(&mut g, &THS, "carrier", "sun", "ring");
    g.element(K::Sf, "engine", L::value(format!("{}", 2333.0 * RPM)))
        .element(K::Sf, "mg1", L::value(format!("{}", 6500.0 * RPM)))
        .element(K::R, "load", L::value("2"));
    g.bond("engine", "carrier")
        .bond("mg1", "sun")
        .bond("ring", "load");
    let sys = bondcell_equations::derive(&g.build().unwrap()).unwrap();
    let mut plant = Plant::builder(&sys).outputs(&OUT).build().unwrap();
    let mut y = vec![0.0; OUT.len()];
    plant.outputs(0.0, &[], &mut y).unwrap();
    let ring_rpm = y[5] / RPM;
    // (1 + 2.6)·2333 − 6500 = 2.6·ω_r: 730.31 rpm.
    let willis = ((1.0 + 2.6) * 2333.0 - 6500.0) / 2.6;
    assert!((ring_rpm - willis).abs() < 1e-9 * willis, "{ring_rpm} rpm");
    assert!(
        (ring_rpm - 730.0).abs() < 0.5,
        "Liu & Peng's 730 rpm: {ring_rpm}"
    );
    // Torques: the load's 2·ω_r on the ring is ρ times the sun's, and the
    // carrier's is (1 + ρ) times the sun's.
    assert!((y[4] - 2.6 * y[2]).abs() < 1e-12 * y[4].abs());
    assert!((y[0] - 3.6 * y[2]).abs() < 1e-12 * y[0].abs());
    assert!(imbalance(&y) < 1e-12, "{}", imbalance(&y));
}

#[test]
fn three_inertias_on_the_set_keep_willis_and_power_balance_along_a_run() {
    // Torques on the carrier (an engine) and the sun (MG1 braking), each
    // shaft with its inertia, the ring with its own and a drag: two
    // degrees of freedom, three inertias, one in derivative causality.
    let mut g = GraphBuilder::new();
    add_planetary(&mut g, &THS, "carrier", "sun", "ring");
    g.element(K::Se, "engine", L::value("100"))
        .element(K::MSe, "mg1", L::value("-20 - 0.05*t"))
        .element(K::I, "J_engine", L::value("0.18"))
        .element(K::I, "J_mg1", L::value("0.023"))
        .element(K::I, "J_ring", L::value("3"))
        .element(K::R, "drag", L::value("0.4"));
    g.bond("engine", "carrier")
        .bond("carrier", "J_engine")
        .bond("mg1", "sun")
        .bond("sun", "J_mg1")
        .bond("ring", "J_ring")
        .bond("ring", "drag");
    let graph = g.build().unwrap();
    let sys = bondcell_equations::derive(&graph).unwrap();
    let plant = Plant::builder(&sys).outputs(&OUT).build().unwrap();
    assert_eq!(plant.state_count(), 2, "{:?}", plant.state_names());
    let x0 = vec![0.0; 2];
    let mut sim = Simulation::new(plant, Method::dopri5(1e-10, 1e-10), 0.0, &x0).unwrap();
    let trace = sim.run(10.0, 0.1, &mut []).unwrap();
    let col = |n: &str| trace.column(n).unwrap();
    let (wc, ws, wr) = (col("carrier_in.f"), col("sun_out.f"), col("ring_out.f"));
    let cols: Vec<Vec<f64>> = OUT.iter().map(|n| col(n)).collect();
    for k in 1..trace.time.len() {
        let scale = wc[k].abs().max(ws[k].abs()).max(wr[k].abs());
        let willis = (3.6 * wc[k] - ws[k] - 2.6 * wr[k]).abs() / scale;
        assert!(
            willis < 1e-9,
            "t = {}: Willis off by {willis}",
            trace.time[k]
        );
        let y: Vec<f64> = cols.iter().map(|c| c[k]).collect();
        assert!(imbalance(&y) < 1e-9, "t = {}", trace.time[k]);
    }
    // It moved: the engine drives the ring forwards.
    assert!(*wr.last().unwrap() > 10.0, "{wr:?}");
}
