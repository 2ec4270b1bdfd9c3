//! Element by element, the definitions that causality implies: each bond
//! variable, signal and state rate written as an expression of others.

use bondcell_causality::{Causality, StorageCausality};
use bondcell_expr::{ExprId, ExprPool, Symbol, SymbolKind};
use bondcell_graph::{BondGraph, BondId, ElementId, ElementKind, Law, SignalId, SignalSource};

use crate::error::EquationError;

/// A state of the equations: the energy variable of a storage element in
/// integral causality, or an integral signal of the signal part.
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Its symbol (`I1.p`, `K1.q`, or the signal's name).
    pub symbol: Symbol,
    /// The symbol of its rate, `der(I1.p)`.
    pub rate: Symbol,
    /// What it belongs to.
    pub origin: StateOrigin,
    /// Its value at the start of a run unless told otherwise, an
    /// expression of parameters: zero for storage (a model's `init` sets
    /// it), the declared start for an integral signal.
    pub start: ExprId,
}

/// Where a state comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateOrigin {
    /// The p or q of a C or I.
    Storage(ElementId),
    /// A signal `integ(rate, start)`: a filter, a controller's integral.
    Signal(SignalId),
}

impl State {
    /// The C or I the state belongs to, if it is one's.
    pub fn element(&self) -> Option<ElementId> {
        match self.origin {
            StateOrigin::Storage(x) => Some(x),
            StateOrigin::Signal(_) => None,
        }
    }
}

/// A storage element in derivative causality: its energy variable is an
/// algebraic function of the states, and its rate follows by differentiation.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Dependent {
    pub element: ElementId,
    /// `J2.p`: defined in the first pass as `I·f`.
    pub energy: Symbol,
    /// `der(J2.p)`: a placeholder until the rate system is solved.
    pub rate: Symbol,
}

/// A sampled signal before resolution: its value is defined under the
/// placeholder `next`.
pub(crate) struct Sampling {
    pub signal: SignalId,
    pub symbol: Symbol,
    pub next: Symbol,
    pub period: ExprId,
    pub start: ExprId,
}

pub(crate) struct Relations {
    /// `symbol := expression`, one per unknown.
    pub defs: Vec<(Symbol, ExprId)>,
    pub states: Vec<State>,
    pub sampled: Vec<Sampling>,
    pub dependents: Vec<Dependent>,
    pub inputs: Vec<Symbol>,
}

/// +1 when the bond points into `x`, −1 when it leaves it.
fn orientation(g: &BondGraph, b: BondId, x: ElementId) -> f64 {
    if g.bond(b).head == x {
        1.0
    } else {
        -1.0
    }
}

pub(crate) fn derive(
    g: &BondGraph,
    c: &Causality,
    pool: &mut ExprPool,
) -> Result<Relations, EquationError> {
    let mut r = Relations {
        defs: Vec::with_capacity(2 * g.bond_count()),
        states: Vec::new(),
        sampled: Vec::new(),
        dependents: Vec::new(),
        inputs: Vec::new(),
    };
    for (x, el) in g.elements() {
        let recv = |b: BondId| c.receives_effort(g, b, x).unwrap_or(false);
        match el.kind {
            ElementKind::Se | ElementKind::MSe | ElementKind::Sf | ElementKind::MSf => {
                let (Some(&b), Law::Source(v)) = (el.bonds.first(), el.law) else {
                    continue;
                };
                let bond = g.bond(b);
                let target = if matches!(el.kind, ElementKind::Se | ElementKind::MSe) {
                    bond.effort
                } else {
                    bond.flow
                };
                r.defs.push((target, v));
            }
            ElementKind::I | ElementKind::C | ElementKind::R => one_port(g, c, pool, x, &mut r)?,
            ElementKind::TF | ElementKind::MTF | ElementKind::GY | ElementKind::MGY => {
                let Law::Modulus(m) = el.law else { continue };
                let (b1, b2) = (el.bonds[0], el.bonds[1]);
                let (p1, p2) = (g.bond(b1), g.bond(b2));
                // Flow signs: port 1 counts power in, port 2 power out.
                let s = pool.num(orientation(g, b1, x) * -orientation(g, b2, x));
                let (e1, f1, e2, f2) = (
                    pool.sym(p1.effort),
                    pool.sym(p1.flow),
                    pool.sym(p2.effort),
                    pool.sym(p2.flow),
                );
                if matches!(el.kind, ElementKind::TF | ElementKind::MTF) {
                    // f₂ = m·f₁, e₁ = m·e₂
                    if recv(b1) {
                        let e = pool.div(e1, m);
                        let sf = pool.mul(s, f2);
                        let f = pool.div(sf, m);
                        r.defs.push((p2.effort, e));
                        r.defs.push((p1.flow, f));
                    } else {
                        let e = pool.mul(m, e2);
                        let mf = pool.mul(m, f1);
                        let f = pool.mul(s, mf);
                        r.defs.push((p1.effort, e));
                        r.defs.push((p2.flow, f));
                    }
                } else {
                    // e₁ = r·f₂, e₂ = r·f₁ (flows with their port signs)
                    let (s1, s2) = (
                        pool.num(orientation(g, b1, x)),
                        pool.num(-orientation(g, b2, x)),
                    );
                    if recv(b1) {
                        // Effort in on both sides: flows out.
                        let a = pool.div(e1, m);
                        let f2v = pool.mul(s2, a);
                        let b = pool.div(e2, m);
                        let f1v = pool.mul(s1, b);
                        r.defs.push((p2.flow, f2v));
                        r.defs.push((p1.flow, f1v));
                    } else {
                        let sf2 = pool.mul(s2, f2);
                        let e1v = pool.mul(m, sf2);
                        let sf1 = pool.mul(s1, f1);
                        let e2v = pool.mul(m, sf1);
                        r.defs.push((p1.effort, e1v));
                        r.defs.push((p2.effort, e2v));
                    }
                }
            }
            ElementKind::Zero | ElementKind::One => {
                let zero = el.kind == ElementKind::Zero;
                let Some(&key) = el.bonds.iter().find(|&&b| recv(b) == zero) else {
                    continue;
                };
                let kb = g.bond(key);
                let (common, key_sum) = if zero {
                    (kb.effort, kb.flow)
                } else {
                    (kb.flow, kb.effort)
                };
                let common_e = pool.sym(common);
                let mut terms = Vec::with_capacity(el.bonds.len());
                for &b in &el.bonds {
                    if b == key {
                        continue;
                    }
                    let bond = g.bond(b);
                    let (copy, summed) = if zero {
                        (bond.effort, bond.flow)
                    } else {
                        (bond.flow, bond.effort)
                    };
                    r.defs.push((copy, common_e));
                    let v = pool.sym(summed);
                    terms.push(if orientation(g, b, x) > 0.0 {
                        v
                    } else {
                        pool.neg(v)
                    });
                }
                // Σ sᵢ·vᵢ = 0 solved for the key bond's variable.
                let sum = pool.sum(terms);
                let v = if orientation(g, key, x) > 0.0 {
                    pool.neg(sum)
                } else {
                    sum
                };
                r.defs.push((key_sum, v));
            }
        }
    }
    for (id, s) in g.signals() {
        let def = match s.source {
            SignalSource::Effort(b) => pool.sym(g.bond(b).effort),
            SignalSource::Flow(b) => pool.sym(g.bond(b).flow),
            SignalSource::State(x) => match g.ports(x).and_then(|p| p.energy) {
                Some(e) => pool.sym(e),
                None => continue,
            },
            SignalSource::Expr(e) => e,
            SignalSource::Integral { rate, start } => {
                let rate_symbol = pool.symbol(
                    &format!("der({})", pool.symbol_name(s.symbol)),
                    SymbolKind::StateRate,
                );
                r.states.push(State {
                    symbol: s.symbol,
                    rate: rate_symbol,
                    origin: StateOrigin::Signal(id),
                    start,
                });
                r.defs.push((rate_symbol, rate));
                continue;
            }
            SignalSource::Sampled {
                value,
                period,
                start,
            } => {
                let next = pool.symbol(
                    &format!("next({})", pool.symbol_name(s.symbol)),
                    SymbolKind::Variable,
                );
                r.defs.push((next, value));
                r.sampled.push(Sampling {
                    signal: id,
                    symbol: s.symbol,
                    next,
                    period,
                    start,
                });
                continue;
            }
            SignalSource::Input => {
                r.inputs.push(s.symbol);
                continue;
            }
        };
        r.defs.push((s.symbol, def));
    }
    Ok(r)
}

/// Definitions of a C, I or R, with its bond's flow counted into it.
fn one_port(
    g: &BondGraph,
    c: &Causality,
    pool: &mut ExprPool,
    x: ElementId,
    r: &mut Relations,
) -> Result<(), EquationError> {
    let el = g.element(x);
    let (Some(&b), Some(ports)) = (el.bonds.first(), g.ports(x)) else {
        return Ok(());
    };
    let sigma = orientation(g, b, x);
    let (e_sym, f_sym) = (ports.effort, ports.flow);
    let e = pool.sym(e_sym);
    let f_bond = pool.sym(f_sym);
    // The element's own flow (into it) and a law rewritten in bond variables.
    let f_local = if sigma > 0.0 {
        f_bond
    } else {
        pool.neg(f_bond)
    };
    let in_bond_terms = |pool: &mut ExprPool, law: ExprId| -> ExprId {
        if sigma > 0.0 {
            law
        } else {
            pool.substitute(law, &mut |s| (s == f_sym).then_some(f_local))
        }
    };
    let to_bond_flow =
        |pool: &mut ExprPool, local: ExprId| if sigma > 0.0 { local } else { pool.neg(local) };
    let receives = c.receives_effort(g, b, x).unwrap_or(false);
    match el.kind {
        ElementKind::I | ElementKind::C => {
            let Some(energy) = ports.energy else {
                return Ok(());
            };
            let rate = pool.symbol(
                &format!("der({})", pool.symbol_name(energy)),
                SymbolKind::StateRate,
            );
            let integral = c.storage_causality(x) == Some(StorageCausality::Integral);
            let energy_e = pool.sym(energy);
            let is_i = el.kind == ElementKind::I;
            if integral {
                let start = pool.num(0.0);
                r.states.push(State {
                    symbol: energy,
                    rate,
                    origin: StateOrigin::Storage(x),
                    start,
                });
                if is_i {
                    let flow = match el.law {
                        Law::Linear(m) => pool.div(energy_e, m),
                        Law::Flow(phi) => phi,
                        _ => return Ok(()),
                    };
                    let fb = to_bond_flow(pool, flow);
                    r.defs.push((f_sym, fb));
                    r.defs.push((rate, e));
                } else {
                    let effort = match el.law {
                        Law::Linear(cap) => pool.div(energy_e, cap),
                        Law::Effort(phi) => phi,
                        _ => return Ok(()),
                    };
                    r.defs.push((e_sym, effort));
                    r.defs.push((rate, f_local));
                }
            } else {
                let Law::Linear(param) = el.law else {
                    return Err(EquationError::NonlinearDerivativeStorage {
                        element: el.name.clone(),
                        kind: el.kind,
                    });
                };
                r.dependents.push(Dependent {
                    element: x,
                    energy,
                    rate,
                });
                let rate_e = pool.sym(rate);
                if is_i {
                    // p = I·f, e = dp/dt
                    let p = pool.mul(param, f_local);
                    r.defs.push((energy, p));
                    r.defs.push((e_sym, rate_e));
                } else {
                    // q = C·e, f = dq/dt
                    let q = pool.mul(param, e);
                    r.defs.push((energy, q));
                    let fb = to_bond_flow(pool, rate_e);
                    r.defs.push((f_sym, fb));
                }
            }
        }
        ElementKind::R => {
            if !receives {
                // R sets the effort from the flow.
                let effort = match el.law {
                    Law::Linear(res) => pool.mul(res, f_local),
                    Law::Effort(phi) => in_bond_terms(pool, phi),
                    Law::Flow(phi) => {
                        // Inverted law: e := e + (f − φ(e)), a fixed point
                        // that the loop solver turns into a Newton residual
                        // (or solves directly when φ is linear).
                        let res = pool.sub(f_local, phi);
                        pool.add(e, res)
                    }
                    _ => return Ok(()),
                };
                r.defs.push((e_sym, effort));
            } else {
                let flow_local = match el.law {
                    Law::Linear(res) => Some(pool.div(e, res)),
                    Law::Flow(phi) => Some(phi),
                    _ => None,
                };
                let flow = match (flow_local, el.law) {
                    (Some(fl), _) => to_bond_flow(pool, fl),
                    (None, Law::Effort(phi)) => {
                        // Inverted law: f := f + σ·(e − φ(σ f)).
                        let phi = in_bond_terms(pool, phi);
                        let res = pool.sub(e, phi);
                        let res = if sigma > 0.0 { res } else { pool.neg(res) };
                        pool.add(f_bond, res)
                    }
                    _ => return Ok(()),
                };
                r.defs.push((f_sym, flow));
            }
        }
        _ => {}
    }
    Ok(())
}
