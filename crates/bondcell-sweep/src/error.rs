//! Why a job did not give a summary: each cause with its place.

use bondcell_spec::SpecErrors;

/// One problem in a model text, where an editor would show it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Located {
    /// The file name (or the name given to a model text).
    pub file: String,
    /// Line, from 1 (0 when the problem has no place in the text).
    pub line: usize,
    /// Column in characters, from 1 (0 without a place).
    pub column: usize,
    /// What is wrong, in one line.
    pub message: String,
}

/// Why a job failed. The text (`Display`) is what a sweep's table holds in
/// its `error` column and what the command line prints.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum JobError {
    /// A file cannot be read.
    #[error("cannot read `{path}`: {reason}")]
    Io {
        /// The file.
        path: String,
        /// The system's reason.
        reason: String,
    },
    /// The model text does not load: syntax, names, the graph's checks.
    /// `rendered` is every diagnostic with its source line and carets.
    #[error("{rendered}")]
    Model {
        /// Every error, located.
        problems: Vec<Located>,
        /// The diagnostics as `bondcell check` prints them.
        rendered: String,
    },
    /// The model loads, but its bond graph gives no state equations.
    #[error("{model}: no state equations: {reason} (see `bondcell check {model}`)")]
    NoEquations {
        /// The model's name.
        model: String,
        /// The causality or equation problem, in words.
        reason: String,
    },
    /// A vehicle or cell file (with its overrides) refused, every problem
    /// at its `file:line:col` and key path.
    #[error("{0}")]
    Spec(SpecErrors),
    /// A setting of the job that does not fit the model or the run (an
    /// unknown parameter, input or state, a tolerance that is not
    /// positive, a cycle that is neither standard nor a file).
    #[error("{0}")]
    Setting(String),
    /// The run itself failed (the integrator, a controller, the physics).
    #[error("the run failed: {0}")]
    Run(String),
}

impl JobError {
    /// A [`JobError::Setting`].
    pub(crate) fn setting(message: impl Into<String>) -> JobError {
        JobError::Setting(message.into())
    }

    /// The located problems of a model that did not load (empty for every
    /// other kind of error).
    pub fn problems(&self) -> &[Located] {
        match self {
            JobError::Model { problems, .. } => problems,
            _ => &[],
        }
    }
}
