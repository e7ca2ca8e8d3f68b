//! The in-process simulator at scale: steps per second with every pair or a neighbour grid,
//! on one thread or two, each figure beside the 1-thread every-pair run of the same swarm,
//! measured in the same run.
//!
//! `cargo bench -p swarm-lab --bench scale [-- SIZE ...]` (or `scripts/bench.sh scale
//! [SIZE ...]`), every size unless some are named. The swarm is
//! flock-2d laid out as `--robots N` lays it out, steering by its peers' centre; "range" adds
//! `[sensing] range_m = 40`. Every case of a swarm is timed on the same steps (its "steps"
//! column: `check+timed`), from a copy of the swarm made after the first (set-up and the copy
//! are not timed), again and again, and each figure is the best rate: a busy machine inflates
//! it least. The digests after those steps must agree across a swarm's rows: a row that does
//! not is printed as such.

use std::time::{Duration, Instant};

use swarm_common::run::config::{CenterMode, Config};
use swarm_common::run::preset;
use swarm_common::run::sim::Simulation;

/// The least time the fastest case of a swarm takes to run the steps every case is timed on.
const WINDOW: Duration = Duration::from_millis(200);

/// How one swarm is run.
#[derive(Clone, Copy)]
struct Case {
    grid: bool,
    threads: usize,
}

/// A swarm run one way: a copy of it where the timed steps begin, and its best rate over them.
struct Running {
    name: &'static str,
    case: Case,
    start: Simulation,
    digest: String,
    best: f64,
    /// Time spent in timed windows so far.
    spent: Duration,
}

impl Running {
    /// The swarm `cfg` run as `case`, after `check` steps (the same number for every case of
    /// a swarm, so their digests must agree).
    fn new(name: &'static str, cfg: &Config, case: Case, check: u64) -> Self {
        let mut sim = Simulation::new(cfg).expect("a valid configuration");
        sim.set_grid(case.grid);
        sim.set_threads(case.threads);
        for _ in 0..check {
            sim.advance();
        }
        let digest = sim.digest().hex();
        Self {
            name,
            case,
            start: sim,
            digest,
            best: 0.0,
            spent: Duration::ZERO,
        }
    }

    /// The rate of `steps` steps from the start, on a fresh copy (not timed), and the digest
    /// after them.
    fn window(&mut self, steps: u64) -> (f64, Duration) {
        let mut sim = self.start.clone();
        let t = Instant::now();
        for _ in 0..steps {
            sim.advance();
        }
        let took = t.elapsed();
        self.digest = sim.digest().hex();
        (steps as f64 / took.as_secs_f64(), took)
    }

    /// Windows of `steps` for at least `stretch`: at least one, unless `budget` is spent and
    /// one was timed already (a case that takes seconds a window runs it fewer times).
    fn stretch(&mut self, steps: u64, stretch: Duration, budget: Duration) {
        if self.best > 0.0 && self.spent >= budget {
            return;
        }
        let t = Instant::now();
        loop {
            let (rate, took) = self.window(steps);
            self.best = self.best.max(rate);
            self.spent += took;
            if t.elapsed() >= stretch {
                break;
            }
        }
    }
}

fn swarm(robots: usize, range: bool) -> Config {
    let mut cfg = preset::by_name("flock-2d").expect("preset exists");
    cfg.set_robot_count(robots).expect("a valid count");
    cfg.center = CenterMode::Peers;
    cfg.steps = 1_000_000;
    if range {
        cfg.sensing.range_m = 40.0;
    }
    cfg
}

/// The swarm sizes to run: those named on the command line (`cargo bench … -- 10000`), or
/// every size.
fn sizes(quick: bool) -> Vec<usize> {
    let named: Vec<usize> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .map(|a| match a.parse() {
            Ok(n) if (2..=100_000).contains(&n) => n,
            _ => {
                eprintln!("scale: '{a}' is not a swarm size (2 to 100000 robots)");
                std::process::exit(2);
            }
        })
        .collect();
    if !named.is_empty() {
        named
    } else if quick {
        vec![64, 256]
    } else {
        vec![64, 256, 1024, 10_000, 100_000]
    }
}

/// The steps every case of a swarm is timed on, as many as its fastest case runs in
/// [`WINDOW`]: a swarm's steps cost more as it gathers (at 1,024 robots on the grid its second
/// thousand steps some 15% more than its first), and cases timed over as many seconds reached
/// steps as far apart as the cases were fast.
fn window_steps(running: &mut [Running]) -> u64 {
    let fastest = running
        .iter_mut()
        .map(|r| r.window(1).1)
        .min()
        .unwrap_or(WINDOW);
    let per_step = fastest.as_nanos().max(1);
    u64::try_from(WINDOW.as_nanos().div_ceil(per_step))
        .unwrap_or(u64::MAX)
        .max(2)
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` passes nothing and wants it quick.
    let quick = !std::env::args().any(|a| a == "--bench");
    let (reps, stretch) = if quick {
        (1, Duration::ZERO)
    } else {
        (5u32, Duration::from_millis(400))
    };
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
    let how = if quick {
        "a quick check: 2 steps a case".to_owned()
    } else {
        format!(
            "each figure the best over the same steps, timed again and again in {reps} turns of {stretch:?}"
        )
    };
    println!("in-process simulator at scale, flock-2d, --center peers, {cores} cores; {how}");
    println!(
        "{:>8} {:>6} {:>10} {:>8} {:>12} {:>10} {:>11}  digest after them",
        "robots", "range", "pairs", "threads", "steps/s", "x 1-thread", "steps"
    );
    let sizes = sizes(quick);
    for robots in sizes {
        for range in [false, true] {
            let cfg = swarm(robots, range);
            let label = if range { "40 m" } else { "-" };
            let mut cases = vec![(
                "every",
                Case {
                    grid: false,
                    threads: 1,
                },
            )];
            if range {
                cases.push((
                    "grid",
                    Case {
                        grid: true,
                        threads: 1,
                    },
                ));
            }
            let parallel: Vec<_> = cases
                .iter()
                .map(|&(name, c)| (name, Case { threads: 2, ..c }))
                .collect();
            cases.extend(parallel);
            let check = if robots >= 10_000 { 3 } else { 20 };
            let mut running = Vec::new();
            for (name, case) in cases {
                if !case.grid && robots > 16_384 {
                    println!(
                        "{robots:>8} {label:>6} {name:>10} {:>8} {:>12} {:>10} {:>11}  not run: every pair of {robots} robots is {:.0e} distances a step",
                        case.threads,
                        "-",
                        "-",
                        "-",
                        (robots * robots) as f64
                    );
                    continue;
                }
                running.push(Running::new(name, &cfg, case, check));
            }
            let steps = if quick { 2 } else { window_steps(&mut running) };
            // The cases take turns, so that a machine that gets busier or quieter meanwhile
            // moves every figure alike.
            for _ in 0..reps {
                for r in &mut running {
                    r.stretch(steps, stretch, stretch * reps);
                }
            }
            let base = running
                .iter()
                .find(|r| !r.case.grid && r.case.threads == 1)
                .map(|r| r.best);
            let first = running.first().map(|r| r.digest.clone());
            for r in &running {
                let ratio = base.map_or_else(|| "-".to_owned(), |b| format!("{:.2}x", r.best / b));
                println!(
                    "{robots:>8} {label:>6} {:>10} {:>8} {:>12.1} {ratio:>10} {:>11}  {}{}",
                    r.name,
                    r.case.threads,
                    r.best,
                    format!("{check}+{steps}"),
                    r.digest,
                    if first.as_ref() == Some(&r.digest) {
                        ""
                    } else {
                        "  DIFFERS"
                    }
                );
            }
        }
    }
}
