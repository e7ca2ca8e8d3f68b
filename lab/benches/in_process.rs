//! Steps per second of the in-process reference simulator, beside the original MATLAB code under
//! Octave (~2,000 steps/s for the 4-robot run, 131 s for the 40 runs of Table 4.1; docs/ORIGINAL.md §6).
//!
//! `cargo bench -p swarm-lab --bench in_process` (or `scripts/bench.sh`). Each figure is the
//! best of several repetitions, so a busy machine inflates it least.

use std::time::Instant;

use swarm_common::run::config::RngMode;
use swarm_common::run::preset;
use swarm_common::run::sim::Simulation;
use swarm_lab::experiment::Runner as _;

/// The original's speed for the 4-robot, 6,000-step run (docs/ORIGINAL.md §6).
const OCTAVE_STEPS_PER_S: f64 = 2_000.0;
/// The original's time for Table 4.1's 40 runs, seconds.
const OCTAVE_TABLE_4_1_S: f64 = 131.0;

fn best_of<F: FnMut() -> u64>(reps: usize, mut f: F) -> f64 {
    (0..reps)
        .map(|_| {
            let t = Instant::now();
            let steps = f();
            steps as f64 / t.elapsed().as_secs_f64()
        })
        .fold(0.0, f64::max)
}

fn run(robots: usize, steps: u64) -> u64 {
    let mut cfg = preset::by_name("flock-2d").expect("preset exists");
    cfg.set_robot_count(robots).expect("valid count");
    cfg.steps = steps;
    let mut sim = Simulation::new(&cfg).expect("valid config");
    sim.run_with(|_| {});
    std::hint::black_box(sim.digest());
    steps
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` passes nothing and wants it quick.
    let quick = !std::env::args().any(|a| a == "--bench");
    let reps = if quick { 1 } else { 5 };
    println!("in-process simulator, flock model, per-robot RNG (best of {reps})");
    println!(
        "{:>8} {:>8} {:>14} {:>16}",
        "robots", "steps", "steps/s", "x original"
    );
    for (robots, steps) in [(4usize, 6_000u64), (64, 600), (256, 60)] {
        let steps = if quick { steps / 10 } else { steps };
        let sps = best_of(reps, || run(robots, steps));
        let ratio = if robots == 4 {
            format!("{:.0}x", sps / OCTAVE_STEPS_PER_S)
        } else {
            "-".to_owned()
        };
        println!("{robots:>8} {steps:>8} {sps:>14.0} {ratio:>16}");
    }
    let runs = if quick { 4 } else { 40 };
    let t = Instant::now();
    let cfgs: Vec<_> = ["flock-2a", "flock-2b", "flock-2c", "flock-2d"]
        .iter()
        .flat_map(|name| {
            (1..=runs / 4).map(move |seed| {
                let mut c = preset::by_name(name).expect("preset exists");
                c.seed = seed;
                c.rng = RngMode::Dissertation;
                c
            })
        })
        .collect();
    std::hint::black_box(
        swarm_lab::experiment::InProcess
            .run_all(&cfgs)
            .expect("table presets run"),
    );
    let secs = t.elapsed().as_secs_f64();
    println!(
        "table 4.1, {runs} runs of 6,000 steps on {} threads: {secs:.3} s (original {OCTAVE_TABLE_4_1_S:.0} s, {:.0}x)",
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get),
        OCTAVE_TABLE_4_1_S * runs as f64 / 40.0 / secs
    );
}
