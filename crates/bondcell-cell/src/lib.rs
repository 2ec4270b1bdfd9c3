//! The test cell of Filippa et al. (2005): a cell motor/generator with a
//! small inertia, commanded so that the powertrain feels the road and the
//! whole vehicle's inertia.
#![deny(missing_docs)]

mod coupled;
mod derive;
mod models;

pub use coupled::{
    cell_energy, cell_meters, compare, controller_config, grid_efficiency, initial_state_on_cell,
    road_target, run_compiled_on_cell, run_on_cell, CellEnergy, CellError, CellHandles, CellModel,
    CellOnly, CellOptions, CellRun, Comparison, GridPath, LimitReport, SpeedSensor,
};
pub use derive::{derive_law, ControlLaw, DeriveError};
pub use models::{add_cell, cell_for_law, powertrain_on_cell, road_for_law, LOSS_FADE_SPEED};

// The extended cell of Fig. 8 and 9 and its stability map (issue 6, item 6).
pub mod extended;
pub use extended::{
    extended_cell, simulate_step, stability_figure, stability_map, ExtendedError, ExtendedSpec,
    MapConfig, StabilityMap,
};

// The scaled-down rig of §VII, Table III (issue 6, item 7).
mod rig;
pub use rig::{
    add_induction_machine, fig11, fig12, initial_state, peak_road_power, rig_controller, rig_graph,
    rig_plant, road_graph, road_torque_along, run_rig, run_road, CellLoop, CellRecord, CurrentLoop,
    DcMachine, DriveHandles, DriveLoop, DriveRecord, InductionMachine, InverseGamma, RigConfig,
    RigEnergy, RigError, RigEstimates, RigHandles, RigMechanics, RigRun, RigSensor, RigSummary,
    Scaling, SteadyState, VoltsPerHertz, RIG_INPUTS, RIG_METERS, RIG_OUTPUTS, TRANSIENT_STEP,
    TRANSIENT_WINDOW,
};
