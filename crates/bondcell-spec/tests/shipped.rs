//! The shipped data files load, and hold the paper's numbers.

use bondcell_spec::{
    load_cell_text, load_vehicle_text, paper_cell, paper_hev, CellLoss, RoadLoad, TorqueCurve,
    PAPER_CELL, PAPER_HEV,
};

#[test]
fn table_i_is_read_from_the_paper_file() {
    let v = paper_hev();
    assert_eq!(v.body.test_mass, 1300.0);
    assert_eq!(v.body.wheel_radius, 0.32);
    assert_eq!(v.body.gravity, 9.8);
    assert_eq!(v.transmission.gear_ratios, [3.25, 1.78, 1.25, 0.94, 0.70]);
    assert_eq!(v.transmission.final_drive, 3.89);
    match v.road_load {
        RoadLoad::Physical {
            rolling_coefficient,
            drag_area,
            air_density,
        } => {
            assert_eq!(rolling_coefficient, 0.013);
            assert!((drag_area - 0.8).abs() < 1e-15);
            assert_eq!(air_density, 1.2);
        }
        other => panic!("{other:?}"),
    }
    // Table I's curve: 120·[−2.03e-6·(ω − 314)² + 1]; 96 N·m at ω = 0.
    assert!(matches!(v.engine.full_load, TorqueCurve::Parabola { .. }));
    let at = |w: f64| 120.0 * (1.0 - 2.03e-6 * (w - 314.0) * (w - 314.0));
    for w in [100.0, 314.0, 500.0] {
        assert!((v.engine.full_load.torque(w) - at(w)).abs() < 1e-12);
    }
    let m = v.motor.as_ref().unwrap();
    assert_eq!((m.max_motoring, m.max_generating), (60.0, 110.0));
    assert_eq!(v.brakes.max_torque, 4000.0);
    let (a, b, c) = v.road_coefficients();
    assert!((a - 0.013 * 1300.0 * 9.8).abs() < 1e-12);
    assert_eq!(b, 0.0);
    assert!((c - 0.48).abs() < 1e-15);
}

#[test]
fn table_ii_is_read_from_the_paper_file() {
    let c = paper_cell();
    assert_eq!(c.machine.inertia, 0.252);
    assert_eq!(c.machine.loss, CellLoss::Viscous(1.2));
    assert_eq!(c.rate, 1000.0);
    assert!((c.period() - 1e-3).abs() < 1e-18);
}

#[test]
fn every_parameter_is_listed_with_its_origin() {
    let v = load_vehicle_text("paper_hev.toml", PAPER_HEV, &[]).unwrap();
    let mass = v
        .parameters
        .iter()
        .find(|p| p.path == "vehicle.test_mass")
        .unwrap();
    assert_eq!((mass.value.as_str(), mass.unit), ("1300", "kg"));
    assert!(mass.from.starts_with("paper_hev.toml:"), "{}", mass.from);
    let c = load_cell_text("paper_cell.toml", PAPER_CELL, &[]).unwrap();
    assert!(c.parameters.iter().any(|p| p.path == "cell.loss.viscous"));
}

#[test]
fn every_shipped_file_loads_and_its_name_is_its_file() {
    use bondcell_spec::{
        load_cell_text, load_rig_text, SHIPPED_CELLS, SHIPPED_RIGS, SHIPPED_VEHICLES,
    };
    for s in SHIPPED_VEHICLES {
        assert_eq!(s.path, format!("vehicles/{}.toml", s.name));
        if let Err(e) = load_vehicle_text(s.path, s.text, &[]) {
            panic!("{e}");
        }
    }
    for s in SHIPPED_CELLS {
        assert_eq!(s.path, format!("cells/{}.toml", s.name));
        if let Err(e) = load_cell_text(s.path, s.text, &[]) {
            panic!("{e}");
        }
    }
    for s in SHIPPED_RIGS {
        assert_eq!(s.path, format!("cells/{}.toml", s.name));
        if let Err(e) = load_rig_text(s.path, s.text, &[]) {
            panic!("{e}");
        }
    }
    // The registry lists every file of the directories (cells/ holds the
    // test cells and the rigs).
    let cells_and_rigs: Vec<_> = SHIPPED_CELLS.iter().chain(SHIPPED_RIGS).copied().collect();
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    for (dir, list) in [
        ("vehicles", SHIPPED_VEHICLES),
        ("cells", cells_and_rigs.as_slice()),
    ] {
        let mut on_disk: Vec<String> = std::fs::read_dir(format!("{root}/{dir}"))
            .unwrap()
            .filter_map(|e| {
                let n = e.ok()?.file_name().into_string().ok()?;
                n.strip_suffix(".toml").map(str::to_string)
            })
            .collect();
        on_disk.sort();
        let mut listed: Vec<String> = list.iter().map(|s| s.name.to_string()).collect();
        listed.sort();
        assert_eq!(on_disk, listed, "{dir}/ and the shipped list differ");
    }
}

#[test]
fn the_fusion_file_holds_fastsims_figures() {
    use bondcell_spec::{shipped_vehicle, Architecture, FuelModel};
    let v = shipped_vehicle("ford_fusion_2012").unwrap();
    assert_eq!(v.architecture, Architecture::Conventional);
    assert!(v.motor.is_none() && v.battery.is_none());
    assert!((v.body.test_mass - 1644.27).abs() < 1e-9);
    assert_eq!(v.body.wheel_radius, 0.326);
    assert!((v.body.wheel_inertia - 4.0 * 0.82).abs() < 1e-12);
    let (a, b, c) = v.road_coefficients();
    assert!((a - 0.007 * 1644.27 * 9.81).abs() < 1e-9);
    assert_eq!(b, 0.0);
    assert!((c - 0.5 * 1.2 * 0.393 * 2.12).abs() < 1e-12);
    assert_eq!(v.accessory_power, 700.0);
    assert_eq!(v.transmission.gear_ratios.len(), 6);
    assert!(v.transmission.efficiency.iter().all(|&e| e == 0.875));
    let fuel = v.engine.fuel.as_ref().unwrap();
    assert_eq!(fuel.heating_value, 43.2e6);
    // 33.7 kWh per US gallon, FASTSim's figure, from LHV × density.
    let kwh_per_gallon = fuel.heating_value * fuel.density * 3.785_411_784e-3 / 3.6e6;
    assert!((kwh_per_gallon - 33.7).abs() < 0.01, "{kwh_per_gallon}");
    match &fuel.model {
        FuelModel::EfficiencyByPower {
            power_fraction,
            efficiency,
            rated_power,
            idle_rate,
        } => {
            assert_eq!(*rated_power, 130.5e3);
            assert_eq!(*idle_rate, 0.0);
            assert_eq!(power_fraction.len(), 12);
            assert_eq!(efficiency[7], 0.36);
        }
        other => panic!("{other:?}"),
    }
    // Ford's published peak torque, 172 lb ft at 4500 rpm, and 130.5 kW at
    // 6000 rpm, on the torque curve.
    let rpm = std::f64::consts::PI / 30.0;
    assert!((v.engine.full_load.torque(4500.0 * rpm) - 233.0).abs() < 0.5);
    let p6000 = v.engine.full_load.torque(6000.0 * rpm) * 6000.0 * rpm;
    assert!((p6000 - 130.5e3).abs() < 100.0, "{p6000}");
}

#[test]
fn set_coefficients_of_a_cell_file_are_read_in_si_with_any_sign() {
    assert_eq!(paper_cell().road_load_set, None);
    let text = format!(
        "{PAPER_CELL}\n[cell.road_load_set]\na = \"24.153 lbf\"\nb = \"-0.5 N s/m\"\nc = 0.47\n"
    );
    let set = load_cell_text("set.toml", &text, &[])
        .unwrap()
        .spec
        .road_load_set
        .unwrap();
    // 1 lbf = 4.4482216152605 N.
    assert!(
        (set.a - 24.153 * 4.448_221_615_260_5).abs() < 1e-9,
        "{set:?}"
    );
    assert_eq!((set.b, set.c, set.mass), (-0.5, 0.47, None));
    let with_mass = format!("{text}mass = \"3375 lb\"\n");
    let set = load_cell_text("set.toml", &with_mass, &[])
        .unwrap()
        .spec
        .road_load_set;
    assert!(
        (set.unwrap().mass.unwrap() - 1530.88).abs() < 0.01,
        "{set:?}"
    );
    // A key it does not know, and a force where a force per speed goes.
    let bad = format!("{PAPER_CELL}\n[cell.road_load_set]\na = 1\nb = \"2 N\"\nc = 0\nd = 1\n");
    let e = load_cell_text("set.toml", &bad, &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("road_load_set.b") && e.contains("road_load_set.d"),
        "{e}"
    );
}

#[test]
fn table_iii_is_read_from_the_rig_file() {
    use bondcell_spec::{rig_2kw, EmulationMode, RigSpeedSensor};
    use std::f64::consts::PI;
    let r = rig_2kw();
    // Table III, induction motor: 2.0 kW, 1800 rpm, 208 V, 60 Hz, 3 phases.
    let im = &r.induction_machine;
    assert_eq!(im.rated_power, 2000.0);
    assert_eq!(im.rated_voltage, 208.0);
    assert_eq!(im.rated_frequency, 60.0);
    // 1800 rpm synchronous at 60 Hz: 2 pole pairs.
    assert_eq!(im.pole_pairs, 2);
    // Table III, DC motor: 2.0 kW, 1800 rpm, 125 V, 0.5 ohm, constant 0.56.
    let dc = &r.dc_machine;
    assert_eq!(dc.rated_power, 2000.0);
    assert!((dc.rated_speed - 1800.0 * PI / 30.0).abs() < 1e-12);
    assert_eq!(dc.rated_voltage, 125.0);
    assert_eq!(dc.armature_resistance, 0.5);
    assert_eq!(dc.machine_constant, 0.56);
    // Table III, combined: 0.06 kg m^2 and 1.6 N m; the text's 2 kW limit.
    assert_eq!(r.shaft.inertia, 0.06);
    assert_eq!(r.shaft.resistive_torque, 1.6);
    assert_eq!(r.power_limit, 2000.0);
    // The assumptions the file documents.
    assert!((im.full_load_speed - 1750.0 * PI / 30.0).abs() < 1e-12);
    assert_eq!((im.stator_resistance, im.rotor_resistance), (0.9, 0.49));
    assert_eq!(
        (im.stator_leakage, im.rotor_leakage, im.magnetizing),
        (2.6e-3, 3.9e-3, 90e-3)
    );
    assert_eq!(
        (dc.armature_inductance, dc.max_voltage, dc.max_torque),
        (10e-3, 125.0, 22.0)
    );
    assert_eq!(r.drive.rate, 1000.0);
    assert_eq!(r.drive.slip_rate_limit, None);
    assert_eq!(r.cell_controller.mode, EmulationMode::InverseDynamics);
    // Absent estimates are the shaft's own.
    assert_eq!(r.cell_controller.inertia_estimate, r.shaft.inertia);
    assert_eq!(
        r.cell_controller.resistive_torque_estimate,
        r.shaft.resistive_torque
    );
    assert_eq!(r.speed_sensor, RigSpeedSensor::Encoder { counts: 1 << 16 });
    assert_eq!(r.vehicle, "paper_hev");
}

#[test]
fn a_compliant_coupling_of_a_cell_file_is_read_in_si() {
    assert_eq!(paper_cell().shaft, None);
    let text = format!(
        "{PAPER_CELL}\n[cell.shaft]\nstiffness = \"1e3 N m/rad\"\ndamping = \"2 N m s/rad\"\npowertrain_inertia = \"0.5 kg m^2\"\n"
    );
    let s = load_cell_text("shaft.toml", &text, &[])
        .unwrap()
        .spec
        .shaft
        .unwrap();
    assert_eq!(
        (s.stiffness, s.damping, s.powertrain_inertia),
        (1e3, 2.0, 0.5)
    );
    // Without the powertrain's inertia the shaft torque would be the
    // powertrain's input (Fig. 9's derivative causality): refused.
    let bad = format!("{PAPER_CELL}\n[cell.shaft]\nstiffness = \"1e3 N m/rad\"\n");
    let e = load_cell_text("shaft.toml", &bad, &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("shaft.powertrain_inertia"), "{e}");
}
