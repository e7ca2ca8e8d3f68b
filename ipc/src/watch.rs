//! Reading a running world's status from outside: for scripts, the chaos soak and tests that
//! must act at a given tick instead of sleeping and hoping.

use std::time::{Duration, Instant};

use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use crate::error::Result;
use crate::node::{Role, SwarmNode};
use crate::services::{self, Service};
use crate::wire::StatusMsg;
use crate::wire::service_names::SwarmName;

/// A subscriber to a swarm's run announcements.
type Announcements = Subscriber<ipc::Service, [u8], ()>;

/// A subscriber to one swarm's status.
pub struct StatusWatch {
    status: Option<Subscriber<ipc::Service, StatusMsg, ()>>,
    /// The announcement's subscriber while the watch waits for a live world's announcement: a
    /// world publishes it once every service of its run is made, so the status service opened
    /// after it is that world's, never a dead one's left over.
    announcement: Option<(Announcements, Option<u32>)>,
    latest: Option<StatusMsg>,
    /// When the subscriber last received a status (or was made).
    heard: Instant,
    node: SwarmNode,
}

/// A world says how it is every 100 ms: a subscription silent for this long is to a dead
/// world's service, and holding it would keep the next world from making its own.
const STALE: Duration = Duration::from_secs(1);

impl StatusWatch {
    /// Watches `swarm` (the world may appear later).
    pub fn new(swarm: &SwarmName) -> Result<Self> {
        Ok(Self {
            node: SwarmNode::create(swarm, Role::Observer)?,
            status: None,
            announcement: None,
            latest: None,
            heard: Instant::now(),
        })
    }

    /// The newest status seen so far.
    /// Only a live world's service is opened, and a subscription that hears nothing is let go:
    /// a world killed outright leaves its services, and a watch that held one (opened before
    /// the world died, or between a new world taking the name and making its services) kept
    /// that new world from making its own.
    pub fn latest(&mut self) -> Option<StatusMsg> {
        if self.status.is_some() && self.heard.elapsed() >= STALE {
            self.status = None;
        }
        if self.status.is_none() && self.live_world_announced() {
            self.status = services::open::<StatusMsg>(&self.node, Service::Status)
                .ok()
                .and_then(|s| s.subscriber_builder().create().ok());
            self.heard = Instant::now();
        }
        if let Some(sub) = &self.status {
            while let Ok(Some(s)) = sub.receive() {
                self.latest = Some(*s);
                self.heard = Instant::now();
            }
        }
        self.latest
    }

    /// Whether the process that holds the world's name has announced its run (so its services
    /// are made). A subscription to the announcement that stays silent is made again, as the
    /// status's is.
    fn live_world_announced(&mut self) -> bool {
        let holder = self.node.world_pid();
        if holder.is_none() {
            self.announcement = None;
            return false;
        }
        if self
            .announcement
            .as_ref()
            .is_some_and(|(_, seen)| *seen != holder)
            || self.heard.elapsed() >= STALE
        {
            self.announcement = None;
        }
        if self.announcement.is_none() {
            self.announcement = services::open_slice::<u8>(&self.node, Service::Config)
                .ok()
                .and_then(|s| s.subscriber_builder().create().ok())
                .map(|sub| (sub, holder));
            self.heard = Instant::now();
        }
        let Some((sub, _)) = &self.announcement else {
            return false;
        };
        let mut announced = false;
        while let Ok(Some(sample)) = sub.receive() {
            announced |= crate::wire::Announcement::from_bytes(sample.payload())
                .is_ok_and(|a| Some(a.world_pid) == holder);
        }
        if announced {
            self.announcement = None;
        }
        announced
    }

    /// The newest tick seen (0 before any).
    pub fn tick(&mut self) -> u64 {
        self.latest().map_or(0, |s| s.tick)
    }
}
