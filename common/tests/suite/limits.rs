//! Real-robot limits (§5.1: the repulsive APF's "excessive speeds" close to a peer): `v_max` and
//! `omega_max` saturate the commands, and the summary measures the speeds.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use swarm_common::run::config::Config;
use swarm_common::run::preset;
use swarm_common::run::sim::Simulation;
use swarm_common::run::summary::RunSummary;

fn run(cfg: &Config) -> RunSummary {
    let mut sim = Simulation::new(cfg).unwrap();
    sim.run_with(|_| {});
    RunSummary::from_simulation(&sim, swarm_common::run::summary::Backend::InProcess, 0.0)
}

fn flock() -> Config {
    let mut cfg = preset::by_name("flock-2d").unwrap();
    cfg.steps = 1_000;
    cfg
}

#[test]
fn without_limits_the_trajectory_is_todays_and_the_speeds_are_measured() {
    let cfg = flock();
    assert_eq!(
        Config::from_toml(&cfg.to_toml(), "test").unwrap(),
        cfg,
        "no limit keys are written when there is no limit"
    );
    assert!(!cfg.to_toml().contains("v_max"));
    let s = run(&cfg);
    for r in &s.per_robot {
        let commanded = r.speed_commanded_max.unwrap();
        // Unlimited, a robot moves at what it is told, to rounding.
        assert!(
            (r.speed_actual_max - commanded).abs() < 1e-9 * commanded.max(1.0),
            "{r:?}"
        );
        assert!(
            commanded > 10.0,
            "the repulsive APF commands fast: {commanded}"
        );
    }
}

#[test]
fn a_speed_limit_saturates_the_motion_not_the_decision() {
    let mut cfg = flock();
    cfg.v_max = 2.0;
    cfg.omega_max = 3.0;
    let limited = run(&cfg);
    let free = run(&flock());
    assert_ne!(limited.trajectory_digest, free.trajectory_digest);
    for r in &limited.per_robot {
        assert!(r.speed_actual_max <= 2.0 + 1e-9, "{r:?}");
        assert!(r.speed_commanded_max.unwrap() > 2.0, "{r:?}");
    }
    let back = Config::from_toml(&cfg.to_toml(), "test").unwrap();
    assert_eq!(back.v_max, 2.0);
    assert_eq!(run(&back).trajectory_digest, limited.trajectory_digest);
    cfg.v_max = -1.0;
    assert!(cfg.validate().unwrap_err().to_string().contains("v_max"));
}
