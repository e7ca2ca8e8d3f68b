//! Reading a running world's status from outside: for scripts, the chaos soak and tests that
//! must act at a given tick instead of sleeping and hoping.

use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use swarm_common::wire::{StatusMsg, service_names};

use crate::world_link::ipc;

/// A subscriber to one swarm's status.
pub struct StatusWatch {
    node: Node<ipc::Service>,
    status: Option<Subscriber<ipc::Service, StatusMsg, ()>>,
    swarm: String,
    latest: Option<StatusMsg>,
}

impl StatusWatch {
    /// Watches `swarm` (the world may appear later).
    pub fn new(swarm: &str) -> anyhow::Result<Self> {
        let node = NodeBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(ipc("cannot create a node"))?;
        Ok(Self {
            node,
            status: None,
            swarm: swarm.to_owned(),
            latest: None,
        })
    }

    /// The newest status seen so far.
    pub fn latest(&mut self) -> Option<StatusMsg> {
        if self.status.is_none() {
            let name = ServiceName::new(&service_names::status(&self.swarm)).ok()?;
            self.status = self
                .node
                .service_builder(&name)
                .publish_subscribe::<StatusMsg>()
                .open()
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
