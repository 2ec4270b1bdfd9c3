//! The test-cell controller (`bondcell-cellctl`) as an FMI 2.0
//! Co-Simulation FMU: speed and measured shaft torque in, cell torque
//! command out, the configuration as parameters.
//!
//! The binary is [`CELL_RUNTIME`] (C, the fmi2 functions) linked with
//! the controller's static library, `libbondcell_cellctl_c.a`, built by
//! cargo from the crate `bondcell-cellctl-c` beside this one (`cargo
//! build --release -p bondcell-cellctl-c`): the Rust controller itself,
//! through its C interface (`cellctl-c/include/bondcell_cellctl.h`), not
//! a re-implementation.
//!
//! Variables (value references in this order): the configuration as
//! `parameter`s (`fixed`, but `road.grade`, `tunable`): `road.mass`,
//! `road.wheel_radius`, `road.a`, `road.b`, `road.c`, `road.v0`,
//! `road.gravity`, `road.grade`, `source.tau`, `mode.kp`, `mode.ki`,
//! `cell.inertia`, `cell.loss`, `cell.max_torque`, `cell.max_power`,
//! `cell.max_speed`, `period`, `mode.powertrain_inertia`,
//! `mode.shaft_stiffness`, `mode.shaft_damping`, `mode.bandwidth`,
//! `mode.recovery` (the two-mass observer's); the inputs `speed` (rad/s),
//! `shaft_torque` and `applied_torque` (N·m); the outputs `torque`,
//! `powertrain_torque` (N·m) and `virtual_speed` (rad/s); the Integer
//! parameters `road.standstill` (0 fade, 1 Table II), `source` (0
//! sensor, 1 observer), `mode` (0 eq. 5, 1 virtual vehicle, 2 two-mass);
//! the Integer
//! output `fault` (`BC_CELL_FAULT_*` bits); the Boolean parameter
//! `ideal_drive` (true: the applied torque is the last command, the
//! input `applied_torque` is not read).
//!
//! Timing: see the head of [`CELL_RUNTIME`]. At a sample instant the
//! outputs follow the inputs set there (direct feedthrough), so a master
//! that sets the inputs first gets the command with no delay;
//! `fmi2DoStep(t, H)` takes the sample instants in `[t, t+H)`.

use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

use bondcell_cellctl::{Config, Loss, Mode, Standstill, TorqueSource};
use bondcell_sim::NativeOptions;

use crate::xml::{double, Writer};
use crate::ExportError;

/// The C runtime of the controller FMU; the data goes at
/// `@@CELL_DATA@@`.
pub const CELL_RUNTIME: &str = include_str!("cell_runtime.c");

/// The controller's C header (from `bondcell-cellctl-c`).
pub const CELL_HEADER: &str = include_str!("../cellctl-c/include/bondcell_cellctl.h");

/// Name, unit, description of the Real variables, in value-reference
/// order: 22 parameters, 3 inputs, 3 outputs.
const REALS: [(&str, &str, &str); 28] = [
    ("road.mass", "kg", "vehicle mass M"),
    ("road.wheel_radius", "m", "wheel radius r_w (v = r_w*speed)"),
    ("road.a", "N", "road load A*s(v) + B*v + C*v*|v|: A"),
    ("road.b", "N*s/m", "road load: B"),
    ("road.c", "N*s^2/m^2", "road load: C"),
    ("road.v0", "m/s", "fade speed of the rolling term"),
    ("road.gravity", "m/s^2", "gravity"),
    ("road.grade", "1", "grade, rise over run (tunable)"),
    (
        "source.tau",
        "s",
        "observer filter time constant (source = 1)",
    ),
    (
        "mode.kp",
        "N*m*s/rad",
        "virtual vehicle PI: proportional gain (mode = 1)",
    ),
    (
        "mode.ki",
        "N*m/rad",
        "virtual vehicle PI: integral gain (mode = 1)",
    ),
    ("cell.inertia", "kg*m^2", "cell rotor inertia J_cell"),
    ("cell.loss", "N*m*s/rad", "cell viscous loss R"),
    ("cell.max_torque", "N*m", "torque limit"),
    ("cell.max_power", "W", "power limit"),
    ("cell.max_speed", "rad/s", "speed trip"),
    ("period", "s", "sample period"),
    (
        "mode.powertrain_inertia",
        "kg*m^2",
        "two-mass observer: powertrain inertia beyond the shaft (mode = 2)",
    ),
    (
        "mode.shaft_stiffness",
        "N*m/rad",
        "two-mass observer: shaft stiffness, inf for rigid (mode = 2)",
    ),
    (
        "mode.shaft_damping",
        "N*m*s/rad",
        "two-mass observer: shaft damping (mode = 2)",
    ),
    (
        "mode.bandwidth",
        "rad/s",
        "two-mass observer: bandwidth (mode = 2)",
    ),
    (
        "mode.recovery",
        "1",
        "two-mass observer: loop-transfer recovery (mode = 2)",
    ),
    ("speed", "rad/s", "shaft speed at the sample instant"),
    ("shaft_torque", "N*m", "shaft torque sensor e_PWT"),
    (
        "applied_torque",
        "N*m",
        "cell torque applied over the last sample (read unless ideal_drive)",
    ),
    (
        "torque",
        "N*m",
        "cell torque command for the coming sample (positive loads the powertrain)",
    ),
    (
        "powertrain_torque",
        "N*m",
        "the powertrain torque the command was computed from",
    ),
    ("virtual_speed", "rad/s", "the target vehicle's shaft speed"),
];
const N_PARAMS: usize = 22;

/// A built controller FMU.
#[derive(Clone, Debug)]
pub struct CellFmu {
    /// The model identifier.
    pub model_identifier: String,
    /// The GUID.
    pub guid: String,
    /// `modelDescription.xml`.
    pub model_description: String,
    /// The runtime with its data (kept for reference; the binary also
    /// needs the static library).
    pub fmu_c: String,
    /// `binaries/linux64/ID.so`.
    pub binary: Vec<u8>,
}

fn starts(cfg: &Config) -> Result<[f64; 25], ExportError> {
    let r = &cfg.road;
    let c = &cfg.cell;
    let loss =
        match c.loss {
            Loss::Viscous(r) => r,
            Loss::Table { .. } | Loss::Polynomial { .. } => return Err(ExportError::Options(
                "the controller FMU takes a viscous cell loss (its C interface has no loss table or curve)"
                    .into(),
            )),
        };
    let tau = match cfg.source {
        TorqueSource::Observer { tau } => tau,
        TorqueSource::Sensor => 5e-3,
    };
    // The start values of the other modes' parameters: the rule's gains at
    // this rate, a rigid shaft.
    let rule = |m: Mode| m.speed_gains().unwrap_or((0.0, 0.0));
    let (kp, ki) = match cfg.mode {
        Mode::InverseDynamics => rule(Mode::virtual_vehicle(c.inertia, cfg.period)),
        m => rule(m),
    };
    let t = match cfg.mode {
        Mode::TwoMass(t) => t,
        _ => match Mode::two_mass(c.inertia, cfg.period, 0.0, f64::INFINITY, 0.0) {
            Mode::TwoMass(t) => t,
            _ => return Err(ExportError::Options("no two-mass rule".into())),
        },
    };
    Ok([
        r.mass,
        r.wheel_radius,
        r.a,
        r.b,
        r.c,
        r.v0,
        r.gravity,
        r.grade,
        tau,
        kp,
        ki,
        c.inertia,
        loss,
        c.max_torque,
        c.max_power,
        c.max_speed,
        cfg.period,
        t.powertrain_inertia,
        t.stiffness,
        t.damping,
        t.bandwidth,
        t.recovery,
        0.0,
        0.0,
        0.0,
    ])
}

fn ints(cfg: &Config) -> [i32; 3] {
    [
        match cfg.road.standstill {
            Standstill::Fade => 0,
            Standstill::TableII => 1,
        },
        match cfg.source {
            TorqueSource::Sensor => 0,
            TorqueSource::Observer { .. } => 1,
        },
        match cfg.mode {
            Mode::InverseDynamics => 0,
            Mode::VirtualVehicle { .. } => 1,
            Mode::TwoMass(_) => 2,
        },
    ]
}

fn c_double(v: f64) -> String {
    if v.is_infinite() {
        if v > 0.0 { "HUGE_VAL" } else { "(-HUGE_VAL)" }.into()
    } else {
        format!("{v:e}")
    }
}

/// The model description of a controller FMU with start values from `cfg`.
pub fn model_description(
    cfg: &Config,
    model_identifier: &str,
    guid: &str,
) -> Result<String, ExportError> {
    let p0 = starts(cfg)?;
    let i0 = ints(cfg);
    let mut w = Writer::new();
    open_root(&mut w, guid);
    co_simulation(&mut w, model_identifier);
    unit_definitions(&mut w);
    log_categories(&mut w);
    w.empty(
        "DefaultExperiment",
        &[
            ("startTime", "0.0".into()),
            ("stepSize", double(cfg.period)),
        ],
    );
    w.open("ModelVariables", &[]);
    let mut v = Variables {
        w: &mut w,
        index: 0,
    };
    let (inputs, mut outputs) = real_variables(&mut v, &p0);
    outputs.push(integer_and_boolean_variables(&mut v, &i0));
    w.close();
    model_structure(&mut w, &inputs, &outputs);
    w.close();
    Ok(w.finish())
}

/// Opens `fmiModelDescription`.
fn open_root(w: &mut Writer, guid: &str) {
    w.open(
        "fmiModelDescription",
        &[
            ("fmiVersion", "2.0".into()),
            ("modelName", "bondcell cell controller".into()),
            ("guid", guid.into()),
            (
                "description",
                "Test-cell controller of Filippa et al. (2005): road-load emulation (eq. 5), torque observer (eq. 6), virtual vehicle, limits and trips; the Rust controller of bondcell-cellctl through its C interface".into(),
            ),
            ("generationTool", format!("bondcell-fmu {}", env!("CARGO_PKG_VERSION"))),
            ("variableNamingConvention", "structured".into()),
            ("numberOfEventIndicators", "0".into()),
        ],
    );
}

/// The one interface: Co-Simulation, the controller being sampled.
fn co_simulation(w: &mut Writer, model_identifier: &str) {
    w.empty(
        "CoSimulation",
        &[
            ("modelIdentifier", model_identifier.into()),
            ("canHandleVariableCommunicationStepSize", "true".into()),
            ("canInterpolateInputs", "false".into()),
            ("maxOutputDerivativeOrder", "0".into()),
            ("canGetAndSetFMUstate", "true".into()),
            ("canSerializeFMUstate", "true".into()),
            ("providesDirectionalDerivative", "false".into()),
        ],
    );
}

/// The units of [`REALS`], each once, with their base units.
fn unit_definitions(w: &mut Writer) {
    let mut units: Vec<&str> = REALS.iter().map(|r| r.1).collect();
    units.sort_unstable();
    units.dedup();
    w.open("UnitDefinitions", &[]);
    for u in units {
        match crate::units::parse(u) {
            Some(b) => {
                w.open("Unit", &[("name", u.into())]);
                let attrs: Vec<(&str, String)> = crate::units::BASE_NAMES
                    .iter()
                    .zip(b.exponents)
                    .filter(|(_, e)| *e != 0)
                    .map(|(n, e)| (*n, e.to_string()))
                    .collect();
                w.empty("BaseUnit", &attrs);
                w.close();
            }
            None => w.empty("Unit", &[("name", u.into())]),
        }
    }
    w.close();
}

fn log_categories(w: &mut Writer) {
    w.open("LogCategories", &[]);
    w.empty(
        "Category",
        &[
            ("name", "logStatusError".into()),
            (
                "description",
                "errors: a refused configuration, misuse".into(),
            ),
        ],
    );
    w.close();
}

/// Writes `ScalarVariable`s, counting their 1-based model-variable
/// indices (what `ModelStructure` refers to).
struct Variables<'w> {
    w: &'w mut Writer,
    index: usize,
}

impl Variables<'_> {
    /// One variable of type `ty` with the type's attributes `typed`; its
    /// index.
    fn add(
        &mut self,
        vr: usize,
        name: &str,
        desc: &str,
        attrs: &[(&str, &str)],
        ty: &str,
        typed: Vec<(&str, String)>,
    ) -> usize {
        self.index += 1;
        self.w.comment(&format!("index {}", self.index));
        let mut a: Vec<(&str, String)> = vec![
            ("name", name.into()),
            ("valueReference", vr.to_string()),
            ("description", desc.into()),
        ];
        a.extend(attrs.iter().map(|(k, v)| (*k, v.to_string())));
        self.w.open("ScalarVariable", &a);
        self.w.empty(ty, &typed);
        self.w.close();
        self.index
    }
}

/// The Real variables of [`REALS`]: parameters with start values `p0`,
/// inputs, outputs; the indices of the inputs and of the outputs.
fn real_variables(v: &mut Variables<'_>, p0: &[f64; 25]) -> (Vec<usize>, Vec<usize>) {
    let mut outputs = Vec::new();
    let mut inputs = Vec::new();
    for (vr, (name, unit, desc)) in REALS.iter().enumerate() {
        let unit = ("unit", unit.to_string());
        if vr < N_PARAMS {
            // The grade may change during a run (a road profile); the
            // other parameters configure the controller once.
            let variability = if *name == "road.grade" {
                "tunable"
            } else {
                "fixed"
            };
            v.add(
                vr,
                name,
                desc,
                &[
                    ("causality", "parameter"),
                    ("variability", variability),
                    ("initial", "exact"),
                ],
                "Real",
                vec![("start", double(p0[vr])), unit],
            );
        } else if vr < N_PARAMS + 3 {
            let i = v.add(
                vr,
                name,
                desc,
                &[("causality", "input"), ("variability", "continuous")],
                "Real",
                vec![("start", "0.0".into()), unit],
            );
            inputs.push(i);
        } else {
            let i = v.add(
                vr,
                name,
                desc,
                &[
                    ("causality", "output"),
                    ("variability", "discrete"),
                    ("initial", "calculated"),
                ],
                "Real",
                vec![unit],
            );
            outputs.push(i);
        }
    }
    (inputs, outputs)
}

/// The Integer parameters with start values `i0`, the Integer output
/// `fault` and the Boolean parameter `ideal_drive`; the index of `fault`.
fn integer_and_boolean_variables(v: &mut Variables<'_>, i0: &[i32; 3]) -> usize {
    let base = REALS.len();
    for (k, (name, desc)) in [
        (
            "road.standstill",
            "rolling term at standstill: 0 fade (A*tanh(v/v0)), 1 the paper's Table II gate",
        ),
        (
            "source",
            "powertrain torque from: 0 the shaft torque sensor, 1 the observer of eq. 6",
        ),
        (
            "mode",
            "0 eq. 5 (inverse dynamics), 1 virtual vehicle with a PI",
        ),
    ]
    .iter()
    .enumerate()
    {
        v.add(
            base + k,
            name,
            desc,
            &[
                ("causality", "parameter"),
                ("variability", "fixed"),
                ("initial", "exact"),
            ],
            "Integer",
            vec![("start", i0[k].to_string())],
        );
    }
    let fault = v.add(
        base + 3,
        "fault",
        "trips (latched: 1 non-finite input, 2 overspeed, 4 torque reading, 8 numeric) and limits of this step (16 torque, 32 power)",
        &[("causality", "output"), ("variability", "discrete"), ("initial", "calculated")],
        "Integer",
        vec![],
    );
    v.add(
        base + 4,
        "ideal_drive",
        "true: the applied torque is the last command (an ideal drive), the input applied_torque is not read",
        &[("causality", "parameter"), ("variability", "fixed"), ("initial", "exact")],
        "Boolean",
        vec![("start", "true".into())],
    );
    fault
}

/// Every output depends on every input (the command at a sample follows
/// the measurements set there); as initial unknowns they depend on all
/// knowns.
fn model_structure(w: &mut Writer, inputs: &[usize], outputs: &[usize]) {
    let deps = inputs
        .iter()
        .map(usize::to_string)
        .collect::<Vec<_>>()
        .join(" ");
    w.open("ModelStructure", &[]);
    w.open("Outputs", &[]);
    for o in outputs {
        w.empty(
            "Unknown",
            &[("index", o.to_string()), ("dependencies", deps.clone())],
        );
    }
    w.close();
    w.open("InitialUnknowns", &[]);
    for o in outputs {
        w.empty("Unknown", &[("index", o.to_string())]);
    }
    w.close();
    w.close();
}

/// `fmu.c` of a controller FMU: the runtime with the start values.
pub fn fmu_c(cfg: &Config, guid: &str) -> Result<String, ExportError> {
    let p0 = starts(cfg)?;
    let i0 = ints(cfg);
    let mut d = String::from("/* ----- data (generated by bondcell-fmu) ----- */\n");
    let _ = writeln!(d, "#define CELL_N_REAL {}", REALS.len());
    let _ = writeln!(d, "static const char cell_guid[] = \"{guid}\";");
    let _ = writeln!(
        d,
        "static const double cell_p0[] = {{{}}};",
        p0.iter()
            .map(|v| c_double(*v))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(d, "static const int cell_standstill0 = {};", i0[0]);
    let _ = writeln!(d, "static const int cell_source0 = {};", i0[1]);
    let _ = writeln!(d, "static const int cell_mode0 = {};", i0[2]);
    let _ = writeln!(
        d,
        "static const char *const cell_real_names[] = {{{}}};",
        REALS
            .iter()
            .map(|r| format!("\"{}\"", r.0))
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(format!(
        "/* The bondcell cell controller as an FMI 2.0 Co-Simulation FMU: generated by bondcell-fmu. */\n{}",
        crate::csource::with_fmi2_types(CELL_RUNTIME).replacen("/* @@CELL_DATA@@ */\n", &d, 1)
    ))
}

/// Build the controller FMU for `cfg` (its start values), linking the
/// static library `static_library` (`libbondcell_cellctl_c.a`).
pub fn export(
    cfg: &Config,
    model_identifier: &str,
    static_library: &Path,
    native: &NativeOptions,
) -> Result<CellFmu, ExportError> {
    if model_identifier != crate::identifier(model_identifier) {
        return Err(ExportError::Options(format!(
            "the model identifier `{model_identifier}` is not a C identifier"
        )));
    }
    if !static_library.is_file() {
        return Err(ExportError::Compile(format!(
            "no controller library at `{}`: build it with `cargo build --release -p bondcell-cellctl-c`",
            static_library.display()
        )));
    }
    let placeholder = "{00000000-0000-0000-0000-000000000000}";
    let draft = format!(
        "{}{}",
        model_description(cfg, model_identifier, placeholder)?,
        fmu_c(cfg, placeholder)?
    );
    let guid = crate::guid_of(&format!("{draft}{CELL_HEADER}"));
    let model_description = model_description(cfg, model_identifier, &guid)?;
    let fmu_c = fmu_c(cfg, &guid)?;
    let dir = crate::build_dir();
    let io = |p: &Path, e: std::io::Error| ExportError::Io {
        path: p.display().to_string(),
        reason: e.to_string(),
    };
    std::fs::create_dir_all(&dir).map_err(|e| io(&dir, e))?;
    let result = (|| {
        let c = dir.join("fmu.c");
        std::fs::write(&c, &fmu_c).map_err(|e| io(&c, e))?;
        let h = dir.join("bondcell_cellctl.h");
        std::fs::write(&h, CELL_HEADER).map_err(|e| io(&h, e))?;
        let so = dir.join(format!("{model_identifier}.so"));
        let compiler = native.resolved_compiler();
        let mut cmd = Command::new(&compiler);
        cmd.args(["-std=c99", "-O2", "-fPIC", "-shared", "-fvisibility=hidden"])
            .arg("-I")
            .arg(&dir)
            .arg("-o")
            .arg(&so)
            .arg(&c)
            .arg(static_library)
            // Keep the library's own symbols out of the FMU's interface,
            // and only what the controller uses.
            .args([
                "-Wl,--exclude-libs,ALL",
                "-Wl,--gc-sections",
                "-lpthread",
                "-ldl",
                "-lm",
            ]);
        let out = cmd.output().map_err(|e| {
            ExportError::Compile(format!(
                "cannot run the C compiler `{}`: {e}",
                compiler.display()
            ))
        })?;
        if !out.status.success() {
            return Err(ExportError::Compile(format!(
                "`{}` failed ({}):\n{}",
                format!("{cmd:?}").replace('"', ""),
                out.status,
                String::from_utf8_lossy(&out.stderr).trim_end()
            )));
        }
        std::fs::read(&so).map_err(|e| io(&so, e))
    })();
    let _ = std::fs::remove_dir_all(&dir);
    Ok(CellFmu {
        model_identifier: model_identifier.to_string(),
        guid,
        model_description,
        fmu_c,
        binary: result?,
    })
}

impl CellFmu {
    /// The archive's entries.
    pub fn entries(&self) -> Vec<(String, Vec<u8>)> {
        vec![
            (
                "modelDescription.xml".into(),
                self.model_description.as_bytes().to_vec(),
            ),
            (
                format!("binaries/linux64/{}.so", self.model_identifier),
                self.binary.clone(),
            ),
            ("documentation/fmu.c".into(), self.fmu_c.as_bytes().to_vec()),
            (
                "documentation/bondcell_cellctl.h".into(),
                CELL_HEADER.as_bytes().to_vec(),
            ),
        ]
    }

    /// Write the `.fmu`.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<(), ExportError> {
        crate::write_archive(path.as_ref(), &self.entries())
    }
}
