//! Reading a running world's status from outside: for scripts, the chaos soak and tests that
//! must act at a given tick instead of sleeping and hoping.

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
    node: SwarmNode,
}

impl StatusWatch {
    /// Watches `swarm` (the world may appear later).
    pub fn new(swarm: &str) -> Result<Self> {
        Ok(Self {
            node: SwarmNode::create(swarm, Role::Observer)?,
            status: None,
            latest: None,
        })
    }

    /// The newest status seen so far.
    pub fn latest(&mut self) -> Option<StatusMsg> {
        if self.status.is_none() {
            self.status = services::open::<StatusMsg>(&self.node, Service::Status)
                .ok()
                .and_then(|s| s.subscriber_builder().create().ok());
        }
        if let Some(sub) = &self.status {
            while let Ok(Some(s)) = sub.receive() {
                self.latest = Some(*s);
            }
        }
        self.latest
    }

    /// The newest tick seen (0 before any).
    pub fn tick(&mut self) -> u64 {
        self.latest().map_or(0, |s| s.tick)
    }
}
