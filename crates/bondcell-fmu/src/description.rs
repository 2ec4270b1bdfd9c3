//! `modelDescription.xml` (FMI 2.0).
//!
//! Model variables, in this order (value reference = index − 1):
//!
//! | variables | causality | variability | initial |
//! |---|---|---|---|
//! | parameters given by a number | `parameter` | `tunable` | `exact` (start = value) |
//! | parameters given by other parameters | `calculatedParameter` | `tunable` | `calculated` |
//! | `bondcell.substep` (Co-Simulation) | `parameter` | `tunable` | `exact` |
//! | inputs | `input` | `continuous` | (start 0) |
//! | states `I1.p`, `C1.q` | `output` | `continuous` | `exact` (start = `init`) |
//! | derivatives `der(I1.p)` | `local` | `continuous` | `calculated` |
//! | signals | `output` | `continuous` | `calculated` |
//! | bond efforts and flows `b.e`, `b.f` | `local` | `continuous` | `calculated` |

use std::collections::BTreeSet;

use crate::csource::Vrs;
use crate::layout::{derivative_name, Deps, Layout, SUBSTEP};
use crate::xml::{double, Writer};
use crate::{units, Kind};

/// What goes into the description besides the layout.
pub struct Header<'a> {
    /// `modelName`.
    pub model_name: &'a str,
    /// `modelIdentifier` (the binary's name).
    pub model_identifier: &'a str,
    /// `guid`.
    pub guid: &'a str,
    /// Which interfaces.
    pub kind: Kind,
    /// Start value of `bondcell.substep`.
    pub substep: f64,
    /// The files under `sources/`.
    pub sources: &'a [&'a str],
    /// `description`.
    pub description: &'a str,
}

/// True for a name of the `structured` convention: identifiers joined by
/// dots, or `der(…)` of one.
fn structured(name: &str) -> bool {
    let name = name
        .strip_prefix("der(")
        .and_then(|n| n.strip_suffix(')'))
        .unwrap_or(name);
    name.split('.').all(|part| {
        let mut c = part.chars();
        c.next()
            .is_some_and(|f| f.is_ascii_alphabetic() || f == '_')
            && c.all(|x| x.is_ascii_alphanumeric() || x == '_')
    })
}

struct Indices {
    vrs: Vrs,
}

impl Indices {
    /// 1-based model-variable index of a value reference.
    fn of(vr: usize) -> usize {
        vr + 1
    }
    fn state(&self, i: usize) -> usize {
        Self::of(self.vrs.state + i)
    }
    fn input(&self, i: usize) -> usize {
        Self::of(self.vrs.input + i)
    }
    fn param(&self, i: usize) -> usize {
        Self::of(self.vrs.param + i)
    }
    fn list(&self, d: &Deps, with_params: bool) -> String {
        let mut v: BTreeSet<usize> = d.states.iter().map(|&i| self.state(i)).collect();
        v.extend(d.inputs.iter().map(|&i| self.input(i)));
        if with_params {
            v.extend(d.params.iter().map(|&i| self.param(i)));
        }
        v.iter().map(usize::to_string).collect::<Vec<_>>().join(" ")
    }
}

/// The XML text.
pub fn write(layout: &Layout, h: &Header<'_>) -> String {
    let ix = Indices {
        vrs: Vrs::new(layout, h.kind),
    };
    let mut w = Writer::new();
    w.open("fmiModelDescription", &root_attributes(layout, h, &ix.vrs));
    interfaces(&mut w, layout, h);
    unit_definitions(&mut w, layout, &ix.vrs);
    log_categories(&mut w);
    w.empty("DefaultExperiment", &[("startTime", "0.0".into())]);
    model_variables(&mut w, layout, h, &ix);
    model_structure(&mut w, layout, &ix);
    w.close();
    w.finish()
}

/// The attributes of `fmiModelDescription`.
fn root_attributes(layout: &Layout, h: &Header<'_>, vrs: &Vrs) -> Vec<(&'static str, String)> {
    vec![
        ("fmiVersion", "2.0".into()),
        ("modelName", h.model_name.into()),
        ("guid", h.guid.into()),
        ("description", h.description.into()),
        (
            "generationTool",
            format!("bondcell-fmu {}", env!("CARGO_PKG_VERSION")),
        ),
        (
            "variableNamingConvention",
            naming_convention(layout, vrs).into(),
        ),
        (
            "numberOfEventIndicators",
            layout.switching.len().to_string(),
        ),
    ]
}

/// `structured` when every name follows it (so that tools may show the
/// variables as a tree), else `flat`.
fn naming_convention(layout: &Layout, vrs: &Vrs) -> &'static str {
    let mut all_names = layout.names();
    if vrs.substep.is_some() {
        all_names.push(SUBSTEP.into());
    }
    if all_names.iter().all(|n| structured(n)) {
        "structured"
    } else {
        "flat"
    }
}

/// `ModelExchange` and `CoSimulation`, as `h.kind` has them, each with
/// the list of the source files.
fn interfaces(w: &mut Writer, layout: &Layout, h: &Header<'_>) {
    let directional = if layout.jacobian.is_some() {
        "true"
    } else {
        "false"
    };
    if h.kind.has_me() {
        w.open(
            "ModelExchange",
            &[
                ("modelIdentifier", h.model_identifier.into()),
                ("completedIntegratorStepNotNeeded", "true".into()),
                ("canGetAndSetFMUstate", "true".into()),
                ("canSerializeFMUstate", "true".into()),
                ("providesDirectionalDerivative", directional.into()),
            ],
        );
        source_files(w, h.sources);
        w.close();
    }
    if h.kind.has_cs() {
        w.open(
            "CoSimulation",
            &[
                ("modelIdentifier", h.model_identifier.into()),
                ("canHandleVariableCommunicationStepSize", "true".into()),
                ("canInterpolateInputs", "false".into()),
                ("maxOutputDerivativeOrder", "0".into()),
                ("canGetAndSetFMUstate", "true".into()),
                ("canSerializeFMUstate", "true".into()),
                ("providesDirectionalDerivative", directional.into()),
            ],
        );
        source_files(w, h.sources);
        w.close();
    }
}

fn source_files(w: &mut Writer, sources: &[&str]) {
    w.open("SourceFiles", &[]);
    for f in sources {
        w.empty("File", &[("name", (*f).into())]);
    }
    w.close();
}

/// Every unit text the model declares, with its base units where the
/// text is one of the known forms (a tool can then convert).
fn unit_definitions(w: &mut Writer, layout: &Layout, vrs: &Vrs) {
    let mut unit_names: BTreeSet<&str> = BTreeSet::new();
    unit_names.extend(layout.params.iter().filter_map(|p| p.var.unit.as_deref()));
    unit_names.extend(layout.inputs.iter().filter_map(|i| i.unit.as_deref()));
    unit_names.extend(layout.outputs.iter().filter_map(|o| o.unit.as_deref()));
    unit_names.extend(layout.sampled.iter().filter_map(|x| x.var.unit.as_deref()));
    if vrs.substep.is_some() {
        unit_names.insert("s");
    }
    if unit_names.is_empty() {
        return;
    }
    w.open("UnitDefinitions", &[]);
    for u in &unit_names {
        unit(w, u);
    }
    w.close();
}

/// One `Unit`, with its `BaseUnit` when the text can be read.
fn unit(w: &mut Writer, u: &str) {
    let Some(b) = units::parse(u) else {
        w.empty("Unit", &[("name", u.into())]);
        return;
    };
    w.open("Unit", &[("name", u.into())]);
    let mut attrs: Vec<(&str, String)> = units::BASE_NAMES
        .iter()
        .zip(b.exponents)
        .filter(|(_, e)| *e != 0)
        .map(|(n, e)| (*n, e.to_string()))
        .collect();
    if b.factor != 1.0 {
        attrs.push(("factor", double(b.factor)));
    }
    w.empty("BaseUnit", &attrs);
    w.close();
}

/// The categories the runtime logs under (`fmi2SetDebugLogging`).
fn log_categories(w: &mut Writer) {
    w.open("LogCategories", &[]);
    for (name, what) in [
        (
            "logStatusError",
            "errors: failed Newton loops, non-finite rates, misuse",
        ),
        ("logStatusWarning", "warnings"),
        (
            "logNonlinearSystems",
            "Newton iterations of the nonlinear loops",
        ),
        ("logAll", "everything else"),
    ] {
        w.empty(
            "Category",
            &[("name", name.into()), ("description", what.into())],
        );
    }
    w.close();
}

/// Writes `ScalarVariable`s of type Real, numbering their value
/// references in the order they are written (the table at the head of
/// this module).
struct Variables<'w> {
    w: &'w mut Writer,
    vr: usize,
}

impl Variables<'_> {
    fn real(
        &mut self,
        name: &str,
        description: &str,
        attrs: &[(&str, &str)],
        real: Vec<(&str, String)>,
    ) {
        let vr = self.vr;
        self.w.comment(&format!("index {}", vr + 1));
        let mut a: Vec<(&str, String)> = vec![
            ("name", name.to_string()),
            ("valueReference", vr.to_string()),
        ];
        if !description.is_empty() {
            a.push(("description", description.to_string()));
        }
        a.extend(attrs.iter().map(|(k, v)| (*k, v.to_string())));
        self.w.open("ScalarVariable", &a);
        self.w.empty("Real", &real);
        self.w.close();
        self.vr += 1;
    }
}

/// The `unit` attribute, if there is a unit.
fn unit_attribute(u: &Option<String>) -> Vec<(&'static str, String)> {
    u.iter().map(|u| ("unit", u.clone())).collect()
}

/// `ModelVariables`, in value-reference order.
fn model_variables(w: &mut Writer, layout: &Layout, h: &Header<'_>, ix: &Indices) {
    w.open("ModelVariables", &[]);
    let mut v = Variables { w: &mut *w, vr: 0 };
    parameter_variables(&mut v, layout);
    if ix.vrs.substep.is_some() {
        substep_variable(&mut v, h.substep);
    }
    input_variables(&mut v, layout);
    state_variables(&mut v, layout, ix);
    output_variables(&mut v, layout);
    debug_assert_eq!(v.vr, ix.vrs.end);
    w.close();
}

/// Parameters given by a number have it as their start value; those
/// given by other parameters are calculated by the FMU.
fn parameter_variables(v: &mut Variables<'_>, layout: &Layout) {
    for p in &layout.params {
        if p.calculated {
            v.real(
                &p.var.name,
                &p.var.description,
                &[
                    ("causality", "calculatedParameter"),
                    ("variability", "tunable"),
                    ("initial", "calculated"),
                ],
                unit_attribute(&p.var.unit),
            );
        } else {
            let mut real = unit_attribute(&p.var.unit);
            real.insert(0, ("start", double(p.value)));
            v.real(
                &p.var.name,
                &p.var.description,
                &[
                    ("causality", "parameter"),
                    ("variability", "tunable"),
                    ("initial", "exact"),
                ],
                real,
            );
        }
    }
}

fn substep_variable(v: &mut Variables<'_>, substep: f64) {
    v.real(
        SUBSTEP,
        "Co-Simulation: largest internal RK4 step (s); each fmi2DoStep takes equal substeps no longer than this",
        &[
            ("causality", "parameter"),
            ("variability", "tunable"),
            ("initial", "exact"),
        ],
        vec![
            ("start", double(substep)),
            ("unit", "s".into()),
            ("min", "0.0".into()),
        ],
    );
}

fn input_variables(v: &mut Variables<'_>, layout: &Layout) {
    for i in &layout.inputs {
        let mut real = vec![("start", "0.0".to_string())];
        real.extend(unit_attribute(&i.unit));
        v.real(
            &i.name,
            &i.description,
            &[("causality", "input"), ("variability", "continuous")],
            real,
        );
    }
}

/// The states (outputs, so that a master can read them), then their
/// derivatives, each naming its state.
fn state_variables(v: &mut Variables<'_>, layout: &Layout, ix: &Indices) {
    for s in &layout.states {
        v.real(
            &s.name,
            &s.description,
            &[
                ("causality", "output"),
                ("variability", "continuous"),
                ("initial", "exact"),
            ],
            vec![("start", double(s.start))],
        );
    }
    for (k, s) in layout.states.iter().enumerate() {
        v.real(
            &derivative_name(&s.name),
            &format!("time derivative of {}", s.name),
            &[
                ("causality", "local"),
                ("variability", "continuous"),
                ("initial", "calculated"),
            ],
            vec![("derivative", ix.state(k).to_string())],
        );
    }
}

/// The signals (outputs), the bond variables (locals), then the held
/// values of the sampled signals (discrete outputs).
fn output_variables(v: &mut Variables<'_>, layout: &Layout) {
    for (k, o) in layout.outputs.iter().enumerate() {
        let causality = if k < layout.n_signals {
            "output"
        } else {
            "local"
        };
        v.real(
            &o.name,
            &o.description,
            &[
                ("causality", causality),
                ("variability", "continuous"),
                ("initial", "calculated"),
            ],
            unit_attribute(&o.unit),
        );
    }
    for x in &layout.sampled {
        v.real(
            &x.var.name,
            &x.var.description,
            &[
                ("causality", "output"),
                ("variability", "discrete"),
                ("initial", "calculated"),
            ],
            unit_attribute(&x.var.unit),
        );
    }
}

/// `ModelStructure`: outputs, derivatives and initial unknowns with
/// their dependencies.
fn model_structure(w: &mut Writer, layout: &Layout, ix: &Indices) {
    w.open("ModelStructure", &[]);
    outputs(w, layout, ix);
    derivatives(w, layout, ix);
    initial_unknowns(w, layout, ix);
    w.close();
}

fn outputs(w: &mut Writer, layout: &Layout, ix: &Indices) {
    let vrs = &ix.vrs;
    let n_out = layout.states.len() + layout.n_signals + layout.sampled.len();
    if n_out == 0 {
        return;
    }
    w.open("Outputs", &[]);
    for k in 0..layout.states.len() {
        w.empty(
            "Unknown",
            &[
                ("index", ix.state(k).to_string()),
                ("dependencies", ix.state(k).to_string()),
            ],
        );
    }
    for k in 0..layout.n_signals {
        w.empty(
            "Unknown",
            &[
                ("index", Indices::of(vrs.out + k).to_string()),
                ("dependencies", ix.list(&layout.output_deps[k], false)),
            ],
        );
    }
    // A held value changes at samples only, from whatever the sample
    // reads: no dependencies given (it depends on all knowns).
    for k in 0..layout.sampled.len() {
        w.empty(
            "Unknown",
            &[("index", Indices::of(vrs.held + k).to_string())],
        );
    }
    w.close();
}

fn derivatives(w: &mut Writer, layout: &Layout, ix: &Indices) {
    if layout.states.is_empty() {
        return;
    }
    w.open("Derivatives", &[]);
    for k in 0..layout.states.len() {
        w.empty(
            "Unknown",
            &[
                ("index", Indices::of(ix.vrs.der + k).to_string()),
                ("dependencies", ix.list(&layout.rate_deps[k], false)),
            ],
        );
    }
    w.close();
}

/// Initial unknowns, by ascending index: calculated parameters, the
/// derivatives, the signals, the held values; they depend on inputs,
/// states and parameters (all `exact`). What reads a held value depends
/// on whatever its first sample read: no list (all knowns).
fn initial_unknowns(w: &mut Writer, layout: &Layout, ix: &Indices) {
    let vrs = &ix.vrs;
    let initial_deps = |d: &Deps| (!d.held).then(|| ix.list(d, true));
    let mut initial: Vec<(usize, Option<String>)> = Vec::new();
    for (c, &(i, _)) in layout.calculated.iter().enumerate() {
        initial.push((ix.param(i), initial_deps(&layout.calculated_deps[c])));
    }
    for k in 0..layout.states.len() {
        initial.push((Indices::of(vrs.der + k), initial_deps(&layout.rate_deps[k])));
    }
    for k in 0..layout.n_signals {
        initial.push((
            Indices::of(vrs.out + k),
            initial_deps(&layout.output_deps[k]),
        ));
    }
    for k in 0..layout.sampled.len() {
        initial.push((Indices::of(vrs.held + k), None));
    }
    initial.sort();
    if initial.is_empty() {
        return;
    }
    w.open("InitialUnknowns", &[]);
    for (index, deps) in initial {
        let mut attrs = vec![("index", index.to_string())];
        if let Some(d) = deps {
            attrs.push(("dependencies", d));
        }
        w.empty("Unknown", &attrs);
    }
    w.close();
}

#[cfg(test)]
mod tests {
    use super::structured;

    #[test]
    fn structured_names() {
        for n in [
            "M",
            "car.I1.p",
            "der(car.I1.p)",
            "b_3.e",
            "bondcell.substep",
        ] {
            assert!(structured(n), "{n}");
        }
        for n in ["", "a..b", "1a", "der(x", "a b", "a.", "x-y"] {
            assert!(!structured(n), "{n}");
        }
    }
}
