//! Every file of `models/` loads, builds and has the graph it describes.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use bondcell_graph::{ElementKind, Law};
use bondcell_lang::{load, render_all, Model, SourceFile};

fn models_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models")
}

fn all_model_files() -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut dirs = vec![models_dir()];
    while let Some(d) = dirs.pop() {
        for entry in std::fs::read_dir(&d).expect("models/ exists") {
            let p = entry.expect("readable").path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|e| e == "bg") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

fn load_file(rel: &str) -> Model {
    let path = models_dir().join(rel);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{rel}: {e}"));
    match load(rel, &text) {
        Ok(m) => m,
        Err(d) => panic!(
            "{rel} does not load:\n{}",
            render_all(&SourceFile::new(rel, text.as_str()), &d)
        ),
    }
}

fn count(m: &Model, kind: ElementKind) -> usize {
    m.graph.elements_of(kind).count()
}

fn element_names(m: &Model) -> BTreeSet<String> {
    m.graph.elements().map(|(_, e)| e.name.clone()).collect()
}

/// (elements, bonds) expected for each file.
const EXPECTED: [(&str, usize, usize); 19] = [
    ("fig1.bg", 11, 10),
    ("fig3_road.bg", 8, 7),
    ("fig5_cell.bg", 5, 4),
    ("fig8b_dc_machine.bg", 9, 8),
    ("fig9_extended_cell.bg", 14, 13),
    ("fig9_fixed.bg", 15, 14),
    ("road.bg", 8, 7),
    ("cell_motor.bg", 9, 8),
    ("engine_map.bg", 4, 3),
    ("reference/mass_spring_damper.bg", 5, 4),
    ("reference/two_inertias.bg", 5, 4),
    ("reference/rigid_gear.bg", 7, 6),
    ("reference/resistive_loop.bg", 8, 7),
    ("reference/dc_motor.bg", 8, 7),
    ("reference/parallel_rc_source.bg", 4, 3),
    ("reference/inertia_emulation.bg", 4, 3),
    ("reference/pi_cruise.bg", 4, 3),
    ("reference/filtered_sensor.bg", 3, 2),
    ("reference/sampled_cruise.bg", 4, 3),
];

#[test]
fn every_model_file_loads_without_warnings_and_is_listed() {
    let files = all_model_files();
    assert_eq!(
        files.len(),
        EXPECTED.len(),
        "a file in models/ is missing from EXPECTED: {files:?}"
    );
    for path in files {
        let rel = path
            .strip_prefix(models_dir())
            .expect("under models/")
            .to_string_lossy()
            .replace('\\', "/");
        let m = load_file(&rel);
        assert!(
            m.warnings.is_empty(),
            "{rel}:\n{}",
            render_all(&m.source, &m.warnings)
        );
        let &(_, elements, bonds) = EXPECTED
            .iter()
            .find(|(f, _, _)| *f == rel)
            .unwrap_or_else(|| panic!("{rel} not in EXPECTED"));
        assert_eq!(
            (m.graph.element_count(), m.graph.bond_count()),
            (elements, bonds),
            "{rel}"
        );
        // Every element and bond knows where it was declared.
        assert!(m.graph.elements().all(|(_, e)| e.origin.is_some()), "{rel}");
        assert!(m.graph.bonds().all(|(_, b)| b.origin.is_some()), "{rel}");
    }
}

#[test]
fn fig1_two_masses() {
    let m = load_file("fig1.bg");
    assert_eq!(count(&m, ElementKind::I) + count(&m, ElementKind::C), 4);
    assert_eq!(count(&m, ElementKind::R), 2);
    assert_eq!(
        (count(&m, ElementKind::Zero), count(&m, ElementKind::One)),
        (1, 3)
    );
    // The 0-junction makes the speed difference: v1 in, v12 and v2 out.
    let g = &m.graph;
    let j = g.find_element("j12").unwrap();
    let ends: Vec<(String, String)> = g
        .element(j)
        .bonds
        .iter()
        .map(|&b| {
            (
                g.element(g.bond(b).tail).name.clone(),
                g.element(g.bond(b).head).name.clone(),
            )
        })
        .collect();
    assert_eq!(
        ends,
        [
            ("v1".into(), "j12".into()),
            ("j12".into(), "v12".into()),
            ("j12".into(), "v2".into())
        ]
    );
}

#[test]
fn fig3_road_table_one() {
    let m = load_file("fig3_road.bg");
    assert_eq!(m.parameter("M"), Some(1300.0));
    assert_eq!(m.parameter("r_w"), Some(0.32));
    assert_eq!(m.unit("rho"), Some("kg/m^3"));
    assert_eq!(m.unit("T_pwt"), Some("N*m"));
    assert_eq!(
        m.inputs.iter().map(|i| i.name.as_str()).collect::<Vec<_>>(),
        ["T_pwt"]
    );
    let g = &m.graph;
    // TF2 takes power in from the wheel (port 1) and gives it to the body.
    let tf = g.element(g.find_element("TF2").unwrap());
    assert!(matches!(tf.law, Law::Modulus(_)));
    assert_eq!(g.element(g.bond(tf.bonds[0]).tail).name, "wheel");
    assert_eq!(g.element(g.bond(tf.bonds[1]).head).name, "body");
    for r in ["R1", "R2"] {
        assert!(
            matches!(g.element(g.find_element(r).unwrap()).law, Law::Effort(_)),
            "{r}"
        );
    }
    // The slope source is loaded by the body (power into Se2).
    let se2 = g.find_element("Se2").unwrap();
    assert_eq!(g.bond(g.element(se2).bonds[0]).head, se2);
}

#[test]
fn fig5_cell_eq3() {
    let m = load_file("fig5_cell.bg");
    let g = &m.graph;
    let cell = g.find_element("cell").unwrap();
    assert_eq!(g.element(cell).kind, ElementKind::One);
    // PWT drives the junction; I1cell, R1cell and MSe5 take power from it:
    // J_cell·ω̇ = e(PWT) − e(R1cell) − e(MSe5).
    for (name, into_cell) in [
        ("PWT", true),
        ("I1cell", false),
        ("R1cell", false),
        ("MSe5", false),
    ] {
        let id = g.find_element(name).unwrap();
        let b = g.bond(g.element(id).bonds[0]);
        assert_eq!(b.head == cell, into_cell, "{name}");
    }
    assert_eq!(m.parameter("J_cell"), Some(0.252));
    assert_eq!(m.inputs.len(), 2);
    assert!(m.signals.iter().any(|s| s.name == "T_ctrl"));
}

#[test]
fn fig8b_and_fig9_declaration_order_keeps_the_cell_state() {
    for f in [
        "fig8b_dc_machine.bg",
        "fig9_extended_cell.bg",
        "fig9_fixed.bg",
    ] {
        let m = load_file(f);
        let g = &m.graph;
        let (i1, j1) = (
            g.find_element("I1cell").unwrap(),
            g.find_element("J1").unwrap(),
        );
        assert!(i1 < j1, "{f}: I1cell must come before J1");
        assert_eq!(count(&m, ElementKind::GY), 1, "{f}");
        let rm = m.parameter("Rm_val").unwrap();
        assert!((rm - 1.6 / 188.5).abs() < 1e-15, "{f}");
    }
    let fixed = load_file("fig9_fixed.bg");
    let ext = load_file("fig9_extended_cell.bg");
    let extra: Vec<String> = element_names(&fixed)
        .difference(&element_names(&ext))
        .cloned()
        .collect();
    assert_eq!(extra, ["J_pwt"]);
}

#[test]
fn reference_values() {
    let m = load_file("reference/parallel_rc_source.bg");
    let c1 = m.graph.find_element("C1").unwrap();
    assert_eq!(m.initial_state(c1), 1.0);
    assert_eq!(m.initial_states.len(), 1);
    let m = load_file("reference/rigid_gear.bg");
    assert_eq!(m.parameter("ratio"), Some(0.5));
    let m = load_file("reference/inertia_emulation.bg");
    let jx = m.parameter("Jx").unwrap();
    assert!((jx - (1300.0 * 0.32 * 0.32 - 0.252)).abs() < 1e-9);
    assert_eq!(count(&m, ElementKind::MSe), 2);
    let m = load_file("reference/resistive_loop.bg");
    assert_eq!(count(&m, ElementKind::R), 3);
    let m = load_file("reference/dc_motor.bg");
    assert_eq!(count(&m, ElementKind::GY), 1);
}

/// `road.bg` is `fig3_road.bg` with the road inside instance `car`.
#[test]
fn road_fragment_is_fig3() {
    let flat = load_file("fig3_road.bg");
    let inst = load_file("road.bg");
    let expected: BTreeSet<String> = element_names(&flat)
        .into_iter()
        .map(|n| if n == "PWT" { n } else { format!("car.{n}") })
        .collect();
    assert_eq!(element_names(&inst), expected);
    assert_eq!(inst.graph.bond_count(), flat.graph.bond_count());
    assert_eq!(
        endpoints(&inst),
        endpoints(&flat)
            .into_iter()
            .map(|(a, b)| (prefixed(&a, "PWT", "car."), prefixed(&b, "PWT", "car.")))
            .collect()
    );
    for p in ["M", "r_w", "k", "g", "rho", "Cw", "A", "alpha", "v0"] {
        assert_eq!(
            inst.parameter(&format!("car.{p}")),
            flat.parameter(p),
            "{p}"
        );
    }
    assert_eq!(inst.instances.len(), 1);
    assert_eq!(inst.unit("car.M"), Some("kg"));
}

/// `cell_motor.bg` is `fig8b_dc_machine.bg` with the machine inside `motor`.
#[test]
fn cell_motor_fragment_is_fig8b() {
    let flat = load_file("fig8b_dc_machine.bg");
    let inst = load_file("cell_motor.bg");
    let rename = |n: &str| match n {
        "I1cell" => n.to_string(),
        "shaft" => "motor.w".to_string(),
        _ => format!("motor.{n}"),
    };
    let expected: BTreeSet<String> = element_names(&flat).iter().map(|n| rename(n)).collect();
    assert_eq!(element_names(&inst), expected);
    let flat_ends: BTreeSet<(String, String)> = endpoints(&flat)
        .into_iter()
        .map(|(a, b)| (rename(&a), rename(&b)))
        .collect();
    // The fragment bonds the shaft to I1cell from outside: same pairs.
    assert_eq!(endpoints(&inst), flat_ends);
    let (i1, j1) = (
        inst.graph.find_element("I1cell").unwrap(),
        inst.graph.find_element("motor.J1").unwrap(),
    );
    assert!(i1 < j1);
}

fn prefixed(n: &str, keep: &str, prefix: &str) -> String {
    if n == keep {
        n.to_string()
    } else {
        format!("{prefix}{n}")
    }
}

fn endpoints(m: &Model) -> BTreeSet<(String, String)> {
    let g = &m.graph;
    g.bonds()
        .map(|(_, b)| {
            (
                g.element(b.tail).name.clone(),
                g.element(b.head).name.clone(),
            )
        })
        .collect()
}
