//! `bondcell check`: the causality report of a model file.

use std::path::Path;

use bondcell_causality::{assign, describe, StorageCausality};
use bondcell_equations::EquationError;
use bondcell_graph::{BondGraph, ElementKind, End};
use bondcell_lang::{render_all, Diagnostic, Model};
use serde_json::{json, Value};

use crate::exit::{Outcome, Status};
use crate::model_file;

/// Run `check`.
pub fn run(path: &Path, as_json: bool) -> Outcome {
    let model = model_file::load(path)?;
    let g = &model.graph;
    let c = assign(g);
    let equations = bondcell_equations::derive_with(g, &c);
    let sound = c.is_complete() && equations.is_ok();
    if as_json {
        println!(
            "{}",
            serde_json::to_string_pretty(&report_json(&model, &c, &equations)).unwrap_or_default()
        );
    } else {
        print!("{}", describe(g, &c));
        if let Ok(sys) = &equations {
            print_merges(sys);
        }
        // Problems again, pointing at the lines of the model file.
        let diags = diagnostics(&model, &c, equations.as_ref().err());
        if !diags.is_empty() {
            eprint!("{}", render_all(&model.source, &diags));
        }
        println!(
            "{}",
            if sound {
                "The model is sound."
            } else {
                "The model cannot be simulated as it is."
            }
        );
    }
    Ok(if sound {
        Status::Ok
    } else {
        Status::ModelProblem
    })
}

fn print_merges(sys: &bondcell_equations::EquationSystem) {
    print!("{}", sys.merged_text(bondcell_equations::Notation::Text));
}

/// Causality problems as diagnostics at the elements' declarations.
pub(crate) fn diagnostics(
    model: &Model,
    c: &bondcell_causality::Causality,
    eq: Option<&bondcell_equations::EquationError>,
) -> Vec<Diagnostic> {
    let g = &model.graph;
    let mut out = Vec::new();
    let at = |d: Diagnostic, span: Option<bondcell_expr::Span>| match span {
        Some(s) => d.at(s),
        None => d,
    };
    for k in &c.conflicts {
        let roots: Vec<String> = k.roots.iter().map(|&r| g.element(r).label()).collect();
        let d = Diagnostic::error(format!(
            "causal conflict at `{}`: {} ({})",
            g.element(k.at).name,
            k.rule.text(),
            k.rule.id()
        ))
        .note(format!("violated by {}", roots.join(" and ")));
        out.push(at(d, g.element(k.at).origin));
    }
    // The element a fatal problem of the equations is about: the problem
    // is reported there, as an error, and not again as a warning.
    let fatal_at = eq.and_then(|e| match e {
        EquationError::DerivativeOfInput { element, .. }
        | EquationError::NonlinearDerivativeStorage { element, .. } => g.find_element(element),
        _ => None,
    });
    for d in &c.derivative {
        if Some(d.element) == fatal_at {
            continue;
        }
        let el = g.element(d.element);
        let diag = Diagnostic::warning(format!("{} is in derivative causality", el.label()))
            .note(format!("imposed by {}", g.element(d.root).label()));
        out.push(at(diag, el.origin));
    }
    if let Some(e) = eq {
        if c.is_complete() {
            let span = fatal_at.and_then(|x| g.element(x).origin);
            out.push(at(Diagnostic::error(e.to_string()), span));
        }
    }
    out
}

fn stroke_name(
    g: &BondGraph,
    c: &bondcell_causality::Causality,
    b: bondcell_graph::BondId,
) -> Value {
    match c.stroke(b) {
        Some(End::Head) => json!({"end": "head", "at": g.element(g.bond(b).head).name}),
        Some(End::Tail) => json!({"end": "tail", "at": g.element(g.bond(b).tail).name}),
        None => Value::Null,
    }
}

/// The causality report of `check --json` for a loaded model.
pub fn report(model: &Model) -> Value {
    let c = assign(&model.graph);
    let equations = bondcell_equations::derive_with(&model.graph, &c);
    report_json(model, &c, &equations)
}

fn report_json(
    model: &Model,
    c: &bondcell_causality::Causality,
    eq: &Result<bondcell_equations::EquationSystem, bondcell_equations::EquationError>,
) -> Value {
    let g = &model.graph;
    let name = |x: bondcell_graph::ElementId| g.element(x).name.clone();
    let bonds: Vec<Value> = g
        .bonds()
        .map(|(b, bond)| {
            json!({
                "name": bond.name,
                "tail": name(bond.tail),
                "head": name(bond.head),
                "stroke": stroke_name(g, c, b),
                "effort_set_by": c.effort_setter(g, b).map(name),
            })
        })
        .collect();
    let states: Vec<String> = c
        .storage
        .iter()
        .filter(|(_, k)| *k == StorageCausality::Integral)
        .map(|(x, _)| {
            format!(
                "{}.{}",
                name(*x),
                if g.element(*x).kind == ElementKind::I {
                    "p"
                } else {
                    "q"
                }
            )
        })
        .collect();
    let merged: Vec<Value> = match eq {
        Ok(sys) => {
            let v = sys.point(
                &vec![0.0; sys.states.len()],
                &vec![0.0; sys.inputs.len()],
                0.0,
            );
            sys.merged
                .iter()
                .map(|m| {
                    json!({
                        "element": m.name,
                        "into": m.into.iter().map(|(_, n, e)| json!({"element": n, "equivalent": sys.pool().to_text(*e), "value": sys.pool().eval(*e, &v)})).collect::<Vec<_>>(),
                    })
                })
                .collect()
        }
        Err(_) => Vec::new(),
    };
    json!({
        "model": model.source.name(),
        "sound": c.is_complete() && eq.is_ok(),
        "states": states,
        "bonds": bonds,
        "derivative_causality": c.derivative.iter().map(|d| json!({
            "element": name(d.element),
            "imposed_by": name(d.root),
            "path": d.path.iter().map(|&x| name(x)).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "merged": merged,
        "equivalents": match eq {
            Ok(sys) => {
                let v = sys.point(
                    &vec![0.0; sys.states.len()],
                    &vec![0.0; sys.inputs.len()],
                    0.0,
                );
                sys.equivalents
                    .iter()
                    .map(|q| json!({
                        "element": q.name,
                        "merged": q.merged.iter().map(|(_, n)| n.clone()).collect::<Vec<_>>(),
                        "equivalent": sys.pool().to_text(q.equivalent),
                        "value": sys.pool().eval(q.equivalent, &v),
                    }))
                    .collect::<Vec<_>>()
            }
            Err(_) => Vec::new(),
        },
        "algebraic_loops": c.algebraic_loops.iter().map(|l| json!({
            "resistors": l.resistors.iter().map(|&x| name(x)).collect::<Vec<_>>(),
            "bonds": l.bonds.iter().map(|&b| g.bond(b).name.clone()).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "inverted_laws": c.inverted_laws.iter().map(|&x| name(x)).collect::<Vec<_>>(),
        "conflicts": c.conflicts.iter().map(|k| json!({
            "at": name(k.at),
            "rule": k.rule.id(),
            "text": k.rule.text(),
            "sources": k.roots.iter().map(|&x| name(x)).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "equations_error": eq.as_ref().err().map(|e| e.to_string()),
    })
}
