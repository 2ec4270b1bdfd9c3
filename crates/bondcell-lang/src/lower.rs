//! Syntax tree → [`GraphBuilder`] → [`Model`].
//!
//! Sub-model instances are expanded inline: the declarations of the model
//! are repeated with every name they declare prefixed by `instance.`, and
//! the names inside their expressions rewritten to match. A rewritten text
//! no longer lines up with the file, so it is given to the builder at a
//! *virtual* offset past the end of the file; spans the builder reports
//! there are mapped back, piece by piece, to the original text.
//!
//! Names are checked here, before the builder runs, so that the usual
//! mistakes get a precise position and a hint (a signal where a power bond
//! needs an element, a bond to an instance's inside rather than to one of
//! its ports, a name declared twice); the builder's own checks (bond
//! counts, law forms, signals into unmodulated elements, circular
//! definitions) are converted afterwards.

use std::collections::{HashMap, HashSet};

use bondcell_expr::{Ast, AstKind, ExprError, ExprId, ExprPool, Func, Span};
use bondcell_graph::{ElementKind, GraphBuilder, GraphError, LawText, PortCount, SignalText};

use crate::diagnostic::Diagnostic;
use crate::model::{InitialState, InstanceInfo, Model, ParameterInfo, SignalInfo};
use crate::parser::{closest, kind_word, MAX_ERRORS};
use crate::source::SourceFile;
use crate::syntax::{Arg, Decl, DeclKind, Expr, File, Ident, LawForm, ModelDef, Sensor, SignalDef};

/// Sub-models may nest this deep (an instance inside an instance …).
pub const MAX_NESTING: usize = 16;

/// At most this many sub-model instances in one model.
pub const MAX_INSTANCES: usize = 1000;

/// At most this many declarations after expanding the instances.
pub const MAX_DECLARATIONS: usize = 100_000;

const PORT_VARIABLES: [&str; 5] = ["e", "f", "p", "q", "t"];
const FUNCTIONS: [&str; 8] = ["min", "max", "pow", "if", "sat", "clamp", "integ", "sample"];
const FUNCTIONS_NOTE: &str = "the functions are sqrt, sin, cos, tan, atan, tanh, exp, ln, abs, sign, min, max, pow, if(c, a, b) and sat(x, lo, hi); a whole signal may be integ(rate, start) or sample(value, period, start); tables are declared with `table`";

fn is_function(name: &str) -> bool {
    Func::from_name(name).is_some() || FUNCTIONS.contains(&name)
}

/// What a name stands for.
#[derive(Clone, PartialEq, Debug)]
enum What {
    Param,
    Input,
    Signal,
    Table,
    Element(ElementKind),
    Instance { model: String },
    Port,
    Bond,
}

impl What {
    fn describe(&self) -> String {
        match self {
            What::Param => "a parameter".into(),
            What::Input => "an input signal".into(),
            What::Signal => "a signal".into(),
            What::Table => "a table".into(),
            What::Element(k) => format!("an element ({})", describe_kind(*k)),
            What::Instance { model, .. } => format!("an instance of model `{model}`"),
            What::Port => "a port".into(),
            What::Bond => "the name of a bond".into(),
        }
    }

    fn is_value(&self) -> bool {
        matches!(self, What::Param | What::Input | What::Signal)
    }
}

fn describe_kind(k: ElementKind) -> String {
    match k {
        ElementKind::Zero => "0-junction".into(),
        ElementKind::One => "1-junction".into(),
        k => k.symbol().into(),
    }
}

#[derive(Clone, Debug)]
struct Local {
    what: What,
    span: Span,
}

#[derive(Clone, Debug)]
struct Entry {
    what: What,
    /// Ports: the element they resolve to.
    target: Option<String>,
}

/// A name used in an expression, to check once the scope is complete.
struct Ref {
    name: String,
    span: Span,
    call: bool,
}

struct Scope<'f> {
    prefix: String,
    locals: HashMap<String, Local>,
    model: Option<&'f ModelDef>,
    refs: Vec<Ref>,
    /// Resolved ports of this scope: port name → element.
    ports: HashMap<String, String>,
}

/// Expression text for the builder, at a real or virtual offset.
#[derive(Clone, Debug)]
struct FlatText {
    text: String,
    offset: usize,
}

#[derive(Clone, Debug)]
enum FlatValue {
    Number(f64),
    Text(FlatText),
}

struct FlatParam {
    name: String,
    value: FlatValue,
    span: Span,
    unit: Option<String>,
}

enum SensorTarget {
    Element(String),
    Bond(String),
}

enum FlatSource {
    Input,
    Expr(FlatText),
    Sensor {
        sensor: Sensor,
        target: Option<SensorTarget>,
        span: Span,
    },
}

struct FlatSignal {
    name: String,
    source: FlatSource,
    span: Span,
    unit: Option<String>,
}

struct FlatElement {
    name: String,
    kind: ElementKind,
    law: Option<(LawForm, FlatText)>,
    span: Span,
}

struct FlatBond {
    name: Option<String>,
    tail: String,
    head: String,
    tail_span: Span,
    head_span: Span,
    span: Span,
}

struct FlatTable {
    name: String,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Option<Vec<Vec<f64>>>,
    span: Span,
}

struct FlatInit {
    element: String,
    expr: Expr,
    prefix: String,
}

/// A piece of a rewritten text: `rw..rw+rw_len` in the rewritten text came
/// from `orig..orig+orig_len` in the original (a renamed name when
/// `renamed`, else the same bytes).
#[derive(Clone, Copy, Debug)]
struct Piece {
    rw: usize,
    rw_len: usize,
    orig: usize,
    orig_len: usize,
    renamed: bool,
}

/// A rewritten text placed at a virtual offset.
struct Region {
    base: usize,
    len: usize,
    /// Offset of the original text in the file.
    file_start: usize,
    pieces: Vec<Piece>,
}

impl Region {
    fn map(&self, rel: usize, is_end: bool) -> usize {
        for p in &self.pieces {
            let inside = if is_end {
                rel > p.rw && rel <= p.rw + p.rw_len
            } else {
                rel >= p.rw && rel < p.rw + p.rw_len
            };
            if inside {
                return if !p.renamed {
                    p.orig + (rel - p.rw)
                } else if is_end {
                    p.orig + p.orig_len
                } else {
                    p.orig
                };
            }
        }
        self.pieces
            .last()
            .map_or(0, |p| if rel == 0 { 0 } else { p.orig + p.orig_len })
    }
}

/// A sensor signal whose target is resolved once the scope is complete.
struct PendingSensor {
    index: usize,
    sensor: Sensor,
    target: Ident,
}

struct Lowerer<'f> {
    src: &'f SourceFile,
    models: HashMap<&'f str, &'f ModelDef>,
    diags: Vec<Diagnostic>,
    registry: HashMap<String, Entry>,
    params: Vec<FlatParam>,
    signals: Vec<FlatSignal>,
    elements: Vec<FlatElement>,
    bonds: Vec<FlatBond>,
    tables: Vec<FlatTable>,
    inits: Vec<FlatInit>,
    regions: Vec<Region>,
    next_virtual: usize,
    instances: Vec<InstanceInfo>,
    used: HashSet<String>,
    used_models: HashSet<String>,
    count: usize,
    too_big: bool,
}

/// Lower a parsed file. `diags` holds the parser's warnings, if any.
pub(crate) fn lower(
    file: &File,
    source: SourceFile,
    diags: Vec<Diagnostic>,
) -> Result<Model, Vec<Diagnostic>> {
    let mut l = Lowerer {
        src: &source,
        models: HashMap::new(),
        diags,
        registry: HashMap::new(),
        params: Vec::new(),
        signals: Vec::new(),
        elements: Vec::new(),
        bonds: Vec::new(),
        tables: Vec::new(),
        inits: Vec::new(),
        regions: Vec::new(),
        next_virtual: source.text().len() + 1,
        instances: Vec::new(),
        used: HashSet::new(),
        used_models: HashSet::new(),
        count: 0,
        too_big: false,
    };
    for m in &file.models {
        if let Some(first) = l.models.get(m.name.name.as_str()) {
            let note = format!("first defined at {}", source.locate(first.name.span.start));
            l.diags.push(
                Diagnostic::error(format!("model `{}` is defined twice", m.name.name))
                    .at(m.name.span)
                    .label("second definition")
                    .note(note),
            );
        } else {
            l.models.insert(&m.name.name, m);
        }
    }
    let mut stack = Vec::new();
    l.expand(&file.decls, None, Vec::new(), String::new(), &mut stack);
    let built = l.finish();
    let Lowerer { mut diags, .. } = l;
    match built {
        Ok(model) => {
            diags.retain(|d| !d.is_error());
            let mut model = model;
            model.warnings.extend(diags);
            sort_and_dedup(&mut model.warnings);
            Ok(Model { source, ..model })
        }
        Err(mut errs) => {
            errs.extend(diags);
            sort_and_dedup(&mut errs);
            Err(errs)
        }
    }
}

/// Sort by position (errors without one last) and drop repeats (the body
/// of a model used twice gives its errors twice).
pub(crate) fn sort_and_dedup(d: &mut Vec<Diagnostic>) {
    let mut seen = HashSet::new();
    d.retain(|x| seen.insert((x.span.map(|s| (s.start, s.end)), x.message.clone())));
    d.sort_by_key(|x| (x.span.is_none(), x.span.map_or(0, |s| s.start)));
}

impl<'f> Lowerer<'f> {
    fn error(&mut self, d: Diagnostic) {
        let errors = self.diags.iter().filter(|d| d.is_error()).count();
        if errors < MAX_ERRORS {
            self.diags.push(d);
        } else if errors == MAX_ERRORS {
            self.diags.push(Diagnostic::error(format!(
                "too many errors; stopped after {MAX_ERRORS}"
            )));
        }
    }

    fn has_errors(&self) -> bool {
        self.diags.iter().any(Diagnostic::is_error)
    }

    fn locate(&self, span: Span) -> String {
        self.src.locate(span.start)
    }

    fn grow(&mut self, span: Span) -> bool {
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

    // ----- names ------------------------------------------------------------

    fn declare(&mut self, scope: &mut Scope<'f>, id: &Ident, what: What) {
        if let Some(first) = scope.locals.get(&id.name) {
            let note = format!(
                "`{}` is first declared as {} at {}",
                id.name,
                first.what.describe(),
                self.locate(first.span)
            );
            self.error(
                Diagnostic::error(format!("`{}` is declared twice", id.name))
                    .at(id.span)
                    .label("second declaration")
                    .note(note)
                    .note("elements, parameters, signals, tables, ports, instances and named bonds share one namespace"),
            );
            return;
        }
        scope.locals.insert(
            id.name.clone(),
            Local {
                what: what.clone(),
                span: id.span,
            },
        );
        self.registry.insert(
            format!("{}{}", scope.prefix, id.name),
            Entry { what, target: None },
        );
    }

    /// Walk an expression: record the names it uses and rename them for the
    /// scope's prefix.
    fn rewrite(&mut self, scope: &mut Scope<'f>, e: &Expr) -> FlatText {
        let mut renames: Vec<(Span, String)> = Vec::new();
        let mut stack: Vec<&Ast> = vec![&e.ast];
        while let Some(a) = stack.pop() {
            match &a.kind {
                AstKind::Number(_) => {}
                AstKind::Name(n) => {
                    if PORT_VARIABLES.contains(&n.as_str()) {
                        continue;
                    }
                    scope.refs.push(Ref {
                        name: n.clone(),
                        span: a.span.shifted(e.span.start),
                        call: false,
                    });
                    renames.push((a.span, format!("{}{n}", scope.prefix)));
                }
                AstKind::Neg(x) | AstKind::Not(x) => stack.push(x),
                AstKind::Binary(_, x, y) => {
                    stack.push(x);
                    stack.push(y);
                }
                AstKind::Call {
                    name,
                    name_span,
                    args,
                } => {
                    if is_function(name) {
                        stack.extend(args.iter());
                        continue;
                    }
                    if let Some(sensor) = ["effort", "flow", "state"].iter().find(|s| **s == name) {
                        self.error(
                            Diagnostic::error(format!("`{sensor}(…)` cannot be used inside an expression"))
                                .at(a.span.shifted(e.span.start))
                                .label("a sensor")
                                .note(format!("declare it as a signal of its own, `signal x = {sensor}(…)`, and use `x`")),
                        );
                        continue;
                    }
                    stack.extend(args.iter());
                    scope.refs.push(Ref {
                        name: name.clone(),
                        span: name_span.shifted(e.span.start),
                        call: true,
                    });
                    renames.push((*name_span, format!("{}{name}", scope.prefix)));
                }
            }
        }
        if scope.prefix.is_empty() || renames.is_empty() {
            return FlatText {
                text: e.text.clone(),
                offset: e.span.start,
            };
        }
        renames.sort_by_key(|(s, _)| s.start);
        let mut text = String::with_capacity(e.text.len() + renames.len() * scope.prefix.len());
        let mut pieces = Vec::new();
        let mut cursor = 0;
        for (span, new) in renames {
            if span.start < cursor || span.end > e.text.len() {
                continue;
            }
            if span.start > cursor {
                pieces.push(Piece {
                    rw: text.len(),
                    rw_len: span.start - cursor,
                    orig: cursor,
                    orig_len: span.start - cursor,
                    renamed: false,
                });
                text.push_str(&e.text[cursor..span.start]);
            }
            pieces.push(Piece {
                rw: text.len(),
                rw_len: new.len(),
                orig: span.start,
                orig_len: span.end - span.start,
                renamed: true,
            });
            text.push_str(&new);
            cursor = span.end;
        }
        if cursor < e.text.len() {
            pieces.push(Piece {
                rw: text.len(),
                rw_len: e.text.len() - cursor,
                orig: cursor,
                orig_len: e.text.len() - cursor,
                renamed: false,
            });
            text.push_str(&e.text[cursor..]);
        }
        let base = self.next_virtual;
        self.next_virtual += text.len() + 1;
        self.regions.push(Region {
            base,
            len: text.len(),
            file_start: e.span.start,
            pieces,
        });
        FlatText { text, offset: base }
    }

    fn value(&mut self, scope: &mut Scope<'f>, e: &Expr) -> FlatValue {
        match e.as_number() {
            Some(v) => FlatValue::Number(v),
            None => FlatValue::Text(self.rewrite(scope, e)),
        }
    }

    /// What `name` (possibly dotted into an instance) stands for in `scope`.
    fn lookup(&self, scope: &Scope<'f>, name: &str) -> Option<(What, String)> {
        let full = format!("{}{name}", scope.prefix);
        match name.split_once('.') {
            None => scope.locals.get(name).map(|l| (l.what.clone(), full)),
            Some((head, _)) => match scope.locals.get(head) {
                Some(Local {
                    what: What::Instance { .. },
                    ..
                }) => self.registry.get(&full).map(|e| (e.what.clone(), full)),
                _ => None,
            },
        }
    }

    /// The ports of an instance, by full name.
    fn ports_of(&self, instance: &str) -> Vec<String> {
        let prefix = format!("{instance}.");
        let mut v: Vec<String> = self
            .registry
            .iter()
            .filter(|(n, e)| {
                e.what == What::Port
                    && n.strip_prefix(&prefix)
                        .is_some_and(|rest| !rest.contains('.'))
            })
            .map(|(n, _)| format!("`{n}`"))
            .collect();
        v.sort();
        v
    }

    fn ports_note(&self, instance: &str, model: &str) -> String {
        let ports = self.ports_of(instance);
        if ports.is_empty() {
            format!("model `{model}` declares no port: add `port name = element` to it")
        } else {
            format!("the ports of `{instance}` are {}", ports.join(", "))
        }
    }

    fn suggest(
        &self,
        scope: &Scope<'f>,
        name: &str,
        keep: impl Fn(&What) -> bool,
    ) -> Option<String> {
        let candidates: Vec<&str> = scope
            .locals
            .iter()
            .filter(|(_, l)| keep(&l.what))
            .map(|(n, _)| n.as_str())
            .collect();
        closest(name, candidates).map(|c| format!("did you mean `{c}`?"))
    }

    /// The element a bond end (or a port) names: a local element, one of
    /// this scope's ports, or a port of a local instance.
    fn endpoint(&mut self, scope: &Scope<'f>, id: &Ident) -> Option<String> {
        let name = &id.name;
        match self.lookup(scope, name) {
            Some((What::Element(_), full)) if !name.contains('.') => Some(full),
            Some((What::Port, full)) => match name.contains('.') {
                true => self.registry.get(&full).and_then(|e| e.target.clone()),
                false => scope.ports.get(name).cloned(),
            },
            Some((w @ (What::Param | What::Input | What::Signal), _)) => {
                let what = w.describe();
                let note = if w == What::Param {
                    "parameters are numbers for laws; power bonds join elements".to_string()
                } else {
                    format!("a signal carries information, not power: a modulated element (MSe, MSf, MTF, MGY) reads it in its law, as in `MSe src = {name}`")
                };
                self.error(
                    Diagnostic::error(format!("`{name}` is {what}, not an element"))
                        .at(id.span)
                        .label("a power bond needs an element here")
                        .note(note),
                );
                None
            }
            Some((What::Instance { model, .. }, full)) => {
                let note = self.ports_note(&full, &model);
                self.error(
                    Diagnostic::error(format!(
                        "`{name}` is an instance of model `{model}`, not an element"
                    ))
                    .at(id.span)
                    .label("bond to one of its ports")
                    .note(note),
                );
                None
            }
            Some((What::Element(_) | What::Table | What::Bond, _)) | None if name.contains('.') => {
                self.dotted_endpoint_error(scope, id);
                None
            }
            Some((w, _)) => {
                self.error(
                    Diagnostic::error(format!("`{name}` is {}, not an element", w.describe()))
                        .at(id.span)
                        .label("a power bond needs an element here"),
                );
                None
            }
            None => {
                let mut d = Diagnostic::error(format!("no element is named `{name}`"))
                    .at(id.span)
                    .label("unknown element");
                if let Some(s) =
                    self.suggest(scope, name, |w| matches!(w, What::Element(_) | What::Port))
                {
                    d = d.note(s);
                }
                self.error(d);
                None
            }
        }
    }

    fn dotted_endpoint_error(&mut self, scope: &Scope<'f>, id: &Ident) {
        let name = &id.name;
        let (head, rest) = name.split_once('.').unwrap_or((name, ""));
        match scope.locals.get(head).map(|l| l.what.clone()) {
            Some(What::Instance { model, .. }) => {
                let inst = format!("{}{head}", scope.prefix);
                let note = self.ports_note(&inst, &model);
                let d = match self
                    .registry
                    .get(&format!("{}{name}", scope.prefix))
                    .map(|e| e.what.clone())
                {
                    Some(What::Element(_)) => {
                        Diagnostic::error(format!("`{name}` is not a port of `{head}`"))
                            .at(id.span)
                            .label(format!("an element inside instance `{head}`"))
                            .note(note)
                            .note(format!(
                        "to bond to it, expose it in model `{model}` with `port name = {rest}`"
                    ))
                    }
                    Some(w) => Diagnostic::error(format!(
                        "`{name}` is {} of `{head}`, not a port",
                        w.describe()
                    ))
                    .at(id.span)
                    .label("not a port")
                    .note(note),
                    None => Diagnostic::error(format!(
                        "instance `{head}` of model `{model}` has no port `{rest}`"
                    ))
                    .at(id.span)
                    .label("unknown port")
                    .note(note),
                };
                self.error(d);
            }
            _ => {
                self.error(
                    Diagnostic::error(format!("no element is named `{name}`"))
                        .at(id.span)
                        .label("unknown element")
                        .note("dotted names refer to the ports of sub-model instances: `instance.port`"),
                );
            }
        }
    }

    fn check_refs(&mut self, scope: &mut Scope<'f>) {
        let refs = std::mem::take(&mut scope.refs);
        for r in refs {
            let found = self.lookup(scope, &r.name);
            let name = &r.name;
            match found {
                Some((w, full)) if w.is_value() && !r.call => {
                    self.used.insert(full);
                }
                Some((What::Table, full)) if r.call => {
                    self.used.insert(full);
                }
                Some((What::Table, full)) => {
                    self.used.insert(full);
                    self.error(
                        Diagnostic::error(format!("`{name}` is a table"))
                            .at(r.span)
                            .label("not a value")
                            .note(format!("call it with its argument: `{name}(x)`")),
                    );
                }
                Some((w, _)) if r.call => {
                    self.error(
                        Diagnostic::error(format!(
                            "`{name}` is {}, not a function or a table",
                            w.describe()
                        ))
                        .at(r.span)
                        .label("called here")
                        .note(FUNCTIONS_NOTE),
                    );
                }
                Some((w @ (What::Element(_) | What::Bond | What::Port), _)) => {
                    let what = w.describe();
                    self.error(
                        Diagnostic::error(format!("`{name}` is {what}, not a value"))
                            .at(r.span)
                            .label("laws use parameters, signals and the element's own e, f, p, q")
                            .note(format!("to use its effort or flow, sense it: `signal x = flow({name})`, and use `x`")),
                    );
                }
                Some((w, _)) => {
                    self.error(
                        Diagnostic::error(format!("`{name}` is {}, not a value", w.describe()))
                            .at(r.span)
                            .label("not a value")
                            .note("refer to what it contains as `instance.name`"),
                    );
                }
                None => self.unknown_ref(scope, &r),
            }
        }
    }

    fn unknown_ref(&mut self, scope: &Scope<'f>, r: &Ref) {
        let name = &r.name;
        if r.call {
            let mut d = Diagnostic::error(format!("unknown function `{name}`"))
                .at(r.span)
                .label("not a function or a table")
                .note(FUNCTIONS_NOTE);
            if let Some(s) = self.suggest(scope, name, |w| *w == What::Table) {
                d = d.note(s);
            }
            self.error(d);
            return;
        }
        if let Some((head, rest)) = name.split_once('.') {
            match scope.locals.get(head).map(|l| l.what.clone()) {
                Some(What::Element(_)) if ["e", "f", "p", "q"].contains(&rest) => {
                    let sensor = match rest {
                        "e" => "effort",
                        "f" => "flow",
                        _ => "state",
                    };
                    self.error(
                        Diagnostic::error(format!("laws cannot read the variable `{name}` directly"))
                            .at(r.span)
                            .label("another element's variable")
                            .note(format!("sense it: `signal x = {sensor}({head})`, and use `x` (in a modulated element)")),
                    );
                }
                Some(What::Instance { model, .. }) => {
                    self.error(Diagnostic::error(format!("instance `{head}` of model `{model}` has no parameter or signal `{rest}`")).at(r.span).label("unknown name"));
                }
                _ => {
                    self.error(
                        Diagnostic::error(format!("unknown name `{name}`"))
                            .at(r.span)
                            .label("not declared"),
                    );
                }
            }
            return;
        }
        let mut d = Diagnostic::error(format!("unknown name `{name}`"))
            .at(r.span)
            .label("not declared");
        if let Some(s) = self.suggest(scope, name, What::is_value) {
            d = d.note(s);
        }
        if let Some(m) = scope.model {
            d = d.note(format!(
                "a sub-model sees only its own declarations and parameters: to pass a value in, add it to the header, `model {}({name} = …)`",
                m.name.name
            ));
        }
        self.error(d);
    }

    // ----- expansion --------------------------------------------------------

    fn expand(
        &mut self,
        decls: &'f [Decl],
        model: Option<&'f ModelDef>,
        overrides: Vec<(String, FlatValue)>,
        prefix: String,
        stack: &mut Vec<&'f str>,
    ) {
        let mut scope = Scope {
            prefix,
            locals: HashMap::new(),
            model,
            refs: Vec::new(),
            ports: HashMap::new(),
        };
        // Every name first, so that declarations may come in any order.
        if let Some(m) = model {
            for p in &m.params {
                self.declare(&mut scope, &p.name, What::Param);
            }
        }
        for d in decls {
            let what = match &d.kind {
                DeclKind::Param { .. } => What::Param,
                DeclKind::Input { .. } => What::Input,
                DeclKind::Signal { .. } => What::Signal,
                DeclKind::Element { kind, .. } => What::Element(*kind),
                DeclKind::Table { .. } => What::Table,
                DeclKind::Port { .. } => What::Port,
                DeclKind::Use { model, .. } => What::Instance {
                    model: model.name.clone(),
                },
                DeclKind::Bond { .. } => What::Bond,
            };
            if let Some(id) = d.name() {
                self.declare(&mut scope, id, what);
            }
        }
        // Header parameters: the instance's values, else the defaults.
        let mut overrides: HashMap<String, FlatValue> = overrides.into_iter().collect();
        if let Some(m) = model {
            for p in &m.params {
                let value = match (overrides.remove(&p.name.name), &p.default) {
                    (Some(v), _) => v,
                    (None, Some(d)) => self.value(&mut scope, d),
                    // Reported at the `use`.
                    (None, None) => continue,
                };
                if !self.grow(p.name.span) {
                    return;
                }
                self.params.push(FlatParam {
                    name: format!("{}{}", scope.prefix, p.name.name),
                    value,
                    span: Span::new(
                        p.name.span.start,
                        p.default.as_ref().map_or(p.name.span.end, |d| d.span.end),
                    ),
                    unit: p.unit.as_ref().map(|u| u.text.clone()),
                });
            }
        }
        let mut bonds: Vec<&'f Decl> = Vec::new();
        let mut ports: Vec<(&'f Ident, &'f Ident)> = Vec::new();
        let mut sensors: Vec<PendingSensor> = Vec::new();
        let prefix = scope.prefix.clone();
        let full = |n: &Ident| format!("{prefix}{}", n.name);
        for d in decls {
            if !self.grow(d.span) {
                return;
            }
            match &d.kind {
                DeclKind::Param { name, value, unit } => {
                    let value = self.value(&mut scope, value);
                    self.params.push(FlatParam {
                        name: full(name),
                        value,
                        span: d.span,
                        unit: unit.as_ref().map(|u| u.text.clone()),
                    });
                }
                DeclKind::Input { name, unit } => self.signals.push(FlatSignal {
                    name: full(name),
                    source: FlatSource::Input,
                    span: d.span,
                    unit: unit.as_ref().map(|u| u.text.clone()),
                }),
                DeclKind::Signal { name, def, unit } => {
                    let source = match def {
                        SignalDef::Expr(e) => FlatSource::Expr(self.rewrite(&mut scope, e)),
                        SignalDef::Sensor { sensor, target } => {
                            sensors.push(PendingSensor {
                                index: self.signals.len(),
                                sensor: *sensor,
                                target: target.clone(),
                            });
                            FlatSource::Sensor {
                                sensor: *sensor,
                                target: None,
                                span: target.span,
                            }
                        }
                    };
                    self.signals.push(FlatSignal {
                        name: full(name),
                        source,
                        span: d.span,
                        unit: unit.as_ref().map(|u| u.text.clone()),
                    });
                }
                DeclKind::Element {
                    kind,
                    name,
                    law,
                    init,
                    ..
                } => {
                    let law = law
                        .as_ref()
                        .map(|l| (l.form, self.rewrite(&mut scope, &l.expr)));
                    if let Some(init) = init {
                        // Names are checked like any others; the value is
                        // computed once the parameters are known.
                        let _ = self.rewrite(&mut scope, init);
                        self.inits.push(FlatInit {
                            element: full(name),
                            expr: init.clone(),
                            prefix: scope.prefix.clone(),
                        });
                    }
                    self.elements.push(FlatElement {
                        name: full(name),
                        kind: *kind,
                        law,
                        span: d.span,
                    });
                }
                DeclKind::Table {
                    name, x, y, rows, ..
                } => {
                    let values = |v: &[crate::syntax::Number]| {
                        v.iter().map(|n| n.value).collect::<Vec<f64>>()
                    };
                    self.tables.push(FlatTable {
                        name: full(name),
                        x: values(x),
                        y: values(y),
                        z: rows
                            .as_ref()
                            .map(|r| r.iter().map(|row| values(row)).collect()),
                        span: d.span,
                    })
                }
                DeclKind::Bond { .. } => bonds.push(d),
                DeclKind::Port { name, target } => ports.push((name, target)),
                DeclKind::Use {
                    model,
                    instance,
                    args,
                } => self.instantiate(&mut scope, d, model, instance, args, stack),
            }
        }
        // Ports, then bonds (which may use this scope's ports), then sensors.
        for (name, target) in ports {
            if target.name == name.name
                || scope
                    .locals
                    .get(&target.name)
                    .is_some_and(|l| l.what == What::Port)
            {
                self.error(
                    Diagnostic::error(format!(
                        "port `{}` must expose an element, not a port of the same model",
                        name.name
                    ))
                    .at(target.span)
                    .label("a port"),
                );
                continue;
            }
            if let Some(el) = self.endpoint(&scope, target) {
                scope.ports.insert(name.name.clone(), el.clone());
                let full = format!("{}{}", scope.prefix, name.name);
                if let Some(e) = self.registry.get_mut(&full) {
                    e.target = Some(el);
                }
            }
        }
        for d in bonds {
            let DeclKind::Bond { name, groups } = &d.kind else {
                continue;
            };
            let resolved: Vec<Vec<(Option<String>, Span)>> = groups
                .iter()
                .map(|g| {
                    g.iter()
                        .map(|id| (self.endpoint(&scope, id), id.span))
                        .collect()
                })
                .collect();
            for w in resolved.windows(2) {
                for (tail, ts) in &w[0] {
                    for (head, hs) in &w[1] {
                        let (Some(tail), Some(head)) = (tail, head) else {
                            continue;
                        };
                        if tail == head {
                            self.error(
                                Diagnostic::error(format!("a bond joins `{tail}` to itself"))
                                    .at(Span::new(ts.start, hs.end))
                                    .label("same element at both ends"),
                            );
                            continue;
                        }
                        self.bonds.push(FlatBond {
                            name: name.as_ref().map(|n| format!("{}{}", scope.prefix, n.name)),
                            tail: tail.clone(),
                            head: head.clone(),
                            tail_span: *ts,
                            head_span: *hs,
                            span: d.span,
                        });
                    }
                }
            }
        }
        for PendingSensor {
            index,
            sensor,
            target,
        } in sensors
        {
            let t = self.sensor_target(&scope, sensor, &target);
            if let Some(FlatSource::Sensor { target: slot, .. }) =
                self.signals.get_mut(index).map(|s| &mut s.source)
            {
                *slot = t;
            }
        }
        self.check_refs(&mut scope);
    }

    fn sensor_target(
        &mut self,
        scope: &Scope<'f>,
        sensor: Sensor,
        id: &Ident,
    ) -> Option<SensorTarget> {
        let name = &id.name;
        let kw = sensor.keyword();
        let t = match self.lookup(scope, name) {
            Some((What::Element(_), full)) => SensorTarget::Element(full),
            Some((What::Bond, full)) => SensorTarget::Bond(full),
            Some((What::Port, full)) => {
                let el = if name.contains('.') {
                    self.registry.get(&full).and_then(|e| e.target.clone())
                } else {
                    scope.ports.get(name).cloned()
                };
                SensorTarget::Element(el?)
            }
            Some((w, _)) => {
                self.error(
                    Diagnostic::error(format!(
                        "`{kw}(…)` senses a bond or an element, but `{name}` is {}",
                        w.describe()
                    ))
                    .at(id.span)
                    .label("not a bond or an element"),
                );
                return None;
            }
            None => {
                let mut d = Diagnostic::error(format!("no element or bond is named `{name}`"))
                    .at(id.span)
                    .label("unknown");
                if let Some(s) =
                    self.suggest(scope, name, |w| matches!(w, What::Element(_) | What::Bond))
                {
                    d = d.note(s);
                }
                self.error(d);
                return None;
            }
        };
        if let (Sensor::State, SensorTarget::Bond(_)) = (sensor, &t) {
            self.error(
                Diagnostic::error(format!(
                    "`state(…)` reads a C or an I, but `{name}` is a bond"
                ))
                .at(id.span)
                .label("a bond")
                .note("use `effort(…)` or `flow(…)` for bonds"),
            );
            return None;
        }
        Some(t)
    }

    fn instantiate(
        &mut self,
        scope: &mut Scope<'f>,
        decl: &'f Decl,
        model: &'f Ident,
        instance: &'f Ident,
        args: &'f [Arg],
        stack: &mut Vec<&'f str>,
    ) {
        let Some(&def) = self.models.get(model.name.as_str()) else {
            let mut names: Vec<&str> = self.models.keys().copied().collect();
            names.sort_unstable();
            let mut d = Diagnostic::error(format!("unknown sub-model `{}`", model.name))
                .at(model.span)
                .label("no model of this name");
            d = match closest(&model.name, names.iter().copied()) {
                Some(c) => d.note(format!("did you mean `{c}`?")),
                None if names.is_empty() => d.note("this file defines no model; define one with `model name(param = default, …)` … `end`"),
                None => d.note(format!("the models of this file are {}", names.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", "))),
            };
            self.error(d);
            return;
        };
        self.used_models.insert(def.name.name.clone());
        if stack.contains(&def.name.name.as_str()) {
            let mut cycle: Vec<&str> = stack
                .iter()
                .skip_while(|m| **m != def.name.name)
                .copied()
                .collect();
            cycle.push(&def.name.name);
            self.error(
                Diagnostic::error(format!("model `{}` instantiates itself", def.name.name))
                    .at(decl.span)
                    .label("recursive `use`")
                    .note(format!("the cycle is {}", cycle.join(" → "))),
            );
            return;
        }
        if stack.len() >= MAX_NESTING {
            self.error(
                Diagnostic::error(format!("sub-models nested more than {MAX_NESTING} deep"))
                    .at(decl.span)
                    .label("too deep")
                    .note(format!("the chain is {}", stack.join(" → "))),
            );
            return;
        }
        if self.instances.len() >= MAX_INSTANCES {
            if !self.too_big {
                self.too_big = true;
                self.error(
                    Diagnostic::error(format!("more than {MAX_INSTANCES} sub-model instances"))
                        .at(decl.span)
                        .label("one too many"),
                );
            }
            return;
        }
        let mut overrides: Vec<(String, FlatValue)> = Vec::new();
        let mut given: HashMap<&str, Span> = HashMap::new();
        let header: Vec<&str> = def.params.iter().map(|p| p.name.name.as_str()).collect();
        for a in args {
            if let Some(first) = given.get(a.name.name.as_str()) {
                let note = format!("first given at {}", self.locate(*first));
                self.error(
                    Diagnostic::error(format!("parameter `{}` is given twice", a.name.name))
                        .at(a.name.span)
                        .label("again")
                        .note(note),
                );
                continue;
            }
            given.insert(&a.name.name, a.name.span);
            if !header.contains(&a.name.name.as_str()) {
                let in_body = def.body.iter().any(
                    |d| matches!(&d.kind, DeclKind::Param { name, .. } if name.name == a.name.name),
                );
                let mut d = Diagnostic::error(format!(
                    "model `{}` has no parameter `{}`",
                    def.name.name, a.name.name
                ))
                .at(a.name.span)
                .label(format!("not a parameter of `{}`", def.name.name));
                if in_body {
                    d = d.note(format!(
                        "`{}` is declared inside the model with `param`; only the parameters of the header `model {}(…)` can be set by `use`",
                        a.name.name, def.name.name
                    ));
                } else if header.is_empty() {
                    d = d.note(format!("`{}` takes no parameters", def.name.name));
                } else {
                    if let Some(c) = closest(&a.name.name, header.iter().copied()) {
                        d = d.note(format!("did you mean `{c}`?"));
                    }
                    d = d.note(format!(
                        "the parameters of `{}` are {}",
                        def.name.name,
                        header
                            .iter()
                            .map(|h| format!("`{h}`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ));
                }
                self.error(d);
                continue;
            }
            let v = self.value(scope, &a.value);
            overrides.push((a.name.name.clone(), v));
        }
        for p in &def.params {
            if p.default.is_none() && !given.contains_key(p.name.name.as_str()) {
                let note = format!(
                    "`{}` is declared without a default at {}",
                    p.name.name,
                    self.locate(p.name.span)
                );
                self.error(
                    Diagnostic::error(format!(
                        "`use {} as {}` must give parameter `{}`",
                        def.name.name, instance.name, p.name.name
                    ))
                    .at(decl.span)
                    .label(format!("missing `{} = …`", p.name.name))
                    .note(note),
                );
            }
        }
        let full = format!("{}{}", scope.prefix, instance.name);
        self.instances.push(InstanceInfo {
            name: full.clone(),
            model: def.name.name.clone(),
            span: decl.span,
        });
        stack.push(&def.name.name);
        self.expand(&def.body, Some(def), overrides, format!("{full}."), stack);
        stack.pop();
    }

    // ----- the whole ----------------------------------------------------------

    /// Bond names as the builder will give them: the declared name, else the
    /// one-port's name, else `b<n>` (n counts bonds from 1).
    fn bond_names(&mut self, kinds: &HashMap<&str, ElementKind>) -> Vec<String> {
        let one_port = |n: &str| kinds.get(n).is_some_and(|k| k.ports() == PortCount::One);
        let names: Vec<String> = self
            .bonds
            .iter()
            .enumerate()
            .map(|(i, b)| match &b.name {
                Some(n) => n.clone(),
                None if one_port(&b.head) => b.head.clone(),
                None if one_port(&b.tail) => b.tail.clone(),
                None => format!("b{}", i + 1),
            })
            .collect();
        // A one-port takes one bond: say so at the second, not as a bond name
        // declared twice.
        let mut first_bond: HashMap<&str, Span> = HashMap::new();
        let mut errors = Vec::new();
        for b in &self.bonds {
            for (el, span) in [(&b.tail, b.tail_span), (&b.head, b.head_span)] {
                let Some(&k) = kinds.get(el.as_str()) else {
                    continue;
                };
                if k.ports() != PortCount::One {
                    continue;
                }
                match first_bond.get(el.as_str()) {
                    Some(first) => errors.push(
                        Diagnostic::error(format!("`{el}` already has its power bond"))
                            .at(span)
                            .label("a second bond")
                            .note(format!("{} elements take exactly one power bond; its first is at {}", k.symbol(), self.locate(*first)))
                            .note("to share a flow or an effort among several elements, bond them to a 1- or 0-junction"),
                    ),
                    None => {
                        first_bond.insert(el, span);
                    }
                }
            }
        }
        let mut seen: HashMap<&str, usize> = HashMap::new();
        for (i, n) in names.iter().enumerate() {
            if let Some(&j) = seen.get(n.as_str()) {
                if kinds
                    .get(n.as_str())
                    .is_some_and(|k| k.ports() == PortCount::One)
                    && self.bonds[i].name.is_none()
                    && self.bonds[j].name.is_none()
                {
                    continue; // the one-port error above says it better
                }
                let (later, earlier) = if self.bonds[i].name.is_some() {
                    (i, j)
                } else {
                    (j, i)
                };
                errors.push(
                    Diagnostic::error(format!("two bonds are called `{n}`"))
                        .at(self.bonds[later].span)
                        .label("pick another name")
                        .note(format!("the other is declared at {}", self.locate(self.bonds[earlier].span)))
                        .note("an unnamed bond takes the name of its one-port element, or else `b<n>` (n counts the bonds from 1)"),
                );
            } else {
                seen.insert(n, i);
            }
        }
        for e in errors {
            self.error(e);
        }
        names
    }

    fn sensor_text(
        &mut self,
        s: &FlatSignalView,
        kinds: &HashMap<&str, ElementKind>,
        bond_of: &HashMap<String, Vec<usize>>,
        names: &[String],
    ) -> Option<SignalText> {
        let (sensor, target) = (s.sensor, s.target);
        Some(match (sensor, target) {
            (Sensor::State, SensorTarget::Element(el)) => SignalText::State(el.clone()),
            (_, SensorTarget::Bond(b)) => match sensor {
                Sensor::Effort => SignalText::Effort(b.clone()),
                _ => SignalText::Flow(b.clone()),
            },
            (_, SensorTarget::Element(el)) => {
                let kind = kinds.get(el.as_str()).copied()?;
                let first = bond_of
                    .get(el.as_str())
                    .and_then(|v| v.first())
                    .map(|&i| names[i].clone());
                let ok = match kind.ports() {
                    PortCount::One => true,
                    PortCount::Many => (kind == ElementKind::One) == (sensor == Sensor::Flow),
                    PortCount::Two => false,
                };
                if !ok {
                    let d = match kind {
                        ElementKind::One => {
                            Diagnostic::error(format!("the 1-junction `{el}` has no single effort"))
                                .at(s.span)
                                .label("its bonds share the flow, not the effort")
                                .note(format!(
                            "name the bond you mean, `bond w: {el} -> x`, and sense `effort(w)`"
                        ))
                        }
                        ElementKind::Zero => {
                            Diagnostic::error(format!("the 0-junction `{el}` has no single flow"))
                                .at(s.span)
                                .label("its bonds share the effort, not the flow")
                                .note(format!(
                            "name the bond you mean, `bond w: {el} -> x`, and sense `flow(w)`"
                        ))
                        }
                        k => Diagnostic::error(format!(
                            "the {} `{el}` has two bonds with different variables",
                            k.symbol()
                        ))
                        .at(s.span)
                        .label("which bond?")
                        .note(format!(
                            "name the bond you mean, `bond w: {el} -> x`, and sense `{}(w)`",
                            sensor.keyword()
                        )),
                    };
                    self.error(d);
                    return None;
                }
                // Unconnected: the builder says so; sense the element's name.
                let bond = first.unwrap_or_else(|| el.clone());
                match sensor {
                    Sensor::Effort => SignalText::Effort(bond),
                    _ => SignalText::Flow(bond),
                }
            }
        })
    }

    fn finish(&mut self) -> Result<Model, Vec<Diagnostic>> {
        if self.has_errors() {
            return Err(Vec::new());
        }
        let elements = std::mem::take(&mut self.elements);
        let kinds: HashMap<&str, ElementKind> =
            elements.iter().map(|e| (e.name.as_str(), e.kind)).collect();
        let names = self.bond_names(&kinds);
        let mut bond_of: HashMap<String, Vec<usize>> = HashMap::new();
        for (i, b) in self.bonds.iter().enumerate() {
            bond_of.entry(b.tail.clone()).or_default().push(i);
            bond_of.entry(b.head.clone()).or_default().push(i);
        }
        let signals = std::mem::take(&mut self.signals);
        let mut signal_texts = Vec::with_capacity(signals.len());
        for s in &signals {
            let text = match &s.source {
                FlatSource::Input => Some(SignalText::Input),
                FlatSource::Expr(t) => Some(SignalText::Expr(t.text.clone())),
                FlatSource::Sensor {
                    sensor,
                    target: Some(target),
                    span,
                } => {
                    let view = FlatSignalView {
                        sensor: *sensor,
                        target,
                        span: *span,
                    };
                    self.sensor_text(&view, &kinds, &bond_of, &names)
                }
                FlatSource::Sensor { target: None, .. } => None,
            };
            signal_texts.push(text);
        }
        if self.has_errors() {
            return Err(Vec::new());
        }
        let mut b = GraphBuilder::new();
        for p in &self.params {
            match &p.value {
                FlatValue::Number(v) => b.parameter(&p.name, *v).at(p.span),
                FlatValue::Text(t) => b
                    .parameter_expr(&p.name, &t.text)
                    .at(p.span)
                    .text_at(t.offset),
            };
        }
        for (s, text) in signals.iter().zip(signal_texts) {
            let Some(text) = text else { continue };
            b.signal(&s.name, text).at(s.span);
            if let FlatSource::Expr(t) = &s.source {
                b.text_at(t.offset);
            }
        }
        for t in &self.tables {
            match &t.z {
                None => b.table(&t.name, t.x.clone(), t.y.clone()),
                Some(z) => b.table2(&t.name, t.x.clone(), t.y.clone(), z.clone()),
            }
            .at(t.span);
        }
        for e in &elements {
            let law = match &e.law {
                None => LawText::None,
                Some((LawForm::Value, t)) => LawText::value(&t.text),
                Some((LawForm::Effort, t)) => LawText::effort(&t.text),
                Some((LawForm::Flow, t)) => LawText::flow(&t.text),
            };
            b.element(e.kind, &e.name, law).at(e.span);
            if let Some((_, t)) = &e.law {
                b.text_at(t.offset);
            }
        }
        for bd in &self.bonds {
            match &bd.name {
                Some(n) => b.named_bond(n, &bd.tail, &bd.head),
                None => b.bond(&bd.tail, &bd.head),
            }
            .at(bd.span);
        }
        let graph = match b.build() {
            Ok(g) => g,
            Err(errs) => return Err(errs.0.iter().map(|e| self.graph_diagnostic(e)).collect()),
        };
        // Parameter values and initial states.
        let values = graph.parameter_values();
        let param_values: HashMap<String, f64> = graph
            .parameters()
            .iter()
            .map(|p| (p.name.clone(), values[p.symbol.index()]))
            .collect();
        let mut initial_states = Vec::new();
        let mut errors = Vec::new();
        for init in &self.inits {
            let Some(element) = graph.find_element(&init.element) else {
                continue;
            };
            match eval_init(init, &param_values) {
                Ok(v) if v.is_finite() => initial_states.push(InitialState {
                    element,
                    name: init.element.clone(),
                    value: v,
                    span: init.expr.span,
                }),
                Ok(v) => errors.push(
                    Diagnostic::error(format!(
                        "the initial value of `{}` is {v}, not a finite number",
                        init.element
                    ))
                    .at(init.expr.span)
                    .label("not finite"),
                ),
                Err(e) => errors.push(
                    crate::parser::expr_diagnostic(&e, init.expr.span)
                        .note("an initial value may use numbers and parameters"),
                ),
            }
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        let parameters = self
            .params
            .iter()
            .map(|p| ParameterInfo {
                name: p.name.clone(),
                value: param_values.get(&p.name).copied().unwrap_or(f64::NAN),
                unit: p.unit.clone(),
                span: p.span,
            })
            .collect();
        let info = |s: &FlatSignal| SignalInfo {
            name: s.name.clone(),
            unit: s.unit.clone(),
            span: s.span,
        };
        let inputs = signals
            .iter()
            .filter(|s| matches!(s.source, FlatSource::Input))
            .map(info)
            .collect();
        let other_signals = signals
            .iter()
            .filter(|s| !matches!(s.source, FlatSource::Input))
            .map(info)
            .collect();
        let warnings = self.warnings(&signals);
        Ok(Model {
            graph,
            source: SourceFile::new("", ""),
            parameters,
            inputs,
            signals: other_signals,
            initial_states,
            instances: std::mem::take(&mut self.instances),
            warnings,
        })
    }

    fn warnings(&self, signals: &[FlatSignal]) -> Vec<Diagnostic> {
        let mut out = Vec::new();
        for p in &self.params {
            if !self.used.contains(&p.name) {
                let short = p.name.rsplit('.').next().unwrap_or(&p.name);
                out.push(
                    Diagnostic::warning(format!("parameter `{short}` is never used"))
                        .at(p.span)
                        .label("unused"),
                );
            }
        }
        for s in signals
            .iter()
            .filter(|s| matches!(s.source, FlatSource::Input))
        {
            if !self.used.contains(&s.name) {
                let short = s.name.rsplit('.').next().unwrap_or(&s.name);
                out.push(
                    Diagnostic::warning(format!("input `{short}` is never used"))
                        .at(s.span)
                        .label("unused"),
                );
            }
        }
        for t in &self.tables {
            if !self.used.contains(&t.name) {
                let short = t.name.rsplit('.').next().unwrap_or(&t.name);
                out.push(
                    Diagnostic::warning(format!("table `{short}` is never used"))
                        .at(t.span)
                        .label("unused"),
                );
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

    // ----- builder errors ----------------------------------------------------

    /// A builder span in file coordinates (virtual offsets mapped back).
    fn map_span(&self, s: Span) -> Option<Span> {
        let len = self.src.text().len();
        if s.start <= len {
            return Some(Span::new(s.start, s.end.min(len)));
        }
        let r = self
            .regions
            .iter()
            .find(|r| s.start >= r.base && s.start <= r.base + r.len)?;
        let start = r.map(s.start - r.base, false);
        let end = r
            .map(s.end.saturating_sub(r.base).min(r.len), true)
            .max(start);
        Some(Span::new(r.file_start + start, r.file_start + end))
    }

    /// "in instance `car` of model `road`" for names inside instances.
    fn instance_note(&self, name: &str) -> Option<String> {
        let inst = self
            .instances
            .iter()
            .filter(|i| {
                name.strip_prefix(&i.name)
                    .is_some_and(|r| r.starts_with('.'))
            })
            .max_by_key(|i| i.name.len())?;
        Some(format!(
            "in instance `{}` of model `{}` (`use` at {})",
            inst.name,
            inst.model,
            self.locate(inst.span)
        ))
    }

    fn graph_diagnostic(&self, e: &GraphError) -> Diagnostic {
        let (d, subject): (Diagnostic, &str) = match e {
            GraphError::InvalidName { what, name, reason, .. } => (Diagnostic::error(format!("`{name}` cannot be a {what} name")).note(*reason), name),
            GraphError::DuplicateName { what, name, first, .. } => {
                let mut d = Diagnostic::error(format!("{what} `{name}` is declared twice")).label("second declaration");
                if let Some(f) = first.and_then(|f| self.map_span(f)) {
                    d = d.note(format!("first declared at {}", self.locate(f)));
                }
                (d, name)
            }
            GraphError::UnknownElement { name, .. } => (Diagnostic::error(format!("no element is named `{name}`")), name),
            GraphError::UnknownBond { signal, name, .. } => (Diagnostic::error(format!("signal `{signal}`: no bond is named `{name}`")), signal),
            GraphError::BondToItself { element, .. } => (Diagnostic::error(format!("a bond joins `{element}` to itself")), element),
            GraphError::WrongBondCount { element, kind, expected, found, .. } => (
                Diagnostic::error(format!("{} `{element}` needs {expected} power bond(s) but has {found}", describe_kind(*kind)))
                    .label("declared here")
                    .note(match kind.ports() {
                        PortCount::Two => "a TF, MTF, GY or MGY has two ports: one bond in and one bond out, as in `bond a -> tf -> b`",
                        _ => "a one-port element takes exactly one power bond",
                    }),
                element,
            ),
            GraphError::Unconnected { element, kind, .. } => (
                Diagnostic::error(format!("{} `{element}` is not connected to anything", describe_kind(*kind)))
                    .label("declared here")
                    .note(format!("bond it to the graph, e.g. `bond j -> {}`", element.rsplit('.').next().unwrap_or(element))),
                element,
            ),
            GraphError::Expression { owner, source, span } => {
                let mut message = source.to_string();
                // A name of a rewritten text, as the file spells it.
                let name = match source {
                    ExprError::UnknownName { name, .. }
                    | ExprError::UnknownFunction { name, .. }
                    | ExprError::Arity { name, .. }
                    | ExprError::NotAllowed { name, .. } => Some(name),
                    _ => None,
                };
                let original = span.filter(|s| s.start > self.src.text().len()).and_then(|s| self.map_span(s)).and_then(|s| self.src.text().get(s.start..s.end));
                if let (Some(name), Some(original)) = (name, original) {
                    if name != original && name.ends_with(original) {
                        message = message.replace(&format!("`{name}`"), &format!("`{original}`"));
                    }
                }
                (Diagnostic::error(message).note(format!("in the definition of `{owner}`")), owner)
            }
            GraphError::LawForm { element, kind, reason, .. } => (Diagnostic::error(format!("{} `{element}`: {reason}", kind.symbol())), element),
            GraphError::SignalIntoUnmodulated { signal, element, kind, .. } => {
                let note = match kind {
                    ElementKind::Se | ElementKind::Sf | ElementKind::TF | ElementKind::GY => {
                        format!("use the modulated kind `M{}`, which may read signals", kind.symbol())
                    }
                    _ => format!("the law of a {} may use parameters, time and its own port variables, but no signal", kind.symbol()),
                };
                (
                    Diagnostic::error(format!("signal `{signal}` is used by {} `{element}`, which takes no signal", kind_word(*kind)))
                        .label("a signal")
                        .note(note),
                    element,
                )
            }
            GraphError::NotAStorage { signal, element, .. } => (
                Diagnostic::error(format!("signal `{signal}` reads the state of `{element}`, which is not a C or an I")).note("`state(x)` reads the p of an I or the q of a C"),
                signal,
            ),
            GraphError::Circular { what, names, .. } => (
                Diagnostic::error(format!("{what} defined in a circle: {}", names.join(" → "))),
                names.first().map_or("", String::as_str),
            ),
            GraphError::NotFinite { name, value, .. } => (Diagnostic::error(format!("parameter `{name}` is {value}, not a finite number")), name),
            other => (Diagnostic::error(other.to_string()), ""),
        };
        let mut d = match e.span().and_then(|s| self.map_span(s)) {
            Some(s) => d.at(s),
            None => d,
        };
        if let Some(n) = self.instance_note(subject) {
            d = d.note(n);
        }
        d
    }
}

struct FlatSignalView<'a> {
    sensor: Sensor,
    target: &'a SensorTarget,
    span: Span,
}

/// Evaluate an initial value: numbers and parameters only.
fn eval_init(init: &FlatInit, params: &HashMap<String, f64>) -> Result<f64, ExprError> {
    struct InitScope<'a> {
        prefix: &'a str,
        params: &'a HashMap<String, f64>,
    }
    impl bondcell_expr::Scope for InitScope<'_> {
        fn name(
            &mut self,
            pool: &mut ExprPool,
            name: &str,
            span: Span,
        ) -> Result<ExprId, ExprError> {
            match self.params.get(&format!("{}{name}", self.prefix)) {
                Some(&v) => Ok(pool.num(v)),
                None => Err(ExprError::NotAllowed {
                    span,
                    name: name.to_string(),
                    reason: "an initial value may use only numbers and parameters".into(),
                }),
            }
        }
    }
    let mut pool = ExprPool::new();
    let mut scope = InitScope {
        prefix: &init.prefix,
        params,
    };
    let id = pool.lower(&init.expr.ast, &mut scope)?;
    Ok(pool.eval(id, &[]))
}
