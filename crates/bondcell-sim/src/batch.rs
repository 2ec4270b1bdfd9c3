//! Batches: many runs of one [`CompiledPlant`] that differ in their start
//! states and held inputs (where a sweep puts the parameters it varies),
//! stepped in lockstep [`LANES`] at a time.
//!
//! The runs of a batch take the same RK4 steps at the same times, so their
//! right-hand sides are evaluated together: the interpreter decodes each
//! instruction once for all lanes (registers as struct-of-arrays), which
//! is where a single interpreted run spends most of its time. Each lane
//! still sees exactly the operations of a single run, in the same order:
//! every trace is, bit for bit, the one [`run_single`] gives.
//!
//! Runs that cannot go in lockstep (a model with nonlinear loops, sampled
//! signals or state events, whose runs take different steps) are run one
//! by one, with the same results. A lane that fails (a rate that is not
//! finite, bad settings) is rerun alone, so it reports the error a single
//! run reports.
//!
//! ```
//! use std::sync::Arc;
//! use bondcell_sim::{batch, PlantBuilder, Plant};
//!
//! // Sf = 3 A into a parallel R = 1 Ω, C = 1 F: q → 3 − (3 − q0)·e^(−t).
//! let sys = bondcell_equations::derive(&bondcell_models::parallel_rc_source()).unwrap();
//! let model = Arc::new(Plant::builder(&sys).compile().unwrap());
//! let sets: Vec<batch::ParamSet> = (0..8)
//!     .map(|k| batch::ParamSet { initial_state: vec![k as f64], inputs: vec![] })
//!     .collect();
//! let settings = batch::BatchSettings { t_end: 1.0, dt_out: 0.5, step: 0.01 };
//! let traces = batch::run_batch(&model, &sets, &settings);
//! for (set, trace) in sets.iter().zip(&traces) {
//!     let single = batch::run_single(&model, set, &settings).unwrap();
//!     assert_eq!(trace.as_ref().unwrap().rows, single.rows);
//! }
//! ```

use std::sync::Arc;

use crate::error::SimError;
use crate::plant::{CompiledPlant, Plant};
use crate::simulation::Simulation;
use crate::solver::{Dense, Method};
use crate::tape::Tape;
use crate::trace::Trace;

/// Runs stepped together.
pub const LANES: usize = 8;

/// What one run of a batch starts from.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamSet {
    /// Start states, in [`Plant::state_names`] order.
    pub initial_state: Vec<f64>,
    /// Held inputs, in [`Plant::input_names`] order (all of them; none for
    /// a model without inputs).
    pub inputs: Vec<f64>,
}

/// How every run of a batch is integrated and recorded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatchSettings {
    /// End time (s); runs start at 0.
    pub t_end: f64,
    /// Record interval (s).
    pub dt_out: f64,
    /// RK4's fixed step (s).
    pub step: f64,
}

/// One run alone: `Simulation` with RK4 at `settings.step` from
/// `set.initial_state`, inputs held at `set.inputs`, recorded every
/// `settings.dt_out` to `settings.t_end`. [`run_batch`] gives these traces.
pub fn run_single(
    model: &Arc<CompiledPlant>,
    set: &ParamSet,
    settings: &BatchSettings,
) -> Result<Trace, SimError> {
    let mut plant = Plant::from_compiled(Arc::clone(model));
    plant.set_inputs(&set.inputs)?;
    let method = Method::Rk4 { h: settings.step };
    let mut sim = Simulation::new(plant, method, 0.0, &set.initial_state)?;
    sim.run(settings.t_end, settings.dt_out, &mut [])
}

/// The runs of `sets` on `model`, in their order: each the trace of
/// [`run_single`] (bit for bit), or its error.
pub fn run_batch(
    model: &Arc<CompiledPlant>,
    sets: &[ParamSet],
    settings: &BatchSettings,
) -> Vec<Result<Trace, SimError>> {
    let singles = || {
        sets.iter()
            .map(|s| run_single(model, s, settings))
            .collect()
    };
    let Some((tape, n_states, n_inputs)) = model.lockstep_rates() else {
        return singles();
    };
    let probe = Plant::from_compiled(Arc::clone(model));
    let columns = 1 + n_states + probe.output_names().len() + probe.input_names().len();
    let method = Method::Rk4 { h: settings.step };
    if crate::limits::check_run(0.0, settings.t_end, settings.dt_out, columns, &method).is_err()
        || method.check().is_err()
        || settings.t_end.is_nan()
        || settings.t_end <= 0.0
    {
        return singles();
    }
    let mut out: Vec<Option<Result<Trace, SimError>>> = (0..sets.len()).map(|_| None).collect();
    // Lanes whose start is refused run alone (and report why).
    let mut ready = Vec::with_capacity(sets.len());
    for (i, set) in sets.iter().enumerate() {
        let mut plant = probe.fresh();
        let ok = set.initial_state.len() == n_states
            && set.initial_state.iter().all(|v| v.is_finite())
            && plant.set_inputs(&set.inputs).is_ok();
        if ok {
            ready.push((i, plant));
        } else {
            out[i] = Some(run_single(model, set, settings));
        }
    }
    let shape = Shape {
        tape,
        n_states,
        n_inputs,
        settings: *settings,
    };
    let mut ready = ready.into_iter().peekable();
    while ready.peek().is_some() {
        let chunk: Vec<(usize, Plant)> = ready.by_ref().take(LANES).collect();
        let starts: Vec<&[f64]> = chunk
            .iter()
            .map(|(i, _)| sets[*i].initial_state.as_slice())
            .collect();
        let (index, plants): (Vec<usize>, Vec<Plant>) = chunk.into_iter().unzip();
        for (i, r) in index.iter().zip(shape.lockstep(plants, &starts)) {
            out[*i] = Some(r.map_or_else(|| run_single(model, &sets[*i], settings), Ok));
        }
    }
    // Every run has its result by now; one without would run alone.
    out.into_iter()
        .zip(sets)
        .map(|(r, set)| r.unwrap_or_else(|| run_single(model, set, settings)))
        .collect()
}

/// What the lanes share.
struct Shape<'m> {
    tape: &'m Tape,
    n_states: usize,
    n_inputs: usize,
    settings: BatchSettings,
}

/// One lane: its plant (held inputs, outputs), state and step data.
struct Lane {
    plant: Plant,
    x: Vec<f64>,
    dense: Dense,
    trace: Trace,
    y: Vec<f64>,
    /// A value went non-finite or an output failed: the lane's run is
    /// repeated alone, which reports why.
    failed: bool,
}

/// The right-hand sides of all lanes at `t`, the points `point(l)`.
struct Rates<'a> {
    shape: &'a Shape<'a>,
    regs: Vec<[f64; LANES]>,
}

impl Rates<'_> {
    /// `dx[l] = f(t, x[l], u[l])` for the lanes in use; a lane with a value
    /// that is not finite is marked failed (a single run stops there).
    fn eval(&mut self, lanes: &mut [Lane], t: f64, points: &[Vec<f64>], dx: &mut [Vec<f64>]) {
        let (n, m) = (self.shape.n_states, self.shape.n_inputs);
        for (l, lane) in lanes.iter().enumerate() {
            for (r, v) in self.regs[..n].iter_mut().zip(&points[l]) {
                r[l] = *v;
            }
            for (r, v) in self.regs[n..n + m].iter_mut().zip(lane.plant.inputs()) {
                r[l] = *v;
            }
            self.regs[n + m][l] = t;
        }
        self.shape.tape.run_lanes(&mut self.regs);
        for (l, lane) in lanes.iter_mut().enumerate() {
            for (i, d) in dx[l].iter_mut().enumerate() {
                *d = self.regs[self.shape.tape.output_register(i)][l];
            }
            if !lane.failed && dx[l].iter().any(|v| !v.is_finite()) {
                lane.failed = true;
            }
        }
    }
}

impl Shape<'_> {
    /// The runs of `plants` (at most [`LANES`]) from `starts`, in lockstep:
    /// the steps, stop landing and output recording of
    /// [`Simulation::run`] without controllers, sampled signals or events.
    /// `None` for a lane that failed.
    fn lockstep(&self, plants: Vec<Plant>, starts: &[&[f64]]) -> Vec<Option<Trace>> {
        let n = self.n_states;
        let s = self.settings;
        let mut lanes: Vec<Lane> = plants
            .into_iter()
            .zip(starts)
            .map(|(plant, x0)| {
                let mut names: Vec<String> = plant.state_names().to_vec();
                names.extend(plant.output_names().iter().cloned());
                names.extend(plant.input_names().iter().cloned());
                Lane {
                    y: vec![0.0; plant.output_names().len()],
                    plant,
                    x: x0.to_vec(),
                    dense: Dense {
                        t0: 0.0,
                        h: 0.0,
                        data: vec![x0.to_vec()],
                        dopri: false,
                    },
                    trace: Trace::new(names),
                    failed: false,
                }
            })
            .collect();
        let count = lanes.len();
        let mut rates = Rates {
            shape: self,
            regs: self.tape.lane_registers::<LANES>(),
        };
        let mut k = vec![vec![vec![0.0; n]; count]; 4];
        let mut tmp = vec![vec![0.0; n]; count];
        let mut t = 0.0f64;
        let mut out_k: u64 = 0;
        let next_out = |k: u64| k as f64 * s.dt_out;
        // The start is recorded first.
        for lane in &mut lanes {
            record(lane, 0.0, None);
        }
        out_k += 1;
        let stop = s.t_end;
        loop {
            let h = s.step.min(stop - t);
            for (l, lane) in lanes.iter_mut().enumerate() {
                lane.dense.prepare_hermite(t, n);
                lane.dense.data[0].copy_from_slice(&lane.x);
                tmp[l].copy_from_slice(&lane.x);
            }
            let half = 0.5 * h;
            let [k1, k2, k3, k4] = &mut k[..] else {
                unreachable!("four stages")
            };
            rates.eval(&mut lanes, t, &tmp, k1);
            stage(&mut tmp, &lanes, half, k1);
            rates.eval(&mut lanes, t + 0.5 * h, &tmp, k2);
            stage(&mut tmp, &lanes, half, k2);
            rates.eval(&mut lanes, t + 0.5 * h, &tmp, k3);
            stage(&mut tmp, &lanes, h, k3);
            rates.eval(&mut lanes, t + h, &tmp, k4);
            let sixth = h / 6.0;
            for (l, lane) in lanes.iter_mut().enumerate() {
                let stages = k1[l].iter().zip(&k2[l]).zip(&k3[l]).zip(&k4[l]);
                for (xi, (((a, b), c), d)) in lane.x.iter_mut().zip(stages) {
                    *xi += sixth * (a + 2.0 * b + 2.0 * c + d);
                }
                let Lane { dense, x, .. } = lane;
                dense.data[1].copy_from_slice(x);
                dense.data[2].copy_from_slice(&k1[l]);
                dense.data[3].copy_from_slice(&k4[l]);
                dense.h = h;
            }
            let t_new = t + h;
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(1.0);
            let last = close(stop, t_new);
            t = if last { stop } else { t_new };
            // Outputs inside the step and at its end (at the stop, those
            // due there are recorded below, as the single run's outer loop
            // does).
            let tol = 1e-12 * t.abs().max(1.0);
            loop {
                let t_o = next_out(out_k);
                let due = if last { t_o < t - tol } else { t_o <= t + tol };
                if !due || t_o > stop + tol {
                    break;
                }
                let exact = (t_o - t).abs() <= tol;
                for lane in &mut lanes {
                    record(lane, t_o, (!exact).then_some(t_o));
                }
                out_k += 1;
            }
            if last {
                break;
            }
        }
        // At the stop: the outputs due there, then the end time itself if
        // it is off the grid.
        let tol = 1e-12 * t.abs().max(1.0);
        while next_out(out_k) <= t + tol && next_out(out_k) <= stop + 1e-12 {
            let t_o = next_out(out_k);
            let exact = (t_o - t).abs() <= tol;
            for lane in &mut lanes {
                record(lane, t_o, (!exact).then_some(t_o));
            }
            out_k += 1;
        }
        for lane in &mut lanes {
            if lane
                .trace
                .time
                .last()
                .is_none_or(|&last| last < stop - 1e-12 * stop.abs().max(1.0))
            {
                record(lane, t, None);
            }
        }
        lanes
            .into_iter()
            .map(|l| (!l.failed).then_some(l.trace))
            .collect()
    }
}

/// `point = x + c·k` for every lane (the single run's rounding).
fn stage(points: &mut [Vec<f64>], lanes: &[Lane], c: f64, k: &[Vec<f64>]) {
    for ((p, lane), k) in points.iter_mut().zip(lanes).zip(k) {
        for ((p, xi), ki) in p.iter_mut().zip(&lane.x).zip(k) {
            *p = xi + c * ki;
        }
    }
}

/// Record a row at `t` of the lane's state, or of its step's interpolant
/// at `inside` when given.
fn record(lane: &mut Lane, t: f64, inside: Option<f64>) {
    if lane.failed {
        return;
    }
    let Lane {
        plant,
        x,
        dense,
        trace,
        y,
        failed,
    } = lane;
    let mut row = x.clone();
    if let Some(ti) = inside {
        dense.interpolate(ti, &mut row);
    }
    match plant.outputs(t, &row, y) {
        Ok(()) => trace.push(t, &row, y, plant.inputs()),
        Err(_) => *failed = true,
    }
}

/// Whether runs of `model` go in lockstep in [`run_batch`] (otherwise
/// they run one by one, with the same results).
pub fn lockstep_capable(model: &CompiledPlant) -> bool {
    model.lockstep_rates().is_some()
}
