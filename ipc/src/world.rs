//! The world's ports: it creates every service of its swarm, announces the run, ticks and
//! wakes the agents, hears their `done`s and poses, and talks to monitors. The ports are
//! private; the world uses them through what it means to do.

use std::cell::RefCell;
use std::time::Duration;

use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections as _;
use iceoryx2::prelude::*;
use swarm_common::model::id::RobotId;

use crate::error::{Result, port};
use crate::node::{Role, SwarmNode};
use crate::services::{Created, PubSub, Sizing, send_slice};
use crate::wire::service_names::SwarmName;
use crate::wire::{
    AdmitMsg, BindingMsg, ControlMsg, EventMsg, PeerPos, PoseMsg, StatusMsg, TickMsg, Topology,
    service_names,
};

/// A publisher of up to `len` elements a sample on `service`, if the topology has it.
fn slice_publisher<T: std::fmt::Debug + ZeroCopySend>(
    service: Option<&PubSub<[T]>>,
    len: usize,
    what: &str,
) -> Result<Option<Publisher<ipc::Service, [T], ()>>> {
    service
        .map(|s| {
            s.publisher_builder()
                .initial_max_slice_len(len)
                .create()
                .map_err(port(&format!("create the {what} publisher")))
        })
        .transpose()
}

/// The world's ports.
pub struct WorldPorts {
    config_out: Publisher<ipc::Service, [u8], ()>,
    tick_out: Publisher<ipc::Service, TickMsg, ()>,
    /// Each robot's signal count on the doorbell when the world last read it.
    signals_seen: RefCell<Vec<u32>>,
    /// One subscriber per pose shard.
    poses_in: Vec<Subscriber<ipc::Service, PoseMsg, ()>>,
    snapshot_out: Option<Publisher<ipc::Service, [PoseMsg], ()>>,
    positions_out: Option<Publisher<ipc::Service, [PeerPos], ()>>,
    bindings_out: Option<Publisher<ipc::Service, [BindingMsg], ()>>,
    status_out: Publisher<ipc::Service, StatusMsg, ()>,
    events_out: Publisher<ipc::Service, EventMsg, ()>,
    pose_service: Vec<PubSub<PoseMsg>>,
    admit_out: Publisher<ipc::Service, AdmitMsg, ()>,
    control_in: Subscriber<ipc::Service, ControlMsg, ()>,
    state_service: PubSub<[u8]>,
    state_in: Subscriber<ipc::Service, [u8], ()>,
    resume_service: PubSub<[u8]>,
    /// The robots' states of a resumed run, once offered.
    resume_out: Option<Publisher<ipc::Service, [u8], ()>>,
    /// Dropped last: dropping the node removes the world's shared-memory resources, which the
    /// ports above still use.
    node: SwarmNode,
}

impl WorldPorts {
    /// Creates the world's node and every service of `swarm` sized for `robots`, and publishes
    /// `announcement` (with history, so late agents and monitors read it).
    pub fn create(
        swarm: &SwarmName,
        robots: usize,
        announcement: &[u8],
        topology: Topology,
    ) -> Result<Self> {
        let node = SwarmNode::create(swarm, Role::World)?;
        let services = Created::all(
            &node,
            Sizing::for_robots(robots),
            topology == Topology::Relay,
        )?;
        let snapshot_out = slice_publisher(services.snapshot.as_ref(), robots, "snapshot")?;
        let positions_out = slice_publisher(services.positions.as_ref(), robots, "positions")?;
        let bindings_out = slice_publisher(services.bindings.as_ref(), robots, "bindings")?;
        let config_out = services
            .config
            .publisher_builder()
            .initial_max_slice_len(announcement.len())
            .create()
            .map_err(port("create the config publisher"))?;
        send_slice(&config_out, announcement, "the announcement")?;
        Ok(Self {
            tick_out: services
                .tick
                .publisher_builder()
                .create()
                .map_err(port("create the tick publisher"))?,
            signals_seen: RefCell::new(vec![0; robots]),
            poses_in: services
                .pose
                .iter()
                .map(|shard| {
                    shard
                        .subscriber_builder()
                        .buffer_size(4)
                        .create()
                        .map_err(port("subscribe to poses"))
                })
                .collect::<Result<_>>()?,
            status_out: services
                .status
                .publisher_builder()
                .create()
                .map_err(port("create the status publisher"))?,
            events_out: services
                .events
                .publisher_builder()
                .create()
                .map_err(port("create the events publisher"))?,
            control_in: services
                .control
                .subscriber_builder()
                .create()
                .map_err(port("subscribe to control requests"))?,
            admit_out: services
                .admit
                .publisher_builder()
                .create()
                .map_err(port("create the admit publisher"))?,
            state_in: services
                .state
                .subscriber_builder()
                .create()
                .map_err(port("subscribe to robots' states"))?,
            state_service: services.state,
            resume_service: services.resume,
            resume_out: None,
            pose_service: services.pose,
            config_out,
            snapshot_out,
            positions_out,
            bindings_out,
            node,
        })
    }

    /// Whether SIGINT or SIGTERM arrived.
    pub fn stop_requested(&self) -> bool {
        self.node.stop_requested()
    }

    /// The pid of the process that holds robot `id`'s name (see [`SwarmNode::agent_pid`]).
    pub fn agent_pid(&self, id: RobotId) -> Option<u32> {
        self.node.agent_pid(id)
    }

    /// Whether the run relays poses (the relay topology).
    pub fn relays(&self) -> bool {
        self.snapshot_out.is_some()
    }

    /// Lets late subscribers of the announcement receive it (history goes out on the
    /// publisher's connection updates).
    pub fn serve_announcement(&self) {
        let _ = self.config_out.update_connections();
        if let Some(p) = &self.resume_out {
            let _ = p.update_connections();
        }
    }

    /// Publishes, with history, the robots' states a resumed run goes on from (a
    /// `swarm_common::run::resume::table`); the announcement says the run is resumed.
    pub fn offer_resume(&mut self, table: &[u8]) -> Result<()> {
        let publisher = self
            .resume_service
            .publisher_builder()
            .initial_max_slice_len(table.len().max(1))
            .create()
            .map_err(port("create the resume publisher"))?;
        send_slice(&publisher, table, "the robots' states")?;
        self.resume_out = Some(publisher);
        Ok(())
    }

    /// Calls `on` with every robot state received since the last call (at most what the
    /// queues hold at once, see `services::drain`); what each says it is, the caller checks.
    pub fn drain_states(&self, mut on: impl FnMut(&[u8])) -> Result<()> {
        let bound =
            self.state_service.static_config().max_publishers() * self.state_in.buffer_size();
        for _ in 0..bound {
            match self
                .state_in
                .receive()
                .map_err(port("receive robots' states"))?
            {
                Some(s) => on(s.payload()),
                None => break,
            }
        }
        Ok(())
    }

    /// Publishes a tick and wakes the agents.
    pub fn tick(&self, msg: &TickMsg) -> Result<()> {
        // Before the tick goes out: an agent that finds it without waiting for the ring (its
        // wait timed out just then) answers into this count, not into the last tick's.
        if let Some(bell) = self.node.doorbell() {
            bell.expect(u32::try_from(msg.roster.len()).unwrap_or(u32::MAX));
        }
        self.tick_out
            .loan_uninit()
            .map_err(port("loan a tick"))?
            .write_payload(*msg)
            .send()
            .map_err(port("send the tick"))?;
        self.ring();
        Ok(())
    }

    /// Publishers on every pose service, for a world that speaks for its robots (replay).
    pub fn pose_publisher(&self) -> Result<PosePublisher> {
        let all = self
            .pose_service
            .iter()
            .map(|shard| {
                shard
                    .publisher_builder()
                    .create()
                    .map(Some)
                    .map_err(port("create a pose publisher"))
            })
            .collect::<Result<_>>()?;
        Ok(PosePublisher(all))
    }

    /// A publisher for robot `id`'s poses alone (a far bridge speaks for each robot of another
    /// host with its own, as the robot's agent would).
    pub fn robot_pose_publisher(&self, id: RobotId) -> Result<PosePublisher> {
        let shard = service_names::pose_shard_of(id);
        let mut all: Vec<_> = (0..self.pose_service.len()).map(|_| None).collect();
        if let (Some(service), Some(slot)) = (self.pose_service.get(shard), all.get_mut(shard)) {
            *slot = Some(
                service
                    .publisher_builder()
                    .create()
                    .map_err(port("create a pose publisher"))?,
            );
        }
        Ok(PosePublisher(all))
    }

    /// Tells a restarted agent it is admitted, and where it resumes.
    pub fn admit(&self, msg: &AdmitMsg) -> Result<()> {
        self.admit_out
            .loan_uninit()
            .map_err(port("loan an admission"))?
            .write_payload(*msg)
            .send()
            .map_err(port("send the admission"))?;
        // The newcomer sleeps in its wait for ticks; wake everyone (the others find no new
        // tick and go back to sleep).
        self.ring();
        Ok(())
    }

    fn ring(&self) {
        if let Some(bell) = self.node.doorbell() {
            bell.ring();
        }
    }

    /// Asks the agents to spin this long for the next tick before they sleep: about a tick
    /// while ticks follow each other, zero while the world paces, pauses or waits.
    pub fn set_spin(&self, spin: Duration) {
        if let Some(bell) = self.node.doorbell() {
            bell.set_spin(spin);
        }
    }

    /// Publishes the world's status for monitors.
    pub fn status(&self, msg: &StatusMsg) {
        // A monitor is a guest: failing to inform it never fails the run.
        if let Ok(s) = self.status_out.loan_uninit() {
            let _ = s.write_payload(*msg).send();
        }
        let _ = self.status_out.update_connections();
    }

    /// Publishes one of the run's events for monitors (a guest's queue that is full loses its
    /// oldest; the run never waits for it).
    pub fn event(&self, msg: &EventMsg) {
        if let Ok(s) = self.events_out.loan_uninit() {
            let _ = s.write_payload(*msg).send();
        }
    }

    /// Control requests from monitors since the last call.
    pub fn controls(&self) -> Vec<ControlMsg> {
        // Bounded as the pose drains are: a monitor that floods cannot keep the world here.
        let bound = crate::services::MONITORS * self.control_in.buffer_size();
        let mut out = Vec::new();
        while out.len() < bound
            && let Ok(Some(s)) = self.control_in.receive()
        {
            out.push(*s);
        }
        out
    }

    /// Tells the mesh's agents which publisher speaks for each robot, in id order (no-op in the
    /// relay, where agents read only the world's snapshot). Sent before the tick that needs it:
    /// an agent reads it before its peers' poses.
    pub fn bindings(&self, session: u64, senders: &[Option<SenderId>]) -> Result<()> {
        if let Some(p) = &self.bindings_out {
            let all: Vec<BindingMsg> = senders
                .iter()
                .map(|s| BindingMsg {
                    session,
                    publisher: s.map_or([0, 0], SenderId::to_wire),
                })
                .collect();
            send_slice(p, &all, "the bindings")?;
        }
        Ok(())
    }

    /// Publishes the relay snapshot: the poses for bridges, their positions for agents (no-op
    /// in the mesh).
    pub fn snapshot(&self, poses: &[PoseMsg]) -> Result<()> {
        if let Some(p) = &self.snapshot_out {
            send_slice(p, poses, "the snapshot")?;
        }
        if let Some(p) = &self.positions_out {
            p.loan_slice_uninit(poses.len())
                .map_err(port("loan the positions"))?
                .write_from_fn(|i| PeerPos::from(&poses[i]))
                .send()
                .map_err(port("send the positions"))?;
        }
        Ok(())
    }

    /// Calls `on` with the poses received since the last call and the publisher each came
    /// from: at most what the queues of a shard hold at once (see `services::drain`).
    pub fn drain_poses(&self, mut on: impl FnMut(&PoseMsg, SenderId)) -> Result<()> {
        for (shard, service) in self.poses_in.iter().zip(&self.pose_service) {
            crate::services::drain(service, shard, |s| {
                on(&s, SenderId::new(s.header().publisher_id().value()));
            })?;
        }
        Ok(())
    }

    /// Blocks until an agent signals or `timeout` passes (returns may be spurious), calling
    /// `on` with every robot whose `done` count on the doorbell moved. During a tick only the
    /// last answer (or a signal that answers no tick) ends the wait. A signal interrupting the
    /// wait is a spurious wake-up: a stop request is a flag the caller checks.
    pub fn wait_done(&self, timeout: Duration, mut on: impl FnMut(RobotId)) -> Result<()> {
        let Some(bell) = self.node.doorbell() else {
            return Ok(());
        };
        let mut seen = self.signals_seen.borrow_mut();
        // The wake word is read before the counts: a signal after this read moves it.
        let up = bell.up();
        let mut any = false;
        bell.take_signals(&mut seen, |id| {
            any = true;
            on(id);
        });
        if any || timeout.is_zero() {
            return Ok(());
        }
        // Only the tick's last answer (or a join) wakes the world: it sleeps through the
        // others instead of waking for each, which was N context switches per tick.
        bell.wait_up(up, timeout);
        bell.take_signals(&mut seen, on);
        Ok(())
    }
}

pub use crate::sender::SenderId;

/// A publisher of robots' poses on behalf of the robots (replay).
pub struct PosePublisher(Vec<Option<Publisher<ipc::Service, PoseMsg, ()>>>);

impl PosePublisher {
    /// Sends one pose, on its robot's shard (a pose of a robot it does not speak for, or of no
    /// robot, is not sent).
    pub fn send(&self, msg: &PoseMsg) -> Result<()> {
        let Some(publisher) = RobotId::new(msg.id)
            .and_then(|id| self.0.get(service_names::pose_shard_of(id)))
            .and_then(Option::as_ref)
        else {
            return Ok(());
        };
        publisher
            .loan_uninit()
            .map_err(port("loan a pose"))?
            .write_payload(*msg)
            .send()
            .map_err(port("send a pose"))?;
        Ok(())
    }
}
