//! Stepping a plant in time, with sampled controllers between the steps.
//!
//! The stepping API comes first (`step`, `set_stop_time`, `interpolate`);
//! [`Simulation::run`] is built on it. A controller runs at a fixed period:
//! the plant is integrated exactly up to each sample time, the controller
//! reads the plant's outputs there and sets the inputs, which are held
//! (zero-order hold) until its next sample. Several controllers may run at
//! different rates.

use crate::error::SimError;
use crate::plant::Plant;
use crate::solver::{Dense, Integrator, Method, Stats};
use crate::trace::Trace;

/// A discrete-time controller sampled at a fixed period.
pub trait Controller {
    /// Sample period in seconds.
    fn period(&self) -> f64;

    /// One sample at time `t`: read the plant's outputs `y` (in the order
    /// of [`Plant::output_names`]) and write the inputs `u` that it drives
    /// (in the order of [`Plant::input_names`]); inputs it does not own it
    /// leaves as they are.
    fn update(&mut self, t: f64, y: &[f64], u: &mut [f64]);

    /// The outputs [`update`](Controller::update) reads, as indices into
    /// [`Plant::output_names`], when it reads only some. If a group of
    /// the plant's outputs holds them all
    /// ([`PlantBuilder::sampled_outputs`](crate::PlantBuilder::sampled_outputs)),
    /// [`Simulation::run`] evaluates only that group before the update: the
    /// other entries of `y` then hold older values, which the controller
    /// promises not to read. `None` (the default): every output is fresh.
    fn reads(&self) -> Option<&[usize]> {
        None
    }
}

/// What [`Simulation::step`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepStatus {
    /// One internal step; the stop time is still ahead.
    Stepped,
    /// The step was cut at a state event: switching function `index`
    /// changed sign, located to within [`EVENT_TOLERANCE`]. Events are seen
    /// when a step's end state has crossed; a fixed-step RK4 step that
    /// straddles a jump and lands on the same side does not see it.
    Event {
        /// Which switching function.
        index: usize,
    },
    /// The step ended exactly at the stop time.
    ReachedStop,
}

/// State events are located to this precision in time (s).
pub const EVENT_TOLERANCE: f64 = 1e-9;

/// More events than this, each closer than [`EVENT_TOLERANCE`] to the one
/// before, is chattering: the run stops with an error instead of crawling.
const MAX_CLOSE_EVENTS: u32 = 100;

/// Most samples a controller or a sampled signal may take in one run.
const MAX_SAMPLES: f64 = 1e9;

/// A plant, an integrator and the current time and state.
#[derive(Debug)]
pub struct Simulation {
    plant: Plant,
    integrator: Integrator,
    t: f64,
    x: Vec<f64>,
    stop: f64,
    dense: Dense,
    /// Switching function values at the current time.
    g: Vec<f64>,
    /// Work buffers reused between steps.
    g_end: Vec<f64>,
    /// The integrator that re-integrates trial steps of the event search
    /// (kept to reuse its buffers).
    scratch: Option<Integrator>,
    scratch_dense: Dense,
    /// `g` already holds the values at the end of the last step.
    g_current: bool,
    events: u64,
    close_events: u32,
    last_event: f64,
    /// For each of the model's sampled signals, the index `k` of its next
    /// sample (at `k·period`, from t = 0).
    next_k: Vec<u64>,
}

impl Simulation {
    /// Start at `t0` from the states `x0` (in [`Plant::state_names`] order).
    pub fn new(plant: Plant, method: Method, t0: f64, x0: &[f64]) -> Result<Simulation, SimError> {
        method.check()?;
        if x0.len() != plant.state_count() {
            return Err(SimError::Length {
                what: "initial values",
                given: x0.len(),
                expected: plant.state_count(),
                names: format!(" states ({})", plant.state_names().join(", ")),
            });
        }
        if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
            return Err(SimError::InitialNotFinite {
                state: plant.state_names()[i].clone(),
                value: x0[i],
            });
        }
        let n = plant.state_count();
        let mut plant = plant;
        let mut g = vec![0.0; plant.switching_count()];
        plant.switching(t0, x0, &mut g);
        // The first sample of each sampled signal at or after the start.
        let next_k = (0..plant.sampled_count())
            .map(|j| (t0 / plant.sampled_signal(j).1 - 1e-9).ceil().max(0.0) as u64)
            .collect();
        Ok(Simulation {
            next_k,
            g,
            g_end: Vec::new(),
            scratch: None,
            scratch_dense: Dense::default(),
            g_current: false,
            events: 0,
            close_events: 0,
            last_event: f64::NEG_INFINITY,
            plant,
            integrator: Integrator::new(method, n),
            t: t0,
            x: x0.to_vec(),
            stop: f64::INFINITY,
            dense: Dense {
                t0,
                h: 0.0,
                data: vec![x0.to_vec()],
                dopri: false,
            },
        })
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Current states.
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The plant, mutably (to read outputs).
    pub fn plant_mut(&mut self) -> &mut Plant {
        &mut self.plant
    }

    /// Solver counters.
    pub fn stats(&self) -> Stats {
        self.integrator.stats
    }

    /// State events met so far.
    pub fn events(&self) -> u64 {
        self.events
    }

    /// No step will go past `t`; the step that reaches it ends on it exactly.
    pub fn set_stop_time(&mut self, t: f64) -> Result<(), SimError> {
        if t.is_nan() || t < self.t {
            return Err(SimError::StopBeforeNow {
                stop: t,
                now: self.t,
            });
        }
        self.stop = t;
        Ok(())
    }

    /// Change the held inputs (a discontinuity: the integrator restarts).
    pub fn set_inputs(&mut self, u: &[f64]) -> Result<(), SimError> {
        if u != self.plant.inputs() {
            self.plant.set_inputs(u)?;
            self.integrator.restart();
            self.plant.switching(self.t, &self.x, &mut self.g);
        }
        Ok(())
    }

    /// Replace the states (after an event, say).
    pub fn set_state(&mut self, x: &[f64]) -> Result<(), SimError> {
        if x.len() != self.x.len() {
            return Err(SimError::Length {
                what: "state values",
                given: x.len(),
                expected: self.x.len(),
                names: format!(" states ({})", self.plant.state_names().join(", ")),
            });
        }
        self.x.copy_from_slice(x);
        self.integrator.restart();
        self.plant.switching(self.t, &self.x, &mut self.g);
        Ok(())
    }

    /// Take the samples of the model's sampled signals due now, in
    /// declaration order; a held value that changes is a discontinuity,
    /// as new inputs are.
    fn take_samples(&mut self) -> Result<(), SimError> {
        let mut changed = false;
        let now = self.t + 1e-12 * self.t.abs().max(1.0);
        for j in 0..self.next_k.len() {
            if self.sample_time(j) <= now {
                let before = self.plant.held(j);
                changed |= self.plant.sample(j, self.t, &self.x)? != before;
                self.next_k[j] += 1;
            }
        }
        if changed {
            self.integrator.restart();
            self.plant.switching(self.t, &self.x, &mut self.g);
        }
        Ok(())
    }

    /// When sampled signal `j` is next taken.
    fn sample_time(&self, j: usize) -> f64 {
        self.next_k[j] as f64 * self.plant.sampled_signal(j).1
    }

    /// The next instant at which a sampled signal is taken.
    fn next_sample(&self) -> f64 {
        (0..self.next_k.len())
            .map(|j| self.sample_time(j))
            .fold(f64::INFINITY, f64::min)
    }

    /// Take one internal step toward the stop time. The model's sampled
    /// signals are taken where they are due: a step first takes the
    /// samples due at its start, and no step crosses a sample instant (one
    /// that ends on it leaves the sample to the next step, so outputs
    /// read in between still show the values held before it).
    pub fn step(&mut self) -> Result<StepStatus, SimError> {
        self.take_samples()?;
        if self.t >= self.stop {
            return Ok(StepStatus::ReachedStop);
        }
        if !self.stop.is_finite() && !matches!(self.integrator.method, Method::Rk4 { .. }) {
            return Err(SimError::NoStopTime {
                method: self.integrator.method.name(),
            });
        }
        let t0 = self.t;
        let sample = self.next_sample();
        let end = self.stop.min(sample);
        let t_new =
            self.integrator
                .step(&mut self.plant, self.t, &mut self.x, end, &mut self.dense)?;
        // Land exactly on the stop time (or the sample instant) despite
        // rounding.
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(1.0);
        let reached = close(self.stop, t_new);
        let at_sample = sample.is_finite() && close(sample, t_new);
        let t_new = if reached {
            self.stop
        } else if at_sample {
            sample
        } else {
            t_new
        };
        // Every method leaves the step's start state as the first vector
        // of its dense output: borrow it (a swap, not a copy) for the
        // event search.
        let x0 = match self.dense.data.first_mut() {
            Some(d) => std::mem::take(d),
            None => self.x.clone(),
        };
        let found = self.locate_event(t0, &x0, t_new);
        if let Some(d) = self.dense.data.first_mut() {
            *d = x0;
        }
        if let Some((index, te, xe)) = found? {
            self.x = xe;
            self.t = te;
            self.integrator.restart();
            self.plant.switching(self.t, &self.x, &mut self.g);
            self.events += 1;
            if te - self.last_event < EVENT_TOLERANCE {
                self.close_events += 1;
                if self.close_events > MAX_CLOSE_EVENTS {
                    return Err(SimError::Chattering {
                        t: te,
                        function: self.plant.switching_name(index).to_string(),
                    });
                }
            } else {
                self.close_events = 0;
            }
            self.last_event = te;
            if (self.stop - te).abs() <= 1e-12 * self.stop.abs().max(1.0) {
                return Ok(StepStatus::ReachedStop);
            }
            return Ok(StepStatus::Event { index });
        }
        self.t = t_new;
        if !std::mem::take(&mut self.g_current) {
            self.plant.switching(self.t, &self.x, &mut self.g);
        }
        Ok(if reached {
            StepStatus::ReachedStop
        } else {
            StepStatus::Stepped
        })
    }

    /// The earliest sign change of a switching function inside the step
    /// from `(t0, x0)` to `t_new` (whose end state is in `self.x`): the
    /// function, the time just after the crossing, and the states there.
    ///
    /// The search re-integrates from the step's start to each trial time:
    /// the dense output of a step that straddles a discontinuity mixes both
    /// sides and cannot be trusted, while every trial before the crossing
    /// integrates smooth ground.
    fn locate_event(
        &mut self,
        t0: f64,
        x0: &[f64],
        t_new: f64,
    ) -> Result<Option<(usize, f64, Vec<f64>)>, SimError> {
        let m = self.g.len();
        if m == 0 {
            return Ok(None);
        }
        let mut g1 = std::mem::take(&mut self.g_end);
        g1.resize(m, 0.0);
        self.plant.switching(t_new, &self.x, &mut g1);
        let any =
            (0..m).any(|k| (self.g[k] < 0.0 && g1[k] >= 0.0) || (self.g[k] > 0.0 && g1[k] <= 0.0));
        if !any {
            // The usual case: no crossing; the end values become the start's.
            std::mem::swap(&mut self.g, &mut g1);
            self.g_end = g1;
            self.g_current = true;
            return Ok(None);
        }
        let crossed = |a: f64, b: f64| (a < 0.0 && b >= 0.0) || (a > 0.0 && b <= 0.0);
        if !(0..m).any(|k| crossed(self.g[k], g1[k])) {
            return Ok(None);
        }
        let g0 = self.g.clone();
        let (mut lo, mut hi) = (t0, t_new);
        let mut x_lo = x0.to_vec();
        let mut x_hi: Option<Vec<f64>> = None;
        // The bracket [lo, hi] holds the first crossing: nothing has
        // crossed at lo, something has at hi. Trials come from the secant
        // through the switching values at both ends (the earliest crossing
        // among the functions that changed sign), with the Illinois
        // weighting when one end is kept twice running; they stay a
        // quarter of the tolerance inside the bracket, so that once the
        // estimate has converged the next trial lands across the crossing
        // and closes the bracket; and when two trials have not halved it,
        // the next one bisects. A few trials instead of bisection's thirty.
        let mut g_lo = g0.clone();
        let mut g_hi = g1;
        let mut g = vec![0.0; m];
        let (mut w_lo, mut w_hi) = (1.0f64, 1.0f64);
        let mut kept: [Option<bool>; 2] = [None, None];
        let mut widths = [f64::INFINITY; 2];
        let nudge = 0.25 * EVENT_TOLERANCE;
        while hi - lo > 0.5 * EVENT_TOLERANCE {
            let width = hi - lo;
            let mut frac = 1.0f64;
            for k in 0..m {
                if crossed(g0[k], g_hi[k]) {
                    let (a, b) = (w_lo * g_lo[k], w_hi * g_hi[k]);
                    frac = frac.min(a / (a - b));
                }
            }
            let mut mid = if width > 0.5 * widths[1] || !frac.is_finite() {
                0.5 * (lo + hi)
            } else {
                (lo + frac * width).clamp(lo + nudge, hi - nudge)
            };
            if mid <= lo || mid >= hi {
                mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
            }
            widths = [width, widths[0]];
            let x = self.integrate_from(t0, x0, mid)?;
            self.plant.switching(mid, &x, &mut g);
            let hit = (0..m).any(|k| crossed(g0[k], g[k]));
            if hit {
                hi = mid;
                x_hi = Some(x);
                std::mem::swap(&mut g_hi, &mut g);
            } else {
                lo = mid;
                x_lo = x;
                std::mem::swap(&mut g_lo, &mut g);
            }
            // Illinois: an end kept twice running counts half as much.
            kept = [Some(hit), kept[0]];
            match kept {
                [Some(true), Some(true)] => w_lo *= 0.5,
                [Some(false), Some(false)] => w_hi *= 0.5,
                _ => (w_lo, w_hi) = (1.0, 1.0),
            }
        }
        // The state just after the crossing. When the crossing is at the
        // step's end (within the tolerance: an event on a time the steps
        // land on, as `if(t < 1, …)` under RK4), the step's end state
        // carries its last stage's view of the far side (h/6 of the jump
        // for RK4): then it comes from the bracket's early end, which never
        // sampled the other side, across the sliver (at most half the
        // tolerance) by one Euler step.
        let x_hi = match x_hi {
            Some(x) => x,
            None => {
                let mut f = vec![0.0; x_lo.len()];
                self.plant.rates(lo, &x_lo, &mut f)?;
                x_lo.iter()
                    .zip(&f)
                    .map(|(x, f)| x + (hi - lo) * f)
                    .collect()
            }
        };
        self.plant.switching(hi, &x_hi, &mut g);
        let index = (0..m).find(|&k| crossed(g0[k], g[k])).unwrap_or(0);
        Ok(Some((index, hi, x_hi)))
    }

    /// Integrate from `(t0, x0)` to `t1` with a fresh copy of the
    /// integrator, leaving the simulation's own state untouched.
    fn integrate_from(&mut self, t0: f64, x0: &[f64], t1: f64) -> Result<Vec<f64>, SimError> {
        let mut integrator = match self.scratch.take() {
            Some(mut s) => {
                s.restart_as(&self.integrator);
                s
            }
            None => {
                let mut s = self.integrator.clone();
                s.restart();
                s
            }
        };
        let mut dense = std::mem::take(&mut self.scratch_dense);
        let (mut t, mut x) = (t0, x0.to_vec());
        let mut result = Ok(());
        while t1 - t > 1e-15 * t1.abs().max(1.0) {
            match integrator.step(&mut self.plant, t, &mut x, t1, &mut dense) {
                Ok(tn) => t = tn,
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        self.scratch = Some(integrator);
        self.scratch_dense = dense;
        result.map(|()| x)
    }

    /// The states at a time inside the last step.
    pub fn interpolate(&self, t: f64) -> Result<Vec<f64>, SimError> {
        let mut out = vec![0.0; self.x.len()];
        self.interpolate_into(t, &mut out)?;
        Ok(out)
    }

    /// [`Simulation::interpolate`] into a buffer of one value per state.
    fn interpolate_into(&self, t: f64, out: &mut [f64]) -> Result<(), SimError> {
        let (a, b) = (self.dense.t0, self.dense.t0 + self.dense.h);
        let tol = 1e-9 * b.abs().max(1.0);
        if t < a - tol || t > b + tol {
            return Err(SimError::OutsideStep {
                t,
                start: a,
                end: b,
            });
        }
        self.dense.interpolate(t, out);
        Ok(())
    }

    /// Run to `t_end`, recording the states and the plant's outputs every
    /// `dt_out` seconds, with `controllers` sampled at their periods
    /// (each runs first at the start time). The model's sampled signals
    /// (`sample(value, period)`) are taken at the multiples of their
    /// periods, before the controllers due at the same instant; a row
    /// recorded at a sample instant shows the values just taken.
    pub fn run(
        &mut self,
        t_end: f64,
        dt_out: f64,
        controllers: &mut [&mut dyn Controller],
    ) -> Result<Trace, SimError> {
        let columns =
            1 + self.x.len() + self.plant.output_names().len() + self.plant.input_names().len();
        crate::limits::check_run(self.t, t_end, dt_out, columns, &self.integrator.method)?;
        for c in controllers.iter() {
            if c.period().is_nan() || c.period() <= 0.0 || !c.period().is_finite() {
                return Err(SimError::ControllerPeriod { period: c.period() });
            }
        }
        // A period far below the run's length would never finish: refused
        // with the count it asks for.
        let span = t_end - self.t;
        let samples = |p: f64| span / p;
        for c in controllers.iter() {
            if samples(c.period()) > MAX_SAMPLES {
                return Err(SimError::ControllerTooFrequent {
                    period: c.period(),
                    count: samples(c.period()),
                    span,
                    max: MAX_SAMPLES,
                });
            }
        }
        for j in 0..self.plant.sampled_count() {
            let (name, p, _) = self.plant.sampled_signal(j);
            if samples(p) > MAX_SAMPLES {
                return Err(SimError::SignalTooFrequent {
                    signal: name.to_string(),
                    period: p,
                    count: samples(p),
                    span,
                    max: MAX_SAMPLES,
                });
            }
        }
        let t0 = self.t;
        let mut names: Vec<String> = self.plant.state_names().to_vec();
        names.extend(self.plant.output_names().iter().cloned());
        names.extend(self.plant.input_names().iter().cloned());
        let mut trace = Trace::new(names);
        let n_out = self.plant.output_names().len();
        let mut y = vec![0.0; n_out];
        let mut u = self.plant.inputs().to_vec();
        let mut x_out = vec![0.0; self.x.len()];
        // Sample counters, not accumulated sums, so sample times do not drift.
        let mut samples: Vec<u64> = vec![0; controllers.len()];
        // The output group each controller reads, if it reads one.
        let groups: Vec<Option<usize>> = controllers
            .iter()
            .map(|c| c.reads().and_then(|r| self.plant.output_group_covering(r)))
            .collect();
        let mut out_k: u64 = 0;
        let next_out = |k: u64| t0 + k as f64 * dt_out;
        loop {
            // The model's sampled signals due now come first.
            self.take_samples()?;
            // Controllers due now, in the order given. Each one's commands
            // take effect before the next reads the plant: a sensor sees
            // what the controller before it has just commanded.
            for ((c, k), group) in controllers.iter_mut().zip(samples.iter_mut()).zip(&groups) {
                let ts = t0 + *k as f64 * c.period();
                if ts <= self.t + 1e-12 * self.t.abs().max(1.0) {
                    match *group {
                        Some(g) => self.plant.outputs_group(g, self.t, &self.x, &mut y)?,
                        None => self.plant.outputs(self.t, &self.x, &mut y)?,
                    }
                    c.update(self.t, &y, &mut u);
                    self.set_inputs(&u)?;
                    *k += 1;
                }
            }
            // Record due outputs at the current time.
            while next_out(out_k) <= self.t + 1e-12 * self.t.abs().max(1.0)
                && next_out(out_k) <= t_end + 1e-12
            {
                if (next_out(out_k) - self.t).abs() <= 1e-12 * self.t.abs().max(1.0) {
                    x_out.copy_from_slice(&self.x);
                } else {
                    self.interpolate_into(next_out(out_k), &mut x_out)?;
                };
                self.plant.outputs(next_out(out_k), &x_out, &mut y)?;
                trace.push(next_out(out_k), &x_out, &y, self.plant.inputs());
                out_k += 1;
            }
            if self.t >= t_end {
                // The end time is always recorded, on the grid or not.
                if trace
                    .time
                    .last()
                    .is_none_or(|&last| last < t_end - 1e-12 * t_end.abs().max(1.0))
                {
                    self.plant.outputs(self.t, &self.x, &mut y)?;
                    trace.push(self.t, &self.x, &y, self.plant.inputs());
                }
                break;
            }
            // Next stop: the earliest of the next sample, output and end.
            let mut stop = t_end;
            for (c, k) in controllers.iter().zip(&samples) {
                stop = stop.min(t0 + *k as f64 * c.period());
            }
            stop = stop.min(self.next_sample());
            self.set_stop_time(stop.max(self.t))?;
            loop {
                let before = self.t;
                let events = self.events;
                let status = self.step()?;
                let last = status == StepStatus::ReachedStop;
                // Outputs inside this step and at its end (but at the stop,
                // where samples and controllers due come first: the outer
                // loop records those). Any number per step: dense output
                // serves any grid.
                let tol = 1e-12 * self.t.abs().max(1.0);
                let mut from: Option<(f64, Vec<f64>)> = None;
                loop {
                    let t_o = next_out(out_k);
                    let due = if last {
                        t_o < self.t - tol
                    } else {
                        t_o <= self.t + tol
                    };
                    if !due || t_o > t_end + tol {
                        break;
                    }
                    if (t_o - self.t).abs() <= tol {
                        x_out.copy_from_slice(&self.x);
                    } else if self.events != events {
                        // The step straddled an event: its interpolant mixes
                        // both sides. Integrate from the step's start (or
                        // the output before) over smooth ground instead.
                        let (ta, xa) = match from.take() {
                            Some(f) => f,
                            None => (before, self.dense.data.first().cloned().unwrap_or_default()),
                        };
                        let xb = self.integrate_from(ta, &xa, t_o)?;
                        x_out.copy_from_slice(&xb);
                        from = Some((t_o, xb));
                    } else {
                        self.interpolate_into(t_o, &mut x_out)?;
                    }
                    self.plant.outputs(t_o, &x_out, &mut y)?;
                    trace.push(t_o, &x_out, &y, self.plant.inputs());
                    out_k += 1;
                }
                if last {
                    break;
                }
            }
        }
        Ok(trace)
    }
}
