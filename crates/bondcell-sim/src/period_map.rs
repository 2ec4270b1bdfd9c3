//! The sampled closed loop linearised: the map over one sampling period
//! from the state and the held values at a sample instant to those at the
//! next, `z(k+1) = Φ·z(k)` with `z = [x; held]`, by central differences of
//! the simulation itself (samples taken, plant integrated at tight
//! tolerance). Its eigenvalues are the sampled loop's modes in the z-plane:
//! inside the unit circle is stable.

use crate::error::SimError;
use crate::linalg::{eigenvalues, Eigenvalue};
use crate::plant::Plant;
use crate::simulation::{Simulation, StepStatus};
use crate::solver::Method;

/// The period map at an operating point.
#[derive(Clone, Debug, PartialEq)]
pub struct PeriodMap {
    /// The sampling period (s).
    pub period: f64,
    /// Names of `z`: the states, then the sampled signals.
    pub names: Vec<String>,
    /// Φ, row-major.
    pub phi: Vec<f64>,
    /// Eigenvalues of Φ.
    pub eigenvalues: Vec<Eigenvalue>,
}

impl PeriodMap {
    /// The largest eigenvalue magnitude: below 1 the sampled loop is
    /// stable.
    pub fn spectral_radius(&self) -> f64 {
        self.eigenvalues
            .iter()
            .map(|e| e.re.hypot(e.im))
            .fold(0.0, f64::max)
    }
}

/// One period from states `x` and held values `held` at a sample instant:
/// the states and held values at the next one.
fn step_period(plant: &Plant, period: f64, x: &[f64], held: &[f64]) -> Result<Vec<f64>, SimError> {
    let mut p = plant.clone();
    for (k, &h) in held.iter().enumerate() {
        p.set_held(k, h);
    }
    let tight = Method::Dopri5 {
        rtol: 1e-12,
        atol: 1e-14,
        h_max: period,
    };
    let mut sim = Simulation::new(p, tight, 0.0, x)?;
    sim.set_stop_time(period)?;
    // The first step takes the samples due at 0; none crosses `period`,
    // whose samples are left to the next period.
    while sim.step()? != StepStatus::ReachedStop {}
    let mut z = sim.state().to_vec();
    z.extend((0..held.len()).map(|k| sim.plant().held(k)));
    Ok(z)
}

/// The period map of `plant` (its inputs as they are set) at states `x`
/// and held values `held`. Every sampled signal must share one period.
pub fn period_map(plant: &Plant, x: &[f64], held: &[f64]) -> Result<PeriodMap, SimError> {
    let s = plant.sampled_count();
    if s == 0 {
        return Err(SimError::Settings(
            "the model has no sampled signal: there is no sampling period to map over".into(),
        ));
    }
    if x.len() != plant.state_count() || held.len() != s {
        return Err(SimError::Settings(format!(
            "{} states and {s} held values expected",
            plant.state_count()
        )));
    }
    let period = plant.sampled_signal(0).1;
    for k in 1..s {
        let (name, p, _) = plant.sampled_signal(k);
        if (p - period).abs() > 1e-12 * period {
            return Err(SimError::Settings(format!(
                "signal `{name}` is sampled every {p} s, `{}` every {period} s: the period map needs one period",
                plant.sampled_signal(0).0
            )));
        }
    }
    let n = x.len() + s;
    let z0: Vec<f64> = x.iter().chain(held).copied().collect();
    let mut phi = vec![0.0; n * n];
    for j in 0..n {
        let h = 1e-6 * z0[j].abs().max(1.0);
        let mut zp = z0.clone();
        let mut zm = z0.clone();
        zp[j] += h;
        zm[j] -= h;
        let fp = step_period(plant, period, &zp[..x.len()], &zp[x.len()..])?;
        let fm = step_period(plant, period, &zm[..x.len()], &zm[x.len()..])?;
        for i in 0..n {
            phi[i * n + j] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let eigenvalues = eigenvalues(&phi, n).ok_or_else(|| {
        SimError::Settings("the eigenvalues of the period map did not converge".into())
    })?;
    let mut names = plant.state_names().to_vec();
    names.extend((0..s).map(|k| plant.sampled_signal(k).0.to_string()));
    Ok(PeriodMap {
        period,
        names,
        phi,
        eigenvalues,
    })
}
