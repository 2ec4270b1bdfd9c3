//! Simulation of bond graph state equations.
//!
//! [`Plant`] compiles an [`EquationSystem`](bondcell_equations::EquationSystem)
//! into allocation-free tapes (parameters folded into constants); a
//! [`Simulation`] steps it with RK4, Dormand-Prince 5(4) or a stiff solver
//! ([`Method`]), with sampled [`Controller`]s holding the inputs between
//! their samples; [`linearize`] gives A, B, C, D at an operating point and
//! [`eigenvalues`] their modes.
//!
//! The tapes are interpreted by default. [`Backend::Native`] (through
//! [`PlantBuilder::backend`]) writes the same equations out as C, compiles
//! them with the system C compiler and calls them through `dlopen`: about
//! ten times faster, with the same results bit for bit ([`native`]). When
//! no C compiler runs, the same functions are compiled in process by
//! Cranelift (feature `jit`, on by default; [`Backend::Jit`] asks for it
//! directly), again bit for bit; the interpreter is the last fallback.
//! [`Plant::evaluator`] says which one runs.
//!
//! A sweep runs many parameter sets of one [`CompiledPlant`] with
//! [`batch::run_batch`]: their start states and held inputs differ, the
//! runs step in lockstep, and each trace is the single run's, bit for bit.
//!
//! ```
//! use bondcell_sim::{Method, Plant, Simulation};
//!
//! // Sf = 3 A into a parallel R = 1 Ω, C = 1 F from q0 = 1: q = 3 − 2e^(−t).
//! let sys = bondcell_equations::derive(&bondcell_models::parallel_rc_source()).unwrap();
//! let plant = Plant::new(&sys, &[], &["C.e"]).unwrap();
//! let mut sim = Simulation::new(plant, Method::dopri5(1e-10, 1e-12), 0.0, &[1.0]).unwrap();
//! let trace = sim.run(5.0, 0.5, &mut []).unwrap();
//! let q5 = *trace.column("C.q").unwrap().last().unwrap();
//! assert!((q5 - (3.0 - 2.0 * (-5.0f64).exp())).abs() < 1e-8);
//! ```
#![deny(missing_docs)]

pub mod batch;
mod error;
mod frequency;
#[cfg(feature = "jit")]
pub mod jit;
mod limits;
mod linearize;
pub mod math;
pub mod native;
mod period_map;
mod plant;
mod simulation;
mod solver;
mod tape;
mod trace;

/// Dense linear algebra: the workspace's one module, [`bondcell_math::dense`].
pub use bondcell_math::dense::{eigenvalues, Eigenvalue, Lu};
pub use error::SimError;
pub use frequency::{log_frequencies, margins, Complex, Crossing, Margins, StateSpace};
pub use limits::{check_run, RunLimit, MAX_STEPS, MAX_TIME, MAX_VALUES, MIN_SPAN};
pub use linearize::{linearize, Linearization};
pub use native::{NativeError, NativeFn, NativeKind, NativeLibrary, NativeModule, NativeOptions};
pub use period_map::{period_map, PeriodMap};
pub use plant::{Backend, CompiledPlant, Evaluator, Overrides, Plant, PlantBuilder};
pub use simulation::{Controller, Simulation, StepStatus, EVENT_TOLERANCE};
pub use solver::{choose_method, Method, Stats};
pub use tape::Tape;
pub use trace::{clean_time, write_atomically, Trace};
