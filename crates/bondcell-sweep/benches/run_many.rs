//! Throughput of `run_many` against a serial loop of `run_job` over the
//! same vehicle runs (the paper's HEV over UDDS at eight masses), as a
//! ratio of medians in one run, with the spread.
//!
//!     cargo bench -p bondcell-sweep --bench run_many

use std::time::Instant;

use bondcell_sweep::{run_job, run_many, CycleRef, Job, VehicleJob};

fn jobs() -> Vec<Job> {
    (0..8)
        .map(|k| {
            let mut v = VehicleJob::new(None, CycleRef::named("udds"));
            v.set = vec![format!("vehicle.test_mass={} kg", 1200 + 50 * k)];
            Job::Vehicle(v)
        })
        .collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let jobs = jobs();
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    let (mut serial, mut parallel) = (Vec::new(), Vec::new());
    for _ in 0..5 {
        let t = Instant::now();
        let one: Vec<_> = jobs.iter().map(run_job).collect();
        serial.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let many = run_many(&jobs, Some(threads));
        parallel.push(t.elapsed().as_secs_f64());
        assert_eq!(one, many, "the same results");
    }
    let spread = |v: &[f64]| {
        let (lo, hi) = v
            .iter()
            .fold((f64::MAX, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        format!("{lo:.3}-{hi:.3} s")
    };
    let (s, p) = (median(serial.clone()), median(parallel.clone()));
    println!(
        "8 vehicle runs (UDDS): serial {s:.3} s ({}), run_many on {threads} threads {p:.3} s ({}): {:.2}x",
        spread(&serial),
        spread(&parallel),
        s / p
    );
}
