//! A run of the rig over a cycle, the simple model beside it, and what
//! they show.

use std::path::Path;
use std::sync::{Mutex, OnceLock};

use bondcell_cellctl::{CellController, CellMachine, Config, Loss, SpeedSignal, TorqueSource};
use bondcell_sim::{write_atomically, Method, Plant, Simulation, Trace};

use super::config::{RigConfig, RigSensor, VoltsPerHertz};
use super::control::{
    input, CellLoop, CellRecord, CurrentLoop, DriveHandles, DriveLoop, DriveRecord, RigHandles,
};
use super::graph::{rig_graph, road_graph, RIG_METERS, RIG_OUTPUTS};
use super::RigError;
use crate::models::road_for_law;

/// A cycle sample where the trace's acceleration changes by more than
/// this (m/s²) starts a transient in [`RigSummary`]: a launch, the start or
/// end of a brake, a change of pace.
pub const TRANSIENT_STEP: f64 = 0.3;

/// How long a transient lasts after its cycle sample (s): about the speed
/// loop's settling time.
pub const TRANSIENT_WINDOW: f64 = 1.0;

/// Times (s) of the samples of `cycle` that start a transient.
fn transient_starts(cycle: &bondcell_cycles::DriveCycle) -> Vec<f64> {
    let (t, v) = (cycle.time_s(), cycle.speed_mps());
    let slope = |i: usize| (v[i + 1] - v[i]) / (t[i + 1] - t[i]);
    (0..t.len().saturating_sub(1))
        .filter(|&i| {
            let before = if i == 0 { 0.0 } else { slope(i - 1) };
            (slope(i) - before).abs() > TRANSIENT_STEP
        })
        .map(|i| t[i] - t[0])
        .collect()
}

/// Energy of a rig run (J), from meters integrated with the states.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigEnergy {
    /// Into the induction machine's terminals.
    pub im_electrical: f64,
    /// Into the DC machine's terminals (negative: generated).
    pub dc_electrical: f64,
    /// Induction machine shaft work (air-gap torque × speed).
    pub im_shaft: f64,
    /// DC machine shaft work into the shaft (negative: absorbed).
    pub dc_shaft: f64,
    /// Stator copper loss.
    pub stator_copper: f64,
    /// Rotor copper loss.
    pub rotor_copper: f64,
    /// Armature copper loss.
    pub armature_copper: f64,
    /// Shaft friction (the 1.6 N·m).
    pub friction: f64,
    /// Change of the shaft's kinetic energy.
    pub kinetic: f64,
    /// Change of the magnetic energy in the five inductances.
    pub magnetic: f64,
    /// Electrical in − losses − Δ(kinetic + magnetic): zero for an
    /// energy-conserving model, up to the integration error.
    pub residual: f64,
}

/// Figures of a rig run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigSummary {
    /// Length of the run (s).
    pub duration_s: f64,
    /// RMS of the simple model's torque minus the rig's observed
    /// (eq. 6, "measured") powertrain torque (N·m): Fig. 12.
    pub rms_torque_difference_nm: f64,
    /// Largest |difference| (N·m) and when (s).
    pub max_torque_difference_nm: f64,
    /// Time of the largest difference (s).
    pub max_torque_difference_t: f64,
    /// RMS difference over the transients (N·m): the
    /// [`TRANSIENT_WINDOW`] after each cycle sample where the acceleration
    /// changes by more than [`TRANSIENT_STEP`].
    pub rms_difference_transient_nm: f64,
    /// RMS difference over the rest (N·m).
    pub rms_difference_steady_nm: f64,
    /// Share of the samples that are transients.
    pub transient_share: f64,
    /// RMS of the simple model's torque minus the induction machine's
    /// air-gap torque (N·m).
    pub rms_airgap_difference_nm: f64,
    /// RMS of the observed torque minus the air-gap torque (N·m): the
    /// observer's own error.
    pub rms_observer_error_nm: f64,
    /// RMS of the simple model's torque (N·m), for scale.
    pub rms_simple_torque_nm: f64,
    /// RMS of the observed torque minus the torque the scaled road of
    /// Fig. 3 needs along the rig's own speed trace ([`road_torque_along`]):
    /// the emulation error itself, in torque (amplified: a shaft speed
    /// wiggle counts with the vehicle's inertia).
    pub rms_inverse_difference_nm: f64,
    /// Largest |v_rig − v_cycle| of the emulated vehicle (km/h).
    pub max_speed_error_kmh: f64,
    /// RMS of the same (km/h).
    pub rms_speed_error_kmh: f64,
    /// Largest shaft speed error (rpm).
    pub max_speed_error_rpm: f64,
    /// Largest |T·ω| of the induction machine (W).
    pub max_im_power_w: f64,
    /// Largest |T·ω| of the DC machine (W).
    pub max_dc_power_w: f64,
    /// Share of the drive's samples with the torque or power limit active.
    pub drive_limited_share: f64,
    /// Largest |emulated − virtual-vehicle speed| (km/h): how far the
    /// shaft strayed from the road's answer to the same torque.
    pub max_emulation_error_kmh: f64,
    /// Energy.
    pub energy: RigEnergy,
}

/// A finished rig run.
#[derive(Clone, Debug)]
pub struct RigRun {
    /// The plant's states, outputs and inputs at the output interval.
    pub trace: Trace,
    /// The drive's log at the output interval.
    pub drive: Vec<DriveRecord>,
    /// The cell controller's log at the output interval.
    pub cell: Vec<CellRecord>,
    /// Column names of [`rows`](Self::rows).
    pub names: Vec<String>,
    /// One row per output sample, see [`RigRun::COLUMNS`].
    pub rows: Vec<Vec<f64>>,
    /// The numbers.
    pub summary: RigSummary,
    /// Scaled wheel radius (m) and the emulated vehicle's inertia at the
    /// shaft (kg·m²), for the figures.
    pub wheel_radius: f64,
    /// Emulated inertia (kg·m²).
    pub vehicle_inertia: f64,
    /// Name of the cycle.
    pub cycle: String,
}

impl RigRun {
    /// The columns of [`rows`](Self::rows), SI unless the name says
    /// otherwise: time; cycle and rig speed of the emulated vehicle
    /// (km/h) and their difference; the same as shaft speeds (rpm); the
    /// induction machine's air-gap torque, the observed powertrain torque
    /// (eq. 6), the simple model's torque; the DC machine's torque as a
    /// load (positive opposes the powertrain) and the cell controller's
    /// command; the drive's torque command; armature current and voltage;
    /// stator voltage, inverter frequency (Hz), slip (electrical rad/s);
    /// shaft powers of both machines (IM delivering, DC absorbing
    /// positive); terminal powers (into each machine); the virtual
    /// vehicle's speed (km/h); 1 where the drive's limit was active.
    pub const COLUMNS: [&'static str; 27] = [
        "t",
        "v_cycle_kmh",
        "v_rig_kmh",
        "speed_error_kmh",
        "rpm_cycle",
        "rpm_rig",
        "T_im",
        "T_observed",
        "T_simple",
        "T_dc_load",
        "T_cell_cmd",
        "T_drive_cmd",
        "i_a",
        "v_a",
        "v_s",
        "f_e_hz",
        "slip",
        "T_road_inverse",
        "v_simple_kmh",
        "P_im_shaft",
        "P_dc_shaft",
        "P_im_elec",
        "P_dc_elec",
        "v_virtual_kmh",
        "limited",
        "i_s",
        "w",
    ];

    /// One column by name.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }

    /// The rows as CSV text with a header.
    pub fn to_csv(&self) -> String {
        let mut s = self.names.join(",");
        s.push('\n');
        for r in &self.rows {
            let line: Vec<String> = r.iter().map(|v| format!("{v}")).collect();
            s.push_str(&line.join(","));
            s.push('\n');
        }
        s
    }

    /// Write [`to_csv`](Self::to_csv) to `path`, atomically.
    pub fn write_csv(&self, path: &Path) -> Result<(), RigError> {
        write_atomically(path, self.to_csv().as_bytes()).map_err(RigError::Simulation)
    }
}

/// The cell controller's loss model of the rig's friction, `T·tanh(ω/ω_f)`
/// as a table (the controller takes `'static` tables: they live in flash).
/// Tables are built once per distinct `(T, ω_f)` and kept.
fn friction_table(torque: f64, fade: f64) -> Loss {
    type Tables = Vec<((u64, u64), (&'static [f64], &'static [f64]))>;
    static TABLES: OnceLock<Mutex<Tables>> = OnceLock::new();
    let key = (torque.to_bits(), fade.to_bits());
    let mut tables = TABLES
        .get_or_init(|| Mutex::new(Vec::new()))
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    let (speed, values) = match tables.iter().find(|(k, _)| *k == key) {
        Some((_, t)) => *t,
        None => {
            // Dense where tanh bends, out to where it is flat.
            let mut x: Vec<f64> = (-40..=40).map(|k| f64::from(k) * 0.1 * fade).collect();
            x.insert(0, -1e4 * fade);
            x.push(1e4 * fade);
            let y: Vec<f64> = x.iter().map(|w| torque * (w / fade).tanh()).collect();
            let t: (&'static [f64], &'static [f64]) = (
                Box::leak(x.into_boxed_slice()),
                Box::leak(y.into_boxed_slice()),
            );
            tables.push((key, t));
            t
        }
    };
    Loss::Table {
        speed,
        torque: values,
    }
}

fn check(config: &RigConfig) -> Result<(), RigError> {
    for (name, v) in [
        ("speed_period", config.speed_period),
        ("cell_period", config.cell_period),
        ("current_period", config.current_period),
        ("dt_out", config.dt_out),
        ("step", config.step),
        ("power_limit", config.power_limit),
        ("torque_limit", config.torque_limit),
        ("speed_bandwidth", config.speed_bandwidth),
        ("speed_filter", config.speed_filter),
        ("current_bandwidth_hz", config.current_bandwidth_hz),
        ("max_stator_voltage", config.max_stator_voltage),
        ("scaling.wheel_radius", config.scaling.wheel_radius),
        ("scaling.force_factor", config.scaling.force_factor),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(RigError::NotPositive { name, value: v });
        }
    }
    let multiple = |a: f64, b: f64| {
        let r = a / b;
        (r - r.round()).abs() < 1e-9 && r.round() >= 1.0
    };
    if !multiple(config.cell_period, config.current_period)
        || !multiple(config.speed_period, config.current_period)
    {
        return Err(RigError::PeriodsDoNotNest);
    }
    if !multiple(config.dt_out, config.cell_period) || !multiple(config.dt_out, config.speed_period)
    {
        return Err(RigError::OutputInterval);
    }
    if config.step > config.current_period * (1.0 + 1e-9) {
        return Err(RigError::StepTooLong);
    }
    if let VoltsPerHertz::Linear { boost } = config.volts_per_hertz {
        if !(boost.is_finite() && boost >= 0.0) {
            return Err(RigError::Boost(boost));
        }
    }
    if let RigSensor::Encoder { counts: 0 } = config.sensor {
        return Err(RigError::EncoderCounts);
    }
    Ok(())
}

/// The rig's cell controller: the scaled road of Fig. 3 as its target, the
/// rig's shaft as the cell (as the controller knows it), the observer of
/// eq. 6, the 2 kW power limit.
pub fn rig_controller(config: &RigConfig) -> Result<CellController, RigError> {
    let cfg = Config {
        road: config.scaling.road_target(&config.vehicle),
        cell: CellMachine {
            inertia: config.estimates.inertia,
            loss: friction_table(
                config.estimates.resistive_torque,
                config.mechanics.fade_speed,
            ),
            max_torque: config.dc.max_torque,
            max_power: config.power_limit,
            max_speed: config.cell_max_speed,
        },
        source: TorqueSource::Observer {
            tau: config.observer_tau,
        },
        mode: config.mode,
        period: config.cell_period,
    };
    let signal = match config.sensor {
        RigSensor::Ideal => SpeedSignal::Instant,
        RigSensor::Encoder { .. } => SpeedSignal::SampleMean,
    };
    Ok(CellController::new(cfg)
        .map_err(RigError::Controller)?
        .with_speed_signal(signal))
}

/// Compile the rig's plant with the recorded outputs and the energy meters.
pub fn rig_plant(config: &RigConfig) -> Result<Plant, RigError> {
    let graph = rig_graph(config)?;
    let sys = bondcell_equations::derive(&graph)?;
    let mut builder = Plant::builder(&sys)
        .outputs(&RIG_OUTPUTS)
        .backend(config.backend.clone());
    for (state, power) in RIG_METERS {
        builder = builder.integrate(state, power);
    }
    Ok(builder.build()?)
}

/// The initial state of the rig's plant (or of the simple model's) at
/// shaft speed `speed` (rad/s): the machine magnetised as the V/Hz law
/// leaves it at no load in the steady state (at standstill, the DC boost
/// current and its flux), the shaft (`Jrig.p`) or the vehicle (`car.p`)
/// moving at `speed`, the armature current and the meters at zero.
pub fn initial_state(config: &RigConfig, plant: &Plant, speed: f64) -> Result<Vec<f64>, RigError> {
    let im = &config.induction;
    let c = im.inverse_gamma();
    let w_e = im.np() * speed;
    let v = match config.volts_per_hertz {
        VoltsPerHertz::IrCompensated => im.flux_voltage(im.rated_flux(), w_e, 0.0),
        VoltsPerHertz::Linear { boost } => {
            boost + (im.rated_voltage - boost) * w_e.abs() / im.rated_angular_frequency()
        }
    }
    .min(config.max_stator_voltage);
    let s = im.steady_state(v, w_e, 0.0);
    let mut x = vec![0.0; plant.state_count()];
    let idx = |n: &str| {
        plant
            .state_index(n)
            .ok_or_else(|| RigError::MissingVariable {
                place: "rig plant",
                kind: "state",
                name: n.to_string(),
            })
    };
    x[idx("Lsd.p")?] = c.leakage * s.i_s.0;
    x[idx("Lsq.p")?] = c.leakage * s.i_s.1;
    x[idx("LMd.p")?] = s.psi_r.0;
    x[idx("LMq.p")?] = s.psi_r.1;
    if let Ok(i) = idx("Jrig.p") {
        x[i] = config.mechanics.inertia * speed;
    }
    if let Ok(i) = idx("car.p") {
        x[i] = config.scaling.force_factor
            * config.vehicle.body.test_mass
            * config.scaling.wheel_radius
            * speed;
    }
    Ok(x)
}

/// Run the scaled-down rig of §VII over `config.cycle`: the induction
/// machine under V/Hz and its PI speed loop following the scaled cycle,
/// the DC machine loading it through its current loop as the cell
/// controller commands (observer mode, eq. 6 and eq. 5 on the scaled road
/// of Fig. 3); beside it the simple model (the scaled road of Fig. 3
/// alone) driven by the rig's speed trace.
pub fn run_rig(config: &RigConfig) -> Result<RigRun, RigError> {
    check(config)?;
    let mut plant = rig_plant(config)?;
    let speed0 = config.cycle.speed_at(config.cycle.start_s()) / config.scaling.wheel_radius;
    let handles = RigHandles::resolve(&plant)?;
    let x0 = initial_state(config, &plant, speed0)?;
    let mut u0 = vec![0.0; plant.input_names().len()];
    u0[handles.drive.frequency] = config.induction.np() * speed0;
    plant.set_inputs(&u0)?;
    let mut drive = DriveLoop::new(config, &handles)?;
    let mut current = CurrentLoop::new(config, &handles)?;
    let mut cell = CellLoop::new(rig_controller(config)?, config, &handles, current.bus())?;
    let mut sim = Simulation::new(plant, Method::Rk4 { h: config.step }, 0.0, &x0)?;
    let duration = config.cycle.duration_s();
    // At common instants: the drive, then the cell controller (its current
    // reference is then used by the current loop in the same instant).
    let trace = sim.run(
        duration,
        config.dt_out,
        &mut [&mut drive, &mut cell, &mut current],
    )?;
    let simple = run_road(config)?;
    let mut run = assemble(
        config,
        trace,
        drive.log().to_vec(),
        cell.log().to_vec(),
        &simple,
    )?;
    run.cycle = config.cycle.name().to_string();
    Ok(run)
}

/// Outputs the simple model records.
const ROAD_OUTPUTS: [&str; 6] = ["shaft.f", "shaft.e", "angle.q", "ted.e", "teq.e", "vs.f"];

/// The simple model of Fig. 12 ([`road_graph`]) over `config.cycle`: the
/// same induction machine and drive (speed loop, V/Hz, limits, rates) on
/// the scaled road of Fig. 3 itself, with an exact speed measurement. Its
/// trace has the shaft speed `shaft.f`, the torque at the wheel `shaft.e`
/// and the air-gap torque `ted.e + teq.e`, at `config.dt_out`.
pub fn run_road(config: &RigConfig) -> Result<Trace, RigError> {
    check(config)?;
    let graph = road_graph(config)?;
    let sys = bondcell_equations::derive(&graph)?;
    let mut plant = Plant::builder(&sys)
        .outputs(&ROAD_OUTPUTS)
        .backend(config.backend.clone())
        .build()?;
    let speed0 = config.cycle.speed_at(config.cycle.start_s()) / config.scaling.wheel_radius;
    let handles = DriveHandles::road(&plant)?;
    let x0 = initial_state(config, &plant, speed0)?;
    let mut u0 = vec![0.0; plant.input_names().len()];
    u0[handles.frequency] = config.induction.np() * speed0;
    plant.set_inputs(&u0)?;
    let mut drive = DriveLoop::with_sensor(config, &handles, RigSensor::Ideal)?;
    let mut sim = Simulation::new(plant, Method::Rk4 { h: config.step }, 0.0, &x0)?;
    Ok(sim.run(config.cycle.duration_s(), config.dt_out, &mut [&mut drive])?)
}

/// The nearest log entry at or before each trace time.
fn align<T: Copy>(times: &[f64], log: &[T], time_of: impl Fn(&T) -> f64) -> Vec<Option<T>> {
    let mut j = 0;
    times
        .iter()
        .map(|&t| {
            while j + 1 < log.len() && time_of(&log[j + 1]) <= t + 1e-9 {
                j += 1;
            }
            log.get(j).filter(|r| time_of(r) <= t + 1e-9).copied()
        })
        .collect()
}

/// The rig's run as rows of [`RigRun::COLUMNS`] and its summary, beside
/// the simple model's run `road`.
fn assemble(
    config: &RigConfig,
    trace: Trace,
    drive: Vec<DriveRecord>,
    cell: Vec<CellRecord>,
    road: &Trace,
) -> Result<RigRun, RigError> {
    let s = Samples::of(config, &trace, &drive, &cell, road)?;
    let n = s.t.len();
    let rs = config.scaling.wheel_radius;
    let units = Units {
        kmh: 3.6 * rs,
        rpm: 30.0 / std::f64::consts::PI,
    };
    let starts = transient_starts(&config.cycle);
    let mut stats = Stats::default();
    let mut rows = Vec::with_capacity(n);
    for k in 0..n {
        let at = s.at(k, config.cycle.speed_at(s.t[k]) / rs, units);
        stats.add(&s, k, &at, &starts, units);
        rows.push(s.row(k, &at, units));
    }
    let energy = energy(config, &trace)?;
    let summary = stats.summary(&s.t, units, energy);
    Ok(RigRun {
        trace,
        drive: s.drive.iter().flatten().copied().collect(),
        cell: s.cell.iter().flatten().copied().collect(),
        names: RigRun::COLUMNS.iter().map(|s| s.to_string()).collect(),
        rows,
        summary,
        wheel_radius: rs,
        vehicle_inertia: config.vehicle_inertia(),
        cycle: String::new(),
    })
}

/// Shaft speed to vehicle speed (km/h per rad/s) and to rpm.
#[derive(Clone, Copy)]
struct Units {
    kmh: f64,
    rpm: f64,
}

/// A column of a trace, or the error that names it and the trace.
fn column(trace: &Trace, place: &'static str, name: &str) -> Result<Vec<f64>, RigError> {
    trace.column(name).ok_or_else(|| RigError::MissingVariable {
        place,
        kind: "column",
        name: name.to_string(),
    })
}

/// Everything the rows are made of, at the rig trace's output times.
struct Samples {
    t: Vec<f64>,
    /// Shaft speed (rad/s).
    w: Vec<f64>,
    /// Induction machine air-gap torque `ted + teq` (N·m).
    t_im: Vec<f64>,
    /// DC machine torque (N·m), armature current and voltage, stator
    /// voltage, d and q stator currents.
    t_dc: Vec<f64>,
    i_a: Vec<f64>,
    v_a: Vec<f64>,
    v_s: Vec<f64>,
    i_sd: Vec<f64>,
    i_sq: Vec<f64>,
    /// The logs' entries at or before each time.
    drive: Vec<Option<DriveRecord>>,
    cell: Vec<Option<CellRecord>>,
    /// The torque the scaled road needs along the rig's speed.
    inverse: Vec<f64>,
    /// The simple model's air-gap torque and shaft speed (NaN where it
    /// has no sample at that time).
    simple: Vec<f64>,
    simple_w: Vec<f64>,
}

/// What one sample derives from [`Samples`].
struct At {
    /// The cycle's shaft speed (rad/s).
    w_ref: f64,
    /// Vehicle speed error (km/h).
    dv: f64,
    /// The cell controller's observed powertrain torque and its virtual
    /// vehicle's speed (NaN without a controller sample).
    observed: f64,
    virtual_speed: f64,
    /// Power of the induction machine and of the DC machine (W).
    p_im: f64,
    p_dc: f64,
}

impl Samples {
    fn of(
        config: &RigConfig,
        trace: &Trace,
        drive: &[DriveRecord],
        cell: &[CellRecord],
        road: &Trace,
    ) -> Result<Samples, RigError> {
        let col = |name: &str| column(trace, "rig trace", name);
        let t = trace.time.clone();
        let w = col("Jrig.f")?;
        let t_im: Vec<f64> = col("ted.e")?
            .iter()
            .zip(col("teq.e")?)
            .map(|(a, b)| a + b)
            .collect();
        let t_dc = col("tdc.e")?;
        let (i_a, v_a, v_s, i_sd, i_sq) = (
            col("La.f")?,
            col("v_a")?,
            col("v_s")?,
            col("vs.f")?,
            col("Lsq.f")?,
        );
        let drive = align(&t, drive, |r| r.t);
        let cell = align(&t, cell, |r| r.t);
        let inverse = road_torque_along(config, &t, &w)?;
        let (simple, simple_w) = simple_model_at(road, &t)?;
        Ok(Samples {
            t,
            w,
            t_im,
            t_dc,
            i_a,
            v_a,
            v_s,
            i_sd,
            i_sq,
            drive,
            cell,
            inverse,
            simple,
            simple_w,
        })
    }

    fn at(&self, k: usize, w_ref: f64, units: Units) -> At {
        let c = self.cell[k];
        At {
            w_ref,
            dv: (self.w[k] - w_ref) * units.kmh,
            observed: c.map_or(f64::NAN, |c| c.command.powertrain_torque),
            virtual_speed: c.map_or(f64::NAN, |c| c.command.virtual_speed),
            p_im: self.t_im[k] * self.w[k],
            p_dc: -self.t_dc[k] * self.w[k],
        }
    }

    /// The values of [`RigRun::COLUMNS`] at sample `k`.
    fn row(&self, k: usize, at: &At, units: Units) -> Vec<f64> {
        let (kmh, rpm) = (units.kmh, units.rpm);
        let (d, c) = (self.drive[k], self.cell[k]);
        vec![
            self.t[k],
            at.w_ref * kmh,
            self.w[k] * kmh,
            at.dv,
            at.w_ref * rpm,
            self.w[k] * rpm,
            self.t_im[k],
            at.observed,
            self.simple[k],
            -self.t_dc[k],
            c.map_or(f64::NAN, |c| c.command.torque),
            d.map_or(f64::NAN, |d| d.torque),
            self.i_a[k],
            self.v_a[k],
            self.v_s[k],
            d.map_or(f64::NAN, |d| d.frequency / (2.0 * std::f64::consts::PI)),
            d.map_or(f64::NAN, |d| d.slip),
            self.inverse[k],
            self.simple_w[k] * kmh,
            at.p_im,
            at.p_dc,
            self.v_s[k] * self.i_sd[k],
            self.v_a[k] * self.i_a[k],
            at.virtual_speed * kmh,
            d.map_or(f64::NAN, |d| if d.limited { 1.0 } else { 0.0 }),
            self.i_sd[k].hypot(self.i_sq[k]),
            self.w[k],
        ]
    }
}

/// The simple model's air-gap torque and shaft speed at the times `t`
/// (NaN where `road` has no sample within 1 ns).
fn simple_model_at(road: &Trace, t: &[f64]) -> Result<(Vec<f64>, Vec<f64>), RigError> {
    let road_col = |name: &str| column(road, "road trace", name);
    let road_rows: Vec<Option<usize>> = {
        let mut j = 0;
        t.iter()
            .map(|&tk| {
                while j + 1 < road.time.len() && road.time[j + 1] <= tk + 1e-9 {
                    j += 1;
                }
                road.time
                    .get(j)
                    .filter(|&&tr| (tr - tk).abs() < 1e-9)
                    .map(|_| j)
            })
            .collect()
    };
    let (road_ted, road_teq, road_w) =
        (road_col("ted.e")?, road_col("teq.e")?, road_col("shaft.f")?);
    let simple: Vec<f64> = road_rows
        .iter()
        .map(|r| r.map_or(f64::NAN, |j| road_ted[j] + road_teq[j]))
        .collect();
    let simple_w: Vec<f64> = road_rows
        .iter()
        .map(|r| r.map_or(f64::NAN, |j| road_w[j]))
        .collect();
    Ok((simple, simple_w))
}

/// Sums and extremes over the samples, for [`RigSummary`].
#[derive(Default)]
struct Stats {
    /// Samples where the observed and the simple model's torque are both
    /// known, and over them the squares of: their difference (all, in
    /// transients, steady), the simple torque, simple − air gap,
    /// observed − air gap.
    counted: usize,
    diff_sq: f64,
    transient_sq: f64,
    n_transient: usize,
    steady_sq: f64,
    simple_sq: f64,
    airgap_sq: f64,
    observer_sq: f64,
    /// Largest |difference| and when.
    max_diff: f64,
    max_diff_t: f64,
    /// Observed − inverse road torque, squared, where both are known.
    inverse_sq: f64,
    n_inverse: usize,
    /// Speed error: largest and sum of squares (km/h).
    max_speed_error: f64,
    speed_error_sq: f64,
    max_p_im: f64,
    max_p_dc: f64,
    /// Drive samples with a limit active.
    limited: usize,
    max_emulation_error: f64,
    /// The first transient that may still contain the current sample.
    next_start: usize,
}

impl Stats {
    fn add(&mut self, s: &Samples, k: usize, at: &At, starts: &[f64], units: Units) {
        let (observed, simple, t) = (at.observed, s.simple[k], s.t[k]);
        self.max_p_im = self.max_p_im.max(at.p_im.abs());
        self.max_p_dc = self.max_p_dc.max(at.p_dc.abs());
        self.max_speed_error = self.max_speed_error.max(at.dv.abs());
        self.speed_error_sq += at.dv * at.dv;
        if s.cell[k].is_some() {
            self.max_emulation_error = self
                .max_emulation_error
                .max(((s.w[k] - at.virtual_speed) * units.kmh).abs());
        }
        if s.drive[k].is_some_and(|d| d.limited) {
            self.limited += 1;
        }
        if observed.is_finite() && s.inverse[k].is_finite() {
            self.inverse_sq += (observed - s.inverse[k]).powi(2);
            self.n_inverse += 1;
        }
        if observed.is_finite() && simple.is_finite() {
            self.torque_difference(t, simple - observed, starts);
            self.simple_sq += simple * simple;
            self.airgap_sq += (simple - s.t_im[k]).powi(2);
            self.observer_sq += (observed - s.t_im[k]).powi(2);
        }
    }

    /// The simple model's torque minus the observed one at `t`, counted
    /// as a transient within [`TRANSIENT_WINDOW`] after one of `starts`.
    fn torque_difference(&mut self, t: f64, diff: f64, starts: &[f64]) {
        self.counted += 1;
        self.diff_sq += diff * diff;
        if diff.abs() > self.max_diff {
            self.max_diff = diff.abs();
            self.max_diff_t = t;
        }
        while self.next_start < starts.len() && starts[self.next_start] + TRANSIENT_WINDOW <= t {
            self.next_start += 1;
        }
        if starts.get(self.next_start).is_some_and(|&s| s <= t + 1e-9) {
            self.transient_sq += diff * diff;
            self.n_transient += 1;
        } else {
            self.steady_sq += diff * diff;
        }
    }

    fn summary(&self, t: &[f64], units: Units, energy: RigEnergy) -> RigSummary {
        let n = t.len();
        let counted = self.counted;
        let rms = |s: f64, m: usize| {
            if m > 0 {
                (s / m as f64).sqrt()
            } else {
                f64::NAN
            }
        };
        RigSummary {
            duration_s: t.last().copied().unwrap_or(0.0) - t.first().copied().unwrap_or(0.0),
            rms_torque_difference_nm: rms(self.diff_sq, counted),
            max_torque_difference_nm: self.max_diff,
            max_torque_difference_t: self.max_diff_t,
            rms_difference_transient_nm: rms(self.transient_sq, self.n_transient),
            rms_difference_steady_nm: rms(self.steady_sq, counted - self.n_transient),
            transient_share: if counted > 0 {
                self.n_transient as f64 / counted as f64
            } else {
                0.0
            },
            rms_airgap_difference_nm: rms(self.airgap_sq, counted),
            rms_observer_error_nm: rms(self.observer_sq, counted),
            rms_simple_torque_nm: rms(self.simple_sq, counted),
            rms_inverse_difference_nm: rms(self.inverse_sq, self.n_inverse),
            max_speed_error_kmh: self.max_speed_error,
            rms_speed_error_kmh: rms(self.speed_error_sq, n),
            max_speed_error_rpm: self.max_speed_error / units.kmh * units.rpm,
            max_im_power_w: self.max_p_im,
            max_dc_power_w: self.max_p_dc,
            drive_limited_share: if n > 0 {
                self.limited as f64 / n as f64
            } else {
                0.0
            },
            max_emulation_error_kmh: self.max_emulation_error,
            energy,
        }
    }
}

/// The scaled road of Fig. 3 (the bond graph of [`road_for_law`],
/// compiled) driven along a speed trace `w(t)` (rad/s at the shaft): at
/// each sample the torque `e(PWT)` for which the model's momentum rate is
/// the trace's, `ṗ = M_s·r_s·ω̇` (the model is affine in its torque input,
/// so two evaluations of its rates give it). `ω̇` by central differences
/// (one-sided at the ends).
pub fn road_torque_along(config: &RigConfig, t: &[f64], w: &[f64]) -> Result<Vec<f64>, RigError> {
    let vehicle = config.scaling.vehicle(&config.vehicle);
    let graph = road_for_law(&vehicle)?;
    let sys = bondcell_equations::derive(&graph)?;
    let mut plant = Plant::new(&sys, &[], &[])?;
    let torque_in = input(&plant, "T_pwt")?;
    let p = plant
        .state_index("car.p")
        .ok_or_else(|| RigError::MissingVariable {
            place: "road model",
            kind: "state",
            name: "car.p".into(),
        })?;
    let n = t.len().min(w.len());
    let rs = config.scaling.wheel_radius;
    let mut x = vec![0.0; plant.state_count()];
    let mut dx = vec![0.0; plant.state_count()];
    let mut u = vec![0.0; plant.input_names().len()];
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let (a, b) = match (k.checked_sub(1), (k + 1 < n).then_some(k + 1)) {
            (Some(a), Some(b)) => (a, b),
            (None, Some(b)) => (k, b),
            (Some(a), None) => (a, k),
            (None, None) => {
                out.push(f64::NAN);
                continue;
            }
        };
        let accel = (w[b] - w[a]) / (t[b] - t[a]);
        x[p] = vehicle.body.test_mass * rs * w[k];
        let target = vehicle.body.test_mass * rs * accel;
        u[torque_in] = 0.0;
        plant.set_inputs(&u)?;
        plant.rates(t[k], &x, &mut dx)?;
        let f0 = dx[p];
        u[torque_in] = 1.0;
        plant.set_inputs(&u)?;
        plant.rates(t[k], &x, &mut dx)?;
        let gain = dx[p] - f0;
        out.push((target - f0) / gain);
    }
    Ok(out)
}

fn energy(config: &RigConfig, trace: &Trace) -> Result<RigEnergy, RigError> {
    let span = |name: &str| -> Result<f64, RigError> {
        let c = trace
            .column(name)
            .ok_or_else(|| RigError::MissingVariable {
                place: "rig trace",
                kind: "column",
                name: name.to_string(),
            })?;
        Ok(c.last().copied().unwrap_or(0.0) - c.first().copied().unwrap_or(0.0))
    };
    let c = config.induction.inverse_gamma();
    let stored = |row: usize| -> Result<(f64, f64), RigError> {
        let v = |name: &str| -> Result<f64, RigError> {
            let i = trace
                .column_index(name)
                .ok_or_else(|| RigError::MissingVariable {
                    place: "rig trace",
                    kind: "column",
                    name: name.to_string(),
                })?;
            Ok(trace.rows[row][i])
        };
        let magnetic = 0.5 * (v("Lsd.p")?.powi(2) + v("Lsq.p")?.powi(2)) / c.leakage
            + 0.5 * (v("LMd.p")?.powi(2) + v("LMq.p")?.powi(2)) / c.magnetizing
            + 0.5 * v("La.p")?.powi(2) / config.dc.armature_inductance;
        let kinetic = 0.5 * v("Jrig.p")?.powi(2) / config.mechanics.inertia;
        Ok((kinetic, magnetic))
    };
    let last = trace.rows.len().saturating_sub(1);
    let (k0, m0) = stored(0)?;
    let (k1, m1) = stored(last)?;
    let e = RigEnergy {
        im_electrical: span("E_im_in")?,
        dc_electrical: span("E_dc_in")?,
        im_shaft: span("E_im_shaft")?,
        dc_shaft: span("E_dc_shaft")?,
        stator_copper: span("E_cu_stator")?,
        rotor_copper: span("E_cu_rotor")?,
        armature_copper: span("E_cu_armature")?,
        friction: span("E_friction")?,
        kinetic: k1 - k0,
        magnetic: m1 - m0,
        residual: 0.0,
    };
    Ok(RigEnergy {
        residual: e.im_electrical + e.dc_electrical
            - e.stator_copper
            - e.rotor_copper
            - e.armature_copper
            - e.friction
            - e.kinetic
            - e.magnetic,
        ..e
    })
}
