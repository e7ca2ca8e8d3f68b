//! A rogue peer on the network: a zenoh client that reaches the world's host bridge, reads
//! what it publishes, and never says hello. It must not be able to drive the world.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::process::Command;
use std::time::{Duration, Instant};

use swarm_bridge::hop::{Down, Up};
use swarm_bridge::link::{Link, Side};
use swarm_ipc::wire::monitor::control;
use swarm_ipc::wire::{ControlMsg, PoseMsg};
use swarm_tests::{
    ChildGuard, LONG_RUN, assert_swarm_clean, bin, events_of, in_process_digest, spawned_world,
    summary, unique_swarm,
};

#[test]
fn issue_21_a_peer_that_never_said_hello_cannot_pause_pace_or_stop_the_world() {
    let swarm = unique_swarm("rogue");
    let port = 40_000 + u16::try_from(std::process::id() % 20_000).unwrap();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    // Paced, so that the run lasts while the rogue is at work.
    let args = [
        "--preset", "flock-2d", "--steps", "1200", "--seed", "6", "--rate", "200",
    ];
    let world = spawned_world(&swarm, &args);
    let mut cmd = Command::new(bin("swarm-bridge"));
    cmd.args(["--swarm", &swarm, "--listen", &endpoint, "--wait-s", "60"]);
    let home = ChildGuard::spawn(cmd, "bridge on the world's host");

    let rogue = Link::open(
        &Side::Connect(endpoint.clone()),
        &swarm,
        "rogue",
        Duration::from_secs(60),
    )
    .unwrap();
    // What the bridge publishes to every far host tells the rogue the session.
    let deadline = Instant::now() + Duration::from_secs(60);
    let session = loop {
        assert!(Instant::now() < deadline, "the rogue never heard a status");
        let Some((_, batch)) = rogue.recv::<Down>(Duration::from_millis(100)).unwrap() else {
            continue;
        };
        if let Some(s) = batch.iter().find_map(|d| match d {
            Down::Status(s) => Some(s.session),
            _ => None,
        }) {
            break s;
        }
    };
    let ask = |command, rate_hz| {
        Up::Control(ControlMsg {
            session,
            command,
            reserved: 0,
            rate_hz,
        })
    };
    let forged_pose = PoseMsg {
        session,
        id: 1,
        ..PoseMsg::default()
    };
    // Every request the world would obey from a welcomed host, and a pose and a `done` in a
    // robot's name, again and again until the run is over.
    let mut sent = 0;
    let mut w = world;
    while w.is_running() {
        let mut batch = vec![
            ask(control::PAUSE, 0.0),
            ask(control::SET_RATE, 1.0),
            ask(control::STOP, 0.0),
            Up::Pose(forged_pose),
            Up::Done(1),
        ];
        rogue.send(&mut batch).unwrap();
        sent += 1;
        // Paced by the bridge's own output: wait for its next batch (a tick or a status).
        let _ = rogue.recv::<Down>(Duration::from_millis(20)).unwrap();
        assert!(Instant::now() < deadline + LONG_RUN, "the run never ended");
    }
    rogue.close();
    let s = summary(&w.wait(Duration::from_secs(30)));
    assert!(sent > 10, "the rogue sent only {sent} batches");
    assert_eq!(
        s["trajectory_digest"],
        in_process_digest(&args).as_str(),
        "{s}"
    );
    assert!(events_of(&s, "stopped").is_empty(), "{s}");
    let out = home.wait(Duration::from_secs(30));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("dropped a control request from 'rogue'")
            && err.contains("messages from hosts"),
        "{err}"
    );
    assert_swarm_clean(&swarm);
}
