//! Issue 25: the in-process simulator with a neighbour grid, and on several threads, gives the
//! trajectory and the metrics of every pair on one thread, to the bit.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use swarm_common::model::sensing::Sensing;
use swarm_common::run::config::{CenterMode, Config, RngMode};
use swarm_common::run::preset;
use swarm_common::run::sim::Simulation;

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

/// Lee's law, except that robot `3 × j` panics deciding step `10 + j` (for j ≥ 1), and robot 5
/// commands an infinite speed at step 20.
struct Failing;

impl swarm_common::model::law::ControlLaw for Failing {
    fn name(&self) -> &'static str {
        "failing"
    }

    fn decide(
        &self,
        s: &swarm_common::model::law::Situation<'_>,
        rng: &mut swarm_common::model::rng::Mt19937,
    ) -> swarm_common::model::law::Decision {
        let i = s.id.index() as u64 + 1;
        assert!(
            !(i.is_multiple_of(3) && s.step == 10 + i / 3),
            "robot {i} gave up"
        );
        if i == 5 && s.step == 20 {
            return swarm_common::model::law::Decision::Command(
                swarm_common::model::state::Command {
                    v: f64::INFINITY,
                    ..swarm_common::model::state::Command::PLACEHOLDER
                },
            );
        }
        swarm_common::model::law::Lee.decide(s, rng)
    }
}

#[test]
fn issue_27_a_law_that_fails_takes_its_robot_out_on_every_path_alike() {
    let late_and_noisy = Sensing {
        range_m: 30.0,
        noise_sd_m: 0.5,
        delay_steps: 3,
        ..Sensing::default()
    };
    let law: std::sync::Arc<dyn swarm_common::model::law::ControlLaw> =
        std::sync::Arc::new(Failing);
    let run = |cfg: &Config, grid: bool, threads: usize| {
        let mut sim = Simulation::with_law(cfg, law.clone()).unwrap();
        sim.set_grid(grid);
        sim.set_threads(threads);
        sim.run_with(|_| {});
        let events: Vec<_> = sim
            .events()
            .iter()
            .map(|e| (e.tick, e.id, e.kind))
            .collect();
        let out = (0..cfg.robots.len())
            .filter(|&i| sim.is_out(swarm_common::model::id::RobotId::from_index(i)))
            .count();
        let summaries = format!(
            "{:?} {:?} {:?}",
            sim.robot_summaries(),
            sim.cohesion_summary(),
            sim.metrics().flocking_summary(),
        );
        (sim.digest().hex(), summaries, events, out)
    };
    // Perfect sensing (the distance matrix until a robot is out), and a range with noise and
    // delay (the grid): on one thread or several, grid or not, the same robots go out at the
    // same ticks, and the others go on to the same bits.
    for (n, sensing) in [(100, Sensing::default()), (256, late_and_noisy)] {
        let cfg = flock(n, sensing, 60);
        let first = run(&cfg, true, 1);
        // Robots 3, 6, …, 150 fail at steps 11 to 60 (those of 99 and below within 100), and 5.
        let failing = (1..=cfg.robots.len() / 3).filter(|j| 10 + j < 60).count() + 1;
        assert_eq!(first.3, failing, "{n} robots");
        assert_eq!(first.2.len(), 2 * failing, "{n}: {:?}", first.2);
        assert_eq!(
            first.2[..2],
            [
                (
                    10 + 1,
                    swarm_common::model::id::RobotId::from_index(2),
                    swarm_common::run::event::EventKind::Quarantined
                ),
                (
                    10 + 1,
                    swarm_common::model::id::RobotId::from_index(2),
                    swarm_common::run::event::EventKind::Evicted
                ),
            ]
        );
        for (grid, threads) in [(true, 2), (true, 3), (false, 1), (false, 2)] {
            assert_eq!(
                run(&cfg, grid, threads),
                first,
                "{n}: grid {grid}, {threads} threads"
            );
        }
        // They are out of the others' sums: the others' trajectory is not the unbroken one.
        let mut whole = Simulation::new(&cfg).unwrap();
        whole.run_with(|_| {});
        assert_ne!(whole.digest().hex(), first.0, "{n} robots");
    }
}
