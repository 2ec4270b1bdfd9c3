//! The JIT (bondcell-sim's Cranelift backend) on the paper's models as
//! they run: the HEV of Table I on the road over a UDDS segment and the
//! powertrain on the test cell (1 kHz controller) over a few seconds give
//! the interpreter's traces bit for bit, on RK4 at the control samples (the
//! default path) and on Dormand-Prince.
//!
//! These sit here rather than in bondcell-sim's tests because the models
//! come from bondcell-vehicle and bondcell-cell, which depend on
//! bondcell-sim.

use bondcell_cell::{CellModel, CellOptions};
use bondcell_cycles::StandardCycle;
use bondcell_sim::{Backend, Evaluator, Method, Trace};
use bondcell_spec::{paper_cell, paper_hev};
use bondcell_vehicle::{RunOptions, VehicleModel};

/// Every name, time and value the same, to the bit.
fn assert_same_traces(what: &str, a: &Trace, b: &Trace) {
    assert_eq!(a.names, b.names, "{what}: columns");
    assert_eq!(a.time.len(), b.time.len(), "{what}: rows");
    assert!(a.time.len() > 10, "{what}: {} rows", a.time.len());
    for (i, (ta, tb)) in a.time.iter().zip(&b.time).enumerate() {
        assert_eq!(ta.to_bits(), tb.to_bits(), "{what}: time of row {i}");
    }
    for (i, (ra, rb)) in a.rows.iter().zip(&b.rows).enumerate() {
        for (j, (x, y)) in ra.iter().zip(rb).enumerate() {
            assert!(
                x.to_bits() == y.to_bits(),
                "{what}: {} at t = {}: interpreter {x:?}, JIT {y:?}",
                a.names[j],
                a.time[i]
            );
        }
    }
}

/// The paths compared: RK4 at `h`, and Dormand-Prince at 1e-9.
fn methods(h: f64) -> [Method; 2] {
    [
        Method::Rk4 { h },
        Method::Dopri5 {
            rtol: 1e-9,
            atol: 1e-9,
            h_max: 0.1,
        },
    ]
}

#[test]
fn the_hev_on_a_udds_segment_runs_the_interpreters_bits_on_the_jit() {
    let spec = paper_hev();
    // The first hill of UDDS: launch, engine start, braking to a stop.
    let cycle = StandardCycle::Udds.load().slice(0.0, 130.0).unwrap();
    let interp = VehicleModel::with_backend(&spec, Backend::Interpreter).unwrap();
    let jit = VehicleModel::with_backend(&spec, Backend::Jit).unwrap();
    assert_eq!(interp.plant().evaluator(), Evaluator::Interpreter);
    assert_eq!(
        jit.plant().evaluator(),
        Evaluator::Jit,
        "{:?}",
        jit.plant().native_error()
    );
    for method in methods(spec.control.period) {
        let options = RunOptions {
            dt_out: 0.1,
            method,
        };
        let a = interp.run(&cycle, &options).unwrap();
        let b = jit.run(&cycle, &options).unwrap();
        let what = format!("HEV on UDDS 0–130 s, {}", method.name());
        assert_same_traces(&what, &a.trace, &b.trace);
        assert_eq!(a.decisions.len(), b.decisions.len(), "{what}");
        assert_eq!(
            format!("{:?}", a.summary),
            format!("{:?}", b.summary),
            "{what}: summary"
        );
    }
}

#[test]
fn the_cell_over_a_few_seconds_runs_the_interpreters_bits_on_the_jit() {
    let (spec, cell) = (paper_hev(), paper_cell());
    let cycle = StandardCycle::Udds.load().slice(0.0, 25.0).unwrap();
    let interp = CellModel::new(&spec, &cell, Backend::Interpreter).unwrap();
    let jit = CellModel::new(&spec, &cell, Backend::Jit).unwrap();
    assert_eq!(
        jit.plant().evaluator(),
        Evaluator::Jit,
        "{:?}",
        jit.plant().native_error()
    );
    for method in methods(cell.period()) {
        let options = CellOptions {
            vehicle: RunOptions {
                dt_out: 0.01,
                method,
            },
        };
        let a = interp.run(&cycle, &options).unwrap();
        let b = jit.run(&cycle, &options).unwrap();
        let what = format!("cell on UDDS 0–25 s, {}", method.name());
        assert_same_traces(&what, &a.trace, &b.trace);
        assert_eq!(
            format!("{:?}", a.cell_commands),
            format!("{:?}", b.cell_commands),
            "{what}: the cell controller's commands"
        );
    }
}
