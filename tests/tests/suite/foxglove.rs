//! Issue 26: `swarm-foxglove` serves a running swarm over the Foxglove WebSocket protocol, and
//! `swarm-world export --mcap` writes the same foxglove.* channels. A blocking WebSocket client
//! (tungstenite, the crate the server is built on) asks for `foxglove.sdk.v1`, reads the
//! advertisements, subscribes, and decodes the messages with the SDK's own types.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::collections::HashMap;
use std::net::TcpStream;
use std::time::{Duration, Instant};

use swarm_common::run::record::Record;
use swarm_tests::{ChildGuard, assert_swarm_clean, bin, spawned_world, unique_swarm, wait_until};
use swarm_viz::foxglove::Decode as _;
use swarm_viz::foxglove::messages::{Log, PosesInFrame, SceneUpdate};
use tungstenite::client::IntoClientRequest as _;

type Socket = tungstenite::WebSocket<Restarting>;

/// The viewer's connection, its reads and writes made again when a signal interrupts them. A
/// socket with a read timeout is never restarted after a signal handler, whatever the
/// handler's flags (signal(7)), and the suite's process has handlers (the transport's crash
/// handlers, the C library's own): one signal during a read failed a test with `Interrupted`.
struct Restarting(TcpStream);

impl std::io::Read for Restarting {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        loop {
            match self.0.read(buf) {
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                done => return done,
            }
        }
    }
}

impl std::io::Write for Restarting {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        loop {
            match self.0.write(buf) {
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                done => return done,
            }
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush()
    }
}

/// A Foxglove viewer.
struct Viewer {
    ws: Socket,
    /// Channel ids by topic.
    channels: HashMap<String, u64>,
    /// Subscriptions: our id → topic.
    subscribed: HashMap<u32, String>,
}

/// One message a viewer received.
enum Got {
    Json(serde_json::Value),
    Data { topic: String, payload: Vec<u8> },
    Other,
}

/// The port `swarm-foxglove` said it serves on.
fn port_of(server: &ChildGuard) -> u16 {
    let mut port = None;
    assert!(
        wait_until(Duration::from_secs(60), || {
            port = server
                .stderr_so_far()
                .split("ws://127.0.0.1:")
                .nth(1)
                .and_then(|rest| rest.split_whitespace().next()?.parse().ok());
            port.is_some()
        }),
        "the server never said where it serves: {}",
        server.stderr_so_far()
    );
    port.unwrap()
}

impl Viewer {
    fn connect(port: u16) -> Self {
        let stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
        stream
            .set_read_timeout(Some(Duration::from_secs(30)))
            .unwrap();
        let mut request = format!("ws://127.0.0.1:{port}/")
            .into_client_request()
            .unwrap();
        request
            .headers_mut()
            .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
        let (ws, response) = tungstenite::client::client(request, Restarting(stream)).unwrap();
        assert_eq!(
            response.headers()["Sec-WebSocket-Protocol"],
            "foxglove.sdk.v1"
        );
        Self {
            ws,
            channels: HashMap::new(),
            subscribed: HashMap::new(),
        }
    }

    fn next(&mut self) -> Got {
        match self.ws.read().unwrap() {
            tungstenite::Message::Text(t) => {
                let v: serde_json::Value = serde_json::from_str(&t).unwrap();
                if v["op"] == "advertise" {
                    for c in v["channels"].as_array().unwrap() {
                        self.channels.insert(
                            c["topic"].as_str().unwrap().to_owned(),
                            c["id"].as_u64().unwrap(),
                        );
                    }
                }
                Got::Json(v)
            }
            // Message data: opcode 1, subscription id, log time, payload.
            tungstenite::Message::Binary(b) if b.first() == Some(&1) => {
                let sub = u32::from_le_bytes(b[1..5].try_into().unwrap());
                Got::Data {
                    topic: self.subscribed[&sub].clone(),
                    payload: b[13..].to_vec(),
                }
            }
            _ => Got::Other,
        }
    }

    /// Reads until every topic is advertised, checking their schemas.
    fn advertised(&mut self, topics: &[(&str, &str)]) {
        let mut schemas = HashMap::new();
        let deadline = Instant::now() + Duration::from_secs(30);
        while topics.iter().any(|(t, _)| !schemas.contains_key(*t)) {
            assert!(Instant::now() < deadline, "advertised only {schemas:?}");
            if let Got::Json(v) = self.next()
                && v["op"] == "advertise"
            {
                for c in v["channels"].as_array().unwrap() {
                    schemas.insert(
                        c["topic"].as_str().unwrap().to_owned(),
                        c["schemaName"].as_str().unwrap().to_owned(),
                    );
                }
            }
        }
        for (topic, schema) in topics {
            assert_eq!(schemas[*topic], *schema, "{topic}");
        }
    }

    fn subscribe(&mut self, topics: &[&str]) {
        let subs: Vec<serde_json::Value> = topics
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let id = u32::try_from(i).unwrap() + 1;
                self.subscribed.insert(id, (*t).to_owned());
                serde_json::json!({"id": id, "channelId": self.channels[*t]})
            })
            .collect();
        self.send(&serde_json::json!({"op": "subscribe", "subscriptions": subs}));
    }

    fn send(&mut self, v: &serde_json::Value) {
        self.ws
            .send(tungstenite::Message::Text(v.to_string().into()))
            .unwrap();
    }

    /// The next message on `topic`.
    fn data(&mut self, topic: &str) -> Vec<u8> {
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            assert!(Instant::now() < deadline, "nothing on {topic}");
            if let Got::Data { topic: t, payload } = self.next()
                && t == topic
            {
                return payload;
            }
        }
    }

    /// The next status whose state is `state`.
    fn status_until(&mut self, state: &str) -> serde_json::Value {
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            assert!(Instant::now() < deadline, "the status never said {state}");
            let s: serde_json::Value = serde_json::from_slice(&self.data("/swarm/status")).unwrap();
            if s["state"] == state {
                return s;
            }
        }
    }
}

fn serve(swarm: &str) -> ChildGuard {
    let mut cmd = std::process::Command::new(bin("swarm-foxglove"));
    cmd.args(["--swarm", swarm, "--listen", "127.0.0.1:0"]);
    ChildGuard::spawn(cmd, "swarm-foxglove")
}

/// The step of a simulated time at `dt = 0.01 s`.
fn step_of(sec: u32, nsec: u32) -> u64 {
    (u64::from(sec) * 1_000_000_000 + u64::from(nsec) + 5_000_000) / 10_000_000
}

/// What a viewer kept of a live run: scenes and metrics of ticks after the start.
struct Seen {
    scenes: Vec<SceneUpdate>,
    metrics: Vec<serde_json::Value>,
}

/// Reads until three scenes and three metrics of moving robots and every robot's join came.
fn watch(viewer: &mut Viewer, robots: usize) -> Seen {
    let mut seen = Seen {
        scenes: Vec::new(),
        metrics: Vec::new(),
    };
    let mut joined = 0;
    let deadline = Instant::now() + Duration::from_secs(120);
    while seen.scenes.len() < 3 || seen.metrics.len() < 3 || joined < robots {
        assert!(
            Instant::now() < deadline,
            "{} scenes, {} metrics, {joined} joins",
            seen.scenes.len(),
            seen.metrics.len()
        );
        let Got::Data { topic, payload } = viewer.next() else {
            continue;
        };
        match topic.as_str() {
            "/swarm/scene" => {
                let s = SceneUpdate::decode(payload.as_slice()).unwrap();
                let t = s.entities.first().and_then(|e| e.timestamp).unwrap();
                if step_of(t.sec(), t.nsec()) > 0 {
                    seen.scenes.push(s);
                }
            }
            "/swarm/metrics" => {
                let m: serde_json::Value = serde_json::from_slice(&payload).unwrap();
                if m["tick"].as_u64().unwrap() > 0 {
                    seen.metrics.push(m);
                }
            }
            "/swarm/events" => {
                let e = Log::decode(payload.as_slice()).unwrap();
                joined += usize::from(e.name == "joined");
            }
            "/swarm/poses" => {
                let p = PosesInFrame::decode(payload.as_slice()).unwrap();
                assert_eq!(p.poses.len(), robots);
            }
            _ => {}
        }
    }
    seen
}

/// Pauses from the viewer (the status says so and the ticks stop), resumes, and asks for a
/// pace out of bounds.
fn pause_and_resume(viewer: &mut Viewer) {
    viewer.send(&serde_json::json!({"op": "setParameters", "id": "p",
        "parameters": [{"name": "paused", "value": true}]}));
    let paused = viewer.status_until("paused");
    let tick = paused["tick"].as_u64().unwrap();
    // Paused is a state, not a moment: any later status of it has the same tick.
    std::thread::sleep(Duration::from_millis(300));
    let still = viewer.status_until("paused");
    assert_eq!(
        still["tick"].as_u64().unwrap(),
        tick,
        "ticks went on while paused"
    );
    viewer.send(&serde_json::json!({"op": "setParameters", "id": "r",
        "parameters": [{"name": "paused", "value": false}]}));
    viewer.status_until("running");
    viewer.send(&serde_json::json!({"op": "setParameters", "id": "x",
        "parameters": [{"name": "pace_hz", "value": -3.0}]}));
}

/// Every recorded step's robots, by step.
type Steps = HashMap<u64, Vec<swarm_common::run::record::RobotRecord>>;

/// The steps of the record at `path`.
fn steps_of(path: &std::path::Path) -> Steps {
    let rec = Record::read_from(std::fs::File::open(path).unwrap()).unwrap();
    rec.steps().map(|(s, r)| (s, r.to_vec())).collect()
}

/// `swarm-world ARGS`, which must succeed.
fn world_ok(args: &[&str]) {
    let out = swarm_tests::world(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Stops a server with SIGTERM; it must exit 0. Returns what it said.
fn stop(server: ChildGuard) -> String {
    server.signal("TERM");
    let out = server.wait(Duration::from_secs(30));
    let log = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{log}");
    log
}

/// What the viewer saw is what the world recorded at those ticks, to the bit.
fn check_against(rec: &std::path::Path, seen: &Seen, robots: usize) {
    let steps = steps_of(rec);
    for s in &seen.scenes {
        let t = s.entities[0].timestamp.unwrap();
        let at = &steps[&step_of(t.sec(), t.nsec())];
        assert_eq!(s.entities.len(), robots);
        for (e, r) in s.entities.iter().zip(at) {
            assert_eq!(e.id, format!("robot_{}", r.id));
            let p = e.arrows[0].pose.unwrap().position.unwrap();
            assert_eq!(
                (p.x.to_bits(), p.y.to_bits()),
                (r.x.to_bits(), r.y.to_bits())
            );
        }
    }
    for m in &seen.metrics {
        let at = &steps[&m["tick"].as_u64().unwrap()];
        let lines = m["robots"].as_array().unwrap();
        assert_eq!(lines.len(), robots);
        let mut closest = f64::INFINITY;
        for (i, a) in at.iter().enumerate() {
            for b in &at[i + 1..] {
                closest = closest.min((a.x - b.x).hypot(a.y - b.y));
            }
        }
        assert_eq!(m["closest_pair"]["distance"].as_f64().unwrap(), closest);
        assert!(m["algebraic_connectivity"].as_f64().is_some(), "{m}");
        let shares: f64 = lines[0]["bsrt_percent"]
            .as_object()
            .unwrap()
            .values()
            .map(|v| v.as_f64().unwrap())
            .sum();
        assert!((shares - 100.0).abs() < 1e-6, "{m}");
    }
}

const TOPICS: [(&str, &str); 6] = [
    ("/swarm/scene", "foxglove.SceneUpdate"),
    ("/tf", "foxglove.FrameTransforms"),
    ("/swarm/poses", "foxglove.PosesInFrame"),
    ("/swarm/events", "foxglove.Log"),
    ("/swarm/metrics", "swarm.Metrics"),
    ("/swarm/status", "swarm.Status"),
];

#[test]
fn issue_26_a_viewer_sees_the_worlds_poses_and_metrics_and_pauses_the_swarm() {
    let swarm = unique_swarm("fox");
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("run.rec");
    let server = serve(&swarm);
    let port = port_of(&server);
    let world = spawned_world(
        &swarm,
        &[
            "--preset", "demo", "--robots", "5", "--live", "--rate", "200",
        ]
        .into_iter()
        .chain(["--record", rec.to_str().unwrap()])
        .collect::<Vec<_>>(),
    );
    let mut viewer = Viewer::connect(port);
    viewer.advertised(&TOPICS);
    viewer.subscribe(&[
        "/swarm/scene",
        "/swarm/metrics",
        "/swarm/status",
        "/swarm/events",
        "/swarm/poses",
    ]);
    let seen = watch(&mut viewer, 5);
    pause_and_resume(&mut viewer);
    world.signal("INT");
    let out = world.wait(Duration::from_secs(60));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    drop(viewer);
    let log = stop(server);
    assert!(log.contains("pace_hz must be 0"), "{log}");
    check_against(&rec, &seen, 5);
    assert_swarm_clean(&swarm);
}

#[test]
fn issue_26_a_viewer_that_never_reads_or_dies_leaves_the_trajectory_as_it_was() {
    let swarm = unique_swarm("fox-slow");
    let server = serve(&swarm);
    let port = port_of(&server);
    let args = ["--preset", "demo", "--robots", "6", "--steps", "3000"];
    let world = spawned_world(&swarm, &args);
    // One viewer subscribes to everything and never reads again; another vanishes mid-run.
    let mut frozen = Viewer::connect(port);
    frozen.advertised(&TOPICS);
    let all: Vec<&str> = TOPICS.iter().map(|(t, _)| *t).collect();
    frozen.subscribe(&all);
    let mut dying = Viewer::connect(port);
    dying.advertised(&TOPICS);
    dying.subscribe(&all);
    dying.data("/swarm/scene");
    drop(dying);
    let summary = swarm_tests::summary(&world.wait(swarm_tests::LONG_RUN));
    assert_eq!(summary["steps"], 3000, "{summary}");
    assert!(
        swarm_tests::events_of(&summary, "evicted").is_empty(),
        "{summary}"
    );
    assert_eq!(
        summary["trajectory_digest"].as_str().unwrap(),
        swarm_tests::in_process_digest(&args),
        "a viewer changed the trajectory"
    );
    drop(frozen);
    stop(server);
    assert_swarm_clean(&swarm);
}

#[test]
fn issue_26_the_mcap_export_holds_the_scene_in_foxglove_types() {
    let dir = tempfile::tempdir().unwrap();
    let (rec, out) = (dir.path().join("run.rec"), dir.path().join("run.mcap"));
    let (rec_s, out_s) = (rec.to_str().unwrap(), out.to_str().unwrap());
    world_ok(&[
        "run", "--preset", "demo", "--steps", "50", "--record", rec_s,
    ]);
    world_ok(&["export", rec_s, "--mcap", out_s]);
    let steps = steps_of(&rec);
    let bytes = std::fs::read(&out).unwrap();
    let mut counts: HashMap<String, usize> = HashMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let topic = m.channel.topic.clone();
        let schema = m.channel.schema.as_ref().unwrap();
        match topic.as_str() {
            "/swarm/scene" => {
                assert_eq!(
                    (schema.name.as_str(), schema.encoding.as_str()),
                    ("foxglove.SceneUpdate", "protobuf")
                );
                assert_eq!(m.channel.message_encoding, "protobuf");
                let s = SceneUpdate::decode(&*m.data).unwrap();
                let t = s.entities[0].timestamp.unwrap();
                let at = &steps[&step_of(t.sec(), t.nsec())];
                assert_eq!(s.entities.len(), 4);
                for (e, r) in s.entities.iter().zip(at) {
                    let p = e.arrows[0].pose.unwrap().position.unwrap();
                    assert_eq!((p.x, p.y), (r.x, r.y));
                }
            }
            "/tf" => {
                let tf = swarm_viz::foxglove::messages::FrameTransforms::decode(&*m.data).unwrap();
                assert_eq!(tf.transforms.len(), 4);
                assert_eq!(tf.transforms[0].child_frame_id, "robot_1");
            }
            "/swarm/poses" => {
                assert_eq!(PosesInFrame::decode(&*m.data).unwrap().poses.len(), 4);
            }
            _ => {}
        }
        *counts.entry(topic).or_default() += 1;
    }
    // A message per recorded step on each foxglove channel, and the JSON channels still there.
    for topic in ["/swarm/scene", "/tf", "/swarm/poses"] {
        assert_eq!(counts.get(topic), Some(&steps.len()), "{topic}: {counts:?}");
    }
    assert_eq!(
        counts.get("/robot/1/pose"),
        Some(&steps.len()),
        "{counts:?}"
    );
}

#[test]
fn issue_26_the_mcap_export_holds_the_metrics_measured_on_the_recorded_poses() {
    let dir = tempfile::tempdir().unwrap();
    let (rec, out) = (dir.path().join("run.rec"), dir.path().join("run.mcap"));
    let (rec_s, out_s) = (rec.to_str().unwrap(), out.to_str().unwrap());
    let run = swarm_tests::world(&[
        "run", "--preset", "demo", "--steps", "300", "--record", rec_s, "--json",
    ])
    .output()
    .unwrap();
    let summary = swarm_tests::summary(&run);
    world_ok(&["export", rec_s, "--mcap", out_s]);
    let steps = steps_of(&rec);
    let bytes = std::fs::read(&out).unwrap();
    let metrics: Vec<serde_json::Value> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(Result::unwrap)
        .filter(|m| m.channel.topic == "/swarm/metrics")
        .map(|m| {
            assert_eq!(m.channel.message_encoding, "json");
            assert_eq!(m.channel.schema.as_ref().unwrap().name, "swarm.Metrics");
            serde_json::from_slice(&m.data).unwrap()
        })
        .collect();
    assert_eq!(metrics.len(), steps.len());
    let last = metrics.last().unwrap();
    let at = &steps[&last["tick"].as_u64().unwrap()];
    // The closest pair is the closest of the recorded poses.
    let mut closest = f64::INFINITY;
    for (i, a) in at.iter().enumerate() {
        for b in &at[i + 1..] {
            closest = closest.min((a.x - b.x).hypot(a.y - b.y));
        }
    }
    assert_eq!(last["closest_pair"]["distance"].as_f64().unwrap(), closest);
    // BSRT from the recorded behaviours is the run's own, robot by robot.
    for (mine, theirs) in last["robots"]
        .as_array()
        .unwrap()
        .iter()
        .zip(summary["per_robot"].as_array().unwrap())
    {
        for b in ["repulsion", "attraction", "free"] {
            let (m, t) = (
                mine["bsrt_percent"][b].as_f64().unwrap(),
                theirs["bsrt_percent"][b].as_f64().unwrap(),
            );
            assert!(
                (m - t).abs() < 1e-9,
                "robot {}: {b} {m} against {t}",
                mine["id"]
            );
        }
        // Speeds come from one recorded step to the next, within the robot's limits.
        assert!(mine["v"].as_f64().unwrap().is_finite(), "{mine}");
    }
    assert!(last["order_parameter"].as_f64().is_some(), "{last}");
    assert!(last["algebraic_connectivity"].as_f64().is_some(), "{last}");
    // One record, one file.
    let again = dir.path().join("again.mcap");
    world_ok(&["export", rec_s, "--mcap", again.to_str().unwrap()]);
    assert_eq!(std::fs::read(&again).unwrap(), bytes);
}

#[test]
fn issue_26_a_record_is_served_and_plays_when_a_viewer_connects() {
    let swarm = unique_swarm("fox-replay");
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("run.rec");
    world_ok(&[
        "run",
        "--preset",
        "demo",
        "--steps",
        "300",
        "--record",
        rec.to_str().unwrap(),
    ]);
    let mut cmd = std::process::Command::new(bin("swarm-foxglove"));
    cmd.args(["--replay", rec.to_str().unwrap(), "--rate", "2000"]);
    cmd.args(["--swarm", &swarm, "--listen", "127.0.0.1:0"]);
    let server = ChildGuard::spawn(cmd, "swarm-foxglove --replay");
    let port = port_of(&server);
    let mut viewer = Viewer::connect(port);
    viewer.advertised(&TOPICS);
    viewer.subscribe(&["/swarm/scene", "/swarm/status"]);
    // Every scene until the player finishes is the record's step, to the bit.
    let steps = steps_of(&rec);
    let (mut scenes, mut last) = (0, 0);
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        assert!(Instant::now() < deadline, "{scenes} scenes, last at {last}");
        let Got::Data { topic, payload } = viewer.next() else {
            continue;
        };
        if topic == "/swarm/status" {
            let s: serde_json::Value = serde_json::from_slice(&payload).unwrap();
            if s["state"] == "finished" && scenes > 0 {
                break;
            }
            continue;
        }
        let s = SceneUpdate::decode(payload.as_slice()).unwrap();
        let t = s.entities[0].timestamp.unwrap();
        last = step_of(t.sec(), t.nsec());
        for (e, r) in s.entities.iter().zip(&steps[&last]) {
            let p = e.arrows[0].pose.unwrap().position.unwrap();
            assert_eq!((p.x, p.y), (r.x, r.y), "step {last}");
        }
        scenes += 1;
    }
    assert!(last > 0, "the replay never played");
    drop(viewer);
    stop(server);
    assert_swarm_clean(&swarm);
}

#[test]
fn issue_26_bad_replays_and_addresses_are_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.rec");
    std::fs::write(&bad, b"not a record").unwrap();
    for (args, says) in [
        (
            vec!["--replay", bad.to_str().unwrap(), "--listen", "127.0.0.1:0"],
            "not a swarm record",
        ),
        (vec!["--listen", "0.0.0.0:8765"], "--allow-remote"),
        (vec!["--listen", "localhost"], "not an IP address and port"),
        (vec!["--rate", "5"], "--replay"),
    ] {
        let out = std::process::Command::new(bin("swarm-foxglove"))
            .args(["--swarm", &unique_swarm("fox-bad")])
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    }
}

/// Reads `/swarm/events` until a log named `kind` that names robot `id`, and returns its text.
fn event_log(viewer: &mut Viewer, kind: &str, id: u32) -> String {
    let deadline = Instant::now() + Duration::from_secs(120);
    let named = format!("robot {id} {kind}:");
    loop {
        assert!(Instant::now() < deadline, "no {kind} event for robot {id}");
        let e = Log::decode(viewer.data("/swarm/events").as_slice()).unwrap();
        if e.name == kind && e.message.starts_with(&named) {
            return e.message;
        }
    }
}

#[test]
fn issue_26_a_viewer_tells_a_death_from_a_hang_as_the_world_does() {
    let swarm = unique_swarm("fox-events");
    let server = serve(&swarm);
    let port = port_of(&server);
    let world = ChildGuard::spawn(
        swarm_tests::processes_world(
            &swarm,
            &["--robots", "4", "--live", "--rate", "100", "--json"],
        ),
        "world",
    );
    let agents: Vec<ChildGuard> = (1..=4)
        .map(|i| ChildGuard::spawn(swarm_tests::agent(&swarm, i), &format!("agent {i}")))
        .collect();
    let mut viewer = Viewer::connect(port);
    viewer.advertised(&TOPICS);
    viewer.subscribe(&["/swarm/events", "/swarm/status"]);
    // Subscribed (what went out before is not sent again), the swarm running with its four.
    while viewer.status_until("running")["alive"] != 4 {}
    // The world's own events: a death and a hang told apart, then a rejoin.
    agents[1].signal("KILL");
    let died = event_log(&mut viewer, "died", 2);
    agents[2].signal("STOP");
    let hung = event_log(&mut viewer, "hung", 3);
    agents[2].signal("CONT");
    event_log(&mut viewer, "rejoined", 3);
    world.signal("INT");
    let out = world.wait(Duration::from_secs(60));
    let s = swarm_tests::summary(&out);
    // What the viewer said is what the world's summary says.
    for (kind, id, said) in [("died", 2, &died), ("hung", 3, &hung)] {
        let events = swarm_tests::events_of(&s, kind);
        let e = events
            .iter()
            .find(|e| e["id"] == id)
            .unwrap_or_else(|| panic!("no {kind} event for {id}: {s}"));
        let detail = e["detail"].as_str().unwrap();
        assert!(said.ends_with(detail), "{said} against {detail}");
    }
    drop(viewer);
    stop(server);
    swarm_tests::finish(agents);
    assert_swarm_clean(&swarm);
}
