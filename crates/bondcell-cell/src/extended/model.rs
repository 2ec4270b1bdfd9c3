//! The extended test cell of Fig. 8 and Fig. 9 as bond graphs, and its
//! parameters.

use bondcell_graph::{
    BondGraph, ElementKind as K, GraphBuilder, GraphErrors, LawText as L, SignalText as S,
};

/// The cell's dc motor/generator of Fig. 8(b): `Se1 → 1(Rs, Ls) → GY K_T →
/// 1(J1, Rm)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DcMachine {
    /// Armature resistance `Rs` (Ω).
    pub resistance: f64,
    /// Armature inductance `Ls` (H).
    pub inductance: f64,
    /// Torque constant `K_T` (N·m/A = V·s/rad), the modulus of GY1.
    pub torque_constant: f64,
    /// Rotor inertia `J1` (kg·m²).
    pub rotor_inertia: f64,
    /// Rotor viscous loss `Rm` (N·m·s/rad).
    pub friction: f64,
    /// Largest armature voltage magnitude the converter gives (V).
    pub max_voltage: f64,
}

impl DcMachine {
    /// A dc machine for the Table II cell on the wheel shaft. The paper
    /// gives `J_cell = 0.252 kg·m²` and `R1cell = 1.2 N·m·s/rad` and no
    /// machine data; the rest is sized (assumed) for the limits of
    /// [`bondcell_cellctl::CellMachine::table_ii`] (2500 N·m, 150 kW,
    /// 200 rad/s): `K_T = 2.5 N·m/A` (1000 A at full torque, 500 V of
    /// back-emf at 200 rad/s), `Rs = 10 mΩ` (10 kW of copper loss at full
    /// torque), `Ls = 1 mH` (electrical time constant 0.1 s), a 700 V
    /// converter. Rotor `J1 = 0.2 kg·m²` of the cell's 0.252 (the rest is
    /// the hub and flange, [`ExtendedSpec::hub_inertia`]); `Rm = 1.2`, the
    /// whole of Table II's R1cell.
    pub fn table_ii() -> DcMachine {
        DcMachine {
            resistance: 0.01,
            inductance: 1e-3,
            torque_constant: 2.5,
            rotor_inertia: 0.2,
            friction: bondcell_cellctl::paper::TABLE_II_VISCOUS_LOSS,
            max_voltage: 700.0,
        }
    }
}

/// The armature-current PI loop: `V = kp·(i* − i) + ki·∫(i* − i) + ke·ω`,
/// sampled at `rate`, the voltage held (zero-order hold) and limited to
/// `±max_voltage` with the integral clamped (no integration while the
/// output is saturated in the direction of the error). The reference is
/// `i* = −T_cmd/K_T` (the cell torque `T_cmd` loads the powertrain; the
/// machine torque `K_T·i` drives the shaft forward).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurrentLoop {
    /// Sample rate (Hz); the cell controller's rate must divide it.
    pub rate: f64,
    /// Proportional gain (V/A).
    pub kp: f64,
    /// Integral gain (V/(A·s)).
    pub ki: f64,
    /// Back-emf feed-forward gain on the measured speed (V·s/rad); `K_T`
    /// decouples the speed, 0 leaves it to the integral.
    pub ke: f64,
}

impl CurrentLoop {
    /// The usual tuning: the PI zero on the armature pole (`ki/kp =
    /// Rs/Ls`), `kp = Ls·ω_c`, so that the current follows its reference
    /// as `ω_c/(s + ω_c)`; back-emf feed-forward with `K_T`; sampled at
    /// `rate`. `ω_c·dt` should stay well below 1 (here 2π·1 kHz at 20 kHz:
    /// 0.31).
    pub fn tuned(machine: &DcMachine, bandwidth_hz: f64, rate: f64) -> CurrentLoop {
        let wc = 2.0 * std::f64::consts::PI * bandwidth_hz;
        CurrentLoop {
            rate,
            kp: machine.inductance * wc,
            ki: machine.resistance * wc,
            ke: machine.torque_constant,
        }
    }
}

/// The shaft between the powertrain and the cell: `C_cell` (compliance
/// `1/K`) with a damper in parallel (Kelvin-Voigt: the shaft torque is
/// `K·θ + d·(ω_pt − ω_cell)`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shaft {
    /// Torsional stiffness `K` (N·m/rad).
    pub stiffness: f64,
    /// Damping `d` (N·m·s/rad).
    pub damping: f64,
}

impl Shaft {
    /// A shaft of stiffness `k` whose own two-mass mode (the cell and the
    /// powertrain inertias free) has damping ratio `zeta`: `d = 2ζ·√(K·J_red)`,
    /// `J_red = J1·J2/(J1 + J2)`.
    pub fn with_damping_ratio(k: f64, zeta: f64, j1: f64, j2: f64) -> Shaft {
        let j_red = j1 * j2 / (j1 + j2);
        Shaft {
            stiffness: k,
            damping: 2.0 * zeta * (k * j_red).sqrt(),
        }
    }
}

/// The extended test cell: powertrain inertia, shaft, cell hub, dc machine
/// and its current loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExtendedSpec {
    /// The physical powertrain inertia on the shaft before `C_cell` (kg·m²).
    /// **Not** the emulated vehicle's `M·r_w²` (133 kg·m² for Table I),
    /// which exists only in the controller.
    pub powertrain_inertia: f64,
    /// The cell's inertia besides the rotor (hub, flange, sensor): `I1cell`
    /// of Fig. 5 (kg·m²). With the rotor it makes the `J_cell` the
    /// controller is configured with.
    pub hub_inertia: f64,
    /// The machine.
    pub machine: DcMachine,
    /// The shaft.
    pub shaft: Shaft,
    /// The current loop.
    pub current: CurrentLoop,
}

/// Shaft damping ratio used by [`ExtendedSpec::table_ii`]: 2 % (a steel
/// shaft with a flexible coupling; driveline modes are quoted at 2-10 %,
/// the low end is the cautious choice for a stability map).
pub const SHAFT_DAMPING_RATIO: f64 = 0.02;

impl ExtendedSpec {
    /// The Table II cell (its `J_cell` = rotor 0.2 + the hub and flange,
    /// `R1cell = 1.2` as the rotor's `Rm`) with the machine of
    /// [`DcMachine::table_ii`], its current loop at 20 kHz with 1 kHz
    /// bandwidth, on a shaft of stiffness `stiffness` (N·m/rad, damping
    /// ratio [`SHAFT_DAMPING_RATIO`]) to a powertrain of inertia
    /// `powertrain_inertia` (kg·m²; 0.5 is the value the map is made for,
    /// see [`crate::MapConfig`]).
    pub fn table_ii(powertrain_inertia: f64, stiffness: f64) -> ExtendedSpec {
        let machine = DcMachine::table_ii();
        // Table II's J_cell less the machine's assumed rotor: 0.052 kg·m².
        let j_cell = bondcell_cellctl::paper::TABLE_II_INERTIA;
        let hub = j_cell - machine.rotor_inertia;
        ExtendedSpec {
            powertrain_inertia,
            hub_inertia: hub,
            machine,
            shaft: Shaft::with_damping_ratio(
                stiffness,
                SHAFT_DAMPING_RATIO,
                powertrain_inertia,
                j_cell,
            ),
            current: CurrentLoop::tuned(&machine, 1000.0, 20_000.0),
        }
    }

    /// Everything that turns on the cell's side of the shaft, `I1cell + J1`
    /// (kg·m²): what eq. 5 and eq. 6 call `J_cell`.
    pub fn cell_inertia(&self) -> f64 {
        self.hub_inertia + self.machine.rotor_inertia
    }

    /// The same spec on another shaft stiffness, keeping the damping ratio
    /// of the present shaft.
    pub fn with_stiffness(&self, stiffness: f64) -> ExtendedSpec {
        let (j1, j2) = (self.powertrain_inertia, self.cell_inertia());
        let j_red = j1 * j2 / (j1 + j2);
        let zeta = self.shaft.damping / (2.0 * (self.shaft.stiffness * j_red).sqrt());
        ExtendedSpec {
            shaft: Shaft::with_damping_ratio(stiffness, zeta, j1, j2),
            ..*self
        }
    }

    /// The two-mass resonance of the shaft with both inertias free,
    /// `ω_r = √(K·(J1 + J2)/(J1·J2))` (rad/s), DESIGN §3.
    pub fn resonance(&self) -> f64 {
        two_mass_resonance(
            self.shaft.stiffness,
            self.powertrain_inertia,
            self.cell_inertia(),
        )
    }
}

/// `ω_r = √(K·(J1 + J2)/(J1·J2))` (rad/s).
pub fn two_mass_resonance(k: f64, j1: f64, j2: f64) -> f64 {
    (k * (j1 + j2) / (j1 * j2)).sqrt()
}

/// What drives the cell's shaft in [`extended_cell`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CellDrive {
    /// The dc machine of Fig. 8(b): input `V_arm` (V) on `Se1`.
    DcMachine,
    /// An ideal torque source `machine` (input `T_cell`, N·m, loading the
    /// powertrain): the current loop folded in. The rotor `J1` and `Rm`
    /// stay on the shaft.
    TorqueSource,
}

/// Which graph [`extended_cell`] draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// Put the powertrain inertia `J_pwt` on the powertrain's 1-junction,
    /// before `C_cell` — the paper's fix (§VI). Without it the graph is
    /// Fig. 9 as drawn.
    pub powertrain_inertia: bool,
    /// Put the damper `R_sh` in parallel with `C_cell`.
    pub shaft_damping: bool,
    /// The machine.
    pub drive: CellDrive,
}

impl Layout {
    /// The model the analysis uses: Fig. 9 with the fix, damped shaft, dc
    /// machine.
    pub const FIXED: Layout = Layout {
        powertrain_inertia: true,
        shaft_damping: true,
        drive: CellDrive::DcMachine,
    };
    /// Fig. 9 as the paper draws it: no powertrain inertia, an undamped
    /// compliance, the dc machine.
    pub const FIG9: Layout = Layout {
        powertrain_inertia: false,
        shaft_damping: false,
        drive: CellDrive::DcMachine,
    };
}

/// Fig. 8(b): the dc machine on the cell's shaft, `Se1 → 1 i_s (Rs, Ls) →
/// GY1 → 1 cell (I1cell, J1, Rm)`, nothing else on the shaft (a free
/// rotor). `I1cell` is declared first and keeps the state; `J1` lands in
/// derivative causality, rigidly tied to it (the paper: "both inertias can
/// be added").
pub fn fig8b(spec: &ExtendedSpec) -> Result<BondGraph, GraphErrors> {
    let mut g = GraphBuilder::new();
    cell_side(&mut g, spec, CellDrive::DcMachine);
    g.build()
}

/// The extended cell of Fig. 9:
///
/// ```text
/// MSe PWT ─▶ 1 pt ─▶ 0 shaft ─▶ 1 cell ◀─ GY1 ◀─ 1 i_s ◀─ MSe Se1 (V_arm)
///            │        │          ├─▶ I1cell, J1, Rm      ├─▶ Rs, Ls
///            J_pwt    1 twist ─▶ C_cell, R_sh
/// ```
///
/// The 0-junction `shaft` carries the shaft torque (its bond `sh` to the
/// twist junction: `sh.e = K·θ + d·(ω_pt − ω_cell)`), the 1-junction
/// `twist` the twist rate `ω_pt − ω_cell`. Inputs: `T_pwt` (N·m, the
/// powertrain's torque) and `V_arm` (V, the converter's armature voltage
/// on `Se1`, an effort source whose value is an input: kind MSe) or, with
/// [`CellDrive::TorqueSource`], `T_cell` (N·m). Variables: `J_pwt.f` the
/// powertrain speed, `I1cell.f` the cell speed, `Ls.f` the armature
/// current, `sh.e` the shaft torque (`C_cell.e` without damper). Signs:
/// power flows from the powertrain into the cell; the machine torque
/// `GY1 → cell` is `K_T·i`, driving the shaft forward, so the cell torque
/// of eq. 5 (loading the powertrain) is `−K_T·i`.
pub fn extended_cell(spec: &ExtendedSpec, layout: Layout) -> Result<BondGraph, GraphErrors> {
    let mut g = GraphBuilder::new();
    g.parameter("K_shaft", spec.shaft.stiffness);
    g.signal("T_pwt", S::Input);
    g.element(K::MSe, "PWT", L::value("T_pwt"))
        .element(K::One, "pt", L::None);
    g.bond("PWT", "pt");
    if layout.powertrain_inertia {
        g.parameter("J_pt", spec.powertrain_inertia);
        g.element(K::I, "J_pwt", L::value("J_pt"));
        g.bond("pt", "J_pwt");
    }
    g.element(K::Zero, "shaft", L::None)
        .element(K::C, "C_cell", L::value("1/K_shaft"));
    g.bond("pt", "shaft");
    if layout.shaft_damping {
        g.parameter("d_shaft", spec.shaft.damping);
        g.element(K::One, "twist", L::None)
            .element(K::R, "R_sh", L::value("d_shaft"));
        g.named_bond("sh", "shaft", "twist")
            .bond("twist", "C_cell")
            .bond("twist", "R_sh");
    } else {
        g.bond("shaft", "C_cell");
    }
    cell_side(&mut g, spec, layout.drive);
    g.bond("shaft", "cell");
    g.build()
}

/// The cell's 1-junction `cell` with the hub `I1cell`, the rotor `J1`, its
/// loss `Rm` and the machine.
fn cell_side(g: &mut GraphBuilder, spec: &ExtendedSpec, drive: CellDrive) {
    let m = &spec.machine;
    g.parameter("J_hub", spec.hub_inertia)
        .parameter("J_rotor", m.rotor_inertia)
        .parameter("R_m", m.friction);
    g.element(K::One, "cell", L::None)
        .element(K::I, "I1cell", L::value("J_hub"))
        .element(K::I, "J1", L::value("J_rotor"))
        .element(K::R, "Rm", L::value("R_m"));
    match drive {
        CellDrive::DcMachine => {
            g.parameter("R_s", m.resistance)
                .parameter("L_s", m.inductance)
                .parameter("K_T", m.torque_constant);
            g.signal("V_arm", S::Input);
            g.element(K::MSe, "Se1", L::value("V_arm"))
                .element(K::One, "i_s", L::None)
                .element(K::R, "Rs", L::value("R_s"))
                .element(K::I, "Ls", L::value("L_s"))
                // e1 = K_T·f2 (back-emf), e2 = K_T·f1 (torque)
                .element(K::GY, "GY1", L::value("K_T"));
            g.bond("Se1", "i_s")
                .bond("i_s", "Rs")
                .bond("i_s", "Ls")
                .bond("i_s", "GY1")
                .bond("GY1", "cell");
        }
        CellDrive::TorqueSource => {
            g.signal("T_cell", S::Input);
            g.element(K::MSe, "machine", L::value("T_cell"));
            // Power into the source: its torque acts against the shaft.
            g.bond("cell", "machine");
        }
    }
    g.bond("cell", "I1cell")
        .bond("cell", "J1")
        .bond("cell", "Rm");
}
