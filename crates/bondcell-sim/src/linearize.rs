//! Linearisation at an operating point: `δẋ = A δx + B δu`,
//! `δy = C δx + D δu`, by central differences of the compiled plant (the
//! symbolic Jacobian gives A exactly; B, C, D use the same differences so
//! that all four are consistent).

use crate::error::SimError;
use crate::plant::Plant;

/// The four matrices, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Linearization {
    /// States.
    pub n: usize,
    /// Inputs.
    pub m: usize,
    /// Outputs.
    pub p: usize,
    /// n×n
    pub a: Vec<f64>,
    /// n×m
    pub b: Vec<f64>,
    /// p×n
    pub c: Vec<f64>,
    /// p×m
    pub d: Vec<f64>,
}

/// Linearise `plant` at states `x`, inputs `u`, time `t`.
pub fn linearize(
    plant: &mut Plant,
    t: f64,
    x: &[f64],
    u: &[f64],
) -> Result<Linearization, SimError> {
    let (n, m, p) = (
        plant.state_count(),
        plant.input_names().len(),
        plant.output_names().len(),
    );
    if x.len() != n {
        return Err(SimError::Length {
            what: "state values to linearise at",
            given: x.len(),
            expected: n,
            names: format!(" states ({})", plant.state_names().join(", ")),
        });
    }
    if u.len() != m {
        return Err(SimError::Length {
            what: "input values to linearise at",
            given: u.len(),
            expected: m,
            names: format!(" inputs ({})", plant.input_names().join(", ")),
        });
    }
    let saved = plant.inputs().to_vec();
    plant.set_inputs(u)?;
    let mut a = vec![0.0; n * n];
    plant.jacobian(t, x, &mut a)?;
    let mut b = vec![0.0; n * m];
    let mut c = vec![0.0; p * n];
    let mut d = vec![0.0; p * m];
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    let (mut yp, mut ym) = (vec![0.0; p], vec![0.0; p]);
    for j in 0..m {
        let h = 1e-6 * (1.0 + u[j].abs());
        let mut up = u.to_vec();
        let mut um = u.to_vec();
        up[j] += h;
        um[j] -= h;
        plant.set_inputs(&up)?;
        plant.rates(t, x, &mut fp)?;
        plant.outputs(t, x, &mut yp)?;
        plant.set_inputs(&um)?;
        plant.rates(t, x, &mut fm)?;
        plant.outputs(t, x, &mut ym)?;
        for i in 0..n {
            b[i * m + j] = (fp[i] - fm[i]) / (2.0 * h);
        }
        for i in 0..p {
            d[i * m + j] = (yp[i] - ym[i]) / (2.0 * h);
        }
    }
    plant.set_inputs(u)?;
    for j in 0..n {
        let h = 1e-6 * (1.0 + x[j].abs());
        let mut xp = x.to_vec();
        let mut xm = x.to_vec();
        xp[j] += h;
        xm[j] -= h;
        plant.outputs(t, &xp, &mut yp)?;
        plant.outputs(t, &xm, &mut ym)?;
        for i in 0..p {
            c[i * n + j] = (yp[i] - ym[i]) / (2.0 * h);
        }
    }
    plant.set_inputs(&saved)?;
    Ok(Linearization {
        n,
        m,
        p,
        a,
        b,
        c,
        d,
    })
}
