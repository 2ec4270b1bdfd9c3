//! The FMU files: what is in the archive, what the model description
//! says, and which models are refused.

mod common;

use bondcell_fmu::{ExportError, Kind};

/// The values of attribute `name` in `xml`, in order.
fn attrs<'a>(xml: &'a str, name: &str) -> Vec<&'a str> {
    let key = format!(" {name}=\"");
    xml.match_indices(&key)
        .map(|(i, _)| {
            let rest = &xml[i + key.len()..];
            &rest[..rest.find('"').unwrap()]
        })
        .collect()
}

#[test]
fn every_sound_model_exports_a_complete_archive() {
    for rel in common::sound_models() {
        let fmu = common::export(&rel, Kind::Both, None);
        let s = &fmu.sources;
        let bytes = fmu.to_bytes().unwrap();
        let entries = bondcell_fmu::zip::read(&bytes).unwrap();
        let names: Vec<&str> = entries.iter().map(|(n, _)| n.as_str()).collect();
        let id = &s.model_identifier;
        let bg = std::path::Path::new(&rel)
            .file_name()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        assert_eq!(
            names,
            [
                "modelDescription.xml".to_string(),
                format!("binaries/linux64/{id}.so"),
                "sources/model.c".into(),
                "sources/fmu.c".into(),
                format!("resources/{bg}"),
            ],
            "{rel}"
        );
        // The model text itself is inside.
        let text = std::fs::read(common::model_path(&rel)).unwrap();
        assert_eq!(entries[4].1, text);
        assert_eq!(&entries[1].1[..4], b"\x7fELF");

        let xml = &s.model_description;
        assert!(xml.starts_with(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription fmiVersion=\"2.0\""
        ));
        assert_eq!(attrs(xml, "guid"), [s.guid.as_str()]);
        assert!(s
            .fmu_c
            .contains(&format!("static const char bc_guid[] = \"{}\";", s.guid)));
        assert_eq!(attrs(xml, "modelIdentifier"), [id.as_str(), id.as_str()]);
        let l = &s.layout;
        assert_eq!(
            attrs(xml, "numberOfEventIndicators"),
            [l.switching.len().to_string().as_str()]
        );
        // Value references are 0, 1, 2…: the index minus one.
        let vrs: Vec<usize> = attrs(xml, "valueReference")
            .iter()
            .map(|v| v.parse().unwrap())
            .collect();
        assert_eq!(vrs, (0..vrs.len()).collect::<Vec<_>>(), "{rel}");
        let vars: Vec<&str> = xml
            .split("<ScalarVariable name=\"")
            .skip(1)
            .map(|v| &v[..v.find('"').unwrap()])
            .collect();
        assert_eq!(vars.len(), vrs.len());
        assert_eq!(vars, {
            let mut n = l.names();
            n.insert(l.params.len(), bondcell_fmu::SUBSTEP.to_string());
            n
        });
        // Each derivative points at its state.
        let derivatives = attrs(xml, "derivative");
        assert_eq!(derivatives.len(), l.states.len());
        for (k, d) in derivatives.iter().enumerate() {
            let state_index: usize = d.parse().unwrap();
            assert_eq!(vars[state_index - 1], l.states[k].name, "{rel}");
        }
        // One Unknown per output in Outputs.
        let outputs = xml.split("<Outputs>").nth(1).map_or(0, |o| {
            o.split("</Outputs>")
                .next()
                .unwrap()
                .matches("<Unknown")
                .count()
        });
        assert_eq!(
            outputs,
            l.states.len() + l.n_signals + l.sampled.len(),
            "{rel}"
        );
        // Same model, same settings: the same bytes (compiler included).
        if rel.contains("road") || rel.contains("nonlinear") {
            let again = common::export(&rel, Kind::Both, None);
            assert_eq!(again.to_bytes().unwrap(), bytes, "{rel}: not deterministic");
        }
    }
}

#[test]
fn units_and_starts_come_from_the_model_file() {
    let fmu = common::export(
        "models/reference/inertia_emulation.bg",
        Kind::CoSimulation,
        Some(5e-4),
    );
    let xml = &fmu.sources.model_description;
    assert!(xml.contains(r#"<ScalarVariable name="M" valueReference="0" causality="parameter" variability="tunable" initial="exact">"#));
    assert!(xml.contains(r#"<Real start="1300.0" unit="kg"/>"#));
    assert!(xml.contains(r#"<Unit name="kg*m^2">"#) && xml.contains(r#"<BaseUnit kg="1" m="2"/>"#));
    assert!(
        xml.contains(r#"<Unit name="rad/s^2">"#) && xml.contains(r#"<BaseUnit s="-2" rad="1"/>"#)
    );
    // Jx = M*r_w^2 - J: a calculated parameter, an initial unknown of
    // M, r_w and J (indices 1, 2, 7).
    assert!(xml.contains(r#"name="Jx" valueReference="7" description="= M*r_w^2 - J" causality="calculatedParameter" variability="tunable" initial="calculated""#));
    assert!(
        xml.contains(r#"<Unknown index="8" dependencies="1 2 7"/>"#),
        "{xml}"
    );
    assert!(xml.contains(r#"<Real start="0.0005" unit="s" min="0.0"/>"#));
    assert!(!xml.contains("<ModelExchange"));
    assert!(xml.contains(r#"variableNamingConvention="structured""#));
}

#[test]
fn models_that_check_refuses_are_refused_with_the_reason() {
    let model = common::load("models/fig9_extended_cell.bg");
    let err =
        bondcell_fmu::export(&model, &bondcell_fmu::Options::new("fig9", Kind::Both)).unwrap_err();
    match &err {
        ExportError::Equations(m) => assert!(
            m.contains("C_cell") && m.contains("derivative causality"),
            "{m}"
        ),
        other => panic!("{other:?}"),
    }
    // A model identifier that is not a C identifier.
    let model = common::load("models/reference/dc_motor.bg");
    let mut o = bondcell_fmu::Options::new("dc", Kind::Both);
    o.model_identifier = "dc-motor".into();
    assert!(matches!(
        bondcell_fmu::generate(&model, &o),
        Err(ExportError::Options(_))
    ));
    o.model_identifier = "dc".into();
    o.substep = Some(0.0);
    assert!(matches!(
        bondcell_fmu::generate(&model, &o),
        Err(ExportError::Options(_))
    ));
}

#[test]
fn a_name_that_clashes_with_the_substep_parameter_is_refused() {
    let text = "model m(x = 1)\n  param substep = 2\n  Se S = substep*x\n  1 j\n  R R = 1\n  bond S -> j -> R\n  port a = j\nend\nuse m as bondcell\nI J = 1\nbond bondcell.a -> J\n";
    let model = bondcell_lang::load("clash.bg", text).unwrap();
    let err = bondcell_fmu::generate(
        &model,
        &bondcell_fmu::Options::new("clash", Kind::CoSimulation),
    )
    .unwrap_err();
    assert!(err.to_string().contains("bondcell.substep"), "{err}");
}

#[test]
fn default_substeps_follow_the_fastest_mode() {
    for (rel, expect) in [
        ("models/road.bg", 1e-2),
        ("models/reference/mass_spring_damper.bg", 1e-2),
        ("models/fig8b_dc_machine.bg", 0.0),
        ("models/fig9_fixed.bg", 0.0),
    ] {
        let model = common::load(rel);
        let s =
            bondcell_fmu::generate(&model, &bondcell_fmu::Options::new("m", Kind::CoSimulation))
                .unwrap();
        eprintln!("{rel}: default substep {} s", s.substep);
        assert!(s.substep > 0.0 && s.substep <= 1e-2, "{rel}: {}", s.substep);
        if expect > 0.0 {
            assert_eq!(s.substep, expect, "{rel}");
        }
    }
}
