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
    let vrs = Vrs::new(layout, h.kind);
    let ix = Indices { vrs };
    let mut all_names = layout.names();
    if vrs.substep.is_some() {
        all_names.push(SUBSTEP.into());
    }
    let convention = if all_names.iter().all(|n| structured(n)) {
        "structured"
    } else {
        "flat"
    };

    let directional = if layout.jacobian.is_some() {
        "true"
    } else {
        "false"
    };
    let mut w = Writer::new();
    w.open(
        "fmiModelDescription",
        &[
            ("fmiVersion", "2.0".into()),
            ("modelName", h.model_name.into()),
            ("guid", h.guid.into()),
            ("description", h.description.into()),
            (
                "generationTool",
                format!("bondcell-fmu {}", env!("CARGO_PKG_VERSION")),
            ),
            ("variableNamingConvention", convention.into()),
            (
                "numberOfEventIndicators",
                layout.switching.len().to_string(),
            ),
        ],
    );
    let sources = |w: &mut Writer| {
        w.open("SourceFiles", &[]);
        for f in h.sources {
            w.empty("File", &[("name", (*f).into())]);
        }
        w.close();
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
        sources(&mut w);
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
        sources(&mut w);
        w.close();
    }

    // Units: every unit text the model declares, with its base units
    // where the text is one of the known forms.
    let mut unit_names: BTreeSet<&str> = BTreeSet::new();
    unit_names.extend(layout.params.iter().filter_map(|p| p.var.unit.as_deref()));
    unit_names.extend(layout.inputs.iter().filter_map(|i| i.unit.as_deref()));
    unit_names.extend(layout.outputs.iter().filter_map(|o| o.unit.as_deref()));
    unit_names.extend(layout.sampled.iter().filter_map(|x| x.var.unit.as_deref()));
    if vrs.substep.is_some() {
        unit_names.insert("s");
    }
    if !unit_names.is_empty() {
        w.open("UnitDefinitions", &[]);
        for u in &unit_names {
            match units::parse(u) {
                Some(b) => {
                    w.open("Unit", &[("name", (*u).into())]);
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
                None => w.empty("Unit", &[("name", (*u).into())]),
            }
        }
        w.close();
    }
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
    w.empty("DefaultExperiment", &[("startTime", "0.0".into())]);

    w.open("ModelVariables", &[]);
    let mut vr = 0usize;
    let mut var = |w: &mut Writer,
                   name: &str,
                   description: &str,
                   attrs: &[(&str, &str)],
                   real: Vec<(&str, String)>| {
        w.comment(&format!("index {}", vr + 1));
        let mut a: Vec<(&str, String)> = vec![
            ("name", name.to_string()),
            ("valueReference", vr.to_string()),
        ];
        if !description.is_empty() {
            a.push(("description", description.to_string()));
        }
        a.extend(attrs.iter().map(|(k, v)| (*k, v.to_string())));
        w.open("ScalarVariable", &a);
        w.empty("Real", &real);
        w.close();
        vr += 1;
    };
    let unit = |u: &Option<String>| -> Vec<(&'static str, String)> {
        u.iter().map(|u| ("unit", u.clone())).collect()
    };
    for p in &layout.params {
        if p.calculated {
            var(
                &mut w,
                &p.var.name,
                &p.var.description,
                &[
                    ("causality", "calculatedParameter"),
                    ("variability", "tunable"),
                    ("initial", "calculated"),
                ],
                unit(&p.var.unit),
            );
        } else {
            let mut real = unit(&p.var.unit);
            real.insert(0, ("start", double(p.value)));
            var(
                &mut w,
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
    if vrs.substep.is_some() {
        var(
            &mut w,
            SUBSTEP,
            "Co-Simulation: largest internal RK4 step (s); each fmi2DoStep takes equal substeps no longer than this",
            &[
                ("causality", "parameter"),
                ("variability", "tunable"),
                ("initial", "exact"),
            ],
            vec![
                ("start", double(h.substep)),
                ("unit", "s".into()),
                ("min", "0.0".into()),
            ],
        );
    }
    for i in &layout.inputs {
        let mut real = vec![("start", "0.0".to_string())];
        real.extend(unit(&i.unit));
        var(
            &mut w,
            &i.name,
            &i.description,
            &[("causality", "input"), ("variability", "continuous")],
            real,
        );
    }
    for s in &layout.states {
        var(
            &mut w,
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
        var(
            &mut w,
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
    for (k, o) in layout.outputs.iter().enumerate() {
        let causality = if k < layout.n_signals {
            "output"
        } else {
            "local"
        };
        var(
            &mut w,
            &o.name,
            &o.description,
            &[
                ("causality", causality),
                ("variability", "continuous"),
                ("initial", "calculated"),
            ],
            unit(&o.unit),
        );
    }
    for x in &layout.sampled {
        var(
            &mut w,
            &x.var.name,
            &x.var.description,
            &[
                ("causality", "output"),
                ("variability", "discrete"),
                ("initial", "calculated"),
            ],
            unit(&x.var.unit),
        );
    }
    debug_assert_eq!(vr, vrs.end);
    w.close();

    // Model structure.
    w.open("ModelStructure", &[]);
    let n_out = layout.states.len() + layout.n_signals + layout.sampled.len();
    if n_out > 0 {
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
    if !layout.states.is_empty() {
        w.open("Derivatives", &[]);
        for k in 0..layout.states.len() {
            w.empty(
                "Unknown",
                &[
                    ("index", Indices::of(vrs.der + k).to_string()),
                    ("dependencies", ix.list(&layout.rate_deps[k], false)),
                ],
            );
        }
        w.close();
    }
    // Initial unknowns, by ascending index: calculated parameters, the
    // derivatives, the signals, the held values; they depend on inputs,
    // states and parameters (all `exact`). What reads a held value depends
    // on whatever its first sample read: no list (all knowns).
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
    if !initial.is_empty() {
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
    w.close();
    w.close();
    w.finish()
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
