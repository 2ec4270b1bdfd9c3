//! The stability map of eq. 5 against shaft stiffness and controller rate,
//! sensorless (eq. 6) and with the torque sensor.

use std::fmt::Write as _;

use bondcell_cellctl::{CellMachine, Config, Loss, Mode, RoadTarget, TorqueSource};

use super::linear::{
    close_loop, inner_loop, modes, AppliedTorque, ClosedLoop, CurrentModel, LinearController,
    Modes, OperatingPoint,
};
use super::model::{two_mass_resonance, ExtendedSpec};
use super::sim::StepTest;
use super::ExtendedError;

/// The observer's filter time constant at each rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ObserverTau {
    /// The same τ (s) at every rate (raised to `dt/2` where the controller
    /// would refuse it).
    Fixed(f64),
    /// τ = this many controller periods (at least 1/2).
    Periods(f64),
}

impl ObserverTau {
    /// τ (s) at period `dt`.
    pub fn at(self, dt: f64) -> f64 {
        match self {
            ObserverTau::Fixed(t) => t.max(0.5 * dt),
            ObserverTau::Periods(n) => n.max(0.5) * dt,
        }
    }
}

/// What [`stability_map`] sweeps.
#[derive(Clone, Debug, PartialEq)]
pub struct MapConfig {
    /// The cell, machine, current loop and powertrain; its shaft's damping
    /// ratio is kept at every stiffness.
    pub spec: ExtendedSpec,
    /// Shaft stiffnesses (N·m/rad).
    pub stiffness: Vec<f64>,
    /// Cell controller rates (Hz); each must divide the current loop's rate
    /// when [`CurrentModel::Sampled`].
    pub rates: Vec<f64>,
    /// The observer's τ.
    pub tau: ObserverTau,
    /// The virtual vehicle's PI gains.
    pub virtual_gains: VirtualGains,
    /// The current loop in the analysis, or an ideal torque source.
    pub current: CurrentModel,
    /// What the observer takes for the applied torque.
    pub applied: AppliedTorque,
    /// Cruise speed of the operating point (rad/s).
    pub speed: f64,
    /// The emulated vehicle.
    pub road: RoadTarget,
    /// What the two-mass controller assumes, as factors of the true rig:
    /// `(J_p assumed / J_p, K assumed / K)`; `(1, 1)`: no model error.
    pub assumed: (f64, f64),
}

/// The virtual vehicle's PI gains at each rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VirtualGains {
    /// [`Mode::virtual_vehicle`] at each rate: `kp = 0.25·J_cell/dt`,
    /// `ki = kp²/(4·J_cell)` (the speed loop's bandwidth grows with the rate).
    PerRate,
    /// The same `(kp, ki)` at every rate (e.g. the cell's default
    /// `ROBUST`, 50 N·m·s/rad and 2500 N·m/rad); the controller refuses
    /// rates with `kp·dt/J_cell ≥ 1`.
    Fixed(f64, f64),
}

/// `n` log-spaced values from `lo` to `hi` inclusive.
pub fn log_space(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if n < 2 {
        return vec![lo];
    }
    let (a, b) = (lo.log10(), hi.log10());
    (0..n)
        .map(|i| 10f64.powf(a + (b - a) * i as f64 / (n - 1) as f64))
        .collect()
}

/// Cell controller rates that divide 20 kHz, 100 Hz … 20 kHz.
pub const MAP_RATES: [f64; 8] = [
    100.0, 200.0, 500.0, 1000.0, 2000.0, 5000.0, 10_000.0, 20_000.0,
];

impl MapConfig {
    /// The paper's cell (Table II, [`ExtendedSpec::table_ii`]) on the Table I
    /// car at 50 km/h, with a physical powertrain inertia of
    /// `powertrain_inertia` kg·m² on the shaft: K from 10² to 10⁶ N·m/rad
    /// (33 points, 8 per decade), the rates of [`MAP_RATES`], the observer
    /// at τ = 5 ms (the value the cell's sensorless tests use at 1 kHz),
    /// the current loop sampled at 20 kHz, the observer told the command.
    ///
    /// The powertrain inertia is what turns on the powertrain's side of the
    /// shaft, referred to the cell's shaft — not the emulated vehicle's
    /// `M·r_w² = 133 kg·m²`, which exists only in the controller. 0.5 kg·m²
    /// stands for an electric drive unit or an engine in a high gear seen
    /// at a wheel-hub cell; [`MapConfig::table_ii`]`(0.06)` puts the Table
    /// III rig's combined inertia there instead (a light powertrain, below
    /// the cell's own 0.252).
    pub fn table_ii(powertrain_inertia: f64) -> MapConfig {
        MapConfig {
            spec: ExtendedSpec::table_ii(powertrain_inertia, 1e4),
            stiffness: log_space(1e2, 1e6, 33),
            rates: MAP_RATES.to_vec(),
            tau: ObserverTau::Fixed(5e-3),
            virtual_gains: VirtualGains::PerRate,
            current: CurrentModel::Sampled,
            applied: AppliedTorque::Command,
            speed: 50.0 / 3.6 / 0.32,
            road: RoadTarget::table_i(),
            assumed: (1.0, 1.0),
        }
    }

    /// The same with a coarser grid (9 stiffnesses, 4 rates): for tests.
    pub fn coarse(powertrain_inertia: f64) -> MapConfig {
        MapConfig {
            stiffness: log_space(1e2, 1e6, 9),
            rates: vec![100.0, 1000.0, 5000.0, 20_000.0],
            ..MapConfig::table_ii(powertrain_inertia)
        }
    }

    /// The cell controller of `variant` at `rate` (the observer's τ from
    /// [`MapConfig::tau`]): the Table II machine's limits, the cell's
    /// inertia and loss as the spec has them (no model error).
    pub fn controller(&self, rate: f64, variant: Variant) -> Config {
        let (mut mode, source) = variant.controller(
            rate,
            self.tau.at(1.0 / rate),
            self.spec.cell_inertia(),
            self.virtual_gains,
        );
        if let Mode::TwoMass(t) = &mut mode {
            // The rig the controller is told of (the spec's, off by
            // `assumed`).
            t.powertrain_inertia = self.spec.powertrain_inertia * self.assumed.0;
            t.stiffness = self.spec.shaft.stiffness * self.assumed.1;
            t.damping = self.spec.shaft.damping * self.assumed.1.sqrt();
        }
        Config {
            road: self.road,
            cell: CellMachine {
                inertia: self.spec.cell_inertia(),
                loss: Loss::Viscous(self.spec.machine.friction),
                ..CellMachine::table_ii()
            },
            source,
            mode,
            period: 1.0 / rate,
        }
    }
}

/// One mode summary at a point of the map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointModes {
    /// Largest eigenvalue magnitude apart from the emulated vehicle's own
    /// slow mode (< 1 stable).
    pub radius: f64,
    /// `ln(radius)/dt` (1/s).
    pub growth_rate: f64,
    /// Frequency of that mode as sampled (Hz, aliased into 0 … rate/2).
    pub frequency: f64,
    /// Everything inside the unit circle.
    pub stable: bool,
    /// Damping ratio of the least-damped ringing mode (NaN: none).
    pub ringing_damping: f64,
    /// Its frequency as sampled (Hz).
    pub ringing_frequency: f64,
    /// Its magnitude.
    pub ringing_radius: f64,
    /// Gain margin of the loop broken at the drive's torque input (dB;
    /// infinite: the phase never reaches ±180°). Meaningful where stable.
    pub gain_margin_db: f64,
    /// Phase margin there (degrees; infinite: `|L|` never crosses 1).
    pub phase_margin_deg: f64,
}

impl PointModes {
    /// The modes `m` and the margins of `cl`.
    pub fn of(m: &Modes, cl: &ClosedLoop) -> PointModes {
        let mg = cl.margins();
        PointModes {
            gain_margin_db: mg.gain_margin_db(),
            phase_margin_deg: mg.phase_margin_deg(),
            ..PointModes::from(m)
        }
    }
}

impl From<&Modes> for PointModes {
    /// The modes alone (margins NaN).
    fn from(m: &Modes) -> PointModes {
        let (d, f, r) = m.ringing.map_or((f64::NAN, f64::NAN, f64::NAN), |z| {
            (m.damping_of(z), m.frequency_of(z), z.re.hypot(z.im))
        });
        PointModes {
            radius: m.radius,
            growth_rate: m.growth_rate(),
            frequency: m.frequency(),
            stable: m.stable(),
            ringing_damping: d,
            ringing_frequency: f,
            ringing_radius: r,
            gain_margin_db: f64::NAN,
            phase_margin_deg: f64::NAN,
        }
    }
}

/// The six loops the map compares: eq. 5 (inverse dynamics), the virtual
/// vehicle or the two-mass controller ([`Mode::TwoMass`]), each sensorless
/// or with the torque sensor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Variant {
    /// Eq. 5, sensorless: the observer of eq. 6.
    Observer,
    /// Eq. 5 with the shaft torque sensor.
    Sensor,
    /// The virtual vehicle, sensorless.
    VirtualObserver,
    /// The virtual vehicle with the torque sensor.
    VirtualSensor,
    /// The two-mass controller, sensorless (its Kalman filter on speed and
    /// the applied torque).
    TwoMassObserver,
    /// The two-mass controller with the torque sensor.
    TwoMassSensor,
}

impl Variant {
    /// All six, in column order.
    pub const ALL: [Variant; 6] = [
        Variant::Observer,
        Variant::Sensor,
        Variant::VirtualObserver,
        Variant::VirtualSensor,
        Variant::TwoMassObserver,
        Variant::TwoMassSensor,
    ];

    /// A short name (CSV prefix).
    pub fn name(self) -> &'static str {
        match self {
            Variant::Observer => "eq5_observer",
            Variant::Sensor => "eq5_sensor",
            Variant::VirtualObserver => "virtual_observer",
            Variant::VirtualSensor => "virtual_sensor",
            Variant::TwoMassObserver => "two_mass_observer",
            Variant::TwoMassSensor => "two_mass_sensor",
        }
    }

    /// The mode, as `--mode` names it.
    pub fn mode_name(self) -> &'static str {
        match self {
            Variant::Observer | Variant::Sensor => "eq5",
            Variant::VirtualObserver | Variant::VirtualSensor => "virtual",
            Variant::TwoMassObserver | Variant::TwoMassSensor => "two-mass",
        }
    }

    /// Where the powertrain torque comes from: `sensor` or `observer`.
    pub fn torque_source(self) -> &'static str {
        if self.sensorless() {
            "observer"
        } else {
            "sensor"
        }
    }

    /// Without the torque sensor.
    pub fn sensorless(self) -> bool {
        matches!(
            self,
            Variant::Observer | Variant::VirtualObserver | Variant::TwoMassObserver
        )
    }

    /// In words, for a reader of the table.
    pub fn describe(self) -> &'static str {
        match self {
            Variant::Observer => "eq. 5, sensorless (eq. 6)",
            Variant::Sensor => "eq. 5, torque sensor",
            Variant::VirtualObserver => "virtual vehicle, sensorless",
            Variant::VirtualSensor => "virtual vehicle, torque sensor",
            Variant::TwoMassObserver => "two-mass, sensorless",
            Variant::TwoMassSensor => "two-mass, torque sensor",
        }
    }

    /// The variant of a mode and torque source.
    pub fn of(mode: &Mode, sensor: bool) -> Variant {
        match (mode, sensor) {
            (Mode::InverseDynamics, false) => Variant::Observer,
            (Mode::InverseDynamics, true) => Variant::Sensor,
            (Mode::VirtualVehicle { .. }, false) => Variant::VirtualObserver,
            (Mode::VirtualVehicle { .. }, true) => Variant::VirtualSensor,
            (Mode::TwoMass(_), false) => Variant::TwoMassObserver,
            (Mode::TwoMass(_), true) => Variant::TwoMassSensor,
        }
    }

    fn index(self) -> usize {
        self as usize
    }

    /// The controller's mode and source at `rate` with observer time
    /// constant `tau` and the cell inertia `j_cell`. The virtual vehicle's
    /// gains are [`Mode::virtual_vehicle`]'s (`kp = 0.25·J/dt`, critically
    /// damped), scaled with the rate, or `gains`' fixed pair; the two-mass
    /// mode's are [`Mode::two_mass`]'s at the rate, on a rigid shaft with
    /// no powertrain inertia ([`MapConfig::controller`] tells it the rig).
    pub fn controller(
        self,
        rate: f64,
        tau: f64,
        j_cell: f64,
        gains: VirtualGains,
    ) -> (Mode, TorqueSource) {
        let dt = 1.0 / rate;
        let obs = TorqueSource::Observer { tau };
        let vv = match gains {
            VirtualGains::PerRate => Mode::virtual_vehicle(j_cell, dt),
            VirtualGains::Fixed(kp, ki) => Mode::VirtualVehicle { kp, ki },
        };
        let tm = Mode::two_mass(j_cell, dt, 0.0, f64::INFINITY, 0.0);
        match self {
            Variant::Observer => (Mode::InverseDynamics, obs),
            Variant::Sensor => (Mode::InverseDynamics, TorqueSource::Sensor),
            Variant::VirtualObserver => (vv, obs),
            Variant::VirtualSensor => (vv, TorqueSource::Sensor),
            Variant::TwoMassObserver => (tm, obs),
            Variant::TwoMassSensor => (tm, TorqueSource::Sensor),
        }
    }
}

/// One (K, rate) point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapPoint {
    /// Shaft stiffness (N·m/rad).
    pub stiffness: f64,
    /// Cell controller rate (Hz).
    pub rate: f64,
    /// Observer τ used (s).
    pub tau: f64,
    /// Two-mass resonance ω_r = √(K·(J1+J2)/(J1·J2)) (rad/s).
    pub resonance: f64,
    /// The modes of each [`Variant`], in [`Variant::ALL`] order.
    pub modes: [PointModes; 6],
}

impl MapPoint {
    /// Controller rate over the resonance frequency, `f_s/f_r`.
    pub fn rate_ratio(&self) -> f64 {
        self.rate * 2.0 * std::f64::consts::PI / self.resonance
    }

    /// The modes of `v`.
    pub fn get(&self, v: Variant) -> &PointModes {
        &self.modes[v.index()]
    }
}

/// Where, at one rate, a loop goes unstable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Boundary {
    /// Rate (Hz).
    pub rate: f64,
    /// Which loop.
    pub variant: Variant,
    /// The stiffest shaft still stable below the first unstable one
    /// (N·m/rad); `None` when the softest is unstable already.
    pub last_stable: Option<f64>,
    /// The softest unstable shaft (N·m/rad); `None`: stable over the map.
    pub first_unstable: Option<f64>,
    /// Stable again from this stiffness (N·m/rad), if the unstable band
    /// closes inside the map.
    pub stable_again: Option<f64>,
    /// `f_s/f_r` at the onset (geometric mean of the two points around it).
    pub rate_ratio: Option<f64>,
}

/// The swept map.
#[derive(Clone, Debug)]
pub struct StabilityMap {
    /// What was swept.
    pub config: MapConfig,
    /// Points, rate-major (all stiffnesses of the first rate, then the next).
    pub points: Vec<MapPoint>,
}

/// Eigenvalues and margins of the sampled closed loop at every (K, rate)
/// of `config`, for the six [`Variant`]s.
pub fn stability_map(config: &MapConfig) -> Result<StabilityMap, ExtendedError> {
    let mut points = Vec::with_capacity(config.rates.len() * config.stiffness.len());
    for &rate in &config.rates {
        let tau = config.tau.at(1.0 / rate);
        for &k in &config.stiffness {
            let spec = config.spec.with_stiffness(k);
            let m = analyse(&spec, config, rate, tau)?;
            points.push(MapPoint {
                stiffness: k,
                rate,
                tau,
                resonance: spec.resonance(),
                modes: m,
            });
        }
    }
    Ok(StabilityMap {
        config: config.clone(),
        points,
    })
}

/// The modes and margins of the sampled loop with `spec`'s shaft at `rate`
/// (observer τ = `tau`), for each [`Variant`] in [`Variant::ALL`] order.
pub fn analyse(
    spec: &ExtendedSpec,
    config: &MapConfig,
    rate: f64,
    tau: f64,
) -> Result<[PointModes; 6], ExtendedError> {
    let inner = inner_loop(spec, config.current, 1.0 / rate)?;
    let one = |v: Variant| -> Result<PointModes, ExtendedError> {
        let cfg = MapConfig {
            tau: ObserverTau::Fixed(tau),
            spec: *spec,
            ..config.clone()
        }
        .controller(rate, v);
        cfg.validate()
            .map_err(|source| ExtendedError::Controller { rate, source })?;
        let op = OperatingPoint::cruise(&cfg, config.speed);
        let ctl = LinearController::new(&cfg, &op, config.applied)?;
        let cl = close_loop(&inner, &ctl);
        let m = modes(
            &cl,
            op.road_slope / (cfg.road.inertia() + spec.powertrain_inertia),
        )?;
        Ok(PointModes::of(&m, &cl))
    };
    Ok([
        one(Variant::Observer)?,
        one(Variant::Sensor)?,
        one(Variant::VirtualObserver)?,
        one(Variant::VirtualSensor)?,
        one(Variant::TwoMassObserver)?,
        one(Variant::TwoMassSensor)?,
    ])
}

/// One loop of the map, in full: the controller, the operating point, the
/// closed loop and its modes.
#[derive(Clone, Debug)]
pub struct PointLoop {
    /// The plant.
    pub spec: ExtendedSpec,
    /// The cell controller.
    pub controller: Config,
    /// Where it is linearised.
    pub operating_point: OperatingPoint,
    /// The sampled closed loop.
    pub closed: ClosedLoop,
    /// Its modes.
    pub modes: Modes,
    /// The map's settings it came from.
    pub map: MapConfig,
}

/// The loop of `variant` at stiffness `k` and `rate` of `config`.
pub fn point_loop(
    config: &MapConfig,
    k: f64,
    rate: f64,
    variant: Variant,
) -> Result<PointLoop, ExtendedError> {
    let spec = config.spec.with_stiffness(k);
    let inner = inner_loop(&spec, config.current, 1.0 / rate)?;
    let cfg = MapConfig {
        spec,
        ..config.clone()
    }
    .controller(rate, variant);
    cfg.validate()
        .map_err(|source| ExtendedError::Controller { rate, source })?;
    let op = OperatingPoint::cruise(&cfg, config.speed);
    let closed = close_loop(&inner, &LinearController::new(&cfg, &op, config.applied)?);
    let modes = modes(
        &closed,
        op.road_slope / (cfg.road.inertia() + spec.powertrain_inertia),
    )?;
    Ok(PointLoop {
        spec,
        controller: cfg,
        operating_point: op,
        closed,
        modes,
        map: config.clone(),
    })
}

impl PointLoop {
    /// The same loop in time: a powertrain torque step of `step` N·m for
    /// `duration` s ([`simulate_step`](super::simulate_step)).
    pub fn step_test(&self, step: f64, duration: f64) -> StepTest {
        StepTest {
            spec: self.spec,
            config: self.controller,
            current: self.map.current,
            applied: self.map.applied,
            speed: self.map.speed,
            step,
            duration,
        }
    }
}

/// The stiffness (N·m/rad) between `k_stable` and `k_unstable` where `v`
/// at `rate` turns unstable, by bisection on log K to 0.1 %.
pub fn refine_boundary(
    config: &MapConfig,
    rate: f64,
    v: Variant,
    k_stable: f64,
    k_unstable: f64,
) -> Result<f64, ExtendedError> {
    let tau = config.tau.at(1.0 / rate);
    let stable = |k: f64| -> Result<bool, ExtendedError> {
        Ok(analyse(&config.spec.with_stiffness(k), config, rate, tau)?[v.index()].stable)
    };
    let (mut a, mut b) = (k_stable, k_unstable);
    while (b / a).ln().abs() > 1e-3 {
        let m = (a * b).sqrt();
        if stable(m)? {
            a = m;
        } else {
            b = m;
        }
    }
    Ok((a * b).sqrt())
}

impl StabilityMap {
    /// The points of one rate, in stiffness order.
    pub fn at_rate(&self, rate: f64) -> Vec<&MapPoint> {
        self.points.iter().filter(|p| p.rate == rate).collect()
    }

    /// The boundary at every rate, for every variant.
    pub fn boundaries(&self) -> Vec<Boundary> {
        let mut out = Vec::new();
        for &rate in &self.config.rates {
            let pts = self.at_rate(rate);
            for variant in Variant::ALL {
                let stable = |p: &MapPoint| p.get(variant).stable;
                let first = pts.iter().position(|p| !stable(p));
                let (last_stable, first_unstable, stable_again, rate_ratio) = match first {
                    None => (None, None, None, None),
                    Some(i) => {
                        let again = pts[i..]
                            .iter()
                            .position(|p| stable(p))
                            .map(|j| pts[i + j].stiffness);
                        let before = if i > 0 { Some(pts[i - 1]) } else { None };
                        let ratio = before.map(|b| (b.rate_ratio() * pts[i].rate_ratio()).sqrt());
                        (
                            before.map(|b| b.stiffness),
                            Some(pts[i].stiffness),
                            again,
                            ratio,
                        )
                    }
                };
                out.push(Boundary {
                    rate,
                    variant,
                    last_stable,
                    first_unstable,
                    stable_again,
                    rate_ratio,
                });
            }
        }
        out
    }

    /// Every point as CSV: `rate_hz, stiffness_nm_per_rad, tau_s,
    /// resonance_hz, rate_over_resonance` (`f_s/f_r`, the controller's
    /// sample rate over the shaft's two-mass resonance), then per variant
    /// ([`Variant::name`]) `_radius` (largest |z| but the vehicle's),
    /// `_growth_per_s`, `_mode_hz`, `_stable` (1/0), `_ringing_damping`
    /// (damping ratio of the least-damped ringing mode), `_ringing_hz`,
    /// `_gain_margin_db`, `_phase_margin_deg`.
    pub fn to_csv(&self) -> String {
        let mut s =
            String::from("rate_hz,stiffness_nm_per_rad,tau_s,resonance_hz,rate_over_resonance");
        for v in Variant::ALL {
            let n = v.name();
            let _ = write!(s, ",{n}_radius,{n}_growth_per_s,{n}_mode_hz,{n}_stable,{n}_ringing_damping,{n}_ringing_hz,{n}_gain_margin_db,{n}_phase_margin_deg");
        }
        s.push('\n');
        for p in &self.points {
            let _ = write!(
                s,
                "{},{},{},{},{}",
                p.rate,
                p.stiffness,
                p.tau,
                p.resonance / (2.0 * std::f64::consts::PI),
                p.rate_ratio()
            );
            for m in &p.modes {
                let _ = write!(
                    s,
                    ",{},{},{},{},{},{},{},{}",
                    m.radius,
                    m.growth_rate,
                    m.frequency,
                    u8::from(m.stable),
                    m.ringing_damping,
                    m.ringing_frequency,
                    m.gain_margin_db,
                    m.phase_margin_deg
                );
            }
            s.push('\n');
        }
        s
    }

    /// The gains each variant ran with at `rate`: `kp` (N·m·s/rad), `ki`
    /// (N·m/rad), the two-mass observer's bandwidth `ω_o` (rad/s).
    pub fn gains_at(&self, rate: f64, v: Variant) -> String {
        let cfg = self.config.controller(rate, v);
        match cfg.mode {
            Mode::InverseDynamics => match cfg.source {
                TorqueSource::Observer { tau } => format!("observer τ = {:.1} ms", tau * 1e3),
                TorqueSource::Sensor => "no gains".into(),
            },
            Mode::VirtualVehicle { kp, ki } => format!("kp {}, ki {}", sig(kp), sig(ki)),
            Mode::TwoMass(t) => format!(
                "ω_o {}, kp {}, ki {}",
                sig(t.bandwidth),
                sig(t.kp),
                sig(t.ki)
            ),
        }
    }

    /// Every (point, variant) as a JSON-ready record.
    pub fn records(&self) -> Vec<MapRecord> {
        let mut out = Vec::with_capacity(self.points.len() * Variant::ALL.len());
        for p in &self.points {
            for v in Variant::ALL {
                let m = p.get(v);
                let cfg = self.config.controller(p.rate, v);
                let (kp, ki) = cfg.mode.speed_gains().unwrap_or((0.0, 0.0));
                out.push(MapRecord {
                    mode: v.mode_name(),
                    torque_source: v.torque_source(),
                    rate_hz: p.rate,
                    stiffness: p.stiffness,
                    damping: m.ringing_damping,
                    gain_margin_db: m.gain_margin_db,
                    phase_margin_deg: m.phase_margin_deg,
                    stable: m.stable,
                    kp,
                    ki,
                    rate_over_resonance: p.rate_ratio(),
                });
            }
        }
        out
    }

    /// A text table about 70 columns wide: one row per stiffness (every
    /// `step`-th), one column per rate, each cell the six variants in
    /// [`Variant::ALL`] order as `o` (stable) or `X` (unstable); then the
    /// gains per rate and the boundaries in words.
    pub fn table(&self, step: usize) -> String {
        let mut s = String::new();
        let cfg = &self.config;
        let j_red = reduced(cfg.spec.powertrain_inertia, cfg.spec.cell_inertia());
        let _ = writeln!(
            s,
            "Stability of the cell controllers on a compliant shaft\n  powertrain inertia {} kg·m², cell inertia {} kg·m², shaft damping {:.0} % of critical\n  current loop {}; eq. 6 observer time constant {}{}",
            cfg.spec.powertrain_inertia,
            cfg.spec.cell_inertia(),
            100.0 * cfg.spec.shaft.damping / (2.0 * (cfg.spec.shaft.stiffness * j_red).sqrt()),
            match cfg.current {
                CurrentModel::Sampled => format!("sampled at {} kHz", cfg.spec.current.rate / 1e3),
                CurrentModel::Ideal => "ideal (the torque as commanded)".into(),
            },
            match cfg.tau {
                ObserverTau::Fixed(t) => format!("{} ms at every rate", t * 1e3),
                ObserverTau::Periods(n) => format!("{n} controller periods"),
            },
            if cfg.assumed == (1.0, 1.0) {
                String::new()
            } else {
                format!(
                    "\n  the two-mass controller assumes {:.0} % of the powertrain inertia and {:.0} % of the stiffness",
                    100.0 * cfg.assumed.0,
                    100.0 * cfg.assumed.1
                )
            }
        );
        let _ = writeln!(s, "Each cell: o stable, X unstable, for");
        for (i, v) in Variant::ALL.iter().enumerate() {
            let _ = writeln!(s, "  {}. {}", i + 1, v.describe());
        }
        let _ = write!(s, "{:>9}", "K N·m/rad");
        for &rate in &cfg.rates {
            let _ = write!(s, " {:>6}", rate_label(rate));
        }
        s.push('\n');
        for (i, &k) in cfg.stiffness.iter().enumerate().step_by(step.max(1)) {
            let _ = write!(s, "{:>9.1e}", k);
            for &rate in &cfg.rates {
                let cells: String = self
                    .at_rate(rate)
                    .get(i)
                    .map(|p| {
                        Variant::ALL
                            .iter()
                            .map(|v| if p.get(*v).stable { 'o' } else { 'X' })
                            .collect()
                    })
                    .unwrap_or_default();
                let _ = write!(s, " {:>6}", cells);
            }
            s.push('\n');
        }
        let _ = writeln!(
            s,
            "Gains per rate (kp N·m·s/rad, ki N·m/rad, two-mass observer bandwidth ω_o rad/s):"
        );
        for &rate in &cfg.rates {
            let _ = writeln!(
                s,
                "  {:>6}: virtual {}; two-mass {}",
                rate_label(rate),
                self.gains_at(rate, Variant::VirtualSensor),
                self.gains_at(rate, Variant::TwoMassSensor)
            );
        }
        let _ = writeln!(
            s,
            "Where stability is lost (K in N·m/rad; f_s/f_r: the controller's sample\n  rate over the shaft's two-mass resonance frequency at the onset):"
        );
        let mut any = false;
        for b in self.boundaries() {
            if let Some(k) = b.first_unstable {
                any = true;
                let _ = writeln!(
                    s,
                    "  {:>6}, {}: unstable from K {:.2e}{}{}",
                    rate_label(b.rate),
                    b.variant.describe(),
                    k,
                    b.stable_again
                        .map(|k| format!(", stable from {k:.2e}"))
                        .unwrap_or_default(),
                    b.rate_ratio
                        .map(|r| format!(" (f_s/f_r ≈ {r:.0})"))
                        .unwrap_or_else(|| " (from the softest)".into()),
                );
            }
        }
        if !any {
            let _ = writeln!(s, "  nowhere on this map");
        }
        s
    }

    /// For a plot: per rate, `(label, log10 K, y)` of variant `v`, `y` the
    /// largest |z| but the vehicle's.
    pub fn series(&self, v: Variant) -> Vec<(String, Vec<f64>, Vec<f64>)> {
        self.config
            .rates
            .iter()
            .map(|&rate| {
                let pts = self.at_rate(rate);
                let x = pts.iter().map(|p| p.stiffness.log10()).collect();
                let y = pts.iter().map(|p| p.get(v).radius).collect();
                (format!("{} Hz", rate), x, y)
            })
            .collect()
    }
}

impl StabilityMap {
    /// For a plot: per rate, `(label, log10 K, ζ %)` of variant `v`: the
    /// damping ratio of the least-damped ringing mode in percent (negative:
    /// unstable), limited to `[lo, hi]` so that one wild point does not
    /// flatten the rest.
    pub fn damping_series(
        &self,
        v: Variant,
        lo: f64,
        hi: f64,
    ) -> Vec<(String, Vec<f64>, Vec<f64>)> {
        self.config
            .rates
            .iter()
            .map(|&rate| {
                let pts = self.at_rate(rate);
                let x = pts.iter().map(|p| p.stiffness.log10()).collect();
                let y = pts
                    .iter()
                    .map(|p| (100.0 * p.get(v).ringing_damping).clamp(lo, hi))
                    .collect();
                (format!("{} Hz", rate), x, y)
            })
            .collect()
    }
}

/// One (point, variant) of the map, as `cell stability --json` lists it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapRecord {
    /// `eq5`, `virtual` or `two-mass`.
    pub mode: &'static str,
    /// `sensor` or `observer`.
    pub torque_source: &'static str,
    /// Controller rate (Hz).
    pub rate_hz: f64,
    /// Shaft stiffness (N·m/rad).
    pub stiffness: f64,
    /// Damping ratio of the least-damped ringing mode (negative: unstable).
    pub damping: f64,
    /// Gain margin (dB) of the loop broken at the drive's torque input.
    pub gain_margin_db: f64,
    /// Phase margin (degrees) there.
    pub phase_margin_deg: f64,
    /// All eigenvalues inside the unit circle.
    pub stable: bool,
    /// The speed PI's proportional gain (N·m·s/rad; 0 for eq. 5).
    pub kp: f64,
    /// Its integral gain (N·m/rad).
    pub ki: f64,
    /// `f_s/f_r`.
    pub rate_over_resonance: f64,
}

/// `100 Hz`, `2 kHz`.
fn rate_label(rate: f64) -> String {
    if rate >= 1000.0 {
        format!("{}kHz", rate / 1000.0)
    } else {
        format!("{rate}Hz")
    }
}

/// Three significant digits, no exponent for ordinary sizes.
fn sig(x: f64) -> String {
    if x == 0.0 || (1e-2..1e6).contains(&x.abs()) {
        let digits = (2 - x.abs().log10().floor() as i32).max(0) as usize;
        let digits = if x == 0.0 { 0 } else { digits };
        format!("{x:.digits$}")
    } else {
        format!("{x:.2e}")
    }
}

fn reduced(j1: f64, j2: f64) -> f64 {
    j1 * j2 / (j1 + j2)
}

/// `f_s/f_r` of a shaft of stiffness `k` between `j1` and `j2` at `rate` Hz.
pub fn rate_over_resonance(rate: f64, k: f64, j1: f64, j2: f64) -> f64 {
    rate * 2.0 * std::f64::consts::PI / two_mass_resonance(k, j1, j2)
}
