//! Batches in lockstep give, bit for bit, the traces of single runs: the
//! same start states and inputs, the same steps, the same records (on the
//! output grid, inside steps by the interpolant, and at an end off the
//! grid), and the same errors.

use std::sync::Arc;

use bondcell_sim::batch::{self, BatchSettings, ParamSet};
use bondcell_sim::{CompiledPlant, Plant};

/// A shipped model file compiled with every state recorded.
fn compiled(file: &str) -> Arc<CompiledPlant> {
    let path = format!("{}/../../models/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("model file");
    let model = bondcell_lang::load(file, &text).expect("model loads");
    let sys = bondcell_equations::derive(&model.graph).expect("model derives");
    Arc::new(Plant::builder(&sys).compile().expect("model compiles"))
}

/// `count` different starts and inputs for `model`.
fn sets(model: &Arc<CompiledPlant>, count: usize) -> Vec<ParamSet> {
    let plant = Plant::from_compiled(Arc::clone(model));
    (0..count)
        .map(|k| ParamSet {
            initial_state: plant
                .initial_state()
                .iter()
                .enumerate()
                .map(|(i, x)| x + 0.1 * (k * (i + 1)) as f64)
                .collect(),
            inputs: (0..plant.input_names().len())
                .map(|i| 10.0 * k as f64 - 3.0 * i as f64)
                .collect(),
        })
        .collect()
}

fn assert_same(model: &Arc<CompiledPlant>, sets: &[ParamSet], settings: &BatchSettings) {
    let batch = batch::run_batch(model, sets, settings);
    assert_eq!(batch.len(), sets.len());
    for (k, (set, got)) in sets.iter().zip(&batch).enumerate() {
        let want = batch::run_single(model, set, settings);
        match (got, &want) {
            (Ok(a), Ok(b)) => {
                assert_eq!(a.names, b.names, "set {k}");
                assert_eq!(a.time, b.time, "set {k}: output times");
                // Bits, not values: -0.0 and NaN count.
                let bits = |t: &bondcell_sim::Trace| -> Vec<Vec<u64>> {
                    t.rows
                        .iter()
                        .map(|r| r.iter().map(|v| v.to_bits()).collect())
                        .collect()
                };
                assert_eq!(bits(a), bits(b), "set {k}: rows");
            }
            (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string(), "set {k}"),
            _ => panic!("set {k}: batch {got:?} vs single {want:?}"),
        }
    }
}

#[test]
fn nonlinear_road_in_lockstep_is_bit_identical_to_single_runs() {
    // tanh of the rolling resistance, |v|·v of the drag, an input.
    let model = compiled("road.bg");
    assert!(
        batch::lockstep_capable(&model),
        "the road model goes in lockstep"
    );
    // 11 runs: a full chunk of lanes and a part one; outputs every 0.25 s
    // with steps of 0.1 s (inside steps), and an end off the output grid.
    let settings = BatchSettings {
        t_end: 20.05,
        dt_out: 0.25,
        step: 0.1,
    };
    assert_same(&model, &sets(&model, 11), &settings);
    // Outputs on the step grid.
    let on_grid = BatchSettings {
        t_end: 10.0,
        dt_out: 0.5,
        step: 0.05,
    };
    assert_same(&model, &sets(&model, 8), &on_grid);
}

#[test]
fn linear_models_with_inputs_and_signal_states_are_bit_identical() {
    for file in [
        "reference/dc_motor.bg",
        "reference/pi_cruise.bg",
        "reference/mass_spring_damper.bg",
    ] {
        let model = compiled(file);
        let settings = BatchSettings {
            t_end: 3.0,
            dt_out: 0.1,
            step: 0.01,
        };
        assert_same(&model, &sets(&model, 5), &settings);
    }
}

#[test]
fn a_lane_that_fails_reports_the_error_a_single_run_reports() {
    let model = compiled("road.bg");
    let mut s = sets(&model, 4);
    s[1].initial_state[0] = f64::NAN; // refused at the start
    s[2].inputs.push(1.0); // one input too many
    s[3].inputs[0] = 1e308; // the momentum overflows: a rate not finite
    let settings = BatchSettings {
        t_end: 5.0,
        dt_out: 0.5,
        step: 0.1,
    };
    let batch = batch::run_batch(&model, &s, &settings);
    assert!(batch[0].is_ok());
    assert!(batch[1].is_err() && batch[2].is_err());
    assert_same(&model, &s, &settings);
}

#[test]
fn models_that_cannot_go_in_lockstep_run_one_by_one_with_the_same_results() {
    // A sampled signal: its runs may take different steps.
    let model = compiled("reference/sampled_cruise.bg");
    assert!(!batch::lockstep_capable(&model));
    let settings = BatchSettings {
        t_end: 5.0,
        dt_out: 0.5,
        step: 0.05,
    };
    assert_same(&model, &sets(&model, 3), &settings);
}
