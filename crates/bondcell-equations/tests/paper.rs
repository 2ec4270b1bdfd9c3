//! The paper's graphs: the states, causality problems and equations the
//! paper reports (Fig. 1, 3, 5, 8(b), 9; eqs. 1-3).

mod support;

use bondcell_causality::{assign, StorageCausality};
use bondcell_equations::{derive, EquationError};
use bondcell_graph::ElementKind;
use bondcell_models as models;
use support::{rates, Lcg};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn fig1_has_four_states() {
    let sys = derive(&models::fig1()).unwrap();
    let names: Vec<&str> = sys
        .states
        .iter()
        .map(|s| sys.pool().symbol_name(s.symbol))
        .collect();
    assert_eq!(names, ["M1.p", "K1.q", "M2.p", "K2.q"]);
    // Newton's second law for M1 and M2, the springs' rates, by hand.
    // models/fig1.bg's values: compliances 0.01 and 0.02 m/N.
    let (f, m1, m2, k1, k2, d1, d2) = (1.0, 1.0, 2.0, 1.0 / 0.01, 1.0 / 0.02, 0.5, 0.8);
    let mut rng = Lcg(10);
    for _ in 0..30 {
        let x: Vec<f64> = (0..4).map(|_| rng.range(-2.0, 2.0)).collect();
        let (v1, v2) = (x[0] / m1, x[2] / m2);
        let (f1, f2) = (k1 * x[1] + d1 * (v1 - v2), k2 * x[3] + d2 * v2);
        let r = rates(&sys, &x, &[], 0.0);
        assert!(close(r[0], f - f1));
        assert!(close(r[1], v1 - v2));
        assert!(close(r[2], f1 - f2));
        assert!(close(r[3], v2));
    }
}

#[test]
fn fig3_road_gives_eqs_1_and_2() {
    let sys = derive(&models::fig3_road()).unwrap();
    assert_eq!(sys.states.len(), 1, "one state, p1 of I1");
    let input = |name: &str| {
        sys.inputs
            .iter()
            .position(|&s| sys.pool().symbol_name(s) == name)
            .unwrap()
    };
    let t = models::table_i();
    let (m, rw, k, g, rho, cw_a, fd) = (
        t.mass,
        t.wheel_radius,
        t.rolling,
        t.gravity,
        t.air_density,
        t.drag_area,
        t.final_drive,
    );
    let mut rng = Lcg(11);
    for _ in 0..50 {
        let v = rng.range(0.1, 40.0); // forward, where Table I's R1 is k·M·g
        let mut u = vec![0.0; 4];
        u[input("T_ice")] = rng.range(0.0, 120.0);
        u[input("T_em")] = rng.range(-110.0, 60.0);
        u[input("T_brake")] = rng.range(0.0, 4000.0);
        u[input("gear_ratio")] = t.gear_ratios[(rng.next_f64() * 5.0) as usize];
        // e(PWT): the torque after the final drive, brakes included.
        let pwt = (u[input("T_ice")] + u[input("T_em")]) * u[input("gear_ratio")] * fd
            - u[input("T_brake")];
        // eq. (2) times M: ṗ1 = pwt/r_w − kMg − ½ρCwA·v² − Mg·sin α (α = 0)
        let expect = pwt / rw - k * m * g - 0.5 * rho * cw_a * v * v;
        let r = rates(&sys, &[m * v], &u, 0.0)[0];
        assert!(close(r, expect), "{r} vs {expect}");
    }
}

#[test]
fn fig5_cell_gives_eq_3() {
    let sys = derive(&models::fig5_cell()).unwrap();
    assert_eq!(sys.states.len(), 1);
    let cell = models::table_ii();
    let mut rng = Lcg(12);
    for _ in 0..50 {
        let (w, tp, tc) = (
            rng.range(-300.0, 300.0),
            rng.range(-500.0, 500.0),
            rng.range(-500.0, 500.0),
        );
        let r = rates(&sys, &[cell.inertia * w], &[tp, tc], 0.0)[0];
        // J_cell·ω̇ = e(PWT) − e(R1cell) − Se2cell
        assert!(close(r, tp - cell.loss * w - tc));
    }
}

#[test]
fn fig8b_merges_j1_into_the_cell_inertia() {
    let g = models::fig8b_dc_machine();
    let c = assign(&g);
    let j1 = g.find_element("J1").unwrap();
    assert_eq!(c.storage_causality(j1), Some(StorageCausality::Derivative));
    assert_eq!(c.derivative[0].root, g.find_element("I1cell").unwrap());
    let sys = derive(&g).unwrap();
    assert_eq!(sys.states.len(), 2, "I1cell.p and Ls.p");
    let (_, into, eq) = &sys.merged[0].into[0];
    assert_eq!(into, "I1cell");
    let v = sys.point(&[0.0, 0.0], &[0.0], 0.0);
    // Table III: combined inertia 0.06 kg·m², resistive torque 1.6 N·m
    // at the rated 188.5 rad/s.
    let (j1, rm, ls) = (0.06, 1.6 / 188.5, 0.01);
    let cell = models::table_ii();
    let (jc, rc) = (cell.inertia, cell.loss);
    assert!(close(sys.pool().eval(*eq, &v), jc + j1));
    // The power of Se1 goes through GY1 to the shaft (the paper's text):
    // shaft (J_cell + J1)·ω̇ = T_pwt + K_T·i − (R_cell + Rm)·ω, winding
    // Ls·di/dt = V − Rs·i − K_T·ω (the back-EMF opposes the supply).
    let mut rng = Lcg(13);
    for _ in 0..30 {
        let (w, i, tp) = (
            rng.range(-100.0, 100.0),
            rng.range(-50.0, 50.0),
            rng.range(-200.0, 200.0),
        );
        let r = rates(&sys, &[jc * w, ls * i], &[tp], 0.0);
        let w_dot = (tp + 0.56 * i - (rc + rm) * w) / (jc + j1);
        assert!(close(r[0], jc * w_dot), "{} vs {}", r[0], jc * w_dot);
        assert!(close(r[1], 125.0 - 0.5 * i - 0.56 * w), "{}", r[1]);
    }
}

#[test]
fn fig9_compliance_is_derivative_until_the_powertrain_inertia_is_added() {
    let g = models::fig9_extended_cell();
    let c = assign(&g);
    let cc = g.find_element("C_cell").unwrap();
    assert_eq!(c.storage_causality(cc), Some(StorageCausality::Derivative));
    let j1 = g.find_element("J1").unwrap();
    assert_eq!(
        c.storage_causality(j1),
        Some(StorageCausality::Derivative),
        "J1 too, as the paper says"
    );
    let root = c.derivative.iter().find(|d| d.element == cc).unwrap().root;
    assert_eq!(g.element(root).name, "PWT");
    match derive(&g) {
        Err(EquationError::DerivativeOfInput {
            element,
            kind,
            input,
            ..
        }) => {
            assert_eq!(
                (element.as_str(), kind, input.as_str()),
                ("C_cell", ElementKind::C, "T_pwt")
            );
        }
        other => panic!("expected the derivative-of-input error, got {other:?}"),
    }
    let g = models::fig9_fixed();
    let c = assign(&g);
    let cc = g.find_element("C_cell").unwrap();
    assert_eq!(c.storage_causality(cc), Some(StorageCausality::Integral));
    // J1 still moves rigidly with the cell inertia and merges with it.
    let names: Vec<&str> = c
        .derivative
        .iter()
        .map(|d| g.element(d.element).name.as_str())
        .collect();
    assert_eq!(names, ["J1"]);
    assert_eq!(derive(&g).unwrap().states.len(), 4);
}
