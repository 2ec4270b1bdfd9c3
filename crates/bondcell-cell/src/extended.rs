//! The extended test cell (§VI, Fig. 8, Fig. 9): the dc machine with its
//! armature-current loop, a compliant shaft between the powertrain and the
//! cell, and the stability of sensorless emulation (eq. 5 with the
//! observer of eq. 6) against shaft stiffness and controller rate.
//!
//! # The model
//!
//! [`extended_cell`] draws Fig. 9 as a bond graph: the powertrain `MSe PWT`
//! on its 1-junction (with its inertia `J_pwt`: the paper's fix), the shaft
//! as a 0-junction (shaft torque) with `C_cell` (compliance `1/K`) and a
//! parallel damper `R_sh` on a 1-junction of the twist rate, the cell's
//! 1-junction with the hub `I1cell`, the rotor `J1` and its loss `Rm`, and
//! the dc machine `Se1 (V_arm) → 1(Rs, Ls) → GY K_T`. Causality
//! ([`bondcell_causality::assign`]): `J1` is always in derivative causality
//! (rigidly tied to `I1cell`, Fig. 8(b)); without `J_pwt` and with the
//! compliance undamped (Fig. 9 as drawn), the torque source fixes the
//! shaft torque and `C_cell` is in derivative causality too; with `J_pwt`,
//! `C_cell` is integral (its twist is a state). (With a parallel damper
//! and no `J_pwt`, `C_cell` becomes integral through the damper instead —
//! the massless powertrain end moving as the damper lets it — which is
//! why the paper's diagnosis needs the undamped graph.)
//!
//! # The loop
//!
//! [`inner_loop`]: the plant (states `J_pwt.p`, `C_cell.q`, `I1cell.p` —
//! `J1` merged — and `Ls.p`) linearised and discretised exactly (zero-order
//! hold, [`zoh`], matrix exponential by scaling and squaring) at the
//! current loop's period; the PI (`V = kp·(i* − i) + I + ke·ω`, forward
//! integral) closed at that rate; the result lifted to the cell period
//! (`F = M^N`, `G = Σ M^j·G₁`). [`close_loop`]: the cell controller's
//! step in linear form (see [`LinearController`]), exactly what
//! `bondcell_cellctl::CellController` computes in
//! `Mode::InverseDynamics` with an instant speed reading: the torque
//! sensor reads the shaft torque; the observer is the `FilteredDerivative`
//! (bilinear) of the angular impulse `J·ω + Σ dt·(R·ω̄ + T_applied)`.
//! Eigenvalues of the transition matrix, one of which is the emulated
//! vehicle's own slow mode `exp(−dt·λ/(J_veh + J_pt))`; [`Modes::radius`]
//! is the largest magnitude of the others.
//!
//! # The map
//!
//! [`stability_map`] sweeps [`MapConfig`]'s stiffnesses and rates and
//! gives a [`StabilityMap`] (`to_csv`, `table`, `boundaries`, `series`).
//! [`simulate_step`] runs the same loop in time with the controller's own
//! code, for checks.
//!
//! # What the map shows (Table II cell, 2 % shaft damping; `tests/extended.rs`)
//!
//! - **Eq. 5, sensorless** is unstable only while the two-mass resonance
//!   lies just below the Nyquist frequency, `f_s/2.45 < f_r < f_s/2`, and
//!   only if the observer still passes it: the band shrinks as τ grows
//!   (τ = dt/2, dt, 2·dt) and is gone for τ ≥ 3·dt; with τ = 5 ms it is
//!   there at 100 Hz (K ≈ 1.1-1.6·10⁴ N·m/rad for J_pt = 0.5 kg·m²) and
//!   200 Hz (5.3-6.6·10⁴), not from 500 Hz on. Elsewhere the law, a
//!   delayed cancellation of the shaft torque, damps the shaft mode (its
//!   damping rises above the shaft's own): stability needs f_s > 2.6·f_r,
//!   the 10-20× rule of thumb is about fidelity and margin.
//! - **Eq. 5 with the torque sensor**: stable over the whole map (with an
//!   undamped shaft it too fails near Nyquist).
//! - **The virtual vehicle** (PI on ω − ω_v) fails where its speed loop
//!   meets the resonance, `ω_r ≈ 0.5-1.5 × kp/(2·J_cell)`, whatever the
//!   rate: with kp = 50 N·m·s/rad, K ≈ 5.5·10² … 3·10³ N·m/rad at 1 kHz
//!   and at 20 kHz alike (f_s/f_r 45 … 2000).
//! - The 1 kHz current loop moves eq. 5's boundary by < 1 % (an ideal
//!   torque source is good enough there); it matters once the cell's own
//!   loop approaches it (the virtual vehicle with per-rate gains at 20 kHz).

mod figure;
mod linear;
mod map;
mod model;
mod sim;

pub use bondcell_math::dense::{zoh, Mat};
pub use figure::stability_figure;
pub use linear::{
    close_loop, continuous_plant, inner_loop, modes, road_load, AppliedTorque, ClosedLoop,
    ContinuousPlant, CurrentModel, InnerLoop, LinearController, Modes, ObserverCoefficients,
    OperatingPoint,
};
pub use map::{
    analyse, log_space, point_loop, rate_over_resonance, refine_boundary, stability_map, Boundary,
    MapConfig, MapPoint, MapRecord, ObserverTau, PointLoop, PointModes, StabilityMap, Variant,
    VirtualGains, MAP_RATES,
};
pub use model::{
    extended_cell, fig8b, two_mass_resonance, CellDrive, CurrentLoop, DcMachine, ExtendedSpec,
    Layout, Shaft, SHAFT_DAMPING_RATIO,
};
pub use sim::{simulate_step, Sample, StepRun, StepTest};

/// Why an extended-cell analysis failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExtendedError {
    /// The graph.
    #[error("the extended cell's bond graph is invalid: {0}")]
    Graph(#[from] bondcell_graph::GraphErrors),
    /// The equations.
    #[error("the extended cell's equations: {0}")]
    Equations(#[from] bondcell_equations::EquationError),
    /// Compiling, linearising or simulating.
    #[error("the extended cell simulation failed: {0}")]
    Simulation(#[from] bondcell_sim::SimError),
    /// The extended cell's plant lacks a signal the analysis reads (a
    /// defect of the graph, reported rather than panicking).
    #[error("the extended cell's plant has no {kind} `{name}`")]
    NoSignal {
        /// `input`, `output`.
        kind: &'static str,
        /// The signal.
        name: String,
    },
    /// A state the step test does not know how to start.
    #[error("the extended cell's plant has a state `{0}` the step test cannot start")]
    UnexpectedState(String),
    /// A cell period that is not a positive number of seconds.
    #[error("the cell period must be a positive number of seconds, not {0}")]
    PeriodNotPositive(f64),
    /// A current loop not at a whole multiple of the cell's rate.
    #[error("the current loop at {current_rate} Hz must run at a whole multiple of the cell rate {cell_rate} Hz")]
    CurrentRate {
        /// The current loop's rate (Hz).
        current_rate: f64,
        /// The cell controller's rate (Hz).
        cell_rate: f64,
    },
    /// The linear analysis of a cell loss that is not viscous.
    #[error("the linear analysis takes a viscous cell loss, not {0:?}")]
    LossNotViscous(bondcell_cellctl::Loss),
    /// The cell controller refuses its configuration.
    #[error("cell controller at {rate} Hz: {source}")]
    Controller {
        /// The controller's rate (Hz).
        rate: f64,
        /// Why.
        source: bondcell_cellctl::ConfigError,
    },
    /// A two-mass controller without its observer.
    #[error("the two-mass cell controller has no observer to linearise")]
    NoTwoMassObserver,
    /// The QR iteration for the closed loop's eigenvalues did not converge.
    #[error("the eigenvalue iteration of the closed loop did not converge")]
    Eigenvalues,
    /// A closed loop without states.
    #[error("the closed loop has no modes (no states)")]
    NoModes,
}
