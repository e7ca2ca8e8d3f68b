//! A large swarm, bounded in time: 256 agent processes with a monitor attached, a record being
//! written and a robot killed, and the launch script at 256. What works at 4 robots must keep
//! working here: no false evictions, the record's trajectory the run's, a clean exit.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::time::Duration;

use swarm_tests::{
    ChildGuard, LONG_RUN, Tmux, agent, assert_swarm_clean, events_of, finish, processes_of,
    processes_world, summary, unique_swarm, wait_for_tick, wait_until, world,
};

const N: u32 = 256;

#[test]
fn issue_10_a_256_robot_swarm_keeps_its_monitor_record_and_fault_detection() {
    let swarm = unique_swarm("n256");
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("run.rec");
    let w = ChildGuard::spawn(
        processes_world(
            &swarm,
            &[
                "--robots",
                &N.to_string(),
                "--center",
                "peers",
                // Until stopped: a run of a fixed length could end, on a busy machine, before the
                // monitor has shown it and the kill has landed.
                "--live",
                "--rate",
                "40",
                "--join-timeout",
                "300",
                "--record",
                rec.to_str().unwrap(),
                "--json",
            ],
        ),
        "world",
    );
    let mut w = w;
    let mut agents: Vec<ChildGuard> = (1..=N)
        .map(|i| {
            let mut cmd = agent(&swarm, i);
            cmd.env("SWARM_AGENT_WAIT_S", "300");
            ChildGuard::spawn(cmd, &format!("agent {i}"))
        })
        .collect();
    let monitor = swarm_tests::bin("swarm-monitor");
    let tmux = Tmux::start(&format!("{} --swarm {swarm}", monitor.display()), 200, 60);
    swarm_tests::wait_for_tick_of(&swarm, 60, &mut w, &mut agents);
    let mut screen = String::new();
    assert!(
        wait_until(Duration::from_secs(60), || {
            screen = tmux.screen();
            screen.contains("[running]") && screen.contains(&format!("robots {N}/{N}"))
        }),
        "the monitor never showed {N} robots running:\n{screen}"
    );
    // Robot 77 dies mid-run; the other 255 go on, and none of them is taken for hung.
    agents[76].signal("KILL");
    assert!(
        wait_until(Duration::from_secs(60), || tmux
            .screen()
            .contains(&format!("robots {}/{N}", N - 1))),
        "the monitor never showed the death:\n{}",
        tmux.screen()
    );
    // The survivors tick on after the death; then the run is stopped as Ctrl-C stops it.
    let seen_dead = wait_for_tick(&swarm, 0, &mut w);
    let stopped_after = wait_for_tick(&swarm, seen_dead + 20, &mut w);
    w.signal("INT");
    let s = summary(&w.wait(LONG_RUN));
    // The monitor outlives its world (it waits for the next); q ends it, which releases its node.
    tmux.keys(&["q"]);
    assert!(
        wait_until(Duration::from_secs(20), || processes_of(&swarm).is_empty()),
        "the monitor did not quit:\n{}",
        tmux.screen()
    );
    drop(tmux);
    assert!(
        s["steps"].as_u64().unwrap() >= stopped_after,
        "{}",
        s["steps"]
    );
    let died = events_of(&s, "died");
    assert_eq!(died.len(), 1, "{s}");
    assert_eq!(died[0]["id"], 77);
    let evicted: Vec<_> = events_of(&s, "evicted")
        .iter()
        .map(|e| e["id"].clone())
        .collect();
    assert_eq!(evicted, [77], "only the killed robot leaves the roster");
    assert!(events_of(&s, "hung").is_empty(), "{s}");
    // The record holds the run: its trajectory is the one the world reported.
    let csv = dir.path().join("run.csv");
    let out = world(&[
        "export",
        rec.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ])
    .output()
    .unwrap();
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let digest = s["trajectory_digest"].as_str().unwrap();
    assert!(
        said.contains(digest),
        "export said {said}, the run {digest}"
    );
    agents.remove(76);
    finish(agents);
    assert_swarm_clean(&swarm);
}

#[test]
fn issue_10_the_launch_script_starts_and_stops_256_robots() {
    let swarm = unique_swarm("script256");
    let n = N.to_string();
    let args = [
        "--debug",
        "--no-monitor",
        "-n",
        &n,
        "--swarm",
        &swarm,
        "--",
        "--rate",
        "20",
        "--join-timeout",
        "300",
    ];
    let script = swarm_tests::launch_script(&args, &[("SWARM_AGENT_WAIT_S", "300")]);
    swarm_tests::wait_for_script_start(&script, &swarm, usize::try_from(N).unwrap() + 1);
    // 257 processes to stop on a loaded 2-core machine, in a debug build.
    swarm_tests::ctrl_c(script, &swarm, Duration::from_secs(30));
    assert_swarm_clean(&swarm);
}

#[test]
fn issue_25_a_256_robot_swarm_with_a_range_as_processes_gives_the_grid_s_trajectory() {
    // In-process the robots look for their peers on a grid, on two threads; as processes each
    // agent reads every peer and keeps those in range. The two must be one trajectory.
    let mut cfg = swarm_common::run::preset::by_name("flock-2d").unwrap();
    cfg.set_robot_count(usize::try_from(N).unwrap()).unwrap();
    cfg.center = swarm_common::run::config::CenterMode::Peers;
    cfg.sensing.range_m = 40.0;
    cfg.sensing.noise_sd_m = 0.3;
    cfg.steps = 40;
    let mut sim = swarm_common::run::sim::Simulation::new(&cfg).unwrap();
    assert!(sim.uses_grid());
    sim.set_threads(2);
    sim.run_with(|_| {});
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("range.toml");
    std::fs::write(&path, cfg.to_toml()).unwrap();
    let swarm = unique_swarm("grid256");
    let s = swarm_tests::spawned_run(
        &swarm,
        &["--config", path.to_str().unwrap(), "--join-timeout", "300"],
    );
    assert_eq!(s["trajectory_digest"], sim.digest().hex().as_str());
    assert_swarm_clean(&swarm);
}
