//! Beyond the dissertation, on real processes: heterogeneous robots, speed limits, noisy, late
//! and lossy sensing, and the other control laws, each against the in-process reference.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use swarm_common::model::sensing::Sensing;
use swarm_common::run::config::Config;
use swarm_tests::{
    assert_swarm_clean, in_process_digest, in_process_digest_of, spawned_run, unique_swarm,
};

const STEPS: u64 = 400;

/// An 8-robot flock-2d configuration to change.
fn eight() -> Config {
    let mut cfg = swarm_common::run::preset::by_name("flock-2d").unwrap();
    cfg.set_robot_count(8).unwrap();
    cfg
}

/// Runs `cfg` as processes over `topology` and returns the summary; the configuration travels
/// as a file, as a user would give it.
fn as_processes(tag: &str, cfg: &Config, topology: &str) -> serde_json::Value {
    let path = std::env::temp_dir().join(format!("{tag}-{}.toml", std::process::id()));
    std::fs::write(&path, cfg.to_toml()).unwrap();
    let file = path.to_string_lossy().into_owned();
    let steps = STEPS.to_string();
    let swarm = unique_swarm(tag);
    let args = [
        "--config",
        file.as_str(),
        "--steps",
        steps.as_str(),
        "--topology",
        topology,
    ];
    let s = spawned_run(&swarm, &args);
    let _ = std::fs::remove_file(&path);
    assert_swarm_clean(&swarm);
    s
}

fn plain_digest() -> String {
    in_process_digest(&[
        "--preset",
        "flock-2d",
        "--robots",
        "8",
        "--steps",
        &STEPS.to_string(),
    ])
}

#[test]
fn issue_14_a_heterogeneous_swarm_as_processes_gives_the_in_process_trajectory() {
    // Each agent steps with its own gains and radii, which it reads from the announcement,
    // and drives within the swarm's speed limit.
    let mut cfg = eight();
    cfg.robots[1].own.r_rep = Some(6.0);
    cfg.robots[1].own.k3 = Some(25.0);
    cfg.robots[4].own.k1 = Some(0.6);
    cfg.robots[6].own.r_att = Some(40.0);
    cfg.v_max = 3.0;
    let multi = as_processes("hetero", &cfg, "relay");
    assert_eq!(
        multi["trajectory_digest"],
        in_process_digest_of(&cfg, STEPS).as_str()
    );
    assert_ne!(
        multi["trajectory_digest"],
        plain_digest().as_str(),
        "the overrides changed nothing"
    );
    assert_eq!(multi["per_robot"][1]["params"]["r_rep"], 6.0);
    // The flocking metrics come from the poses the world received: the in-process values.
    let mut c = cfg.clone();
    c.steps = STEPS;
    let mut sim = swarm_common::run::sim::Simulation::new(&c).unwrap();
    sim.run_with(|_| {});
    let alone = serde_json::to_value(swarm_common::run::summary::RunSummary::from_simulation(
        &sim,
        swarm_common::run::summary::Backend::InProcess,
        0.0,
    ))
    .unwrap();
    for k in [
        "order_parameter_mean",
        "collisions",
        "min_separation",
        "components_max",
    ] {
        assert!(!multi[k].is_null(), "{k} missing");
        assert_eq!(multi[k], alone[k], "{k}");
    }
    // The world measures the speed from the poses it received, not from what agents claim.
    for r in multi["per_robot"].as_array().unwrap() {
        assert!(r["speed_actual_max"].as_f64().unwrap() <= 3.0 + 1e-9, "{r}");
    }
}

#[test]
fn issue_14_noisy_late_lossy_sensing_as_processes_gives_the_in_process_trajectory() {
    let plain = plain_digest();
    let all = Sensing {
        range_m: 45.0,
        noise_sd_m: 0.5,
        delay_steps: 7,
        loss: 0.25,
        loss_burst_steps: 0.0,
    };
    let cases = [
        (
            "delay",
            Sensing {
                delay_steps: 5,
                ..Sensing::default()
            },
        ),
        (
            "noise",
            Sensing {
                noise_sd_m: 1.0,
                ..Sensing::default()
            },
        ),
        (
            "loss",
            Sensing {
                loss: 0.4,
                ..Sensing::default()
            },
        ),
        (
            "range",
            Sensing {
                range_m: 25.0,
                ..Sensing::default()
            },
        ),
        (
            "bursts",
            Sensing {
                loss: 0.4,
                loss_burst_steps: 20.0,
                ..Sensing::default()
            },
        ),
        ("all", all),
    ];
    for (what, sensing) in cases {
        let mut cfg = eight();
        cfg.sensing = sensing;
        let want = in_process_digest_of(&cfg, STEPS);
        assert_ne!(want, plain, "{what}: sensing changed nothing");
        let multi = as_processes(&format!("sense-{what}"), &cfg, "relay");
        assert_eq!(
            multi["trajectory_digest"],
            want.as_str(),
            "{what} over relay"
        );
    }
    // The mesh reads its peers another way; the perception is the same.
    let mut cfg = eight();
    cfg.sensing = all;
    let multi = as_processes("sense-mesh", &cfg, "mesh");
    assert_eq!(
        multi["trajectory_digest"],
        in_process_digest_of(&cfg, STEPS).as_str(),
        "all over mesh"
    );
}

#[test]
fn issue_14_every_control_law_as_processes_gives_the_in_process_trajectory() {
    use swarm_common::model::law::Law;
    use swarm_common::model::schedule::LinearGains as Gains;
    let mut digests = Vec::new();
    for law in Law::ALL {
        let mut cfg = eight();
        cfg.controller = law;
        if law == Law::Linear {
            // A schedule: gentler in repulsion, the default elsewhere.
            cfg.linear.repulsion = Some(Gains {
                k_rho: 0.5,
                k_alpha: 4.0,
            });
        }
        let want = in_process_digest_of(&cfg, STEPS);
        let multi = as_processes(&format!("law-{}", law.name()), &cfg, "relay");
        assert_eq!(multi["trajectory_digest"], want.as_str(), "{}", law.name());
        assert_eq!(multi["controller"], law.name());
        digests.push(want);
    }
    assert_eq!(digests[0], plain_digest(), "lee is the dissertation's law");
    assert!(
        digests[0] != digests[1] && digests[1] != digests[2] && digests[0] != digests[2],
        "{digests:?}"
    );
    // A robot's own law wins over the swarm's.
    let mut mixed = eight();
    mixed.robots[0].controller = Some(Law::Additive);
    mixed.robots[5].controller = Some(Law::Linear);
    let multi = as_processes("law-mixed", &mixed, "mesh");
    assert_eq!(
        multi["trajectory_digest"],
        in_process_digest_of(&mixed, STEPS).as_str()
    );
    assert_eq!(multi["per_robot"][0]["params"]["controller"], "additive");
    assert_eq!(multi["per_robot"][1]["params"]["controller"], "lee");
}

#[test]
fn issue_14_a_wheel_model_and_a_first_order_response_as_processes_give_the_in_process_trajectory() {
    let mut cfg = eight();
    cfg.wheel_base_m = 0.4;
    cfg.wheel_speed_max = 6.0;
    cfg.tau_s = 0.25;
    let multi = as_processes("body", &cfg, "relay");
    assert_eq!(
        multi["trajectory_digest"],
        in_process_digest_of(&cfg, STEPS).as_str()
    );
    // The dissertation's "excessive speeds" as numbers: asked for far more than driven.
    for r in multi["per_robot"].as_array().unwrap() {
        let (asked, driven) = (
            r["speed_commanded_max"].as_f64().unwrap(),
            r["speed_actual_max"].as_f64().unwrap(),
        );
        assert!(driven <= 6.0 + 1e-9 && asked > driven, "{r}");
    }
}

#[test]
fn issue_24_a_body_with_bounded_accelerations_as_processes_gives_the_in_process_trajectory() {
    let mut cfg = eight();
    cfg.a_max = 20.0;
    cfg.alpha_max = 50.0;
    let multi = as_processes("inertia", &cfg, "mesh");
    let digest = in_process_digest_of(&cfg, STEPS);
    assert_eq!(multi["trajectory_digest"], digest.as_str());
    // The limits move the trajectory: it is not the unlimited body's.
    let mut free = cfg.clone();
    (free.a_max, free.alpha_max) = (0.0, 0.0);
    assert_ne!(in_process_digest_of(&free, STEPS), digest);
    // The driven speed changes by at most a_max·dt a step, so it never jumps to the command.
    for r in multi["per_robot"].as_array().unwrap() {
        let (asked, driven) = (
            r["speed_commanded_max"].as_f64().unwrap(),
            r["speed_actual_max"].as_f64().unwrap(),
        );
        assert!(asked > driven, "{r}");
    }
}

#[test]
fn issue_24_gains_scheduled_by_behaviour_as_processes_give_the_in_process_trajectory() {
    use swarm_common::model::gains::Scheduled;
    let mut cfg = eight();
    // Hysteresis on both radii, and a slower free action.
    cfg.schedule.repulsion = Some(Scheduled {
        r_rep: Some(16.0),
        k3: Some(1.5),
        ..Scheduled::default()
    });
    cfg.schedule.attraction = Some(Scheduled {
        r_att: Some(24.0),
        ..Scheduled::default()
    });
    cfg.schedule.free = Some(Scheduled {
        k1: Some(0.5 * cfg.gains.k1),
        ..Scheduled::default()
    });
    let digest = in_process_digest_of(&cfg, STEPS);
    let multi = as_processes("schedule", &cfg, "relay");
    assert_eq!(multi["trajectory_digest"], digest.as_str());
    // The schedule travels in the file and moves the trajectory.
    assert_ne!(digest, plain_digest());
    let back = Config::from_toml(&cfg.to_toml(), "test").unwrap();
    assert_eq!(back, cfg);
}

#[test]
fn issue_14_a_study_on_processes_gives_the_in_process_runs() {
    // The laws study: 20 cases (Lee's with the original centre among them), one seed, every
    // run a swarm of agent processes.
    study_both_ways("laws", &[], 20);
}

#[test]
fn issue_24_a_study_of_16_robots_on_processes_gives_the_in_process_runs() {
    // A larger swarm, and the schedule's constants carried to every agent: 7 cases.
    study_both_ways("schedule", &["--robots", "16"], 7);
}

/// Runs study `name` with `extra` arguments, one seed of 200 steps, on the processes backend
/// and in-process, and checks that its `cases` runs have the same digests both ways.
fn study_both_ways(name: &str, extra: &[&str], cases: usize) {
    let dir = std::env::temp_dir().join(format!("study-{name}-{}", std::process::id()));
    let (multi_dir, single_dir) = (dir.join("processes"), dir.join("in-process"));
    let args = |out: &std::path::Path| {
        let mut args: Vec<String> = ["study", name, "--seeds", "1", "--steps", "200"]
            .into_iter()
            .chain(extra.iter().copied())
            .map(str::to_owned)
            .collect();
        args.extend(["--out".into(), out.to_string_lossy().into_owned()]);
        args
    };
    let mut multi_args = args(&multi_dir);
    multi_args.extend(["--backend".into(), "processes".into()]);
    let refs: Vec<&str> = multi_args.iter().map(String::as_str).collect();
    let child = swarm_tests::ChildGuard::spawn(swarm_tests::world(&refs), "study on processes");
    let pid = child.pid();
    let out = child.wait(swarm_tests::LONG_RUN);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let refs: Vec<String> = args(&single_dir);
    let refs: Vec<&str> = refs.iter().map(String::as_str).collect();
    let single = swarm_tests::world(&refs).output().unwrap();
    assert!(
        single.status.success(),
        "{}",
        String::from_utf8_lossy(&single.stderr)
    );
    let digests = |d: &std::path::Path| {
        let csv = std::fs::read_to_string(d.join(format!("{name}.csv"))).unwrap();
        csv.lines()
            .skip(1)
            .map(|l| l.split(',').nth(4).unwrap().to_owned())
            .collect::<Vec<_>>()
    };
    let multi = digests(&multi_dir);
    assert_eq!(multi.len(), cases);
    assert_eq!(multi, digests(&single_dir));
    let md = std::fs::read_to_string(multi_dir.join(format!("{name}.md"))).unwrap();
    assert!(md.contains("backend processes"), "{md}");
    let _ = std::fs::remove_dir_all(&dir);
    for run in 0..cases {
        assert_swarm_clean(&format!("experiment-{pid}-{run}"));
    }
}
