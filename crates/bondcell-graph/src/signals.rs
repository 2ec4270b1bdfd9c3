//! Signals, resolved: what each senses (a bond's effort or flow, a
//! storage element's state), the expressions that define the others, and
//! the two forms that make a signal more than a function of the instant:
//! `integ(rate, start)`, a state of the signal part, and
//! `sample(value, period, start)`, a value held between its samples.

use bondcell_expr::{parse, Ast, AstKind, ExprError, ExprId, SymbolKind};

use crate::builder::{
    shift, topological_order, Global, LawScope, Resolver, SignalDecl, SignalText,
};
use crate::error::GraphError;
use crate::graph::{Bond, Signal, SignalSource};
use crate::ids::BondId;

/// Name of the signal form that integrates: `integ(rate, start)`.
pub(crate) const INTEGRAL: &str = "integ";

/// Name of the signal form that samples and holds:
/// `sample(value, period, start)`.
pub(crate) const SAMPLE: &str = "sample";

/// What a signal's definition is, by its outermost call.
enum Form<'a> {
    /// An expression of other signals.
    Plain,
    /// `integ(rate[, start])`.
    Integral {
        rate: &'a Ast,
        start: Option<&'a Ast>,
    },
    /// `sample(value, period[, start])`.
    Sampled {
        value: &'a Ast,
        period: &'a Ast,
        start: Option<&'a Ast>,
    },
}

fn form(ast: &Ast) -> Form<'_> {
    match &ast.kind {
        AstKind::Call { name, args, .. } if name == INTEGRAL && (1..=2).contains(&args.len()) => {
            Form::Integral {
                rate: &args[0],
                start: args.get(1),
            }
        }
        AstKind::Call { name, args, .. } if name == SAMPLE && (2..=3).contains(&args.len()) => {
            Form::Sampled {
                value: &args[0],
                period: &args[1],
                start: args.get(2),
            }
        }
        _ => Form::Plain,
    }
}

/// `integ` or `sample` as the whole definition with the wrong number of
/// arguments: the error that says what they take.
fn wrong_arity(ast: &Ast) -> Option<ExprError> {
    let AstKind::Call {
        name,
        name_span,
        args,
    } = &ast.kind
    else {
        return None;
    };
    let takes = match name.as_str() {
        INTEGRAL => "its rate and, if it does not start at 0, its start: `integ(rate)` or `integ(rate, start)`",
        SAMPLE => "the value, the period and, if it is not 0 before the first sample, the start: `sample(value, period)` or `sample(value, period, start)`",
        _ => return None,
    };
    Some(ExprError::NotAllowed {
        span: *name_span,
        name: name.clone(),
        reason: format!("it takes {takes}; here it has {} argument(s)", args.len()),
    })
}

/// The kind of a signal's symbol, by its syntax alone (unparsable text is
/// reported where it is lowered): an integral is a state, a sampled signal
/// is held like an input between its samples.
pub(crate) fn symbol_kind(text: &str) -> SymbolKind {
    match parse(text).as_ref().map(form) {
        Ok(Form::Integral { .. }) => SymbolKind::State,
        Ok(Form::Sampled { .. }) => SymbolKind::Input,
        _ => SymbolKind::Variable,
    }
}

impl Resolver<'_> {
    pub(crate) fn declare_signals(&mut self, bonds: &[Bond]) -> Vec<Signal> {
        let b = self.b;
        let mut out = Vec::with_capacity(b.signals.len());
        for s in &b.signals {
            let Some(Global::Signal(symbol, _)) = self.globals.get(&s.name).copied() else {
                // Misnamed: already reported. Keep indices aligned.
                let symbol = self
                    .pool
                    .symbol(&format!("{}#invalid", s.name), SymbolKind::Variable);
                out.push(Signal {
                    name: s.name.clone(),
                    symbol,
                    source: SignalSource::Input,
                    targets: Vec::new(),
                    origin: s.origin,
                });
                continue;
            };
            let find_bond = |name: &str| {
                bonds
                    .iter()
                    .position(|bd| bd.name == name)
                    .map(BondId::from_index)
            };
            let source = match &s.source {
                SignalText::Effort(n) | SignalText::Flow(n) => match find_bond(n) {
                    Some(id) if matches!(s.source, SignalText::Effort(_)) => {
                        SignalSource::Effort(id)
                    }
                    Some(id) => SignalSource::Flow(id),
                    None => {
                        self.errors.push(GraphError::UnknownBond {
                            signal: s.name.clone(),
                            name: n.clone(),
                            span: s.origin,
                        });
                        SignalSource::Input
                    }
                },
                SignalText::State(n) => match self.element_index.get(n.as_str()) {
                    Some(&id) if b.elements[id.index()].kind.is_storage() => {
                        SignalSource::State(id)
                    }
                    Some(_) => {
                        self.errors.push(GraphError::NotAStorage {
                            signal: s.name.clone(),
                            element: n.clone(),
                            span: s.origin,
                        });
                        SignalSource::Input
                    }
                    None => {
                        self.errors.push(GraphError::UnknownElement {
                            name: n.clone(),
                            span: s.origin,
                        });
                        SignalSource::Input
                    }
                },
                SignalText::Input => SignalSource::Input,
                // Filled in by `resolve_signal_exprs`.
                SignalText::Expr(_) => SignalSource::Expr(self.pool.num(0.0)),
            };
            out.push(Signal {
                name: s.name.clone(),
                symbol,
                source,
                targets: Vec::new(),
                origin: s.origin,
            });
        }
        out
    }

    pub(crate) fn resolve_signal_exprs(&mut self, signals: &mut [Signal]) {
        let b = self.b;
        let mut asts = vec![None; b.signals.len()];
        let mut deps: Vec<Vec<usize>> = vec![Vec::new(); b.signals.len()];
        for (i, s) in b.signals.iter().enumerate() {
            let SignalText::Expr(text) = &s.source else {
                continue;
            };
            match parse(text) {
                Ok(ast) => {
                    // An integral depends on its rate only through its
                    // state, a sampled signal on its value only through
                    // the hold: `y = integ((u - y)/tau)` is no circle.
                    if matches!(form(&ast), Form::Plain) {
                        for (n, _) in ast.names() {
                            if let Some(Global::Signal(_, j)) = self.globals.get(n) {
                                deps[i].push(j.index());
                            }
                        }
                    }
                    asts[i] = Some(ast);
                }
                Err(e) => self.expression_error(s, e),
            }
        }
        if let Err(cycle) = topological_order(&deps) {
            self.errors.push(GraphError::Circular {
                what: "signals",
                names: cycle.iter().map(|&i| b.signals[i].name.clone()).collect(),
                span: b.signals[cycle[0]].origin,
            });
            return;
        }
        for (i, s) in b.signals.iter().enumerate() {
            let Some(ast) = &asts[i] else { continue };
            let source = match form(ast) {
                Form::Plain => match wrong_arity(ast) {
                    Some(e) => {
                        self.expression_error(s, e);
                        None
                    }
                    None => self.lower_signal(s, ast).map(SignalSource::Expr),
                },
                Form::Integral { rate, start } => {
                    let rate = self.lower_signal(s, rate);
                    let start = self.lower_fixed(s, start, "the start of `integ(rate, start)`");
                    rate.zip(start)
                        .map(|(rate, start)| SignalSource::Integral { rate, start })
                }
                Form::Sampled {
                    value,
                    period,
                    start,
                } => {
                    let value = self.lower_signal(s, value);
                    let period =
                        self.lower_fixed(s, Some(period), "the period of `sample(value, period)`");
                    let start =
                        self.lower_fixed(s, start, "the start of `sample(value, period, start)`");
                    match (value, period, start) {
                        (Some(value), Some(period), Some(start)) => Some(SignalSource::Sampled {
                            value,
                            period,
                            start,
                        }),
                        _ => None,
                    }
                }
            };
            if let Some(source) = source {
                signals[i].source = source;
            }
        }
    }

    /// A signal's expression (or an integral's rate) in the pool, or the
    /// error recorded.
    fn lower_signal(&mut self, s: &SignalDecl, ast: &Ast) -> Option<ExprId> {
        let mut scope = LawScope {
            globals: &self.globals,
            locals: Vec::new(),
            allow_signals: true,
            time: self.pool.find_symbol("t"),
            used_signals: Vec::new(),
            kind_note: "a signal",
        };
        match self.pool.lower(ast, &mut scope) {
            Ok(id) => Some(id),
            Err(e) => {
                self.expression_error(s, e);
                None
            }
        }
    }

    /// An argument fixed before the run (a start, a period): parameters
    /// and numbers only; zero when absent.
    fn lower_fixed(
        &mut self,
        s: &SignalDecl,
        ast: Option<&Ast>,
        what: &'static str,
    ) -> Option<ExprId> {
        let Some(ast) = ast else {
            return Some(self.pool.num(0.0));
        };
        let value = self.lower_signal(s, ast)?;
        let time = self.pool.find_symbol("t");
        let moving =
            self.pool.symbols_in(value).into_iter().find(|&x| {
                Some(x) == time || self.pool.symbol_info(x).kind != SymbolKind::Parameter
            });
        match moving {
            None => Some(value),
            Some(x) => {
                self.errors.push(GraphError::NotFixed {
                    signal: s.name.clone(),
                    what,
                    name: self.pool.symbol_name(x).to_string(),
                    span: shift(ast.span, s.text_offset).or(s.origin),
                });
                None
            }
        }
    }

    fn expression_error(&mut self, s: &SignalDecl, e: ExprError) {
        let span = e
            .span()
            .and_then(|sp| shift(sp, s.text_offset))
            .or(s.origin);
        self.errors.push(GraphError::Expression {
            owner: s.name.clone(),
            source: e,
            span,
        });
    }
}
