//! The scaling table: ticks per second of the multi-process lockstep at N = 4 … 1,024 in both
//! topologies, each against floors measured in the same run, with what the world reports of
//! its cost (start-up, CPU per tick of the world and of one agent, an agent's memory and file
//! descriptors, files in `/dev/shm`).
//!
//! The floors: a bare iceoryx2 barrier of the same topology (the world notifies N processes on
//! an iceoryx2 event; each reads the poses, from every peer's publisher or from one snapshot,
//! publishes one sample and notifies back), and for the relay the bare doorbell star
//! (`lockstep/doorbell.rs`): the project's own doorbell and services with no model, the
//! cheapest relay lockstep this machine runs. The ratio is ours over the faster floor.
//!
//! `scripts/bench.sh lockstep` builds the release binaries and runs this; alone:
//! `cargo build --release -p swarm-world -p swarm-agent && cargo bench -p swarm-tests --bench lockstep`.
//! The bench re-executes itself as the bare barrier's agents (`--bare-agent`).

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use iceoryx2::port::update_connections::UpdateConnections as _;
use iceoryx2::prelude::*;
use swarm_ipc::wire::PoseMsg;

#[path = "lockstep/doorbell.rs"]
mod doorbell;

const STOP: usize = 0;

fn names(swarm: &str) -> (ServiceName, ServiceName, ServiceName, ServiceName) {
    let n = |s: String| ServiceName::new(&s).expect("valid name");
    (
        n(format!("bench/{swarm}/pose")),
        n(format!("bench/{swarm}/wake")),
        n(format!("bench/{swarm}/done")),
        n(format!("bench/{swarm}/snapshot")),
    )
}

/// Where a bare agent reads the poses from.
enum PosesIn {
    Mesh(iceoryx2::port::subscriber::Subscriber<ipc::Service, PoseMsg, ()>),
    Star(iceoryx2::port::subscriber::Subscriber<ipc::Service, [PoseMsg], ()>),
}

/// The iceoryx2 world of the floors: one of their own, as every swarm has (its files go with
/// the bench's last process).
const FLOORS: &str = "floors";

/// The floors' file prefix: `fl` and their generation's tag. iceoryx2 makes an event listener
/// as a unix socket in the root directory named by the prefix and a listener id of up to 39
/// digits; with a swarm's own prefix that path passes the 108 bytes a socket's name may have
/// (the project's swarms make no iceoryx2 events: they ring the doorbell).
fn floors_prefix(config: &iceoryx2::config::Config) -> String {
    let prefix = String::from_utf8_lossy(config.global.prefix.as_bytes()).into_owned();
    let tag = prefix.rsplit('_').nth(1).unwrap_or_default();
    format!("fl{tag}_")
}

/// A node with iceoryx2's dead-node scans off, as the project's own agents have them: with the
/// scans, 1,024 bare agents starting together spend minutes scanning each other.
fn node() -> Node<ipc::Service> {
    let (mut config, entered) =
        swarm_ipc::domain::enter(&swarm_tests::swarm_name(FLOORS)).expect("a configuration");
    let prefix = floors_prefix(&config);
    config.global.prefix = FileName::new(prefix.as_bytes()).expect("a file name");
    config.global.node.cleanup_dead_nodes_on_creation = false;
    config.global.node.cleanup_dead_nodes_on_destruction = false;
    config.global.service.cleanup_dead_nodes_on_open = false;
    let builder = NodeBuilder::new()
        .config(&config)
        .signal_handling_mode(SignalHandlingMode::Disabled);
    let node = swarm_ipc::node::create_node(&builder).expect("node");
    drop(entered);
    node
}

/// One bare agent: wake → drain peers → publish → notify.
fn bare_agent(swarm: &str, id: usize, star: bool) {
    let node = node();
    let (pose, wake, done, snapshot) = names(swarm);
    let pose = node
        .service_builder(&pose)
        .publish_subscribe::<PoseMsg>()
        .open()
        .expect("pose");
    let publisher = pose.publisher_builder().create().expect("publisher");
    let poses_in = if star {
        PosesIn::Star(
            node.service_builder(&snapshot)
                .publish_subscribe::<[PoseMsg]>()
                .open()
                .expect("snapshot")
                .subscriber_builder()
                .create()
                .expect("subscriber"),
        )
    } else {
        PosesIn::Mesh(pose.subscriber_builder().create().expect("subscriber"))
    };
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
        match &poses_in {
            PosesIn::Mesh(sub) => {
                while let Some(s) = sub.receive().expect("receive") {
                    seen += s.step;
                }
            }
            PosesIn::Star(sub) => {
                while let Some(s) = sub.receive().expect("receive") {
                    seen += s.payload().iter().map(|p| p.step).sum::<u64>();
                }
            }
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
fn bare_barrier(n: usize, ticks: u64, star: bool) -> f64 {
    let swarm = format!("bare{}-{n}-{star}", std::process::id());
    let node = node();
    let (pose_name, wake_name, done_name, snapshot_name) = names(&swarm);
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
    let snapshot = star.then(|| {
        node.service_builder(&snapshot_name)
            .publish_subscribe::<[PoseMsg]>()
            .max_subscribers(n + 4)
            .max_nodes(n + 4)
            .subscriber_max_buffer_size(2)
            .create()
            .expect("snapshot")
            .publisher_builder()
            .initial_max_slice_len(n)
            .create()
            .expect("snapshot publisher")
    });
    let mut poses = vec![PoseMsg::default(); n];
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
                .args([
                    "--bare-agent",
                    &swarm,
                    &id.to_string(),
                    if star { "star" } else { "mesh" },
                ])
                .stdin(Stdio::null())
                .spawn()
                .expect("spawn bare agent")
        })
        .collect();
    let mut seen = vec![0u64; n + 1];
    let mut wait_round = |target: u64| {
        let deadline = Instant::now() + Duration::from_secs(120);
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
        while let Some(s) = subscriber.receive().expect("receive") {
            if let Some(slot) = poses.get_mut(s.id as usize - 1) {
                *slot = *s;
            }
        }
        if let Some(p) = &snapshot {
            p.loan_slice_uninit(n)
                .expect("loan")
                .write_from_slice(&poses)
                .send()
                .expect("send");
        }
    }
    let rate = ticks as f64 / start.elapsed().as_secs_f64();
    wake.notify_with_custom_event_id(EventId::new(STOP))
        .expect("stop");
    for c in &mut children {
        let _ = c.wait();
    }
    rate
}

/// The project's lockstep: the summary `swarm-world --backend processes --json` prints.
fn project(n: usize, ticks: u64, topology: &str) -> serde_json::Value {
    let out = Command::new(swarm_tests::bin_dir().join("swarm-world"))
        .args([
            "run",
            "--backend",
            "processes",
            "--spawn-agents",
            "--json",
            "--topology",
            topology,
        ])
        .args(["--robots", &n.to_string(), "--steps", &ticks.to_string()])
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
    serde_json::from_slice(&out.stdout).expect("one JSON summary")
}

/// Best of the repetitions: on a 2-core machine running N + 1 processes, interference only
/// ever slows a run down, so the fastest run is the least disturbed one.
fn best(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

/// The sizes, with the ticks each topology runs (bounded so a size takes seconds, not minutes;
/// 0: not run — a 1,024-robot mesh is a million connections).
const SIZES: [(usize, u64, u64); 6] = [
    (4, 20_000, 20_000),
    (16, 5_000, 5_000),
    (64, 500, 2_000),
    (128, 100, 600),
    (256, 30, 300),
    (1_024, 0, 100),
];

fn main() {
    let args: Vec<String> = std::env::args().collect();
    set_log_level(LogLevel::Fatal);
    if args.get(1).map(String::as_str) == Some("--doorbell-agent") {
        doorbell::agent(&args[2], args[3].parse().expect("id"));
        return;
    }
    if args.get(1).map(String::as_str) == Some("--bare-agent") {
        bare_agent(
            &args[2],
            args[3].parse().expect("id"),
            args.get(4).is_some_and(|t| t == "star"),
        );
        return;
    }
    let quick = !args.iter().any(|a| a == "--bench");
    if !swarm_tests::bin_dir().join("swarm-agent").is_file() {
        eprintln!("lockstep bench: build the binaries first (scripts/bench.sh does)");
        return;
    }
    let reps = if quick { 1 } else { 3 };
    println!(
        "lockstep scaling: the project's world + N swarm-agent processes against two floors: a bare iceoryx2 barrier of the same topology, and (relay) the bare doorbell star"
    );
    println!(
        "(best of {reps}; ratio = ours / the faster floor in the same run; CPU in ms per tick; start = command to first tick)"
    );
    println!(
        "{:>5} {:>6} {:>7} {:>9} {:>9} {:>9} {:>6} {:>7} {:>8} {:>9} {:>8} {:>5} {:>6}",
        "N",
        "topo",
        "ticks",
        "iox2 t/s",
        "bell t/s",
        "ours t/s",
        "ratio",
        "start s",
        "world ms",
        "agent ms",
        "RSS KiB",
        "fds",
        "shm"
    );
    // SWARM_BENCH_N=16 runs one size only (for profiling).
    let only: Option<usize> = std::env::var("SWARM_BENCH_N")
        .ok()
        .and_then(|v| v.parse().ok());
    for (n, mesh_ticks, relay_ticks) in SIZES {
        if only.is_some_and(|o| o != n) {
            continue;
        }
        for (topology, ticks) in [("mesh", mesh_ticks), ("relay", relay_ticks)] {
            if ticks == 0 {
                println!("{n:>5} {topology:>6}  not run (N² connections)");
                continue;
            }
            let ticks = if quick { (ticks / 10).max(10) } else { ticks };
            let relay = topology == "relay";
            let (mut bare, mut bell, mut ours, mut last) =
                (Vec::new(), Vec::new(), Vec::new(), None);
            for _ in 0..reps {
                bare.push(bare_barrier(n, ticks, relay));
                if relay {
                    bell.push(doorbell::star(n, ticks));
                }
                let s = project(n, ticks, topology);
                ours.push(s["steps_per_second"].as_f64().unwrap_or(0.0));
                last = Some(s);
            }
            let (b, d, o) = (best(&bare), best(&bell), best(&ours));
            let r = &last.expect("one run")["resources"];
            let f = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
            let bell_col = if relay {
                format!("{d:>9.0}")
            } else {
                format!("{:>9}", "-")
            };
            println!(
                "{n:>5} {topology:>6} {ticks:>7} {b:>9.0} {bell_col} {o:>9.0} {:>5.0}% {:>7.2} {:>8.3} {:>9.4} {:>8.0} {:>5.0} {:>6.0}",
                100.0 * o / b.max(d),
                f("startup_seconds"),
                f("world_cpu_ms_per_tick"),
                f("agent_cpu_ms_per_tick"),
                f("agent_rss_kib"),
                f("agent_fds"),
                f("shm_files"),
            );
        }
    }
    remove_floors_remains();
}

/// Removes what iceoryx2 leaves of the floors' world once their processes are gone: under
/// their own prefix in /dev/shm (the node counter, which iceoryx2 never removes), then the
/// swarm's.
fn remove_floors_remains() {
    if let Ok((config, entered)) = swarm_ipc::domain::enter(&swarm_tests::swarm_name(FLOORS)) {
        let prefix = floors_prefix(&config);
        drop(entered);
        for entry in std::fs::read_dir("/dev/shm")
            .into_iter()
            .flatten()
            .flatten()
        {
            if entry.file_name().to_string_lossy().starts_with(&prefix) {
                let _ = std::fs::remove_file(entry.path());
            }
        }
    }
    let _ = swarm_ipc::clean::inspect(&swarm_tests::swarm_name(FLOORS), true);
}
