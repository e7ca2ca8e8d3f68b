//! The second layer: the swarm's services, named, sized and created in one place. The world
//! creates every service with limits for its robots plus slack for restarts and monitors;
//! agents, monitors and observers only open them, so a sizing lives here and nowhere else.

use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use iceoryx2::service::builder::event::EventCreateError;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeCreateError;
use iceoryx2::service::port_factory::publish_subscribe;

use crate::error::{IpcError, Result, port};
use crate::node::SwarmNode;
use crate::wire::service_names::SwarmName;
use crate::wire::{
    AdmitMsg, BindingMsg, ControlMsg, EventMsg, PeerPos, PoseMsg, StatusMsg, TickMsg, service_names,
};

/// A publish-subscribe service of the swarm carrying `T`.
pub(crate) type PubSub<T> = publish_subscribe::PortFactory<ipc::Service, T, ()>;

/// How many monitors may attach at once.
pub const MONITORS: usize = 8;

/// How many bridges (one per other host) may attach at once.
pub const BRIDGES: usize = 8;

/// Events a monitor's queue holds between two of its looks (a swarm of 1,024 whose robots all
/// join in one look overflows it, and the monitor loses the oldest, as it would a pose).
const EVENTS_QUEUED: usize = 256;

/// Events kept for a monitor that attaches later.
const EVENTS_KEPT: usize = 16;

/// The swarm's services, each by role.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Service {
    /// The run announcement, world → everyone, with history.
    Config,
    /// Ticks, world → agents.
    Tick,
    /// The poses of one shard of robots ([`service_names::pose_shard_of`]).
    Pose(usize),
    /// The relay topology's snapshot of all poses, for bridges.
    Snapshot,
    /// The relay topology's positions of all robots, for agents.
    Positions,
    /// Admissions of restarted agents.
    Admit,
    /// The mesh's bindings of robots to publishers.
    Bindings,
    /// The world's status, for monitors.
    Status,
    /// The run's events as they are logged, for monitors.
    Events,
    /// Control requests from monitors.
    Control,
    /// The robots' states at a checkpoint, agents → world.
    State,
    /// The robots' states a resumed run goes on from, world → agents.
    Resume,
}

impl Service {
    /// The word used in messages.
    pub fn label(self) -> &'static str {
        match self {
            Self::Config => "config",
            Self::Tick => "tick",
            Self::Pose(_) => "pose",
            Self::Snapshot => "snapshot",
            Self::Positions => "positions",
            Self::Admit => "admit",
            Self::Bindings => "bindings",
            Self::Status => "status",
            Self::Events => "events",
            Self::Control => "control",
            Self::State => "state",
            Self::Resume => "resume",
        }
    }

    fn name(self, swarm: &SwarmName) -> String {
        match self {
            Self::Config => service_names::config(swarm),
            Self::Tick => service_names::tick(swarm),
            Self::Pose(shard) => service_names::pose(swarm, shard),
            Self::Snapshot => service_names::snapshot(swarm),
            Self::Positions => service_names::positions(swarm),
            Self::Admit => service_names::admit(swarm),
            Self::Bindings => service_names::bindings(swarm),
            Self::Status => service_names::status(swarm),
            Self::Events => service_names::events(swarm),
            Self::Control => service_names::control(swarm),
            Self::State => service_names::state(swarm),
            Self::Resume => service_names::resume(swarm),
        }
    }

    fn service_name(self, swarm: &SwarmName) -> Result<ServiceName> {
        self.name(swarm)
            .as_str()
            .try_into()
            .map_err(port("name a service"))
    }
}

/// Port and node limits of every service of one swarm.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sizing {
    robots: usize,
    ports: usize,
    nodes: usize,
}

impl Sizing {
    pub(crate) fn for_robots(robots: usize) -> Self {
        // Slack for agents restarting before their dead predecessors are cleaned up, and for
        // monitors attaching.
        let slack = 4 + robots / 8;
        Self {
            robots,
            ports: robots + slack,
            nodes: robots + slack + MONITORS,
        }
    }

    fn pubsub<T: std::fmt::Debug + IceoryxSend + ?Sized>(
        self,
        node: &SwarmNode,
        service: &ServiceName,
        publishers: usize,
        buffer: usize,
    ) -> iceoryx2::service::builder::publish_subscribe::Builder<T, (), ipc::Service> {
        node.raw()
            .service_builder(service)
            .publish_subscribe::<T>()
            .max_publishers(publishers)
            .max_subscribers(self.ports + MONITORS)
            .max_nodes(self.nodes)
            .history_size(1)
            .subscriber_max_buffer_size(buffer)
    }
}

/// Every service of one swarm, as the world creates them.
pub(crate) struct Created {
    pub config: PubSub<[u8]>,
    pub tick: PubSub<TickMsg>,
    /// One service per shard of robots, in shard order.
    pub pose: Vec<PubSub<PoseMsg>>,
    pub snapshot: Option<PubSub<[PoseMsg]>>,
    pub positions: Option<PubSub<[PeerPos]>>,
    pub bindings: Option<PubSub<[BindingMsg]>>,
    pub status: PubSub<StatusMsg>,
    pub events: PubSub<EventMsg>,
    pub control: PubSub<ControlMsg>,
    pub admit: PubSub<AdmitMsg>,
    pub state: PubSub<[u8]>,
    pub resume: PubSub<[u8]>,
}

/// Whether a create failed only because the service exists.
trait AlreadyExists {
    fn already_exists(&self) -> bool;
}

impl AlreadyExists for PublishSubscribeCreateError {
    fn already_exists(&self) -> bool {
        *self == Self::AlreadyExists
    }
}

impl AlreadyExists for EventCreateError {
    fn already_exists(&self) -> bool {
        *self == Self::AlreadyExists
    }
}

/// How long a world waits for a dead world's processes to let go of a service: an agent lets go
/// within 200 ms of its world's death, or, waiting for a peer's pose that may be on its way, up
/// to 2 s later; a loaded machine stretches both. (Another live world is refused before this,
/// by the name's claim.)
const HELD_BY_THE_DEAD: Duration = Duration::from_secs(10);

/// Creates one service, retrying while a crashed world's agents still hold it (they let go of
/// their ports when they notice, and wait for a world that resumes their run or leave).
fn create<S, E>(
    node: &SwarmNode,
    service: Service,
    mut attempt: impl FnMut(&ServiceName) -> Result<S, E>,
) -> Result<S>
where
    E: AlreadyExists + std::error::Error + Send + Sync + 'static,
{
    let name = service.service_name(node.swarm())?;
    let deadline = Instant::now() + HELD_BY_THE_DEAD;
    loop {
        match attempt(&name) {
            Ok(s) => return Ok(s),
            Err(e) if e.already_exists() && Instant::now() < deadline => {
                // A predecessor that crashed holds it until its resources are removed; iceoryx2's
                // own scan at node creation can miss it while other nodes of the domain come and
                // go, so remove what this swarm's dead nodes left, then try again.
                let _ = crate::clean::inspect(node.swarm(), true);
                std::thread::sleep(Duration::from_millis(50));
            }
            Err(e) if e.already_exists() => {
                let holders = match crate::clean::inspect(node.swarm(), false) {
                    Ok(left) if left.alive_nodes.is_empty() && left.dead_nodes.is_empty() => {
                        "no node of the swarm is left; `swarm-world clean` removes its services"
                            .to_owned()
                    }
                    Ok(left) => {
                        let mut all = left.alive_nodes;
                        all.extend(left.dead_nodes.into_iter().map(|d| format!("{d} (dead)")));
                        all.join(", ")
                    }
                    Err(e) => e.to_string(),
                };
                return Err(IpcError::SwarmInUse {
                    swarm: node.swarm().to_string(),
                    service: service.label(),
                    holders,
                });
            }
            Err(e) => {
                return Err(port(&format!("create the {} service", service.label()))(e));
            }
        }
    }
}

impl Created {
    /// Creates every service of the swarm of `node`, sized for `s.robots` robots.
    pub(crate) fn all(node: &SwarmNode, s: Sizing, relay: bool) -> Result<Self> {
        Ok(Self {
            config: create(node, Service::Config, |n| {
                s.pubsub::<[u8]>(node, n, 1, 1).create()
            })?,
            tick: create(node, Service::Tick, |n| {
                s.pubsub::<TickMsg>(node, n, 1, 2).create()
            })?,
            // No history (it costs the lockstep ~5% at 16 robots): agents send their last pose
            // again while the ticks stop, for monitors that attach to a paused swarm.
            //
            // In the relay only the world and monitors read poses (agents read the positions).
            // A publisher visits every subscriber slot on each send to take back its samples,
            // so slots sized for a mesh were a tenth of an agent's time per tick at 256 robots.
            pose: (0..service_names::pose_shards(s.robots))
                .map(|shard| {
                    let members = s.robots.saturating_sub(shard * service_names::POSE_SHARD);
                    // Its robots' agents and their restarts, and one publisher that speaks for
                    // all (a replaying world).
                    let publishers =
                        Sizing::for_robots(members.min(service_names::POSE_SHARD)).ports + 1;
                    create(node, Service::Pose(shard), |n| {
                        let b = s.pubsub::<PoseMsg>(node, n, publishers, 4).history_size(0);
                        if relay {
                            b.max_subscribers(1 + MONITORS + 4)
                        } else {
                            b
                        }
                        .create()
                    })
                })
                .collect::<Result<_>>()?,
            // For monitors alone; the last few kept for one that attaches late.
            events: create(node, Service::Events, |n| {
                s.pubsub::<EventMsg>(node, n, 1, EVENTS_QUEUED)
                    .history_size(EVENTS_KEPT)
                    .max_subscribers(MONITORS + BRIDGES)
                    .create()
            })?,
            status: create(node, Service::Status, |n| {
                s.pubsub::<StatusMsg>(node, n, 1, 2).create()
            })?,
            control: create(node, Service::Control, |n| {
                s.pubsub::<ControlMsg>(node, n, MONITORS, 8)
                    .history_size(0)
                    .create()
            })?,
            admit: create(node, Service::Admit, |n| {
                s.pubsub::<AdmitMsg>(node, n, 1, 4).history_size(0).create()
            })?,
            // Read by the world alone, once per checkpoint: a publisher's memory is its slice
            // times the slots of its subscribers, so the slots are few.
            state: create(node, Service::State, |n| {
                s.pubsub::<[u8]>(node, n, s.ports, 2)
                    .history_size(0)
                    .max_subscribers(2)
                    .create()
            })?,
            resume: create(node, Service::Resume, |n| {
                s.pubsub::<[u8]>(node, n, 1, 1).create()
            })?,
            // Whole poses for the bridges (their far monitors show them); agents read only
            // the positions.
            snapshot: if relay {
                Some(create(node, Service::Snapshot, |n| {
                    s.pubsub::<[PoseMsg]>(node, n, 1, 2)
                        .max_subscribers(BRIDGES)
                        .create()
                })?)
            } else {
                None
            },
            positions: if relay {
                Some(create(node, Service::Positions, |n| {
                    s.pubsub::<[PeerPos]>(node, n, 1, 2).create()
                })?)
            } else {
                None
            },
            // The world is the one publisher: while it lives, nobody else can bind a robot.
            bindings: if relay {
                None
            } else {
                Some(create(node, Service::Bindings, |n| {
                    s.pubsub::<[BindingMsg]>(node, n, 1, 4).create()
                })?)
            },
        })
    }
}

/// Calls `on` with the samples `subscriber` of `service` has received, but at most as many as
/// the queues of every publisher hold at once, so the call ends however fast a publisher
/// refills its queue.
///
/// iceoryx2 gives every publisher a queue of its own at each subscriber (the buffer is per
/// connection, and a full one drops its own oldest sample), so a flood fills only the
/// flooder's queue and never pushes out a pose another publisher sent. What a flood could do
/// is keep a loop of `receive` busy: a receive looks at the connections in turn from the
/// first, and one refilled as fast as it is read would keep an unbounded drain from ever
/// ending. Whatever is left is read by the next call.
pub(crate) fn drain<T: std::fmt::Debug + ZeroCopySend>(
    service: &PubSub<T>,
    subscriber: &iceoryx2::port::subscriber::Subscriber<ipc::Service, T, ()>,
    mut on: impl FnMut(iceoryx2::sample::Sample<ipc::Service, T, ()>),
) -> Result<()> {
    let bound = service.static_config().max_publishers() * subscriber.buffer_size();
    for _ in 0..bound {
        match subscriber.receive().map_err(port("receive poses"))? {
            Some(s) => on(s),
            None => break,
        }
    }
    Ok(())
}

/// Sends `items` as one sample of `publisher`; `what` names them in an error.
pub(crate) fn send_slice<T: std::fmt::Debug + ZeroCopySend + Copy>(
    publisher: &iceoryx2::port::publisher::Publisher<ipc::Service, [T], ()>,
    items: &[T],
    what: &str,
) -> Result<()> {
    publisher
        .loan_slice_uninit(items.len())
        .map_err(port(&format!("loan {what}")))?
        .write_from_slice(items)
        .send()
        .map_err(port(&format!("send {what}")))?;
    Ok(())
}

/// Opens the swarm's publish-subscribe service `service` carrying one `T` a sample.
pub(crate) fn open<T: std::fmt::Debug + ZeroCopySend>(
    node: &SwarmNode,
    service: Service,
) -> Result<PubSub<T>> {
    node.raw()
        .service_builder(&service.service_name(node.swarm())?)
        .publish_subscribe::<T>()
        .open()
        .map_err(port(&format!("open the {} service", service.label())))
}

/// A publisher of one robot's states for the world's checkpoints, made when the first state
/// goes out (most runs take no checkpoint).
#[derive(Default)]
pub(crate) struct StateOut(
    std::cell::RefCell<Option<iceoryx2::port::publisher::Publisher<ipc::Service, [u8], ()>>>,
);

impl StateOut {
    /// Sends `state`, an encoded `swarm_common::run::resume::RobotCheckpoint`.
    pub(crate) fn send(&self, node: &SwarmNode, state: &[u8]) -> Result<()> {
        let mut out = self.0.borrow_mut();
        if out.is_none() {
            // A state grows as its perception remembers more: the publisher makes room.
            let publisher = open_slice::<u8>(node, Service::State)?
                .publisher_builder()
                .initial_max_slice_len(state.len().max(1))
                .allocation_strategy(AllocationStrategy::PowerOfTwo)
                .create()
                .map_err(port("publish the robot's state"))?;
            *out = Some(publisher);
        }
        match out.as_ref() {
            Some(publisher) => send_slice(publisher, state, "the robot's state"),
            None => Ok(()),
        }
    }
}

/// Opens the swarm's publish-subscribe service `service` carrying a slice of `T` a sample.
pub(crate) fn open_slice<T: std::fmt::Debug + ZeroCopySend>(
    node: &SwarmNode,
    service: Service,
) -> Result<PubSub<[T]>> {
    node.raw()
        .service_builder(&service.service_name(node.swarm())?)
        .publish_subscribe::<[T]>()
        .open()
        .map_err(port(&format!("open the {} service", service.label())))
}
