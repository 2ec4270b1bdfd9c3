//! The power-split and the series powertrain as bond graphs.
//!
//! **Power split** (the Toyota hybrid transaxle):
//!
//! ```text
//!  MSe ICE ─⇀ 1 engine ─⇀ [planetary: carrier] ── [sun] ─⇀ 1 mg1_shaft ↼─ MSe MG1
//!               └⇀ I flywheel                       [ring] ─⇀ 1 ring ↼─ MSe EM (MG2, via its reduction)
//!                                                               └⇀ TF final_drive ─⇀ 1 wheel ─⇀ road
//!  MSf inverter ─⇀ 1 bus ─⇀ C battery, R rint
//! ```
//!
//! **Series**: the engine and the generator on one shaft (`engine`), the
//! traction motor alone on the wheels through its reduction.
//!
//! Inputs (set by the energy management): `T_ice_cmd` (N·m), `engine_on`
//! (0 or 1), `w_engine_target` (rad/s), the power split's `T_ring_cmd`
//! (the ring torque the driver asks for) or the series car's `T_em_cmd`,
//! `T_brake_cmd`, `grade`.
//!
//! The machine controllers are the fast inner loops of real inverters
//! (kHz), so they sit in the plant as laws rather than in the 10 Hz ECU:
//! - the generator holds the engine's speed: feed-forward of the torque
//!   that balances the engine's (`−T_e/(1+ρ)` on the sun; `−T_e` on a
//!   genset), plus a proportional governor on the error from its speed
//!   reference, which the inverter ramps to the ECU's target at
//!   `max_engine_acceleration` (`w_reference`) rather than taking the
//!   10 Hz staircase;
//! - MG2 fills the ring torque: the ring gets `−ρ·T_MG1` from the set, so
//!   MG2 gives `T_ring_cmd + ρ·T_MG1` (over its reduction).
//!
//! Every machine is held to its torque and power limits; the battery
//! supplies what the inverters draw, with each machine's efficiency each
//! way (`P_chg`).

use bondcell_graph::{ElementKind as K, GraphBuilder, LawText as L, SignalText as S};
use bondcell_spec::{Architecture, Motor, MotorEfficiency, VehicleSpec};

use crate::graph::{fuel_rate, full_load_curve};
use crate::planetary::add_planetary;

/// Below this speed (rad/s) an unfired engine's friction fades: it holds
/// the crank at rest without driving it backwards (as the brakes do).
pub const ENGINE_STOP_SPEED: f64 = 2.0;

/// Time constant (s) of the generator's speed reference near its target
/// (see `add_generator`): a tenth of the 10 Hz ECU's period, so that the
/// reference arrives well before the next target.
pub const REFERENCE_LAG: f64 = 0.01;

/// The commands of a power-split or series car, in the order the plant
/// lists them.
fn declare_inputs(g: &mut GraphBuilder, v: &VehicleSpec) {
    g.signal("T_ice_cmd", S::Input)
        .signal("engine_on", S::Input)
        .signal("w_engine_target", S::Input);
    if v.architecture == Architecture::PowerSplit {
        g.signal("T_ring_cmd", S::Input);
    } else {
        g.signal("T_em_cmd", S::Input);
    }
    g.signal("T_brake_cmd", S::Input);
}

/// Declare the powertrain of a power-split or series `v` up to the
/// 1-junction `wheel` (with the brakes), and its battery.
pub fn add_hybrid_powertrain(g: &mut GraphBuilder, v: &VehicleSpec) {
    declare_inputs(g, v);
    add_engine(g, v);
    let (Some(generator), Some(motor)) = (&v.generator, &v.motor) else {
        return;
    };
    let rho = v.planetary.map(|p| p.ratio());
    let drive_shaft = match &v.planetary {
        Some(set) => {
            // The engine turns the carrier; the sun and ring shafts are
            // the set's.
            add_planetary(g, set, "engine", "mg1_shaft", "ring");
            g.parameter("rho", set.ratio());
            "ring"
        }
        None => {
            g.element(K::One, "motor_shaft", L::None);
            "motor_shaft"
        }
    };
    declare_governor(g, v);
    let engine_acceleration = v
        .control
        .energy
        .map_or(f64::INFINITY, |e| e.max_engine_acceleration);
    add_generator(g, generator, rho, engine_acceleration);
    add_traction_motor(g, motor, drive_shaft, rho.is_some());
    g.parameter("fd", v.overall_ratio(1));
    g.element(K::TF, "final_drive", L::value("1/fd"))
        .element(K::One, "wheel", L::None);
    g.bond(drive_shaft, "final_drive")
        .named_bond("axle", "final_drive", "wheel");
    crate::graph::add_brakes(g, v);
    g.parameter("P_acc", v.accessory_power);
    // The battery's terminals supply both inverters and the accessories.
    g.signal("P_chg", S::Expr("-(P_elec_MG1 + P_elec_EM) - P_acc".into()));
    crate::graph::add_battery(g, v);
}

/// The engine: fired while `engine_on` and at least at idle speed, its
/// command within its full-load curve (reached at once, or built up over
/// `engine.torque_build_up`); otherwise unfired, its friction holding the
/// crank (and burning nothing).
fn add_engine(g: &mut GraphBuilder, v: &VehicleSpec) {
    let e = &v.engine;
    g.parameter("w_idle", e.idle_speed)
        .parameter("w_max", e.max_speed)
        .parameter("T_friction", e.motoring_torque)
        .parameter("w_stop", ENGINE_STOP_SPEED);
    g.signal("w_e", S::Flow("ICE".into()));
    let curve = full_load_curve(g, v);
    g.signal(
        "fired",
        S::Expr("if(engine_on > 0.5 && w_e >= w_idle && w_e <= w_max, 1, 0)".into()),
    );
    let law = if e.torque_build_up > 0.0 {
        // A mean-value engine: fired, the indicated torque (brake torque
        // plus friction) builds up to the command as the intake manifold
        // fills, a first-order lag from nothing; unfired, there is none.
        // Firing is thus continuous (the crank's friction, then a torque
        // that grows); a fuel cut stops combustion at once.
        g.parameter("tau_build", e.torque_build_up);
        g.signal(
            "T_indicated",
            S::integral(
                &format!(
                    "(if(fired > 0.5, min(max(T_ice_cmd, 0), {curve}) + T_friction, 0) - T_indicated)/tau_build"
                ),
                "0",
            ),
        );
        format!(
            "if(fired > 0.5, min(T_indicated, {curve} + T_friction), 0) - T_friction*tanh(w_e/w_stop)"
        )
    } else {
        format!("if(fired > 0.5, min(max(T_ice_cmd, 0), {curve}), -T_friction*tanh(w_e/w_stop))")
    };
    g.element(K::MSe, "ICE", L::value(law));
    if v.planetary.is_none() {
        // On a power split the carrier's junction is the set's.
        g.element(K::One, "engine", L::None);
    }
    g.bond("ICE", "engine");
    if let Some(f) = &e.fuel {
        let rate = fuel_rate(g, f);
        g.signal("fuel_rate", S::Expr(format!("fired*{rate}")));
    }
}

/// A machine's torque command `cmd` held within its torque limits and,
/// above base speed, its power limit (`prefix` names its parameters; `w`
/// is its speed signal).
fn limited(g: &mut GraphBuilder, m: &Motor, prefix: &str, w: &str, cmd: &str) -> String {
    g.parameter(&format!("T_{prefix}_mot"), m.max_motoring)
        .parameter(&format!("T_{prefix}_gen"), m.max_generating);
    if m.max_power.is_finite() {
        g.parameter(&format!("P_{prefix}_max"), m.max_power);
        format!(
            "sat({cmd}, -min(T_{prefix}_gen, P_{prefix}_max/max(abs({w}), 1e-3)), min(T_{prefix}_mot, P_{prefix}_max/max(abs({w}), 1e-3)))"
        )
    } else {
        format!("sat({cmd}, -T_{prefix}_gen, T_{prefix}_mot)")
    }
}

/// The electrical power a machine `name` draws at the terminals for its
/// shaft power `P_name` (a signal `P_elec_name`).
fn electrical_power(g: &mut GraphBuilder, m: &Motor, name: &str, w: &str) {
    let t = format!("T_{name}");
    let eta = match &m.efficiency {
        MotorEfficiency::Constant(eta) => {
            g.parameter(&format!("eta_{name}"), *eta);
            format!("eta_{name}")
        }
        MotorEfficiency::Map {
            speed,
            torque,
            efficiency,
        } => {
            let table = format!("eta_map_{name}");
            g.table2(
                &table,
                speed.clone(),
                torque.clone(),
                crate::graph::by_second_argument(efficiency),
            );
            format!("{table}(abs({w}), {t})")
        }
    };
    g.signal(&format!("P_{name}"), S::Expr(format!("{t}*{w}")));
    g.signal(
        &format!("P_elec_{name}"),
        S::Expr(format!("if(P_{name} > 0, P_{name}/{eta}, P_{name}*{eta})")),
    );
}

/// The generator (MG1): governs the engine's speed to `w_engine_target`.
/// On a planetary sun (`rho` given) it balances the engine's torque with
/// `−T_e/(1+ρ)`; on a genset shaft with `−T_e`.
fn add_generator(g: &mut GraphBuilder, m: &Motor, rho: Option<f64>, engine_acceleration: f64) {
    let shaft = if rho.is_some() { "mg1_shaft" } else { "engine" };
    g.signal("T_e_actual", S::Effort("ICE".into()))
        .signal("w_MG1", S::Flow("MG1".into()));
    let ff = if rho.is_some() {
        "-T_e_actual/(1 + rho)"
    } else {
        "-T_e_actual"
    };
    // The inverter ramps its speed reference to the ECU's target at the
    // engine's largest acceleration, at its own (kHz) rate: the 10 Hz
    // target is a staircase, and each of its steps would saturate MG1
    // and, with MG2 at a limit, jerk the wheels. The reference closes the
    // last `a/k` of its way as a first-order lag of `REFERENCE_LAG`.
    let reference = if engine_acceleration.is_finite() {
        g.parameter("a_ref", engine_acceleration)
            .parameter("k_ref", 1.0 / REFERENCE_LAG);
        g.signal(
            "w_reference",
            S::integral(
                "sat(k_ref*(w_engine_target - w_reference), -a_ref, a_ref)",
                "0",
            ),
        );
        "w_reference"
    } else {
        "w_engine_target"
    };
    // On the sun the speed error acts on the carrier through 1 + ρ.
    let cmd = format!("{ff} + k_speed*({reference} - w_e)");
    let law = limited(g, m, "MG1", "w_MG1", &cmd);
    g.element(K::MSe, "MG1", L::value(law));
    g.bond("MG1", shaft);
    g.signal("T_MG1", S::Effort("MG1".into()));
    electrical_power(g, m, "MG1", "w_MG1");
}

/// The traction motor (MG2, `EM`) on `shaft` through its reduction: on a
/// power split it fills the ring torque; on a series car it takes its
/// command.
fn add_traction_motor(g: &mut GraphBuilder, m: &Motor, shaft: &str, fills_ring: bool) {
    g.parameter("reduction", m.reduction);
    g.signal("w_EM", S::Flow("EM".into()));
    let cmd = if fills_ring {
        "(T_ring_cmd + rho*T_MG1)/reduction"
    } else {
        "T_em_cmd"
    };
    let law = limited(g, m, "EM", "w_EM", cmd);
    g.element(K::MSe, "EM", L::value(law))
        .element(K::One, "mg2_shaft", L::None)
        .element(K::TF, "mg2_reduction", L::value("1/reduction"));
    g.bond("EM", "mg2_shaft")
        .bond("mg2_shaft", "mg2_reduction")
        .bond("mg2_reduction", shaft);
    g.signal("T_EM", S::Effort("EM".into()));
    electrical_power(g, m, "EM", "w_EM");
}

/// The rotating inertias of a power-split or series car: the wheels', the
/// engine's (its state), the generator's and the motor's rotors.
/// Declared after what loads the wheel shaft, so that the car's (or the
/// cell's) inertia keeps its state; the rotors tied to it by gears merge
/// with it (derivative causality).
pub fn add_hybrid_inertias(g: &mut GraphBuilder, v: &VehicleSpec) {
    if v.body.wheel_inertia > 0.0 {
        g.parameter("J_wheels", v.body.wheel_inertia);
        g.element(K::I, "wheels", L::value("J_wheels"));
        g.bond("wheel", "wheels");
    }
    g.parameter("J_engine", v.engine.inertia);
    g.element(K::I, "flywheel", L::value("J_engine"));
    g.bond("engine", "flywheel");
    let generator_shaft = if v.planetary.is_some() {
        "mg1_shaft"
    } else {
        "engine"
    };
    if let Some(m) = v.generator.as_ref().filter(|m| m.inertia > 0.0) {
        g.parameter("J_MG1", m.inertia);
        g.element(K::I, "mg1_rotor", L::value("J_MG1"));
        g.bond(generator_shaft, "mg1_rotor");
    }
    if let Some(m) = v.motor.as_ref().filter(|m| m.inertia > 0.0) {
        g.parameter("J_EM", m.inertia);
        g.element(K::I, "mg2_rotor", L::value("J_EM"));
        g.bond("mg2_shaft", "mg2_rotor");
    }
}

/// The governor's gain, declared as `k_speed` (N·m per rad/s).
fn declare_governor(g: &mut GraphBuilder, v: &VehicleSpec) {
    let gain = v.control.energy.map_or(0.0, |e| e.speed_gain);
    g.parameter("k_speed", gain);
}
