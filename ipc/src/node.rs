//! The first layer: one iceoryx2 node per process, named for its role in one swarm, with the
//! swarm's signal policy. Every process of the swarm gets its node here and nowhere else.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use iceoryx2::node::NodeView as _;
use iceoryx2::prelude::*;
use swarm_common::id::RobotId;

use crate::error::{IpcError, Result, port};
use crate::wire::service_names;

/// What a process is to its swarm; it decides the node's name and whether signals stop it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// The world: one per swarm name.
    World,
    /// The agent of one robot: one per id.
    Agent(RobotId),
    /// A monitor: any number, and Ctrl-C is a key press to it (its terminal is raw).
    Monitor,
    /// A process that only watches (scripts, tests, `clean`): unnamed.
    Observer,
}

/// A flag that SIGINT and SIGTERM set. iceoryx2's own signal handling stays off: its
/// `termination_requested` consumes the signal, so any library call could swallow a Ctrl-C.
#[derive(Clone, Debug, Default)]
pub struct StopFlag(Arc<AtomicBool>);

impl StopFlag {
    /// A flag raised by SIGINT and SIGTERM from now on.
    pub fn on_signals() -> Result<Self> {
        let flag = Self::default();
        for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            signal_hook::flag::register(signal, Arc::clone(&flag.0))
                .map_err(|source| IpcError::Signal { signal, source })?;
        }
        Ok(flag)
    }

    /// Whether a stop was requested.
    pub fn is_raised(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// A process's node in one swarm.
pub struct SwarmNode {
    node: Node<ipc::Service>,
    swarm: String,
    name: Option<String>,
    stop: StopFlag,
}

impl SwarmNode {
    /// Creates the node of `role` in `swarm`. A world or an agent that finds a live namesake
    /// (another world on the name, another agent with the id) leaves at once, so the process
    /// already running keeps it. (If both start in the same instant both may leave; never do
    /// both stay.)
    pub fn create(swarm: &str, role: Role) -> Result<Self> {
        service_names::validate(swarm)?;
        let name = match role {
            Role::World => Some(service_names::world_node(swarm)),
            Role::Agent(id) => Some(service_names::agent_node(swarm, id.get())),
            Role::Monitor => Some(service_names::monitor_node(swarm)),
            Role::Observer => None,
        };
        let stop = match role {
            Role::World | Role::Agent(_) => StopFlag::on_signals()?,
            Role::Monitor | Role::Observer => StopFlag::default(),
        };
        let mut builder = NodeBuilder::new().signal_handling_mode(SignalHandlingMode::Disabled);
        if let Some(n) = &name {
            let node_name: NodeName = n.as_str().try_into().map_err(port("name a node"))?;
            builder = builder.name(&node_name);
        }
        let node = builder
            .create::<ipc::Service>()
            .map_err(port("create an iceoryx2 node"))?;
        let me = Self {
            node,
            swarm: swarm.to_owned(),
            name,
            stop,
        };
        match role {
            Role::World => {
                if let Some(pid) = me.namesake()? {
                    return Err(IpcError::WorldRunning {
                        swarm: swarm.to_owned(),
                        pid,
                    });
                }
            }
            Role::Agent(id) => {
                if let Some(pid) = me.namesake()? {
                    return Err(IpcError::IdTaken {
                        swarm: swarm.to_owned(),
                        id: id.get(),
                        pid,
                    });
                }
            }
            Role::Monitor | Role::Observer => {}
        }
        Ok(me)
    }

    /// The swarm's name.
    pub fn swarm(&self) -> &str {
        &self.swarm
    }

    /// Whether SIGINT or SIGTERM arrived (worlds and agents only).
    pub fn stop_requested(&self) -> bool {
        self.stop.is_raised()
    }

    /// The stop flag, for loops that outlive a borrow of the node.
    pub fn stop_flag(&self) -> &StopFlag {
        &self.stop
    }

    pub(crate) fn raw(&self) -> &Node<ipc::Service> {
        &self.node
    }

    /// The pid of another live node named like this one.
    fn namesake(&self) -> Result<Option<u32>> {
        let Some(name) = &self.name else {
            return Ok(None);
        };
        self.find_alive(name, true)
    }

    /// The pid of a live node named `name` (other than this one, if `others_only`).
    pub(crate) fn find_alive(&self, name: &str, others_only: bool) -> Result<Option<u32>> {
        let mut found = None;
        Node::<ipc::Service>::list(self.node.config(), |state| {
            if let NodeState::Alive(view) = &state
                && (!others_only || view.id() != self.node.id())
                && let Some(d) = view.details()
                && d.name().as_str() == name
            {
                found = Some(u32::try_from(d.process_id().value()).unwrap_or(0));
            }
            CallbackProgression::Continue
        })
        .map_err(port("list iceoryx2 nodes"))?;
        Ok(found)
    }

    /// The pid of the swarm's live world node, if there is one.
    pub fn world_pid(&self) -> Result<Option<u32>> {
        self.find_alive(&service_names::world_node(&self.swarm), false)
    }
}
