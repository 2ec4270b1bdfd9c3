//! The scaled-down rig of §VII (Table III, Fig. 10-12) in simulation.
//!
//! An induction machine stands in for the HEV powertrain: 2 kW, 208 V,
//! 60 Hz, 1800 rpm, under V/Hz control with a PI speed loop that follows
//! the drive cycle. A DC machine (125 V, 0.5 Ω, K = 0.56) on the same
//! shaft loads it through an armature-current PI, commanded by the test
//! cell controller (`bondcell_cellctl`, unchanged) in observer mode: the
//! powertrain torque from the encoder speed and the known armature current
//! (eq. 6), the load torque for the scaled road of Fig. 3 (eq. 5). The
//! shaft has the combined inertia 0.06 kg·m² and resistive torque
//! 1.6 N·m of Table III; both machines are limited to 2 kW.
//!
//! - [`InductionMachine`], [`DcMachine`], [`RigMechanics`]: the machines,
//!   with the circuit values Table III does not give derived and
//!   documented.
//! - [`Scaling`]: how the Table I car and the cycle map onto the rig.
//! - [`rig_graph`]: the whole rig as one bond graph (the induction machine
//!   as a synchronous-frame dq model with MGY couplings).
//! - [`DriveLoop`], [`CellLoop`], [`CurrentLoop`]: the sampled
//!   controllers (1 kHz, 1 kHz, 10 kHz).
//! - [`run_rig`]: a run, with the simple model of Fig. 12 beside it
//!   ([`run_road`]: the same drive on the scaled road of Fig. 3,
//!   [`road_graph`]) and the road's torque along the rig's own speed
//!   ([`road_torque_along`]); [`fig11`], [`fig12`]; CSV by
//!   [`RigRun::write_csv`].
//!
//! # Rates and order
//!
//! Drive (speed PI and V/Hz) 1 kHz, cell controller 1 kHz, armature-current
//! PI 10 kHz, all zero-order hold; at common instants in that order. The
//! plant is integrated by RK4 at 0.1 ms. The encoder (16 bits per turn by
//! default) is differenced at each controller's rate.
//!
//! # What it shows (UDDS, defaults; `tests/rig.rs` checks slices)
//!
//! The rig follows the scaled cycle within 0.87 km/h (17 rpm), 0.06 km/h
//! RMS; the induction machine peaks at 1992 W and the DC machine at
//! 1800 W. Against the simple model (Fig. 12) the observed torque differs
//! by 1.03 N·m RMS (13 % of the 7.8 N·m RMS torque): 2.0 N·m RMS in the
//! second after each change of the cycle's acceleration, 0.66 N·m
//! elsewhere; the largest differences (7-11 N·m) half a second into each
//! launch, where eq. 5 with the lagging observer lets the light shaft run
//! ahead of the vehicle it emulates (the fragility DESIGN §3 warns of). In
//! the virtual-vehicle mode the induction machine's torque matches the
//! simple model's within 0.02 N·m RMS; what remains, 0.48 N·m, is the
//! observer's encoder noise.
//!
//! ```no_run
//! use bondcell_cell::{fig11, fig12, run_rig, RigConfig};
//! let run = run_rig(&RigConfig::default())?; // UDDS, about 20 s
//! println!("RMS simple − rig: {:.3} N·m", run.summary.rms_torque_difference_nm);
//! run.write_csv("rig.csv".as_ref())?;
//! fig11(&run).write_svg("fig11.svg").ok();
//! fig12(&run).write_svg("fig12.svg").ok();
//! # Ok::<(), bondcell_cell::RigError>(())
//! ```

mod config;
mod control;
mod figures;
mod graph;
mod machine;
mod run;

pub use config::{peak_road_power, RigConfig, RigEstimates, RigSensor, Scaling, VoltsPerHertz};
pub use control::{
    CellLoop, CellRecord, CurrentLoop, DriveHandles, DriveLoop, DriveRecord, RigHandles,
};
pub use figures::{fig11, fig12};
pub use graph::{
    add_induction_machine, rig_graph, road_graph, RIG_INPUTS, RIG_METERS, RIG_OUTPUTS,
};
pub use machine::{DcMachine, InductionMachine, InverseGamma, RigMechanics, SteadyState};
pub use run::{
    initial_state, rig_controller, rig_plant, road_torque_along, run_rig, run_road, RigEnergy,
    RigRun, RigSummary, TRANSIENT_STEP, TRANSIENT_WINDOW,
};

/// Why a rig run failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RigError {
    /// The rig's or the road's bond graph.
    #[error("the rig's bond graph is invalid: {0}")]
    Graph(#[from] bondcell_graph::GraphErrors),
    /// Their equations.
    #[error("the rig's equations: {0}")]
    Equations(#[from] bondcell_equations::EquationError),
    /// The simulation (or writing its CSV).
    #[error("the rig simulation failed: {0}")]
    Simulation(#[from] bondcell_sim::SimError),
    /// A variable the rig's own graphs declare is missing from a plant or
    /// trace (a defect here, not a user's mistake).
    #[error("the {place} has no {kind} `{name}`")]
    MissingVariable {
        /// The rig plant, the rig trace, the road model...
        place: &'static str,
        /// Output, input, state or column.
        kind: &'static str,
        /// Its name.
        name: String,
    },
    /// A setting that must be a positive number.
    #[error("`{name}` must be a positive number, not {value}")]
    NotPositive {
        /// The setting's key.
        name: &'static str,
        /// What it was.
        value: f64,
    },
    /// The loops' periods do not nest.
    #[error("the speed and cell periods must be whole multiples of the current-loop period")]
    PeriodsDoNotNest,
    /// The output interval is not a whole number of the loops' periods.
    #[error("the output interval must be a whole number of speed-loop and cell periods")]
    OutputInterval,
    /// The integration step is longer than the current loop's period.
    #[error("the integration step must not exceed the current-loop period")]
    StepTooLong,
    /// A negative or non-finite V/Hz boost.
    #[error("the V/Hz boost must be a non-negative voltage, not {0}")]
    Boost(f64),
    /// An encoder of zero counts.
    #[error("an encoder needs at least one count per revolution")]
    EncoderCounts,
    /// A loop's PI refused its gains.
    #[error("{part}: {source}")]
    Loop {
        /// The speed drive or the current loop.
        part: &'static str,
        /// Why.
        source: bondcell_blocks::BlockError,
    },
    /// The rig's cell controller refused its configuration.
    #[error("cell controller: {0}")]
    Controller(bondcell_cellctl::ConfigError),
    /// A rig file names a vehicle that is not shipped.
    #[error("the rig emulates `{0}`, which is not a shipped vehicle")]
    UnknownVehicle(String),
    /// The rig's cell controller runs eq. (5) or the virtual vehicle; the
    /// two-mass controller is the full-size cell's.
    #[error(
        "the rig's cell controller takes mode inverse_dynamics or virtual_vehicle, not two_mass"
    )]
    UnsupportedMode,
}
