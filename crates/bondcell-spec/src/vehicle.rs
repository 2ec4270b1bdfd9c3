//! A vehicle as data: body, road load, powertrain, battery and controller,
//! in SI units. [`VehicleSpec::from_document`] reads it from a data file
//! (`vehicles/*.toml`); the vehicle crate builds its bond graph from it.

use crate::reader::{Bound, Sink, Table};
use crate::units::Kind;
use crate::Problem;

/// Which machines drive the wheels, and how.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Architecture {
    /// An engine through a launch device and a gearbox; no traction battery.
    Conventional,
    /// Engine and motor on one shaft before the gearbox (Table I).
    Parallel,
    /// Engine on the carrier of a planetary gear set, a generator (MG1) on
    /// its sun, the ring to the final drive with the traction motor (MG2):
    /// the Toyota hybrid transaxle.
    PowerSplit,
    /// Engine and generator on one shaft, charging the battery; a traction
    /// motor alone drives the wheels.
    Series,
}

impl Architecture {
    /// The word used in data files.
    pub fn name(self) -> &'static str {
        match self {
            Architecture::Conventional => "conventional",
            Architecture::Parallel => "parallel",
            Architecture::PowerSplit => "power_split",
            Architecture::Series => "series",
        }
    }

    /// Whether the car has a traction battery and motor.
    pub fn is_hybrid(self) -> bool {
        self != Architecture::Conventional
    }

    /// Whether the engine's speed is a state of its own (behind a launch
    /// device, on a planetary carrier, on a generator), so that it needs an
    /// inertia.
    pub fn engine_turns_freely(self) -> bool {
        self != Architecture::Parallel
    }
}

/// The car's body on its wheels.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Test mass (kg): the mass the road load and the grade act on
    /// (equivalent test weight in 40 CFR 1066).
    pub test_mass: f64,
    /// Rolling radius of the driven wheels (m).
    pub wheel_radius: f64,
    /// Rotating inertia of all wheels, brakes and half-shafts about their
    /// axles (kg·m²); it adds `J/r²` to the inertial mass.
    pub wheel_inertia: f64,
    /// Gravity (m/s²).
    pub gravity: f64,
}

impl Body {
    /// The mass that the wheels' inertia adds, `J_wheels/r_w²` (kg).
    pub fn wheel_mass(&self) -> f64 {
        self.wheel_inertia / (self.wheel_radius * self.wheel_radius)
    }
}

/// How the road resists the car.
#[derive(Clone, Debug, PartialEq)]
pub enum RoadLoad {
    /// The paper's physical form: rolling `k·M·g`, drag `½ρ·Cw·A·v²`.
    Physical {
        /// Rolling resistance coefficient `k`.
        rolling_coefficient: f64,
        /// Drag area `Cw·A` (m²).
        drag_area: f64,
        /// Air density ρ (kg/m³).
        air_density: f64,
    },
    /// Coastdown target coefficients, `F = A + B·v + C·v²` (40 CFR
    /// 1066.210): A (N), B (N·s/m), C (N·s²/m²).
    Coastdown {
        /// Constant term (N).
        a: f64,
        /// Linear term (N·s/m).
        b: f64,
        /// Quadratic term (N·s²/m²).
        c: f64,
    },
}

impl RoadLoad {
    /// `(A, B, C)` in SI for a car of `mass` under `gravity`: the road
    /// load on the flat at speed `v` is `A + B·v + C·v·|v|`, the
    /// rolling term fading at standstill.
    pub fn coefficients(&self, mass: f64, gravity: f64) -> (f64, f64, f64) {
        match *self {
            RoadLoad::Physical {
                rolling_coefficient,
                drag_area,
                air_density,
            } => (
                rolling_coefficient * mass * gravity,
                0.0,
                0.5 * air_density * drag_area,
            ),
            RoadLoad::Coastdown { a, b, c } => (a, b, c),
        }
    }
}

/// The road's grade.
#[derive(Clone, Debug, PartialEq)]
pub enum Grade {
    /// The drive cycle's grade column (zero for the standard cycles).
    FromCycle,
    /// A constant grade (rise over run).
    Constant(f64),
    /// A grade by distance: breakpoints (m, increasing) and grades,
    /// linear between them, held beyond the ends.
    Profile {
        /// Distance (m).
        distance_m: Vec<f64>,
        /// Grade (rise/run).
        grade: Vec<f64>,
    },
}

/// An engine's full-load torque against speed.
#[derive(Clone, Debug, PartialEq)]
pub enum TorqueCurve {
    /// Table I's parabola, `T = T_peak·(1 − k·(ω − ω_peak)²)`, not below 0.
    Parabola {
        /// Peak torque (N·m).
        peak_torque: f64,
        /// Speed of the peak (rad/s).
        peak_speed: f64,
        /// Curvature `k` (s²/rad²).
        curvature: f64,
    },
    /// Points (speed in rad/s increasing, torque in N·m), linear between
    /// them.
    Table {
        /// Speeds (rad/s).
        speed: Vec<f64>,
        /// Torques (N·m).
        torque: Vec<f64>,
    },
}

impl TorqueCurve {
    /// Full-load torque at `w` (rad/s), before the idle/maximum-speed cut.
    pub fn torque(&self, w: f64) -> f64 {
        match self {
            TorqueCurve::Parabola {
                peak_torque,
                peak_speed,
                curvature,
            } => (peak_torque * (1.0 - curvature * (w - peak_speed).powi(2))).max(0.0),
            TorqueCurve::Table { speed, torque } => interpolate(speed, torque, w),
        }
    }

    /// The largest torque of the curve (N·m).
    pub fn peak(&self) -> f64 {
        match self {
            TorqueCurve::Parabola { peak_torque, .. } => *peak_torque,
            TorqueCurve::Table { torque, .. } => torque.iter().copied().fold(0.0, f64::max),
        }
    }
}

/// Linear interpolation in increasing `x`, held beyond the ends.
pub fn interpolate(x: &[f64], y: &[f64], at: f64) -> f64 {
    let n = x.len().min(y.len());
    if n == 0 {
        return f64::NAN;
    }
    if at <= x[0] {
        return y[0];
    }
    if at >= x[n - 1] {
        return y[n - 1];
    }
    let i = x.partition_point(|&xi| xi <= at).clamp(1, n - 1);
    let s = (at - x[i - 1]) / (x[i] - x[i - 1]);
    y[i - 1] + s * (y[i] - y[i - 1])
}

/// Fuel by engine speed and torque.
#[derive(Clone, Debug, PartialEq)]
pub struct FuelMap {
    /// Speed breakpoints (rad/s), increasing.
    pub speed: Vec<f64>,
    /// Torque breakpoints (N·m), increasing.
    pub torque: Vec<f64>,
    /// Fuel mass rate (kg/s), one row per speed, one column per torque.
    pub rate: Vec<Vec<f64>>,
}

/// How the fuel rate follows from the engine's operating point.
#[derive(Clone, Debug, PartialEq)]
pub enum FuelModel {
    /// A 2-D map of fuel rate by speed and brake torque (a test bed's
    /// engine map, or BSFC converted to a rate).
    Map(FuelMap),
    /// Brake efficiency by the fraction of rated power delivered, as
    /// FASTSim and ADVISOR describe an engine quasi-statically: the fuel
    /// power is `P/η(P/P_rated)` while the engine delivers power `P > 0`,
    /// and the idle rate otherwise. It ignores speed: two operating
    /// points of the same power burn the same.
    EfficiencyByPower {
        /// Power fractions (0…1), increasing.
        power_fraction: Vec<f64>,
        /// Brake efficiency at each fraction (0 < η ≤ 1).
        efficiency: Vec<f64>,
        /// The power the fractions refer to (W).
        rated_power: f64,
        /// Fuel mass rate while the engine delivers no power (kg/s).
        idle_rate: f64,
    },
}

impl FuelMap {
    fn empty() -> FuelMap {
        FuelMap {
            speed: Vec::new(),
            torque: Vec::new(),
            rate: Vec::new(),
        }
    }
}

/// The fuel an engine burns, and what it gives off.
#[derive(Clone, Debug, PartialEq)]
pub struct Fuel {
    /// Fuel rate by operating point.
    pub model: FuelModel,
    /// Lower heating value (J/kg).
    pub heating_value: f64,
    /// Density (kg/m³).
    pub density: f64,
    /// CO₂ per fuel burnt (kg/kg).
    pub co2_per_fuel: f64,
    /// Whether injection is cut while the engine is motored (brake torque
    /// ≤ 0 above idle speed); otherwise it burns the map's rate at zero
    /// torque.
    pub overrun_cutoff: bool,
}

/// Internal combustion engine.
#[derive(Clone, Debug, PartialEq)]
pub struct Engine {
    /// Full-load torque.
    pub full_load: TorqueCurve,
    /// Idle speed (rad/s): below it the engine gives no torque.
    pub idle_speed: f64,
    /// Highest speed (rad/s): above it the engine gives no torque.
    pub max_speed: f64,
    /// Rotating inertia of crank, flywheel and converter pump (kg·m²).
    pub inertia: f64,
    /// Torque that turns the engine over with the throttle closed, by
    /// speed (N·m, ≥ 0; engine braking). Zero: not modelled.
    pub motoring_torque: f64,
    /// Time constant of the torque's build-up (s, ≥ 0), a mean-value
    /// engine's intake manifold filling: once fired, a power-split or
    /// series car's engine reaches its commanded torque as a first-order
    /// lag of this time constant (fuel cut stops combustion at once).
    /// Zero: the torque follows its command instantly.
    pub torque_build_up: f64,
    /// Fuel, when the engine burns any that is counted.
    pub fuel: Option<Fuel>,
}

impl Engine {
    /// Torque available at `w` (rad/s): the full-load curve between idle
    /// and maximum speed, zero outside.
    pub fn available_torque(&self, w: f64) -> f64 {
        if w < self.idle_speed || w > self.max_speed {
            return 0.0;
        }
        self.full_load.torque(w)
    }
}

/// How a motor converts between shaft and battery power.
#[derive(Clone, Debug, PartialEq)]
pub enum MotorEfficiency {
    /// One efficiency each way.
    Constant(f64),
    /// A map by speed (rad/s, increasing) and signed torque (N·m,
    /// increasing; negative is generating).
    Map {
        /// Speeds (rad/s).
        speed: Vec<f64>,
        /// Torques (N·m).
        torque: Vec<f64>,
        /// Efficiency (0, 1], one row per speed.
        efficiency: Vec<Vec<f64>>,
    },
}

/// Electric motor/generator.
#[derive(Clone, Debug, PartialEq)]
pub struct Motor {
    /// Largest motoring torque (N·m).
    pub max_motoring: f64,
    /// Largest generating torque (N·m, a magnitude).
    pub max_generating: f64,
    /// Largest power either way (W); infinite when not limited.
    pub max_power: f64,
    /// Efficiency.
    pub efficiency: MotorEfficiency,
    /// Highest speed (rad/s); infinite when not limited.
    pub max_speed: f64,
    /// Rotor inertia (kg·m²; 0: lumped elsewhere).
    pub inertia: f64,
    /// Reduction between the machine and the shaft it drives (machine
    /// speed over shaft speed; 1: direct).
    pub reduction: f64,
}

/// A simple planetary gear set (sun, planets on a carrier, ring), by its
/// tooth numbers: Willis' relation `(1+ρ)·ω_carrier = ω_sun + ρ·ω_ring`
/// with `ρ = Z_ring/Z_sun`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanetaryGear {
    /// Teeth of the sun gear.
    pub sun_teeth: f64,
    /// Teeth of the ring gear.
    pub ring_teeth: f64,
}

impl PlanetaryGear {
    /// `ρ = Z_ring/Z_sun`.
    pub fn ratio(&self) -> f64 {
        self.ring_teeth / self.sun_teeth
    }

    /// The carrier's speed for the sun's and the ring's (Willis).
    pub fn carrier_speed(&self, sun: f64, ring: f64) -> f64 {
        let rho = self.ratio();
        (sun + rho * ring) / (1.0 + rho)
    }

    /// The sun's speed for the carrier's and the ring's (Willis).
    pub fn sun_speed(&self, carrier: f64, ring: f64) -> f64 {
        let rho = self.ratio();
        (1.0 + rho) * carrier - rho * ring
    }
}

/// Gearbox and final drive.
#[derive(Clone, Debug, PartialEq)]
pub struct Transmission {
    /// Ratios from first gear up (input speed / output speed), decreasing.
    pub gear_ratios: Vec<f64>,
    /// Final drive ratio.
    pub final_drive: f64,
    /// Efficiency of each gear, final drive included (1: lossless).
    pub efficiency: Vec<f64>,
}

impl Transmission {
    /// Number of gears.
    pub fn gears(&self) -> usize {
        self.gear_ratios.len()
    }

    /// Engine speed over wheel speed in `gear` (1-based, clamped).
    pub fn overall_ratio(&self, gear: usize) -> f64 {
        let i = gear.clamp(1, self.gear_ratios.len().max(1)) - 1;
        self.gear_ratios.get(i).copied().unwrap_or(f64::NAN) * self.final_drive
    }
}

/// A shift speed that may depend on the throttle (the pedal as a
/// fraction of the torque available): points (throttle increasing, engine
/// speed), linear between them; one point is a constant speed.
#[derive(Clone, Debug, PartialEq)]
pub struct ShiftCurve {
    /// Throttle breakpoints (0…1), increasing.
    pub throttle: Vec<f64>,
    /// Engine speed at each (rad/s).
    pub speed: Vec<f64>,
}

impl ShiftCurve {
    /// The shift speed at `throttle` (rad/s).
    pub fn at(&self, throttle: f64) -> f64 {
        interpolate(&self.throttle, &self.speed, throttle)
    }

    /// The lowest speed of the curve (rad/s).
    pub fn lowest(&self) -> f64 {
        self.speed.iter().copied().fold(f64::INFINITY, f64::min)
    }
}

/// When the gearbox shifts: up when the engine speed rises above the
/// upshift curve, down when it falls below the downshift curve, both by
/// throttle.
#[derive(Clone, Debug, PartialEq)]
pub struct ShiftSchedule {
    /// Upshift engine speed by throttle.
    pub upshift: ShiftCurve,
    /// Downshift engine speed by throttle.
    pub downshift: ShiftCurve,
}

/// The shift schedule and its hysteresis in time.
#[derive(Clone, Debug, PartialEq)]
pub struct Shifting {
    /// The schedule.
    pub schedule: ShiftSchedule,
    /// Least time between two shifts (s).
    pub dwell: f64,
}

/// Friction brakes at the wheels.
#[derive(Clone, Debug, PartialEq)]
pub struct Brakes {
    /// Largest torque, all wheels (N·m).
    pub max_torque: f64,
    /// Below this wheel speed the brake torque fades (rad/s): a brake
    /// holds a car, it does not drive it backwards.
    pub fade_speed: f64,
}

/// Traction battery.
#[derive(Clone, Debug, PartialEq)]
pub struct Battery {
    /// Capacity (C).
    pub capacity: f64,
    /// Internal resistance (Ω).
    pub resistance: f64,
    /// State-of-charge breakpoints of the open-circuit voltage (0…1).
    pub soc: Vec<f64>,
    /// Open-circuit voltage at the breakpoints (V).
    pub ocv: Vec<f64>,
    /// State of charge at the start.
    pub initial_soc: f64,
    /// The controller keeps the state of charge above this…
    pub min_soc: f64,
    /// …and below this.
    pub max_soc: f64,
}

/// The driver: a PI on speed with feed-forward of the cycle's force.
#[derive(Clone, Debug, PartialEq)]
pub struct Driver {
    /// Time constant of the speed loop (s): `Kp = M/τ`.
    pub tau: f64,
    /// Integral time (s): `Ki = Kp/Ti`.
    pub integral_time: f64,
    /// Whether the driver holds the car on its brakes while the cycle
    /// stands (the whole brake torque, the speed loop's integral cleared),
    /// as a driver does against an automatic's creep; off, the speed loop
    /// alone holds the car (the paper's HEV, whose engine is off at rest).
    pub hold_at_stop: bool,
}

/// The hybrid's energy management.
#[derive(Clone, Debug, PartialEq)]
pub struct Strategy {
    /// State of charge the controller steers to.
    pub soc_target: f64,
    /// Engine torque per unit of state-of-charge deficit (N·m).
    pub soc_gain: f64,
}

/// How a power-split or series hybrid runs its engine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EngineOperation {
    /// Power split: the engine gives the wheels' power plus a charging
    /// power, on its best-efficiency line; on and off by demand and charge.
    Blended,
    /// Series: the engine runs at one best-efficiency point while the
    /// charge is low, off once it is high again.
    Thermostat,
    /// Series: the engine follows the traction power plus a charging power,
    /// on its best-efficiency line; on and off by demand and charge.
    LoadFollowing,
}

/// The energy management of a power-split or series hybrid: the rules
/// that start and stop the engine and set its power.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnergyManagement {
    /// How the engine is run.
    pub operation: EngineOperation,
    /// The engine starts when the power asked for rises above this (W)…
    pub engine_on_power: f64,
    /// …and stops when it falls below this (W; hysteresis).
    pub engine_off_power: f64,
    /// Below this state of charge the engine runs whatever the demand.
    pub soc_low: f64,
    /// Above this state of charge the engine may stop (the thermostat
    /// stops it).
    pub soc_high: f64,
    /// The state of charge the charging power steers to.
    pub soc_target: f64,
    /// Charging power per unit of state-of-charge deficit (W).
    pub charge_gain: f64,
    /// Above this vehicle speed the engine runs (m/s): a power split's
    /// generator would otherwise overspeed with the engine at rest.
    pub max_electric_speed: f64,
    /// The generator's speed governor: torque per unit of engine-speed
    /// error (N·m per rad/s).
    pub speed_gain: f64,
    /// The thermostat's engine power (W).
    pub thermostat_power: f64,
    /// Least engine power while it runs (W).
    pub min_engine_power: f64,
    /// How fast the engine-speed target may move (rad/s²): the generator
    /// then needs a torque it has, and MG2 a power it has, to follow.
    pub max_engine_acceleration: f64,
}

/// The vehicle's controllers.
#[derive(Clone, Debug, PartialEq)]
pub struct Control {
    /// Sample period of driver and powertrain controller (s).
    pub period: f64,
    /// Driver.
    pub driver: Driver,
    /// Gear shifting.
    pub shifting: Shifting,
    /// Energy management (hybrids).
    pub strategy: Strategy,
    /// Energy management of a power-split or series hybrid.
    pub energy: Option<EnergyManagement>,
}

/// A whole vehicle.
#[derive(Clone, Debug, PartialEq)]
pub struct VehicleSpec {
    /// Name shown in reports.
    pub name: String,
    /// Architecture.
    pub architecture: Architecture,
    /// Body.
    pub body: Body,
    /// Road load.
    pub road_load: RoadLoad,
    /// Speed (m/s) below which rolling resistance fades to zero (a
    /// friction does not push a car at rest).
    pub standstill_speed: f64,
    /// The road's grade.
    pub grade: Grade,
    /// Engine.
    pub engine: Engine,
    /// Motor (hybrids): the traction motor (MG2 of a power split).
    pub motor: Option<Motor>,
    /// Generator (MG1 of a power split; the series car's generator).
    pub generator: Option<Motor>,
    /// Planetary gear set (power split).
    pub planetary: Option<PlanetaryGear>,
    /// Battery (hybrids).
    pub battery: Option<Battery>,
    /// Gearbox and final drive.
    pub transmission: Transmission,
    /// Between the engine and the gearbox of a conventional car.
    pub launch: LaunchDevice,
    /// Brakes.
    pub brakes: Brakes,
    /// Electrical accessories, drawn from the battery or the engine (W).
    pub accessory_power: f64,
    /// Controllers.
    pub control: Control,
}

impl VehicleSpec {
    /// The road load's `(A, B, C)` for this car (SI).
    pub fn road_coefficients(&self) -> (f64, f64, f64) {
        self.road_load
            .coefficients(self.body.test_mass, self.body.gravity)
    }

    /// Engine speed over wheel speed in `gear` (1-based).
    pub fn overall_ratio(&self, gear: usize) -> f64 {
        self.transmission.overall_ratio(gear)
    }
}

/// Read a vehicle from the root table of its file.
pub(crate) fn read(root: &Table<'_>) -> VehicleSpec {
    let name = root.opt_string("name").unwrap_or_else(|| "vehicle".into());
    let architecture = root.choice(
        "architecture",
        &[
            ("conventional", Architecture::Conventional),
            ("parallel", Architecture::Parallel),
            ("power_split", Architecture::PowerSplit),
            ("series", Architecture::Series),
        ],
        Architecture::Parallel,
    );
    let body = with_table(root, "vehicle", read_body);
    let (road_load, standstill_speed, grade) = with_table(root, "road_load", read_road_load);
    let engine = with_table(root, "engine", |t| {
        let e = read_engine(t);
        if architecture.engine_turns_freely() && e.inertia <= 0.0 {
            // Behind a launch clutch, on a carrier or on a generator the
            // engine's speed is its own state: it needs an inertia to have one.
            let problem = Problem::Impossible(format!(
                "a {} car's engine turns at a speed of its own, so its speed is a state: give it an inertia above 0 (crank, flywheel, converter; about 0.1–0.3 kg m^2 for a car)",
                architecture.name()
            ));
            match t.node_peek("inertia") {
                Some(n) => t.problem(n, "inertia", problem),
                None => t.problem_here(problem),
            }
        }
        e
    });
    let hybrid = architecture.is_hybrid();
    let motor = optional_part(root, "motor", hybrid, read_motor);
    let generator = optional_part(
        root,
        "generator",
        matches!(
            architecture,
            Architecture::PowerSplit | Architecture::Series
        ),
        read_motor,
    );
    let planetary = optional_part(
        root,
        "planetary",
        architecture == Architecture::PowerSplit,
        read_planetary,
    );
    let battery = optional_part(root, "battery", hybrid, read_battery);
    let transmission = with_table(root, "transmission", read_transmission);
    let launch = read_launch_device(root, architecture);
    let brakes = with_table(root, "brakes", read_brakes);
    let accessory_power = root
        .table("accessories")
        .map(|t| {
            let p = t.quantity_or("power", Kind::Power, Bound::NonNegative, 0.0);
            t.finish();
            p
        })
        .unwrap_or(0.0);
    let control = with_table(root, "controller", |t| {
        read_control(t, &transmission, architecture)
    });
    VehicleSpec {
        name,
        architecture,
        body,
        road_load,
        standstill_speed,
        grade,
        engine,
        motor,
        generator,
        planetary,
        battery,
        transmission,
        launch,
        brakes,
        accessory_power,
        control,
    }
}

/// How a conventional car's engine idles while the car stands.
#[derive(Clone, Debug, PartialEq)]
pub enum LaunchDevice {
    /// None: the engine is tied to the gearbox (the paper's parallel
    /// hybrid, which launches on its motor).
    Rigid,
    /// A dry clutch that engages with engine speed above idle, like a
    /// centrifugal clutch: open at idle, full capacity 500 rpm higher.
    Clutch,
    /// A hydrodynamic torque converter without lock-up: pump torque
    /// `C(SR)·ω_p²` and turbine torque `TR(SR)` times it, by the speed
    /// ratio `SR = ω_t/ω_p`; driven backwards (`SR > 1`) it couples
    /// with `TR = 1` and the capacity at `1/SR`.
    TorqueConverter {
        /// Speed ratios `ω_t/ω_p` (0…1), increasing, ending at 1.
        speed_ratio: Vec<f64>,
        /// Capacity `C = T_p/ω_p²` (N·m·s²/rad²; `1/K²` of the K-factor
        /// in rad/s/√(N·m)), zero at `SR = 1`.
        capacity: Vec<f64>,
        /// Torque ratio `T_t/T_p` (≥ 1 below the coupling point, 1 above).
        torque_ratio: Vec<f64>,
    },
}

fn read_launch_device(root: &Table<'_>, architecture: Architecture) -> LaunchDevice {
    let Some(t) = root.table("launch_device") else {
        return match architecture {
            Architecture::Conventional => LaunchDevice::Clutch,
            _ => LaunchDevice::Rigid,
        };
    };
    if architecture.is_hybrid() {
        t.problem_here(Problem::Conflict(format!(
            "a {} hybrid launches on its motor; `[launch_device]` is for a conventional car",
            architecture.name()
        )));
    }
    let kind = t.choice("kind", &[("clutch", 0u8), ("torque_converter", 1u8)], 0);
    let device = if kind == 0 {
        LaunchDevice::Clutch
    } else {
        let speed_ratio = t.req_column("speed_ratio", Kind::Ratio, Bound::Fraction);
        let capacity = t.req_column(
            "capacity",
            Kind::TorquePerAngularSpeedSquared,
            Bound::NonNegative,
        );
        let torque_ratio = t.req_column("torque_ratio", Kind::Ratio, Bound::Positive);
        check_breakpoints(&t, "speed_ratio", &speed_ratio, capacity.len());
        check_breakpoints(&t, "speed_ratio", &speed_ratio, torque_ratio.len());
        let coupled = speed_ratio.last() == Some(&1.0)
            && capacity.last() == Some(&0.0)
            && torque_ratio.last() == Some(&1.0);
        if !speed_ratio.is_empty() && !coupled {
            // Continuity at SR = 1 with the backward branch: no torque
            // without slip.
            t.problem_here(Problem::Impossible(
                "a torque converter's table ends at speed_ratio 1 with capacity 0 and torque_ratio 1 (no torque without slip)".into(),
            ));
        }
        if let Some(i) = (0..speed_ratio.len().min(torque_ratio.len()))
            .find(|&i| torque_ratio[i] * speed_ratio[i] > 1.0 + 1e-12)
        {
            t.problem_here(Problem::Impossible(format!(
                "at speed ratio {} the torque ratio {} gives an efficiency TR·SR above 1",
                speed_ratio[i], torque_ratio[i]
            )));
        }
        LaunchDevice::TorqueConverter {
            speed_ratio,
            capacity,
            torque_ratio,
        }
    };
    t.finish();
    device
}

/// Read the required table `key` with `read`; a missing table is a
/// problem, and `read` then sees an empty table (so every required key
/// inside is reported too).
pub(crate) fn with_table<T>(root: &Table<'_>, key: &str, read: impl FnOnce(&Table<'_>) -> T) -> T {
    match root.table(key) {
        Some(t) => {
            let v = read(&t);
            t.finish();
            v
        }
        None => {
            if !root.has(key) {
                root.problem_here(Problem::Missing(format!("the table `[{key}]`")));
            }
            let empty = crate::doc::Node {
                value: crate::doc::Value::Table(Vec::new()),
                origin: crate::doc::Origin::Override {
                    text: format!("[{key}]"),
                },
            };
            let quiet = Sink::default();
            read(&Table::root(&empty, &quiet))
        }
    }
}

/// A part that a hybrid needs and a conventional car must not have.
fn optional_part<T>(
    root: &Table<'_>,
    key: &str,
    needed: bool,
    read: impl FnOnce(&Table<'_>) -> T,
) -> Option<T> {
    match (root.has(key), needed) {
        (true, true) | (false, true) => Some(with_table(root, key, read)),
        (true, false) => {
            if let Some(t) = root.table(key) {
                let hint = match key {
                    "planetary" => "only a power split (architecture = \"power_split\") has one",
                    "generator" => "only a power split or a series car has one",
                    _ => "use architecture = \"parallel\" (or power_split, series) for a hybrid",
                };
                t.problem_here(Problem::Conflict(format!(
                    "this car's architecture has no `[{key}]`: {hint}"
                )));
            }
            None
        }
        (false, false) => None,
    }
}

fn read_body(t: &Table<'_>) -> Body {
    Body {
        test_mass: t.quantity("test_mass", Kind::Mass, Bound::Positive),
        wheel_radius: t.quantity("wheel_radius", Kind::Length, Bound::Positive),
        wheel_inertia: t.quantity_or("wheel_inertia", Kind::Inertia, Bound::NonNegative, 0.0),
        gravity: t.quantity_or(
            "gravity",
            Kind::Acceleration,
            Bound::Positive,
            crate::STANDARD_GRAVITY,
        ),
    }
}

const PHYSICAL_KEYS: [&str; 5] = [
    "rolling_coefficient",
    "drag_area",
    "cw",
    "frontal_area",
    "air_density",
];
const COASTDOWN_KEYS: [&str; 3] = ["a", "b", "c"];

/// The two forms of the road load exclude each other: `road_load.a/b/c`
/// (coastdown) or the physical coefficients.
pub(crate) const ROAD_LOAD_FORMS: [&[&str]; 2] = [&COASTDOWN_KEYS, &PHYSICAL_KEYS];

/// The full-load curve as Table I's parabola, or as a table by speed.
pub(crate) const TORQUE_CURVE_FORMS: [&[&str]; 2] = [
    &["peak_torque", "peak_speed", "curvature"],
    &["speed", "torque"],
];

/// Fuel as a map by speed and torque, or as efficiency by power.
pub(crate) const FUEL_FORMS: [&[&str]; 2] = [&["map"], &["efficiency_by_power"]];

fn read_road_load(t: &Table<'_>) -> (RoadLoad, f64, Grade) {
    let coastdown = COASTDOWN_KEYS.iter().any(|k| t.has(k));
    let physical = PHYSICAL_KEYS.iter().any(|k| t.has(k));
    if coastdown && physical {
        t.problem_here(Problem::Conflict(
            "give either the coastdown coefficients a, b, c or the physical form \
             (rolling_coefficient, drag_area or cw and frontal_area, air_density), not both"
                .into(),
        ));
    }
    let load = if coastdown {
        RoadLoad::Coastdown {
            a: t.quantity("a", Kind::Force, Bound::Any),
            b: t.quantity("b", Kind::ForcePerSpeed, Bound::Any),
            c: t.quantity("c", Kind::ForcePerSpeedSquared, Bound::Any),
        }
    } else {
        let rolling_coefficient =
            t.quantity("rolling_coefficient", Kind::Ratio, Bound::NonNegative);
        let drag_area = if t.has("drag_area") {
            if t.has("cw") || t.has("frontal_area") {
                t.problem_here(Problem::Conflict(
                    "give drag_area or cw and frontal_area, not both".into(),
                ));
            }
            t.quantity("drag_area", Kind::Area, Bound::NonNegative)
        } else {
            t.quantity("cw", Kind::Ratio, Bound::NonNegative)
                * t.quantity("frontal_area", Kind::Area, Bound::NonNegative)
        };
        RoadLoad::Physical {
            rolling_coefficient,
            drag_area,
            air_density: t.quantity("air_density", Kind::Density, Bound::Positive),
        }
    };
    let standstill = t.quantity_or("standstill_speed", Kind::Speed, Bound::Positive, 0.05);
    let grade = read_grade(t);
    (load, standstill, grade)
}

fn read_grade(t: &Table<'_>) -> Grade {
    let Some(node) = t.node("grade") else {
        return Grade::FromCycle;
    };
    match &node.value {
        crate::doc::Value::Str(s) if s == "cycle" => Grade::FromCycle,
        crate::doc::Value::Num(x) if x.is_finite() => Grade::Constant(*x),
        crate::doc::Value::Str(s) => match crate::units::parse_quantity(s, Kind::Ratio) {
            Ok(x) => Grade::Constant(x),
            Err(e) => {
                t.problem(node, "grade", Problem::Unit(e));
                Grade::FromCycle
            }
        },
        crate::doc::Value::Table(_) => match t.table("grade") {
            // A profile by distance: { distance = [...], grade = [...] }.
            Some(inner) => {
                let d = inner.req_column("distance", Kind::Length, Bound::NonNegative);
                let g = inner.req_column("grade", Kind::Ratio, Bound::Any);
                check_breakpoints(&inner, "distance", &d, g.len());
                inner.finish();
                Grade::Profile {
                    distance_m: d,
                    grade: g,
                }
            }
            None => Grade::FromCycle,
        },
        _ => {
            t.problem(
                node,
                "grade",
                Problem::WrongType {
                    expected: "\"cycle\", a number, or a table { distance, grade }",
                    found: node.type_name(),
                },
            );
            Grade::FromCycle
        }
    }
}

/// Breakpoints must increase strictly and match their values in number.
pub(crate) fn check_breakpoints(t: &Table<'_>, key: &str, x: &[f64], values: usize) {
    if x.len() < 2 {
        if !x.is_empty() {
            t.problem_here(Problem::Impossible(format!(
                "`{}` needs at least two breakpoints",
                t.path_of(key)
            )));
        }
        return;
    }
    if let Some(i) = (1..x.len()).find(|&i| x[i] <= x[i - 1]) {
        t.problem_here(Problem::Impossible(format!(
            "the breakpoints of `{}` must increase: entry {i} ({}) is not above entry {} ({})",
            t.path_of(key),
            x[i],
            i - 1,
            x[i - 1]
        )));
    }
    if values != x.len() {
        t.problem_here(Problem::Impossible(format!(
            "`{}` has {} breakpoints but {values} values",
            t.path_of(key),
            x.len()
        )));
    }
}

fn read_engine(t: &Table<'_>) -> Engine {
    let full_load = match t.table("full_load") {
        Some(c) => {
            let curve = read_torque_curve(&c);
            c.finish();
            curve
        }
        None => {
            if !t.has("full_load") {
                t.problem_here(Problem::Missing(
                    "`engine.full_load` (a parabola { peak_torque, peak_speed, curvature } or a table { speed, torque })".into(),
                ));
            }
            TorqueCurve::Table {
                speed: Vec::new(),
                torque: Vec::new(),
            }
        }
    };
    let idle_speed = t.quantity("idle_speed", Kind::AngularSpeed, Bound::Positive);
    let max_speed = t.quantity("max_speed", Kind::AngularSpeed, Bound::Positive);
    if max_speed <= idle_speed {
        t.problem_here(Problem::Impossible(
            "`engine.max_speed` must be above `engine.idle_speed`".into(),
        ));
    }
    let inertia = t.quantity_or("inertia", Kind::Inertia, Bound::NonNegative, 0.0);
    let motoring_torque = t.quantity_or("motoring_torque", Kind::Torque, Bound::NonNegative, 0.0);
    let torque_build_up = t.quantity_or("torque_build_up", Kind::Time, Bound::NonNegative, 0.0);
    let fuel = t.table("fuel").map(|f| {
        let fuel = read_fuel(&f);
        f.finish();
        fuel
    });
    Engine {
        full_load,
        idle_speed,
        max_speed,
        inertia,
        motoring_torque,
        torque_build_up,
        fuel,
    }
}

fn read_torque_curve(c: &Table<'_>) -> TorqueCurve {
    if c.has("peak_torque") {
        TorqueCurve::Parabola {
            peak_torque: c.quantity("peak_torque", Kind::Torque, Bound::Positive),
            peak_speed: c.quantity("peak_speed", Kind::AngularSpeed, Bound::Positive),
            curvature: c.quantity("curvature", Kind::TimeSquared, Bound::NonNegative),
        }
    } else {
        let speed = c.req_column("speed", Kind::AngularSpeed, Bound::NonNegative);
        let torque = c.req_column("torque", Kind::Torque, Bound::NonNegative);
        check_breakpoints(c, "speed", &speed, torque.len());
        TorqueCurve::Table { speed, torque }
    }
}

fn read_fuel(f: &Table<'_>) -> Fuel {
    let model = match (f.table("map"), f.table("efficiency_by_power")) {
        (Some(m), None) => FuelModel::Map(read_fuel_map(&m)),
        (None, Some(e)) => read_efficiency_by_power(&e),
        (Some(_), Some(_)) => {
            f.problem_here(Problem::Conflict(
                "`engine.fuel.map` and `engine.fuel.efficiency_by_power` exclude each other: give one"
                    .into(),
            ));
            FuelModel::Map(FuelMap::empty())
        }
        (None, None) => {
            f.problem_here(Problem::Missing(
                "`engine.fuel.map` (speed, torque, and rate or bsfc) or \
                 `engine.fuel.efficiency_by_power` (power_fraction, efficiency, rated_power)"
                    .into(),
            ));
            FuelModel::Map(FuelMap::empty())
        }
    };
    Fuel {
        model,
        heating_value: f.quantity("heating_value", Kind::SpecificEnergy, Bound::Positive),
        density: f.quantity("density", Kind::FuelDensity, Bound::Positive),
        co2_per_fuel: f.quantity("co2_per_fuel", Kind::Ratio, Bound::NonNegative),
        overrun_cutoff: f.opt_bool("overrun_cutoff").unwrap_or(true),
    }
}

fn read_fuel_map(m: &Table<'_>) -> FuelMap {
    let speed = m.req_column("speed", Kind::AngularSpeed, Bound::NonNegative);
    let torque = m.req_column("torque", Kind::Torque, Bound::Any);
    let rate = if m.has("bsfc") {
        // Brake-specific consumption: rate = bsfc·T·ω, so only where
        // the engine delivers power.
        let bsfc = m
            .matrix("bsfc", Kind::SpecificConsumption, Bound::Positive)
            .unwrap_or_default();
        bsfc.iter()
            .zip(&speed)
            .map(|(row, w)| {
                row.iter()
                    .zip(&torque)
                    .map(|(b, tq)| b * (tq * w).max(0.0))
                    .collect()
            })
            .collect()
    } else {
        m.matrix("rate", Kind::MassRate, Bound::NonNegative)
            .unwrap_or_default()
    };
    check_breakpoints(m, "speed", &speed, rate.len());
    check_breakpoints(m, "torque", &torque, torque.len());
    if let Some(i) = rate.iter().position(|r| r.len() != torque.len()) {
        m.problem_here(Problem::Impossible(format!(
            "row {i} of the fuel map has {} values for {} torque breakpoints",
            rate[i].len(),
            torque.len()
        )));
    }
    m.finish();
    FuelMap {
        speed,
        torque,
        rate,
    }
}

fn read_efficiency_by_power(e: &Table<'_>) -> FuelModel {
    let power_fraction = e.req_column("power_fraction", Kind::Ratio, Bound::Fraction);
    let efficiency = e.req_column("efficiency", Kind::Ratio, Bound::Efficiency);
    check_breakpoints(e, "power_fraction", &power_fraction, efficiency.len());
    let rated_power = e.quantity("rated_power", Kind::Power, Bound::Positive);
    let idle_rate = e.quantity_or("idle_rate", Kind::MassRate, Bound::NonNegative, 0.0);
    e.finish();
    FuelModel::EfficiencyByPower {
        power_fraction,
        efficiency,
        rated_power,
        idle_rate,
    }
}

fn read_motor(t: &Table<'_>) -> Motor {
    let efficiency = if t.has("efficiency_map") {
        let m = t.table("efficiency_map");
        match m {
            Some(m) => {
                let speed = m.req_column("speed", Kind::AngularSpeed, Bound::NonNegative);
                let torque = m.req_column("torque", Kind::Torque, Bound::Any);
                let efficiency = m
                    .matrix("efficiency", Kind::Ratio, Bound::Efficiency)
                    .unwrap_or_default();
                check_breakpoints(&m, "speed", &speed, efficiency.len());
                check_breakpoints(&m, "torque", &torque, torque.len());
                m.finish();
                MotorEfficiency::Map {
                    speed,
                    torque,
                    efficiency,
                }
            }
            None => MotorEfficiency::Constant(f64::NAN),
        }
    } else {
        MotorEfficiency::Constant(t.quantity("efficiency", Kind::Ratio, Bound::Efficiency))
    };
    Motor {
        max_motoring: t.quantity("max_motoring_torque", Kind::Torque, Bound::Positive),
        max_generating: t.quantity("max_generating_torque", Kind::Torque, Bound::Positive),
        max_power: t.quantity_or("max_power", Kind::Power, Bound::Positive, f64::INFINITY),
        efficiency,
        max_speed: t.quantity_or(
            "max_speed",
            Kind::AngularSpeed,
            Bound::Positive,
            f64::INFINITY,
        ),
        inertia: t.quantity_or("inertia", Kind::Inertia, Bound::NonNegative, 0.0),
        reduction: t.quantity_or("reduction", Kind::Ratio, Bound::Positive, 1.0),
    }
}

fn read_planetary(t: &Table<'_>) -> PlanetaryGear {
    let sun_teeth = t.quantity("sun_teeth", Kind::Ratio, Bound::Positive);
    let ring_teeth = t.quantity("ring_teeth", Kind::Ratio, Bound::Positive);
    if ring_teeth <= sun_teeth {
        // The planets sit between sun and ring: Z_ring = Z_sun + 2·Z_planet.
        t.problem_here(Problem::Impossible(
            "`planetary.ring_teeth` must be above `planetary.sun_teeth` (the planets sit between them)".into(),
        ));
    }
    PlanetaryGear {
        sun_teeth,
        ring_teeth,
    }
}

fn read_energy_management(t: &Table<'_>, architecture: Architecture) -> EnergyManagement {
    let default = match architecture {
        Architecture::Series => EngineOperation::LoadFollowing,
        _ => EngineOperation::Blended,
    };
    let operation = t.choice(
        "engine_operation",
        &[
            ("blended", EngineOperation::Blended),
            ("thermostat", EngineOperation::Thermostat),
            ("load_following", EngineOperation::LoadFollowing),
        ],
        default,
    );
    let series_only = operation != EngineOperation::Blended;
    if series_only != (architecture == Architecture::Series) {
        t.problem_here(Problem::Conflict(format!(
            "`engine_operation` \"{}\" is for {} car",
            match operation {
                EngineOperation::Blended => "blended",
                EngineOperation::Thermostat => "thermostat",
                EngineOperation::LoadFollowing => "load_following",
            },
            if series_only {
                "a series"
            } else {
                "a power-split"
            }
        )));
    }
    let e = EnergyManagement {
        operation,
        engine_on_power: t.quantity("engine_on_power", Kind::Power, Bound::NonNegative),
        engine_off_power: t.quantity("engine_off_power", Kind::Power, Bound::NonNegative),
        soc_low: t.quantity("soc_low", Kind::Ratio, Bound::Fraction),
        soc_high: t.quantity("soc_high", Kind::Ratio, Bound::Fraction),
        soc_target: t.quantity("soc_target", Kind::Ratio, Bound::Fraction),
        charge_gain: t.quantity("charge_gain", Kind::Power, Bound::NonNegative),
        max_electric_speed: t.quantity_or(
            "max_electric_speed",
            Kind::Speed,
            Bound::Positive,
            f64::INFINITY,
        ),
        speed_gain: t.quantity("speed_gain", Kind::TorquePerAngularSpeed, Bound::Positive),
        thermostat_power: t.quantity_or("thermostat_power", Kind::Power, Bound::Positive, 0.0),
        min_engine_power: t.quantity_or("min_engine_power", Kind::Power, Bound::NonNegative, 0.0),
        max_engine_acceleration: t.quantity(
            "max_engine_acceleration",
            Kind::AngularAcceleration,
            Bound::Positive,
        ),
    };
    if e.engine_off_power > e.engine_on_power {
        t.problem_here(Problem::Impossible(
            "`engine_off_power` must not be above `engine_on_power` (the hysteresis)".into(),
        ));
    }
    if !(e.soc_low < e.soc_target && e.soc_target < e.soc_high) {
        t.problem_here(Problem::Impossible(
            "the states of charge must order soc_low < soc_target < soc_high".into(),
        ));
    }
    if operation == EngineOperation::Thermostat && e.thermostat_power <= 0.0 {
        t.problem_here(Problem::Missing(
            "`thermostat_power` (the thermostat's engine power)".into(),
        ));
    }
    e
}

fn read_battery(t: &Table<'_>) -> Battery {
    let (soc, ocv) = match t.table("open_circuit_voltage") {
        Some(o) => {
            let soc = o.req_column("soc", Kind::Ratio, Bound::Fraction);
            let ocv = o.req_column("voltage", Kind::Voltage, Bound::Positive);
            check_breakpoints(&o, "soc", &soc, ocv.len());
            o.finish();
            (soc, ocv)
        }
        None => {
            t.problem_here(Problem::Missing(
                "`battery.open_circuit_voltage` (soc and voltage)".into(),
            ));
            (Vec::new(), Vec::new())
        }
    };
    let b = Battery {
        capacity: t.quantity("capacity", Kind::Charge, Bound::Positive),
        resistance: t.quantity("resistance", Kind::Resistance, Bound::Positive),
        soc,
        ocv,
        initial_soc: t.quantity("initial_soc", Kind::Ratio, Bound::Fraction),
        min_soc: t.quantity("min_soc", Kind::Ratio, Bound::Fraction),
        max_soc: t.quantity("max_soc", Kind::Ratio, Bound::Fraction),
    };
    if b.min_soc >= b.max_soc {
        t.problem_here(Problem::Impossible(
            "`battery.min_soc` must be below `battery.max_soc`".into(),
        ));
    }
    b
}

fn read_transmission(t: &Table<'_>) -> Transmission {
    let gear_ratios = t.req_column("gear_ratios", Kind::Ratio, Bound::Positive);
    let written_empty = matches!(
        t.node_peek("gear_ratios").map(|n| &n.value),
        Some(crate::doc::Value::Array(a)) if a.is_empty()
    );
    if let (true, Some(n)) = (written_empty, t.node_peek("gear_ratios")) {
        t.problem(
            n,
            "gear_ratios",
            Problem::Impossible("a gearbox needs at least one gear".into()),
        );
    }
    if let Some(i) = (1..gear_ratios.len()).find(|&i| gear_ratios[i] >= gear_ratios[i - 1]) {
        let problem = Problem::Impossible(format!(
            "gear ratios go down from first gear: gear {} ({}) is not below gear {i} ({})",
            i + 1,
            gear_ratios[i],
            gear_ratios[i - 1]
        ));
        match t.node_peek("gear_ratios") {
            Some(n) => t.problem(n, "gear_ratios", problem),
            None => t.problem_here(problem),
        }
    }
    let final_drive = t.quantity("final_drive", Kind::Ratio, Bound::Positive);
    let efficiency = match t.node("efficiency").map(|n| &n.value) {
        None => vec![1.0; gear_ratios.len()],
        Some(crate::doc::Value::Array(_)) => {
            let e = t
                .column("efficiency", Kind::Ratio, Bound::Efficiency)
                .unwrap_or_default();
            if e.len() != gear_ratios.len() {
                t.problem_here(Problem::Impossible(format!(
                    "`transmission.efficiency` has {} values for {} gears",
                    e.len(),
                    gear_ratios.len()
                )));
            }
            e
        }
        Some(_) => {
            let e = t.quantity("efficiency", Kind::Ratio, Bound::Efficiency);
            vec![e; gear_ratios.len()]
        }
    };
    Transmission {
        gear_ratios,
        final_drive,
        efficiency,
    }
}

fn read_brakes(t: &Table<'_>) -> Brakes {
    Brakes {
        max_torque: t.quantity("max_torque", Kind::Torque, Bound::Positive),
        fade_speed: t.quantity_or("fade_speed", Kind::AngularSpeed, Bound::Positive, 2.0),
    }
}

fn read_control(t: &Table<'_>, transmission: &Transmission, architecture: Architecture) -> Control {
    let period = t.quantity_or("period", Kind::Time, Bound::Positive, 0.1);
    let driver = with_table(t, "driver", |d| Driver {
        tau: d.quantity("time_constant", Kind::Time, Bound::Positive),
        integral_time: d.quantity("integral_time", Kind::Time, Bound::Positive),
        hold_at_stop: d.opt_bool("hold_at_stop").unwrap_or(false),
    });
    // One ratio (a power split's or a series car's reduction): nothing to
    // shift, and no schedule needed.
    let shifting = if transmission.gears() == 1 && !t.has("shift") {
        let never = ShiftCurve {
            throttle: vec![0.0],
            speed: vec![f64::INFINITY],
        };
        Shifting {
            schedule: ShiftSchedule {
                upshift: never.clone(),
                downshift: ShiftCurve {
                    speed: vec![0.0],
                    ..never
                },
            },
            dwell: 1.0,
        }
    } else {
        with_table(t, "shift", |s| read_shifting(s, transmission))
    };
    let needs_energy = matches!(
        architecture,
        Architecture::PowerSplit | Architecture::Series
    );
    let energy = match (t.table("energy_management"), needs_energy) {
        (Some(e), true) => {
            let v = read_energy_management(&e, architecture);
            e.finish();
            Some(v)
        }
        (Some(e), false) => {
            e.problem_here(Problem::Conflict(
                "`[controller.energy_management]` is for a power-split or series hybrid".into(),
            ));
            None
        }
        (None, true) => {
            t.problem_here(Problem::Missing(
                "the table `[controller.energy_management]`".into(),
            ));
            None
        }
        (None, false) => None,
    };
    let strategy = match t.table("strategy") {
        Some(s) => {
            let v = Strategy {
                soc_target: s.quantity("soc_target", Kind::Ratio, Bound::Fraction),
                soc_gain: s.quantity("soc_gain", Kind::Torque, Bound::NonNegative),
            };
            s.finish();
            v
        }
        None => Strategy {
            soc_target: f64::NAN,
            soc_gain: 0.0,
        },
    };
    Control {
        period,
        driver,
        shifting,
        strategy,
        energy,
    }
}

fn read_shifting(s: &Table<'_>, transmission: &Transmission) -> Shifting {
    let upshift = read_shift_curve(s, "upshift_speed");
    let downshift = read_shift_curve(s, "downshift_speed");
    let dwell = s.quantity_or("dwell", Kind::Time, Bound::NonNegative, 1.0);
    // At every throttle, an upshift at the upshift speed must land above
    // the downshift speed, or the box hunts between two gears (checked
    // only on a valid gearbox: its own problem is reported already).
    let r = &transmission.gear_ratios;
    let valid_gearbox = r.windows(2).all(|w| w[1] < w[0]);
    let mut throttles: Vec<f64> = upshift
        .throttle
        .iter()
        .chain(&downshift.throttle)
        .copied()
        .collect();
    throttles.push(0.0);
    throttles.push(1.0);
    if !valid_gearbox {
        throttles.clear();
    }
    'check: for &th in &throttles {
        let (up, down) = (upshift.at(th), downshift.at(th));
        if !(up.is_finite() && down.is_finite()) {
            break;
        }
        if down >= up {
            s.problem_here(Problem::Impossible(format!(
                "at throttle {th} the downshift speed ({:.0} rpm) is not below the upshift speed ({:.0} rpm)",
                down * RPM, up * RPM
            )));
            break;
        }
        for i in 1..r.len() {
            let after = up * r[i] / r[i - 1];
            if after <= down {
                s.problem_here(Problem::Impossible(format!(
                    "at throttle {th}, an upshift from gear {i} at {:.0} rpm lands at {:.0} rpm, below the downshift speed {:.0} rpm: the gearbox would hunt",
                    up * RPM,
                    after * RPM,
                    down * RPM
                )));
                break 'check;
            }
        }
    }
    Shifting {
        schedule: ShiftSchedule { upshift, downshift },
        dwell,
    }
}

/// rpm per rad/s, for messages.
const RPM: f64 = 30.0 / std::f64::consts::PI;

/// A shift speed: a quantity, or `{ throttle = [...], speed = [...] }`.
fn read_shift_curve(s: &Table<'_>, key: &str) -> ShiftCurve {
    if let Some(crate::doc::Value::Table(_)) = s.node_peek(key).map(|n| &n.value) {
        if let Some(t) = s.table(key) {
            let throttle = t.req_column("throttle", Kind::Ratio, Bound::Fraction);
            let speed = t.req_column("speed", Kind::AngularSpeed, Bound::Positive);
            check_breakpoints(&t, "throttle", &throttle, speed.len());
            t.finish();
            return ShiftCurve { throttle, speed };
        }
    }
    ShiftCurve {
        throttle: vec![0.0],
        speed: vec![s.quantity(key, Kind::AngularSpeed, Bound::Positive)],
    }
}
