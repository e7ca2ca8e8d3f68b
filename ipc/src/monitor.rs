//! A monitor's ports: the swarm's services opened read-only, plus the control publisher. It
//! never creates a service and never blocks; subscribers overflow safely, so a slow or frozen
//! monitor costs the swarm nothing.

use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use crate::error::{Result, port};
use crate::node::SwarmNode;
use crate::services::{self, Service};
use crate::wire::{Announcement, ControlMsg, EventMsg, PoseMsg, StatusMsg, TickMsg, service_names};

/// What a monitor hears from a swarm.
pub trait MonitorSink {
    /// A world announced a run (also for a run already heard of).
    fn announcement(&mut self, a: Announcement);
    /// The world's status.
    fn status(&mut self, s: &StatusMsg);
    /// A robot's pose.
    fn pose(&mut self, p: &PoseMsg);
    /// A tick.
    fn tick(&mut self, t: &TickMsg);
    /// One of the run's events, as the world logged it (a sink that shows none ignores it).
    fn event(&mut self, _e: &EventMsg) {}
}

/// The ports of a monitor attached to one world's services.
pub struct MonitorPorts {
    config: Subscriber<ipc::Service, [u8], ()>,
    status: Subscriber<ipc::Service, StatusMsg, ()>,
    /// One subscriber per pose shard, opened once an announcement says how many robots there are.
    poses: Vec<(
        services::PubSub<PoseMsg>,
        Subscriber<ipc::Service, PoseMsg, ()>,
    )>,
    ticks: Subscriber<ipc::Service, TickMsg, ()>,
    events: Subscriber<ipc::Service, EventMsg, ()>,
    control: Publisher<ipc::Service, ControlMsg, ()>,
}

impl MonitorPorts {
    /// Opens every service a monitor reads; fails if the swarm has no world yet.
    pub fn open(node: &SwarmNode) -> Result<Self> {
        Ok(Self {
            config: services::open_slice::<u8>(node, Service::Config)?
                .subscriber_builder()
                .create()
                .map_err(port("subscribe to the announcement"))?,
            status: services::open::<StatusMsg>(node, Service::Status)?
                .subscriber_builder()
                .create()
                .map_err(port("subscribe to the status"))?,
            poses: Vec::new(),
            ticks: services::open::<TickMsg>(node, Service::Tick)?
                .subscriber_builder()
                .create()
                .map_err(port("subscribe to ticks"))?,
            events: services::open::<EventMsg>(node, Service::Events)?
                .subscriber_builder()
                .create()
                .map_err(port("subscribe to the events"))?,
            control: services::open::<ControlMsg>(node, Service::Control)?
                .publisher_builder()
                .create()
                .map_err(port("publish control requests"))?,
        })
    }

    /// Announcements that arrived (undecodable ones are skipped: a monitor is a guest). The
    /// poses of every robot an announcement names are heard from then on.
    pub fn announcements(&mut self, node: &SwarmNode, mut on: impl FnMut(Announcement)) {
        while let Ok(Some(s)) = self.config.receive() {
            if let Ok(a) = Announcement::from_bytes(s.payload()) {
                let shards = service_names::pose_shards(a.config.robots.len());
                while self.poses.len() < shards {
                    let shard = services::open::<PoseMsg>(node, Service::Pose(self.poses.len()))
                        .and_then(|p| {
                            let sub = p
                                .subscriber_builder()
                                .create()
                                .map_err(port("subscribe to poses"))?;
                            Ok((p, sub))
                        });
                    match shard {
                        Ok(sub) => self.poses.push(sub),
                        Err(_) => break,
                    }
                }
                on(a);
            }
        }
    }

    /// Hands everything else that arrived to `sink`.
    pub fn drain(&self, sink: &mut impl MonitorSink) {
        while let Ok(Some(s)) = self.status.receive() {
            sink.status(&s);
        }
        for (service, shard) in &self.poses {
            let _ = services::drain(service, shard, |s| sink.pose(&s));
        }
        while let Ok(Some(t)) = self.ticks.receive() {
            sink.tick(&t);
        }
        while let Ok(Some(e)) = self.events.receive() {
            sink.event(&e);
        }
    }

    /// Sends a control request; a monitor that cannot is ignored by design.
    pub fn send(&self, msg: &ControlMsg) {
        if let Ok(s) = self.control.loan_uninit() {
            let _ = s.write_payload(*msg).send();
        }
    }
}
