//! Rust failures as the Python exceptions of `bondcell._errors`, each with
//! its place: a model's diagnostics (file, line, column), a data file's
//! problems (file, line, column, key path), a run's failure.

use bondcell::exit::{Failure, Status};
use bondcell_lang::{render, Diagnostic, SourceFile};
use bondcell_spec::{Origin, SpecErrors};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// An instance of the exception class `name` of `bondcell._errors`, made
/// with `args` and the keyword arguments `kwargs`.
fn raise(py: Python<'_>, name: &str, message: &str, kwargs: &Bound<'_, PyDict>) -> PyErr {
    let made = py
        .import("bondcell._errors")
        .and_then(|m| m.getattr(name))
        .and_then(|class| class.call((message,), Some(kwargs)));
    match made {
        Ok(instance) => PyErr::from_value(instance),
        Err(e) => e,
    }
}

/// One diagnostic as a dict: severity, message, line, column (from 1, or
/// None), label, notes, and the rendered text with its caret.
fn diagnostic_dict<'py>(
    py: Python<'py>,
    source: &SourceFile,
    d: &Diagnostic,
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("severity", d.severity.as_str())?;
    out.set_item("message", &d.message)?;
    let at = d.span.map(|s| source.position(s.start));
    out.set_item("line", at.map(|p| p.line))?;
    out.set_item("column", at.map(|p| p.column))?;
    out.set_item("label", &d.label)?;
    out.set_item("notes", &d.notes)?;
    out.set_item("rendered", render(source, d))?;
    Ok(out)
}

/// `bondcell.ModelError` for the diagnostics of a model text: the first
/// error's place as `file`, `line`, `column`, every one in `diagnostics`,
/// the message the CLI prints.
pub fn model_error(py: Python<'_>, source: &SourceFile, diagnostics: &[Diagnostic]) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let first = diagnostics
            .iter()
            .find(|d| d.is_error())
            .or(diagnostics.first());
        let at = first.and_then(|d| d.span).map(|s| source.position(s.start));
        let list = PyList::empty(py);
        for d in diagnostics {
            list.append(diagnostic_dict(py, source, d)?)?;
        }
        let kwargs = PyDict::new(py);
        kwargs.set_item("file", source.name())?;
        kwargs.set_item("line", at.map(|p| p.line))?;
        kwargs.set_item("column", at.map(|p| p.column))?;
        kwargs.set_item("reason", first.map(|d| d.message.as_str()).unwrap_or(""))?;
        kwargs.set_item("diagnostics", list)?;
        let text = bondcell_lang::render_all(source, diagnostics);
        Ok(raise(py, "ModelError", text.trim_end(), &kwargs))
    };
    build().unwrap_or_else(|e| e)
}

/// `bondcell.SpecError` for the problems of a vehicle or cell file (or of
/// an override): the first one's file, line, column and key path, every
/// one in `errors`.
pub fn spec_error(py: Python<'_>, errors: &SpecErrors) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let list = PyList::empty(py);
        let mut first: Option<Bound<'_, PyDict>> = None;
        for e in &errors.0 {
            let d = PyDict::new(py);
            let (file, line, column, set) = match &e.origin {
                Some(Origin::File { source, span }) => {
                    let (line, col) = bondcell_spec::line_col(&source.text, span.start);
                    (source.name.clone(), Some(line), Some(col), None)
                }
                Some(Origin::Override { text }) => (String::new(), None, None, Some(text.clone())),
                None => (e.file.clone(), None, None, None),
            };
            d.set_item("file", file)?;
            d.set_item("line", line)?;
            d.set_item("column", column)?;
            d.set_item("key", &e.path)?;
            d.set_item("override", set)?;
            d.set_item("reason", e.problem.to_string())?;
            d.set_item("message", e.to_string())?;
            if first.is_none() {
                first = Some(d.clone());
            }
            list.append(d)?;
        }
        let kwargs = first.unwrap_or_else(|| PyDict::new(py));
        kwargs.del_item("message").ok();
        kwargs.set_item("errors", list)?;
        Ok(raise(py, "SpecError", &errors.to_string(), &kwargs))
    };
    build().unwrap_or_else(|e| e)
}

/// A failure of the CLI's library: a usage error (`bondcell.UsageError`,
/// a `ValueError`) or a model problem or failed run (`bondcell.RunError`).
pub fn failure(py: Python<'_>, f: &Failure) -> PyErr {
    let class = match f.status {
        Status::Usage => "UsageError",
        Status::ModelProblem | Status::Ok => "RunError",
    };
    raise(py, class, f.message.trim_end(), &PyDict::new(py))
}

/// `bondcell.UsageError` with `message`.
pub fn usage(py: Python<'_>, message: &str) -> PyErr {
    raise(py, "UsageError", message, &PyDict::new(py))
}

/// A job's refusal (`bondcell_sweep::JobError`) as the exception the same
/// problem raises outside a job: `ModelError` with the first problem's
/// place, `SpecError`, `UsageError` for a setting or a file, `RunError`.
pub fn job_error(py: Python<'_>, e: &bondcell_sweep::JobError) -> PyErr {
    use bondcell_sweep::JobError;
    let build = || -> PyResult<PyErr> {
        Ok(match e {
            JobError::Model { problems, .. } => {
                let list = PyList::empty(py);
                for p in problems {
                    let d = PyDict::new(py);
                    d.set_item("severity", "error")?;
                    d.set_item("message", &p.message)?;
                    d.set_item("line", (p.line > 0).then_some(p.line))?;
                    d.set_item("column", (p.column > 0).then_some(p.column))?;
                    list.append(d)?;
                }
                let kwargs = PyDict::new(py);
                let first = problems.first();
                kwargs.set_item("file", first.map(|p| p.file.as_str()).unwrap_or(""))?;
                kwargs.set_item("line", first.filter(|p| p.line > 0).map(|p| p.line))?;
                kwargs.set_item("column", first.filter(|p| p.column > 0).map(|p| p.column))?;
                kwargs.set_item("reason", first.map(|p| p.message.as_str()).unwrap_or(""))?;
                kwargs.set_item("diagnostics", list)?;
                raise(py, "ModelError", e.to_string().trim_end(), &kwargs)
            }
            JobError::NoEquations { model, reason } => {
                let kwargs = PyDict::new(py);
                kwargs.set_item("file", model)?;
                kwargs.set_item("reason", reason)?;
                raise(py, "ModelError", &e.to_string(), &kwargs)
            }
            JobError::Spec(errors) => spec_error(py, errors),
            JobError::Io { .. } | JobError::Setting(_) => raise(
                py,
                "UsageError",
                &format!("bondcell: {e}"),
                &PyDict::new(py),
            ),
            _ => raise(py, "RunError", &format!("bondcell: {e}"), &PyDict::new(py)),
        })
    };
    build().unwrap_or_else(|e| e)
}
