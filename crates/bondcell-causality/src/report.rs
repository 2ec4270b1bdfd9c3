//! The causality result in words, for people.

use std::fmt::Write;

use bondcell_graph::{BondGraph, ElementId, ElementKind, End, SignalSource};

use crate::result::{Causality, StorageCausality};
use crate::rules::Rule;

fn label(g: &BondGraph, x: ElementId) -> String {
    let el = g.element(x);
    if el.kind.is_junction() {
        format!("{}-junction `{}`", el.kind.symbol(), el.name)
    } else {
        el.label()
    }
}

/// A report of the causality of `g`: strokes per bond, states, derivative
/// causality with its cause and cure, algebraic loops, inverted laws and
/// conflicts.
pub fn describe(g: &BondGraph, c: &Causality) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "Bonds (the stroke end receives the effort):");
    for (b, bond) in g.bonds() {
        let tail = g.element(bond.tail).label();
        let head = g.element(bond.head).label();
        let stroke = match c.stroke(b) {
            Some(End::Head) => format!("stroke at {head}"),
            Some(End::Tail) => format!("stroke at {tail}"),
            None => "no causality".to_string(),
        };
        let _ = writeln!(out, "  {:<10} {tail} ⇀ {head}: {stroke}", bond.name);
    }
    let states: Vec<String> = c
        .storage
        .iter()
        .filter(|(_, k)| *k == StorageCausality::Integral)
        .map(|(x, _)| {
            let el = g.element(*x);
            let var = if el.kind == ElementKind::I { "p" } else { "q" };
            format!("{}.{var}", el.name)
        })
        .collect();
    let _ = writeln!(
        out,
        "States ({}): {}",
        states.len(),
        if states.is_empty() {
            "none".into()
        } else {
            states.join(", ")
        }
    );
    // The signal part's own memory: integrals are states too, sampled
    // signals held values.
    let (mut integrals, mut sampled) = (Vec::new(), Vec::new());
    for (_, s) in g.signals() {
        match s.source {
            SignalSource::Integral { .. } => integrals.push(s.name.clone()),
            SignalSource::Sampled { period, .. } => {
                sampled.push(format!("{} (every {} s)", s.name, g.pool().to_text(period)))
            }
            _ => {}
        }
    }
    if !integrals.is_empty() {
        let _ = writeln!(
            out,
            "Signal states ({}, integ): {}",
            integrals.len(),
            integrals.join(", ")
        );
    }
    if !sampled.is_empty() {
        let _ = writeln!(
            out,
            "Sampled and held ({}): {}",
            sampled.len(),
            sampled.join(", ")
        );
    }
    for d in &c.derivative {
        let el = g.element(d.element);
        let root = g.element(d.root);
        let via: Vec<String> = d.path.iter().map(|&x| label(g, x)).collect();
        let via = if via.is_empty() {
            String::new()
        } else {
            format!(" through {}", via.join(", "))
        };
        let imposed = if el.kind == ElementKind::I {
            "flow"
        } else {
            "effort"
        };
        let _ = writeln!(
            out,
            "Derivative causality ({}): {} has its {imposed} imposed{via} by {}.",
            Rule::StorageDerivativeWhenForced.id(),
            el.label(),
            root.label()
        );
        let cure = match (el.kind, root.kind) {
            (ElementKind::I, ElementKind::I) => format!(
                "  It moves rigidly with {}: it adds no state, and its inertia merges with that one (the equations show the equivalent inertia).",
                root.label()
            ),
            (ElementKind::C, ElementKind::C) => format!(
                "  It is in parallel with {}: it adds no state, and the compliances merge.",
                root.label()
            ),
            (ElementKind::C, _) => format!(
                "  A compliance cannot take a given effort ({} fixes it); put an inertia on that side before the C (for a shaft: the powertrain inertia) to give it integral causality.",
                root.label()
            ),
            (ElementKind::I, _) => format!(
                "  An inertia cannot take a given flow ({} fixes it); the source must supply the effort I·df/dt, or put a compliance between them.",
                root.label()
            ),
            _ => String::new(),
        };
        if !cure.is_empty() {
            let _ = writeln!(out, "{cure}");
        }
    }
    for l in &c.algebraic_loops {
        let rs: Vec<String> = l.resistors.iter().map(|&x| g.element(x).label()).collect();
        let bs: Vec<String> = l.bonds.iter().map(|&b| g.bond(b).name.clone()).collect();
        let _ = writeln!(
            out,
            "Algebraic loop: {} and bonds {} depend on each other with no integration between them; they are solved together.",
            if rs.is_empty() { "no R".to_string() } else { rs.join(", ") },
            bs.join(", ")
        );
    }
    for &x in &c.inverted_laws {
        let _ = writeln!(
            out,
            "{}: its law is given in the other form than its causality needs; it is inverted by Newton's method at run time.",
            g.element(x).label()
        );
    }
    for &b in &c.arbitrary {
        let _ = writeln!(
            out,
            "Bond {} took an arbitrary causality ({}).",
            g.bond(b).name,
            Rule::ArbitraryChoice.id()
        );
    }
    for k in &c.conflicts {
        let roots: Vec<String> = k.roots.iter().map(|&x| g.element(x).label()).collect();
        let _ = writeln!(
            out,
            "Conflict ({}) at {}: {}; it is violated by {}.",
            k.rule.id(),
            label(g, k.at),
            k.rule.text(),
            roots.join(" and ")
        );
    }
    out
}
