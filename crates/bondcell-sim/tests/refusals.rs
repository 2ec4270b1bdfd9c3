//! Settings a user can get wrong are refused with a typed error that
//! names the cause and the values given.

use bondcell_equations::derive;
use bondcell_graph::{BondGraph, GraphBuilder, SignalText as S};
use bondcell_sim::{
    linearize, period_map, Controller, Method, Plant, SimError, Simulation, StateSpace,
};

#[allow(dead_code)] // only the car of `common` is used here
mod common;

/// The car of `common` pushed by an input `F`, with `v` as output.
fn car() -> Plant {
    let mut b = GraphBuilder::new();
    b.parameter("m", 1000.0).parameter("b_d", 50.0);
    b.signal("F", S::Input);
    common::driven_car(&mut b);
    let g: BondGraph = b.build().unwrap();
    let sys = derive(&g).unwrap();
    let mut plant = Plant::new(&sys, &[], &["car.f"]).unwrap();
    plant.set_inputs(&[1.0]).unwrap();
    plant
}

/// The car under a force sampled every `T`, and a second sample every `T2`.
fn sampled_car(t2: f64) -> Plant {
    let mut b = GraphBuilder::new();
    b.parameter("m", 1000.0)
        .parameter("b_d", 50.0)
        .parameter("T", 0.1)
        .parameter("T2", t2);
    b.signal("v", S::Flow("car".into()))
        .signal("F", S::sampled("100 - 10*v", "T", "0"))
        .signal("w", S::sampled("v", "T2", "0"));
    common::driven_car(&mut b);
    let sys = derive(&b.build().unwrap()).unwrap();
    Plant::new(&sys, &[], &[]).unwrap()
}

const DOPRI: Method = Method::Dopri5 {
    rtol: 1e-9,
    atol: 1e-12,
    h_max: 0.1,
};

#[test]
fn methods_with_bad_steps_or_tolerances_are_refused() {
    let err = Simulation::new(car(), Method::Rk4 { h: -0.1 }, 0.0, &[0.0]).unwrap_err();
    assert!(
        matches!(err, SimError::StepNotPositive { method: "rk4", h } if h == -0.1),
        "{err:?}"
    );
    assert!(err.to_string().contains("-0.1"), "{err}");
    let err = Simulation::new(
        car(),
        Method::Stiff {
            rtol: 0.0,
            atol: 1e-9,
            h_max: 1.0,
        },
        0.0,
        &[0.0],
    )
    .unwrap_err();
    assert!(
        matches!(err, SimError::ToleranceNotPositive { method: "stiff", rtol, atol } if rtol == 0.0 && atol == 1e-9),
        "{err:?}"
    );
    let err = Simulation::new(
        car(),
        Method::Dopri5 {
            rtol: 1e-6,
            atol: 1e-9,
            h_max: -1.0,
        },
        0.0,
        &[0.0],
    )
    .unwrap_err();
    assert!(
        matches!(err, SimError::LargestStepNotPositive { method: "dopri5", h_max } if h_max == -1.0),
        "{err:?}"
    );
}

#[test]
fn bad_start_states_are_refused() {
    let err = Simulation::new(car(), DOPRI, 0.0, &[0.0, 1.0]).unwrap_err();
    assert!(
        matches!(
            err,
            SimError::Length {
                what: "initial values",
                given: 2,
                expected: 1,
                ..
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("car.p"), "{err}");
    let err = Simulation::new(car(), DOPRI, 0.0, &[f64::NAN]).unwrap_err();
    assert!(
        matches!(&err, SimError::InitialNotFinite { state, value } if state == "car.p" && value.is_nan()),
        "{err:?}"
    );
    let mut sim = Simulation::new(car(), DOPRI, 0.0, &[0.0]).unwrap();
    let err = sim.set_state(&[]).unwrap_err();
    assert!(
        matches!(
            err,
            SimError::Length {
                what: "state values",
                given: 0,
                expected: 1,
                ..
            }
        ),
        "{err:?}"
    );
}

#[test]
fn stepping_by_hand_is_refused_where_it_cannot_go() {
    let mut sim = Simulation::new(car(), DOPRI, 0.0, &[0.0]).unwrap();
    let err = sim.step().unwrap_err();
    assert!(
        matches!(err, SimError::NoStopTime { method: "dopri5" }),
        "{err:?}"
    );
    sim.set_stop_time(1.0).unwrap();
    sim.step().unwrap();
    let err = sim.set_stop_time(-1.0).unwrap_err();
    assert!(
        matches!(err, SimError::StopBeforeNow { stop, now } if stop == -1.0 && now > 0.0),
        "{err:?}"
    );
    let err = sim.interpolate(5.0).unwrap_err();
    assert!(
        matches!(err, SimError::OutsideStep { t, start, end } if t == 5.0 && start == 0.0 && end > 0.0),
        "{err:?}"
    );
}

struct Every(f64);

impl Controller for Every {
    fn period(&self) -> f64 {
        self.0
    }
    fn update(&mut self, _t: f64, _y: &[f64], _u: &mut [f64]) {}
}

#[test]
fn controllers_with_bad_periods_are_refused() {
    let mut sim = Simulation::new(car(), DOPRI, 0.0, &[0.0]).unwrap();
    let err = sim.run(1.0, 0.1, &mut [&mut Every(0.0)]).unwrap_err();
    assert!(
        matches!(err, SimError::ControllerPeriod { period } if period == 0.0),
        "{err:?}"
    );
    let err = sim.run(10.0, 1.0, &mut [&mut Every(1e-12)]).unwrap_err();
    assert!(
        matches!(err, SimError::ControllerTooFrequent { period, span, .. } if period == 1e-12 && span == 10.0),
        "{err:?}"
    );
    assert!(err.to_string().contains("would run 1.0e13 times"), "{err}");
}

#[test]
fn a_channel_that_does_not_exist_is_refused() {
    let mut plant = car();
    let lin = linearize(&mut plant, 0.0, &[0.0], &[1.0]).unwrap();
    let err = StateSpace::channel(&lin, 1, 0).unwrap_err();
    assert!(
        matches!(
            err,
            SimError::NoChannel {
                input: 1,
                inputs: 1,
                output: 0,
                outputs: 1
            }
        ),
        "{err:?}"
    );
    let err = linearize(&mut plant, 0.0, &[0.0], &[]).unwrap_err();
    assert!(
        matches!(
            err,
            SimError::Length {
                given: 0,
                expected: 1,
                ..
            }
        ),
        "{err:?}"
    );
}

#[test]
fn period_maps_need_one_sampling_period() {
    let err = period_map(&car(), &[0.0], &[]).unwrap_err();
    assert!(matches!(err, SimError::NoSampledSignal), "{err:?}");
    let plant = sampled_car(0.2);
    let err = period_map(&plant, &[0.0], &[0.0, 0.0]).unwrap_err();
    assert!(
        matches!(&err, SimError::PeriodsDiffer { first, first_period, signal, period }
            if first == "F" && *first_period == 0.1 && signal == "w" && *period == 0.2),
        "{err:?}"
    );
    let err = period_map(&sampled_car(0.1), &[0.0], &[0.0]).unwrap_err();
    assert!(
        matches!(
            err,
            SimError::Length {
                what: "held values",
                given: 1,
                expected: 2,
                ..
            }
        ),
        "{err:?}"
    );
}
