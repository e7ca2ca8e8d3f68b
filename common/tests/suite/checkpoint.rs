//! Checkpoints of the in-process simulator: taken at any step and resumed, a run gives the digest
//! of the run that never stopped; a damaged checkpoint is refused or runs, and never panics.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use swarm_common::model::sensing::Sensing;
use swarm_common::run::preset;
use swarm_common::run::sim::{Checkpoint, Simulation};

fn sensing_flock() -> swarm_common::run::config::Config {
    let mut cfg = preset::by_name("flock-2d").unwrap();
    cfg.steps = 120;
    cfg.sensing = Sensing {
        range_m: 40.0,
        noise_sd_m: 0.3,
        delay_steps: 5,
        loss: 0.2,
        // Bursts: each link's chain state is part of what a checkpoint must hold.
        loss_burst_steps: 8.0,
    };
    cfg
}

#[test]
fn issue_22_a_checkpoint_at_any_step_resumes_to_the_same_digest() {
    let cfg = sensing_flock();
    let mut whole = Simulation::new(&cfg).unwrap();
    while !whole.is_done() {
        whole.advance();
    }
    for at in [0, 1, 5, 6, 59, 119] {
        let mut sim = Simulation::new(&cfg).unwrap();
        for _ in 0..at {
            sim.advance();
        }
        let bytes = sim.checkpoint().encode();
        let mut resumed = Simulation::resume(&cfg, Checkpoint::decode(&bytes).unwrap()).unwrap();
        while !resumed.is_done() {
            resumed.advance();
        }
        assert_eq!(resumed.digest(), whole.digest(), "resumed at step {at}");
        assert_eq!(resumed.metrics(), whole.metrics(), "resumed at step {at}");
    }
}

#[test]
fn issue_22_a_damaged_checkpoint_is_refused_or_runs_and_never_panics() {
    let cfg = sensing_flock();
    let mut sim = Simulation::new(&cfg).unwrap();
    for _ in 0..10 {
        sim.advance();
    }
    let good = sim.checkpoint().encode();
    let mut x = 0x9e37_79b9_7f4a_7c15_u64;
    let mut next = |below: usize| {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        usize::try_from(x % below as u64).unwrap()
    };
    let mut ran = 0;
    for _ in 0..3_000 {
        let mut bytes = good.clone();
        for _ in 0..=next(4) {
            let i = next(bytes.len());
            bytes[i] ^= 1 << next(8);
        }
        if next(10) == 0 {
            bytes.truncate(next(bytes.len()));
        }
        let Ok(cp) = Checkpoint::decode(&bytes) else {
            continue;
        };
        let Ok(mut resumed) = Simulation::resume(&cfg, cp) else {
            continue;
        };
        for _ in 0..3 {
            if !resumed.is_done() {
                resumed.advance();
            }
        }
        ran += 1;
    }
    assert!(
        ran > 100,
        "too few damaged checkpoints got as far as a run ({ran})"
    );
}

#[test]
fn issue_22_a_checkpoint_of_another_run_is_refused() {
    let cfg = sensing_flock();
    let sim = Simulation::new(&cfg).unwrap();
    let cp = sim.checkpoint();
    let mut other = preset::by_name("pair-1a").unwrap();
    other.steps = 120;
    let e = Simulation::resume(&other, cp).err().unwrap();
    assert!(e.contains("not one of a run of this configuration"), "{e}");
}
