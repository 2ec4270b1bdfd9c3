//! The derived control law against eq. (5), written out by hand, and its
//! response to changes of the road model.

use bondcell_cell::{cell_for_law, derive_law, road_for_law};
use bondcell_graph::{ElementKind as K, GraphBuilder, LawText as L, SignalText as S};
use bondcell_spec::{paper_cell, paper_hev, CellLoss, VehicleSpec};
use bondcell_vehicle::add_road;

fn cell() -> bondcell_graph::BondGraph {
    cell_for_law(&paper_cell(), paper_hev().body.wheel_radius).unwrap()
}

struct Lcg(u64);
impl Lcg {
    fn next(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// Table II's `(J_cell, R1cell)`, from cells/paper_cell.toml.
fn table_ii() -> (f64, f64) {
    let c = paper_cell();
    match c.machine.loss {
        CellLoss::Viscous(r) => (c.machine.inertia, r),
        other => panic!("Table II's loss is viscous, not {other:?}"),
    }
}

/// Table I's `M·r_w²`, the car's inertia at the wheel shaft.
fn car_at_the_shaft() -> f64 {
    let b = paper_hev().body;
    b.test_mass * b.wheel_radius * b.wheel_radius
}

/// eq. (5) written out by hand with the road model's laws, F_road =
/// A·tanh(v/v0) + C·v·|v| (the road of `car`).
fn eq5_for(car: &VehicleSpec, e: f64, w: f64, j_veh: f64, grade_force: f64) -> f64 {
    let (j, r) = table_ii();
    let (a, _, c) = car.road_coefficients();
    let rw = car.body.wheel_radius;
    let v = rw * w;
    let f_road = a * (v / car.standstill_speed).tanh() + c * v * v.abs() + grade_force;
    e * (1.0 - j / j_veh) - r * w + (j / j_veh) * rw * f_road
}

/// eq. (5) for the paper's car.
fn eq5(e: f64, w: f64, j_veh: f64, grade_force: f64) -> f64 {
    eq5_for(&paper_hev(), e, w, j_veh, grade_force)
}

#[test]
fn the_derived_law_is_eq_5() {
    let v = paper_hev();
    let law = derive_law(
        &road_for_law(&v).unwrap(),
        "shaft",
        &cell(),
        "PWT",
        "T_pwt",
        "T_cell",
    )
    .unwrap();
    let j_veh = car_at_the_shaft();
    let mut rng = Lcg(7);
    for _ in 0..200 {
        let (w, e) = (rng.next(-150.0, 400.0), rng.next(-2000.0, 2000.0));
        let grade = law.other_inputs.iter().map(|_| 0.0).collect::<Vec<_>>();
        let got = law.eval(w, e, &grade);
        let want = eq5(e, w, j_veh, 0.0);
        assert!(
            (got - want).abs() <= 1e-9 * want.abs().max(1.0),
            "ω {w}, e {e}: {got} vs {want}"
        );
    }
    let text = law.display(bondcell_expr::Notation::Text, "T_cell");
    // Printed in eq. (5)'s form, J_veh = M·r_w²: T_pwt − R·ω −
    // J·(T_pwt/r_w − F_road)/(M·r_w), no nested reciprocals (it printed
    // `omega/(1/M/r_w)/M` and `…/(-1/J_cell)` before).
    assert_eq!(
        text,
        "T_cell = T_pwt - omega*R_cell - J_cell*(T_pwt/r_w - F_B*omega*r_w - F_A*tanh(omega*r_w/v0) \
         - M*g*sin(atan(grade)) - abs(omega*r_w)*F_C*omega*r_w)/(M*r_w)"
    );
    assert!(!text.contains("(1/") && !text.contains("/(-"), "{text}");
    assert!(
        text.starts_with("T_cell = ") && text.contains("T_pwt") && text.contains("omega"),
        "{text}"
    );
}

#[test]
fn a_grade_enters_the_law() {
    let v = paper_hev();
    let law = derive_law(
        &road_for_law(&v).unwrap(),
        "shaft",
        &cell(),
        "PWT",
        "T_pwt",
        "T_cell",
    )
    .unwrap();
    assert_eq!(law.other_inputs.len(), 1, "the road's grade input");
    let j_veh = car_at_the_shaft();
    for grade in [0.0, 0.05, -0.08] {
        let force = v.body.test_mass * v.body.gravity * f64::atan(grade).sin();
        let got = law.eval(50.0, 300.0, &[grade]);
        assert!(
            (got - eq5(300.0, 50.0, j_veh, force)).abs() < 1e-9,
            "grade {grade}"
        );
    }
}

#[test]
fn a_second_inertia_on_the_road_changes_the_law() {
    // A wheel inertia Jw on the wheel shaft: it merges with the car's mass,
    // and the law sees J_veh = M·r² + Jw.
    let v = paper_hev();
    let jw = 4.0;
    let mut g = GraphBuilder::new();
    g.parameter("Jw", jw);
    g.signal("T_pwt", S::Input);
    g.element(K::MSe, "PWT", L::value("T_pwt"))
        .element(K::One, "wheel", L::None)
        .element(K::I, "wheels", L::value("Jw"));
    g.bond("PWT", "wheel").bond("wheel", "wheels");
    add_road(&mut g, &v, "wheel");
    let road = g.build().unwrap();
    let law = derive_law(&road, "shaft", &cell(), "PWT", "T_pwt", "T_cell").unwrap();
    let j_veh = car_at_the_shaft() + jw;
    let mut rng = Lcg(9);
    for _ in 0..100 {
        let (w, e) = (rng.next(0.0, 300.0), rng.next(-1000.0, 1000.0));
        let got = law.eval(w, e, &[0.0]);
        let want = eq5(e, w, j_veh, 0.0);
        assert!(
            (got - want).abs() <= 1e-9 * want.abs().max(1.0),
            "{got} vs {want}"
        );
    }
}

#[test]
fn a_cell_heavier_than_the_vehicle_still_has_a_law() {
    // "Inertial loads of any magnitude": J_cell > M·r² makes 1 − J/J_veh < 0.
    let mut light = paper_hev();
    light.body.test_mass = 1.0;
    let law = derive_law(
        &road_for_law(&light).unwrap(),
        "shaft",
        &cell(),
        "PWT",
        "T_pwt",
        "T_cell",
    )
    .unwrap();
    let rw = light.body.wheel_radius;
    let j_veh = rw * rw;
    assert!(table_ii().0 > j_veh, "the cell outweighs a 1 kg car");
    let got = law.eval(10.0, 100.0, &[0.0]);
    let want = eq5_for(&light, 100.0, 10.0, j_veh, 0.0);
    assert!((got - want).abs() < 1e-9, "{got} vs {want}");
}

#[test]
fn errors_name_the_problem() {
    let v = paper_hev();
    let road = road_for_law(&v).unwrap();
    let cell = cell();
    assert!(derive_law(&road, "nope", &cell, "PWT", "T_pwt", "T_cell")
        .unwrap_err()
        .to_string()
        .contains("no bond `nope`"));
    assert!(derive_law(&road, "shaft", &cell, "PWT", "T_pwt", "T_x")
        .unwrap_err()
        .to_string()
        .contains("T_x"));
}
