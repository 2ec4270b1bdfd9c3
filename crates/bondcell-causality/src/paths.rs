//! Zero-order causal paths: which bond variable is computed from which, with
//! integrations cut out. A cycle in that graph is an algebraic loop.

use std::collections::HashMap;

use bondcell_expr::{Node, Symbol};
use bondcell_graph::{BondGraph, BondId, ElementId, ElementKind, SignalSource};

use crate::result::{AlgebraicLoop, Causality};
use crate::scc::Digraph;

/// Node of the variable graph: effort of bond b is `2b`, flow is `2b+1`.
fn effort(b: BondId) -> usize {
    2 * b.index()
}

fn flow(b: BondId) -> usize {
    2 * b.index() + 1
}

/// The bond variables each signal reads, through signal expressions.
fn sensed(g: &BondGraph) -> Vec<Vec<usize>> {
    let by_symbol: HashMap<Symbol, usize> =
        g.signals().map(|(id, s)| (s.symbol, id.index())).collect();
    let mut out = vec![Vec::new(); g.signals().count()];
    for (id, _) in g.signals() {
        let mut stack = vec![id.index()];
        let mut seen = vec![false; out.len()];
        while let Some(i) = stack.pop() {
            if std::mem::replace(&mut seen[i], true) {
                continue;
            }
            match g.signal(bondcell_graph::SignalId::from_index(i)).source {
                SignalSource::Effort(b) => out[id.index()].push(effort(b)),
                SignalSource::Flow(b) => out[id.index()].push(flow(b)),
                SignalSource::Expr(e) => {
                    for n in g.pool().reachable(&[e]) {
                        if let Node::Sym(s) = g.pool().node(n) {
                            if let Some(&j) = by_symbol.get(&s) {
                                stack.push(j);
                            }
                        }
                    }
                }
                // An integral is a state and a sampled signal is held:
                // what they read does not reach an element's output
                // within an instant.
                SignalSource::State(_)
                | SignalSource::Input
                | SignalSource::Integral { .. }
                | SignalSource::Sampled { .. } => {}
            }
        }
    }
    out
}

/// The edges `output → input` of every element under the given causality.
pub(crate) fn dependency_edges(g: &BondGraph, c: &Causality) -> Vec<(usize, usize)> {
    let signal_inputs = sensed(g);
    let mut edges = Vec::new();
    for (x, el) in g.elements() {
        let recv = |b: BondId| c.receives_effort(g, b, x);
        let mut outputs: Vec<usize> = Vec::new();
        match el.kind {
            ElementKind::R => {
                if let Some(&b) = el.bonds.first() {
                    match recv(b) {
                        Some(true) => edges.push((flow(b), effort(b))),
                        Some(false) => edges.push((effort(b), flow(b))),
                        None => {}
                    }
                }
            }
            ElementKind::Se | ElementKind::MSe | ElementKind::Sf | ElementKind::MSf => {
                if let Some(&b) = el.bonds.first() {
                    outputs.push(if el.kind.symbol().ends_with("e") {
                        effort(b)
                    } else {
                        flow(b)
                    });
                }
            }
            ElementKind::TF | ElementKind::MTF | ElementKind::GY | ElementKind::MGY
                if el.bonds.len() == 2 =>
            {
                let (b1, b2) = (el.bonds[0], el.bonds[1]);
                let through = matches!(el.kind, ElementKind::TF | ElementKind::MTF);
                match (through, recv(b1), recv(b2)) {
                    (true, Some(true), _) => {
                        edges.push((effort(b2), effort(b1)));
                        edges.push((flow(b1), flow(b2)));
                        outputs.extend([effort(b2), flow(b1)]);
                    }
                    (true, Some(false), _) => {
                        edges.push((effort(b1), effort(b2)));
                        edges.push((flow(b2), flow(b1)));
                        outputs.extend([effort(b1), flow(b2)]);
                    }
                    (false, Some(true), _) => {
                        edges.push((flow(b1), effort(b2)));
                        edges.push((flow(b2), effort(b1)));
                        outputs.extend([flow(b1), flow(b2)]);
                    }
                    (false, Some(false), _) => {
                        edges.push((effort(b1), flow(b2)));
                        edges.push((effort(b2), flow(b1)));
                        outputs.extend([effort(b1), effort(b2)]);
                    }
                    _ => {}
                }
            }
            ElementKind::Zero | ElementKind::One => {
                let zero = el.kind == ElementKind::Zero;
                // The bond that brings the common variable in.
                let Some(&key) = el.bonds.iter().find(|&&b| recv(b) == Some(zero)) else {
                    continue;
                };
                for &b in &el.bonds {
                    if b == key {
                        continue;
                    }
                    if zero {
                        edges.push((effort(b), effort(key)));
                        edges.push((flow(key), flow(b)));
                    } else {
                        edges.push((flow(b), flow(key)));
                        edges.push((effort(key), effort(b)));
                    }
                }
            }
            // Storage: integral causality computes from the state, derivative
            // causality through a time derivative; neither is zero-order.
            _ => {}
        }
        if el.kind.is_modulated() {
            for (sid, _) in g.signals().filter(|(_, s)| s.targets.contains(&x)) {
                for &o in &outputs {
                    for &i in &signal_inputs[sid.index()] {
                        edges.push((o, i));
                    }
                }
            }
        }
    }
    edges
}

/// Every algebraic loop of the graph under its causality.
pub(crate) fn algebraic_loops(g: &BondGraph, c: &Causality) -> Vec<AlgebraicLoop> {
    let edges = dependency_edges(g, c);
    let graph = Digraph::from_edges(2 * g.bond_count(), &edges);
    let mut loops = Vec::new();
    for comp in graph.components() {
        if comp.len() < 2 && !comp.iter().any(|&v| graph.has_self_loop(v)) {
            continue;
        }
        let mut bonds: Vec<BondId> = comp.iter().map(|v| BondId::from_index(v / 2)).collect();
        bonds.sort();
        bonds.dedup();
        let mut resistors = Vec::new();
        let mut elements = Vec::new();
        for &b in &bonds {
            let bond = g.bond(b);
            for x in [bond.tail, bond.head] {
                let list: &mut Vec<ElementId> = if g.element(x).kind == ElementKind::R {
                    &mut resistors
                } else {
                    &mut elements
                };
                if !list.contains(&x) {
                    list.push(x);
                }
            }
        }
        resistors.sort();
        elements.sort();
        loops.push(AlgebraicLoop {
            resistors,
            elements,
            bonds,
        });
    }
    loops.sort_by(|a, b| a.bonds.cmp(&b.bonds));
    loops
}
