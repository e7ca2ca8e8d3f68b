//! A rogue peer on the network: a zenoh client that reaches the world's host bridge, reads
//! what it publishes, and never says hello. It must not be able to drive the world.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::process::Command;
use std::time::{Duration, Instant};

use swarm_bridge::hop::{Down, Up};
use swarm_bridge::link::{Link, Side};
use swarm_ipc::wire::Request;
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
        &swarm_tests::swarm_name(&swarm),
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
            ask(Request::Pause.code(), 0.0),
            ask(Request::SetRate.code(), 1.0),
            ask(Request::Stop.code(), 0.0),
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

/// A key file of `bytes` in `dir`, readable by its owner only.
fn key_file(dir: &std::path::Path, name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    std::fs::set_permissions(&path, std::os::unix::fs::PermissionsExt::from_mode(0o600)).unwrap();
    path
}

/// The session of `swarm`'s running world, read from its status.
fn session_of(swarm: &str) -> u64 {
    let mut watch = swarm_ipc::watch::StatusWatch::new(&swarm_tests::swarm_name(swarm)).unwrap();
    let by = Instant::now() + LONG_RUN;
    loop {
        if let Some(s) = watch.latest().filter(|s| s.session != 0) {
            return s.session;
        }
        assert!(Instant::now() < by, "no status from the world");
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// A world of `run` with robots 1-2 on this host and 3-4 on a far host (`far_domain`), the
/// two bridges sharing the key in `key`: the world, then every other process.
fn keyed_swarm(
    swarm: &str,
    endpoint: &str,
    far_domain: &str,
    key: &str,
    run: &[&str],
) -> (ChildGuard, Vec<ChildGuard>) {
    let mut args = vec!["--rate", "200", "--json", "--join-timeout", "120"];
    args.extend_from_slice(run);
    let world = ChildGuard::spawn(swarm_tests::processes_world(swarm, &args), "world");
    let mut cmd = Command::new(bin("swarm-bridge"));
    cmd.args([
        "--swarm",
        swarm,
        "--listen",
        endpoint,
        "--wait-s",
        "60",
        "--key-file",
        key,
    ]);
    let mut others = vec![ChildGuard::spawn(cmd, "bridge on the world's host")];
    let mut cmd = Command::new(bin("swarm-bridge"));
    cmd.args([
        "--swarm",
        swarm,
        "--connect",
        endpoint,
        "--robots",
        "3-4",
        "--domain",
        far_domain,
        "--host",
        "far",
        "--wait-s",
        "120",
        "--key-file",
        key,
    ]);
    others.push(ChildGuard::spawn(cmd, "bridge on the far host"));
    for id in 1..=4 {
        let mut cmd = swarm_tests::agent(swarm, id);
        if id > 2 {
            cmd.args(["--domain", far_domain])
                .env("SWARM_AGENT_WAIT_S", "120");
        }
        others.push(ChildGuard::spawn(cmd, &format!("agent {id}")));
    }
    (world, others)
}

#[test]
fn issue_21_with_a_shared_key_a_peer_without_it_cannot_pass_for_a_welcomed_host() {
    let swarm = unique_swarm("keyed");
    let port = 40_500 + u16::try_from(std::process::id() % 20_000).unwrap();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let dir = std::env::temp_dir().join(format!("swarm-keyed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let key = key_file(&dir, "key", b"a key the two bridges share\n");
    let far_domain = format!("t-keyed-{}", std::process::id());
    let run = [
        "--robots",
        "4",
        "--steps",
        "1200",
        "--seed",
        "3",
        "--topology",
        "relay",
    ];
    let (mut w, mut others) =
        keyed_swarm(&swarm, &endpoint, &far_domain, key.to_str().unwrap(), &run);
    // The rogues are given the session (as if they had learnt it some other way): the world
    // would obey their stop, were it let through. They pass for the far host, one with no key
    // and one with a wrong one.
    let session = session_of(&swarm);
    let wrong = key_file(&dir, "wrong", b"not the key the bridges share");
    let rogues: Vec<Link> = [None, Some(wrong)]
        .into_iter()
        .map(|k| {
            Link::open(
                &Side::Connect(endpoint.clone()),
                &swarm_tests::swarm_name(&swarm),
                "far",
                Duration::from_secs(60),
            )
            .unwrap()
            .with_key(k.map(|p| swarm_bridge::key::SharedKey::read(&p).unwrap()))
        })
        .collect();
    let deadline = Instant::now() + LONG_RUN;
    let mut sent = 0;
    while w.is_running() {
        for rogue in &rogues {
            let mut batch = vec![Up::Control(ControlMsg {
                session,
                command: Request::Stop.code(),
                reserved: 0,
                rate_hz: 0.0,
            })];
            rogue.send(&mut batch).unwrap();
            // Whatever the world's host publishes paces the rogues (they cannot read it).
            let _ = rogue.recv::<Down>(Duration::from_millis(20));
        }
        sent += 1;
        assert!(Instant::now() < deadline, "the run never ended");
    }
    for r in rogues {
        r.close();
    }
    let s = summary(&w.wait(Duration::from_secs(30)));
    assert!(sent > 10, "the rogues sent only {sent} batches");
    assert_eq!(
        s["trajectory_digest"],
        in_process_digest(&run).as_str(),
        "{s}"
    );
    let home = others.remove(0).wait(Duration::from_secs(30));
    let err = String::from_utf8_lossy(&home.stderr);
    assert!(err.contains("fails the shared key's check"), "{err}");
    for p in others {
        let _ = p.wait(Duration::from_secs(30));
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert_swarm_clean(&swarm);
}
