//! `swarm-world export RECORD --csv FILE --mcap FILE`: a record as CSV (one row per robot per
//! step; doubles round-trip, so the CSV gives the run's digest) and as MCAP, the robotics log
//! format Foxglove and Rerun open.

use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::Path;

use anyhow::Context as _;
use swarm_common::record::{FrameRef, Record};
use swarm_common::state::Behaviour;
use swarm_common::usage::UsageError;

/// Writes `rec` as CSV, one row per robot per step; returns the digest of what was written.
/// Doubles are printed in Rust's shortest round-trip form, so the CSV gives the same digest.
pub fn export_csv(rec: &Record, path: &Path) -> anyhow::Result<String> {
    let two_state = rec.validate().map_err(|e| UsageError(e.to_string()))?.model
        == swarm_common::config::Model::Pair;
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

/// Writes `rec` as MCAP, which Foxglove and Rerun open: one channel per robot
/// (`/robot/<id>/pose`) and one for events (`/events`), JSON messages described by JSON
/// schemas, log time = simulated time. Returns the number of messages written.
pub fn export_mcap(rec: &Record, path: &Path) -> anyhow::Result<u64> {
    // The record's own step, never a default: a record without a valid header is refused.
    let dt = rec.validate().map_err(|e| UsageError(e.to_string()))?.dt_s;
    swarm_common::usage::check_output_file(path, "MCAP export")?;
    let file = File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mcap_err = |e: mcap::McapError| anyhow::anyhow!("cannot write {}: {e}", path.display());
    let mut w = mcap::WriteOptions::new()
        .compression(None)
        .profile("")
        .create(BufWriter::new(file))
        .map_err(mcap_err)?;
    let (pose_schema, event_schema) = mcap_schemas();
    let pose_id = w
        .add_schema(
            "swarm.Pose",
            "jsonschema",
            pose_schema.to_string().as_bytes(),
        )
        .map_err(mcap_err)?;
    let event_id = w
        .add_schema(
            "swarm.Event",
            "jsonschema",
            event_schema.to_string().as_bytes(),
        )
        .map_err(mcap_err)?;
    let meta = std::collections::BTreeMap::new();
    let events = w
        .add_channel(event_id, "/events", "json", &meta)
        .map_err(mcap_err)?;
    let mut channels = std::collections::BTreeMap::new();
    let mut sequence = 0u32;
    let mut written = 0u64;
    // One JSON message on `channel` at simulated time `t` (ns), numbered in file order.
    let mut emit =
        |w: &mut mcap::Writer<BufWriter<File>>, channel: u16, t: u64, msg: &serde_json::Value| {
            sequence += 1;
            written += 1;
            let header = mcap::records::MessageHeader {
                channel_id: channel,
                sequence,
                log_time: t,
                publish_time: t,
            };
            w.write_to_known_channel(&header, msg.to_string().as_bytes())
                .map_err(mcap_err)
        };
    let nanos = |step: u64| -> u64 {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let ns = (step as f64 * dt * 1e9).round() as u64;
        ns
    };
    for f in rec.frames() {
        let (channel, time, data) = match f {
            FrameRef::Step { step, robots } => {
                for r in robots {
                    let ch = if let Some(&c) = channels.get(&r.id) {
                        c
                    } else {
                        let topic = format!("/robot/{}/pose", r.id);
                        let c = w
                            .add_channel(pose_id, &topic, "json", &meta)
                            .map_err(mcap_err)?;
                        channels.insert(r.id, c);
                        c
                    };
                    let t = nanos(step);
                    let msg = serde_json::json!({
                        "timestamp": {"sec": t / 1_000_000_000, "nsec": t % 1_000_000_000},
                        "step": step, "id": r.id, "x": r.x, "y": r.y, "theta": r.theta,
                        "behaviour": Behaviour::from_index(r.behaviour).unwrap_or(Behaviour::Free).name(),
                    });
                    emit(&mut w, ch, t, &msg)?;
                }
                continue;
            }
            FrameRef::Event {
                tick,
                id,
                kind,
                detail,
            } => (
                events,
                nanos(tick),
                serde_json::json!({"tick": tick, "id": id, "kind": kind, "detail": detail}),
            ),
            _ => continue,
        };
        emit(&mut w, channel, time, &data)?;
    }
    w.finish().map_err(mcap_err)?;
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
