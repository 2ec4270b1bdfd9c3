//! The validating builder: declarations by name, checked and resolved all at
//! once by [`GraphBuilder::build`], which reports every problem it finds.

use std::collections::HashMap;

use bondcell_expr::{
    parse, ExprError, ExprId, ExprPool, MapId, Scope, Span, Symbol, SymbolKind, TableId,
};

use crate::element::{Element, ElementKind, Law, PortCount, PortSymbols};
use crate::error::{GraphError, GraphErrors};
use crate::graph::{Bond, BondGraph, Parameter, Signal};
use crate::ids::{BondId, ElementId, SignalId};

/// The law of an element as text, before it is resolved. Inside the text,
/// `e` and `f` are the element's own effort and flow, `p` the momentum of an
/// I, `q` the displacement of a C, `t` the time; other names are parameters,
/// signals (modulated kinds only) and tables.
#[derive(Clone, Debug, PartialEq)]
pub enum LawText {
    /// No law (junctions).
    None,
    /// Sources: their value. TF/GY: the modulus. R, C, I: the linear
    /// parameter (R in `e = R·f`, C in `e = q/C`, I in `f = p/I`).
    Value(String),
    /// R: `e = φ(f)`; C: `e = φ(q)`.
    Effort(String),
    /// R: `f = φ(e)`; I: `f = φ(p)`.
    Flow(String),
}

impl LawText {
    /// A value, modulus or linear parameter.
    pub fn value(text: impl Into<String>) -> LawText {
        LawText::Value(text.into())
    }

    /// An effort law.
    pub fn effort(text: impl Into<String>) -> LawText {
        LawText::Effort(text.into())
    }

    /// A flow law.
    pub fn flow(text: impl Into<String>) -> LawText {
        LawText::Flow(text.into())
    }

    fn text(&self) -> Option<&str> {
        match self {
            LawText::None => None,
            LawText::Value(t) | LawText::Effort(t) | LawText::Flow(t) => Some(t),
        }
    }
}

/// What a declared signal senses, by name.
#[derive(Clone, Debug, PartialEq)]
pub enum SignalText {
    /// The effort of the named bond (a one-port's bond has its name).
    Effort(String),
    /// The flow of the named bond.
    Flow(String),
    /// The p or q of the named C or I.
    State(String),
    /// A value from outside, given at run time.
    Input,
    /// A function of other signals, parameters and time. Two forms, as
    /// the whole definition, make it more than a function:
    /// - `integ(rate, start)` (or `integ(rate)`, from zero) is the time
    ///   integral of `rate`: a continuous state of the signal part, such as
    ///   a filter's output or a PI controller's integral;
    /// - `sample(value, period, start)` is `value` sampled every `period`
    ///   seconds from t = 0 and held in between (zero-order hold), `start`
    ///   (default 0) before the first sample. `value` may read the signal
    ///   itself, its held value: hysteresis and state machines.
    Expr(String),
}

impl SignalText {
    /// The signal `integ(rate, start)`: the time integral of `rate` from
    /// `start` (an expression of parameters).
    ///
    /// A first-order low-pass `τ·ẏ = u − y` is
    /// `SignalText::integral("(u - y)/tau", "0")`.
    pub fn integral(rate: &str, start: &str) -> SignalText {
        SignalText::Expr(format!("integ({rate}, {start})"))
    }

    /// The signal `sample(value, period, start)`: `value` sampled every
    /// `period` seconds and held.
    pub fn sampled(value: &str, period: &str, start: &str) -> SignalText {
        SignalText::Expr(format!("sample({value}, {period}, {start})"))
    }
}

#[derive(Clone, Debug)]
pub(crate) struct ElementDecl {
    name: String,
    pub(crate) kind: ElementKind,
    law: LawText,
    origin: Option<Span>,
    law_offset: Option<usize>,
}

#[derive(Clone, Debug)]
struct BondDecl {
    name: Option<String>,
    tail: String,
    head: String,
    origin: Option<Span>,
}

#[derive(Clone, Debug)]
enum ParamValue {
    Number(f64),
    Text(String),
}

#[derive(Clone, Debug)]
struct ParamDecl {
    name: String,
    value: ParamValue,
    origin: Option<Span>,
    text_offset: Option<usize>,
}

#[derive(Clone, Debug)]
pub(crate) struct SignalDecl {
    pub(crate) name: String,
    pub(crate) source: SignalText,
    pub(crate) origin: Option<Span>,
    pub(crate) text_offset: Option<usize>,
}

#[derive(Clone, Debug)]
struct TableDecl {
    name: String,
    x: Vec<f64>,
    /// Values (1-D), or the breakpoints of the second argument (2-D).
    y: Vec<f64>,
    /// 2-D only: `z[j][i]` at `(x[i], y[j])`.
    z: Option<Vec<Vec<f64>>>,
    origin: Option<Span>,
}

/// Which declaration the next `at`/`text_at` call refers to.
#[derive(Clone, Copy, Debug)]
enum Last {
    None,
    Element(usize),
    Bond(usize),
    Param(usize),
    Signal(usize),
    Table(usize),
}

/// Collects declarations by name; [`GraphBuilder::build`] checks them.
///
/// ```
/// use bondcell_graph::{ElementKind, GraphBuilder, LawText};
///
/// // A mass pushed by a force against a damper.
/// let mut b = GraphBuilder::new();
/// b.parameter("m", 2.0).parameter("b", 0.3);
/// b.element(ElementKind::Se, "F", LawText::value("10"))
///     .element(ElementKind::One, "v", LawText::None)
///     .element(ElementKind::I, "M", LawText::value("m"))
///     .element(ElementKind::R, "D", LawText::value("b"));
/// b.bond("F", "v").bond("v", "M").bond("v", "D");
/// let graph = b.build().unwrap();
/// assert_eq!(graph.element_count(), 4);
/// ```
#[derive(Clone, Debug, Default)]
pub struct GraphBuilder {
    pub(crate) elements: Vec<ElementDecl>,
    bonds: Vec<BondDecl>,
    params: Vec<ParamDecl>,
    pub(crate) signals: Vec<SignalDecl>,
    tables: Vec<TableDecl>,
    last: Option<LastDecl>,
}

#[derive(Clone, Copy, Debug)]
struct LastDecl(Last);

impl GraphBuilder {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Declare an element.
    pub fn element(&mut self, kind: ElementKind, name: &str, law: LawText) -> &mut Self {
        self.elements.push(ElementDecl {
            name: name.to_string(),
            kind,
            law,
            origin: None,
            law_offset: None,
        });
        self.last = Some(LastDecl(Last::Element(self.elements.len() - 1)));
        self
    }

    /// Declare a power bond from `tail` to `head` (the half-arrow at `head`).
    pub fn bond(&mut self, tail: &str, head: &str) -> &mut Self {
        self.push_bond(None, tail, head)
    }

    /// Declare a named power bond (its variables are `<name>.e`, `<name>.f`).
    pub fn named_bond(&mut self, name: &str, tail: &str, head: &str) -> &mut Self {
        self.push_bond(Some(name.to_string()), tail, head)
    }

    fn push_bond(&mut self, name: Option<String>, tail: &str, head: &str) -> &mut Self {
        self.bonds.push(BondDecl {
            name,
            tail: tail.to_string(),
            head: head.to_string(),
            origin: None,
        });
        self.last = Some(LastDecl(Last::Bond(self.bonds.len() - 1)));
        self
    }

    /// Declare a numeric parameter (SI units).
    pub fn parameter(&mut self, name: &str, value: f64) -> &mut Self {
        self.push_param(name, ParamValue::Number(value))
    }

    /// Declare a parameter as an expression of other parameters
    /// (`R1 = k*M*g`).
    pub fn parameter_expr(&mut self, name: &str, expr: &str) -> &mut Self {
        self.push_param(name, ParamValue::Text(expr.to_string()))
    }

    fn push_param(&mut self, name: &str, value: ParamValue) -> &mut Self {
        self.params.push(ParamDecl {
            name: name.to_string(),
            value,
            origin: None,
            text_offset: None,
        });
        self.last = Some(LastDecl(Last::Param(self.params.len() - 1)));
        self
    }

    /// Declare a signal.
    pub fn signal(&mut self, name: &str, source: SignalText) -> &mut Self {
        self.signals.push(SignalDecl {
            name: name.to_string(),
            source,
            origin: None,
            text_offset: None,
        });
        self.last = Some(LastDecl(Last::Signal(self.signals.len() - 1)));
        self
    }

    /// Declare a 1-D look-up table callable in laws as `name(x)`.
    pub fn table(&mut self, name: &str, x: Vec<f64>, y: Vec<f64>) -> &mut Self {
        self.tables.push(TableDecl {
            name: name.to_string(),
            x,
            y,
            z: None,
            origin: None,
        });
        self.last = Some(LastDecl(Last::Table(self.tables.len() - 1)));
        self
    }

    /// Declare a 2-D look-up table callable in laws as `name(x, y)`:
    /// `z[j][i]` is its value at `(x[i], y[j])`, interpolated bilinearly
    /// and held beyond the edges (an engine map: torque by speed and
    /// throttle).
    pub fn table2(&mut self, name: &str, x: Vec<f64>, y: Vec<f64>, z: Vec<Vec<f64>>) -> &mut Self {
        self.tables.push(TableDecl {
            name: name.to_string(),
            x,
            y,
            z: Some(z),
            origin: None,
        });
        self.last = Some(LastDecl(Last::Table(self.tables.len() - 1)));
        self
    }

    /// Record where the last declaration stands in the model text.
    pub fn at(&mut self, span: Span) -> &mut Self {
        match self.last.map(|l| l.0).unwrap_or(Last::None) {
            Last::Element(i) => self.elements[i].origin = Some(span),
            Last::Bond(i) => self.bonds[i].origin = Some(span),
            Last::Param(i) => self.params[i].origin = Some(span),
            Last::Signal(i) => self.signals[i].origin = Some(span),
            Last::Table(i) => self.tables[i].origin = Some(span),
            Last::None => {}
        }
        self
    }

    /// Record the byte offset of the last declaration's expression text in
    /// the model text, so that errors inside it point at the right place.
    pub fn text_at(&mut self, offset: usize) -> &mut Self {
        match self.last.map(|l| l.0).unwrap_or(Last::None) {
            Last::Element(i) => self.elements[i].law_offset = Some(offset),
            Last::Param(i) => self.params[i].text_offset = Some(offset),
            Last::Signal(i) => self.signals[i].text_offset = Some(offset),
            _ => {}
        }
        self
    }

    /// Check every declaration and build the graph, or report every problem.
    pub fn build(&self) -> Result<BondGraph, GraphErrors> {
        Resolver::new(self).run()
    }
}

const RESERVED: [&str; 5] = ["e", "f", "p", "q", "t"];

fn check_identifier(what: &'static str, name: &str, span: Option<Span>) -> Option<GraphError> {
    // Dotted names (`car.I1`) come from sub-model instances: each segment
    // is an identifier.
    let segment_ok = |seg: &str| {
        let mut chars = seg.chars();
        chars
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
    };
    if !name.split('.').all(segment_ok) {
        return Some(GraphError::InvalidName {
            what,
            name: name.to_string(),
            reason: "names are letters, digits and `_`, starting with a letter or `_` (dots join the names of sub-model instances)",
            span,
        });
    }
    if what != "element" && what != "bond" && RESERVED.contains(&name) {
        return Some(GraphError::InvalidName {
            what,
            name: name.to_string(),
            reason: "`e`, `f`, `p`, `q` and `t` are the port variables and time inside laws",
            span,
        });
    }
    None
}

pub(crate) fn shift(span: Span, offset: Option<usize>) -> Option<Span> {
    offset.map(|o| span.shifted(o))
}

/// The state of one `build` call.
pub(crate) struct Resolver<'a> {
    pub(crate) b: &'a GraphBuilder,
    pub(crate) pool: ExprPool,
    pub(crate) errors: Vec<GraphError>,
    pub(crate) element_index: HashMap<&'a str, ElementId>,
    /// Global names: parameters, signals and tables.
    pub(crate) globals: HashMap<String, Global>,
}

#[derive(Clone, Copy, Debug)]
pub(crate) enum Global {
    Param(Symbol),
    Signal(Symbol, SignalId),
    Table(TableId),
    Map(MapId),
}

impl<'a> Resolver<'a> {
    fn new(b: &'a GraphBuilder) -> Self {
        Resolver {
            b,
            pool: ExprPool::new(),
            errors: Vec::new(),
            element_index: HashMap::new(),
            globals: HashMap::new(),
        }
    }

    fn run(mut self) -> Result<BondGraph, GraphErrors> {
        let time = self.pool.symbol("t", SymbolKind::Time);
        self.declare_names();
        let parameters = self.resolve_parameters();
        let (bonds, element_bonds) = self.resolve_bonds();
        let ports = self.port_symbols(&bonds, &element_bonds);
        let mut signals = self.declare_signals(&bonds);
        self.resolve_signal_exprs(&mut signals);
        let elements = self.resolve_elements(&bonds, &element_bonds, &ports, &mut signals);
        if !self.errors.is_empty() {
            return Err(GraphErrors(self.errors));
        }
        Ok(BondGraph {
            pool: self.pool,
            elements,
            bonds,
            signals,
            parameters,
            ports,
            time,
        })
    }

    /// Check names and fill the name tables.
    fn declare_names(&mut self) {
        let b = self.b;
        let mut first: HashMap<&str, Option<Span>> = HashMap::new();
        for (i, e) in b.elements.iter().enumerate() {
            if let Some(err) = check_identifier("element", &e.name, e.origin) {
                self.errors.push(err);
            }
            if let Some(&f) = first.get(e.name.as_str()) {
                self.errors.push(GraphError::DuplicateName {
                    what: "element",
                    name: e.name.clone(),
                    span: e.origin,
                    first: f,
                });
            } else {
                first.insert(&e.name, e.origin);
                self.element_index.insert(&e.name, ElementId::from_index(i));
            }
        }
        let mut first_global: HashMap<String, Option<Span>> = HashMap::new();
        let mut declare = |errors: &mut Vec<GraphError>,
                           what: &'static str,
                           name: &str,
                           span: Option<Span>|
         -> bool {
            if let Some(err) = check_identifier(what, name, span) {
                errors.push(err);
                return false;
            }
            if let Some(f) = first_global.get(name) {
                errors.push(GraphError::DuplicateName {
                    what,
                    name: name.to_string(),
                    span,
                    first: *f,
                });
                return false;
            }
            first_global.insert(name.to_string(), span);
            true
        };
        for p in &b.params {
            if declare(&mut self.errors, "parameter", &p.name, p.origin) {
                let s = self.pool.symbol(&p.name, SymbolKind::Parameter);
                self.globals.insert(p.name.clone(), Global::Param(s));
            }
        }
        for (i, s) in b.signals.iter().enumerate() {
            if declare(&mut self.errors, "signal", &s.name, s.origin) {
                let kind = match &s.source {
                    SignalText::Input => SymbolKind::Input,
                    SignalText::Expr(text) => crate::signals::symbol_kind(text),
                    _ => SymbolKind::Variable,
                };
                let sym = self.pool.symbol(&s.name, kind);
                self.globals
                    .insert(s.name.clone(), Global::Signal(sym, SignalId::from_index(i)));
            }
        }
        for t in &b.tables {
            if declare(&mut self.errors, "table", &t.name, t.origin) {
                let stored = match &t.z {
                    None => self
                        .pool
                        .add_table(&t.name, t.x.clone(), t.y.clone())
                        .map(Global::Table),
                    Some(z) => self
                        .pool
                        .add_map(&t.name, t.x.clone(), t.y.clone(), z.clone())
                        .map(Global::Map),
                };
                match stored {
                    Ok(global) => {
                        self.globals.insert(t.name.clone(), global);
                    }
                    Err(source) => self.errors.push(GraphError::Expression {
                        owner: t.name.clone(),
                        source,
                        span: t.origin,
                    }),
                }
            }
        }
    }

    /// Parameters in dependency order, each lowered to an expression of the
    /// ones before it.
    fn resolve_parameters(&mut self) -> Vec<Parameter> {
        let b = self.b;
        let index: HashMap<&str, usize> = b
            .params
            .iter()
            .enumerate()
            .map(|(i, p)| (p.name.as_str(), i))
            .collect();
        // Dependencies by name, read from the syntax trees.
        let mut asts = Vec::with_capacity(b.params.len());
        let mut deps: Vec<Vec<usize>> = vec![Vec::new(); b.params.len()];
        for (i, p) in b.params.iter().enumerate() {
            match &p.value {
                ParamValue::Number(v) => {
                    if !v.is_finite() {
                        self.errors.push(GraphError::NotFinite {
                            name: p.name.clone(),
                            value: *v,
                            span: p.origin,
                        });
                    }
                    asts.push(None);
                }
                ParamValue::Text(t) => match parse(t) {
                    Ok(ast) => {
                        for (n, span) in ast.names() {
                            match index.get(n) {
                                Some(&j) => deps[i].push(j),
                                None => self.errors.push(GraphError::Expression {
                                    owner: p.name.clone(),
                                    source: ExprError::UnknownName {
                                        span,
                                        name: n.to_string(),
                                    },
                                    span: shift(span, p.text_offset).or(p.origin),
                                }),
                            }
                        }
                        asts.push(Some(ast));
                    }
                    Err(e) => {
                        let span = e.span().and_then(|s| shift(s, p.text_offset)).or(p.origin);
                        self.errors.push(GraphError::Expression {
                            owner: p.name.clone(),
                            source: e,
                            span,
                        });
                        asts.push(None);
                    }
                },
            }
        }
        let order = match topological_order(&deps) {
            Ok(order) => order,
            Err(cycle) => {
                self.errors.push(GraphError::Circular {
                    what: "parameters",
                    names: cycle.iter().map(|&i| b.params[i].name.clone()).collect(),
                    span: b.params[cycle[0]].origin,
                });
                return Vec::new();
            }
        };
        let mut out = Vec::with_capacity(order.len());
        for i in order {
            let p = &b.params[i];
            let Some(Global::Param(symbol)) = self.globals.get(&p.name).copied() else {
                continue;
            };
            let value = match (&p.value, &asts[i]) {
                (ParamValue::Number(v), _) => self.pool.num(*v),
                (ParamValue::Text(_), Some(ast)) => {
                    let mut scope = ParamScope {
                        globals: &self.globals,
                    };
                    match self.pool.lower(ast, &mut scope) {
                        Ok(id) => id,
                        Err(e) => {
                            let span = e.span().and_then(|s| shift(s, p.text_offset)).or(p.origin);
                            self.errors.push(GraphError::Expression {
                                owner: p.name.clone(),
                                source: e,
                                span,
                            });
                            continue;
                        }
                    }
                }
                (ParamValue::Text(_), None) => continue,
            };
            out.push(Parameter {
                name: p.name.clone(),
                symbol,
                value,
                origin: p.origin,
            });
        }
        out
    }

    /// Bonds with their ends resolved, and each element's bonds in port order.
    fn resolve_bonds(&mut self) -> (Vec<Bond>, Vec<Vec<BondId>>) {
        let b = self.b;
        let mut element_bonds: Vec<Vec<BondId>> = vec![Vec::new(); b.elements.len()];
        let mut bonds = Vec::with_capacity(b.bonds.len());
        let mut names: HashMap<String, Option<Span>> = HashMap::new();
        for d in &b.bonds {
            let tail = self.element_index.get(d.tail.as_str()).copied();
            let head = self.element_index.get(d.head.as_str()).copied();
            for (name, id) in [(&d.tail, tail), (&d.head, head)] {
                if id.is_none() {
                    self.errors.push(GraphError::UnknownElement {
                        name: name.clone(),
                        span: d.origin,
                    });
                }
            }
            let (Some(tail), Some(head)) = (tail, head) else {
                continue;
            };
            if tail == head {
                self.errors.push(GraphError::BondToItself {
                    element: d.tail.clone(),
                    span: d.origin,
                });
                continue;
            }
            let one_port = |id: ElementId| b.elements[id.index()].kind.ports() == PortCount::One;
            let name = match &d.name {
                Some(n) => {
                    if let Some(err) = check_identifier("bond", n, d.origin) {
                        self.errors.push(err);
                    }
                    n.clone()
                }
                // A one-port names its bond, unless it already has one: then
                // the bond count check below reports the real problem.
                None if one_port(head) && element_bonds[head.index()].is_empty() => {
                    b.elements[head.index()].name.clone()
                }
                None if one_port(tail) && element_bonds[tail.index()].is_empty() => {
                    b.elements[tail.index()].name.clone()
                }
                None => format!("b{}", bonds.len() + 1),
            };
            if let Some(first) = names.get(&name) {
                self.errors.push(GraphError::DuplicateName {
                    what: "bond",
                    name: name.clone(),
                    span: d.origin,
                    first: *first,
                });
                continue;
            }
            names.insert(name.clone(), d.origin);
            let id = BondId::from_index(bonds.len());
            let effort = self.pool.symbol(&format!("{name}.e"), SymbolKind::Variable);
            let flow = self.pool.symbol(&format!("{name}.f"), SymbolKind::Variable);
            element_bonds[tail.index()].push(id);
            element_bonds[head.index()].push(id);
            bonds.push(Bond {
                name,
                tail,
                head,
                effort,
                flow,
                origin: d.origin,
            });
        }
        // Two-ports: port 1 takes power in, port 2 gives it out, when the
        // bonds say so; otherwise declaration order stands.
        for (i, d) in b.elements.iter().enumerate() {
            let list = &mut element_bonds[i];
            if d.kind.is_two_port() && list.len() == 2 {
                let me = ElementId::from_index(i);
                let first_out = bonds[list[0].index()].tail == me;
                let second_in = bonds[list[1].index()].head == me;
                if first_out && second_in {
                    list.swap(0, 1);
                }
            }
        }
        // Bond counts.
        for (i, d) in b.elements.iter().enumerate() {
            let n = element_bonds[i].len();
            if n == 0 {
                self.errors.push(GraphError::Unconnected {
                    element: d.name.clone(),
                    kind: d.kind,
                    span: d.origin,
                });
                continue;
            }
            let expected = match d.kind.ports() {
                PortCount::One if n != 1 => Some("exactly 1"),
                PortCount::Two if n != 2 => Some("exactly 2"),
                _ => None,
            };
            if let Some(expected) = expected {
                self.errors.push(GraphError::WrongBondCount {
                    element: d.name.clone(),
                    kind: d.kind,
                    expected,
                    found: n,
                    span: d.origin,
                });
            }
        }
        (bonds, element_bonds)
    }

    fn port_symbols(
        &mut self,
        bonds: &[Bond],
        element_bonds: &[Vec<BondId>],
    ) -> Vec<Option<PortSymbols>> {
        self.b
            .elements
            .iter()
            .enumerate()
            .map(|(i, d)| {
                if d.kind.ports() != PortCount::One || element_bonds[i].len() != 1 {
                    return None;
                }
                let bond = &bonds[element_bonds[i][0].index()];
                let energy = match d.kind {
                    ElementKind::I => Some(
                        self.pool
                            .symbol(&format!("{}.p", d.name), SymbolKind::State),
                    ),
                    ElementKind::C => Some(
                        self.pool
                            .symbol(&format!("{}.q", d.name), SymbolKind::State),
                    ),
                    _ => None,
                };
                Some(PortSymbols {
                    effort: bond.effort,
                    flow: bond.flow,
                    energy,
                })
            })
            .collect()
    }

    fn resolve_elements(
        &mut self,
        bonds: &[Bond],
        element_bonds: &[Vec<BondId>],
        ports: &[Option<PortSymbols>],
        signals: &mut [Signal],
    ) -> Vec<Element> {
        let _ = bonds;
        let b = self.b;
        let mut out = Vec::with_capacity(b.elements.len());
        for (i, d) in b.elements.iter().enumerate() {
            let law = self.resolve_law(i, d, ports[i], signals);
            out.push(Element {
                name: d.name.clone(),
                kind: d.kind,
                law: law.unwrap_or(Law::Junction),
                bonds: element_bonds[i].clone(),
                origin: d.origin,
            });
        }
        out
    }

    fn resolve_law(
        &mut self,
        i: usize,
        d: &ElementDecl,
        ports: Option<PortSymbols>,
        signals: &mut [Signal],
    ) -> Option<Law> {
        use ElementKind as K;
        let form_error = |reason: &str| GraphError::LawForm {
            element: d.name.clone(),
            kind: d.kind,
            reason: reason.to_string(),
            span: d.origin,
        };
        // Which forms each kind takes, and which port variables each form may use.
        let allowed: &[&str] = match (&d.law, d.kind) {
            (LawText::None, K::Zero | K::One) => return Some(Law::Junction),
            (LawText::None, _) => {
                self.errors
                    .push(form_error("needs a law (its value, modulus or parameter)"));
                return None;
            }
            (_, K::Zero | K::One) => {
                self.errors.push(form_error("a junction takes no law"));
                return None;
            }
            (LawText::Value(_), _) => &[],
            (LawText::Effort(_), K::R) => &["f"],
            (LawText::Effort(_), K::C) => &["q"],
            (LawText::Flow(_), K::R) => &["e"],
            (LawText::Flow(_), K::I) => &["p"],
            (LawText::Effort(_), K::I) => {
                self.errors.push(form_error(
                    "an I relates flow to momentum: give `f = φ(p)` or the inertance",
                ));
                return None;
            }
            (LawText::Flow(_), K::C) => {
                self.errors.push(form_error(
                    "a C relates effort to displacement: give `e = φ(q)` or the capacitance",
                ));
                return None;
            }
            (_, _) => {
                self.errors.push(form_error(
                    "takes only a value (sources) or a modulus (TF, GY)",
                ));
                return None;
            }
        };
        let text = d.law.text().unwrap_or("");
        let ast = match parse(text) {
            Ok(a) => a,
            Err(e) => {
                let span = e.span().and_then(|s| shift(s, d.law_offset)).or(d.origin);
                self.errors.push(GraphError::Expression {
                    owner: d.name.clone(),
                    source: e,
                    span,
                });
                return None;
            }
        };
        let mut locals: Vec<(&'static str, ExprId)> = Vec::new();
        if let Some(ps) = ports {
            for &name in allowed {
                let sym = match name {
                    "e" => ps.effort,
                    "f" => ps.flow,
                    _ => ps.energy?,
                };
                locals.push((name, self.pool.sym(sym)));
            }
        }
        let mut scope = LawScope {
            globals: &self.globals,
            locals,
            allow_signals: d.kind.is_modulated(),
            time: self.pool.find_symbol("t"),
            used_signals: Vec::new(),
            kind_note: "",
        };
        let lowered = self.pool.lower(&ast, &mut scope);
        let used = std::mem::take(&mut scope.used_signals);
        for (sig, span) in used {
            if !d.kind.is_modulated() {
                self.errors.push(GraphError::SignalIntoUnmodulated {
                    signal: signals[sig.index()].name.clone(),
                    element: d.name.clone(),
                    kind: d.kind,
                    span: shift(span, d.law_offset).or(d.origin),
                });
            } else if !signals[sig.index()]
                .targets
                .contains(&ElementId::from_index(i))
            {
                signals[sig.index()].targets.push(ElementId::from_index(i));
            }
        }
        let id = match lowered {
            Ok(id) => id,
            Err(e) => {
                let span = e.span().and_then(|s| shift(s, d.law_offset)).or(d.origin);
                self.errors.push(GraphError::Expression {
                    owner: d.name.clone(),
                    source: e,
                    span,
                });
                return None;
            }
        };
        Some(match (&d.law, d.kind) {
            (LawText::Value(_), K::R | K::C | K::I) => Law::Linear(id),
            (LawText::Value(_), K::TF | K::MTF | K::GY | K::MGY) => Law::Modulus(id),
            (LawText::Value(_), _) => Law::Source(id),
            (LawText::Effort(_), _) => Law::Effort(id),
            (LawText::Flow(_), _) => Law::Flow(id),
            (LawText::None, _) => Law::Junction,
        })
    }
}

/// Names inside a parameter expression: other parameters only.
struct ParamScope<'a> {
    globals: &'a HashMap<String, Global>,
}

impl Scope for ParamScope<'_> {
    fn name(&mut self, pool: &mut ExprPool, name: &str, span: Span) -> Result<ExprId, ExprError> {
        match self.globals.get(name) {
            Some(Global::Param(s)) => Ok(pool.sym(*s)),
            Some(_) => Err(ExprError::NotAllowed {
                span,
                name: name.to_string(),
                reason: "a parameter is a constant and may use only other parameters".into(),
            }),
            None => Err(ExprError::UnknownName {
                span,
                name: name.to_string(),
            }),
        }
    }

    fn table(&mut self, name: &str) -> Option<TableId> {
        match self.globals.get(name) {
            Some(Global::Table(t)) => Some(*t),
            _ => None,
        }
    }

    fn map(&mut self, name: &str) -> Option<MapId> {
        match self.globals.get(name) {
            Some(Global::Map(m)) => Some(*m),
            _ => None,
        }
    }
}

/// Names inside a law: the element's own port variables, parameters, time,
/// signals and tables.
pub(crate) struct LawScope<'a> {
    pub(crate) globals: &'a HashMap<String, Global>,
    pub(crate) locals: Vec<(&'static str, ExprId)>,
    pub(crate) allow_signals: bool,
    pub(crate) time: Option<Symbol>,
    pub(crate) used_signals: Vec<(SignalId, Span)>,
    pub(crate) kind_note: &'static str,
}

impl Scope for LawScope<'_> {
    fn name(&mut self, pool: &mut ExprPool, name: &str, span: Span) -> Result<ExprId, ExprError> {
        if let Some((_, id)) = self.locals.iter().find(|(n, _)| *n == name) {
            return Ok(*id);
        }
        if name == "t" {
            if let Some(t) = self.time {
                return Ok(pool.sym(t));
            }
        }
        match self.globals.get(name) {
            Some(Global::Param(s)) => Ok(pool.sym(*s)),
            Some(Global::Signal(s, id)) => {
                // Recorded either way; the caller reports use by a kind that
                // takes no signal, with the element's name.
                let _ = self.allow_signals;
                self.used_signals.push((*id, span));
                Ok(pool.sym(*s))
            }
            Some(Global::Table(_)) => Err(ExprError::NotAllowed {
                span,
                name: name.to_string(),
                reason: "it is a table: call it as `name(x)`".into(),
            }),
            Some(Global::Map(_)) => Err(ExprError::NotAllowed {
                span,
                name: name.to_string(),
                reason: "it is a 2-D table: call it as `name(x, y)`".into(),
            }),
            None if ["e", "f", "p", "q"].contains(&name) => Err(ExprError::NotAllowed {
                span,
                name: name.to_string(),
                reason: if self.kind_note.is_empty() {
                    "this law may not use that port variable (R: `e = φ(f)` or `f = φ(e)`; C: `e = φ(q)`; I: `f = φ(p)`; values and moduli use none)".into()
                } else {
                    format!("{} has no port variables", self.kind_note)
                },
            }),
            None => Err(ExprError::UnknownName {
                span,
                name: name.to_string(),
            }),
        }
    }

    fn table(&mut self, name: &str) -> Option<TableId> {
        match self.globals.get(name) {
            Some(Global::Table(t)) => Some(*t),
            _ => None,
        }
    }

    fn map(&mut self, name: &str) -> Option<MapId> {
        match self.globals.get(name) {
            Some(Global::Map(m)) => Some(*m),
            _ => None,
        }
    }
}

/// Kahn's algorithm: an order in which each item comes after its
/// dependencies, or the items of one circle.
pub(crate) fn topological_order(deps: &[Vec<usize>]) -> Result<Vec<usize>, Vec<usize>> {
    let n = deps.len();
    let mut users: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut pending: Vec<usize> = vec![0; n];
    for (i, ds) in deps.iter().enumerate() {
        for &d in ds {
            users[d].push(i);
            pending[i] += 1;
        }
    }
    let mut ready: Vec<usize> = (0..n).filter(|&i| pending[i] == 0).collect();
    ready.reverse();
    let mut order = Vec::with_capacity(n);
    while let Some(i) = ready.pop() {
        order.push(i);
        for &u in &users[i] {
            pending[u] -= 1;
            if pending[u] == 0 {
                ready.push(u);
            }
        }
    }
    if order.len() == n {
        return Ok(order);
    }
    // Walk dependencies among the unfinished until one repeats.
    let start = (0..n).find(|&i| pending[i] > 0).unwrap_or(0);
    let mut path = vec![start];
    let mut cur = start;
    loop {
        let Some(&next) = deps[cur].iter().find(|&&d| pending[d] > 0) else {
            return Err(path);
        };
        if let Some(pos) = path.iter().position(|&p| p == next) {
            let mut cycle = path[pos..].to_vec();
            cycle.push(next);
            return Err(cycle);
        }
        path.push(next);
        cur = next;
    }
}
