//! The foxglove.* channels of `swarm-world export --mcap`: the live server's scene, transforms,
//! poses and events, Protobuf-encoded as the SDK encodes them, so that Foxglove and Rerun draw
//! the robots in 3D from the file alone.

use foxglove::Encode;
use foxglove::messages::{Log, log};
use swarm_common::config::Config;
use swarm_common::record::RobotRecord;
use swarm_common::state::Behaviour;
use swarm_lab::export::{McapChannels, McapOut, RecordedEvent};

use crate::scene::{self, Robot, Style, Trails};
use crate::topics;

/// Trail points per robot in an exported scene.
pub const TRAIL_POINTS: usize = 120;

/// The channels, once added.
#[derive(Debug)]
struct Ids {
    scene: u16,
    tf: u16,
    poses: u16,
    events: u16,
}

/// Writes the foxglove.* channels of a record.
#[derive(Debug)]
pub struct SceneChannels {
    ids: Option<Ids>,
    style: Style,
    trails: Trails,
    buf: Vec<u8>,
}

impl SceneChannels {
    /// Channels with trails of `trail` points.
    pub fn new(trail: usize) -> Self {
        Self {
            ids: None,
            style: Style::new((0.0, 0.0), None),
            trails: Trails::new(trail),
            buf: Vec::new(),
        }
    }

    fn ids(&self) -> anyhow::Result<&Ids> {
        self.ids
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("the scene's channels were not added"))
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
        self.ids = Some(Ids {
            scene: channel::<foxglove::messages::SceneUpdate>(out, topics::SCENE)?,
            tf: channel::<foxglove::messages::FrameTransforms>(out, topics::TF)?,
            poses: channel::<foxglove::messages::PosesInFrame>(out, topics::POSES)?,
            events: channel::<Log>(out, topics::EVENTS)?,
        });
        Ok(())
    }

    fn step(
        &mut self,
        out: &mut McapOut,
        step: u64,
        t_ns: u64,
        robots: &[RobotRecord],
    ) -> anyhow::Result<()> {
        let robots: Vec<Robot> = robots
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
        let _ = step;
        let (s, tf, p) = {
            let ids = self.ids()?;
            (ids.scene, ids.tf, ids.poses)
        };
        let update = scene::scene(stamp, &robots, &self.trails, &self.style);
        self.write(out, s, t_ns, &update)?;
        self.write(out, tf, t_ns, &scene::transforms(stamp, &robots))?;
        self.write(out, p, t_ns, &scene::poses(stamp, &robots))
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
