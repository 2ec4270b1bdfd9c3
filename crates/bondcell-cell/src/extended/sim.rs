//! The nonlinear closed loop in time: the extended plant (the bond graph of
//! Fig. 9 with the fix) under `bondcell_sim::Simulation`, the cell
//! controller — the very `bondcell_cellctl::CellController` — and the
//! armature-current PI as sampled controllers, and a powertrain torque step.

use bondcell_cellctl::{CellController, Config, Measurement};
use bondcell_sim::{Controller, Method, Plant, Simulation};

use super::linear::{AppliedTorque, CurrentModel, OperatingPoint};
use super::model::{extended_cell, CellDrive, ExtendedSpec, Layout};
use super::ExtendedError;

/// A powertrain torque step on the extended cell.
#[derive(Clone, Debug)]
pub struct StepTest {
    /// The cell, shaft and powertrain.
    pub spec: ExtendedSpec,
    /// The cell controller, any mode and source: the simulation runs the
    /// `CellController` it makes of it.
    pub config: Config,
    /// With the current loop or an ideal torque source.
    pub current: CurrentModel,
    /// What the observer is told the cell applied.
    pub applied: AppliedTorque,
    /// Cruise speed before the step (rad/s).
    pub speed: f64,
    /// Size of the step in powertrain torque (N·m).
    pub step: f64,
    /// Duration (s).
    pub duration: f64,
}

/// One cell-controller sample of a [`StepRun`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// Cell shaft speed read (rad/s).
    pub speed: f64,
    /// Shaft torque (N·m).
    pub shaft_torque: f64,
    /// Cell torque commanded for the next sample (N·m, loading).
    pub command: f64,
    /// Armature current (A; 0 with the ideal source).
    pub current: f64,
    /// The controller latched a trip.
    pub tripped: bool,
}

/// The result of [`simulate_step`].
#[derive(Clone, Debug)]
pub struct StepRun {
    /// The operating point the step started from.
    pub operating_point: OperatingPoint,
    /// One entry per cell-controller sample, from `t = 0`.
    pub samples: Vec<Sample>,
    /// Integrator step used (s).
    pub integrator_step: f64,
}

/// The armature-current PI with clamped integral (see
/// [`CurrentLoop`](super::CurrentLoop)).
#[derive(Clone, Copy, Debug)]
struct CurrentPi {
    kp: f64,
    ki: f64,
    ke: f64,
    h: f64,
    v_max: f64,
    integral: f64,
}

impl CurrentPi {
    fn step(&mut self, reference: f64, current: f64, speed: f64) -> f64 {
        let e = reference - current;
        let v = self.kp * e + self.integral + self.ke * speed;
        let held = v.clamp(-self.v_max, self.v_max);
        let pushing = (v > self.v_max && e > 0.0) || (v < -self.v_max && e < 0.0);
        if !pushing {
            self.integral += self.ki * self.h * e;
        }
        held
    }
}

/// The cell controller at its rate and, with the dc machine, the current
/// PI at the current loop's rate, as one sampled controller of the plant.
struct CellAndCurrent {
    ctl: CellController,
    pi: Option<CurrentPi>,
    period: f64,
    substeps: u64,
    tick: u64,
    torque_constant: f64,
    applied: AppliedTorque,
    // plant outputs and inputs
    y_speed: usize,
    y_shaft: usize,
    y_current: Option<usize>,
    u_drive: usize,
    last_command: f64,
    reference: f64,
    log: Vec<Sample>,
}

impl Controller for CellAndCurrent {
    fn period(&self) -> f64 {
        self.period
    }

    fn update(&mut self, t: f64, y: &[f64], u: &mut [f64]) {
        let current = self.y_current.map_or(0.0, |i| y[i]);
        if self.tick % self.substeps == 0 {
            let applied = match (self.applied, self.y_current) {
                (AppliedTorque::Current, Some(_)) => -self.torque_constant * current,
                _ => self.last_command,
            };
            let cmd = self.ctl.step(&Measurement {
                speed: y[self.y_speed],
                shaft_torque: y[self.y_shaft],
                applied_torque: applied,
            });
            self.last_command = cmd.torque;
            self.log.push(Sample {
                t,
                speed: y[self.y_speed],
                shaft_torque: y[self.y_shaft],
                command: cmd.torque,
                current,
                tripped: cmd.fault.is_tripped(),
            });
            match self.pi {
                Some(_) => self.reference = -cmd.torque / self.torque_constant,
                None => u[self.u_drive] = cmd.torque,
            }
        }
        if let Some(pi) = self.pi.as_mut() {
            u[self.u_drive] = pi.step(self.reference, current, y[self.y_speed]);
        }
        self.tick += 1;
    }
}

/// Run `test`: start in a steady cruise at `test.speed` (the powertrain
/// giving the road load, the shaft twisted by it, the current at its
/// steady value, the controller's filters settled on it), step the
/// powertrain torque by `test.step` at `t = 0`, and log every cell sample.
/// Fixed-step RK4 with a step well inside the fastest continuous mode and
/// a whole fraction of the fastest sample period.
pub fn simulate_step(test: &StepTest) -> Result<StepRun, ExtendedError> {
    let spec = &test.spec;
    let cfg = &test.config;
    let drive = match test.current {
        CurrentModel::Sampled => CellDrive::DcMachine,
        CurrentModel::Ideal => CellDrive::TorqueSource,
    };
    let graph = extended_cell(
        spec,
        Layout {
            drive,
            ..Layout::FIXED
        },
    )?;
    let sys = bondcell_equations::derive(&graph)?;
    let mut outputs = vec!["I1cell.f", "sh.e"];
    if drive == CellDrive::DcMachine {
        outputs.push("Ls.f");
    }
    let mut plant = Plant::builder(&sys).outputs(&outputs).build()?;
    let out = |p: &Plant, n: &str| {
        p.output_index(n).ok_or_else(|| ExtendedError::NoSignal {
            kind: "output",
            name: n.to_string(),
        })
    };
    let input = |p: &Plant, n: &str| {
        p.input_index(n).ok_or_else(|| ExtendedError::NoSignal {
            kind: "input",
            name: n.to_string(),
        })
    };
    let (y_speed, y_shaft) = (out(&plant, "I1cell.f")?, out(&plant, "sh.e")?);
    let y_current = if drive == CellDrive::DcMachine {
        Some(out(&plant, "Ls.f")?)
    } else {
        None
    };
    let u_pwt = input(&plant, "T_pwt")?;
    let u_drive = input(
        &plant,
        if drive == CellDrive::DcMachine {
            "V_arm"
        } else {
            "T_cell"
        },
    )?;

    // The operating point and the states there.
    let op = OperatingPoint::cruise(cfg, test.speed);
    let kt = spec.machine.torque_constant;
    let i0 = -op.cell_torque / kt;
    let v0 = spec.machine.resistance * i0 + kt * test.speed;
    let mut x0 = vec![0.0; plant.state_count()];
    for (k, name) in plant.state_names().iter().enumerate() {
        x0[k] = match name.as_str() {
            "J_pwt.p" => spec.powertrain_inertia * test.speed,
            "C_cell.q" => op.torque / spec.shaft.stiffness,
            "I1cell.p" => spec.hub_inertia * test.speed,
            "Ls.p" => spec.machine.inductance * i0,
            other => return Err(ExtendedError::UnexpectedState(other.to_string())),
        };
    }
    let mut u0 = vec![0.0; plant.input_names().len()];
    u0[u_pwt] = op.torque + test.step;
    u0[u_drive] = if drive == CellDrive::DcMachine {
        v0
    } else {
        op.cell_torque
    };
    plant.set_inputs(&u0)?;

    // The controller, settled on the cruise: constant speed, the cell
    // torque of the operating point applied, the shaft torque read.
    let mut ctl = CellController::new(*cfg).map_err(|source| ExtendedError::Controller {
        rate: 1.0 / cfg.period,
        source,
    })?;
    let settle = match cfg.source {
        bondcell_cellctl::TorqueSource::Observer { tau } => {
            let p = (2.0 * tau - cfg.period) / (2.0 * tau + cfg.period);
            if p > 0.0 {
                (40.0 / -p.ln()).ceil() as usize + 2
            } else {
                4
            }
        }
        bondcell_cellctl::TorqueSource::Sensor => 4,
    };
    // (the settling readings are the operating point's, not a drive's
    // answer to the commands: no reading checks meanwhile)
    ctl.set_reading_checks(false);
    for _ in 0..settle {
        ctl.step(&Measurement {
            speed: test.speed,
            shaft_torque: op.torque,
            applied_torque: op.cell_torque,
        });
    }
    ctl.set_reading_checks(true);

    // Rates and the integrator step.
    let (period, substeps) = match test.current {
        CurrentModel::Sampled => {
            let ratio = spec.current.rate * cfg.period;
            let n = ratio.round().max(1.0);
            if ratio < 1.0 - 1e-9 || (ratio - n).abs() > 1e-6 * ratio {
                return Err(ExtendedError::CurrentRate {
                    current_rate: spec.current.rate,
                    cell_rate: 1.0 / cfg.period,
                });
            }
            (cfg.period / n, n as u64)
        }
        CurrentModel::Ideal => (cfg.period, 1),
    };
    let mut jac = vec![0.0; x0.len() * x0.len()];
    plant.jacobian(0.0, &x0, &mut jac)?;
    let fastest = bondcell_sim::eigenvalues(&jac, x0.len())
        .unwrap_or_default()
        .iter()
        .map(|z| z.natural_frequency())
        .fold(1.0, f64::max);
    let per_period = (period * fastest / 0.05).ceil().max(2.0);
    let h = period / per_period;

    let pi = match test.current {
        CurrentModel::Sampled => Some(CurrentPi {
            kp: spec.current.kp,
            ki: spec.current.ki,
            ke: spec.current.ke,
            h: period,
            v_max: spec.machine.max_voltage,
            integral: v0 - spec.current.ke * test.speed,
        }),
        CurrentModel::Ideal => None,
    };
    let mut loop_ctl = CellAndCurrent {
        ctl,
        pi,
        period,
        substeps,
        tick: 0,
        torque_constant: kt,
        applied: test.applied,
        y_speed,
        y_shaft,
        y_current,
        u_drive,
        last_command: op.cell_torque,
        reference: i0,
        log: Vec::new(),
    };
    let mut sim = Simulation::new(plant, Method::Rk4 { h }, 0.0, &x0)?;
    sim.run(test.duration, test.duration, &mut [&mut loop_ctl])?;
    Ok(StepRun {
        operating_point: op,
        samples: loop_ctl.log,
        integrator_step: h,
    })
}
