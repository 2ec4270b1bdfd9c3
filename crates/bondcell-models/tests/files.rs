//! The paper's graphs built in code against the model files `models/*.bg`
//! (the source the binary uses): the same equations where they are the
//! same graph (Fig. 1), the same electrical side and Table III's values
//! where the built-in adds the cell of Fig. 5 (Fig. 8b).

use bondcell_equations::{derive, EquationSystem};

fn file(name: &str) -> EquationSystem {
    let path = format!("{}/../../models/{name}.bg", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("model file");
    let model = bondcell_lang::load(&path, &text).unwrap_or_else(|e| panic!("{path}: {e:?}"));
    derive(&model.graph).expect("derives")
}

fn rates(sys: &EquationSystem, x: &[f64], u: &[f64]) -> Vec<f64> {
    sys.evaluate(&sys.point(x, u, 0.0)).expect("finite").rates
}

fn state_names(sys: &EquationSystem) -> Vec<String> {
    sys.states
        .iter()
        .map(|s| sys.pool().symbol_name(s.symbol).to_string())
        .collect()
}

#[test]
fn fig1_built_in_is_the_file() {
    let (a, b) = (
        derive(&bondcell_models::fig1()).expect("derives"),
        file("fig1"),
    );
    assert_eq!(state_names(&a), state_names(&b));
    for k in 0..20 {
        let x: Vec<f64> = (0..4)
            .map(|i| ((k * 7 + i * 3) % 11) as f64 - 5.0)
            .collect();
        let (ra, rb) = (rates(&a, &x, &[]), rates(&b, &x, &[]));
        for (p, q) in ra.iter().zip(&rb) {
            assert!((p - q).abs() <= 1e-12 * (1.0 + q.abs()), "{ra:?} vs {rb:?}");
        }
    }
}

#[test]
fn fig8b_built_in_has_the_files_machine() {
    let a = derive(&bondcell_models::fig8b_dc_machine()).expect("derives");
    let b = file("fig8b_dc_machine");
    let ls = |sys: &EquationSystem| {
        state_names(sys)
            .iter()
            .position(|n| n == "Ls.p")
            .expect("Ls.p")
    };
    let cell = |sys: &EquationSystem| {
        state_names(sys)
            .iter()
            .position(|n| n == "I1cell.p")
            .expect("I1cell.p")
    };
    // The winding's equation (the built-in's extra shaft load, Fig. 5's
    // R_cell and T_pwt, does not enter it): the back-EMF opposes V.
    for (i, w) in [(3.0, 10.0), (-20.0, 150.0), (7.0, -40.0)] {
        let mut xa = vec![0.0; 2];
        xa[ls(&a)] = 0.01 * i;
        xa[cell(&a)] = 0.252 * w;
        let mut xb = xa.clone();
        xb[ls(&b)] = 0.01 * i;
        xb[cell(&b)] = 0.252 * w;
        let (ra, rb) = (rates(&a, &xa, &[0.0]), rates(&b, &xb, &[]));
        assert!((ra[ls(&a)] - rb[ls(&b)]).abs() < 1e-12, "{ra:?} vs {rb:?}");
        assert!((rb[ls(&b)] - (125.0 - 0.5 * i - 0.56 * w)).abs() < 1e-12);
    }
    // J1 merges into I1cell with Table III's 0.06 kg·m² in both.
    for sys in [&a, &b] {
        let v = sys.point(&[0.0, 0.0], &vec![0.0; sys.inputs.len()], 0.0);
        let (_, _, eq) = &sys.merged[0].into[0];
        assert!((sys.pool().eval(*eq, &v) - 0.312).abs() < 1e-12);
    }
}

/// The model files are examples in the model language and state their
/// parameters themselves; where a parameter is one of Tables I and II it
/// must be the data files' value (vehicles/paper_hev.toml,
/// cells/paper_cell.toml), so that the two never drift apart.
#[test]
fn the_model_files_state_tables_i_and_ii_as_the_data_files_do() {
    use bondcell_spec::{paper_cell, paper_hev, CellLoss, RoadLoad};
    let car = paper_hev();
    let cell = paper_cell();
    let RoadLoad::Physical {
        rolling_coefficient,
        drag_area,
        air_density,
    } = car.road_load
    else {
        panic!("paper_hev.toml: physical road load")
    };
    let CellLoss::Viscous(r_cell) = cell.machine.loss else {
        panic!("paper_cell.toml: viscous loss")
    };
    let table_i = [
        ("M", car.body.test_mass),
        ("r_w", car.body.wheel_radius),
        ("k", rolling_coefficient),
        ("g", car.body.gravity),
    ];
    let half_rho_cw_a = 0.5 * air_density * drag_area;
    let table_ii = [("J_cell", cell.machine.inertia), ("R_cell", r_cell)];
    let mut checked = 0;
    for name in [
        "fig3_road",
        "fig5_cell",
        "fig8b_dc_machine",
        "fig9_extended_cell",
        "fig9_fixed",
        "cell_motor",
        "road",
        "reference/inertia_emulation",
    ] {
        let path = format!("{}/../../models/{name}.bg", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).expect("model file");
        let model = bondcell_lang::load(&path, &text).unwrap_or_else(|e| panic!("{path}: {e:?}"));
        let find = |p: &str| {
            model
                .parameter(p)
                .or_else(|| model.parameter(&format!("car.{p}")))
        };
        for (p, want) in table_i.iter().chain(&table_ii) {
            if let Some(got) = find(p) {
                assert_eq!(got, *want, "{name}.bg: {p}");
                checked += 1;
            }
        }
        if let Some(got) = find("half_rho_Cw_A") {
            assert!((got - half_rho_cw_a).abs() < 1e-12, "{name}.bg: ½ρ·Cw·A");
            checked += 1;
        }
        if let (Some(rho), Some(cw), Some(a)) = (find("rho"), find("Cw"), find("A")) {
            assert_eq!(rho, air_density, "{name}.bg: rho");
            assert!((cw * a - drag_area).abs() < 1e-12, "{name}.bg: Cw·A");
            checked += 2;
        }
        if let Some(j) = find("J") {
            assert_eq!(j, cell.machine.inertia, "{name}.bg: J (the cell's)");
            checked += 1;
        }
    }
    assert!(checked >= 25, "only {checked} parameters compared");
}
