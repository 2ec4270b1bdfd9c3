//! The road model against closed forms: coasting under drag, standing
//! still, brakes that only dissipate, coastdown coefficients.

use bondcell_sim::{Method, Plant, Simulation};
use bondcell_spec::{paper_hev, RoadLoad, VehicleSpec};
use bondcell_vehicle::{initial_state, powertrain, road_force};

/// Set the plant's inputs by name, the others zero.
fn set(p: &mut Plant, values: &[(&str, f64)]) {
    let mut u = vec![0.0; p.input_names().len()];
    for (name, x) in values {
        u[p.input_index(name).unwrap()] = *x;
    }
    p.set_inputs(&u).unwrap();
}

fn plant(v: &VehicleSpec) -> Plant {
    let sys = bondcell_equations::derive(&powertrain(v).unwrap()).unwrap();
    let mut p = Plant::builder(&sys)
        .outputs(&["car.f", "brakes.e", "brakes.f"])
        .build()
        .unwrap();
    set(&mut p, &[("gear_ratio", v.transmission.gear_ratios[0])]);
    p
}

fn x0(p: &Plant, v: &VehicleSpec, speed: f64) -> Vec<f64> {
    initial_state(v, p, speed).unwrap()
}

#[test]
fn coasting_against_drag_alone_follows_the_closed_form() {
    // M·v' = −c·v² → v(t) = v0 / (1 + c·v0·t/M).
    let c = 0.48;
    let mut vehicle = paper_hev();
    vehicle.road_load = RoadLoad::Coastdown { a: 0.0, b: 0.0, c };
    let p = plant(&vehicle);
    let x = x0(&p, &vehicle, 30.0);
    let mut sim = Simulation::new(p, Method::dopri5(1e-10, 1e-10), 0.0, &x).unwrap();
    let trace = sim.run(120.0, 10.0, &mut []).unwrap();
    let v = trace.column("car.f").unwrap();
    for (t, vk) in trace.time.iter().zip(&v) {
        let exact = 30.0 / (1.0 + c * 30.0 * t / vehicle.body.test_mass);
        assert!(
            (vk - exact).abs() < 1e-7 * exact,
            "t = {t}: {vk} vs {exact}"
        );
    }
}

#[test]
fn rolling_resistance_never_pushes_a_car_at_rest() {
    let vehicle = paper_hev();
    let p = plant(&vehicle);
    let x = x0(&p, &vehicle, 0.0);
    let mut sim = Simulation::new(p, Method::dopri5(1e-9, 1e-12), 0.0, &x).unwrap();
    let trace = sim.run(100.0, 10.0, &mut []).unwrap();
    assert!(trace.column("car.f").unwrap().iter().all(|v| *v == 0.0));
    // And a car rolling slowly comes to rest without reversing.
    let p = plant(&vehicle);
    let x = x0(&p, &vehicle, 0.5);
    let mut sim = Simulation::new(p, Method::dopri5(1e-9, 1e-12), 0.0, &x).unwrap();
    let trace = sim.run(30.0, 0.5, &mut []).unwrap();
    let v = trace.column("car.f").unwrap();
    assert!(v.iter().all(|v| *v >= -1e-12), "the car reversed");
    assert!(*v.last().unwrap() < 0.01);
}

#[test]
fn brakes_only_ever_dissipate() {
    let vehicle = paper_hev();
    let mut p = plant(&vehicle);
    set(
        &mut p,
        &[
            ("T_brake_cmd", 3000.0),
            ("gear_ratio", vehicle.transmission.gear_ratios[0]),
        ],
    );
    let x = x0(&p, &vehicle, 15.0);
    let mut sim = Simulation::new(p, Method::dopri5(1e-9, 1e-12), 0.0, &x).unwrap();
    let trace = sim.run(20.0, 0.05, &mut []).unwrap();
    let (e, f, v) = (
        trace.column("brakes.e").unwrap(),
        trace.column("brakes.f").unwrap(),
        trace.column("car.f").unwrap(),
    );
    for k in 0..e.len() {
        assert!(
            e[k] * f[k] >= -1e-12,
            "brake power {} at sample {k}",
            e[k] * f[k]
        );
        assert!(v[k] >= -1e-9, "the brakes drove the car backwards");
    }
    // Above the brake's fade (wheel speed ≫ 2 rad/s): 3000 N·m at r_w plus
    // rolling resistance and drag take M (Table I: 1300 kg at 0.32 m) from
    // 15 to 3 m/s in M·∫dv/F(v). Drag is small here; bound it between with
    // and without.
    let reached = trace
        .time
        .iter()
        .zip(&v)
        .find(|(_, v)| **v < 3.0)
        .map(|(t, _)| *t)
        .unwrap();
    let (a, _, c) = vehicle.road_coefficients();
    let (m, rw) = (vehicle.body.test_mass, vehicle.body.wheel_radius);
    let f_min = 3000.0 / rw + a * (3.0 / vehicle.standstill_speed).tanh();
    let slowest = m * 12.0 / f_min;
    let fastest = m * 12.0 / (f_min + c * 15.0 * 15.0);
    assert!(
        reached >= fastest - 0.05 && reached <= slowest + 0.05,
        "3 m/s at {reached} s, expected in [{fastest}, {slowest}]"
    );
    assert!(*v.last().unwrap() < 0.05, "the car stops");
}

#[test]
fn coastdown_coefficients_convert_from_imperial() {
    // EPA test car list, 2016 Toyota Prius: 24.153 lbf, 0.33502 lbf/mph, 0.014096 lbf/mph².
    let v = bondcell_spec::load_vehicle_text(
        "prius.toml",
        bondcell_spec::PAPER_HEV,
        &[
            "road_load.a=24.153 lbf",
            "road_load.b=0.33502 lbf/mph",
            "road_load.c=0.014096 lbf/mph^2",
        ],
    )
    .unwrap()
    .spec;
    let RoadLoad::Coastdown { a, b, c } = v.road_load else {
        panic!("the overrides switch the road load to the coastdown form")
    };
    assert!((a - 107.438).abs() < 1e-3);
    assert!((b - 3.3336).abs() < 1e-3);
    assert!((c - 0.31375).abs() < 1e-4);
    // Cross-check C against the definition: 1 mph = 0.44704 m/s.
    let c_direct = 0.014096 * 4.44822 / (0.44704 * 0.44704);
    assert!((c - c_direct).abs() < 1e-4 * c_direct);
}

#[test]
fn the_physical_road_equals_its_coastdown_form() {
    let physical = paper_hev();
    let (a, b, c) = physical.road_coefficients();
    let mut coast = paper_hev();
    coast.road_load = RoadLoad::Coastdown { a, b, c };
    for speed in [0.0, 0.3, 5.0, 20.0, 33.3] {
        assert_eq!(road_force(&physical, speed), road_force(&coast, speed));
    }
    assert!((a - 0.013 * 1300.0 * 9.8).abs() < 1e-12 && (c - 0.48).abs() < 1e-12);
}
