//! The batch figure: eight runs of one compiled model in lockstep against
//! the same eight one by one, in the same process on the same core.

use std::sync::Arc;
use std::time::Instant;

use bondcell_sim::batch::{self, BatchSettings, ParamSet};
use bondcell_sim::{Backend, CompiledPlant, Plant};

/// The road of Fig. 3 as a sub-model with a powertrain torque input.
const ROAD: &str = include_str!("../../../models/road.bg");

/// A sweep of eight constant wheel torques on the road from rest, 100 s
/// with RK4 at 1 ms, recorded every 0.1 s.
pub struct Sweep {
    model: Arc<CompiledPlant>,
    native: Arc<CompiledPlant>,
    sets: Vec<ParamSet>,
    settings: BatchSettings,
}

impl Sweep {
    /// Compile the road (interpreted, and natively for the second
    /// comparison), or say why not.
    pub fn new() -> Result<Sweep, String> {
        let model = bondcell_lang::load("road.bg", ROAD)
            .map_err(|d| d.first().map_or_else(String::new, |d| d.message.clone()))?;
        let sys = bondcell_equations::derive(&model.graph).map_err(|e| e.to_string())?;
        let compile = |b: Backend| {
            Plant::builder(&sys)
                .backend(b)
                .compile()
                .map(Arc::new)
                .map_err(|e| e.to_string())
        };
        let interpreted = compile(Backend::Interpreter)?;
        let native = compile(Backend::Native(Default::default()))?;
        let plant = Plant::from_compiled(Arc::clone(&interpreted));
        if !batch::lockstep_capable(&interpreted) || plant.input_names().len() != 1 {
            return Err("the road model no longer goes in lockstep with one input".into());
        }
        let sets = (0..batch::LANES)
            .map(|k| ParamSet {
                initial_state: plant.initial_state().to_vec(),
                inputs: vec![100.0 + 50.0 * k as f64],
            })
            .collect();
        Ok(Sweep {
            model: interpreted,
            native,
            sets,
            settings: BatchSettings {
                t_end: 100.0,
                dt_out: 0.1,
                step: 1e-3,
            },
        })
    }

    /// In words.
    pub fn what(&self) -> String {
        format!(
            "road of Fig. 3 (models/road.bg) under {} wheel torques, {} s, RK4 h = {} s",
            self.sets.len(),
            self.settings.t_end,
            self.settings.step
        )
    }

    /// One round: the batch, the singles interpreted, the singles native
    /// (ms each); the batch checked against the singles bit for bit.
    pub fn round(&self) -> Result<(f64, f64, f64), String> {
        let ms = |s: Instant| s.elapsed().as_secs_f64() * 1e3;
        let start = Instant::now();
        let together = batch::run_batch(&self.model, &self.sets, &self.settings);
        let t_batch = ms(start);
        let start = Instant::now();
        let alone: Vec<_> = self
            .sets
            .iter()
            .map(|p| batch::run_single(&self.model, p, &self.settings))
            .collect();
        let t_single = ms(start);
        let start = Instant::now();
        let native: Vec<_> = self
            .sets
            .iter()
            .map(|p| batch::run_single(&self.native, p, &self.settings))
            .collect();
        let t_native = ms(start);
        for ((a, b), c) in together.iter().zip(&alone).zip(&native) {
            match (a, b, c) {
                (Ok(a), Ok(b), Ok(c)) if a.rows == b.rows && b.rows == c.rows => {}
                _ => return Err("a batch run differs from its single run".into()),
            }
        }
        Ok((t_batch, t_single, t_native))
    }
}
