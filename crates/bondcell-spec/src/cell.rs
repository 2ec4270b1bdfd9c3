//! A dynamometer test cell as data: the cell machine (inertia, losses,
//! limits), its controller and sensors, its path to the grid, in SI.
//! [`CellSpec::from_document`] reads it from `cells/*.toml`.

use crate::reader::{Bound, Table};
use crate::units::Kind;
use crate::Problem;

/// The cell machine's own loss torque (the R1cell element of Fig. 5).
#[derive(Clone, Debug, PartialEq)]
pub enum CellLoss {
    /// `T = c` (N·m) against the motion.
    Constant(f64),
    /// `T = R·ω` (N·m·s/rad): Table II's function, `1.2*speed`.
    Viscous(f64),
    /// A parasitic-loss curve `a + b·v + c·v²` as a dynamometer's (40 CFR
    /// 1066.255), either as force at the roller (N, N·s/m, N·s²/m²; the
    /// roller is the emulated wheel, `v = r_w·ω`) or as torque at the shaft
    /// (N·m, N·m·s/rad, N·m·s²/rad²).
    Curve {
        /// Constant term.
        a: f64,
        /// Linear term.
        b: f64,
        /// Quadratic term.
        c: f64,
        /// Where the curve is stated.
        at: LossPlace,
    },
}

/// Where a parasitic-loss curve is stated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LossPlace {
    /// Force at the roller, `F(v)`.
    Roller,
    /// Torque at the shaft, `T(ω)`.
    Shaft,
}

impl CellLoss {
    /// `(a, b, c)` of the loss torque at the shaft, `T = a·s(ω) + b·ω +
    /// c·ω·|ω|`, for a roller (wheel) radius `r`.
    pub fn shaft_coefficients(&self, r: f64) -> (f64, f64, f64) {
        match *self {
            CellLoss::Constant(t) => (t, 0.0, 0.0),
            CellLoss::Viscous(k) => (0.0, k, 0.0),
            CellLoss::Curve {
                a,
                b,
                c,
                at: LossPlace::Shaft,
            } => (a, b, c),
            // F = a + b·v + c·v², v = r·ω, T = F·r.
            CellLoss::Curve {
                a,
                b,
                c,
                at: LossPlace::Roller,
            } => (a * r, b * r * r, c * r * r * r),
        }
    }

    /// The loss in words, for reports.
    pub fn describe(&self) -> String {
        match self {
            CellLoss::Constant(t) => format!("constant {t} N·m"),
            CellLoss::Viscous(k) => format!("viscous {k} N·m·s/rad"),
            CellLoss::Curve { a, b, c, at } => match at {
                LossPlace::Roller => format!("{a} N + {b} N·s/m·v + {c} N·s²/m²·v² at the roller"),
                LossPlace::Shaft => {
                    format!("{a} N·m + {b} N·m·s/rad·ω + {c} N·m·s²/rad²·ω² at the shaft")
                }
            },
        }
    }
}

/// How the cell controller forms its torque.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EmulationMode {
    /// Eq. (5) alone: inverse dynamics, as in the paper.
    InverseDynamics,
    /// Eq. (5) as feed-forward plus a PI on the speed of a virtual vehicle.
    VirtualVehicle {
        /// Proportional gain (N·m·s/rad).
        kp: f64,
        /// Integral gain (N·m/rad).
        ki: f64,
    },
    /// The two-mass controller for a compliant shaft (bondcell-cellctl's
    /// `Mode::TwoMass`: an observer of the powertrain torque, eq. 5 for
    /// everything that turns, a virtual vehicle and a speed PI with the
    /// gains of its design rule), told this rig.
    TwoMass {
        /// Powertrain inertia beyond the shaft (kg·m²; 0 unknown).
        powertrain_inertia: f64,
        /// Shaft stiffness (N·m/rad; infinite: rigid).
        stiffness: f64,
        /// Shaft damping (N·m·s/rad).
        damping: f64,
    },
}

/// Where the controller gets the powertrain torque.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TorqueReading {
    /// The shaft torque sensor.
    Sensor,
    /// Sensorless: the observer of eq. (6) with this filter time constant (s).
    Observer(f64),
}

/// The speed the controller reads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpeedReading {
    /// The exact shaft speed.
    Ideal,
    /// An incremental encoder, differenced over one sample, with noise.
    Encoder {
        /// Counts per revolution.
        counts: u32,
        /// Uniform noise amplitude (rad/s).
        noise: f64,
    },
}

/// What the rolling term does at standstill.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StandstillRule {
    /// `A·tanh(v/v0)`: matches the road model.
    Fade,
    /// The paper's Table II function taken literally.
    TableII,
}

/// The cell machine: inertia, losses and limits.
#[derive(Clone, Debug, PartialEq)]
pub struct CellMachineSpec {
    /// Rotor inertia (kg·m²): everything that turns between the torque
    /// sensor and the air gap.
    pub inertia: f64,
    /// Loss torque.
    pub loss: CellLoss,
    /// Largest torque magnitude (N·m).
    pub torque_limit: f64,
    /// Largest power magnitude (W).
    pub power_limit: f64,
    /// Largest speed (rad/s): above it the controller trips.
    pub max_speed: f64,
}

/// Efficiencies between the cell machine's shaft and the grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridPathSpec {
    /// Cell machine, each way.
    pub machine: f64,
    /// Converter, each way.
    pub converter: f64,
    /// Grid synchroniser, each way.
    pub synchroniser: f64,
}

/// A whole test cell.
#[derive(Clone, Debug, PartialEq)]
pub struct CellSpec {
    /// Name shown in reports.
    pub name: String,
    /// The machine.
    pub machine: CellMachineSpec,
    /// Controller sample rate (Hz).
    pub rate: f64,
    /// Emulation mode.
    pub mode: EmulationMode,
    /// Torque reading.
    pub torque: TorqueReading,
    /// Speed reading.
    pub speed: SpeedReading,
    /// Standstill rule of the emulated rolling resistance.
    pub standstill: StandstillRule,
    /// Path to the grid.
    pub grid: GridPathSpec,
    /// The dynamometer's set coefficients (`[cell.road_load_set]`, written
    /// by `bondcell dyno set-load`): the road load the controller applies in
    /// place of the vehicle file's target, which the load setting corrected
    /// for the vehicle's own losses on the cell (SAE J2264, GTR 15 Annex 4
    /// §8.1.3). `None`: the vehicle's road load as it is.
    pub road_load_set: Option<SetCoefficients>,
    /// A compliant shaft between the powertrain and the cell
    /// (`[cell.shaft]`); `None`: rigid, as in Fig. 5.
    pub shaft: Option<CellShaft>,
}

/// The coupling of Fig. 9 with the paper's fix: a shaft of stiffness `K`
/// with a parallel damper, and the inertia on the powertrain's side of it
/// (hub, adapter), which the rigid cell lumps into the cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellShaft {
    /// Stiffness `K` (N·m/rad).
    pub stiffness: f64,
    /// Damping `d` (N·m·s/rad).
    pub damping: f64,
    /// Inertia on the powertrain's side of the shaft (kg·m²), `> 0`: with
    /// none, the powertrain's torque source would fix the shaft's torque
    /// (Fig. 9's derivative causality).
    pub powertrain_inertia: f64,
}

/// A road load `A + B·v + C·v²` the cell applies (N, N·s/m, N·s²/m²), and
/// the inertia it emulates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetCoefficients {
    /// `A` (N).
    pub a: f64,
    /// `B` (N·s/m).
    pub b: f64,
    /// `C` (N·s²/m²).
    pub c: f64,
    /// The inertia set, as a mass (kg), in place of the vehicle's test
    /// mass and wheels; `None`: the vehicle's.
    pub mass: Option<f64>,
}

impl CellSpec {
    /// Controller period (s).
    pub fn period(&self) -> f64 {
        1.0 / self.rate
    }
}

/// The forms of `cell.loss`, which exclude each other.
/// The virtual vehicle's speed-loop gains mean nothing to inverse
/// dynamics (eq. 5 alone), which has no speed loop.
pub(crate) const MODE_EXCLUDES: [(&[&str], &str, &str, &[&str]); 1] = [(
    &["cell", "controller"],
    "mode",
    "inverse_dynamics",
    &["kp", "ki"],
)];

pub(crate) const LOSS_FORMS: [&[&str]; 3] = [&["constant"], &["viscous"], &["a", "b", "c", "at"]];

/// Read a cell from the root table of its file.
pub(crate) fn read(root: &Table<'_>) -> CellSpec {
    let name = root
        .opt_string("name")
        .unwrap_or_else(|| "test cell".into());
    let (machine, rate, grid, (mode, torque, standstill), speed, (road_load_set, shaft)) =
        crate::vehicle::with_table(root, "cell", |c| {
            let (machine, rate, grid) = read_machine(c);
            (
                machine,
                rate,
                grid,
                read_controller(c),
                read_speed_sensor(c),
                (read_set_coefficients(c), read_shaft(c)),
            )
        });
    CellSpec {
        name,
        machine,
        rate,
        mode,
        torque,
        speed,
        standstill,
        grid,
        road_load_set,
        shaft,
    }
}

/// `[cell.shaft]`: `stiffness`, `damping` (default 0), `powertrain_inertia`.
fn read_shaft(c: &Table<'_>) -> Option<CellShaft> {
    let t = c.table("shaft")?;
    let shaft = CellShaft {
        stiffness: t.quantity_or(
            "stiffness",
            Kind::TorsionalStiffness,
            Bound::Positive,
            f64::NAN,
        ),
        damping: t.quantity_or(
            "damping",
            Kind::TorquePerAngularSpeed,
            Bound::NonNegative,
            0.0,
        ),
        powertrain_inertia: t.quantity_or(
            "powertrain_inertia",
            Kind::Inertia,
            Bound::Positive,
            f64::NAN,
        ),
    };
    for (v, key) in [
        (shaft.stiffness, "stiffness"),
        (shaft.powertrain_inertia, "powertrain_inertia"),
    ] {
        if v.is_nan() {
            t.problem_here(Problem::Missing(format!("`shaft.{key}`")));
        }
    }
    t.finish();
    Some(shaft)
}

/// `[cell.road_load_set]`: `a`, `b`, `c` as forces (any sign: a set
/// coefficient can be negative once the vehicle's losses are taken out),
/// and the inertia set, `mass`, when not the vehicle's.
fn read_set_coefficients(c: &Table<'_>) -> Option<SetCoefficients> {
    let t = c.table("road_load_set")?;
    let set = SetCoefficients {
        a: t.quantity("a", Kind::Force, Bound::Any),
        b: t.quantity("b", Kind::ForcePerSpeed, Bound::Any),
        c: t.quantity("c", Kind::ForcePerSpeedSquared, Bound::Any),
        mass: t.opt_quantity("mass", Kind::Mass, Bound::Positive),
    };
    t.finish();
    Some(set)
}

fn read_machine(c: &Table<'_>) -> (CellMachineSpec, f64, GridPathSpec) {
    let machine = CellMachineSpec {
        inertia: c.quantity("inertia", Kind::Inertia, Bound::Positive),
        loss: read_loss(c),
        torque_limit: c.quantity("torque_limit", Kind::Torque, Bound::Positive),
        power_limit: c.quantity("power_limit", Kind::Power, Bound::Positive),
        max_speed: c.quantity("max_speed", Kind::AngularSpeed, Bound::Positive),
    };
    let rate = c.quantity("rate", Kind::Frequency, Bound::Positive);
    let grid = match c.table("grid") {
        Some(g) => {
            let v = GridPathSpec {
                machine: g.quantity("machine_efficiency", Kind::Ratio, Bound::Efficiency),
                converter: g.quantity("converter_efficiency", Kind::Ratio, Bound::Efficiency),
                synchroniser: g.quantity("synchroniser_efficiency", Kind::Ratio, Bound::Efficiency),
            };
            g.finish();
            v
        }
        None => GridPathSpec {
            machine: 1.0,
            converter: 1.0,
            synchroniser: 1.0,
        },
    };
    (machine, rate, grid)
}

fn read_loss(c: &Table<'_>) -> CellLoss {
    let Some(l) = c.table("loss") else {
        if !c.has("loss") {
            c.problem_here(Problem::Missing(
                "`cell.loss` (one of loss.constant, loss.viscous, or loss.a/.b/.c)".into(),
            ));
        }
        return CellLoss::Viscous(f64::NAN);
    };
    let forms: Vec<usize> = LOSS_FORMS
        .iter()
        .enumerate()
        .filter(|(_, keys)| keys.iter().any(|k| l.has(k)))
        .map(|(i, _)| i)
        .collect();
    if forms.len() > 1 {
        l.problem_here(Problem::Conflict(
            "give one form of the loss: constant, viscous, or the curve a, b, c".into(),
        ));
    }
    let loss = match forms.first() {
        Some(0) => CellLoss::Constant(l.quantity("constant", Kind::Torque, Bound::NonNegative)),
        Some(1) => CellLoss::Viscous(l.quantity(
            "viscous",
            Kind::TorquePerAngularSpeed,
            Bound::NonNegative,
        )),
        Some(_) => read_loss_curve(&l),
        None => {
            l.problem_here(Problem::Missing(
                "one of `cell.loss.constant`, `cell.loss.viscous`, or `cell.loss.a`, `.b`, `.c`"
                    .into(),
            ));
            CellLoss::Viscous(f64::NAN)
        }
    };
    l.finish();
    loss
}

/// `a`, `b`, `c` either all at the roller (N, N·s/m, N·s²/m²) or all at
/// the shaft (N·m, N·m·s/rad, N·m·s²/rad²): the unit of `a` decides, or
/// `at = "roller" | "shaft"` for plain numbers.
fn read_loss_curve(l: &Table<'_>) -> CellLoss {
    let at_given = l.choice(
        "at",
        &[
            ("roller", Some(LossPlace::Roller)),
            ("shaft", Some(LossPlace::Shaft)),
        ],
        None,
    );
    let a_is_torque = l.node("a").is_some_and(|n| match &n.value {
        crate::doc::Value::Str(s) => crate::units::parse_quantity(s, Kind::Torque).is_ok(),
        _ => false,
    });
    let at = at_given.unwrap_or(if a_is_torque {
        LossPlace::Shaft
    } else {
        LossPlace::Roller
    });
    let kinds = match at {
        LossPlace::Roller => [Kind::Force, Kind::ForcePerSpeed, Kind::ForcePerSpeedSquared],
        LossPlace::Shaft => [
            Kind::Torque,
            Kind::TorquePerAngularSpeed,
            Kind::TorquePerAngularSpeedSquared,
        ],
    };
    // A dynamometer's parasitic loss is never negative (40 CFR 1066.255).
    CellLoss::Curve {
        a: l.quantity("a", kinds[0], Bound::NonNegative),
        b: l.quantity("b", kinds[1], Bound::NonNegative),
        c: l.quantity("c", kinds[2], Bound::NonNegative),
        at,
    }
}

fn read_controller(root: &Table<'_>) -> (EmulationMode, TorqueReading, StandstillRule) {
    let Some(t) = root.table("controller") else {
        if !root.has("controller") {
            root.problem_here(Problem::Missing("the table `[cell.controller]`".into()));
        }
        return (
            EmulationMode::InverseDynamics,
            TorqueReading::Sensor,
            StandstillRule::Fade,
        );
    };
    #[derive(Clone, Copy)]
    enum M {
        Eq5,
        Virtual,
        TwoMass,
    }
    let mode = match t.choice(
        "mode",
        &[
            ("virtual_vehicle", M::Virtual),
            ("inverse_dynamics", M::Eq5),
            ("two_mass", M::TwoMass),
        ],
        M::Virtual,
    ) {
        M::TwoMass => {
            // kp and ki are the virtual vehicle's; the two-mass mode has its
            // own rule (they stay in the file for the other mode).
            let _ = (t.node("kp"), t.node("ki"));
            EmulationMode::TwoMass {
                powertrain_inertia: t.quantity_or(
                    "powertrain_inertia",
                    Kind::Inertia,
                    Bound::NonNegative,
                    0.0,
                ),
                stiffness: t
                    .opt_quantity("shaft_stiffness", Kind::TorsionalStiffness, Bound::Positive)
                    .unwrap_or(f64::INFINITY),
                damping: t.quantity_or(
                    "shaft_damping",
                    Kind::TorquePerAngularSpeed,
                    Bound::NonNegative,
                    0.0,
                ),
            }
        }
        M::Eq5 => inverse_dynamics(&t),
        M::Virtual => virtual_vehicle(&t),
    };
    #[derive(Clone, Copy)]
    enum S {
        Sensor,
        Observer,
    }
    let torque = match t.choice(
        "torque_source",
        &[("sensor", S::Sensor), ("observer", S::Observer)],
        S::Sensor,
    ) {
        S::Sensor => {
            if let Some(n) = t.node("observer_time_constant") {
                t.problem(
                    n,
                    "observer_time_constant",
                    Problem::Conflict("the torque sensor needs no observer".into()),
                );
            }
            TorqueReading::Sensor
        }
        S::Observer => TorqueReading::Observer(t.quantity(
            "observer_time_constant",
            Kind::Time,
            Bound::Positive,
        )),
    };
    let standstill = t.choice(
        "standstill",
        &[
            ("fade", StandstillRule::Fade),
            ("table_ii", StandstillRule::TableII),
        ],
        StandstillRule::Fade,
    );
    t.finish();
    (mode, torque, standstill)
}

fn read_speed_sensor(root: &Table<'_>) -> SpeedReading {
    let Some(t) = root.table("speed_sensor") else {
        return SpeedReading::Ideal;
    };
    #[derive(Clone, Copy)]
    enum K {
        Ideal,
        Encoder,
    }
    let s = match t.choice(
        "kind",
        &[("ideal", K::Ideal), ("encoder", K::Encoder)],
        K::Ideal,
    ) {
        K::Ideal => SpeedReading::Ideal,
        K::Encoder => SpeedReading::Encoder {
            counts: t
                .opt_count("counts_per_revolution", 1)
                .map_or(0, |c| c.min(u64::from(u32::MAX)) as u32),
            noise: t.quantity_or("noise", Kind::AngularSpeed, Bound::NonNegative, 0.0),
        },
    };
    if matches!(s, SpeedReading::Encoder { counts: 0, .. }) {
        t.problem_here(Problem::Missing(
            "`speed_sensor.counts_per_revolution` (a whole number)".into(),
        ));
    }
    t.finish();
    s
}

/// Eq. (5) alone: refused with the virtual vehicle's gains beside it (a
/// cell's controller or a rig's).
pub(crate) fn inverse_dynamics(t: &Table<'_>) -> EmulationMode {
    for k in ["kp", "ki"] {
        if let Some(n) = t.node(k) {
            t.problem(
                n,
                k,
                Problem::Conflict(
                    "inverse dynamics has no speed loop: its gains would be ignored".into(),
                ),
            );
        }
    }
    EmulationMode::InverseDynamics
}

/// The virtual vehicle with its speed-loop gains.
pub(crate) fn virtual_vehicle(t: &Table<'_>) -> EmulationMode {
    EmulationMode::VirtualVehicle {
        kp: t.quantity("kp", Kind::TorquePerAngularSpeed, Bound::Positive),
        ki: t.quantity("ki", Kind::TorsionalStiffness, Bound::Positive),
    }
}
