//! What the FMU exposes, and the expressions behind it: the model's
//! equations with the parameters kept as symbols (read from the instance
//! at run time, so that they stay tunable), laid out for the native code
//! generator as `x = states`, `u = inputs`, `w = [t, parameters…, tears…]`.

use std::collections::{BTreeSet, HashMap};

use bondcell_equations::{EquationSystem, StateOrigin};
use bondcell_expr::{ExprId, ExprPool, Func, Node, Symbol};
use bondcell_graph::ElementKind;
use bondcell_lang::Model;

use crate::ExportError;

/// A continuous state.
#[derive(Clone, Debug)]
pub struct StateVar {
    /// `I1.p`, `car.K.q`.
    pub name: String,
    /// The model's `init` value, else 0.
    pub start: f64,
    /// What it is, for the `description` attribute.
    pub description: String,
}

/// An input, a parameter or a computed variable, with its unit.
#[derive(Clone, Debug)]
pub struct Var {
    /// Full name.
    pub name: String,
    /// The unit written in the model, if any.
    pub unit: Option<String>,
    /// For the `description` attribute.
    pub description: String,
}

/// A parameter.
#[derive(Clone, Debug)]
pub struct ParamVar {
    /// Name, unit, description.
    pub var: Var,
    /// Its value with the model's definitions.
    pub value: f64,
    /// Defined by an expression of other parameters: an FMI
    /// `calculatedParameter`, recomputed whenever one of them changes.
    pub calculated: bool,
}

/// Which inputs, states and (independent) parameters a variable depends
/// on, by index into [`Layout::inputs`], [`Layout::states`],
/// [`Layout::params`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Deps {
    /// State indices.
    pub states: BTreeSet<usize>,
    /// Input indices.
    pub inputs: BTreeSet<usize>,
    /// Parameter indices (independent ones only: calculated ones are
    /// expanded).
    pub params: BTreeSet<usize>,
    /// Whether it reads a sampled signal's held value (constant between
    /// samples, so no continuous-time dependency; at initialization it
    /// depends on whatever the sample read).
    pub held: bool,
}

impl Deps {
    fn union(&mut self, o: &Deps) {
        self.states.extend(&o.states);
        self.inputs.extend(&o.inputs);
        self.params.extend(&o.params);
        self.held |= o.held;
    }
}

/// A sampled signal, `sample(value, period, start)`: a discrete FMI output
/// held in the kernels' input segment after the inputs, taken at time
/// events (Model Exchange) or inside `fmi2DoStep` (Co-Simulation).
#[derive(Clone, Debug)]
pub struct SampledVar {
    /// Name, unit, description.
    pub var: Var,
    /// What each sample takes.
    pub value: ExprId,
}

/// A nonlinear loop left to Newton at run time.
#[derive(Clone, Debug)]
pub struct Block {
    /// Index of its first unknown among the tears.
    pub first: usize,
    /// Its unknowns, as text (`R2.f, node.e`).
    pub names: String,
    /// Residuals, then the Jacobian row-major (`len + len²` roots).
    pub roots: Vec<ExprId>,
    /// Number of unknowns.
    pub len: usize,
}

/// A law whose sign is physics (I, C: positive; R: not negative) and
/// that reads parameters only: checked by the FMU whenever the
/// parameters are set, as `bondcell simulate` checks them
/// ([`EquationSystem::check_parameters`], whose message it repeats).
#[derive(Clone, Debug)]
pub struct SignedVar {
    /// The element and its law, as the message begins: ``I `mass` = m``.
    pub text: String,
    /// The law.
    pub law: ExprId,
    /// Whether zero is admitted (R).
    pub zero_ok: bool,
    /// Why the sign is needed.
    pub reason: &'static str,
    /// The law is one parameter (the message says so rather than list it).
    pub bare: bool,
    /// The parameters it reads, by index into [`Layout::params`], listed
    /// with their values in the message.
    pub uses: Vec<usize>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Cat {
    State(usize),
    Input(usize),
    Held,
    Param(usize),
    Time,
    Tear(usize),
}

/// The model as the FMU sees it.
#[derive(Clone, Debug)]
pub struct Layout {
    /// The equation system's pool, with the nodes this module added.
    pub pool: ExprPool,
    /// `x | u | w` in order, for [`bondcell_sim::NativeModule::new`];
    /// `u` is the inputs, then the held values of the sampled signals.
    pub vars: Vec<Symbol>,
    /// Lengths of `x`, `u`, `w`.
    pub sizes: [usize; 3],
    /// The continuous states.
    pub states: Vec<StateVar>,
    /// The inputs.
    pub inputs: Vec<Var>,
    /// The sampled signals, in sampling order.
    pub sampled: Vec<SampledVar>,
    /// Their periods, then their starts, as expressions of the parameters
    /// (one kernel, evaluated at initialization).
    pub sample_timing: Vec<ExprId>,
    /// Every parameter, in dependency order.
    pub params: Vec<ParamVar>,
    /// Signals (named, FMI outputs) then bond efforts and flows (locals).
    pub outputs: Vec<Var>,
    /// How many of [`Layout::outputs`] are signals.
    pub n_signals: usize,
    /// One rate per state.
    pub rates: Vec<ExprId>,
    /// The expressions of [`Layout::outputs`].
    pub output_roots: Vec<ExprId>,
    /// Switching functions (FMI event indicators): where the rates jump.
    pub switching: Vec<ExprId>,
    /// Calculated parameters: index into `params`, and the definition in
    /// terms of independent parameters only.
    pub calculated: Vec<(usize, ExprId)>,
    /// Newton blocks, in solving order.
    pub blocks: Vec<Block>,
    /// The signed laws of the parameters (one kernel, evaluated when
    /// initialization ends and when a parameter is set afterwards).
    pub signed: Vec<SignedVar>,
    /// Number of tear variables.
    pub n_tears: usize,
    /// Dependencies of each rate.
    pub rate_deps: Vec<Deps>,
    /// Dependencies of each output.
    pub output_deps: Vec<Deps>,
    /// Dependencies of each calculated parameter.
    pub calculated_deps: Vec<Deps>,
    /// The Jacobian of the rates and the signals (rows) with respect to
    /// the states and the inputs (columns), row-major, for
    /// `fmi2GetDirectionalDerivative`; `None` with Newton loops (the tears'
    /// derivatives would need the implicit function theorem) or when it
    /// would be too large to generate.
    pub jacobian: Option<Vec<ExprId>>,
}

/// Largest Jacobian generated, in entries.
const MAX_JACOBIAN: usize = 40_000;

/// Arguments of `sign` and the differences of comparisons reached from
/// the rates (the simulator's switching functions, here with symbolic
/// parameters).
fn switching_functions(pool: &mut ExprPool, rates: &[ExprId]) -> Vec<ExprId> {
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
    roots
}

/// The name of a symbol, as the FMU shows it.
fn name(pool: &ExprPool, s: Symbol) -> String {
    pool.symbol_name(s).to_string()
}

/// The unit the model writes for the variable `name`, if any.
fn unit_of(model: &Model, name: &str) -> Option<String> {
    model.unit(name).map(str::to_string)
}

/// The states, with their initial values as `bondcell simulate` takes
/// them: the model's `init` of a storage element, else 0 (an integral
/// signal's start is set once the parameters are known).
fn state_vars(model: &Model, sys: &EquationSystem, pool: &ExprPool) -> Vec<StateVar> {
    let mut states: Vec<StateVar> = sys
        .states
        .iter()
        .map(|s| StateVar {
            name: name(pool, s.symbol),
            start: 0.0,
            description: state_description(model, s.origin),
        })
        .collect();
    for init in &model.initial_states {
        let el = model.graph.element(init.element);
        let var = if el.kind == ElementKind::I { "p" } else { "q" };
        let n = format!("{}.{var}", el.name);
        if let Some(s) = states.iter_mut().find(|s| s.name == n) {
            s.start = init.value;
        }
    }
    states
}

/// What a state is, in words: the energy variable of its element.
fn state_description(model: &Model, origin: StateOrigin) -> String {
    match origin {
        StateOrigin::Storage(x) => {
            let el = model.graph.element(x);
            let what = if el.kind == ElementKind::I {
                "momentum p"
            } else {
                "displacement q"
            };
            format!("{what} of {}", el.label())
        }
        StateOrigin::Signal(_) => "integral signal".to_string(),
    }
}

/// The parameters with their values, and the calculated ones expanded.
struct Parameters {
    /// In dependency order.
    vars: Vec<ParamVar>,
    /// Index into `vars` and the definition in independent parameters.
    calculated: Vec<(usize, ExprId)>,
    /// The value of every symbol of the pool that is a parameter, by
    /// symbol index (0 for the others): what start values are computed
    /// from.
    values: Vec<f64>,
}

/// Every parameter's value, in dependency order; one defined by other
/// parameters is also written in independent ones only, so that the FMU
/// can recompute it whenever one of them is set.
fn parameters(
    model: &Model,
    sys: &EquationSystem,
    pool: &mut ExprPool,
) -> Result<Parameters, ExportError> {
    let mut values = vec![0.0; pool.symbol_count()];
    let mut vars = Vec::new();
    let mut expanded: HashMap<Symbol, ExprId> = HashMap::new();
    let mut calculated = Vec::new();
    for (i, &(s, e)) in sys.parameters.iter().enumerate() {
        let value = pool.eval(e, &values);
        values[s.index()] = value;
        let n = name(pool, s);
        let calc = !pool.symbols_in(e).is_empty();
        if calc {
            let x = pool.substitute(e, &mut |t| expanded.get(&t).copied());
            expanded.insert(s, x);
            calculated.push((i, x));
        }
        if !value.is_finite() {
            return Err(ExportError::Model(format!(
                "parameter `{n}` is {value}: FMI start values must be finite"
            )));
        }
        vars.push(ParamVar {
            var: Var {
                unit: unit_of(model, &n),
                description: if calc {
                    format!("= {}", pool.to_text(e))
                } else {
                    String::new()
                },
                name: n,
            },
            value,
            calculated: calc,
        });
    }
    Ok(Parameters {
        vars,
        calculated,
        values,
    })
}

/// An integral signal starts where it says, at the default parameters
/// (a start is fixed before the run: FMI `start`).
fn start_integral_signals(
    states: &mut [StateVar],
    sys: &EquationSystem,
    pool: &ExprPool,
    values: &[f64],
) {
    for (var, s) in states.iter_mut().zip(&sys.states) {
        if let StateOrigin::Signal(_) = s.origin {
            var.start = pool.eval(s.start, values);
        }
    }
}

fn input_vars(model: &Model, sys: &EquationSystem, pool: &ExprPool) -> Vec<Var> {
    sys.inputs
        .iter()
        .map(|&s| {
            let n = name(pool, s);
            Var {
                unit: unit_of(model, &n),
                description: "input".into(),
                name: n,
            }
        })
        .collect()
}

/// The named signals (FMI outputs), then every bond's effort and flow
/// (locals, so that a user can watch the whole graph), with their
/// expressions; and how many are signals.
fn output_vars(
    model: &Model,
    sys: &EquationSystem,
    pool: &ExprPool,
) -> (Vec<Var>, Vec<ExprId>, usize) {
    let mut outputs = Vec::new();
    let mut roots = Vec::new();
    for &(s, e) in &sys.signals {
        let n = name(pool, s);
        outputs.push(Var {
            unit: unit_of(model, &n),
            description: format!("signal = {}", pool.to_text(e)),
            name: n,
        });
        roots.push(e);
    }
    let n_signals = outputs.len();
    for (i, bond) in sys.bond_names.iter().enumerate() {
        for (var, e, what, setter) in [
            ("e", sys.efforts[i], "effort", &sys.effort_setters[i]),
            ("f", sys.flows[i], "flow", &sys.flow_setters[i]),
        ] {
            outputs.push(Var {
                name: format!("{bond}.{var}"),
                unit: None,
                description: if setter.is_empty() {
                    format!("{what} of bond {bond}")
                } else {
                    format!("{what} of bond {bond} (set by {setter})")
                },
            });
            roots.push(e);
        }
    }
    (outputs, roots, n_signals)
}

/// The Newton blocks, each with its residuals and their Jacobian as one
/// kernel, and every block's unknowns in order (the tears).
fn newton_blocks(sys: &EquationSystem, pool: &mut ExprPool) -> (Vec<Block>, Vec<Symbol>) {
    let mut blocks = Vec::new();
    let mut tears = Vec::new();
    for b in &sys.implicit {
        let first = tears.len();
        tears.extend(&b.unknowns);
        let mut roots = b.residuals.clone();
        for &r in &b.residuals {
            for &u in &b.unknowns {
                roots.push(pool.derivative(r, u));
            }
        }
        blocks.push(Block {
            first,
            names: b
                .unknowns
                .iter()
                .map(|&u| name(pool, u))
                .collect::<Vec<_>>()
                .join(", "),
            roots,
            len: b.unknowns.len(),
        });
    }
    (blocks, tears)
}

fn sampled_vars(model: &Model, sys: &EquationSystem, pool: &ExprPool) -> Vec<SampledVar> {
    sys.sampled
        .iter()
        .map(|x| {
            let n = name(pool, x.symbol);
            SampledVar {
                var: Var {
                    unit: unit_of(model, &n),
                    description: format!(
                        "sampled every {} s and held: {}",
                        pool.to_text(x.period),
                        pool.to_text(x.value)
                    ),
                    name: n,
                },
                value: x.value,
            }
        })
        .collect()
}

/// The sampled signals' periods, then their starts: one kernel, as the
/// runtime evaluates them together at initialization.
fn sample_timing(sys: &EquationSystem) -> Vec<ExprId> {
    let mut timing: Vec<ExprId> = sys.sampled.iter().map(|x| x.period).collect();
    timing.extend(sys.sampled.iter().map(|x| x.start));
    timing
}

/// The kernels' arguments `x | u | w` and their lengths:
/// `x` the states, `u` the inputs then the held values,
/// `w` the time, the parameters and the tears.
fn kernel_arguments(sys: &EquationSystem, tears: &[Symbol]) -> (Vec<Symbol>, [usize; 3]) {
    let mut vars: Vec<Symbol> = sys.states.iter().map(|s| s.symbol).collect();
    vars.extend(&sys.inputs);
    vars.extend(sys.sampled.iter().map(|x| x.symbol));
    vars.push(sys.time);
    vars.extend(sys.parameters.iter().map(|(s, _)| *s));
    vars.extend(tears);
    let sizes = [
        sys.states.len(),
        sys.inputs.len() + sys.sampled.len(),
        1 + sys.parameters.len() + tears.len(),
    ];
    (vars, sizes)
}

/// What each symbol the kernels may read is.
fn categories(sys: &EquationSystem, tears: &[Symbol]) -> HashMap<Symbol, Cat> {
    let mut cat: HashMap<Symbol, Cat> = HashMap::new();
    for (i, s) in sys.states.iter().enumerate() {
        cat.insert(s.symbol, Cat::State(i));
    }
    for (i, &s) in sys.inputs.iter().enumerate() {
        cat.insert(s, Cat::Input(i));
    }
    for x in &sys.sampled {
        cat.insert(x.symbol, Cat::Held);
    }
    cat.insert(sys.time, Cat::Time);
    for (i, &(s, _)) in sys.parameters.iter().enumerate() {
        cat.insert(s, Cat::Param(i));
    }
    for (i, &s) in tears.iter().enumerate() {
        cat.insert(s, Cat::Tear(i));
    }
    cat
}

/// Every symbol the generated code reads must be in the layout (the
/// generator reads any other as NaN).
fn check_symbols(
    pool: &ExprPool,
    cat: &HashMap<Symbol, Cat>,
    roots: &[ExprId],
) -> Result<(), ExportError> {
    for id in pool.reachable(roots) {
        if let Node::Sym(s) = pool.node(id) {
            if !cat.contains_key(&s) {
                return Err(ExportError::Model(format!(
                    "the equations use `{}`, which is neither a state, an input, a parameter, \
                     the time nor the unknown of a nonlinear loop",
                    pool.symbol_name(s)
                )));
            }
        }
    }
    Ok(())
}

/// The signed laws of the parameters (those that read the time, an input
/// or a state have no one value to check).
fn signed_laws(
    sys: &EquationSystem,
    pool: &ExprPool,
    cat: &HashMap<Symbol, Cat>,
) -> Vec<SignedVar> {
    sys.signed_laws
        .iter()
        .filter_map(|l| {
            let (zero_ok, reason) = l.rule()?;
            let uses = pool
                .symbols_in(l.law)
                .into_iter()
                .map(|s| match cat.get(&s) {
                    Some(Cat::Param(i)) => Some(*i),
                    _ => None,
                })
                .collect::<Option<Vec<usize>>>()?;
            let bare = pool.as_symbol(l.law).is_some();
            Some(SignedVar {
                text: format!("{:?} `{}` = {}", l.kind, l.name, pool.to_text(l.law)),
                law: l.law,
                zero_ok,
                reason,
                bare,
                uses: if bare { Vec::new() } else { uses },
            })
        })
        .collect()
}

/// Reads the dependencies of expressions: through the tears of the loops
/// they read, with calculated parameters expanded into independent ones.
struct DepsReader<'a> {
    pool: &'a ExprPool,
    cat: &'a HashMap<Symbol, Cat>,
    params: &'a [ParamVar],
    calculated: &'a [(usize, ExprId)],
    /// The dependencies of each tear, filled by [`DepsReader::read_tears`].
    tear_deps: Vec<Deps>,
}

impl DepsReader<'_> {
    /// The dependencies of each block's tears: those of its residuals,
    /// less its own unknowns. Blocks are in solving order, so a block
    /// reads only the tears of blocks before it.
    fn read_tears(&mut self, blocks: &[Block], sys: &EquationSystem) {
        for (b, block) in blocks.iter().zip(&sys.implicit) {
            let mut d = Deps::default();
            for &r in &block.residuals {
                d.union(&self.direct(r, &block.unknowns));
            }
            for k in 0..b.len {
                self.tear_deps[b.first + k] = d.clone();
            }
        }
    }

    /// What `e` reads, but the symbols in `skip`, a tear standing for the
    /// dependencies of its loop.
    fn direct(&self, e: ExprId, skip: &[Symbol]) -> Deps {
        let mut d = Deps::default();
        for s in self.pool.symbols_in(e) {
            if skip.contains(&s) {
                continue;
            }
            match self.cat[&s] {
                Cat::State(i) => {
                    d.states.insert(i);
                }
                Cat::Input(i) => {
                    d.inputs.insert(i);
                }
                Cat::Held => d.held = true,
                Cat::Param(i) => {
                    d.params.insert(i);
                }
                Cat::Tear(i) => d.union(&self.tear_deps[i]),
                Cat::Time => {}
            }
        }
        d
    }

    /// Parameters in `Deps` are independent ones: a calculated one is
    /// replaced by those of its definition.
    fn expand(&self, mut d: Deps) -> Deps {
        let calc: Vec<usize> = d
            .params
            .iter()
            .copied()
            .filter(|&i| self.params[i].calculated)
            .collect();
        for i in calc {
            d.params.remove(&i);
            let (_, e) = self
                .calculated
                .iter()
                .find(|(j, _)| *j == i)
                .expect("every calculated parameter is expanded");
            for s in self.pool.symbols_in(*e) {
                if let Some(Cat::Param(j)) = self.cat.get(&s) {
                    d.params.insert(*j);
                }
            }
        }
        d
    }

    /// The dependencies of each of `roots`.
    fn of_each(&self, roots: &[ExprId]) -> Vec<Deps> {
        roots
            .iter()
            .map(|&e| self.expand(self.direct(e, &[])))
            .collect()
    }
}

/// Symbolic partial derivatives of the rates and the signals (rows) by
/// the states and the inputs (columns), row-major; parameters, time and
/// held values are not differentiated. `None` when larger than
/// [`MAX_JACOBIAN`].
fn jacobian(
    pool: &mut ExprPool,
    sys: &EquationSystem,
    rates: &[ExprId],
    signals: &[ExprId],
) -> Option<Vec<ExprId>> {
    let rows = rates.len() + signals.len();
    let cols = sys.states.len() + sys.inputs.len();
    if rows * cols > MAX_JACOBIAN {
        return None;
    }
    let knowns: Vec<Symbol> = sys
        .states
        .iter()
        .map(|s| s.symbol)
        .chain(sys.inputs.iter().copied())
        .collect();
    let mut out = Vec::with_capacity(rows * cols);
    for &f in rates.iter().chain(signals) {
        for &k in &knowns {
            out.push(pool.derivative(f, k));
        }
    }
    Some(out)
}

impl Layout {
    /// Derive the equations of `model` and lay them out.
    pub fn new(model: &Model) -> Result<Layout, ExportError> {
        let sys = bondcell_equations::derive(&model.graph)
            .map_err(|e| ExportError::Equations(e.to_string()))?;
        Layout::from_system(model, &sys)
    }

    /// Lay out an equation system derived from `model`.
    ///
    /// The steps that add nodes to the pool (expanded calculated
    /// parameters, the Newton Jacobians, the switching functions, the
    /// Jacobian) run in this order, so the node ids, and with them the
    /// generated code, are the same on every export of one model.
    pub fn from_system(model: &Model, sys: &EquationSystem) -> Result<Layout, ExportError> {
        let mut pool = sys.pool().clone();
        let mut states = state_vars(model, sys, &pool);
        let Parameters {
            vars: params,
            calculated,
            values,
        } = parameters(model, sys, &mut pool)?;
        start_integral_signals(&mut states, sys, &pool, &values);
        let inputs = input_vars(model, sys, &pool);
        let (outputs, output_roots, n_signals) = output_vars(model, sys, &pool);
        let (blocks, tears) = newton_blocks(sys, &mut pool);
        let rates = sys.rates.clone();
        let switching = switching_functions(&mut pool, &rates);
        let sampled = sampled_vars(model, sys, &pool);
        let sample_timing = sample_timing(sys);
        let (vars, sizes) = kernel_arguments(sys, &tears);
        let cat = categories(sys, &tears);

        let mut all_roots: Vec<ExprId> = rates.clone();
        all_roots.extend(&output_roots);
        all_roots.extend(&switching);
        all_roots.extend(calculated.iter().map(|&(_, e)| e));
        all_roots.extend(sampled.iter().map(|x| x.value));
        all_roots.extend(&sample_timing);
        for b in &blocks {
            all_roots.extend(&b.roots);
        }
        check_symbols(&pool, &cat, &all_roots)?;

        let signed = signed_laws(sys, &pool, &cat);
        let mut deps = DepsReader {
            pool: &pool,
            cat: &cat,
            params: &params,
            calculated: &calculated,
            tear_deps: vec![Deps::default(); tears.len()],
        };
        deps.read_tears(&blocks, sys);
        let rate_deps = deps.of_each(&rates);
        let output_deps = deps.of_each(&output_roots);
        let calculated_roots: Vec<ExprId> = calculated.iter().map(|&(_, e)| e).collect();
        let calculated_deps = deps.of_each(&calculated_roots);

        // With Newton loops the tears' derivatives would need the implicit
        // function theorem: no Jacobian then.
        let jacobian = if blocks.is_empty() {
            jacobian(&mut pool, sys, &rates, &output_roots[..n_signals])
        } else {
            None
        };

        let layout = Layout {
            pool,
            vars,
            sizes,
            states,
            inputs,
            sampled,
            sample_timing,
            params,
            outputs,
            n_signals,
            rates,
            output_roots,
            switching,
            calculated,
            blocks,
            signed,
            n_tears: tears.len(),
            rate_deps,
            output_deps,
            calculated_deps,
            jacobian,
        };
        layout.check_names()?;
        Ok(layout)
    }

    /// Every exposed name, in model-variable order (without the FMU's own
    /// variables).
    pub fn names(&self) -> Vec<String> {
        let mut v: Vec<String> = self.params.iter().map(|p| p.var.name.clone()).collect();
        v.extend(self.inputs.iter().map(|i| i.name.clone()));
        v.extend(self.states.iter().map(|s| s.name.clone()));
        v.extend(self.states.iter().map(|s| derivative_name(&s.name)));
        v.extend(self.outputs.iter().map(|o| o.name.clone()));
        v.extend(self.sampled.iter().map(|x| x.var.name.clone()));
        v
    }

    fn check_names(&self) -> Result<(), ExportError> {
        let mut seen = BTreeSet::new();
        for n in self.names().into_iter().chain([SUBSTEP.to_string()]) {
            if !seen.insert(n.clone()) {
                return Err(ExportError::Model(format!(
                    "two FMU variables would be named `{n}`{}",
                    if n == SUBSTEP {
                        " (the name of the co-simulation step parameter)"
                    } else {
                        ""
                    }
                )));
            }
        }
        Ok(())
    }
}

/// The co-simulation parameter holding the internal RK4 step.
pub const SUBSTEP: &str = "bondcell.substep";

/// `der(I1.p)`.
pub fn derivative_name(state: &str) -> String {
    format!("der({state})")
}
