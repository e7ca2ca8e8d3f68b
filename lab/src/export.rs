//! `swarm-world export RECORD --csv FILE --mcap FILE`: a record as CSV (one row per robot per
//! step; doubles round-trip, so the CSV gives the run's digest) and as MCAP, the robotics log
//! format Foxglove and Rerun open.

use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::Path;

use anyhow::Context as _;
use swarm_common::model::id::RobotId;
use swarm_common::model::state::Behaviour;
use swarm_common::run::config::Config;
use swarm_common::run::record::{FrameRef, Record, RobotRecord};
use swarm_common::usage::UsageError;

/// Writes `rec` as CSV, one row per robot per step; returns the digest of what was written.
/// Doubles are printed in Rust's shortest round-trip form, so the CSV gives the same digest.
pub fn export_csv(rec: &Record, path: &Path) -> anyhow::Result<String> {
    let two_state = rec.validate().map_err(|e| UsageError(e.to_string()))?.model
        == swarm_common::run::config::Model::Pair;
    swarm_common::usage::check_output_file(path, "CSV export")?;
    let file = File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut out = BufWriter::new(file);
    let io = |e: std::io::Error| anyhow::anyhow!("cannot write {}: {e}", path.display());
    writeln!(out, "step,id,x,y,theta,state,behaviour").map_err(io)?;
    for (step, robots) in rec.steps() {
        for r in robots {
            let b = Behaviour::from_index(r.behaviour).unwrap_or(Behaviour::Free);
            writeln!(
                out,
                "{step},{},{:?},{:?},{:?},{},{}",
                r.id,
                r.x,
                r.y,
                r.theta,
                b.dissertation_code(two_state),
                b.name()
            )
            .map_err(io)?;
        }
    }
    out.flush().map_err(io)?;
    Ok(rec.digest().hex())
}

/// The MCAP file an export writes: its channels, and its messages numbered in file order.
pub struct McapOut {
    w: mcap::Writer<BufWriter<File>>,
    path: std::path::PathBuf,
    sequence: u32,
    written: u64,
    meta: std::collections::BTreeMap<String, String>,
}

impl McapOut {
    fn err(&self, e: &mcap::McapError) -> anyhow::Error {
        anyhow::anyhow!("cannot write {}: {e}", self.path.display())
    }

    /// Adds a channel on `topic` whose messages are `message_encoding` (`json`, `protobuf`),
    /// described by the schema `schema_name` written as `schema_encoding`.
    pub fn channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        schema_encoding: &str,
        schema: &[u8],
        message_encoding: &str,
    ) -> anyhow::Result<u16> {
        let id = self
            .w
            .add_schema(schema_name, schema_encoding, schema)
            .map_err(|e| self.err(&e))?;
        self.w
            .add_channel(id, topic, message_encoding, &self.meta)
            .map_err(|e| self.err(&e))
    }

    /// Writes one message on `channel` at simulated time `t_ns` (log and publish time).
    pub fn message(&mut self, channel: u16, t_ns: u64, data: &[u8]) -> anyhow::Result<()> {
        self.sequence += 1;
        self.written += 1;
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: t_ns,
            publish_time: t_ns,
        };
        self.w
            .write_to_known_channel(&header, data)
            .map_err(|e| self.err(&e))
    }
}

/// More channels of an MCAP export, written beside the JSON ones: the 3D scene that
/// `swarm-viz` draws in Foxglove's types (the lab itself names no viewer).
pub trait McapChannels {
    /// Adds the channels, before any message.
    fn start(&mut self, out: &mut McapOut, config: &Config) -> anyhow::Result<()>;
    /// The messages of one step, at simulated time `t_ns`.
    fn step(
        &mut self,
        out: &mut McapOut,
        step: u64,
        t_ns: u64,
        robots: &[RobotRecord],
    ) -> anyhow::Result<()>;
    /// The messages of one event.
    fn event(
        &mut self,
        out: &mut McapOut,
        t_ns: u64,
        event: &RecordedEvent<'_>,
    ) -> anyhow::Result<()>;
}

/// An event of a record, as an export sees it.
#[derive(Clone, Copy, Debug)]
pub struct RecordedEvent<'a> {
    /// The tick it happened at.
    pub tick: u64,
    /// The robot.
    pub id: RobotId,
    /// The kind's name (`joined`, `died`, `evicted`, …).
    pub kind: &'a str,
    /// What the world said of it.
    pub detail: &'a str,
}

/// Writes `rec` as MCAP, which Foxglove and Rerun open: one channel per robot
/// (`/robot/<id>/pose`) and one for events (`/events`), JSON messages described by JSON
/// schemas, log time = simulated time, and whatever channels `more` adds. Returns the number of
/// messages written.
pub fn export_mcap(
    rec: &Record,
    path: &Path,
    more: Option<&mut dyn McapChannels>,
) -> anyhow::Result<u64> {
    // The record's own step, never a default: a record without a valid header is refused.
    let config = rec.validate().map_err(|e| UsageError(e.to_string()))?;
    let dt = config.dt_s;
    swarm_common::usage::check_output_file(path, "MCAP export")?;
    let file = File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let w = mcap::WriteOptions::new()
        .compression(None)
        .profile("")
        .create(BufWriter::new(file))
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
    let mut out = McapOut {
        w,
        path: path.to_owned(),
        sequence: 0,
        written: 0,
        meta: std::collections::BTreeMap::new(),
    };
    let (pose_schema, event_schema) = mcap_schemas();
    let pose_schema = pose_schema.to_string();
    let events = out.channel(
        "/events",
        "swarm.Event",
        "jsonschema",
        event_schema.to_string().as_bytes(),
        "json",
    )?;
    let mut more = more;
    if let Some(m) = more.as_deref_mut() {
        m.start(&mut out, &config)?;
    }
    let mut channels = std::collections::BTreeMap::new();
    let nanos = |step: u64| -> u64 {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let ns = (step as f64 * dt * 1e9).round() as u64;
        ns
    };
    for f in rec.frames() {
        match f {
            FrameRef::Step { step, robots } => {
                let t = nanos(step);
                for r in robots {
                    let ch = if let Some(&c) = channels.get(&r.id) {
                        c
                    } else {
                        let topic = format!("/robot/{}/pose", r.id);
                        let c = out.channel(
                            &topic,
                            "swarm.Pose",
                            "jsonschema",
                            pose_schema.as_bytes(),
                            "json",
                        )?;
                        channels.insert(r.id, c);
                        c
                    };
                    let msg = serde_json::json!({
                        "timestamp": {"sec": t / 1_000_000_000, "nsec": t % 1_000_000_000},
                        "step": step, "id": r.id, "x": r.x, "y": r.y, "theta": r.theta,
                        "behaviour": Behaviour::from_index(r.behaviour).unwrap_or(Behaviour::Free).name(),
                    });
                    out.message(ch, t, msg.to_string().as_bytes())?;
                }
                if let Some(m) = more.as_deref_mut() {
                    m.step(&mut out, step, t, robots)?;
                }
            }
            FrameRef::Event {
                tick,
                id,
                kind,
                detail,
            } => {
                let t = nanos(tick);
                let msg =
                    serde_json::json!({"tick": tick, "id": id, "kind": kind, "detail": detail});
                out.message(events, t, msg.to_string().as_bytes())?;
                if let Some(m) = more.as_deref_mut() {
                    m.event(
                        &mut out,
                        t,
                        &RecordedEvent {
                            tick,
                            id,
                            kind,
                            detail,
                        },
                    )?;
                }
            }
            _ => {}
        }
    }
    let written = out.written;
    out.w.finish().map_err(|e| out.err(&e))?;
    Ok(written)
}

/// JSON schemas of the MCAP pose and event messages.
fn mcap_schemas() -> (serde_json::Value, serde_json::Value) {
    let pose_schema = serde_json::json!({
        "title": "swarm.Pose",
        "type": "object",
        "properties": {
            "timestamp": {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}},
            "step": {"type": "integer"},
            "id": {"type": "integer"},
            "x": {"type": "number", "description": "metres"},
            "y": {"type": "number", "description": "metres"},
            "theta": {"type": "number", "description": "radians, unwrapped"},
            "behaviour": {"type": "string", "enum": ["repulsion", "attraction", "free", "convergence"]}
        }
    });
    let event_schema = serde_json::json!({
        "title": "swarm.Event",
        "type": "object",
        "properties": {
            "tick": {"type": "integer"}, "id": {"type": "integer"},
            "kind": {"type": "string"}, "detail": {"type": "string"}
        }
    });
    (pose_schema, event_schema)
}
