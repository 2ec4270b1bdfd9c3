//! The continuous plant: state equations compiled to tapes, parameters
//! folded in, inputs held between controller samples.

use std::sync::Arc;

use bondcell_equations::EquationSystem;
use bondcell_expr::{ExprId, ExprPool, FastMap, Symbol};

use crate::error::SimError;
use crate::native::{
    NativeError, NativeFn, NativeKind, NativeLibrary, NativeModule, NativeOptions,
};
use crate::tape::Tape;

/// How a [`Plant`] evaluates its equations.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum Backend {
    /// The tape interpreter: always available, nothing to build.
    #[default]
    Interpreter,
    /// Rates, outputs, switching functions, the Jacobian and the Newton
    /// residuals compiled to native code through C
    /// ([`native`](crate::native)); when that fails (no C compiler, say:
    /// [`Plant::native_error`] says why), the JIT as for [`Backend::Jit`],
    /// and the interpreter when that fails too. The results are the
    /// interpreter's, bit for bit; the slices given to [`Plant::rates`],
    /// [`Plant::outputs`], [`Plant::switching`] and [`Plant::jacobian`]
    /// must have exactly their lengths (the native functions panic
    /// otherwise).
    Native(NativeOptions),
    /// The same functions compiled in process by Cranelift (feature
    /// `jit`): no C compiler needed, the interpreter's results bit for bit;
    /// the interpreter when the JIT fails or the feature is off
    /// ([`Plant::native_error`]).
    Jit,
}

/// What evaluates a plant's equations ([`Plant::evaluator`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Evaluator {
    /// The tape interpreter.
    Interpreter,
    /// C compiled by the system's compiler.
    NativeC,
    /// Cranelift's code.
    Jit,
}

impl Evaluator {
    /// `"native C"`, `"JIT"` or `"interpreter"`.
    pub fn name(self) -> &'static str {
        match self {
            Evaluator::Interpreter => "interpreter",
            Evaluator::NativeC => "native C",
            Evaluator::Jit => "JIT",
        }
    }

    /// True for compiled code (C or JIT).
    pub fn is_native(self) -> bool {
        self != Evaluator::Interpreter
    }
}

impl std::fmt::Display for Evaluator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The native kernels of a plant, one library, in the tapes' variable
/// layout split as `[states, inputs, (t, tears…)]`.
#[derive(Clone, Debug)]
struct NativeKernels {
    rates: NativeFn,
    outputs: NativeFn,
    switching: NativeFn,
    jacobian: NativeFn,
    /// One per Newton block: residuals then the Jacobian row-major.
    blocks: Vec<NativeFn>,
    /// One per output group, its outputs in the group's order.
    groups: Vec<NativeFn>,
    library: NativeLibrary,
}

/// Outputs read together by a sampled controller
/// ([`PlantBuilder::sampled_outputs`]), evaluated without the others.
#[derive(Clone, Debug)]
struct OutputGroup {
    /// Where each of its outputs sits among the plant's outputs.
    indices: Vec<usize>,
    tape: Tape,
}

/// The work space of an output group in one run.
#[derive(Clone, Debug)]
struct GroupWork {
    regs: Vec<f64>,
    /// The group's values, in its order, before they are scattered.
    values: Vec<f64>,
}

/// True when every value is finite.
///
/// Few values are checked one at a time, on purpose: they were just
/// stored one by one by a native kernel, and a vector load spanning two
/// such stores cannot be forwarded from them (it waits for both to reach
/// the cache, a dozen cycles), while a scalar load is forwarded at once;
/// the early exit keeps the compiler from vectorising that loop. Many
/// values are folded branch-free (vectorised): the stall is paid once and
/// hidden behind the rest, where a branch per value would cost more.
#[inline]
fn all_finite(v: &[f64]) -> bool {
    if v.len() <= 16 {
        for x in v {
            if !x.is_finite() {
                return false;
            }
        }
        return true;
    }
    // A finite exponent plus one stays below 2^63; 0x7ff (inf, NaN) carries.
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    let carry = v
        .iter()
        .fold(0u64, |acc, x| acc | ((x.to_bits() & EXPONENT) + (1 << 52)));
    carry >> 63 == 0
}

/// Nonlinear loop solved by Newton at each evaluation.
#[derive(Clone, Debug)]
struct NewtonBlock {
    /// Register indices of the unknowns (in the variable layout).
    unknowns: Vec<usize>,
    names: String,
    /// Outputs: residuals then the Jacobian row-major.
    tape: Tape,
}

/// The work space of a Newton block in one run, kept between solves: the
/// tape's registers, the residuals and Jacobian, the Newton step and the
/// matrix it solves.
#[derive(Clone, Debug)]
struct NewtonWork {
    regs: Vec<f64>,
    rj: Vec<f64>,
    step: Vec<f64>,
    matrix: Vec<f64>,
}

impl NewtonWork {
    fn new(block: &NewtonBlock) -> NewtonWork {
        let n = block.unknowns.len();
        NewtonWork {
            regs: block.tape.registers(),
            rj: vec![0.0; n * (1 + n)],
            step: vec![0.0; n],
            matrix: vec![0.0; n * n],
        }
    }
}

/// State equations compiled, ready to integrate: `ẋ = f(x, u, t)` and
/// named outputs `y = g(x, u, t)`, parameters folded in. Immutable once
/// made, `Send + Sync`: one compilation is shared (by [`Arc`]) by every
/// [`Plant`] that runs it, in as many threads as wanted.
#[derive(Debug)]
pub struct CompiledPlant {
    initial: Vec<f64>,
    n_states: usize,
    /// Slots of the input segment: the inputs given from outside, then the
    /// held values of the sampled signals.
    n_inputs: usize,
    /// Inputs given from outside (`set_inputs`).
    n_given: usize,
    sampled: Vec<Sampled>,
    n_vars: usize,
    state_names: Vec<String>,
    input_names: Vec<String>,
    output_names: Vec<String>,
    rates: Tape,
    outputs: Tape,
    /// Switching functions: where the rates are discontinuous (arguments of
    /// `sign`, differences of comparisons); a sign change is a state event.
    switching: Tape,
    switching_names: Vec<String>,
    jacobian: Tape,
    blocks: Vec<NewtonBlock>,
    groups: Vec<OutputGroup>,
    /// The input segment a run starts with: given inputs zero, sampled
    /// signals at their start values.
    start_inputs: Vec<f64>,
    /// For error reports: the pool with parameters folded, and every bond
    /// variable with the element that sets it.
    pool: ExprPool,
    vars: Vec<Symbol>,
    diagnostics: Vec<(String, ExprId)>,
    native: Option<NativeKernels>,
    native_error: Option<NativeError>,
}

/// One run of a [`CompiledPlant`]: the held inputs, the work registers and
/// the count of evaluations; cloning it clones only these (the compiled
/// model is shared).
#[derive(Clone, Debug)]
pub struct Plant {
    model: Arc<CompiledPlant>,
    regs: Vec<f64>,
    out_regs: Vec<f64>,
    jac_regs: Vec<f64>,
    sw_regs: Vec<f64>,
    inputs: Vec<f64>,
    block_work: Vec<NewtonWork>,
    group_work: Vec<GroupWork>,
    /// The registers of each sampled signal's tape: a sample allocates
    /// nothing.
    sample_regs: Vec<Vec<f64>>,
    /// Evaluations of the rates so far.
    pub evaluations: u64,
}

#[derive(Clone, Debug)]
struct Sampled {
    name: String,
    period: f64,
    start: f64,
    value: Tape,
}

/// Parameter values to use instead of the model's.
pub type Overrides<'a> = &'a [(&'a str, f64)];

/// Options for compiling a [`Plant`]: parameter overrides, outputs, and
/// integrals of variables carried as extra states (energy meters).
#[derive(Clone, Debug)]
pub struct PlantBuilder<'s> {
    sys: &'s EquationSystem,
    overrides: Vec<(String, f64)>,
    outputs: Vec<String>,
    integrals: Vec<(String, String)>,
    groups: Vec<Vec<String>>,
    backend: Backend,
}

impl<'s> PlantBuilder<'s> {
    /// Use `value` for parameter `name`.
    pub fn set(mut self, name: &str, value: f64) -> Self {
        self.overrides.push((name.to_string(), value));
        self
    }

    /// Record these variables (states `I1.p`, bond variables `M1.f`,
    /// signals) as outputs.
    pub fn outputs(mut self, names: &[&str]) -> Self {
        self.outputs.extend(names.iter().map(|n| n.to_string()));
        self
    }

    /// Carry `∫ variable dt` as an extra state named `state` (the energy
    /// of a power signal, say), integrated with the model's states.
    pub fn integrate(mut self, state: &str, variable: &str) -> Self {
        self.integrals
            .push((state.to_string(), variable.to_string()));
        self
    }

    /// Outputs (among [`outputs`](Self::outputs)) that a sampled
    /// controller reads together: they get a kernel of their own, and a
    /// [`Simulation`](crate::Simulation) evaluates only them at the samples
    /// of a controller that says it reads nothing else
    /// ([`Controller::reads`](crate::Controller::reads)), instead of every
    /// output. Call once per group.
    pub fn sampled_outputs(mut self, names: &[&str]) -> Self {
        self.groups
            .push(names.iter().map(|n| n.to_string()).collect());
        self
    }

    /// Evaluate with this backend (the interpreter by default).
    pub fn backend(mut self, backend: Backend) -> Self {
        self.backend = backend;
        self
    }

    /// Compile, and start a run of it.
    pub fn build(self) -> Result<Plant, SimError> {
        Ok(Plant::from_compiled(Arc::new(self.compile()?)))
    }

    /// Compile, to share between runs ([`Plant::from_compiled`]).
    pub fn compile(self) -> Result<CompiledPlant, SimError> {
        let overrides: Vec<(&str, f64)> = self
            .overrides
            .iter()
            .map(|(n, v)| (n.as_str(), *v))
            .collect();
        let outputs: Vec<&str> = self.outputs.iter().map(String::as_str).collect();
        let integrals: Vec<(&str, &str)> = self
            .integrals
            .iter()
            .map(|(a, b)| (a.as_str(), b.as_str()))
            .collect();
        CompiledPlant::compile(
            self.sys,
            &overrides,
            &outputs,
            &integrals,
            &self.groups,
            &self.backend,
        )
    }
}

impl Plant {
    /// Start compiling `sys`.
    pub fn builder(sys: &EquationSystem) -> PlantBuilder<'_> {
        PlantBuilder {
            sys,
            overrides: Vec::new(),
            outputs: Vec::new(),
            integrals: Vec::new(),
            groups: Vec::new(),
            backend: Backend::Interpreter,
        }
    }

    /// Compile `sys` with parameter `overrides` and the named `outputs`
    /// (states `I1.p`, bond variables `M1.f`, signals).
    pub fn new(
        sys: &EquationSystem,
        overrides: Overrides<'_>,
        outputs: &[&str],
    ) -> Result<Plant, SimError> {
        CompiledPlant::compile(sys, overrides, outputs, &[], &[], &Backend::Interpreter)
            .map(|m| Plant::from_compiled(Arc::new(m)))
    }

    /// A run of `model` from its start: inputs zero, sampled signals at
    /// their start values, no evaluation yet.
    pub fn from_compiled(model: Arc<CompiledPlant>) -> Plant {
        Plant {
            regs: model.rates.registers(),
            out_regs: model.outputs.registers(),
            jac_regs: model.jacobian.registers(),
            sw_regs: model.switching.registers(),
            inputs: model.start_inputs.clone(),
            block_work: model.blocks.iter().map(NewtonWork::new).collect(),
            group_work: model
                .groups
                .iter()
                .map(|g| GroupWork {
                    regs: g.tape.registers(),
                    values: vec![0.0; g.indices.len()],
                })
                .collect(),
            sample_regs: model.sampled.iter().map(|x| x.value.registers()).collect(),
            evaluations: 0,
            model,
        }
    }

    /// The compilation this run evaluates, to start other runs of it.
    pub fn compiled(&self) -> &Arc<CompiledPlant> {
        &self.model
    }

    /// A new run of the same compilation, from its start.
    pub fn fresh(&self) -> Plant {
        Plant::from_compiled(Arc::clone(&self.model))
    }
}

impl CompiledPlant {
    /// The rates tape and the sizes of the state and input segments, when
    /// runs of this model can go in lockstep ([`crate::batch`]): no
    /// nonlinear loops, no sampled signals, no switching functions, so
    /// that every run takes the same steps at the same times.
    pub(crate) fn lockstep_rates(&self) -> Option<(&Tape, usize, usize)> {
        (self.blocks.is_empty() && self.sampled.is_empty() && self.switching.output_count() == 0)
            .then_some((&self.rates, self.n_states, self.n_inputs))
    }

    fn compile(
        sys: &EquationSystem,
        overrides: Overrides<'_>,
        outputs: &[&str],
        integrals: &[(&str, &str)],
        groups: &[Vec<String>],
        backend: &Backend,
    ) -> Result<CompiledPlant, SimError> {
        let mut pool = sys.pool().clone();
        let (consts, scratch) = parameter_values(sys, &mut pool, overrides)?;
        let fold = |pool: &mut ExprPool, roots: &[ExprId]| fold_constants(pool, &consts, roots);

        let mut vars: Vec<Symbol> = sys.states.iter().map(|s| s.symbol).collect();
        let mut state_names: Vec<String> = sys
            .states
            .iter()
            .map(|s| sys.pool().symbol_name(s.symbol).to_string())
            .collect();
        // Integrals ride along as states after the model's own.
        let mut integral_rates = Vec::new();
        for (state, variable) in integrals {
            if state_names.iter().any(|n| n == state) || pool.find_symbol(state).is_some() {
                return Err(SimError::NameTaken {
                    name: state.to_string(),
                });
            }
            let e = variable_expression(sys, &mut pool, variable)?;
            let sym = pool.symbol(state, bondcell_expr::SymbolKind::State);
            vars.push(sym);
            state_names.push(state.to_string());
            integral_rates.push(e);
        }
        vars.extend(&sys.inputs);
        vars.extend(sys.sampled.iter().map(|x| x.symbol));
        vars.push(sys.time);
        let n_states = state_names.len();
        // Where each state starts unless told otherwise: integral signals
        // at their declared start, storage and meters at zero.
        let mut initial: Vec<f64> = sys
            .states
            .iter()
            .map(|s| pool.eval(s.start, &scratch))
            .collect();
        initial.resize(n_states, 0.0);
        let n_given = sys.inputs.len();
        let n_inputs = n_given + sys.sampled.len();
        let mut blocks = Vec::new();
        for b in &sys.implicit {
            let first = vars.len();
            vars.extend(&b.unknowns);
            let residuals = fold(&mut pool, &b.residuals);
            let mut roots = residuals.clone();
            for &r in &residuals {
                for &u in &b.unknowns {
                    roots.push(pool.derivative(r, u));
                }
            }
            blocks.push((first, b.unknowns.clone(), roots));
        }
        let mut all_rates = sys.rates.clone();
        all_rates.extend(&integral_rates);
        let rates = fold(&mut pool, &all_rates);
        let mut out_roots = Vec::new();
        let mut output_names = Vec::new();
        for name in outputs {
            let e = find_variable(sys, &pool, name).ok_or_else(|| SimError::UnknownName {
                what: "output",
                name: name.to_string(),
                hint: " (outputs are states like `I1.p`, bond variables like `M1.f` or `b3.e`, and signals)".into(),
            })?;
            output_names.push(name.to_string());
            out_roots.push(e);
        }
        let out_roots = fold(&mut pool, &out_roots);
        let mut group_indices = Vec::with_capacity(groups.len());
        for names in groups {
            let mut indices = Vec::with_capacity(names.len());
            for name in names {
                let i = output_names.iter().position(|n| n == name).ok_or_else(|| {
                    SimError::UnknownName {
                        what: "sampled output",
                        name: name.clone(),
                        hint: format!(
                            " (a sampled output must be one of the outputs: {})",
                            output_names.join(", ")
                        ),
                    }
                })?;
                indices.push(i);
            }
            group_indices.push(indices);
        }
        let group_roots: Vec<Vec<ExprId>> = group_indices
            .iter()
            .map(|ix| ix.iter().map(|&i| out_roots[i]).collect())
            .collect();
        let mut jac_roots = Vec::with_capacity(n_states * n_states);
        for &r in &rates {
            for &s in &vars[..n_states] {
                jac_roots.push(pool.derivative(r, s));
            }
        }
        let (switch_roots, switching_names) = switching_functions(&mut pool, &rates);
        let switching = Tape::compile(&pool, &vars, &switch_roots);
        let rates_tape = Tape::compile(&pool, &vars, &rates);
        let outputs_tape = Tape::compile(&pool, &vars, &out_roots);
        let jac_tape = Tape::compile(&pool, &vars, &jac_roots);
        let (native, native_error) = native_kernels(
            backend,
            &pool,
            &vars,
            [n_states, n_inputs, vars.len() - n_states - n_inputs],
            [&rates, &out_roots, &switch_roots, &jac_roots],
            &blocks,
            &group_roots,
        );
        let blocks = blocks
            .into_iter()
            .map(|(first, unknowns, roots)| NewtonBlock {
                names: unknowns
                    .iter()
                    .map(|u| pool.symbol_name(*u).to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                unknowns: (first..first + unknowns.len()).collect(),
                tape: Tape::compile(&pool, &vars, &roots),
            })
            .collect::<Vec<_>>();
        let groups = group_indices
            .into_iter()
            .zip(&group_roots)
            .map(|(indices, roots)| OutputGroup {
                tape: Tape::compile(&pool, &vars, roots),
                indices,
            })
            .collect();
        let diagnostics = bond_diagnostics(sys, &mut pool, &consts);
        let n_vars = vars.len();
        let sampled = sampled_signals(sys, &mut pool, &vars, &scratch, &consts)?;
        let mut start_inputs = vec![0.0; n_inputs];
        for (slot, x) in start_inputs[n_given..].iter_mut().zip(&sampled) {
            *slot = x.start;
        }
        Ok(CompiledPlant {
            initial,
            n_states,
            n_inputs,
            n_given,
            sampled,
            n_vars,
            state_names,
            input_names: sys
                .inputs
                .iter()
                .map(|s| sys.pool().symbol_name(*s).to_string())
                .collect(),
            output_names,
            switching,
            switching_names,
            rates: rates_tape,
            outputs: outputs_tape,
            jacobian: jac_tape,
            blocks,
            groups,
            start_inputs,
            pool,
            vars,
            diagnostics,
            native,
            native_error,
        })
    }
}

// The point of a compiled plant: one compilation, runs in many threads.
const _: () = {
    const fn shared<T: Send + Sync>() {}
    shared::<CompiledPlant>();
};

impl Plant {
    /// True when the equations run as compiled code, C or JIT
    /// ([`Backend::Native`] or [`Backend::Jit`], and a build succeeded).
    pub fn is_native(&self) -> bool {
        self.model.native.is_some()
    }

    /// What evaluates the equations: native C, the JIT or the interpreter.
    pub fn evaluator(&self) -> Evaluator {
        match self.model.native.as_ref().map(|k| k.library.kind()) {
            None => Evaluator::Interpreter,
            Some(NativeKind::C) => Evaluator::NativeC,
            Some(NativeKind::Jit) => Evaluator::Jit,
        }
    }

    /// `"native C"`, `"JIT"` or `"interpreter"`: [`Plant::evaluator`]'s
    /// name.
    pub fn evaluator_name(&self) -> &'static str {
        self.evaluator().name()
    }

    /// Why the backend asked for did not run as asked, if it did not: for
    /// [`Backend::Native`] why the C build failed (the JIT or the
    /// interpreter then runs, [`Plant::evaluator`]), for [`Backend::Jit`]
    /// why the JIT failed.
    pub fn native_error(&self) -> Option<&NativeError> {
        self.model.native_error.as_ref()
    }

    /// The native rates kernel, if any: for a plant without Newton blocks
    /// `f.eval3(x, u, &[t], dx)` is [`Plant::rates`] without its finite
    /// check and counter, reading `x` and `u` in place.
    pub fn native_rates(&self) -> Option<&NativeFn> {
        self.model.native.as_ref().map(|k| &k.rates)
    }

    /// The native library in use, if any (C or JIT:
    /// [`NativeLibrary::kind`]).
    pub fn native_library(&self) -> Option<&NativeLibrary> {
        self.model.native.as_ref().map(|k| &k.library)
    }

    /// `regs[..n_vars]` as the native kernels' three slices: states,
    /// inputs, then time and the tear variables.
    fn segments<'r>(&self, regs: &'r [f64]) -> (&'r [f64], &'r [f64], &'r [f64]) {
        let (a, b) = (
            self.model.n_states,
            self.model.n_states + self.model.n_inputs,
        );
        (&regs[..a], &regs[a..b], &regs[b..self.model.n_vars])
    }

    /// Number of states.
    pub fn state_count(&self) -> usize {
        self.model.n_states
    }

    /// The state a run starts from unless told otherwise: each integral
    /// signal's declared start (at the compiled parameters), zero for the
    /// rest.
    pub fn initial_state(&self) -> &[f64] {
        &self.model.initial
    }

    /// Names of the states.
    pub fn state_names(&self) -> &[String] {
        &self.model.state_names
    }

    /// Names of the inputs, in the order [`Plant::set_inputs`] takes them.
    pub fn input_names(&self) -> &[String] {
        &self.model.input_names
    }

    /// Names of the outputs.
    pub fn output_names(&self) -> &[String] {
        &self.model.output_names
    }

    /// Index of a named input.
    pub fn input_index(&self, name: &str) -> Option<usize> {
        self.model.input_names.iter().position(|n| n == name)
    }

    /// Index of a named output in [`Plant::output_names`] (the order of a
    /// controller's `y`): look it up once, when the model is built, and
    /// index with it in the run loops.
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.model.output_names.iter().position(|n| n == name)
    }

    /// Index of a named state in [`Plant::state_names`].
    pub fn state_index(&self, name: &str) -> Option<usize> {
        self.model.state_names.iter().position(|n| n == name)
    }

    /// The column of a named output in the [`Trace`](crate::Trace) of a run
    /// of this plant (states, outputs, inputs: the output's index after
    /// the states), for [`Trace::column_at`](crate::Trace::column_at).
    pub fn output_column(&self, name: &str) -> Option<usize> {
        self.output_index(name).map(|i| self.model.n_states + i)
    }

    /// Hold these input values until the next call.
    pub fn set_inputs(&mut self, u: &[f64]) -> Result<(), SimError> {
        if u.len() != self.model.n_given {
            return Err(SimError::Length {
                what: "input values",
                given: u.len(),
                expected: self.model.n_given,
                names: if self.model.input_names.is_empty() {
                    " inputs".to_string()
                } else {
                    format!(" inputs ({})", self.model.input_names.join(", "))
                },
            });
        }
        self.inputs[..self.model.n_given].copy_from_slice(u);
        Ok(())
    }

    /// The inputs held now.
    pub fn inputs(&self) -> &[f64] {
        &self.inputs[..self.model.n_given]
    }

    /// Number of sampled signals (`sample(value, period, start)`).
    pub fn sampled_count(&self) -> usize {
        self.model.sampled.len()
    }

    /// Name, period (s) and start value of sampled signal `k`.
    ///
    /// # Panics
    /// If `k` is not below [`Plant::sampled_count`] (so do the other
    /// methods that take a sampled signal's index).
    pub fn sampled_signal(&self, k: usize) -> (&str, f64, f64) {
        let x = &self.model.sampled[k];
        (&x.name, x.period, x.start)
    }

    /// The value held by sampled signal `k` now.
    pub fn held(&self, k: usize) -> f64 {
        self.inputs[self.model.n_given + k]
    }

    /// Hold `v` in sampled signal `k` (to restart a run from a saved
    /// point, before the [`Simulation`](crate::Simulation) is made: it
    /// does not restart an integrator); [`Plant::sample`] is the sampling
    /// itself.
    pub fn set_held(&mut self, k: usize, v: f64) {
        self.inputs[self.model.n_given + k] = v;
    }

    /// Sample signal `k` at `(t, x)`: evaluate its value with the inputs
    /// and held values of now, and hold it. Returns the new value; a
    /// non-finite one is an error naming the signal, and nothing is held.
    pub fn sample(&mut self, k: usize, t: f64, x: &[f64]) -> Result<f64, SimError> {
        let mut regs = std::mem::take(&mut self.sample_regs[k]);
        Self::load(&mut regs, self.model.n_states, x, &self.inputs, t);
        if !self.model.blocks.is_empty() {
            // The nonlinear loops at (t, x), from their last solution, in
            // the rates' registers (as an evaluation of the rates would).
            let mut loops = std::mem::take(&mut self.regs);
            Self::load(&mut loops, self.model.n_states, x, &self.inputs, t);
            let solved = self.solve_loops(t, &mut loops);
            let tears = self.model.n_states + self.model.n_inputs + 1..self.model.n_vars;
            regs[tears.clone()].copy_from_slice(&loops[tears]);
            self.regs = loops;
            if let Err(e) = solved {
                self.sample_regs[k] = regs;
                return Err(e);
            }
        }
        let tape = &self.model.sampled[k].value;
        tape.run(&mut regs);
        let mut v = [0.0];
        tape.outputs_into(&regs, &mut v);
        self.sample_regs[k] = regs;
        if !v[0].is_finite() {
            let name = self.model.sampled[k].name.clone();
            return Err(self.non_finite(t, x, &format!("the sample of `{name}`"), v[0]));
        }
        self.inputs[self.model.n_given + k] = v[0];
        Ok(v[0])
    }

    fn load(regs: &mut [f64], n_states: usize, x: &[f64], u: &[f64], t: f64) {
        regs[..n_states].copy_from_slice(x);
        regs[n_states..n_states + u.len()].copy_from_slice(u);
        regs[n_states + u.len()] = t;
    }

    /// Solve the nonlinear loops at `(t, x)` into the tear registers of
    /// `regs` (their previous values are the first guess). Allocates
    /// nothing: each block keeps its work space.
    fn solve_loops(&mut self, t: f64, regs: &mut [f64]) -> Result<(), SimError> {
        let m = &*self.model;
        let (a, b, n_vars) = (m.n_states, m.n_states + m.n_inputs, m.n_vars);
        for (bi, (block, work)) in m.blocks.iter().zip(&mut self.block_work).enumerate() {
            let n = block.unknowns.len();
            let native = m.native.as_ref().map(|k| &k.blocks[bi]);
            let mut ok = false;
            for _ in 0..50 {
                match native {
                    Some(f) => f.eval3(&regs[..a], &regs[a..b], &regs[b..n_vars], &mut work.rj),
                    None => {
                        work.regs[..n_vars].copy_from_slice(&regs[..n_vars]);
                        block.tape.run(&mut work.regs);
                        block.tape.outputs_into(&work.regs, &mut work.rj);
                    }
                }
                let (res, jac) = work.rj.split_at(n);
                let norm = res.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let scale = 1.0
                    + block
                        .unknowns
                        .iter()
                        .fold(0.0f64, |m, &i| m.max(regs[i].abs()));
                if norm <= 1e-12 * scale {
                    ok = true;
                    break;
                }
                for (s, r) in work.step.iter_mut().zip(res) {
                    *s = -r;
                }
                work.matrix.copy_from_slice(jac);
                if !bondcell_math::dense::solve_in_place(&mut work.matrix, &mut work.step, n) {
                    break;
                }
                for (k, &i) in block.unknowns.iter().enumerate() {
                    regs[i] += work.step[k];
                }
            }
            if !ok {
                return Err(SimError::Newton {
                    t,
                    unknowns: block.names.clone(),
                });
            }
        }
        Ok(())
    }

    /// `dx = f(x, u, t)` with the held inputs.
    ///
    /// # Panics
    /// If `x` does not have one value per state, or, with native code,
    /// `dx` does not (the native functions check every slice length).
    #[inline]
    pub fn rates(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), SimError> {
        // Native code without loops, inlined into the caller: the kernel
        // reads `x` and the held inputs where they are, nothing is copied.
        if let (Some(k), true) = (&self.model.native, self.model.blocks.is_empty()) {
            self.evaluations += 1;
            k.rates.eval3(x, &self.inputs, &[t], dx);
            if all_finite(dx) {
                return Ok(());
            }
            return Err(self.rates_not_finite(t, x, dx));
        }
        self.rates_general(t, x, dx)
    }

    /// [`Plant::rates`] through the interpreter, or natively with Newton
    /// blocks.
    fn rates_general(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), SimError> {
        if self.model.native.is_some() {
            return self.rates_native(t, x, dx);
        }
        self.evaluations += 1;
        Self::load(&mut self.regs, self.model.n_states, x, &self.inputs, t);
        if !self.model.blocks.is_empty() {
            let mut regs = std::mem::take(&mut self.regs);
            let r = self.solve_loops(t, &mut regs);
            self.regs = regs;
            r?;
        }
        self.model.rates.run(&mut self.regs);
        self.model.rates.outputs_into(&self.regs, dx);
        if let Some(i) = dx.iter().position(|v| !v.is_finite()) {
            return Err(self.non_finite(
                t,
                x,
                &format!("d({})/dt", self.model.state_names[i]),
                dx[i],
            ));
        }
        Ok(())
    }

    /// [`Plant::rates`] through the native kernels with Newton blocks:
    /// the loops are solved in the registers, which the kernel then reads.
    fn rates_native(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), SimError> {
        self.evaluations += 1;
        Self::load(&mut self.regs, self.model.n_states, x, &self.inputs, t);
        let mut regs = std::mem::take(&mut self.regs);
        let r = self.solve_loops(t, &mut regs);
        self.regs = regs;
        r?;
        let Some(k) = &self.model.native else {
            unreachable!("rates_native without native kernels")
        };
        let (xs, u, w) = self.segments(&self.regs);
        k.rates.eval3(xs, u, w, dx);
        if !all_finite(dx) {
            return Err(self.rates_not_finite(t, x, dx));
        }
        Ok(())
    }

    /// The error of a native rate evaluation that gave a non-finite value.
    #[cold]
    #[inline(never)]
    fn rates_not_finite(&mut self, t: f64, x: &[f64], dx: &[f64]) -> SimError {
        // The diagnosis reads the variables from the registers (the tears
        // are there already when there are loops).
        Self::load(&mut self.regs, self.model.n_states, x, &self.inputs, t);
        let i = dx.iter().position(|v| !v.is_finite()).unwrap_or(0);
        self.non_finite(t, x, &format!("d({})/dt", self.model.state_names[i]), dx[i])
    }

    /// Number of switching functions (possible state events).
    pub fn switching_count(&self) -> usize {
        self.model.switching.output_count()
    }

    /// The switching function `k` as text, for reports.
    pub fn switching_name(&self, k: usize) -> &str {
        &self.model.switching_names[k]
    }

    /// Values of the switching functions at `(t, x)` with the held inputs.
    pub fn switching(&mut self, t: f64, x: &[f64], g: &mut [f64]) {
        if let (Some(k), true) = (&self.model.native, self.model.blocks.is_empty()) {
            k.switching.eval3(x, &self.inputs, &[t], g);
            return;
        }
        Self::load(&mut self.sw_regs, self.model.n_states, x, &self.inputs, t);
        if !self.model.blocks.is_empty() {
            let a = self.model.n_states + self.model.n_inputs + 1;
            let tears: Vec<f64> = self.regs[a..self.model.n_vars].to_vec();
            self.sw_regs[a..self.model.n_vars].copy_from_slice(&tears);
        }
        if let Some(k) = &self.model.native {
            let (x, u, w) = self.segments(&self.sw_regs);
            k.switching.eval3(x, u, w, g);
            return;
        }
        self.model.switching.run(&mut self.sw_regs);
        self.model.switching.outputs_into(&self.sw_regs, g);
    }

    /// The Jacobian `∂f/∂x` at `(t, x)`, row-major.
    pub fn jacobian(&mut self, t: f64, x: &[f64], jac: &mut [f64]) -> Result<(), SimError> {
        if let (Some(k), true) = (&self.model.native, self.model.blocks.is_empty()) {
            k.jacobian.eval3(x, &self.inputs, &[t], jac);
            return Ok(());
        }
        Self::load(&mut self.jac_regs, self.model.n_states, x, &self.inputs, t);
        if !self.model.blocks.is_empty() {
            // Tear values come from the last rate evaluation.
            let n = self.model.n_vars;
            let (a, b) = (self.model.n_states + self.model.n_inputs + 1, n);
            let tears: Vec<f64> = self.regs[a..b].to_vec();
            self.jac_regs[a..b].copy_from_slice(&tears);
        }
        if let Some(k) = &self.model.native {
            let (x, u, w) = self.segments(&self.jac_regs);
            k.jacobian.eval3(x, u, w, jac);
            return Ok(());
        }
        self.model.jacobian.run(&mut self.jac_regs);
        self.model.jacobian.outputs_into(&self.jac_regs, jac);
        Ok(())
    }

    /// The named outputs at `(t, x)` with the held inputs.
    pub fn outputs(&mut self, t: f64, x: &[f64], y: &mut [f64]) -> Result<(), SimError> {
        if let (Some(k), true) = (&self.model.native, self.model.blocks.is_empty()) {
            k.outputs.eval3(x, &self.inputs, &[t], y);
            return Ok(());
        }
        Self::load(&mut self.out_regs, self.model.n_states, x, &self.inputs, t);
        if !self.model.blocks.is_empty() {
            let mut regs = std::mem::take(&mut self.out_regs);
            let tears_from = self.model.n_states + self.model.n_inputs + 1;
            regs[tears_from..self.model.n_vars]
                .copy_from_slice(&self.regs[tears_from..self.model.n_vars]);
            let r = self.solve_loops(t, &mut regs);
            self.out_regs = regs;
            r?;
        }
        if let Some(k) = &self.model.native {
            let (x, u, w) = self.segments(&self.out_regs);
            k.outputs.eval3(x, u, w, y);
            return Ok(());
        }
        self.model.outputs.run(&mut self.out_regs);
        self.model.outputs.outputs_into(&self.out_regs, y);
        Ok(())
    }

    /// The output group ([`PlantBuilder::sampled_outputs`]) that holds
    /// every output in `reads` (indices into [`Plant::output_names`]), if
    /// one does: the first such, in the order they were declared.
    pub fn output_group_covering(&self, reads: &[usize]) -> Option<usize> {
        self.model
            .groups
            .iter()
            .position(|g| reads.iter().all(|r| g.indices.contains(r)))
    }

    /// The outputs of group `k` at `(t, x)` with the held inputs, each
    /// written at its own index of `y` (which holds one value per output);
    /// the other entries of `y` are left as they are. The values are those
    /// [`Plant::outputs`] gives, bit for bit. A plant with nonlinear loops
    /// evaluates all its outputs here.
    ///
    /// # Panics
    /// If there is no group `k`, or `y` is shorter than the outputs.
    pub fn outputs_group(
        &mut self,
        k: usize,
        t: f64,
        x: &[f64],
        y: &mut [f64],
    ) -> Result<(), SimError> {
        if !self.model.blocks.is_empty() {
            return self.outputs(t, x, y);
        }
        let m = &*self.model;
        let (g, w) = (&m.groups[k], &mut self.group_work[k]);
        match &m.native {
            Some(n) => n.groups[k].eval3(x, &self.inputs, &[t], &mut w.values),
            None => {
                Self::load(&mut w.regs, m.n_states, x, &self.inputs, t);
                g.tape.run(&mut w.regs);
                g.tape.outputs_into(&w.regs, &mut w.values);
            }
        }
        for (&i, &v) in g.indices.iter().zip(&w.values) {
            y[i] = v;
        }
        Ok(())
    }

    /// Explain a non-finite value: the first bond variable, in evaluation
    /// order, that is not finite, and the element that sets it.
    fn non_finite(&self, t: f64, x: &[f64], what: &str, value: f64) -> SimError {
        let mut v = vec![0.0; self.model.pool.symbol_count()];
        for (i, s) in self.model.vars.iter().enumerate() {
            v[s.index()] = self.regs.get(i).copied().unwrap_or(0.0);
        }
        let mut bad: Vec<&(String, ExprId)> = self
            .model
            .diagnostics
            .iter()
            .filter(|(_, e)| !self.model.pool.eval(*e, &v).is_finite())
            .collect();
        // Node ids grow along evaluation order: the smallest is the origin.
        bad.sort_by_key(|(_, e)| *e);
        let origin = bad
            .first()
            .map_or_else(|| "a state rate itself".to_string(), |(n, _)| n.clone());
        let states = self
            .model
            .state_names
            .iter()
            .zip(x)
            .map(|(n, v)| format!("{n} = {v}"))
            .collect::<Vec<_>>()
            .join(", ");
        SimError::NonFinite {
            t,
            what: what.to_string(),
            value,
            origin,
            states,
        }
    }
}

/// Parameter values with the overrides applied (refusing a name the model
/// has not), as constants to fold into the equations, and as values by
/// symbol index (for evaluating starts and periods).
fn parameter_values(
    sys: &EquationSystem,
    pool: &mut ExprPool,
    overrides: Overrides<'_>,
) -> Result<(FastMap<Symbol, ExprId>, Vec<f64>), SimError> {
    let mut values: FastMap<Symbol, f64> = FastMap::default();
    let mut scratch = vec![0.0; pool.symbol_count()];
    for (name, _) in overrides {
        if !sys
            .parameters
            .iter()
            .any(|(s, _)| pool.symbol_name(*s) == *name)
        {
            let known: Vec<&str> = sys
                .parameters
                .iter()
                .map(|(s, _)| pool.symbol_name(*s))
                .collect();
            return Err(SimError::UnknownName {
                what: "parameter",
                name: name.to_string(),
                hint: format!(" (it has: {})", known.join(", ")),
            });
        }
    }
    for &(s, e) in &sys.parameters {
        let name = pool.symbol_name(s);
        let v = match overrides.iter().find(|(n, _)| *n == name) {
            Some(&(_, v)) => v,
            None => pool.eval(e, &scratch),
        };
        scratch[s.index()] = v;
        values.insert(s, v);
    }
    let consts = values.iter().map(|(s, v)| (*s, pool.num(*v))).collect();
    Ok((consts, scratch))
}

/// `roots` with the parameters replaced by their values.
fn fold_constants(
    pool: &mut ExprPool,
    consts: &FastMap<Symbol, ExprId>,
    roots: &[ExprId],
) -> Vec<ExprId> {
    pool.substitute_many(roots, &mut |s| consts.get(&s).copied())
}

/// The native kernels of [`Backend::Native`] or [`Backend::Jit`] (rates,
/// outputs, switching functions, Jacobian, one per Newton block and per
/// output group), and why the backend asked for did not build; nothing for
/// the interpreter. `Native` takes C when the compiler runs, else the JIT.
fn native_kernels(
    backend: &Backend,
    pool: &ExprPool,
    vars: &[Symbol],
    sizes: [usize; 3],
    [rates, out_roots, switch_roots, jac_roots]: [&[ExprId]; 4],
    blocks: &[(usize, Vec<Symbol>, Vec<ExprId>)],
    group_roots: &[Vec<ExprId>],
) -> (Option<NativeKernels>, Option<NativeError>) {
    if *backend == Backend::Interpreter {
        return (None, None);
    }
    let mut m = NativeModule::new(pool, vars, sizes);
    let idx = [
        m.add(rates),
        m.add(out_roots),
        m.add(switch_roots),
        m.add(jac_roots),
    ];
    let block_idx: Vec<usize> = blocks.iter().map(|(_, _, r)| m.add(r)).collect();
    let group_idx: Vec<usize> = group_roots.iter().map(|r| m.add(r)).collect();
    let (built, error) = match backend {
        Backend::Native(options) => match m.build(options) {
            Ok(library) => (Ok(library), None),
            Err(e) => (m.build_jit(), Some(e)),
        },
        _ => match m.build_jit() {
            Ok(library) => (Ok(library), None),
            Err(e) => (Err(e.clone()), Some(e)),
        },
    };
    match built {
        Ok(library) => (
            Some(NativeKernels {
                rates: library.function(idx[0]).clone(),
                outputs: library.function(idx[1]).clone(),
                switching: library.function(idx[2]).clone(),
                jacobian: library.function(idx[3]).clone(),
                blocks: block_idx
                    .iter()
                    .map(|&k| library.function(k).clone())
                    .collect(),
                groups: group_idx
                    .iter()
                    .map(|&k| library.function(k).clone())
                    .collect(),
                library,
            }),
            error,
        ),
        Err(e) => (None, error.or(Some(e))),
    }
}

/// Every bond variable with the element that sets it, folded: what a
/// report of a non-finite value searches for its origin.
fn bond_diagnostics(
    sys: &EquationSystem,
    pool: &mut ExprPool,
    consts: &FastMap<Symbol, ExprId>,
) -> Vec<(String, ExprId)> {
    let mut roots = Vec::new();
    let mut names = Vec::new();
    for (i, name) in sys.bond_names.iter().enumerate() {
        roots.extend([sys.efforts[i], sys.flows[i]]);
        names.push(format!("{name}.e (set by {})", sys.effort_setters[i]));
        names.push(format!("{name}.f (set by {})", sys.flow_setters[i]));
    }
    let roots = fold_constants(pool, consts, &roots);
    names.into_iter().zip(roots).collect()
}

/// The sampled signals: period and start at the compiled parameters
/// (a period that is not a positive number of seconds refused), value
/// compiled to a tape.
fn sampled_signals(
    sys: &EquationSystem,
    pool: &mut ExprPool,
    vars: &[Symbol],
    scratch: &[f64],
    consts: &FastMap<Symbol, ExprId>,
) -> Result<Vec<Sampled>, SimError> {
    let mut sampled = Vec::with_capacity(sys.sampled.len());
    for x in &sys.sampled {
        let name = pool.symbol_name(x.symbol).to_string();
        let (period, start) = (pool.eval(x.period, scratch), pool.eval(x.start, scratch));
        if !(period.is_finite() && period > 0.0) {
            return Err(SimError::SamplePeriod {
                signal: name,
                period,
            });
        }
        let value = fold_constants(pool, consts, &[x.value]);
        let value = Tape::compile(pool, vars, &value);
        sampled.push(Sampled {
            name,
            period,
            start,
            value,
        });
    }
    Ok(sampled)
}

/// An expression of the model's variables (`F.e*F.f`), names resolved by
/// [`find_variable`] and parameters by their symbols.
fn variable_expression(
    sys: &EquationSystem,
    pool: &mut ExprPool,
    text: &str,
) -> Result<ExprId, SimError> {
    struct Names<'a> {
        sys: &'a EquationSystem,
    }
    impl bondcell_expr::Scope for Names<'_> {
        fn name(
            &mut self,
            pool: &mut ExprPool,
            name: &str,
            span: bondcell_expr::Span,
        ) -> Result<ExprId, bondcell_expr::ExprError> {
            if let Some(e) = find_variable(self.sys, pool, name) {
                return Ok(e);
            }
            if let Some(&(s, _)) = self
                .sys
                .parameters
                .iter()
                .find(|(s, _)| pool.symbol_name(*s) == name)
            {
                return Ok(pool.sym(s));
            }
            Err(bondcell_expr::ExprError::UnknownName {
                span,
                name: name.to_string(),
            })
        }
    }
    pool.parse_in(text, &mut Names { sys })
        .map_err(|e| SimError::UnknownName {
            what: "variable in",
            name: text.to_string(),
            hint: format!(": {e}"),
        })
}

/// A state, bond variable or signal of the equation system, by name.
fn find_variable(sys: &EquationSystem, pool: &ExprPool, name: &str) -> Option<ExprId> {
    if let Some(i) = sys.state_index(name) {
        return Some(pool.sym(sys.states[i].symbol));
    }
    if let Some((bond, var)) = name.rsplit_once('.') {
        if let Some(i) = sys.bond_names.iter().position(|b| b == bond) {
            return match var {
                "e" => Some(sys.efforts[i]),
                "f" => Some(sys.flows[i]),
                _ => None,
            };
        }
    }
    if let Some(&(_, e)) = sys
        .signals
        .iter()
        .find(|(s, _)| pool.symbol_name(*s) == name)
    {
        return Some(e);
    }
    sys.inputs
        .iter()
        .chain(sys.sampled.iter().map(|x| &x.symbol))
        .find(|s| pool.symbol_name(**s) == name)
        .map(|s| pool.sym(*s))
}

/// The arguments of `sign` and the differences of comparisons reached from
/// the rates: the places where the rates jump.
fn switching_functions(pool: &mut ExprPool, rates: &[ExprId]) -> (Vec<ExprId>, Vec<String>) {
    use bondcell_expr::{Func, Node};
    let mut roots = Vec::new();
    for id in pool.reachable(rates) {
        let g = match pool.node(id) {
            Node::Call(Func::Sign, a) => a,
            Node::Compare(_, a, b) => pool.sub(a, b),
            _ => continue,
        };
        if pool.as_const(g).is_none() && !roots.contains(&g) {
            roots.push(g);
        }
    }
    let names = roots.iter().map(|&g| pool.to_text(g)).collect();
    (roots, names)
}

#[cfg(test)]
mod tests {
    use super::all_finite;

    #[test]
    fn all_finite_finds_any_non_finite_value_on_both_paths() {
        for n in 0..40 {
            let mut v: Vec<f64> = (0..n).map(|i| (i as f64 - 20.0) * 1e300).collect();
            assert!(all_finite(&v), "{n}: finite, huge and negative");
            for i in 0..n {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let keep = v[i];
                    v[i] = bad;
                    assert!(!all_finite(&v), "{n} values, {bad} at {i}");
                    v[i] = keep;
                }
            }
        }
        assert!(all_finite(&[f64::MAX, f64::MIN_POSITIVE, -0.0, 5e-324]));
    }
}
