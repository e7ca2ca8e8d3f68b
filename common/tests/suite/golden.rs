//! Golden tests against the original MATLAB programs, as run under GNU Octave (docs/ORIGINAL.md):
//! every double of every robot at every step, and every per-robot BSRT count and separation.

#![allow(clippy::unwrap_used, clippy::cast_possible_truncation)] // test helpers: a failed unwrap is a failed test

use swarm_common::run::config::{Config, RngMode};
use swarm_common::run::preset;
use swarm_common::run::sim::Simulation;

const FLOCK_2D: &str = include_str!("../golden/flock-2d_seed1.csv");
const PAIR_1C: &str = include_str!("../golden/pair-1c_seed1.csv");
const FLOCK_RUNS: &str = include_str!("../golden/flock_runs_seeds1-2.csv");
const PAIR_RUNS: &str = include_str!("../golden/pair_runs_seeds1-2.csv");

fn dissertation(name: &str, seed: u64) -> Config {
    let mut cfg = preset::by_name(name).unwrap();
    cfg.rng = RngMode::Dissertation;
    cfg.seed = seed;
    cfg
}

/// Compares a run with an oracle CSV of `step,id,x,y,theta,state`, exactly.
fn assert_trajectory_matches(cfg: &Config, csv: &str, two_state: bool) {
    let mut sim = Simulation::new(cfg).unwrap();
    let mut rows = csv.lines().skip(1);
    let mut checked = 0usize;
    sim.run_with(|s| {
        for (i, r) in s.robots().iter().enumerate() {
            let line = rows
                .next()
                .expect("oracle has a row for every robot and step");
            let f: Vec<&str> = line.split(',').collect();
            let step: u64 = f[0].parse().unwrap();
            let id: usize = f[1].parse().unwrap();
            assert_eq!((step, id), (s.step_index(), i + 1));
            let (x, y, th): (f64, f64, f64) = (
                f[2].parse().unwrap(),
                f[3].parse().unwrap(),
                f[4].parse().unwrap(),
            );
            assert_eq!(
                (
                    r.pose.x.to_bits(),
                    r.pose.y.to_bits(),
                    r.pose.theta.to_bits()
                ),
                (x.to_bits(), y.to_bits(), th.to_bits()),
                "step {step} robot {id}: ours ({}, {}, {}) original ({x}, {y}, {th})",
                r.pose.x,
                r.pose.y,
                r.pose.theta
            );
            let state: u8 = f[5].parse().unwrap();
            assert_eq!(
                r.command.behaviour.dissertation_code(two_state),
                state,
                "state at step {step} robot {id}"
            );
            checked += 1;
        }
    });
    assert!(
        rows.next().is_none(),
        "oracle has rows past the end of the run"
    );
    assert_eq!(checked, (cfg.steps as usize + 1) * cfg.robots.len());
}

#[test]
fn flock_2d_seed_1_equals_the_original_at_every_step() {
    let cfg = dissertation("flock-2d", 1);
    assert_trajectory_matches(&cfg, FLOCK_2D, false);
    let mut sim = Simulation::new(&cfg).unwrap();
    sim.run_with(|_| {});
    assert_eq!(sim.digest().hex(), "cacb57527c266656");
}

#[test]
fn pair_1c_seed_1_equals_the_original_at_every_step() {
    let cfg = dissertation("pair-1c", 1);
    assert_trajectory_matches(&cfg, PAIR_1C, true);
    let mut sim = Simulation::new(&cfg).unwrap();
    sim.run_with(|_| {});
    assert_eq!(sim.digest().hex(), "31971b148554bcf4");
}

#[test]
fn flock_bsrt_and_separations_equal_the_original_for_every_configuration() {
    let mut checked = 0;
    for line in FLOCK_RUNS.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let name = format!("flock-{}", f[0]);
        let seed: u64 = f[3].parse().unwrap();
        let robot: usize = f[4].parse().unwrap();
        let cfg = dissertation(&name, seed);
        let mut sim = Simulation::new(&cfg).unwrap();
        sim.run_with(|_| {});
        let s = &sim.robot_summaries()[robot - 1];
        let counts = s.bsrt_counts;
        let want: Vec<u64> = f[5..8].iter().map(|v| v.parse().unwrap()).collect();
        assert_eq!(
            vec![
                counts.repulsion.unwrap(),
                counts.attraction.unwrap(),
                counts.free.unwrap()
            ],
            want,
            "{name} seed {seed} robot {robot}"
        );
        let sep: Vec<f64> = f[8..12].iter().map(|v| v.parse().unwrap()).collect();
        let ours = [
            s.r_min.unwrap(),
            s.r_min_post.unwrap(),
            s.r_max_post.unwrap(),
            s.r_max.unwrap(),
        ];
        for (o, w) in ours.iter().zip(&sep) {
            assert_eq!(
                o.to_bits(),
                w.to_bits(),
                "{name} seed {seed} robot {robot}: {ours:?} vs {sep:?}"
            );
        }
        // k_begin is the original's row index of robot M's first free state (row = step + 2).
        let k_begin: u64 = f[12].parse().unwrap();
        assert_eq!(
            sim.robot_summaries()
                .last()
                .unwrap()
                .first_free_step
                .map(|d| d + 2),
            Some(k_begin)
        );
        checked += 1;
    }
    assert_eq!(checked, 40);
}

#[test]
fn pair_bsrt_equals_the_original_for_every_configuration() {
    let mut checked = 0;
    for line in PAIR_RUNS.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let name = format!("pair-{}", f[0]);
        let seed: u64 = f[2].parse().unwrap();
        let robot: usize = f[3].parse().unwrap();
        let mut sim = Simulation::new(&dissertation(&name, seed)).unwrap();
        sim.run_with(|_| {});
        let c = sim.robot_summaries()[robot - 1].bsrt_counts;
        let want: (u64, u64) = (f[4].parse().unwrap(), f[5].parse().unwrap());
        assert_eq!(
            (c.convergence.unwrap(), c.free.unwrap()),
            want,
            "{name} seed {seed} robot {robot}"
        );
        checked += 1;
    }
    assert_eq!(checked, 20);
}

#[test]
fn per_robot_streams_give_a_different_but_reproducible_trajectory() {
    let cfg = preset::by_name("flock-2d").unwrap();
    let run = || {
        let mut sim = Simulation::new(&cfg).unwrap();
        sim.run_with(|_| {});
        sim.digest()
    };
    let a = run();
    assert_eq!(a, run());
    assert_ne!(a.hex(), "cacb57527c266656");
}
