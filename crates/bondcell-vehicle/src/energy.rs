//! The energy meters of a run and the balance they must close: what the
//! engine and motor put in equals what the brakes, the road, the clutch,
//! the gearbox and the accessories took, plus the change of kinetic
//! energy of everything that moves.

use bondcell_sim::Trace;
use bondcell_spec::VehicleSpec;

use bondcell_spec::LaunchDevice;

use crate::graph::has_launch_device;

/// The energy meters of `v`: integrals of the power through each element,
/// carried as states so that they are as accurate as the motion itself;
/// and the fuel mass (kg), the integral of the fuel rate.
pub fn meters(v: &VehicleSpec) -> Vec<(&'static str, &'static str)> {
    let mut m = vec![("E_ice", "ICE.e*ICE.f")];
    if v.motor.is_some() {
        m.push(("E_em", "EM.e*EM.f"));
    }
    if v.generator.is_some() {
        m.push(("E_mg1", "MG1.e*MG1.f"));
    }
    m.extend([
        ("E_brake", "brakes.e*brakes.f"),
        ("E_rolling", "rolling.e*rolling.f"),
        ("E_aero", "aero.e*aero.f"),
        ("E_grade", "slope.e*slope.f"),
    ]);
    if v.battery.is_some() {
        m.push(("E_battery", "inverter.e*inverter.f"));
    }
    match v.launch {
        LaunchDevice::Clutch => m.push(("E_launch", "slip.e*slip.f")),
        LaunchDevice::TorqueConverter { .. } => {
            m.push(("E_launch", "pump.e*pump.f - turbine.e*turbine.f"));
        }
        LaunchDevice::Rigid => {}
    }
    // A hybrid's accessories draw on its battery (in `P_chg`); only a
    // conventional car's engine drives them mechanically.
    if has_launch_device(v) && v.accessory_power > 0.0 {
        m.push(("E_accessories", "accessories.e*accessories.f"));
    }
    if v.transmission.efficiency.iter().any(|&e| e < 1.0) {
        m.push(("E_gearbox", "gear_loss.e*gear_loss.f"));
    }
    if v.engine.fuel.is_some() {
        m.push(("m_fuel", "fuel_rate"));
    }
    m
}

/// Energies over a run (J), and how well they balance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Energies {
    /// Delivered by the engine at its shaft.
    pub ice: f64,
    /// Delivered by the motor at its shaft (negative: regenerated).
    pub em: f64,
    /// Delivered by the generator (MG1) at its shaft (negative: generated).
    pub generator: f64,
    /// Absorbed by the friction brakes.
    pub brakes: f64,
    /// Rolling resistance.
    pub rolling: f64,
    /// Aerodynamic drag.
    pub aero: f64,
    /// Climbing.
    pub grade: f64,
    /// Lost in the launch device: the clutch's slip, or the torque
    /// converter's `T_p·ω_p − T_t·ω_t`.
    pub launch_device: f64,
    /// Gearbox losses.
    pub gearbox: f64,
    /// Mechanical accessories on the engine.
    pub accessories: f64,
    /// Change of kinetic energy: car, wheels, engine.
    pub kinetic: f64,
    /// Into the battery terminals (negative: drawn).
    pub battery: f64,
    /// Engine + motor − every loss − ΔKE.
    pub residual: f64,
    /// The residual over the energy moved (the sum of the terms' magnitudes).
    pub relative_residual: f64,
}

/// The energies of a run of `v` from its trace, and their balance. The
/// kinetic energy is computed from the states at the ends, independently
/// of the meters.
pub fn energy_balance(v: &VehicleSpec, trace: &Trace) -> Energies {
    let at = |n: &str, row: Option<&Vec<f64>>| {
        let i = trace.names.iter().position(|m| m == n);
        i.zip(row).map_or(0.0, |(i, r)| r[i])
    };
    let last = |n: &str| at(n, trace.rows.last());
    let first = |n: &str| at(n, trace.rows.first());
    let kinetic_at = |row: Option<&Vec<f64>>| {
        let speed = at("v_vehicle", row);
        let wheel = speed / v.body.wheel_radius;
        let engine = at("ICE.f", row);
        // The rotors of a power split or series car (zero otherwise).
        let rotor = |m: Option<&bondcell_spec::Motor>, name: &str| {
            let w = at(name, row);
            m.filter(|_| v.generator.is_some())
                .map_or(0.0, |m| 0.5 * m.inertia * w * w)
        };
        0.5 * v.body.test_mass * speed * speed
            + 0.5 * v.body.wheel_inertia * wheel * wheel
            + 0.5 * v.engine.inertia * engine * engine
            + rotor(v.generator.as_ref(), "MG1.f")
            + rotor(v.motor.as_ref(), "EM.f")
    };
    let kinetic = kinetic_at(trace.rows.last()) - kinetic_at(trace.rows.first());
    let e = Energies {
        ice: last("E_ice") - first("E_ice"),
        em: last("E_em") - first("E_em"),
        generator: last("E_mg1") - first("E_mg1"),
        brakes: last("E_brake") - first("E_brake"),
        rolling: last("E_rolling") - first("E_rolling"),
        aero: last("E_aero") - first("E_aero"),
        grade: last("E_grade") - first("E_grade"),
        launch_device: last("E_launch") - first("E_launch"),
        gearbox: last("E_gearbox") - first("E_gearbox"),
        accessories: last("E_accessories") - first("E_accessories"),
        kinetic,
        battery: last("E_battery") - first("E_battery"),
        residual: 0.0,
        relative_residual: 0.0,
    };
    let losses = [
        e.brakes,
        e.rolling,
        e.aero,
        e.grade,
        e.launch_device,
        e.gearbox,
        e.accessories,
    ];
    let residual = e.ice + e.em + e.generator - losses.iter().sum::<f64>() - e.kinetic;
    let moved = e.ice.abs()
        + e.em.abs()
        + e.generator.abs()
        + losses.iter().map(|x| x.abs()).sum::<f64>()
        + e.kinetic.abs();
    Energies {
        residual,
        relative_residual: if moved > 0.0 {
            residual.abs() / moved
        } else {
            0.0
        },
        ..e
    }
}
