//! The monitor, records and replay against real processes: what the monitor shows of a live
//! swarm, that it changes nothing, that it survives resizes and dead worlds; records that
//! survive a crash and replays that look live. Every test uses its own swarm name, reaps every
//! process it starts and checks the swarm left nothing behind.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::process::Command;
use std::time::Duration;

use swarm_tests::{
    ChildGuard, LONG_RUN, Tmux, agent, assert_swarm_clean, processes_of, processes_world,
    spawned_run, spawned_world, summary, unique_swarm, wait_for_tick, wait_until, world,
};

/// The tick number shown in the monitor's header.
fn shown_tick(screen: &str) -> Option<u64> {
    let rest = &screen[screen.find(" tick ")? + 6..];
    rest.split_whitespace().next()?.parse().ok()
}

#[test]
fn the_monitor_shows_robot_states_and_bsrt_and_the_tick_advances() {
    let swarm = unique_swarm("monitor");
    let w = ChildGuard::spawn(
        processes_world(
            &swarm,
            &["--spawn-agents", "--live", "--rate", "50", "--json"],
        ),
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
        processes_world(
            &swarm,
            &["--steps", steps, "--json", "--tick-deadline-ms", "10000"],
        ),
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
    // Closing a tmux session hangs its monitor up; on a busy machine it dies a while later,
    // and only then is what it leaves (it was killed, or frozen and hung up) a dead node's.
    assert!(
        wait_until(Duration::from_secs(30), || processes_of(&swarm).is_empty()),
        "the monitors did not die with their sessions: {:?}",
        processes_of(&swarm)
    );
    let clean = swarm_ipc::clean::inspect(&swarm_tests::swarm_name(&swarm), true);
    assert!(clean.is_ok());
    assert_swarm_clean(&swarm);
}

#[test]
fn a_record_survives_a_kill_of_the_world_up_to_its_last_flush() {
    let swarm = unique_swarm("record");
    let dir = std::env::temp_dir().join(format!("swarm-record-{swarm}"));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.rec");
    let mut w = ChildGuard::spawn(
        processes_world(
            &swarm,
            &[
                "--spawn-agents",
                "--live",
                "--rate",
                "500",
                "--record",
                path.to_str().unwrap(),
                // No checkpoints: the agents of a run that cannot be resumed leave with their world.
                "--checkpoint-every",
                "0",
            ],
        ),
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
    let mut watch = swarm_ipc::watch::StatusWatch::new(&swarm_tests::swarm_name(&swarm)).unwrap();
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
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("up to step 400"), "{err}");
    // The replay feeds the observer every backend feeds: the poses give the run's digest.
    assert!(err.contains("give the record's digest"), "{err}");
    drop(watch);
    let _ = std::fs::remove_dir_all(&dir);
    assert_swarm_clean(&swarm);
}

#[test]
fn the_monitor_survives_a_resize_and_a_dead_world_and_attaches_to_the_next() {
    let swarm = unique_swarm("monitor-gone");
    let start = || {
        ChildGuard::spawn(
            processes_world(&swarm, &["--spawn-agents", "--live", "--rate", "50"]),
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
    let mut watch = swarm_ipc::watch::StatusWatch::new(&swarm_tests::swarm_name(&swarm)).unwrap();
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
    let mut watch = swarm_ipc::watch::StatusWatch::new(&swarm_tests::swarm_name(&swarm)).unwrap();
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

/// A monitor of `swarm` in a terminal of its own, once it shows all four robots.
fn monitor_of_four(swarm: &str) -> Tmux {
    let monitor = swarm_tests::bin("swarm-monitor");
    let tmux = Tmux::start(&format!("{} --swarm {swarm}", monitor.display()), 150, 40);
    assert!(
        wait_until(Duration::from_secs(60), || tmux
            .screen()
            .contains("robots 4/4")),
        "{}",
        tmux.screen()
    );
    tmux
}

#[test]
fn issue_21_the_last_process_out_removes_what_a_killed_swarm_left() {
    let swarm = unique_swarm("last-out");
    let w = ChildGuard::spawn(
        processes_world(&swarm, &["--spawn-agents", "--live", "--rate", "50"]),
        "world",
    );
    let tmux = monitor_of_four(&swarm);
    // The world and its agents are killed outright, so none of them cleans up; the monitor is
    // the last one out.
    let is_monitor = |p: &u32| {
        std::fs::read_to_string(format!("/proc/{p}/comm"))
            .is_ok_and(|c| c.starts_with("swarm-monitor"))
    };
    for pid in processes_of(&swarm).iter().filter(|p| !is_monitor(p)) {
        let _ = Command::new("kill")
            .args(["-KILL", &pid.to_string()])
            .status();
    }
    let _ = w.wait(Duration::from_secs(20));
    assert!(
        wait_until(Duration::from_secs(20), || processes_of(&swarm)
            .iter()
            .all(is_monitor)),
        "the killed processes did not go"
    );
    assert!(
        wait_until(Duration::from_secs(20), || tmux.screen().contains("[gone]")),
        "{}",
        tmux.screen()
    );
    tmux.keys(&["q"]);
    assert!(
        wait_until(Duration::from_secs(20), || processes_of(&swarm).is_empty()),
        "the monitor did not quit:\n{}",
        tmux.screen()
    );
    drop(tmux);
    assert_swarm_clean(&swarm);
}

#[test]
fn issue_21_a_monitor_whose_terminal_closes_leaves_nothing_behind() {
    // The world ends first; the monitor, still showing the finished run, is the last process of
    // the swarm when its terminal goes (tmux's server dies, and the monitor gets SIGHUP).
    let swarm = unique_swarm("hangup");
    let w = swarm_tests::spawned_world(&swarm, &["--steps", "300", "--rate", "100"]);
    let tmux = monitor_of_four(&swarm);
    let out = w.wait(LONG_RUN);
    assert!(out.status.success(), "{out:?}");
    assert!(
        wait_until(Duration::from_secs(20), || tmux
            .screen()
            .contains("finished")),
        "{}",
        tmux.screen()
    );
    drop(tmux);
    assert!(
        wait_until(Duration::from_secs(20), || processes_of(&swarm).is_empty()),
        "outlived the monitor's terminal: {:?}",
        processes_of(&swarm)
            .iter()
            .map(|p| std::fs::read_to_string(format!("/proc/{p}/cmdline")).unwrap_or_default())
            .collect::<Vec<_>>()
    );
    assert_swarm_clean(&swarm);
}
