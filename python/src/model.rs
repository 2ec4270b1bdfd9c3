//! `bondcell.Model`: a model file loaded once (graph, causality, state
//! equations), then checked, printed, linearised and run as `bondcell
//! check`, `equations`, `linearize` and `simulate` do it.

use std::path::PathBuf;
use std::sync::Arc;

use bondcell::commands::simulate::InputTable;
use bondcell::commands::{check, linearize};
use bondcell::exit::Failure;
use bondcell::model_file;
use bondcell_equations::{Detail, Notation};
use bondcell_lang::{Diagnostic, SourceFile};
use bondcell_sim::Plant;
use bondcell_sweep::model_run::{self, LoadedModel};
use bondcell_sweep::{JobError, ModelJob, ModelSource, Solver};
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use crate::errors;
use crate::table::Columns;

/// A loaded model: its graph and its state equations (or why it has none),
/// and where it came from, for the jobs of `run_many`.
pub struct Loaded {
    /// Where its text came from (its name: the path as given).
    pub source: ModelSource,
    /// The model with its equations, shared by its runs as the job API
    /// shares it; or the model and the problems `check` reports.
    pub state: Result<Arc<LoadedModel>, (bondcell_lang::Model, Vec<Diagnostic>)>,
}

impl Loaded {
    /// Load model text `text` from `source`, or its diagnostics.
    pub fn from_text(
        source: ModelSource,
        text: &str,
    ) -> Result<Loaded, (SourceFile, Vec<Diagnostic>)> {
        let name = source.name();
        let model = bondcell_lang::load(&name, text)
            .map_err(|d| (SourceFile::new(name.clone(), text.to_string()), d))?;
        let state = match model_file::derive_located(&model) {
            Ok(system) => Ok(Arc::new(LoadedModel { model, system })),
            Err(d) => Err((model, d)),
        };
        Ok(Loaded { source, state })
    }

    /// Read and load the model file `path` (its name as given).
    pub fn from_file(path: &std::path::Path) -> Result<Loaded, LoadError> {
        let name = path.display().to_string();
        let bytes = std::fs::read(path)
            .map_err(|e| LoadError::Usage(format!("bondcell: cannot read `{name}`: {e}")))?;
        let text = match std::str::from_utf8(&bytes) {
            Ok(t) => t,
            Err(e) => {
                let source = SourceFile::from_bytes(name, &bytes);
                let d = bondcell_lang::source::not_utf8(&bytes, &e);
                return Err(LoadError::Model(source, vec![d]));
            }
        };
        Loaded::from_text(ModelSource::File(path.to_path_buf()), text)
            .map_err(|(s, d)| LoadError::Model(s, d))
    }

    /// The model as read.
    pub fn model(&self) -> &bondcell_lang::Model {
        match &self.state {
            Ok(l) => &l.model,
            Err((m, _)) => m,
        }
    }

    /// The model with its equations, or `ModelError` with the problems at
    /// their places.
    pub fn equations(&self, py: Python<'_>) -> PyResult<&Arc<LoadedModel>> {
        self.state
            .as_ref()
            .map_err(|(m, d)| errors::model_error(py, &m.source, d))
    }
}

/// Why a model file did not load.
pub enum LoadError {
    /// It cannot be read.
    Usage(String),
    /// Its text has errors.
    Model(SourceFile, Vec<Diagnostic>),
}

impl LoadError {
    /// As a Python exception.
    pub fn to_py(&self, py: Python<'_>) -> PyErr {
        match self {
            LoadError::Usage(m) => errors::usage(py, m),
            LoadError::Model(s, d) => errors::model_error(py, s, d),
        }
    }
}

/// Named values, each finite, or a usage error naming the one that is not.
pub fn finite(what: &str, values: &[(String, f64)]) -> Result<(), Failure> {
    match values.iter().find(|(_, v)| !v.is_finite()) {
        Some((n, v)) => Err(Failure::usage(format!(
            "bondcell: {what} `{n}` = {v}: the value must be finite"
        ))),
        None => Ok(()),
    }
}

/// A simulation's settings, as the Python wrapper passes them (a dict).
#[derive(Clone, Debug, FromPyObject)]
#[pyo3(from_item_all)]
pub struct SimulateArgs {
    /// End time (s).
    pub t_end: f64,
    /// Parameter values.
    pub params: Vec<(String, f64)>,
    /// Constant inputs.
    pub inputs: Vec<(String, f64)>,
    /// Times of inputs over time (`None`: none).
    pub inputs_t: Option<Vec<f64>>,
    /// Inputs over time, by name.
    pub inputs_columns: Vec<(String, Vec<f64>)>,
    /// Initial states.
    pub init: Vec<(String, f64)>,
    /// Variables to record (`None`: every bond and signal).
    pub outputs: Option<Vec<String>>,
    /// `auto`, `rk4`, `dopri5` or `stiff`.
    pub solver: String,
    /// Output interval (s).
    pub dt_out: Option<f64>,
    /// Relative tolerance.
    pub rtol: Option<f64>,
    /// Absolute tolerance.
    pub atol: Option<f64>,
    /// RK4 step (s).
    pub step: Option<f64>,
}

impl SimulateArgs {
    /// The job of `bondcell simulate` with these settings on `source`.
    pub fn job(&self, source: ModelSource) -> Result<ModelJob, JobError> {
        let mut job = ModelJob::new(source, self.t_end);
        job.solver = self.solver.parse::<Solver>()?;
        job.rtol = self.rtol;
        job.atol = self.atol;
        job.step = self.step;
        job.dt_out = self.dt_out;
        job.params = self.params.clone();
        job.inputs = self.inputs.clone();
        job.init = self.init.clone();
        job.outputs = self.outputs.clone();
        Ok(job)
    }
}

/// A finished simulation: its columns and the JSON summary of
/// `simulate --json`.
pub struct SimOutput {
    /// The columns.
    pub columns: Columns,
    /// The summary, as JSON text.
    pub summary: String,
}

/// Why a simulation from Python did not run.
pub enum SimFailure {
    /// A job's refusal.
    Job(JobError),
    /// The input table's.
    Table(Failure),
}

/// Run `args` on `loaded` as `bondcell simulate` does: the same job, the
/// same compilation and the same input table.
pub fn run_simulation(
    source: &ModelSource,
    loaded: &LoadedModel,
    args: &SimulateArgs,
) -> Result<SimOutput, SimFailure> {
    let job = args.job(source.clone()).map_err(SimFailure::Job)?;
    finite("input", &job.inputs).map_err(SimFailure::Table)?;
    finite("initial state", &job.init).map_err(SimFailure::Table)?;
    model_run::resolve_solver(&job).map_err(SimFailure::Job)?;
    let compiled = Arc::new(model_run::compile(loaded, &job).map_err(SimFailure::Job)?);
    let mut table = match &args.inputs_t {
        Some(t) => Some(
            InputTable::from_columns(
                "inputs",
                t,
                &args.inputs_columns,
                Plant::from_compiled(Arc::clone(&compiled)).input_names(),
            )
            .map_err(SimFailure::Table)?,
        ),
        None => None,
    };
    let run = match table.as_mut() {
        Some(t) => model_run::simulate(loaded, compiled, &job, &mut [t]),
        None => model_run::simulate(loaded, compiled, &job, &mut []),
    }
    .map_err(SimFailure::Job)?;
    Ok(SimOutput {
        columns: Columns::from_trace(&run.trace),
        summary: model_run::model_json(loaded, &job, &run).to_string(),
    })
}

/// The columns and summary as Python values: (names, buffer, rows,
/// summary JSON).
pub type ColumnsTuple<'py> = (Vec<String>, Bound<'py, PyBytes>, usize, String);

/// `columns` and `summary` for Python.
pub fn to_tuple<'py>(py: Python<'py>, columns: Columns, summary: String) -> ColumnsTuple<'py> {
    (
        columns.names,
        PyBytes::new(py, &columns.bytes),
        columns.rows,
        summary,
    )
}

/// A model loaded from a `.bg` file or text (the compiled half of
/// `bondcell.Model`).
#[pyclass(module = "bondcell._bondcell", frozen)]
pub struct Model {
    /// Shared with the runs on other threads.
    pub inner: Arc<Loaded>,
}

#[pymethods]
impl Model {
    /// Load the model file `path`.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Model> {
        let loaded = py
            .detach(|| Loaded::from_file(&path))
            .map_err(|e| e.to_py(py))?;
        Ok(Model {
            inner: Arc::new(loaded),
        })
    }

    /// Load model text `text`, named `name` in messages.
    #[staticmethod]
    #[pyo3(signature = (text, name = "<text>"))]
    fn from_text(py: Python<'_>, text: &str, name: &str) -> PyResult<Model> {
        let source = ModelSource::Text {
            name: name.to_string(),
            text: text.to_string(),
        };
        let loaded =
            Loaded::from_text(source, text).map_err(|(s, d)| errors::model_error(py, &s, &d))?;
        Ok(Model {
            inner: Arc::new(loaded),
        })
    }

    /// The name in messages (the path as given).
    #[getter]
    fn name(&self) -> String {
        self.inner.source.name()
    }

    /// Where the model came from: (file or None, name, text), for jobs.
    #[getter]
    fn _source(&self) -> (Option<PathBuf>, String, String) {
        let file = match &self.inner.source {
            ModelSource::File(p) => Some(p.clone()),
            ModelSource::Text { .. } => None,
        };
        (file, self.inner.source.name(), self.text())
    }

    /// The text of the model.
    #[getter]
    fn text(&self) -> String {
        self.inner.model().source.text().to_string()
    }

    /// Parameters in declaration order: (name, value in SI, unit or None).
    #[getter]
    fn parameters(&self) -> Vec<(String, f64, Option<String>)> {
        self.inner
            .model()
            .parameters
            .iter()
            .map(|p| (p.name.clone(), p.value, p.unit.clone()))
            .collect()
    }

    /// The inputs, in order.
    #[getter]
    fn inputs(&self) -> Vec<String> {
        self.inner
            .model()
            .inputs
            .iter()
            .map(|s| s.name.clone())
            .collect()
    }

    /// The state variables (`I1.p`, `C1.q`, integral signals), or an
    /// empty list when the model has no state equations.
    #[getter]
    fn states(&self) -> Vec<String> {
        match &self.inner.state {
            Ok(l) => l
                .system
                .states
                .iter()
                .map(|s| l.system.pool().symbol_name(s.symbol).to_string())
                .collect(),
            Err(_) => Vec::new(),
        }
    }

    /// Warnings of the model text, rendered with their place.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        let m = self.inner.model();
        m.warnings
            .iter()
            .map(|d| bondcell_lang::render(&m.source, d))
            .collect()
    }

    /// Whether the model has state equations.
    #[getter]
    fn sound(&self) -> bool {
        self.inner.state.is_ok()
    }

    /// The causality report of `bondcell check --json`, as JSON text.
    fn _check(&self) -> String {
        check::report(self.inner.model()).to_string()
    }

    /// The state equations as `bondcell equations` prints them.
    #[pyo3(signature = (latex = false, bonds = false))]
    fn equations(&self, py: Python<'_>, latex: bool, bonds: bool) -> PyResult<String> {
        let sys = &self.inner.equations(py)?.system;
        let notation = if latex {
            Notation::Latex
        } else {
            Notation::Text
        };
        let detail = if bonds { Detail::Bonds } else { Detail::States };
        Ok(format!(
            "{}{}",
            sys.display(notation, detail),
            sys.merged_text(notation)
        ))
    }

    /// Linearise at (`at`, `states`, `inputs`) with parameter values
    /// `params`: (state, input and output names, A, B, C, D row-major as
    /// buffers, eigenvalues as (re, im) pairs).
    #[allow(clippy::type_complexity)]
    fn _linearize<'py>(
        &self,
        py: Python<'py>,
        at: f64,
        states: Vec<(String, f64)>,
        inputs: Vec<(String, f64)>,
        params: Vec<(String, f64)>,
    ) -> PyResult<([Vec<String>; 3], [Bound<'py, PyBytes>; 4], Vec<(f64, f64)>)> {
        let loaded = Arc::clone(self.inner.equations(py)?);
        let done = py.detach(move || -> Result<_, Failure> {
            if !at.is_finite() {
                return Err(Failure::usage(format!(
                    "bondcell linearize: at = {at}: the time must be finite"
                )));
            }
            finite("parameter", &params)?;
            finite("state", &states)?;
            finite("input", &inputs)?;
            let mut plant = linearize::plant(&loaded.system, &params, &[])?;
            let (x, u) = linearize::operating_point(&plant, &states, &inputs)?;
            let (lin, ev) = linearize::continuous(&mut plant, at, &x, &u)?;
            let names = [
                plant.state_names().to_vec(),
                plant.input_names().to_vec(),
                plant.output_names().to_vec(),
            ];
            Ok((names, lin, ev))
        });
        let (names, lin, ev) = done.map_err(|f| errors::failure(py, &f))?;
        let bytes = |m: &[f64]| {
            let b: Vec<u8> = m.iter().flat_map(|v| v.to_ne_bytes()).collect();
            PyBytes::new(py, &b)
        };
        Ok((
            names,
            [bytes(&lin.a), bytes(&lin.b), bytes(&lin.c), bytes(&lin.d)],
            ev.iter().map(|e| (e.re, e.im)).collect(),
        ))
    }

    /// Run the model as `bondcell simulate` does: (column names, values
    /// column-major, rows, JSON summary).
    fn _simulate<'py>(&self, py: Python<'py>, args: SimulateArgs) -> PyResult<ColumnsTuple<'py>> {
        // A model without equations: its diagnostics, with their places.
        let loaded = Arc::clone(self.inner.equations(py)?);
        let source = self.inner.source.clone();
        let out = py
            .detach(move || run_simulation(&source, &loaded, &args))
            .map_err(|f| match f {
                SimFailure::Job(e) => errors::job_error(py, &e),
                SimFailure::Table(f) => errors::failure(py, &f),
            })?;
        Ok(to_tuple(py, out.columns, out.summary))
    }
}
