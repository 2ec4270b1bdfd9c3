//! Load setting (SAE J2264; GTR 15 Annex 4 §8.1.3, 40 CFR 1066.315): the
//! iteration that adjusts the cell's set coefficients until its simulated
//! coastdown shows the target road load within ±10 N at every reference
//! speed.
//!
//! Each iteration programs the set coefficients `(A_s, B_s, C_s)` and the
//! target's mass, coasts the cell with the vehicle on it (a powertrain in
//! neutral whose own drag the torque sensor feels, [`Powertrain::Drag`])
//! from above the highest reference speed, and measures at each reference
//! speed `v_j` the force `F_j = M·2Δv/Δt_j` from `v_j + Δv` to `v_j − Δv`
//! (Δv = 5 km/h). The target is measured the same way (its closed-form
//! coast time over the same interval: the harmonic mean of the load there,
//! within 0.3 N of the load at `v_j` for Δv = 5 km/h). When an error
//! `F_j − F*_j` exceeds the tolerance, a quadratic `δA + δB·v + δC·v²` is
//! fitted to the errors by least squares and taken off the set
//! coefficients, as GTR 15 Annex 4 §8.1.4 does; the vehicle's losses on
//! the cell are thereby taken out of the setting.

use bondcell_sim::Lu;

use crate::cell::{CellError, CellUnderTest, LossCurve, Powertrain, TestRun};
use crate::road_load::{coast_time, RoadLoad};
use crate::verify::Bench;

/// What to set, and how closely.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadSetting {
    /// The target road load (SI).
    pub target: RoadLoad,
    /// The mass to program (kg): the inertia the coastdown had.
    pub mass: f64,
    /// Reference speeds (km/h).
    pub reference_kmh: Vec<f64>,
    /// Half-width Δv of each measurement interval (km/h).
    pub half_width_kmh: f64,
    /// Tolerance (N) at every reference speed.
    pub tolerance: f64,
    /// Most coastdowns.
    pub max_iterations: usize,
    /// The drag of the vehicle on the cell (its powertrain in neutral), at
    /// the shaft; `None`: no vehicle drag.
    pub vehicle_drag: Option<LossCurve>,
}

impl LoadSetting {
    /// GTR 15 Annex 4: reference speeds 20…130 km/h every 10 km/h,
    /// Δv = 5 km/h, ±10 N, at most five iterations (the brief's bound).
    pub fn gtr15(target: RoadLoad, mass: f64) -> Self {
        LoadSetting {
            target,
            mass,
            reference_kmh: (2..=13).map(|k| 10.0 * f64::from(k)).collect(),
            half_width_kmh: 5.0,
            tolerance: 10.0,
            max_iterations: 5,
            vehicle_drag: None,
        }
    }
}

/// One reference speed of one iteration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadPoint {
    /// Reference speed (km/h).
    pub v_kmh: f64,
    /// Measured force (N).
    pub measured: f64,
    /// The target's, measured the same way (N).
    pub target: f64,
}

impl LoadPoint {
    /// `measured − target` (N).
    pub fn error(&self) -> f64 {
        self.measured - self.target
    }
}

/// One coastdown of the iteration.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadIteration {
    /// The set coefficients programmed.
    pub set: RoadLoad,
    /// The reference speeds reached (all of them unless the cell stopped
    /// short).
    pub points: Vec<LoadPoint>,
}

impl LoadIteration {
    /// The largest |error| (N); `∞` if a reference speed was missed.
    pub fn worst_error(&self, expected: usize) -> f64 {
        if self.points.len() < expected {
            return f64::INFINITY;
        }
        self.points
            .iter()
            .map(|p| p.error().abs())
            .fold(0.0, f64::max)
    }
}

/// The outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadSettingResult {
    /// Every coastdown, in order.
    pub iterations: Vec<LoadIteration>,
    /// The last one is within the tolerance everywhere.
    pub converged: bool,
}

impl LoadSettingResult {
    /// The set coefficients of the last coastdown (the ones to keep when
    /// converged).
    pub fn set(&self) -> Option<RoadLoad> {
        self.iterations.last().map(|i| i.set)
    }
}

/// Run the iteration (module docs) on `cell`.
pub fn set_load(
    cell: &CellUnderTest,
    setting: &LoadSetting,
) -> Result<LoadSettingResult, CellError> {
    check(setting)?;
    let bench = Bench::new(cell)?;
    let expected = setting.reference_kmh.len();
    let mut set = setting.target;
    let mut iterations = Vec::new();
    for _ in 0..setting.max_iterations.max(1) {
        let points = coastdown(&bench, setting, set)?;
        let iteration = LoadIteration { set, points };
        let worst = iteration.worst_error(expected);
        let next = adjust(set, &iteration.points);
        iterations.push(iteration);
        if worst <= setting.tolerance {
            return Ok(LoadSettingResult {
                iterations,
                converged: true,
            });
        }
        set = next.ok_or(CellError::NoCorrection)?;
    }
    Ok(LoadSettingResult {
        iterations,
        converged: false,
    })
}

fn check(s: &LoadSetting) -> Result<(), CellError> {
    if !(s.mass.is_finite() && s.mass > 0.0) {
        return Err(CellError::Mass(s.mass));
    }
    if s.reference_kmh.len() < 3 {
        return Err(CellError::TooFewReferenceSpeeds(s.reference_kmh.len()));
    }
    if !(s.half_width_kmh > 0.0 && s.tolerance > 0.0) {
        return Err(CellError::Interval {
            half_width_kmh: s.half_width_kmh,
            tolerance: s.tolerance,
        });
    }
    let lowest = s
        .reference_kmh
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let above = (lowest - s.half_width_kmh).partial_cmp(&0.0) == Some(std::cmp::Ordering::Greater);
    if !above || s.reference_kmh.iter().any(|v| !v.is_finite()) {
        return Err(CellError::ReferenceSpeedTooLow(s.half_width_kmh));
    }
    Ok(())
}

/// The check coastdown after the setting: `cell` coasted with its
/// controller as configured (the road load it applies: a cell file's set
/// coefficients, `[cell.road_load_set]`) and the target's mass, the
/// vehicle's drag of `setting` on the shaft, measured as each iteration of
/// [`set_load`] measures.
pub fn check_coastdown(
    cell: &CellUnderTest,
    setting: &LoadSetting,
) -> Result<LoadIteration, CellError> {
    check(setting)?;
    let bench = Bench::new(cell)?;
    let set = RoadLoad::of_target(&cell.controller.road);
    Ok(LoadIteration {
        set,
        points: coastdown(&bench, setting, set)?,
    })
}

/// One coastdown with `set` programmed: the force at each reference speed.
fn coastdown(
    bench: &Bench,
    setting: &LoadSetting,
    set: RoadLoad,
) -> Result<Vec<LoadPoint>, CellError> {
    let dv = setting.half_width_kmh / 3.6;
    let top = setting.reference_kmh.iter().copied().fold(0.0, f64::max) / 3.6 + dv;
    let bottom = setting
        .reference_kmh
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        / 3.6
        - dv;
    let t = &setting.target;
    let predicted =
        coast_time(t, setting.mass, top + 1.0, bottom).ok_or(CellError::TargetDoesNotSlow {
            a: t.a,
            b: t.b,
            c: t.c,
            low_kmh: bottom * 3.6,
            high_kmh: (top + 1.0) * 3.6,
        })?;
    let r = bench.cell().wheel_radius();
    let record = bench.run(&TestRun {
        controller: Some(bench.programmed(setting.mass, set, None)),
        initial_speed: (top + 1.0) / r,
        duration: 1.5 * predicted + 5.0,
        powertrain: setting
            .vehicle_drag
            .map_or(Powertrain::Free, Powertrain::Drag),
    })?;
    let mut points = Vec::new();
    for &v_kmh in &setting.reference_kmh {
        let (hi, lo) = (v_kmh / 3.6 + dv, v_kmh / 3.6 - dv);
        let (Some(a), Some(b)) = (record.crossing(hi / r, true), record.crossing(lo / r, true))
        else {
            continue;
        };
        let Some(target) = setting.target.bin_force(hi, lo) else {
            continue;
        };
        points.push(LoadPoint {
            v_kmh,
            measured: setting.mass * (hi - lo) / (b - a),
            target,
        });
    }
    Ok(points)
}

/// The set coefficients less the quadratic fitted to the errors.
fn adjust(set: RoadLoad, points: &[LoadPoint]) -> Option<RoadLoad> {
    if points.len() < 3 {
        return None;
    }
    let mut ata = [0.0; 9];
    let mut atb = [0.0; 3];
    for p in points {
        let v = p.v_kmh / 3.6;
        let row = [1.0, v, v * v];
        for i in 0..3 {
            atb[i] += row[i] * p.error();
            for j in 0..3 {
                ata[i * 3 + j] += row[i] * row[j];
            }
        }
    }
    let lu = Lu::factor(ata.to_vec(), 3)?;
    lu.solve_in_place(&mut atb);
    Some(RoadLoad::new(
        set.a - atb[0],
        set.b - atb[1],
        set.c - atb[2],
    ))
}
