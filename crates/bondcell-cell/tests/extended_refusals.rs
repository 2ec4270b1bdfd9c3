//! The extended cell's analysis refuses settings a user can get wrong
//! with a typed error that names the cause and the values.

use bondcell_cell::extended::*;
use bondcell_cellctl::Loss;

#[test]
fn a_period_that_is_no_period_is_refused() {
    let spec = ExtendedSpec::table_ii(0.5, 1e4);
    for period in [0.0, -1e-3, f64::NAN] {
        let err = inner_loop(&spec, CurrentModel::Ideal, period).unwrap_err();
        assert!(
            matches!(err, ExtendedError::PeriodNotPositive(p) if p.to_bits() == period.to_bits()),
            "{err:?}"
        );
    }
}

#[test]
fn a_current_loop_off_the_cell_rate_is_refused() {
    let mut spec = ExtendedSpec::table_ii(0.5, 1e4);
    spec.current.rate = 1500.0;
    let err = inner_loop(&spec, CurrentModel::Sampled, 1e-3).unwrap_err();
    assert!(
        matches!(err, ExtendedError::CurrentRate { current_rate, cell_rate }
            if current_rate == 1500.0 && (cell_rate - 1000.0).abs() < 1e-9),
        "{err:?}"
    );
    assert!(err.to_string().contains("1500 Hz"), "{err}");
}

#[test]
fn the_linear_analysis_refuses_a_loss_that_is_not_viscous() {
    let map = MapConfig::table_ii(0.5);
    let mut cfg = map.controller(1000.0, Variant::Sensor);
    let loss = Loss::Polynomial {
        a: 1.0,
        b: 0.1,
        c: 0.0,
        w0: 1.0,
    };
    cfg.cell.loss = loss;
    let op = OperatingPoint::cruise(&cfg, map.speed);
    let err = LinearController::new(&cfg, &op, AppliedTorque::Command).unwrap_err();
    assert!(
        matches!(err, ExtendedError::LossNotViscous(l) if l == loss),
        "{err:?}"
    );
}

#[test]
fn a_controller_the_cell_refuses_is_reported_with_its_rate() {
    // The fixed gains 50, 2500 at 100 Hz: kp·dt/J_cell = 2 ≥ 1.
    let map = MapConfig {
        virtual_gains: VirtualGains::Fixed(50.0, 2500.0),
        ..MapConfig::table_ii(0.5)
    };
    let err = point_loop(&map, 1e4, 100.0, Variant::VirtualSensor).unwrap_err();
    assert!(
        matches!(err, ExtendedError::Controller { rate, .. } if rate == 100.0),
        "{err:?}"
    );
    assert!(
        err.to_string().starts_with("cell controller at 100 Hz"),
        "{err}"
    );
}
