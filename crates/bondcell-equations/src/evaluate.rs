//! Numeric evaluation of the equations at a point, with Newton's method for
//! the nonlinear loops. This is the reference evaluator for tests and
//! reports; the simulator compiles its own.

use bondcell_expr::{ExprId, Tape};

use crate::system::EquationSystem;

/// Why a point could not be evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// Newton's method did not converge on a nonlinear loop.
    #[error("Newton's method did not converge for {unknowns} (residual {residual:e} after {iterations} iterations)")]
    NoConvergence {
        /// The loop's unknowns.
        unknowns: String,
        /// The residual norm reached.
        residual: f64,
        /// Iterations made.
        iterations: usize,
    },
    /// The Jacobian of a nonlinear loop is singular.
    #[error("the Jacobian of the loop in {unknowns} is singular at this point")]
    Singular {
        /// The loop's unknowns.
        unknowns: String,
    },
}

/// Every rate, effort and flow at one point.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    /// State rates, in state order.
    pub rates: Vec<f64>,
    /// Bond efforts, by bond index.
    pub efforts: Vec<f64>,
    /// Bond flows, by bond index.
    pub flows: Vec<f64>,
}

impl EquationSystem {
    /// A value vector (indexed by symbol) with the parameters evaluated and
    /// the given states, inputs (in [`EquationSystem::inputs`] order) and time.
    pub fn point(&self, states: &[f64], inputs: &[f64], t: f64) -> Vec<f64> {
        let mut v = vec![0.0; self.pool.symbol_count()];
        for &(s, e) in &self.parameters {
            v[s.index()] = self.pool.eval(e, &v);
        }
        for (s, x) in self.states.iter().zip(states) {
            v[s.symbol.index()] = *x;
        }
        for (s, u) in self.inputs.iter().zip(inputs) {
            v[s.index()] = *u;
        }
        v[self.time.index()] = t;
        v
    }

    /// Evaluate everything at `values` (from [`EquationSystem::point`]).
    /// Nonlinear loops are solved first, from the values their unknowns
    /// hold in `values` (zero unless set).
    pub fn evaluate(&self, values: &[f64]) -> Result<Snapshot, EvalError> {
        let mut v = values.to_vec();
        let mut pool = self.pool.clone();
        for block in &self.implicit {
            newton(&mut pool, block, &mut v)?;
        }
        let roots: Vec<ExprId> = self
            .rates
            .iter()
            .chain(&self.efforts)
            .chain(&self.flows)
            .copied()
            .collect();
        let tape = Tape::new(&pool, &roots);
        let mut out = vec![0.0; roots.len()];
        tape.eval_into(&pool, &v, &mut Vec::new(), &mut out);
        let n = self.rates.len();
        let m = self.efforts.len();
        Ok(Snapshot {
            rates: out[..n].to_vec(),
            efforts: out[n..n + m].to_vec(),
            flows: out[n + m..].to_vec(),
        })
    }
}

fn newton(
    pool: &mut bondcell_expr::ExprPool,
    block: &crate::solve::ImplicitBlock,
    v: &mut [f64],
) -> Result<(), EvalError> {
    let n = block.unknowns.len();
    let mut jac = Vec::with_capacity(n * n);
    for &r in &block.residuals {
        for &u in &block.unknowns {
            jac.push(pool.derivative(r, u));
        }
    }
    let names = || {
        block
            .unknowns
            .iter()
            .map(|u| pool_name(pool, *u))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let roots: Vec<ExprId> = block.residuals.iter().chain(&jac).copied().collect();
    let tape = Tape::new(pool, &roots);
    let mut out = vec![0.0; roots.len()];
    let mut scratch = Vec::new();
    let mut norm = f64::INFINITY;
    for it in 0..60 {
        tape.eval_into(pool, v, &mut scratch, &mut out);
        let (r, j) = out.split_at(n);
        norm = r.iter().map(|x| x.abs()).fold(0.0, f64::max);
        let scale = 1.0
            + block
                .unknowns
                .iter()
                .map(|u| v[u.index()].abs())
                .fold(0.0, f64::max);
        if norm <= 1e-13 * scale {
            return Ok(());
        }
        let mut a = j.to_vec();
        let mut b: Vec<f64> = r.iter().map(|x| -x).collect();
        if !bondcell_math::dense::solve_in_place(&mut a, &mut b, n) {
            return Err(EvalError::Singular { unknowns: names() });
        }
        for (u, d) in block.unknowns.iter().zip(&b) {
            v[u.index()] += d;
        }
        if it == 59 {
            break;
        }
    }
    Err(EvalError::NoConvergence {
        unknowns: names(),
        residual: norm,
        iterations: 60,
    })
}

fn pool_name(pool: &bondcell_expr::ExprPool, s: bondcell_expr::Symbol) -> String {
    pool.symbol_name(s).to_string()
}
