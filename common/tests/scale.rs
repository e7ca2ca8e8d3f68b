//! Issue 25: the in-process simulator with a neighbour grid, and on several threads, gives the
//! trajectory and the metrics of every pair on one thread, to the bit.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use swarm_common::config::{CenterMode, Config, RngMode};
use swarm_common::preset;
use swarm_common::sensing::Sensing;
use swarm_common::sim::Simulation;

/// `n` robots of flock-2d steering by the peers' centre, sensing as `sensing` says.
fn flock(n: usize, sensing: Sensing, steps: u64) -> Config {
    let mut cfg = preset::by_name("flock-2d").unwrap();
    cfg.set_robot_count(n).unwrap();
    cfg.center = CenterMode::Peers;
    cfg.sensing = sensing;
    cfg.steps = steps;
    cfg
}

/// The digest and every summary of a run of `cfg`, on a grid or not, on `threads` threads.
fn outcome(cfg: &Config, grid: bool, threads: usize) -> (String, String) {
    let mut sim = Simulation::new(cfg).unwrap();
    sim.set_grid(grid);
    sim.set_threads(threads);
    sim.run_with(|_| {});
    let summaries = format!(
        "{:?} {:?} {:?} {:?}",
        sim.robot_summaries(),
        sim.cohesion_summary(),
        sim.metrics().flocking_summary(),
        sim.apf_summary()
    );
    (sim.digest().hex(), summaries)
}

#[test]
fn issue_25_the_grid_and_the_threads_give_what_every_pair_on_one_thread_gives() {
    let range = Sensing {
        range_m: 40.0,
        ..Sensing::default()
    };
    let late_and_noisy = Sensing {
        range_m: 30.0,
        noise_sd_m: 0.5,
        delay_steps: 3,
        ..Sensing::default()
    };
    for (what, sensing) in [("range", range), ("range, noise, delay", late_and_noisy)] {
        let cfg = flock(256, sensing, 60);
        let sim = Simulation::new(&cfg).unwrap();
        assert!(
            sim.uses_grid(),
            "{what}: a range and no losses take the grid"
        );
        let every = outcome(&cfg, false, 1);
        for threads in [1, 2, 3] {
            assert_eq!(
                outcome(&cfg, true, threads),
                every,
                "{what}, {threads} threads"
            );
        }
        // The range makes a difference: robots farther than it are not seen.
        let mut all = cfg.clone();
        all.sensing.range_m = 0.0;
        assert_ne!(outcome(&all, false, 1).0, every.0, "{what}");
    }
}

#[test]
fn issue_25_every_pair_on_any_number_of_threads_is_one_trajectory() {
    let mut shared = flock(300, Sensing::default(), 40);
    shared.rng = RngMode::Dissertation;
    let mut apf = preset::by_name("apf-attract").unwrap();
    apf.set_robot_count(200).unwrap();
    apf.steps = 40;
    let lossy = flock(
        200,
        Sensing {
            range_m: 35.0,
            loss: 0.2,
            ..Sensing::default()
        },
        40,
    );
    for (what, cfg) in [
        // 300 robots share one matrix of distances; 600 measure their own rows on 2 threads.
        ("per-robot streams", flock(300, Sensing::default(), 40)),
        ("rows of their own", flock(600, Sensing::default(), 12)),
        ("one stream", shared),
        ("APF", apf),
        ("lossy", lossy),
    ] {
        assert!(!Simulation::new(&cfg).unwrap().uses_grid(), "{what}");
        let one = outcome(&cfg, true, 1);
        for threads in [2, 5] {
            assert_eq!(
                outcome(&cfg, true, threads),
                one,
                "{what}, {threads} threads"
            );
        }
    }
}
