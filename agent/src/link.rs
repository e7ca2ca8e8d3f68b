//! The agent's iceoryx2 ports: how it joins a swarm, hears ticks and publishes its pose.
//! The world creates every service with limits sized for the swarm; the agent only opens them.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use iceoryx2::identifiers::UniqueNodeId;
use iceoryx2::node::NodeView;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use swarm_common::wire::{AdmitMsg, Announcement, PoseMsg, TickMsg, Topology, service_names};

use crate::peers::PeerTable;

/// Why an agent stopped.
#[derive(Debug, thiserror::Error)]
pub enum AgentError {
    /// Bad usage: a bad swarm name, an id the run does not have, an id already taken.
    #[error("{0}")]
    Usage(String),
    /// No world appeared in time.
    #[error("{0}")]
    NoWorld(String),
    /// The world went away during the run.
    #[error("{0}")]
    WorldGone(String),
    /// The lockstep broke.
    #[error("{0}")]
    Protocol(String),
    /// The world took this robot out of the roster (it hung, or sent implausible data).
    #[error("{0}")]
    Evicted(String),
    /// iceoryx2 refused an operation.
    #[error("{0}")]
    Ipc(String),
}

impl AgentError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Usage(_) => 2,
            _ => 1,
        }
    }
}

fn ipc<E: std::fmt::Debug>(what: &str) -> impl FnOnce(E) -> AgentError + '_ {
    move |e| AgentError::Ipc(format!("{what}: {e:?}"))
}

fn service_name(name: &str) -> Result<ServiceName, AgentError> {
    name.try_into().map_err(ipc("invalid service name"))
}

/// The ports of one agent.
pub struct Link {
    /// Held for the run: dropping the node removes the agent's shared-memory resources.
    _node: Node<ipc::Service>,
    stop: Arc<AtomicBool>,
    /// The run as the world announced it.
    pub announcement: Announcement,
    /// This robot's id.
    pub id: u32,
    swarm: String,
    world: Option<UniqueNodeId>,
    tick: Subscriber<ipc::Service, TickMsg, ()>,
    wake: Listener<ipc::Service>,
    done: Notifier<ipc::Service>,
    pose_out: Publisher<ipc::Service, PoseMsg, ()>,
    peers_in: PeersIn,
    admit: Subscriber<ipc::Service, AdmitMsg, ()>,
    last_sent: std::cell::Cell<Option<PoseMsg>>,
}

/// Where peers' poses come from: the seam between the topologies.
enum PeersIn {
    Mesh(Subscriber<ipc::Service, PoseMsg, ()>),
    Relay(Subscriber<ipc::Service, [PoseMsg], ()>),
}

impl Link {
    /// Joins `swarm` as robot `id`, waiting up to `wait` for a world to announce a run.
    pub fn join(swarm: &str, id: u32, wait: Duration) -> Result<Self, AgentError> {
        let node_name = service_names::agent_node(swarm, id);
        let stop = stop_flag()?;
        let node = NodeBuilder::new()
            .name(
                &node_name
                    .as_str()
                    .try_into()
                    .map_err(ipc("invalid node name"))?,
            )
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(ipc("cannot create the agent's iceoryx2 node"))?;
        // Checked the moment this node exists, so that of two agents started with one id the
        // one already running keeps it: a node that finds a namesake leaves. (If both start
        // in the same instant both may leave, never both stay.)
        if let Some(pid) = other_alive_node(&node, &node_name)? {
            return Err(AgentError::Usage(format!(
                "robot id {id} of swarm '{swarm}' is already taken by process {pid}"
            )));
        }
        let announcement = wait_for_announcement(&node, &stop, swarm, id, wait)?;
        let robots = announcement.config.robots.len();
        if id == 0 || usize::try_from(id).map_or(true, |i| i > robots) {
            return Err(AgentError::Usage(format!(
                "robot id {id} is not in swarm '{swarm}' (its robots are 1..{robots})"
            )));
        }
        let world = find_world(&node, swarm)?;
        let tick = node
            .service_builder(&service_name(&service_names::tick(swarm))?)
            .publish_subscribe::<TickMsg>()
            .open()
            .map_err(ipc("cannot open the tick service"))?
            .subscriber_builder()
            .create()
            .map_err(ipc("cannot subscribe to ticks"))?;
        let wake = node
            .service_builder(&service_name(&service_names::wake(swarm))?)
            .event()
            .open()
            .map_err(ipc("cannot open the wake service"))?
            .listener_builder()
            .create()
            .map_err(ipc("cannot listen for ticks"))?;
        let done = node
            .service_builder(&service_name(&service_names::done(swarm))?)
            .event()
            .open()
            .map_err(ipc("cannot open the done service"))?
            .notifier_builder()
            .default_event_id(EventId::new(usize::try_from(id).expect("id fits usize")))
            .create()
            .map_err(ipc("cannot create the done notifier"))?;
        let admit = node
            .service_builder(&service_name(&service_names::admit(swarm))?)
            .publish_subscribe::<AdmitMsg>()
            .open()
            .map_err(ipc("cannot open the admit service"))?
            .subscriber_builder()
            .create()
            .map_err(ipc("cannot subscribe to admissions"))?;
        let pose = node
            .service_builder(&service_name(&service_names::pose(swarm))?)
            .publish_subscribe::<PoseMsg>()
            .open()
            .map_err(ipc("cannot open the pose service"))?;
        let pose_out = pose
            .publisher_builder()
            .create()
            .map_err(ipc("cannot publish poses"))?;
        let peers_in = match announcement.topology {
            Topology::Mesh => PeersIn::Mesh(
                pose.subscriber_builder()
                    .create()
                    .map_err(ipc("cannot subscribe to poses"))?,
            ),
            Topology::Relay => PeersIn::Relay(
                node.service_builder(&service_name(&service_names::snapshot(swarm))?)
                    .publish_subscribe::<[PoseMsg]>()
                    .open()
                    .map_err(ipc("cannot open the snapshot service"))?
                    .subscriber_builder()
                    .create()
                    .map_err(ipc("cannot subscribe to snapshots"))?,
            ),
        };
        Ok(Self {
            _node: node,
            stop,
            announcement,
            id,
            swarm: swarm.to_owned(),
            world,
            tick,
            wake,
            done,
            pose_out,
            peers_in,
            admit,
            last_sent: std::cell::Cell::new(None),
        })
    }

    /// The swarm's name.
    pub fn swarm(&self) -> &str {
        &self.swarm
    }

    /// Whether SIGINT or SIGTERM arrived.
    pub fn termination_requested(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// The newest tick of this session, if one arrived since the last call.
    pub fn latest_tick(&self) -> Result<Option<TickMsg>, AgentError> {
        let mut latest = None;
        while let Some(s) = self.tick.receive().map_err(ipc("cannot receive ticks"))? {
            if s.session == self.announcement.session {
                latest = Some(*s);
            }
        }
        Ok(latest)
    }

    /// An admission of this robot, if the world sent one.
    pub fn admission(&self) -> Result<Option<AdmitMsg>, AgentError> {
        let mut found = None;
        while let Some(s) = self
            .admit
            .receive()
            .map_err(ipc("cannot receive admissions"))?
        {
            if s.session == self.announcement.session && s.id == self.id {
                found = Some(*s);
            }
        }
        Ok(found)
    }

    /// Blocks until the world wakes the agents or `timeout` passes. A signal that interrupts
    /// the wait (SIGCONT after a SIGSTOP, say) is a spurious wake-up, not a failure.
    pub fn wait_for_wake(&self, timeout: Duration) -> Result<(), AgentError> {
        match self.wake.timed_wait(|_| {}, timeout) {
            Ok(_) => Ok(()),
            Err(e) if format!("{e:?}").contains("Interrupt") => Ok(()),
            Err(e) => Err(AgentError::Ipc(format!("cannot wait for ticks: {e:?}"))),
        }
    }

    /// Moves every peer pose that arrived into `table`.
    pub fn drain_peers(&self, table: &mut PeerTable) -> Result<(), AgentError> {
        match &self.peers_in {
            PeersIn::Mesh(sub) => {
                while let Some(s) = sub.receive().map_err(ipc("cannot receive poses"))? {
                    table.offer(&s);
                }
            }
            PeersIn::Relay(sub) => {
                while let Some(s) = sub.receive().map_err(ipc("cannot receive snapshots"))? {
                    for p in s.payload() {
                        table.offer(p);
                    }
                }
            }
        }
        Ok(())
    }

    /// Publishes this robot's pose and tells the world.
    pub fn publish(&self, msg: &PoseMsg) -> Result<(), AgentError> {
        self.last_sent.set(Some(*msg));
        self.pose_out
            .loan_uninit()
            .map_err(ipc("cannot loan a pose sample"))?
            .write_payload(*msg)
            .send()
            .map_err(ipc("cannot send the pose"))?;
        self.done.notify().map_err(ipc("cannot notify the world"))?;
        Ok(())
    }

    /// Fails with [`AgentError::WorldGone`] if the world's process is gone (or a zombie). It
    /// reads `/proc` rather than listing iceoryx2 nodes, which costs milliseconds per call and
    /// would make an idle swarm use measurable CPU.
    pub fn check_world_alive(&self) -> Result<(), AgentError> {
        // While the ticks stop, send the last pose again (without a `done`: it answers nothing)
        // so a monitor that attaches to a paused swarm sees every robot. Peers and the world
        // take poses only for the step they need, so a repeat changes nothing for them.
        if let Some(last) = self.last_sent.get() {
            let _ = self.pose_out.send_copy(last);
        }
        let pid = self.announcement.world_pid;
        let alive = std::fs::read_to_string(format!("/proc/{pid}/stat"))
            .is_ok_and(|s| swarm_common::procstat::alive(&s));
        if alive && self.world.is_some() {
            Ok(())
        } else {
            Err(AgentError::WorldGone(format!(
                "the world of swarm '{}' (pid {pid}) is gone; exiting",
                self.swarm
            )))
        }
    }
}

/// A flag set by SIGINT and SIGTERM. iceoryx2's own signal handling is off: its
/// `termination_requested` consumes the signal, so any library call could swallow a Ctrl-C.
fn stop_flag() -> Result<Arc<AtomicBool>, AgentError> {
    let flag = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&flag))
            .map_err(|e| AgentError::Ipc(format!("cannot handle signal {sig}: {e}")))?;
    }
    Ok(flag)
}

fn wait_for_announcement(
    node: &Node<ipc::Service>,
    stop: &AtomicBool,
    swarm: &str,
    id: u32,
    wait: Duration,
) -> Result<Announcement, AgentError> {
    let started = Instant::now();
    let deadline = started + wait;
    let name = service_name(&service_names::config(swarm))?;
    let mut said_waiting = false;
    let no_world = || {
        AgentError::NoWorld(format!(
            "no world announced a run on swarm '{swarm}' within {:.1} s; start swarm-world first",
            wait.as_secs_f64()
        ))
    };
    let subscriber = loop {
        match node
            .service_builder(&name)
            .publish_subscribe::<[u8]>()
            .open()
        {
            Ok(service) => {
                break service
                    .subscriber_builder()
                    .create()
                    .map_err(ipc("cannot subscribe to the run announcement"))?;
            }
            Err(_) if Instant::now() < deadline => {
                // A script starts the world and its agents together; say something only when
                // the world is really not there.
                if !said_waiting && started.elapsed() > Duration::from_millis(500) {
                    eprintln!(
                        "swarm-agent {id}: waiting for a world on swarm '{swarm}' (up to {:.1} s)",
                        wait.as_secs_f64()
                    );
                    said_waiting = true;
                }
                std::thread::sleep(Duration::from_millis(20));
                if stop.load(Ordering::Relaxed) {
                    return Err(AgentError::NoWorld(
                        "interrupted while waiting for a world".into(),
                    ));
                }
            }
            Err(_) => return Err(no_world()),
        }
    };
    // The world's publisher delivers its history to new subscribers on its own schedule.
    loop {
        if let Some(sample) = subscriber
            .receive()
            .map_err(ipc("cannot receive the run announcement"))?
        {
            return Announcement::from_bytes(sample.payload())
                .map_err(|e| AgentError::Protocol(format!("unreadable run announcement: {e}")));
        }
        if Instant::now() >= deadline {
            return Err(no_world());
        }
        std::thread::sleep(Duration::from_millis(5));
        if stop.load(Ordering::Relaxed) {
            return Err(AgentError::NoWorld(
                "interrupted while waiting for a world".into(),
            ));
        }
    }
}

/// The pid of another live node with `name`, if any.
fn other_alive_node(node: &Node<ipc::Service>, name: &str) -> Result<Option<u32>, AgentError> {
    let mut found = None;
    Node::<ipc::Service>::list(node.config(), |state| {
        if let NodeState::Alive(view) = &state
            && view.id() != node.id()
            && let Some(d) = view.details()
            && d.name().as_str() == name
        {
            found = Some(d.process_id().value());
        }
        CallbackProgression::Continue
    })
    .map_err(ipc("cannot list nodes"))?;
    Ok(found.map(|p| u32::try_from(p).unwrap_or(0)))
}

fn find_world(node: &Node<ipc::Service>, swarm: &str) -> Result<Option<UniqueNodeId>, AgentError> {
    let name = service_names::world_node(swarm);
    let mut found = None;
    Node::<ipc::Service>::list(node.config(), |state| {
        if let NodeState::Alive(view) = &state
            && view
                .details()
                .as_ref()
                .is_some_and(|d| d.name().as_str() == name)
        {
            found = Some(*view.id());
        }
        CallbackProgression::Continue
    })
    .map_err(ipc("cannot list nodes"))?;
    Ok(found)
}
