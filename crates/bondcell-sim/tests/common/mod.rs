//! What the signal-block tests share: a car driven by a signal `F`, and
//! runs from the model's declared starts.

use bondcell_equations::derive;
use bondcell_graph::{BondGraph, ElementKind as K, GraphBuilder, LawText as L};
use bondcell_sim::{Method, Plant, Simulation, Trace};

/// A car of mass `m` against a viscous drag `b_d` (parameters), pushed by
/// the signal `F`: m·v̇ = F − b_d·v. The caller declares `m`, `b_d`, `F`.
pub fn driven_car(b: &mut GraphBuilder) {
    b.element(K::MSe, "drive", L::value("F"))
        .element(K::One, "body", L::None)
        .element(K::I, "car", L::value("m"))
        .element(K::R, "drag", L::value("b_d"));
    b.bond("drive", "body")
        .bond("body", "car")
        .bond("body", "drag");
}

/// Run `g` with `method` from its declared starts, constant inputs `u`,
/// recording `outputs` every `dt` up to `t_end`.
pub fn run(
    g: &BondGraph,
    method: Method,
    u: &[f64],
    t_end: f64,
    dt: f64,
    outputs: &[&str],
) -> Trace {
    let sys = derive(g).unwrap();
    let mut plant = Plant::new(&sys, &[], outputs).unwrap();
    plant.set_inputs(u).unwrap();
    let x0 = plant.initial_state().to_vec();
    let mut sim = Simulation::new(plant, method, 0.0, &x0).unwrap();
    sim.run(t_end, dt, &mut []).unwrap()
}

/// A column of `trace` by name (`t` is the time).
pub fn column(trace: &Trace, name: &str) -> Vec<f64> {
    if name == "t" {
        return trace.time.clone();
    }
    trace
        .column(name)
        .unwrap_or_else(|| panic!("no column {name} in {:?}", trace.names))
}
