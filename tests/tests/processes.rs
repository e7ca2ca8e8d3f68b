//! One OS process per robot: the lockstep over iceoryx2 against the in-process reference, the
//! two ways of starting agents, misuse, pacing and the launch script. Every test uses its own
//! swarm name, reaps every process it starts and checks the swarm left nothing behind.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::os::unix::process::CommandExt as _;
use std::process::Command;
use std::time::Duration;

use swarm_tests::{
    ChildGuard, LONG_RUN, Tmux, agent, assert_swarm_clean, cpu_time, events_of, finish,
    in_process_digest, processes_of, spawned_run, spawned_world, summary, unique_swarm,
    wait_for_tick, wait_until, world,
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
        world(&[
            "run",
            "--backend",
            "processes",
            "--swarm",
            &swarm,
            "--steps",
            "500",
            "--json",
            "--tick-deadline-ms",
            "10000",
        ]),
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
        world(&[
            "run",
            "--backend",
            "processes",
            "--swarm",
            swarm,
            "--robots",
            robots,
            "--steps",
            "200",
            "--json",
            "--join-timeout",
            "60",
            "--tick-deadline-ms",
            "10000",
        ]),
        "world",
    )
}

#[test]
fn an_agent_whose_id_the_run_does_not_have_is_refused() {
    let swarm = unique_swarm("badid");
    let w = waiting_world(&swarm, "2");
    let out = ChildGuard::spawn(agent(&swarm, 9), "agent 9").wait(Duration::from_secs(15));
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
    assert!(wait_until(Duration::from_secs(15), || {
        swarm_ipc::clean::inspect(&swarm, false)
            .is_ok_and(|l| l.alive_nodes.iter().any(|n| n.contains("/agent/1 ")))
    }));
    let out = ChildGuard::spawn(agent(&swarm, 1), "second agent 1").wait(Duration::from_secs(15));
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
    assert!(wait_until(Duration::from_secs(15), || {
        swarm_ipc::clean::inspect(&swarm, false)
            .is_ok_and(|l| l.services.iter().any(|s| s.ends_with("/config")))
    }));
    let out = ChildGuard::spawn(
        world(&[
            "run",
            "--backend",
            "processes",
            "--swarm",
            &swarm,
            "--steps",
            "10",
        ]),
        "second world",
    )
    .wait(Duration::from_secs(20));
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
            world(&[
                "run",
                "--backend",
                "processes",
                "--spawn-agents",
                "--swarm",
                swarm,
                "--preset",
                preset,
                "--steps",
                "1500",
                "--json",
                "--tick-deadline-ms",
                "10000",
            ]),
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
fn a_slowly_paced_swarm_uses_almost_no_cpu() {
    let swarm = unique_swarm("paced");
    let w = ChildGuard::spawn(
        world(&[
            "run",
            "--backend",
            "processes",
            "--spawn-agents",
            "--swarm",
            &swarm,
            "--rate",
            "1",
            "--live",
            "--json",
        ]),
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
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut cmd = Command::new("bash");
    cmd.arg(root.join("scripts/run-swarm.sh"));
    cmd.args([
        "--debug",
        "--no-monitor",
        "--swarm",
        &swarm,
        "--",
        "--rate",
        "100",
    ]);
    // Its own process group, as a terminal's foreground job: Ctrl-C signals the whole group.
    cmd.process_group(0);
    let script = ChildGuard::spawn(cmd, "run-swarm.sh");
    assert!(
        wait_until(Duration::from_secs(120), || processes_of(&swarm).len() == 5),
        "world and 4 agents did not start"
    );
    let group = format!("-{}", script.pid());
    assert!(
        Command::new("kill")
            .args(["-INT", "--", &group])
            .status()
            .unwrap()
            .success()
    );
    let out = script.wait(Duration::from_secs(5));
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        wait_until(Duration::from_secs(1), || processes_of(&swarm).is_empty()),
        "{:?}",
        processes_of(&swarm)
    );
    assert_swarm_clean(&swarm);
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
        let mut cmd = Command::new("bash");
        cmd.arg(root.join("scripts/run-swarm.sh"))
            .args(["--debug", "--swarm", &swarm])
            .args(&args);
        let out = ChildGuard::spawn(cmd, "run-swarm.sh").wait(Duration::from_secs(300));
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

/// The tick number shown in the monitor's header.
fn shown_tick(screen: &str) -> Option<u64> {
    let rest = &screen[screen.find(" tick ")? + 6..];
    rest.split_whitespace().next()?.parse().ok()
}

#[test]
fn the_monitor_shows_robot_states_and_bsrt_and_the_tick_advances() {
    let swarm = unique_swarm("monitor");
    let w = ChildGuard::spawn(
        world(&[
            "run",
            "--backend",
            "processes",
            "--spawn-agents",
            "--swarm",
            &swarm,
            "--live",
            "--rate",
            "50",
            "--json",
        ]),
        "world",
    );
    let monitor = swarm_tests::bin("swarm-monitor");
    let tmux = Tmux::start(&format!("{} --swarm {swarm}", monitor.display()), 160, 45);
    let bsrt = |s: &str| {
        s.lines().any(|l| {
            l.split_whitespace().any(|w| {
                w.split('/').count() == 3 && w.split('/').all(|p| p.parse::<u32>().is_ok())
            })
        })
    };
    let mut screen = String::new();
    let ready = wait_until(Duration::from_secs(60), || {
        screen = tmux.screen();
        screen.contains("[running]")
            && (1..=4).all(|id| screen.lines().any(|l| l.starts_with(&format!("│{id} "))))
            && ["repulsion", "attraction", "free"]
                .iter()
                .any(|s| screen.contains(s))
            && bsrt(&screen)
    });
    assert!(
        ready,
        "the monitor never showed the running swarm:\n{screen}"
    );
    let first = shown_tick(&screen).expect("a tick in the header");
    assert!(
        wait_until(Duration::from_secs(20), || shown_tick(&tmux.screen())
            .is_some_and(|t| t > first + 10)),
        "the tick did not advance past {first}:\n{}",
        tmux.screen()
    );
    // q asks; y stops the swarm through the world.
    tmux.keys(&["q"]);
    assert!(wait_until(Duration::from_secs(10), || tmux
        .screen()
        .contains("Stop the swarm too?")));
    tmux.keys(&["y"]);
    let s = summary(&w.wait(Duration::from_secs(20)));
    assert!(s["steps"].as_u64().unwrap() > first);
    drop(tmux);
    assert_swarm_clean(&swarm);
}

#[test]
fn a_frozen_or_killed_monitor_changes_neither_the_trajectory_nor_the_pace() {
    let steps = "3000";
    let baseline = spawned_run(&unique_swarm("nomonitor"), &["--steps", steps]);
    let swarm = unique_swarm("frozen");
    // The world waits for script-started agents, so the monitors attach before the run.
    let w = ChildGuard::spawn(
        world(&[
            "run",
            "--backend",
            "processes",
            "--swarm",
            &swarm,
            "--steps",
            steps,
            "--json",
            "--tick-deadline-ms",
            "10000",
        ]),
        "world",
    );
    let monitor = swarm_tests::bin("swarm-monitor");
    let frozen = Tmux::start(&format!("{} --swarm {swarm}", monitor.display()), 120, 40);
    let killed = Tmux::start(&format!("{} --swarm {swarm}", monitor.display()), 120, 40);
    let monitors = || -> Vec<u32> {
        swarm_tests::processes_of(&swarm)
            .into_iter()
            .filter(|p| {
                std::fs::read_to_string(format!("/proc/{p}/comm"))
                    .is_ok_and(|c| c.starts_with("swarm-monitor"))
            })
            .collect()
    };
    assert!(
        wait_until(Duration::from_secs(30), || frozen
            .screen()
            .contains("waiting for agents")
            && killed.screen().contains("waiting for agents")),
        "the monitors did not attach:\n{}",
        frozen.screen()
    );
    let pids = monitors();
    assert_eq!(pids.len(), 2);
    let sig = |s: &str, p: u32| {
        assert!(
            Command::new("kill")
                .args([s, &p.to_string()])
                .status()
                .unwrap()
                .success()
        );
    };
    sig("-STOP", pids[0]);
    sig("-KILL", pids[1]);
    let agents: Vec<ChildGuard> = (1..=4)
        .map(|i| ChildGuard::spawn(agent(&swarm, i), "agent"))
        .collect();
    let run = summary(&w.wait(LONG_RUN));
    sig("-CONT", pids[0]);
    drop(agents);
    assert_eq!(run["trajectory_digest"], baseline["trajectory_digest"]);
    let (with, without) = (
        run["steps_per_second"].as_f64().unwrap(),
        baseline["steps_per_second"].as_f64().unwrap(),
    );
    // A subscriber that could hold the swarm back would stall it outright; the margin only
    // absorbs what other tests running in parallel do to the two runs.
    assert!(
        with > 0.3 * without,
        "{with:.0} ticks/s with a frozen and a killed monitor, {without:.0} without"
    );
    drop((frozen, killed));
    let clean = swarm_ipc::clean::inspect(&swarm, true);
    assert!(clean.is_ok());
    assert_swarm_clean(&swarm);
}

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
        world(&[
            "run",
            "--backend",
            "processes",
            "--swarm",
            swarm,
            "--robots",
            &robots.to_string(),
            "--steps",
            steps,
            "--rate",
            "200",
            "--topology",
            topology,
            "--json",
        ]),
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
fn a_hung_agent_is_evicted_and_exits_when_it_wakes() {
    let swarm = unique_swarm("hang");
    let (mut w, mut agents) = fault_run(&swarm, 4, "600");
    wait_for_tick(&swarm, 100, &mut w);
    agents[1].signal("STOP");
    let mut watch = swarm_ipc::watch::StatusWatch::new(&swarm).unwrap();
    assert!(
        wait_until(Duration::from_secs(30), || watch
            .latest()
            .is_some_and(|st| st.alive == 3)),
        "robot 2 was not evicted"
    );
    agents[1].signal("CONT");
    let hung = agents.remove(1).wait(Duration::from_secs(10));
    let err = String::from_utf8_lossy(&hung.stderr);
    assert_eq!(hung.status.code(), Some(1), "{err}");
    assert!(err.contains("no longer in swarm"), "{err}");
    let s = summary(&w.wait(LONG_RUN));
    assert_eq!(s["steps"], 600);
    assert_eq!(events_of(&s, "hung")[0]["id"], 2);
    drop(watch);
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
    let mut watch = swarm_ipc::watch::StatusWatch::new(&swarm).unwrap();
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
    drop(watch);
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
    for kind in ["nan", "wrong-step"] {
        let swarm = unique_swarm("rogue");
        let w = ChildGuard::spawn(
            world(&[
                "run",
                "--backend",
                "processes",
                "--swarm",
                &swarm,
                "--robots",
                "4",
                "--steps",
                "300",
                "--json",
            ]),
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
        finish(agents);
        assert_swarm_clean(&swarm);
    }
}

#[test]
fn a_record_survives_a_kill_of_the_world_up_to_its_last_flush() {
    let swarm = unique_swarm("record");
    let dir = std::env::temp_dir().join(format!("swarm-record-{swarm}"));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.rec");
    let mut w = ChildGuard::spawn(
        world(&[
            "run",
            "--backend",
            "processes",
            "--spawn-agents",
            "--swarm",
            &swarm,
            "--live",
            "--rate",
            "500",
            "--record",
            path.to_str().unwrap(),
        ]),
        "world",
    );
    wait_for_tick(&swarm, 350, &mut w);
    w.signal("KILL");
    drop(w);
    assert!(
        wait_until(Duration::from_secs(5), || processes_of(&swarm).is_empty()),
        "agents outlived the world"
    );
    let rec = swarm_world::recorder::read(&path).unwrap();
    let last = rec.steps().last().map(|(s, _)| s).unwrap();
    // The world was past tick 350; it flushes every 100 steps.
    assert!(last >= 250, "only {last} steps survived");
    assert!(
        rec.ending().contains(&format!("up to step {last}")),
        "{}",
        rec.ending()
    );
    assert!(!rec.ending().contains("complete"), "{}", rec.ending());
    // Every step read is whole: all 4 robots, in order.
    for (i, (step, robots)) in rec.steps().enumerate() {
        assert_eq!(step, i as u64);
        assert_eq!(robots.len(), 4);
    }
    let csv = dir.join("run.csv");
    let out = world(&[
        "export",
        path.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ])
    .output()
    .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
    let _ = swarm_ipc::clean::inspect(&swarm, true);
    assert_swarm_clean(&swarm);
}

/// A recorded in-process run of flock-2b for `steps` steps, in a directory of its own.
fn recorded_run(swarm: &str, steps: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let dir = std::env::temp_dir().join(format!("swarm-replay-{swarm}"));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.rec");
    let out = world(&[
        "run",
        "--preset",
        "flock-2b",
        "--steps",
        steps,
        "--record",
        path.to_str().unwrap(),
    ])
    .output()
    .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (dir, path)
}

#[test]
fn a_replay_plays_the_record_into_the_swarms_services_as_if_live() {
    let swarm = unique_swarm("replay");
    let (dir, path) = recorded_run(&swarm, "400");
    let player = ChildGuard::spawn(
        world(&[
            "replay",
            path.to_str().unwrap(),
            "--swarm",
            &swarm,
            "--rate",
            "400",
        ]),
        "replay",
    );
    // What a monitor sees: the run's own tick count, ending in "finished".
    let mut watch = swarm_ipc::watch::StatusWatch::new(&swarm).unwrap();
    let mut seen_running = false;
    assert!(
        wait_until(Duration::from_secs(60), || {
            let s = watch.latest();
            seen_running |= s.is_some_and(|s| s.state == 1 && s.tick > 0);
            s.is_some_and(|s| s.state == 3 && s.tick == 400)
        }),
        "the replay never finished at tick 400"
    );
    assert!(seen_running);
    let out = player.wait(Duration::from_secs(10));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("up to step 400"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    drop(watch);
    let _ = std::fs::remove_dir_all(&dir);
    assert_swarm_clean(&swarm);
}

#[test]
fn the_monitor_survives_a_resize_and_a_dead_world_and_attaches_to_the_next() {
    let swarm = unique_swarm("monitor-gone");
    let start = || {
        ChildGuard::spawn(
            world(&[
                "run",
                "--backend",
                "processes",
                "--spawn-agents",
                "--swarm",
                &swarm,
                "--live",
                "--rate",
                "50",
            ]),
            "world",
        )
    };
    let first = start();
    let monitor = swarm_tests::bin("swarm-monitor");
    let tmux = Tmux::start(&format!("{} --swarm {swarm}", monitor.display()), 150, 40);
    assert!(
        wait_until(Duration::from_secs(60), || tmux
            .screen()
            .contains("[running]")),
        "{}",
        tmux.screen()
    );
    tmux.resize(90, 24);
    let t0 = shown_tick(&tmux.screen()).unwrap_or(0);
    assert!(
        wait_until(Duration::from_secs(20), || shown_tick(&tmux.screen())
            .is_some_and(|t| t > t0 + 5)),
        "no progress after a resize:\n{}",
        tmux.screen()
    );
    first.signal("KILL");
    drop(first);
    assert!(
        wait_until(Duration::from_secs(20), || tmux.screen().contains("[gone]")),
        "{}",
        tmux.screen()
    );
    // The crashed world's agents leave within a second; the next world on the name starts.
    assert!(wait_until(Duration::from_secs(10), || processes_of(&swarm)
        .iter()
        .all(|p| {
            std::fs::read_to_string(format!("/proc/{p}/comm"))
                .is_ok_and(|c| c.starts_with("swarm-monitor"))
        })));
    let second = start();
    assert!(
        wait_until(Duration::from_secs(60), || tmux
            .screen()
            .contains("[running]")),
        "the monitor did not attach to the next world:\n{}",
        tmux.screen()
    );
    tmux.keys(&["q"]);
    assert!(wait_until(Duration::from_secs(10), || tmux
        .screen()
        .contains("Stop the swarm too?")));
    tmux.keys(&["y"]);
    let out = second.wait(Duration::from_secs(20));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    drop(tmux);
    let _ = swarm_ipc::clean::inspect(&swarm, true);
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

#[test]
fn issue_12_the_monitor_without_a_terminal_says_so_in_one_line() {
    let out = Command::new(swarm_tests::bin("swarm-monitor"))
        .args(["--swarm", &unique_swarm("noterm")])
        .stdin(std::process::Stdio::null())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("terminal") && err.contains("--no-monitor"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn issue_12_a_paused_replay_waits_for_its_monitor() {
    let swarm = unique_swarm("replay-paused");
    let (dir, path) = recorded_run(&swarm, "50");
    let player = ChildGuard::spawn(
        world(&[
            "replay",
            path.to_str().unwrap(),
            "--swarm",
            &swarm,
            "--paused",
        ]),
        "replay",
    );
    let mut watch = swarm_ipc::watch::StatusWatch::new(&swarm).unwrap();
    assert!(
        wait_until(Duration::from_secs(30), || watch
            .latest()
            .is_some_and(|s| s.state == 2)),
        "the replay did not report itself paused"
    );
    // Paused means no step is played, however long nobody presses p.
    assert!(!wait_until(Duration::from_millis(500), || watch.tick() > 0));
    player.signal("TERM");
    let out = player.wait(Duration::from_secs(10));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    drop(watch);
    let _ = std::fs::remove_dir_all(&dir);
    assert_swarm_clean(&swarm);
}

#[test]
fn issue_12_the_status_rate_is_the_pace_not_ten_percent_more() {
    let swarm = unique_swarm("rate");
    let w = spawned_world(&swarm, &["--rate", "100", "--steps", "200"]);
    let mut watch = swarm_ipc::watch::StatusWatch::new(&swarm).unwrap();
    let mut rates = Vec::new();
    let mut last_tick = 0;
    wait_until(Duration::from_secs(60), || {
        if let Some(s) = watch.latest()
            && s.state == 1
            && s.tick > 30
            && s.tick != last_tick
        {
            last_tick = s.tick;
            rates.push(s.ticks_per_s);
        }
        last_tick >= 180
    });
    let _ = summary(&w.wait(LONG_RUN));
    assert!(rates.len() >= 5, "{rates:?}");
    rates.sort_by(f64::total_cmp);
    let median = rates[rates.len() / 2];
    assert!(
        (95.0..=103.0).contains(&median),
        "median {median} of {rates:?}"
    );
    drop(watch);
    assert_swarm_clean(&swarm);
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
fn issue_11_poses_and_dones_forged_in_other_robots_names_are_ignored_and_counted() {
    // The mesh run adds random noise on the pose and control services: the wire fuzz of the
    // world and of every agent, a few thousand messages of every shape.
    for (topology, noise) in [("relay", None), ("mesh", Some("11"))] {
        let swarm = unique_swarm("forged");
        let mut cmd = Command::new(swarm_tests::bin("forger"));
        cmd.args([swarm.as_str(), "2", "4"]);
        if let Some(seed) = noise {
            cmd.args(["--noise", seed]);
        }
        let forger = ChildGuard::spawn(cmd, "forger");
        let args = ["--preset", "flock-2d", "--steps", "400", "--seed", "8"];
        let mut all = vec!["--rate", "200", "--topology", topology];
        all.extend_from_slice(&args);
        let s = summary(&spawned_world(&swarm, &all).wait(LONG_RUN));
        let forged: u64 = String::from_utf8_lossy(&forger.wait(Duration::from_secs(30)).stdout)
            .trim()
            .parse()
            .unwrap_or(0);
        assert!(
            forged > 20,
            "{topology}: the forger sent only {forged} poses"
        );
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
