//! The graphs of the test cell: the road of Fig. 3 seen from the wheel
//! shaft and the cell of Fig. 5, each driven by the powertrain torque
//! `T_pwt` (the two the control law is derived from), and the powertrain
//! of a vehicle file on a cell file.

use bondcell_graph::{
    BondGraph, ElementKind as K, GraphBuilder, GraphErrors, LawText as L, SignalText as S,
};
use bondcell_spec::{CellLoss, CellShaft, CellSpec, VehicleSpec};
use bondcell_vehicle::add_road;

/// The road of `vehicle` driven by a torque `T_pwt` at the wheel shaft:
/// `MSe PWT → 1 wheel →(shaft) TF tyre → body …`.
pub fn road_for_law(vehicle: &VehicleSpec) -> Result<BondGraph, GraphErrors> {
    let mut g = GraphBuilder::new();
    g.signal("T_pwt", S::Input);
    g.element(K::MSe, "PWT", L::value("T_pwt"))
        .element(K::One, "wheel", L::None);
    g.bond("PWT", "wheel");
    add_road(&mut g, vehicle, "wheel");
    bondcell_vehicle::add_rotating_inertias(&mut g, &wheels_only(vehicle));
    g.build()
}

/// The part of `vehicle` that turns with the wheels: the road law sees the
/// wheels' inertia, not the engine's (which is on the powertrain side).
fn wheels_only(vehicle: &VehicleSpec) -> VehicleSpec {
    let mut v = vehicle.clone();
    v.engine.inertia = 0.0;
    v
}

/// The cell machine's loss as the law of its R element at shaft speed
/// `f`: `R_cell·f` for Table II's viscous loss; for the other forms
/// `a·tanh(f/w0) + b·f + c·f·|f|`, the constant term fading at standstill
/// like the road's rolling resistance (a friction holds, it does not push).
fn add_cell_loss(g: &mut GraphBuilder, cell: &CellSpec, wheel_radius: f64, element: &str) {
    match cell.machine.loss {
        CellLoss::Viscous(r) => {
            g.parameter("R_cell", r);
            g.element(K::R, element, L::value("R_cell"));
        }
        ref other => {
            let (a, b, c) = other.shaft_coefficients(wheel_radius);
            g.parameter("T_loss_a", a)
                .parameter("T_loss_b", b)
                .parameter("T_loss_c", c)
                .parameter("w_loss0", LOSS_FADE_SPEED);
            g.element(
                K::R,
                element,
                L::effort("T_loss_a*tanh(f/w_loss0) + T_loss_b*f + T_loss_c*f*abs(f)"),
            );
        }
    }
}

/// Below this shaft speed (rad/s) a constant loss torque fades to zero.
pub const LOSS_FADE_SPEED: f64 = 0.1;

/// The cell of Fig. 5 driven by `T_pwt`, its torque `T_cell` acting against
/// the powertrain: `J_cell·ω̇ = T_pwt − T_loss(ω) − T_cell` (eq. 3).
pub fn cell_for_law(cell: &CellSpec, wheel_radius: f64) -> Result<BondGraph, GraphErrors> {
    let mut g = GraphBuilder::new();
    g.parameter("J_cell", cell.machine.inertia);
    g.signal("T_pwt", S::Input).signal("T_cell", S::Input);
    g.element(K::MSe, "PWT", L::value("T_pwt"))
        .element(K::One, "cell", L::None)
        .element(K::I, "I1cell", L::value("J_cell"));
    add_cell_loss(&mut g, cell, wheel_radius, "R1cell");
    g.element(K::MSe, "MSe5", L::value("T_cell"));
    g.bond("PWT", "cell")
        .bond("cell", "I1cell")
        .bond("cell", "R1cell")
        .bond("cell", "MSe5");
    g.build()
}

/// Declare the cell of Fig. 5 on the powertrain's 1-junction `wheel`: the
/// shaft `shaft` (its effort is the torque sensor's reading, e(PWT)), the
/// cell's 1-junction with the rotor `Jcell`, its losses `Rcell` and the
/// machine torque `machine` (input `T_cell_cmd`, acting against the
/// powertrain). The signal `v_vehicle` is the speed of the emulated vehicle,
/// r_w·ω.
pub fn add_cell(g: &mut GraphBuilder, cell: &CellSpec, wheel_radius: f64, wheel: &str) {
    g.parameter("J_cell", cell.machine.inertia)
        .parameter("r_w", wheel_radius);
    g.signal("T_cell_cmd", S::Input)
        .signal("w_cell", S::Flow("Jcell".into()))
        .signal("v_vehicle", S::Expr("r_w*w_cell".into()));
    g.element(K::One, "cell", L::None)
        .element(K::I, "Jcell", L::value("J_cell"));
    add_cell_loss(g, cell, wheel_radius, "Rcell");
    g.element(K::MSe, "machine", L::value("T_cell_cmd"))
        // The shaft angle, for the encoder: a C of zero stiffness integrates
        // the speed and exerts no torque.
        .element(K::C, "angle", L::effort("0*q"));
    match cell.shaft {
        None => {
            g.named_bond("shaft", wheel, "cell");
        }
        Some(shaft) => add_compliant_shaft(g, &shaft, wheel),
    }
    g.bond("cell", "Jcell")
        .bond("cell", "Rcell")
        .bond("cell", "machine")
        .bond("cell", "angle");
}

/// Fig. 9 with the paper's fix between the powertrain's 1-junction `wheel`
/// and the cell's: the inertia on the powertrain's side `Jpwt` on `wheel`,
/// a 0-junction `coupling` (the shaft torque) whose third bond goes to
/// the twist rate `twist` with the spring `Cshaft` (compliance `1/K`) and
/// the damper `Rshaft` in parallel; the bond `shaft` from `coupling` to
/// the cell carries the torque the sensor reads and the cell's speed.
fn add_compliant_shaft(g: &mut GraphBuilder, shaft: &CellShaft, wheel: &str) {
    g.parameter("J_pwt", shaft.powertrain_inertia)
        .parameter("C_shaft", 1.0 / shaft.stiffness)
        .parameter("R_shaft", shaft.damping);
    g.element(K::I, "Jpwt", L::value("J_pwt"))
        .element(K::Zero, "coupling", L::None)
        .element(K::One, "twist", L::None)
        .element(K::C, "Cshaft", L::value("C_shaft"))
        .element(K::R, "Rshaft", L::value("R_shaft"));
    g.bond(wheel, "Jpwt")
        .bond(wheel, "coupling")
        .bond("coupling", "twist")
        .bond("twist", "Cshaft")
        .bond("twist", "Rshaft");
    g.named_bond("shaft", "coupling", "cell");
}

/// The powertrain of `vehicle` on the test cell `cell`. The wheels are not
/// on the cell (it stands in for them and the road); the engine's inertia
/// and clutch are.
pub fn powertrain_on_cell(
    vehicle: &VehicleSpec,
    cell: &CellSpec,
) -> Result<BondGraph, GraphErrors> {
    let mut g = GraphBuilder::new();
    bondcell_vehicle::add_powertrain(&mut g, vehicle);
    add_cell(&mut g, cell, vehicle.body.wheel_radius, "wheel");
    let mut engine_only = vehicle.clone();
    engine_only.body.wheel_inertia = 0.0;
    bondcell_vehicle::add_rotating_inertias(&mut g, &engine_only);
    g.build()
}
