//! Faults against real processes: killed, hung and restarted agents, a crashed world, rogue
//! and forged data, and a busy machine that must evict nobody. Every test uses its own swarm
//! name, reaps every process it starts and checks the swarm left nothing behind.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::process::Command;
use std::time::Duration;

use swarm_tests::{
    ChildGuard, LONG_RUN, agent, assert_swarm_clean, events_of, finish, in_process_digest,
    processes_world, spawned_run, spawned_world, summary, unique_swarm, wait_for_tick, wait_until,
    world,
};

/// A world with `robots` script-started agents, paced so faults land mid-run.
fn fault_run(swarm: &str, robots: u32, steps: &str) -> (ChildGuard, Vec<ChildGuard>) {
    fault_run_on(swarm, robots, steps, "relay")
}

fn fault_run_on(
    swarm: &str,
    robots: u32,
    steps: &str,
    topology: &str,
) -> (ChildGuard, Vec<ChildGuard>) {
    let w = ChildGuard::spawn(
        processes_world(
            swarm,
            &[
                "--robots",
                &robots.to_string(),
                "--steps",
                steps,
                "--rate",
                "200",
                "--topology",
                topology,
                "--json",
            ],
        ),
        "world",
    );
    let agents = (1..=robots)
        .map(|i| ChildGuard::spawn(agent(swarm, i), &format!("agent {i}")))
        .collect();
    (w, agents)
}

/// Waits until the world is past tick `tick`; if the world exits first, fails with what it said.

#[test]
fn a_killed_agent_is_evicted_and_the_swarm_goes_on_without_it() {
    let swarm = unique_swarm("kill");
    let (mut w, mut agents) = fault_run(&swarm, 5, "800");
    wait_for_tick(&swarm, 100, &mut w);
    agents[2] = {
        let mut a = std::mem::replace(
            &mut agents[2],
            ChildGuard::spawn(Command::new("true"), "placeholder"),
        );
        assert!(a.is_running(), "agent 3 was alive before the kill");
        a.signal("KILL");
        a
    };
    let s = summary(&w.wait(LONG_RUN));
    assert_eq!(s["steps"], 800, "the swarm went on to the end");
    let died = events_of(&s, "died");
    assert_eq!(died.len(), 1, "{s}");
    assert_eq!(died[0]["id"], 3);
    assert!(
        died[0]["detail"]
            .as_str()
            .unwrap()
            .contains("liveness polled"),
        "{}",
        died[0]
    );
    assert_eq!(events_of(&s, "evicted")[0]["id"], 3);
    let tick = died[0]["tick"].as_u64().unwrap();
    // Robot 3 stopped counting at its eviction; the survivors counted every step.
    let counted = |i: usize| -> u64 {
        ["repulsion", "attraction", "free"]
            .iter()
            .map(|k| s["per_robot"][i]["bsrt_counts"][k].as_u64().unwrap())
            .sum()
    };
    assert_eq!(counted(0), 800);
    assert!(
        counted(2) <= tick && counted(2) > 90,
        "robot 3 counted {} steps, died at {tick}",
        counted(2)
    );
    finish(agents);
    assert_swarm_clean(&swarm);
}

#[test]
fn a_hung_agent_is_evicted_and_rejoins_when_it_wakes() {
    let swarm = unique_swarm("hang");
    let (mut w, agents) = fault_run(&swarm, 4, "600");
    wait_for_tick(&swarm, 100, &mut w);
    agents[1].signal("STOP");
    let mut watch = swarm_ipc::watch::StatusWatch::new(&swarm_tests::swarm_name(&swarm)).unwrap();
    assert!(
        wait_until(Duration::from_secs(30), || watch
            .latest()
            .is_some_and(|st| st.alive == 3)),
        "robot 2 was not evicted"
    );
    // Woken, it finds itself out of the roster and asks to join again, as a restart would.
    agents[1].signal("CONT");
    assert!(
        wait_until(Duration::from_secs(30), || watch
            .latest()
            .is_some_and(|st| st.alive == 4)),
        "robot 2 did not rejoin: {}",
        agents[1].stderr_so_far()
    );
    drop(watch);
    let s = summary(&w.wait(LONG_RUN));
    assert_eq!(s["steps"], 600);
    let hung = events_of(&s, "hung");
    let rejoined = events_of(&s, "rejoined");
    assert_eq!(hung[0]["id"], 2, "{}", s["events"]);
    assert_eq!(rejoined.len(), 1, "{}", s["events"]);
    assert_eq!(rejoined[0]["id"], 2);
    assert!(rejoined[0]["tick"].as_u64() > hung[0]["tick"].as_u64());
    let woken = agents[1].stderr_so_far();
    assert!(woken.contains("asking to join again"), "{woken}");
    finish(agents);
    assert_swarm_clean(&swarm);
}

#[test]
fn restarted_agents_rejoin_with_their_counters_even_in_a_storm() {
    // In the mesh a newcomer's resume pose reaches its peers before the world has bound its
    // publisher: they must keep it until the binding comes.
    for topology in ["relay", "mesh"] {
        storm(topology);
    }
}

fn storm(topology: &str) {
    let swarm = unique_swarm("rejoin");
    let (mut w, mut agents) = fault_run_on(&swarm, 4, "1500", topology);
    let mut watch = swarm_ipc::watch::StatusWatch::new(&swarm_tests::swarm_name(&swarm)).unwrap();
    for round in 0..3u64 {
        let at = watch.tick() + 60;
        wait_for_tick(&swarm, at, &mut w);
        for a in &agents {
            a.signal("KILL");
        }
        // A status from before the deaths were noticed must not count as the comeback.
        assert!(
            wait_until(Duration::from_secs(30), || watch
                .latest()
                .is_some_and(|s| s.alive == 0)),
            "{topology} round {round}: the deaths were not noticed"
        );
        agents = (1..=4)
            .map(|i| ChildGuard::spawn(agent(&swarm, i), &format!("agent {i} round {round}")))
            .collect();
        let mut last = None;
        let back = wait_until(Duration::from_secs(30), || {
            last = watch.latest().or(last);
            last.is_some_and(|s| s.alive == 4 && s.tick > at + 5)
        });
        if !back {
            w.signal("TERM");
            let world_err =
                String::from_utf8_lossy(&w.wait(Duration::from_secs(10)).stderr).into_owned();
            let agent_err: Vec<String> = agents
                .into_iter()
                .map(|a| {
                    a.signal("TERM");
                    String::from_utf8_lossy(&a.wait(Duration::from_secs(10)).stderr).into_owned()
                })
                .collect();
            panic!(
                "{topology} round {round}: not everyone came back (last status {last:?})\nworld: {world_err}\nagents: {agent_err:#?}"
            );
        }
    }
    // Gone before the world: a status watch that outlives its world's services has iceoryx2
    // warn about storage already removed.
    drop(watch);
    let s = summary(&w.wait(LONG_RUN));
    assert_eq!(s["steps"], 1500, "{topology}");
    assert_eq!(
        events_of(&s, "rejoined").len(),
        12,
        "{topology}: {}",
        s["events"]
    );
    assert_eq!(events_of(&s, "died").len(), 12, "{topology}");
    // Counters resumed: every robot counted nearly every step across its three restarts.
    for r in s["per_robot"].as_array().unwrap() {
        let c: u64 = ["repulsion", "attraction", "free"]
            .iter()
            .map(|k| r["bsrt_counts"][k].as_u64().unwrap())
            .sum();
        assert!(
            c > 1000,
            "{topology}: robot {} counted only {c} of 1500 steps",
            r["id"]
        );
    }
    finish(agents);
    assert_swarm_clean(&swarm);
}

#[test]
fn agents_exit_within_a_second_of_a_world_crash_and_a_new_world_starts_cleanly() {
    let swarm = unique_swarm("crash");
    let (mut w, agents) = fault_run(&swarm, 3, "100000");
    wait_for_tick(&swarm, 50, &mut w);
    w.signal("KILL");
    let started = std::time::Instant::now();
    for a in agents {
        let out = a.wait(Duration::from_secs(5));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(err.contains("is gone"), "{err}");
    }
    let took = started.elapsed();
    assert!(
        took < Duration::from_millis(1500),
        "agents took {took:?} to notice"
    );
    drop(w);
    let again = spawned_run(&swarm, &["--steps", "200"]);
    assert_eq!(again["steps"], 200);
    assert_eq!(
        again["trajectory_digest"],
        in_process_digest(&["--steps", "200"]).as_str()
    );
    assert_swarm_clean(&swarm);
}

#[test]
fn rogue_data_is_quarantined_and_never_used() {
    // A law of a user's that panics or gives a command that is not finite takes its robot out
    // the same way, never the world (issue 27).
    for kind in ["nan", "wrong-step", "law-panics", "law-nan"] {
        let swarm = unique_swarm("rogue");
        let w = ChildGuard::spawn(
            processes_world(&swarm, &["--robots", "4", "--steps", "300", "--json"]),
            "world",
        );
        let mut agents: Vec<ChildGuard> = (1..=3)
            .map(|i| ChildGuard::spawn(agent(&swarm, i), "agent"))
            .collect();
        let mut rogue = Command::new(swarm_tests::bin("rogue_agent"));
        rogue.args(["--swarm", &swarm, "--id", "4", kind, "120"]);
        agents.push(ChildGuard::spawn(rogue, "rogue agent"));
        let s = summary(&w.wait(LONG_RUN));
        assert_eq!(s["steps"], 300, "{kind}: the honest robots went on");
        let q = events_of(&s, "quarantined");
        assert_eq!(q.len(), 1, "{kind}: {}", s["events"]);
        assert_eq!(q[0]["id"], 4);
        // Its pose for step 120 is sent in tick 119, where the world refuses it.
        assert_eq!(q[0]["tick"], 119, "{kind}");
        for r in &s["per_robot"].as_array().unwrap()[..3] {
            assert!(
                r["r_min"].as_f64().unwrap().is_finite(),
                "{kind}: a NaN reached robot {}",
                r["id"]
            );
        }
        if let Some(panics) = kind.strip_prefix("law-").map(|how| how == "panics") {
            // In-process, the same law takes the same robot out at the same tick, and the
            // others go on to the same bits.
            let alone = failing_in_process(4, 300, 120, panics);
            assert_eq!(s["trajectory_digest"], alone["trajectory_digest"], "{kind}");
            let there = events_of(&alone, "quarantined");
            assert_eq!(there.len(), 1, "{kind}: {}", alone["events"]);
            assert_eq!(
                (&there[0]["id"], &there[0]["tick"]),
                (&q[0]["id"], &q[0]["tick"])
            );
            let why = there[0]["detail"].as_str().unwrap();
            let said = if panics {
                "its law 'failing' panicked (the law gave up at step 119) at step 119"
            } else {
                "its law 'failing' gave a command that is not finite at step 119"
            };
            assert_eq!(why, said);
            assert_eq!(events_of(&alone, "evicted").len(), 1);
            for key in ["cohesion", "flocking"] {
                assert_eq!(s[key], alone[key], "{kind}: {key}");
            }
        }
        finish(agents);
        assert_swarm_clean(&swarm);
    }
}

/// The summary of an in-process run of the default preset with `robots` robots for `steps`,
/// every robot steering by Lee's law but robot `robots`, whose law fails deciding step `at`.
fn failing_in_process(robots: usize, steps: u64, at: u64, panics: bool) -> serde_json::Value {
    use swarm_common::model::id::RobotId;
    let mut cfg = swarm_common::run::preset::by_name(swarm_common::run::preset::DEFAULT).unwrap();
    cfg.set_robot_count(robots).unwrap();
    cfg.steps = steps;
    let who = RobotId::from_index(robots - 1);
    let law = swarm_tests::failing::Failing { who, at, panics };
    let mut sim =
        swarm_common::run::sim::Simulation::with_law(&cfg, std::sync::Arc::new(law)).unwrap();
    sim.run_with(|_| {});
    let backend = swarm_common::run::summary::Backend::InProcess;
    serde_json::to_value(swarm_common::run::summary::RunSummary::from_simulation(
        &sim, backend, 0.0,
    ))
    .unwrap()
}

#[test]
fn issue_10_ticks_longer_than_the_deadline_evict_nobody_and_keep_the_trajectory() {
    // 48 robots in the mesh tick in several milliseconds on the test machine (debug build,
    // 2 cores, other tests running): far longer than a 1 ms deadline. Robots that are slow but
    // working must not be taken for hung.
    let swarm = unique_swarm("slowticks");
    let args = [
        "--preset", "flock-2d", "--robots", "48", "--steps", "150", "--seed", "4",
    ];
    let mut all = vec!["--topology", "mesh", "--tick-deadline-ms", "1"];
    all.extend_from_slice(&args);
    let s = summary(&spawned_world(&swarm, &all).wait(LONG_RUN));
    let wall_per_tick_ms = s["wall_seconds"].as_f64().unwrap() * 1e3 / 150.0;
    assert!(
        wall_per_tick_ms > 1.0,
        "ticks took {wall_per_tick_ms:.2} ms: the test no longer exceeds its deadline"
    );
    let not_joins: Vec<&serde_json::Value> = s["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["kind"] != "joined")
        .collect();
    assert!(not_joins.is_empty(), "{not_joins:?}");
    assert_eq!(s["trajectory_digest"], in_process_digest(&args).as_str());
    assert_swarm_clean(&swarm);
}

/// A run of `world_args` (a swarm of four) with the `forger` fixture forging in robot 2's name
/// (`forger SWARM 2 FORGER_ARGS…`; it stops when the run does): the summary, and how many
/// messages the forger sent, and what the world said on stderr. The agents start only once
/// the forger is at work: a short run on a busy machine was over before the forger had
/// attached, and tested nothing.
fn forged_run(
    swarm: &str,
    forger_args: &[&str],
    world_args: &[&str],
) -> (serde_json::Value, u64, String) {
    let mut all = world_args.to_vec();
    all.push("--json");
    let world = ChildGuard::spawn(processes_world(swarm, &all), "world");
    let mut cmd = Command::new(swarm_tests::bin("forger"));
    cmd.args([swarm, "2"]).args(forger_args);
    let forger = ChildGuard::spawn(cmd, "forger");
    assert!(
        wait_until(Duration::from_secs(120), || forger
            .stderr_so_far()
            .contains("forging")),
        "the forger never attached: {}",
        forger.stderr_so_far()
    );
    let agents: Vec<ChildGuard> = (1..=4)
        .map(|i| ChildGuard::spawn(agent(swarm, i), &format!("agent {i}")))
        .collect();
    let out = world.wait(LONG_RUN);
    finish(agents);
    let s = summary(&out);
    let forged = String::from_utf8_lossy(&forger.wait(Duration::from_secs(30)).stdout)
        .trim()
        .parse()
        .unwrap_or(0);
    (s, forged, String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn issue_20_a_forger_flooding_while_both_cores_are_busy_cannot_stop_a_run() {
    // Poses in robot 2's name for the very step it sends next, each with a `done`, published
    // without pause, while two busy loops hold both cores: the honest pose must still reach the
    // world and every peer, and the run must be the in-process one.
    let busy: Vec<ChildGuard> = (0..2)
        .map(|i| {
            let mut cmd = Command::new("sh");
            cmd.args(["-c", "while :; do :; done"]);
            ChildGuard::spawn(cmd, &format!("busy loop {i}"))
        })
        .collect();
    for topology in ["relay", "mesh"] {
        let swarm = unique_swarm("flood");
        let args = ["--preset", "flock-2d", "--steps", "300", "--seed", "3"];
        let mut all = vec!["--topology", topology];
        all.extend_from_slice(&args);
        let (s, forged, _) = forged_run(&swarm, &["600", "--flood"], &all);
        // A reader holds 4 poses of a publisher: twice that for each of the 300 steps keeps
        // every queue full. How far beyond it the forger gets is the machine's business: 9,278
        // in a CI run with two more `yes` loops beside the two busy loops here.
        assert!(
            forged > 300 * 2 * 4,
            "{topology}: the forger sent only {forged} poses"
        );
        assert!(events_of(&s, "quarantined").is_empty(), "{topology}: {s}");
        assert!(events_of(&s, "hung").is_empty(), "{topology}: {s}");
        assert!(s["ignored_poses"].as_u64().unwrap() > 0, "{topology}: {s}");
        assert_eq!(
            s["trajectory_digest"],
            in_process_digest(&args).as_str(),
            "{topology}"
        );
        assert_swarm_clean(&swarm);
    }
    drop(busy);
}

#[test]
fn issue_11_poses_and_dones_forged_in_other_robots_names_are_ignored_and_counted() {
    // The mesh run adds random noise on the pose and control services: the wire fuzz of the
    // world and of every agent, a few thousand messages of every shape.
    for (topology, noise) in [("relay", None), ("mesh", Some("11"))] {
        let swarm = unique_swarm("forged");
        let mut forging = vec!["4"];
        if let Some(seed) = noise {
            forging.extend(["--noise", seed]);
        }
        let args = ["--preset", "flock-2d", "--steps", "400", "--seed", "8"];
        let mut all = vec!["--rate", "200", "--topology", topology];
        all.extend_from_slice(&args);
        let (s, forged, said) = forged_run(&swarm, &forging, &all);
        assert!(
            forged > 20,
            "{topology}: the forger sent only {forged} poses"
        );
        // Refused requests are shown a few times, then counted: the log stays short.
        let shown = said.matches("a monitor asked for").count();
        assert!(shown <= 5, "{topology}: {shown} refusals shown");
        if noise.is_some() {
            assert!(
                said.contains("control requests in all"),
                "{topology}: {said}"
            );
        }
        // Not one forged NaN, peer fault or early `done` reached the lockstep or a peer: nobody
        // quarantined, the honest robot 2 kept its place, and the trajectory is the in-process one.
        let not_joins: Vec<&serde_json::Value> = s["events"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|e| e["kind"] != "joined")
            .collect();
        assert!(not_joins.is_empty(), "{topology}: {not_joins:?}");
        assert!(
            s["ignored_poses"].as_u64().unwrap() > 0,
            "{topology}: {}",
            s["ignored_poses"]
        );
        assert_eq!(
            s["trajectory_digest"],
            in_process_digest(&args).as_str(),
            "{topology}"
        );
        assert_swarm_clean(&swarm);
    }
}

#[test]
fn issue_21_a_run_whose_robots_are_all_gone_ends_after_the_join_timeout_with_its_summary() {
    let swarm = unique_swarm("empty");
    let w = ChildGuard::spawn(
        processes_world(
            &swarm,
            &[
                "--robots",
                "2",
                "--steps",
                "1000000",
                "--rate",
                "200",
                "--join-timeout",
                "3",
                "--json",
            ],
        ),
        "world",
    );
    let mut w = w;
    let agents: Vec<ChildGuard> = (1..=2)
        .map(|i| ChildGuard::spawn(agent(&swarm, i), &format!("agent {i}")))
        .collect();
    wait_for_tick(&swarm, 20, &mut w);
    for a in &agents {
        a.signal("KILL");
    }
    let out = w.wait(LONG_RUN);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("none came back within the join timeout of 3 s"),
        "{err}"
    );
    let s: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(events_of(&s, "evicted").len(), 2, "{s}");
    assert!(
        s["ended_early"]
            .as_str()
            .unwrap()
            .contains("every robot was gone"),
        "{s}"
    );
    finish(agents);
    assert_swarm_clean(&swarm);
}

#[test]
fn issue_21_a_join_that_times_out_names_exactly_the_robots_that_did_not_join() {
    let swarm = unique_swarm("missing");
    let w = ChildGuard::spawn(
        processes_world(
            &swarm,
            &["--robots", "3", "--steps", "100", "--join-timeout", "3"],
        ),
        "world",
    );
    let agents: Vec<ChildGuard> = [1, 3]
        .into_iter()
        .map(|i| ChildGuard::spawn(agent(&swarm, i), &format!("agent {i}")))
        .collect();
    let out = w.wait(LONG_RUN);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("only 2 of 3 agents joined") && err.contains("(missing: 2)"),
        "{err}"
    );
    finish(agents);
    let _ = world(&["clean", "--swarm", &swarm]).output();
    assert_swarm_clean(&swarm);
}

#[test]
fn restarts_that_outpace_the_worlds_clean_up_still_find_room() {
    // Agents killed before their admission are never seen to die, so the world never removes
    // their ports, which keep their slots: a pose service has room for a few such only.
    let swarm = unique_swarm("room");
    let mut w = ChildGuard::spawn(
        processes_world(
            &swarm,
            &["--robots", "4", "--steps", "150", "--rate", "10", "--json"],
        ),
        "world",
    );
    let mut agents: Vec<ChildGuard> = (1..=4)
        .map(|i| ChildGuard::spawn(agent(&swarm, i), &format!("agent {i}")))
        .collect();
    wait_for_tick(&swarm, 5, &mut w);
    agents[1].signal("KILL");
    for generation in 0..12 {
        let mut cmd = agent(&swarm, 2);
        cmd.env("SWARM_TRACE_JOIN", "1");
        let mut a = ChildGuard::spawn(cmd, &format!("agent 2, generation {generation}"));
        // The join trace is printed once every port is open; an agent that found no room exits.
        let mut err = String::new();
        let ended = wait_until(Duration::from_secs(30), || {
            err = a.stderr_so_far();
            err.contains("join trace") || !a.is_running()
        });
        assert!(
            ended && err.contains("join trace"),
            "generation {generation}: {err}"
        );
        if generation < 11 {
            a.signal("KILL");
            drop(a);
        } else {
            agents[1] = a;
        }
    }
    let s = summary(&w.wait(LONG_RUN));
    assert_eq!(s["steps"], 150);
    assert!(
        events_of(&s, "rejoined").iter().any(|e| e["id"] == 2),
        "{}",
        s["events"]
    );
    finish(agents);
    assert_swarm_clean(&swarm);
}

/// The configuration of the resume tests: 8 robots that sense each other imperfectly (a range,
/// noise, a delay and losses), of all three laws, one with a gain of its own, written to `dir`.
fn resumable_config(dir: &std::path::Path) -> std::path::PathBuf {
    let printed = world(&[
        "run",
        "--preset",
        "flock-2d",
        "--robots",
        "8",
        "--steps",
        "500",
        "--seed",
        "5",
        "--print-config",
    ])
    .output()
    .unwrap();
    let mut toml = String::from_utf8(printed.stdout).unwrap();
    // Robot 3 with a gain and a law of its own, robot 6 with the additive law: every law.
    let sixth = toml.match_indices("[[robots]]").nth(5).unwrap().0 + "[[robots]]\n".len();
    toml.insert_str(sixth, "controller = \"additive\"\n");
    let third = toml.match_indices("[[robots]]").nth(2).unwrap().0 + "[[robots]]\n".len();
    toml.insert_str(third, "k1 = 3.0\ncontroller = \"linear\"\n");
    toml.push_str("\n[sensing]\nrange_m = 60.0\nnoise_sd_m = 0.2\ndelay_steps = 3\nloss = 0.1\n");
    let path = dir.join("resumable.toml");
    std::fs::write(&path, toml).unwrap();
    path
}

/// Ticks to kill the world at, drawn from `seed` (an LCG: the same ticks on every machine),
/// each past the first checkpoint and before the run's end.
fn kill_ticks(seed: u64, count: usize) -> Vec<u64> {
    let mut x = seed;
    (0..count)
        .map(|_| {
            x = x
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            60 + (x >> 33) % 380
        })
        .collect()
}

#[test]
fn issue_22_a_world_killed_at_random_ticks_resumes_to_the_uninterrupted_digest() {
    let dir = tempfile::tempdir().unwrap();
    let config = resumable_config(dir.path());
    let config = config.to_str().unwrap();
    let uninterrupted = in_process_digest(&["--config", config]);
    let topologies = ["mesh", "relay", "mesh", "relay"];
    for (topology, tick) in topologies.into_iter().zip(kill_ticks(22, 4)) {
        let swarm = unique_swarm(&format!("resume-{topology}"));
        let rec = dir.path().join(format!("{topology}-{tick}.rec"));
        let rest = dir.path().join(format!("{topology}-{tick}-rest.rec"));
        let common = ["--topology", topology, "--json"];
        let mut first = common.to_vec();
        let rec_arg = rec.to_str().unwrap();
        first.extend_from_slice(&["--config", config, "--record", rec_arg]);
        first.extend_from_slice(&["--checkpoint-every", "50"]);
        first.extend_from_slice(&["--rate", "250"]);
        let mut w = ChildGuard::spawn(processes_world(&swarm, &first), "world");
        // The agents outlive their world: they wait for one that resumes their run.
        let agents: Vec<ChildGuard> = (1..=8)
            .map(|i| {
                let mut cmd = agent(&swarm, i);
                cmd.env("SWARM_AGENT_WAIT_S", "60");
                ChildGuard::spawn(cmd, &format!("agent {i}"))
            })
            .collect();
        wait_for_tick(&swarm, tick, &mut w);
        w.signal("KILL");
        drop(w);
        let mut then = vec!["--resume", rec_arg, "--record", rest.to_str().unwrap()];
        then.extend_from_slice(&common);
        let out = ChildGuard::spawn(processes_world(&swarm, &then), "resumed world").wait(LONG_RUN);
        let s = summary(&out);
        assert_eq!(s["steps"], 500, "{topology}, killed after tick {tick}");
        assert_eq!(
            s["trajectory_digest"],
            uninterrupted.as_str(),
            "{topology}, killed after tick {tick}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let joined = events_of(&s, "joined");
        let resumed: Vec<_> = joined
            .iter()
            .filter(|e| {
                e["detail"]
                    .as_str()
                    .unwrap()
                    .contains("resumed from the checkpoint")
            })
            .collect();
        assert_eq!(resumed.len(), 8, "{topology}: {joined:?}");
        let at = resumed[0]["tick"].as_u64().unwrap();
        // The world may have run on past `tick` (its status is 100 ms old at most) before the
        // kill landed: the checkpoint is one of its, past the first.
        assert!(
            at % 50 == 0 && at >= 50,
            "{topology}: resumed at {at}, killed after {tick}"
        );
        let read = swarm_world::recorder::read(&rest).unwrap();
        assert_eq!(read.parent(), Some((rec_arg, at)), "{topology}");
        finish(agents);
        assert_swarm_clean(&swarm);
    }
}

#[test]
fn issue_22_a_run_whose_agents_died_with_their_world_goes_on_with_new_agents() {
    let dir = tempfile::tempdir().unwrap();
    let config = resumable_config(dir.path());
    let config = config.to_str().unwrap();
    let rec = dir.path().join("run.rec");
    let rec_arg = rec.to_str().unwrap();
    let swarm = unique_swarm("resume-anew");
    let tick = kill_ticks(7, 1)[0];
    let mut w = spawned_world(
        &swarm,
        &[
            "--config",
            config,
            "--record",
            rec_arg,
            "--checkpoint-every",
            "50",
            "--rate",
            "250",
        ],
    );
    wait_for_tick(&swarm, tick, &mut w);
    // Everything of the swarm dies at once, agents with their world: only the record is left.
    for pid in swarm_tests::processes_of(&swarm) {
        let _ = Command::new("kill")
            .args(["-KILL", &pid.to_string()])
            .status();
    }
    drop(w);
    assert!(
        wait_until(Duration::from_secs(10), || swarm_tests::processes_of(
            &swarm
        )
        .is_empty()),
        "the swarm's processes outlived SIGKILL"
    );
    let s = summary(&spawned_world(&swarm, &["--resume", rec_arg]).wait(LONG_RUN));
    assert_eq!(s["steps"], 500, "killed after tick {tick}");
    assert_eq!(
        s["trajectory_digest"],
        in_process_digest(&["--config", config]).as_str(),
        "killed after tick {tick}"
    );
    assert_swarm_clean(&swarm);
}

#[test]
fn issue_22_the_soak_survives_world_kills_one_after_another_and_keeps_the_digest() {
    // Each kill resumes from the record the previous resume wrote: a resumed run's own
    // checkpoints resume too. The soak's own verdict also counts every file of the machine's
    // swarms, which the tests running beside it change; its lines are checked instead.
    let out = Command::new(swarm_tests::bin("chaos"))
        .args([
            "--robots", "4", "--ticks", "900", "--rate", "300", "--every", "0",
        ])
        .args(["--world-kills", "3", "--seed", "4"])
        .output()
        .unwrap();
    // What the soak said on stderr (the world's log, with its agents', when the run did not
    // finish) goes with its report into a failure's message.
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("world kills survived: 3 of 3"), "{text}");
    assert!(text.contains("ticks lost: 0"), "{text}");
    assert!(text.contains("resources of the swarm left: 0"), "{text}");
    let digests: Vec<&str> = text
        .lines()
        .find(|l| l.starts_with("digest: "))
        .unwrap_or_else(|| panic!("no digest line: {text}"))
        .split('"')
        .skip(1)
        .step_by(2)
        .collect();
    assert_eq!(digests.len(), 2, "{text}");
    assert_eq!(digests[0], digests[1], "{text}");
}
