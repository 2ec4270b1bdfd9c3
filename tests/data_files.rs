//! Vehicles and cells from data files on the command line: the worked
//! example of the README (a car given as test mass and coastdown
//! coefficients on a cell given as inertia and a loss curve, in files and
//! with `--set`), and bad files refused with their place, exit 2.

mod common;
use common::bondcell;

fn json(args: &[&str]) -> serde_json::Value {
    let (code, out, err) = bondcell(args);
    assert_eq!(code, 0, "{args:?}: exit {code}\n{err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}):\n{out}"))
}

fn number(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("no number `{key}` in {v}"))
}

/// The README's example: the cell follows that car's road within
/// 0.01 km/h with its torque sensor, and the file form and the `--set`
/// form are one and the same run.
#[test]
fn own_car_on_own_cell_follows_its_road_from_files_and_from_set() {
    let files = json(&[
        "cell",
        "--vehicle",
        "examples/own/my_car.toml",
        "--cell",
        "examples/own/my_cell.toml",
        "--cycle",
        "udds",
        "--json",
    ]);
    assert!(
        number(&files, "max_speed_error_kmh") < 0.01,
        "{}",
        files["max_speed_error_kmh"]
    );
    assert_eq!(files["cell_limits"]["torque_limited_s"].as_f64(), Some(0.0));
    let set = json(&[
        "cell",
        "--set",
        "vehicle.test_mass=3500 lb",
        "--set",
        "road_load.a=24.153 lbf",
        "--set",
        "road_load.b=0.33502 lbf/mph",
        "--set",
        "road_load.c=0.014096 lbf/mph^2",
        "--set",
        "cell.inertia=0.5 kg m^2",
        "--set",
        "cell.loss.a=8 N",
        "--set",
        "cell.loss.b=0.05 N s/m",
        "--set",
        "cell.loss.c=0.001 N s^2/m^2",
        "--set",
        "cell.loss.at=roller",
        "--cycle",
        "udds",
        "--json",
    ]);
    for key in [
        "max_speed_error_kmh",
        "rms_speed_error_kmh",
        "rms_torque_error_nm",
    ] {
        assert_eq!(files[key], set[key], "{key}");
    }
    // The road run is that car's: the rolling term (A + B·v) took between
    // A·distance and (A + B·v_max)·distance, v_max = 91.25 km/h on UDDS.
    let lbf = 4.448_221_615_260_5;
    let (a, b) = (24.153 * lbf, 0.33502 * lbf / 0.447_04);
    let road = &files["road"];
    let d = number(road, "distance_km") * 1e3;
    let rolling = number(&road["energy_j"], "rolling");
    assert!(
        rolling > a * d && rolling < (a + b * 91.25 / 3.6) * d,
        "{rolling} J over {d} m"
    );
}

#[test]
fn vehicle_show_names_where_each_value_came_from() {
    let (code, out, err) = bondcell(&[
        "vehicle",
        "show",
        "examples/own/my_car.toml",
        "--set",
        "road_load.a=100 N",
    ]);
    assert_eq!(code, 0, "{err}");
    let line = |path: &str| {
        out.lines()
            .find(|l| l.starts_with(&format!("{path} ")))
            .unwrap_or_else(|| panic!("no {path} in\n{out}"))
            .to_string()
    };
    assert!(line("vehicle.test_mass").contains("examples/own/my_car.toml:9:"));
    assert!(line("vehicle.wheel_radius").contains("vehicles/paper_hev.toml:"));
    assert!(line("road_load.a").contains("--set road_load.a=100 N"));
    assert!(line("road_load.a").contains("100 N"));
}

#[test]
fn bad_data_files_are_refused_with_their_place_and_exit_2() {
    let dir = std::env::temp_dir().join(format!("bondcell-data-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let car = dir.join("bad_car.toml");
    std::fs::write(
        &car,
        "base = \"paper_hev\"\n[vehicle]\ntest_mass = \"-3 kg\"\nwheel_radiu = 0.3\n",
    )
    .unwrap();
    let car = car.to_string_lossy().to_string();
    let (code, out, err) = bondcell(&["vehicle", "--vehicle", &car]);
    assert_eq!(code, 2, "{out}{err}");
    assert!(err.contains(&format!("{car}:3:")), "{err}");
    assert!(
        err.contains("`vehicle.test_mass`: must be greater than zero"),
        "{err}"
    );
    assert!(err.contains("did you mean `wheel_radius`"), "{err}");
    assert!(out.is_empty(), "nothing runs: {out}");
    // A base that is neither shipped nor a file.
    let orphan = dir.join("orphan.toml");
    std::fs::write(&orphan, "base = \"no_such_car\"\n").unwrap();
    let (code, _, err) = bondcell(&["vehicle", "--vehicle", &orphan.to_string_lossy()]);
    assert_eq!(code, 2);
    assert!(
        err.contains(
            "neither a shipped vehicle (paper_hev, ford_fusion_2012, prius_2004, series_hev)"
        ),
        "{err}"
    );
    // A wrong unit in an override, on the cell.
    let (code, _, err) = bondcell(&["cell", "--set", "cell.inertia=0.3 kg"]);
    assert_eq!(code, 2);
    assert!(err.contains("--set cell.inertia=0.3 kg"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
