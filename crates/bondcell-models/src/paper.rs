//! The graphs of Filippa, Mi, Shen and Stevenson, "Modeling of a Hybrid
//! Electric Vehicle Powertrain Test Cell Using Bond Graphs", IEEE Trans.
//! Veh. Technol. 54(3), 2005.

use bondcell_graph::{BondGraph, ElementKind as K, GraphBuilder, LawText as L, SignalText};
use bondcell_spec::{paper_cell, paper_hev, CellLoss, RoadLoad};

use crate::finish;

/// Table I's car as the paper's graphs use it, read from
/// `vehicles/paper_hev.toml` (the one place it is written).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TableI {
    /// Vehicle mass `M` (kg).
    pub mass: f64,
    /// Wheel radius `r_w` (m).
    pub wheel_radius: f64,
    /// Rolling resistance coefficient `k`.
    pub rolling: f64,
    /// Gravity `g` (m/s²).
    pub gravity: f64,
    /// Air density `ρ` (kg/m³).
    pub air_density: f64,
    /// Drag area `Cw·A` (m²).
    pub drag_area: f64,
    /// Final drive ratio.
    pub final_drive: f64,
    /// Gear ratios of MTF1, first gear first.
    pub gear_ratios: [f64; 5],
}

/// Table I, from the embedded `vehicles/paper_hev.toml`.
pub fn table_i() -> TableI {
    let v = paper_hev();
    let RoadLoad::Physical {
        rolling_coefficient,
        drag_area,
        air_density,
    } = v.road_load
    else {
        panic!("vehicles/paper_hev.toml gives Table I's road in its physical form");
    };
    let gear_ratios = match v.transmission.gear_ratios[..] {
        [a, b, c, d, e] => [a, b, c, d, e],
        ref other => panic!("vehicles/paper_hev.toml has Table I's five gears, not {other:?}"),
    };
    TableI {
        mass: v.body.test_mass,
        wheel_radius: v.body.wheel_radius,
        rolling: rolling_coefficient,
        gravity: v.body.gravity,
        air_density,
        drag_area,
        final_drive: v.transmission.final_drive,
        gear_ratios,
    }
}

impl TableI {
    /// The car's inertia at the wheel shaft, `M·r_w²` (kg·m²).
    pub fn wheel_shaft_inertia(&self) -> f64 {
        self.mass * self.wheel_radius * self.wheel_radius
    }
}

/// Table II's cell, read from `cells/paper_cell.toml`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TableII {
    /// Cell inertia `J_cell` (I1cell, kg·m²).
    pub inertia: f64,
    /// Cell loss `R1cell` (N·m·s/rad), the viscous reading of Table II.
    pub loss: f64,
}

/// Table II, from the embedded `cells/paper_cell.toml`.
pub fn table_ii() -> TableII {
    let c = paper_cell();
    let CellLoss::Viscous(loss) = c.machine.loss else {
        panic!("cells/paper_cell.toml reads Table II's R1cell as a viscous loss");
    };
    TableII {
        inertia: c.machine.inertia,
        loss,
    }
}

/// A function that builds one of the models.
pub type Builder = fn() -> BondGraph;

/// Names and builders of the paper's graphs, for listings.
pub const PAPER: [(&str, Builder); 6] = [
    ("fig1", fig1),
    ("fig3_road", fig3_road),
    ("fig5_cell", fig5_cell),
    ("fig8b_dc_machine", fig8b_dc_machine),
    ("fig9_extended_cell", fig9_extended_cell),
    ("fig9_fixed", fig9_fixed),
];

/// Fig. 1: two masses M1, M2 joined by spring K1 and damper D1, M2 tied to
/// the wall by K2 and D2, a force F on M1. Four states.
pub fn fig1() -> BondGraph {
    let mut b = GraphBuilder::new();
    // The values of models/fig1.bg (the paper gives none).
    b.parameter("F0", 1.0)
        .parameter("m1", 1.0)
        .parameter("m2", 2.0)
        .parameter("c1", 0.01)
        .parameter("c2", 0.02)
        .parameter("d1", 0.5)
        .parameter("d2", 0.8);
    b.element(K::Se, "F", L::value("F0"))
        .element(K::One, "v1", L::None)
        .element(K::I, "M1", L::value("m1"))
        .element(K::Zero, "dv", L::None)
        .element(K::One, "s1", L::None)
        .element(K::R, "D1", L::value("d1"))
        .element(K::C, "K1", L::value("c1"))
        .element(K::One, "v2", L::None)
        .element(K::I, "M2", L::value("m2"))
        .element(K::R, "D2", L::value("d2"))
        .element(K::C, "K2", L::value("c2"));
    b.bond("F", "v1")
        .bond("v1", "M1")
        .bond("v1", "dv")
        .bond("dv", "s1")
        .bond("s1", "D1")
        .bond("s1", "K1");
    b.bond("dv", "v2")
        .bond("v2", "M2")
        .bond("v2", "D2")
        .bond("v2", "K2");
    finish(&b, "fig1")
}

/// Fig. 3 with Table I: ICE (MSe1), EM (MSe2) on the engine shaft, the
/// gearbox and final drive MTF1 (modulus 1/(gear·final drive), gear ratio
/// an input), brakes (MSe3) at the wheels, the wheel TF2 = r_w, and the
/// vehicle: mass I1, rolling resistance R1, aerodynamic drag R2, slope Se2.
///
/// R1 is written `k·M·g·sign(f)`: the constant effort of Table I while the
/// car moves forward, and a friction (never a push) when it does not.
pub fn fig3_road() -> BondGraph {
    let mut b = GraphBuilder::new();
    let t = table_i();
    b.parameter("M", t.mass)
        .parameter("r_w", t.wheel_radius)
        .parameter("k", t.rolling)
        .parameter("g", t.gravity)
        .parameter("rho", t.air_density)
        .parameter("CwA", t.drag_area)
        .parameter("alpha", 0.0)
        .parameter("fd", t.final_drive);
    b.signal("T_ice", SignalText::Input)
        .signal("T_em", SignalText::Input)
        .signal("T_brake", SignalText::Input)
        .signal("gear_ratio", SignalText::Input);
    b.element(K::MSe, "MSe1", L::value("T_ice"))
        .element(K::MSe, "MSe2", L::value("T_em"))
        .element(K::One, "engine", L::None)
        .element(K::MTF, "MTF1", L::value("1/(gear_ratio*fd)"))
        .element(K::One, "wheel", L::None)
        .element(K::MSe, "MSe3", L::value("T_brake"))
        .element(K::TF, "TF2", L::value("r_w"))
        .element(K::One, "body", L::None)
        .element(K::I, "I1", L::value("M"))
        .element(K::R, "R1", L::effort("k*M*g*sign(f)"))
        .element(K::R, "R2", L::effort("0.5*rho*CwA*f*abs(f)"))
        .element(K::Se, "Se2", L::value("M*g*sin(alpha)"));
    b.bond("MSe1", "engine")
        .bond("MSe2", "engine")
        .bond("engine", "MTF1")
        .bond("MTF1", "wheel");
    b.bond("wheel", "MSe3")
        .bond("wheel", "TF2")
        .bond("TF2", "body");
    b.bond("body", "I1")
        .bond("body", "R1")
        .bond("body", "R2")
        .bond("body", "Se2");
    finish(&b, "fig3_road")
}

/// Fig. 5 with Table II: the powertrain as a modulated torque on the cell
/// shaft, the cell inertia I1cell (`J_cell`), its losses R1cell (both from
/// `cells/paper_cell.toml`) and the cell torque MSe5 against the powertrain:
/// `J_cell·ω̇ = e(PWT) − e(R1cell) − Se2cell`, eq. (3).
pub fn fig5_cell() -> BondGraph {
    let mut b = GraphBuilder::new();
    let cell = table_ii();
    b.parameter("J_cell", cell.inertia)
        .parameter("R_cell", cell.loss);
    b.signal("T_pwt", SignalText::Input)
        .signal("T_cell", SignalText::Input);
    b.element(K::MSe, "PWT", L::value("T_pwt"))
        .element(K::One, "shaft", L::None)
        .element(K::I, "I1cell", L::value("J_cell"))
        .element(K::R, "R1cell", L::value("R_cell"))
        .element(K::MSe, "MSe5", L::value("T_cell"));
    b.bond("PWT", "shaft")
        .bond("shaft", "I1cell")
        .bond("shaft", "R1cell")
        .bond("shaft", "MSe5");
    finish(&b, "fig5_cell")
}

/// Fig. 8(b) on the cell of Fig. 5: the DC machine as voltage Se1, winding
/// Rs and Ls, gyrator K_T, rotor inertia J1 and losses Rm, on the same shaft
/// as the cell inertia. J1 is in derivative causality and merges with
/// I1cell. Rs and K_T from Table III; Ls, J1 and Rm are assumed values.
pub fn fig8b_dc_machine() -> BondGraph {
    let mut b = GraphBuilder::new();
    let cell = table_ii();
    b.parameter("J_cell", cell.inertia)
        .parameter("R_cell", cell.loss)
        .parameter("Rs_v", 0.5)
        .parameter("Ls_v", 0.01)
        .parameter("K_T", 0.56)
        .parameter("J1_v", 0.06)
        .parameter("Rm_v", 1.6 / 188.5)
        .parameter("V0", 125.0);
    b.signal("T_pwt", SignalText::Input);
    b.element(K::MSe, "PWT", L::value("T_pwt"))
        .element(K::One, "shaft", L::None)
        .element(K::I, "I1cell", L::value("J_cell"))
        .element(K::R, "R1cell", L::value("R_cell"))
        .element(K::Se, "Se1", L::value("V0"))
        .element(K::One, "armature", L::None)
        .element(K::R, "Rs", L::value("Rs_v"))
        .element(K::I, "Ls", L::value("Ls_v"))
        .element(K::GY, "GY1", L::value("K_T"))
        .element(K::I, "J1", L::value("J1_v"))
        .element(K::R, "Rm", L::value("Rm_v"));
    b.bond("PWT", "shaft")
        .bond("shaft", "I1cell")
        .bond("shaft", "R1cell");
    b.bond("Se1", "armature")
        .bond("armature", "Rs")
        .bond("armature", "Ls")
        .bond("armature", "GY1");
    // As the paper has it, the power of Se1 goes through GY1 to the shaft:
    // the back-EMF K_T·ω opposes the supply, the torque K_T·i drives the
    // shaft (as models/fig8b_dc_machine.bg).
    b.bond("GY1", "shaft")
        .bond("shaft", "J1")
        .bond("shaft", "Rm");
    finish(&b, "fig8b_dc_machine")
}

fn fig9(with_powertrain_inertia: bool) -> BondGraph {
    let mut b = GraphBuilder::new();
    // The car's inertia seen at the wheel shaft, M·r_w² (133 kg·m²).
    b.parameter("J_pt", table_i().wheel_shaft_inertia())
        .parameter("C_shaft", 1.0 / 5000.0)
        .parameter("Rs_v", 0.5)
        .parameter("Ls_v", 0.01)
        .parameter("K_T", 0.56)
        .parameter("J_cell", table_ii().inertia)
        .parameter("J1_v", 0.06)
        .parameter("Rm_v", 1.6 / 188.5)
        .parameter("V0", 125.0);
    b.signal("T_pwt", SignalText::Input);
    b.element(K::MSe, "PWT", L::value("T_pwt"))
        .element(K::One, "powertrain", L::None);
    if with_powertrain_inertia {
        b.element(K::I, "I_pt", L::value("J_pt"));
    }
    b.element(K::Zero, "twist", L::None)
        .element(K::C, "C_cell", L::value("C_shaft"))
        .element(K::One, "cell", L::None)
        .element(K::I, "I1cell", L::value("J_cell"))
        .element(K::I, "J1", L::value("J1_v"))
        .element(K::R, "Rm", L::value("Rm_v"))
        .element(K::GY, "GY1", L::value("K_T"))
        .element(K::One, "armature", L::None)
        .element(K::R, "Rs", L::value("Rs_v"))
        .element(K::I, "Ls", L::value("Ls_v"))
        .element(K::Se, "Se1", L::value("V0"));
    b.bond("PWT", "powertrain")
        .bond("powertrain", "twist")
        .bond("twist", "C_cell")
        .bond("twist", "cell");
    if with_powertrain_inertia {
        b.bond("powertrain", "I_pt");
    }
    // Power from Se1 through GY1 into the cell shaft, as in Fig. 8(b).
    b.bond("GY1", "cell")
        .bond("cell", "I1cell")
        .bond("cell", "J1")
        .bond("cell", "Rm");
    b.bond("Se1", "armature")
        .bond("armature", "Rs")
        .bond("armature", "Ls")
        .bond("armature", "GY1");
    finish(
        &b,
        if with_powertrain_inertia {
            "fig9_fixed"
        } else {
            "fig9_extended_cell"
        },
    )
}

/// Fig. 9: the powertrain torque on one side of a shaft compliance C_cell,
/// the cell with the DC machine of Fig. 8(b) on the other. As in the paper,
/// J1 and C_cell are in derivative causality: J1 moves with the cell
/// inertia (they merge), and C_cell's effort is imposed by the powertrain
/// torque, so its flow cannot be computed: not simulable as drawn.
pub fn fig9_extended_cell() -> BondGraph {
    fig9(false)
}

/// Fig. 9 with the paper's fix: the powertrain inertia (M·r_w² ≈ 133
/// kg·m²) placed before C_cell gives it integral causality.
pub fn fig9_fixed() -> BondGraph {
    fig9(true)
}
