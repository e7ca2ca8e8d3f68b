//! The foxglove.* channels of `swarm-world export --mcap`: the live server's scene, transforms,
//! poses and events, Protobuf-encoded as the SDK encodes them, so that Foxglove and Rerun draw
//! the robots in 3D from the file alone; and its `/swarm/metrics`, measured on the recorded
//! poses.
//!
//! A record holds each robot's pose and behaviour per step, not what its agent measured, so an
//! export's metrics are measured from the poses: `v` and `omega` from one recorded step to the
//! next (not the commands), `near` and `far` among every robot (not what a robot with a sensing
//! range perceived), BSRT from the behaviours recorded since the record's first step. λ₂ is
//! measured at every step up to [`LAMBDA2_EVERY_TICK_UP_TO`] robots and every
//! [`LAMBDA2_EVERY`] steps above, and the metrics of more than [`METRICS_EVERY_STEP_UP_TO`]
//! robots every [`METRICS_EVERY`] steps: by steps, so that one record makes one file.

use foxglove::Encode;
use foxglove::messages::{Log, log};
use swarm_common::model::id::RobotId;
use swarm_common::model::state::Behaviour;
use swarm_common::run::config::Config;
use swarm_common::run::record::RobotRecord;
use swarm_lab::export::{McapChannels, McapOut, RecordedEvent};

use std::collections::BTreeMap;

use swarm_ipc::wire::PoseMsg;
use swarm_ipc::wire::agent_to_world::flags;

use crate::metrics::{LAMBDA2_EVERY_TICK_UP_TO, Meter};
use crate::scene::{self, Robot, Style, Trails};
use crate::topics;

/// Trail points per robot in an exported scene.
pub const TRAIL_POINTS: usize = 120;

/// Steps between two measurements of λ₂ above [`LAMBDA2_EVERY_TICK_UP_TO`] robots: a second of
/// simulated time at the default step, as the live server's once a second.
pub const LAMBDA2_EVERY: u64 = 100;

/// Up to this many robots the export measures the metrics at every step.
pub const METRICS_EVERY_STEP_UP_TO: usize = 256;

/// Steps between two metrics messages above [`METRICS_EVERY_STEP_UP_TO`] robots (each is
/// O(N²)).
pub const METRICS_EVERY: u64 = 10;

/// The channels, once added.
#[derive(Debug)]
struct Ids {
    scene: u16,
    tf: u16,
    poses: u16,
    events: u16,
    metrics: u16,
}

/// What the metrics of a step need of the steps before it, per robot: its last recorded pose
/// and step, and the steps it spent in each behaviour.
#[derive(Debug, Default)]
struct Past {
    last: BTreeMap<RobotId, (u64, f64, f64, f64)>,
    bsrt: BTreeMap<RobotId, [u64; 4]>,
}

impl Past {
    /// The poses of step `step` as live robots would have sent them, from the record, without
    /// their separations ([`with_separations`]); the past moves on to this step.
    fn poses(&mut self, step: u64, robots: &[RobotRecord], dt: f64) -> Vec<PoseMsg> {
        let poses = robots
            .iter()
            .map(|r| {
                let (v, omega) = match self.last.get(&r.id) {
                    Some(&(k, x, y, theta)) if k + 1 == step => {
                        let (dx, dy) = (r.x - x, r.y - y);
                        // Signed along the heading it had, as a differential drive moves.
                        let v = dx.hypot(dy) / dt * (dx * theta.cos() + dy * theta.sin()).signum();
                        let turn = (r.theta - theta + std::f64::consts::PI)
                            .rem_euclid(std::f64::consts::TAU)
                            - std::f64::consts::PI;
                        (v, turn / dt)
                    }
                    _ => (0.0, 0.0),
                };
                let counts = self.bsrt.entry(r.id).or_default();
                if step > 0
                    && let Some(c) = counts.get_mut(usize::from(r.behaviour))
                {
                    *c += 1;
                }
                PoseMsg {
                    step,
                    id: r.id.get(),
                    x: r.x,
                    y: r.y,
                    theta: r.theta,
                    behaviour: r.behaviour,
                    bsrt: *counts,
                    v,
                    omega,
                    ..PoseMsg::default()
                }
            })
            .collect();
        for r in robots {
            self.last.insert(r.id, (step, r.x, r.y, r.theta));
        }
        poses
    }
}

/// Gives each pose its nearest and farthest peer among every robot of the step (O(N²): only
/// for the steps whose metrics go out).
fn with_separations(poses: &mut [PoseMsg]) {
    for i in 0..poses.len() {
        let (mut near, mut far) = (f64::INFINITY, 0.0f64);
        for j in 0..poses.len() {
            if i != j {
                let d = (poses[i].x - poses[j].x).hypot(poses[i].y - poses[j].y);
                near = near.min(d);
                far = far.max(d);
            }
        }
        if near.is_finite() {
            poses[i].nearest = near;
            poses[i].farthest = far;
            poses[i].flags |= flags::HAS_SEPARATION;
        }
    }
}

/// Writes the foxglove.* channels of a record.
#[derive(Debug)]
pub struct SceneChannels {
    ids: Option<Ids>,
    style: Style,
    trails: Trails,
    buf: Vec<u8>,
    config: Option<Config>,
    meter: Meter,
    past: Past,
}

impl SceneChannels {
    /// Channels with trails of `trail` points.
    pub fn new(trail: usize) -> Self {
        Self {
            ids: None,
            style: Style::new((0.0, 0.0), None),
            trails: Trails::new(trail),
            buf: Vec::new(),
            config: None,
            meter: Meter::default(),
            past: Past::default(),
        }
    }

    fn ids(&self) -> anyhow::Result<&Ids> {
        self.ids
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("the scene's channels were not added"))
    }

    /// The metrics of one recorded step on `/swarm/metrics`.
    fn metrics(
        &mut self,
        out: &mut McapOut,
        step: u64,
        t_ns: u64,
        recorded: &[RobotRecord],
    ) -> anyhow::Result<()> {
        let Some(cfg) = &self.config else {
            return Ok(());
        };
        let n = recorded.len();
        // The past is kept at every step, so that v, ω and BSRT hold when the metrics skip some.
        let mut poses = self.past.poses(step, recorded, cfg.dt_s);
        if n > METRICS_EVERY_STEP_UP_TO && !step.is_multiple_of(METRICS_EVERY) {
            return Ok(());
        }
        with_separations(&mut poses);
        let due = n <= LAMBDA2_EVERY_TICK_UP_TO || step.is_multiple_of(LAMBDA2_EVERY);
        let metrics = self.meter.measure_with(step, cfg, &poses, due);
        let json = serde_json::to_vec(&metrics)
            .map_err(|e| anyhow::anyhow!("cannot encode the metrics: {e}"))?;
        let channel = self.ids()?.metrics;
        out.message(channel, t_ns, &json)
    }

    fn write<T: Encode>(
        &mut self,
        out: &mut McapOut,
        channel: u16,
        t_ns: u64,
        msg: &T,
    ) -> anyhow::Result<()> {
        self.buf.clear();
        msg.encode(&mut self.buf)
            .map_err(|e| anyhow::anyhow!("cannot encode a message: {e}"))?;
        out.message(channel, t_ns, &self.buf)
    }
}

/// Adds a channel of `T`'s schema.
fn channel<T: Encode>(out: &mut McapOut, topic: &str) -> anyhow::Result<u16> {
    let schema =
        T::get_schema().ok_or_else(|| anyhow::anyhow!("the SDK gives no schema for {topic}"))?;
    out.channel(
        topic,
        &schema.name,
        &schema.encoding,
        &schema.data,
        &T::get_message_encoding(),
    )
}

impl McapChannels for SceneChannels {
    fn start(&mut self, out: &mut McapOut, config: &Config) -> anyhow::Result<()> {
        self.style = Style::new(config.bands(), None);
        self.config = Some(config.clone());
        self.ids = Some(Ids {
            scene: channel::<foxglove::messages::SceneUpdate>(out, topics::SCENE)?,
            tf: channel::<foxglove::messages::FrameTransforms>(out, topics::TF)?,
            poses: channel::<foxglove::messages::PosesInFrame>(out, topics::POSES)?,
            events: channel::<Log>(out, topics::EVENTS)?,
            metrics: out.channel(
                topics::METRICS,
                "swarm.Metrics",
                "jsonschema",
                crate::metrics::schema().to_string().as_bytes(),
                "json",
            )?,
        });
        Ok(())
    }

    fn step(
        &mut self,
        out: &mut McapOut,
        step: u64,
        t_ns: u64,
        recorded: &[RobotRecord],
    ) -> anyhow::Result<()> {
        let robots: Vec<Robot> = recorded
            .iter()
            .map(|r| Robot {
                id: r.id,
                x: r.x,
                y: r.y,
                theta: r.theta,
                behaviour: Behaviour::from_index(r.behaviour).unwrap_or(Behaviour::Free),
            })
            .collect();
        self.trails.push(&robots);
        let stamp = scene::stamp(t_ns);
        let (s, tf, p) = {
            let ids = self.ids()?;
            (ids.scene, ids.tf, ids.poses)
        };
        let update = scene::scene(stamp, &robots, &self.trails, &self.style);
        self.write(out, s, t_ns, &update)?;
        self.write(out, tf, t_ns, &scene::transforms(stamp, &robots))?;
        self.write(out, p, t_ns, &scene::poses(stamp, &robots))?;
        self.metrics(out, step, t_ns, recorded)?;
        Ok(())
    }

    fn event(
        &mut self,
        out: &mut McapOut,
        t_ns: u64,
        event: &RecordedEvent<'_>,
    ) -> anyhow::Result<()> {
        let level = match event.kind {
            "joined" | "rejoined" | "admitted" => log::Level::Info,
            _ => log::Level::Warning,
        };
        let msg = Log {
            timestamp: Some(scene::stamp(t_ns)),
            level: level as i32,
            message: if event.detail.is_empty() {
                format!("robot {} {}", event.id, event.kind)
            } else {
                format!("robot {} {}: {}", event.id, event.kind, event.detail)
            },
            name: event.kind.to_owned(),
            ..Log::default()
        };
        let events = self.ids()?.events;
        self.write(out, events, t_ns, &msg)
    }
}
