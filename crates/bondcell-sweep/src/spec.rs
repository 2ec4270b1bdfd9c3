//! A sweep as a TOML file (or the same keys from Python): a base run, the
//! parameters it varies, the summary figures to keep. Every problem is
//! refused at its `file:line:col` with its key path.
//!
//! ```toml
//! vehicle = "vehicles/paper_hev.toml"   # or model = "x.bg", or cell = "cells/x.toml"
//! cycles = ["udds", "hwfet"]            # vehicle and cell sweeps (default udds)
//! keep = ["fuel.l_per_100km", "max_speed_error_kmh"]
//!
//! [set]                                 # the same for every run, as --set
//! "driver.kp" = 2000
//!
//! [grid]                                # every combination
//! "vehicle.test_mass" = ["1300 kg", "1500 kg"]
//!
//! [[list]]                              # runs given one by one
//! "road_load.a" = "24.153 lbf"
//!
//! [lhs]                                 # Latin-hypercube samples
//! samples = 8
//! seed = 1
//! ranges = { "battery.initial_soc" = [0.5, 0.7] }
//! ```
//!
//! The runs are every combination of the cycles, the grid's points, the
//! list's entries and the samples (each counts as one when absent); a
//! parameter is varied by one of them only. Paths to files are as on the
//! command line, relative to the working directory. A model sweep names
//! `model` and `t_end`, and may give `solver`, `rtol`, `atol`, `step`,
//! `dt_out`, `outputs`, `inputs` and `init` as `bondcell simulate` takes
//! them; its parameters are numbers in SI. A vehicle sweep may give
//! `dt_out` and `balance_soc`; a cell sweep names `cell` (and `vehicle`,
//! the paper's HEV otherwise). Both may give the run path as `bondcell
//! vehicle` takes it: `solver` (`auto`, `rk4`, `dopri5`, `stiff`), `step`
//! (with `rk4`), `backend` (`auto`, `native`, `interpreter`) and
//! `check_accuracy`.

use bondcell_spec::{Document, Node, Problem, SpecError, SpecErrors, Value};

use crate::table::{CYCLE, ERROR, RUN_ID};

/// A parameter value as written: a number (SI), or a string, a quantity
/// with its unit (`"1300 kg"`) or a choice.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    /// A number.
    Number(f64),
    /// A string.
    Text(String),
}

impl std::fmt::Display for ParamValue {
    /// As `--set` takes it (a number in its shortest exact form).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamValue::Number(x) => write!(f, "{x}"),
            ParamValue::Text(s) => f.write_str(s),
        }
    }
}

/// What every run of a sweep starts from.
#[derive(Clone, Debug, PartialEq)]
pub enum Base {
    /// A model file.
    Model {
        /// The `.bg` file.
        file: String,
        /// End time (s).
        t_end: f64,
        /// The integrator (`auto`, `rk4`, `dopri5`, `stiff`).
        solver: crate::Solver,
        /// Relative tolerance.
        rtol: Option<f64>,
        /// Absolute tolerance.
        atol: Option<f64>,
        /// Fixed step of rk4 (s).
        step: Option<f64>,
        /// Output interval (s).
        dt_out: Option<f64>,
        /// Variables to record.
        outputs: Option<Vec<String>>,
        /// Constant inputs.
        inputs: Vec<(String, f64)>,
        /// Initial states.
        init: Vec<(String, f64)>,
    },
    /// A vehicle on the road.
    Vehicle {
        /// The vehicle file.
        file: String,
        /// Record interval (s).
        dt_out: f64,
        /// Balance a hybrid's start charge (`--balance-soc`).
        balance_soc: bool,
        /// Solver and backend (`--solver`, `--step`, `--backend`,
        /// `--check-accuracy`).
        path: crate::PathChoice,
    },
    /// A powertrain on the test cell.
    Cell {
        /// The vehicle file (the paper's HEV when absent).
        vehicle: Option<String>,
        /// The cell file.
        cell: String,
        /// Record interval (s).
        dt_out: f64,
        /// Solver and backend of the road and the cell run.
        path: crate::PathChoice,
    },
}

/// Latin-hypercube sampling: `samples` runs, each range cut into that
/// many strata of equal width, one sample in each stratum of each range.
#[derive(Clone, Debug, PartialEq)]
pub struct Lhs {
    /// Number of samples.
    pub samples: usize,
    /// Seed of the generator: the same seed, the same samples.
    pub seed: u64,
    /// Each parameter's range (low, high), both numbers or both
    /// quantities in one unit.
    pub ranges: Vec<(String, ParamValue, ParamValue)>,
}

/// A sweep, read.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepSpec {
    /// What every run starts from.
    pub base: Base,
    /// Overrides of every run.
    pub set: Vec<(String, ParamValue)>,
    /// The cycles (vehicle and cell sweeps).
    pub cycles: Vec<String>,
    /// Parameters over every combination of their values.
    pub grid: Vec<(String, Vec<ParamValue>)>,
    /// Runs given one by one, each its parameters.
    pub list: Vec<Vec<(String, ParamValue)>>,
    /// Latin-hypercube samples.
    pub lhs: Option<Lhs>,
    /// The summary figures kept in the table (every figure when `None`).
    pub keep: Option<Vec<String>>,
}

const KEYS: [&str; 22] = [
    "model",
    "vehicle",
    "cell",
    "t_end",
    "solver",
    "rtol",
    "atol",
    "step",
    "backend",
    "check_accuracy",
    "dt_out",
    "outputs",
    "inputs",
    "init",
    "balance_soc",
    "set",
    "cycle",
    "cycles",
    "grid",
    "list",
    "lhs",
    "keep",
];

/// Collects every problem of a spec before refusing it.
struct Reader {
    errors: Vec<SpecError>,
    /// A model's parameters take numbers (SI) only.
    numbers_only: bool,
}

impl Reader {
    fn refuse(&mut self, node: &Node, path: &str, problem: Problem) {
        self.errors
            .push(SpecError::new(node.origin.clone(), path, problem));
    }

    fn wrong(&mut self, node: &Node, path: &str, expected: &'static str) {
        let found = node.type_name();
        self.refuse(node, path, Problem::WrongType { expected, found });
    }

    fn string(&mut self, node: &Node, path: &str) -> Option<String> {
        match &node.value {
            Value::Str(s) => Some(s.clone()),
            _ => {
                self.wrong(node, path, "a string");
                None
            }
        }
    }

    fn positive(&mut self, node: &Node, path: &str) -> Option<f64> {
        match node.value {
            Value::Num(x) if x.is_finite() && x > 0.0 => Some(x),
            Value::Num(x) => {
                self.refuse(
                    node,
                    path,
                    Problem::Impossible(format!("{x}: must be a positive number")),
                );
                None
            }
            _ => {
                self.wrong(node, path, "a number");
                None
            }
        }
    }

    fn strings(&mut self, node: &Node, path: &str) -> Option<Vec<String>> {
        let Value::Array(items) = &node.value else {
            self.wrong(node, path, "an array of strings");
            return None;
        };
        items.iter().map(|n| self.string(n, path)).collect()
    }

    /// A parameter value: a finite number or a non-empty string.
    fn value(&mut self, node: &Node, path: &str) -> Option<ParamValue> {
        match &node.value {
            Value::Num(x) if x.is_finite() => Some(ParamValue::Number(*x)),
            Value::Num(x) => {
                let p = Problem::Impossible(format!("{x}: the value must be finite"));
                self.refuse(node, path, p);
                None
            }
            Value::Str(_) | Value::Bool(_) if self.numbers_only => {
                self.wrong(node, path, "a number (a model's parameters are in SI)");
                None
            }
            Value::Str(s) if !s.trim().is_empty() => Some(ParamValue::Text(s.clone())),
            Value::Bool(b) => Some(ParamValue::Text(b.to_string())),
            _ => {
                self.wrong(node, path, "a number or a string with its unit");
                None
            }
        }
    }

    /// Name → number pairs (`inputs`, `init`).
    fn numbers(&mut self, node: &Node, path: &str) -> Vec<(String, f64)> {
        let mut out = Vec::new();
        for (name, n) in self.params(node, path) {
            match &n.value {
                Value::Num(x) if x.is_finite() => out.push((name, *x)),
                _ => self.wrong(&n, &format!("{path}.{name}"), "a finite number"),
            }
        }
        out
    }

    /// The leaves of a table of parameters, by dotted path (`[set]
    /// "road_load.a" = …` and `[set.road_load] a = …` alike); arrays are
    /// leaves.
    fn params(&mut self, node: &Node, path: &str) -> Vec<(String, Node)> {
        let Value::Table(entries) = &node.value else {
            self.wrong(node, path, "a table of parameters");
            return Vec::new();
        };
        let mut out = Vec::new();
        let mut stack: Vec<(String, &[(String, Node)])> = vec![(String::new(), entries)];
        while let Some((prefix, entries)) = stack.pop() {
            // Later entries are pushed first, so that the order written
            // is kept.
            let mut tables = Vec::new();
            for (key, n) in entries {
                let name = if prefix.is_empty() {
                    key.clone()
                } else {
                    format!("{prefix}.{key}")
                };
                match &n.value {
                    Value::Table(sub) => tables.push((name, sub.as_slice())),
                    _ => out.push((name, n.clone())),
                }
            }
            stack.extend(tables.into_iter().rev());
        }
        out
    }
}

/// The nearest key of `known` to `key`, as a hint.
fn hint(key: &str, known: &[&str]) -> String {
    let distance = |a: &str, b: &str| {
        let b: Vec<char> = b.chars().collect();
        let mut row: Vec<usize> = (0..=b.len()).collect();
        for (i, ca) in a.chars().enumerate() {
            let mut prev = row[0];
            row[0] = i + 1;
            for (j, cb) in b.iter().enumerate() {
                let here = row[j + 1];
                row[j + 1] = (prev + usize::from(ca != *cb))
                    .min(row[j] + 1)
                    .min(here + 1);
                prev = here;
            }
        }
        row[b.len()]
    };
    known
        .iter()
        .map(|k| (distance(key, k), *k))
        .min()
        .filter(|(d, _)| *d <= 3)
        .map(|(_, k)| format!(" (did you mean `{k}`?)"))
        .unwrap_or_else(|| format!(" (keys: {})", known.join(", ")))
}

impl SweepSpec {
    /// Read a sweep from TOML text named `name` in messages.
    pub fn parse(name: &str, text: &str) -> Result<SweepSpec, SpecErrors> {
        let doc = Document::parse(name, text).map_err(|e| SpecErrors(vec![e]))?;
        SweepSpec::from_node(&doc.root)
    }

    /// Read a sweep file.
    pub fn load(path: &std::path::Path) -> Result<SweepSpec, SpecErrors> {
        let doc = Document::load(path).map_err(|e| SpecErrors(vec![e]))?;
        SweepSpec::from_node(&doc.root)
    }

    /// Read a sweep from JSON (Python's dict): the same keys as the TOML
    /// file, written out as TOML with one top-level key a line, so that a
    /// problem is at `name:LINE:col` of the key's line.
    pub fn from_json(name: &str, json: &serde_json::Value) -> Result<SweepSpec, SpecErrors> {
        let text = json_as_toml(json).map_err(|why| {
            let doc = Document::parse(name, "").map_err(|e| SpecErrors(vec![e]));
            match doc {
                Ok(d) => SpecErrors(vec![SpecError::new(
                    d.root.origin.clone(),
                    "",
                    Problem::Syntax(why),
                )]),
                Err(e) => e,
            }
        })?;
        SweepSpec::parse(name, &text)
    }

    /// Read a sweep from its tree of values (TOML's, or Python's dict
    /// made into one).
    pub fn from_node(root: &Node) -> Result<SweepSpec, SpecErrors> {
        let mut r = Reader {
            errors: Vec::new(),
            numbers_only: false,
        };
        let spec = read(&mut r, root);
        match spec {
            Some(s) if r.errors.is_empty() => Ok(s),
            _ => {
                if r.errors.is_empty() {
                    r.refuse(root, "", Problem::Syntax("not a sweep".into()));
                }
                Err(SpecErrors(r.errors))
            }
        }
    }
}

/// Every key of the root, each checked; `None` when something is wrong
/// (the reasons in `r`).
fn read(r: &mut Reader, root: &Node) -> Option<SweepSpec> {
    let Value::Table(entries) = &root.value else {
        r.wrong(root, "", "a table");
        return None;
    };
    for (key, n) in entries {
        if !KEYS.contains(&key.as_str()) {
            r.refuse(
                n,
                key,
                Problem::UnknownKey {
                    hint: hint(key, &KEYS),
                },
            );
        }
    }
    let get = |k: &str| root.get(k);
    let base = read_base(r, root)?;
    let is_model = matches!(base, Base::Model { .. });
    r.numbers_only = is_model;
    let set = match get("set") {
        Some(n) => r
            .params(n, "set")
            .into_iter()
            .filter_map(|(k, v)| r.value(&v, &format!("set.{k}")).map(|v| (k, v)))
            .collect(),
        None => Vec::new(),
    };
    let cycles = read_cycles(r, root, is_model);
    let grid = match get("grid") {
        Some(n) => read_grid(r, n),
        None => Vec::new(),
    };
    let list = match get("list") {
        Some(n) => read_list(r, n),
        None => Vec::new(),
    };
    let lhs = get("lhs").and_then(|n| read_lhs(r, n));
    let keep = get("keep").and_then(|n| r.strings(n, "keep"));
    let spec = SweepSpec {
        base,
        set,
        cycles,
        grid,
        list,
        lhs,
        keep,
    };
    check_varied_once(r, root, &spec);
    Some(spec)
}

/// The base run: a model, a vehicle or a cell, with the keys that apply
/// to it and none of the others.
fn read_base(r: &mut Reader, root: &Node) -> Option<Base> {
    let get = |k: &str| root.get(k);
    let string = |r: &mut Reader, k: &str| get(k).and_then(|n| r.string(n, k));
    let positive = |r: &mut Reader, k: &str| get(k).and_then(|n| r.positive(n, k));
    let only = |r: &mut Reader, keys: &[&str], why: &str| {
        for k in keys {
            if let Some(n) = get(k) {
                r.refuse(n, k, Problem::Conflict(format!("does not apply: {why}")));
            }
        }
    };
    if get("model").is_some() {
        only(
            r,
            &["vehicle", "cell", "cycle", "cycles", "balance_soc"],
            "this sweep runs a model file",
        );
        let file = string(r, "model")?;
        let Some(t_end) = positive(r, "t_end") else {
            if get("t_end").is_none() {
                let p = Problem::Missing("t_end, the end time of each run (s)".into());
                r.refuse(root, "t_end", p);
            }
            return None;
        };
        let solver = match string(r, "solver") {
            None => crate::Solver::Auto,
            Some(s) => match s.parse() {
                Ok(s) => s,
                Err(_) => {
                    let p = Problem::NotAChoice {
                        given: s,
                        allowed: "auto, rk4, dopri5, stiff".into(),
                    };
                    r.refuse(get("solver")?, "solver", p);
                    return None;
                }
            },
        };
        return Some(Base::Model {
            file,
            t_end,
            solver,
            rtol: positive(r, "rtol"),
            atol: positive(r, "atol"),
            step: positive(r, "step"),
            dt_out: positive(r, "dt_out"),
            outputs: get("outputs").and_then(|n| r.strings(n, "outputs")),
            inputs: get("inputs").map_or(Vec::new(), |n| r.numbers(n, "inputs")),
            init: get("init").map_or(Vec::new(), |n| r.numbers(n, "init")),
        });
    }
    let why = "it is a model's (a vehicle or cell run lasts its cycle)";
    only(
        r,
        &["t_end", "rtol", "atol", "outputs", "inputs", "init"],
        why,
    );
    let dt_out = positive(r, "dt_out").unwrap_or(crate::DEFAULT_DT_OUT);
    let path = read_path(r, root)?;
    if get("cell").is_some() {
        only(
            r,
            &["balance_soc"],
            "a cell run drives the road run's start charge",
        );
        return Some(Base::Cell {
            vehicle: string(r, "vehicle"),
            cell: string(r, "cell")?,
            dt_out,
            path,
        });
    }
    if get("vehicle").is_some() {
        let balance_soc = match get("balance_soc").map(|n| &n.value) {
            None => false,
            Some(Value::Bool(b)) => *b,
            Some(_) => {
                r.wrong(get("balance_soc")?, "balance_soc", "a boolean");
                false
            }
        };
        return Some(Base::Vehicle {
            file: string(r, "vehicle")?,
            dt_out,
            balance_soc,
            path,
        });
    }
    let p = Problem::Missing("the base run: `model`, `vehicle` or `cell` (a file)".into());
    r.refuse(root, "", p);
    None
}

/// A vehicle or cell sweep's `solver`, `step`, `backend` and
/// `check_accuracy`, as `bondcell vehicle` takes `--solver`, `--step`,
/// `--backend` and `--check-accuracy` (`None` when one is refused).
fn read_path(r: &mut Reader, root: &Node) -> Option<crate::PathChoice> {
    use crate::{Evaluation, Integrator};
    let get = |k: &str| root.get(k);
    let mut ok = true;
    let mut choice = |r: &mut Reader, key: &str, allowed: &[&str]| -> Option<String> {
        let n = get(key)?;
        let s = r.string(n, key)?;
        if allowed.contains(&s.as_str()) {
            Some(s)
        } else {
            let p = Problem::NotAChoice {
                given: s,
                allowed: allowed.join(", "),
            };
            r.refuse(n, key, p);
            ok = false;
            None
        }
    };
    let solver = choice(r, "solver", &["auto", "rk4", "dopri5", "stiff"]);
    let backend = choice(r, "backend", &Evaluation::NAMES);
    let step = get("step").and_then(|n| r.positive(n, "step"));
    let integrator = match (solver.as_deref(), step) {
        (Some("rk4"), step) => Integrator::Rk4 { step },
        (_, Some(_)) => {
            let p = Problem::Conflict("is RK4's: add solver = \"rk4\"".into());
            r.refuse(get("step")?, "step", p);
            return None;
        }
        (Some("dopri5"), None) => Integrator::Dopri5,
        (Some("stiff"), None) => Integrator::Stiff,
        _ => Integrator::Auto,
    };
    let evaluation = backend
        .as_deref()
        .and_then(Evaluation::from_name)
        .unwrap_or_default();
    let check_accuracy = match get("check_accuracy").map(|n| &n.value) {
        None => false,
        Some(Value::Bool(b)) => *b,
        Some(_) => {
            r.wrong(get("check_accuracy")?, "check_accuracy", "a boolean");
            return None;
        }
    };
    ok.then_some(crate::PathChoice {
        integrator,
        evaluation,
        check_accuracy,
    })
}

/// `cycle = "udds"` or `cycles = [...]`: udds when neither.
fn read_cycles(r: &mut Reader, root: &Node, is_model: bool) -> Vec<String> {
    if is_model {
        return Vec::new();
    }
    match (root.get("cycle"), root.get("cycles")) {
        (Some(_), Some(n)) => {
            let p = Problem::Conflict("give `cycle` or `cycles`, not both".into());
            r.refuse(n, "cycles", p);
            Vec::new()
        }
        (Some(n), None) => r.string(n, "cycle").into_iter().collect(),
        (None, Some(n)) => {
            let cycles = r.strings(n, "cycles").unwrap_or_default();
            if cycles.is_empty() {
                r.refuse(n, "cycles", Problem::Impossible("no cycle".into()));
            }
            cycles
        }
        (None, None) => vec!["udds".to_string()],
    }
}

/// `[grid]`: each parameter an array of at least one value.
fn read_grid(r: &mut Reader, node: &Node) -> Vec<(String, Vec<ParamValue>)> {
    let mut out = Vec::new();
    for (name, n) in r.params(node, "grid") {
        let path = format!("grid.{name}");
        let Value::Array(items) = &n.value else {
            r.wrong(&n, &path, "an array of values");
            continue;
        };
        if items.is_empty() {
            r.refuse(&n, &path, Problem::Impossible("no value".into()));
            continue;
        }
        let values: Option<Vec<ParamValue>> = items.iter().map(|v| r.value(v, &path)).collect();
        if let Some(v) = values {
            out.push((name, v));
        }
    }
    out
}

/// `[[list]]`: each entry a table of parameters.
fn read_list(r: &mut Reader, node: &Node) -> Vec<Vec<(String, ParamValue)>> {
    let Value::Array(items) = &node.value else {
        r.wrong(node, "list", "an array of tables ([[list]])");
        return Vec::new();
    };
    let mut out = Vec::new();
    for (i, item) in items.iter().enumerate() {
        let path = format!("list[{i}]");
        let entry: Vec<(String, ParamValue)> = r
            .params(item, &path)
            .into_iter()
            .filter_map(|(k, v)| r.value(&v, &format!("{path}.{k}")).map(|v| (k, v)))
            .collect();
        out.push(entry);
    }
    out
}

/// `[lhs]`: samples, seed, ranges.
fn read_lhs(r: &mut Reader, node: &Node) -> Option<Lhs> {
    let Value::Table(entries) = &node.value else {
        r.wrong(node, "lhs", "a table");
        return None;
    };
    for (key, n) in entries {
        let known = ["samples", "seed", "ranges"];
        if !known.contains(&key.as_str()) {
            let p = Problem::UnknownKey {
                hint: hint(key, &known),
            };
            r.refuse(n, &format!("lhs.{key}"), p);
        }
    }
    let count = |r: &mut Reader, key: &str, min: f64| {
        let path = format!("lhs.{key}");
        let n = node.get(key)?;
        match n.value {
            Value::Num(x) if x.fract() == 0.0 && x >= min && x < 2f64.powi(53) => Some(x as u64),
            _ => {
                let p = Problem::Impossible(format!("must be a whole number, at least {min}"));
                r.refuse(n, &path, p);
                None
            }
        }
    };
    let Some(samples) = count(r, "samples", 1.0) else {
        if node.get("samples").is_none() {
            r.refuse(
                node,
                "lhs.samples",
                Problem::Missing("the number of samples".into()),
            );
        }
        return None;
    };
    let seed = count(r, "seed", 0.0).unwrap_or(0);
    let Some(ranges_node) = node.get("ranges") else {
        let p = Problem::Missing("the ranges sampled, PARAM = [low, high]".into());
        r.refuse(node, "lhs.ranges", p);
        return None;
    };
    let mut ranges = Vec::new();
    for (name, n) in r.params(ranges_node, "lhs.ranges") {
        let path = format!("lhs.ranges.{name}");
        match &n.value {
            Value::Array(ends) if ends.len() == 2 => {
                let (Some(lo), Some(hi)) = (r.value(&ends[0], &path), r.value(&ends[1], &path))
                else {
                    continue;
                };
                match crate::expand::interval(&lo, &hi) {
                    Ok(_) => ranges.push((name, lo, hi)),
                    Err(why) => r.refuse(&n, &path, Problem::Impossible(why)),
                }
            }
            _ => r.wrong(&n, &path, "an array [low, high]"),
        }
    }
    let samples = usize::try_from(samples).ok()?;
    Some(Lhs {
        samples,
        seed,
        ranges,
    })
}

/// A parameter varied by two of grid, list and samples, or also set for
/// every run, is refused: which value would a run take?
fn check_varied_once(r: &mut Reader, root: &Node, spec: &SweepSpec) {
    let mut seen: Vec<(&str, &str)> = spec.set.iter().map(|(k, _)| (k.as_str(), "set")).collect();
    let grid = spec.grid.iter().map(|(k, _)| (k.as_str(), "grid"));
    let mut list: Vec<&str> = spec
        .list
        .iter()
        .flat_map(|e| e.iter().map(|(k, _)| k.as_str()))
        .collect();
    list.sort_unstable();
    list.dedup();
    let lhs = spec
        .lhs
        .iter()
        .flat_map(|l| l.ranges.iter().map(|(k, _, _)| (k.as_str(), "lhs")));
    for (name, place) in grid.chain(list.into_iter().map(|k| (k, "list"))).chain(lhs) {
        if [RUN_ID, CYCLE, ERROR].contains(&name) {
            let node = root.get(place).unwrap_or(root);
            let p = Problem::Conflict(format!(
                "`{name}` names a column of the table itself; a parameter cannot be called so"
            ));
            r.refuse(node, place, p);
        } else if let Some((_, first)) = seen.iter().find(|(k, _)| *k == name) {
            let node = root.get(place).unwrap_or(root);
            let p = Problem::Conflict(format!(
                "`{name}` is already given by `{first}`: a parameter is set or varied in one place"
            ));
            r.refuse(node, place, p);
        } else {
            seen.push((name, place));
        }
    }
}

/// A JSON object as TOML text: each top-level key on a line of its own,
/// nested objects as inline tables. JSON's string escapes are TOML's.
fn json_as_toml(json: &serde_json::Value) -> Result<String, String> {
    use serde_json::Value as J;
    let serde_json::Value::Object(top) = json else {
        return Err("a sweep is a table (a dict) of keys".into());
    };
    let mut out = String::new();
    for (key, value) in top {
        out.push_str(&serde_json::Value::String(key.clone()).to_string());
        out.push_str(" = ");
        // A stack of pieces still to write: no recursion on the input's
        // depth.
        enum Piece<'a> {
            Value(&'a J),
            Text(&'static str),
            Key(&'a str),
        }
        let mut stack = vec![Piece::Value(value)];
        while let Some(piece) = stack.pop() {
            match piece {
                Piece::Text(t) => out.push_str(t),
                Piece::Key(k) => {
                    out.push_str(&J::String(k.to_string()).to_string());
                    out.push_str(" = ");
                }
                Piece::Value(J::Null) => return Err(format!("`{key}`: null is not a value")),
                Piece::Value(J::Array(items)) => {
                    stack.push(Piece::Text("]"));
                    for (i, item) in items.iter().enumerate().rev() {
                        stack.push(Piece::Value(item));
                        if i > 0 {
                            stack.push(Piece::Text(", "));
                        }
                    }
                    stack.push(Piece::Text("["));
                }
                Piece::Value(J::Object(m)) => {
                    stack.push(Piece::Text(" }"));
                    for (i, (k, v)) in m.iter().enumerate().rev() {
                        stack.push(Piece::Value(v));
                        stack.push(Piece::Key(k));
                        if i > 0 {
                            stack.push(Piece::Text(", "));
                        }
                    }
                    stack.push(Piece::Text("{ "));
                }
                Piece::Value(J::Number(n)) => {
                    // TOML's floats need a digit on each side of the point
                    // and take serde_json's exponent form.
                    out.push_str(&n.to_string());
                }
                Piece::Value(v) => out.push_str(&v.to_string()),
            }
        }
        out.push('\n');
    }
    Ok(out)
}
