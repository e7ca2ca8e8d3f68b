//! The first layer: one iceoryx2 node per process, named for its role in one swarm, with the
//! swarm's signal policy. Every process of the swarm gets its node here and nowhere else.

use iceoryx2::prelude::*;
use swarm_common::model::id::RobotId;

use crate::claim::{Claim, ClaimName, HELD_GRACE, Refused};
use crate::doorbell::Doorbell;
use crate::error::{IpcError, Result, port};
// Every process that has a node has this stop policy; it lives below the node so that a
// clean-up can ask it too.
pub use crate::stop::{StopFlag, stop_signalled};
use crate::wire::service_names;
use crate::wire::service_names::SwarmName;

/// Creates the node `builder` describes, and again if it fails: the last process of a swarm
/// removes the swarm's empty directories on the way out, and a node made at that moment finds
/// one gone under it (iceoryx2 says `InternalError`). A loaded machine stretched that moment
/// past three quick retries, so attempts go on, further apart, for about a second. Every
/// process that makes an iceoryx2 node of a swarm makes it here, the tests' forger included.
pub fn create_node(
    builder: &NodeBuilder,
) -> std::result::Result<Node<ipc::Service>, iceoryx2::node::NodeCreationFailure> {
    let mut pause = std::time::Duration::from_millis(5);
    let mut waited = std::time::Duration::ZERO;
    loop {
        match builder.clone().create::<ipc::Service>() {
            Ok(node) => return Ok(node),
            Err(_) if waited < std::time::Duration::from_secs(1) => {
                std::thread::sleep(pause);
                waited += pause;
                pause = (pause * 2).min(std::time::Duration::from_millis(100));
            }
            Err(e) => return Err(e),
        }
    }
}

/// What a process is to its swarm; it decides the node's name and whether signals stop it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// The world: one per swarm name.
    World,
    /// The agent of one robot: one per id.
    Agent(RobotId),
    /// A monitor: any number, and Ctrl-C is a key press to it (its terminal is raw).
    Monitor,
    /// A bridge on the world's host, speaking for robots on other hosts (it claims their ids
    /// one by one as hosts connect).
    Bridge,
    /// A process that only watches (scripts, tests, `clean`): unnamed.
    Observer,
}

/// iceoryx2's configuration for a process of `role` in `swarm`.
///
/// iceoryx2 scans every node of its prefix (here: of the swarm) for dead ones whenever a node is created or dropped
/// and whenever a service is opened (about 130 µs per node). A swarm of N agents that start
/// together then does O(N²) scans: at 256 agents that was most of the 16 s from the command to
/// the first tick. Only the world keeps the scan on creation, which removes what a crashed
/// predecessor left; dead agents are cleaned by the world's cleanup worker, which knows when one
/// died, and by `swarm-world clean`.
fn policy(config: &mut iceoryx2::config::Config, role: Role) {
    let global = &mut config.global;
    global.node.cleanup_dead_nodes_on_creation = role == Role::World;
    global.node.cleanup_dead_nodes_on_destruction = false;
    global.service.cleanup_dead_nodes_on_open = false;
}

/// Closes the swarm's node counter to other users. iceoryx2 makes it writable by everyone (it
/// serves every user of a domain), so any user who sees it in `/dev/shm` could cut it short
/// and crash the next process to make a node; the swarm's processes are all of one user. The
/// world does it, once its node (and so the counter) exists: one listing of `/dev/shm` a run.
fn close_node_counter(config: &iceoryx2::config::Config) {
    use std::os::unix::fs::PermissionsExt as _;
    let prefix = config.global.prefix.to_string();
    let Ok(entries) = std::fs::read_dir("/dev/shm") else {
        return;
    };
    for e in entries.filter_map(std::result::Result::ok) {
        let ours = e
            .file_name()
            .to_str()
            .is_some_and(|n| n.starts_with(&prefix) && n.ends_with(".global_mgmt"));
        if ours {
            let _ = std::fs::set_permissions(e.path(), std::fs::Permissions::from_mode(0o600));
        }
    }
}

/// A claim that failed for a reason other than its name being held.
pub(crate) fn claim_failed(name: &ClaimName, why: String) -> IpcError {
    IpcError::Claim {
        name: name.path().display().to_string(),
        why,
    }
}

/// A process's node in one swarm.
pub struct SwarmNode {
    node: Node<ipc::Service>,
    swarm: SwarmName,
    stop: StopFlag,
    /// The world's doorbell (the world only; agents map it through [`Self::world_doorbell`]).
    doorbell: Option<Doorbell>,
    /// Held for the node's life: the world's name or the robot id (see [`crate::claim`]).
    _claim: Option<Claim>,
    /// Dropped after the node: the last process of the swarm removes what iceoryx2 leaves.
    _last_out: LastOut,
}

/// Removes what iceoryx2 leaves of the swarm when the process's node is gone and no other
/// node of the swarm is left. The node is gone only when every port made from it is: a holder
/// of ports keeps them in fields before the one that holds the node.
struct LastOut(SwarmName);

impl Drop for LastOut {
    fn drop(&mut self) {
        crate::clean::remove_remains_if_unused(&self.0);
    }
}

impl SwarmNode {
    /// Creates the node of `role` in `swarm`. A world or an agent first claims its name (the
    /// swarm's world, the robot id); one that finds the name held by a live process leaves
    /// before it creates anything, so the process already running keeps it.
    pub fn create(swarm: &SwarmName, role: Role) -> Result<Self> {
        let name = match role {
            Role::World => Some(service_names::world_node(swarm)),
            Role::Agent(id) => Some(service_names::agent_node(swarm, id.get())),
            Role::Monitor => Some(service_names::monitor_node(swarm)),
            Role::Bridge => Some(service_names::bridge_node(swarm)),
            Role::Observer => None,
        };
        if role == Role::World {
            // What a crashed predecessor left goes before the name is taken: agents open the
            // swarm's services as soon as a live process holds the world's name, and one that
            // opened a dead world's service would keep it from being made anew.
            if let Err(e @ IpcError::Stuck { .. }) =
                crate::clean::inspect_within(swarm, true, crate::clean::CLEAN_WAIT)
            {
                return Err(e);
            }
        }
        let doorbell = match role {
            Role::World => Some(Doorbell::create().map_err(|e| IpcError::Doorbell(e.to_string()))?),
            _ => None,
        };
        let claim = match role {
            Role::World => {
                let served = doorbell
                    .as_ref()
                    .map(|b| b.fd().try_clone_to_owned())
                    .transpose()
                    .map_err(|e| IpcError::Doorbell(e.to_string()))?;
                let name = ClaimName::world(swarm)?;
                Some(
                    Claim::take_within(&name, served, HELD_GRACE).map_err(|r| match r {
                        Refused::Held(pid) => IpcError::WorldRunning {
                            swarm: swarm.to_string(),
                            pid,
                        },
                        Refused::Failed(why) => claim_failed(&name, why),
                    })?,
                )
            }
            Role::Agent(id) => {
                let name = ClaimName::agent(swarm, id.get())?;
                Some(
                    Claim::take_within(&name, None, HELD_GRACE).map_err(|r| match r {
                        Refused::Held(pid) => IpcError::IdTaken {
                            swarm: swarm.to_string(),
                            id: id.get(),
                            pid,
                        },
                        Refused::Failed(why) => claim_failed(&name, why),
                    })?,
                )
            }
            Role::Monitor | Role::Bridge | Role::Observer => None,
        };
        let stop = match role {
            Role::World | Role::Agent(_) | Role::Bridge => StopFlag::on_signals()?,
            Role::Monitor | Role::Observer => StopFlag::default(),
        };
        // The generation is held until the node exists (see `crate::generation`).
        let (mut config, entered) = crate::domain::enter(swarm)?;
        policy(&mut config, role);
        let mut builder = NodeBuilder::new()
            .config(&config)
            .signal_handling_mode(SignalHandlingMode::Disabled);
        if let Some(n) = &name {
            let node_name: NodeName = n.as_str().try_into().map_err(port("name a node"))?;
            builder = builder.name(&node_name);
        }
        let made = create_node(&builder);
        drop(entered);
        let node = match made {
            Ok(node) => node,
            Err(e) => {
                // Nobody else may be left to remove the generation this process drew.
                crate::clean::remove_remains_if_unused(swarm);
                return Err(port("create an iceoryx2 node")(e));
            }
        };
        if role == Role::World {
            close_node_counter(&config);
        }
        Ok(Self {
            node,
            swarm: swarm.clone(),
            stop,
            doorbell,
            _claim: claim,
            _last_out: LastOut(swarm.clone()),
        })
    }

    /// The swarm's name.
    pub fn swarm(&self) -> &SwarmName {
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

    /// The pid of the process that holds robot `id`'s agent name in this swarm, if a live one
    /// does; the kernel says whose it is, so a pose's claimed pid can be checked against it.
    pub fn agent_pid(&self, id: RobotId) -> Option<u32> {
        ClaimName::agent(&self.swarm, id.get())
            .ok()
            .and_then(|n| crate::claim::holder(&n))
    }

    /// The world's own doorbell (a world's node only).
    pub(crate) fn doorbell(&self) -> Option<&Doorbell> {
        self.doorbell.as_ref()
    }

    /// Maps the doorbell of the world process `world_pid`, which must hold the swarm's world
    /// name: the kernel says who handed the page over.
    pub(crate) fn world_doorbell(&self, world_pid: u32) -> Result<Doorbell> {
        match Doorbell::of_world(&self.swarm) {
            Ok((pid, bell)) if pid == world_pid => Ok(bell),
            Ok((pid, _)) => Err(IpcError::BadAnnouncement(format!(
                "the announcement names world process {world_pid}, but process {pid} holds swarm '{}'",
                self.swarm
            ))),
            Err(e) => Err(IpcError::Doorbell(e.to_string())),
        }
    }

    /// The pid of the process that holds the swarm's world name, if a live one does; the
    /// kernel says whose it is, so it is the world's real pid.
    pub fn world_pid(&self) -> Option<u32> {
        ClaimName::world(&self.swarm)
            .ok()
            .and_then(|n| crate::claim::holder(&n))
    }
}
