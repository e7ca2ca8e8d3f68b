//! Reading a running world's status from outside: for scripts, the chaos soak and tests that
//! must act at a given tick instead of sleeping and hoping.

use std::time::{Duration, Instant};

use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use crate::error::Result;
use crate::node::{Role, SwarmNode};
use crate::services::{self, Service};
use crate::wire::StatusMsg;

/// A subscriber to one swarm's status.
pub struct StatusWatch {
    status: Option<Subscriber<ipc::Service, StatusMsg, ()>>,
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
    pub fn new(swarm: &str) -> Result<Self> {
        Ok(Self {
            node: SwarmNode::create(swarm, Role::Observer)?,
            status: None,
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
        if self.status.is_none() && self.node.world_pid().is_some() {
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

    /// The newest tick seen (0 before any).
    pub fn tick(&mut self) -> u64 {
        self.latest().map_or(0, |s| s.tick)
    }
}
