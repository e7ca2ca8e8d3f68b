//! One worker pool for every batch of runs (experiments, sweeps): jobs go out through a
//! crossbeam channel to one scoped thread per core, results come back through another, and the
//! output is in job order whatever the scheduling, so a batch is as deterministic as its runs.

use crossbeam::channel::unbounded;

/// How many workers a batch of `jobs` gets: one per core, never more than jobs.
pub fn workers_for(jobs: usize) -> usize {
    std::thread::available_parallelism()
        .map_or(1, std::num::NonZeroUsize::get)
        .min(jobs.max(1))
}

/// How many threads each run of a batch steps on when `workers` runs go at once: the cores
/// they leave. Runs in parallel, or threads within a run, never both at full width (a batch of
/// one run takes every core for it, a batch of many one core each).
pub fn threads_per_run(workers: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
    (cores / workers.max(1)).max(1)
}

/// Runs `f` on every job with `workers` threads and returns the results in job order;
/// `on_done` is called on the caller's thread after each job finishes (for a progress bar).
pub fn map<T: Sync, R: Send>(
    jobs: &[T],
    workers: usize,
    f: impl Fn(&T) -> R + Sync,
    mut on_done: impl FnMut(usize),
) -> Vec<R> {
    let (job_tx, job_rx) = unbounded::<usize>();
    let (out_tx, out_rx) = unbounded::<(usize, R)>();
    for i in 0..jobs.len() {
        job_tx.send(i).expect("the receiver is alive");
    }
    drop(job_tx);
    let mut results: Vec<Option<R>> = (0..jobs.len()).map(|_| None).collect();
    crossbeam::thread::scope(|s| {
        for _ in 0..workers.max(1) {
            let (job_rx, out_tx, f) = (job_rx.clone(), out_tx.clone(), &f);
            s.spawn(move |_| {
                for i in job_rx {
                    if out_tx.send((i, f(&jobs[i]))).is_err() {
                        break;
                    }
                }
            });
        }
        drop(out_tx);
        for (done, (i, r)) in out_rx.iter().enumerate() {
            results[i] = Some(r);
            on_done(done + 1);
        }
    })
    .expect("a batch job panicked");
    results
        .into_iter()
        .map(|r| r.expect("every job ran"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_25_runs_and_their_threads_never_take_more_than_the_cores() {
        let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
        for jobs in [1, 2, 3, 100] {
            let workers = workers_for(jobs);
            let threads = threads_per_run(workers);
            assert!(threads >= 1);
            assert!(workers * threads <= cores.max(workers), "{jobs} jobs");
        }
        assert_eq!(threads_per_run(1), cores, "one run takes every core");
    }

    #[test]
    fn results_come_back_in_job_order_whatever_the_workers() {
        let jobs: Vec<u64> = (0..50).collect();
        for workers in [1, 2, 7] {
            let mut seen = 0;
            let out = map(&jobs, workers, |&j| j * j, |d| seen = d);
            assert_eq!(out, jobs.iter().map(|j| j * j).collect::<Vec<_>>());
            assert_eq!(seen, 50);
        }
        assert!(map(&[] as &[u8], 3, |_| 0, |_| {}).is_empty());
    }
}
