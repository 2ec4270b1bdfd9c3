//! Syntax tree → [`GraphBuilder`](bondcell_graph::GraphBuilder) → [`Draft`].
//!
//! Sub-model instances are expanded inline ([`expand`], [`instance`]): the
//! declarations of the model are repeated with every name they declare
//! prefixed by `instance.`. Their expressions are not rewritten: each goes
//! to the builder as its parsed syntax tree, placed at its text in the file
//! and scoped to the instance's prefix, so that the builder's errors point
//! into the file as they are.
//!
//! Names are checked here ([`names`], [`endpoints`]), before the builder
//! runs, so that the usual mistakes get a precise position and a hint (a
//! signal where a power bond needs an element, a bond to an instance's
//! inside rather than to one of its ports, a name declared twice); the
//! builder's own checks (bond counts, law forms, signals into unmodulated
//! elements, circular definitions) are converted afterwards
//! ([`graph_errors`]).

pub(crate) mod assemble;
pub(crate) mod endpoints;
pub(crate) mod expand;
pub(crate) mod flat;
pub(crate) mod graph_errors;
pub(crate) mod instance;
pub(crate) mod names;

use std::collections::{HashMap, HashSet};

use bondcell_expr::Span;

use crate::diagnostic::Diagnostic;
use crate::draft::{DeclaredParameter, Draft};
use crate::model::{InstanceInfo, SignalInfo};
use crate::parser::MAX_ERRORS;
use crate::source::SourceFile;
use crate::syntax::{File, ModelDef};
use flat::{Flat, FlatSignal, FlatSource};
use names::Entry;

/// Sub-models may nest this deep (an instance inside an instance …).
pub const MAX_NESTING: usize = 16;

/// At most this many sub-model instances in one model.
pub const MAX_INSTANCES: usize = 1000;

/// At most this many declarations after expanding the instances.
pub const MAX_DECLARATIONS: usize = 1_000_000;

pub(crate) struct Lowerer<'f> {
    pub(crate) src: &'f SourceFile,
    pub(crate) models: HashMap<&'f str, &'f ModelDef>,
    pub(crate) diags: Vec<Diagnostic>,
    /// Every declared name by full name.
    pub(crate) registry: HashMap<String, Entry>,
    pub(crate) flat: Flat,
    pub(crate) instances: Vec<InstanceInfo>,
    /// Full names that expressions use.
    pub(crate) used: HashSet<String>,
    pub(crate) used_models: HashSet<String>,
    count: usize,
    pub(crate) too_big: bool,
}

/// Lower a parsed file. `diags` holds the parser's warnings, if any.
pub(crate) fn lower(
    file: &File,
    source: SourceFile,
    diags: Vec<Diagnostic>,
) -> Result<Draft, Vec<Diagnostic>> {
    let mut l = Lowerer {
        src: &source,
        models: HashMap::new(),
        diags,
        registry: HashMap::new(),
        flat: Flat::default(),
        instances: Vec::new(),
        used: HashSet::new(),
        used_models: HashSet::new(),
        count: 0,
        too_big: false,
    };
    l.define_models(file);
    let mut stack = Vec::new();
    l.expand(&file.decls, None, Vec::new(), "".into(), &mut stack);
    let assembled = match l.has_errors() {
        true => None,
        false => l.assemble(),
    };
    let Some(assembled) = assembled else {
        let mut errs = l.diags;
        sort_and_dedup(&mut errs);
        return Err(errs);
    };
    let unused = l.unused();
    let Lowerer {
        flat,
        instances,
        diags,
        ..
    } = l;
    let parameters = flat
        .params
        .iter()
        .zip(assembled.parameters)
        .map(|(p, id)| DeclaredParameter {
            name: p.name.clone(),
            unit: p.unit.clone(),
            span: p.span,
            id,
        })
        .collect();
    let info = |s: &FlatSignal| SignalInfo {
        name: s.name.clone(),
        unit: s.unit.clone(),
        span: s.span,
    };
    let is_input = |s: &&FlatSignal| matches!(s.source, FlatSource::Input);
    Ok(Draft {
        builder: assembled.builder,
        parameters,
        inputs: flat.signals.iter().filter(is_input).map(info).collect(),
        signals: flat
            .signals
            .iter()
            .filter(|s| !is_input(s))
            .map(info)
            .collect(),
        element_units: flat
            .elements
            .iter()
            .filter_map(|e| Some((e.name.clone(), e.unit.clone()?, e.span)))
            .collect(),
        inits: flat.inits,
        instances,
        unused,
        warnings: diags,
        source,
    })
}

/// Sort by position (errors without one last) and drop repeats (the body
/// of a model used twice gives its errors twice).
pub(crate) fn sort_and_dedup(d: &mut Vec<Diagnostic>) {
    let mut seen = HashSet::new();
    d.retain(|x| seen.insert((x.span.map(|s| (s.start, s.end)), x.message.clone())));
    d.sort_by_key(|x| (x.span.is_none(), x.span.map_or(0, |s| s.start)));
}

impl<'f> Lowerer<'f> {
    /// The sub-models by name; a name defined twice is an error.
    fn define_models(&mut self, file: &'f File) {
        for m in &file.models {
            if let Some(first) = self.models.get(m.name.name.as_str()) {
                let note = format!("first defined at {}", self.locate(first.name.span));
                self.diags.push(
                    Diagnostic::error(format!("model `{}` is defined twice", m.name.name))
                        .at(m.name.span)
                        .label("second definition")
                        .note(note),
                );
            } else {
                self.models.insert(&m.name.name, m);
            }
        }
    }

    pub(crate) fn error(&mut self, d: Diagnostic) {
        let errors = self.diags.iter().filter(|d| d.is_error()).count();
        if errors < MAX_ERRORS {
            self.diags.push(d);
        } else if errors == MAX_ERRORS {
            self.diags.push(Diagnostic::error(format!(
                "too many errors; stopped after {MAX_ERRORS}"
            )));
        }
    }

    pub(crate) fn has_errors(&self) -> bool {
        self.diags.iter().any(Diagnostic::is_error)
    }

    pub(crate) fn locate(&self, span: Span) -> String {
        self.src.locate(span.start)
    }

    /// Count one more declaration; false (and an error, once) past
    /// [`MAX_DECLARATIONS`].
    pub(crate) fn grow(&mut self, span: Span) -> bool {
        self.count += 1;
        if self.count > MAX_DECLARATIONS {
            if !self.too_big {
                self.too_big = true;
                self.error(
                    Diagnostic::error(format!("the model expands to more than {MAX_DECLARATIONS} declarations"))
                        .at(span)
                        .note("sub-model instances multiply: check for instances that use each other many times over"),
                );
            }
            return false;
        }
        true
    }

    /// Warnings for parameters, inputs, tables and models never used.
    fn unused(&self) -> Vec<Diagnostic> {
        let short = |name: &str| name.rsplit('.').next().unwrap_or(name).to_string();
        let never = |what: &str, name: &str, span: Span| {
            Diagnostic::warning(format!("{what} `{}` is never used", short(name)))
                .at(span)
                .label("unused")
        };
        let mut out = Vec::new();
        for p in &self.flat.params {
            if !self.used.contains(&p.name) {
                out.push(never("parameter", &p.name, p.span));
            }
        }
        for s in self
            .flat
            .signals
            .iter()
            .filter(|s| matches!(s.source, FlatSource::Input))
        {
            if !self.used.contains(&s.name) {
                out.push(never("input", &s.name, s.span));
            }
        }
        for t in &self.flat.tables {
            if !self.used.contains(&t.name) {
                out.push(never("table", &t.name, t.span));
            }
        }
        let mut models: Vec<&&ModelDef> = self
            .models
            .values()
            .filter(|m| !self.used_models.contains(&m.name.name))
            .collect();
        models.sort_by_key(|m| m.span.start);
        for m in models {
            out.push(
                Diagnostic::warning(format!("model `{}` is never used", m.name.name))
                    .at(m.name.span)
                    .label("no `use`")
                    .note("the body of a model is checked only where it is instantiated"),
            );
        }
        out
    }
}
