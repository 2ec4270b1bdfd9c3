//! Load setting (GTR 15 Annex 4 §8.1.3): the cell's coastdown within
//! ±10 N of the target at every reference speed in at most five
//! iterations, the vehicle's own drag (and a misstated parasitic loss)
//! taken out of the set coefficients by amounts checked in closed form.

use bondcell_cellctl::{Loss, Mode};
use bondcell_dyno::{
    check_coastdown, set_load, CellError, CellUnderTest, LoadSetting, LossCurve, RoadLoad,
};
use bondcell_spec::{load_cell, paper_hev, CellSpec, SetCoefficients};

/// A shipped cell file.
fn shipped(name: &str) -> CellSpec {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cells")
        .join(name);
    load_cell(&path, &[]).unwrap().spec
}

/// The vehicle's drag in neutral used below: 3 N·m + 0.05 N·m·s/rad·ω +
/// 0.0002 N·m·s²/rad²·ω² at the shaft (at r_w = 0.32 m: 9.4 N + 0.49
/// N·s/m·v + 0.0061 N·s²/m²·v²).
const DRAG: LossCurve = LossCurve {
    constant: 3.0,
    viscous: 0.05,
    quadratic: 0.0002,
};

/// The drag as a force at the wheel (N) at `v` (m/s), `r` the radius.
fn drag_force(v: f64, r: f64) -> f64 {
    let w = v / r;
    (DRAG.constant * (w / bondcell_dyno::LOSS_FADE_SPEED).tanh()
        + DRAG.viscous * w
        + DRAG.quadratic * w * w)
        / r
}

#[test]
fn the_paper_car_on_the_paper_cell_is_set_at_the_first_coastdown() {
    let cell = CellUnderTest::paper();
    let target = RoadLoad::of_target(&cell.controller.road);
    let mass = cell.controller.road.mass;
    let result = set_load(&cell, &LoadSetting::gtr15(target, mass)).unwrap();
    assert!(result.converged);
    assert_eq!(result.iterations.len(), 1);
    let worst = result.iterations[0].worst_error(12);
    assert!(worst < 0.05, "{worst} N");
}

#[test]
fn a_prius_with_its_drivetrain_drag_converges_in_two_coastdowns() {
    // The drag, which the torque sensor sees as the powertrain's: the first
    // coastdown shows target + drag; the second, with the drag taken off
    // the set coefficients, the target.
    let cell = CellUnderTest::paper();
    let r = cell.wheel_radius();
    let target = RoadLoad::from_imperial(24.153, 0.33502, 0.014096);
    let mut setting = LoadSetting::gtr15(target, 1576.8);
    setting.vehicle_drag = Some(DRAG);
    let result = set_load(&cell, &setting).unwrap();
    assert!(result.converged && result.iterations.len() <= 5);
    assert_eq!(result.iterations.len(), 2);
    // The first error is the drag as a force at the wheel.
    for p in &result.iterations[0].points {
        let expected = drag_force(p.v_kmh / 3.6, r);
        assert!((p.error() - expected).abs() < 0.3, "{p:?}: {expected}");
    }
    let set = result.set().unwrap();
    assert!((target.a - set.a - 3.0 / r).abs() < 0.3, "{set:?}");
    assert!((target.b - set.b - 0.05 / (r * r)).abs() < 0.02, "{set:?}");
    assert!(
        (target.c - set.c - 0.0002 / (r * r * r)).abs() < 5e-4,
        "{set:?}"
    );
    assert!(result.iterations[1].worst_error(12) < 0.5);
}

#[test]
fn both_shipped_cells_are_set_within_10_n_with_a_misstated_loss_and_the_drag() {
    // The controller compensates a parasitic loss 20 % below the machine's
    // (the lab's stored curve is old). In the cell files' virtual-vehicle
    // mode the speed PI makes the shaft follow the virtual vehicle, which
    // integrates the sensed torque against the programmed load: the
    // misstatement is rejected and the coastdown shows the drag alone. By
    // eq. (5) alone (inverse dynamics) it is loaded by 0.2·T_loss(ω)/r_w
    // more, which the setting takes out too. Both shipped cells, their own
    // losses (viscous 1.2 N·m·s/rad; constant 1.2 N·m).
    let vehicle = paper_hev();
    for (file, misstated) in [
        ("paper_cell.toml", (0.0, 0.2 * 1.2)),
        ("paper_cell_constant_loss.toml", (0.2 * 1.2, 0.0)),
    ] {
        for eq5 in [false, true] {
            let spec = shipped(file);
            let mut cell = CellUnderTest::new(&vehicle, &spec);
            if eq5 {
                cell = cell.with_mode(Mode::InverseDynamics);
            }
            let r = cell.wheel_radius();
            cell.controller.cell.loss = match cell.controller.cell.loss {
                Loss::Viscous(k) => Loss::Viscous(0.8 * k),
                Loss::Polynomial { a, b, c, w0 } => Loss::Polynomial {
                    a: 0.8 * a,
                    b: 0.8 * b,
                    c: 0.8 * c,
                    w0,
                },
                ref other => panic!("{file}: {other:?}"),
            };
            let target = RoadLoad::of_target(&cell.controller.road);
            let mut setting = LoadSetting::gtr15(target, cell.controller.road.mass);
            setting.vehicle_drag = Some(DRAG);
            let result = set_load(&cell, &setting).unwrap();
            let n = setting.reference_kmh.len();
            for (k, it) in result.iterations.iter().enumerate() {
                eprintln!(
                    "{file}, eq5 {eq5}: coastdown {}: worst {:.3} N",
                    k + 1,
                    it.worst_error(n)
                );
            }
            assert!(result.converged, "{file}");
            assert!(result.iterations.len() <= 5, "{file}");
            assert!(result.iterations[0].worst_error(n) > 10.0, "{file}");
            // The first coastdown's error: the drag, and by eq. (5) alone
            // the uncompensated 20 %, which decelerates the rotor itself:
            // ΔT/J_cell, seen as a force M·r_w²/J_cell = 528 times ΔT/r_w.
            // As the coastdown measures it: M·Δv/Δt over ±5 km/h of the
            // load target + drag + that (the drag's tanh is 1 there). By
            // eq. (5) the sampled law holds the stated loss of ω_k over the
            // sample while ω falls, compensating 0.96·|ω̇|·T/2 more: 0.19 %
            // of ΔT for the viscous misstatement (measured 0.20 % low).
            let amp = if eq5 {
                setting.mass * r * r / cell.plant.inertia
            } else {
                0.0
            };
            let loaded = RoadLoad::new(
                target.a + DRAG.constant / r + amp * misstated.0 / r,
                target.b + DRAG.viscous / (r * r) + amp * misstated.1 / (r * r),
                target.c + DRAG.quadratic / (r * r * r),
            );
            for p in &result.iterations[0].points {
                let (hi, lo) = ((p.v_kmh + 5.0) / 3.6, (p.v_kmh - 5.0) / 3.6);
                let expected =
                    loaded.bin_force(hi, lo).unwrap() - target.bin_force(hi, lo).unwrap();
                assert!(
                    (p.error() - expected).abs() < 0.5 + 0.01 * expected.abs(),
                    "{file}, eq5 {eq5}: {p:?}: {expected}"
                );
            }
            // The set coefficients, written into the cell file's
            // `[cell.road_load_set]`, are what the controller then applies;
            // its check coastdown with the drag is the target's within
            // ±10 N, as the last iteration's.
            let set = result.set().unwrap();
            let mut spec = spec.clone();
            spec.road_load_set = Some(SetCoefficients {
                a: set.a,
                b: set.b,
                c: set.c,
                mass: Some(setting.mass),
            });
            let mut set_cell = CellUnderTest::new(&vehicle, &spec);
            set_cell.controller.cell.loss = cell.controller.cell.loss;
            set_cell.controller.mode = cell.controller.mode;
            assert_eq!(RoadLoad::of_target(&set_cell.controller.road), set);
            let check = check_coastdown(&set_cell, &setting).unwrap();
            let last = result.iterations.last().unwrap().worst_error(n);
            assert!(
                check.worst_error(n) < setting.tolerance,
                "{file}: {check:?}"
            );
            assert!((check.worst_error(n) - last).abs() < 1e-9, "{file}");
        }
    }
}

#[test]
fn settings_that_cannot_work_are_refused() {
    let cell = CellUnderTest::paper();
    let target = RoadLoad::new(150.0, 0.0, 0.4);
    let mut s = LoadSetting::gtr15(target, -1.0);
    let e = set_load(&cell, &s).unwrap_err();
    assert!(matches!(e, CellError::Mass(m) if m == -1.0), "{e}");
    s.mass = cell.controller.road.mass;
    s.reference_kmh = vec![3.0, 20.0, 30.0];
    let e = set_load(&cell, &s).unwrap_err();
    assert!(matches!(e, CellError::ReferenceSpeedTooLow(_)), "{e}");
    assert!(e.to_string().contains("half-width"), "{e}");
    // A target that does not slow the car down.
    let s = LoadSetting::gtr15(RoadLoad::new(-50.0, 0.0, 0.0), cell.controller.road.mass);
    let e = set_load(&cell, &s).unwrap_err();
    assert!(
        matches!(e, CellError::TargetDoesNotSlow { a, .. } if a == -50.0),
        "{e}"
    );
    assert!(e.to_string().contains("does not slow"), "{e}");
}
