//! An agent's ports: how a robot joins a swarm, hears ticks and admissions, reads its peers
//! (from their publishers in the mesh, from the world's snapshot in the relay) and publishes
//! its pose. The world created every service; the agent only opens them.

use std::cell::{Cell, RefCell};
use std::time::{Duration, Instant};

use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use swarm_common::model::id::RobotId;

use crate::doorbell::Doorbell;
use crate::error::{IpcError, Result, port};
use crate::liveness;
use crate::node::{Role, StopFlag, SwarmNode};
use crate::sender::{PeerBindings, SenderId};
use crate::services::{self, Service};
use crate::wire::service_names::SwarmName;
use crate::wire::{
    AdmitMsg, Announcement, BindingMsg, PeerPos, PoseMsg, TickMsg, Topology, service_names,
};

/// The ports of one agent.
pub struct AgentPorts {
    announcement: Announcement,
    id: RobotId,
    world_seen: bool,
    tick: Subscriber<ipc::Service, TickMsg, ()>,
    bell: Doorbell,
    /// The doorbell's count when the agent last looked for what the world sent.
    rung: Cell<u32>,
    pose_out: Publisher<ipc::Service, PoseMsg, ()>,
    peers_in: PeersIn,
    admit: Subscriber<ipc::Service, AdmitMsg, ()>,
    last_sent: Cell<Option<PoseMsg>>,
    /// Where the robot's state goes at a checkpoint, opened at the first.
    state_out: services::StateOut,
    /// What a resumed run goes on from, until taken.
    resumed: RefCell<Option<ResumedRun>>,
    /// Dropped last: dropping the node removes the agent's shared-memory resources.
    node: SwarmNode,
}

/// Where peers' poses come from: the seam between the topologies.
enum PeersIn {
    /// From every peer's publisher, each taken only from the publisher the world bound to it.
    Mesh {
        /// One subscriber per pose shard, with the shard's service.
        poses: Vec<(
            services::PubSub<PoseMsg>,
            Subscriber<ipc::Service, PoseMsg, ()>,
        )>,
        bindings: Subscriber<ipc::Service, [BindingMsg], ()>,
        bound: RefCell<PeerBindings>,
    },
    /// From the world's positions of every robot (the world is its one publisher).
    Relay(Subscriber<ipc::Service, [PeerPos], ()>),
}

/// The ports an agent opens on the world's services.
struct Ports {
    tick: Subscriber<ipc::Service, TickMsg, ()>,
    admit: Subscriber<ipc::Service, AdmitMsg, ()>,
    pose_out: Publisher<ipc::Service, PoseMsg, ()>,
    peers_in: PeersIn,
}

impl Ports {
    fn open(node: &SwarmNode, announcement: &Announcement, id: RobotId) -> Result<Self> {
        let robots = announcement.config.robots.len();
        let pose =
            services::open::<PoseMsg>(node, Service::Pose(service_names::pose_shard_of(id)))?;
        let peers_in = match announcement.topology {
            Topology::Mesh => PeersIn::Mesh {
                poses: (0..service_names::pose_shards(robots))
                    .map(|shard| {
                        let service = services::open::<PoseMsg>(node, Service::Pose(shard))?;
                        let sub = service
                            .subscriber_builder()
                            .create()
                            .map_err(port("subscribe to poses"))?;
                        Ok((service, sub))
                    })
                    .collect::<Result<_>>()?,
                bindings: services::open_slice::<BindingMsg>(node, Service::Bindings)?
                    .subscriber_builder()
                    .create()
                    .map_err(port("subscribe to bindings"))?,
                bound: RefCell::new(PeerBindings::new(announcement.session, robots)),
            },
            Topology::Relay => PeersIn::Relay(
                services::open_slice::<PeerPos>(node, Service::Positions)?
                    .subscriber_builder()
                    .create()
                    .map_err(port("subscribe to positions"))?,
            ),
        };
        Ok(Self {
            tick: services::open::<TickMsg>(node, Service::Tick)?
                .subscriber_builder()
                .create()
                .map_err(port("subscribe to ticks"))?,
            admit: services::open::<AdmitMsg>(node, Service::Admit)?
                .subscriber_builder()
                .create()
                .map_err(port("subscribe to admissions"))?,
            pose_out: pose
                .publisher_builder()
                .create()
                .map_err(port("publish poses"))?,
            peers_in,
        })
    }
}

impl AgentPorts {
    /// Joins `swarm` as robot `id`, waiting up to `wait` for a world to announce a run. With
    /// `SWARM_TRACE_JOIN` set in the environment the agent prints each phase of the join as it
    /// ends (`join phase: …`), and at the end when each ended (`join trace: …`), counted from
    /// its start: how the start-up time of a large swarm was profiled, and where a join that
    /// stalls stopped.
    pub fn join(swarm: &SwarmName, id: RobotId, wait: Duration) -> Result<Self> {
        let t0 = Instant::now();
        let trace = std::env::var_os("SWARM_TRACE_JOIN").is_some();
        // Each phase as it is reached, so that a join that stalls says where.
        let reached = |phase: &str| {
            if trace {
                swarm_common::eline!(
                    "swarm-agent {id}: join phase: {phase} after {:.1} ms",
                    t0.elapsed().as_secs_f64() * 1e3
                );
            }
        };
        let node = SwarmNode::create(swarm, Role::Agent(id))?;
        let t_node = t0.elapsed();
        reached("node created");
        let announcement = wait_for_announcement(&node, &format!("swarm-agent {id}"), wait)?;
        let t_ann = t0.elapsed();
        reached("announcement read");
        let robots = announcement.config.robots.len();
        if id.index() >= robots {
            return Err(IpcError::NotInRun {
                swarm: swarm.to_string(),
                id: id.get(),
                robots,
            });
        }
        let peers = match announcement.topology {
            Topology::Mesh => crate::limits::MESH_AGENT_FDS_PER_PEER * robots as u64,
            Topology::Relay => 0,
        };
        crate::limits::open_files(peers + crate::limits::BASE_FDS)
            .map_err(|why| IpcError::Limit(format!("{robots} robots in the mesh: {why}")))?;
        // The announcement names its world's pid; only the process that holds the world's name
        // is that world (a stale announcement of a dead world, or a forged one, is not).
        let world_seen = node.world_pid() == Some(announcement.world_pid);
        if !world_seen {
            return Err(IpcError::BadAnnouncement(format!(
                "the announcement names world process {}, which does not hold swarm '{swarm}'",
                announcement.world_pid
            )));
        }
        let bell = node.world_doorbell(announcement.world_pid)?;
        let t_world = t0.elapsed();
        reached("world's doorbell held");
        let ports = match Ports::open(&node, &announcement, id) {
            // A restarted agent can come before the world has removed its dead predecessors,
            // whose ports still hold their slots: it removes them itself, once, and tries again.
            Err(e) if e.is_full() => {
                swarm_common::eline!(
                    "swarm-agent {id}: {e}: removing dead agents' ports and trying again"
                );
                // A clean-up that fails or is given up still leaves the retry: the world's own
                // may have made the room meanwhile.
                if let Err(why) =
                    crate::clean::inspect_within(swarm, true, crate::clean::CLEAN_WAIT)
                {
                    swarm_common::eline!("swarm-agent {id}: {why}");
                }
                Ports::open(&node, &announcement, id)?
            }
            other => other?,
        };
        let resumed = match announcement.resume {
            Some(_) => fetch_resumed(&node, &announcement, id)?,
            None => None,
        };
        let me = Self {
            state_out: services::StateOut::default(),
            resumed: RefCell::new(resumed),
            tick: ports.tick,
            admit: ports.admit,
            pose_out: ports.pose_out,
            peers_in: ports.peers_in,
            rung: Cell::new(bell.seen()),
            bell,
            announcement,
            id,
            world_seen,
            last_sent: Cell::new(None),
            node,
        };
        if trace {
            let ms = |d: Duration| d.as_secs_f64() * 1e3;
            swarm_common::eline!(
                "swarm-agent {id}: join trace: node {:.1} ms, announcement {:.1} ms, world checked {:.1} ms, ports {:.1} ms",
                ms(t_node),
                ms(t_ann),
                ms(t_world),
                ms(t0.elapsed())
            );
        }
        Ok(me)
    }

    /// The run as the world announced it.
    pub fn announcement(&self) -> &Announcement {
        &self.announcement
    }

    /// This robot's id.
    pub fn id(&self) -> RobotId {
        self.id
    }

    /// The swarm's name.
    pub fn swarm(&self) -> &SwarmName {
        self.node.swarm()
    }

    /// Whether SIGINT or SIGTERM arrived.
    pub fn stop_requested(&self) -> bool {
        self.node.stop_requested()
    }

    /// The newest tick of this session, if one arrived since the last call.
    pub fn latest_tick(&self) -> Result<Option<TickMsg>> {
        let mut latest = None;
        while let Some(s) = self.tick.receive().map_err(port("receive ticks"))? {
            if s.session == self.announcement.session {
                latest = Some(*s);
            }
        }
        Ok(latest)
    }

    /// An admission of this robot, if the world sent one.
    pub fn admission(&self) -> Result<Option<AdmitMsg>> {
        let mut found = None;
        while let Some(s) = self.admit.receive().map_err(port("receive admissions"))? {
            if s.session == self.announcement.session && s.id == self.id.get() {
                found = Some(*s);
            }
        }
        Ok(found)
    }

    /// Blocks until the world rang since the agent last looked, or `timeout` passes. A signal
    /// that interrupts the wait (SIGCONT after a SIGSTOP, say) is a spurious wake-up.
    pub fn wait_for_wake(&self, timeout: Duration) {
        self.bell.wait(self.rung.get(), timeout);
        // Read before the caller looks for ticks: anything sent after this rings again.
        self.rung.set(self.bell.seen());
    }

    /// Calls `on` with the position of every peer pose that arrived from the publisher that
    /// speaks for its robot (the mesh; nothing in the relay).
    pub fn drain_peers(&self, mut on: impl FnMut(&PeerPos)) -> Result<()> {
        match &self.peers_in {
            PeersIn::Mesh {
                poses,
                bindings,
                bound,
            } => {
                let mut bound = bound.borrow_mut();
                // Bindings first: the world sent them before the tick, so before any pose sent
                // in answer to it.
                let mut on_pose = |p: &PoseMsg| on(&PeerPos::from(p));
                while let Some(b) = bindings.receive().map_err(port("receive bindings"))? {
                    bound.rebind(b.payload(), &mut on_pose);
                }
                for (service, shard) in poses {
                    services::drain(service, shard, |s| {
                        bound.offer(
                            &s,
                            SenderId::new(s.header().publisher_id().value()),
                            &mut on_pose,
                        );
                    })?;
                }
            }
            // The relay's positions are read in place, by `latest_positions`.
            PeersIn::Relay(_) => {}
        }
        Ok(())
    }

    /// Calls `f` with the newest positions of every robot the world published since the last
    /// call (relay only), in place in shared memory; `None` if none came.
    pub fn latest_positions<R>(&self, f: impl FnOnce(&[PeerPos]) -> R) -> Result<Option<R>> {
        let PeersIn::Relay(sub) = &self.peers_in else {
            return Ok(None);
        };
        let mut latest = None;
        while let Some(s) = sub.receive().map_err(port("receive positions"))? {
            latest = Some(s);
        }
        Ok(latest.map(|s| f(s.payload())))
    }

    /// Publishes this robot's answer to a tick: its pose, then its `done` counted as an answer
    /// on the doorbell, so only the last robot to answer wakes the world.
    pub fn answer(&self, msg: &PoseMsg) -> Result<()> {
        self.send(msg)?;
        self.bell.signal(self.id, true);
        Ok(())
    }

    /// Publishes this robot's pose, then tells the world. The `done` follows the send, which
    /// has delivered the pose to every subscriber: when the world holds every `done`, every
    /// peer holds every pose.
    pub fn publish(&self, msg: &PoseMsg) -> Result<()> {
        self.send(msg)?;
        self.bell.signal(self.id, false);
        Ok(())
    }

    fn send(&self, msg: &PoseMsg) -> Result<()> {
        self.last_sent.set(Some(*msg));
        self.pose_out
            .loan_uninit()
            .map_err(port("loan a pose sample"))?
            .write_payload(*msg)
            .send()
            .map_err(port("send the pose"))?;
        Ok(())
    }

    /// While the ticks stop, sends the last pose again (without a `done`: it answers nothing),
    /// so a monitor that attaches to a paused swarm sees every robot. Peers and the world take
    /// poses only for the step they need, so a repeat changes nothing for them.
    pub fn repeat_last_pose(&self) {
        if let Some(last) = self.last_sent.get() {
            let _ = self.pose_out.send_copy(last);
        }
    }

    /// Asks again to join, with a `done` that answers no tick. An agent out of the roster
    /// repeats its request until it is a member: an admission can lapse (the world gave up
    /// waiting for the confirmation on a loaded machine) and the world forgets the request then;
    /// and a join's `done` that reached the world ahead of its pose (a bridge's new publisher
    /// still connecting) was taken back, so the repeat signals again.
    pub fn ask_to_join(&self, msg: &PoseMsg) {
        self.last_sent.set(Some(*msg));
        if self.pose_out.send_copy(*msg).is_ok() {
            self.bell.signal(self.id, false);
        }
    }

    /// What the run resumes from, if it is resumed; once.
    pub fn take_resumed(&self) -> Option<ResumedRun> {
        self.resumed.borrow_mut().take()
    }

    /// Sends the robot's state (encoded) to the world for a checkpoint.
    pub fn save_state(&self, state: &[u8]) -> Result<()> {
        self.state_out.send(&self.node, state)
    }

    /// Whether the world's process lives. It reads `/proc` rather than listing iceoryx2
    /// nodes, which costs milliseconds per call and would make an idle swarm use measurable CPU.
    pub fn world_alive(&self) -> bool {
        self.world_seen && liveness::process_alive(self.announcement.world_pid)
    }
}

/// What a resumed run gives one robot to go on from its checkpoint.
#[derive(Clone, Debug)]
pub struct ResumedRun {
    /// Its state (a `swarm_common::run::resume::RobotCheckpoint`, encoded, as its agent sent it
    /// then), or `None` if it was out of the roster.
    pub state: Option<Vec<u8>>,
    /// Every robot's pose at the checkpoint, by id: its peers as it first sees them.
    pub poses: Vec<swarm_common::model::state::Pose>,
}

/// Robot `id`'s part of the states a resumed run goes on from, waited for as long as the
/// announcing world lives.
fn fetch_resumed(
    node: &SwarmNode,
    announcement: &Announcement,
    id: RobotId,
) -> Result<Option<ResumedRun>> {
    use swarm_common::run::resume::table;
    let table = resume_table(node, announcement)?;
    let poses = table::poses(&table).map_err(IpcError::BadAnnouncement)?;
    let state = table::part(&table, id)
        .map(|p| p.map(<[u8]>::to_vec))
        .map_err(IpcError::BadAnnouncement)?;
    Ok(Some(ResumedRun { state, poses }))
}

/// The states a resumed run goes on from (a `swarm_common::run::resume::table` of every robot of
/// the run), waited for as long as the announcing world lives.
pub(crate) fn resume_table(node: &SwarmNode, announcement: &Announcement) -> Result<Vec<u8>> {
    let subscriber = services::open_slice::<u8>(node, Service::Resume)?
        .subscriber_builder()
        .create()
        .map_err(port("subscribe to the robots' states"))?;
    let mut looked = Instant::now();
    loop {
        if node.stop_flag().is_raised() {
            return Err(IpcError::Interrupted("the robots' states"));
        }
        if let Some(sample) = subscriber
            .receive()
            .map_err(port("receive the robots' states"))?
        {
            let table = sample.payload();
            let poses = swarm_common::run::resume::table::poses(table)
                .map_err(IpcError::BadAnnouncement)?;
            if poses.len() != announcement.config.robots.len() {
                return Err(IpcError::BadAnnouncement(format!(
                    "the resumed run's states are of {} robots, not {}",
                    poses.len(),
                    announcement.config.robots.len()
                )));
            }
            return Ok(table.to_vec());
        }
        std::thread::sleep(Duration::from_millis(5));
        if looked.elapsed() >= Duration::from_millis(200) {
            if !liveness::process_alive(announcement.world_pid) {
                return Err(IpcError::BadAnnouncement(format!(
                    "world process {} announced a resumed run and died before it sent the robots' states",
                    announcement.world_pid
                )));
            }
            looked = Instant::now();
        }
    }
}

/// How long a subscription to the announcement may stay silent before it is made again.
const STALE_ANNOUNCEMENT: Duration = Duration::from_secs(1);

/// Waits for the run announcement of `node`'s swarm. `wait` bounds only the time without a
/// world: once a live process holds the world's name, the agent waits as long as that process
/// lives, however long a busy machine takes it to announce (a world starting 1,024 agents took
/// longer than any fixed wait).
pub(crate) fn wait_for_announcement(
    node: &SwarmNode,
    who: &str,
    wait: Duration,
) -> Result<Announcement> {
    let started = Instant::now();
    let mut deadline = started + wait;
    let stop: &StopFlag = node.stop_flag();
    let no_world = || IpcError::NoWorld {
        swarm: node.swarm().to_string(),
        waited_s: wait.as_secs_f64(),
    };
    let mut said_waiting = false;
    loop {
        if stop.is_raised() {
            return Err(IpcError::Interrupted("a world"));
        }
        // Only a live world's announcement is worth opening (a dead one's service may linger:
        // a world removes what its dead predecessor left before it takes the name).
        let holder = node.world_pid();
        if holder.is_some() {
            deadline = Instant::now() + wait;
        } else if Instant::now() >= deadline {
            return Err(no_world());
        }
        let opened = if holder.is_some() {
            services::open_slice::<u8>(node, Service::Config).ok()
        } else {
            None
        };
        let Some(service) = opened else {
            // A script starts the world and its agents together; say something only when the
            // world is really not there.
            if !said_waiting && started.elapsed() > Duration::from_millis(500) {
                swarm_common::eline!(
                    "{who}: waiting for a world on swarm '{}' (up to {:.1} s)",
                    node.swarm(),
                    wait.as_secs_f64()
                );
                said_waiting = true;
            }
            std::thread::sleep(Duration::from_millis(20));
            continue;
        };
        let subscriber = service
            .subscriber_builder()
            .create()
            .map_err(port("subscribe to the run announcement"))?;
        // The world's publisher delivers its history to new subscribers on its own schedule.
        // Should the world that holds the name change meanwhile (it died, another came), the
        // subscription is made again, on the new world's service.
        let mut looked = Instant::now();
        let subscribed = Instant::now();
        while !stop.is_raised() {
            if let Some(sample) = subscriber
                .receive()
                .map_err(port("receive the run announcement"))?
            {
                let announcement = Announcement::from_bytes(sample.payload())
                    .map_err(IpcError::BadAnnouncement)?;
                if Some(announcement.world_pid) == holder {
                    return Ok(announcement);
                }
                // A dead world's announcement, read from its service before the world that now
                // holds the name made its own: not an error, only too early.
                std::thread::sleep(Duration::from_millis(20));
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
            if looked.elapsed() >= Duration::from_millis(200) {
                if node.world_pid() != holder {
                    break;
                }
                looked = Instant::now();
            }
            // A live world serves its announcement every few milliseconds while its robots
            // join. Silence means the service opened is a dead world's, left over, and opened
            // between a new world taking the name and making its own: it is opened again.
            if subscribed.elapsed() >= STALE_ANNOUNCEMENT {
                break;
            }
        }
    }
}
