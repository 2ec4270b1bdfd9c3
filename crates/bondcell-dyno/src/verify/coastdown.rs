//! 40 CFR 1066.270 (coastdown verification) and 1066.275 (the daily
//! check): the target programmed, the powertrain applying no torque, the
//! cell coasts from 85 mph; in each 10 mph bin from 80 to 10 mph the force
//! `F = M·Δv/Δt` is compared with what the target road load gives in the
//! same measurement (`M·Δv` over its closed-form coast time: the harmonic
//! mean over the bin, which differs from the load at mid-bin by
//! `C·Δv²/12 − F'²·Δv²/(12·F)`, 1.6 N at 75 mph for Table I), within
//! max(1 %, 9.8 N). The daily check is the 55→45 mph bin of the same
//! coastdown.

use super::parasitic::BINS_MPH;
use super::{Bench, Check, Limits};
use crate::cell::{CellError, CellRecord, Powertrain, TestRun};
use crate::road_load::{coast_time, RoadLoad, MPS_PER_MPH};

/// One bin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BinResult {
    /// Upper and lower speed (mph).
    pub mph: (f64, f64),
    /// Measured `M·Δv/Δt` (N).
    pub measured: f64,
    /// The target's, measured the same way (N).
    pub target: f64,
}

impl BinResult {
    /// `measured − target` (N).
    pub fn error(&self) -> f64 {
        self.measured - self.target
    }
}

/// The coastdown verification.
#[derive(Clone, Debug, PartialEq)]
pub struct CoastdownVerification {
    /// Programmed mass (kg).
    pub mass: f64,
    /// The 80→10 mph bins (fewer: the cell did not get there).
    pub bins: Vec<BinResult>,
    /// The daily 55→45 mph bin.
    pub daily: Option<BinResult>,
}

fn worst_check(
    name: &str,
    section: &'static str,
    bins: &[BinResult],
    expected: usize,
    limits: &Limits,
) -> Check {
    let share = |b: &BinResult| b.error().abs() / limits.coastdown_allowance(b.target);
    match bins.iter().max_by(|a, b| share(a).total_cmp(&share(b))) {
        Some(b) if bins.len() == expected => Check::new(
            name,
            section,
            b.error(),
            limits.coastdown_allowance(b.target),
            "N",
            format!(
                "worst bin {:.0}→{:.0} mph: {:.2} N measured, {:.2} N target ({:+.2} %)",
                b.mph.0,
                b.mph.1,
                b.measured,
                b.target,
                100.0 * b.error() / b.target
            ),
        ),
        _ => Check::new(
            name,
            section,
            f64::INFINITY,
            limits.coastdown_force,
            "N",
            format!("the cell coasted through {} of {expected} bins", bins.len()),
        ),
    }
}

impl CoastdownVerification {
    /// 1066.270 over the bins, 1066.275 on the daily one.
    pub fn checks(&self, limits: &Limits) -> [Check; 2] {
        let daily: Vec<BinResult> = self.daily.into_iter().collect();
        [
            worst_check(
                "coastdown 80→10 mph, 10 mph bins",
                "1066.270",
                &self.bins,
                BINS_MPH.len(),
                limits,
            ),
            worst_check("daily coastdown 55→45 mph", "1066.275", &daily, 1, limits),
        ]
    }
}

/// Measure one bin of a coastdown record.
pub(crate) fn bin(
    bench: &Bench,
    record: &CellRecord,
    mass: f64,
    load: &RoadLoad,
    (hi, lo): (f64, f64),
) -> Option<BinResult> {
    let a = record.crossing(bench.shaft_speed(hi), true)?;
    let b = record.crossing(bench.shaft_speed(lo), true)?;
    let (vh, vl) = (hi * MPS_PER_MPH, lo * MPS_PER_MPH);
    Some(BinResult {
        mph: (hi, lo),
        measured: mass * (vh - vl) / (b - a),
        target: load.bin_force(vh, vl)?,
    })
}

/// Run a coastdown of `bench`'s cell with its controller as configured,
/// from `start_mph` to below `end_mph`.
pub(crate) fn coast(bench: &Bench, start_mph: f64, end_mph: f64) -> Result<CellRecord, CellError> {
    let config = bench.cell().controller;
    let load = RoadLoad::of_target(&config.road);
    let predicted = coast_time(
        &load,
        config.road.mass,
        start_mph * MPS_PER_MPH,
        end_mph * MPS_PER_MPH,
    )
    .ok_or(CellError::TargetDoesNotSlow {
        a: load.a,
        b: load.b,
        c: load.c,
        low_kmh: end_mph * MPS_PER_MPH * 3.6,
        high_kmh: start_mph * MPS_PER_MPH * 3.6,
    })?;
    bench.run(&TestRun {
        controller: Some(config),
        initial_speed: bench.shaft_speed(start_mph),
        duration: 1.3 * predicted + 5.0,
        powertrain: Powertrain::Free,
    })
}

/// Coast the programmed cell from 85 mph and measure every bin.
pub fn coastdown_verification(bench: &Bench) -> Result<CoastdownVerification, CellError> {
    let config = bench.cell().controller;
    let load = RoadLoad::of_target(&config.road);
    let mass = config.road.mass;
    let record = coast(bench, 85.0, 5.0)?;
    let bins = BINS_MPH
        .iter()
        .map_while(|&b| bin(bench, &record, mass, &load, b))
        .collect();
    Ok(CoastdownVerification {
        mass,
        bins,
        daily: bin(bench, &record, mass, &load, (55.0, 45.0)),
    })
}
