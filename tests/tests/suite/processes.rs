//! One OS process per robot: the lockstep over iceoryx2 against the in-process reference, the
//! two ways of starting agents, misuse, pacing, experiments, domains and the launch script
//! (faults are in `faults.rs`, the monitor and records in `monitor.rs`). Every test uses its own
//! swarm name, reaps every process it starts and checks the swarm left nothing behind.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::process::Command;
use std::time::Duration;

use swarm_tests::{
    ChildGuard, LONG_RUN, agent, assert_swarm_clean, cpu_time, in_process_digest, processes_of,
    processes_world, spawned_run, spawned_world, summary, unique_swarm, wait_until, world,
};

fn assert_same_as_in_process(tag: &str, args: &[&str], topology: &str) {
    let swarm = unique_swarm(tag);
    let mut with_topology = args.to_vec();
    with_topology.extend_from_slice(&["--topology", topology]);
    let multi = spawned_run(&swarm, &with_topology);
    assert_eq!(multi["backend"], "processes");
    let single = in_process_digest(args);
    assert_eq!(
        multi["trajectory_digest"],
        single.as_str(),
        "{args:?} over {topology}"
    );
    assert_swarm_clean(&swarm);
}

#[test]
fn four_robots_as_processes_give_the_in_process_trajectory() {
    let swarm = unique_swarm("four");
    let args = ["--preset", "flock-2d", "--seed", "3"];
    let multi = spawned_run(&swarm, &args);
    assert_eq!(multi["steps"], 6000);
    let out = world(&["run", "--preset", "flock-2d", "--seed", "3", "--json"])
        .output()
        .unwrap();
    let single = summary(&out);
    assert_eq!(multi["trajectory_digest"], single["trajectory_digest"]);
    // Not just the poses: every metric the world derives from the agents' samples.
    assert_eq!(multi["per_robot"], single["per_robot"]);
    assert_swarm_clean(&swarm);
}

#[test]
fn sixteen_robots_as_processes_give_the_in_process_trajectory_in_mesh_and_relay() {
    let args = [
        "--preset", "flock-2c", "--robots", "16", "--steps", "400", "--seed", "5",
    ];
    assert_same_as_in_process("mesh16", &args, "mesh");
    assert_same_as_in_process("relay16", &args, "relay");
}

#[test]
fn sixty_four_robots_as_processes_give_the_in_process_trajectory() {
    let args = [
        "--preset", "flock-2d", "--robots", "64", "--steps", "150", "--seed", "2",
    ];
    assert_same_as_in_process("relay64", &args, "relay");
}

#[test]
fn the_pair_model_as_processes_gives_the_in_process_trajectory() {
    assert_same_as_in_process("pair", &["--preset", "pair-1c", "--steps", "3000"], "mesh");
}

#[test]
fn agents_started_by_a_script_and_before_the_world_join_it() {
    let swarm = unique_swarm("script");
    // Agents first: they wait for the world instead of failing.
    let agents: Vec<ChildGuard> = (1..=4)
        .map(|i| ChildGuard::spawn(agent(&swarm, i), "agent"))
        .collect();
    let w = ChildGuard::spawn(
        processes_world(
            &swarm,
            &["--steps", "500", "--json", "--tick-deadline-ms", "10000"],
        ),
        "world",
    );
    let multi = summary(&w.wait(LONG_RUN));
    assert_eq!(
        multi["trajectory_digest"],
        in_process_digest(&["--steps", "500"]).as_str()
    );
    for a in agents {
        let out = a.wait(Duration::from_secs(5));
        assert!(
            out.status.success(),
            "agent: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    assert_swarm_clean(&swarm);
}

#[test]
fn an_agent_without_a_world_says_so_and_gives_up() {
    let swarm = unique_swarm("noworld");
    let mut cmd = agent(&swarm, 1);
    cmd.env("SWARM_AGENT_WAIT_S", "1.0");
    let out = ChildGuard::spawn(cmd, "agent").wait(Duration::from_secs(10));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("waiting for a world on swarm"), "{err}");
    assert!(err.contains("no world announced a run"), "{err}");
    assert_swarm_clean(&swarm);
}

/// A world waiting for `robots` script-started agents.
fn waiting_world(swarm: &str, robots: &str) -> ChildGuard {
    ChildGuard::spawn(
        processes_world(
            swarm,
            &[
                "--robots",
                robots,
                "--steps",
                "200",
                "--json",
                "--join-timeout",
                "60",
                "--tick-deadline-ms",
                "10000",
            ],
        ),
        "world",
    )
}

#[test]
fn an_agent_whose_id_the_run_does_not_have_is_refused() {
    let swarm = unique_swarm("badid");
    let w = waiting_world(&swarm, "2");
    let out = ChildGuard::spawn(agent(&swarm, 9), "agent 9").wait(swarm_tests::NO_PROGRESS);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("robot id 9 is not in swarm") && err.contains("1..2"),
        "{err}"
    );
    // The world is unharmed: the right agents still complete the run.
    let a: Vec<ChildGuard> = (1..=2)
        .map(|i| ChildGuard::spawn(agent(&swarm, i), "agent"))
        .collect();
    assert_eq!(summary(&w.wait(LONG_RUN))["steps"], 200);
    drop(a);
    assert_swarm_clean(&swarm);
}

#[test]
fn a_second_agent_with_a_taken_id_is_refused() {
    let swarm = unique_swarm("dupid");
    let w = waiting_world(&swarm, "2");
    let mut first = ChildGuard::spawn(agent(&swarm, 1), "agent 1");
    // The first agent 1 is in once the swarm holds its node.
    let mut seen = String::new();
    // Paced by the machine: a loaded one took more than 15 s to start an agent.
    let in_swarm = wait_until(
        swarm_tests::NO_PROGRESS,
        || match swarm_ipc::clean::inspect(&swarm_tests::swarm_name(&swarm), false) {
            Ok(l) => {
                seen = format!("{:?}", l.alive_nodes);
                l.alive_nodes.iter().any(|n| n.contains("/agent/1 "))
            }
            Err(e) => {
                seen = e.to_string();
                false
            }
        },
    );
    assert!(
        in_swarm,
        "agent 1 never held its node (last seen: {seen}); agent 1 said: {}",
        first.stderr_so_far()
    );
    let out = ChildGuard::spawn(agent(&swarm, 1), "second agent 1").wait(swarm_tests::NO_PROGRESS);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("robot id 1 of swarm") && err.contains("already taken"),
        "{err}"
    );
    assert!(first.is_running(), "the first agent 1 must be unaffected");
    let second = ChildGuard::spawn(agent(&swarm, 2), "agent 2");
    assert_eq!(summary(&w.wait(LONG_RUN))["steps"], 200);
    drop((first, second));
    assert_swarm_clean(&swarm);
}

#[test]
fn a_second_world_on_a_swarm_name_in_use_is_refused() {
    let swarm = unique_swarm("twoworlds");
    let w = waiting_world(&swarm, "2");
    assert!(wait_until(swarm_tests::NO_PROGRESS, || {
        swarm_ipc::clean::inspect(&swarm_tests::swarm_name(&swarm), false)
            .is_ok_and(|l| l.services.iter().any(|s| s.ends_with("/config")))
    }));
    let out = ChildGuard::spawn(processes_world(&swarm, &["--steps", "10"]), "second world")
        .wait(swarm_tests::NO_PROGRESS);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("already in use") || err.contains("still in use"),
        "{err}"
    );
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    let a: Vec<ChildGuard> = (1..=2)
        .map(|i| ChildGuard::spawn(agent(&swarm, i), "agent"))
        .collect();
    assert_eq!(
        summary(&w.wait(LONG_RUN))["steps"],
        200,
        "the first world must be unaffected"
    );
    drop(a);
    assert_swarm_clean(&swarm);
}

#[test]
fn two_swarms_run_side_by_side_without_interfering() {
    let (a, b) = (unique_swarm("sideA"), unique_swarm("sideB"));
    let start = |swarm: &str, preset: &str| {
        ChildGuard::spawn(
            processes_world(
                swarm,
                &[
                    "--spawn-agents",
                    "--preset",
                    preset,
                    "--steps",
                    "1500",
                    "--json",
                    "--tick-deadline-ms",
                    "10000",
                ],
            ),
            "world",
        )
    };
    let (wa, wb) = (start(&a, "flock-2a"), start(&b, "flock-2d"));
    let (sa, sb) = (summary(&wa.wait(LONG_RUN)), summary(&wb.wait(LONG_RUN)));
    assert_eq!(
        sa["trajectory_digest"],
        in_process_digest(&["--preset", "flock-2a", "--steps", "1500"]).as_str()
    );
    assert_eq!(
        sb["trajectory_digest"],
        in_process_digest(&["--preset", "flock-2d", "--steps", "1500"]).as_str()
    );
    assert_swarm_clean(&a);
    assert_swarm_clean(&b);
}

#[test]
fn the_world_wakes_about_once_a_tick_not_once_per_robot() {
    // Only a tick's last answer wakes the world (the doorbell): with 32 robots it sleeps about
    // once a tick, plus once per 2 ms liveness look while a tick lasts longer. When every
    // `done` woke it, it slept up to once per robot per tick.
    let swarm = unique_swarm("wakeups");
    let s = spawned_run(&swarm, &["--robots", "32", "--steps", "300"]);
    let r = &s["resources"];
    let wakeups = r["world_wakeups_per_tick"].as_f64().unwrap();
    let tick_ms = 1e3 / s["steps_per_second"].as_f64().unwrap();
    let bound = 2.0 + 1.5 * tick_ms / 2.0;
    assert!(
        wakeups > 0.0 && wakeups <= bound.min(16.0),
        "the world slept {wakeups:.1} times a tick (ticks of {tick_ms:.2} ms; at most {bound:.1})"
    );
    assert_eq!(
        s["trajectory_digest"],
        in_process_digest(&["--robots", "32", "--steps", "300"]).as_str()
    );
    assert_swarm_clean(&swarm);
}

#[test]
fn a_slowly_paced_swarm_uses_almost_no_cpu() {
    let swarm = unique_swarm("paced");
    let w = ChildGuard::spawn(
        processes_world(
            &swarm,
            &["--spawn-agents", "--rate", "1", "--live", "--json"],
        ),
        "world",
    );
    assert!(
        wait_until(Duration::from_secs(30), || processes_of(&swarm).len() == 5),
        "world and 4 agents"
    );
    let pids = processes_of(&swarm);
    let total = || -> Duration { pids.iter().map(|&p| cpu_time(p)).sum() };
    // Start-up (joining, forming connections) costs CPU; measure once it has settled.
    let mut last = total();
    let settled = wait_until(Duration::from_secs(30), || {
        std::thread::sleep(Duration::from_millis(300));
        let now = total();
        let quiet = now.saturating_sub(last) < Duration::from_millis(20);
        last = now;
        quiet
    });
    assert!(settled, "the swarm never settled");
    let before = total();
    // A measurement window, not a wait for something to happen.
    std::thread::sleep(Duration::from_secs(3));
    let after = total();
    let used = after.saturating_sub(before);
    // Busy-waiting would burn 3 s per process; blocking waits with 200 ms liveness checks
    // use a few milliseconds.
    assert!(
        used < Duration::from_millis(200),
        "5 processes used {used:?} of CPU in 3 s at 1 tick/s"
    );
    w.signal("INT");
    let out = w.wait(Duration::from_secs(10));
    let s = summary(&out);
    assert!(s["steps"].as_u64().unwrap() >= 2, "{s}");
    assert!(wait_until(Duration::from_secs(5), || processes_of(&swarm).is_empty()));
    assert_swarm_clean(&swarm);
}

#[test]
fn the_processes_backend_refuses_what_it_cannot_run() {
    for (args, needle) in [
        (vec!["--rng", "dissertation"], "--rng per-robot"),
        (vec!["--preset", "apf-attract"], "in-process only"),
        (vec!["--swarm", "bad/name"], "not allowed"),
    ] {
        let mut all = vec![
            "run",
            "--backend",
            "processes",
            "--spawn-agents",
            "--steps",
            "10",
        ];
        all.extend_from_slice(&args);
        let out = world(&all).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    }
}

#[test]
fn ctrl_c_on_the_launch_script_stops_everything_and_leaves_nothing() {
    let swarm = unique_swarm("script-ctrlc");
    let args = [
        "--debug",
        "--no-monitor",
        "--swarm",
        &swarm,
        "--",
        "--rate",
        "100",
    ];
    let script = swarm_tests::launch_script(&args, &[]);
    swarm_tests::wait_for_script_start(&script, &swarm, 5);
    swarm_tests::ctrl_c(script, &swarm, Duration::from_secs(5));
    assert_swarm_clean(&swarm);
}

#[test]
fn issue_22_the_launch_script_resumes_a_run_it_was_stopped_in() {
    let swarm = unique_swarm("script-resume");
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("run.rec");
    let rec = rec.to_str().unwrap();
    let length = ["--steps", "400"];
    let mut args = vec!["--debug", "--no-monitor", "--swarm", &swarm, "--"];
    args.extend_from_slice(&length);
    args.extend_from_slice(&["--rate", "100", "--record", rec, "--checkpoint-every", "50"]);
    let mut script = swarm_tests::launch_script(&args, &[]);
    swarm_tests::wait_for_script_start(&script, &swarm, 5);
    swarm_tests::wait_for_tick(&swarm, 120, &mut script);
    swarm_tests::ctrl_c(script, &swarm, Duration::from_secs(5));
    let resume = [
        "--debug",
        "--no-monitor",
        "--swarm",
        &swarm,
        "--resume",
        rec,
        "--",
        "--json",
    ];
    let out = swarm_tests::launch_script(&resume, &[]).wait(LONG_RUN);
    let s = summary(&out);
    assert_eq!(s["steps"], 400);
    let mut whole = vec!["--preset", "demo", "--robots", "4"];
    whole.extend_from_slice(&length);
    assert_eq!(s["trajectory_digest"], in_process_digest(&whole).as_str());
    assert_swarm_clean(&swarm);
}

/// A wrapper in `dir` that notes how it was started (a line of arguments in the log it
/// returns), then is the agent: what a user's own robot, or the agent under a profiler, looks
/// like to the world.
fn wrapped_agent(dir: &std::path::Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let exe = dir.join("my-robot");
    let log = dir.join("started");
    std::fs::write(
        &exe,
        format!(
            "#!/bin/sh\necho \"$*\" >> '{}'\nexec '{}' \"$@\"\n",
            log.display(),
            swarm_tests::bin("swarm-agent").display()
        ),
    )
    .unwrap();
    let mode = std::os::unix::fs::PermissionsExt::from_mode(0o755);
    std::fs::set_permissions(&exe, mode).unwrap();
    (exe, log)
}

#[test]
fn issue_27_the_launch_script_runs_a_configuration_with_a_robot_of_its_own() {
    // A configuration of three robots, the second with a program of its own (a wrapper that
    // notes how it was started, then is the agent): the script lets the world start each.
    let dir = tempfile::tempdir().unwrap();
    let (exe, log) = wrapped_agent(dir.path());
    let args = ["--preset", "flock-2d", "--robots", "3", "--steps", "200"];
    let printed = world(&[&["run"][..], &args, &["--print-config"]].concat())
        .output()
        .unwrap();
    let mut toml = String::from_utf8(printed.stdout).unwrap();
    let second = toml.match_indices("[[robots]]").nth(1).unwrap().0 + "[[robots]]\n".len();
    toml.insert_str(second, &format!("agent = \"{}\"\n", exe.display()));
    let config = dir.path().join("mine.toml");
    std::fs::write(&config, toml).unwrap();
    let swarm = unique_swarm("script-config");
    let config = config.to_str().unwrap();
    let run = [
        "--debug",
        "--no-monitor",
        "--swarm",
        &swarm,
        "--",
        "--config",
        config,
        "--json",
    ];
    let s = summary(&swarm_tests::launch_script(&run, &[]).wait(LONG_RUN));
    assert_eq!(s["robots"], 3);
    assert_eq!(s["trajectory_digest"], in_process_digest(&args).as_str());
    let started = std::fs::read_to_string(&log).unwrap();
    assert_eq!(started.trim_end(), format!("--swarm {swarm} --id 2"));
    assert_swarm_clean(&swarm);
    // A preset beside a configuration is one of the two too many.
    let both = [
        "--debug", "--preset", "demo", "--swarm", &swarm, "--", "--config", config,
    ];
    let out = swarm_tests::launch_script(&both, &[]).wait(Duration::from_secs(300));
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("names its own preset"));
}

#[test]
fn issue_12_the_launch_script_shows_the_worlds_own_error_for_bad_arguments_and_exits_2() {
    let swarm = unique_swarm("script-bad");
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    for args in [
        vec!["--preset", "nope"],
        vec!["--", "--rate", "-5"],
        vec!["--", "--no-such-flag"],
    ] {
        let all = [&["--debug", "--swarm", &swarm][..], &args].concat();
        let out = swarm_tests::launch_script(&all, &[]).wait(Duration::from_secs(300));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        let last = err.trim_end().lines().last().unwrap_or("");
        assert!(last.starts_with("swarm-world: "), "{args:?}: {err}");
        assert!(processes_of(&swarm).is_empty());
    }
    let help = Command::new("bash")
        .arg(root.join("scripts/run-swarm.sh"))
        .arg("--help")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&help.stdout);
    assert!(text.contains("-n N"), "{text}");
    assert!(!text.contains("set -euo"), "{text}");
    assert_swarm_clean(&swarm);
}

#[test]
fn issue_9_an_experiment_on_processes_prints_the_in_process_table_to_the_digit() {
    let args = [
        "experiment",
        "table-4-1",
        "--runs",
        "1",
        "--seed0",
        "2",
        "--json",
    ];
    let child = ChildGuard::spawn(
        world(&[&args[..], &["--backend", "processes"]].concat()),
        "experiment on processes",
    );
    let pid = child.pid();
    let multi = summary(&child.wait(LONG_RUN));
    let single = summary(&world(&args).output().unwrap());
    assert_eq!(multi["backend"], "processes");
    assert_eq!(single["backend"], "in-process");
    assert_eq!(multi["columns"].as_array().map(Vec::len), Some(4));
    assert_eq!(multi["columns"], single["columns"]);
    for run in 0..4 {
        assert_swarm_clean(&format!("experiment-{pid}-{run}"));
    }
}

#[test]
fn issue_9_a_backend_that_cannot_run_an_experiment_refuses_in_one_line() {
    let out = world(&[
        "experiment",
        "table-4-1",
        "--runs",
        "1",
        "--backend",
        "processes",
        "--rng",
        "dissertation",
    ])
    .output()
    .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("per-robot"), "{err}");
    assert!(
        out.stdout.is_empty(),
        "a refused experiment printed a table"
    );
}

#[test]
fn issue_13_two_domains_on_one_machine_never_see_each_other() {
    let swarm = unique_swarm("domains");
    let (a, b) = (
        format!("a{}", std::process::id()),
        format!("b{}", std::process::id()),
    );
    let run = |domain: &str| {
        spawned_world(
            &swarm,
            &[
                "--domain", domain, "--preset", "flock-2d", "--steps", "300", "--seed", "6",
            ],
        )
    };
    // The same swarm name at the same time: in one domain the second world would be refused.
    let (wa, wb) = (run(&a), run(&b));
    let (sa, sb) = (summary(&wa.wait(LONG_RUN)), summary(&wb.wait(LONG_RUN)));
    let single = in_process_digest(&["--preset", "flock-2d", "--steps", "300", "--seed", "6"]);
    assert_eq!(sa["trajectory_digest"], single.as_str());
    assert_eq!(sb["trajectory_digest"], single.as_str());
    for d in [&a, &b] {
        let out = world(&["clean", "--swarm", &swarm, "--domain", d])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let bad = world(&["clean", "--swarm", &swarm, "--domain", "no/slash"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&bad.stderr)
            .trim_end()
            .lines()
            .count(),
        1
    );
    assert_swarm_clean(&swarm);
    // Each domain leaves iceoryx2's per-prefix management segment, which outlives its
    // swarms; nothing of these test domains runs any more, so it goes too.
    for entry in std::fs::read_dir("/dev/shm").unwrap().flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if [&a, &b]
            .iter()
            .any(|d| name.starts_with(&format!("iox2-{d}_")))
        {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

#[test]
fn issue_22_a_world_killed_outright_leaves_nothing_once_its_agents_have_gone() {
    let swarm = unique_swarm("world-killed");
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("run.rec");
    // A run with checkpoints, whose agents wait 2 s (the join timeout) for a world to resume it.
    let mut w = spawned_world(
        &swarm,
        &[
            "--robots",
            "4",
            "--live",
            "--rate",
            "50",
            "--record",
            rec.to_str().unwrap(),
            "--checkpoint-every",
            "10",
            "--join-timeout",
            "2",
        ],
    );
    swarm_tests::wait_for_tick(&swarm, 5, &mut w);
    w.signal("KILL");
    drop(w);
    // The agents see their world gone, wait for a world that resumes their run, give up and
    // leave; the last one out removes what the world left.
    assert!(
        wait_until(Duration::from_secs(30), || processes_of(&swarm).is_empty()),
        "the agents outlived their world by more than their wait"
    );
    assert_swarm_clean(&swarm);
}

#[test]
fn a_test_that_fails_leaves_nothing_of_its_swarm() {
    let swarm = unique_swarm("fails");
    let failed = std::panic::catch_unwind(|| {
        let mut w = ChildGuard::spawn(
            processes_world(&swarm, &["--robots", "2", "--live"]),
            "world",
        );
        let _agents: Vec<ChildGuard> = (1..=2)
            .map(|i| ChildGuard::spawn(agent(&swarm, i), &format!("agent {i}")))
            .collect();
        swarm_tests::wait_for_tick(&swarm, 20, &mut w);
        panic!("a failing test, on purpose");
    });
    assert!(failed.is_err());
    // Unwinding, the guards killed every process outright (so none could clean up after
    // itself) and removed what they left.
    assert_swarm_clean(&swarm);
}

/// The configuration of a run with `args`, robot 3's entry naming `exe` as its program.
fn with_robot_3_running(args: &[&str], exe: &str) -> String {
    let printed = world(&[&["run"][..], args, &["--print-config"]].concat())
        .output()
        .unwrap();
    let mut toml = String::from_utf8(printed.stdout).unwrap();
    let third = toml.match_indices("[[robots]]").nth(2).unwrap().0 + "[[robots]]\n".len();
    toml.insert_str(third, &format!("agent = \"{exe}\"\n"));
    toml
}

/// What `cmd` said when it refused to start: exit 2 and one line on stderr, asserted.
fn refused(mut cmd: Command) -> String {
    let out = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    err
}

#[test]
fn issue_27_the_world_starts_the_agent_it_is_given() {
    // A wrapper that notes how it was started, then is the agent: what a user's own robot, or
    // the agent under a profiler, looks like to the world.
    let dir = tempfile::tempdir().unwrap();
    let (exe, log) = wrapped_agent(dir.path());
    let swarm = unique_swarm("own-agent");
    let args = ["--robots", "4", "--steps", "300"];
    let exe_arg = exe.to_str().unwrap();
    let multi = spawned_run(&swarm, &[&args[..], &["--agent-exe", exe_arg]].concat());
    assert_eq!(
        multi["trajectory_digest"],
        in_process_digest(&args).as_str()
    );
    let started = std::fs::read_to_string(&log).unwrap();
    for i in 1..=4 {
        assert!(
            started
                .lines()
                .any(|l| l == format!("--swarm {swarm} --id {i}")),
            "{started}"
        );
    }
    assert_swarm_clean(&swarm);
    // What cannot be started is refused in one line, before anything starts.
    let plain = dir.path().join("plain");
    std::fs::write(&plain, "not a program").unwrap();
    for (bad, needle) in [
        ("/nonexistent/robot", "No such file"),
        (dir.path().to_str().unwrap(), "not a file"),
        (plain.to_str().unwrap(), "not executable"),
    ] {
        let err = refused(processes_world(
            &swarm,
            &["--spawn-agents", "--agent-exe", bad],
        ));
        assert!(err.contains(needle), "{bad}: {err}");
    }
    let out = world(&["run", "--agent-exe", exe_arg]).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "without --spawn-agents");
    // One swarm of built-in and custom robots: robot 3's entry names its own program.
    std::fs::remove_file(&log).unwrap();
    let mut toml = with_robot_3_running(&args, exe_arg);
    let mixed = dir.path().join("mixed.toml");
    std::fs::write(&mixed, &toml).unwrap();
    let mixed_arg = mixed.to_str().unwrap();
    let swarm = unique_swarm("mixed-agents");
    let multi = spawned_run(&swarm, &["--config", mixed_arg]);
    assert_eq!(
        multi["trajectory_digest"],
        in_process_digest(&args).as_str()
    );
    let started = std::fs::read_to_string(&log).unwrap();
    assert_eq!(started.trim_end(), format!("--swarm {swarm} --id 3"));
    assert_swarm_clean(&swarm);
    toml = toml.replace(exe_arg, "/nonexistent/robot");
    std::fs::write(&mixed, &toml).unwrap();
    let err = refused(processes_world(
        &swarm,
        &["--spawn-agents", "--config", mixed_arg],
    ));
    assert!(
        err.starts_with("swarm-world: robot 3's agent /nonexistent/robot: "),
        "{err}"
    );
}

#[test]
fn issue_27_boids_from_outside_the_model_give_their_in_process_trajectory_in_both_topologies() {
    let boids = swarm_tests::bin("swarm-boids");
    let boids_arg = boids.to_str().unwrap();
    let args = ["--robots", "8", "--steps", "300", "--seed", "5"];
    let alone = Command::new(&boids)
        .args([&["simulate"][..], &args, &["--json"]].concat())
        .output()
        .unwrap();
    let alone = summary(&alone);
    assert_eq!(alone["controller"], "boids");
    let digest = alone["trajectory_digest"].as_str().unwrap().to_owned();
    // The law is not Lee's: the same start under Lee parts at once.
    assert_ne!(digest, in_process_digest(&args));
    for topology in ["relay", "mesh"] {
        let swarm = unique_swarm(&format!("boids-{topology}"));
        let extra = ["--agent-exe", boids_arg, "--topology", topology];
        let multi = spawned_run(&swarm, &[&args[..], &extra].concat());
        assert_eq!(multi["trajectory_digest"], digest.as_str(), "{topology}");
        // Each agent said which law it runs: the world knows, though its configuration does not.
        assert_eq!(multi["controller"], "boids", "{topology}");
        assert_eq!(multi["per_robot"][7]["controller"], "boids", "{topology}");
        assert_swarm_clean(&swarm);
    }
    // One boid among Lee's robots: each robot's law by name, and the swarm's is "mixed".
    let toml = with_robot_3_running(&args, boids_arg);
    let dir = tempfile::tempdir().unwrap();
    let mixed = dir.path().join("mixed.toml");
    std::fs::write(&mixed, &toml).unwrap();
    let swarm = unique_swarm("one-boid");
    let multi = spawned_run(&swarm, &["--config", mixed.to_str().unwrap()]);
    let laws: Vec<&str> = multi["per_robot"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["controller"].as_str().unwrap())
        .collect();
    assert_eq!(
        laws,
        ["lee", "lee", "boids", "lee", "lee", "lee", "lee", "lee"]
    );
    assert_eq!(multi["controller"], "mixed");
    assert_swarm_clean(&swarm);
    // Its own bad input is refused as the world refuses it.
    let err = refused({
        let mut c = Command::new(&boids);
        c.args(["simulate", "--robots", "0"]);
        c
    });
    assert!(err.starts_with("swarm-boids: "), "{err}");
}

#[test]
fn issue_27_boids_run_in_the_laws_study_beside_the_built_in_laws() {
    let boids = swarm_tests::bin("swarm-boids");
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join("study");
    let run = Command::new(&boids)
        .args(["study", "--seeds", "2", "--steps", "100", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(run.status.success(), "{run:?}");
    let md = std::fs::read_to_string(dir.join("laws.md")).unwrap();
    for series in [
        "lee: free %",
        "boids: free %",
        "boids: repulsion % − lee: repulsion %",
    ] {
        assert!(md.contains(series), "{series}:\n{md}");
    }
    assert!(dir.join("laws.png").is_file());
    // Another study asks its question of boids alone.
    let sensing = out.path().join("sensing");
    let run = Command::new(&boids)
        .args([
            "study", "sensing", "--seeds", "2", "--steps", "400", "--out",
        ])
        .arg(&sensing)
        .output()
        .unwrap();
    assert!(run.status.success(), "{run:?}");
    let md = std::fs::read_to_string(sensing.join("sensing.md")).unwrap();
    assert!(md.contains("law 'boids'") && !md.contains("lee"), "{md}");
    for args in [&["study", "--seeds", "0"][..], &["study", "nope"]] {
        let err = refused({
            let mut c = Command::new(&boids);
            c.args(args).arg("--out").arg(out.path().join("never"));
            c
        });
        assert!(err.starts_with("swarm-boids: "), "{err}");
    }
}
