//! `--solver`, `--step`, `--backend` and `--check-accuracy` of `vehicle`
//! and `cell`: the flags of a [`PathChoice`], which the library resolves
//! (see [`bondcell_sweep::path`]) the same way for the command line, a
//! sweep and the Python package.

use bondcell_sweep::{Evaluation, Integrator, PathChoice, Ran};

use crate::exit::Failure;

/// `--solver`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SolverFlag {
    /// The fastest that meets the budget: RK4 at the fastest controller's
    /// period (divided while the model's fastest mode needs it),
    /// Dormand-Prince for a stiff model.
    Auto,
    /// Classic RK4 with a fixed step (--step, default the controller's
    /// period).
    Rk4,
    /// Dormand-Prince 5(4), rtol = atol = 1e-9, steps ≤ the controller's
    /// period.
    Dopri5,
    /// The stiff solver at the same tolerances.
    Stiff,
}

/// `--backend`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendFlag {
    /// Native C when the C compiler runs, else the JIT, else the
    /// interpreter.
    Auto,
    /// Native C (the JIT, then the interpreter, with the same bits, when
    /// it cannot be built).
    Native,
    /// The JIT (Cranelift): native speed without a C compiler (the
    /// interpreter, with the same bits, when it cannot be built).
    Jit,
    /// The tape interpreter.
    Interpreter,
}

/// The flags that choose the path of a run.
#[derive(Clone, Debug, clap::Args)]
pub struct PathArgs {
    /// Integrator. auto: RK4 at the fastest controller's period (divided
    /// while the model's fastest mode needs it), Dormand-Prince for a
    /// stiff model.
    #[arg(long, value_enum, default_value_t = SolverFlag::Auto)]
    pub solver: SolverFlag,
    /// RK4's step (s); only with --solver rk4.
    #[arg(long)]
    pub step: Option<f64>,
    /// How the equations are evaluated.
    #[arg(long, value_enum, default_value_t = BackendFlag::Auto)]
    pub backend: BackendFlag,
    /// Run a second time with half the step (a hundredth of the
    /// tolerance for the adaptive solvers) and report the difference as
    /// the estimated error.
    #[arg(long)]
    pub check_accuracy: bool,
}

impl PathArgs {
    /// The choice these flags make; `--step` without `--solver rk4`, or a
    /// step that is no step, refused.
    pub fn choice(&self, command: &str) -> Result<PathChoice, Failure> {
        let integrator = match (self.solver, self.step) {
            (SolverFlag::Rk4, Some(h)) => Integrator::Rk4 {
                step: Some(crate::commands::vehicle::positive_seconds("--step", h)?),
            },
            (_, Some(_)) => {
                return Err(Failure::usage(format!(
                    "bondcell {command}: --step is RK4's; add --solver rk4 (the adaptive solvers choose their own steps)"
                )))
            }
            (SolverFlag::Rk4, None) => Integrator::Rk4 { step: None },
            (SolverFlag::Auto, None) => Integrator::Auto,
            (SolverFlag::Dopri5, None) => Integrator::Dopri5,
            (SolverFlag::Stiff, None) => Integrator::Stiff,
        };
        let evaluation = match self.backend {
            BackendFlag::Auto => Evaluation::Auto,
            BackendFlag::Native => Evaluation::Native,
            BackendFlag::Jit => Evaluation::Jit,
            BackendFlag::Interpreter => Evaluation::Interpreter,
        };
        Ok(PathChoice {
            integrator,
            evaluation,
            check_accuracy: self.check_accuracy,
        })
    }
}

/// The lines of a summary that say how `what` ran.
pub fn print(what: &str, ran: &Ran) {
    let mut lines = ran.lines().into_iter();
    if let Some(first) = lines.next() {
        println!("  {what}: {first}");
    }
    for l in lines {
        println!("    {l}");
    }
}
