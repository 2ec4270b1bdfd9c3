//! Why a simulation stopped.

/// A simulation failure, with where and when it happened.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A rate or state became NaN or infinite.
    #[error("at t = {t} s, {what} is not finite ({value}); the first non-finite quantity is {origin}; states: {states}")]
    NonFinite {
        /// Time.
        t: f64,
        /// Which quantity (`d(I1.p)/dt`).
        what: String,
        /// Its value.
        value: f64,
        /// The first bond variable, in evaluation order, that is not finite,
        /// and the element that sets it.
        origin: String,
        /// The states at that time, `name = value`.
        states: String,
    },
    /// The adaptive step size fell below its floor.
    #[error("step size collapsed to {h:e} s at t = {t} s (the model may be discontinuous or unstable here)")]
    StepSizeCollapse {
        /// Time.
        t: f64,
        /// The step size.
        h: f64,
    },
    /// Newton's method failed on a nonlinear algebraic loop.
    #[error("at t = {t} s, Newton's method did not converge for {unknowns}")]
    Newton {
        /// Time.
        t: f64,
        /// The loop's unknowns.
        unknowns: String,
    },
    /// A name that the model does not have.
    #[error("the model has no {what} named `{name}`{hint}")]
    UnknownName {
        /// Parameter, output, input.
        what: &'static str,
        /// The name.
        name: String,
        /// Suggestions.
        hint: String,
    },
    /// An integral carried as a state ([`PlantBuilder::integrate`](crate::PlantBuilder::integrate))
    /// named like something the model has.
    #[error("the integral `{name}` takes a name the model already uses")]
    NameTaken {
        /// The integral's name.
        name: String,
    },
    /// A sampled signal whose period is not a positive number of seconds.
    #[error("signal `{signal}` is sampled every {period} s: the period must be a positive number of seconds")]
    SamplePeriod {
        /// The sampled signal.
        signal: String,
        /// Its period at the compiled parameters (s).
        period: f64,
    },
    /// A vector of values of the wrong length.
    #[error("{given} {what} given, the model has {expected}{names}")]
    Length {
        /// What the values are (`input values`).
        what: &'static str,
        /// How many were given.
        given: usize,
        /// How many the model has.
        expected: usize,
        /// The values' kind and names, ` inputs (a, b)`.
        names: String,
    },
    /// A fixed step that is not a positive number of seconds.
    #[error("{method}: the step must be a positive number of seconds, not {h}")]
    StepNotPositive {
        /// The method (`rk4`).
        method: &'static str,
        /// The step given (s).
        h: f64,
    },
    /// Tolerances of an adaptive method that are not positive numbers.
    #[error("{method}: tolerances must be positive numbers, not rtol = {rtol}, atol = {atol}")]
    ToleranceNotPositive {
        /// The method (`dopri5`, `stiff`).
        method: &'static str,
        /// Relative tolerance given.
        rtol: f64,
        /// Absolute tolerance given.
        atol: f64,
    },
    /// A largest step of an adaptive method that is not positive.
    #[error("{method}: the largest step must be positive, not {h_max} s")]
    LargestStepNotPositive {
        /// The method (`dopri5`, `stiff`).
        method: &'static str,
        /// The largest step given (s).
        h_max: f64,
    },
    /// A start value of a state that is NaN or infinite.
    #[error("initial value of {state} is not finite ({value})")]
    InitialNotFinite {
        /// The state's name.
        state: String,
        /// The value given.
        value: f64,
    },
    /// A stop time before the simulation's current time.
    #[error("stop time {stop} s is before the current time {now} s")]
    StopBeforeNow {
        /// The stop time asked for (s).
        stop: f64,
        /// The simulation's time (s).
        now: f64,
    },
    /// An adaptive solver stepped by hand without a stop time.
    #[error("{method}: set a stop time before stepping an adaptive solver")]
    NoStopTime {
        /// The method (`dopri5`, `stiff`).
        method: &'static str,
    },
    /// Interpolation asked for outside the last step.
    #[error("t = {t} s is outside the last step [{start}, {end}] s")]
    OutsideStep {
        /// The time asked for (s).
        t: f64,
        /// The step's start (s).
        start: f64,
        /// The step's end (s).
        end: f64,
    },
    /// A controller whose period is not a positive number of seconds.
    #[error("a controller's period must be a positive number of seconds, not {period}")]
    ControllerPeriod {
        /// The controller's period (s).
        period: f64,
    },
    /// A controller sampled so often that the run would never finish.
    #[error("a controller sampled every {period} s would run {count:.1e} times over {span} s (at most {max:.0e})")]
    ControllerTooFrequent {
        /// The controller's period (s).
        period: f64,
        /// How many samples the run would take.
        count: f64,
        /// The run's length (s).
        span: f64,
        /// The most samples a run takes.
        max: f64,
    },
    /// A sampled signal taken so often that the run would never finish.
    #[error("signal `{signal}` sampled every {period} s would be taken {count:.1e} times over {span} s (at most {max:.0e})")]
    SignalTooFrequent {
        /// The sampled signal.
        signal: String,
        /// Its period (s).
        period: f64,
        /// How many samples the run would take.
        count: f64,
        /// The run's length (s).
        span: f64,
        /// The most samples a run takes.
        max: f64,
    },
    /// A channel of a linearisation that does not exist.
    #[error("frequency response: input {input} of {inputs} or output {output} of {outputs} does not exist")]
    NoChannel {
        /// The input asked for (from 0).
        input: usize,
        /// How many inputs the linearisation has.
        inputs: usize,
        /// The output asked for (from 0).
        output: usize,
        /// How many outputs the linearisation has.
        outputs: usize,
    },
    /// A period map of a model without sampled signals.
    #[error("the model has no sampled signal: there is no sampling period to map over")]
    NoSampledSignal,
    /// A period map of signals sampled at different periods.
    #[error("signal `{signal}` is sampled every {period} s, `{first}` every {first_period} s: the period map needs one period")]
    PeriodsDiffer {
        /// The first sampled signal.
        first: String,
        /// Its period (s).
        first_period: f64,
        /// A signal with another period.
        signal: String,
        /// Its period (s).
        period: f64,
    },
    /// The QR iteration for the eigenvalues of a matrix did not converge.
    #[error("the eigenvalues of the {what} did not converge")]
    Eigenvalues {
        /// Whose eigenvalues (`period map`).
        what: &'static str,
    },
    /// A stiff step's linear system is singular.
    #[error("at t = {t} s, the Newton matrix of the stiff solver is singular")]
    Singular {
        /// Time.
        t: f64,
    },
    /// A switching function keeps changing sign at the same instant.
    #[error("at t = {t} s the model chatters: `{function}` changes sign again and again (a discontinuity with no stable side, e.g. friction at standstill written as sign(v); model the stuck state)")]
    Chattering {
        /// Time.
        t: f64,
        /// The switching function.
        function: String,
    },
    /// A run that cannot finish, refused before it starts.
    #[error("{0}")]
    Limit(#[from] crate::limits::RunLimit),
    /// Writing results failed.
    #[error("cannot write `{path}`: {reason}")]
    Io {
        /// The file.
        path: String,
        /// The reason.
        reason: String,
    },
}
