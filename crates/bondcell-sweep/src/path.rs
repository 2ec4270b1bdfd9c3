//! How a vehicle or cell run is integrated and evaluated: the fastest path
//! that meets the accuracy budget unless the job names a solver or a
//! backend. The command line's `--solver`, `--step`, `--backend` and
//! `--check-accuracy` are a [`PathChoice`]; the jobs of a sweep or of the
//! Python package carry one too, so that a run gives the same bits from
//! every door.
//!
//! The runs are driven by sampled controllers that hold the inputs between
//! their samples, so the right-hand sides are smooth between two samples
//! except at the model's own state events, which the simulator locates
//! whatever the method. Fixed-step RK4 at the fastest control period then
//! lands on every sample and is accurate when the fastest mode of the
//! equations is slow against that period: `|λ|·h ≤ `[`MAX_MODE_STEP`].
//! When it is not, the period is divided until it is; a stiff model (one
//! the simulator's own test calls stiff) is left to Dormand-Prince at
//! 10⁻⁹, with steps no longer than the period.
//! Native code is used when the C compiler runs, else the JIT (Cranelift),
//! else the interpreter: the same bits from all three.

use bondcell_sim::{Backend, Evaluator, Method, Plant, Trace};
use serde_json::{json, Value};

use crate::error::JobError;

/// Largest `|λ|·h` of the fastest mode for which RK4 is chosen: RK4's
/// relative error per step on that mode is `(λh)⁵/120`, 2.6·10⁻⁶ here, and
/// its stability bound is 2.78.
pub const MAX_MODE_STEP: f64 = 0.2;

/// Tolerance of the adaptive solvers when they are chosen or asked for.
pub const ADAPTIVE_TOLERANCE: f64 = 1e-9;

/// The integrator a run asks for.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Integrator {
    /// The fastest that meets the budget (see the module's notes).
    #[default]
    Auto,
    /// Classic RK4 with a fixed step (`None`: the fastest controller's
    /// period).
    Rk4 {
        /// The step (s).
        step: Option<f64>,
    },
    /// Dormand-Prince 5(4), rtol = atol = 10⁻⁹, steps ≤ the period.
    Dopri5,
    /// The stiff solver at the same tolerances.
    Stiff,
}

/// How the equations are evaluated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Evaluation {
    /// Native C when the C compiler runs, else the JIT, else the
    /// interpreter.
    #[default]
    Auto,
    /// Native C (the JIT, then the interpreter, with the same bits, when
    /// it cannot be built).
    Native,
    /// The JIT (Cranelift), without a C compiler (the interpreter, with
    /// the same bits, when it cannot be built).
    Jit,
    /// The tape interpreter.
    Interpreter,
}

impl Evaluation {
    /// The names a sweep spec, the Python package and `--backend` take.
    pub const NAMES: [&'static str; 4] = ["auto", "native", "jit", "interpreter"];

    /// The evaluation of one of [`Evaluation::NAMES`].
    pub fn from_name(name: &str) -> Option<Evaluation> {
        match name {
            "auto" => Some(Evaluation::Auto),
            "native" => Some(Evaluation::Native),
            "jit" => Some(Evaluation::Jit),
            "interpreter" => Some(Evaluation::Interpreter),
            _ => None,
        }
    }
}

/// What a job or a command asks of the path of its runs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PathChoice {
    /// The integrator.
    pub integrator: Integrator,
    /// The evaluation backend.
    pub evaluation: Evaluation,
    /// Run a second time with half the step (a hundredth of the tolerance
    /// for the adaptive solvers) and report the difference as the
    /// estimated error.
    pub check_accuracy: bool,
}

/// A resolved path: how the run evaluates and integrates.
#[derive(Clone, Debug, PartialEq)]
pub struct RunPath {
    /// The integrator.
    pub method: Method,
    /// Why this integrator, in words.
    pub why: String,
}

impl PathChoice {
    /// The backend to compile for.
    pub fn backend(&self) -> Backend {
        match self.evaluation {
            Evaluation::Interpreter => Backend::Interpreter,
            Evaluation::Jit => Backend::Jit,
            Evaluation::Auto | Evaluation::Native => Backend::Native(Default::default()),
        }
    }

    /// Refuse an RK4 step that is no step.
    pub fn validate(&self) -> Result<(), JobError> {
        match self.integrator {
            Integrator::Rk4 { step: Some(h) } if !(h.is_finite() && h > 0.0) => {
                Err(JobError::setting(format!(
                    "--step must be a positive number of seconds, not {h}"
                )))
            }
            _ => Ok(()),
        }
    }

    /// The integrator for a run whose fastest controller samples every
    /// `period` s, of `plant` from `x0` over `span` s.
    pub fn resolve(&self, plant: &mut Plant, x0: &[f64], period: f64, span: f64) -> RunPath {
        let asked = |method| RunPath {
            method,
            why: "asked for".into(),
        };
        match self.integrator {
            Integrator::Rk4 { step } => asked(Method::Rk4 {
                h: step.unwrap_or(period),
            }),
            Integrator::Dopri5 => asked(dopri5(period)),
            Integrator::Stiff => asked(Method::Stiff {
                rtol: ADAPTIVE_TOLERANCE,
                atol: ADAPTIVE_TOLERANCE,
                h_max: period,
            }),
            Integrator::Auto => auto_method(plant, x0, period, span),
        }
    }
}

impl RunPath {
    /// The path to take after a run on this one failed with `error`:
    /// Dormand-Prince when this is RK4 chosen by [`Integrator::Auto`], `None`
    /// otherwise (a path asked for by name is not changed). The choice
    /// reads the modes at the start only; a mode that appears later (a
    /// held brake's friction fade, ~10⁴ 1/s on a light cell rotor) can
    /// put RK4 outside its stability bound at the control step.
    pub fn fallback(&self, choice: &PathChoice, period: f64, error: &JobError) -> Option<RunPath> {
        match (choice.integrator, self.method) {
            (Integrator::Auto, Method::Rk4 { h }) => {
                // The cause without the dump of every state.
                let text = error.to_string();
                let cause = text.split("; states:").next().unwrap_or(&text);
                Some(RunPath {
                    method: dopri5(period),
                    why: format!("RK4 at h = {h} s failed ({cause}); adaptive steps"),
                })
            }
            _ => None,
        }
    }
}

/// Dormand-Prince at [`ADAPTIVE_TOLERANCE`], steps no longer than `period`.
fn dopri5(period: f64) -> Method {
    Method::Dopri5 {
        rtol: ADAPTIVE_TOLERANCE,
        atol: ADAPTIVE_TOLERANCE,
        h_max: period,
    }
}

/// [`Integrator::Auto`]: see the module's notes.
fn auto_method(plant: &mut Plant, x0: &[f64], period: f64, span: f64) -> RunPath {
    let tol = ADAPTIVE_TOLERANCE;
    let adaptive = |why: String| RunPath {
        method: dopri5(period),
        why,
    };
    let Ok((method, fastest, _)) = bondcell_sim::choose_method(plant, 0.0, x0, span, tol, tol)
    else {
        return adaptive("the modes could not be computed at the start".into());
    };
    // A stiff model is left to Dormand-Prince, the commands' accurate
    // default before this choice (the stiff solver is asked for by name:
    // its Newton matrix can be singular where a power-split's gear set
    // locks, vehicles/prius_2004.toml on UDDS).
    if let Method::Stiff { .. } = method {
        return adaptive(format!(
            "stiff (fastest mode {fastest:.3e} 1/s): adaptive steps"
        ));
    }
    if !(period.is_finite() && period > 0.0) {
        return adaptive("no controller period to step at".into());
    }
    // The least division of the period that puts the fastest mode inside
    // the budget (a very fast non-stiff mode would need too many).
    let divisions = (fastest * period / MAX_MODE_STEP).ceil().max(1.0);
    if divisions > 1e3 {
        return adaptive(format!(
            "fastest mode {fastest:.3e} 1/s needs more than 1000 RK4 steps per sample"
        ));
    }
    let h = period / divisions;
    RunPath {
        method: Method::Rk4 { h },
        why: format!(
            "fixed step at the control samples: fastest mode {fastest:.3e} 1/s, |λ|·h = {:.3} ≤ {MAX_MODE_STEP}",
            fastest * h
        ),
    }
}

/// The method with half the step, or the tolerances a hundred times
/// tighter: the reference of [`PathChoice::check_accuracy`].
pub fn refined(m: &Method) -> Method {
    match *m {
        Method::Rk4 { h } => Method::Rk4 { h: h / 2.0 },
        Method::Dopri5 { rtol, atol, h_max } => Method::Dopri5 {
            rtol: rtol / 100.0,
            atol: atol / 100.0,
            h_max,
        },
        Method::Stiff { rtol, atol, h_max } => Method::Stiff {
            rtol: rtol / 100.0,
            atol: atol / 100.0,
            h_max,
        },
    }
}

/// What [`refined`] runs, in words.
pub fn reference_text(m: &Method) -> &'static str {
    match m {
        Method::Rk4 { .. } => "the same run with half the step",
        _ => "the same run with a hundredth of the tolerance",
    }
}

/// The error of a run estimated from the difference `d` to its
/// [`refined`] run: RK4's error is 16/15 of the difference to a run of
/// half the step (order 4); an adaptive run's is the difference.
pub fn estimated_error(m: &Method, d: f64) -> f64 {
    match m {
        Method::Rk4 { .. } => d * 16.0 / 15.0,
        _ => d,
    }
}

/// `"native"` (C), `"jit"` or `"interpreter"`: the `--backend` value
/// that names what ran.
pub fn backend_name(evaluator: Evaluator) -> &'static str {
    match evaluator {
        Evaluator::NativeC => "native",
        Evaluator::Jit => "jit",
        Evaluator::Interpreter => "interpreter",
    }
}

/// The path that ran as JSON (solver, step or tolerance, backend, why),
/// with its estimated error when measured; `evaluator` what evaluated
/// the plant's equations.
pub fn path_json(p: &RunPath, evaluator: Evaluator, error_kmh: Option<f64>) -> Value {
    let backend = backend_name(evaluator);
    let mut v = match p.method {
        Method::Rk4 { h } => json!({"solver": "rk4", "step_s": h, "backend": backend}),
        Method::Dopri5 { rtol, h_max, .. } | Method::Stiff { rtol, h_max, .. } => {
            json!({"solver": p.method.name(), "tolerance": rtol, "max_step_s": h_max, "backend": backend})
        }
    };
    if let Value::Object(m) = &mut v {
        m.insert("why".into(), json!(p.why));
        if let Some(e) = error_kmh {
            let e = if e.is_finite() { json!(e) } else { Value::Null };
            m.insert(
                "estimated_error".into(),
                json!({"max_speed_kmh": e, "against": reference_text(&p.method)}),
            );
        }
    }
    v
}

/// One line: "rk4, h = 0.001 s, native".
pub fn path_text(m: &Method, evaluator: Evaluator) -> String {
    let backend = backend_name(evaluator);
    match *m {
        Method::Rk4 { h } => format!("rk4, h = {h} s, {backend}"),
        Method::Dopri5 { rtol, .. } | Method::Stiff { rtol, .. } => {
            format!("{}, tolerance {rtol:e}, {backend}", m.name())
        }
    }
}

/// Largest |Δv| (km/h) between two traces' `v_vehicle` at their common
/// output times (NaN when either lacks it).
pub fn max_speed_difference(a: &Trace, b: &Trace) -> f64 {
    match (a.column("v_vehicle"), b.column("v_vehicle")) {
        (Some(x), Some(y)) if x.len() == y.len() && !x.is_empty() => x
            .iter()
            .zip(&y)
            .map(|(p, q)| ((p - q) * 3.6).abs())
            .fold(0.0, f64::max),
        _ => f64::NAN,
    }
}
