//! Vehicles and test cells as data files.
//!
//! A vehicle (`vehicles/*.toml`) or a test cell (`cells/*.toml`) is a TOML
//! file in which every quantity is a number in SI or a string with its
//! unit (`"24.153 lbf"`, `"0.252 kg m^2"`, `"1 kHz"`, `"3000 rpm"`).
//! Reading it converts to SI, checks each value against the physics
//! (a mass is positive, breakpoints increase, a gear ratio is not zero)
//! and reports every problem with `file:line:col`, the key path and the
//! reason; unknown keys are refused with the nearest known one.
//! `--set PATH=VALUE` overrides amend the file before it is read, units
//! allowed, and switch between the exclusive forms of a group (setting
//! `road_load.a` on a file in the physical form drops the physical keys).
//!
//! ```
//! let v = bondcell_spec::load_vehicle_text(
//!     "my_car.toml",
//!     bondcell_spec::PAPER_HEV,
//!     &["vehicle.test_mass=1500 kg", "road_load.a=24.153 lbf",
//!       "road_load.b=0.33502 lbf/mph", "road_load.c=0.014096 lbf/mph^2"],
//! ).unwrap();
//! assert_eq!(v.spec.body.test_mass, 1500.0);
//! let (a, _, _) = v.spec.road_coefficients();
//! assert!((a - 107.437).abs() < 1e-3);
//! ```
//!
//! The paper's car and cell are shipped as `vehicles/paper_hev.toml` and
//! `cells/paper_cell.toml` and embedded here ([`PAPER_HEV`],
//! [`PAPER_CELL`]): Table I and Table II are written once, in those files;
//! the scaled-down rig of Table III likewise in `cells/rig_2kw.toml`
//! ([`RIG_2KW`], [`rig_2kw`], [`load_rig`]).

// A `SpecError` carries its place (file, line, column, key path) by value:
// it is made only when a file is refused, never on a hot path, so its size
// does not matter and boxing it would only add noise to every signature.
#![allow(clippy::result_large_err)]
#![deny(missing_docs)]

mod cell;
mod doc;
mod error;
mod reader;
mod rig;
pub mod units;
mod vehicle;

use std::path::Path;

pub use cell::{
    CellLoss, CellMachineSpec, CellShaft, CellSpec, EmulationMode, GridPathSpec, LossPlace,
    SetCoefficients, SpeedReading, StandstillRule, TorqueReading,
};
pub use doc::{line_col, Document, Node, Origin, Value};
pub use error::{Problem, SpecError, SpecErrors};
pub use reader::Parameter;
pub use rig::{
    CurrentLoopSpec, DcMachineSpec, InductionMachineSpec, RigCellControllerSpec, RigDriveSpec,
    RigSimulationSpec, RigSpec, RigSpeedSensor, ShaftSpec, VoltsPerHertzLaw,
};
pub use vehicle::{
    interpolate, Architecture, Battery, Body, Brakes, Control, Driver, EnergyManagement, Engine,
    EngineOperation, Fuel, FuelMap, FuelModel, Grade, LaunchDevice, Motor, MotorEfficiency,
    PlanetaryGear, RoadLoad, ShiftCurve, ShiftSchedule, Shifting, Strategy, TorqueCurve,
    Transmission, VehicleSpec,
};

/// Standard gravity (m/s²), the default of `vehicle.gravity`.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// `vehicles/paper_hev.toml`: the HEV of Table I.
pub const PAPER_HEV: &str = include_str!("../../../vehicles/paper_hev.toml");
/// `cells/paper_cell.toml`: the test cell of Table II.
pub const PAPER_CELL: &str = include_str!("../../../cells/paper_cell.toml");

/// `cells/rig_2kw.toml`: the scaled-down rig of Table III.
pub const RIG_2KW: &str = include_str!("../../../cells/rig_2kw.toml");

/// A data file shipped with bondcell and embedded in it, so that it can be
/// named (`--vehicle ford_fusion_2012`) where the repository is not at hand.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shipped {
    /// Its name: the file name without `.toml`.
    pub name: &'static str,
    /// Its path in the repository.
    pub path: &'static str,
    /// Its text.
    pub text: &'static str,
}

/// Every vehicle file in `vehicles/`.
pub const SHIPPED_VEHICLES: &[Shipped] = &[
    Shipped {
        name: "paper_hev",
        path: "vehicles/paper_hev.toml",
        text: PAPER_HEV,
    },
    Shipped {
        name: "ford_fusion_2012",
        path: "vehicles/ford_fusion_2012.toml",
        text: include_str!("../../../vehicles/ford_fusion_2012.toml"),
    },
    Shipped {
        name: "prius_2004",
        path: "vehicles/prius_2004.toml",
        text: include_str!("../../../vehicles/prius_2004.toml"),
    },
    Shipped {
        name: "series_hev",
        path: "vehicles/series_hev.toml",
        text: include_str!("../../../vehicles/series_hev.toml"),
    },
];

/// Every cell file in `cells/`.
pub const SHIPPED_CELLS: &[Shipped] = &[
    Shipped {
        name: "paper_cell",
        path: "cells/paper_cell.toml",
        text: PAPER_CELL,
    },
    Shipped {
        name: "paper_cell_constant_loss",
        path: "cells/paper_cell_constant_loss.toml",
        text: include_str!("../../../cells/paper_cell_constant_loss.toml"),
    },
    Shipped {
        name: "passenger_car_cell",
        path: "cells/passenger_car_cell.toml",
        text: include_str!("../../../cells/passenger_car_cell.toml"),
    },
];

/// Every rig file in `cells/` (a rig is a test cell of its own kind: two
/// machines on one shaft, not a cell machine on a powertrain's; `cells/`
/// holds [`SHIPPED_CELLS`] and these).
pub const SHIPPED_RIGS: &[Shipped] = &[Shipped {
    name: "rig_2kw",
    path: "cells/rig_2kw.toml",
    text: RIG_2KW,
}];

/// The shipped file called `name` in `list`.
pub fn shipped<'a>(list: &'a [Shipped], name: &str) -> Option<&'a Shipped> {
    list.iter().find(|s| s.name == name)
}

/// The shipped vehicle `name`, read.
///
/// # Panics
/// If the embedded file does not load: this crate's tests load every one,
/// so that is a build defect, not user input.
pub fn shipped_vehicle(name: &str) -> Option<VehicleSpec> {
    let s = shipped(SHIPPED_VEHICLES, name)?;
    match load_vehicle_text(s.path, s.text, &[]) {
        Ok(v) => Some(v.spec),
        Err(e) => panic!("the shipped {} does not load: {e}", s.path),
    }
}

/// A data file read: the parameters in SI and each one as written, with
/// its key path, for `vehicle show`.
#[derive(Clone, Debug, PartialEq)]
pub struct Loaded<T> {
    /// The parameters.
    pub spec: T,
    /// Every parameter resolved, in the order read.
    pub parameters: Vec<Parameter>,
}

/// The HEV of Table I, from the embedded `vehicles/paper_hev.toml`.
pub fn paper_hev() -> VehicleSpec {
    // The embedded file is checked by this crate's tests; a failure here
    // is a build defect, not user input.
    match load_vehicle_text("vehicles/paper_hev.toml", PAPER_HEV, &[]) {
        Ok(v) => v.spec,
        Err(e) => panic!("the shipped vehicles/paper_hev.toml does not load: {e}"),
    }
}

/// The test cell of Table II, from the embedded `cells/paper_cell.toml`.
pub fn paper_cell() -> CellSpec {
    match load_cell_text("cells/paper_cell.toml", PAPER_CELL, &[]) {
        Ok(c) => c.spec,
        Err(e) => panic!("the shipped cells/paper_cell.toml does not load: {e}"),
    }
}

/// The scaled-down rig of Table III, from the embedded
/// `cells/rig_2kw.toml`.
pub fn rig_2kw() -> RigSpec {
    match load_rig_text("cells/rig_2kw.toml", RIG_2KW, &[]) {
        Ok(r) => r.spec,
        Err(e) => panic!("the shipped cells/rig_2kw.toml does not load: {e}"),
    }
}

/// Read a rig file, with `--set` overrides.
pub fn load_rig(path: &Path, overrides: &[&str]) -> Result<Loaded<RigSpec>, SpecErrors> {
    let doc = Document::load(path)?;
    read_rig(doc, overrides)
}

/// Read rig text (named `name` in messages), with overrides.
pub fn load_rig_text(
    name: &str,
    text: &str,
    overrides: &[&str],
) -> Result<Loaded<RigSpec>, SpecErrors> {
    read_rig(Document::parse(name, text)?, overrides)
}

/// Read a vehicle file, with `--set` overrides.
pub fn load_vehicle(path: &Path, overrides: &[&str]) -> Result<Loaded<VehicleSpec>, SpecErrors> {
    let doc = Document::load(path)?;
    read_vehicle(doc, overrides)
}

/// Read vehicle text (named `name` in messages), with overrides.
pub fn load_vehicle_text(
    name: &str,
    text: &str,
    overrides: &[&str],
) -> Result<Loaded<VehicleSpec>, SpecErrors> {
    read_vehicle(Document::parse(name, text)?, overrides)
}

/// Read a cell file, with `--set` overrides.
pub fn load_cell(path: &Path, overrides: &[&str]) -> Result<Loaded<CellSpec>, SpecErrors> {
    let doc = Document::load(path)?;
    read_cell(doc, overrides)
}

/// Read cell text (named `name` in messages), with overrides.
pub fn load_cell_text(
    name: &str,
    text: &str,
    overrides: &[&str],
) -> Result<Loaded<CellSpec>, SpecErrors> {
    read_cell(Document::parse(name, text)?, overrides)
}

/// A group of keys under `path` whose forms exclude each other.
type Forms<'a> = (&'a [&'a str], &'a [&'a [&'a str]]);

/// A choice whose value makes other keys of its table meaningless:
/// (table, key, value, the keys it excludes).
type Excludes<'a> = (&'a [&'a str], &'a str, &'a str, &'a [&'a str]);

/// The kind of file being read: its shipped files (for `base`), its
/// exclusive forms, and the choices that exclude keys.
struct Schema<'a> {
    what: &'a str,
    shipped: &'a [Shipped],
    forms: &'a [Forms<'a>],
    excludes: &'a [Excludes<'a>],
}

const VEHICLE_SCHEMA: Schema<'static> = Schema {
    what: "vehicle",
    shipped: SHIPPED_VEHICLES,
    forms: &[
        (&["road_load"], &vehicle::ROAD_LOAD_FORMS),
        (&["engine", "full_load"], &vehicle::TORQUE_CURVE_FORMS),
        (&["engine", "fuel"], &vehicle::FUEL_FORMS),
    ],
    excludes: &[(
        &["launch_device"],
        "kind",
        "clutch",
        &["speed_ratio", "capacity", "torque_ratio"],
    )],
};

const CELL_SCHEMA: Schema<'static> = Schema {
    what: "cell",
    shipped: SHIPPED_CELLS,
    forms: &[(&["cell", "loss"], &cell::LOSS_FORMS)],
    excludes: &cell::MODE_EXCLUDES,
};

const RIG_SCHEMA: Schema<'static> = Schema {
    what: "rig",
    shipped: SHIPPED_RIGS,
    forms: &[],
    excludes: &rig::RIG_EXCLUDES,
};

fn read_vehicle(doc: Document, overrides: &[&str]) -> Result<Loaded<VehicleSpec>, SpecErrors> {
    let doc = prepare(doc, overrides, &VEHICLE_SCHEMA)?;
    let sink = reader::Sink::default();
    let root = reader::Table::root(&doc.root, &sink);
    let spec = vehicle::read(&root);
    root.finish();
    sink.finish_loaded(spec)
}

fn read_cell(doc: Document, overrides: &[&str]) -> Result<Loaded<CellSpec>, SpecErrors> {
    let doc = prepare(doc, overrides, &CELL_SCHEMA)?;
    let sink = reader::Sink::default();
    let root = reader::Table::root(&doc.root, &sink);
    let spec = cell::read(&root);
    root.finish();
    sink.finish_loaded(spec)
}

fn read_rig(doc: Document, overrides: &[&str]) -> Result<Loaded<RigSpec>, SpecErrors> {
    let doc = prepare(doc, overrides, &RIG_SCHEMA)?;
    let sink = reader::Sink::default();
    let root = reader::Table::root(&doc.root, &sink);
    let spec = rig::read(&root);
    root.finish();
    sink.finish_loaded(spec)
}

/// The document as the schema reads it: its `base` merged under it, then
/// the overrides applied.
fn prepare(doc: Document, overrides: &[&str], schema: &Schema<'_>) -> Result<Document, SpecErrors> {
    let mut doc = with_base(doc, schema, 0)?;
    let mut errors = Vec::new();
    for text in overrides {
        match doc::parse_override(text) {
            Ok((path, node)) => {
                if let Err(e) = amend(&mut doc, &path, node, schema, None) {
                    errors.push(e);
                }
            }
            Err(e) => errors.push(e),
        }
    }
    if errors.is_empty() {
        Ok(doc)
    } else {
        Err(SpecErrors(errors))
    }
}

/// How deep `base` files may chain (a loop of bases stops here).
const MAX_BASE_DEPTH: usize = 8;

/// A file that starts from another: `base = "paper_hev"` (a shipped file)
/// or `base = "my_car.toml"` (a path beside this file). Every value this
/// file writes replaces the base's, and a key of one exclusive form drops
/// the base's other forms, as `--set` does; so a car can be written as
/// its test mass and coastdown coefficients over a shipped powertrain.
fn with_base(doc: Document, schema: &Schema<'_>, depth: usize) -> Result<Document, SpecErrors> {
    let Some(base_node) = doc.root.get("base").cloned() else {
        return Ok(doc);
    };
    let fail = |problem: Problem| {
        SpecErrors(vec![SpecError::new(
            base_node.origin.clone(),
            "base",
            problem,
        )])
    };
    let doc::Value::Str(name) = &base_node.value else {
        return Err(fail(Problem::WrongType {
            expected: "a string",
            found: base_node.type_name(),
        }));
    };
    if depth >= MAX_BASE_DEPTH {
        return Err(fail(Problem::Impossible(format!(
            "more than {MAX_BASE_DEPTH} files chained by `base` (a loop?)"
        ))));
    }
    let base = if let Some(s) = shipped(schema.shipped, name) {
        Document::parse(s.path, s.text)?
    } else {
        let beside = Path::new(&doc.source.name)
            .parent()
            .map_or_else(|| Path::new(name).to_path_buf(), |d| d.join(name));
        if !beside.is_file() {
            let names: Vec<&str> = schema.shipped.iter().map(|s| s.name).collect();
            return Err(fail(Problem::Impossible(format!(
                "`{name}` is neither a shipped {} ({}) nor a file (looked for `{}`)",
                schema.what,
                names.join(", "),
                beside.display()
            ))));
        }
        Document::load(&beside)?
    };
    let mut base = with_base(base, schema, depth + 1)?;
    let base_source = base.source.clone();
    let mut errors = Vec::new();
    for (path, node) in doc::leaves(&doc.root) {
        if path.len() == 1 && path[0] == "base" {
            continue;
        }
        if let Err(e) = amend(&mut base, &path, node, schema, Some(&base_source)) {
            errors.push(e);
        }
    }
    if !errors.is_empty() {
        return Err(SpecErrors(errors));
    }
    Ok(Document {
        root: base.root,
        source: doc.source,
    })
}

/// Set `path` to `node`, dropping what it excludes: the other forms of
/// an exclusive group (written in `from`, or in any file when `None`) and
/// the keys a chosen value makes meaningless.
fn amend(
    doc: &mut Document,
    path: &[String],
    node: Node,
    schema: &Schema<'_>,
    from: Option<&std::sync::Arc<doc::Source>>,
) -> Result<(), SpecError> {
    for (group, forms) in schema.forms {
        let n = group.len();
        if path.len() <= n || path[..n].iter().zip(group.iter()).any(|(a, b)| a != b) {
            continue;
        }
        let key = path[n].as_str();
        let Some(own) = forms.iter().find(|f| f.contains(&key)) else {
            continue;
        };
        for other in forms.iter().filter(|f| !std::ptr::eq(**f, *own)) {
            for k in other.iter() {
                doc::remove_file_key(&mut doc.root, group, k, from);
            }
        }
    }
    if let doc::Value::Str(chosen) = &node.value {
        for (table, key, value, excluded) in schema.excludes {
            let n = table.len();
            let here = path.len() == n + 1
                && path[..n].iter().zip(table.iter()).all(|(a, b)| a == b)
                && path[n] == *key;
            if here && chosen == value {
                for k in excluded.iter() {
                    doc::remove_file_key(&mut doc.root, table, k, from);
                }
            }
        }
    }
    doc::set_path(&mut doc.root, path, node)
}
