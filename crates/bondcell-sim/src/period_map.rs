//! The sampled closed loop linearised: the map over one sampling period
//! from the state and the held values at a sample instant to those at the
//! next, `z(k+1) = Φ·z(k)` with `z = [x; held]`, by central differences of
//! the simulation itself (samples taken, plant integrated at tight
//! tolerance). Its eigenvalues are the sampled loop's modes in the z-plane:
//! inside the unit circle is stable.

use crate::error::SimError;
use crate::plant::Plant;
use crate::simulation::{Simulation, StepStatus};
use crate::solver::Method;
use bondcell_math::dense::{eigenvalues, Eigenvalue};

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
        return Err(SimError::NoSampledSignal);
    }
    if x.len() != plant.state_count() {
        return Err(SimError::Length {
            what: "state values",
            given: x.len(),
            expected: plant.state_count(),
            names: format!(" states ({})", plant.state_names().join(", ")),
        });
    }
    if held.len() != s {
        return Err(SimError::Length {
            what: "held values",
            given: held.len(),
            expected: s,
            names: " sampled signals".to_string(),
        });
    }
    let period = plant.sampled_signal(0).1;
    for k in 1..s {
        let (name, p, _) = plant.sampled_signal(k);
        if (p - period).abs() > 1e-12 * period {
            return Err(SimError::PeriodsDiffer {
                first: plant.sampled_signal(0).0.to_string(),
                first_period: period,
                signal: name.to_string(),
                period: p,
            });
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
    let eigenvalues = eigenvalues(&phi, n).ok_or(SimError::Eigenvalues { what: "period map" })?;
    let mut names = plant.state_names().to_vec();
    names.extend((0..s).map(|k| plant.sampled_signal(k).0.to_string()));
    Ok(PeriodMap {
        period,
        names,
        phi,
        eigenvalues,
    })
}
