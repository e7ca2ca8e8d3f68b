//! Ticks per second of the multi-process lockstep against a bare iceoryx2 barrier measured in
//! the same run: the world notifies N processes, each reads its peers' poses, publishes one
//! sample and notifies back (research/iceoryx2.md §6.2 measured about 14k, 3k and 250–340
//! ticks/s for a bare mesh at N = 4, 16, 64 on this machine kind).
//!
//! `scripts/bench.sh` builds the release binaries and runs this; alone:
//! `cargo build --release -p swarm-world -p swarm-agent && cargo bench -p swarm-tests --bench lockstep`.
//! The bench re-executes itself as the bare barrier's agents (`--bare-agent`).

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use iceoryx2::port::update_connections::UpdateConnections as _;
use iceoryx2::prelude::*;
use swarm_ipc::wire::PoseMsg;

const STOP: usize = 0;

fn names(swarm: &str) -> (ServiceName, ServiceName, ServiceName) {
    let n = |s: String| ServiceName::new(&s).expect("valid name");
    (
        n(format!("bench/{swarm}/pose")),
        n(format!("bench/{swarm}/wake")),
        n(format!("bench/{swarm}/done")),
    )
}

fn node() -> Node<ipc::Service> {
    NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .expect("node")
}

/// One bare agent: wake → drain peers → publish → notify.
fn bare_agent(swarm: &str, id: usize) {
    let node = node();
    let (pose, wake, done) = names(swarm);
    let pose = node
        .service_builder(&pose)
        .publish_subscribe::<PoseMsg>()
        .open()
        .expect("pose");
    let publisher = pose.publisher_builder().create().expect("publisher");
    let subscriber = pose.subscriber_builder().create().expect("subscriber");
    let listener = node
        .service_builder(&wake)
        .event()
        .open()
        .expect("wake")
        .listener_builder()
        .create()
        .expect("listener");
    let notifier = node
        .service_builder(&done)
        .event()
        .open()
        .expect("done")
        .notifier_builder()
        .default_event_id(EventId::new(id))
        .create()
        .expect("notifier");
    // Joined: one notification before the first tick.
    let _ = publisher.update_connections();
    notifier.notify().expect("notify");
    let mut step = 0u64;
    loop {
        let mut stop = false;
        let mut woke = false;
        listener
            .timed_wait(
                |a| {
                    woke = true;
                    stop |= a.id.as_value() == STOP;
                },
                Duration::from_secs(5),
            )
            .expect("wait");
        if stop {
            return;
        }
        if !woke {
            continue;
        }
        let mut seen = 0u64;
        while let Some(s) = subscriber.receive().expect("receive") {
            seen += s.step;
        }
        std::hint::black_box(seen);
        step += 1;
        let msg = PoseMsg {
            step,
            id: u32::try_from(id).expect("id"),
            ..PoseMsg::default()
        };
        publisher
            .loan_uninit()
            .expect("loan")
            .write_payload(msg)
            .send()
            .expect("send");
        notifier.notify().expect("notify");
    }
}

/// The bare barrier's world: ticks/s over `ticks` ticks with `n` agents.
fn bare_barrier(n: usize, ticks: u64) -> f64 {
    let swarm = format!("bare{}-{n}", std::process::id());
    let node = node();
    let (pose_name, wake_name, done_name) = names(&swarm);
    let pose = node
        .service_builder(&pose_name)
        .publish_subscribe::<PoseMsg>()
        .max_publishers(n + 2)
        .max_subscribers(n + 4)
        .max_nodes(n + 4)
        .subscriber_max_buffer_size(4)
        .create()
        .expect("pose");
    let subscriber = pose.subscriber_builder().create().expect("subscriber");
    let wake = node
        .service_builder(&wake_name)
        .event()
        .max_listeners(n + 4)
        .max_nodes(n + 4)
        .create()
        .expect("wake")
        .notifier_builder()
        .create()
        .expect("notifier");
    let done = node
        .service_builder(&done_name)
        .event()
        .max_notifiers(n + 4)
        .max_nodes(n + 4)
        .event_id_max_value(n + 1)
        .create()
        .expect("done")
        .listener_builder()
        .create()
        .expect("listener");
    let exe = std::env::current_exe().expect("bench exe");
    let mut children: Vec<Child> = (1..=n)
        .map(|id| {
            Command::new(&exe)
                .args(["--bare-agent", &swarm, &id.to_string()])
                .stdin(Stdio::null())
                .spawn()
                .expect("spawn bare agent")
        })
        .collect();
    let mut seen = vec![0u64; n + 1];
    let mut wait_round = |target: u64| {
        let deadline = Instant::now() + Duration::from_secs(30);
        while seen[1..].iter().any(|&c| c < target) {
            assert!(Instant::now() < deadline, "bare agents stopped answering");
            done.timed_wait(|a| seen[a.id.as_value()] += 1, Duration::from_millis(100))
                .expect("wait");
        }
    };
    wait_round(1);
    let start = Instant::now();
    for k in 0..ticks {
        wake.notify_with_custom_event_id(EventId::new(1))
            .expect("wake");
        wait_round(k + 2);
        while subscriber.receive().expect("receive").is_some() {}
    }
    let rate = ticks as f64 / start.elapsed().as_secs_f64();
    wake.notify_with_custom_event_id(EventId::new(STOP))
        .expect("stop");
    for c in &mut children {
        let _ = c.wait();
    }
    rate
}

fn release_bin(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("bench exe");
    exe.parent()
        .and_then(|d| d.parent())
        .expect("target dir")
        .join(name)
}

/// The project's lockstep: steps/s that `swarm-world --backend processes` reports.
fn project(n: usize, ticks: u64, topology: &str) -> f64 {
    let out = Command::new(release_bin("swarm-world"))
        .args([
            "run",
            "--backend",
            "processes",
            "--spawn-agents",
            "--json",
            "--topology",
            topology,
        ])
        .args([
            "--robots",
            &n.to_string(),
            "--steps",
            &ticks.to_string(),
            "--tick-deadline-ms",
            "5000",
        ])
        .args([
            "--swarm",
            &format!("bench{}-{n}-{topology}", std::process::id()),
        ])
        .output()
        .expect(
            "swarm-world runs (build it with cargo build --release -p swarm-world -p swarm-agent)",
        );
    assert!(
        out.status.success(),
        "swarm-world failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let key = "\"steps_per_second\":";
    let at = text.find(key).expect("steps_per_second in the summary") + key.len();
    text[at..]
        .split([',', '}'])
        .next()
        .and_then(|v| v.trim().parse().ok())
        .expect("a number")
}

/// Best of the repetitions: on a 2-core machine running N + 1 processes, interference only
/// ever slows a run down, so the fastest run is the least disturbed one.
fn best(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    set_log_level(LogLevel::Fatal);
    if args.get(1).map(String::as_str) == Some("--bare-agent") {
        bare_agent(&args[2], args[3].parse().expect("id"));
        return;
    }
    set_log_level(LogLevel::Fatal);
    let quick = !args.iter().any(|a| a == "--bench");
    if !release_bin("swarm-agent").is_file() {
        eprintln!("lockstep bench: build the binaries first (scripts/bench.sh does)");
        return;
    }
    let reps = if quick { 1 } else { 5 };
    println!(
        "lockstep ticks/s: the project's world + N swarm-agent processes against a bare iceoryx2 barrier"
    );
    println!(
        "(best of {reps}, interleaved; bare = notify N, each reads peers, publishes one sample, notifies back)"
    );
    println!(
        "{:>5} {:>8} {:>12} {:>12} {:>8} {:>12} {:>8}",
        "N", "ticks", "bare mesh", "ours mesh", "ratio", "ours relay", "ratio"
    );
    // SWARM_BENCH_N=16 runs one size only (for profiling).
    let only: Option<usize> = std::env::var("SWARM_BENCH_N")
        .ok()
        .and_then(|v| v.parse().ok());
    for (n, ticks) in [(4usize, 20_000u64), (16, 5_000), (64, 500)] {
        if only.is_some_and(|o| o != n) {
            continue;
        }
        let ticks = if quick { ticks / 20 } else { ticks };
        let mut bare = Vec::new();
        let mut mesh = Vec::new();
        let mut relay = Vec::new();
        for _ in 0..reps {
            bare.push(bare_barrier(n, ticks));
            mesh.push(project(n, ticks, "mesh"));
            relay.push(project(n, ticks, "relay"));
        }
        let (b, m, r) = (best(&bare), best(&mesh), best(&relay));
        println!(
            "{n:>5} {ticks:>8} {b:>12.0} {m:>12.0} {:>7.0}% {r:>12.0} {:>7.0}%",
            100.0 * m / b,
            100.0 * r / b
        );
    }
}
