//! The power-split and series files: what they read, and what they refuse
//! with its place.

use bondcell_spec::{load_vehicle_text, shipped, Architecture, SHIPPED_VEHICLES};

fn prius() -> &'static str {
    shipped(SHIPPED_VEHICLES, "prius_2004").unwrap().text
}

fn refused(text: &str, set: &[&str]) -> String {
    load_vehicle_text("prius.toml", text, set)
        .expect_err("refused")
        .to_string()
}

#[test]
fn the_prius_reads_as_a_power_split_with_the_toyota_set() {
    let v = load_vehicle_text("prius.toml", prius(), &[]).unwrap().spec;
    assert_eq!(v.architecture, Architecture::PowerSplit);
    let set = v.planetary.unwrap();
    assert_eq!((set.sun_teeth, set.ring_teeth), (30.0, 78.0));
    // Willis: the carrier at 2333 rpm, the sun at 6500 rpm: ring 730 rpm.
    let rpm = std::f64::consts::PI / 30.0;
    let ring = (3.6 * 2333.0 * rpm - 6500.0 * rpm) / 2.6;
    assert!((set.carrier_speed(6500.0 * rpm, ring) / rpm - 2333.0).abs() < 1e-9);
    assert!((set.sun_speed(2333.0 * rpm, ring) / rpm - 6500.0).abs() < 1e-9);
    let mg1 = v.generator.unwrap();
    assert!((mg1.max_speed / rpm - 10_000.0).abs() < 1e-9);
    assert!(v.control.energy.is_some());
}

#[test]
fn a_ring_no_larger_than_its_sun_is_refused_at_its_table() {
    let msg = refused(prius(), &["planetary.ring_teeth=30"]);
    assert!(
        msg.contains("ring_teeth") && msg.contains("sun_teeth"),
        "{msg}"
    );
}

#[test]
fn a_planetary_set_on_a_parallel_car_is_refused() {
    let msg = refused(prius(), &["architecture=parallel"]);
    assert!(msg.contains("[planetary]"), "{msg}");
}

#[test]
fn an_engine_off_power_above_its_on_power_is_refused() {
    let msg = refused(
        prius(),
        &["controller.energy_management.engine_off_power=20 kW"],
    );
    assert!(msg.contains("hysteresis"), "{msg}");
}

#[test]
fn a_thermostat_on_a_power_split_is_refused() {
    let msg = refused(
        prius(),
        &["controller.energy_management.engine_operation=thermostat"],
    );
    assert!(msg.contains("series"), "{msg}");
}

#[test]
fn a_power_split_without_energy_management_is_refused() {
    let text = prius().replace("[controller.energy_management]", "[controller.unused]");
    let msg = refused(&text, &[]);
    assert!(msg.contains("energy_management"), "{msg}");
}
