//! A sweep's runs: the spec expanded into jobs, each named by a hash of
//! what it runs, so that a table already holding a run says it is done.

use std::path::PathBuf;

use crate::spec::{Base, Lhs, ParamValue, SweepSpec};
use crate::{CellJob, CycleRef, Integrator, Job, ModelJob, ModelSource, PathChoice, VehicleJob};

/// One run of a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// A hash of the job (16 hex digits): the same job, the same id, in
    /// any sweep and on any machine.
    pub id: String,
    /// The parameters this run varies, in the order of the spec.
    pub params: Vec<(String, ParamValue)>,
    /// Its cycle (vehicle and cell sweeps).
    pub cycle: Option<String>,
    /// The job.
    pub job: Job,
}

/// The runs of a spec: every combination of its cycles, grid points, list
/// entries and samples, in that order of nesting (the last grid
/// parameter fastest).
pub fn expand(spec: &SweepSpec) -> Vec<Run> {
    let mut points: Vec<Vec<(String, ParamValue)>> = vec![Vec::new()];
    for (name, values) in &spec.grid {
        points = product(
            &points,
            values.iter().map(|v| vec![(name.clone(), v.clone())]),
        );
    }
    if !spec.list.is_empty() {
        points = product(&points, spec.list.iter().cloned());
    }
    if let Some(lhs) = &spec.lhs {
        points = product(&points, latin_hypercube(lhs).into_iter());
    }
    let cycles: Vec<Option<String>> = if spec.cycles.is_empty() {
        vec![None]
    } else {
        spec.cycles.iter().cloned().map(Some).collect()
    };
    let mut runs = Vec::with_capacity(cycles.len() * points.len());
    for cycle in &cycles {
        for params in &points {
            let job = job_of(spec, params, cycle.as_deref());
            runs.push(Run {
                id: run_id(&job),
                params: params.clone(),
                cycle: cycle.clone(),
                job,
            });
        }
    }
    runs
}

/// Every point of `a` extended by every entry of `b`.
fn product(
    a: &[Vec<(String, ParamValue)>],
    b: impl Iterator<Item = Vec<(String, ParamValue)>> + Clone,
) -> Vec<Vec<(String, ParamValue)>> {
    a.iter()
        .flat_map(|p| {
            b.clone().map(move |q| {
                let mut r = p.clone();
                r.extend(q);
                r
            })
        })
        .collect()
}

/// The job of one point.
fn job_of(spec: &SweepSpec, params: &[(String, ParamValue)], cycle: Option<&str>) -> Job {
    let all = spec.set.iter().chain(params);
    let overrides = || all.clone().map(|(k, v)| format!("{k}={v}")).collect();
    let cycle = || CycleRef::named(cycle.unwrap_or("udds"));
    match &spec.base {
        Base::Model {
            file,
            t_end,
            solver,
            rtol,
            atol,
            step,
            dt_out,
            outputs,
            inputs,
            init,
        } => {
            let mut m = ModelJob::new(ModelSource::File(PathBuf::from(file)), *t_end);
            // The reader let only numbers through for a model.
            m.params = all
                .clone()
                .filter_map(|(k, v)| match v {
                    ParamValue::Number(x) => Some((k.clone(), *x)),
                    ParamValue::Text(_) => None,
                })
                .collect();
            m.solver = *solver;
            m.rtol = *rtol;
            m.atol = *atol;
            m.step = *step;
            m.dt_out = *dt_out;
            m.outputs.clone_from(outputs);
            m.inputs.clone_from(inputs);
            m.init.clone_from(init);
            Job::Model(m)
        }
        Base::Vehicle {
            file,
            dt_out,
            balance_soc,
            path,
        } => {
            let mut v = VehicleJob::new(Some(PathBuf::from(file)), cycle());
            v.set = overrides();
            v.dt_out = *dt_out;
            v.balance_soc = *balance_soc;
            v.path = *path;
            Job::Vehicle(v)
        }
        Base::Cell {
            vehicle,
            cell,
            dt_out,
            path,
        } => {
            let mut c = CellJob::new(
                vehicle.as_ref().map(PathBuf::from),
                Some(PathBuf::from(cell)),
                cycle(),
            );
            c.set = overrides();
            c.dt_out = *dt_out;
            c.path = *path;
            Job::Cell(c)
        }
    }
}

/// What a job runs, as text: every field that changes its result, in a
/// fixed order. Files are named by their path, not their contents.
fn describe(job: &Job) -> String {
    let f = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{:?}", v.to_bits()));
    match job {
        Job::Model(m) => {
            let pairs = |p: &[(String, f64)]| {
                p.iter()
                    .map(|(k, v)| format!("{k}={:x}", v.to_bits()))
                    .collect::<Vec<_>>()
                    .join(";")
            };
            let source = match &m.model {
                ModelSource::File(p) => format!("file:{}", p.display()),
                ModelSource::Text { name, text } => format!("text:{name}:{text}"),
            };
            format!(
                "model\n{source}\nt_end={:x}\nparams={}\ninputs={}\ninit={}\noutputs={:?}\nsolver={:?}\nrtol={}\natol={}\nstep={}\ndt_out={}",
                m.t_end.to_bits(),
                pairs(&m.params),
                pairs(&m.inputs),
                pairs(&m.init),
                m.outputs,
                m.solver,
                f(m.rtol),
                f(m.atol),
                f(m.step),
                f(m.dt_out)
            )
        }
        Job::Vehicle(v) => format!(
            "vehicle\n{:?}\nset={:?}\ncycle={}:{:?}\ndt_out={:x}\nbalance_soc={}{}",
            v.vehicle,
            v.set,
            v.cycle.name,
            v.cycle.unit,
            v.dt_out.to_bits(),
            v.balance_soc,
            describe_path(&v.path)
        ),
        Job::Cell(c) => format!(
            "cell\n{:?}\n{:?}\nset={:?}\ncycle={}:{:?}\ndt_out={:x}{}",
            c.vehicle,
            c.cell,
            c.set,
            c.cycle.name,
            c.cycle.unit,
            c.dt_out.to_bits(),
            describe_path(&c.path)
        ),
    }
}

/// A run path as text for [`describe`]: nothing for the default, so that
/// the ids of the tables written before jobs had a path stay the same.
fn describe_path(p: &PathChoice) -> String {
    if *p == PathChoice::default() {
        return String::new();
    }
    let integrator = match p.integrator {
        Integrator::Rk4 { step } => format!(
            "rk4:{}",
            step.map_or("-".to_string(), |h| format!("{:x}", h.to_bits()))
        ),
        other => format!("{other:?}"),
    };
    format!(
        "\npath={integrator}:{:?}:{}",
        p.evaluation, p.check_accuracy
    )
}

/// The run id of a job: FNV-1a (64 bits) of its description, in hex. A
/// hash of our own, not `std`'s, whose output may change between Rust
/// versions: a table must stay resumable.
pub fn run_id(job: &Job) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in describe(job).bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The low and high ends of a range and their unit: two numbers, or two
/// quantities in the same unit (`"1200 kg"`, `"1600 kg"`); low below
/// high.
pub(crate) fn interval(
    lo: &ParamValue,
    hi: &ParamValue,
) -> Result<(f64, f64, Option<String>), String> {
    let split = |v: &ParamValue| -> Result<(f64, Option<String>), String> {
        match v {
            ParamValue::Number(x) => Ok((*x, None)),
            ParamValue::Text(s) => {
                let s = s.trim();
                let (num, unit) = s.split_once(char::is_whitespace).unwrap_or((s, ""));
                let x: f64 = num
                    .parse()
                    .ok()
                    .filter(|x: &f64| x.is_finite())
                    .ok_or_else(|| {
                        format!("`{s}`: a range's ends are numbers, with a unit or not")
                    })?;
                let unit = unit.trim();
                Ok((x, (!unit.is_empty()).then(|| unit.to_string())))
            }
        }
    };
    let (a, ua) = split(lo)?;
    let (b, ub) = split(hi)?;
    if ua != ub {
        return Err(format!(
            "the ends are in different units ({} and {}): write both in one",
            ua.as_deref().unwrap_or("none"),
            ub.as_deref().unwrap_or("none")
        ));
    }
    // Both ends are finite (read so): `>=` is the negation of `<`.
    if a >= b {
        return Err(format!("the low end {a} is not below the high end {b}"));
    }
    Ok((a, b, ua))
}

/// SplitMix64: a small generator whose sequence is fixed by its seed on
/// every platform.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1), 53 bits.
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in 0..n (n > 0), without the modulo's bias.
    fn below(&mut self, n: usize) -> usize {
        let n = n as u64;
        let zone = u64::MAX - u64::MAX % n;
        loop {
            let x = self.next();
            if x < zone {
                return (x % n) as usize;
            }
        }
    }
}

/// The samples of a Latin hypercube: for each range, the strata
/// `[lo + k·w, lo + (k+1)·w)`, `w = (hi − lo)/n`, taken once each in a
/// random order, at a uniform point inside.
pub fn latin_hypercube(lhs: &Lhs) -> Vec<Vec<(String, ParamValue)>> {
    let n = lhs.samples;
    let mut rng = SplitMix64(lhs.seed);
    let mut samples = vec![Vec::with_capacity(lhs.ranges.len()); n];
    for (name, lo, hi) in &lhs.ranges {
        // The reader checked the ends; a range it refused is not here.
        let Ok((a, b, unit)) = interval(lo, hi) else {
            continue;
        };
        // Fisher-Yates.
        let mut strata: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            strata.swap(i, rng.below(i + 1));
        }
        for (sample, k) in samples.iter_mut().zip(strata) {
            let x = a + (b - a) * ((k as f64 + rng.unit()) / n as f64);
            // The sample's last digits may round it onto the high end;
            // keep it inside.
            let x = x.min(b);
            let value = match &unit {
                None => ParamValue::Number(x),
                Some(u) => ParamValue::Text(format!("{x} {u}")),
            };
            sample.push((name.clone(), value));
        }
    }
    samples
}
