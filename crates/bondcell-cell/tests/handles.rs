//! The plants' signals are resolved once, when the model is built, into
//! typed handles; a plant without one is refused with the name it lacks.

use bondcell_cell::{
    rig_plant, CellError, CellHandles, CellModel, DriveHandles, RigConfig, RigError, RigHandles,
};
use bondcell_spec::{paper_cell, paper_hev};

#[test]
fn the_cell_model_resolves_its_handles_to_the_named_signals() {
    let model = CellModel::new(
        &paper_hev(),
        &paper_cell(),
        bondcell_sim::Backend::Interpreter,
    )
    .unwrap();
    let (p, h) = (model.plant(), model.handles());
    assert_eq!(p.input_names()[h.command], "T_cell_cmd");
    assert_eq!(p.output_names()[h.shaft_speed], "shaft.f");
    assert_eq!(p.output_names()[h.shaft_torque], "shaft.e");
    assert_eq!(p.output_names()[h.angle], "angle.q");
    assert_eq!(p.output_names()[h.machine_torque], "machine.e");
    assert_eq!(p.state_names()[h.rotor_momentum], "Jcell.p");
    assert_eq!(model.initial_state()[h.rotor_momentum], 0.0);
    assert_eq!(
        p.output_column("shaft.f"),
        Some(p.state_count() + h.shaft_speed)
    );
}

#[test]
fn a_plant_without_a_signal_is_refused_by_name() {
    let cfg = RigConfig::default();
    let plant = rig_plant(&cfg).unwrap();
    assert!(
        matches!(
            CellHandles::resolve(&plant),
            Err(CellError::MissingSignal { name: "T_cell_cmd" })
        ),
        "the rig has no cell torque command"
    );
    let h = RigHandles::resolve(&plant).unwrap();
    assert_eq!(plant.output_names()[h.drive.speed], "Jrig.f");
    assert_eq!(plant.output_names()[h.armature_current], "La.f");
    assert_eq!(plant.input_names()[h.armature_voltage], "v_a");
    let err = DriveHandles::road(&plant).unwrap_err();
    assert!(
        matches!(&err, RigError::MissingVariable { kind: "output", name, .. } if name == "shaft.f"),
        "{err:?}"
    );
}
