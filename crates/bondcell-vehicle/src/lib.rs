//! Vehicles on the road as bond graphs, built from their data files
//! ([`bondcell_spec::VehicleSpec`]): the HEV of Filippa et al. (2005,
//! Table I) and any conventional or parallel-hybrid car; a PI driver that
//! follows a drive cycle, a gear selector and a rule-based split between
//! engine, motor and brakes, sampled like an ECU; energy meters that
//! close the balance, and fuel with a charge correction for hybrids.
//!
//! ```no_run
//! use bondcell_cycles::StandardCycle;
//! use bondcell_vehicle::{run_cycle, RunOptions};
//!
//! let car = bondcell_spec::paper_hev();
//! let run = run_cycle(&car, &StandardCycle::Eudc.load(), &RunOptions::default()).unwrap();
//! println!("{:.3} km, SOC {:.3} → {:.3}", run.summary.distance_km, run.summary.soc_start, run.summary.soc_end);
//! ```
#![deny(missing_docs)]

mod balance;
mod controller;
mod energy;
mod error;
mod fuel;
mod graph;
mod hybrid;
mod manage;
mod planetary;
mod road;
mod run;
mod shift;
mod split;

pub use balance::{run_charge_balanced, SocBalance, BALANCE_TOLERANCE, MAX_BALANCE_RUNS};
pub use bondcell_spec::VehicleSpec;
pub use controller::{measured, Decision, PowertrainController};
pub use energy::{energy_balance, meters, Energies};
pub use error::VehicleError;
pub use fuel::{fuel_summary, open_circuit_energy, ChargeBalance, FuelSummary};
pub use graph::{
    add_powertrain, add_road, add_rotating_inertias, has_launch_device, powertrain,
    CLUTCH_SLIP_SPEED, IDLE_GOVERNOR_GAIN,
};
pub use hybrid::{add_hybrid_inertias, add_hybrid_powertrain, ENGINE_STOP_SPEED};
pub use manage::{fuel_rate, rated_power, Commands, EnergyManager, OperatingLine};
pub use planetary::{add_planetary, CARRIER_TF, MESH, RING_TF, SUN_TF};
pub use road::road_force;
pub use run::{initial_state, logged, run_cycle, RunOptions, Summary, VehicleModel, VehicleRun};
pub use shift::GearSelector;
pub use split::{split, Split};
