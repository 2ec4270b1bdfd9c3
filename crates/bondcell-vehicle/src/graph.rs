//! The powertrain on the road as a bond graph, built from a
//! [`VehicleSpec`]: Fig. 3 of the paper with Table I's laws for the
//! paper's car, and the parts a powertrain engineer adds (engine inertia,
//! a launch clutch, gearbox losses, wheel inertia, accessories, fuel).
//!
//! ```text
//!  MSe ICE ─⇀ 1 engine ─⇀ [0 clutch ─⇀ 1 input] ─⇀ MTF gearbox ─⇀ 1 wheel ─⇀ TF tyre ─⇀ 1 body ─⇀ I car
//!  MSe EM  ─⇀┘  ├⇀ I flywheel    └⇀ R slip      └⇀ R gear_loss   ├⇀ MSe brakes      ├⇀ R rolling, R aero
//!               └⇀ R accessories                                 └⇀ I wheels         └⇀ MSe slope
//!  MSf inverter ─⇀ 1 bus ─⇀ C battery, R rint
//! ```
//!
//! Inputs (set by the controller): `T_ice_cmd`, `T_em_cmd` (hybrids),
//! `T_brake_cmd` (N·m), `gear_ratio`, `gear_efficiency` (with gearbox
//! losses), `grade` (rise/run). The plant enforces the physical limits itself: the ICE
//! follows its full-load curve between idle and maximum speed, the EM its
//! torque and power limits, the brakes their largest torque, always
//! against the wheel's motion.
//!
//! Without a launch device (Table I) the engine turns rigidly with the
//! wheels through the gearbox; an engine inertia then merges with the
//! car's (derivative causality through the held gear ratio, so the
//! effective mass differs per gear). With a launch clutch the engine has
//! a speed of its own and idles while the car stands.

use bondcell_graph::{
    BondGraph, ElementKind as K, GraphBuilder, GraphErrors, LawText as L, SignalText as S,
};
use bondcell_spec::{
    Architecture, Fuel, FuelModel, Grade, LaunchDevice, MotorEfficiency, TorqueCurve, VehicleSpec,
};

/// The launch clutch's slip speed (rad/s) at which a clutch at capacity
/// transmits 76 % of it (`tanh(1)`): a locked clutch that slips by a few
/// rad/s under load. A sharper law makes the engine's speed mode stiff
/// (slope `capacity/slip` against the engine inertia) without changing
/// what a drive cycle shows; the slip's loss is metered.
pub const CLUTCH_SLIP_SPEED: f64 = 5.0;

/// Proportional gain of the idle governor (N·m per rad/s).
pub const IDLE_GOVERNOR_GAIN: f64 = 20.0;

/// The powertrain and the road of `v`: Fig. 3.
pub fn powertrain(v: &VehicleSpec) -> Result<BondGraph, GraphErrors> {
    let mut g = GraphBuilder::new();
    add_powertrain(&mut g, v);
    add_road(&mut g, v, "wheel");
    add_rotating_inertias(&mut g, v);
    g.build()
}

/// Whether the car has a launch device between engine and gearbox.
pub fn has_launch_device(v: &VehicleSpec) -> bool {
    v.launch != LaunchDevice::Rigid
}

/// Declare the powertrain of `v` up to its wheel shaft: the engine (and
/// motor) shaft, the launch clutch, the gearbox with its loss, the
/// 1-junction `wheel` with the brakes, and the battery behind the motor.
/// What loads the wheel shaft (the road, a test cell) bonds to `wheel`;
/// [`add_rotating_inertias`] comes after it, so that the car's (or the
/// cell's) inertia keeps its state.
pub fn add_powertrain(g: &mut GraphBuilder, v: &VehicleSpec) {
    if matches!(
        v.architecture,
        Architecture::PowerSplit | Architecture::Series
    ) {
        crate::hybrid::add_hybrid_powertrain(g, v);
        return;
    }
    declare_inputs(g, v);
    add_engine(g, v);
    let input = match &v.launch {
        LaunchDevice::Rigid => "engine",
        LaunchDevice::Clutch => add_clutch(g, v),
        LaunchDevice::TorqueConverter {
            speed_ratio,
            capacity,
            torque_ratio,
        } => add_converter(g, speed_ratio, capacity, torque_ratio),
    };
    if let (Some(m), Some(_)) = (&v.motor, &v.battery) {
        add_motor(g, m, input);
    }
    add_gearbox(g, v, input);
    add_brakes(g, v);
    if v.battery.is_some() {
        add_battery(g, v);
    }
}

/// The controller's commands, in the order the plant lists them.
fn declare_inputs(g: &mut GraphBuilder, v: &VehicleSpec) {
    g.signal("T_ice_cmd", S::Input);
    if v.motor.is_some() && v.battery.is_some() {
        g.signal("T_em_cmd", S::Input);
    }
    g.signal("T_brake_cmd", S::Input)
        .signal("gear_ratio", S::Input);
    if has_gear_losses(v) {
        g.signal("gear_efficiency", S::Input);
    }
}

/// Whether any gear loses torque.
fn has_gear_losses(v: &VehicleSpec) -> bool {
    v.transmission.efficiency.iter().any(|&e| e < 1.0)
}

/// The engine's full-load torque at `w_e` as an expression (its
/// parameters or table declared).
pub(crate) fn full_load_curve(g: &mut GraphBuilder, v: &VehicleSpec) -> String {
    match &v.engine.full_load {
        TorqueCurve::Parabola {
            peak_torque,
            peak_speed,
            curvature,
        } => {
            g.parameter("T_ice_max", *peak_torque)
                .parameter("k_curve", *curvature)
                .parameter("w_peak", *peak_speed);
            "max(T_ice_max*(1 - k_curve*(w_e - w_peak)^2), 0)".to_string()
        }
        TorqueCurve::Table { speed, torque } => {
            g.table("full_load", speed.clone(), torque.clone());
            "full_load(w_e)".to_string()
        }
    }
}

fn add_engine(g: &mut GraphBuilder, v: &VehicleSpec) {
    let e = &v.engine;
    g.parameter("w_idle", e.idle_speed)
        .parameter("w_max", e.max_speed);
    g.signal("w_e", S::Flow("ICE".into()));
    let curve = full_load_curve(g, v);
    let law = if has_launch_device(v) {
        // The engine idles on its own: a governor holds idle speed
        // against the accessories, and the driver's command adds to it.
        g.parameter("k_gov", IDLE_GOVERNOR_GAIN)
            .parameter("T_motoring", e.motoring_torque);
        g.signal(
            "T_ice_demand",
            S::Expr("max(T_ice_cmd, k_gov*(w_idle - w_e) + T_acc)".into()),
        );
        format!("if(w_e <= w_max, min(max(T_ice_demand, -T_motoring), {curve}), -T_motoring)")
    } else {
        // Table I: no torque outside idle…maximum speed (electric launch).
        format!("if(w_e >= w_idle && w_e <= w_max, min(max(T_ice_cmd, 0), {curve}), 0)")
    };
    g.element(K::MSe, "ICE", L::value(law))
        .element(K::One, "engine", L::None);
    g.bond("ICE", "engine");
    if let Some(f) = &e.fuel {
        let rate = fuel_rate(g, f);
        g.signal("fuel_rate", S::Expr(rate));
    }
    add_accessories(g, v);
}

/// A map written one row per speed (as the data files hold it) in the
/// graph's order, one row per breakpoint of the second argument (torque):
/// `z[j][i]` over `x[i]`, `y[j]`.
pub(crate) fn by_second_argument(rows: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let columns = rows.first().map_or(0, Vec::len);
    (0..columns)
        .map(|j| {
            rows.iter()
                .map(|r| r.get(j).copied().unwrap_or(f64::NAN))
                .collect()
        })
        .collect()
}

/// The fuel rate (kg/s) from the engine's torque `T_e` and speed, as an
/// expression.
/// Injection is cut while the engine is motored above idle, if the car
/// does; otherwise it burns at least its idle rate.
///
/// Written without comparisons where the rate is continuous (`max`, not
/// `if`): a comparison is a switching function the integrator stops at,
/// and the fuel meter, which nothing else reads, should not move the
/// steps of the motion.
pub(crate) fn fuel_rate(g: &mut GraphBuilder, f: &Fuel) -> String {
    g.signal("T_e", S::Effort("ICE".into()));
    let (burning, idle_positive) = match &f.model {
        FuelModel::Map(map) => {
            g.table2(
                "fuel_map",
                map.speed.clone(),
                map.torque.clone(),
                by_second_argument(&map.rate),
            );
            // A map burns its zero-torque rate while motored: cutting
            // injection there is a jump.
            ("fuel_map(w_e, max(T_e, 0))".to_string(), true)
        }
        FuelModel::EfficiencyByPower {
            power_fraction,
            efficiency,
            rated_power,
            idle_rate,
        } => {
            g.table("fc_efficiency", power_fraction.clone(), efficiency.clone());
            g.parameter("P_fc_rated", *rated_power)
                .parameter("fuel_idle", *idle_rate)
                .parameter("LHV", f.heating_value);
            g.signal("P_e", S::Expr("max(T_e*w_e, 0)".into()));
            // P/η(P/P_rated) goes to 0 with P (η(0) > 0), so the rate is
            // continuous; never below the idle rate.
            (
                "max(P_e/(fc_efficiency(P_e/P_fc_rated)*LHV), fuel_idle)".to_string(),
                *idle_rate > 0.0,
            )
        }
    };
    if f.overrun_cutoff && idle_positive {
        format!("if(T_e <= 0 && w_e > 1.1*w_idle, 0, {burning})")
    } else {
        // Nothing to cut: the engine burns nothing without power.
        burning
    }
}

/// Accessories draw `P_acc` from the battery of a hybrid (in `P_chg`) or
/// from the engine of a conventional car: a power load, `P/ω`, bounded at
/// low speed (a stopped engine drives no alternator), which the idle
/// governor feeds forward as `T_acc`.
fn add_accessories(g: &mut GraphBuilder, v: &VehicleSpec) {
    g.parameter("P_acc", v.accessory_power);
    if !has_launch_device(v) {
        return;
    }
    if v.accessory_power > 0.0 {
        g.signal("T_acc", S::Expr("P_acc/max(w_e, 0.5*w_idle)".into()));
        g.signal("w_acc", S::Flow("accessories".into()));
        g.element(K::MSe, "accessories", L::value("T_acc*tanh(w_acc/1)"));
        g.bond("engine", "accessories");
    } else {
        g.signal("T_acc", S::Expr("0".into()));
    }
}

/// The launch clutch between `engine` and the gearbox input `input`: a
/// 0-junction whose R carries the slip `ω_engine − ω_input`. Its capacity
/// rises with engine speed from `engage` to `full` speed, like a
/// centrifugal clutch or a converter's: it opens by itself when the car
/// stops and the engine idles.
fn add_clutch(g: &mut GraphBuilder, v: &VehicleSpec) -> &'static str {
    let e = &v.engine;
    // Capacity 1.5 × the engine's peak torque; engaging from 100 rpm above
    // idle, full 500 rpm higher.
    g.parameter("T_clutch", 1.5 * e.full_load.peak())
        .parameter(
            "w_engage",
            e.idle_speed + 100.0 * std::f64::consts::PI / 30.0,
        )
        .parameter("w_full", e.idle_speed + 600.0 * std::f64::consts::PI / 30.0)
        .parameter("w_slip", CLUTCH_SLIP_SPEED);
    g.signal(
        "clutch_capacity",
        S::Expr("T_clutch*sat((w_e - w_engage)/(w_full - w_engage), 0, 1)".into()),
    );
    g.signal("w_clutch", S::Flow("slip".into()));
    g.element(K::Zero, "clutch", L::None)
        .element(
            K::MSe,
            "slip",
            L::value("clutch_capacity*tanh(w_clutch/w_slip)"),
        )
        .element(K::One, "input", L::None);
    g.bond("engine", "clutch")
        .bond("clutch", "slip")
        .bond("clutch", "input");
    "input"
}

/// A torque converter between `engine` and the gearbox input: the pump
/// loads the engine with `T_p = C(SR)·ω_p²`, the turbine drives the input
/// shaft with `TR(SR)·T_p`, `SR = ω_t/ω_p`. Driven backwards (coasting,
/// `ω_t > ω_p`) the roles swap with `TR = 1`: the turbine is braked by
/// `C(ω_p/ω_t)·ω_t²` and that torque drives the engine. Its loss,
/// `T_p·ω_p − T_t·ω_t`, is never negative (`TR·SR ≤ 1`, checked when read).
/// Both sides are modulated sources reading speeds only, so the engine's
/// inertia stays on its own side: the converter passes no acceleration
/// torque through, unlike a locked clutch.
fn add_converter(
    g: &mut GraphBuilder,
    speed_ratio: &[f64],
    capacity: &[f64],
    torque_ratio: &[f64],
) -> &'static str {
    g.table("tc_capacity", speed_ratio.to_vec(), capacity.to_vec())
        .table(
            "tc_torque_ratio",
            speed_ratio.to_vec(),
            torque_ratio.to_vec(),
        );
    g.signal("w_pump", S::Flow("pump".into()))
        .signal("w_turbine", S::Flow("turbine".into()));
    g.signal(
        "T_pump",
        S::Expr(
            "if(w_turbine <= w_pump, tc_capacity(w_turbine/max(w_pump, 1))*w_pump^2, -tc_capacity(w_pump/max(w_turbine, 1))*w_turbine^2)"
                .into(),
        ),
    )
    .signal(
        "T_turbine",
        S::Expr(
            "if(w_turbine <= w_pump, tc_torque_ratio(w_turbine/max(w_pump, 1))*T_pump, T_pump)"
                .into(),
        ),
    );
    g.element(K::MSe, "pump", L::value("T_pump"))
        .element(K::MSe, "turbine", L::value("T_turbine"))
        .element(K::One, "input", L::None);
    g.bond("engine", "pump").bond("turbine", "input");
    "input"
}

fn add_motor(g: &mut GraphBuilder, m: &bondcell_spec::Motor, shaft: &str) {
    g.parameter("T_em_mot", m.max_motoring)
        .parameter("T_em_gen", m.max_generating);
    g.signal("T_em", S::Effort("EM".into()))
        .signal("w_m", S::Flow("EM".into()))
        .signal("P_em", S::Expr("T_em*w_m".into()));
    let law = if m.max_power.is_finite() {
        g.parameter("P_em_max", m.max_power);
        // Power-limited above base speed: |T| ≤ P/|ω| (bounded at
        // standstill by the torque limit itself).
        "sat(T_em_cmd, -min(T_em_gen, P_em_max/max(abs(w_m), 1e-3)), min(T_em_mot, P_em_max/max(abs(w_m), 1e-3)))"
    } else {
        "sat(T_em_cmd, -T_em_gen, T_em_mot)"
    };
    let eta = match &m.efficiency {
        MotorEfficiency::Constant(eta) => {
            g.parameter("eta", *eta);
            "eta".to_string()
        }
        MotorEfficiency::Map {
            speed,
            torque,
            efficiency,
        } => {
            g.table2(
                "eta_map",
                speed.clone(),
                torque.clone(),
                by_second_argument(efficiency),
            );
            g.signal("eta_em", S::Expr("eta_map(abs(w_m), T_em)".into()));
            "eta_em".to_string()
        }
    };
    // Electrical power into the battery terminals: the EM draws more than
    // its shaft power when motoring, returns less when generating; the
    // accessories draw theirs.
    g.signal(
        "P_chg",
        S::Expr(format!("-if(P_em > 0, P_em/{eta}, P_em*{eta}) - P_acc")),
    );
    g.element(K::MSe, "EM", L::value(law));
    g.bond("EM", shaft);
}

fn add_gearbox(g: &mut GraphBuilder, v: &VehicleSpec, input: &str) {
    g.parameter("fd", v.transmission.final_drive);
    g.element(K::MTF, "gearbox", L::value("1/(gear_ratio*fd)"))
        .element(K::One, "wheel", L::None);
    // `axle` carries the powertrain torque at the wheels before the brakes.
    g.bond(input, "gearbox")
        .named_bond("axle", "gearbox", "wheel");
    if has_gear_losses(v) {
        // The gear mesh loses (1 − η) of the torque it carries, against
        // the motion whichever way the power flows; the torque carried is
        // that of the sources on the input shaft.
        let carried = if v.launch == LaunchDevice::Clutch {
            g.signal("T_clutch_carried", S::Effort("slip".into()));
            "T_clutch_carried"
        } else if has_launch_device(v) {
            "T_turbine"
        } else {
            g.signal("T_ice_carried", S::Effort("ICE".into()));
            if v.motor.is_some() {
                "T_ice_carried + T_em"
            } else {
                "T_ice_carried"
            }
        };
        g.signal("T_carried", S::Expr(carried.to_string()));
        g.parameter("w_loss", 1.0);
        g.signal("w_gear_loss", S::Flow("gear_loss".into()));
        g.element(
            K::MSe,
            "gear_loss",
            L::value("(1 - gear_efficiency)*abs(T_carried)*tanh(w_gear_loss/w_loss)"),
        );
        g.bond(input, "gear_loss");
    }
}

pub(crate) fn add_brakes(g: &mut GraphBuilder, v: &VehicleSpec) {
    g.parameter("w0", v.brakes.fade_speed)
        .parameter("T_brake_max", v.brakes.max_torque);
    g.signal("w_w", S::Flow("brakes".into()));
    g.element(
        K::MSe,
        "brakes",
        L::value("sat(T_brake_cmd, 0, T_brake_max)*tanh(w_w/w0)"),
    );
    g.bond("wheel", "brakes");
}

pub(crate) fn add_battery(g: &mut GraphBuilder, v: &VehicleSpec) {
    let Some(b) = &v.battery else {
        return;
    };
    g.parameter("Q", b.capacity)
        .parameter("R_int", b.resistance);
    g.table("ocv", b.soc.clone(), b.ocv.clone());
    g.signal("q_batt", S::State("battery".into()))
        .signal("soc", S::Expr("q_batt/Q".into()))
        .signal("voc", S::Expr("ocv(soc)".into()));
    g.element(
        K::MSf,
        "inverter",
        L::value("(sqrt(max(voc^2 + 4*R_int*P_chg, 0)) - voc)/(2*R_int)"),
    )
    .element(K::One, "bus", L::None)
    .element(K::C, "battery", L::effort("ocv(q/Q)"))
    .element(K::R, "rint", L::value("R_int"));
    g.bond("inverter", "bus")
        .bond("bus", "battery")
        .bond("bus", "rint");
}

/// Declare the road of `v` (Fig. 3) on the 1-junction `wheel`: the tyre,
/// the car's mass, rolling resistance, drag and slope. The bond `shaft`
/// from `wheel` carries the powertrain torque after the brakes, e(PWT) of
/// eq. (1); the signal `v_vehicle` is the car's speed.
///
/// With a grade profile by distance, an odometer rides on the car: a C of
/// zero stiffness (`e = 0`), whose displacement is the distance travelled
/// and which exerts no force; the slope's law reads the profile there.
pub fn add_road(g: &mut GraphBuilder, v: &VehicleSpec, wheel: &str) {
    let (a, b_lin, c_quad) = v.road_coefficients();
    g.parameter("M", v.body.test_mass)
        .parameter("r_w", v.body.wheel_radius)
        .parameter("g", v.body.gravity)
        .parameter("F_A", a)
        .parameter("F_B", b_lin)
        .parameter("F_C", c_quad)
        .parameter("v0", v.standstill_speed);
    g.signal("grade", S::Input)
        .signal("v_vehicle", S::Flow("car".into()));
    g.element(K::TF, "tyre", L::value("r_w"))
        .element(K::One, "body", L::None)
        .element(K::I, "car", L::value("M"))
        .element(K::R, "rolling", L::effort("F_A*tanh(f/v0) + F_B*f"))
        .element(K::R, "aero", L::effort("F_C*f*abs(f)"));
    let slope = match &v.grade {
        Grade::FromCycle => "M*g*sin(atan(grade))".to_string(),
        Grade::Constant(x) => {
            g.parameter("grade_const", *x);
            "M*g*sin(atan(grade_const))".to_string()
        }
        Grade::Profile { distance_m, grade } => {
            g.table("grade_at", distance_m.clone(), grade.clone());
            g.element(K::C, "odometer", L::effort("0*q"));
            g.signal("distance", S::State("odometer".into()));
            g.bond("body", "odometer");
            "M*g*sin(atan(grade_at(distance)))".to_string()
        }
    };
    g.element(K::MSe, "slope", L::value(slope));
    g.named_bond("shaft", wheel, "tyre").bond("tyre", "body");
    g.bond("body", "car")
        .bond("body", "rolling")
        .bond("body", "aero")
        .bond("body", "slope");
}

/// The rotating inertias that turn with the wheels or the engine: the
/// wheels' (on `wheel`) and, with a clutch, the engine's flywheel (its own
/// state) or, rigidly geared (Table I's layout), the engine's merged with
/// the car through the held gear ratio. Declared after what loads the
/// wheel shaft, so that the car's (or the cell's) inertia keeps the state.
pub fn add_rotating_inertias(g: &mut GraphBuilder, v: &VehicleSpec) {
    if matches!(
        v.architecture,
        Architecture::PowerSplit | Architecture::Series
    ) {
        crate::hybrid::add_hybrid_inertias(g, v);
        return;
    }
    if v.body.wheel_inertia > 0.0 {
        g.parameter("J_wheels", v.body.wheel_inertia);
        g.element(K::I, "wheels", L::value("J_wheels"));
        g.bond("wheel", "wheels");
    }
    if v.engine.inertia > 0.0 {
        g.parameter("J_engine", v.engine.inertia);
        g.element(K::I, "flywheel", L::value("J_engine"));
        g.bond("engine", "flywheel");
    }
}
