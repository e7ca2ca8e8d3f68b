//! Heterogeneous swarms (§5.1, "all real robot systems are heterogeneous"): a robot's own gains
//! and radii in its `[[robots]]` entry.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use swarm_common::model::id::RobotId;
use swarm_common::run::config::Config;
use swarm_common::run::preset;
use swarm_common::run::sim::Simulation;
use swarm_common::run::summary::RunSummary;

fn digest(cfg: &Config) -> String {
    let mut sim = Simulation::new(cfg).unwrap();
    sim.run_with(|_| {});
    sim.digest().hex()
}

fn flock(steps: u64) -> Config {
    let mut cfg = preset::by_name("flock-2d").unwrap();
    cfg.set_robot_count(8).unwrap();
    cfg.steps = steps;
    cfg
}

#[test]
fn overrides_equal_to_the_swarms_values_give_todays_trajectory_to_the_bit() {
    let plain = flock(600);
    let mut same = plain.clone();
    for r in &mut same.robots {
        r.own.k1 = Some(plain.gains.k1);
        r.own.k2 = Some(plain.gains.k2);
        r.own.k3 = Some(plain.gains.k3);
        r.own.k_random = Some(plain.gains.k_random);
        r.own.r_rep = Some(plain.gains.r_rep);
        r.own.r_att = Some(plain.gains.r_att);
    }
    assert!(same.is_heterogeneous());
    assert_eq!(digest(&same), digest(&plain));
    // Through the TOML a user writes, too.
    let back = Config::from_toml(&same.to_toml(), "test").unwrap();
    assert_eq!(back, same);
    assert_eq!(digest(&back), digest(&plain));
}

#[test]
fn each_robot_steps_with_its_own_parameters() {
    let plain = flock(600);
    let mut mixed = plain.clone();
    mixed.robots[2].own.r_rep = Some(5.0);
    mixed.robots[2].own.k3 = Some(20.0);
    mixed.robots[5].own.k1 = Some(0.5);
    let id = |i| RobotId::new(i).unwrap();
    assert_eq!(mixed.params_of(id(3)).gains.r_rep, 5.0);
    assert_eq!(mixed.params_of(id(3)).gains.r_att, plain.gains.r_att);
    assert_eq!(mixed.params_of(id(6)).gains.k1, 0.5);
    assert_eq!(mixed.params_of(id(1)), plain.params_of(id(1)));
    assert_ne!(digest(&mixed), digest(&plain));
    let mut sim = Simulation::new(&mixed).unwrap();
    sim.run_with(|_| {});
    let summary =
        RunSummary::from_simulation(&sim, swarm_common::run::summary::Backend::InProcess, 0.0);
    let p3 = summary.per_robot[2]
        .params
        .expect("a heterogeneous summary lists parameters");
    assert_eq!((p3.gains.r_rep, p3.gains.k3), (5.0, 20.0));
    assert_eq!(summary.per_robot[5].params.map(|p| p.gains.k1), Some(0.5));
    assert!(summary.to_text().contains("K1"), "{}", summary.to_text());
    // A homogeneous swarm's summary stays as it was.
    let mut sim = Simulation::new(&plain).unwrap();
    sim.run_with(|_| {});
    assert!(
        RunSummary::from_simulation(&sim, swarm_common::run::summary::Backend::InProcess, 0.0)
            .per_robot[0]
            .params
            .is_none()
    );
}

#[test]
fn a_robots_own_parameters_keep_the_swarms_rules() {
    let mut cfg = flock(10);
    cfg.robots[3].own.r_rep = Some(cfg.gains.r_att + 1.0);
    let err = cfg.validate().unwrap_err().to_string();
    assert!(err.starts_with("robot 4:"), "{err}");
    let mut cfg = flock(10);
    cfg.robots[0].own.k1 = Some(f64::NAN);
    assert!(cfg.validate().unwrap_err().to_string().contains("robot 1"));
    let text = flock(10).to_toml().replacen("theta", "k9 = 1.0\ntheta", 1);
    assert!(
        Config::from_toml(&text, "test").is_err(),
        "an unknown key per robot is refused"
    );
}
