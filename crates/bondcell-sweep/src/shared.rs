//! Many jobs on threads, sharing what they have in common: a model read
//! and derived once for all its jobs, compiled once per parameter set
//! (parameters are folded into the compiled tapes), a vehicle compiled
//! once for all the cycles it drives. A compilation is immutable and
//! `Send + Sync`, shared by `Arc`; each run starts its own state from it,
//! so a run gets, bit for bit, what it gets alone.

use std::collections::HashMap;
use std::hash::Hash;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock};

use bondcell_sim::CompiledPlant;
use bondcell_vehicle::VehicleModel;
use rayon::prelude::*;

use crate::error::JobError;
use crate::job::{self, Job};
use crate::model_run::{self, LoadedModel, ModelJob, ModelSource};
use crate::path::Evaluation;
use crate::summary::Summary;

/// A result made once and handed to every job that asks for it.
type Slot<V> = Arc<OnceLock<Result<Arc<V>, JobError>>>;

/// Results by key, each made by the first job that needs it (the others
/// wait for it), dropped after the last job known to need it.
struct Memo<K, V> {
    slots: Mutex<HashMap<K, (Slot<V>, usize)>>,
}

impl<K: Hash + Eq + Clone, V> Memo<K, V> {
    /// A memo for keys needed this many times each; a key not counted is
    /// made for each job alone, kept by nobody.
    fn counted(uses: HashMap<K, usize>) -> Memo<K, V> {
        let slots = uses
            .into_iter()
            .filter(|(_, n)| *n > 1)
            .map(|(k, n)| (k, (Arc::new(OnceLock::new()), n)))
            .collect();
        Memo {
            slots: Mutex::new(slots),
        }
    }

    /// The value of `key`, made by `make` once.
    fn get(&self, key: &K, make: impl FnOnce() -> Result<V, JobError>) -> Result<Arc<V>, JobError> {
        let slot = {
            // A panic elsewhere cannot leave the map half-changed: take it.
            let mut slots = self.slots.lock().unwrap_or_else(|p| p.into_inner());
            match slots.get_mut(key) {
                None => None,
                Some((slot, left)) => {
                    let slot = Arc::clone(slot);
                    *left -= 1;
                    if *left == 0 {
                        slots.remove(key);
                    }
                    Some(slot)
                }
            }
        };
        match slot {
            None => make().map(Arc::new),
            Some(slot) => slot.get_or_init(|| make().map(Arc::new)).clone(),
        }
    }
}

impl<K, V> Default for Memo<K, V> {
    fn default() -> Memo<K, V> {
        Memo {
            slots: Mutex::new(HashMap::new()),
        }
    }
}

/// A compilation is the same for the same model, parameter values (by
/// their bits, in order) and recorded variables.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct PlantKey {
    model: ModelSource,
    params: Vec<(String, u64)>,
    outputs: Option<Vec<String>>,
}

impl PlantKey {
    fn of(job: &ModelJob) -> PlantKey {
        PlantKey {
            model: job.model.clone(),
            params: job
                .params
                .iter()
                .map(|(n, v)| (n.clone(), v.to_bits()))
                .collect(),
            outputs: job.outputs.clone(),
        }
    }
}

/// A road vehicle is the same for the same file, overrides and backend.
type VehicleKey = (Option<PathBuf>, Vec<String>, Evaluation);

/// What the jobs of one batch share.
#[derive(Default)]
pub(crate) struct Shared {
    models: Memo<ModelSource, LoadedModel>,
    plants: Memo<PlantKey, CompiledPlant>,
    vehicles: Memo<VehicleKey, VehicleModel>,
    /// The stability warnings of the cells run, by what they read: a few
    /// short texts, kept for the whole batch.
    stability: Mutex<HashMap<String, Arc<OnceLock<Option<String>>>>>,
}

/// How often each key occurs among `jobs`.
fn count<K: Hash + Eq>(keys: impl Iterator<Item = K>) -> HashMap<K, usize> {
    let mut m = HashMap::new();
    for k in keys {
        *m.entry(k).or_insert(0) += 1;
    }
    m
}

impl Shared {
    /// Shares for these jobs: whatever two or more of them have in common.
    fn for_jobs(jobs: &[Job]) -> Shared {
        let models = jobs.iter().filter_map(|j| match j {
            Job::Model(m) => Some(m),
            _ => None,
        });
        Shared {
            models: Memo::counted(count(models.clone().map(|m| m.model.clone()))),
            plants: Memo::counted(count(models.map(PlantKey::of))),
            vehicles: Memo::counted(count(jobs.iter().filter_map(|j| match j {
                Job::Vehicle(v) => Some((v.vehicle.clone(), v.set.clone(), v.path.evaluation)),
                _ => None,
            }))),
            stability: Mutex::default(),
        }
    }

    /// The stability warning of a cell's controller, computed once per
    /// rate, mode and torque reading.
    pub(crate) fn stability_warning(&self, cell: &bondcell_spec::CellSpec) -> Option<String> {
        let slot = {
            let mut map = self.stability.lock().unwrap_or_else(|p| p.into_inner());
            Arc::clone(map.entry(crate::summary::stability_key(cell)).or_default())
        };
        slot.get_or_init(|| crate::summary::unstable_region(cell))
            .clone()
    }

    /// The model of `source`, read and derived.
    pub(crate) fn model(&self, source: &ModelSource) -> Result<Arc<LoadedModel>, JobError> {
        self.models.get(source, || model_run::load_model(source))
    }

    /// The model compiled with a job's parameters and outputs.
    pub(crate) fn plant(
        &self,
        loaded: &LoadedModel,
        job: &ModelJob,
    ) -> Result<Arc<CompiledPlant>, JobError> {
        self.plants
            .get(&PlantKey::of(job), || model_run::compile(loaded, job))
    }

    /// Run one job.
    pub(crate) fn run(&self, j: &Job) -> Result<Summary, JobError> {
        match j {
            Job::Model(m) => job::run_model(m, self),
            Job::Vehicle(v) => {
                let key = (v.vehicle.clone(), v.set.clone(), v.path.evaluation);
                let model = self.vehicles.get(&key, || {
                    let spec = job::road_vehicle(v)?;
                    crate::runs::road_model(&spec, &v.path)
                })?;
                job::run_vehicle(v, &model)
            }
            Job::Cell(c) => job::run_cell(c, self),
        }
    }
}

/// Run `jobs` on `threads` threads (rayon's default, one per core, when
/// `None`): the results in the order of the jobs, each what
/// [`run_job`](crate::run_job) gives for it alone, bit for bit. A job that
/// fails is its error in its place; the others run on.
pub fn run_many(jobs: &[Job], threads: Option<usize>) -> Vec<Result<Summary, JobError>> {
    run_many_with(jobs, threads, &|_, _| {})
}

/// [`run_many`], calling `done(index, result)` as each job ends (in the
/// order they end, from the worker threads): for a progress bar, or to
/// write results as they come.
pub fn run_many_with(
    jobs: &[Job],
    threads: Option<usize>,
    done: &(dyn Fn(usize, &Result<Summary, JobError>) + Sync),
) -> Vec<Result<Summary, JobError>> {
    let shared = Shared::for_jobs(jobs);
    let work = || {
        jobs.par_iter()
            .enumerate()
            .map(|(i, j)| {
                let r = shared.run(j);
                done(i, &r);
                r
            })
            .collect()
    };
    // A pool of the size asked for; rayon's global one otherwise, or when
    // the system refuses the threads.
    match threads.map(|n| rayon::ThreadPoolBuilder::new().num_threads(n).build()) {
        Some(Ok(pool)) => pool.install(work),
        _ => work(),
    }
}

#[cfg(test)]
mod tests {
    use std::collections::HashMap;
    use std::sync::atomic::{AtomicUsize, Ordering};

    use super::Memo;

    #[test]
    fn a_shared_key_is_made_once_and_dropped_after_its_last_use() {
        let memo: Memo<&str, usize> = Memo::counted(HashMap::from([("a", 3), ("b", 1)]));
        let made = AtomicUsize::new(0);
        let make = || {
            made.fetch_add(1, Ordering::SeqCst);
            Ok(7)
        };
        // Three threads ask for `a` at once: one makes it, all get it.
        std::thread::scope(|s| {
            for _ in 0..3 {
                s.spawn(|| assert_eq!(*memo.get(&"a", make).expect("made"), 7));
            }
        });
        assert_eq!(made.load(Ordering::SeqCst), 1);
        assert!(
            memo.slots.lock().unwrap().is_empty(),
            "dropped after its last use"
        );
        // A key needed once, or not counted, is made for each asker.
        memo.get(&"b", make).expect("made");
        memo.get(&"c", make).expect("made");
        memo.get(&"c", make).expect("made");
        assert_eq!(made.load(Ordering::SeqCst), 4);
    }
}
