//! Reading a model file: text to a model, or diagnostics that point into it.

use std::path::Path;

use bondcell_lang::{render_all, Model};

use crate::exit::Failure;

/// Read and load a model file. Syntax and graph errors are model problems
/// (exit 1), with every diagnostic rendered; a file that cannot be read is
/// a usage error (exit 2).
pub fn load(path: &Path) -> Result<Model, Failure> {
    let bytes = std::fs::read(path)
        .map_err(|e| Failure::usage(format!("bondcell: cannot read `{}`: {e}", path.display())))?;
    let name = path.display().to_string();
    let text = match std::str::from_utf8(&bytes) {
        Ok(text) => text,
        // A file error (exit 2), shown at its first bad byte.
        Err(e) => {
            let source = bondcell_lang::SourceFile::from_bytes(name, &bytes);
            let d = bondcell_lang::source::not_utf8(&bytes, &e);
            return Err(Failure::usage(bondcell_lang::render(&source, &d)));
        }
    };
    match bondcell_lang::load(&name, text) {
        Ok(model) => {
            if !model.warnings.is_empty() {
                eprint!("{}", render_all(&model.source, &model.warnings));
            }
            Ok(model)
        }
        Err(diagnostics) => {
            let source = bondcell_lang::SourceFile::new(name, text);
            Err(Failure::model(render_all(&source, &diagnostics)))
        }
    }
}

/// The state equations of a loaded model; when there are none, the
/// problems as `check` reports them, at the lines of the file (exit 1).
pub fn derive(model: &Model) -> Result<bondcell_equations::EquationSystem, Failure> {
    derive_located(model).map_err(|diags| {
        let report = render_all(&model.source, &diags);
        Failure::model(format!(
            "{report}{}: no state equations (see `bondcell check {}`)",
            model.source.name(),
            model.source.name()
        ))
    })
}

/// The state equations of a loaded model, or the problems as `check`
/// reports them, each with its place in the file.
pub fn derive_located(
    model: &Model,
) -> Result<bondcell_equations::EquationSystem, Vec<bondcell_lang::Diagnostic>> {
    let c = bondcell_causality::assign(&model.graph);
    bondcell_equations::derive_with(&model.graph, &c)
        .map_err(|e| crate::commands::check::diagnostics(model, &c, Some(&e)))
}

/// Parse `name=value` settings (`--set m=2`).
pub fn settings(pairs: &[String], what: &str) -> Result<Vec<(String, f64)>, Failure> {
    pairs
        .iter()
        .map(|p| {
            let (n, v) = p.split_once('=').ok_or_else(|| {
                Failure::usage(format!("bondcell: `--{what} {p}`: write NAME=VALUE"))
            })?;
            let v: f64 = v.trim().parse().map_err(|_| {
                Failure::usage(format!("bondcell: `--{what} {p}`: `{v}` is not a number"))
            })?;
            if !v.is_finite() {
                return Err(Failure::usage(format!(
                    "bondcell: `--{what} {p}`: the value must be finite"
                )));
            }
            Ok((n.trim().to_string(), v))
        })
        .collect()
}
